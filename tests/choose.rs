//! Several demonstrations in the library, over real DDS with every node a separate process: the
//! simulated demonstrator records two overhand knots (the second from a moved and turned
//! start); the executor must choose among their eight segments by registration cost (paper
//! eq. 12) and stop at a "done" segment.
//!
//! 1. The rope the second demonstration left tied, perturbed by the paper's protocol
//!    (d_pert = 1 cm, fixed seed): `ExecuteTask` succeeds at step 0 on a "done" segment.
//! 2. The straight start rope perturbed by d_pert = 3 cm: the nearest segment is a first
//!    segment (index 0, of either demonstration), which the executor transfers, plans and
//!    executes (step limit 1, so the goal then ends `STEP_LIMIT`).
//! 3. The rope draped (where a demonstration's segment 2, the thread, starts), perturbed by
//!    1 cm: the executor chooses a segment 2 by cost, transfers, plans and executes the
//!    thread, looks again, finds a "done" segment nearest and succeeds; the judge sees a
//!    trefoil.
//!
//! Run inside a private network namespace (the README's test command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use lfd_e2e::{
    demonstrated_rope, record, run_knot_goal, runtime, scratch, serial, trial, Pipeline, WAIT,
};
use lfd_msgs::lfd::ExecuteTaskResult;
use lfd_ros::ros2_client::action::GoalStatusEnum;

#[test]
fn the_executor_chooses_among_demonstrations_by_cost_and_stops_at_done() {
    let _g = serial();
    // The scene of part 3, computed before the nodes start.
    let draped = demonstrated_rope(2);
    let dir = scratch("choose");
    let domain = lfd_ros::testing::domain_id().unwrap();
    let _p = Pipeline::start(domain, &dir.join("demos.db"), &[]);
    let out = record(domain, &["--demos", "2", "--seed", "1"]);
    println!("{out}");
    let kept: Vec<&str> = out.lines().filter(|l| l.contains("trefoil")).collect();
    assert_eq!(kept.len(), 2, "{out}");

    let rt = runtime();
    let t = trial(domain);
    rt.block_on(async {
        // 1. The knot as the last demonstration left it, perturbed a little.
        let verdict = t.judge(WAIT).await.unwrap();
        assert_eq!(
            (verdict.kind.as_str(), verdict.tightened_kind.as_str()),
            ("trefoil", "trefoil"),
            "{verdict:?}"
        );
        t.perturb(0.01, 5, 3, WAIT).await.unwrap();
        let (exec, s) = run_knot_goal(&t, 4, Duration::from_secs(600), "knot scene: ").await;
        assert_eq!(exec.status, GoalStatusEnum::Succeeded, "{:?}", exec.result);
        assert_eq!(exec.result.error_code, ExecuteTaskResult::SUCCESSFUL);
        assert_eq!(exec.result.steps, 0, "{:?}", exec.result);
        let last = s.last().expect("feedback of step 0");
        assert_eq!(last.phase, "done", "{last}");
        assert_eq!(
            last.segment_index, 3,
            "the knot's last segment is its done state: {last}"
        );
        assert!(last.demo_id.starts_with("demo-"), "{last}");
        assert!(last.cost > 0.0 && last.cost.is_finite(), "{last}");
        // Below the executor's done_max_cost, or it would not have stopped.
        println!("knot scene: the done state's cost {:.3e}", last.cost);
        assert!(last.cost <= 1.5e-4, "{last}");

        // 2. The start rope, perturbed: a first segment, executed.
        t.reset_straight(3, WAIT).await.unwrap();
        t.perturb(0.03, 5, 3, WAIT).await.unwrap();
        let (exec, s) = run_knot_goal(&t, 1, Duration::from_secs(600), "start scene: ").await;
        assert_eq!(exec.status, GoalStatusEnum::Aborted, "{:?}", exec.result);
        assert_eq!(
            exec.result.error_code,
            ExecuteTaskResult::STEP_LIMIT,
            "{:?}",
            exec.result
        );
        assert_eq!(exec.result.steps, 1, "{:?}", exec.result);
        let first = s.first().expect("feedback of step 0");
        assert_eq!(first.segment_index, 0, "{first}");
        assert!(first.mini_segments >= 3, "{first}");
        assert!(first.times[3] > 0.0 && first.times[4] > 0.0, "{first}");

        // 3. The draped rope, perturbed: a segment 2 (the thread), executed, then "done".
        t.reset(&draped, 3, WAIT).await.unwrap();
        t.perturb(0.01, 5, 3, WAIT).await.unwrap();
        let (exec, s) = run_knot_goal(&t, 4, Duration::from_secs(600), "draped: ").await;
        assert_eq!(exec.status, GoalStatusEnum::Succeeded, "{:?}", exec.result);
        assert_eq!(exec.result.error_code, ExecuteTaskResult::SUCCESSFUL);
        assert_eq!(exec.result.steps, 1, "{:?}", exec.result);
        let first = s.first().expect("feedback of step 0");
        assert_eq!(first.step, 0, "{first}");
        assert_eq!(first.segment_index, 2, "the thread: {first}");
        assert!(first.mini_segments >= 3, "{first}");
        let last = s.last().expect("feedback of step 1");
        assert_eq!((last.step, last.phase.as_str()), (1, "done"), "{last}");
        assert_eq!(last.segment_index, 3, "{last}");
        let verdict = t.judge(WAIT).await.unwrap();
        assert_eq!(
            (verdict.kind.as_str(), verdict.tightened_kind.as_str()),
            ("trefoil", "trefoil"),
            "after the thread: {verdict:?}"
        );
    });
}
