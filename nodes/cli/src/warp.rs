//! `lfd warp`.

use std::time::Instant;

use lfd_cloud::{write_pcd, PcdEncoding, PointCloud};
use serde::Serialize;

use crate::args::WarpArgs;
use crate::error::CliError;
use crate::files::{load_map, millis, LoadedCloud};

/// What `lfd warp` did.
#[derive(Debug, Clone, Serialize)]
pub struct WarpReport {
    /// The map file.
    pub map: String,
    /// The input cloud.
    pub input: String,
    /// The output cloud.
    pub out: String,
    /// Points warped and written.
    pub points: usize,
    /// Input points dropped for a NaN or infinite coordinate.
    pub dropped: usize,
    /// Wall time of applying the map (no file I/O), milliseconds.
    pub elapsed_ms: f64,
}

/// Runs `lfd warp`.
///
/// # Errors
/// An unreadable or invalid map or cloud, an unwritable output.
pub fn warp(a: &WarpArgs) -> Result<WarpReport, CliError> {
    let map = load_map(&a.map)?;
    let input = LoadedCloud::read(&a.points)?;
    let t = Instant::now();
    let points = map.apply_all(input.points());
    let elapsed_ms = millis(t.elapsed());
    let out = PointCloud {
        points,
        rgb: input.cloud.rgb.clone(),
    };
    let encoding = if a.binary {
        PcdEncoding::Binary
    } else {
        PcdEncoding::Ascii
    };
    write_pcd(&a.out, &out, encoding)?;
    Ok(WarpReport {
        map: a.map.display().to_string(),
        input: a.points.display().to_string(),
        out: a.out.display().to_string(),
        points: out.len(),
        dropped: input.dropped,
        elapsed_ms,
    })
}
