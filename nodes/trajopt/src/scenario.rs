//! Synthetic PR2 tracking problems (smooth arm sweeps over a table), for the tests, the
//! benchmarks and anyone who wants a known-feasible planning problem.
//!
//! A ground-truth joint trajectory is a smooth sweep around a working posture in front of
//! the robot; its forward kinematics gives the target poses (so they are reachable), and
//! the initial trajectory is the ground truth with a smooth offset (the "demonstration"
//! that the optimizer must correct).

use lfd_robot::nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use lfd_robot::{Obstacle, RobotModel};

use crate::problem::{ArmTask, Problem};
use crate::TrajoptError;

/// The PR2 arm joint names (7) and tool link of `left` or `right`.
///
/// # Errors
/// [`TrajoptError::UnknownArm`] for any other name.
pub fn pr2_arm(arm: &str) -> Result<(Vec<String>, String), TrajoptError> {
    let arm = arm
        .parse::<lfd_robot::pr2::Arm>()
        .map_err(|e| TrajoptError::UnknownArm(e.0))?;
    Ok((arm.joints().to_vec(), arm.tool_frame().to_string()))
}

/// The working posture of a PR2 arm: gripper in front of the robot, pointing down at
/// about table height.
pub fn working_posture(arm: &str) -> [f64; 7] {
    let s = mirror(arm);
    [
        -0.6 * s[0],
        0.4,
        -0.6 * s[2],
        -1.4,
        -0.5 * s[4],
        -1.0,
        0.3 * s[6],
    ]
}

/// The signs that mirror a right-arm configuration onto the left arm (pan and the roll
/// joints change sign).
fn mirror(arm: &str) -> [f64; 7] {
    let s = if arm == "left" { -1.0 } else { 1.0 };
    [s, 1.0, s, 1.0, s, 1.0, s]
}

/// The table of the scenarios: top at z = 0.70, x from 0.45 to 1.25 m, y ±0.7 m.
///
/// # Errors
/// None in practice (fixed numbers); typed for uniformity.
pub fn table() -> Result<Obstacle, TrajoptError> {
    Ok(Obstacle::aabb(
        "table",
        [0.85, 0.0, 0.675],
        [0.8, 1.4, 0.05],
    )?)
}

/// A sweep problem: `steps` steps for each of `arms`, torso at 0.15 m. The left arm's sweep
/// mirrors the right one's, so two arms sweep symmetrically about y = 0 without meeting;
/// an arm not planned rests in its working posture.
///
/// # Arguments
/// * `model` - the PR2.
/// * `arms` - `left` and/or `right`.
/// * `steps` - time steps.
/// * `offset` - size of the smooth error of the initial trajectory (rad).
/// * `obstacles` - the environment.
///
/// # Returns
/// The problem and the ground-truth joint trajectory (same layout as `init`).
///
/// # Errors
/// [`TrajoptError`] for an unknown arm or a model without the PR2 joints.
pub fn sweep(
    model: &RobotModel,
    arms: &[&str],
    steps: usize,
    offset: f64,
    obstacles: Vec<Obstacle>,
) -> Result<(Problem, Vec<Vec<f64>>), TrajoptError> {
    let mut q0 = model.zero_configuration();
    q0[model.joint_index("torso_lift_joint")?] = 0.15;
    let mut tasks = Vec::new();
    let mut truth = vec![Vec::new(); steps];
    let mut init = vec![Vec::new(); steps];
    for arm in ["right", "left"] {
        if let Ok((names, _)) = pr2_arm(arm) {
            for (j, n) in names.iter().enumerate() {
                let v = model.joint_index(n)?;
                q0[v] = model.joints()[v].clamp(working_posture(arm)[j]);
            }
        }
    }
    let mut base = vec![q0.clone(); steps];
    for &arm in arms {
        let (names, tool) = pr2_arm(arm)?;
        let vars = names
            .iter()
            .map(|n| model.joint_index(n))
            .collect::<Result<Vec<_>, _>>()?;
        let posture = working_posture(arm);
        let sign = mirror(arm);
        for t in 0..steps {
            let s = if steps > 1 {
                t as f64 / (steps - 1) as f64
            } else {
                0.0
            };
            let ph = std::f64::consts::PI * s;
            for (j, &v) in vars.iter().enumerate() {
                let amp = [-0.35, 0.25, 0.3, 0.35, 0.5, 0.3, 0.6][j];
                let wave = (ph + j as f64).sin() - (j as f64).sin();
                let val = model.joints()[v].clamp(posture[j] + sign[j] * amp * wave);
                truth[t].push(val);
                let off = offset * (0.7 * ph + 1.3 * j as f64).cos();
                init[t].push(model.joints()[v].clamp(val + off));
                base[t][v] = val;
            }
        }
        let tool_i = model.link_index(&tool)?;
        let targets = (0..steps)
            .map(|t| {
                let poses = model.forward_kinematics(&base[t])?;
                Ok(*poses
                    .get(tool_i)
                    .ok_or_else(|| lfd_robot::RobotError::UnknownLink(tool.clone()))?)
            })
            .collect::<Result<Vec<_>, TrajoptError>>()?;
        tasks.push(ArmTask {
            name: arm.to_string(),
            tool_link: tool_i,
            variables: vars,
            targets,
        });
    }
    Ok((
        Problem {
            arms: tasks,
            base,
            init,
            start: None,
            obstacles,
        },
        truth,
    ))
}

/// Moves every target of arm `arm_index` down by `depth` metres around the middle of the
/// trajectory (a bump of `depth · sin²`), pushing the gripper toward or into the table.
pub fn push_down(problem: &mut Problem, arm_index: usize, depth: f64) {
    if let Some(arm) = problem.arms.get_mut(arm_index) {
        let n = arm.targets.len();
        for (t, p) in arm.targets.iter_mut().enumerate() {
            let s = if n > 1 {
                t as f64 / (n - 1) as f64
            } else {
                0.5
            };
            let dz = depth * (std::f64::consts::PI * s).sin().powi(2);
            *p = Isometry3::from_parts(
                Translation3::from(p.translation.vector - Vector3::new(0.0, 0.0, dz)),
                p.rotation,
            );
        }
    }
}

/// A pose from position and quaternion (x, y, z, w), normalized.
pub fn pose(p: [f64; 3], q: [f64; 4]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(lfd_robot::nalgebra::Quaternion::new(
            q[3], q[0], q[1], q[2],
        )),
    )
}
