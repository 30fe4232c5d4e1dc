//! Sequential convex optimization of a joint trajectory (TrajOpt, Schulman et al. 2013,
//! Algorithm 1: penalty method around a trust-region SQP).
//!
//! At the current trajectory θ⁰ every nonconvex term is linearized:
//! - the pose error `err_t(θ) ≈ err_t(θ⁰) + J_err (θ_t − θ⁰_t)` (`J_err` from the geometric
//!   Jacobian, [`crate::pose_error::pose_error_jacobian`]), its L1 norm through slack
//!   variables `s ≥ ±err` (cost `μ Σ s`);
//! - the signed distance of every link–obstacle pair closer than `d_safe + check distance`,
//!   `sd ≈ sd⁰ + ∇sdᵀ(θ_t − θ⁰_t)` with `∇sd = −nᵀ J_p(contact point)`, its hinge
//!   `|d_safe − sd|⁺` through slacks `h ≥ 0, h ≥ d_safe − sd` (cost `ρ Σ h`).
//!
//! The QP minimizes `Σ‖θ_{t+1} − θ_t‖² + μ Σ s + ρ Σ h` inside the trust box
//! `|θ − θ⁰| ≤ Δ` intersected with the joint limits. A step is accepted when the true merit
//! improvement is at least `improve_ratio_threshold` of the model's; Δ grows on acceptance
//! and shrinks on rejection; the convexification loop ends when the model improvement is
//! below `min_approx_improve` (or Δ below its minimum). While the margin is violated the
//! penalty ρ is raised ×10 (the paper's own code used a fixed soft cost of 10, which let
//! the gripper sink 24 mm into the table).
//!
//! Between the waypoints (a controller interpolates linearly in joint space) every segment
//! is checked at interior sub-steps `θ(s) = (1 − s) θ_t + s θ_{t+1}`; per pair the closest
//! sub-step is linearized with the interpolated Jacobian (`(1 − s)∇sd` for θ_t, `s∇sd` for
//! θ_{t+1}) and enters the hinge, the merit and the final report.
//!
//! The Hessian of the velocity cost is block tridiagonal (per joint, `2·[1 −1; −1 2 −1; …]`)
//! and every constraint row touches one step or two consecutive ones, so the KKT system
//! Clarabel factorizes is banded up to its ordering.

use lfd_robot::nalgebra::{Isometry3, Matrix6xX, Point3, Vector6};
use lfd_robot::{collision, Obstacle, Primitive, RobotModel};
use rayon::prelude::*;

use crate::error::TrajoptError;
use crate::pose_error::{pose_error, pose_error_jacobian};
use crate::problem::{
    ArmErrors, ClosestContact, ContactKind, Problem, ScoOptions, ScoResult, ScoStatus,
    LIMIT_TOLERANCE,
};
use crate::qp::{QpBuilder, QpCache};

/// A linearized signed distance at one step (or at one interpolated sub-step).
#[derive(Debug, Clone)]
struct DistLin {
    sd: f64,
    /// Between two links of the robot (not link–obstacle).
    is_self: bool,
    /// The moving shape (index into `model.collision_shapes()`).
    shape: usize,
    /// The obstacle index (`!is_self`) or the other shape's index (`is_self`).
    other: usize,
    /// Gradient over the optimized variables of the (interpolated) configuration.
    grad: Vec<f64>,
}

/// The worst contact of one pair on the straight joint-space segment between steps `t` and
/// `t + 1`, at the interior sub-step `θ(s) = (1 − s) θ_t + s θ_{t+1}`. Its gradient is over
/// θ(s); the chain rule gives `(1 − s)·grad` for θ_t and `s·grad` for θ_{t+1}.
#[derive(Debug, Clone)]
struct SegDist {
    d: DistLin,
    /// The sub-step's fraction `s ∈ (0, 1)`.
    frac: f64,
}

/// A contact before linearization.
struct RawContact {
    is_self: bool,
    shape: usize,
    other: usize,
    c: collision::Contact,
}

/// A pair: `(is_self, shape, other)` as in [`RawContact`].
type PairKey = (bool, usize, usize);

/// The pairs in range at either end of a segment.
fn end_pairs(a: &StepEval, b: &StepEval) -> Vec<PairKey> {
    let mut keys: Vec<PairKey> = a
        .dists
        .iter()
        .chain(&b.dists)
        .map(|c| (c.is_self, c.shape, c.other))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    keys
}

/// The distance from a point to an obstacle (exact for boxes, through the bounding sphere
/// otherwise); negative inside.
fn point_obstacle_distance(p: &Point3<f64>, o: &Obstacle) -> f64 {
    match o.primitive {
        Primitive::Box { half_extents: h } => {
            let l = o.pose.inverse_transform_point(p);
            let q = l.coords.abs() - h;
            let outside = q.map(|v| v.max(0.0)).norm();
            outside + q.max().min(0.0)
        }
        _ => {
            let (c, r) = o.bounding_sphere();
            (p - c).norm() - r
        }
    }
}

/// [`Ctx::reach`] of every collision shape of `model` for the variables `vars`.
fn shape_reach(model: &RobotModel, vars: &[usize]) -> Result<Vec<f64>, TrajoptError> {
    let poses = model.forward_kinematics(&model.zero_configuration())?;
    let joints = model.joints();
    let n_links = model.link_names().len();
    let mut var_child = vec![false; n_links];
    for &v in vars {
        if let Some(c) = var_child.get_mut(joints[v].child_link) {
            *c = true;
        }
    }
    let prismatic = |link: usize| {
        model
            .parent_joint_name(link)
            .and_then(|n| model.joint(n).ok())
            .is_some_and(|j| j.kind == lfd_robot::JointKind::Prismatic)
    };
    Ok(model
        .collision_shapes()
        .iter()
        .map(|sh| {
            let (c, _) = sh.bounding_sphere(&Isometry3::identity());
            let mut acc = c.coords.norm();
            let mut reach = 0.0;
            let mut cur = sh.link;
            let mut guard = 0;
            loop {
                if var_child.get(cur).copied().unwrap_or(false) {
                    reach = acc;
                }
                let Some(p) = model.parent_link(cur) else {
                    break;
                };
                if prismatic(cur) {
                    acc = f64::INFINITY;
                }
                match (poses.get(cur), poses.get(p)) {
                    (Some(a), Some(b)) => {
                        acc += (a.translation.vector - b.translation.vector).norm();
                    }
                    _ => acc = f64::INFINITY,
                }
                cur = p;
                guard += 1;
                if guard > n_links {
                    return f64::INFINITY;
                }
            }
            reach
        })
        .collect())
}

