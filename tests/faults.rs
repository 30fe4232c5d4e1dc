//! Faults over real DDS, every node a separate process: cancelling an `ExecuteTask` goal
//! stops the arms; killing trajopt or registration mid-task aborts the goal with an error that
//! names the missing service (within the executor's timeout for that call), leaves the robot
//! stopped, and once the node is restarted the next goal plans and executes again (a one-step
//! goal that ends at its step limit after executing a segment: the whole knot is not tied
//! reliably yet, see tests/knot.rs).
//!
//! Run inside a private network namespace (the README's test command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use futures::StreamExt;
use lfd_e2e::{record, runtime, scratch, serial, trial, Pipeline, WAIT};
use lfd_msgs::lfd::{ExecuteTaskGoal, ExecuteTaskResult};
use lfd_msgs::sensor_msgs::JointState;
use lfd_ros::ros2_client::action::{GoalId, GoalStatusEnum};
use lfd_trial::{Execution, Trial};

fn goal() -> ExecuteTaskGoal {
    ExecuteTaskGoal {
        task: "overhand_knot".into(),
        step_limit: 6,
    }
}

/// A goal of one step: after a restart, it must look, select, transfer, plan and execute.
fn one_step() -> ExecuteTaskGoal {
    ExecuteTaskGoal {
        task: "overhand_knot".into(),
        step_limit: 1,
    }
}

fn assert_one_step_executed(e: &Execution, what: &str) {
    assert_eq!(e.result.steps, 1, "{what}: {:?}", e.result);
    assert!(
        e.result.error_code == ExecuteTaskResult::STEP_LIMIT
            || e.result.error_code == ExecuteTaskResult::SUCCESSFUL,
        "{what}: {:?}",
        e.result
    );
    let last = e.feedback.last().expect("feedback");
    assert!(
        last.planning_time > 0.0 && last.execution_time > 0.0,
        "{what}: {last:?}"
    );
}

/// Waits until goal `id` reports phase `phase` at step `step`, then runs `action` once; returns
/// the goal's end.
async fn when_phase(
    t: &Trial,
    id: GoalId,
    step: u32,
    phase: &str,
    action: impl FnOnce(),
) -> Execution {
    let mut action = Some(action);
    t.wait(id, Duration::from_secs(600), |f| {
        if f.step == step && f.phase == phase {
            if let Some(a) = action.take() {
                a();
            }
        }
    })
    .await
    .unwrap()
}

/// The arm joints of two `/joint_states` messages at least one simulated second apart.
async fn arms_over_one_second(t: &mut Trial) -> (Vec<f64>, Vec<f64>) {
    let sub = t
        .runtime()
        .subscription::<JointState>("/joint_states", &lfd_ros::qos::reliable())
        .unwrap();
    let mut stream = Box::pin(sub.async_stream());
    let arm = |m: &JointState| -> Vec<f64> {
        m.name
            .iter()
            .zip(&m.position)
            .filter(|(n, _)| (n.starts_with("r_") || n.starts_with("l_")) && !n.contains("gripper"))
            .map(|(_, p)| *p)
            .collect()
    };
    let first = loop {
        if let Some(Ok((m, _))) = stream.next().await {
            break m;
        }
    };
    let t0 = first.header.stamp.as_secs_f64();
    // The sim stands still while idle (freeze_when_idle): let a simulated second pass.
    t.step(1.0, WAIT).await.unwrap();
    loop {
        if let Some(Ok((m, _))) = stream.next().await {
            if m.header.stamp.as_secs_f64() >= t0 + 1.0 {
                return (arm(&first), arm(&m));
            }
        }
    }
}

fn assert_still(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), 14, "{what}: 7 joints per arm");
    let moved = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        moved < 1e-6,
        "{what}: the arms moved {moved} rad in a simulated second"
    );
}

