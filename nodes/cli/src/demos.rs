//! `lfd demos`: the demonstration library from the command line (list, show, export, import,
//! delete) and `lfd demos bench`, the lookup time against library size.

use std::fmt;
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};
use lfd_cloud::synth::make_library;
use lfd_demo_library::exchange::{export_segment, import_segment};
use lfd_demo_library::synth::multi_segment_recording;
use lfd_demo_library::{Library, NearestIndex, Recording, SegmentInfo, SegmentKey};
use lfd_registration::RpmParams;
use serde::Serialize;

use crate::error::CliError;

/// The `lfd demos` commands.
#[derive(Debug, Clone, Subcommand)]
pub enum DemosCommand {
    /// List the stored segments.
    List(ListArgs),
    /// Show one segment's summary and sizes.
    Show(SegmentArgs),
    /// Write a segment, a demonstration or the whole library as PCD + CSV files.
    Export(ExportArgs),
    /// Store exported segments, demonstrations or a whole exported library as new
    /// demonstrations.
    Import(ImportArgs),
    /// Delete a demonstration and its recordings.
    Delete(DeleteArgs),
    /// Time nearest-segment lookups on a synthetic library of N segments.
    Bench(BenchArgs),
}

/// `lfd demos list`.
#[derive(Debug, Clone, Args)]
pub struct ListArgs {
    /// The library file.
    #[arg(long)]
    pub library: PathBuf,
    /// Only this task's segments.
    #[arg(long)]
    pub task: Option<String>,
}

/// `lfd demos show`.
#[derive(Debug, Clone, Args)]
pub struct SegmentArgs {
    /// The library file.
    #[arg(long)]
    pub library: PathBuf,
    /// Demonstration id.
    #[arg(long)]
    pub demo: String,
    /// Segment index.
    #[arg(long, default_value_t = 0)]
    pub segment: u32,
}

/// `lfd demos export`.
#[derive(Debug, Clone, Args)]
pub struct ExportArgs {
    /// The library file.
    #[arg(long)]
    pub library: PathBuf,
    /// Demonstration id (default: every demonstration, into `OUT/<demo id>/segment_<k>/`).
    #[arg(long)]
    pub demo: Option<String>,
    /// Only this segment of `--demo` (default: all, into `OUT/segment_<k>/`).
    #[arg(long, requires = "demo")]
    pub segment: Option<u32>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// `lfd demos import`.
#[derive(Debug, Clone, Args)]
pub struct ImportArgs {
    /// The library file (created if missing).
    #[arg(long)]
    pub library: PathBuf,
    /// What `lfd demos export` wrote: segment directories (`segment.json`; together one
    /// demonstration, in the order given), demonstration directories (`segment_<k>/`; one
    /// demonstration each) or whole exported libraries (demonstration directories; each one
    /// a demonstration, in name order).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
}

/// `lfd demos delete`.
#[derive(Debug, Clone, Args)]
pub struct DeleteArgs {
    /// The library file.
    #[arg(long)]
    pub library: PathBuf,
    /// Demonstration id.
    #[arg(long)]
    pub demo: String,
}

/// `lfd demos bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Segments in the synthetic library.
    #[arg(long, default_value_t = 1000)]
    pub segments: usize,
    /// Points per look cloud.
    #[arg(long, default_value_t = 200)]
    pub points: usize,
    /// Prefilter size of the prefiltered lookups.
    #[arg(long, default_value_t = 200)]
    pub prefilter: usize,
    /// Also time a full scan (every segment registered).
    #[arg(long)]
    pub full: bool,
    /// Where to put the library (default: a temporary directory, removed afterwards).
    #[arg(long)]
    pub dir: Option<PathBuf>,
}

/// What a `lfd demos` command did.
#[derive(Debug, Clone, Serialize)]
pub struct DemosReport {
    /// Short summary.
    #[serde(skip)]
    pub summary: String,
    /// The details.
    pub details: serde_json::Value,
}

impl fmt::Display for DemosReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.summary)
    }
}

fn lib_err(e: lfd_demo_library::DemoError) -> CliError {
    CliError::Demos(e.to_string())
}

