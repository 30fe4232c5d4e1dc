//! Scripted gripper motions: sequences of moves, closes, opens and waits, run against a
//! [`World`] without the arms. Poses may be given outright or relative to where a rope node is
//! when the step starts, so a script adapts to the rope it finds.
//!
//! [`crate::overhand`] uses these steps to tie an overhand knot.

use lfd_robot::pr2::Arm;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::world::World;

/// Where a move goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PoseSpec {
    /// This tool-frame pose.
    Fixed(Isometry3<f64>),
    /// The tool frame at rope node `node` (as it is when the step starts) plus `offset`
    /// (world frame), with orientation `rotation`.
    AtNode {
        /// Rope node index.
        node: usize,
        /// Offset from the node (m, world frame).
        offset: Vector3<f64>,
        /// Tool orientation.
        rotation: UnitQuaternion<f64>,
    },
    /// The gripper's pose when the step starts, moved by `offset` (world frame).
    Relative(Vector3<f64>),
    /// Pointing down at rope node `node` plus `offset`, the jaws closing across the rope
    /// (perpendicular to its horizontal tangent there), the jaw axis on the side of +x.
    Across {
        /// Rope node index.
        node: usize,
        /// Offset from the node (m, world frame).
        offset: Vector3<f64>,
    },
    /// At the node `back` nodes before the first node (counting from node 0) higher than
    /// `height`, plus `offset`, with orientation `rotation`: where a rope lying on a table
    /// starts to rise.
    BeforeRise {
        /// Height threshold (m).
        height: f64,
        /// Nodes to go back from the first risen node.
        back: usize,
        /// Offset (m, world frame).
        offset: Vector3<f64>,
        /// Tool orientation.
        rotation: UnitQuaternion<f64>,
    },
}

/// One step of a script.
#[derive(Debug, Clone, PartialEq)]
pub enum ScriptStep {
    /// Move gripper `gripper` linearly (translation, and slerp of the orientation) to `to`
    /// over `duration` seconds.
    Move {
        /// Which gripper.
        gripper: Arm,
        /// The goal pose.
        to: PoseSpec,
        /// Seconds.
        duration: f64,
    },
    /// Move both grippers at once.
    MoveBoth {
        /// Goals of l and r.
        to: [PoseSpec; 2],
        /// Seconds.
        duration: f64,
    },
    /// Close a gripper (capturing the rope between its jaws, if any).
    Close {
        /// Which gripper.
        gripper: Arm,
    },
    /// Open a gripper to `opening` metres, releasing the rope.
    Open {
        /// Which gripper.
        gripper: Arm,
        /// Jaw opening (m).
        opening: f64,
    },
    /// Move gripper `gripper` straight up or down to height `z` (tool origin) over
    /// `duration` seconds.
    MoveToHeight {
        /// Which gripper.
        gripper: Arm,
        /// Height (m).
        z: f64,
        /// Seconds.
        duration: f64,
    },
    /// Let the world run for `duration` seconds.
    Wait {
        /// Seconds.
        duration: f64,
    },
}

impl PoseSpec {
    /// The tool-frame pose this spec stands for, against the rope's `nodes` and the gripper's
    /// current `tool` pose (both as they are when the step starts).
    ///
    /// # Arguments
    /// * `nodes` - the rope's nodes, from node 0 (m, world frame).
    /// * `tool` - the gripper's tool-frame pose now ([`PoseSpec::Relative`] moves from it).
    ///
    /// # Returns
    /// The pose; `None` when the spec needs the rope and it has fewer than 2 nodes.
    ///
    /// # Example
    /// ```
    /// use lfd_sim::script::PoseSpec;
    /// use nalgebra::{Isometry3, Vector3};
    ///
    /// // A rope along +y: pointing down at node 1, the jaws closing along ±x.
    /// let nodes: Vec<_> = (0..3).map(|i| Vector3::new(0.6, 0.1 * i as f64, 0.75)).collect();
    /// let spec = PoseSpec::Across { node: 1, offset: Vector3::new(0.0, 0.0, 0.05) };
    /// let p = spec.resolve(&nodes, &Isometry3::identity()).unwrap();
    /// assert!((p.translation.vector - Vector3::new(0.6, 0.1, 0.8)).norm() < 1e-12);
    /// assert!((p.rotation * Vector3::x() + Vector3::z()).norm() < 1e-12); // approach down
    /// assert!((p.rotation * Vector3::y() - Vector3::x()).norm() < 1e-12); // jaws along +x
    /// ```
    pub fn resolve(&self, nodes: &[Vector3<f64>], tool: &Isometry3<f64>) -> Option<Isometry3<f64>> {
        let x = nodes;
        // The rope's last node index, for the specs that need the rope (at least 2 nodes).
        let last = || (x.len() >= 2).then(|| x.len() - 1);
        Some(match self {
            PoseSpec::Fixed(p) => *p,
            PoseSpec::Relative(d) => {
                let mut p = *tool;
                p.translation.vector += d;
                p
            }
            PoseSpec::AtNode {
                node,
                offset,
                rotation,
            } => Isometry3::from_parts(
                Translation3::from(x[(*node).min(last()?)] + offset),
                *rotation,
            ),
            PoseSpec::Across { node, offset } => {
                let last = last()?;
                let i = (*node).min(last);
                let t = x[(i + 1).min(last)] - x[i.saturating_sub(1)];
                let mut jaw = Vector3::new(-t.y, t.x, 0.0);
                if jaw.norm() < 1e-9 {
                    jaw = Vector3::x();
                }
                if jaw.x < 0.0 {
                    jaw = -jaw;
                }
                Isometry3::from_parts(
                    Translation3::from(x[i] + offset),
                    tool_rotation(-Vector3::z(), jaw),
                )
            }
            PoseSpec::BeforeRise {
                height,
                back,
                offset,
                rotation,
            } => {
                let last = last()?;
                let first = x.iter().position(|p| p.z > *height).unwrap_or(last);
                let i = first.saturating_sub(*back);
                Isometry3::from_parts(Translation3::from(x[i] + offset), *rotation)
            }
        })
    }
}

