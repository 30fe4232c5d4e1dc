//! Segments as plain files, for users' own tools and for moving demonstrations between
//! libraries: a directory per segment with
//!
//! | file | content |
//! | --- | --- |
//! | `segment.json` | the summary, joint/tool/gripper names |
//! | `look.pcd` | the look cloud (binary PCD, base frame) |
//! | `joints.csv` | `stamp_ns,<joint>...`, one row per sample |
//! | `grippers.csv` | `stamp_ns,<gripper joint>...` |
//! | `<tool_frame>.csv` | the tool poses, `x,y,z,qx,qy,qz,qw` (lfd's pose CSV) |
//!
//! Numbers in the CSV files are written in Rust's shortest round-trip form, so an import
//! reads back the exported values exactly (the PCD stores float32).

use std::path::{Path, PathBuf};

use lfd_cloud::{PcdEncoding, PointCloud};
use serde::{Deserialize, Serialize};

use crate::error::{DemoError, Result};
use crate::segment::{Segment, SegmentData, SegmentInfo, SegmentKey};

#[derive(Serialize, Deserialize)]
struct Meta {
    demo_id: String,
    index: u32,
    task: String,
    arms_used: Vec<String>,
    is_done: bool,
    is_recovery: bool,
    note: String,
    created_ns: i64,
    joint_names: Vec<String>,
    tool_frames: Vec<String>,
    gripper_joints: Vec<String>,
}

fn write(path: &Path, text: &str) -> Result<()> {
    lfd_cloud::write_atomic(path, text.as_bytes()).map_err(|e| DemoError::Invalid(e.to_string()))
}

fn table(stamps: &[i64], names: &[String], rows: &[Vec<f64>]) -> String {
    let mut s = String::from("stamp_ns");
    for n in names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (t, r) in stamps.iter().zip(rows) {
        s.push_str(&t.to_string());
        for v in r {
            s.push(',');
            s.push_str(&v.to_string());
        }
        s.push('\n');
    }
    s
}

/// Writes a segment into `dir` (created if needed).
///
/// # Returns
/// The files written.
///
/// # Errors
/// A file cannot be written (the message names it).
pub fn export_segment(s: &Segment, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(crate::error::io("cannot create", dir))?;
    let d = &s.data;
    let meta = Meta {
        demo_id: s.info.key.demo_id.clone(),
        index: s.info.key.index,
        task: s.info.task.clone(),
        arms_used: s.info.arms_used.clone(),
        is_done: s.info.is_done,
        is_recovery: s.info.is_recovery,
        note: s.info.note.clone(),
        created_ns: s.info.created_ns,
        joint_names: d.joint_names.clone(),
        tool_frames: d.tool_frames.clone(),
        gripper_joints: d.gripper_joints.clone(),
    };
    let mut files = Vec::new();
    let p = dir.join("segment.json");
    write(
        &p,
        &serde_json::to_string_pretty(&meta).map_err(|e| DemoError::Invalid(e.to_string()))?,
    )?;
    files.push(p);
    let p = dir.join("look.pcd");
    lfd_cloud::write_pcd(
        &p,
        &PointCloud::new(d.look_cloud.clone()),
        PcdEncoding::Binary,
    )
    .map_err(|e| DemoError::Invalid(e.to_string()))?;
    files.push(p);
    let p = dir.join("joints.csv");
    write(&p, &table(&d.stamps_ns, &d.joint_names, &d.positions))?;
    files.push(p);
    let p = dir.join("grippers.csv");
    write(
        &p,
        &table(&d.stamps_ns, &d.gripper_joints, &d.gripper_values),
    )?;
    files.push(p);
    for (f, poses) in d.tool_frames.iter().zip(&d.tool_poses) {
        let p = dir.join(format!("{f}.csv"));
        let mut s = String::from("x,y,z,qx,qy,qz,qw\n");
        for q in poses {
            let row: Vec<String> = q.iter().map(|v| v.to_string()).collect();
            s.push_str(&row.join(","));
            s.push('\n');
        }
        write(&p, &s)?;
        files.push(p);
    }
    Ok(files)
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(crate::error::io("cannot read", path))
}