fn line(i: &SegmentInfo) -> String {
    format!(
        "{}/{}  {}  {} points  {:.2} s  arms [{}]{}{}",
        i.key.demo_id,
        i.key.index,
        i.task,
        i.num_points,
        i.duration,
        i.arms_used.join(", "),
        if i.is_done { "  done" } else { "" },
        if i.is_recovery { "  recovery" } else { "" }
    )
}

fn json<T: Serialize>(v: &T) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

/// Runs one `lfd demos` command.
///
/// # Errors
/// [`CliError::Demos`] naming the library, demonstration or file at fault.
pub fn demos(cmd: &DemosCommand) -> Result<DemosReport, CliError> {
    match cmd {
        DemosCommand::List(a) => {
            let lib = Library::open_existing(&a.library).map_err(lib_err)?;
            let v = lib.list(a.task.as_deref()).map_err(lib_err)?;
            let mut summary = format!("{} segments in {}", v.len(), a.library.display());
            for i in &v {
                summary += &format!("\n{}", line(i));
            }
            Ok(DemosReport {
                summary,
                details: json(&v),
            })
        }
        DemosCommand::Show(a) => {
            let lib = Library::open_existing(&a.library).map_err(lib_err)?;
            let s = lib.get(&a.demo, a.segment).map_err(lib_err)?;
            let d = &s.data;
            let bags: Vec<String> = lib
                .bags_of(&a.demo)
                .map_err(lib_err)?
                .iter()
                .map(|p| p.display().to_string())
                .collect();
            let summary = format!(
                "{}\n{} samples of {} joints, tool frames [{}], gripper joints [{}]\nrecordings: {}",
                line(&s.info),
                d.len(),
                d.joint_names.len(),
                d.tool_frames.join(", "),
                d.gripper_joints.join(", "),
                bags.join(", ")
            );
            Ok(DemosReport {
                summary,
                details: serde_json::json!({"segment": json(&s.info), "samples": d.len(), "joint_names": d.joint_names, "tool_frames": d.tool_frames, "gripper_joints": d.gripper_joints, "recordings": bags}),
            })
        }
        DemosCommand::Export(a) => {
            let lib = Library::open_existing(&a.library).map_err(lib_err)?;
            let Some(demo) = &a.demo else {
                return export_library(&lib, a);
            };
            let indices: Vec<u32> = match a.segment {
                Some(k) => vec![k],
                None => {
                    let n = lib.segment_count(demo).map_err(lib_err)?;
                    if n == 0 {
                        return Err(CliError::Demos(format!(
                            "no demonstration '{demo}' in the library"
                        )));
                    }
                    (0..n).collect()
                }
            };
            let mut written = Vec::new();
            for k in &indices {
                let s = lib.get(demo, *k).map_err(lib_err)?;
                let dir = if a.segment.is_some() {
                    a.out.clone()
                } else {
                    a.out.join(format!("segment_{k}"))
                };
                for f in export_segment(&s, &dir).map_err(lib_err)? {
                    written.push(f.display().to_string());
                }
            }
            Ok(DemosReport {
                summary: format!(
                    "exported {} segment(s) of {demo} to {} ({} files)",
                    indices.len(),
                    a.out.display(),
                    written.len()
                ),
                details: serde_json::json!({"files": written}),
            })
        }
        DemosCommand::Import(a) => {
            // Every directory is read before the library is touched.
            let demos = demonstrations_in(&a.dirs)?
                .iter()
                .map(|dirs| read_demo(dirs))
                .collect::<Result<Vec<_>, _>>()?;
            let mut lib = Library::open(&a.library).map_err(lib_err)?;
            if demos.len() == 1 {
                let one = demos.into_iter().next().unwrap_or_default();
                return store_demo(&mut lib, one);
            }
            let n = demos.len();
            let mut stored = Vec::new();
            let mut segments = 0;
            for d in demos {
                segments += d.len();
                stored.push(store_demo(&mut lib, d)?.details);
            }
            Ok(DemosReport {
                summary: format!(
                    "imported {n} demonstration(s), {segments} segment(s), into {}",
                    a.library.display()
                ),
                details: serde_json::Value::Array(stored),
            })
        }
        DemosCommand::Delete(a) => {
            let mut lib = Library::open_existing(&a.library).map_err(lib_err)?;
            let n = lib.delete(&a.demo).map_err(lib_err)?;
            Ok(DemosReport {
                summary: format!("deleted {} ({n} segments)", a.demo),
                details: serde_json::json!({"demo_id": a.demo, "segments_deleted": n}),
            })
        }
        DemosCommand::Bench(a) => bench(a),
    }
}

