//! A two-gripper script that ties an overhand knot in a straight rope lying on the table, the
//! way a person would do it with two fingers on a table:
//!
//! 1. the right gripper takes the end, carries it round and lays it across the rope: a loop
//!    whose crossing has the end on top;
//! 2. the left gripper lifts the loop's strand next to the crossing, making a tunnel; the
//!    right gripper drags the end along the table under it, into the loop, then lifts it over
//!    the loop's far arc and lays it down outside: the end went over, under, over — the
//!    alternating diagram of a trefoil;
//! 3. the left gripper takes the standing part, the right one the end, and they pull apart
//!    (the grasp force cap limits the tension), then both let go.
//!
//! Steps are computed from the rope as it lies after each phase ([`OverhandKnot::next_phase`]),
//! so the script adapts to where the physics put the rope. It was tuned on elastic contacts
//! ([`crate::world::PhysicsParams::inelastic_contacts`] false); its tests run on them.

use lfd_robot::pr2::Arm;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::rope::RopeParams;
use crate::script::{run_script, tool_rotation, PoseSpec, ScriptStep};
use crate::world::{PhysicsParams, World};

/// The rope this script was tuned on: the default rope with EI = 1e-4 N·m² (its tunnel
/// relies on the end springing into the place the next phase expects; on the default, softer
/// rope (3e-5) it ties no knot, as the PR2 demonstrator's drape does not on this one).
pub fn tuned_rope() -> RopeParams {
    RopeParams {
        bending_stiffness: 1e-4,
        ..RopeParams::default()
    }
}

/// The physics this script was tuned on: the default with elastic contacts
/// ([`PhysicsParams::inelastic_contacts`] false). With the default inelastic contacts it ties
/// from its default layout only, and its loop and tunnel alone leave no knot.
pub fn tuned_physics() -> PhysicsParams {
    PhysicsParams {
        inelastic_contacts: false,
        ..PhysicsParams::default()
    }
}

/// Where the script lays the rope out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverhandLayout {
    /// Table top height (m).
    pub table_top: f64,
    /// x of the straight rope (m).
    pub x0: f64,
    /// y of node 0 (m); the rope runs along +y.
    pub y0: f64,
    /// Node the right gripper holds the end by.
    pub end_node: usize,
    /// Node the left gripper pins while the loop is laid (the crossing forms beside it).
    pub pin_node: usize,
}

impl Default for OverhandLayout {
    fn default() -> Self {
        Self {
            table_top: 0.75,
            x0: 0.75,
            y0: -0.55,
            end_node: 78,
            pin_node: 32,
        }
    }
}

impl OverhandLayout {
    /// The straight rope to start from (a polyline for [`crate::rope::Rope::from_polyline`]).
    pub fn straight_rope(&self, length: f64, radius: f64) -> Vec<[f64; 3]> {
        let z = self.table_top + radius;
        vec![[self.x0, self.y0, z], [self.x0, self.y0 + length, z]]
    }
}

/// Pointing down, jaws closing along `jaw`.
fn down(jaw: Vector3<f64>) -> UnitQuaternion<f64> {
    tool_rotation(-Vector3::z(), jaw)
}

/// How far above the fingertips the held rope axis is (m): 0 keeps the fingertip capsules off the
/// table when the rope lies on it.
const GRIP_DEPTH: f64 = 0.012;

fn at(x: f64, y: f64, z: f64, rot: UnitQuaternion<f64>) -> PoseSpec {
    PoseSpec::Fixed(Isometry3::from_parts(Translation3::new(x, y, z), rot))
}

