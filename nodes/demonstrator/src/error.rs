//! The error type of the demonstrator.

use lfd_robot::pr2::Arm;
use thiserror::Error;

/// Everything that can go wrong while demonstrating: an unreachable pose, a failed
/// trajectory or gripper command, a missed grasp, a backend (simulator or DDS) failure.
/// Messages name the step and the values involved.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum DemonstratorError {
    /// IK found no configuration for a scripted pose (within tolerance, from the previous one).
    #[error("arm {arm}: cannot reach the pose at {position:?} (IK error {position_error:.4} m, {rotation_error:.4} rad)")]
    Unreachable {
        /// 0 = l, 1 = r.
        arm: Arm,
        /// The tool position asked for (m, base_footprint).
        position: [f64; 3],
        /// Remaining IK position error (m).
        position_error: f64,
        /// Remaining IK rotation error (rad).
        rotation_error: f64,
    },
    /// Two consecutive IK solutions of a sampled move are too far apart (the arm would flip).
    #[error("arm {arm}: joint {joint} jumps {jump:.3} rad between samples {sample} and {next} of a move", next = sample + 1)]
    Discontinuous {
        /// 0 = l, 1 = r.
        arm: Arm,
        /// The joint's name.
        joint: String,
        /// Sample index.
        sample: usize,
        /// |Δq| (rad or m).
        jump: f64,
    },
    /// A trajectory goal failed (FollowJointTrajectory error code and message).
    #[error("arm {arm}: trajectory failed with code {code}: {message}")]
    Trajectory {
        /// 0 = l, 1 = r.
        arm: Arm,
        /// control_msgs error code.
        code: i32,
        /// What the controller said.
        message: String,
    },
    /// A close took no rope.
    #[error("gripper {gripper}: the grasp in {step} took no rope node")]
    MissedGrasp {
        /// 0 = l, 1 = r.
        gripper: Arm,
        /// Which step (phase and step index).
        step: String,
    },
    /// The script could not find what it needs in the rope (e.g. the loop's crossing).
    #[error("script: {0}")]
    Script(String),
    /// Something did not finish in time.
    #[error("timed out after {seconds} s: {what}")]
    Timeout {
        /// What was waited for.
        what: String,
        /// The timeout (s).
        seconds: f64,
    },
    /// A bad parameter.
    #[error("parameter {name}: {reason}")]
    BadParameter {
        /// The parameter.
        name: String,
        /// Why.
        reason: String,
    },
    /// A step of a script failed.
    #[error("{script}, phase {phase}, step {step} ({what}): {source}")]
    Step {
        /// The script's name.
        script: String,
        /// Phase index.
        phase: usize,
        /// Step index in the phase.
        step: usize,
        /// The step, briefly.
        what: String,
        /// What went wrong.
        source: Box<DemonstratorError>,
    },
    /// The backend (simulator, robot model, DDS) failed.
    #[error("{0}")]
    Backend(String),
}