/// `lfd demos export` without `--demo`: every demonstration into `OUT/<demo id>/`.
fn export_library(lib: &Library, a: &ExportArgs) -> Result<DemosReport, CliError> {
    let all = lib.list(None).map_err(lib_err)?;
    if all.is_empty() {
        return Err(CliError::Demos(format!(
            "{}: the library holds no segment",
            a.library.display()
        )));
    }
    let mut files = 0;
    let mut demos: Vec<String> = Vec::new();
    for info in &all {
        let s = lib
            .get(&info.key.demo_id, info.key.index)
            .map_err(lib_err)?;
        let dir = a
            .out
            .join(&info.key.demo_id)
            .join(format!("segment_{}", info.key.index));
        files += export_segment(&s, &dir).map_err(lib_err)?.len();
        if demos.last() != Some(&info.key.demo_id) {
            demos.push(info.key.demo_id.clone());
        }
    }
    Ok(DemosReport {
        summary: format!(
            "exported {} demonstration(s), {} segment(s), to {} ({files} files)",
            demos.len(),
            all.len(),
            a.out.display()
        ),
        details: serde_json::json!({"demonstrations": demos, "segments": all.len(), "files": files}),
    })
}

/// Whether `dir` is one exported segment.
fn is_segment_dir(dir: &std::path::Path) -> bool {
    dir.join("segment.json").is_file()
}

/// The `segment_<k>/` directories of a demonstration directory, in index order (none if it
/// is not one).
fn segment_dirs(dir: &std::path::Path) -> Result<Vec<PathBuf>, CliError> {
    let mut found: Vec<(u32, PathBuf)> = Vec::new();
    for e in read_dir(dir)? {
        let k = e
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_prefix("segment_"))
            .and_then(|k| k.parse::<u32>().ok());
        if let (Some(k), true) = (k, is_segment_dir(&e)) {
            found.push((k, e));
        }
    }
    found.sort();
    if let Some((pos, (k, _))) = found
        .iter()
        .enumerate()
        .find(|(i, (k, _))| *k as usize != *i)
    {
        return Err(CliError::Demos(format!(
            "{}: segment_{k} without segment_{pos}",
            dir.display()
        )));
    }
    Ok(found.into_iter().map(|(_, d)| d).collect())
}

fn read_dir(dir: &std::path::Path) -> Result<Vec<PathBuf>, CliError> {
    let rd =
        std::fs::read_dir(dir).map_err(|e| CliError::Demos(format!("{}: {e}", dir.display())))?;
    let mut v = Vec::new();
    for e in rd {
        let e = e.map_err(|e| CliError::Demos(format!("{}: {e}", dir.display())))?;
        v.push(e.path());
    }
    v.sort();
    Ok(v)
}

/// The demonstrations that `dirs` hold, each as its segment directories in order.
fn demonstrations_in(dirs: &[PathBuf]) -> Result<Vec<Vec<PathBuf>>, CliError> {
    if dirs.iter().all(|d| is_segment_dir(d)) {
        return Ok(vec![dirs.to_vec()]);
    }
    let mut demos = Vec::new();
    for d in dirs {
        if is_segment_dir(d) {
            return Err(CliError::Demos(format!(
                "{}: a segment directory given beside demonstration or library directories",
                d.display()
            )));
        }
        let own = segment_dirs(d)?;
        if !own.is_empty() {
            demos.push(own);
            continue;
        }
        let mut any = false;
        for sub in read_dir(d)? {
            if sub.is_dir() {
                let segs = segment_dirs(&sub)?;
                if !segs.is_empty() {
                    demos.push(segs);
                    any = true;
                }
            }
        }
        if !any {
            return Err(CliError::Demos(format!(
                "{}: no exported segment, demonstration or library (segment.json, segment_<k>/ or <demo>/segment_<k>/)",
                d.display()
            )));
        }
    }
    Ok(demos)
}

