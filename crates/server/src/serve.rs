//! `rotorsweep serve`: start-up, the in-process worker pool, the lease reaper, and graceful
//! shutdown.
//!
//! Shutdown order on SIGTERM or SIGINT: the listener stops accepting and open requests finish
//! (axum's graceful shutdown) while, at the same time, the pool stops leasing and its workers
//! finish and report the batches in hand (a batch still computing after 15 s is returned to the
//! queue instead); then the reaper stops and `serve` returns Ok, so the process exits 0 with no
//! point left leased by this server.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use rotorsweep_store::{Quota, Store};

use crate::auth::RateLimit;
use tokio::sync::watch;

use crate::pool::{LocalPool, SHUTDOWN_GRACE};
use crate::state::AppState;

/// How `rotorsweep serve` runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServeConfig {
    /// The SQLite file (created and migrated if new).
    pub db: PathBuf,
    /// The address to listen on; port 0 picks a free one (printed on stdout).
    pub bind: SocketAddr,
    /// In-process workers (0: none, points are left to remote workers).
    pub workers: usize,
    /// Lease length in seconds; a worker renews while it computes, and an expired lease returns
    /// to the queue.
    pub lease_seconds: u64,
    /// The most points one job may have (larger specs get 400 `too_many_points`).
    pub max_points: usize,
    /// Log as JSON lines (`--log-format json`) instead of human-readable text.
    pub log_json: bool,
    /// Anyone may read (the GET routes of class `read`) without a token (`--public-read`).
    pub public_read: bool,
    /// Per-user limits on submissions (`--max-queued-points`, `--max-running-jobs`).
    pub quota: Quota,
    /// The per-token request rate limit (`--rate-limit`, `--rate-burst`; None: unlimited).
    pub rate_limit: Option<RateLimit>,
}

/// The default limit of points queued over one user's jobs: two jobs of the largest size.
pub const DEFAULT_MAX_QUEUED_POINTS: u64 = 2 * rotorsweep_spec::DEFAULT_MAX_POINTS as u64;
/// The default limit of one user's jobs that are not done or cancelled.
pub const DEFAULT_MAX_RUNNING_JOBS: u64 = 20;
/// The default per-token rate: a dashboard polls a few times a second, a remote worker renews
/// every few seconds; scripts that need more ask for a higher limit.
pub const DEFAULT_RATE_LIMIT: RateLimit = RateLimit {
    per_second: 50,
    burst: 100,
};

impl Default for ServeConfig {
    /// API.md's defaults: ./rotorsweep.db, 127.0.0.1:8080, one worker per core, 60 s leases,
    /// 1,000,000 points a job, text logs; no public reading, 2,000,000 queued points and 20
    /// running jobs per user, 50 requests a second per token (bursts of 100).
    fn default() -> Self {
        ServeConfig {
            db: PathBuf::from("rotorsweep.db"),
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            lease_seconds: 60,
            max_points: rotorsweep_spec::DEFAULT_MAX_POINTS,
            log_json: false,
            public_read: false,
            quota: Quota {
                max_queued_points: Some(DEFAULT_MAX_QUEUED_POINTS),
                max_running_jobs: Some(DEFAULT_MAX_RUNNING_JOBS),
            },
            rate_limit: Some(DEFAULT_RATE_LIMIT),
        }
    }
}

/// Sets up logging to stderr (stdout carries only the `listening on` line): the filter from
/// `RUST_LOG` (default `info`), text or JSON lines. A no-op if a subscriber is already set.
fn init_logging(json: bool) {
    use std::io::IsTerminal;
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr);
    // An error means a subscriber is already installed (a test, an embedding program): keep it.
    let _ = if json {
        builder.json().try_init()
    } else {
        builder.try_init()
    };
}

/// Resolves on the first SIGTERM or SIGINT. The handlers are installed when this is called,
/// not when it is first polled, so a signal right after start-up is not lost.
fn shutdown_signal() -> anyhow::Result<impl std::future::Future<Output = &'static str>> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut term = signal(SignalKind::terminate()).context("installing the SIGTERM handler")?;
        let mut int = signal(SignalKind::interrupt()).context("installing the SIGINT handler")?;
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

