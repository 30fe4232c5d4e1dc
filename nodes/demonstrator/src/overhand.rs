//! The overhand knot for the PR2's arms and for a rope wherever it lies: the script's frame is
//! derived from the rope (its chord gives the along-rope axis `u`, `v` = `u` turned −90° about
//! z, away from the robot for a rope running left to right), the rope's nodes are counted
//! from the end that makes `u` point to the robot's left (so the loop is laid away from the
//! robot), and the arm nearest the rope's free end carries it. Every move takes the rope from
//! above and lays it down again; no hand ever goes under a strand.
//!
//! 1. *loop*: one hand pins the rope, the other carries the end round (away from the robot,
//!    low) and across the rope beside the pin, end on top, and lays the tail down beside the
//!    loop's first strand, outside the loop;
//! 2. *drape*: the pinning hand takes the loop's first strand where it passes nearest the
//!    tail's tip, carries it over the tip and lays it down beyond: the tail now passes under
//!    that strand into the loop;
//! 3. *thread*: the end hand takes the tail by its tip and carries it away from the robot over
//!    the loop's far arc: an overhand knot, left loose;
//! 4. with a [`KnotParams::pull`], both hands take the standing part and the end and pull
//!    apart; 5. both let go.

use lfd_robot::pr2::Arm;
use lfd_sim::script::{tool_rotation, PoseSpec, ScriptStep};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::backend::RopeState;
use crate::error::DemonstratorError;
use crate::execute::Script;

/// Height of the held rope axis above the fingertips (m), as in [`lfd_sim::overhand`].
pub const GRIP_DEPTH: f64 = 0.012;

/// Settings of the knot script.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnotParams {
    /// Table top height (m).
    pub table_top: f64,
    /// Node (counted from the standing end) the end hand holds the rope by.
    pub end_node: usize,
    /// Node the pinning hand holds while the loop is laid.
    pub pin_node: usize,
    /// Node of the standing part taken for pulling tight.
    pub pull_node: usize,
    /// How far each hand pulls the knot tight (m); 0 leaves it loose, and the script ends
    /// after threading. A tightened knot is small, and to the registration cost its "done"
    /// state then looks like the other segments' starts: after an 8 cm pull over DDS it cost
    /// 1.70e-4 against 1.12e-4 for the thread's start (`tests/knot.rs`, trial seed 3).
    pub pull: f64,
    /// Scale of the loop's offsets across the rope (1 = the free-gripper script's; the PR2's
    /// reach across the table is shorter than its free grippers').
    pub loop_scale: f64,
    /// How far beyond the loop's far arc the tip is laid (m).
    pub exit_margin: f64,
    /// The end hand takes the end for pulling tight at the node nearest its shoulder among
    /// this many nodes before `end_node`.
    pub pull_end_window: usize,
    /// Direction the end hand pulls in, (across, along) the rope, in units of `pull`.
    pub pull_end: [f64; 2],
    /// Height the end is carried at while the loop is laid (m above the rope on the table).
    /// Low, so that the loop lands where it is laid: at 0.03 an unperturbed replay of the loop
    /// lands within 2.2 mm of the demonstration, at 0.08 within 8.8 mm, and from a start
    /// perturbed by 3 cm 56–90 mm from it against 55–275 mm (`offline_replay`, seeds 1–3).
    pub carry_height: f64,
    /// Jaw opening before the loop's and the thread's grasps (m): a gripper closing takes
    /// every strand between its jaws.
    pub pick_open: f64,
    /// Where the loop's last waypoint lays the end, (across, along) the rope from the pin (m;
    /// the across part scaled by `loop_scale`): beside the loop's first strand, outside it.
    pub tail: [f64; 2],
    /// Drape: the strand is taken at the node nearest the tail's tip among this many after
    /// the crossing (from the third on).
    pub drape_window: usize,
    /// Drape: how high the strand is carried (m).
    pub drape_height: f64,
    /// Drape: how much further from the strand than the tip it is laid (m).
    pub drape_reach: f64,
    /// Drape: jaw opening before the strand's grasp (m): narrow, for the tip lies a few
    /// centimetres away (and at least the executor's `gripper_closed_below`, 0.04, or the
    /// recorded opening reads as a closed gripper).
    pub drape_open: f64,
    /// Thread: the end hand takes the tail this many nodes from its tip.
    pub tip_back: usize,
    /// Thread: how high the tip is carried over the loop (m).
    pub thread_height: f64,
}

/// The PR2's shoulder pan axes (x, y in base_footprint, m): the arm of a hand reaches from
/// there.
pub const SHOULDERS: [[f64; 2]; 2] = [[-0.05, 0.188], [-0.05, -0.188]];

