//! `knot_eval`: the Table 1 harness (see `lfd_trial::eval`). Runs `--trials` trials of the
//! knot at each `--d-pert`, over DDS against running nodes (`--mode dds`, as
//! `launch_scripts/eval.sh` starts them) or in this process (`--mode in-process`), shows a
//! progress bar with an ETA, and writes `trials.csv`, `table.md` and `success.png` into
//! `--out` (rewritten after every trial, so an interrupted run keeps what it measured).
//!
//! ```text
//! knot_eval --knot overhand --d-pert 0.03,0.10 --trials 50 --first-seed 1001 \
//!           [--seeds FILE] [--layouts] [--mode dds|in-process] [--library FILE] --out DIR
//!           [--ros-args ...]
//! ```
//!
//! In-process, `--ros-args` (`--params-file FILE`, `-p name:=value`) sets the executor's
//! parameters, declared and checked as the executor node does: `--ros-args --params-file
//! config/executor.yaml -p recovery_grasp_ends:=0.0` runs the policy as the node would run
//! with them. Over DDS they are knot_eval's own node's (the running executor has its own).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::mpsc;
use std::time::Duration;

use clap::{Parser, ValueEnum};
use lfd_ros::{NodeRuntime, RosArgs};
use lfd_trial::eval::{
    in_process_library, knot_verdict, read_seeds, seed_range, write_outputs, DdsRunner,
    InProcessRunner, InProcessSetup, LibrarySource, Progress, TrialRecord, TrialRunner, TrialSpec,
};
use lfd_trial::{Trial, TrialNames};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Mode {
    /// Against running nodes over DDS (start them with launch_scripts/eval.sh).
    Dds,
    /// The policy, simulator, perception, ranking, registration and trajopt in this process.
    InProcess,
}

/// The Table 1 harness (see the crate's README).
#[derive(Debug, Parser)]
#[command(name = "knot_eval")]
struct Args {
    /// The knot: overhand.
    #[arg(long, default_value = "overhand")]
    knot: String,
    /// d_pert values, metres, comma-separated.
    #[arg(long = "d-pert", value_delimiter = ',', default_value = "0.03,0.10")]
    d_pert: Vec<f64>,
    /// Trials per d_pert (seeds first-seed, first-seed + 1, ...).
    #[arg(long, default_value_t = 50)]
    trials: usize,
    /// The first seed (the README names the tuning and the reported seed sets).
    #[arg(long, default_value_t = 1001)]
    first_seed: u64,
    /// A seed file (one per line, `#` comments) instead of --trials/--first-seed.
    #[arg(long)]
    seeds: Option<PathBuf>,
    /// Start each trial from the start layout of its seed (`lfd layouts`; d_pert then
    /// perturbs it) instead of the straight rope.
    #[arg(long)]
    layouts: bool,
    /// Where the trials run.
    #[arg(long, value_enum, default_value = "dds")]
    mode: Mode,
    /// The demo library file. In-process: the library to use (as recorded over DDS); without
    /// it one demonstration is tied in-process first. DDS: the running library's file, read
    /// to count the steps that chose a corrective segment (is_recovery).
    #[arg(long)]
    library: Option<PathBuf>,
    /// In-process: the demonstrator's seed when it ties the demonstration.
    #[arg(long, default_value_t = 1)]
    demo_seed: u64,
    /// In-process: trials run at once (0 = one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// In-process: the policy's done_max_cost (default: the executor's, 1.1e-4); over DDS it
    /// is the executor node's parameter (`eval.sh --done-max-cost` sets both).
    #[arg(long)]
    done_max_cost: Option<f64>,
    /// In-process: the policy's recovery_above_cost (default: the executor's, 1.2e-4); over
    /// DDS it is the executor node's parameter (`eval.sh --recovery-above-cost` sets both).
    #[arg(long)]
    recovery_above_cost: Option<f64>,
    /// Step limit of each goal (0 = the executor's step_limit, 12).
    #[arg(long, default_value_t = 0)]
    step_limit: u32,
    /// The output directory.
    #[arg(long, default_value = "out/eval")]
    out: PathBuf,
    /// Also draw each trial's final rope into DIR/ropes/ (top view beside front view).
    #[arg(long)]
    pictures: bool,
    /// In-process: also draw each trial's steps into DIR/steps/: per step the scene, the
    /// chosen segment's look, the demonstrated and transferred tool paths and where each
    /// gripper closes; then the rope as left.
    #[arg(long)]
    step_pictures: bool,
    /// The URDF (in-process).
    #[arg(long, default_value = "urdf/pr2.urdf")]
    urdf: PathBuf,
    /// DDS: seconds to wait for the simulator and the executor.
    #[arg(long, default_value_t = 60.0)]
    wait: f64,
    /// DDS: the simulator node's name.
    #[arg(long, default_value = "/sim")]
    sim: String,
    /// DDS: the ExecuteTask action.
    #[arg(long, default_value = "/executor/execute_task")]
    action: String,
}

