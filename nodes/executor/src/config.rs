//! The executor node's parameters (`config/executor.yaml`) and the settings read from them.

use std::time::Duration;

use lfd_ros::{ParamSpec, ParamValue, Params, RuntimeError};

use lfd_robot::pr2::{names, Arm, RIGHT_LEFT};

use crate::policy::PolicyConfig;
use crate::segment::ArmConfig;
use crate::strand::StrandParams;
use crate::table::PlaceRegion;

/// The executor's parameters (`config/executor.yaml`).
pub fn specs() -> Vec<ParamSpec> {
    let s = |v: &str| ParamValue::String(v.into());
    vec![
        ParamSpec::new(
            "perception_service",
            s("/perception/get_rope_cloud"),
            "lfd_msgs/srv/GetRopeCloud: the current rope cloud (robot base frame)",
        ),
        ParamSpec::new(
            "find_nearest_service",
            s("/demo_library/find_nearest"),
            "lfd_msgs/srv/FindNearestDemo: segments ranked by registration cost",
        ),
        ParamSpec::new(
            "get_demo_service",
            s("/demo_library/get"),
            "lfd_msgs/srv/GetDemo: one stored segment",
        ),
        ParamSpec::new(
            "transfer_service",
            s("/registration/transfer_trajectory"),
            "lfd_msgs/srv/TransferTrajectory: registration + pose warping",
        ),
        ParamSpec::new(
            "plan_service",
            s("/trajopt/plan_follow_trajectory"),
            "lfd_msgs/srv/PlanFollowTrajectory: trajectory optimization",
        ),
        ParamSpec::new(
            "arms",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::name)),
            "arm names (as trajopt and the demonstrations name them)",
        ),
        ParamSpec::new(
            "tool_frames",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::tool_frame)),
            "tool frame of each arm, as recorded with the demonstrations",
        ),
        ParamSpec::new(
            "joint_prefixes",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::prefix)),
            "prefix of each arm's joint names (names containing \"gripper\" excluded)",
        ),
        ParamSpec::new(
            "arm_actions",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::arm_controller)),
            "control_msgs/action/FollowJointTrajectory server of each arm",
        ),
        ParamSpec::new(
            "gripper_actions",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::gripper_controller)),
            "control_msgs/action/GripperCommand server of each arm",
        ),
        ParamSpec::new(
            "step_limit",
            ParamValue::Integer(12),
            "most steps (segments chosen, missed grasps included) per goal when the goal gives 0; after the last step the robot looks once more, and a \"done\" state then ends the goal as succeeded: a knot the last step tied counts",
        )
        .range(1.0, 1000.0),
        ParamSpec::new(
            "transfer_setting",
            s("rope_transfer"),
            "registration preset of the transfer (see msg/RegistrationParams.msg): rope_transfer fits the map along the rope when scene and demonstration each lie as one open curve",
        )
        .one_of(&["rope_transfer", "transfer", "cost"]),
        ParamSpec::new(
            "transfer_rot_reg",
            ParamValue::DoubleArray(vec![0.1, 0.1, 0.1]),
            "penalty on the transfer map's linear part deviating from the identity, per axis (x, y, z), overriding the preset's (rapprentice: 1e-4, 1e-4, 0.1): with those, a straight rope's cloud, which has no extent across the rope, lets the map shear across it; [0, 0, 0] = the preset's",
        )
        .length(3),
        ParamSpec::new(
            "done_max_cost",
            ParamValue::Double(1.1e-4),
            "a segment marked \"done\" is chosen (and ends the task) only while its registration cost (unitless) is at most this; nearer done segments above it are passed over for the next nearest segment (0 = no limit); 1.1e-4 lies above a tied knot's cost against the done state (up to 9.8e-5) and below the untied ropes that looked done (1.25e-4 and up)",
        )
        .range(0.0, 1e9),
        ParamSpec::new(
            "done_after_max_cost",
            ParamValue::Double(1.2e-4),
            "a segment marked \"done\" counts only when the segment executed just before it was chosen at a registration cost (unitless) of at most this; after a step executed on a rope far from its demonstration's start the rope can have the knot's look and no knot (0 = no limit); the threads before tied knots cost up to 1.22e-4 on the tuning seeds, before the false successes 1.25e-4 and up",
        )
        .range(0.0, 1e9),
        ParamSpec::new(
            "resume_margin",
            ParamValue::Double(0.1),
            "with a knot under way (the last segment executed was a standard one past the first), a nearest corrective segment gives way to a standard segment that retries or follows the last one, if that costs at most this fraction more (0 = never): a thread that did not tie leaves the loop and drape laid, and a corrective segment pulls them into a tangle (select::resumes)",
        )
        .range(0.0, 100.0),
        ParamSpec::new(
            "done_crossings",
            ParamValue::Bool(true),
            "a segment marked \"done\" counts only when the scene's rope cloud shows at least as many crossings (clusters of points one strand above the rest) as the segment's look; one that shows fewer is passed over for the next nearest segment: a loop that was never threaded shows fewer crossings than a knot, at a registration cost that can be as low as a tied knot's",
        ),
        ParamSpec::new(
            "crossing_rise",
            ParamValue::Double(0.006),
            "height above the rope's usual top (the median height of its cloud) from which a point lies on an upper strand, for done_crossings (m): about the rope's diameter, less its sag",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "skip_ahead",
            ParamValue::Bool(false),
            "whether a standard segment may be chosen more than one index after the segment executed last; false: it is passed over for the next nearest (a retry, the next step or a step back), since the rope after segment k lacks what segment k + 1 does however near it looks to a later segment's start; \"done\" states and corrective segments have their own rules",
        ),
        ParamSpec::new(
            "recovery_above_cost",
            ParamValue::Double(1.2e-4),
            "when the nearest segment is a standard one that begins its demonstration (segment 0, neither done nor corrective) and costs more than this (unitless), the nearest corrective segment (is_recovery) is chosen instead, if the library holds one: a rope far from where every demonstration begins is laid out first (0 = never)",
        )
        .range(0.0, 1e9),
        ParamSpec::new(
            "gripper_closed_below",
            ParamValue::Double(0.04),
            "a recorded gripper value below this (m) is a closed gripper (rapprentice: 0.04)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "moved_threshold",
            ParamValue::Double(0.02),
            "an arm moves in a mini-segment if one of its joints travels more (rad)",
        )
        .range(0.0, 10.0),
        ParamSpec::new(
            "max_waypoints",
            ParamValue::Integer(40),
            "most demonstration samples per mini-segment given to trajopt (both ends kept)",
        )
        .range(2.0, 10000.0),
        ParamSpec::new(
            "pose_weight",
            ParamValue::Double(0.0),
            "trajopt's mu, the weight of the L1 pose error (0 = the planner's default)",
        )
        .range(0.0, 1e9),
        ParamSpec::new(
            "collision_margin",
            ParamValue::Double(0.0),
            "trajopt's d_safe in metres (0 = the planner's default)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "gripper_closed_position",
            ParamValue::Double(0.0),
            "GripperCommand position for a closed gripper (m)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "grasp_min_opening",
            ParamValue::Double(0.003),
            "a gripper that closed to below this opening (m) holds nothing: the grasp missed, the step lets go and ends, and the segment does not count towards a \"done\" state (0 = never)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "miss_retreat",
            ParamValue::Bool(true),
            "after a missed grasp, the arms that approached go back along their approach, reversed, to where the step looked from: an open gripper left over the rope hides it from the next look, and the same transfer misses again",
        ),
        ParamSpec::new(
            "retry_grasp_snap",
            ParamValue::Double(0.03),
            "when the step after a missed grasp executes the same standard segment, that grasp moves onto the nearest point of the scene's rope cloud within this distance (m), at the demonstrated grasp's height, its approach with it: the same transfer from the same rope would miss again (0 = never; corrective segments snap every grasp already, recovery_grasp_snap)",
        )
        .range(0.0, 0.5),
        ParamSpec::new(
            "off_rope_grasp_snap",
            ParamValue::Double(0.12),
            "each grasp of a standard segment that the transfer put farther than 15 mm (horizontally) from every point of the scene's rope cloud would close on nothing: it moves onto the nearest point within this distance (m), at the demonstrated grasp's height, its approach and carry with it; a rope shaped unlike the demonstration's (a loop laid wider, an end drawn shorter) puts a grasp beside its strand or inside a loop (0 = never)",
        )
        .range(0.0, 0.5),
        ParamSpec::new(
            "max_repeated_misses",
            ParamValue::Integer(2),
            "a segment whose grasp missed on this many steps in a row is passed over at the next step, for the next in the ranking: from a rope it leaves as it found it, the same segment misses again (0 = never)",
        )
        .range(0.0, 1000.0),
        ParamSpec::new(
            "grasp_reach_tolerance",
            ParamValue::Double(0.02),
            "before anything moves in a step, a segment whose planned approach leaves a tool farther than this (m) from the grasp that follows is out of that arm's reach (a rope end across the table) and would close on nothing: it is passed over for the next in the ranking, from the same look (0 = never)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "max_reach_passes",
            ParamValue::Integer(8),
            "at most this many segments are passed over in one step for a grasp out of reach (grasp_reach_tolerance) or a plan refused (pass_over_unplannable); the next one executes as planned, or its planning error ends the goal",
        )
        .range(0.0, 1000.0),
        ParamSpec::new(
            "pass_over_unplannable",
            ParamValue::Bool(true),
            "before anything moves in a step, a segment whose plan the planner refuses (a collision margin it cannot keep on the approach) is passed over for the next in the ranking, from the same look, instead of ending the goal",
        ),
        ParamSpec::new(
            "place_region",
            ParamValue::DoubleArray(vec![0.48, 1.07, -0.57, 0.57]),
            "where the grippers may lay rope down, [x_min, x_max, y_min, y_max] in the segments' frame (m; [] = anywhere): a transferred carry that would release the rope beyond it bends, from its grasp on, to release at the region's nearest point (table::keep_places_in); the default is the simulated PR2's table, 3 cm in from its edges: a drape carried past the table's near edge slid the whole rope to the floor",
        ),
        ParamSpec::new(
            "done_after_step_back",
            ParamValue::Bool(false),
            "whether a \"done\" state counts after the goal went back to an earlier step of a demonstration (a drape after a thread) since it began or since its last corrective segment; off, it is passed over: the earlier step redone on a rope that its later step changed leaves a state no demonstration shows, where the knot's look need not be a knot",
        ),
        ParamSpec::new(
            "grasp_one_strand",
            ParamValue::Bool(true),
            "each grasp of a standard segment takes one strand: where the scene's rope points between the jaws (as wide as demonstrated when they closed) reach farther across than one strand, 8 mm, from the point nearest their centre, the grasp moves onto that point along the closing axis, its approach and carry with it, and the jaws open only grasp_narrow_opening before it: jaws open as wide as demonstrated take the tail's tip or a second strand with the strand meant (strand::one_strand)",
        ),
        ParamSpec::new(
            "grasp_narrow_opening",
            ParamValue::Double(0.02),
            "the jaw opening (m) before a grasp that grasp_one_strand moved, at most as wide as demonstrated",
        )
        .range(0.0, 0.2),
        ParamSpec::new(
            "recovery_places_on_table",
            ParamValue::Bool(true),
            "corrective segments (is_recovery) lay what they carry where the demonstration laid it on the table: between a grasp and its release the transferred poses blend from the warped grasp to the demonstrated place",
        ),
        ParamSpec::new(
            "recovery_grasp_snap",
            ParamValue::Double(0.04),
            "with recovery_places_on_table, each grasp of a corrective segment moves onto the nearest point of the scene's rope cloud within this distance (m), at the demonstrated grasp's height; its approach moves with it (0 = never)",
        )
        .range(0.0, 0.5),
        ParamSpec::new(
            "recovery_grasp_ends",
            ParamValue::Double(0.12),
            "with recovery_places_on_table, each grasp of a corrective segment that took the demonstrated rope within this distance (m, along the rope) of one of its ends takes the scene's rope as far in from the matching end, before recovery_grasp_snap: the ends are the rope's ends as each cloud shows them (lfd_registration::rope::rope_path, which tells an end from a leaf that a crossing leaves), and the pairing of ends is the one that moves the transferred grasps least (rope_end::take_ends); a transferred grasp meant for an end of a bunched rope lands beside it (0 = never)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "recovery_level_grasps",
            ParamValue::Bool(true),
            "with recovery_places_on_table, each grasp of a corrective segment approaches the rope along the demonstrated grasp's approach axis, turned by the least rotation from the transferred one (its approach and carry turn with it): the map's Jacobian tilts a transferred gripper, and a tilted gripper pressed onto the table holds its fingertips above the rope",
        ),
        ParamSpec::new(
            "gripper_max_effort",
            ParamValue::Double(50.0),
            "GripperCommand max_effort when closing (N)",
        )
        .range(0.0, 1e4),
        ParamSpec::new(
            "perception_timeout",
            ParamValue::Double(10.0),
            "seconds to wait for a rope cloud",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "lookup_timeout",
            ParamValue::Double(120.0),
            "seconds to wait for find_nearest (registration against every segment)",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "get_demo_timeout",
            ParamValue::Double(10.0),
            "seconds to wait for a stored segment",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "transfer_timeout",
            ParamValue::Double(30.0),
            "seconds to wait for the trajectory transfer",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "plan_timeout",
            ParamValue::Double(60.0),
            "seconds to wait for one trajopt plan",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "execution_timeout",
            ParamValue::Double(30.0),
            "seconds beyond a trajectory's duration to wait for the arm drivers",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "gripper_timeout",
            ParamValue::Double(10.0),
            "seconds to wait for a gripper command",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "server_timeout",
            ParamValue::Double(10.0),
            "seconds to wait for an action server to be discovered",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "resend_interval",
            ParamValue::Double(3.0),
            "a query without a reply is sent again after this many seconds (DDS discovery is not symmetric)",
        )
        .range(0.05, 3600.0),
        ParamSpec::new(
            "markers_topic",
            s("~/markers"),
            "visualization_msgs/MarkerArray of each step: scene, demo look cloud, demo and transferred tool paths (empty = off)",
        ),
    ]
}

