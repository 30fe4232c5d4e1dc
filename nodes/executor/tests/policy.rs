//! The policy loop on a scripted fake robot, without DDS: every `ExecuteTask` result code, a
//! cancel in every phase (the robot is stopped when it was commanded), the "done" rule and the
//! step limit.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::cell::{Cell, RefCell};

use lfd_executor::policy::{
    task_result, CallError, CallResult, GripperGoal, Look, Plan, Robot, Segment,
};
use lfd_executor::select::Candidate;
use lfd_executor::{ArmConfig, DemoMotion, ExecutorError, Policy, PolicyConfig};
use lfd_msgs::builtin_interfaces::Duration as RosDuration;
use lfd_msgs::geometry_msgs::Pose;
use lfd_msgs::lfd::{
    ExecuteTaskFeedback, ExecuteTaskGoal, ExecuteTaskResult, PlanFollowTrajectoryRequest,
};
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use lfd_robot::pr2::Arm;
use tokio::sync::{mpsc, watch};

/// A phase of a step, as the fake robot sees its calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Call {
    Look,
    Nearest,
    Segment,
    Transfer,
    Grippers,
    Plan,
    Execute,
}

const CALLS: [Call; 7] = [
    Call::Look,
    Call::Nearest,
    Call::Segment,
    Call::Transfer,
    Call::Grippers,
    Call::Plan,
    Call::Execute,
];

/// A segment of `t_len` samples: the right arm's joint travels 0.5 rad while its gripper
/// closes halfway (two mini-segments, the second carrying); the left arm stays.
fn motion(segment_index: u32, moving: bool) -> DemoMotion {
    let t_len = 6;
    DemoMotion {
        demo_id: "demo-1".into(),
        segment_index,
        frame_id: "base_footprint".into(),
        joint_names: vec!["r_shoulder_pan_joint".into(), "l_shoulder_pan_joint".into()],
        positions_tj: (0..t_len)
            .map(|t| vec![if moving { 0.1 * t as f64 } else { 0.0 }, 0.3])
            .collect(),
        times_t: (0..t_len).map(|t| 0.5 * t as f64).collect(),
        tool_frames: vec!["r_gripper_tool_frame".into(), "l_gripper_tool_frame".into()],
        // The right tool travels 0.1 m along x per sample (the left one stays).
        tool_poses_ft: vec![
            (0..t_len)
                .map(|t| {
                    let mut p = Pose::default();
                    p.position.x = 0.1 * t as f64;
                    p
                })
                .collect(),
            vec![Pose::default(); t_len],
        ],
        grippers_tf: (0..t_len)
            .map(|t| vec![if t < 3 { 0.08 } else { 0.0 }, 0.08])
            .collect(),
    }
}

/// A fake robot: the ranking it returns per step, failures and a blocking call on request.
struct Fake {
    /// The ranking of step k (the last one repeats).
    rankings: Vec<Vec<Candidate>>,
    /// This call fails with this error.
    fail: Option<(Call, CallError)>,
    /// This call raises the cancel flag and never returns.
    block: Option<Call>,
    /// Transfer returns this many trajectories instead of one per tool frame.
    transfer_count: Option<usize>,
    cancel: watch::Sender<bool>,
    calls: RefCell<Vec<Call>>,
    step: Cell<usize>,
    stopped: Cell<bool>,
    gripper_goals: RefCell<Vec<GripperGoal>>,
    /// Segments are corrective (is_recovery).
    recovery: bool,
    /// Transfer moves every pose by this much along x (m).
    shift: f64,
    plans: RefCell<Vec<PlanFollowTrajectoryRequest>>,
    /// The rope cloud every look returns.
    scene: PointCloud2,
    /// The look cloud of the "done" state (segment 9).
    done_look: PointCloud2,
    /// This many gripper closes close on nothing (fully), the first ones.
    misses: Cell<u32>,
    /// The trajectories executed, in order.
    executed: RefCell<Vec<JointTrajectory>>,
    /// The first this many plans end 0.115 m short of their last target (out of reach).
    short_plans: Cell<u32>,
    /// Whether each of the first plans is refused (a collision margin the planner cannot
    /// keep), in order; the plans after these are not.
    refused_plans: RefCell<Vec<bool>>,
}

