//! `lfd synth pair` and `lfd synth library`: synthetic ropes with ground truth
//! ([`lfd_cloud::synth`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use lfd_cloud::rng::Rng;
use lfd_cloud::synth::{make_library, make_pair, sample_poses, warp_poses};
use lfd_cloud::{write_pcd, write_poses_csv, PcdEncoding};
use serde::Serialize;

use crate::args::{SynthLibraryArgs, SynthPairArgs};
use crate::error::CliError;
use crate::files::{create_dir, write_atomic, write_json};

/// Fewest points per rope `synth` accepts.
pub const MIN_POINTS: usize = 10;
/// Most points per rope `synth` accepts.
pub const MAX_POINTS: usize = 100_000;
/// Most demonstrations `synth library` accepts.
pub const MAX_DEMOS: usize = 10_000;
/// Number of gripper poses `synth pair` writes.
pub const PAIR_POSES: usize = 8;
/// The poses of `synth pair --seed N` are drawn from `Rng::seed_from_u64(N ^ POSE_SEED_MIX)`,
/// a stream independent of the pair's own.
pub const POSE_SEED_MIX: u64 = 0x706f_7365_735f_6c66;

/// What `lfd synth pair` wrote.
#[derive(Debug, Clone, Serialize)]
pub struct SynthPairReport {
    /// The output directory.
    pub out: String,
    /// The seed.
    pub seed: u64,
    /// Points of the source rope.
    pub source_points: usize,
    /// Points of the target (after occlusion and outliers).
    pub target_points: usize,
    /// Gripper poses written.
    pub poses: usize,
    /// Largest displacement of the ground-truth deformation, metres.
    pub max_displacement: f64,
    /// The files written, relative to `out`.
    pub files: Vec<String>,
}

/// What `lfd synth library` wrote.
#[derive(Debug, Clone, Serialize)]
pub struct SynthLibraryReport {
    /// The output directory.
    pub out: String,
    /// The seed.
    pub seed: u64,
    /// Number of demonstrations written to `out/demos`.
    pub demos: usize,
    /// Points per demonstration.
    pub n: usize,
    /// Points of the scene.
    pub scene_points: usize,
    /// Name of the demonstration the scene was made from.
    #[serde(rename = "true")]
    pub true_name: String,
}

fn check_points(n: usize) -> Result<(), CliError> {
    if !(MIN_POINTS..=MAX_POINTS).contains(&n) {
        return Err(CliError::Usage(format!(
            "--n must be between {MIN_POINTS} and {MAX_POINTS}, got {n}"
        )));
    }
    Ok(())
}

fn encoding(binary: bool) -> PcdEncoding {
    if binary {
        PcdEncoding::Binary
    } else {
        PcdEncoding::Ascii
    }
}

fn points_text(points: &[[f64; 3]]) -> String {
    let mut s = String::with_capacity(points.len() * 40);
    for p in points {
        let _ = writeln!(s, "{} {} {}", p[0], p[1], p[2]);
    }
    s
}

/// Runs `lfd synth pair`: writes `source.pcd`, `target.pcd`, `poses.csv` (gripper poses above
/// the source rope), `poses_gt.csv` (those poses through the true warp, eq. 3–4) and
/// `source_gt.txt` (the true warp of every source point, `x y z` per line).
///
/// # Errors
/// `--n` out of range, an unwritable directory.
pub fn pair(a: &SynthPairArgs) -> Result<SynthPairReport, CliError> {
    check_points(a.n)?;
    create_dir(&a.out)?;
    let pair = make_pair(a.seed, a.n);
    let mut rng = Rng::seed_from_u64(a.seed ^ POSE_SEED_MIX);
    let poses = sample_poses(&mut rng, &pair.src_clean, PAIR_POSES);
    let poses_gt = warp_poses(&pair.warp, &poses);
    let enc = encoding(a.binary);
    write_pcd(a.out.join("source.pcd"), &pair.src, enc)?;
    write_pcd(a.out.join("target.pcd"), &pair.tgt, enc)?;
    write_poses_csv(a.out.join("poses.csv"), &poses)?;
    write_poses_csv(a.out.join("poses_gt.csv"), &poses_gt)?;
    write_atomic(
        &a.out.join("source_gt.txt"),
        points_text(&pair.gt_src_warped).as_bytes(),
    )?;
    Ok(SynthPairReport {
        out: a.out.display().to_string(),
        seed: a.seed,
        source_points: pair.src.len(),
        target_points: pair.tgt.len(),
        poses: poses.len(),
        max_displacement: pair.warp.max_displacement,
        files: [
            "source.pcd",
            "target.pcd",
            "poses.csv",
            "poses_gt.csv",
            "source_gt.txt",
        ]
        .map(String::from)
        .to_vec(),
    })
}

