//! Knot-tying trials against the simulated PR2, over DDS: lay the rope out in the
//! demonstration's initial configuration, perturb it by the paper's protocol (§5: five points
//! uniformly spaced along the rope each dragged by d_pert in a random direction), run
//! `ExecuteTask` on the executor while collecting its per-step feedback, ask the simulator's
//! judge what knot the rope holds, and draw the final rope.
//!
//! Used by `knot_trial` (and so `launch_scripts/sim_knot.sh`) and by the end-to-end tests.
#![warn(missing_docs)]

pub mod eval;
pub mod in_process;

use std::path::Path;
use std::time::Duration;

use futures::StreamExt;
use lfd_demonstrator::scenes::{StartLayout, StartState};
use lfd_msgs::geometry_msgs::Point;
use lfd_msgs::lfd::ExecuteTask;
use lfd_msgs::lfd::{ExecuteTaskFeedback, ExecuteTaskGoal, ExecuteTaskResult};
use lfd_msgs::sim::{SimGetRope, SimJudgeKnot, SimPerturb, SimReset, SimStep};
use lfd_msgs::sim::{
    SimGetRopeRequest, SimGetRopeResponse, SimJudgeKnotRequest, SimJudgeKnotResponse,
    SimPerturbRequest, SimPerturbResponse, SimResetRequest, SimResetResponse, SimStepRequest,
    SimStepResponse,
};
use lfd_ros::ros2_client::action::{ActionClient, GoalId, GoalStatusEnum};
use lfd_ros::ros2_client::Client;
use lfd_ros::{NodeRuntime, RuntimeError};

/// Why a trial could not be run (not: the knot was not tied).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrialError {
    /// A DDS call failed or timed out.
    #[error("{call}: {message}")]
    Call {
        /// The service or action.
        call: String,
        /// What happened.
        message: String,
    },
    /// The simulator refused a request.
    #[error("{call} refused: {message}")]
    Refused {
        /// The service.
        call: String,
        /// Its message.
        message: String,
    },
    /// The picture could not be written.
    #[error("cannot write the picture {path}: {message}")]
    Picture {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// The ROS runtime failed.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
}

/// Results of this crate.
pub type Result<T> = std::result::Result<T, TrialError>;

/// The command line of binary `name`: the ROS arguments (after `--ros-args`) and the
/// binary's own flags (`A`, parsed by clap from the rest).
///
/// # Errors
/// The exit code to end with: 2 after printing what was wrong, 0 after `--help`.
pub fn parse_command_line<A: clap::Parser>(
    name: &str,
) -> std::result::Result<(A, lfd_ros::RosArgs), std::process::ExitCode> {
    let ros = lfd_ros::RosArgs::parse(std::env::args().skip(1)).map_err(|e| {
        eprintln!("{name}: {e}");
        std::process::ExitCode::from(2)
    })?;
    let args = A::try_parse_from(std::iter::once(name.to_string()).chain(ros.other.clone()))
        .map_err(|e| {
            let _ = e.print();
            if e.use_stderr() {
                std::process::ExitCode::from(2)
            } else {
                std::process::ExitCode::SUCCESS
            }
        })?;
    Ok((args, ros))
}

/// Names the trial talks to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrialNames {
    /// The simulator node's name (its services are `<sim>/reset`, ...).
    pub sim: String,
    /// The executor's `ExecuteTask` action.
    pub execute_task: String,
}

impl Default for TrialNames {
    fn default() -> Self {
        Self {
            sim: "/sim".into(),
            execute_task: "/executor/execute_task".into(),
        }
    }
}

type ExecuteClient = ActionClient<ExecuteTaskGoal, ExecuteTaskResult, ExecuteTaskFeedback>;

/// The end of one `ExecuteTask` goal as the trial saw it.
#[derive(Debug, Clone)]
pub struct Execution {
    /// The goal's final status.
    pub status: GoalStatusEnum,
    /// Its result.
    pub result: ExecuteTaskResult,
    /// Every feedback message received, in order.
    pub feedback: Vec<ExecuteTaskFeedback>,
}