/// The executor's settings, read from its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutorConfig {
    /// The policy's settings (arms, step limit, "done" rule, mini-segments, trajopt, grippers).
    pub policy: PolicyConfig,
    /// Service names.
    pub perception_service: String,
    /// See [`specs`].
    pub find_nearest_service: String,
    /// See [`specs`].
    pub get_demo_service: String,
    /// See [`specs`].
    pub transfer_service: String,
    /// See [`specs`].
    pub plan_service: String,
    /// Registration preset of the transfer.
    pub transfer_setting: String,
    /// The transfer's rot_reg override (all 0: the preset's).
    pub transfer_rot_reg: [f64; 3],
    /// Timeouts.
    pub perception_timeout: Duration,
    /// See [`specs`].
    pub lookup_timeout: Duration,
    /// See [`specs`].
    pub get_demo_timeout: Duration,
    /// See [`specs`].
    pub transfer_timeout: Duration,
    /// See [`specs`].
    pub plan_timeout: Duration,
    /// See [`specs`].
    pub execution_timeout: Duration,
    /// See [`specs`].
    pub gripper_timeout: Duration,
    /// See [`specs`].
    pub server_timeout: Duration,
    /// See [`specs`].
    pub resend_interval: Duration,
    /// Markers topic ("" = off).
    pub markers_topic: String,
}

