//! `lfd layouts`: the seeded start layouts ([`lfd_sim::layout`]) drawn from above, one panel
//! per seed, with the table's reachable region, and listed with their kind and total turn.
//!
//! The `lfd` command line only parses [`Args`] and calls [`run`].

use std::path::PathBuf;

use clap::Parser;
use serde::Serialize;

use lfd_sim::layout::layout;
use lfd_sim::rope::RopeParams;
use lfd_sim::scenario::Workspace;
use lfd_sim::world::TableParams;

use crate::error::CliError;
use crate::plot::Canvas;

/// Arguments of `lfd layouts`.
#[derive(Debug, Clone, Parser)]
#[command(about = "Draw the seeded start layouts of the rope")]
pub struct Args {
    /// The first seed.
    #[arg(long, default_value_t = 0)]
    pub first: u64,
    /// How many seeds (first, first + 1, ...).
    #[arg(long, default_value_t = 12)]
    pub count: usize,
    /// Panels per row.
    #[arg(long, default_value_t = 6)]
    pub columns: usize,
    /// Width of each panel (px).
    #[arg(long, default_value_t = 240)]
    pub size: u32,
    /// The picture.
    #[arg(long, default_value = "layouts.png")]
    pub out: PathBuf,
}

/// One layout as listed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LayoutInfo {
    /// Its seed.
    pub seed: u64,
    /// Its kind's name.
    pub kind: String,
    /// Total turn along the rope (rad).
    pub turn: f64,
}

/// What `lfd layouts` did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The layouts, in seed order.
    pub layouts: Vec<LayoutInfo>,
    /// The picture written.
    pub picture: String,
}

fn bad(name: &str, value: usize, range: &str) -> CliError {
    CliError::Usage(format!("{name} {value}: must be in {range}"))
}

/// Runs `lfd layouts`.
///
/// # Errors
/// Bad arguments, a layout that does not fit, or a picture that cannot be written.
pub fn run(args: &Args) -> Result<Summary, CliError> {
    if !(1..=600).contains(&args.count) {
        return Err(bad("--count", args.count, "1..=600"));
    }
    if !(1..=20).contains(&args.columns) {
        return Err(bad("--columns", args.columns, "1..=20"));
    }
    if !(60..=1000).contains(&args.size) {
        return Err(bad("--size", args.size as usize, "60..=1000"));
    }
    let (rope, table, region) = (
        RopeParams::default(),
        TableParams::default(),
        Workspace::reach(),
    );
    let columns = args.columns.min(args.count);
    let rows = args.count.div_ceil(columns);
    // Each panel: the region with a margin, +x (away from the robot) up, +y to the left.
    let margin = 0.04;
    let (w_m, h_m) = (
        region.y[1] - region.y[0] + 2.0 * margin,
        region.x[1] - region.x[0] + 2.0 * margin,
    );
    let pw = f64::from(args.size);
    let scale = pw / w_m;
    let caption = 18.0;
    let ph = h_m * scale + caption;
    let mut c = Canvas::new(
        args.size * columns as u32,
        (ph * rows as f64).ceil() as u32,
        [255, 255, 255],
    );
    let mut layouts = Vec::with_capacity(args.count);
    for k in 0..args.count {
        let seed = args.first + k as u64;
        let l = layout(seed, &rope, &table, &region)
            .map_err(|e| CliError::Sim(format!("layout {seed}: {e}")))?;
        let (x0, y0) = ((k % columns) as f64 * pw, (k / columns) as f64 * ph);
        let at = |x: f64, y: f64| -> [f64; 2] {
            [
                x0 + (region.y[1] + margin - y) * scale,
                y0 + caption + (region.x[1] + margin - x) * scale,
            ]
        };
        let grey = [190, 190, 190];
        let corners = [
            at(region.x[0], region.y[0]),
            at(region.x[0], region.y[1]),
            at(region.x[1], region.y[1]),
            at(region.x[1], region.y[0]),
            at(region.x[0], region.y[0]),
        ];
        c.polyline(&corners, 0.5, grey);
        let rope_px: Vec<[f64; 2]> = l.shape.iter().map(|p| at(p[0], p[1])).collect();
        c.polyline(&rope_px, (rope.radius * scale).max(1.5), [200, 60, 40]);
        if let Some(first) = rope_px.first() {
            // Node 0, the end the scripts count from.
            c.disc(*first, 3.0, [40, 40, 40]);
        }
        c.text(
            x0 + 6.0,
            y0 + 4.0,
            &format!("{seed}: {}", l.kind),
            2.0,
            [30, 30, 30],
        );
        layouts.push(LayoutInfo {
            seed,
            kind: l.kind.to_string(),
            turn: l.turn(),
        });
    }
    crate::files::write_atomic(&args.out, &c.encode_png()?)?;
    Ok(Summary {
        layouts,
        picture: args.out.display().to_string(),
    })
}
