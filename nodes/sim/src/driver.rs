//! The simulated PR2's controllers as ROS 2 action goal handlers (run by
//! [`lfd_ros::goals::serve_goals`]): an arm's `control_msgs/action/FollowJointTrajectory` and a
//! gripper's `control_msgs/action/GripperCommand`, over the simulator shared with the stepping
//! thread. A new goal preempts the running one, as ros2_control's controllers do.

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use futures::future::BoxFuture;
use lfd_msgs::control_msgs::{
    FollowJointTrajectory, FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult, GripperCommandAction, GripperCommandFeedback, GripperCommandGoal,
    GripperCommandResult,
};
use lfd_robot::pr2::Arm;
use lfd_ros::goals::{canceled, GoalHandler};
use lfd_ros::ros2_client::action::GoalEndStatus;
use tokio::sync::{mpsc, watch};

use crate::node;
use crate::robot::ArmStatus;
use crate::sim::Sim;

/// How often a running goal looks at the simulator.
const TICK: Duration = Duration::from_millis(10);

/// The simulator and the node's run state, shared by the stepping thread, the services and the
/// action servers.
pub struct Shared {
    sim: Mutex<Sim>,
    /// Simulated time stands still while set (`~/pause`).
    pub paused: AtomicBool,
    /// The stepping thread ends when set.
    pub stop: AtomicBool,
    /// Lockstep: after a command starts the idle robot, time stays frozen until this wall
    /// instant, so that commands sent together (both arms, both grippers) start at the same
    /// simulated time however far apart DDS delivers them.
    hold_until: Mutex<Option<Instant>>,
    /// The start window (`lockstep_start_window`), zero when not in lockstep.
    start_window: Duration,
}

impl Shared {
    /// `sim`, running unless `paused`, with the lockstep start window `start_window` (zero:
    /// no lockstep).
    pub fn new(sim: Sim, paused: bool, start_window: Duration) -> Self {
        Self {
            sim: Mutex::new(sim),
            paused: AtomicBool::new(paused),
            stop: AtomicBool::new(false),
            hold_until: Mutex::new(None),
            start_window,
        }
    }

    /// The simulator (a poisoned lock is taken over: the simulator's state stays usable).
    pub fn lock(&self) -> MutexGuard<'_, Sim> {
        match self.sim.lock() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        }
    }

    fn hold(&self) -> MutexGuard<'_, Option<Instant>> {
        match self.hold_until.lock() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        }
    }

    /// Called before a command starts the robot: opens the start window if it was idle.
    pub fn starting(&self, sim: &Sim) {
        if !self.start_window.is_zero() && sim.is_idle() {
            let mut h = self.hold();
            if h.is_none_or(|t| Instant::now() >= t) {
                *h = Some(Instant::now() + self.start_window);
            }
        }
    }

    /// True while a start window is open.
    pub fn held(&self) -> bool {
        self.hold().is_some_and(|t| Instant::now() < t)
    }
}

/// The goals of one arm's `FollowJointTrajectory` server.
pub struct ArmGoals {
    /// The simulator.
    pub shared: Arc<Shared>,
    /// The arm.
    pub arm: Arm,
}

impl GoalHandler<FollowJointTrajectory> for ArmGoals {
    type Run<'a> = BoxFuture<'a, (GoalEndStatus, FollowJointTrajectoryResult)>;

    fn check(
        &self,
        goal: &FollowJointTrajectoryGoal,
        _running: bool,
    ) -> Result<(), FollowJointTrajectoryResult> {
        let sim = self.shared.lock();
        node::trajectory_from_goal(&sim, self.arm, goal)
            .map(|_| ())
            .map_err(|e| {
                log::warn!(
                    "arm {}: goal rejected ({}): {}",
                    self.arm,
                    e.code,
                    e.message
                );
                FollowJointTrajectoryResult {
                    error_code: e.code,
                    error_string: e.message,
                }
            })
    }

    fn preempted(&self, _goal: &FollowJointTrajectoryGoal) -> FollowJointTrajectoryResult {
        FollowJointTrajectoryResult {
            error_code: FollowJointTrajectoryResult::SUCCESSFUL,
            error_string: "preempted by a new goal".into(),
        }
    }

    fn panicked(
        &self,
        _goal: &FollowJointTrajectoryGoal,
        message: &str,
    ) -> FollowJointTrajectoryResult {
        // control_msgs has no code for a server's own failure; the string says what it was.
        FollowJointTrajectoryResult {
            error_code: FollowJointTrajectoryResult::INVALID_GOAL,
            error_string: lfd_ros::workers::panicked("the trajectory", message),
        }
    }