/// A rope cloud along y on a table (top at z 0.76), with `crossings` strands laid across it
/// 1 cm higher.
fn rope_cloud(crossings: usize) -> PointCloud2 {
    let mut points: Vec<[f64; 3]> = (0..100)
        .map(|i| [0.6, -0.5 + 0.01 * i as f64, 0.76])
        .collect();
    for k in 0..crossings {
        let y = -0.3 + 0.2 * k as f64;
        points.extend((0..8).map(|i| [0.56 + 0.01 * i as f64, y, 0.77]));
    }
    lfd_msgs::point_cloud2::encode(
        Default::default(),
        &points,
        None,
        lfd_msgs::point_cloud2::EncodeOptions::default(),
    )
    .unwrap()
}

fn candidate(segment_index: u32, cost: f64, is_done: bool) -> Candidate {
    Candidate {
        demo_id: "demo-1".into(),
        segment_index,
        cost,
        is_done,
        is_recovery: false,
    }
}

impl Fake {
    fn new(rankings: Vec<Vec<Candidate>>) -> (Self, watch::Receiver<bool>) {
        let (cancel, rx) = watch::channel(false);
        (
            Self {
                rankings,
                fail: None,
                block: None,
                transfer_count: None,
                cancel,
                calls: RefCell::new(Vec::new()),
                step: Cell::new(0),
                stopped: Cell::new(false),
                gripper_goals: RefCell::new(Vec::new()),
                recovery: false,
                shift: 0.0,
                plans: RefCell::new(Vec::new()),
                scene: PointCloud2::default(),
                done_look: PointCloud2::default(),
                misses: Cell::new(0),
                executed: RefCell::new(Vec::new()),
                short_plans: Cell::new(0),
                refused_plans: RefCell::new(Vec::new()),
            },
            rx,
        )
    }

    async fn enter(&self, call: Call) -> CallResult<()> {
        self.calls.borrow_mut().push(call);
        if self.block == Some(call) {
            let _ = self.cancel.send(true);
            futures::future::pending::<()>().await;
        }
        match &self.fail {
            Some((c, e)) if *c == call => Err(e.clone()),
            _ => Ok(()),
        }
    }
}

impl Robot for Fake {
    async fn look(&self) -> CallResult<Look> {
        self.enter(Call::Look).await?;
        Ok(Look {
            cloud: self.scene.clone(),
            num_points: 100,
        })
    }

    async fn nearest(&self, _scene: &PointCloud2, _task: &str) -> CallResult<Vec<Candidate>> {
        self.enter(Call::Nearest).await?;
        let k = self.step.get().min(self.rankings.len() - 1);
        self.step.set(self.step.get() + 1);
        Ok(self.rankings[k].clone())
    }

    async fn segment(&self, _demo_id: &str, segment_index: u32) -> CallResult<Segment> {
        self.enter(Call::Segment).await?;
        // Segment 9 is a "done" state without motion; every other one moves.
        Ok(Segment {
            motion: motion(segment_index, segment_index != 9),
            look: if segment_index == 9 {
                self.done_look.clone()
            } else {
                PointCloud2::default()
            },
            is_recovery: self.recovery,
        })
    }

    async fn transfer(
        &self,
        segment: &Segment,
        _scene: &PointCloud2,
    ) -> CallResult<Vec<Vec<Pose>>> {
        self.enter(Call::Transfer).await?;
        let n = self
            .transfer_count
            .unwrap_or(segment.motion.tool_frames.len());
        let mut poses = segment.motion.tool_poses_ft[0].clone();
        for p in &mut poses {
            p.position.x += self.shift;
        }
        Ok(vec![poses; n])
    }

    async fn plan(&self, request: PlanFollowTrajectoryRequest) -> CallResult<Plan> {
        self.enter(Call::Plan).await?;
        assert_eq!(request.arms, vec!["right".to_string()]);
        self.plans.borrow_mut().push(request.clone());
        let refused = {
            let mut r = self.refused_plans.borrow_mut();
            !r.is_empty() && r.remove(0)
        };
        if refused {
            return Err(CallError::Refused(
                "cannot keep the collision margin 0.01 m".into(),
            ));
        }
        // From the current state (0 rad) to 0.5 rad on the right arm in 1 s.
        let point = |q: f64, t: f64| JointTrajectoryPoint {
            positions: vec![q, 0.3],
            time_from_start: RosDuration::from_secs_f64(t),
            ..Default::default()
        };
        let short = self.short_plans.get();
        self.short_plans.set(short.saturating_sub(1));
        Ok(Plan {
            trajectory: JointTrajectory {
                joint_names: request.initial.joint_names.clone(),
                points: vec![point(0.0, 0.0), point(0.5, 1.0)],
                ..Default::default()
            },
            end_position_errors: vec![if short > 0 { 0.115 } else { 0.0005 }],
        })
    }

