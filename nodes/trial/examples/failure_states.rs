//! Gathers failure states with the evaluation harness (issue 19, item 3): each seed's trial is
//! run in-process for `--steps` steps, and a rope whose top view then crosses itself at least
//! `--min-crossings` times (in the judge's diagram), all on the table, is written as a polyline (`DIR/seed_S.csv`, as `/sim/reset`'s
//! `polyline_file` reads it) with a picture beside it (`DIR/seed_S.png`). After the loop
//! (`--steps 1`), an open loop crosses itself once and a twisted one (a figure eight) twice.
//!
//! ```text
//! cargo run --release -p lfd_trial --example failure_states -- [--library FILE] \
//!     [--d-pert 0.03] [--first-seed 41] [--trials 100] [--steps 1] [--min-crossings 2] --out DIR
//! ```
use std::path::PathBuf;

use clap::Parser;
use lfd_trial::eval::{
    in_process_library, seed_range, InProcessRunner, InProcessSetup, LibrarySource, TrialRunner,
    TrialSpec,
};

#[derive(Parser)]
struct Args {
    /// The demo library (default: one demonstration tied in-process).
    #[arg(long)]
    library: Option<PathBuf>,
    /// d_pert (m).
    #[arg(long, default_value_t = 0.03)]
    d_pert: f64,
    /// The first seed.
    #[arg(long, default_value_t = 41)]
    first_seed: u64,
    /// How many seeds.
    #[arg(long, default_value_t = 100)]
    trials: usize,
    /// Steps each trial runs.
    #[arg(long, default_value_t = 1)]
    steps: u32,
    /// The fewest crossings in the top view for a state to be kept.
    #[arg(long, default_value_t = 2)]
    min_crossings: usize,
    /// The PR2 model.
    #[arg(long, default_value = "urdf/pr2.urdf")]
    urdf: PathBuf,
    /// Where the states go.
    #[arg(long)]
    out: PathBuf,
}

/// Crossings of the rope's top view (the judge's diagram, [`lfd_sim::judge::gauss_code`]:
/// each crossing is passed twice).
fn top_view_crossings(x: &[[f64; 3]]) -> Result<usize, String> {
    lfd_sim::judge::gauss_code(x, [0.0, 0.0, 1.0])
        .map(|code| code.len() / 2)
        .map_err(|e| e.to_string())
}

fn main() -> Result<(), String> {
    let args = Args::parse();
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let setup = InProcessSetup::new(&args.urdf)?;
    let source = match &args.library {
        Some(p) => LibrarySource::File(p.clone()),
        None => LibrarySource::Traced { seed: 1 },
    };
    let library = in_process_library(&setup, &source)?;
    let mut runner = InProcessRunner::new(setup, &library)?;
    runner.step_limit = args.steps;
    let mut kept = Vec::new();
    for seed in seed_range(args.first_seed, args.trials) {
        let spec = TrialSpec {
            knot: "overhand".into(),
            d_pert: args.d_pert,
            seed,
            layout: None,
        };
        runner.run(&spec).map_err(|e| format!("seed {seed}: {e}"))?;
        let sim = runner.sim();
        let x: Vec<[f64; 3]> = sim.world.rope.x.iter().map(|p| [p.x, p.y, p.z]).collect();
        let crossings = top_view_crossings(&x).map_err(|e| format!("seed {seed}: {e}"))?;
        eprintln!(
            "seed {seed}: {crossings} crossings after {} step(s)",
            args.steps
        );
        if crossings < args.min_crossings {
            continue;
        }
        // A rope that fell off the table, or hangs over its edge, is no state to lay out from.
        let table = &sim.world.table;
        let on_table = x.iter().all(|p| {
            p[2] >= table.top - 0.005
                && (table.x[0]..=table.x[1]).contains(&p[0])
                && (table.y[0]..=table.y[1]).contains(&p[1])
        });
        if !on_table {
            eprintln!("seed {seed}: not kept, the rope is not all on the table");
            continue;
        }
        let stem = args.out.join(format!("seed_{seed}"));
        let mut text = format!(
            "# the rope after {} step(s) of trial seed {seed} at d_pert {} m: {crossings} crossings in the top view\n# x y z (m, base_footprint)\n",
            args.steps, args.d_pert
        );
        for p in &x {
            text.push_str(&format!("{:.5} {:.5} {:.5}\n", p[0], p[1], p[2]));
        }
        let csv = stem.with_extension("csv");
        std::fs::write(&csv, text).map_err(|e| format!("{}: {e}", csv.display()))?;
        let png = stem.with_extension("png");
        lfd_sim::render::snapshot(&sim.world, 400)
            .write_png(&png)
            .map_err(|e| format!("{}: {e}", png.display()))?;
        kept.push(seed);
    }
    println!(
        "{} of {} states on the table with ≥ {} crossings: {kept:?}",
        kept.len(),
        args.trials,
        args.min_crossings
    );
    Ok(())
}
