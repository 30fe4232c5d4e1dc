//! Running commands in a private network namespace, for tests and scripts that start nodes:
//! `unshare -n`, then `ip link set lo up`, so no DDS traffic can leave loopback.

use std::process::{Command, Output};

/// Runs a bash script inside a new private network namespace with only `lo` up.
///
/// # Errors
/// `unshare` cannot be started (not installed, or no permission for namespaces).
pub fn run_in_private_netns(script: &str) -> std::io::Result<Output> {
    Command::new("unshare")
        .arg("-n")
        .arg("bash")
        .arg("-c")
        .arg(format!("set -e\nip link set lo up\n{script}"))
        .output()
}
