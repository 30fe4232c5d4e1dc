//! Running commands in a private network namespace, for tests and scripts that start nodes:
//! `unshare -n`, then loopback up ([`LO_UP`]), so no DDS traffic can leave loopback.

use std::process::{Command, Output};

/// Brings loopback up in a fresh network namespace (a bash line): with `ip` (iproute2) when
/// it is installed, otherwise with python3's `SIOCSIFFLAGS` ioctl (as `scripts/lo-up` does).
pub const LO_UP: &str = "if command -v ip >/dev/null; then ip link set lo up; else python3 -c 'import fcntl, socket, struct; fcntl.ioctl(socket.socket(socket.AF_INET, socket.SOCK_DGRAM), 0x8914, struct.pack(\"16sH22x\", b\"lo\", 1))'; fi";

/// Runs a bash script inside a new private network namespace with only `lo` up.
///
/// # Errors
/// `unshare` cannot be started (not installed, or no permission for namespaces).
pub fn run_in_private_netns(script: &str) -> std::io::Result<Output> {
    Command::new("unshare")
        .arg("-n")
        .arg("bash")
        .arg("-c")
        .arg(format!("set -e\n{LO_UP}\n{script}"))
        .output()
}
