//! A node's process: its SIGINT and SIGTERM listeners and the tokio
//! runtime its event loop runs on.

use crate::ros::error::RosError;

/// The node's SIGINT and SIGTERM listeners.
///
/// Installed once, first thing, and kept for the whole run: a signal that
/// comes while the node starts (right after its first discovery
/// announcement, say) is held until the event loop reads it. Installed only
/// when the loop begins, it was lost where the process had inherited SIGINT
/// ignored (a non-interactive shell's background jobs, and so every child
/// of a test run started with `&`), and the node ran on.
pub struct ShutdownSignals {
    int: tokio::signal::unix::Signal,
    term: tokio::signal::unix::Signal,
}

impl ShutdownSignals {
    /// Installs the listeners in `rt`'s context.
    pub fn install(rt: &tokio::runtime::Runtime) -> Result<Self, RosError> {
        use tokio::signal::unix::{SignalKind, signal};
        let _context = rt.enter();
        let int = signal(SignalKind::interrupt())
            .map_err(|e| RosError::Setup(format!("cannot catch SIGINT: {e}")))?;
        let term = signal(SignalKind::terminate())
            .map_err(|e| RosError::Setup(format!("cannot catch SIGTERM: {e}")))?;
        Ok(Self { int, term })
    }

    /// Resolves with the signal's name when SIGINT or SIGTERM has arrived
    /// since the listeners were installed (cancel-safe: a `select!` branch
    /// may drop it and ask again).
    pub async fn recv(&mut self) -> &'static str {
        tokio::select! {
            _ = self.int.recv() => "SIGINT",
            _ = self.term.recv() => "SIGTERM",
        }
    }
}

/// A single-threaded tokio runtime for a node's event loop.
pub fn runtime() -> Result<tokio::runtime::Runtime, RosError> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| RosError::Setup(format!("cannot start the tokio runtime: {e}")))
}