impl Default for KnotParams {
    fn default() -> Self {
        Self {
            table_top: 0.75,
            end_node: 78,
            pin_node: 26,
            pull_node: 12,
            pull: 0.0,
            loop_scale: 0.75,
            exit_margin: 0.03,
            pull_end_window: 8,
            pull_end: [0.0, 1.0],
            carry_height: 0.03,
            pick_open: 0.06,
            tail: [-0.08, 0.10],
            drape_window: 20,
            drape_height: 0.06,
            drape_reach: 0.05,
            drape_open: 0.045,
            tip_back: 2,
            thread_height: 0.05,
        }
    }
}

/// The rope's frame and node order as the script sees them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeFrame {
    /// Along the rope (unit, horizontal), from the standing end to the free end.
    pub u: Vector3<f64>,
    /// `u` turned −90° about z (the side the loop is laid on).
    pub v: Vector3<f64>,
    /// Whether script node k is rope node n − k.
    pub reversed: bool,
    /// Number of nodes.
    pub nodes: usize,
}

impl RopeFrame {
    /// The frame of `nodes` (at least 2): the chord from one end to the other, counted so that
    /// `u` has y ≥ 0.
    pub fn of(nodes: &[Vector3<f64>]) -> Option<Self> {
        let (a, b) = (nodes.first()?, nodes.last()?);
        let mut u = Vector3::new(b.x - a.x, b.y - a.y, 0.0);
        if nodes.len() < 2 || u.norm() < 1e-6 {
            return None;
        }
        u.normalize_mut();
        let reversed = u.y < 0.0;
        if reversed {
            u = -u;
        }
        Some(Self {
            u,
            v: Vector3::new(u.y, -u.x, 0.0),
            reversed,
            nodes: nodes.len(),
        })
    }

    /// The rope node of script node `k`.
    pub fn node(&self, k: usize) -> usize {
        let k = k.min(self.nodes - 1);
        if self.reversed {
            self.nodes - 1 - k
        } else {
            k
        }
    }

    /// The rope's nodes in script order.
    pub fn ordered(&self, nodes: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        let mut v = nodes.to_vec();
        if self.reversed {
            v.reverse();
        }
        v
    }
}

