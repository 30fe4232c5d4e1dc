//! The policy's robot in one process, without DDS: the simulator, perception, registration,
//! the nearest-segment ranking and trajopt called as libraries, each through the same request
//! handling as its node. `offline_replay` and in-process trials run the executor's
//! [`lfd_executor::Policy`] on it, so the step logic is the node's.
//!
//! ```no_run
//! use lfd_executor::{Policy, PolicyConfig};
//! use lfd_trial::in_process::InProcessRobot;
//! # fn f(robot: InProcessRobot) {
//! let config = PolicyConfig::default();
//! let (outcome, feedback) = robot.run(&config, "overhand_knot", 0);
//! # }
//! ```

use std::cell::RefCell;

use lfd_demonstrator::backend::ArmTrajectory;
use lfd_demonstrator::traced::TracedDemo;
use lfd_demonstrator::{RobotBackend, SimBackend};
use lfd_executor::policy::{
    CallError, CallResult, Failure, GripperGoal, Look, Outcome, Plan, Robot, Segment,
};
use lfd_executor::segment::{arm_trajectory, transfer_request};
use lfd_executor::select::Candidate;
use lfd_executor::{ArmConfig, DemoMotion, Policy, PolicyConfig};
use lfd_msgs::geometry_msgs::Pose;
use lfd_msgs::lfd::{
    ExecuteTaskFeedback, ExecuteTaskGoal, FindNearestDemoRequest, GetDemoRequest,
    PlanFollowTrajectoryRequest,
};
use lfd_msgs::point_cloud2::{self, EncodeOptions};
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::Header;
use lfd_msgs::trajectory_msgs::JointTrajectory;
use lfd_perception::PerceptionParams;
use lfd_registration::{registration_cost, RpmParams};
use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use lfd_sim::robot::{JointTrajectory as SimTrajectory, TrajectoryPoint};
use lfd_sim::sim::Sim;
use lfd_sim::world::World;
use lfd_trajopt::node::Planner;

/// The frame of clouds and tool poses (the robot's base).
pub const BASE_FRAME: &str = "base_footprint";

/// How the robot looks at the rope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LookMode {
    /// The simulated camera's frame through perception, as the nodes do.
    #[default]
    Camera,
    /// The rope's nodes themselves (what a perfect perception would give).
    RopeNodes,
}

/// How tool poses are moved onto the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TransferMode {
    /// TPS-RPM registration of the segment's look onto the scene (the registration node's
    /// `TransferTrajectory`).
    #[default]
    Registration,
    /// As demonstrated (no transfer).
    AsDemonstrated,
}

/// Where joint trajectories come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlanMode {
    /// trajopt (the trajopt node's `PlanFollowTrajectory`).
    #[default]
    Trajopt,
    /// The demonstration's joints at the waypoints (trajopt's initialization).
    Demonstrated,
}

/// One stored segment of an in-process library.
#[derive(Debug, Clone)]
pub struct LibrarySegment {
    /// Whether it is a "done" state.
    pub is_done: bool,
    /// The segment.
    pub segment: Segment,
    /// Its look cloud's points (for the ranking).
    pub look_points: Vec<[f64; 3]>,
    /// The look's shape, for the ranking's shape gate.
    pub shape: lfd_registration::rope::RopeShape,
}

/// Where an in-process robot's segments come from.
pub enum InProcessLibrary {
    /// Segments held in memory (a traced demonstration), ranked by [`RpmParams::cost`]
    /// against each look.
    Traced(Vec<LibrarySegment>),
    /// A demo library file, ranked and read through the demo library node's own request
    /// handling (`FindNearestDemo`, `GetDemo`), as the executor gets them over DDS.
    Store(Box<StoreLibrary>),
}

/// A demo library file opened for an in-process robot.
pub struct StoreLibrary {
    library: lfd_demo_library::node::MaybeLibrary,
    index: RefCell<lfd_demo_library::nearest::NearestIndex>,
    /// The node's `prefilter` (`config/demo_library.yaml`: 1000).
    pub prefilter: usize,
}

impl StoreLibrary {
    /// Opens the library file `path` (it must exist).
    ///
    /// # Errors
    /// The file is missing or not a demo library.
    pub fn open(path: &std::path::Path) -> Result<Self, String> {
        let library = lfd_demo_library::Library::open_existing(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Self {
            library: Ok(library),
            index: RefCell::new(lfd_demo_library::nearest::NearestIndex::new(
                RpmParams::cost(),
            )),
            prefilter: 1000,
        })
    }