impl ExecutorConfig {
    /// Reads and checks the parameters.
    ///
    /// # Errors
    /// [`RuntimeError::Parameter`] naming a per-arm list whose length differs from `arms`.
    pub fn from_params(p: &Params) -> std::result::Result<Self, RuntimeError> {
        let names = p.str_array("arms")?;
        let lists = [
            ("tool_frames", p.str_array("tool_frames")?),
            ("joint_prefixes", p.str_array("joint_prefixes")?),
            ("arm_actions", p.str_array("arm_actions")?),
            ("gripper_actions", p.str_array("gripper_actions")?),
        ];
        if names.is_empty() {
            return Err(RuntimeError::Parameter {
                message: "arms must name at least one arm".into(),
            });
        }
        for (what, l) in &lists {
            if l.len() != names.len() {
                return Err(RuntimeError::Parameter {
                    message: format!(
                        "{what} has {} entries but arms has {} ({names:?})",
                        l.len(),
                        names.len()
                    ),
                });
            }
        }
        let mut arms = Vec::with_capacity(names.len());
        for (i, n) in names.iter().enumerate() {
            let arm = n.parse::<Arm>().map_err(|e| RuntimeError::Parameter {
                message: format!("arms[{i}]: {e}"),
            })?;
            if arms.iter().any(|a: &ArmConfig| a.arm == arm) {
                return Err(RuntimeError::Parameter {
                    message: format!("arms names {arm} twice ({names:?})"),
                });
            }
            arms.push(ArmConfig {
                arm,
                tool_frame: lists[0].1[i].clone(),
                joint_prefix: lists[1].1[i].clone(),
                arm_action: lists[2].1[i].clone(),
                gripper_action: lists[3].1[i].clone(),
            });
        }
        let secs = |n: &str| p.f64(n).map(Duration::from_secs_f64);
        Ok(Self {
            policy: PolicyConfig {
                arms,
                step_limit: p.int("step_limit")? as u32,
                done_max_cost: p.f64("done_max_cost")?,
                done_after_max_cost: p.f64("done_after_max_cost")?,
                resume_margin: p.f64("resume_margin")?,
                recovery_above_cost: p.f64("recovery_above_cost")?,
                done_crossings: p.bool("done_crossings")?,
                skip_ahead: p.bool("skip_ahead")?,
                crossing_rise: p.f64("crossing_rise")?,
                closed_below: p.f64("gripper_closed_below")?,
                moved_threshold: p.f64("moved_threshold")?,
                max_waypoints: p.int("max_waypoints")? as usize,
                pose_weight: p.f64("pose_weight")?,
                collision_margin: p.f64("collision_margin")?,
                gripper_closed_position: p.f64("gripper_closed_position")?,
                gripper_max_effort: p.f64("gripper_max_effort")?,
                grasp_min_opening: p.f64("grasp_min_opening")?,
                miss_retreat: p.bool("miss_retreat")?,
                max_repeated_misses: p.int("max_repeated_misses")?.max(0) as u32,
                grasp_reach_tolerance: p.f64("grasp_reach_tolerance")?,
                max_reach_passes: p.int("max_reach_passes")?.max(0) as u32,
                pass_over_unplannable: p.bool("pass_over_unplannable")?,
                retry_grasp_snap: p.f64("retry_grasp_snap")?,
                off_rope_grasp_snap: p.f64("off_rope_grasp_snap")?,
                recovery_places_on_table: p.bool("recovery_places_on_table")?,
                recovery_grasp_snap: p.f64("recovery_grasp_snap")?,
                recovery_grasp_ends: p.f64("recovery_grasp_ends")?,
                recovery_level_grasps: p.bool("recovery_level_grasps")?,
                grasp_one_strand: p.bool("grasp_one_strand")?,
                done_after_step_back: p.bool("done_after_step_back")?,
                place_region: {
                    let v = p.f64_array("place_region")?;
                    match v.as_slice() {
                        [] => None,
                        &[x0, x1, y0, y1]
                            if v.iter().all(|r| r.is_finite()) && x0 < x1 && y0 < y1 =>
                        {
                            Some(PlaceRegion {
                                x: [x0, x1],
                                y: [y0, y1],
                            })
                        }
                        _ => {
                            return Err(RuntimeError::Parameter {
                                message: format!(
                                    "place_region {v:?}: must be [] or [x_min, x_max, y_min, y_max], finite, each min below its max"
                                ),
                            })
                        }
                    }
                },
                strand: StrandParams {
                    narrow_opening: p.f64("grasp_narrow_opening")?,
                    ..StrandParams::default()
                },
            },
            perception_service: p.str("perception_service")?,
            find_nearest_service: p.str("find_nearest_service")?,
            get_demo_service: p.str("get_demo_service")?,
            transfer_service: p.str("transfer_service")?,
            plan_service: p.str("plan_service")?,
            transfer_setting: p.str("transfer_setting")?,
            transfer_rot_reg: {
                let v = p.f64_array("transfer_rot_reg")?;
                match v.as_slice() {
                    &[x, y, z] if v.iter().all(|r| r.is_finite() && *r >= 0.0) => [x, y, z],
                    _ => {
                        return Err(RuntimeError::Parameter {
                            message: format!(
                                "transfer_rot_reg {v:?}: must be 3 finite values >= 0"
                            ),
                        })
                    }
                }
            },
            perception_timeout: secs("perception_timeout")?,
            lookup_timeout: secs("lookup_timeout")?,
            get_demo_timeout: secs("get_demo_timeout")?,
            transfer_timeout: secs("transfer_timeout")?,
            plan_timeout: secs("plan_timeout")?,
            execution_timeout: secs("execution_timeout")?,
            gripper_timeout: secs("gripper_timeout")?,
            server_timeout: secs("server_timeout")?,
            resend_interval: secs("resend_interval")?,
            markers_topic: p.str("markers_topic")?,
        })
    }
}
