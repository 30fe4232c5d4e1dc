//! The policy loop of paper §4, without DDS: each step looks, chooses the nearest
//! demonstration segment by registration cost (eq. 12), transfers its tool poses onto the
//! current rope (eq. 3–4), splits it at its gripper events into mini-segments and, for each,
//! sets the grippers as demonstrated, plans the moving arms and executes them. The task ends
//! with success once a segment marked "done" has been executed (or is the nearest and has no
//! motion), and fails after the step limit.
//!
//! The robot is behind the [`Robot`] trait: over DDS (`lfd_executor::dds`) or in-process
//! (registration, trajopt and the simulator as libraries, in `lfd_trial`). The policy owns
//! the decisions (what to call, in which order, what ends a goal with which result code) and
//! cancellation: a cancel wins over any call in flight, and one during the grippers or the
//! arms also calls [`Robot::stop`].

use std::time::Instant;

use lfd_cloud::crossings::{count_crossings, CrossingParams};
use lfd_msgs::lfd::{ExecuteTaskFeedback, ExecuteTaskGoal};
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::trajectory_msgs::JointTrajectory;
use lfd_robot::pr2::Arm;
use lfd_ros::goals::canceled;
use tokio::sync::{mpsc, watch};

use crate::error::{ExecutorError, Result};
use crate::fit::fit_to_scene;
use crate::history::{History, Jaws, Miss, MissRun};
use crate::segment::{plan_request, reversed, split_mini_segments, waypoints, ArmConfig};
use crate::select::{choose, passed_over_because, Candidate, Choice, Executed, Limits};
use crate::strand::NarrowGrasp;

pub use crate::outcome::{check_goal, task_result, Failure, Outcome};
pub use crate::reach::short_grasp;
pub use crate::robot::{CallError, CallResult, GripperGoal, Look, Plan, Robot, Segment};
pub use crate::settings::PolicyConfig;

/// The crossings `cloud` shows ([`count_crossings`]); `None` when it does not decode.
fn crossings_in(cloud: &PointCloud2, params: &CrossingParams) -> Option<usize> {
    lfd_msgs::point_cloud2::decode(cloud)
        .ok()
        .map(|c| count_crossings(&c.points, params))
}

/// Seconds each phase of one step took (reported in the feedback and the log).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepTimes {
    /// Getting the rope cloud.
    pub perception: f64,
    /// Finding the nearest segment (and fetching it).
    pub lookup: f64,
    /// Transferring the tool poses.
    pub transfer: f64,
    /// Planning (all mini-segments).
    pub planning: f64,
    /// Executing (arms and grippers).
    pub execution: f64,
}

/// How a step ended.
enum StepEnd {
    /// The nearest segment is a "done" state without motion: nothing executed.
    Done(String),
    /// The look after the step limit found no "done" state.
    Limit,
    /// A segment marked "done" was executed.
    ExecutedDone(String),
    /// A segment was executed; go on.
    Continue,
}

fn secs_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

/// The policy loop over a [`Robot`].
pub struct Policy<'a, R> {
    robot: &'a R,
    config: &'a PolicyConfig,
}

impl<'a, R: Robot> Policy<'a, R> {
    /// The policy of `config` driving `robot`.
    pub fn new(robot: &'a R, config: &'a PolicyConfig) -> Self {
        Self { robot, config }
    }

