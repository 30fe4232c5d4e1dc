//! Recovery from a failure state (paper §5: the dataset had recovery segments): the rope left
//! bunched, displaced, or in a loop without the knot's crossings is laid back into the standard
//! start state ([`crate::scenes::StartLayout`]), where segment 0 of a knot demonstration
//! starts. Each hand takes one end (the right hand the end lying further to the right), then
//! both lift them and carry them to the standard line's ends, pulling the rope straight along
//! the table, then lay them down and let go.

use lfd_robot::pr2::Arm;
use lfd_sim::script::{PoseSpec, ScriptStep};
use nalgebra::{Isometry3, Translation3, Vector3};

use crate::backend::RopeState;
use crate::error::DemonstratorError;
use crate::execute::Script;
use crate::overhand::{down, pick, GRIP_DEPTH, SHOULDERS};
use crate::scenes::StartLayout;

/// How far (m) every node of a rope laid straight may lie from the standard line: a recorded
/// recovery that leaves the rope further off is not kept.
pub const STRAIGHT_WITHIN: f64 = 0.03;

/// The recovery script.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveryScript {
    /// Where the rope goes.
    pub layout: StartLayout,
    /// Nodes from each end the hands take the rope by.
    pub grip_from_end: usize,
    /// Height the ends are carried at above the table (m): high enough to lift most of the
    /// rope off the table, or the part dragged along it comes to rest bowed. From the failure
    /// state of `tests/in_process.rs` perturbed with seeds 1–9 the rope ends 0.4–2.7 cm off
    /// the line at 0.10 and 0.1–1.4 cm at 0.14 (6.8 cm at 0.05 with seed 2).
    pub carry_height: f64,
    /// Slack left between the hands when the rope is laid (m).
    pub slack: f64,
    /// Jaw opening of an open gripper (m).
    pub open: f64,
    /// Each hand takes its end at the node nearest its shoulder among `grip_from_end` ..=
    /// `grip_from_end + search` from the end (0: exactly at `grip_from_end`).
    pub search: usize,
    /// Seconds the rope is left to settle at the end.
    pub settle: f64,
    phase: usize,
}

impl RecoveryScript {
    /// Lays the rope back into `layout`.
    pub fn new(layout: StartLayout) -> Self {
        Self {
            layout,
            grip_from_end: 2,
            carry_height: 0.14,
            slack: 0.0,
            open: 0.06,
            settle: 1.0,
            search: 6,
            phase: 0,
        }
    }
}

impl Script for RecoveryScript {
    fn name(&self) -> &str {
        "recovery"
    }

    fn next_phase(
        &mut self,
        rope: &RopeState,
    ) -> Result<Option<Vec<ScriptStep>>, DemonstratorError> {
        let n = rope.nodes.len();
        if n < 2 * self.grip_from_end + 2 {
            return Err(DemonstratorError::Script(format!(
                "a rope of {n} nodes is too short"
            )));
        }
        let phase = self.phase;
        self.phase += 1;
        if phase > 0 {
            return Ok(None);
        }
        let r = rope.radius;
        // The right hand (1) takes the end further to the right (−y), each hand at the node
        // nearest its shoulder among the `search` + 1 from `grip_from_end` on.
        let (lo, hi) = (self.grip_from_end, n - 1 - self.grip_from_end);
        let right_end_low = rope.nodes[lo].y <= rope.nodes[hi].y;
        let reach = |arm: Arm, k: usize| {
            let q = rope.nodes[k];
            (q.x - SHOULDERS[arm][0]).hypot(q.y - SHOULDERS[arm][1])
        };
        let nearest = |arm: Arm, ks: Vec<usize>| {
            ks.into_iter()
                .min_by(|x, y| reach(arm, *x).total_cmp(&reach(arm, *y)))
                .unwrap_or(lo)
        };
        let low_end: Vec<usize> = (lo..=lo + self.search).collect();
        let high_end: Vec<usize> = (hi - self.search..=hi).collect();
        let (right_node, left_node) = if right_end_low {
            (nearest(Arm::Right, low_end), nearest(Arm::Left, high_end))
        } else {
            (nearest(Arm::Right, high_end), nearest(Arm::Left, low_end))
        };
        let (a, b) = (right_node.min(left_node), right_node.max(left_node));
        let seg = {
            let len: f64 = rope.nodes.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            len / (n - 1) as f64
        };
        // Targets: the grasped nodes' places on the standard line (along +y from its start).
        let [x0, y0] = self.layout.start;
        let along = |k: usize| y0 + seg * k as f64;
        let span = seg * (b - a) as f64 - self.slack;
        let y_right = along(a) + 0.5 * self.slack.min(span);
        let y_left = y_right + span;
        let z = self.layout.table_top + r + self.carry_height - GRIP_DEPTH;
        let rot = down(Vector3::x());
        let pose = |y: f64, z: f64| {
            PoseSpec::Fixed(Isometry3::from_parts(Translation3::new(x0, y, z), rot))
        };
        // Both ends taken while the rope lies as seen, then lifted together: an end lifted
        // first drags the other one away from where the hand goes for it (a robot repeating
        // the move aims where the rope lay when it looked).
        let mut s = pick(Arm::Right, right_node, 0.0, self.open);
        s.extend(pick(Arm::Left, left_node, 0.0, self.open));
        let lift = PoseSpec::Relative(Vector3::new(0.0, 0.0, self.carry_height));
        s.push(ScriptStep::MoveBoth {
            to: [lift, lift],
            duration: 0.5,
        });
        s.push(ScriptStep::MoveBoth {
            to: [pose(y_left, z), pose(y_right, z)],
            duration: 2.5,
        });
        let low = self.layout.table_top + 4.0 * r;
        s.push(ScriptStep::MoveBoth {
            to: [pose(y_left, low), pose(y_right, low)],
            duration: 0.5,
        });
        for g in Arm::BOTH {
            s.push(ScriptStep::Open {
                gripper: g,
                opening: self.open,
            });
        }
        s.push(ScriptStep::Wait { duration: 0.3 });
        s.push(ScriptStep::MoveBoth {
            to: [
                PoseSpec::Relative(Vector3::new(0.0, 0.0, 0.12)),
                PoseSpec::Relative(Vector3::new(0.0, 0.0, 0.12)),
            ],
            duration: 0.5,
        });
        s.push(ScriptStep::Wait {
            duration: self.settle,
        });
        Ok(Some(s))
    }
}
