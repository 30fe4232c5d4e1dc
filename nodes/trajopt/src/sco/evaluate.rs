//! Evaluating a trajectory: pose errors, signed distances (linearized or not) and the merit.

#[allow(unused_imports)]
use super::*;

/// A linearized signed distance at one step (or at one interpolated sub-step).
#[derive(Debug, Clone)]
pub(super) struct DistLin {
    pub(super) sd: f64,
    /// Between two links of the robot (not link–obstacle).
    pub(super) is_self: bool,
    /// The moving shape (index into `model.collision_shapes()`).
    pub(super) shape: usize,
    /// The obstacle index (`!is_self`) or the other shape's index (`is_self`).
    pub(super) other: usize,
    /// Gradient over the optimized variables of the (interpolated) configuration.
    pub(super) grad: Vec<f64>,
}

/// The worst contact of one pair on the straight joint-space segment between steps `t` and
/// `t + 1`, at the interior sub-step `θ(s) = (1 − s) θ_t + s θ_{t+1}`. Its gradient is over
/// θ(s); the chain rule gives `(1 − s)·grad` for θ_t and `s·grad` for θ_{t+1}.
#[derive(Debug, Clone)]
pub(super) struct SegDist {
    pub(super) d: DistLin,
    /// The sub-step's fraction `s ∈ (0, 1)`.
    pub(super) frac: f64,
}

/// A contact before linearization.
pub(super) struct RawContact {
    pub(super) is_self: bool,
    pub(super) shape: usize,
    pub(super) other: usize,
    pub(super) c: collision::Contact,
}

/// A pair: `(is_self, shape, other)` as in [`RawContact`].
pub(super) type PairKey = (bool, usize, usize);

/// The pairs in range at either end of a segment.
pub(super) fn end_pairs(a: &StepEval, b: &StepEval) -> Vec<PairKey> {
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
pub(super) fn point_obstacle_distance(p: &Point3<f64>, o: &Obstacle) -> f64 {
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
pub(super) fn shape_reach(model: &RobotModel, vars: &[usize]) -> Result<Vec<f64>, TrajoptError> {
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
pub(super) struct Evals {
    pub(super) steps: Vec<StepEval>,
    /// Per segment `t → t + 1` (empty without sub-steps).
    pub(super) segs: Vec<Vec<SegDist>>,
}

impl Evals {
    pub(super) fn dists(&self) -> impl Iterator<Item = &DistLin> + '_ {
        self.steps
            .iter()
            .flat_map(|e| e.dists.iter())
            .chain(self.segs.iter().flat_map(|v| v.iter().map(|c| &c.d)))
    }
}

/// The evaluation of one step.
#[derive(Debug, Clone)]
pub(super) struct StepEval {
    /// Pose error per arm.
    pub(super) err: Vec<Vector6<f64>>,
    /// Pose-error Jacobian per arm (6 × the arm's variables), when linearized.
    pub(super) jerr: Vec<Matrix6xX<f64>>,
    /// Signed distances (with gradients when linearized).
    pub(super) dists: Vec<DistLin>,
    /// Tool poses per arm.
    pub(super) tool: Vec<Isometry3<f64>>,
    /// The bounding sphere of every collision shape (`None` where its link is missing).
    pub(super) spheres: Vec<Option<(Point3<f64>, f64)>>,
}

impl Ctx<'_> {
    pub(super) fn eval_step(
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

    pub(super) fn eval_steps(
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
    pub(super) fn eval_segs(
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
    pub(super) fn eval(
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

    pub(super) fn velocity_cost(&self, x: &[f64]) -> f64 {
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
    pub(super) fn closest_contact(&self, evals: &Evals) -> Option<ClosestContact> {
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

    pub(super) fn pose_l1(evals: &[StepEval]) -> f64 {
        evals
            .iter()
            .flat_map(|e| e.err.iter())
            .map(|e| e.abs().sum())
            .sum()
    }

    pub(super) fn violation_sum(&self, evals: &Evals) -> f64 {
        let d = self.options.collision_margin;
        evals.dists().map(|c| (d - c.sd).max(0.0)).sum()
    }

    pub(super) fn max_violation(&self, evals: &Evals) -> f64 {
        let d = self.options.collision_margin;
        evals
            .dists()
            .map(|c| (d - c.sd).max(0.0))
            .fold(0.0, f64::max)
    }

    pub(super) fn merit(&self, x: &[f64], evals: &Evals, rho: f64) -> f64 {
        self.velocity_cost(x)
            + self.options.pose_weight * Self::pose_l1(&evals.steps)
            + rho * self.violation_sum(evals)
    }
}
