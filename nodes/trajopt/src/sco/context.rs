//! The optimization's state, from a checked problem and options.

#[allow(unused_imports)]
use super::*;

pub(super) struct Ctx<'a> {
    pub(super) model: &'a RobotModel,
    pub(super) problem: &'a Problem,
    pub(super) options: &'a ScoOptions,
    pub(super) vars: Vec<usize>,
    /// Column offset of each arm's variables within a step.
    pub(super) arm_offset: Vec<usize>,
    /// Indices into `model.collision_shapes()` of the shapes the variables move.
    pub(super) shapes: Vec<usize>,
    /// Self-collision pairs (shape indices) with at least one shape the variables move.
    pub(super) self_pairs: Vec<(usize, usize)>,
    pub(super) lower: Vec<f64>,
    pub(super) upper: Vec<f64>,
    pub(super) k: usize,
    pub(super) steps: usize,
    /// Interior points checked per segment (`ScoOptions::collision_substeps`).
    pub(super) substeps: usize,
    /// Per collision shape: a bound on the distance from its bounding-sphere centre to the
    /// axis of any optimized joint that moves it (the chain length from the shape up to
    /// the most proximal such joint; 0 for shapes the variables do not move, `inf` where a
    /// prismatic joint makes the chain length configuration dependent).
    pub(super) reach: Vec<f64>,
    /// Per configuration variable of the model: optimized.
    pub(super) is_var: Vec<bool>,
}

pub(super) fn check_positive(name: &str, v: f64, allow_zero: bool) -> Result<(), TrajoptError> {
    let ok = v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
    if ok {
        Ok(())
    } else {
        Err(TrajoptError::BadOption {
            name: name.into(),
            message: format!(
                "{v} must be finite and {}",
                if allow_zero { "≥ 0" } else { "> 0" }
            ),
        })
    }
}