    async fn grippers(&self, commands: &[GripperGoal]) -> CallResult<Vec<f64>> {
        self.enter(Call::Grippers).await?;
        self.gripper_goals.borrow_mut().extend_from_slice(commands);
        // Closed on the rope (1 cm), on nothing (0) while misses are left, or open as
        // commanded.
        Ok(commands
            .iter()
            .map(|g| {
                if g.position < 0.01 && self.misses.get() > 0 {
                    self.misses.set(self.misses.get() - 1);
                    0.0
                } else {
                    g.position.max(0.01)
                }
            })
            .collect())
    }

    async fn execute(&self, arms: &[&ArmConfig], plan: &JointTrajectory) -> CallResult<()> {
        self.enter(Call::Execute).await?;
        assert_eq!(arms.len(), 1);
        self.executed.borrow_mut().push(plan.clone());
        Ok(())
    }

    async fn stop(&self) {
        self.stopped.set(true);
    }
}

type Ran = (
    Result<lfd_executor::policy::Outcome, lfd_executor::policy::Failure>,
    Vec<ExecuteTaskFeedback>,
);

fn run(fake: &Fake, cancel: watch::Receiver<bool>, step_limit: u32) -> Ran {
    run_with(fake, cancel, step_limit, &PolicyConfig::default())
}

fn run_with(
    fake: &Fake,
    cancel: watch::Receiver<bool>,
    step_limit: u32,
    config: &PolicyConfig,
) -> Ran {
    let (tx, mut rx) = mpsc::unbounded_channel();
    let goal = ExecuteTaskGoal {
        task: "overhand_knot".into(),
        step_limit,
    };
    let r = futures::executor::block_on(Policy::new(fake, config).run_goal(&goal, cancel, tx));
    let mut feedback = Vec::new();
    while let Ok(f) = rx.try_recv() {
        feedback.push(f);
    }
    (r, feedback)
}

/// The usual library: segment 8 nearest, the "done" state (9) that follows it behind it.
fn knot_then_done() -> Vec<Vec<Candidate>> {
    vec![
        vec![candidate(8, 5e-5, false), candidate(9, 2e-4, true)],
        vec![candidate(9, 6e-5, true), candidate(8, 1e-4, false)],
    ]
}

#[test]
fn a_done_state_after_a_segment_that_does_not_precede_it_is_passed_over() {
    // Segment 0 runs; the "done" state 9 is nearest next, but its demonstration reaches it
    // from segment 8: segment 0 runs again, to the step limit.
    let (fake, cancel) = Fake::new(vec![
        vec![candidate(0, 5e-5, false), candidate(9, 2e-4, true)],
        vec![candidate(9, 6e-5, true), candidate(0, 1e-4, false)],
    ]);
    let (r, feedback) = run(&fake, cancel, 3);
    let result = task_result(&r);
    assert_eq!(
        result.error_code,
        ExecuteTaskResult::STEP_LIMIT,
        "{}",
        result.error_string
    );
    assert!(!result.success);
    let chosen: Vec<u32> = lfd_trial_steps(&feedback);
    assert_eq!(chosen, vec![0, 0, 0]);
}

/// The segment chosen at each step, from the feedback.
fn lfd_trial_steps(feedback: &[ExecuteTaskFeedback]) -> Vec<u32> {
    let mut out: Vec<(u32, u32)> = Vec::new();
    for f in feedback {
        match out.last_mut() {
            Some(last) if last.0 == f.step => last.1 = f.segment_index,
            _ => out.push((f.step, f.segment_index)),
        }
    }
    out.into_iter().map(|(_, s)| s).collect()
}

#[test]
fn a_done_state_nearest_ends_the_goal_with_success() {
    let (fake, cancel) = Fake::new(knot_then_done());
    let (r, feedback) = run(&fake, cancel, 0);
    let result = task_result(&r);
    assert_eq!(result.error_code, ExecuteTaskResult::SUCCESSFUL);
    assert!(result.success);
    assert_eq!(result.steps, 1, "{}", result.error_string);
    assert!(
        result
            .error_string
            .contains("demo-1 segment 9, cost 6.00e-5"),
        "{}",
        result.error_string
    );
    // One executed step (two mini-segments: the approach, then the carry with the gripper
    // closed), then a step that ends on the "done" state without executing anything.
    let calls = fake.calls.borrow().clone();
    use Call::*;
    assert_eq!(
        calls,
        vec![
            Look, Nearest, Segment, Transfer, Grippers, Plan, Execute, Grippers, Plan, Execute,
            Look, Nearest, Segment
        ]
    );
    // Both grippers are opened as demonstrated first (nothing was commanded before), then the
    // right one closes with the closing effort; the left one, unchanged, is not sent
    // again.
    let goals: Vec<(Arm, f64, f64)> = fake
        .gripper_goals
        .borrow()
        .iter()
        .map(|g| (g.arm, g.position, g.max_effort))
        .collect();
    assert_eq!(
        goals,
        vec![
            (Arm::Right, 0.08, 0.0),
            (Arm::Left, 0.08, 0.0),
            (Arm::Right, 0.0, 50.0)
        ]
    );
    let last = feedback.last().unwrap();
    assert_eq!(
        (last.step, last.phase.as_str(), last.segment_index),
        (1, "done", 9)
    );
    assert!(!fake.stopped.get());
}