/// `spec` for gripper `g` of `world` (its rope always has at least 5 nodes; a spec that
/// could not be resolved keeps the gripper where it is).
fn resolve(world: &World, g: Arm, spec: &PoseSpec) -> Isometry3<f64> {
    let tool = world.grippers[g].pose;
    spec.resolve(&world.rope.x, &tool).unwrap_or(tool)
}

/// Runs a script, calling `observe` after every control tick of `tick` seconds.
///
/// # Returns
/// The grasp outcomes of the `Close` steps, in order (node lists; empty = nothing held).
pub fn run_script(
    world: &mut World,
    steps: &[ScriptStep],
    tick: f64,
    mut observe: impl FnMut(&World),
) -> Vec<Vec<usize>> {
    let mut grasps = Vec::new();
    let tick = tick.max(world.physics.substep);
    for step in steps {
        match step {
            ScriptStep::Move {
                gripper,
                to,
                duration,
            } => {
                let mut specs: [Option<PoseSpec>; 2] = [None, None];
                specs[*gripper] = Some(*to);
                move_grippers(world, specs, *duration, tick, &mut observe);
            }
            ScriptStep::MoveBoth { to, duration } => {
                move_grippers(
                    world,
                    [Some(to[0]), Some(to[1])],
                    *duration,
                    tick,
                    &mut observe,
                );
            }
            ScriptStep::MoveToHeight {
                gripper,
                z,
                duration,
            } => {
                let mut p = world.grippers[*gripper].pose;
                p.translation.vector.z = *z;
                let mut specs: [Option<PoseSpec>; 2] = [None, None];
                specs[*gripper] = Some(PoseSpec::Fixed(p));
                move_grippers(world, specs, *duration, tick, &mut observe);
            }
            ScriptStep::Close { gripper } => {
                let out = world.close_gripper(*gripper, 0.0, 0.0);
                grasps.push(out.nodes);
            }
            ScriptStep::Open { gripper, opening } => {
                world.open_gripper(*gripper, *opening);
            }
            ScriptStep::Wait { duration } => {
                let n = (duration / tick).round().max(1.0) as usize;
                for _ in 0..n {
                    world.step(tick);
                    observe(world);
                }
            }
        }
    }
    grasps
}

fn move_grippers(
    world: &mut World,
    specs: [Option<PoseSpec>; 2],
    duration: f64,
    tick: f64,
    observe: &mut impl FnMut(&World),
) {
    let starts = Arm::BOTH.map(|g| world.grippers[g].pose);
    let goals: [Option<Isometry3<f64>>; 2] =
        Arm::BOTH.map(|g| specs[g].map(|s| resolve(world, g, &s)));
    let n = (duration / tick).round().max(1.0) as usize;
    for k in 1..=n {
        let t = k as f64 / n as f64;
        // Smooth start and stop (cubic ease).
        let t = t * t * (3.0 - 2.0 * t);
        for g in Arm::BOTH {
            if let Some(goal) = goals[g] {
                let a = starts[g];
                let tr = a.translation.vector.lerp(&goal.translation.vector, t);
                let rot = a.rotation.slerp(&goal.rotation, t);
                world.set_gripper_target(g, Isometry3::from_parts(Translation3::from(tr), rot));
            }
        }
        world.step(tick);
        observe(world);
    }
}

/// A tool orientation from its x (approach) and y (jaw) axes in the world frame.
pub fn tool_rotation(x: Vector3<f64>, y: Vector3<f64>) -> UnitQuaternion<f64> {
    let xn = x.normalize();
    let yn = (y - xn * xn.dot(&y)).normalize();
    let zn = xn.cross(&yn);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[xn, yn, zn],
    )))
}
