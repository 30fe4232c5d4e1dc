//! The whole loop over real DDS, every node a separate process (paper §4–5): the simulated
//! demonstrator records overhand knots through `RecordDemo`; the rope is laid out in the
//! demonstration's initial configuration and perturbed by the paper's protocol (five points
//! dragged d_pert = 3 cm, fixed seed); `ExecuteTask` looks, picks the nearest segment by
//! registration cost, transfers, plans and executes until a "done" segment; the simulator's
//! judge must see a trefoil.
//!
//! Every node, the demonstrator and the trial client use the Cyclone service mapping
//! (`service_mapping:=cyclone`, what rmw_cyclonedds peers speak): a client that ignored the
//! parameter would not be understood (the other end-to-end tests use the default, enhanced).
//!
//! Run inside a private network namespace (the README's test command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use lfd_e2e::{
    record_mapped, run_knot_goal, runtime, scratch, serial, trial_mapped, Pipeline, WAIT,
};
use lfd_msgs::lfd::ExecuteTaskResult;
use lfd_ros::ros2_client::action::GoalStatusEnum;
use lfd_trial::{median_times, StepReport};

/// The service mapping of every process.
const MAPPING: &str = "cyclone";

/// Runs one trial: straight start, perturbation, ExecuteTask; returns the steps, the result and
/// the judge's verdict.
fn run_trial(
    domain: u32,
    d_pert: f64,
    seed: i64,
) -> (Vec<StepReport>, GoalStatusEnum, ExecuteTaskResult, String) {
    let rt = runtime();
    let t = trial_mapped(domain, MAPPING);
    rt.block_on(async {
        t.reset_straight(seed, WAIT).await.unwrap();
        t.perturb(d_pert, 5, seed, WAIT).await.unwrap();
        let (exec, s) = run_knot_goal(&t, 6, Duration::from_secs(900), "").await;
        let verdict = t.judge(WAIT).await.unwrap();
        let executed: Vec<StepReport> = s.iter().filter(|r| r.phase != "done").cloned().collect();
        let m = median_times(&executed);
        println!(
            "median per executed step: perception {:.3} s, lookup {:.3} s, transfer {:.3} s, planning {:.3} s, execution {:.3} s",
            m[0], m[1], m[2], m[3], m[4]
        );
        println!("result {:?} {:?}; verdict {} ({} crossings)", exec.status, exec.result, verdict.kind, verdict.crossings);
        (s, exec.status, exec.result, format!("{}/{}", verdict.kind, verdict.tightened_kind))
    })
}

#[test]
fn one_demonstration_ties_an_overhand_knot_on_a_perturbed_rope() {
    let _g = serial();
    let dir = scratch("one_demo");
    let domain = lfd_ros::testing::domain_id().unwrap();
    let _p = Pipeline::start_mapped(domain, &dir.join("demos.db"), &[], MAPPING);
    let out = record_mapped(domain, &["--demos", "1", "--seed", "1"], MAPPING);
    println!("{out}");
    assert!(out.contains("trefoil"), "{out}");

    let (s, status, result, verdict) = run_trial(domain, 0.03, 2);
    assert_eq!(status, GoalStatusEnum::Succeeded, "{result:?}");
    assert!(result.success);
    assert_eq!(result.error_code, ExecuteTaskResult::SUCCESSFUL);
    // The demonstration's segments, in order: loop, drape, thread; then its "done" state.
    let (done, executed) = s.split_last().expect("feedback of every step");
    let order: Vec<u32> = executed.iter().map(|r| r.segment_index).collect();
    assert_eq!(order, (0..result.steps).collect::<Vec<_>>(), "{s:?}");
    assert_eq!(result.steps, 3, "{s:?}");
    assert_eq!(done.phase, "done", "{done}");
    assert_eq!(done.segment_index, 3, "{done}");
    assert!(done.cost <= 1.5e-4, "{done}");
    // Every executed step reports its timing; the last one looked and chose.
    for r in executed {
        assert_eq!(r.phase, "execute", "{r}");
        assert!(r.times.iter().all(|t| *t > 0.0), "{r}");
    }
    assert!(done.times[0] > 0.0 && done.times[1] > 0.0, "{done}");
    assert_eq!(verdict, "trefoil/trefoil", "as left / after tightening");
}
