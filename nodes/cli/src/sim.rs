//! `lfd sim`: run a scenario headless and write a PNG of the rope from above (beside a front
//! view), optionally a sequence of PNGs, and print the knot judge's verdict as one JSON line.
//!
//! The `lfd` command line only parses [`Args`] and calls [`run`].

use std::path::PathBuf;

use clap::Parser;

use lfd_sim::error::SimError;
use lfd_sim::judge::judge_knot;
use lfd_sim::overhand::{OverhandKnot, OverhandLayout};
use lfd_sim::render::{snapshot, Image};
use lfd_sim::rope::{Rope, RopeParams};
use lfd_sim::scenario::{perturb, read_polyline, seeded_shape, Perturbation, Workspace};
use lfd_sim::world::{PhysicsParams, TableParams, World};

/// Arguments of `lfd sim`.
#[derive(Debug, Clone, Parser)]
#[command(about = "Run a rope scenario headless and write pictures of it")]
pub struct Args {
    /// Seed of the random start shape (ignored with --polyline or --knot).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Start from this polyline file (x y z per line, metres, base_footprint).
    #[arg(long)]
    pub polyline: Option<PathBuf>,
    /// Tie an overhand knot from a straight rope with the two-gripper script (on the rope and
    /// the elastic contacts it was tuned on: EI = 1e-4 N·m²).
    #[arg(long)]
    pub knot: bool,
    /// Apply the paper's §5 perturbation with this d_pert (m) before settling.
    #[arg(long)]
    pub perturb: Option<f64>,
    /// Seconds to let the rope settle at the end.
    #[arg(long, default_value_t = 1.0)]
    pub settle: f64,
    /// The picture of the final state.
    #[arg(long, default_value = "sim.png")]
    pub out: PathBuf,
    /// Also write a sequence of pictures into this folder (frame_0000.png, ...).
    #[arg(long)]
    pub frames: Option<PathBuf>,
    /// Seconds of simulated time between sequence pictures.
    #[arg(long, default_value_t = 0.5)]
    pub every: f64,
    /// Size of each view in the pictures (px).
    #[arg(long, default_value_t = 400)]
    pub size: usize,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Simulated seconds.
    pub sim_time: f64,
    /// The knot judge's verdict on the final rope.
    pub knot: String,
    /// Crossings of the final diagram.
    pub crossings: usize,
    /// Pictures written.
    pub pictures: Vec<String>,
}

fn check(name: &str, v: f64, ok: bool) -> Result<(), SimError> {
    if ok {
        Ok(())
    } else {
        Err(SimError::BadParameter {
            name: name.into(),
            value: v,
            reason: "out of range".into(),
        })
    }
}

/// Runs `lfd sim`.
///
/// # Errors
/// Bad arguments, an unreadable polyline file, or pictures that cannot be written.
pub fn run(args: &Args) -> Result<Summary, SimError> {
    check(
        "--settle",
        args.settle,
        args.settle.is_finite() && (0.0..=600.0).contains(&args.settle),
    )?;
    check(
        "--every",
        args.every,
        args.every.is_finite() && args.every > 0.0,
    )?;
    check("--size", args.size as f64, (16..=4096).contains(&args.size))?;
    if let Some(d) = args.perturb {
        check("--perturb", d, d.is_finite() && (0.0..=1.0).contains(&d))?;
    }
    // The knot script's own rope (see `overhand::tuned_rope`), else the default.
    let params = if args.knot {
        lfd_sim::overhand::tuned_rope()
    } else {
        RopeParams::default()
    };
    let table = TableParams::default();
    let lay = OverhandLayout::default();
    let shape = if args.knot {
        lay.straight_rope(params.length, params.radius)
    } else if let Some(p) = &args.polyline {
        read_polyline(p)?
    } else {
        seeded_shape(args.seed, &params, &table, &Workspace::default())?
    };
    let rope = Rope::from_polyline(params, &shape)?;
    let physics = if args.knot {
        lfd_sim::overhand::tuned_physics()
    } else {
        PhysicsParams::default()
    };
    let mut world = World::new(
        rope,
        physics,
        table,
        Default::default(),
        World::parked_poses(),
    );
    let mut pictures = Vec::new();
    let mut frames: Vec<Image> = Vec::new();
    let every = args.every;
    let want_frames = args.frames.is_some();
    let mut next = 0.0;
    let size = args.size;
    let mut grab = |w: &World, frames: &mut Vec<Image>| {
        if want_frames && w.time + 1e-9 >= next {
            frames.push(snapshot(w, size));
            next = w.time + every;
        }
    };
    grab(&world, &mut frames);
    if args.knot {
        OverhandKnot::new(lay).run(&mut world, 0.01, |w, _| grab(w, &mut frames));
    }
    if let Some(d) = args.perturb {
        let pert = Perturbation {
            distance: d,
            ..Perturbation::default()
        };
        perturb(&mut world, &pert, args.seed.wrapping_add(1))?;
        grab(&world, &mut frames);
    }
    let steps = (args.settle / 0.01).round() as usize;
    for _ in 0..steps {
        world.step(0.01);
        grab(&world, &mut frames);
    }
    if let Some(dir) = &args.frames {
        std::fs::create_dir_all(dir).map_err(|e| SimError::File {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        for (k, f) in frames.iter().enumerate() {
            let p = dir.join(format!("frame_{k:04}.png"));
            f.write_png(&p)?;
            pictures.push(p.display().to_string());
        }
    }
    snapshot(&world, size).write_png(&args.out)?;
    pictures.push(args.out.display().to_string());
    let verdict = judge_knot(&world.rope.centerline(), [0.0, 0.0, 1.0])?;
    Ok(Summary {
        sim_time: world.time,
        knot: verdict.kind.name().to_string(),
        crossings: verdict.crossings,
        pictures,
    })
}