/// Picks node `node` from above, the jaws across the rope: approach, descend, close, lift by
/// `lift`.
fn pick(g: Arm, node: usize, lift: f64) -> Vec<ScriptStep> {
    vec![
        ScriptStep::Open {
            gripper: g,
            opening: 0.06,
        },
        ScriptStep::Move {
            gripper: g,
            to: PoseSpec::Across {
                node,
                offset: Vector3::new(0.0, 0.0, 0.08),
            },
            duration: 0.6,
        },
        ScriptStep::Move {
            gripper: g,
            to: PoseSpec::Across {
                node,
                offset: Vector3::new(0.0, 0.0, -GRIP_DEPTH),
            },
            duration: 0.5,
        },
        ScriptStep::Close { gripper: g },
        ScriptStep::Wait { duration: 0.2 },
        ScriptStep::Move {
            gripper: g,
            to: PoseSpec::Relative(Vector3::new(0.0, 0.0, lift)),
            duration: 0.4,
        },
    ]
}

/// Lowers gripper `g` to just above the table (its fingertips clear of a rope lying there),
/// opens it and moves it up and away.
fn place(g: Arm, table_top: f64, radius: f64) -> Vec<ScriptStep> {
    vec![
        ScriptStep::Wait { duration: 0.01 },
        ScriptStep::Move {
            gripper: g,
            to: PoseSpec::Relative(Vector3::new(0.0, 0.0, 0.0)),
            duration: 0.01,
        },
        ScriptStep::MoveToHeight {
            gripper: g,
            z: table_top + 4.0 * radius,
            duration: 0.5,
        },
        ScriptStep::Open {
            gripper: g,
            opening: 0.06,
        },
        ScriptStep::Wait { duration: 0.2 },
        ScriptStep::Move {
            gripper: g,
            to: PoseSpec::Relative(Vector3::new(0.0, 0.0, 0.12)),
            duration: 0.5,
        },
    ]
}

/// The script's state: which phase comes next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverhandKnot {
    /// Layout.
    pub layout: OverhandLayout,
    phase: usize,
}

/// The crossing of the loop in the top view: (standing-part segment, end-part segment).
pub fn find_loop_crossing(world: &World) -> Option<(usize, usize)> {
    let x = &world.rope.x;
    let n = x.len() - 1;
    let mut best = None;
    for j in (0..n).rev() {
        for i in 0..j.saturating_sub(2) {
            let (a, b, c, d) = (x[i], x[i + 1], x[j], x[j + 1]);
            let r = [b.x - a.x, b.y - a.y];
            let s = [d.x - c.x, d.y - c.y];
            let den = r[0] * s[1] - r[1] * s[0];
            if den.abs() < 1e-15 {
                continue;
            }
            let q = [c.x - a.x, c.y - a.y];
            let t = (q[0] * s[1] - q[1] * s[0]) / den;
            let u = (q[0] * r[1] - q[1] * r[0]) / den;
            if (0.0..1.0).contains(&t) && (0.0..1.0).contains(&u) {
                best = Some((i, j));
                return best;
            }
        }
    }
    best
}

impl OverhandKnot {
    /// The script for a rope laid out by `layout`.
    pub fn new(layout: OverhandLayout) -> Self {
        Self { layout, phase: 0 }
    }

