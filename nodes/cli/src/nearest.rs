//! `lfd nearest`: rank a directory of demonstrations against a scene (paper §4, eq. 12).

use std::path::{Path, PathBuf};
use std::time::Instant;

use lfd_registration::{DemoRanker, PreparedCloud, RegistrationError, RpmParams};
use serde::Serialize;

use crate::args::NearestArgs;
use crate::error::CliError;
use crate::files::{cloud_named_in, load_params, millis, LoadedCloud};

/// One demonstration in a ranking.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RankEntry {
    /// The demonstration's file stem (`demo017` for `demo017.pcd`).
    pub name: String,
    /// Its registration cost (`total`, lower is nearer).
    pub cost: f64,
}

/// What `lfd nearest` found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NearestReport {
    /// Preparation plus ranking, milliseconds (no file I/O).
    pub elapsed_ms: f64,
    /// Preparing the demonstrations ([`DemoRanker::new`]), milliseconds.
    pub prepare_ms: f64,
    /// Ranking the scene against them ([`DemoRanker::rank`]), milliseconds.
    pub rank_ms: f64,
    /// The cheapest demonstrations first.
    pub ranking: Vec<RankEntry>,
}

/// The `*.pcd` files directly in `dir` (not in subdirectories), sorted by name.
///
/// # Errors
/// [`CliError::Read`] if the directory cannot be listed.
pub fn demo_files(dir: &Path) -> Result<Vec<PathBuf>, CliError> {
    let read_err = |source| CliError::Read {
        path: dir.to_path_buf(),
        source,
    };
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(read_err)? {
        let path = entry.map_err(read_err)?.path();
        let is_pcd = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("pcd"));
        // `is_file` follows symbolic links; a dangling link is reported when it is read.
        if is_pcd && (path.is_file() || path.is_symlink()) {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

/// The first demonstration that cannot be prepared, named by its file (the ranker reports
/// only "demo cloud").
fn blame_demo(demos: &[LoadedCloud], params: &RpmParams, e: RegistrationError) -> CliError {
    if cloud_named_in(&e).is_some() {
        for d in demos {
            if let Err(err) = PreparedCloud::new("demo cloud", d.points(), params.scaling) {
                return d.error(err);
            }
        }
    }
    CliError::Registration(e)
}

/// Runs `lfd nearest`.
///
/// # Errors
/// An empty or unreadable directory, an unreadable or unusable demonstration or scene (named),
/// invalid parameters, `--top 0`.
pub fn nearest(a: &NearestArgs) -> Result<NearestReport, CliError> {
    if a.top == Some(0) {
        return Err(CliError::Usage("--top must be at least 1".into()));
    }
    let params = load_params(a.setting, a.params.as_deref())?;
    let files = demo_files(&a.demo_dir)?;
    if files.is_empty() {
        return Err(CliError::Directory {
            path: a.demo_dir.clone(),
            message: "no demonstration clouds (*.pcd) in this directory".into(),
        });
    }
    let demos = files
        .iter()
        .map(|f| LoadedCloud::read(f))
        .collect::<Result<Vec<_>, _>>()?;
    let scene = LoadedCloud::read(&a.scene)?;
    let clouds: Vec<Vec<[f64; 3]>> = demos.iter().map(|d| d.points().to_vec()).collect();

    let t0 = Instant::now();
    let ranker = DemoRanker::new(&clouds, params);
    let t1 = Instant::now();
    let ranker = ranker.map_err(|e| blame_demo(&demos, &params, e))?;
    let ranked = ranker.rank(scene.points());
    let t2 = Instant::now();
    let ranked = ranked.map_err(|e| match cloud_named_in(&e) {
        Some("scene cloud") => scene.error(e),
        _ => CliError::Registration(e),
    })?;

    let top = a.top.unwrap_or(ranked.len()).min(ranked.len());
    let ranking = ranked[..top]
        .iter()
        .map(|r| RankEntry {
            name: files[r.index]
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            cost: r.cost.total,
        })
        .collect();
    Ok(NearestReport {
        elapsed_ms: millis(t2 - t0),
        prepare_ms: millis(t1 - t0),
        rank_ms: millis(t2 - t1),
        ranking,
    })
}
