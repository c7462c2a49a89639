//! What every long-running rotorsweep process sets up the same way, the server (`serve`) and a
//! remote worker (`rotorsweep worker`, src/cmd/worker.rs) alike: logging to stderr and the
//! signals that stop it. One home, so that the two cannot drift apart (a worker that logs
//! differently from its server, a signal one of them loses).

/// Sets up logging to stderr (stdout carries only what a script reads, e.g. the server's
/// `listening on` line): the filter from `RUST_LOG` (default `info`), text or JSON lines, so
/// that retries and lost leases show in a Slurm task's output file too. A no-op if a
/// subscriber is already set (a test, an embedding program): that one is kept.
pub fn init_logging(json: bool) {
    use std::io::IsTerminal;
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr);
    // An error means a subscriber is already installed: keep it.
    let _ = if json {
        builder.json().try_init()
    } else {
        builder.try_init()
    };
}

/// Resolves on the first SIGTERM or SIGINT with the signal's name. The handlers are installed
/// when this is called, not when it is first polled, so a signal right after start-up is not
/// lost. Errors: a handler cannot be installed.
pub fn shutdown_signal() -> std::io::Result<impl std::future::Future<Output = &'static str>> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut term = signal(SignalKind::terminate())?;
        let mut int = signal(SignalKind::interrupt())?;
        Ok(async move {
            tokio::select! {
                _ = term.recv() => "SIGTERM",
                _ = int.recv() => "SIGINT",
            }
        })
    }
    #[cfg(not(unix))]
    {
        Ok(async {
            let _ = tokio::signal::ctrl_c().await;
            "Ctrl-C"
        })
    }
}