/// One step as the feedback reported it (the step's last feedback message).
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Step number.
    pub step: u32,
    /// Chosen demonstration ...
    pub demo_id: String,
    /// ... segment ...
    pub segment_index: u32,
    /// ... and its registration cost.
    pub cost: f64,
    /// Mini-segments of the segment.
    pub mini_segments: u32,
    /// The last phase reported.
    pub phase: String,
    /// Seconds: perception, lookup, transfer, planning, execution.
    pub times: [f64; 5],
}

impl std::fmt::Display for StepReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = &self.times;
        write!(
            f,
            "step {}: demo {} segment {} cost {:.2e} ({} mini-segments, {}) | perception {:.3} s, lookup {:.3} s, transfer {:.3} s, planning {:.3} s, execution {:.3} s",
            self.step,
            self.demo_id,
            self.segment_index,
            self.cost,
            self.mini_segments,
            self.phase,
            t[0],
            t[1],
            t[2],
            t[3],
            t[4]
        )
    }
}

/// The steps of an execution, from its feedback: one report per step, its last message.
///
/// # Example
/// ```
/// use lfd_msgs::lfd::ExecuteTaskFeedback;
/// let fb = |step, phase: &str, t| ExecuteTaskFeedback { step, phase: phase.into(), planning_time: t, ..Default::default() };
/// let steps = lfd_trial::steps(&[fb(0, "look", 0.0), fb(0, "execute", 0.2), fb(1, "look", 0.0)]);
/// assert_eq!(steps.len(), 2);
/// assert_eq!(steps[0].times[3], 0.2);
/// ```
pub fn steps(feedback: &[ExecuteTaskFeedback]) -> Vec<StepReport> {
    let mut out: Vec<StepReport> = Vec::new();
    for f in feedback {
        let r = StepReport {
            step: f.step,
            demo_id: f.demo_id.clone(),
            segment_index: f.segment_index,
            cost: f.cost,
            mini_segments: f.mini_segments,
            phase: f.phase.clone(),
            times: [
                f.perception_time,
                f.lookup_time,
                f.transfer_time,
                f.planning_time,
                f.execution_time,
            ],
        };
        match out.last_mut() {
            Some(last) if last.step == f.step => *last = r,
            _ => out.push(r),
        }
    }
    out
}

/// The median of each phase's time over `steps` (perception, lookup, transfer, planning,
/// execution); zeros for no steps.
pub fn median_times(steps: &[StepReport]) -> [f64; 5] {
    let mut out = [0.0; 5];
    for (k, o) in out.iter_mut().enumerate() {
        let mut v: Vec<f64> = steps.iter().map(|s| s.times[k]).collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        *o = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
    }
    out
}

/// The straight rope every standard demonstration starts from (the simulated demonstrator's
/// [`StartLayout`]: x = 0.60 m, y from −0.45 m), for a rope of `length` and `radius`.
pub fn straight_start(length: f64, radius: f64) -> Vec<[f64; 3]> {
    StartState::Standard.shape(&StartLayout::default(), length, radius)
}

/// The length of a rope's centerline (m).
pub fn rope_length(nodes: &[Point]) -> f64 {
    nodes
        .windows(2)
        .map(|w| {
            let (a, b) = (&w[0], &w[1]);
            ((b.x - a.x).powi(2) + (b.y - a.y).powi(2) + (b.z - a.z).powi(2)).sqrt()
        })
        .sum()
}