/// The evaluation of a whole trajectory: the steps and the segments between them.
#[derive(Debug, Clone)]
struct Evals {
    steps: Vec<StepEval>,
    /// Per segment `t → t + 1` (empty without sub-steps).
    segs: Vec<Vec<SegDist>>,
}

impl Evals {
    fn dists(&self) -> impl Iterator<Item = &DistLin> + '_ {
        self.steps
            .iter()
            .flat_map(|e| e.dists.iter())
            .chain(self.segs.iter().flat_map(|v| v.iter().map(|c| &c.d)))
    }
}

/// The evaluation of one step.
#[derive(Debug, Clone)]
struct StepEval {
    /// Pose error per arm.
    err: Vec<Vector6<f64>>,
    /// Pose-error Jacobian per arm (6 × the arm's variables), when linearized.
    jerr: Vec<Matrix6xX<f64>>,
    /// Signed distances (with gradients when linearized).
    dists: Vec<DistLin>,
    /// Tool poses per arm.
    tool: Vec<Isometry3<f64>>,
    /// The bounding sphere of every collision shape (`None` where its link is missing).
    spheres: Vec<Option<(Point3<f64>, f64)>>,
}

struct Ctx<'a> {
    model: &'a RobotModel,
    problem: &'a Problem,
    options: &'a ScoOptions,
    vars: Vec<usize>,
    /// Column offset of each arm's variables within a step.
    arm_offset: Vec<usize>,
    /// Indices into `model.collision_shapes()` of the shapes the variables move.
    shapes: Vec<usize>,
    /// Self-collision pairs (shape indices) with at least one shape the variables move.
    self_pairs: Vec<(usize, usize)>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    k: usize,
    steps: usize,
    /// Interior points checked per segment (`ScoOptions::collision_substeps`).
    substeps: usize,
    /// Per collision shape: a bound on the distance from its bounding-sphere centre to the
    /// axis of any optimized joint that moves it (the chain length from the shape up to
    /// the most proximal such joint; 0 for shapes the variables do not move, `inf` where a
    /// prismatic joint makes the chain length configuration dependent).
    reach: Vec<f64>,
    /// Per configuration variable of the model: optimized.
    is_var: Vec<bool>,
}

