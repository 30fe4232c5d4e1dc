//! `lfd register` and `lfd transfer`.

use std::path::Path;
use std::time::Instant;

use lfd_cloud::{read_poses_csv, write_poses_csv};
use lfd_registration::{
    register as register_clouds, transfer_poses, Registration, RegistrationCost, RpmParams,
};
use serde::Serialize;

use crate::args::{RegisterArgs, Setting, TransferArgs};
use crate::error::CliError;
use crate::files::{cloud_named_in, load_params, millis, write_atomic, write_json, LoadedCloud};
use crate::plot::{render_registration, PlotData};

/// What `lfd register` did.
#[derive(Debug, Clone, Serialize)]
pub struct RegisterReport {
    /// The parameter preset.
    pub setting: Setting,
    /// The source file.
    pub source: String,
    /// The target file.
    pub target: String,
    /// Points of the source used (after dropping invalid ones).
    pub source_points: usize,
    /// Points of the target used.
    pub target_points: usize,
    /// Wall time of the registration call alone (no file I/O), milliseconds.
    pub elapsed_ms: f64,
    /// The cost terms of the registration.
    pub cost: RegistrationCost,
    /// Where the forward map was written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub out: Option<String>,
    /// Where the inverse map was written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inverse_out: Option<String>,
    /// Where the plot was written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plot: Option<String>,
}

/// What `lfd transfer` did.
#[derive(Debug, Clone, Serialize)]
pub struct TransferReport {
    /// The parameter preset.
    pub setting: Setting,
    /// The source (demonstration) file.
    pub source: String,
    /// The target (scene) file.
    pub target: String,
    /// Points of the source used.
    pub source_points: usize,
    /// Points of the target used.
    pub target_points: usize,
    /// Number of poses transferred.
    pub poses: usize,
    /// Wall time of the registration and the pose transfer (no file I/O), milliseconds.
    pub elapsed_ms: f64,
    /// Of which the registration, milliseconds.
    pub register_ms: f64,
    /// The cost terms of the registration.
    pub cost: RegistrationCost,
    /// Where the transferred poses were written.
    pub out: String,
    /// Where the forward map was written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map_out: Option<String>,
    /// Where the plot was written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plot: Option<String>,
}

fn show(p: &Path) -> String {
    p.display().to_string()
}

/// Registers two loaded clouds, attributing errors about a cloud to its file.
fn fit(
    src: &LoadedCloud,
    tgt: &LoadedCloud,
    params: &RpmParams,
) -> Result<(Registration, f64), CliError> {
    let t = Instant::now();
    let reg = register_clouds(src.points(), tgt.points(), params);
    let ms = millis(t.elapsed());
    let reg = reg.map_err(|e| match cloud_named_in(&e) {
        Some("source cloud") => src.error(e),
        Some("target cloud") => tgt.error(e),
        _ => CliError::Registration(e),
    })?;
    Ok((reg, ms))
}

/// Runs `lfd register`.
///
/// # Errors
/// Unreadable or invalid clouds or parameter files, a failed registration, unwritable outputs.
pub fn register(a: &RegisterArgs) -> Result<RegisterReport, CliError> {
    let params = load_params(a.setting, a.params.as_deref())?;
    let src = LoadedCloud::read(&a.source)?;
    let tgt = LoadedCloud::read(&a.target)?;
    let (reg, elapsed_ms) = fit(&src, &tgt, &params)?;
    if let Some(path) = &a.out {
        write_json(path, &reg.forward)?;
    }
    if let Some(path) = &a.inverse_out {
        write_json(path, &reg.inverse)?;
    }
    if let Some(path) = &a.plot {
        let data = PlotData::new(src.points(), tgt.points(), &reg.forward);
        write_atomic(path, &render_registration(&data)?)?;
    }
    Ok(RegisterReport {
        setting: a.setting,
        source: show(&a.source),
        target: show(&a.target),
        source_points: src.points().len(),
        target_points: tgt.points().len(),
        elapsed_ms,
        cost: reg.cost,
        out: a.out.as_deref().map(show),
        inverse_out: a.inverse_out.as_deref().map(show),
        plot: a.plot.as_deref().map(show),
    })
}

/// Runs `lfd transfer`.
///
/// # Errors
/// As [`register`], plus an unreadable, malformed or empty pose file.
pub fn transfer(a: &TransferArgs) -> Result<TransferReport, CliError> {
    let params = load_params(a.setting, a.params.as_deref())?;
    let src = LoadedCloud::read(&a.source)?;
    let tgt = LoadedCloud::read(&a.target)?;
    let poses = read_poses_csv(&a.poses)?;
    if poses.is_empty() {
        return Err(CliError::Usage(format!(
            "{}: the pose file has a header but no poses",
            a.poses.display()
        )));
    }
    let t = Instant::now();
    let (reg, register_ms) = fit(&src, &tgt, &params)?;
    let moved = transfer_poses(&reg.forward, &poses).map_err(|source| CliError::InFile {
        path: a.poses.clone(),
        source,
        note: String::new(),
    })?;
    let elapsed_ms = millis(t.elapsed());
    write_poses_csv(&a.out, &moved)?;
    if let Some(path) = &a.map_out {
        write_json(path, &reg.forward)?;
    }
    if let Some(path) = &a.plot {
        // (Field access inside `map` keeps nalgebra out of this crate's dependencies.)
        let demo = poses.iter().map(|p| p.translation.vector.into()).collect();
        let warped = moved.iter().map(|p| p.translation.vector.into()).collect();
        let data = PlotData::new(src.points(), tgt.points(), &reg.forward).with_poses(demo, warped);
        write_atomic(path, &render_registration(&data)?)?;
    }
    Ok(TransferReport {
        setting: a.setting,
        source: show(&a.source),
        target: show(&a.target),
        source_points: src.points().len(),
        target_points: tgt.points().len(),
        poses: moved.len(),
        elapsed_ms,
        register_ms,
        cost: reg.cost,
        out: show(&a.out),
        map_out: a.map_out.as_deref().map(show),
        plot: a.plot.as_deref().map(show),
    })
}
