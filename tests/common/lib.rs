//! Shared set-up of the end-to-end tests: the simulated PR2 and every pipeline node as separate
//! processes on a private DDS domain (loopback only — the tests run inside a private network
//! namespace, see the README), the simulated demonstrator, and a trial client.
#![warn(missing_docs)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

use lfd_demonstrator::scenes::StartState;
use lfd_demonstrator::traced::tie_traced;
use lfd_demonstrator::{
    Demonstrator, KnotParams, MotionParams, MotionPlanner, OverhandScript, SimBackend,
};
use lfd_msgs::lfd::ExecuteTaskGoal;
use lfd_robot::RobotModel;
use lfd_ros::process::{sibling_binary, NodeProcess};
use lfd_ros::testing::{ros_args, test_node_with};
use lfd_sim::sim::SimParams;
use lfd_trial::{steps, Execution, StepReport, Trial, TrialNames};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository")
        .to_path_buf()
}

static SERIAL: Mutex<()> = Mutex::new(());

/// One end-to-end scenario at a time (each starts seven processes on a 2-core machine).
pub fn serial() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|p| p.into_inner())
}

/// A fresh scratch directory for `name`.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lfd_e2e_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The nodes of the loop: binary and package of each.
pub const NODES: [(&str, &str, &str); 6] = [
    ("sim", "sim_node", "lfd_sim"),
    ("perception", "perception_node", "lfd_perception"),
    ("registration", "registration_node", "lfd_registration"),
    ("demo_library", "demo_library_node", "lfd_demo_library"),
    ("trajopt", "trajopt_node", "lfd_trajopt"),
    ("executor", "executor_node", "lfd_executor"),
];

/// The running pipeline; every process is stopped when it is dropped.
pub struct Pipeline {
    /// DDS domain.
    pub domain: u32,
    /// The demonstration library file.
    pub library: PathBuf,
    /// Extra `-p` overrides per node name.
    pub overrides: BTreeMap<&'static str, Vec<String>>,
    /// Every node's `service_mapping`.
    pub mapping: &'static str,
    procs: BTreeMap<&'static str, NodeProcess>,
}

fn config(node: &str) -> String {
    root()
        .join("config")
        .join(format!("{node}.yaml"))
        .display()
        .to_string()
}