fn check_positive(name: &str, v: f64, allow_zero: bool) -> Result<(), TrajoptError> {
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
    fn new(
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

    fn eval_step(
        &self,
        t: usize,
        theta: &[f64],
        linearize: bool,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<StepEval, TrajoptError> {
        let mut q = self.problem.base[t].clone();
        for (j, &v) in self.vars.iter().enumerate() {
            q[v] = theta[j];
        }
        let poses = self.model.forward_kinematics(&q)?;
        let mut err = Vec::with_capacity(self.problem.arms.len());
        let mut jerr = Vec::new();
        let mut tool = Vec::new();
        for arm in &self.problem.arms {
            let cur = *poses
                .get(arm.tool_link)
                .ok_or_else(|| lfd_robot::RobotError::UnknownLink(format!("#{}", arm.tool_link)))?;
            let target = &arm.targets[t];
            err.push(pose_error(target, &cur));
            tool.push(cur);
            if linearize {
                let full = self.model.frame_jacobian(&poses, arm.tool_link)?;
                let mut jac = Matrix6xX::zeros(arm.variables.len());
                for (c, &v) in arm.variables.iter().enumerate() {
                    jac.set_column(c, &full.column(v));
                }
                jerr.push(pose_error_jacobian(target, &cur, &jac));
            }
        }
        let dists = self
            .raw_contacts(&poses, max_dist, self_max_dist)?
            .into_iter()
            .map(|rc| {
                let grad = if linearize {
                    self.gradient(&poses, &rc)?
                } else {
                    Vec::new()
                };
                Ok(DistLin {
                    sd: rc.c.distance,
                    is_self: rc.is_self,
                    shape: rc.shape,
                    other: rc.other,
                    grad,
                })
            })
            .collect::<Result<Vec<_>, TrajoptError>>()?;
        let spheres = self
            .model
            .collision_shapes()
            .iter()
            .map(|sh| poses.get(sh.link).map(|p| sh.bounding_sphere(p)))
            .collect();
        Ok(StepEval {
            err,
            jerr,
            dists,
            tool,
            spheres,
        })
    }

    /// Every link–obstacle pair closer than `max_dist` and every self-collision pair closer
    /// than `self_max_dist` at the link poses `poses`.
    fn raw_contacts(
        &self,
        poses: &lfd_robot::LinkPoses,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<RawContact>, TrajoptError> {
        let mut out = Vec::new();
        let shapes = self.model.collision_shapes();
        for &si in &self.shapes {
            let s = &shapes[si];
            let Some(pose) = poses.get(s.link) else {
                continue;
            };
            let (cs, rs) = s.bounding_sphere(pose);
            for (oi, o) in self.problem.obstacles.iter().enumerate() {
                let (co, ro) = o.bounding_sphere();
                if (cs - co).norm() - rs - ro > max_dist {
                    continue;
                }
                if let Some(c) = collision::signed_distance(s, pose, o, max_dist)? {
                    out.push(RawContact {
                        is_self: false,
                        shape: si,
                        other: oi,
                        c,
                    });
                }
            }
        }
        for &(ia, ib) in &self.self_pairs {
            let (a, b) = (&shapes[ia], &shapes[ib]);
            let (Some(pa), Some(pb)) = (poses.get(a.link), poses.get(b.link)) else {
                continue;
            };
            let (ca, ra) = a.bounding_sphere(pa);
            let (cb, rb) = b.bounding_sphere(pb);
            if (ca - cb).norm() - ra - rb > self_max_dist {
                continue;
            }
            if let Some(c) = collision::shape_distance(a, pa, b, pb, self_max_dist)? {
                out.push(RawContact {
                    is_self: true,
                    shape: ia,
                    other: ib,
                    c,
                });
            }
        }
        Ok(out)
    }

    /// The contacts of the given pairs only (`(is_self, shape, other)` as in
    /// [`RawContact`]) closer than their cutoff.
    fn pair_contacts(
        &self,
        poses: &lfd_robot::LinkPoses,
        pairs: &[PairKey],
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<RawContact>, TrajoptError> {
        let shapes = self.model.collision_shapes();
        let mut out = Vec::new();
        for &(is_self, si, oi) in pairs {
            let a = &shapes[si];
            let Some(pa) = poses.get(a.link) else {
                continue;
            };
            let c = if is_self {
                let b = &shapes[oi];
                let Some(pb) = poses.get(b.link) else {
                    continue;
                };
                collision::shape_distance(a, pa, b, pb, self_max_dist)?
            } else {
                let Some(o) = self.problem.obstacles.get(oi) else {
                    continue;
                };
                collision::signed_distance(a, pa, o, max_dist)?
            };
            if let Some(c) = c {
                out.push(RawContact {
                    is_self,
                    shape: si,
                    other: oi,
                    c,
                });
            }
        }
        Ok(out)
    }

    /// The gradient of a contact's signed distance over the optimized variables:
    /// `−nᵀ J_p` against an obstacle, `nᵀ(J_p,b − J_p,a)` between two links (`n` from a
    /// toward b).
    fn gradient(
        &self,
        poses: &lfd_robot::LinkPoses,
        rc: &RawContact,
    ) -> Result<Vec<f64>, TrajoptError> {
        let shapes = self.model.collision_shapes();
        let c = &rc.c;
        let ja = self
            .model
            .point_jacobian(poses, shapes[rc.shape].link, &c.point_on_link)?;
        if !rc.is_self {
            return Ok(self
                .vars
                .iter()
                .map(|&v| -c.normal.dot(&ja.column(v)))
                .collect());
        }
        let jb = self
            .model
            .point_jacobian(poses, shapes[rc.other].link, &c.point_on_obstacle)?;
        Ok(self
            .vars
            .iter()
            .map(|&v| c.normal.dot(&(jb.column(v) - ja.column(v))))
            .collect())
    }

    /// The contacts on the straight joint-space segment from step `t` (values `xa`) to step
    /// `t + 1` (`xb`), at `substeps` evenly spaced interior points: per pair the sub-step
    /// where it comes closest (linearized there when asked).
    ///
    /// With `pairs`, only those pairs are checked (during the SCO: the candidates of
    /// [`Ctx::candidate_pairs`]); without, every pair (the final report).
    #[allow(clippy::too_many_arguments)]
    fn eval_segment(
        &self,
        t: usize,
        xa: &[f64],
        xb: &[f64],
        pairs: Option<&[PairKey]>,
        linearize: bool,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<SegDist>, TrajoptError> {
        let n = if pairs.is_some_and(<[PairKey]>::is_empty) {
            0
        } else {
            self.substeps_of(xa, xb)
        };
        let (ba, bb) = (&self.problem.base[t], &self.problem.base[t + 1]);
        // (sub-step, contact) with the smallest distance per pair.
        let mut best: Vec<(usize, RawContact)> = Vec::new();
        let mut all_poses = Vec::with_capacity(n);
        for i in 0..n {
            let s = (i + 1) as f64 / (n + 1) as f64;
            let mut q: Vec<f64> = ba
                .iter()
                .zip(bb)
                .map(|(a, b)| (1.0 - s) * a + s * b)
                .collect();
            for (j, &v) in self.vars.iter().enumerate() {
                q[v] = (1.0 - s) * xa[j] + s * xb[j];
            }
            let poses = self.model.forward_kinematics(&q)?;
            let found = match pairs {
                Some(p) => self.pair_contacts(&poses, p, max_dist, self_max_dist)?,
                None => self.raw_contacts(&poses, max_dist, self_max_dist)?,
            };
            for rc in found {
                let same = |b: &(usize, RawContact)| {
                    b.1.is_self == rc.is_self && b.1.shape == rc.shape && b.1.other == rc.other
                };
                match best.iter_mut().find(|b| same(b)) {
                    Some(b) if b.1.c.distance <= rc.c.distance => {}
                    Some(b) => *b = (i, rc),
                    None => best.push((i, rc)),
                }
            }
            all_poses.push(poses);
        }
        best.into_iter()
            .map(|(i, rc)| {
                let grad = if linearize {
                    self.gradient(&all_poses[i], &rc)?
                } else {
                    Vec::new()
                };
                Ok(SegDist {
                    d: DistLin {
                        sd: rc.c.distance,
                        is_self: rc.is_self,
                        shape: rc.shape,
                        other: rc.other,
                        grad,
                    },
                    frac: (i + 1) as f64 / (n + 1) as f64,
                })
            })
            .collect()
    }

    /// The pairs to check on the segment `t → t + 1`: those within range at either end,
    /// and those whose bounding spheres may come within `d_safe` at a sub-step. The latter
    /// test is conservative: along the straight joint-space path a point of a link deviates
    /// from the straight line between its end positions by at most
    /// `s(1 − s)/2 · max‖p''‖ ≤ 1.5 s(1 − s) L² R` (`L = Σ_j |Δθ_j|`, `R` the shape's reach:
    /// `‖p''‖ ≤ 3 L² R` for a serial chain of revolute joints). `None` (check every pair)
    /// when joints other than the variables change along the segment.
    fn candidate_pairs(
        &self,
        t: usize,
        a: &StepEval,
        b: &StepEval,
        xa: &[f64],
        xb: &[f64],
    ) -> Option<Vec<PairKey>> {
        let (ba, bb) = (&self.problem.base[t], &self.problem.base[t + 1]);
        if (0..ba.len()).any(|i| !self.is_var[i] && ba[i] != bb[i]) {
            return None;
        }
        let mut keys = end_pairs(a, b);
        let l: f64 = xa.iter().zip(xb).map(|(p, q)| (q - p).abs()).sum();
        let d_safe = self.options.collision_margin;
        let n = self.substeps_of(xa, xb);
        let ends = |si: usize| Some((a.spheres.get(si).copied()??, b.spheres.get(si).copied()??));
        // Centre on the chord, radius grown by the deviation bound, at sub-step s.
        let swept = |si: usize, s: f64| {
            let ((ca, r), (cb, _)) = ends(si)?;
            let c = ca + (cb - ca) * s;
            let e = 1.5 * s * (1.0 - s) * l * l * self.reach[si];
            Some((c, r + e))
        };
        let mut extra = Vec::new();
        for &si in &self.shapes {
            for (oi, o) in self.problem.obstacles.iter().enumerate() {
                let near = (1..=n).any(|i| {
                    let s = i as f64 / (n + 1) as f64;
                    swept(si, s).is_none_or(|(c, r)| point_obstacle_distance(&c, o) - r <= d_safe)
                });
                if near {
                    extra.push((false, si, oi));
                }
            }
        }
        // Two moving spheres: the smallest distance between their chord points over the
        // whole segment, less the largest deviation (at s = 1/2).
        for &(ia, ib) in &self.self_pairs {
            let near = match (ends(ia), ends(ib)) {
                (Some(((a0, ra), (a1, _))), Some(((b0, rb), (b1, _)))) => {
                    let d0 = b0 - a0;
                    let dd = (b1 - a1) - d0;
                    let den = dd.norm_squared();
                    let s = if den > 0.0 {
                        (-d0.dot(&dd) / den).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let e = 0.375 * l * l * (self.reach[ia] + self.reach[ib]);
                    (d0 + dd * s).norm() - ra - rb - e <= d_safe
                }
                _ => true,
            };
            if near {
                extra.push((true, ia, ib));
            }
        }
        if !extra.is_empty() {
            keys.extend(extra);
            keys.sort_unstable();
            keys.dedup();
        }
        Some(keys)
    }

    /// The interior points of the segment `xa → xb`: `collision_substeps`, more where the
    /// largest joint change exceeds `(n + 1) · collision_substep_size` (at most 100).
    fn substeps_of(&self, xa: &[f64], xb: &[f64]) -> usize {
        if self.substeps == 0 {
            return 0;
        }
        let h = self.options.collision_substep_size;
        let dmax = xa
            .iter()
            .zip(xb)
            .map(|(p, q)| (q - p).abs())
            .fold(0.0, f64::max);
        let by_size = if h > 0.0 {
            ((dmax / h).ceil() as usize).saturating_sub(1)
        } else {
            0
        };
        self.substeps.max(by_size.min(100))
    }

    fn eval_steps(
        &self,
        x: &[f64],
        linearize: bool,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<StepEval>, TrajoptError> {
        let k = self.k;
        (0..self.steps)
            .into_par_iter()
            .map(|t| {
                self.eval_step(
                    t,
                    &x[t * k..(t + 1) * k],
                    linearize,
                    max_dist,
                    self_max_dist,
                )
            })
            .collect()
    }

    /// The segments' sub-step contacts; with `steps`, only the candidate pairs of each
    /// segment, else every pair.
    fn eval_segs(
        &self,
        x: &[f64],
        steps: Option<&[StepEval]>,
        linearize: bool,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<Vec<SegDist>>, TrajoptError> {
        if self.substeps == 0 {
            return Ok(Vec::new());
        }
        let k = self.k;
        (0..self.steps - 1)
            .into_par_iter()
            .map(|t| {
                let (xa, xb) = (&x[t * k..(t + 1) * k], &x[(t + 1) * k..(t + 2) * k]);
                let keys = steps.and_then(|e| self.candidate_pairs(t, &e[t], &e[t + 1], xa, xb));
                self.eval_segment(
                    t,
                    xa,
                    xb,
                    keys.as_deref(),
                    linearize,
                    max_dist,
                    self_max_dist,
                )
            })
            .collect()
    }

    /// Steps and segments (the segments' pairs from [`Ctx::candidate_pairs`]).
    fn eval(
        &self,
        x: &[f64],
        linearize: bool,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Evals, TrajoptError> {
        let steps = self.eval_steps(x, linearize, max_dist, self_max_dist)?;
        let segs = self.eval_segs(x, Some(&steps), linearize, max_dist, self_max_dist)?;
        Ok(Evals { steps, segs })
    }

    fn velocity_cost(&self, x: &[f64]) -> f64 {
        let k = self.k;
        (1..self.steps)
            .map(|t| {
                (0..k)
                    .map(|j| (x[t * k + j] - x[(t - 1) * k + j]).powi(2))
                    .sum::<f64>()
            })
            .sum()
    }

    /// The pair with the smallest signed distance in `evals` (steps and sub-steps).
    fn closest_contact(&self, evals: &Evals) -> Option<ClosestContact> {
        let at_steps = evals
            .steps
            .iter()
            .enumerate()
            .flat_map(|(t, e)| e.dists.iter().map(move |c| (t, 0.0, c)));
        let at_segs = evals
            .segs
            .iter()
            .enumerate()
            .flat_map(|(t, v)| v.iter().map(move |c| (t, c.frac, &c.d)));
        let (step, fraction, c) = at_steps
            .chain(at_segs)
            .min_by(|a, b| a.2.sd.total_cmp(&b.2.sd))?;
        let shapes = self.model.collision_shapes();
        let link_name = |shape: usize| {
            shapes
                .get(shape)
                .and_then(|s| self.model.link_name(s.link))
                .unwrap_or("?")
                .to_string()
        };
        let (kind, other) = if c.is_self {
            (ContactKind::SelfCollision, link_name(c.other))
        } else {
            (
                ContactKind::Obstacle,
                self.problem
                    .obstacles
                    .get(c.other)
                    .map_or_else(|| "?".to_string(), |o| o.name.clone()),
            )
        };
        Some(ClosestContact {
            kind,
            link: link_name(c.shape),
            other,
            distance: c.sd,
            step,
            fraction,
        })
    }

    fn pose_l1(evals: &[StepEval]) -> f64 {
        evals
            .iter()
            .flat_map(|e| e.err.iter())
            .map(|e| e.abs().sum())
            .sum()
    }

    fn violation_sum(&self, evals: &Evals) -> f64 {
        let d = self.options.collision_margin;
        evals.dists().map(|c| (d - c.sd).max(0.0)).sum()
    }

    fn max_violation(&self, evals: &Evals) -> f64 {
        let d = self.options.collision_margin;
        evals
            .dists()
            .map(|c| (d - c.sd).max(0.0))
            .fold(0.0, f64::max)
    }

    fn merit(&self, x: &[f64], evals: &Evals, rho: f64) -> f64 {
        self.velocity_cost(x)
            + self.options.pose_weight * Self::pose_l1(&evals.steps)
            + rho * self.violation_sum(evals)
    }

    /// Second-order correction (Nocedal & Wright §15.6) of a step the merit test rejected:
    /// the minimum-norm joint change per step and arm that cancels the pose error at the
    /// trial point to first order, `d = −Jᵀ(J Jᵀ + λI)⁻¹ err`, clamped to the limits. It
    /// removes the curvature error of the pose term that makes long steps along the
    /// tracking manifold fail (the Maratos effect of exact penalties).
    fn second_order_correction(&self, x: &[f64], lin: &Evals) -> Vec<f64> {
        let k = self.k;
        let mut out = x.to_vec();
        for (t, e) in lin.steps.iter().enumerate() {
            if t == 0 && self.problem.start.is_some() {
                continue;
            }
            self.correct_step(&mut out[t * k..(t + 1) * k], e);
        }
        out
    }

    /// The final tightening: Gauss–Seidel sweeps over the steps, each replacing θ_t by its
    /// pose-error correction `θ_t − J⁺ err_t` when that lowers the step's share of the merit
    /// (`μ‖err_t‖₁ + ρ Σ hinge` over the step and its two adjacent segments, plus the
    /// velocity terms of those segments) and does not push the worst margin violation of the
    /// step or of an adjacent segment's sub-steps past the tolerance. Reachable
    /// steps end up tracked to Newton accuracy however loosely the SCO's relative stopping
    /// test was met; steps blocked by an obstacle or a limit keep their SCO values.
    fn polish(
        &self,
        x: &mut [f64],
        lin: &mut Evals,
        rho: f64,
        max_dist: f64,
    ) -> Result<(), TrajoptError> {
        let k = self.k;
        let mu = self.options.pose_weight;
        let d_safe = self.options.collision_margin;
        let hinge = |d: &[&DistLin]| d.iter().map(|c| (d_safe - c.sd).max(0.0)).sum::<f64>();
        let worst = |d: &[&DistLin]| d.iter().map(|c| d_safe - c.sd).fold(0.0, f64::max);
        let share = |x: &[f64], t: usize, row: &[f64], e: &StepEval, d: &[&DistLin]| -> f64 {
            let mut v = 0.0;
            if t > 0 {
                v += (0..k)
                    .map(|j| (row[j] - x[(t - 1) * k + j]).powi(2))
                    .sum::<f64>();
            }
            if t + 1 < self.steps {
                v += (0..k)
                    .map(|j| (x[(t + 1) * k + j] - row[j]).powi(2))
                    .sum::<f64>();
            }
            v + mu * e.err.iter().map(|r| r.abs().sum()).sum::<f64>() + rho * hinge(d)
        };
        let subs = self.substeps > 0;
        for _sweep in 0..3 {
            let mut changed = false;
            for t in 0..self.steps {
                if t == 0 && self.problem.start.is_some() {
                    continue;
                }
                if lin.steps[t].err.iter().all(|r| r.amax() < 1e-10) {
                    continue;
                }
                let row: Vec<f64> = x[t * k..(t + 1) * k].to_vec();
                let mut trial = row.clone();
                self.correct_step(&mut trial, &lin.steps[t]);
                let e = self.eval_step(t, &trial, true, max_dist, max_dist)?;
                // The adjacent segments with the trial values.
                let before = if subs && t > 0 {
                    let xp = &x[(t - 1) * k..t * k];
                    let keys = self.candidate_pairs(t - 1, &lin.steps[t - 1], &e, xp, &trial);
                    Some(self.eval_segment(
                        t - 1,
                        xp,
                        &trial,
                        keys.as_deref(),
                        false,
                        max_dist,
                        max_dist,
                    )?)
                } else {
                    None
                };
                let after = if subs && t + 1 < self.steps {
                    let xn = &x[(t + 1) * k..(t + 2) * k];
                    let keys = self.candidate_pairs(t, &e, &lin.steps[t + 1], &trial, xn);
                    Some(self.eval_segment(
                        t,
                        &trial,
                        xn,
                        keys.as_deref(),
                        false,
                        max_dist,
                        max_dist,
                    )?)
                } else {
                    None
                };
                let old_d: Vec<&DistLin> = lin.steps[t]
                    .dists
                    .iter()
                    .chain(
                        (subs && t > 0)
                            .then(|| lin.segs[t - 1].iter().map(|c| &c.d))
                            .into_iter()
                            .flatten(),
                    )
                    .chain(
                        (subs && t + 1 < self.steps)
                            .then(|| lin.segs[t].iter().map(|c| &c.d))
                            .into_iter()
                            .flatten(),
                    )
                    .collect();
                let new_d: Vec<&DistLin> = e
                    .dists
                    .iter()
                    .chain(before.iter().flatten().map(|c| &c.d))
                    .chain(after.iter().flatten().map(|c| &c.d))
                    .collect();
                // Never trade margin for tracking: the worst violation of the step and its
                // segments may not grow past the tolerance.
                let allowed = worst(&old_d).max(self.options.constraint_tolerance);
                let accept = worst(&new_d) <= allowed
                    && share(x, t, &trial, &e, &new_d)
                        < share(x, t, &row, &lin.steps[t], &old_d) - 1e-12;
                if accept {
                    x[t * k..(t + 1) * k].copy_from_slice(&trial);
                    lin.steps[t] = e;
                    if let Some(b) = before {
                        lin.segs[t - 1] = b;
                    }
                    if let Some(a) = after {
                        lin.segs[t] = a;
                    }
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        Ok(())
    }

    /// `row −= J⁺ err` per arm (minimum norm, `J⁺ = Jᵀ(J Jᵀ + λI)⁻¹`), clamped to limits.
    fn correct_step(&self, row: &mut [f64], e: &StepEval) {
        for (a, arm) in self.problem.arms.iter().enumerate() {
            let (Some(jac), Some(err)) = (e.jerr.get(a), e.err.get(a)) else {
                continue;
            };
            let jjt = jac * jac.transpose() + lfd_robot::nalgebra::Matrix6::identity() * 1e-9;
            let Some(chol) = jjt.cholesky() else {
                continue;
            };
            let d = jac.transpose() * chol.solve(err);
            let off = self.arm_offset[a];
            for c in 0..arm.variables.len() {
                let j = off + c;
                row[j] = (row[j] - d[c]).clamp(self.lower[j], self.upper[j]);
            }
        }
    }

    /// Builds and solves the QP around `x0`; returns the new point (clamped to the limits)
    /// and the model merit there.
    fn solve_qp(
        &self,
        x0: &[f64],
        lin: &Evals,
        delta: f64,
        rho: f64,
        cache: &mut QpCache,
    ) -> Result<(Vec<f64>, f64), String> {
        let (k, steps) = (self.k, self.steps);
        let n_arms = self.problem.arms.len();
        let n_theta = steps * k;
        let n_slack = steps * n_arms * 6;
        let n_dist: usize = lin.dists().count();
        let n = n_theta + n_slack + n_dist;
        let mu = self.options.pose_weight;
        let d_safe = self.options.collision_margin;
        let mut q = vec![0.0; n];
        for v in &mut q[n_theta..n_theta + n_slack] {
            *v = mu;
        }
        for v in &mut q[n_theta + n_slack..] {
            *v = rho;
        }
        let mut qp = QpBuilder::new(n, q);
        // Velocity cost Σ (θ_{t+1} − θ_t)², P = 2 DᵀD.
        for t in 0..steps {
            for j in 0..k {
                let i = t * k + j;
                let deg = usize::from(t > 0) + usize::from(t + 1 < steps);
                if deg > 0 {
                    qp.add_p(i, i, 2.0 * deg as f64);
                }
                if t + 1 < steps {
                    qp.add_p(i, i + k, -2.0);
                }
            }
        }
        let fixed_start = self.problem.start.as_ref();
        if let Some(s) = fixed_start {
            for (j, &v) in s.iter().enumerate() {
                qp.eq([(j, 1.0)], v);
            }
        }
        for t in 0..steps {
            if t == 0 && fixed_start.is_some() {
                continue;
            }
            for j in 0..k {
                let i = t * k + j;
                let ub = self.upper[j].min(x0[i] + delta);
                let lb = self.lower[j].max(x0[i] - delta);
                qp.le([(i, 1.0)], ub);
                qp.le([(i, -1.0)], -lb);
            }
        }
        let mut hinge = n_theta + n_slack;
        for (t, e) in lin.steps.iter().enumerate() {
            let x0t = &x0[t * k..(t + 1) * k];
            for (a, arm) in self.problem.arms.iter().enumerate() {
                let off = self.arm_offset[a];
                let na = arm.variables.len();
                let jac = &e.jerr[a];
                for i in 0..6 {
                    let s = n_theta + (t * n_arms + a) * 6 + i;
                    let jx0: f64 = (0..na).map(|c| jac[(i, c)] * x0t[off + c]).sum();
                    let rhs = jx0 - e.err[a][i];
                    let cols = |sign: f64| {
                        (0..na)
                            .map(move |c| (t * k + off + c, sign * jac[(i, c)]))
                            .chain(std::iter::once((s, -1.0)))
                    };
                    qp.le(cols(1.0), rhs);
                    qp.le(cols(-1.0), -rhs);
                }
            }
            for c in &e.dists {
                let gx0: f64 = c.grad.iter().zip(x0t).map(|(g, x)| g * x).sum();
                qp.le([(hinge, -1.0)], 0.0);
                let row = (0..k)
                    .map(|j| (t * k + j, -c.grad[j]))
                    .chain(std::iter::once((hinge, -1.0)));
                qp.le(row, c.sd - gx0 - d_safe);
                hinge += 1;
            }
        }
        // Sub-step contacts: sd(θ(s)) with θ(s) = (1 − s) θ_t + s θ_{t+1}.
        for (t, seg) in lin.segs.iter().enumerate() {
            for c in seg {
                let (wa, wb) = (1.0 - c.frac, c.frac);
                let g = &c.d.grad;
                let gx0: f64 = (0..k)
                    .map(|j| g[j] * (wa * x0[t * k + j] + wb * x0[(t + 1) * k + j]))
                    .sum();
                qp.le([(hinge, -1.0)], 0.0);
                let row = (0..k)
                    .map(|j| (t * k + j, -wa * g[j]))
                    .chain((0..k).map(|j| ((t + 1) * k + j, -wb * g[j])))
                    .chain(std::iter::once((hinge, -1.0)));
                qp.le(row, c.d.sd - gx0 - d_safe);
                hinge += 1;
            }
        }
        let sol = qp.solve(cache)?;
        let mut x: Vec<f64> = sol[..n_theta].to_vec();
        for t in 0..steps {
            for j in 0..k {
                let v = &mut x[t * k + j];
                *v = v.clamp(self.lower[j], self.upper[j]);
            }
        }
        if let Some(s) = fixed_start {
            x[..k].copy_from_slice(s);
        }
        // The model merit at x.
        let mut model = self.velocity_cost(&x);
        for (t, seg) in lin.segs.iter().enumerate() {
            for c in seg {
                let sd: f64 = c.d.sd
                    + (0..k)
                        .map(|j| {
                            c.d.grad[j]
                                * ((1.0 - c.frac) * (x[t * k + j] - x0[t * k + j])
                                    + c.frac * (x[(t + 1) * k + j] - x0[(t + 1) * k + j]))
                        })
                        .sum::<f64>();
                model += rho * (d_safe - sd).max(0.0);
            }
        }
        for (t, e) in lin.steps.iter().enumerate() {
            let dx: Vec<f64> = (0..k).map(|j| x[t * k + j] - x0[t * k + j]).collect();
            for (a, arm) in self.problem.arms.iter().enumerate() {
                let off = self.arm_offset[a];
                let jac = &e.jerr[a];
                for i in 0..6 {
                    let lin_e: f64 = e.err[a][i]
                        + (0..arm.variables.len())
                            .map(|c| jac[(i, c)] * dx[off + c])
                            .sum::<f64>();
                    model += mu * lin_e.abs();
                }
            }
            for c in &e.dists {
                let sd: f64 = c.sd + c.grad.iter().zip(&dx).map(|(g, d)| g * d).sum::<f64>();
                model += rho * (d_safe - sd).max(0.0);
            }
        }
        Ok((x, model))
    }
}

/// Optimizes the trajectory of `problem` (see the module documentation).
///
/// # Arguments
/// * `model` - the robot.
/// * `problem` - arms with targets, initial trajectory, obstacles.
/// * `options` - weights, margin and the SCO parameters.
///
/// # Returns
/// The optimized trajectory with its tracking errors, smallest obstacle distance and the
/// margin check. A trajectory that cannot meet the margin is returned with
/// `margin_met == false` and status [`ScoStatus::MarginViolated`], not as an error.
///
/// # Errors
/// [`TrajoptError`] for inconsistent input (counts, NaN, limits, options) or when every QP
/// fails.
pub fn optimize(
    model: &RobotModel,
    problem: &Problem,
    options: &ScoOptions,
) -> Result<ScoResult, TrajoptError> {
    let ctx = Ctx::new(model, problem, options)?;
    let (k, steps) = (ctx.k, ctx.steps);
    let max_dist = options.collision_margin + options.collision_check_distance;
    let mut x: Vec<f64> = Vec::with_capacity(steps * k);
    for (t, row) in problem.init.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            let v = v.clamp(ctx.lower[j], ctx.upper[j]);
            x.push(if t == 0 {
                problem.start.as_ref().map_or(v, |s| s[j])
            } else {
                v
            });
        }
    }
    let mut rho = options.initial_merit_coeff;
    let mut delta = options.trust_box_size;
    let mut qp_solves = 0;
    let mut lin = ctx.eval(&x, true, max_dist, max_dist)?;
    let mut status = ScoStatus::Converged;
    let mut last_error: Option<String> = None;
    let mut qp_ok = 0usize;
    let mut cache = QpCache::default();
    'penalty: for increase in 0..=options.max_merit_coeff_increases {
        'convexify: loop {
            let merit = ctx.merit(&x, &lin, rho);
            // The relative stopping test scales with the objective, not with the penalty
            // term (which dwarfs it while the margin is violated at a large ρ).
            let objective = (merit - rho * ctx.violation_sum(&lin)).abs();
            loop {
                if qp_solves >= options.max_qp_solves {
                    status = ScoStatus::IterationLimit;
                    break 'penalty;
                }
                qp_solves += 1;
                let (x_new, model_merit) = match ctx.solve_qp(&x, &lin, delta, rho, &mut cache) {
                    Ok(r) => {
                        qp_ok += 1;
                        r
                    }
                    Err(e) => {
                        last_error = Some(e);
                        delta *= options.trust_shrink_ratio;
                        if delta < options.min_trust_box_size {
                            break 'convexify;
                        }
                        continue;
                    }
                };
                let approx_improve = merit - model_merit;
                if approx_improve < options.min_approx_improve
                    || approx_improve < options.min_approx_improve_frac * objective
                {
                    break 'convexify;
                }
                let new_lin = ctx.eval(&x_new, true, max_dist, max_dist)?;
                let new_merit = ctx.merit(&x_new, &new_lin, rho);
                let ratio = (merit - new_merit) / approx_improve;
                if ratio > options.improve_ratio_threshold {
                    x = x_new;
                    lin = new_lin;
                    delta = (delta * options.trust_expand_ratio).min(options.max_trust_box_size);
                    continue 'convexify;
                }
                // Rejected: try the second-order correction before shrinking.
                let x_soc = ctx.second_order_correction(&x_new, &new_lin);
                let soc_lin = ctx.eval(&x_soc, true, max_dist, max_dist)?;
                let soc_merit = ctx.merit(&x_soc, &soc_lin, rho);
                if (merit - soc_merit) / approx_improve > options.improve_ratio_threshold {
                    x = x_soc;
                    lin = soc_lin;
                    delta = (delta * options.trust_expand_ratio).min(options.max_trust_box_size);
                    continue 'convexify;
                }
                delta *= options.trust_shrink_ratio;
                if delta < options.min_trust_box_size {
                    break 'convexify;
                }
            }
        }
        if ctx.max_violation(&lin) <= options.constraint_tolerance {
            break;
        }
        if increase == options.max_merit_coeff_increases {
            status = ScoStatus::MarginViolated;
            break;
        }
        rho *= options.merit_coeff_increase_ratio;
        // A larger penalty changes the problem: start again from the initial trust box so
        // that deep penetrations can be undone in a few steps.
        delta = delta.max(options.trust_box_size);
    }
    if status != ScoStatus::IterationLimit {
        ctx.polish(&mut x, &mut lin, rho, max_dist)?;
    }
    if qp_ok == 0 {
        if let Some(e) = last_error {
            return Err(TrajoptError::Solver(e));
        }
    }
    // Final report: distances to every obstacle however far; self distances near the margin;
    // the interpolated sub-steps between the waypoints (what a controller interpolating in
    // joint space passes through) for every pair that comes within range at a waypoint or
    // may come within the margin in between (`lin.segs`, kept current by the SCO and the
    // polish).
    let report = Evals {
        steps: ctx.eval_steps(&x, false, 1e3, max_dist)?,
        segs: std::mem::take(&mut lin.segs),
    };
    let max_violation = ctx.max_violation(&report);
    let min_of = |is_self: bool| {
        report
            .dists()
            .filter(|c| c.is_self == is_self)
            .map(|c| c.sd)
            .fold(f64::INFINITY, f64::min)
    };
    let min_distance = min_of(false);
    let min_self_distance = min_of(true);
    let closest_contact = ctx.closest_contact(&report);
    let margin_met = max_violation <= options.constraint_tolerance;
    if !margin_met && status == ScoStatus::Converged {
        status = ScoStatus::MarginViolated;
    }
    let arms = problem
        .arms
        .iter()
        .enumerate()
        .map(|(a, arm)| {
            let position_errors: Vec<f64> = report
                .steps
                .iter()
                .enumerate()
                .map(|(t, e)| {
                    (e.tool[a].translation.vector - arm.targets[t].translation.vector).norm()
                })
                .collect();
            let rotation_errors: Vec<f64> = report
                .steps
                .iter()
                .enumerate()
                .map(|(t, e)| e.tool[a].rotation.angle_to(&arm.targets[t].rotation))
                .collect();
            ArmErrors {
                name: arm.name.clone(),
                l1: report.steps.iter().map(|e| e.err[a].abs().sum()).sum(),
                max_position_error: position_errors.iter().copied().fold(0.0, f64::max),
                max_rotation_error: rotation_errors.iter().copied().fold(0.0, f64::max),
                position_errors,
                rotation_errors,
            }
        })
        .collect();
    let cost = ctx.velocity_cost(&x) + options.pose_weight * Ctx::pose_l1(&report.steps);
    Ok(ScoResult {
        theta: x.chunks(k.max(1)).map(<[f64]>::to_vec).collect(),
        arms,
        min_distance,
        min_self_distance,
        closest_contact,
        max_violation,
        margin_met,
        cost,
        qp_solves,
        merit_coeff: rho,
        status,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The deviation bound behind [`Ctx::candidate_pairs`]: on a straight joint-space
    /// segment a shape's bounding-sphere centre stays within `1.5 s(1 − s) L² R` of the
    /// straight line between its end positions (pseudo-random segments, fixed seed).
    #[test]
    fn sphere_centres_stay_within_the_deviation_bound() {
        let m =
            RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf"))
                .unwrap();
        let (names, _) = crate::scenario::pr2_arm("right").unwrap();
        let vars: Vec<usize> = names.iter().map(|n| m.joint_index(n).unwrap()).collect();
        let reach = shape_reach(&m, &vars).unwrap();
        let moved: Vec<usize> = (0..m.collision_shapes().len())
            .filter(|&i| {
                m.link_variables(m.collision_shapes()[i].link)
                    .iter()
                    .any(|v| vars.contains(v))
            })
            .collect();
        assert!(moved.len() > 5);
        assert!(moved.iter().all(|&i| reach[i] > 0.0 && reach[i] < 2.0));
        let mut seed = 12345u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut q0 = m.zero_configuration();
        q0[m.joint_index("torso_lift_joint").unwrap()] = 0.15;
        let posture = crate::scenario::working_posture("right");
        let mut worst_ratio: f64 = 0.0;
        for _ in 0..200 {
            let xa: Vec<f64> = (0..7)
                .map(|j| m.joints()[vars[j]].clamp(posture[j] + (rnd() - 0.5)))
                .collect();
            let xb: Vec<f64> = xa.iter().map(|x| x + 0.6 * (rnd() - 0.5)).collect();
            let l: f64 = xa.iter().zip(&xb).map(|(a, b)| (b - a).abs()).sum();
            let at = |s: f64| {
                let mut q = q0.clone();
                for (j, &v) in vars.iter().enumerate() {
                    q[v] = (1.0 - s) * xa[j] + s * xb[j];
                }
                m.forward_kinematics(&q).unwrap()
            };
            let (pa, pb) = (at(0.0), at(1.0));
            for s in [0.25, 0.5, 0.75] {
                let ps = at(s);
                for &i in &moved {
                    let sh = &m.collision_shapes()[i];
                    let (ca, _) = sh.bounding_sphere(pa.get(sh.link).unwrap());
                    let (cb, _) = sh.bounding_sphere(pb.get(sh.link).unwrap());
                    let (cs, _) = sh.bounding_sphere(ps.get(sh.link).unwrap());
                    let dev = (cs - (ca + (cb - ca) * s)).norm();
                    let bound = 1.5 * s * (1.0 - s) * l * l * reach[i];
                    assert!(dev <= bound + 1e-12, "{dev} > {bound}");
                    worst_ratio = worst_ratio.max(dev / bound);
                }
            }
        }
        // Conservative, not absurdly so.
        assert!(worst_ratio > 0.01, "{worst_ratio}");
    }
}