/// Reads the exported segment directories `dirs` of one demonstration (keyed later, when
/// stored).
fn read_demo(dirs: &[PathBuf]) -> Result<Vec<lfd_demo_library::Segment>, CliError> {
    let mut segments = Vec::new();
    for (k, d) in dirs.iter().enumerate() {
        let key = SegmentKey {
            demo_id: String::new(),
            index: k as u32,
        };
        segments.push(import_segment(d, key).map_err(lib_err)?);
    }
    if let Some(first) = segments.first() {
        let task = &first.info.task;
        if let Some(s) = segments.iter().find(|s| &s.info.task != task) {
            return Err(CliError::Demos(format!(
                "the segments are of different tasks ('{task}' and '{}')",
                s.info.task
            )));
        }
    }
    Ok(segments)
}

/// Stores `segments` (read by [`read_demo`]) as one new demonstration.
fn store_demo(
    lib: &mut Library,
    mut segments: Vec<lfd_demo_library::Segment>,
) -> Result<DemosReport, CliError> {
    let id = lib.reserve_demo_id().map_err(lib_err)?;
    for s in &mut segments {
        s.info.key.demo_id = id.clone();
    }
    let task = segments
        .first()
        .map(|s| s.info.task.clone())
        .unwrap_or_default();
    let rec = Recording {
        demo_id: id.clone(),
        task,
        segments,
        bag: Vec::new(),
    };
    let stored = lib.commit(&rec).map_err(lib_err)?;
    Ok(DemosReport {
        summary: format!("imported {} segment(s) as {id}", stored.len()),
        details: json(&stored),
    })
}

fn bench(a: &BenchArgs) -> Result<DemosReport, CliError> {
    if a.segments == 0 {
        return Err(CliError::Demos("--segments must be at least 1".into()));
    }
    let tmp = match &a.dir {
        Some(d) => d.clone(),
        None => std::env::temp_dir().join(format!("lfd_demos_bench_{}", std::process::id())),
    };
    std::fs::create_dir_all(&tmp)
        .map_err(|e| CliError::Demos(format!("{}: {e}", tmp.display())))?;
    let path = tmp.join(format!("bench_{}.db", a.segments));
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_dir_all(tmp.join(format!("bench_{}.db.bags", a.segments)));
    let truth = a.segments / 2;
    let t = Instant::now();
    let data = make_library(2026, a.segments, a.points, truth);
    let gen_s = t.elapsed().as_secs_f64();
    let mut lib = Library::open(&path).map_err(lib_err)?;
    let clouds: Vec<Vec<[f64; 3]>> = data.demos.iter().map(|d| d.points.clone()).collect();
    let rec = multi_segment_recording("demo-000001", "overhand_knot", &clouds, 2);
    let t = Instant::now();
    lib.commit(&rec).map_err(lib_err)?;
    let store_s = t.elapsed().as_secs_f64();
    let mut index = NearestIndex::new(RpmParams::cost());
    let mut runs = Vec::new();
    let mut time = |label: &str,
                    prefilter: usize,
                    index: &mut NearestIndex|
     -> Result<(), CliError> {
        let t = Instant::now();
        let (top, st) = index
            .find(&lib, &data.scene.points, 1, None, prefilter)
            .map_err(lib_err)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let correct = top.first().is_some_and(|n| n.key.index as usize == truth);
        runs.push(serde_json::json!({"run": label, "prefilter": prefilter, "registered": st.registered, "prepared": st.prepared, "ms": ms, "correct": correct}));
        Ok(())
    };
    time("prefilter, first (prepares)", a.prefilter, &mut index)?;
    time("prefilter, cached", a.prefilter, &mut index)?;
    if a.full {
        time("full scan, first (prepares)", 0, &mut index)?;
        time("full scan, cached", 0, &mut index)?;
    }
    if a.dir.is_none() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    let mut summary = format!(
        "{} segments of {} points: generated in {gen_s:.1} s, stored in {store_s:.1} s",
        a.segments, a.points
    );
    for r in &runs {
        summary += &format!(
            "\n{:<28} registered {:>6}  prepared {:>6}  {:>9.1} ms  true demo first: {}",
            r["run"].as_str().unwrap_or(""),
            r["registered"],
            r["prepared"],
            r["ms"].as_f64().unwrap_or(f64::NAN),
            r["correct"]
        );
    }
    Ok(DemosReport {
        summary,
        details: serde_json::json!({"segments": a.segments, "points": a.points, "store_s": store_s, "runs": runs}),
    })
}