fn main() -> ExitCode {
    let (args, ros) = match lfd_trial::parse_command_line::<Args>("knot_eval") {
        Ok(a) => a,
        Err(code) => return code,
    };
    if args.mode == Mode::InProcess {
        // The policy's log (every step's choice, grasp and miss) at RUST_LOG's level; off by
        // default, under the progress bar.
        let _ = env_logger::Builder::new()
            .filter_level(log::LevelFilter::Off)
            .parse_env("RUST_LOG")
            .format_timestamp_millis()
            .try_init();
    }
    match run(&args, &ros) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("knot_eval: {e}");
            ExitCode::FAILURE
        }
    }
}

fn specs(args: &Args) -> Result<Vec<TrialSpec>, String> {
    if knot_verdict(&args.knot).is_none() {
        return Err(format!("unknown knot {:?} (known: overhand)", args.knot));
    }
    if let Some(d) = args
        .d_pert
        .iter()
        .find(|d| !(d.is_finite() && **d >= 0.0 && **d <= 0.5))
    {
        return Err(format!("--d-pert {d}: must be in 0..=0.5 m"));
    }
    let seeds = match &args.seeds {
        Some(f) => read_seeds(f)?,
        None => seed_range(args.first_seed, args.trials),
    };
    if seeds.is_empty() {
        return Err("no trials (--trials 0)".into());
    }
    Ok(args
        .d_pert
        .iter()
        .flat_map(|&d| {
            seeds.iter().map(move |&seed| TrialSpec {
                knot: args.knot.clone(),
                d_pert: d,
                seed,
                layout: args.layouts.then_some(seed),
            })
        })
        .collect())
}

fn describe(r: &TrialRecord) -> String {
    let segs: Vec<String> = r
        .steps
        .iter()
        .map(|s| s.segment_index.to_string())
        .collect();
    format!(
        "d_pert {:.2} seed {}{}: segments [{}]{}, {}{}, as left {}, tightened {}{}",
        r.spec.d_pert,
        r.spec.seed,
        match r.spec.layout {
            Some(_) => format!(" ({} layout)", r.layout_kind),
            None => String::new(),
        },
        segs.join(" "),
        match r.corrective_steps {
            0 => String::new(),
            k => format!(" ({k} corrective)"),
        },
        r.status,
        if r.claimed_success {
            " (claimed success)"
        } else {
            ""
        },
        r.as_left,
        r.tightened,
        if r.false_success() {
            " FALSE SUCCESS"
        } else {
            ""
        }
    )
}

/// The executor's policy with the parameters of `ros` (`--params-file`, `-p`), resolved and
/// checked against the executor node's declarations (its own and every node's common ones, so
/// that `config/executor.yaml` reads as the node reads it).
fn executor_policy(ros: &RosArgs) -> Result<lfd_executor::PolicyConfig, String> {
    let mut specs = lfd_ros::common_specs();
    specs.extend(lfd_executor::config::specs());
    let params = lfd_ros::Params::resolve("executor", "/", &specs, ros)
        .map_err(|e| format!("the executor's parameters (--ros-args): {e}"))?;
    lfd_executor::config::ExecutorConfig::from_params(&params)
        .map(|c| c.policy)
        .map_err(|e| format!("the executor's parameters (--ros-args): {e}"))
}

fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!("knot_eval {}", args.join(" "))
}