/// Draws a rope (top view beside front view, as `lfd sim` does) into a PNG file.
///
/// # Errors
/// [`TrialError::Picture`] if the rope has fewer than 2 nodes or the file cannot be written.
pub fn write_rope_png(rope: &SimGetRopeResponse, path: &Path, size: usize) -> Result<()> {
    let err = |m: String| TrialError::Picture {
        path: path.display().to_string(),
        message: m,
    };
    use lfd_sim::rope::{Rope, RopeParams};
    use lfd_sim::world::World;
    let n = rope.nodes.len();
    if n < 2 {
        return Err(err(format!("the rope has {n} nodes")));
    }
    let params = RopeParams {
        segments: n - 1,
        length: rope_length(&rope.nodes).max(1e-6),
        radius: rope.radius.max(1e-4),
        ..RopeParams::default()
    };
    let x: Vec<nalgebra::Vector3<f64>> = rope
        .nodes
        .iter()
        .map(|p| nalgebra::Vector3::new(p.x, p.y, p.z))
        .collect();
    let r = Rope {
        params,
        v: vec![nalgebra::Vector3::zeros(); n],
        pinned: vec![false; n],
        x,
    };
    // Grippers parked far out of the picture.
    let far = nalgebra::Isometry3::translation(0.0, 0.0, 100.0);
    let world = World::new(
        r,
        Default::default(),
        Default::default(),
        Default::default(),
        [far, far],
    );
    lfd_sim::render::snapshot(&world, size)
        .write_png(path)
        .map_err(|e| err(e.to_string()))
}

/// A trial client: the simulator's services and the executor's action on one node.
pub struct Trial {
    rt: NodeRuntime,
    reset: Client<SimResetRequest, SimResetResponse>,
    perturb: Client<SimPerturbRequest, SimPerturbResponse>,
    get_rope: Client<SimGetRopeRequest, SimGetRopeResponse>,
    judge: Client<SimJudgeKnotRequest, SimJudgeKnotResponse>,
    step: Client<SimStepRequest, SimStepResponse>,
    execute: ExecuteClient,
    names: TrialNames,
}

fn call_err(call: &str) -> impl Fn(RuntimeError) -> TrialError + '_ {
    move |e| TrialError::Call {
        call: call.to_string(),
        message: e.to_string(),
    }
}

const RESEND: Duration = Duration::from_secs(1);

/// [`TrialError::Refused`] for a reply of `call` that says it failed.
pub(crate) fn refused(call: &str, success: bool, message: &str) -> Result<()> {
    if success {
        Ok(())
    } else {
        Err(TrialError::Refused {
            call: call.into(),
            message: message.into(),
        })
    }
}

impl Trial {
    /// Creates the clients on `rt`'s node.
    ///
    /// # Errors
    /// An invalid name, or a client cannot be created.
    pub fn new(mut rt: NodeRuntime, names: TrialNames) -> Result<Self> {
        let s = |b: &str| format!("{}/{b}", names.sim.trim_end_matches('/'));
        let reset = rt.client::<SimReset>(&s("reset"))?;
        let perturb = rt.client::<SimPerturb>(&s("perturb"))?;
        let get_rope = rt.client::<SimGetRope>(&s("get_rope"))?;
        let judge = rt.client::<SimJudgeKnot>(&s("judge_knot"))?;
        let step = rt.client::<SimStep>(&s("step"))?;
        let execute = rt.action_client::<ExecuteTask>(&names.execute_task)?;
        Ok(Self {
            rt,
            reset,
            perturb,
            get_rope,
            judge,
            step,
            execute,
            names,
        })
    }

    /// The simulator's rope.
    ///
    /// # Errors
    /// No reply within `timeout`.
    pub async fn rope(&self, timeout: Duration) -> Result<SimGetRopeResponse> {
        lfd_ros::call::call_resending(
            &self.get_rope,
            SimGetRopeRequest::default(),
            timeout,
            RESEND,
        )
        .await
        .map_err(call_err("get_rope"))
    }

    /// Resets the scene with the rope along `shape`.
    ///
    /// # Errors
    /// No reply, or the simulator refused the shape.
    pub async fn reset(&self, shape: &[[f64; 3]], seed: i64, timeout: Duration) -> Result<()> {
        let req = SimResetRequest::along(shape, seed);
        let r = lfd_ros::call::call_resending(&self.reset, req, timeout, RESEND)
            .await
            .map_err(call_err("reset"))?;
        refused("reset", r.success, &r.message)?;
        Ok(())
    }