    /// Segments in the library.
    ///
    /// # Errors
    /// The library cannot be read.
    pub fn segments(&self) -> Result<usize, String> {
        match &self.library {
            Ok(l) => l.list(None).map(|v| v.len()).map_err(|e| e.to_string()),
            Err(e) => Err(e.clone()),
        }
    }
}

/// The policy's robot over an in-process simulator (see the module doc).
pub struct InProcessRobot {
    /// The simulated robot and rope.
    pub backend: RefCell<SimBackend>,
    /// The stored segments.
    pub library: InProcessLibrary,
    /// trajopt, as the simulated launches configure it.
    pub planner: Planner,
    /// Perception's filters.
    pub perception: PerceptionParams,
    /// The transfer's registration preset and rot_reg (the executor's `transfer_setting` and
    /// `transfer_rot_reg`).
    pub transfer_setting: (String, [f64; 3]),
    /// How the robot looks.
    pub look_mode: LookMode,
    /// How poses are transferred.
    pub transfer_mode: TransferMode,
    /// How arms are planned.
    pub plan_mode: PlanMode,
    /// The executor's `gripper_closed_below` (m), for [`ShownStep::closes_f`].
    pub closed_below: f64,
    /// When `Some`, the world after every executed mini-segment.
    pub frames: RefCell<Option<Vec<World>>>,
    /// When `Some`, what each step saw and aimed at (the policy's `show`), for pictures.
    pub shown: RefCell<Option<Vec<ShownStep>>>,
}

/// What one step saw and where it aimed, as the policy hands it to [`Robot::show`]: the
/// scene, the chosen segment's look, and each tool's demonstrated and transferred path with
/// the points where its gripper closes.
#[derive(Debug, Clone, PartialEq)]
pub struct ShownStep {
    /// The chosen segment (`demo_id/segment_index`).
    pub segment: String,
    /// The scene cloud (base frame).
    pub scene_n: Vec<[f64; 3]>,
    /// The segment's look cloud.
    pub look_m: Vec<[f64; 3]>,
    /// The simulator's rope nodes when the step looked (for the picture only: the policy
    /// never sees them).
    pub rope_n: Vec<[f64; 3]>,
    /// Per tool frame: the demonstrated tool positions.
    pub demo_ft: Vec<Vec<[f64; 3]>>,
    /// Per tool frame: the transferred tool positions.
    pub transferred_ft: Vec<Vec<[f64; 3]>>,
    /// Per tool frame: the sample indices where its gripper closes (goes below
    /// `closed_below`).
    pub closes_f: Vec<Vec<usize>>,
}

impl ShownStep {
    /// The step of `segment`, transferred to `transferred` in `scene`; a gripper counts as
    /// closing where its recorded value drops below `closed_below` (m).
    ///
    /// # Example
    /// ```
    /// # use lfd_trial::in_process::ShownStep;
    /// assert_eq!(ShownStep::closing(&[0.08, 0.08, 0.01, 0.01, 0.08, 0.0], 0.04), vec![2, 5]);
    /// ```
    pub fn closing(openings_t: &[f64], closed_below: f64) -> Vec<usize> {
        (0..openings_t.len())
            .filter(|&t| {
                openings_t[t] < closed_below && (t == 0 || openings_t[t - 1] >= closed_below)
            })
            .collect()
    }

    fn new(
        scene: &PointCloud2,
        segment: &Segment,
        transferred: &[Vec<Pose>],
        closed_below: f64,
        rope_n: Vec<[f64; 3]>,
    ) -> Self {
        let m = &segment.motion;
        let positions = |poses: &[Pose]| -> Vec<[f64; 3]> {
            poses
                .iter()
                .map(|p| [p.position.x, p.position.y, p.position.z])
                .collect()
        };
        Self {
            segment: format!(
                "{}/{}{}",
                m.demo_id,
                m.segment_index,
                if segment.is_recovery {
                    " corrective"
                } else {
                    ""
                }
            ),
            scene_n: points_of(scene).unwrap_or_default(),
            look_m: points_of(&segment.look).unwrap_or_default(),
            rope_n,
            demo_ft: m.tool_poses_ft.iter().map(|p| positions(p)).collect(),
            transferred_ft: transferred.iter().map(|p| positions(p)).collect(),
            closes_f: (0..m.tool_frames.len())
                .map(|f| {
                    let o: Vec<f64> = m
                        .grippers_tf
                        .iter()
                        .map(|row| row.get(f).copied().unwrap_or(f64::INFINITY))
                        .collect();
                    Self::closing(&o, closed_below)
                })
                .collect(),
        }
    }
}

