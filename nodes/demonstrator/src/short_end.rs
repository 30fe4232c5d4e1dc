//! The paper's corrective move (§5, Fig. 4): the knot's loop took too much rope, and the end
//! the hands must work with next is too short (a tail of 8 nodes past the loop's crossing
//! against the standard 14: the drape and thread from there leave no knot). The end hand takes
//! the tail by the node the loop carried it by and draws it out, sliding rope through the
//! crossing, to where the knot script's loop lays the end ([`KnotParams::tail`] from the pin),
//! then lays it down: the standard drape goes on from there.

use lfd_robot::pr2::Arm;
use lfd_sim::script::{PoseSpec, ScriptStep};
use nalgebra::Vector3;

use crate::backend::RopeState;
use crate::error::DemonstratorError;
use crate::execute::Script;
use crate::overhand::{find_loop_crossing, pick, place, KnotParams, RopeFrame};

/// A tail this many nodes long or shorter, from the loop's crossing to the tip, is too short
/// to drape and thread (the standard loop leaves 14).
pub const SHORT_TAIL_NODES: usize = 10;

/// The corrective move for an end too short.
#[derive(Debug, Clone, PartialEq)]
pub struct ShortEndScript {
    /// The knot's rope frame (as the knot script found it at its start).
    pub frame: RopeFrame,
    /// The hand that carries the end.
    pub arm: Arm,
    /// The knot's settings: the end is taken by `end_node` and laid at `tail` from the rope
    /// at `pin_node` (its offset across scaled by `loop_scale`), at `carry_height`.
    pub knot: KnotParams,
    /// How much further than the loop's place the end is drawn, along its way (m). From the
    /// failure state of `tests/in_process.rs` the tail grows from 8 nodes to 11 at 0, 12 at
    /// 0.03, 13 at 0.06 and 14 at 0.10; at none of these does the state after it cost less
    /// against the standard drape's start than against the failure state itself.
    pub overshoot: f64,
    /// Jaw opening (m).
    pub open: f64,
    phase: usize,
}

impl ShortEndScript {
    /// The move for the knot of `knot` in `frame`, carried out by `arm`.
    pub fn new(frame: RopeFrame, arm: Arm, knot: KnotParams) -> Self {
        Self {
            frame,
            arm,
            knot,
            overshoot: 0.0,
            open: 0.06,
            phase: 0,
        }
    }
}

/// The number of nodes from the loop's crossing to the tip of `x` (script order), or `None`
/// when the rope has no crossing.
///
/// # Example
/// ```
/// use lfd_demonstrator::short_end::tail_nodes;
/// use nalgebra::Vector3;
/// let v = |x: f64, y: f64| Vector3::new(x, y, 0.0);
/// // Along x, back over itself at x = 1 (segment 3 crosses segment 0), on for 2 nodes more.
/// let looped = [v(0.0, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(1.0, 1.0), v(1.0, -1.0), v(1.0, -2.0)];
/// assert_eq!(tail_nodes(&looped), Some(2));
/// assert_eq!(tail_nodes(&[v(0.0, 0.0), v(1.0, 0.0), v(2.0, 0.0), v(3.0, 0.0)]), None);
/// ```
pub fn tail_nodes(x: &[Vector3<f64>]) -> Option<usize> {
    find_loop_crossing(x).map(|(_, j)| x.len() - 1 - j)
}

impl Script for ShortEndScript {
    fn name(&self) -> &str {
        "short end"
    }

    fn next_phase(
        &mut self,
        rope: &RopeState,
    ) -> Result<Option<Vec<ScriptStep>>, DemonstratorError> {
        let phase = self.phase;
        self.phase += 1;
        if phase > 0 {
            return Ok(None);
        }
        let p = self.knot;
        let x = self.frame.ordered(&rope.nodes);
        let n = x.len();
        if p.end_node >= n || p.pin_node >= n {
            return Err(DemonstratorError::Script(format!(
                "a rope of {n} nodes has no node {} to take the end by",
                p.end_node.max(p.pin_node)
            )));
        }
        let (u, v) = (self.frame.u, self.frame.v);
        let (end, pin) = (x[p.end_node], x[p.pin_node]);
        let target = pin + v * (p.tail[0] * p.loop_scale) + u * p.tail[1];
        let mut d = Vector3::new(target.x - end.x, target.y - end.y, 0.0);
        if d.norm() > 1e-6 {
            d += d.normalize() * self.overshoot;
        }
        let mut s = pick(
            self.arm,
            self.frame.node(p.end_node),
            p.carry_height,
            self.open,
        );
        s.push(ScriptStep::Move {
            gripper: self.arm,
            to: PoseSpec::Relative(d),
            duration: 1.0,
        });
        s.extend(place(self.arm, p.table_top, rope.radius, self.open));
        s.push(ScriptStep::Wait { duration: 0.5 });
        Ok(Some(s))
    }
}