impl<'a> Ctx<'a> {
    pub(super) fn new(
        model: &'a RobotModel,
        problem: &'a Problem,
        options: &'a ScoOptions,
    ) -> Result<Self, TrajoptError> {
        let o = options;
        check_positive("pose_weight", o.pose_weight, false)?;
        check_positive("collision_margin", o.collision_margin, true)?;
        check_positive("collision_check_distance", o.collision_check_distance, true)?;
        check_positive("collision_substep_size", o.collision_substep_size, true)?;
        check_positive("trust_box_size", o.trust_box_size, false)?;
        check_positive("min_trust_box_size", o.min_trust_box_size, false)?;
        check_positive("max_trust_box_size", o.max_trust_box_size, false)?;
        check_positive("initial_merit_coeff", o.initial_merit_coeff, false)?;
        check_positive("constraint_tolerance", o.constraint_tolerance, false)?;
        check_positive("min_approx_improve", o.min_approx_improve, true)?;
        check_positive("min_approx_improve_frac", o.min_approx_improve_frac, true)?;
        if !(o.trust_shrink_ratio > 0.0 && o.trust_shrink_ratio < 1.0) {
            return Err(TrajoptError::BadOption {
                name: "trust_shrink_ratio".into(),
                message: format!("{} must be in (0, 1)", o.trust_shrink_ratio),
            });
        }
        let ratios_ok = o.trust_expand_ratio >= 1.0
            && o.merit_coeff_increase_ratio > 1.0
            && o.trust_expand_ratio.is_finite()
            && o.merit_coeff_increase_ratio.is_finite();
        if !ratios_ok {
            return Err(TrajoptError::BadOption {
                name: "trust_expand_ratio / merit_coeff_increase_ratio".into(),
                message: "must be finite, ≥ 1 and > 1".into(),
            });
        }
        if !(o.improve_ratio_threshold > 0.0 && o.improve_ratio_threshold < 1.0) {
            return Err(TrajoptError::BadOption {
                name: "improve_ratio_threshold".into(),
                message: format!("{} must be in (0, 1)", o.improve_ratio_threshold),
            });
        }
        if problem.arms.is_empty() {
            return Err(TrajoptError::NoArms);
        }
        let steps = problem.init.len();
        if steps == 0 {
            return Err(TrajoptError::EmptyTrajectory);
        }
        let vars = problem.variables();
        let k = vars.len();
        let mut seen = vec![false; model.dof()];
        let mut arm_offset = Vec::new();
        let mut off = 0;
        for a in &problem.arms {
            arm_offset.push(off);
            off += a.variables.len();
            if a.tool_link >= model.link_names().len() {
                return Err(lfd_robot::RobotError::UnknownLink(format!("#{}", a.tool_link)).into());
            }
            for &v in &a.variables {
                if v >= model.dof() {
                    return Err(lfd_robot::RobotError::UnknownJoint(format!("#{v}")).into());
                }
                if seen[v] {
                    return Err(TrajoptError::DuplicateArm(a.name.clone()));
                }
                seen[v] = true;
            }
            if a.targets.len() != steps {
                return Err(TrajoptError::CountMismatch {
                    what: format!("target poses of arm {:?}", a.name),
                    expected: steps,
                    got: a.targets.len(),
                });
            }
            for (t, p) in a.targets.iter().enumerate() {
                let finite = p.translation.vector.iter().all(|v| v.is_finite())
                    && p.rotation.coords.iter().all(|v| v.is_finite());
                if !finite {
                    return Err(TrajoptError::NonFinite(format!(
                        "target pose {t} of arm {:?}",
                        a.name
                    )));
                }
            }
        }
        if problem.base.len() != steps {
            return Err(TrajoptError::CountMismatch {
                what: "base configurations (one per step)".into(),
                expected: steps,
                got: problem.base.len(),
            });
        }
        for (t, q) in problem.base.iter().enumerate() {
            model.check_configuration(q, &format!("base configuration {t}"))?;
        }
        let joints = model.joints();
        let lower: Vec<f64> = vars.iter().map(|&v| joints[v].lower).collect();
        let upper: Vec<f64> = vars.iter().map(|&v| joints[v].upper).collect();
        for (t, x) in problem.init.iter().enumerate() {
            if x.len() != k {
                return Err(TrajoptError::CountMismatch {
                    what: format!("initial values at step {t}"),
                    expected: k,
                    got: x.len(),
                });
            }
            for (j, &v) in x.iter().enumerate() {
                if !v.is_finite() {
                    return Err(TrajoptError::NonFinite(format!(
                        "initial value of {:?} at step {t}",
                        joints[vars[j]].name
                    )));
                }
                if v < lower[j] - LIMIT_TOLERANCE || v > upper[j] + LIMIT_TOLERANCE {
                    return Err(TrajoptError::OutsideLimits {
                        step: t,
                        joint: joints[vars[j]].name.clone(),
                        value: v,
                        lower: lower[j],
                        upper: upper[j],
                    });
                }
            }
        }
        if let Some(s) = &problem.start {
            if s.len() != k {
                return Err(TrajoptError::CountMismatch {
                    what: "start values".into(),
                    expected: k,
                    got: s.len(),
                });
            }
            if s.iter().any(|v| !v.is_finite()) {
                return Err(TrajoptError::NonFinite("start configuration".into()));
            }
            for (j, &v) in s.iter().enumerate() {
                if v < lower[j] - LIMIT_TOLERANCE || v > upper[j] + LIMIT_TOLERANCE {
                    return Err(TrajoptError::StartOutsideLimits {
                        joint: joints[vars[j]].name.clone(),
                        value: v,
                        lower: lower[j],
                        upper: upper[j],
                    });
                }
            }
        }
        let moved: Vec<bool> = model
            .collision_shapes()
            .iter()
            .map(|s| model.link_variables(s.link).iter().any(|v| seen[*v]))
            .collect();
        let shapes = (0..moved.len()).filter(|&i| moved[i]).collect();
        let self_pairs = if options.self_collision {
            model
                .self_collision_pairs(2)
                .into_iter()
                .filter(|&(a, b)| moved[a] || moved[b])
                .collect()
        } else {
            Vec::new()
        };
        let reach = shape_reach(model, &vars)?;
        Ok(Self {
            model,
            problem,
            options,
            reach,
            is_var: seen,
            vars,
            arm_offset,
            shapes,
            self_pairs,
            lower,
            upper,
            k,
            steps,
            substeps: if steps > 1 {
                options.collision_substeps
            } else {
                0
            },
        })
    }
}