#[test]
fn a_done_state_whose_look_shows_more_crossings_than_the_rope_is_passed_over() {
    // The "done" state's look shows 3 crossings. A rope that shows 1 (a loop never threaded)
    // does not end the goal at it, however near: segment 8 runs again, to the step limit.
    let (mut fake, cancel) = Fake::new(knot_then_done());
    fake.scene = rope_cloud(1);
    fake.done_look = rope_cloud(3);
    let (r, feedback) = run(&fake, cancel, 3);
    let result = task_result(&r);
    assert_eq!(
        result.error_code,
        ExecuteTaskResult::STEP_LIMIT,
        "{}",
        result.error_string
    );
    assert_eq!(lfd_trial_steps(&feedback), vec![8, 8, 8]);
    // Showing the look's 3 crossings (or more), the rope is done after one step.
    for shown in [3, 4] {
        let (mut fake, cancel) = Fake::new(knot_then_done());
        fake.scene = rope_cloud(shown);
        fake.done_look = rope_cloud(3);
        let result = task_result(&run(&fake, cancel, 3).0);
        assert_eq!(result.error_code, ExecuteTaskResult::SUCCESSFUL);
        assert_eq!(result.steps, 1, "{}", result.error_string);
    }
}

#[test]
fn a_done_state_above_done_max_cost_is_passed_over() {
    // The nearest is the "done" state, but at 2e-4 (> 1.5e-4) the rope does not match it:
    // segment 0 runs, until the step limit.
    let (fake, cancel) = Fake::new(vec![vec![
        candidate(9, 2e-4, true),
        candidate(0, 2.1e-4, false),
    ]]);
    let (r, _) = run(&fake, cancel, 2);
    let f = r.unwrap_err();
    assert_eq!(f.error, ExecutorError::StepLimit(2));
    assert_eq!(
        task_result(&Err(f)).error_code,
        ExecuteTaskResult::STEP_LIMIT
    );
    let executed = fake
        .calls
        .borrow()
        .iter()
        .filter(|c| **c == Call::Execute)
        .count();
    assert_eq!(executed, 4, "two steps of two mini-segments each");
}

#[test]
fn an_executed_done_segment_ends_the_goal() {
    // A "done" segment that moves (segment 5) is executed, then the goal succeeds.
    let (fake, cancel) = Fake::new(vec![vec![candidate(5, 1e-5, true)]]);
    let (r, _) = run(&fake, cancel, 0);
    let o = r.unwrap();
    assert_eq!(o.steps, 1);
    assert_eq!(o.message, "executed the \"done\" segment demo-1 segment 5");
}

#[test]
fn the_step_limit_of_the_goal_and_of_the_config() {
    let (fake, cancel) = Fake::new(vec![vec![candidate(0, 5e-5, false)]]);
    let (r, _) = run(&fake, cancel, 3);
    let f = r.unwrap_err();
    assert_eq!((f.error.clone(), f.steps), (ExecutorError::StepLimit(3), 3));
    // 0: the config's (12).
    let (fake, cancel) = Fake::new(vec![vec![candidate(0, 5e-5, false)]]);
    let (r, _) = run(&fake, cancel, 0);
    assert_eq!(r.unwrap_err().steps, 12);
}

#[test]
fn a_knot_the_last_step_tied_is_done_at_the_look_after_the_step_limit() {
    // The knot's last segment (8) runs at the only step the goal allows; the look after it
    // finds the "done" state (9): the goal succeeds, with one step executed.
    let (fake, cancel) = Fake::new(knot_then_done());
    let (r, _) = run(&fake, cancel, 1);
    let o = r.unwrap();
    assert_eq!(o.steps, 1);
    assert!(o.message.contains("is a \"done\" state"), "{}", o.message);
    let calls = fake.calls.borrow();
    let count = |c: Call| calls.iter().filter(|x| **x == c).count();
    assert_eq!((count(Call::Nearest), count(Call::Execute)), (2, 2));
    // Where the look after the limit finds no "done" state, nothing more runs.
    let (fake, cancel) = Fake::new(vec![vec![candidate(8, 5e-5, false)]]);
    let (r, _) = run(&fake, cancel, 1);
    assert_eq!(r.unwrap_err().error, ExecutorError::StepLimit(1));
    let calls = fake.calls.borrow();
    let count = |c: Call| calls.iter().filter(|x| **x == c).count();
    assert_eq!((count(Call::Nearest), count(Call::Execute)), (2, 2));
}