#[test]
fn cancel_and_killed_nodes_stop_the_robot_and_a_restart_recovers() {
    let _g = serial();
    let dir = scratch("faults");
    let domain = lfd_ros::testing::domain_id().unwrap();
    let mut p = Pipeline::start(
        domain,
        &dir.join("demos.db"),
        &[
            ("executor", "plan_timeout:=10.0"),
            ("executor", "transfer_timeout:=10.0"),
            ("executor", "resend_interval:=1.0"),
        ],
    );
    let out = record(domain, &["--demos", "1", "--seed", "1"]);
    assert!(out.contains("trefoil"), "{out}");
    let rt = runtime();
    let mut t = trial(domain);

    // 1. Cancel while the arms execute: CANCELED, and the arms stand still.
    let exec = rt.block_on(async {
        t.reset_straight(3, WAIT).await.unwrap();
        t.perturb(0.03, 5, 3, WAIT).await.unwrap();
        let id = t.send_goal(goal(), WAIT).await.unwrap();
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
        let wait = when_phase(&t, id, 0, "execute", move || {
            let _ = tx.send(());
        });
        tokio::pin!(wait);
        let mut sent = false;
        let exec = loop {
            tokio::select! {
                e = &mut wait => break e,
                Some(()) = rx.recv(), if !sent => {
                    t.cancel(id, WAIT).await.unwrap();
                    sent = true;
                }
            }
        };
        exec
    });
    assert_eq!(exec.status, GoalStatusEnum::Canceled, "{:?}", exec.result);
    assert_eq!(exec.result.error_code, ExecuteTaskResult::CANCELED);
    let (a, b) = rt.block_on(arms_over_one_second(&mut t));
    assert_still(&a, &b, "after cancel");

    // 2. Kill trajopt while the arms execute step 0: the next plan gets no reply, the goal
    //    aborts naming the service, the robot is stopped.
    let exec = kill_during(&rt, &mut t, &mut p, "trajopt");
    assert_eq!(exec.status, GoalStatusEnum::Aborted, "{:?}", exec.result);
    assert_eq!(
        exec.result.error_code,
        ExecuteTaskResult::PLANNING_FAILED,
        "{:?}",
        exec.result
    );
    assert!(
        exec.result
            .error_string
            .contains("/trajopt/plan_follow_trajectory did not answer: no reply within 10 s"),
        "{}",
        exec.result.error_string
    );
    let (a, b) = rt.block_on(arms_over_one_second(&mut t));
    assert_still(&a, &b, "after trajopt died");

    // 3. Restart trajopt: the next goal plans and executes a step from where the rope lies.
    p.spawn("trajopt");
    let exec = rt.block_on(after_restart(&t));
    assert_one_step_executed(&exec, "after restarting trajopt");

    // 4. The same with registration (the transfer of the next step gets no reply).
    let exec = kill_during(&rt, &mut t, &mut p, "registration");
    assert_eq!(exec.status, GoalStatusEnum::Aborted, "{:?}", exec.result);
    assert_eq!(
        exec.result.error_code,
        ExecuteTaskResult::PLANNING_FAILED,
        "{:?}",
        exec.result
    );
    assert!(
        exec.result
            .error_string
            .contains("/registration/transfer_trajectory did not answer: no reply within 10 s"),
        "{}",
        exec.result.error_string
    );
    let (a, b) = rt.block_on(arms_over_one_second(&mut t));
    assert_still(&a, &b, "after registration died");
    p.spawn("registration");
    let exec = rt.block_on(after_restart(&t));
    assert_one_step_executed(&exec, "after restarting registration");
}

/// The first one-step goal after a node restart. Until discovery has matched the restarted
/// node with the others, a goal executes nothing: a restarted trajopt answers "no
/// /joint_states message received yet" until its subscription has matched the driver's
/// publisher, and the executor's requests go unanswered ("did not answer") until the new
/// server has matched its client. Such a goal is sent again (at most 10 times).
async fn after_restart(t: &Trial) -> Execution {
    let mut tries = 0;
    loop {
        let id = t.send_goal(one_step(), WAIT).await.unwrap();
        let e = t.wait(id, Duration::from_secs(600), |_| {}).await.unwrap();
        tries += 1;
        let err = &e.result.error_string;
        if tries < 10
            && e.result.steps == 0
            && (err.contains("no /joint_states message received yet")
                || err.contains("did not answer"))
        {
            continue;
        }
        return e;
    }
}

/// Resets and perturbs the rope, sends a goal and kills `node` as soon as step 0 executes;
/// returns the goal's end.
fn kill_during(
    rt: &tokio::runtime::Runtime,
    t: &mut Trial,
    p: &mut Pipeline,
    node: &'static str,
) -> Execution {
    rt.block_on(async {
        t.reset_straight(3, WAIT).await.unwrap();
        t.perturb(0.03, 5, 3, WAIT).await.unwrap();
        let id = t.send_goal(goal(), WAIT).await.unwrap();
        let mut p = Some(p);
        when_phase(t, id, 0, "execute", || {
            if let Some(p) = p.take() {
                p.kill(node);
            }
        })
        .await
    })
}