    /// Runs one goal: steps until a "done" segment, the step limit, an error or a cancel.
    /// Feedback goes to `feedback`.
    ///
    /// # Errors
    /// The [`Failure`]: the error (with its result code) and the steps executed before.
    pub async fn run_goal(
        &self,
        goal: &ExecuteTaskGoal,
        mut cancel: watch::Receiver<bool>,
        feedback: mpsc::UnboundedSender<ExecuteTaskFeedback>,
    ) -> std::result::Result<Outcome, Failure> {
        let limit = if goal.step_limit == 0 {
            self.config.step_limit
        } else {
            goal.step_limit
        };
        let mut steps = 0u32;
        let mut history = History {
            grippers: vec![None; self.config.arms.len()],
            last: None,
            missed: None,
            miss_run: None,
            stepped_back: false,
        };
        // `limit` steps, then one more look: a knot the last step tied is "done" too.
        for step in 0..=limit {
            let fut = self.step(
                goal,
                step,
                step == limit,
                &mut history,
                &mut cancel,
                &feedback,
            );
            match fut.await {
                Ok(StepEnd::Done(message)) => return Ok(Outcome { steps, message }),
                Ok(StepEnd::Limit) => break,
                Ok(StepEnd::ExecutedDone(message)) => {
                    return Ok(Outcome {
                        steps: steps + 1,
                        message,
                    })
                }
                Ok(StepEnd::Continue) => steps += 1,
                Err(error) => return Err(Failure { error, steps }),
            }
        }
        Err(Failure {
            error: ExecutorError::StepLimit(steps),
            steps,
        })
    }

    /// A robot call, abandoned on cancel; its failure becomes the phase's error through
    /// `phase` (for [`CallError::NoReply`] and [`CallError::Refused`]).
    async fn call<T>(
        &self,
        call: impl std::future::Future<Output = CallResult<T>>,
        cancel: &mut watch::Receiver<bool>,
        phase: impl FnOnce(CallError) -> ExecutorError,
    ) -> Result<T> {
        self.cancellable(call, cancel).await?.map_err(|e| match e {
            CallError::Error(e) => e,
            other => phase(other),
        })
    }

    /// A robot call's own result, abandoned on cancel ([`ExecutorError::Canceled`]).
    async fn cancellable<T>(
        &self,
        call: impl std::future::Future<Output = CallResult<T>>,
        cancel: &mut watch::Receiver<bool>,
    ) -> Result<CallResult<T>> {
        tokio::select! {
            r = call => Ok(r),
            _ = canceled(cancel) => Err(ExecutorError::Canceled),
        }
    }

    /// A call that commands the robot: on cancel the robot is stopped.
    async fn command<T>(
        &self,
        call: impl std::future::Future<Output = CallResult<T>>,
        cancel: &mut watch::Receiver<bool>,
    ) -> Result<T> {
        let r = self
            .call(call, cancel, message(ExecutorError::Execution))
            .await;
        if matches!(r, Err(ExecutorError::Canceled)) {
            self.robot.stop().await;
        }
        r
    }

    /// Logs why `choice` is not simply the nearest segment.
    fn log_choice(&self, step: u32, choice: &Choice, last: Option<&Executed>) {
        let c = self.config;
        if let Some(far) = &choice.too_far {
            log::info!(
                "step {step}: the nearest standard segment, {} segment {}, costs {:.3e}, above recovery_above_cost {:.3e}: a corrective segment first",
                far.demo_id,
                far.segment_index,
                far.cost,
                c.recovery_above_cost
            );
        }
        if let Some(fix) = &choice.resumed_over {
            log::info!(
                "step {step}: the nearest segment, {} segment {} at cost {:.3e}, is corrective: the knot under way resumes with {} segment {} at {:.3e} (resume_margin {})",
                fix.demo_id,
                fix.segment_index,
                fix.cost,
                choice.chosen.demo_id,
                choice.chosen.segment_index,
                choice.chosen.cost,
                c.resume_margin
            );
        }
        for d in &choice.passed_over {
            log::warn!(
                "step {step}: passing over {} segment {} at cost {:.3e}: {}",
                d.demo_id,
                d.segment_index,
                d.cost,
                passed_over_because(d, last, &self.limits())
            );
        }
    }

    /// The choice's limits, from the settings.
    fn limits(&self) -> Limits {
        let c = self.config;
        Limits {
            done_max_cost: c.done_max_cost,
            recovery_above_cost: c.recovery_above_cost,
            skip_ahead: c.skip_ahead,
            done_after_max_cost: c.done_after_max_cost,
            resume_margin: c.resume_margin,
        }
    }