    /// Lays the rope out straight ([`straight_start`], the standard demonstrations' initial
    /// configuration), keeping the simulated rope's length.
    ///
    /// # Errors
    /// As [`Trial::rope`] and [`Trial::reset`].
    pub async fn reset_straight(&self, seed: i64, timeout: Duration) -> Result<()> {
        let rope = self.rope(timeout).await?;
        let shape = straight_start(rope_length(&rope.nodes), rope.radius);
        self.reset(&shape, seed, timeout).await
    }

    /// Lays the rope out along start layout `layout` ([`lfd_sim::layout`], for a rope with the
    /// simulator's nodes and radius on the default table), camera noise seed `seed`.
    ///
    /// # Returns
    /// The layout's kind.
    ///
    /// # Errors
    /// No reply, the simulator refused, or the layout does not fit.
    pub async fn reset_layout(
        &self,
        layout: u64,
        seed: i64,
        timeout: Duration,
    ) -> Result<lfd_sim::layout::LayoutKind> {
        let rope = self.rope(timeout).await?;
        let params = lfd_sim::rope::RopeParams {
            segments: rope.nodes.len().saturating_sub(1).max(1),
            length: rope_length(&rope.nodes),
            radius: rope.radius,
            ..Default::default()
        };
        let l = lfd_sim::layout::layout(
            layout,
            &params,
            &lfd_sim::world::TableParams::default(),
            &lfd_sim::scenario::Workspace::reach(),
        )
        .map_err(|e| TrialError::Refused {
            call: "layout".into(),
            message: e.to_string(),
        })?;
        self.reset(&l.shape, seed, timeout).await?;
        Ok(l.kind)
    }

    /// The paper's perturbation: `points` points dragged by `distance` (m) in directions drawn
    /// from `seed`.
    ///
    /// # Errors
    /// No reply, or the simulator refused.
    pub async fn perturb(
        &self,
        distance: f64,
        points: u32,
        seed: i64,
        timeout: Duration,
    ) -> Result<()> {
        let req = SimPerturbRequest {
            distance,
            points,
            seed,
            settle_time: 0.0,
        };
        // Not idempotent (it drags the rope again), so the first contact is made by a query.
        self.rope(timeout).await?;
        let r = lfd_ros::call::call(&self.perturb, req, timeout)
            .await
            .map_err(call_err("perturb"))?;
        refused("perturb", r.success, &r.message)?;
        Ok(())
    }

    /// Advances the simulation by `seconds` of simulated time (also while it stands still).
    ///
    /// # Errors
    /// No reply, or the simulator refused.
    pub async fn step(&self, seconds: f64, timeout: Duration) -> Result<()> {
        // Not idempotent: the first contact is made by a query.
        self.rope(timeout).await?;
        let r = lfd_ros::call::call(&self.step, SimStepRequest { duration: seconds }, timeout)
            .await
            .map_err(call_err("step"))?;
        refused("step", r.success, &r.message)?;
        Ok(())
    }

    /// What knot the rope holds now.
    ///
    /// # Errors
    /// No reply, or the judge could not judge.
    pub async fn judge(&self, timeout: Duration) -> Result<SimJudgeKnotResponse> {
        let r = lfd_ros::call::call_resending(
            &self.judge,
            SimJudgeKnotRequest::default(),
            timeout,
            RESEND,
        )
        .await
        .map_err(call_err("judge_knot"))?;
        refused("judge_knot", r.success, &r.message)?;
        Ok(r)
    }

    /// Sends an `ExecuteTask` goal (waiting up to `timeout` for the server).
    ///
    /// # Returns
    /// The goal's id.
    ///
    /// # Errors
    /// No server, no answer, or the goal was rejected.
    pub async fn send_goal(&self, goal: ExecuteTaskGoal, timeout: Duration) -> Result<GoalId> {
        let call = self.names.execute_task.clone();
        lfd_ros::action::wait_for_server(&self.execute, &self.rt.node, timeout)
            .await
            .map_err(|e| TrialError::Call {
                call: call.clone(),
                message: format!("no ExecuteTask server: {e}"),
            })?;
        self.probe(timeout).await?;
        let (id, resp) = tokio::time::timeout(timeout, self.execute.async_send_goal(goal))
            .await
            .map_err(|_| TrialError::Call {
                call: call.clone(),
                message: format!("no answer to the goal within {} s", timeout.as_secs_f64()),
            })?
            .map_err(|e| TrialError::Call {
                call: call.clone(),
                message: format!("cannot send the goal: {e:?}"),
            })?;
        if !resp.accepted {
            return Err(TrialError::Refused {
                call,
                message: "the goal was rejected".into(),
            });
        }
        Ok(id)
    }

