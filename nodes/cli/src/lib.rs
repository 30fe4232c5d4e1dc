//! # lfd_cli
//!
//! The library behind the `lfd` command line: offline registration of point clouds
//! (bidirectional TPS-RPM, paper §9.2), warping points and gripper poses through a fitted map
//! (paper eq. 3–4), ranking a library of demonstrations against a scene (paper §4, eq. 12),
//! synthetic rope benchmarks, and the picture of the paper's Fig. 1 (bottom row).
//!
//! `main.rs` only parses the arguments ([`Cli`]), calls [`run`] and prints the [`Output`]
//! (one JSON object with `--json`, a short summary otherwise) or the [`CliError`] (on stderr,
//! starting with `error: `, with a non-zero exit status).
//!
//! ```no_run
//! use clap::Parser;
//! let cli = lfd_cli::Cli::parse_from(["lfd", "synth", "pair", "--seed", "1", "--out", "/tmp/p"]);
//! let out = lfd_cli::run(&cli)?;
//! println!("{}", out.to_json());
//! # Ok::<(), lfd_cli::CliError>(())
//! ```
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod args;
pub mod demos;
pub mod error;
pub mod files;
pub mod layouts;
pub mod nearest;
pub mod output;
pub mod plot;
pub mod register;
pub mod sim;
pub mod synth;
pub mod warp;

pub use args::{Cli, Command, Setting, SynthCommand};
pub use error::CliError;
pub use output::Output;

/// Runs one command.
///
/// # Returns
/// What the command did, to be printed by the caller ([`Output::to_json`] or its
/// `Display` summary).
///
/// # Errors
/// Any [`CliError`]; its message names the file, argument or parameter at fault.
pub fn run(cli: &Cli) -> Result<Output, CliError> {
    match &cli.command {
        Command::Register(a) => register::register(a).map(Output::Register),
        Command::Warp(a) => warp::warp(a).map(Output::Warp),
        Command::Transfer(a) => register::transfer(a).map(Output::Transfer),
        Command::Nearest(a) => nearest::nearest(a).map(Output::Nearest),
        Command::Synth(SynthCommand::Pair(a)) => synth::pair(a).map(Output::SynthPair),
        Command::Synth(SynthCommand::Library(a)) => synth::library(a).map(Output::SynthLibrary),
        Command::Demos(c) => demos::demos(c).map(Output::Demos),
        Command::Layouts(a) => layouts::run(a).map(Output::Layouts),
        Command::Sim(a) => crate::sim::run(a)
            .map(Output::Sim)
            .map_err(|e| CliError::Sim(e.to_string())),
    }
}