/// The result of a goal whose `call` fails with `error`, on the usual library.
fn failing(call: Call, error: CallError) -> ExecuteTaskResult {
    let (mut fake, cancel) = Fake::new(knot_then_done());
    fake.fail = Some((call, error));
    let (r, _) = run(&fake, cancel, 0);
    task_result(&r)
}

#[test]
fn every_failing_call_ends_with_the_code_of_its_phase() {
    let no_reply = |m: &str| CallError::NoReply(m.into());
    let refused = |m: &str| CallError::Refused(m.into());
    let cases = [
        (
            Call::Look,
            no_reply("/perception/get_rope_cloud did not answer: no reply within 10 s"),
            ExecuteTaskResult::PERCEPTION_FAILED,
            "perception failed: /perception/get_rope_cloud did not answer: no reply within 10 s",
        ),
        (
            Call::Look,
            refused("no rope in view"),
            ExecuteTaskResult::PERCEPTION_FAILED,
            "perception failed: no rope in view",
        ),
        (
            Call::Nearest,
            refused("the library is empty"),
            ExecuteTaskResult::NO_DEMO,
            "no demonstration: the library is empty",
        ),
        (
            Call::Segment,
            refused("no such segment"),
            ExecuteTaskResult::NO_DEMO,
            "no demonstration: demo-1 segment 8: no such segment",
        ),
        (
            Call::Segment,
            no_reply("/demo_library/get did not answer: x"),
            ExecuteTaskResult::NO_DEMO,
            "no demonstration: /demo_library/get did not answer: x",
        ),
        (
            Call::Segment,
            CallError::Error(ExecutorError::BadSegment {
                demo: "demo-1".into(),
                segment: 0,
                message: "it has no samples".into(),
            }),
            ExecuteTaskResult::NO_DEMO,
            "demonstration demo-1 segment 0 is unusable: it has no samples",
        ),
        (
            Call::Transfer,
            refused("registration diverged"),
            ExecuteTaskResult::PLANNING_FAILED,
            "trajectory transfer failed: registration diverged",
        ),
        (
            Call::Plan,
            refused("collision"),
            ExecuteTaskResult::PLANNING_FAILED,
            "planning failed: mini-segment 0 of demo-1 segment 8: collision",
        ),
        (
            Call::Grippers,
            refused("gripper stalled"),
            ExecuteTaskResult::EXECUTION_FAILED,
            "execution failed: gripper stalled",
        ),
        (
            Call::Execute,
            refused("arm aborted"),
            ExecuteTaskResult::EXECUTION_FAILED,
            "execution failed: arm aborted",
        ),
    ];
    for (call, error, code, message) in cases {
        let r = failing(call, error);
        assert!(!r.success);
        assert_eq!(
            (r.error_code, r.error_string.as_str()),
            (code, message),
            "{call:?}"
        );
    }
}

#[test]
fn an_empty_ranking_and_a_short_transfer_are_errors() {
    let (fake, cancel) = Fake::new(vec![Vec::new()]);
    let r = task_result(&run(&fake, cancel, 0).0);
    assert_eq!(r.error_code, ExecuteTaskResult::NO_DEMO);
    assert_eq!(
        r.error_string,
        "no demonstration: the library has no segment of task \"overhand_knot\""
    );
    let (mut fake, cancel) = Fake::new(knot_then_done());
    fake.transfer_count = Some(1);
    let r = task_result(&run(&fake, cancel, 0).0);
    assert_eq!(r.error_code, ExecuteTaskResult::PLANNING_FAILED);
    assert_eq!(
        r.error_string,
        "trajectory transfer failed: the transfer returned 1 trajectories for 2 tool frames of 6 poses"
    );
}