    fn run<'a>(
        &'a self,
        goal: FollowJointTrajectoryGoal,
        mut cancel: watch::Receiver<bool>,
        _feedback: mpsc::UnboundedSender<FollowJointTrajectoryFeedback>,
    ) -> Self::Run<'a> {
        let (shared, arm) = (&self.shared, self.arm);
        Box::pin(async move {
            {
                let mut sim = shared.lock();
                match node::trajectory_from_goal(&sim, arm, &goal) {
                    Ok(prepared) => {
                        shared.starting(&sim);
                        sim.robot.start(prepared);
                    }
                    Err(e) => {
                        return (
                            GoalEndStatus::Aborted,
                            FollowJointTrajectoryResult {
                                error_code: e.code,
                                error_string: e.message,
                            },
                        )
                    }
                }
            }
            let mut tick = tokio::time::interval(TICK);
            loop {
                tokio::select! {
                    _ = tick.tick() => {
                        let done = {
                            let mut sim = shared.lock();
                            match sim.robot.status(arm) {
                                ArmStatus::Done(_) => sim.robot.take_result(arm),
                                _ => None,
                            }
                        };
                        match done {
                            Some(Ok(())) => {
                                return (GoalEndStatus::Succeeded, FollowJointTrajectoryResult::default())
                            }
                            Some(Err(e)) => {
                                return (
                                    GoalEndStatus::Aborted,
                                    FollowJointTrajectoryResult {
                                        error_code: e.code,
                                        error_string: e.message,
                                    },
                                )
                            }
                            None => {}
                        }
                    }
                    _ = canceled(&mut cancel) => {
                        shared.lock().robot.cancel(arm);
                        return (
                            GoalEndStatus::Canceled,
                            FollowJointTrajectoryResult {
                                error_code: FollowJointTrajectoryResult::SUCCESSFUL,
                                error_string: "canceled".into(),
                            },
                        );
                    }
                }
            }
        })
    }
}

/// The goals of one gripper's `GripperCommand` server (cancel requests are not answered: a
/// gripper command is short).
pub struct GripperGoals {
    /// The simulator.
    pub shared: Arc<Shared>,
    /// The gripper's arm.
    pub arm: Arm,
}

impl GoalHandler<GripperCommandAction> for GripperGoals {
    type Run<'a> = BoxFuture<'a, (GoalEndStatus, GripperCommandResult)>;

    fn check(&self, goal: &GripperCommandGoal, _running: bool) -> Result<(), GripperCommandResult> {
        let c = &goal.command;
        if c.position.is_finite() && c.max_effort.is_finite() {
            Ok(())
        } else {
            Err(node::gripper_result(
                &self.shared.lock(),
                self.arm,
                c.position,
            ))
        }
    }

    fn preempted(&self, goal: &GripperCommandGoal) -> GripperCommandResult {
        node::gripper_result(&self.shared.lock(), self.arm, goal.command.position)
    }

    fn panicked(&self, goal: &GripperCommandGoal, _message: &str) -> GripperCommandResult {
        // The result has no string: where the jaws are, and not reached (the panic is logged).
        GripperCommandResult {
            reached_goal: false,
            ..node::gripper_result(&self.shared.lock(), self.arm, goal.command.position)
        }
    }

    fn cancelable(&self) -> bool {
        false
    }

    fn run<'a>(
        &'a self,
        goal: GripperCommandGoal,
        _cancel: watch::Receiver<bool>,
        _feedback: mpsc::UnboundedSender<GripperCommandFeedback>,
    ) -> Self::Run<'a> {
        let (shared, g) = (&self.shared, self.arm);
        Box::pin(async move {
            let c = goal.command;
            let out = {
                let mut sim = shared.lock();
                shared.starting(&sim);
                sim.command_gripper(g, c.position, c.max_effort)
            };
            let mut tick = tokio::time::interval(TICK);
            loop {
                tick.tick().await;
                let sim = shared.lock();
                let gr = &sim.world.grippers[g];
                if (gr.opening - gr.target_opening).abs() < 1e-6 {
                    // What the jaws hold once they stop: they may meet the rope on the way.
                    if out.grasp.is_some() {
                        if gr.held.is_empty() {
                            log_missed_grasp(&sim, g);
                        } else {
                            let nodes: Vec<usize> = gr.held.iter().map(|h| h.node).collect();
                            log::info!("gripper {g}: holding rope nodes {nodes:?}");
                        }
                    }
                    return (
                        GoalEndStatus::Succeeded,
                        node::gripper_result(&sim, g, c.position),
                    );
                }
            }
        })
    }
}

/// Logs where the rope was when gripper `g` closed on nothing: the nearest node in the
/// gripper's frame (x along the fingers, y between the jaws, z across the fingers).
fn log_missed_grasp(sim: &Sim, g: Arm) {
    let gr = &sim.world.grippers[g];
    let nearest = sim
        .world
        .rope
        .x
        .iter()
        .enumerate()
        .map(|(k, p)| (k, gr.pose.inverse_transform_point(&(*p).into()).coords))
        .min_by(|a, b| a.1.norm().total_cmp(&b.1.norm()));
    match nearest {
        Some((k, l)) => log::info!(
            "gripper {g}: closed on nothing (nearest rope node {k} at ({:.3}, {:.3}, {:.3}) m in the gripper frame)",
            l.x,
            l.y,
            l.z
        ),
        None => log::info!("gripper {g}: closed on nothing"),
    }
}