/// How often expired leases are returned to the queue: often enough that a dead remote worker's
/// points wait little past their expiry, rarely enough to cost nothing.
fn reaper_period(lease_seconds: u64) -> Duration {
    Duration::from_secs((lease_seconds / 4).clamp(1, 5))
}

/// Re-queues expired leases every `period` until `stop` turns true.
async fn reap_expired(store: Store, period: Duration, mut stop: watch::Receiver<bool>) {
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            _ = stop.changed() => return,
        }
        match store.requeue_expired().await {
            Ok(0) => {}
            Ok(n) => tracing::info!(points = n, "expired leases returned to the queue"),
            Err(e) => tracing::warn!(error = %e, "re-queueing expired leases failed"),
        }
    }
}

/// Runs the service until SIGTERM or SIGINT (module docs). Errors: the store does not open,
/// the address does not bind, or the server fails.
pub async fn serve(cfg: ServeConfig) -> anyhow::Result<()> {
    init_logging(cfg.log_json);
    let signal = shutdown_signal()?;

    let store = Store::open(&cfg.db)
        .await
        .with_context(|| format!("opening the database {}", cfg.db.display()))?;
    let released = store
        .release_workers(crate::pool::LOCAL_WORKERS)
        .await
        .context("releasing the leases of the previous run's workers")?;
    if released > 0 {
        tracing::info!(
            points = released,
            "returned the previous run's in-process leases to the queue"
        );
    }

    let pool = LocalPool::start(&store, cfg.workers, cfg.lease_seconds)
        .context("starting the worker pool's runtime")?;
    let stats = pool.stats_fn();
    let state = AppState::new(store.clone(), cfg.max_points)
        .with_stats(stats)
        .with_lease_seconds(cfg.lease_seconds)
        .with_public_read(cfg.public_read)
        .with_quota(cfg.quota)
        .with_rate_limit(cfg.rate_limit);

    let (stop_tx, stop_rx) = watch::channel(false);
    let reaper = tokio::spawn(reap_expired(
        store.clone(),
        reaper_period(cfg.lease_seconds),
        stop_rx.clone(),
    ));

    let listener = tokio::net::TcpListener::bind(cfg.bind)
        .await
        .with_context(|| format!("binding {}", cfg.bind))?;
    let addr = listener.local_addr()?;
    {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        writeln!(out, "listening on http://{addr}")?;
        out.flush()?;
    }
    tracing::info!(
        %addr,
        workers = cfg.workers,
        db = %cfg.db.display(),
        public_read = cfg.public_read,
        "serving"
    );

    let mut http_stop = stop_rx.clone();
    let server = axum::serve(listener, crate::router(state)).with_graceful_shutdown(async move {
        let _ = http_stop.wait_for(|stop| *stop).await;
    });
    let server = tokio::spawn(async move { server.await });

    let which = signal.await;
    tracing::info!(
        signal = which,
        "shutting down: finishing requests and leases in hand"
    );
    let _ = stop_tx.send(true);
    let (served, ()) = tokio::join!(server, pool.shutdown(SHUTDOWN_GRACE));
    let _ = reaper.await;
    served.context("the HTTP server task panicked")??;
    tracing::info!("shut down cleanly");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reaper_runs_every_few_seconds_whatever_the_lease() {
        assert_eq!(reaper_period(1), Duration::from_secs(1));
        assert_eq!(reaper_period(8), Duration::from_secs(2));
        assert_eq!(reaper_period(60), Duration::from_secs(5));
        assert_eq!(reaper_period(3600), Duration::from_secs(5));
    }

    #[test]
    fn defaults_are_api_md_s() {
        let cfg = ServeConfig::default();
        assert_eq!(cfg.bind.to_string(), "127.0.0.1:8080");
        assert_eq!(cfg.lease_seconds, 60);
        assert_eq!(cfg.max_points, 1_000_000);
        assert!(cfg.workers >= 1);
    }
}
