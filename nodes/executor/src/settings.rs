//! The policy's settings ([`PolicyConfig`]): what the executor node's parameters set, with
//! the node's defaults.

use crate::segment::ArmConfig;
use crate::strand::StrandParams;
use crate::table::PlaceRegion;

/// The policy's settings (the executor node's parameters of the same names).
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyConfig {
    /// The arms, in the order the demonstrations record them.
    pub arms: Vec<ArmConfig>,
    /// Default step limit.
    pub step_limit: u32,
    /// Highest cost at which a "done" segment counts (0 = any).
    pub done_max_cost: f64,
    /// A "done" segment counts only after a segment chosen at a cost of at most this (0 =
    /// any) ([`crate::select::after_a_distant_step`]).
    pub done_after_max_cost: f64,
    /// With a knot under way, a nearest corrective segment gives way to a standard segment
    /// that retries or follows the last one, if that costs at most this fraction more (0 =
    /// never) ([`crate::select::resumes`]).
    pub resume_margin: f64,
    /// Above this cost the nearest standard segment that begins a demonstration gives way to
    /// the nearest corrective one (0 = never; [`crate::select::choose`]).
    pub recovery_above_cost: f64,
    /// Closed-gripper threshold (m).
    pub closed_below: f64,
    /// Moving-arm threshold (rad).
    pub moved_threshold: f64,
    /// Waypoints per mini-segment.
    pub max_waypoints: usize,
    /// trajopt μ (0 = default).
    pub pose_weight: f64,
    /// trajopt d_safe (0 = default).
    pub collision_margin: f64,
    /// Closed gripper command (m).
    pub gripper_closed_position: f64,
    /// Closing effort (N).
    pub gripper_max_effort: f64,
    /// A gripper that closed to below this opening (m) holds nothing: the grasp missed, and
    /// the step ends there (0 = never).
    pub grasp_min_opening: f64,
    /// After a missed grasp, the arms go back along their approach to where the step looked
    /// from, so that the next look sees the rope uncovered ([`crate::segment::reversed`]).
    pub miss_retreat: bool,
    /// When the step after a missed grasp executes the same standard segment, that grasp
    /// moves onto the nearest scene point within this distance (m; 0 = never)
    /// ([`crate::corrective::snap_grasp_at`]).
    pub retry_grasp_snap: f64,
    /// Each grasp of a standard segment that lies farther than [`crate::corrective::OFF_ROPE`] from
    /// every scene rope point moves onto the nearest within this distance (m; 0 = never)
    /// ([`crate::corrective::snap_off_rope_grasps`]).
    pub off_rope_grasp_snap: f64,
    /// A segment whose grasp missed on this many steps in a row is passed over at the next
    /// step, for the next in the ranking (0 = never): from a rope it leaves as it found it,
    /// the same segment misses again.
    pub max_repeated_misses: u32,
    /// Before anything moves in a step, a segment whose plan leaves a tool farther than this
    /// (m) from the grasp it approaches is out of that arm's reach, and is passed over for the
    /// next in the ranking, from the same look (0 = never) ([`crate::reach::short_grasp`]).
    pub grasp_reach_tolerance: f64,
    /// At most this many segments are passed over in one step for a grasp out of reach or a
    /// plan refused; the next one executes as planned, or its planning error ends the goal.
    pub max_reach_passes: u32,
    /// Before anything moves in a step, a segment whose plan the planner refuses is passed
    /// over for the next in the ranking, from the same look, instead of ending the goal.
    pub pass_over_unplannable: bool,
    /// Whether a standard segment may come more than one index after the segment executed
    /// last ([`crate::select::follows_in_sequence`]).
    pub skip_ahead: bool,
    /// Corrective segments lay what they carry at the demonstrated places on the table
    /// ([`crate::corrective::place_on_table`]).
    pub recovery_places_on_table: bool,
    /// With it, each grasp of a corrective segment moves onto the nearest scene point within
    /// this distance (m; 0 = never) ([`crate::corrective::snap_grasps`]).
    pub recovery_grasp_snap: f64,
    /// With it, each grasp of a corrective segment that took the demonstrated rope within
    /// this distance of an end (m, along the rope; 0 = never) takes the scene's rope as far
    /// in from the matching end ([`crate::rope_end::take_ends`]).
    pub recovery_grasp_ends: f64,
    /// With it, each grasp of a corrective segment approaches along the demonstrated axis
    /// ([`crate::corrective::level_grasps`]).
    pub recovery_level_grasps: bool,
    /// A "done" state counts only when the scene shows at least as many crossings as its look
    /// ([`lfd_cloud::crossings`]).
    pub done_crossings: bool,
    /// Height above the rope's usual top from which a cloud point lies on an upper strand (m)
    /// ([`CrossingParams::rise`](lfd_cloud::crossings::CrossingParams::rise)).
    pub crossing_rise: f64,
    /// Each grasp of a standard segment takes one strand: where the rope between the jaws
    /// reaches farther across than one strand, the grasp moves onto the point nearest their
    /// centre and they open only `strand.narrow_opening` ([`crate::strand::one_strand`]).
    pub grasp_one_strand: bool,
    /// The jaws and sizes of `grasp_one_strand`.
    pub strand: StrandParams,
    /// Whether a "done" state counts after the goal went back to an earlier step of a
    /// demonstration (since its last corrective segment).
    pub done_after_step_back: bool,
    /// Where the grippers may lay rope down (`None`: anywhere); a carry that would release
    /// beyond it is bent to its nearest point ([`crate::table::keep_places_in`]).
    pub place_region: Option<PlaceRegion>,
}

impl Default for PolicyConfig {
    /// The executor node's defaults.
    fn default() -> Self {
        Self {
            arms: ArmConfig::pr2(),
            step_limit: 12,
            done_max_cost: 1.1e-4,
            done_after_max_cost: 1.2e-4,
            resume_margin: 0.1,
            recovery_above_cost: 1.2e-4,
            closed_below: 0.04,
            moved_threshold: 0.02,
            max_waypoints: 40,
            pose_weight: 0.0,
            collision_margin: 0.0,
            gripper_closed_position: 0.0,
            gripper_max_effort: 50.0,
            grasp_min_opening: 0.003,
            miss_retreat: true,
            retry_grasp_snap: 0.03,
            off_rope_grasp_snap: 0.12,
            max_repeated_misses: 2,
            grasp_reach_tolerance: 0.02,
            max_reach_passes: 8,
            pass_over_unplannable: true,
            skip_ahead: false,
            recovery_places_on_table: true,
            recovery_grasp_snap: 0.04,
            recovery_grasp_ends: 0.12,
            recovery_level_grasps: true,
            done_crossings: true,
            crossing_rise: 0.006,
            grasp_one_strand: true,
            strand: StrandParams::default(),
            done_after_step_back: false,
            place_region: Some(PlaceRegion {
                x: [0.48, 1.07],
                y: [-0.57, 0.57],
            }),
        }
    }
}