#[test]
fn a_cancel_in_every_phase_ends_the_goal_canceled() {
    for call in CALLS {
        let (mut fake, cancel) = Fake::new(knot_then_done());
        fake.block = Some(call);
        let (r, _) = run(&fake, cancel, 0);
        let f = r.unwrap_err();
        assert_eq!(f.error, ExecutorError::Canceled, "{call:?}");
        assert_eq!(f.steps, 0);
        assert_eq!(task_result(&Err(f)).error_code, ExecuteTaskResult::CANCELED);
        // The robot is stopped only when it was being commanded.
        let commanded = matches!(call, Call::Grippers | Call::Execute);
        assert_eq!(fake.stopped.get(), commanded, "{call:?}");
        assert_eq!(fake.calls.borrow().last(), Some(&call));
    }
}

#[test]
fn a_corrective_segment_puts_what_it_carries_where_the_demonstration_did() {
    // The transfer moves the whole path 0.2 m along x. The right gripper closes at sample 3
    // (x 0.3 as demonstrated) and carries to sample 5 (x 0.5): a standard segment is planned
    // along the moved path; a corrective one grasps on the moved path and ends at the
    // demonstrated place.
    for recovery in [false, true] {
        let (mut fake, cancel) = Fake::new(knot_then_done());
        fake.recovery = recovery;
        fake.shift = 0.2;
        let _ = run(&fake, cancel, 1);
        let plans = fake.plans.borrow();
        assert_eq!(plans.len(), 2, "two mini-segments move");
        let x =
            |plan: &PlanFollowTrajectoryRequest, k: usize| plan.target_poses[0].poses[k].position.x;
        // The approach and the grasp stay on the rope as it lies now.
        assert!((x(&plans[0], 0) - 0.2).abs() < 1e-12);
        assert!((x(&plans[1], 0) - 0.5).abs() < 1e-12, "the grasp");
        let last = plans[1].target_poses[0].poses.len() - 1;
        let want = if recovery { 0.5 } else { 0.7 };
        assert!(
            (x(&plans[1], last) - want).abs() < 1e-12,
            "recovery {recovery}: {}",
            x(&plans[1], last)
        );
    }
}

#[test]
fn a_goal_with_control_characters_is_invalid() {
    let goal = ExecuteTaskGoal {
        task: "knot\u{7}".into(),
        step_limit: 0,
    };
    let message = lfd_executor::policy::check_goal(&goal).unwrap_err();
    assert_eq!(message, "task \"knot\\u{7}\" contains control characters");
    assert_eq!(
        ExecutorError::InvalidGoal(message).code(),
        ExecuteTaskResult::INVALID_GOAL
    );
}

#[test]
fn a_missed_grasp_goes_back_along_its_approach_and_is_retried_on_the_rope() {
    let (mut fake, rx) = Fake::new(vec![vec![candidate(8, 5e-5, false)]]);
    // The transfer puts the grasp (sample 3, x 0.3 + 0.28) 2 cm short of the rope at x 0.6,
    // and the first close takes nothing.
    fake.shift = 0.28;
    fake.scene = rope_cloud(0);
    fake.misses.set(1);
    // (2 cm off the rope, `off_rope_grasp_snap` would move the first grasp onto it already.)
    let config = PolicyConfig {
        off_rope_grasp_snap: 0.0,
        ..PolicyConfig::default()
    };
    let (r, feedback) = run_with(&fake, rx, 2, &config);
    assert!(matches!(
        r,
        Err(lfd_executor::policy::Failure {
            error: ExecutorError::StepLimit(2),
            ..
        })
    ));
    assert!(feedback.iter().any(|f| f.phase == "missed"));
    // Step 0: the approach (0 -> 0.5 rad), the miss, then the approach run backwards before
    // the next look.
    let executed = fake.executed.borrow();
    let q = |k: usize| -> Vec<f64> { executed[k].points.iter().map(|p| p.positions[0]).collect() };
    assert_eq!(q(0), [0.0, 0.5]);
    assert_eq!(q(1), [0.5, 0.0]);
    let t: Vec<f64> = executed[1]
        .points
        .iter()
        .map(|p| p.time_from_start.as_secs_f64())
        .collect();
    assert_eq!(t, [0.0, 1.0]);
    // Step 1: the same segment again, the approach and the carry (no way back).
    assert_eq!(executed.len(), 4);
    assert_eq!(q(2), [0.0, 0.5]);
    // The retried grasp is on the rope; the first one was where the transfer put it.
    let plans = fake.plans.borrow();
    let grasp_x = |k: usize| plans[k].target_poses[0].poses.last().unwrap().position.x;
    assert!((grasp_x(0) - 0.58).abs() < 1e-9, "{}", grasp_x(0));
    // (the cloud stores f32)
    assert!((grasp_x(1) - 0.6).abs() < 1e-6, "{}", grasp_x(1));
}

