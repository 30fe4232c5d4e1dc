//! What a goal remembers between its steps: its own history (the gripper commands it sent,
//! the segment it executed last, the grasps that missed), never the rope's state.

use crate::select::{Candidate, Executed};

/// What a goal remembers between its steps: its own history, not the rope's.
pub(crate) struct History {
    /// Each arm's last gripper command; none before the first.
    pub(crate) grippers: Vec<Option<Jaws>>,
    /// The segment executed last.
    pub(crate) last: Option<Executed>,
    /// The grasp that closed on nothing in the last step.
    pub(crate) missed: Option<Miss>,
    /// The segment whose grasp missed on the last steps, and on how many in a row.
    pub(crate) miss_run: Option<MissRun>,
    /// Whether the goal has gone back to an earlier step of a demonstration since it began or
    /// since its last corrective segment.
    pub(crate) stepped_back: bool,
}

/// A segment whose grasp missed on the last `steps` steps in a row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MissRun {
    pub(crate) demo_id: String,
    pub(crate) segment_index: u32,
    pub(crate) steps: u32,
}

/// A gripper command as the history remembers it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Jaws {
    /// The commanded opening (m).
    pub(crate) position: f64,
    /// Whether it closed the jaws (a grasp), not only narrowed them.
    pub(crate) closed: bool,
}

/// A grasp that closed on nothing.
pub(crate) struct Miss {
    /// Demonstration id of the segment.
    pub(crate) demo_id: String,
    /// Its segment index.
    pub(crate) segment_index: u32,
    /// The tool frame whose gripper closed.
    pub(crate) frame: usize,
    /// The sample at which it closed.
    pub(crate) grasp: usize,
}

impl MissRun {
    /// The run after a miss of `demo_id` segment `segment_index`, the run before being
    /// `previous`: one step longer if it was the same segment's, else a run of one.
    pub(crate) fn after(previous: Option<MissRun>, demo_id: &str, segment_index: u32) -> Self {
        let steps = match previous {
            Some(r) if r.demo_id == demo_id && r.segment_index == segment_index => r.steps + 1,
            _ => 1,
        };
        Self {
            demo_id: demo_id.to_string(),
            segment_index,
            steps,
        }
    }

    /// Whether `c` is this run's segment and has missed on at least `limit` steps (`limit` 0:
    /// never).
    pub(crate) fn rules_out(&self, c: &Candidate, limit: u32) -> bool {
        limit > 0
            && self.steps >= limit
            && self.demo_id == c.demo_id
            && self.segment_index == c.segment_index
    }
}