/// trajopt as the simulated launches run it (`config/trajopt.yaml` with `self_collision`
/// off, the table of the simulator), with μ `pose_weight`.
///
/// # Errors
/// The model lacks the PR2's arm links.
pub fn sim_planner(model: &RobotModel, pose_weight: f64) -> Result<Planner, String> {
    let obstacles = lfd_trajopt::node::obstacles_from_params(
        &[0.775, 0.0, 0.675],
        &[0.65, 1.2, 0.05],
        &[],
        &[],
    )
    .map_err(|e| e.to_string())?;
    let options = lfd_trajopt::ScoOptions {
        pose_weight,
        collision_margin: 0.01,
        collision_check_distance: 0.04,
        self_collision: false,
        max_qp_solves: 100,
        ..lfd_trajopt::ScoOptions::default()
    };
    let mut planner = Planner::new(
        model.clone(),
        lfd_robot::pr2::ARM_BASE_LINK,
        Arm::Right.tool_frame(),
        Arm::Left.tool_frame(),
        obstacles,
        options,
    )
    .map_err(|e| e.to_string())?;
    planner.resample_max_step = 0.03;
    planner.min_clearance = 0.005;
    Ok(planner)
}

/// The rope cloud of `sim` as `look_mode` sees it, in [`BASE_FRAME`], with perception's reply
/// message on failure.
///
/// # Errors
/// Perception found no rope (its message).
pub fn look_at(
    sim: &Sim,
    look_mode: LookMode,
    perception: &PerceptionParams,
) -> Result<Look, String> {
    match look_mode {
        LookMode::Camera => {
            let mut sim = sim.clone();
            let frame = sim.render();
            let msg = lfd_sim::node::cloud_message(
                &frame,
                "head_mount_kinect_rgb_optical_frame",
                lfd_sim::node::sim_time(sim.time()),
            );
            let r = lfd_perception::node::process_frame(
                &msg,
                Ok(sim.camera_pose()),
                BASE_FRAME,
                perception,
            )
            .response();
            if r.success {
                Ok(Look {
                    cloud: r.cloud,
                    num_points: r.num_points,
                })
            } else {
                Err(r.message)
            }
        }
        LookMode::RopeNodes => {
            let points: Vec<[f64; 3]> = sim.world.rope.x.iter().map(|p| [p.x, p.y, p.z]).collect();
            let header = Header {
                frame_id: BASE_FRAME.into(),
                ..Default::default()
            };
            let cloud = point_cloud2::encode(header, &points, None, EncodeOptions::default())
                .map_err(|e| e.to_string())?;
            Ok(Look {
                cloud,
                num_points: points.len() as u32,
            })
        }
    }
}

fn points_of(cloud: &PointCloud2) -> Result<Vec<[f64; 3]>, String> {
    point_cloud2::decode(cloud)
        .map(|d| d.points)
        .map_err(|e| e.to_string())
}

/// Segment `s` of a traced demonstration as the demo library would hand it out, sampled at
/// `rate` Hz, with the tool poses of `arms` computed from the recorded joints.
///
/// # Errors
/// A segment with no samples, or a tool frame the model lacks.
pub fn traced_motion(
    demo: &TracedDemo,
    model: &RobotModel,
    s: usize,
    rate: f64,
    arms: &[ArmConfig],
) -> Result<DemoMotion, String> {
    let ks = demo.sampled(s, rate);
    if ks.is_empty() {
        return Err(format!("segment {s} has no samples"));
    }
    let t0 = demo.trace[ks[0]].time;
    let mut tool_poses_ft = Vec::new();
    for a in arms {
        let mut poses = Vec::new();
        for &k in &ks {
            let p = model
                .link_pose(&demo.trace[k].q, &a.tool_frame)
                .map_err(|e| format!("{}: {e}", a.tool_frame))?;
            poses.push(lfd_ros::convert::iso_to_pose(&p));
        }
        tool_poses_ft.push(poses);
    }
    Ok(DemoMotion {
        demo_id: "traced".into(),
        segment_index: s as u32,
        frame_id: BASE_FRAME.into(),
        joint_names: model.joints().iter().map(|j| j.name.clone()).collect(),
        positions_tj: ks.iter().map(|&k| demo.trace[k].q.clone()).collect(),
        times_t: ks.iter().map(|&k| demo.trace[k].time - t0).collect(),
        tool_frames: arms.iter().map(|a| a.tool_frame.clone()).collect(),
        tool_poses_ft,
        grippers_tf: ks
            .iter()
            .map(|&k| arms.iter().map(|a| demo.trace[k].openings[a.arm]).collect())
            .collect(),
    })
}