#[test]
fn a_grasp_with_more_than_one_strand_between_its_jaws_moves_onto_one_and_opens_narrow() {
    // The grasp (sample 3) is at x 0.3, the jaws (tool y) 8 cm wide as demonstrated. Between
    // them lie a strand 3 mm off their centre and a tip 2 cm beyond it: the grasp moves onto
    // the strand and the jaws open 2 cm before it. Without the rule they open as demonstrated.
    for one_strand in [true, false] {
        let (mut fake, rx) = Fake::new(vec![vec![candidate(8, 5e-5, false)]]);
        fake.scene = lfd_msgs::point_cloud2::encode(
            Default::default(),
            &[[0.29, 0.003, 0.0], [0.29, 0.023, 0.0]],
            None,
            lfd_msgs::point_cloud2::EncodeOptions::default(),
        )
        .unwrap();
        let config = PolicyConfig {
            grasp_one_strand: one_strand,
            ..PolicyConfig::default()
        };
        let _ = run_with(&fake, rx, 1, &config);
        let goals = fake.gripper_goals.borrow();
        let right: Vec<f64> = goals
            .iter()
            .filter(|g| g.arm == Arm::Right)
            .map(|g| g.position)
            .collect();
        let plans = fake.plans.borrow();
        let grasp_y = plans[0].target_poses[0].poses.last().unwrap().position.y;
        if one_strand {
            assert_eq!(right, [0.02, 0.0]);
            // (the cloud stores f32)
            assert!((grasp_y - 0.003).abs() < 1e-6, "{grasp_y}");
        } else {
            assert_eq!(right, [0.08, 0.0]);
            assert_eq!(grasp_y, 0.0);
        }
    }
}

#[test]
fn a_done_state_after_a_step_back_is_passed_over_until_a_corrective_segment() {
    // Segments 8, then 7 (a step back), 8 again; then the "done" state 9 is nearest. Off
    // (the default), it is passed over for segment 8, to the step limit; on, it ends the goal.
    // After a corrective segment the step back no longer counts.
    let rankings = |corrective: bool| {
        let fix = Candidate {
            is_recovery: true,
            ..candidate(0, 3e-4, false)
        };
        vec![
            vec![candidate(8, 5e-5, false)],
            vec![candidate(7, 5e-5, false)],
            if corrective {
                vec![fix]
            } else {
                vec![candidate(8, 5e-5, false)]
            },
            vec![candidate(8, 5e-5, false)],
            vec![candidate(9, 6e-5, true), candidate(8, 1e-4, false)],
        ]
    };
    for (allowed, corrective, want) in [
        (false, false, vec![8, 7, 8, 8, 8, 8]),
        (true, false, vec![8, 7, 8, 8, 9]),
        (false, true, vec![8, 7, 0, 8, 9]),
    ] {
        let (fake, rx) = Fake::new(rankings(corrective));
        // (skip_ahead on: segment 8 may follow the corrective segment 0.)
        let config = PolicyConfig {
            done_after_step_back: allowed,
            skip_ahead: true,
            ..PolicyConfig::default()
        };
        let (r, feedback) = run_with(&fake, rx, 6, &config);
        assert_eq!(
            lfd_trial_steps(&feedback),
            want,
            "allowed {allowed}, corrective {corrective}"
        );
        assert_eq!(r.is_ok(), want.len() == 5);
    }
}

/// A segment whose grasp missed on `max_repeated_misses` steps in a row is passed over once
/// for the next in the ranking; after that one (it misses too) the nearest is tried again. With
/// 0 the nearest is taken every time.
#[test]
fn a_segment_that_missed_on_two_steps_in_a_row_gives_way_to_the_next() {
    let ranking = vec![vec![candidate(8, 5e-5, false), candidate(7, 9e-5, false)]];
    let (fake, rx) = Fake::new(ranking.clone());
    fake.misses.set(4);
    let (r, feedback) = run(&fake, rx, 5);
    assert!(matches!(
        r,
        Err(lfd_executor::policy::Failure {
            error: ExecutorError::StepLimit(5),
            ..
        })
    ));
    assert_eq!(PolicyConfig::default().max_repeated_misses, 2);
    assert_eq!(lfd_trial_steps(&feedback), [8, 8, 7, 8, 8]);
    assert_eq!(feedback.iter().filter(|f| f.phase == "missed").count(), 4);

    let (fake, rx) = Fake::new(ranking);
    fake.misses.set(4);
    let never = PolicyConfig {
        max_repeated_misses: 0,
        ..PolicyConfig::default()
    };
    let (_, feedback) = run_with(&fake, rx, 5, &never);
    assert_eq!(lfd_trial_steps(&feedback), [8, 8, 8, 8, 8]);
}