fn run(args: &Args, ros: &RosArgs) -> Result<(), String> {
    let specs = specs(args)?;
    let title = format!(
        "{} knot, {} trials per d_pert from {} ({} mode)",
        args.knot,
        specs.len() / args.d_pert.len().max(1),
        if args.layouts {
            "start layouts"
        } else {
            "the straight rope"
        },
        match args.mode {
            Mode::Dds => "DDS",
            Mode::InProcess => "in-process",
        }
    );
    let command = command_line();
    if args.step_pictures && args.mode == Mode::Dds {
        return Err("--step-pictures needs --mode in-process".into());
    }
    if args.done_max_cost.is_some() && args.mode == Mode::Dds {
        return Err("--done-max-cost is for --mode in-process; over DDS set the executor's done_max_cost parameter (eval.sh --done-max-cost sets it)".into());
    }
    if args.recovery_above_cost.is_some() && args.mode == Mode::Dds {
        return Err("--recovery-above-cost is for --mode in-process; over DDS set the executor's recovery_above_cost parameter (eval.sh --recovery-above-cost sets it)".into());
    }
    // OUT/<name>, made, when `wanted`.
    let picture_dir = |wanted: bool, name: &str| -> Result<Option<PathBuf>, String> {
        if !wanted {
            return Ok(None);
        }
        let dir = args.out.join(name);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(Some(dir))
    };
    let pictures = picture_dir(args.pictures, "ropes")?;
    let corrective = match &args.library {
        Some(p) => lfd_trial::eval::corrective_segments(p)?,
        None => Default::default(),
    };
    let step_pictures = picture_dir(args.step_pictures, "steps")?;
    let mut progress = Progress::new(specs.len());
    let mut records: Vec<TrialRecord> = Vec::new();
    let finish = |r: TrialRecord, progress: &mut Progress, records: &mut Vec<TrialRecord>| {
        eprintln!("{}", progress.tick(r.tied(), &describe(&r)));
        records.push(r);
        records.sort_by(|a, b| {
            a.spec
                .d_pert
                .total_cmp(&b.spec.d_pert)
                .then(a.spec.seed.cmp(&b.spec.seed))
        });
        write_outputs(&args.out, records, &title, &command)
    };
    match args.mode {
        Mode::Dds => {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
                .map_err(|e| format!("cannot start the async runtime: {e}"))?;
            let node = NodeRuntime::start("knot_eval", &[], ros).map_err(|e| e.to_string())?;
            let trial = Trial::new(
                node,
                TrialNames {
                    sim: args.sim.clone(),
                    execute_task: args.action.clone(),
                },
            )
            .map_err(|e| e.to_string())?;
            let mut runner = DdsRunner::new(rt, trial);
            runner.wait = Duration::from_secs_f64(args.wait);
            runner.step_limit = args.step_limit;
            runner.pictures = pictures.clone();
            runner.corrective = corrective.clone();
            eprintln!("knot_eval: {} trials over DDS", specs.len());
            for s in &specs {
                let r = runner
                    .run(s)
                    .map_err(|e| format!("{}: {e}", describe_spec(s)))?;
                finish(r, &mut progress, &mut records)?;
            }
        }
        Mode::InProcess => {
            let policy = executor_policy(ros)?;
            let mut setup = InProcessSetup::new(&args.urdf)?;
            setup.policy = policy;
            if let Some(c) = args.done_max_cost {
                if !(c.is_finite() && c >= 0.0) {
                    return Err(format!("--done-max-cost {c}: must be a cost ≥ 0"));
                }
                setup.policy.done_max_cost = c;
            }
            if let Some(c) = args.recovery_above_cost {
                if !(c.is_finite() && c >= 0.0) {
                    return Err(format!("--recovery-above-cost {c}: must be a cost ≥ 0"));
                }
                setup.policy.recovery_above_cost = c;
            }
            let source = match &args.library {
                Some(p) => LibrarySource::File(p.clone()),
                None => LibrarySource::Traced {
                    seed: args.demo_seed,
                },
            };
            eprintln!("knot_eval: preparing the library ({source:?})");
            let library = in_process_library(&setup, &source)?;
            let jobs = if args.jobs == 0 {
                std::thread::available_parallelism().map_or(1, |n| n.get())
            } else {
                args.jobs
            }
            .min(specs.len())
            .max(1);
            eprintln!(
                "knot_eval: {} trials in-process, {jobs} at once",
                specs.len()
            );
            let (tx, rx) = mpsc::channel::<Result<TrialRecord, String>>();
            std::thread::scope(|scope| -> Result<(), String> {
                for j in 0..jobs {
                    let mine: Vec<TrialSpec> =
                        specs.iter().skip(j).step_by(jobs).cloned().collect();
                    let tx = tx.clone();
                    let setup = setup.clone();
                    let library = library.clone();
                    let limit = args.step_limit;
                    let pictures = pictures.clone();
                    let step_pictures = step_pictures.clone();
                    let corrective = corrective.clone();
                    scope.spawn(move || {
                        let mut runner = match InProcessRunner::new(setup, &library) {
                            Ok(r) => r,
                            Err(e) => {
                                let _ = tx.send(Err(e));
                                return;
                            }
                        };
                        runner.step_limit = limit;
                        runner.pictures = pictures;
                        runner.step_pictures = step_pictures;
                        runner.corrective = corrective;
                        for s in &mine {
                            let r = runner
                                .run(s)
                                .map_err(|e| format!("{}: {e}", describe_spec(s)));
                            let stop = r.is_err();
                            if tx.send(r).is_err() || stop {
                                return;
                            }
                        }
                    });
                }
                drop(tx);
                for r in rx {
                    finish(r?, &mut progress, &mut records)?;
                }
                Ok(())
            })?;
        }
    }
    let md = std::fs::read_to_string(args.out.join("table.md")).unwrap_or_default();
    println!("{md}");
    println!(
        "wrote {}/trials.csv, table.md, success.png",
        args.out.display()
    );
    // The table is the last word.
    lfd_ros::mute_teardown_logs();
    Ok(())
}

fn describe_spec(s: &TrialSpec) -> String {
    format!("trial d_pert {} seed {}", s.d_pert, s.seed)
}