    /// One step; with `only_look` (after the step limit), it ends at the choice: "done" or
    /// [`StepEnd::Limit`], and its feedback is only a "done" state's.
    async fn step(
        &self,
        goal: &ExecuteTaskGoal,
        step: u32,
        only_look: bool,
        history: &mut History,
        cancel: &mut watch::Receiver<bool>,
        feedback: &mpsc::UnboundedSender<ExecuteTaskFeedback>,
    ) -> Result<StepEnd> {
        let c = self.config;
        let robot = self.robot;
        let History {
            grippers,
            last,
            missed,
            miss_run,
            stepped_back,
        } = history;
        // The grasp the last step missed, if any (retried below when the same segment runs).
        let retry = missed.take();
        let mut times = StepTimes::default();
        let mut fb = ExecuteTaskFeedback {
            step,
            phase: "look".into(),
            ..Default::default()
        };
        // The look after the step limit reports only a "done" state it finds.
        let send = |fb: &ExecuteTaskFeedback, times: &StepTimes| {
            if only_look && fb.phase != "done" {
                return;
            }
            let mut f = fb.clone();
            f.perception_time = times.perception;
            f.lookup_time = times.lookup;
            f.transfer_time = times.transfer;
            f.planning_time = times.planning;
            f.execution_time = times.execution;
            let _ = feedback.send(f);
        };
        send(&fb, &times);

        // 1. Look.
        let t = Instant::now();
        let look = self
            .call(robot.look(), cancel, message(ExecutorError::Perception))
            .await?;
        times.perception = secs_since(t);
        let scene = look.cloud;
        log::info!(
            "step {step}: looked at the camera frame of {:.3} s ({} rope points)",
            scene.header.stamp.as_nanos() as f64 * 1e-9,
            look.num_points
        );

        // 2. Select: the nearest segment by registration cost (eq. 12).
        fb.phase = "select".into();
        send(&fb, &times);
        let t = Instant::now();
        let ranking = self
            .call(
                robot.nearest(&scene, &goal.task),
                cancel,
                message(ExecutorError::NoDemo),
            )
            .await?;
        let limits = self.limits();
        // "Done" states the rope's crossings rule out (`done_crossings`): their places in the
        // ranking, and the crossings the scene shows (counted once, when first needed).
        let mut ruled_out: Vec<usize> = Vec::new();
        let mut seen: Option<Option<usize>> = None;
        // Segments passed over in this step for a grasp out of its arm's reach or a plan refused.
        let mut passes: u32 = 0;
        // The planning error of the last segment passed over as unplannable: the goal's error
        // if no segment is left to try.
        let mut refused: Option<ExecutorError> = None;
        let stepped_back_before = *stepped_back;
        let (demo_id, segment_index, cost, is_done, mini_segments) = 'choose: loop {
            let (choice, seg) = loop {
                let ranked: Vec<Candidate> = ranking
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| !ruled_out.contains(k))
                    .map(|(_, r)| r.clone())
                    .collect();
                let choice = match choose(&ranked, &limits, last.as_ref(), &goal.task) {
                    Ok(choice) => choice,
                    Err(e) => return Err(refused.take().unwrap_or(e)),
                };
                if choice.chosen.is_done && !c.done_after_step_back && *stepped_back {
                    if let Some(k) = ranking.iter().position(|r| *r == choice.chosen) {
                        log::warn!(
                        "step {step}: passing over {} segment {}, a \"done\" state at cost {:.3e}: the goal went back to an earlier step (done_after_step_back is off)",
                        choice.chosen.demo_id,
                        choice.chosen.segment_index,
                        choice.chosen.cost
                    );
                        ruled_out.push(k);
                        continue;
                    }
                }
                if let Some(run) = miss_run
                    .as_ref()
                    .filter(|r| r.rules_out(&choice.chosen, c.max_repeated_misses))
                {
                    if let Some(k) = ranking.iter().position(|r| *r == choice.chosen) {
                        log::warn!(
                        "step {step}: passing over {} segment {} at cost {:.3e}: its grasp missed on the last {} steps (max_repeated_misses)",
                        run.demo_id,
                        run.segment_index,
                        choice.chosen.cost,
                        run.steps
                    );
                        ruled_out.push(k);
                        continue;
                    }
                }
                let (demo_id, segment_index) =
                    (&choice.chosen.demo_id, choice.chosen.segment_index);
                let seg = self
                    .call(robot.segment(demo_id, segment_index), cancel, |e| {
                        ExecutorError::NoDemo(match e {
                            CallError::Refused(m) => {
                                format!("{demo_id} segment {segment_index}: {m}")
                            }
                            CallError::NoReply(m) => m,
                            CallError::Error(e) => e.to_string(),
                        })
                    })
                    .await?;
                if choice.chosen.is_done && c.done_crossings {
                    let params = CrossingParams {
                        rise: c.crossing_rise,
                        ..CrossingParams::default()
                    };
                    let scene_crossings =
                        *seen.get_or_insert_with(|| crossings_in(&scene, &params));
                    if let (Some(seen), Some(shown)) =
                        (scene_crossings, crossings_in(&seg.look, &params))
                    {
                        if seen < shown {
                            log::warn!(
                            "step {step}: passing over {demo_id} segment {segment_index}, a \"done\" state at cost {:.3e}: the rope shows {seen} crossings, its look {shown}",
                            choice.chosen.cost
                        );
                            if let Some(k) = ranking.iter().position(|r| *r == choice.chosen) {
                                ruled_out.push(k);
                                continue;
                            }
                        }
                    }
                }
                break (choice, seg);
            };
            self.log_choice(step, &choice, last.as_ref());
            if choice.chosen.is_recovery {
                *stepped_back = false;
            } else if last
                .as_ref()
                .is_some_and(|e| choice.chosen.segment_index < e.segment_index)
            {
                *stepped_back = true;
            }
            let Candidate {
                demo_id,
                segment_index,
                cost,
                is_done,
                ..
            } = choice.chosen.clone();
            fb.demo_id = demo_id.clone();
            fb.segment_index = segment_index;
            fb.cost = cost;
            // The runners-up, for the log (the passed-over "done" states among them).
            let alternatives: Vec<String> = ranking
                .iter()
                .enumerate()
                .filter(|(k, a)| {
                    **a != choice.chosen
                        && !choice.passed_over.contains(a)
                        && !ruled_out.contains(k)
                })
                .map(|(_, a)| a)
                .take(3)
                .map(|a| format!("{}/{} {:.2e}", a.demo_id, a.segment_index, a.cost))
                .collect();
            log::info!(
                "step {step}: chose {demo_id} segment {segment_index} cost {cost:.2e}{}{}",
                if is_done { " (done)" } else { "" },
                if alternatives.is_empty() {
                    String::new()
                } else {
                    format!("; next {}", alternatives.join(", "))
                }
            );
            times.lookup = secs_since(t);
            let motion = &seg.motion;
            let mini = split_mini_segments(motion, &c.arms, c.closed_below, c.moved_threshold);
            fb.mini_segments = mini.len() as u32;
            if is_done && mini.iter().all(|m| !m.moving.iter().any(|&x| x)) {
                fb.phase = "done".into();
                send(&fb, &times);
                return Ok(StepEnd::Done(format!(
                "the nearest segment ({demo_id} segment {segment_index}, cost {cost:.2e}) is a \"done\" state"
            )));
            }
            if only_look {
                return Ok(StepEnd::Limit);
            }

