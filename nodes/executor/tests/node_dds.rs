//! The executor node over real DDS when things are missing: a goal with a bad task, an empty
//! library, a goal while another runs, and a perception node that is gone — each ends with its
//! `ExecuteTask` error code and a message naming what was wrong, and the node keeps serving.
//!
//! Real processes: sim_node (fast), perception_node, demo_library_node (empty library) and
//! executor_node. Run inside a private network namespace (the README's test command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::time::Duration;

use lfd_msgs::lfd::{ExecuteTaskGoal, ExecuteTaskResult};
use lfd_ros::process::sibling_binary;
use lfd_ros::ros2_client::action::GoalStatusEnum;
use lfd_ros::testing::{spawn_node, test_node};
use lfd_trial::{Trial, TrialNames};

const WAIT: Duration = Duration::from_secs(60);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn config(n: &str) -> String {
    root()
        .join("config")
        .join(format!("{n}.yaml"))
        .display()
        .to_string()
}

#[test]
fn failing_goals_end_with_their_codes_and_the_node_keeps_serving() {
    let domain = lfd_ros::testing::domain_id().unwrap();
    let dir = std::env::temp_dir().join(format!("lfd_executor_dds_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = root().join("urdf/pr2.urdf").display().to_string();
    let start = |bin: &str, pkg: &str, name: &str, extra: &[String]| {
        let mut a = vec!["--params-file".to_string(), config(name)];
        a.extend(extra.iter().cloned());
        // The params file must come after --ros-args (spawn_node starts the list with it).
        spawn_node(&sibling_binary(bin, pkg).unwrap(), domain, &a).unwrap()
    };
    let _sim = start(
        "sim_node",
        "lfd_sim",
        "sim",
        &[
            "-p".into(),
            format!("urdf_path:={urdf}"),
            "-p".into(),
            "real_time_factor:=0.0".into(),
        ],
    );
    let mut perception = Some(start(
        "perception_node",
        "lfd_perception",
        "perception",
        &[],
    ));
    let lib = dir.join("empty.db");
    let _library = start(
        "demo_library_node",
        "lfd_demo_library",
        "demo_library",
        &["-p".into(), format!("library:={}", lib.display())],
    );
    let _executor = start(
        "executor_node",
        "lfd_executor",
        "executor",
        &[
            "-p".into(),
            "perception_timeout:=2.0".into(),
            "-p".into(),
            "resend_interval:=0.5".into(),
        ],
    );
    let t = Trial::new(
        test_node("executor_dds_test", domain).unwrap(),
        TrialNames::default(),
    )
    .unwrap();
    let rt = lfd_ros::testing::runtime().unwrap();
    let run = |task: &str| {
        rt.block_on(async {
            let id = t
                .send_goal(
                    ExecuteTaskGoal {
                        task: task.into(),
                        step_limit: 0,
                    },
                    WAIT,
                )
                .await
                .unwrap();
            t.wait(id, WAIT, |_| {}).await.unwrap()
        })
    };

    // A task name with a control character is refused before anything runs.
    let e = run("overhand\nknot");
    assert_eq!(e.status, GoalStatusEnum::Aborted);
    assert_eq!(e.result.error_code, ExecuteTaskResult::INVALID_GOAL);
    assert!(
        e.result.error_string.contains("control characters"),
        "{}",
        e.result.error_string
    );
    assert_eq!(e.result.steps, 0);

    // An empty library: the lookup names it, after a successful look.
    let e = run("overhand_knot");
    assert_eq!(e.status, GoalStatusEnum::Aborted);
    assert_eq!(
        e.result.error_code,
        ExecuteTaskResult::NO_DEMO,
        "{}",
        e.result.error_string
    );
    assert!(
        e.result
            .error_string
            .contains("no segments of task 'overhand_knot'"),
        "{}",
        e.result.error_string
    );
    let phases: Vec<&str> = e.feedback.iter().map(|f| f.phase.as_str()).collect();
    assert_eq!(phases, vec!["look", "select"]);
    assert!(e.feedback[1].perception_time > 0.0);

    // Perception gone: the look times out after perception_timeout, naming the service.
    if let Some(mut p) = perception.take() {
        p.signal(9).unwrap();
        p.wait().unwrap();
    }
    // A second goal while the first waits for perception is refused; the first goes on.
    let (e, second) = rt.block_on(async {
        let goal = ExecuteTaskGoal {
            task: "overhand_knot".into(),
            step_limit: 0,
        };
        let first = t.send_goal(goal.clone(), WAIT).await.unwrap();
        let second = t.send_goal(goal, WAIT).await.unwrap();
        let second = t.wait(second, WAIT, |_| {}).await.unwrap();
        (t.wait(first, WAIT, |_| {}).await.unwrap(), second)
    });
    assert_eq!(second.result.error_code, ExecuteTaskResult::INVALID_GOAL);
    assert!(
        second
            .result
            .error_string
            .contains("another ExecuteTask goal is executing"),
        "{}",
        second.result.error_string
    );
    assert_eq!(
        e.result.error_code,
        ExecuteTaskResult::PERCEPTION_FAILED,
        "{}",
        e.result.error_string
    );
    assert!(
        e.result
            .error_string
            .contains("/perception/get_rope_cloud did not answer: no reply within 2 s"),
        "{}",
        e.result.error_string
    );
}