    /// The steps of the next phase, computed from the world as it is now; `None` when done.
    pub fn next_phase(&mut self, world: &World) -> Option<Vec<ScriptStep>> {
        let lay = self.layout;
        let r = world.rope.params.radius;
        let zt = lay.table_top + r;
        let phase = self.phase;
        self.phase += 1;
        match phase {
            0 => {
                // The loop: pin the rope at the future crossing, carry the end round to +x
                // and back across the rope just beside the pin.
                let x0 = lay.x0;
                let pin = lay.pin_node.min(world.rope.x.len() - 1);
                let yc = world.rope.x[pin].y;
                let mut s = pick(Arm::Left, pin, 0.0);
                let rot = down(Vector3::x());
                s.extend(pick(Arm::Right, lay.end_node, 0.08));
                for (x, y) in [
                    (x0 + 0.10, yc + 0.3),
                    (x0 + 0.14, yc + 0.1),
                    (x0 + 0.08, yc - 0.02),
                    (x0, yc - 0.05),
                    (x0 - 0.08, yc - 0.06),
                    (x0 - 0.14, yc - 0.07),
                ] {
                    s.push(ScriptStep::Move {
                        gripper: Arm::Right,
                        to: at(x, y, zt + 0.08 - GRIP_DEPTH, rot),
                        duration: 0.7,
                    });
                }
                s.extend(place(Arm::Right, lay.table_top, r));
                s.extend(place(Arm::Left, lay.table_top, r));
                s.push(ScriptStep::Wait { duration: 0.5 });
                Some(s)
            }
            1 => {
                // The tunnel: lift the loop's strand beside the crossing; drag the end under it.
                let (i, _j) = find_loop_crossing(world)?;
                let lift_node = (i + 4).min(world.rope.x.len() - 1);
                let xs = world.rope.x[lift_node];
                let mut s = pick(Arm::Right, lay.end_node, 0.0);
                s.extend(pick(Arm::Left, lift_node, 0.12));
                // The far side of the loop along the tunnel line.
                let (i, j) = find_loop_crossing(world)?;
                let x_far = world.rope.x[i..=j + 1]
                    .iter()
                    .filter(|p| (p.y - xs.y).abs() < 0.03)
                    .map(|p| p.x)
                    .fold(xs.x, f64::max);
                let rot = down(Vector3::y());
                let y = xs.y;
                let low = zt - GRIP_DEPTH;
                let high = zt + 0.05 - GRIP_DEPTH;
                s.extend([
                    ScriptStep::Move {
                        gripper: Arm::Right,
                        to: at(xs.x - 0.08, y, low + 0.02, rot),
                        duration: 0.8,
                    },
                    ScriptStep::MoveToHeight {
                        gripper: Arm::Right,
                        z: low,
                        duration: 0.3,
                    },
                    ScriptStep::Move {
                        gripper: Arm::Right,
                        to: at(xs.x + 0.03, y, low, rot),
                        duration: 1.0,
                    },
                ]);
                // Lay the strand back down over the end, then lift the end over the loop's
                // far arc and put it down outside.
                s.extend(place(Arm::Left, lay.table_top, r));
                s.extend([
                    ScriptStep::MoveToHeight {
                        gripper: Arm::Right,
                        z: high,
                        duration: 0.4,
                    },
                    ScriptStep::Move {
                        gripper: Arm::Right,
                        to: at(x_far.max(xs.x + 0.04) + 0.05, y, high, rot),
                        duration: 0.8,
                    },
                ]);
                s.extend(place(Arm::Right, lay.table_top, r));
                s.push(ScriptStep::Wait { duration: 0.5 });
                Some(s)
            }
            2 => {
                // Pull tight: standing part and end, apart.
                let mut s = pick(Arm::Left, 20, 0.03);
                s.extend(pick(Arm::Right, lay.end_node, 0.03));
                s.push(ScriptStep::MoveBoth {
                    to: [
                        PoseSpec::Relative(Vector3::new(0.0, -0.15, 0.0)),
                        PoseSpec::Relative(Vector3::new(0.15, 0.1, 0.0)),
                    ],
                    duration: 2.0,
                });
                s.push(ScriptStep::Wait { duration: 0.5 });
                Some(s)
            }
            3 => {
                let mut s = place(Arm::Left, lay.table_top, r);
                s.extend(place(Arm::Right, lay.table_top, r));
                s.push(ScriptStep::Wait { duration: 1.0 });
                Some(s)
            }
            _ => None,
        }
    }

    /// Runs every phase, calling `observe` after every control tick.
    ///
    /// # Returns
    /// The grasp outcomes of all closes, in order.
    pub fn run(
        &mut self,
        world: &mut World,
        tick: f64,
        mut observe: impl FnMut(&World, usize),
    ) -> Vec<Vec<usize>> {
        let mut grasps = Vec::new();
        while let Some(steps) = self.next_phase(world) {
            let phase = self.phase - 1;
            grasps.extend(run_script(world, &steps, tick, |w| observe(w, phase)));
        }
        grasps
    }
}
