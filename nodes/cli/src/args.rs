//! The command-line arguments (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use lfd_registration::RpmParams;
use serde::Serialize;

/// Learning from demonstrations by thin-plate-spline registration, offline.
///
/// Clouds are PCD files (ascii or binary, metres); gripper poses are CSV files with the header
/// `x,y,z,qx,qy,qz,qw`; fitted maps are JSON. Every file is written atomically.
#[derive(Debug, Clone, Parser)]
#[command(name = "lfd", version, propagate_version = true)]
pub struct Cli {
    /// Print one JSON object on stdout instead of a human-readable summary.
    #[arg(long, global = true)]
    pub json: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Clone, Subcommand)]
pub enum Command {
    /// Register SOURCE onto TARGET (bidirectional TPS-RPM) and report the cost terms.
    Register(RegisterArgs),
    /// Apply a saved map (from `register --out`) to the points of a cloud.
    Warp(WarpArgs),
    /// Register SOURCE onto TARGET and move gripper poses through the map (paper eq. 3–4).
    Transfer(TransferArgs),
    /// Rank every demonstration cloud (`*.pcd`) of a directory against a scene, cheapest first.
    Nearest(NearestArgs),
    /// Write synthetic rope data with ground truth.
    #[command(subcommand)]
    Synth(SynthCommand),
    /// The demonstration library: list, show, export, import, delete, bench.
    #[command(subcommand)]
    Demos(crate::demos::DemosCommand),
    /// Run a simulated rope scenario headless (optionally tie the scripted overhand knot or
    /// perturb), write PNGs of it and print the knot judge's verdict.
    Sim(crate::sim::Args),
    /// Draw the seeded start layouts of the rope (straight, arc, S, U, loop, random) and list
    /// their kinds.
    Layouts(crate::layouts::Args),
}

/// A registration parameter preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Setting {
    /// Accurate maps for trajectory transfer (unit-box scaling, 50 iterations, λ 10 → 0.1).
    Transfer,
    /// Registration cost for ranking demonstrations (20 iterations, λ 10 → 1).
    Cost,
}

impl Setting {
    /// The preset's parameters.
    pub fn params(self) -> RpmParams {
        match self {
            Self::Transfer => RpmParams::transfer(),
            Self::Cost => RpmParams::cost(),
        }
    }

    /// The preset's name as spelled on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Transfer => "transfer",
            Self::Cost => "cost",
        }
    }
}

/// Arguments of `lfd register`.
#[derive(Debug, Clone, Args)]
pub struct RegisterArgs {
    /// The source cloud (PCD).
    #[arg(value_name = "SOURCE.pcd")]
    pub source: PathBuf,
    /// The target cloud (PCD).
    #[arg(value_name = "TARGET.pcd")]
    pub target: PathBuf,
    /// Parameter preset.
    #[arg(long, value_enum, default_value_t = Setting::Transfer)]
    pub setting: Setting,
    /// JSON object of registration parameters (fields of RpmParams) overriding the preset.
    #[arg(long, value_name = "FILE.json")]
    pub params: Option<PathBuf>,
    /// Write the fitted forward map f: source → target here (JSON).
    #[arg(long, value_name = "MAP.json")]
    pub out: Option<PathBuf>,
    /// Write the fitted inverse map g: target → source here (JSON).
    #[arg(long, value_name = "MAP.json")]
    pub inverse_out: Option<PathBuf>,
    /// Draw a top view of the clouds, the warped source and the warped grid (PNG).
    #[arg(long, value_name = "OUT.png")]
    pub plot: Option<PathBuf>,
}

/// Arguments of `lfd warp`.
#[derive(Debug, Clone, Args)]
pub struct WarpArgs {
    /// A map written by `lfd register --out` or `lfd transfer --map-out`.
    #[arg(value_name = "MAP.json")]
    pub map: PathBuf,
    /// The points to warp (PCD); colours are kept.
    #[arg(value_name = "POINTS.pcd")]
    pub points: PathBuf,
    /// Where to write the warped cloud (PCD).
    #[arg(long, value_name = "OUT.pcd")]
    pub out: PathBuf,
    /// Write binary PCD data instead of ascii.
    #[arg(long)]
    pub binary: bool,
}