impl Pipeline {
    /// Starts every node on `domain` with the library at `library`, the simulator as fast as
    /// it can go; `overrides` adds `-p name:=value` per node.
    pub fn start(domain: u32, library: &Path, overrides: &[(&'static str, &str)]) -> Self {
        Self::start_mapped(domain, library, overrides, "enhanced")
    }

    /// As [`Pipeline::start`], every node with the service mapping `mapping` (`enhanced`,
    /// `cyclone`, `basic`).
    pub fn start_mapped(
        domain: u32,
        library: &Path,
        overrides: &[(&'static str, &str)],
        mapping: &'static str,
    ) -> Self {
        let mut map: BTreeMap<&'static str, Vec<String>> = BTreeMap::new();
        for (n, kv) in overrides {
            map.entry(n).or_default().push(kv.to_string());
        }
        let mut p = Self {
            domain,
            library: library.to_path_buf(),
            overrides: map,
            mapping,
            procs: BTreeMap::new(),
        };
        for (name, _, _) in NODES {
            p.spawn(name);
        }
        p
    }

    /// Starts (or restarts) node `name`.
    pub fn spawn(&mut self, name: &'static str) {
        let (_, bin, package) = NODES
            .iter()
            .find(|(n, _, _)| *n == name)
            .copied()
            .expect("a node of NODES");
        let exe = sibling_binary(bin, package).unwrap();
        let urdf = root().join("urdf/pr2.urdf").display().to_string();
        let mut args: Vec<String> = vec!["--params-file".into(), config(name)];
        let mut p = |kv: String| {
            args.push("-p".into());
            args.push(kv);
        };
        match name {
            "sim" => {
                p(format!("urdf_path:={urdf}"));
                p("real_time_factor:=0.0".into());
                p("freeze_when_idle:=true".into());
            }
            "trajopt" => {
                p(format!("robot_description:={urdf}"));
                // The simulated arms do not collide with each other (see config/trajopt.yaml).
                p("self_collision:=false".into());
            }
            "demo_library" => p(format!("library:={}", self.library.display())),
            _ => {}
        }
        p(format!("service_mapping:={}", self.mapping));
        for kv in self.overrides.get(name).cloned().unwrap_or_default() {
            p(kv);
        }
        // The params file first, then ros_args' loopback/domain/log overrides win.
        let mut all = vec!["--ros-args".to_string()];
        all.extend(args);
        all.extend(ros_args(self.domain).into_iter().skip(1));
        let refs: Vec<&str> = all.iter().map(String::as_str).collect();
        let proc = NodeProcess::spawn(&exe, &refs, &[]).unwrap();
        self.procs.insert(name, proc);
    }

    /// Kills node `name` with SIGKILL (a crash), waiting until it is gone.
    pub fn kill(&mut self, name: &str) {
        if let Some(mut p) = self.procs.remove(name) {
            p.signal(9).unwrap();
            p.wait().unwrap();
        }
    }
}

/// Runs the simulated demonstrator to completion: `demos` demonstrations from seed `seed`.
///
/// # Returns
/// Its standard output (one line per demonstration).
pub fn record(domain: u32, extra: &[&str]) -> String {
    record_mapped(domain, extra, "enhanced")
}

/// As [`record`], the demonstrator with the service mapping `mapping`.
pub fn record_mapped(domain: u32, extra: &[&str], mapping: &str) -> String {
    let exe = sibling_binary("demonstrator", "lfd_demonstrator").unwrap();
    let mut cmd = Command::new(exe);
    // The demonstrator reads urdf/pr2.urdf relative to the repository root.
    cmd.current_dir(root());
    cmd.args(extra);
    cmd.args(["--ros-args", "--params-file", &config("demonstrator")]);
    cmd.args(ros_args(domain).into_iter().skip(1));
    cmd.args(["-p", &format!("service_mapping:={mapping}")]);
    let out = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "the demonstrator failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// A trial client on `domain`.
pub fn trial(domain: u32) -> Trial {
    trial_mapped(domain, "enhanced")
}

/// As [`trial`], with the service mapping `mapping`.
pub fn trial_mapped(domain: u32, mapping: &str) -> Trial {
    let m = format!("service_mapping:={mapping}");
    Trial::new(
        test_node_with("e2e_trial", domain, &["-p", &m]).unwrap(),
        TrialNames::default(),
    )
    .unwrap()
}

/// A tokio runtime for the test's client side.
pub fn runtime() -> tokio::runtime::Runtime {
    lfd_ros::testing::runtime().unwrap()
}

/// Generous bound for waiting on the simulator and nodes to appear.
pub const WAIT: Duration = Duration::from_secs(60);

/// Sends an `overhand_knot` goal with `step_limit`, waits up to `timeout` for its end and
/// prints every step, each line led by `label`.
///
/// # Returns
/// The execution and its steps.
pub async fn run_knot_goal(
    t: &Trial,
    step_limit: u32,
    timeout: Duration,
    label: &str,
) -> (Execution, Vec<StepReport>) {
    let goal = ExecuteTaskGoal {
        task: "overhand_knot".into(),
        step_limit,
    };
    let id = t.send_goal(goal, WAIT).await.unwrap();
    let exec = t.wait(id, timeout, |_| {}).await.unwrap();
    let s = steps(&exec.feedback);
    for r in &s {
        println!("{label}{r}");
    }
    (exec, s)
}

/// The rope where segment `segment` of the overhand-knot demonstration starts, as `[x, y, z]`
/// nodes: the knot tied in-process by the simulated demonstrator (its script and settings, from
/// the standard start, as the recording demonstrator's first demonstration) — a scene a
/// demonstration passes through, to lay the simulated rope out in with `/sim/reset`.
pub fn demonstrated_rope(segment: usize) -> Vec<[f64; 3]> {
    let model = RobotModel::from_urdf_file(root().join("urdf/pr2.urdf")).unwrap();
    let sim = StartState::Standard
        .sim(SimParams::default(), model.clone(), 1)
        .unwrap();
    let mut hands = Demonstrator::new(
        SimBackend::new(sim),
        MotionPlanner::new(model, MotionParams::default()).unwrap(),
    );
    let demo = tie_traced(&mut hands, &mut OverhandScript::new(KnotParams::default())).unwrap();
    assert!(demo.verdict.is_trefoil(), "{:?}", demo.verdict);
    demo.ropes[segment]
        .iter()
        .map(|p| [p.x, p.y, p.z])
        .collect()
}

/// Interop tests with other DDS implementations' peers (`tests/fastdds.rs`, `tests/cyclone.rs`).
pub mod interop {
    use std::path::Path;
    use std::process::Output;

    use lfd_msgs::sensor_msgs::PointCloud2;
    use lfd_msgs::std_msgs::Header;
    use lfd_msgs::tf2_msgs::TFMessage;
    use lfd_ros::process::{sibling_binary, NodeProcess};
    use lfd_ros::{qos, testing, NodeRuntime};

    /// A peer's standard output, after asserting that it exited 0 (else its output is shown).
    pub fn check(o: Output, what: &str) -> String {
        let stdout = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(
            o.status.success(),
            "{what}: {:?}\nstdout: {stdout}\nstderr: {}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
        stdout
    }

    /// Starts the node binary `bin` of `package` on `domain`.
    pub fn spawn(bin: &str, package: &str, domain: u32, extra: &[String]) -> NodeProcess {
        testing::spawn_node(&sibling_binary(bin, package).unwrap(), domain, extra).unwrap()
    }

    /// A library at `path` with one 60 s segment recorded at 100 Hz (6,000 joint states, the
    /// last at 60.99 s); returns its demonstration id.
    pub fn long_segment_library(path: &Path) -> String {
        let mut lib = lfd_demo_library::Library::open(path).unwrap();
        let id = lib.next_demo_id().unwrap();
        lib.commit(&lfd_demo_library::synth::recording_at_rate(
            &id, "long", 6000, 10_000_000,
        ))
        .unwrap();
        id
    }

    /// Perception's camera frame of the default synthetic scene (640 × 480), with the camera's
    /// pose latched on `/tf_static` by `node`: keep the returned publisher while perception
    /// needs the pose (a latched message goes with its writer).
    pub fn camera_frame(
        node: &mut NodeRuntime,
        rt: &tokio::runtime::Runtime,
    ) -> (PointCloud2, lfd_ros::ros2_client::Publisher<TFMessage>) {
        let frame = lfd_perception::synth::render_frame(&Default::default());
        assert_eq!((frame.cloud.width, frame.cloud.height), (640, 480));
        let tf = node
            .publisher::<TFMessage>("/tf_static", &qos::tf_static())
            .unwrap();
        rt.block_on(tf.async_publish(TFMessage {
            transforms: vec![lfd_msgs::geometry_msgs::TransformStamped {
                header: Header {
                    stamp: lfd_msgs::builtin_interfaces::Time { sec: 1, nanosec: 0 },
                    frame_id: "base_footprint".into(),
                },
                child_frame_id: "head_mount_kinect_rgb_optical_frame".into(),
                transform: lfd_ros::convert::iso_to_transform(&frame.base_from_camera),
            }],
        }))
        .unwrap();
        (frame.cloud, tf)
    }
}

/// Asks perception for the rope cloud until it has seen a frame: each `GetRopeCloud` waits up
/// to 5 s for one, and a peer just started may take several seconds to discover perception and
/// send its first (best-effort) frame. Returns perception's last answer, and how many it took.
pub fn rope_cloud_from_peer(
    rt: &tokio::runtime::Runtime,
    client: &lfd_ros::ClientOf<lfd_msgs::lfd::GetRopeCloud>,
) -> (lfd_msgs::lfd::GetRopeCloudResponse, usize) {
    let mut asked = 0;
    loop {
        asked += 1;
        let r = rt
            .block_on(lfd_ros::call::call_resending(
                client,
                lfd_msgs::lfd::GetRopeCloudRequest { timeout: 5.0 },
                Duration::from_secs(120),
                Duration::from_secs(10),
            ))
            .unwrap();
        if r.success || asked >= 12 {
            return (r, asked);
        }
    }
}
