//! The data of a trajectory optimization: the arms with their target poses, the initial
//! trajectory, the obstacles and the optimizer options; and its result.

use lfd_robot::nalgebra::Isometry3;
use lfd_robot::Obstacle;

/// How far (rad or m) an initial value may lie outside its joint limits before it is an
/// error; values within this are clamped (encoder readings at a hard stop overshoot a little).
pub const LIMIT_TOLERANCE: f64 = 1e-3;

/// One arm to plan for: its tool link, the configuration variables it moves and one target
/// pose of the tool per time step.
#[derive(Debug, Clone)]
pub struct ArmTask {
    /// The arm's name (`left`, `right`), for messages.
    pub name: String,
    /// The tool link index (e.g. `r_gripper_tool_frame`).
    pub tool_link: usize,
    /// The model's configuration variables this arm moves (e.g. its 7 joints).
    pub variables: Vec<usize>,
    /// The target tool pose at every step, root frame.
    pub targets: Vec<Isometry3<f64>>,
}

/// A trajectory optimization problem (paper §3.2 step 3):
///
/// `min Σ_t ‖θ_{t+1} − θ_t‖² + μ Σ_t ‖err(T̃_t⁻¹ fk(θ_t))‖₁`
/// subject to `sd(θ_t) ≥ d_safe` for every link–obstacle pair and `θ_min ≤ θ ≤ θ_max`.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The arms, each with `steps` targets.
    pub arms: Vec<ArmTask>,
    /// The full configuration at every step; the arm variables are replaced by the
    /// optimized values, the other joints (torso, head, grippers) stay as given.
    pub base: Vec<Vec<f64>>,
    /// The initial values of the optimized variables (the arms' variables concatenated in
    /// arm order) at every step; continuous joints already unwrapped.
    pub init: Vec<Vec<f64>>,
    /// If set, the first step is fixed to these values (same layout as `init`).
    pub start: Option<Vec<f64>>,
    /// The environment.
    pub obstacles: Vec<Obstacle>,
}

impl Problem {
    /// The number of time steps.
    pub fn steps(&self) -> usize {
        self.init.len()
    }

    /// The optimized configuration variables (arm variables concatenated in arm order).
    pub fn variables(&self) -> Vec<usize> {
        self.arms
            .iter()
            .flat_map(|a| a.variables.iter().copied())
            .collect()
    }
}

/// Options of the sequential convex optimization (TrajOpt, Schulman et al. 2013, §III and
/// Algorithm 1; defaults follow TrajOpt's `BasicTrustRegionSQP` where they apply).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoOptions {
    /// μ, the weight of the L1 pose error (position in m, quaternion vector part).
    pub pose_weight: f64,
    /// d_safe, metres.
    pub collision_margin: f64,
    /// Contacts up to `collision_margin + collision_check_distance` enter the linearization.
    pub collision_check_distance: f64,
    /// Interior points checked on the straight joint-space segment between consecutive
    /// steps (at `s = i / (n + 1)`, `i = 1..n`), as a controller interpolating linearly in
    /// joint space passes through them: the closest sub-step of every pair enters the
    /// linearization (through the interpolated Jacobian) and the final report. 0 checks the
    /// waypoints only.
    pub collision_substeps: usize,
    /// Largest joint change (rad) between checked configurations on a segment: a segment
    /// whose largest joint change exceeds `(collision_substeps + 1) ·` this gets more
    /// interior points (at most 100). 0 = always `collision_substeps`.
    pub collision_substep_size: f64,
    /// Also keep d_safe between links of the robot on different branches (one arm against
    /// the other arm or the head; [`lfd_robot::RobotModel::self_collision_pairs`] with 2).
    pub self_collision: bool,
    /// Initial trust-region half width (rad or m per variable).
    pub trust_box_size: f64,
    /// Largest trust-region half width.
    pub max_trust_box_size: f64,
    /// Stop shrinking below this half width.
    pub min_trust_box_size: f64,
    /// Shrink factor after a rejected step.
    pub trust_shrink_ratio: f64,
    /// Expand factor after an accepted step.
    pub trust_expand_ratio: f64,
    /// Accept a step when true improvement / model improvement exceeds this.
    pub improve_ratio_threshold: f64,
    /// Converged when the model improvement is below this.
    pub min_approx_improve: f64,
    /// ... or below this fraction of the objective `Σ‖Δθ‖² + μ Σ‖err‖₁` (the merit without
    /// the penalty term, which dwarfs it while the margin is violated at a large ρ).
    pub min_approx_improve_frac: f64,
    /// Initial penalty coefficient of the collision hinge.
    pub initial_merit_coeff: f64,
    /// Factor the penalty is raised by while the margin is violated.
    pub merit_coeff_increase_ratio: f64,
    /// How often the penalty may be raised.
    pub max_merit_coeff_increases: usize,
    /// The margin counts as met when `d_safe − sd ≤ this` for every pair (metres).
    pub constraint_tolerance: f64,
    /// The most QPs to solve in all.
    pub max_qp_solves: usize,
}