            // 3. Transfer the tool poses (eq. 3–4).
            fb.phase = "transfer".into();
            send(&fb, &times);
            let t = Instant::now();
            let mut transferred = self
                .call(
                    robot.transfer(&seg, &scene),
                    cancel,
                    message(ExecutorError::Transfer),
                )
                .await?;
            times.transfer = secs_since(t);
            let frames = motion.tool_frames.len();
            if transferred.len() != frames || transferred.iter().any(|p| p.len() != motion.len()) {
                return Err(ExecutorError::Transfer(format!(
                    "the transfer returned {} trajectories for {frames} tool frames of {} poses",
                    transferred.len(),
                    motion.len()
                )));
            }
            let retried = retry
                .as_ref()
                .filter(|r| r.demo_id == demo_id && r.segment_index == segment_index)
                .map(|r| (r.frame, r.grasp));
            let narrowed = fit_to_scene(c, step, &seg, &scene, retried, &mut transferred);
            robot.show(&scene, &seg, &transferred);

            // 4. Mini-segments: grippers as demonstrated, then plan and execute the moving arms.
            // The plans executed since the step looked, while every gripper was open: the way
            // back after a missed grasp (none once something was carried).
            let mut approach: Vec<(Vec<&ArmConfig>, JointTrajectory)> = Vec::new();
            let mut carried = false;
            for (k, m) in mini.iter().enumerate() {
                fb.mini_segment = k as u32;
                for (i, arm) in c.arms.iter().enumerate() {
                    let Some(closed) = m.closed[i] else { continue };
                    let was_closed = grippers[i].map(|j| j.closed);
                    if was_closed == Some(closed) || (was_closed.is_none() && !closed) {
                        continue;
                    }
                    if let Some(f) = motion.tool_index(arm) {
                        let (d, p) = (
                            &motion.tool_poses_ft[f][m.start].position,
                            &transferred[f][m.start].position,
                        );
                        log::info!(
                        "step {step}: mini-segment {k}: {} gripper {} at ({:.3}, {:.3}, {:.3}) (demonstration: ({:.3}, {:.3}, {:.3}))",
                        arm.arm,
                        if closed { "closes" } else { "opens" },
                        p.x, p.y, p.z, d.x, d.y, d.z
                    );
                    }
                }
                let t = Instant::now();
                let (commands, jaws) = self.gripper_goals(m, grippers, motion, &narrowed);
                if !commands.is_empty() {
                    let openings = self.command(robot.grippers(&commands), cancel).await?;
                    for (g, j) in commands.iter().zip(&jaws) {
                        if let Some(i) = c.arms.iter().position(|a| a.arm == g.arm) {
                            grippers[i] = Some(*j);
                        }
                    }
                    let missed_arms: Vec<Arm> = commands
                        .iter()
                        .zip(&jaws)
                        .zip(openings.iter().chain(std::iter::repeat(&f64::INFINITY)))
                        .filter(|((_, j), &o)| {
                            j.closed && c.grasp_min_opening > 0.0 && o < c.grasp_min_opening
                        })
                        .map(|((g, _), _)| g.arm)
                        .collect();
                    if !missed_arms.is_empty() {
                        // Carrying nothing round would only drag the rope about: let go, and
                        // look again at the next step.
                        times.execution += secs_since(t);
                        log::warn!(
                        "step {step}: mini-segment {k} of {demo_id} segment {segment_index}: the {} gripper closed on nothing (below {:.3} m); releasing and looking again",
                        missed_arms.iter().map(|a| a.to_string()).collect::<Vec<_>>().join(" and "),
                        c.grasp_min_opening
                    );
                        let release: Vec<GripperGoal> = c
                            .arms
                            .iter()
                            .zip(grippers.iter())
                            .filter(|(_, j)| j.is_some_and(|j| j.closed))
                            .map(|(a, _)| GripperGoal {
                                arm: a.arm,
                                position: RELEASE_OPENING,
                                max_effort: 0.0,
                            })
                            .collect();
                        if !release.is_empty() {
                            self.command(robot.grippers(&release), cancel).await?;
                            for g in &release {
                                if let Some(i) = c.arms.iter().position(|a| a.arm == g.arm) {
                                    grippers[i] = Some(Jaws {
                                        position: g.position,
                                        closed: false,
                                    });
                                }
                            }
                        }
                        if c.miss_retreat && !carried && !approach.is_empty() {
                            // An open gripper left over the rope hides it from the next look,
                            // and the same transfer would miss again.
                            log::info!(
                            "step {step}: going back along the approach ({} plans) before looking again",
                            approach.len()
                        );
                            let t = Instant::now();
                            for (arms, plan) in approach.iter().rev() {
                                self.command(robot.execute(arms, &reversed(plan)), cancel)
                                    .await?;
                            }
                            times.execution += secs_since(t);
                        }
                        *last = Some(Executed {
                            demo_id: demo_id.clone(),
                            segment_index,
                            complete: false,
                            cost,
                        });
                        *miss_run = Some(MissRun::after(miss_run.take(), &demo_id, segment_index));
                        *missed = c
                            .arms
                            .iter()
                            .find(|a| missed_arms.contains(&a.arm))
                            .and_then(|a| motion.tool_index(a))
                            .map(|frame| Miss {
                                demo_id: demo_id.clone(),
                                segment_index,
                                frame,
                                grasp: m.start,
                            });
                        fb.phase = "missed".into();
                        send(&fb, &times);
                        return Ok(StepEnd::Continue);
                    }
                }
                times.execution += secs_since(t);
                let moving = m.moving_arms(&c.arms);
                if moving.is_empty() {
                    continue;
                }
                fb.phase = "plan".into();
                send(&fb, &times);
                let t = Instant::now();
                let idx = waypoints(&motion.times_t, m.start, m.end, c.max_waypoints);
                let req = plan_request(
                    motion,
                    &transferred,
                    &moving,
                    &idx,
                    c.pose_weight,
                    c.collision_margin,
                )?;
                let moved = carried || !approach.is_empty();
                // Before anything moved in this step, a segment the planner refuses gives way
                // to the next in the ranking, from the same look (as one out of reach, below).
                let may_pass = !moved && passes < c.max_reach_passes;
                let planned = self.cancellable(robot.plan(req), cancel).await?;
                times.planning += secs_since(t);
                let Plan {
                    trajectory: plan,
                    end_position_errors,
                } = match planned {
                    Ok(p) => p,
                    Err(CallError::Refused(m)) => {
                        let error = ExecutorError::Planning(format!(
                            "mini-segment {k} of {demo_id} segment {segment_index}: {m}"
                        ));
                        let i = ranking.iter().position(|r| *r == choice.chosen);
                        match i.filter(|_| may_pass && c.pass_over_unplannable) {
                            Some(i) => {
                                log::warn!(
                                "step {step}: passing over {demo_id} segment {segment_index} at cost {cost:.3e}: mini-segment {k} cannot be planned: {m}"
                            );
                                passes += 1;
                                ruled_out.push(i);
                                *stepped_back = stepped_back_before;
                                refused = Some(error);
                                continue 'choose;
                            }
                            None => return Err(error),
                        }
                    }
                    Err(CallError::NoReply(m)) => return Err(ExecutorError::Planning(m)),
                    Err(CallError::Error(e)) => return Err(e),
                };
                // Before anything moved in this step, a segment whose grasp its arm does not
                // reach (the plan of the approach ends short of it) would close on nothing: it
                // gives way to the next in the ranking, from the same look.
                if may_pass && c.grasp_reach_tolerance > 0.0 {
                    let short = mini.get(k + 1).and_then(|next| {
                        let holding: Vec<bool> = grippers
                            .iter()
                            .map(|j| j.is_some_and(|j| j.closed))
                            .collect();
                        short_grasp(&c.arms, &moving, next, &holding, &end_position_errors)
                            .filter(|(_, d)| *d > c.grasp_reach_tolerance)
                    });
                    if let (Some((arm, d)), Some(i)) =
                        (short, ranking.iter().position(|r| *r == choice.chosen))
                    {
                        log::warn!(
                        "step {step}: passing over {demo_id} segment {segment_index} at cost {cost:.3e}: the {arm} arm's approach ends {d:.3} m short of its grasp (mini-segment {}; grasp_reach_tolerance {:.3} m)",
                        k + 1,
                        c.grasp_reach_tolerance
                    );
                        passes += 1;
                        ruled_out.push(i);
                        *stepped_back = stepped_back_before;
                        continue 'choose;
                    }
                }
                fb.phase = "execute".into();
                fb.planned = plan.clone();
                send(&fb, &times);
                let t = Instant::now();
                let r = self.command(robot.execute(&moving, &plan), cancel).await;
                times.execution += secs_since(t);
                r?;
                if grippers.iter().any(|j| j.is_some_and(|j| j.closed)) {
                    carried = true;
                } else if !carried {
                    approach.push((moving, plan));
                }
            }
            break 'choose (demo_id, segment_index, cost, is_done, mini.len());
        };
        *last = Some(Executed {
            demo_id: demo_id.clone(),
            segment_index,
            complete: true,
            cost,
        });
        *miss_run = None;
        fb.phase = if is_done { "done" } else { "execute" }.into();
        send(&fb, &times);
        log::info!(
            "step {step}: executed {demo_id} segment {segment_index} (cost {cost:.2e}, {} mini-segments): perception {:.3} s, lookup {:.3} s, transfer {:.3} s, planning {:.3} s, execution {:.3} s",
            mini_segments,
            times.perception,
            times.lookup,
            times.transfer,
            times.planning,
            times.execution
        );
        if is_done {
            Ok(StepEnd::ExecutedDone(format!(
                "executed the \"done\" segment {demo_id} segment {segment_index}"
            )))
        } else {
            Ok(StepEnd::Continue)
        }
    }

    /// The gripper commands of mini-segment `m`: every gripper whose demonstrated state
    /// differs from its last command. An open gripper whose next grasp is in `narrowed` opens
    /// only as wide as that says. Each command comes with the history's record of it.
    fn gripper_goals(
        &self,
        m: &crate::segment::MiniSegment,
        last: &[Option<Jaws>],
        motion: &crate::segment::DemoMotion,
        narrowed: &[NarrowGrasp],
    ) -> (Vec<GripperGoal>, Vec<Jaws>) {
        let c = self.config;
        (0..c.arms.len())
            .filter_map(|i| {
                let closed = m.closed[i]?;
                let position = if closed {
                    c.gripper_closed_position
                } else {
                    // The grasp this opening is for: the arm's next close.
                    let frame = motion.tool_index(&c.arms[i]);
                    let next = frame.and_then(|f| {
                        (m.end..motion.len()).find(|&t| {
                            motion.grippers_tf[t]
                                .get(f)
                                .is_some_and(|g| *g < c.closed_below)
                        })
                    });
                    let demonstrated = m.opening[i].max(c.closed_below);
                    narrowed
                        .iter()
                        .find(|g| Some(g.frame) == frame && Some(g.grasp) == next)
                        .map_or(demonstrated, |g| g.opening.min(demonstrated))
                };
                let jaws = Jaws { position, closed };
                if last[i]
                    .is_some_and(|j| j.closed == closed && (j.position - position).abs() < 1e-4)
                {
                    return None;
                }
                Some((
                    GripperGoal {
                        arm: c.arms[i].arm,
                        position,
                        max_effort: if closed { c.gripper_max_effort } else { 0.0 },
                    },
                    jaws,
                ))
            })
            .unzip()
    }
}

/// The opening a gripper is released to after a missed grasp (m).
pub const RELEASE_OPENING: f64 = 0.08;

/// The phase error of a [`CallError`] that carries only a message.
fn message(phase: fn(String) -> ExecutorError) -> impl FnOnce(CallError) -> ExecutorError {
    move |e| match e {
        CallError::NoReply(m) | CallError::Refused(m) => phase(m),
        CallError::Error(e) => e,
    }
}