/// `demo017` for index 17 of 148 (at least three digits, more when there are more demos).
pub fn demo_name(index: usize, n_demos: usize) -> String {
    let width = n_demos.saturating_sub(1).to_string().len().max(3);
    format!("demo{index:0width$}")
}

/// Refuses to mix a new library into `demos/` holding `*.pcd` files it would not overwrite
/// (`lfd nearest` would rank them too).
fn check_stale(demos_dir: &Path, names: &[String]) -> Result<(), CliError> {
    let Ok(entries) = std::fs::read_dir(demos_dir) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let is_pcd = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("pcd"));
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        let ours = path.extension().is_some_and(|e| e == "pcd")
            && stem.is_some_and(|s| names.contains(&s));
        if is_pcd && !ours {
            return Err(CliError::Directory {
                path: demos_dir.to_path_buf(),
                message: format!(
                    "already holds {}, which is not part of the new library; write it to an \
                     empty directory",
                    path.file_name()
                        .map(|s| s.to_string_lossy())
                        .unwrap_or_default()
                ),
            });
        }
    }
    Ok(())
}

/// Truth file of a library.
#[derive(Serialize)]
struct Truth<'a> {
    #[serde(rename = "true")]
    true_name: &'a str,
    seed: u64,
}

/// Runs `lfd synth library`: writes `demos/demoNNN.pcd`, `scene.pcd` (demo `--true-index`
/// warped, noisy, occluded, with outliers) and `truth.json` (`{"true": "demo017", "seed": N}`).
///
/// # Errors
/// Counts out of range, `--true-index` ≥ `--demos`, a `demos/` directory holding other
/// clouds, an unwritable directory.
pub fn library(a: &SynthLibraryArgs) -> Result<SynthLibraryReport, CliError> {
    check_points(a.n)?;
    if a.demos == 0 || a.demos > MAX_DEMOS {
        return Err(CliError::Usage(format!(
            "--demos must be between 1 and {MAX_DEMOS}, got {}",
            a.demos
        )));
    }
    if a.true_index >= a.demos {
        return Err(CliError::Usage(format!(
            "--true-index {} must be below --demos {} (demos are numbered from 0)",
            a.true_index, a.demos
        )));
    }
    let names: Vec<String> = (0..a.demos).map(|i| demo_name(i, a.demos)).collect();
    let demos_dir: PathBuf = a.out.join("demos");
    check_stale(&demos_dir, &names)?;
    create_dir(&demos_dir)?;
    let lib = make_library(a.seed, a.demos, a.n, a.true_index);
    let enc = encoding(a.binary);
    for (name, demo) in names.iter().zip(&lib.demos) {
        write_pcd(demos_dir.join(format!("{name}.pcd")), demo, enc)?;
    }
    write_pcd(a.out.join("scene.pcd"), &lib.scene, enc)?;
    let true_name = names[a.true_index].clone();
    write_json(
        &a.out.join("truth.json"),
        &Truth {
            true_name: &true_name,
            seed: a.seed,
        },
    )?;
    Ok(SynthLibraryReport {
        out: a.out.display().to_string(),
        seed: a.seed,
        demos: a.demos,
        n: a.n,
        scene_points: lib.scene.len(),
        true_name,
    })
}
