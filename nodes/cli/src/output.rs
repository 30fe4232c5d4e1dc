//! What a command reports: one JSON object (`--json`) or a short human-readable summary.

use std::fmt;

use lfd_registration::RegistrationCost;
use serde::Serialize;

use crate::nearest::NearestReport;
use crate::register::{RegisterReport, TransferReport};
use crate::synth::{SynthLibraryReport, SynthPairReport};
use crate::warp::WarpReport;

/// The result of one command.
///
/// Serializes (untagged) as the command's report object; `Display` gives the summary.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Output {
    /// `lfd register`.
    Register(RegisterReport),
    /// `lfd warp`.
    Warp(WarpReport),
    /// `lfd transfer`.
    Transfer(TransferReport),
    /// `lfd nearest`.
    Nearest(NearestReport),
    /// `lfd synth pair`.
    SynthPair(SynthPairReport),
    /// `lfd synth library`.
    SynthLibrary(SynthLibraryReport),
    /// `lfd demos ...`.
    Demos(crate::demos::DemosReport),
    /// `lfd sim`.
    Sim(crate::sim::Summary),
    /// `lfd layouts`.
    Layouts(crate::layouts::Summary),
}

impl Output {
    /// The report as one line of JSON.
    pub fn to_json(&self) -> String {
        // Serializing these plain structs cannot fail; fall back to an empty object anyway.
        serde_json::to_string(self).unwrap_or_else(|_| "{}".to_owned())
    }
}

fn cost_lines(f: &mut fmt::Formatter<'_>, c: &RegistrationCost) -> fmt::Result {
    writeln!(f, "  cost total        {:.6e}", c.total)?;
    writeln!(
        f,
        "  residual          forward {:.3e} m², inverse {:.3e} m²",
        c.forward_residual, c.inverse_residual
    )?;
    writeln!(
        f,
        "  bending energy    forward {:.4}, inverse {:.4}",
        c.forward_bending, c.inverse_bending
    )?;
    write!(
        f,
        "  unmatched mass    source {:.1} %, target {:.1} %",
        100.0 * c.source_unmatched,
        100.0 * c.target_unmatched
    )
}

fn wrote(f: &mut fmt::Formatter<'_>, what: &str, path: &Option<String>) -> fmt::Result {
    match path {
        Some(p) => write!(f, "\n  wrote {what} {p}"),
        None => Ok(()),
    }
}

impl fmt::Display for Output {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Demos(d) => write!(f, "{d}"),
            Self::Layouts(l) => {
                for i in &l.layouts {
                    writeln!(f, "layout {}: {} (turn {:+.2} rad)", i.seed, i.kind, i.turn)?;
                }
                write!(f, "wrote {}", l.picture)
            }
            Self::Sim(r) => write!(
                f,
                "simulated {:.1} s; knot judge: {} ({} crossings); wrote {}",
                r.sim_time,
                r.knot,
                r.crossings,
                r.pictures.join(", ")
            ),
            Self::Register(r) => {
                writeln!(
                    f,
                    "registered {} ({} points) onto {} ({} points), setting {}, in {:.1} ms",
                    r.source,
                    r.source_points,
                    r.target,
                    r.target_points,
                    r.setting.name(),
                    r.elapsed_ms
                )?;
                cost_lines(f, &r.cost)?;
                wrote(f, "map", &r.out)?;
                wrote(f, "inverse map", &r.inverse_out)?;
                wrote(f, "plot", &r.plot)
            }
            Self::Warp(w) => {
                write!(
                    f,
                    "warped {} points of {} through {} into {} in {:.2} ms",
                    w.points, w.input, w.map, w.out, w.elapsed_ms
                )?;
                if w.dropped > 0 {
                    write!(f, " ({} invalid points dropped)", w.dropped)?;
                }
                Ok(())
            }
            Self::Transfer(t) => {
                writeln!(
                    f,
                    "transferred {} poses into {} ({} → {}, setting {}) in {:.1} ms \
                     (registration {:.1} ms)",
                    t.poses,
                    t.out,
                    t.source,
                    t.target,
                    t.setting.name(),
                    t.elapsed_ms,
                    t.register_ms
                )?;
                cost_lines(f, &t.cost)?;
                wrote(f, "map", &t.map_out)?;
                wrote(f, "plot", &t.plot)
            }
            Self::Nearest(n) => {
                write!(
                    f,
                    "ranked in {:.1} ms (prepare {:.1} ms, rank {:.1} ms)",
                    n.elapsed_ms, n.prepare_ms, n.rank_ms
                )?;
                for (i, e) in n.ranking.iter().enumerate() {
                    write!(f, "\n  {:>4}  {:<24} {:.6e}", i + 1, e.name, e.cost)?;
                }
                Ok(())
            }
            Self::SynthPair(p) => write!(
                f,
                "wrote a synthetic pair (seed {}, {} source / {} target points, {} poses, \
                 largest deformation {:.1} cm) to {}: {}",
                p.seed,
                p.source_points,
                p.target_points,
                p.poses,
                100.0 * p.max_displacement,
                p.out,
                p.files.join(", ")
            ),
            Self::SynthLibrary(l) => write!(
                f,
                "wrote a synthetic library (seed {}, {} demos of {} points, scene {} points, \
                 made from {}) to {}",
                l.seed, l.demos, l.n, l.scene_points, l.true_name, l.out
            ),
        }
    }
}