fn parse_table(path: &Path, width: usize) -> Result<(Vec<i64>, Vec<Vec<f64>>)> {
    let text = read(path)?;
    let bad =
        |line: usize, m: String| DemoError::Invalid(format!("{}:{line}: {m}", path.display()));
    let mut stamps = Vec::new();
    let mut rows = Vec::new();
    for (i, l) in text.lines().enumerate().skip(1) {
        if l.trim().is_empty() {
            continue;
        }
        let mut it = l.split(',');
        let t = it
            .next()
            .and_then(|v| v.trim().parse::<i64>().ok())
            .ok_or_else(|| bad(i + 1, "the first column must be an integer stamp_ns".into()))?;
        let r: Vec<f64> = it
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .map_err(|_| bad(i + 1, format!("{v:?} is not a number")))
            })
            .collect::<Result<_>>()?;
        if r.len() != width {
            return Err(bad(i + 1, format!("{} values, expected {width}", r.len())));
        }
        stamps.push(t);
        rows.push(r);
    }
    Ok((stamps, rows))
}

/// Reads a segment directory written by [`export_segment`].
///
/// # Arguments
/// * `dir` — the directory.
/// * `key` — the id and index the segment gets.
///
/// # Errors
/// A missing or malformed file (named), tables of different lengths, or data that fails
/// [`SegmentData::validate`].
pub fn import_segment(dir: &Path, key: SegmentKey) -> Result<Segment> {
    let meta_path = dir.join("segment.json");
    let meta: Meta = serde_json::from_str(&read(&meta_path)?)
        .map_err(|e| DemoError::Invalid(format!("{}: {e}", meta_path.display())))?;
    let look = lfd_cloud::read_pcd(dir.join("look.pcd"))
        .map_err(|e| DemoError::Invalid(e.to_string()))?
        .points;
    let (stamps_ns, positions) = parse_table(&dir.join("joints.csv"), meta.joint_names.len())?;
    let (g_stamps, gripper_values) =
        parse_table(&dir.join("grippers.csv"), meta.gripper_joints.len())?;
    if g_stamps != stamps_ns {
        return Err(DemoError::Invalid(format!(
            "{}: grippers.csv and joints.csv have different stamps",
            dir.display()
        )));
    }
    let mut tool_poses = Vec::new();
    for f in &meta.tool_frames {
        let p = dir.join(format!("{f}.csv"));
        let text = read(&p)?;
        let mut poses = Vec::new();
        for (i, l) in text.lines().enumerate().skip(1) {
            if l.trim().is_empty() {
                continue;
            }
            let v: Vec<f64> = l
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| {
                    DemoError::Invalid(format!("{}:{}: not 7 numbers", p.display(), i + 1))
                })?;
            let q: [f64; 7] = v.try_into().map_err(|_| {
                DemoError::Invalid(format!("{}:{}: not 7 numbers", p.display(), i + 1))
            })?;
            poses.push(q);
        }
        tool_poses.push(poses);
    }
    let data = SegmentData {
        look_cloud: look,
        joint_names: meta.joint_names,
        stamps_ns,
        positions,
        tool_frames: meta.tool_frames,
        tool_poses,
        gripper_joints: meta.gripper_joints,
        gripper_values,
    };
    data.validate()
        .map_err(|e| DemoError::Invalid(format!("{}: {e}", dir.display())))?;
    Ok(Segment {
        info: SegmentInfo {
            key,
            task: meta.task,
            arms_used: meta.arms_used,
            is_done: meta.is_done,
            is_recovery: meta.is_recovery,
            note: meta.note,
            created_ns: meta.created_ns,
            num_points: data.look_cloud.len() as u32,
            duration: data.duration(),
        },
        data,
    })
}