impl InProcessRobot {
    /// The library of a traced demonstration: every segment, the last one (where both arms
    /// rest after the knot) marked "done" as the demo library marks a recording's last
    /// segment, each with its look taken in a copy of `scene` (the replay's simulator, arms
    /// parked) holding the demonstrated rope.
    ///
    /// # Errors
    /// A look found no rope, or a tool frame the model lacks.
    pub fn library_from_traced(
        demo: &TracedDemo,
        model: &RobotModel,
        scene: &Sim,
        rate: f64,
        arms: &[ArmConfig],
        look_mode: LookMode,
        perception: &PerceptionParams,
    ) -> Result<Vec<LibrarySegment>, String> {
        let segments = demo.segments();
        (0..segments)
            .map(|s| {
                let mut sim = scene.clone();
                sim.world.rope.x = demo.ropes[s].clone();
                let look = look_at(&sim, look_mode, perception)
                    .map_err(|e| format!("the look of segment {s}: {e}"))?;
                let mut motion = traced_motion(demo, model, s, rate, arms)?;
                motion.segment_index = s as u32;
                let look_points = points_of(&look.cloud)?;
                Ok(LibrarySegment {
                    is_done: s + 1 == segments,
                    shape: lfd_registration::rope::rope_shape(&look_points),
                    look_points,
                    segment: Segment {
                        motion,
                        look: look.cloud,
                        is_recovery: false,
                    },
                })
            })
            .collect()
    }

    /// Runs one goal of task `task` (`step_limit` 0: the config's) to its end.
    ///
    /// # Returns
    /// How it ended and every feedback message, in order.
    pub fn run(
        &self,
        config: &PolicyConfig,
        task: &str,
        step_limit: u32,
    ) -> (Result<Outcome, Failure>, Vec<ExecuteTaskFeedback>) {
        let (_cancel_tx, cancel_rx) = tokio::sync::watch::channel(false);
        let (fb_tx, mut fb_rx) = tokio::sync::mpsc::unbounded_channel();
        let goal = ExecuteTaskGoal {
            task: task.into(),
            step_limit,
        };
        let policy = Policy::new(self, config);
        let r = futures::executor::block_on(policy.run_goal(&goal, cancel_rx, fb_tx));
        let mut feedback = Vec::new();
        while let Ok(f) = fb_rx.try_recv() {
            feedback.push(f);
        }
        (r, feedback)
    }

    fn keep_frame(&self) {
        if let Some(frames) = self.frames.borrow_mut().as_mut() {
            frames.push(self.backend.borrow().sim.world.clone());
        }
    }
}

fn refused<E: std::fmt::Display>(e: E) -> CallError {
    CallError::Refused(e.to_string())
}

impl Robot for InProcessRobot {
    async fn look(&self) -> CallResult<Look> {
        look_at(&self.backend.borrow().sim, self.look_mode, &self.perception)
            .map_err(CallError::Refused)
    }

    async fn nearest(&self, scene: &PointCloud2, task: &str) -> CallResult<Vec<Candidate>> {
        let library = match &self.library {
            InProcessLibrary::Traced(l) => l,
            InProcessLibrary::Store(s) => {
                let req = FindNearestDemoRequest {
                    scene: scene.clone(),
                    top_k: 0,
                    task: task.to_string(),
                };
                let r = lfd_demo_library::node::handle_find(
                    &s.library,
                    &mut s.index.borrow_mut(),
                    &req,
                    s.prefilter,
                );
                if !r.success {
                    return Err(CallError::Refused(r.message));
                }
                return Ok(Candidate::from_response(&r));
            }
        };
        let scene = points_of(scene).map_err(CallError::Refused)?;
        let scene_shape = lfd_registration::rope::rope_shape(&scene);
        let mut ranked = Vec::new();
        for (k, s) in library.iter().enumerate() {
            let c =
                registration_cost(&s.look_points, &scene, &RpmParams::cost()).map_err(refused)?;
            // The demo library's shape gate (`NearestIndex::shape_gate`).
            let off = lfd_registration::rope::shapes_disagree(s.shape, scene_shape);
            ranked.push((
                (off, c.total),
                Candidate {
                    demo_id: s.segment.motion.demo_id.clone(),
                    segment_index: k as u32,
                    cost: c.total,
                    is_done: s.is_done,
                    is_recovery: s.segment.is_recovery,
                },
            ));
        }
        ranked.sort_by(|a, b| {
            a.0 .0
                .cmp(&b.0 .0)
                .then(a.0 .1.total_cmp(&b.0 .1))
                .then(a.1.segment_index.cmp(&b.1.segment_index))
        });
        Ok(ranked.into_iter().map(|(_, c)| c).collect())
    }

