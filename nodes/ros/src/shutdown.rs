//! Clean shutdown on SIGINT / SIGTERM.
//!
//! [`install`] registers the handlers at once (so a signal that arrives while the node is still
//! starting is not lost to the default action); [`signal`] resolves once one has arrived.

use std::sync::OnceLock;

use tokio::sync::watch;

static STOP: OnceLock<watch::Receiver<bool>> = OnceLock::new();

/// Registers the SIGINT/SIGTERM handlers. Must be called inside a tokio runtime; later calls
/// do nothing. [`crate::run_node`] calls it before the node starts.
///
/// # Errors
/// The handlers cannot be registered.
pub fn install() -> std::io::Result<()> {
    if STOP.get().is_some() {
        return Ok(());
    }
    let (tx, rx) = watch::channel(false);
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut int = signal(SignalKind::interrupt())?;
        let mut term = signal(SignalKind::terminate())?;
        tokio::spawn(async move {
            tokio::select! {
                _ = int.recv() => log::info!("SIGINT: shutting down"),
                _ = term.recv() => log::info!("SIGTERM: shutting down"),
            }
            let _ = tx.send(true);
            arm_watchdog();
        });
    }
    #[cfg(not(unix))]
    {
        tokio::spawn(async move {
            let _ = tokio::signal::ctrl_c().await;
            let _ = tx.send(true);
            arm_watchdog();
        });
    }
    let _ = STOP.set(rx);
    Ok(())
}

/// Seconds a node may take to stop after a signal before the process exits anyway.
pub const STOP_DEADLINE_S: u64 = 5;

/// After a stop request, exits the process if the node has not stopped within
/// [`STOP_DEADLINE_S`] (a DDS peer that vanished mid-exchange can leave a reliable write or the
/// participant's teardown waiting).
fn arm_watchdog() {
    let _ = std::thread::Builder::new()
        .name("stop-watchdog".into())
        .spawn(|| {
            std::thread::sleep(std::time::Duration::from_secs(STOP_DEADLINE_S));
            log::warn!("the node did not stop within {STOP_DEADLINE_S} s of the signal; exiting");
            std::process::exit(0);
        });
}

/// Resolves when the process has received SIGINT or SIGTERM (installing the handlers first if
/// [`install`] was not called).
pub async fn signal() {
    if STOP.get().is_none() {
        if let Err(e) = install() {
            log::error!("cannot install signal handlers: {e}");
            std::future::pending::<()>().await;
        }
    }
    if let Some(rx) = STOP.get() {
        let mut rx = rx.clone();
        let _ = rx.wait_for(|stop| *stop).await;
    }
}
