//! `knot_trial`: one knot-tying trial against the simulated PR2 and the running pipeline.
//!
//! Lays the rope out straight (the standard demonstrations' start) or along a seeded start
//! layout (`--layout`), perturbs it by the paper's
//! protocol (`--d-pert`, `--seed`), runs `ExecuteTask`, prints one line per step (demo
//! chosen, cost, time per phase), asks the simulator's judge, writes a PNG of the final rope
//! and ends with `verdict: trefoil` or `verdict: <what the judge saw>`. Exits 0 when the trial
//! ran (whatever the verdict), 1 when it could not (no simulator, no executor, ...).
//!
//! ```text
//! knot_trial [--seed N] [--d-pert METRES] [--layout SEED] [--png FILE] ... [--ros-args -p loopback_only:=true]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use lfd_msgs::lfd::ExecuteTaskGoal;
use lfd_ros::{NodeRuntime, RosArgs};
use lfd_trial::{median_times, steps, write_rope_png, Trial, TrialNames};

/// One knot-tying trial (see the crate docs).
#[derive(Debug, Parser)]
#[command(name = "knot_trial")]
struct Args {
    /// Seed of the perturbation's directions (and of the reset's camera noise).
    #[arg(long, default_value_t = 1)]
    seed: i64,
    /// Drag distance d_pert of the perturbation, metres (0 = no perturbation).
    #[arg(long = "d-pert", default_value_t = 0.03)]
    d_pert: f64,
    /// Points dragged by the perturbation (paper: 5).
    #[arg(long, default_value_t = 5)]
    points: u32,
    /// Keep the rope as it lies instead of laying it out straight first.
    #[arg(long)]
    no_reset: bool,
    /// Lay the rope out along this seeded start layout (`lfd layouts` draws them) instead of
    /// straight; `--d-pert` then perturbs it.
    #[arg(long, conflicts_with = "no_reset")]
    layout: Option<u64>,
    /// Task name of the goal.
    #[arg(long, default_value = "overhand_knot")]
    task: String,
    /// Step limit of the goal (0 = the executor's default).
    #[arg(long, default_value_t = 0)]
    step_limit: u32,
    /// The PNG of the final rope.
    #[arg(long, default_value = "sim_knot.png")]
    png: PathBuf,
    /// Seconds to wait for the simulator and the executor to appear.
    #[arg(long, default_value_t = 30.0)]
    wait: f64,
    /// Seconds the whole ExecuteTask goal may take.
    #[arg(long, default_value_t = 900.0)]
    timeout: f64,
    /// The simulator node's name.
    #[arg(long, default_value = "/sim")]
    sim: String,
    /// The ExecuteTask action.
    #[arg(long, default_value = "/executor/execute_task")]
    action: String,
}

fn main() -> ExitCode {
    let (args, ros) = match lfd_trial::parse_command_line::<Args>("knot_trial") {
        Ok(a) => a,
        Err(code) => return code,
    };
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("knot_trial: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match rt.block_on(run(args, ros)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("knot_trial: {e}");
            ExitCode::FAILURE
        }
    }
}

async fn run(args: Args, ros: RosArgs) -> Result<(), lfd_trial::TrialError> {
    let node = NodeRuntime::start("knot_trial", &[], &ros)?;
    let trial = Trial::new(
        node,
        TrialNames {
            sim: args.sim.clone(),
            execute_task: args.action.clone(),
        },
    )?;
    let wait = Duration::from_secs_f64(args.wait);
    if let Some(layout) = args.layout {
        let kind = trial.reset_layout(layout, args.seed, wait).await?;
        println!("rope laid out along start layout {layout} ({kind})");
    } else if !args.no_reset {
        trial.reset_straight(args.seed, wait).await?;
        println!("rope laid out straight (the demonstrations' initial configuration)");
    }
    if args.d_pert > 0.0 {
        trial
            .perturb(args.d_pert, args.points, args.seed, wait)
            .await?;
        println!(
            "perturbed: {} points dragged {:.3} m (seed {})",
            args.points, args.d_pert, args.seed
        );
    }
    let id = trial
        .send_goal(
            ExecuteTaskGoal {
                task: args.task.clone(),
                step_limit: args.step_limit,
            },
            wait,
        )
        .await?;
    let mut printed = 0usize;
    let mut seen = Vec::new();
    let exec = trial
        .wait(id, Duration::from_secs_f64(args.timeout), |f| {
            seen.push(f.clone());
            let s = steps(&seen);
            // A step is over when the next one starts.
            while printed + 1 < s.len() {
                println!("{}", s[printed]);
                printed += 1;
            }
        })
        .await?;
    let all = steps(&exec.feedback);
    for s in all.iter().skip(printed) {
        println!("{s}");
    }
    let executed: Vec<_> = all.iter().filter(|s| s.times[4] > 0.0).cloned().collect();
    let m = median_times(&executed);
    println!(
        "ExecuteTask {:?}: success {}, {} steps, code {}: {}",
        exec.status,
        exec.result.success,
        exec.result.steps,
        exec.result.error_code,
        exec.result.error_string
    );
    println!(
        "median per executed step: perception {:.3} s, lookup {:.3} s, transfer {:.3} s, planning {:.3} s, execution {:.3} s",
        m[0], m[1], m[2], m[3], m[4]
    );
    let rope = trial.rope(wait).await?;
    write_rope_png(&rope, &args.png, 400)?;
    println!("final rope: {}", args.png.display());
    if let (Some(a), Some(b)) = (rope.nodes.first(), rope.nodes.last()) {
        println!(
            "rope ends at ({:.3}, {:.3}, {:.3}) and ({:.3}, {:.3}, {:.3})",
            a.x, a.y, a.z, b.x, b.y, b.z
        );
    }
    let j = trial.judge(wait).await?;
    println!(
        "as left: {} ({} crossings, determinant {})",
        j.kind, j.crossings, j.determinant
    );
    // The verdict that counts: after the tightening test (both ends pulled apart).
    if j.tightened_kind == "trefoil" {
        println!("verdict: trefoil");
    } else {
        println!(
            "verdict: {} after pulling the ends apart ({} crossings, determinant {})",
            j.tightened_kind, j.tightened_crossings, j.tightened_determinant
        );
    }
    // The verdict is the last word.
    lfd_ros::mute_teardown_logs();
    Ok(())
}