    async fn segment(&self, demo_id: &str, segment_index: u32) -> CallResult<Segment> {
        match &self.library {
            InProcessLibrary::Traced(l) => l
                .get(segment_index as usize)
                .map(|s| s.segment.clone())
                .ok_or_else(|| CallError::Refused("no such segment".into())),
            InProcessLibrary::Store(s) => {
                let req = GetDemoRequest {
                    demo_id: demo_id.to_string(),
                    segment_index,
                };
                let r = lfd_demo_library::node::handle_get(&s.library, &req, BASE_FRAME);
                if !r.success {
                    return Err(CallError::Refused(r.message));
                }
                let motion = DemoMotion::from_response(&r).map_err(CallError::Error)?;
                Ok(Segment {
                    motion,
                    is_recovery: r.segment.is_recovery,
                    look: r.look_cloud,
                })
            }
        }
    }

    async fn transfer(&self, segment: &Segment, scene: &PointCloud2) -> CallResult<Vec<Vec<Pose>>> {
        if self.transfer_mode == TransferMode::AsDemonstrated {
            return Ok(segment.motion.tool_poses_ft.clone());
        }
        let (setting, rot_reg) = &self.transfer_setting;
        let req = transfer_request(&segment.motion, &segment.look, scene, setting, *rot_reg);
        let (resp, _) = lfd_registration::node::handle_transfer(
            &req,
            &lfd_registration::node::Limits::default(),
        );
        if !resp.success {
            return Err(CallError::Refused(resp.message));
        }
        Ok(resp.trajectories.into_iter().map(|p| p.poses).collect())
    }

    async fn plan(&self, request: PlanFollowTrajectoryRequest) -> CallResult<Plan> {
        let q = self.backend.borrow().sim.robot.q.clone();
        let plan = lfd_trajopt::node::handle_plan(&self.planner, Some(&q), &request);
        if !plan.success {
            return Err(CallError::Refused(plan.message));
        }
        Ok(match self.plan_mode {
            PlanMode::Trajopt => Plan {
                trajectory: plan.trajectory,
                end_position_errors: plan.end_position_errors,
            },
            PlanMode::Demonstrated => Plan {
                trajectory: request.initial,
                end_position_errors: Vec::new(),
            },
        })
    }

    async fn grippers(&self, commands: &[GripperGoal]) -> CallResult<Vec<f64>> {
        let mut backend = self.backend.borrow_mut();
        let mut openings = Vec::with_capacity(commands.len());
        for g in commands {
            backend.gripper(g.arm, g.position).map_err(refused)?;
            openings.push(backend.sim.world.grippers[g.arm].opening);
        }
        Ok(openings)
    }

    async fn execute(&self, arms: &[&ArmConfig], plan: &JointTrajectory) -> CallResult<()> {
        let mut trajectories = Vec::new();
        for a in arms {
            let t = arm_trajectory(plan, a).map_err(CallError::Error)?;
            trajectories.push(ArmTrajectory {
                arm: a.arm,
                trajectory: SimTrajectory {
                    joint_names: t.joint_names.clone(),
                    points: t
                        .points
                        .iter()
                        .map(|p| TrajectoryPoint {
                            time: p.time_from_start.as_secs_f64(),
                            positions: p.positions.clone(),
                            velocities: p.velocities.clone(),
                        })
                        .collect(),
                },
            });
        }
        let r = self.backend.borrow_mut().follow(&trajectories);
        self.keep_frame();
        r.map_err(refused)
    }

    async fn stop(&self) {
        // Execution is synchronous: nothing runs once a call has returned.
    }

    fn show(&self, scene: &PointCloud2, segment: &Segment, transferred: &[Vec<Pose>]) {
        if let Some(shown) = self.shown.borrow_mut().as_mut() {
            let rope = self
                .backend
                .borrow()
                .sim
                .world
                .rope
                .x
                .iter()
                .map(|p| [p.x, p.y, p.z])
                .collect();
            shown.push(ShownStep::new(
                scene,
                segment,
                transferred,
                self.closed_below,
                rope,
            ));
        }
    }
}
