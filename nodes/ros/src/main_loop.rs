//! The thin `main` every node shares: parse the command line, answer `--help` /
//! `--help-params`, start the async runtime, run the node, map errors to exit codes.

use std::future::Future;
use std::process::ExitCode;

use crate::error::RuntimeError;
use crate::params::{ParamSpec, RosArgs};

/// Runs a node's `run` function from `main`.
///
/// # Arguments
/// * `binary` — the executable's name (for messages).
/// * `summary` — one line saying what the node does (for `--help`).
/// * `specs` — the node's parameters (for `--help-params`).
/// * `run` — the node, given the parsed ROS arguments.
///
/// # Returns
/// 0 on a clean stop, 1 if the node failed (message on stderr), 2 for bad arguments.
pub fn run_node<F, Fut>(binary: &str, summary: &str, specs: &[ParamSpec], run: F) -> ExitCode
where
    F: FnOnce(RosArgs) -> Fut,
    Fut: Future<Output = Result<(), RuntimeError>>,
{
    let args = match RosArgs::parse(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{binary}: {e}");
            return ExitCode::from(2);
        }
    };
    if args.other.iter().any(|a| a == "--help" || a == "-h") {
        println!(
            "{binary}: {summary}\n\nusage: {binary} [--help-params] [--ros-args --params-file FILE -p name:=value -r __node:=NAME -r __ns:=/NS --log-level LEVEL]"
        );
        return ExitCode::SUCCESS;
    }
    if args.other.iter().any(|a| a == "--help-params") {
        println!("{}", crate::node::describe_params(specs));
        return ExitCode::SUCCESS;
    }
    if let Some(a) = args.other.first() {
        eprintln!("{binary}: unknown argument {a:?} (ROS arguments go after --ros-args)");
        return ExitCode::from(2);
    }
    block_on_node(binary, run(args))
}

/// Runs a node's future to its end from `main`, for a `main` that parses its own command line:
/// starts the async runtime (2 worker threads), installs the SIGINT/SIGTERM handlers before
/// `node` starts, and maps the outcome to an exit code.
///
/// # Arguments
/// * `binary` — the executable's name (for messages).
/// * `node` — the node, ready to run.
///
/// # Returns
/// 0 on a clean stop, 1 if the node failed or the runtime could not start (message on
/// stderr).
pub fn block_on_node<Fut>(binary: &str, node: Fut) -> ExitCode
where
    Fut: Future<Output = Result<(), RuntimeError>>,
{
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{binary}: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let node = async {
        crate::shutdown::install()
            .map_err(|e| RuntimeError::Ros(format!("cannot install signal handlers: {e}")))?;
        node.await
    };
    match runtime.block_on(node) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{binary}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Silences logging for the rest of the process: for a client whose last output line matters
/// (a verdict, a summary), called just before its DDS participant is dropped, whose teardown
/// in a private network namespace only logs errors about leaving multicast groups on
/// interfaces the namespace does not have.
pub fn mute_teardown_logs() {
    log::set_max_level(log::LevelFilter::Off);
}
