//! Node processes started by tests and tools: spawned with their ROS arguments, stopped with
//! SIGTERM (then SIGKILL) when dropped, so a failing test never leaves a node behind.

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The path of another package's binary built into the same target directory as the running
/// test (`target/<profile>/deps/<test>` → `target/<profile>/<name>`). Tests of one node use it
/// to start other nodes; `cargo test --workspace` builds every binary.
///
/// # Errors
/// The binary is not there (with the command that builds it).
pub fn sibling_binary(name: &str, package: &str) -> std::io::Result<std::path::PathBuf> {
    let exe = std::env::current_exe()?;
    let mut dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    if dir.file_name().is_some_and(|n| n == "deps") {
        dir.pop();
    }
    let p = dir.join(name);
    if p.is_file() {
        Ok(p)
    } else {
        Err(std::io::Error::other(format!(
            "{} is not built; run `cargo build -p {package}` (cargo test --workspace builds it)",
            p.display()
        )))
    }
}

/// A running node process.
#[derive(Debug)]
pub struct NodeProcess {
    child: Option<Child>,
    name: String,
}

impl NodeProcess {
    /// Starts `binary` with `args` (usually `--ros-args -p loopback_only:=true ...`) and the
    /// extra environment `env` (e.g. `ROS_DOMAIN_ID`). Its stdout and stderr are inherited.
    ///
    /// # Errors
    /// The binary cannot be started.
    pub fn spawn(binary: &Path, args: &[&str], env: &[(&str, String)]) -> std::io::Result<Self> {
        let mut cmd = Command::new(binary);
        cmd.args(args).stdin(Stdio::null());
        for (k, v) in env {
            cmd.env(k, v);
        }
        let child = cmd.spawn()?;
        Ok(Self {
            child: Some(child),
            name: binary.display().to_string(),
        })
    }

    /// The process id.
    pub fn id(&self) -> Option<u32> {
        self.child.as_ref().map(|c| c.id())
    }

    /// Sends `signal` (e.g. `libc` 9 = SIGKILL, 15 = SIGTERM) through `kill(1)`.
    ///
    /// # Errors
    /// `kill` cannot be run.
    pub fn signal(&self, signal: i32) -> std::io::Result<()> {
        if let Some(id) = self.id() {
            Command::new("kill")
                .arg(format!("-{signal}"))
                .arg(id.to_string())
                .status()?;
        }
        Ok(())
    }

    /// Sends SIGTERM and waits up to `grace` for the process to exit, then SIGKILLs it.
    ///
    /// # Returns
    /// The exit status, and whether it stopped within `grace`.
    ///
    /// # Errors
    /// Waiting on the process failed.
    pub fn stop(&mut self, grace: Duration) -> std::io::Result<(ExitStatus, bool)> {
        let Some(mut child) = self.child.take() else {
            return Err(std::io::Error::other(format!(
                "{} already stopped",
                self.name
            )));
        };
        let _ = Command::new("kill")
            .arg("-15")
            .arg(child.id().to_string())
            .status();
        let start = Instant::now();
        loop {
            if let Some(status) = child.try_wait()? {
                return Ok((status, true));
            }
            if start.elapsed() > grace {
                let _ = child.kill();
                return Ok((child.wait()?, false));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits for the process to exit by itself (e.g. after a SIGKILL).
    ///
    /// # Errors
    /// Waiting on the process failed.
    pub fn wait(&mut self) -> std::io::Result<ExitStatus> {
        match self.child.take() {
            Some(mut c) => c.wait(),
            None => Err(std::io::Error::other(format!(
                "{} already stopped",
                self.name
            ))),
        }
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
