//! Reading the commands' inputs and writing their outputs.
//!
//! Every file is written atomically: into a temporary file beside the target, synced, then
//! renamed over it, so a reader (or a crash) never sees half a file.

use std::fs;
use std::path::{Path, PathBuf};

use lfd_cloud::pcd::ReadOptions;
use lfd_cloud::{CloudError, PointCloud};
use lfd_registration::{RegistrationError, RpmParams, Tps};
use serde::Serialize;

use crate::args::Setting;
use crate::error::CliError;

/// Writes `bytes` to `path` atomically with [`lfd_cloud::write_atomic`] (temporary file in the
/// same directory, sync, rename, sync of the directory). On failure `path` is left as it was.
///
/// # Errors
/// [`CliError::Write`] naming `path` and the operating system's error.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    lfd_cloud::write_atomic(path, bytes).map_err(|e| match e {
        CloudError::Io { source, .. } => CliError::Write {
            path: path.to_path_buf(),
            source,
        },
        other => CliError::Cloud(other),
    })
}

/// Serializes `value` as pretty JSON (with a final newline) and writes it atomically.
///
/// # Errors
/// [`CliError::Write`] naming `path`.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), CliError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| CliError::Json {
        path: path.to_path_buf(),
        message: format!("cannot serialize: {e}"),
    })?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// A cloud read from a file, with its points that had NaN or infinite coordinates removed.
#[derive(Debug, Clone)]
pub struct LoadedCloud {
    /// The file it was read from.
    pub path: PathBuf,
    /// The finite points (and their colours).
    pub cloud: PointCloud,
    /// How many points were dropped for a NaN or infinite coordinate.
    pub dropped: usize,
}

impl LoadedCloud {
    /// Reads a PCD file and drops its invalid points.
    ///
    /// # Errors
    /// [`CliError::Cloud`] naming the file (and line or byte offset) if it cannot be read or
    /// is not a valid PCD file.
    pub fn read(path: &Path) -> Result<Self, CliError> {
        let raw = ReadOptions::new().keep_invalid(true).read(path)?;
        let keep: Vec<bool> = raw
            .points
            .iter()
            .map(|p| p.iter().all(|v| v.is_finite()))
            .collect();
        let dropped = keep.iter().filter(|k| !**k).count();
        let cloud = if dropped == 0 {
            raw
        } else {
            let points = raw
                .points
                .iter()
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(p, _)| *p)
                .collect();
            let rgb = raw.rgb.map(|rgb| {
                rgb.iter()
                    .zip(&keep)
                    .filter(|(_, k)| **k)
                    .map(|(c, _)| *c)
                    .collect()
            });
            PointCloud { points, rgb }
        };
        Ok(Self {
            path: path.to_path_buf(),
            cloud,
            dropped,
        })
    }

    /// The points, metres.
    pub fn points(&self) -> &[[f64; 3]] {
        &self.cloud.points
    }

    /// A note on dropped points for error messages ("" if none were dropped).
    pub fn note(&self) -> String {
        if self.dropped == 0 {
            String::new()
        } else {
            format!(
                " ({} point(s) with a NaN or infinite coordinate were dropped on reading)",
                self.dropped
            )
        }
    }

    /// Attaches this cloud's file to a registration error about it.
    pub fn error(&self, source: RegistrationError) -> CliError {
        CliError::InFile {
            path: self.path.clone(),
            source,
            note: self.note(),
        }
    }
}

/// The cloud a registration error is about ("source cloud", "demo cloud", …), if any.
pub fn cloud_named_in(e: &RegistrationError) -> Option<&'static str> {
    match e {
        RegistrationError::TooFewPoints { what, .. }
        | RegistrationError::NonFinite { what, .. }
        | RegistrationError::Degenerate { what, .. }
        | RegistrationError::RankDeficient { what, .. } => Some(what),
        _ => None,
    }
}

/// Reads a whole text file.
///
/// # Errors
/// [`CliError::Read`] naming the file.
pub fn read_text(path: &Path) -> Result<String, CliError> {
    fs::read_to_string(path).map_err(|source| CliError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// The registration parameters of `setting`, with the fields given in the JSON object of
/// `file` (if any) replacing the preset's, validated.
///
/// The file holds a JSON object with any of the fields of [`RpmParams`], e.g.
/// `{"n_iter": 30, "reg_final": 0.05, "kernel": "laplacian"}`.
///
/// # Errors
/// [`CliError::Json`] naming the file, the line and the column for malformed JSON, an unknown
/// key or a value of the wrong type; [`CliError::InFile`] (or [`CliError::Registration`]
/// without a file) for a value out of range, naming the parameter.
pub fn load_params(setting: Setting, file: Option<&Path>) -> Result<RpmParams, CliError> {
    let base = setting.params();
    let Some(path) = file else {
        base.validate()?;
        return Ok(base);
    };
    let text = read_text(path)?;
    let json_err = |e: serde_json::Error| CliError::Json {
        path: path.to_path_buf(),
        message: format!("invalid registration parameters: {e}"),
    };
    // Checks keys and types against RpmParams (deny_unknown_fields), with line and column.
    serde_json::from_str::<RpmParams>(&text).map_err(json_err)?;
    let overrides: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(&text).map_err(json_err)?;
    let mut merged = serde_json::to_value(base).map_err(json_err)?;
    if let serde_json::Value::Object(fields) = &mut merged {
        fields.extend(overrides);
    }
    let params: RpmParams = serde_json::from_value(merged).map_err(json_err)?;
    params.validate().map_err(|source| CliError::InFile {
        path: path.to_path_buf(),
        source,
        note: String::new(),
    })?;
    Ok(params)
}

/// Reads and validates a map written by `lfd register --out`.
///
/// # Errors
/// [`CliError::Json`] naming the file, line and column if it is not a serialized map;
/// [`CliError::InFile`] if the map is inconsistent (lengths, non-finite numbers, scales).
pub fn load_map(path: &Path) -> Result<Tps, CliError> {
    let text = read_text(path)?;
    let map: Tps = serde_json::from_str(&text).map_err(|e| CliError::Json {
        path: path.to_path_buf(),
        message: format!("not a TPS map: {e}"),
    })?;
    map.validate().map_err(|source| CliError::InFile {
        path: path.to_path_buf(),
        source,
        note: String::new(),
    })?;
    Ok(map)
}

/// Creates a directory and its parents.
///
/// # Errors
/// [`CliError::Write`] naming the directory.
pub fn create_dir(path: &Path) -> Result<(), CliError> {
    fs::create_dir_all(path).map_err(|source| CliError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Milliseconds of a duration, as a float.
pub fn millis(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_names_the_file_and_keeps_nothing() {
        let dir = std::env::temp_dir().join(format!("lfd_cli_files_{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        create_dir(&dir).unwrap();
        let path = dir.join("missing/out.json");
        let msg = write_atomic(&path, b"{}").unwrap_err().to_string();
        assert!(
            msg.starts_with(&format!("cannot write {}: ", path.display())),
            "{msg}"
        );
        let ok = dir.join("out.json");
        write_json(&ok, &[1, 2]).unwrap();
        assert_eq!(read_text(&ok).unwrap(), "[\n  1,\n  2\n]\n");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }
}