/// Segment 7, then 8, are nearest; then the "done" state 9.
fn seven_gives_way_to_eight() -> Vec<Vec<Candidate>> {
    vec![
        vec![candidate(7, 5e-5, false), candidate(8, 6e-5, false)],
        vec![candidate(9, 6e-5, true), candidate(8, 1e-4, false)],
    ]
}

/// The calls of [`seven_gives_way_to_eight`] when segment 7's first plan gives way (short of
/// its grasp, or refused) before anything moves: segment 8 runs from the same look, then
/// the "done" state.
const SEVEN_GAVE_WAY_TO_EIGHT: [Call; 16] = {
    use Call::*;
    [
        Look, Nearest, Segment, Transfer, Grippers, Plan, // 7: nothing moves
        Segment, Transfer, Plan, Execute, Grippers, Plan, Execute, // 8
        Look, Nearest, Segment,
    ]
};

/// Before anything moves, a segment whose approach ends short of its grasp (beyond the arm's
/// reach) gives way to the next in the ranking, from the same look; with
/// `grasp_reach_tolerance` 0 it executes as planned.
#[test]
fn a_segment_whose_grasp_is_out_of_reach_gives_way_to_the_next_before_anything_moves() {
    let rankings = seven_gives_way_to_eight();
    let (fake, rx) = Fake::new(rankings.clone());
    fake.short_plans.set(1);
    let (r, feedback) = run(&fake, rx, 0);
    let result = task_result(&r);
    assert!(result.success, "{}", result.error_string);
    assert_eq!(result.steps, 1, "{}", result.error_string);
    assert_eq!(PolicyConfig::default().grasp_reach_tolerance, 0.02);
    assert_eq!(fake.calls.borrow().clone(), SEVEN_GAVE_WAY_TO_EIGHT);
    assert_eq!(fake.executed.borrow().len(), 2);
    assert_eq!(lfd_trial_steps(&feedback), [8, 9]);

    let (fake, rx) = Fake::new(rankings);
    fake.short_plans.set(1);
    let never = PolicyConfig {
        grasp_reach_tolerance: 0.0,
        ..PolicyConfig::default()
    };
    let (_, feedback) = run_with(&fake, rx, 1, &never);
    assert_eq!(lfd_trial_steps(&feedback), [7]);
    assert_eq!(fake.executed.borrow().len(), 2);
}

/// Before anything moves, a segment the planner refuses gives way to the next in the
/// ranking, from the same look; with `pass_over_unplannable` off, or once something moved,
/// the refusal ends the goal.
#[test]
fn a_segment_the_planner_refuses_gives_way_to_the_next_before_anything_moves() {
    let rankings = seven_gives_way_to_eight();
    let (fake, rx) = Fake::new(rankings.clone());
    *fake.refused_plans.borrow_mut() = vec![true];
    let (r, feedback) = run(&fake, rx, 0);
    let result = task_result(&r);
    assert!(result.success, "{}", result.error_string);
    assert_eq!(result.steps, 1, "{}", result.error_string);
    assert!(PolicyConfig::default().pass_over_unplannable);
    assert_eq!(fake.calls.borrow().clone(), SEVEN_GAVE_WAY_TO_EIGHT);
    assert_eq!(lfd_trial_steps(&feedback), [8, 9]);

    let off = PolicyConfig {
        pass_over_unplannable: false,
        ..PolicyConfig::default()
    };
    let (fake, rx) = Fake::new(rankings.clone());
    *fake.refused_plans.borrow_mut() = vec![true];
    let result = task_result(&run_with(&fake, rx, 0, &off).0);
    assert_eq!(
        (result.error_code, result.error_string.as_str()),
        (
            ExecuteTaskResult::PLANNING_FAILED,
            "planning failed: mini-segment 0 of demo-1 segment 7: cannot keep the collision margin 0.01 m"
        )
    );
    assert!(fake.executed.borrow().is_empty());

    // The second plan of segment 7 comes after its first moved the arm: refused, it ends the
    // goal, and the next segment is not tried.
    let (fake, rx) = Fake::new(rankings);
    *fake.refused_plans.borrow_mut() = vec![false, true];
    let result = task_result(&run(&fake, rx, 0).0);
    assert_eq!(
        (result.error_code, result.error_string.as_str()),
        (
            ExecuteTaskResult::PLANNING_FAILED,
            "planning failed: mini-segment 1 of demo-1 segment 7: cannot keep the collision margin 0.01 m"
        )
    );
    assert_eq!(fake.executed.borrow().len(), 1);
}