/// The crossing of a loop in the top view: (earlier segment, later segment), the later one
/// as far along the rope as possible, as [`lfd_sim::overhand::find_loop_crossing`].
pub fn find_loop_crossing(x: &[Vector3<f64>]) -> Option<(usize, usize)> {
    let n = x.len().checked_sub(1)?;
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
            let w = (q[0] * r[1] - q[1] * r[0]) / den;
            if (0.0..1.0).contains(&t) && (0.0..1.0).contains(&w) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Pointing down, jaws closing along `jaw`.
pub fn down(jaw: Vector3<f64>) -> UnitQuaternion<f64> {
    tool_rotation(-Vector3::z(), jaw)
}

fn at(p: Vector3<f64>, rot: UnitQuaternion<f64>) -> PoseSpec {
    PoseSpec::Fixed(Isometry3::from_parts(Translation3::from(p), rot))
}

/// Picks rope node `node` from above with gripper `g`, the jaws across the rope: open,
/// approach, descend, close, lift by `lift`.
pub fn pick(g: Arm, node: usize, lift: f64, open: f64) -> Vec<ScriptStep> {
    vec![
        ScriptStep::Open {
            gripper: g,
            opening: open,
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
        ScriptStep::Wait { duration: 0.1 },
        ScriptStep::Move {
            gripper: g,
            to: PoseSpec::Relative(Vector3::new(0.0, 0.0, lift)),
            duration: 0.4,
        },
    ]
}

/// Lowers gripper `g` to just above the table, opens it and moves it up by 12 cm.
pub fn place(g: Arm, table_top: f64, radius: f64, open: f64) -> Vec<ScriptStep> {
    vec![
        ScriptStep::MoveToHeight {
            gripper: g,
            z: table_top + 4.0 * radius,
            duration: 0.5,
        },
        ScriptStep::Open {
            gripper: g,
            opening: open,
        },
        ScriptStep::Wait { duration: 0.2 },
        ScriptStep::Move {
            gripper: g,
            to: PoseSpec::Relative(Vector3::new(0.0, 0.0, 0.12)),
            duration: 0.5,
        },
    ]
}

/// The overhand-knot script (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct OverhandScript {
    /// Settings.
    pub params: KnotParams,
    /// Jaw opening of an open gripper (m).
    pub open: f64,
    phase: usize,
    frame: Option<RopeFrame>,
    arms: (Arm, Arm),
    /// The script ends before this phase.
    end_phase: usize,
}

/// The horizontal part of `a`.
fn flat(a: Vector3<f64>) -> Vector3<f64> {
    Vector3::new(a.x, a.y, 0.0)
}

impl OverhandScript {
    /// The script with `params`.
    pub fn new(params: KnotParams) -> Self {
        Self {
            params,
            open: 0.06,
            phase: 0,
            frame: None,
            arms: (Arm::Left, Arm::Right),
            end_phase: usize::MAX,
        }
    }

    /// The same script ending after its first `phases` phases (1: only the loop).
    pub fn stopping_after(mut self, phases: usize) -> Self {
        self.end_phase = phases;
        self
    }

    /// The script as it goes on from phase `phase` (1: the drape, 2: the thread) with the
    /// rope frame and arms an earlier run of it found (its [`OverhandScript::frame`] and
    /// [`OverhandScript::arms`]): for a knot that was interrupted, e.g. by a corrective move.
    pub fn resumed(params: KnotParams, frame: RopeFrame, arms: (Arm, Arm), phase: usize) -> Self {
        Self {
            params,
            open: 0.06,
            phase,
            frame: Some(frame),
            arms,
            end_phase: usize::MAX,
        }
    }

    /// The rope frame found at the start (after the first phase was computed).
    pub fn frame(&self) -> Option<RopeFrame> {
        self.frame
    }

    /// (pinning arm, end arm).
    pub fn arms(&self) -> (Arm, Arm) {
        self.arms
    }

    /// Loop: the pinning hand holds the rope at `pin_node`, the end hand carries the end
    /// round, across the rope beside the pin (end on top) and lays it down at `tail`.
    fn loop_phase(&self, rope: &RopeState, x: &[Vector3<f64>], f: RopeFrame) -> Vec<ScriptStep> {
        let p = self.params;
        let (pa, ea) = self.arms;
        let (u, v) = (f.u, f.v);
        let zt = p.table_top + rope.radius;
        let c = x[p.pin_node.min(x.len() - 1)];
        let base = Vector3::new(c.x, c.y, zt + p.carry_height - GRIP_DEPTH);
        let mut s = pick(pa, f.node(p.pin_node), 0.0, p.pick_open);
        s.extend(pick(ea, f.node(p.end_node), p.carry_height, p.pick_open));
        let rot = down(v);
        for (a, b) in [
            (0.10, 0.3),
            (0.14, 0.1),
            (0.08, -0.02),
            (0.0, -0.05),
            (p.tail[0], p.tail[1]),
        ] {
            s.push(ScriptStep::Move {
                gripper: ea,
                to: at(base + v * (a * p.loop_scale) + u * b, rot),
                duration: 0.7,
            });
        }
        s.extend(place(ea, p.table_top, rope.radius, self.open));
        s.extend(place(pa, p.table_top, rope.radius, self.open));
        s.push(ScriptStep::Wait { duration: 0.5 });
        s
    }

    /// Drape: the pinning hand takes the loop's first strand where it passes nearest the
    /// tail's tip, carries it over the tip and lays it down `drape_reach` beyond: the tail
    /// then passes under that strand into the loop.
    fn drape_phase(
        &self,
        rope: &RopeState,
        x: &[Vector3<f64>],
        f: RopeFrame,
    ) -> Result<Vec<ScriptStep>, DemonstratorError> {
        let p = self.params;
        let (pa, _) = self.arms;
        let (i, j) = find_loop_crossing(x)
            .ok_or_else(|| DemonstratorError::Script("the loop has no crossing".into()))?;
        let tip = x[x.len() - 1];
        let l = (i + 3..(i + 3 + p.drape_window).min(j))
            .min_by(|a, b| {
                flat(x[*a] - tip)
                    .norm()
                    .total_cmp(&flat(x[*b] - tip).norm())
            })
            .ok_or_else(|| DemonstratorError::Script("the loop is too short to drape".into()))?;
        let d = flat(tip - x[l]);
        if d.norm() < 1e-3 {
            return Err(DemonstratorError::Script(format!(
                "the tail's tip lies on the loop's strand (node {l}): nothing to drape it over"
            )));
        }
        let target = x[l] + d.normalize() * (d.norm() + p.drape_reach);
        let mut s = pick(pa, f.node(l), p.drape_height, p.drape_open);
        s.push(ScriptStep::Move {
            gripper: pa,
            to: PoseSpec::Relative(flat(target - x[l])),
            duration: 1.2,
        });
        s.extend(place(pa, p.table_top, rope.radius, self.open));
        s.push(ScriptStep::Wait { duration: 0.5 });
        Ok(s)
    }

    /// Thread: the end hand takes the tail `tip_back` nodes from its tip and carries it away
    /// from the robot over the loop's far arc, laying it `exit_margin` beyond.
    fn thread_phase(&self, rope: &RopeState, x: &[Vector3<f64>], f: RopeFrame) -> Vec<ScriptStep> {
        let p = self.params;
        let (_, ea) = self.arms;
        let k = x.len() - 1 - p.tip_back.min(x.len() - 1);
        let tip = x[k];
        // The far arc: the farthest rope across from the tip, within 3 cm along the rope of
        // it (the last 12 nodes before the tip, the tail itself, left out).
        let far = x[..k.saturating_sub(12)]
            .iter()
            .filter(|q| (*q - tip).dot(&f.u).abs() < 0.03)
            .map(|q| (q - tip).dot(&f.v))
            .fold(0.0, f64::max);
        let mut s = pick(ea, f.node(k), p.thread_height, p.pick_open);
        s.push(ScriptStep::Move {
            gripper: ea,
            to: PoseSpec::Relative(f.v * (far + p.exit_margin)),
            duration: 1.2,
        });
        s.extend(place(ea, p.table_top, rope.radius, self.open));
        s.push(ScriptStep::Wait { duration: 0.5 });
        s
    }

    /// Pull: both hands take the rope, the standing part at `pull_node` and the end near
    /// `end_node`, and pull apart by `pull`.
    fn pull_phase(&self, x: &[Vector3<f64>], f: RopeFrame) -> Vec<ScriptStep> {
        let p = self.params;
        let (pa, ea) = self.arms;
        let sh = Vector3::new(SHOULDERS[ea][0], SHOULDERS[ea][1], 0.0);
        let reach = |k: usize| {
            let q = x[k.min(x.len() - 1)] - sh;
            q.x.hypot(q.y)
        };
        let end_pick = (p.end_node.saturating_sub(p.pull_end_window)..=p.end_node)
            .min_by(|a, b| reach(*a).total_cmp(&reach(*b)))
            .unwrap_or(p.end_node);
        let mut s = pick(pa, f.node(p.pull_node), 0.03, p.pick_open);
        s.extend(pick(ea, f.node(end_pick), 0.03, p.pick_open));
        let mut to = [PoseSpec::Relative(Vector3::zeros()); 2];
        to[pa] = PoseSpec::Relative(-f.u * p.pull);
        to[ea] = PoseSpec::Relative((f.v * p.pull_end[0] + f.u * p.pull_end[1]) * p.pull);
        s.push(ScriptStep::MoveBoth { to, duration: 2.0 });
        s.push(ScriptStep::Wait { duration: 0.5 });
        s
    }
}

impl Script for OverhandScript {
    fn name(&self) -> &str {
        "overhand knot"
    }

    fn next_phase(
        &mut self,
        rope: &RopeState,
    ) -> Result<Option<Vec<ScriptStep>>, DemonstratorError> {
        let p = self.params;
        if self.phase >= self.end_phase {
            return Ok(None);
        }
        if self.frame.is_none() {
            let f = RopeFrame::of(&rope.nodes)
                .ok_or_else(|| DemonstratorError::Script("the rope's ends coincide".into()))?;
            self.frame = Some(f);
            // The arm on the side of the free end carries it.
            let end = rope.nodes[f.node(p.end_node)];
            let pin = rope.nodes[f.node(p.pin_node)];
            self.arms = if end.y >= pin.y {
                (Arm::Right, Arm::Left)
            } else {
                (Arm::Left, Arm::Right)
            };
        }
        let Some(f) = self.frame else {
            return Err(DemonstratorError::Script("no rope frame".into()));
        };
        let x = f.ordered(&rope.nodes);
        let phase = self.phase;
        self.phase += 1;
        Ok(match phase {
            0 => Some(self.loop_phase(rope, &x, f)),
            1 => Some(self.drape_phase(rope, &x, f)?),
            2 => Some(self.thread_phase(rope, &x, f)),
            3 if p.pull > 0.0 => Some(self.pull_phase(&x, f)),
            4 if p.pull > 0.0 => {
                let (pa, ea) = self.arms;
                let mut s = place(pa, p.table_top, rope.radius, self.open);
                s.extend(place(ea, p.table_top, rope.radius, self.open));
                s.push(ScriptStep::Wait { duration: 1.0 });
                Some(s)
            }
            _ => None,
        })
    }
}