    /// Makes first contact with the action server the way a resent query would: DDS
    /// discovery is not symmetric, so the reply to the first goal can be lost while the server
    /// has not yet matched this client. A goal the executor refuses at once (a task name with a
    /// control character: `INVALID_GOAL`, nothing runs) is sent until its result comes back,
    /// which proves both the goal and the result paths.
    async fn probe(&self, timeout: Duration) -> Result<()> {
        let deadline = tokio::time::Instant::now() + timeout;
        let probe = ExecuteTaskGoal {
            task: "\u{1}probe".into(),
            step_limit: 1,
        };
        loop {
            let attempt = async {
                let (id, resp) = self.execute.async_send_goal(probe.clone()).await.ok()?;
                if !resp.accepted {
                    return Some(());
                }
                self.execute.async_request_result(id).await.ok().map(|_| ())
            };
            if tokio::time::timeout(Duration::from_secs(2), attempt)
                .await
                .ok()
                .flatten()
                .is_some()
            {
                return Ok(());
            }
            if tokio::time::Instant::now() >= deadline {
                return Err(TrialError::Call {
                    call: self.names.execute_task.clone(),
                    message: format!("no answer to a goal within {} s", timeout.as_secs_f64()),
                });
            }
        }
    }

    /// Asks the executor to cancel goal `id`.
    ///
    /// # Errors
    /// No answer within `timeout`.
    pub async fn cancel(&self, id: GoalId, timeout: Duration) -> Result<()> {
        tokio::time::timeout(
            timeout,
            self.execute
                .async_cancel_goal(id, lfd_ros::ros2_client::builtin_interfaces::Time::ZERO),
        )
        .await
        .map_err(|_| TrialError::Call {
            call: self.names.execute_task.clone(),
            message: "no answer to the cancel request".into(),
        })?
        .map_err(|e| TrialError::Call {
            call: self.names.execute_task.clone(),
            message: format!("cannot cancel: {e:?}"),
        })?;
        Ok(())
    }

    /// Waits for goal `id`'s result (at most `timeout`), handing every feedback message to
    /// `on_feedback` as it arrives.
    ///
    /// # Errors
    /// No result in time.
    pub async fn wait(
        &self,
        id: GoalId,
        timeout: Duration,
        mut on_feedback: impl FnMut(&ExecuteTaskFeedback),
    ) -> Result<Execution> {
        let mut feedback = Vec::new();
        let mut stream = Box::pin(self.execute.feedback_stream(id));
        let result = self.execute.async_request_result(id);
        tokio::pin!(result);
        let deadline = tokio::time::sleep(timeout);
        tokio::pin!(deadline);
        loop {
            tokio::select! {
                Some(Ok(f)) = stream.next() => {
                    on_feedback(&f);
                    feedback.push(f);
                }
                r = &mut result => {
                    let (status, result) = r.map_err(|e| TrialError::Call {
                        call: self.names.execute_task.clone(),
                        message: format!("cannot get the result: {e:?}"),
                    })?;
                    // Feedback already delivered but not yet read.
                    while let Some(Some(Ok(f))) = futures::FutureExt::now_or_never(stream.next()) {
                        on_feedback(&f);
                        feedback.push(f);
                    }
                    return Ok(Execution { status, result, feedback });
                }
                _ = &mut deadline => {
                    return Err(TrialError::Call {
                        call: self.names.execute_task.clone(),
                        message: format!("no result within {} s", timeout.as_secs_f64()),
                    });
                }
            }
        }
    }

    /// The trial's node (e.g. for more clients in tests).
    pub fn runtime(&mut self) -> &mut NodeRuntime {
        &mut self.rt
    }
}
