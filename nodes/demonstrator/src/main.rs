//! The `demonstrator` binary: the simulated human demonstrator. Against `sim_node` and the
//! `demo_library` node (with `perception` for the later segments' look clouds) it records
//! `--demos K` overhand-knot demonstrations through `/demo_library/record`, each tied through
//! the PR2's arms and kept only if `/sim/judge_knot` calls it a trefoil, and optionally one
//! recovery demonstration. Prints one line per demonstration and exits 0, or 1 with a message.
//!
//! ```text
//! demonstrator [--demos K] [--seed N] [--variation none|moved|perturbed|layouts] [--recovery]
//!              [--help] [--help-params] [--ros-args --params-file config/demonstrator.yaml -p name:=value]
//! ```

use std::process::ExitCode;

use lfd_demonstrator::node::{connect, specs};
use lfd_demonstrator::session::{run_session, DemoOutcome, SessionConfig};
use lfd_demonstrator::{Demonstrator, MotionParams, MotionPlanner};
use lfd_robot::RobotModel;
use lfd_ros::{NodeRuntime, RosArgs, RuntimeError};

const USAGE: &str = "usage: demonstrator [--demos K] [--seed N] [--variation none|moved|perturbed|layouts] [--recovery] [--short-ends K] [--help-params] [--ros-args --params-file config/demonstrator.yaml -p name:=value]";

/// The flags, as `-p` overrides appended after the ROS arguments (so they win).
fn flags(other: &[String]) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut it = other.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{a} needs a value ({name})"))
        };
        match a.as_str() {
            "--demos" => {
                let v = value("K")?;
                v.parse::<u32>()
                    .map_err(|_| format!("--demos {v:?}: not a count"))?;
                out.push(format!("demos:={v}"));
            }
            "--seed" => {
                let v = value("N")?;
                v.parse::<i64>()
                    .map_err(|_| format!("--seed {v:?}: not an integer"))?;
                out.push(format!("seed:={v}"));
            }
            "--variation" => {
                let v = value("none|moved|perturbed|layouts")?;
                out.push(format!("variation:={v}"));
            }
            "--recovery" => out.push("record_recovery:=true".into()),
            "--short-ends" => {
                let v = value("K")?;
                v.parse::<u32>()
                    .map_err(|_| format!("--short-ends {v:?}: not a count"))?;
                out.push(format!("short_ends:={v}"));
            }
            other => return Err(format!("unknown argument {other:?}\n{USAGE}")),
        }
    }
    Ok(out)
}

fn main() -> ExitCode {
    let mut args = match RosArgs::parse(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("demonstrator: {e}");
            return ExitCode::from(2);
        }
    };
    if args.other.iter().any(|a| a == "--help" || a == "-h") {
        println!("demonstrator: the simulated human demonstrator (overhand knots through the PR2's arms, recorded with the demo library)\n\n{USAGE}");
        return ExitCode::SUCCESS;
    }
    if args.other.iter().any(|a| a == "--help-params") {
        println!("{}", lfd_ros::node::describe_params(&specs()));
        return ExitCode::SUCCESS;
    }
    let overrides = match flags(&args.other) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("demonstrator: {e}");
            return ExitCode::from(2);
        }
    };
    let mut line: Vec<String> = std::env::args().skip(1).collect();
    line.push("--ros-args".into());
    for o in overrides {
        line.push("-p".into());
        line.push(o);
    }
    args = match RosArgs::parse(line) {
        Ok(mut a) => {
            a.other.clear();
            a
        }
        Err(e) => {
            eprintln!("demonstrator: {e}");
            return ExitCode::from(2);
        }
    };
    lfd_ros::block_on_node("demonstrator", run(args))
}

fn line(o: &DemoOutcome) -> String {
    format!(
        "demo {}: {} segments, {} (attempt {}, {:.1} s)",
        o.id, o.segments, o.verdict, o.attempt, o.seconds
    )
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("demonstrator", &specs(), &args)?;
    let cfg = SessionConfig::from_params(&rt.params)?;
    let urdf = rt.params.str("urdf_path")?;
    let bad = |m: String| RuntimeError::Parameter { message: m };
    let model =
        RobotModel::from_urdf_file(&urdf).map_err(|e| bad(format!("urdf_path {urdf:?}: {e}")))?;
    let planner = MotionPlanner::new(model.clone(), MotionParams::default())
        .map_err(|e| bad(format!("urdf_path {urdf:?}: {e}")))?;
    let (backend, services) = connect(&mut rt, model).await?;
    let session = tokio::task::spawn_blocking(move || {
        let mut hands = Demonstrator::new(backend, planner);
        run_session(&mut hands, &services, &cfg, &mut |o| {
            if o.kept {
                println!("{}", line(o));
            } else {
                eprintln!(
                    "demonstrator: attempt {} ({}) cancelled: {}{}",
                    o.attempt,
                    o.id,
                    o.verdict,
                    if o.note.is_empty() {
                        String::new()
                    } else {
                        format!(": {}", o.note)
                    }
                );
            }
        })
    });
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);
    let out = tokio::select! {
        r = session => r.map_err(|e| RuntimeError::Ros(format!("the session panicked: {e}")))?,
        _ = &mut shutdown => return Err(RuntimeError::Ros("stopped by a signal".into())),
    };
    lfd_ros::mute_teardown_logs();
    drop(rt);
    out.map(|_| ())
        .map_err(|e| RuntimeError::Ros(e.to_string()))
}