/// Arguments of `lfd transfer`.
#[derive(Debug, Clone, Args)]
pub struct TransferArgs {
    /// The demonstration's cloud (PCD).
    #[arg(value_name = "SOURCE.pcd")]
    pub source: PathBuf,
    /// The new scene's cloud (PCD).
    #[arg(value_name = "TARGET.pcd")]
    pub target: PathBuf,
    /// The demonstration's gripper poses (CSV, header `x,y,z,qx,qy,qz,qw`).
    #[arg(value_name = "POSES.csv")]
    pub poses: PathBuf,
    /// Where to write the transferred poses (CSV).
    #[arg(long, value_name = "OUT.csv")]
    pub out: PathBuf,
    /// Parameter preset.
    #[arg(long, value_enum, default_value_t = Setting::Transfer)]
    pub setting: Setting,
    /// JSON object of registration parameters (fields of RpmParams) overriding the preset.
    #[arg(long, value_name = "FILE.json")]
    pub params: Option<PathBuf>,
    /// Write the fitted forward map here (JSON).
    #[arg(long, value_name = "MAP.json")]
    pub map_out: Option<PathBuf>,
    /// Draw a top view with the demonstrated and transferred poses (PNG).
    #[arg(long, value_name = "OUT.png")]
    pub plot: Option<PathBuf>,
}

/// Arguments of `lfd nearest`.
#[derive(Debug, Clone, Args)]
pub struct NearestArgs {
    /// The scene cloud (PCD).
    #[arg(value_name = "SCENE.pcd")]
    pub scene: PathBuf,
    /// Directory of demonstration clouds: every `*.pcd` in it (not in subdirectories).
    #[arg(value_name = "DEMO_DIR")]
    pub demo_dir: PathBuf,
    /// Report only the K cheapest demonstrations (default: all).
    #[arg(long, value_name = "K")]
    pub top: Option<usize>,
    /// Parameter preset.
    #[arg(long, value_enum, default_value_t = Setting::Cost)]
    pub setting: Setting,
    /// JSON object of registration parameters (fields of RpmParams) overriding the preset.
    #[arg(long, value_name = "FILE.json")]
    pub params: Option<PathBuf>,
}

/// The `lfd synth` commands.
#[derive(Debug, Clone, Subcommand)]
pub enum SynthCommand {
    /// A source/target rope pair with the ground-truth warp of points and gripper poses.
    Pair(SynthPairArgs),
    /// A library of demonstration ropes and a scene made from one of them.
    Library(SynthLibraryArgs),
}

/// Arguments of `lfd synth pair`.
#[derive(Debug, Clone, Args)]
pub struct SynthPairArgs {
    /// Seed of the generator (the same seed gives the same files).
    #[arg(long)]
    pub seed: u64,
    /// Points per rope.
    #[arg(long, default_value_t = 200)]
    pub n: usize,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write binary PCD data instead of ascii.
    #[arg(long)]
    pub binary: bool,
}

/// Arguments of `lfd synth library`.
#[derive(Debug, Clone, Args)]
pub struct SynthLibraryArgs {
    /// Seed of the generator (the same seed gives the same files).
    #[arg(long)]
    pub seed: u64,
    /// Number of demonstrations.
    #[arg(long, default_value_t = 148)]
    pub demos: usize,
    /// Points per rope.
    #[arg(long, default_value_t = 200)]
    pub n: usize,
    /// Index of the demonstration the scene is made from.
    #[arg(long, default_value_t = 17)]
    pub true_index: usize,
    /// Output directory (created if missing); gets `demos/`, `scene.pcd`, `truth.json`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write binary PCD data instead of ascii.
    #[arg(long)]
    pub binary: bool,
}