impl Default for ScoOptions {
    fn default() -> Self {
        Self {
            pose_weight: 20.0,
            collision_margin: 0.01,
            collision_check_distance: 0.04,
            collision_substeps: 3,
            collision_substep_size: 0.025,
            self_collision: true,
            trust_box_size: 0.1,
            max_trust_box_size: 1.0,
            min_trust_box_size: 1e-4,
            trust_shrink_ratio: 0.1,
            trust_expand_ratio: 1.5,
            improve_ratio_threshold: 0.25,
            min_approx_improve: 1e-4,
            min_approx_improve_frac: 3e-2,
            initial_merit_coeff: 20.0,
            merit_coeff_increase_ratio: 10.0,
            max_merit_coeff_increases: 5,
            constraint_tolerance: 2e-5,
            max_qp_solves: 100,
        }
    }
}

/// Why the optimizer stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ScoStatus {
    /// Converged with the collision margin met.
    Converged,
    /// Converged, but the margin is still violated after the last penalty increase.
    MarginViolated,
    /// Stopped at `max_qp_solves`.
    IterationLimit,
}

/// The per-arm tracking quality of a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmErrors {
    /// The arm's name.
    pub name: String,
    /// The L1 pose term `Σ_t ‖err_t‖₁`.
    pub l1: f64,
    /// The largest position error over the steps, metres.
    pub max_position_error: f64,
    /// The largest rotation error over the steps, radians.
    pub max_rotation_error: f64,
    /// Position error per step, metres.
    pub position_errors: Vec<f64>,
    /// Rotation error per step, radians.
    pub rotation_errors: Vec<f64>,
}

/// The result of [`crate::sco::optimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScoResult {
    /// The optimized variables at every step (layout of [`Problem::init`]).
    pub theta: Vec<Vec<f64>>,
    /// Tracking errors per arm.
    pub arms: Vec<ArmErrors>,
    /// The smallest signed distance between a moving link and an obstacle over all steps
    /// (any distance) and the interpolated sub-steps between them (where a pair comes
    /// within `d_safe + collision_check_distance`); `+inf` without obstacles.
    pub min_distance: f64,
    /// The smallest signed distance between two robot links of a self-collision pair, where
    /// it is below `d_safe + collision_check_distance` (`+inf` otherwise).
    pub min_self_distance: f64,
    /// The pair that comes closest (obstacle or self-collision, waypoints and sub-steps):
    /// the one that breaks the margin first. `None` when no pair was within range.
    pub closest_contact: Option<ClosestContact>,
    /// `max(0, d_safe − sd)` over all pairs (obstacle and self), steps and sub-steps.
    pub max_violation: f64,
    /// Whether `max_violation ≤ constraint_tolerance`.
    pub margin_met: bool,
    /// The final objective `Σ‖Δθ‖² + μ Σ‖err‖₁` (without the penalty).
    pub cost: f64,
    /// QPs solved.
    pub qp_solves: usize,
    /// The final penalty coefficient.
    pub merit_coeff: f64,
    /// Why it stopped.
    pub status: ScoStatus,
}

/// What a contact is between.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// A link of the robot and an obstacle.
    Obstacle,
    /// Two links of the robot on different branches (arm–arm, arm–head).
    SelfCollision,
}

/// The closest pair of a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosestContact {
    /// Obstacle or self-collision.
    pub kind: ContactKind,
    /// The (moving) link.
    pub link: String,
    /// The obstacle's name, or the other link for a self-collision.
    pub other: String,
    /// The signed distance, metres.
    pub distance: f64,
    /// The step (waypoint) index; with `fraction > 0` the segment from it to the next.
    pub step: usize,
    /// Where on the segment `step → step + 1` (0 = at the waypoint).
    pub fraction: f64,
}
