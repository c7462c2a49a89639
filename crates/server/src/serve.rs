//! `rotorsweep serve`: start-up, the in-process worker pool, the lease reaper, the expander of
//! large jobs' point rows, and graceful shutdown.
//!
//! Connections are accepted and served by `connections` (the caps and timeouts of
//! [`ConnectionLimits`]); at start the soft open-file limit is raised to the hard one.
//!
//! Shutdown order on SIGTERM or SIGINT: the listener stops accepting and open requests finish
//! (each connection's graceful shutdown) while, at the same time, the pool stops leasing and its workers
//! finish and report the batches in hand (a batch still computing after 15 s is returned to the
//! queue instead), each side waiting at most `ServeConfig::shutdown_grace`; an open request
//! still running after it (an on-demand computation) is left behind; then the reaper stops and `serve` returns Ok, so the process exits 0 with no
//! point left leased by this server.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use rotorsweep_spec::Limits;
use rotorsweep_store::{Quota, Store};

use crate::auth_cache::RateLimit;
use crate::connections::ConnectionLimits;
use tokio::sync::watch;

use crate::pool::{LocalPool, SHUTDOWN_GRACE};
use crate::process::{init_logging, shutdown_signal};
use crate::state::AppState;

/// How `rotorsweep serve` runs.
#[derive(Clone, Debug, PartialEq)]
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
    /// The longest wait of a long-polling lease request, seconds (`--max-lease-wait`).
    pub max_lease_wait: u64,
    /// Every limit of a job, a point and an on-demand computation (`--max-points` and the other
    /// `--max-*` flags; a spec past one gets a 400 naming the field and the limit).
    pub limits: Limits,
    /// How long a shutdown waits for open requests and the batches in hand before it returns
    /// the leases and exits anyway.
    pub shutdown_grace: Duration,
    /// Serve HTTPS with this certificate chain and private key (PEM files; `--tls-cert`,
    /// `--tls-key`), else plain HTTP (for loopback or behind a TLS reverse proxy).
    pub tls: Option<TlsFiles>,
    /// Log as JSON lines (`--log-format json`) instead of human-readable text.
    pub log_json: bool,
    /// Anyone may read (the GET routes of class `read`) without a token (`--public-read`).
    pub public_read: bool,
    /// Per-user limits on submissions (`--max-queued-points`, `--max-running-jobs`).
    pub quota: Quota,
    /// The per-token request rate limit (`--rate-limit`, `--rate-burst`; None: unlimited).
    pub rate_limit: Option<RateLimit>,
    /// The per-user rate limit over all of a user's tokens (`--user-rate-limit`,
    /// `--user-rate-burst`; None: unlimited).
    pub user_rate_limit: Option<RateLimit>,
    /// The per-address rate limit of anonymous readers of a `--public-read` server
    /// (`--anon-rate-limit`, `--anon-rate-burst`; None: unlimited).
    pub anon_rate_limit: Option<RateLimit>,
    /// The most active tokens a member may hold, creating one over HTTP
    /// (`--max-tokens-per-user`; None: no cap; admins are exempt).
    pub max_tokens_per_user: Option<u64>,
    /// The share of pool workers' results for other users' jobs recomputed and compared
    /// bitwise (`--verify-fraction`, 0..=1; 0: none). A mismatch catches the reporting user.
    pub verify_fraction: f64,
    /// The same for a user's own remote workers on their own jobs (`--verify-own-fraction`).
    pub verify_own_fraction: f64,
    /// Caps and timeouts of client connections (`--header-timeout`, `--idle-timeout`,
    /// `--tls-handshake-timeout`, `--max-connections`, `--max-connections-per-address`).
    pub connections: ConnectionLimits,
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
/// The default per-user rate, over all of a user's tokens: twice a token's, so that a
/// dashboard and a worker array of the same user both run at a token's full rate, but ten
/// tokens do not give ten times the rate.
pub const DEFAULT_USER_RATE_LIMIT: RateLimit = RateLimit {
    per_second: 100,
    burst: 200,
};
/// The default per-address rate of anonymous readers (`--public-read`): a script polling a
/// job and its pages a few times a second, not a flood.
pub const DEFAULT_ANON_RATE_LIMIT: RateLimit = RateLimit {
    per_second: 10,
    burst: 50,
};
/// The default cap on a member's active tokens: a token per machine, worker array and script
/// of one person, with room to spare.
pub const DEFAULT_MAX_TOKENS_PER_USER: u64 = 20;

impl Default for ServeConfig {
    /// docs/api.md's defaults: ./rotorsweep.db, 127.0.0.1:8080, one worker per core, 60 s leases,
    /// [`Limits::default`] (1,000,000 points a job), a 15 s shutdown grace, text logs; no public
    /// reading, 2,000,000 queued points and 20 running jobs per user, 50 requests a second per
    /// token (bursts of 100), 100 per user (bursts of 200), 10 per anonymous address (bursts of
    /// 50), 20 active tokens per member; 5% of pool workers' results for others' jobs
    /// spot-checked, none of a user's own workers'; [`ConnectionLimits::default`].
    fn default() -> Self {
        ServeConfig {
            db: PathBuf::from("rotorsweep.db"),
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            lease_seconds: 60,
            max_lease_wait: rotorsweep_lease::wire::MAX_LEASE_WAIT_SECONDS,
            limits: Limits::default(),
            shutdown_grace: SHUTDOWN_GRACE,
            tls: None,
            log_json: false,
            public_read: false,
            quota: Quota {
                max_queued_points: Some(DEFAULT_MAX_QUEUED_POINTS),
                max_running_jobs: Some(DEFAULT_MAX_RUNNING_JOBS),
            },
            rate_limit: Some(DEFAULT_RATE_LIMIT),
            user_rate_limit: Some(DEFAULT_USER_RATE_LIMIT),
            anon_rate_limit: Some(DEFAULT_ANON_RATE_LIMIT),
            max_tokens_per_user: Some(DEFAULT_MAX_TOKENS_PER_USER),
            verify_fraction: DEFAULT_VERIFY_FRACTION,
            verify_own_fraction: 0.0,
            connections: ConnectionLimits::default(),
        }
    }
}

/// The default share of pool workers' results for other users' jobs that is recomputed: one in
/// twenty. A cheater who forges k results is caught with probability 1 - 0.95^k (64% at 20,
/// 99.4% at 100), at a server cost of 5% of the pool's compute.
pub const DEFAULT_VERIFY_FRACTION: f64 = 0.05;

/// The PEM files of `serve --tls-cert FILE --tls-key FILE`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TlsFiles {
    /// The certificate chain, leaf first.
    pub cert: PathBuf,
    /// The private key (PKCS#8, PKCS#1 or SEC1).
    pub key: PathBuf,
}

/// The rustls configuration of `tls`, with the ring provider (built from source, no download
/// at build time); HTTP/2 and HTTP/1.1 by ALPN.
fn tls_config(tls: &TlsFiles) -> anyhow::Result<Arc<rustls::ServerConfig>> {
    use rustls::pki_types::pem::PemObject;
    use rustls::pki_types::{CertificateDer, PrivateKeyDer};
    // The server's configuration names ring's provider; it is also installed as the process
    // default unless one is installed already (by a test, an embedding program). rustls deprecates
    // ring's provider for lacking post-quantum key exchange; aws-lc-rs has it but needs cmake
    // and a long C build, which this project's machines cannot afford. Classical ECDHE is what
    // every browser and curl still negotiate.
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let _ = (*provider).clone().install_default();
    let read = || -> anyhow::Result<Arc<rustls::ServerConfig>> {
        let certs = CertificateDer::pem_file_iter(&tls.cert)?.collect::<Result<Vec<_>, _>>()?;
        anyhow::ensure!(!certs.is_empty(), "no certificate in the file");
        let key = PrivateKeyDer::from_pem_file(&tls.key)?;
        let mut config = rustls::ServerConfig::builder_with_provider(provider.clone())
            .with_safe_default_protocol_versions()?
            .with_no_client_auth()
            .with_single_cert(certs, key)?;
        config.alpn_protocols = vec![b"h2".to_vec(), b"http/1.1".to_vec()];
        Ok(Arc::new(config))
    };
    read().with_context(|| {
        format!(
            "reading the TLS certificate {} and key {}",
            tls.cert.display(),
            tls.key.display()
        )
    })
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

/// Writes the point rows of large jobs a slice a transaction ([`Store::expand_next`]) and
/// deletes the rows of deleted jobs a slice a transaction ([`Store::purge_next`]) until neither
/// has work, then waits for a new job or a deletion (the work signal) or a second, until `stop`
/// turns true. Between slices the writer is free for everyone's reports and leases.
async fn expand_jobs(store: Store, mut stop: watch::Receiver<bool>) {
    let work = store.work_signal();
    loop {
        let expanded = match store.expand_next().await {
            Ok(n) => n > 0,
            Err(e) => {
                tracing::warn!(error = %e, "writing the point rows of a job failed");
                false
            }
        };
        let purged = match store.purge_next().await {
            Ok(p) => {
                if p.jobs > 0 {
                    tracing::info!("a deleted job's last rows purged");
                }
                !p.is_idle()
            }
            Err(e) => {
                tracing::warn!(error = %e, "deleting the rows of a deleted job failed");
                false
            }
        };
        if expanded || purged {
            if *stop.borrow() {
                return;
            }
            tokio::task::yield_now().await;
            continue;
        }
        tokio::select! {
            _ = tokio::time::sleep(Duration::from_secs(1)) => {}
            _ = work.notified() => {}
            _ = stop.changed() => return,
        }
    }
}

/// Runs the service until SIGTERM or SIGINT (module docs). Errors: the store does not open,
/// the address does not bind, or the server fails.
pub async fn serve(cfg: ServeConfig) -> anyhow::Result<()> {
    init_logging(cfg.log_json);
    let signal = shutdown_signal().context("installing the SIGTERM and SIGINT handlers")?;
    let open_files = crate::connections::raise_open_file_limit();
    let max_connections = cfg
        .connections
        .max_connections
        .unwrap_or_else(|| crate::connections::default_max_connections(open_files));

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

    let pool = LocalPool::start(&store, cfg.workers, cfg.lease_seconds, cfg.limits)
        .context("starting the worker pool's runtime")?;
    let stats = pool.stats_fn();
    let state = AppState::new(store.clone(), cfg.limits.max_points)
        .with_job_reads(crate::job_reads::JobReads::of_database(&cfg.db))
        .with_limits(cfg.limits)
        .with_stats(stats)
        .with_lease_seconds(cfg.lease_seconds)
        .with_max_lease_wait(cfg.max_lease_wait)
        .with_public_read(cfg.public_read)
        .with_quota(cfg.quota)
        .with_rate_limit(cfg.rate_limit)
        .with_caller_rate_limits(cfg.user_rate_limit, cfg.anon_rate_limit)
        .with_max_tokens_per_user(cfg.max_tokens_per_user)
        .with_verify_fraction(cfg.verify_fraction)
        .with_verify_own_fraction(cfg.verify_own_fraction);
    let (stop_tx, stop_rx) = watch::channel(false);
    let state = state.with_shutdown(stop_rx.clone());
    let reaper = tokio::spawn(reap_expired(
        store.clone(),
        reaper_period(cfg.lease_seconds),
        stop_rx.clone(),
    ));

    let expander = tokio::spawn(expand_jobs(store.clone(), stop_rx.clone()));

    // The certificate is read before binding, so that a bad file is an error at once.
    let tls = match &cfg.tls {
        Some(tls) => Some(tls_config(tls)?),
        None => None,
    };
    let listener = tokio::net::TcpListener::bind(cfg.bind)
        .await
        .with_context(|| format!("binding {}", cfg.bind))?;
    let addr = listener.local_addr()?;
    {
        use std::io::Write;
        let scheme = if tls.is_some() { "https" } else { "http" };
        let mut out = std::io::stdout().lock();
        writeln!(out, "listening on {scheme}://{addr}")?;
        out.flush()?;
    }
    tracing::info!(
        %addr,
        workers = cfg.workers,
        db = %cfg.db.display(),
        public_read = cfg.public_read,
        tls = tls.is_some(),
        open_files,
        max_connections,
        max_connections_per_address = cfg.connections.max_connections_per_address,
        "serving"
    );

    let app = crate::router(state);
    let server = tokio::spawn(crate::connections::run(
        listener,
        app,
        tls,
        cfg.connections.clone(),
        max_connections,
        stop_rx.clone(),
    ));

    let which = signal.await;
    tracing::info!(
        signal = which,
        "shutting down: finishing requests and leases in hand"
    );
    let _ = stop_tx.send(true);
    // Open requests get the grace period, like the batches in hand; an on-demand computation
    // still running after it is left behind (it runs on a thread of its own, and the process
    // exits without waiting for it).
    let grace = cfg.shutdown_grace;
    let http = async move { tokio::time::timeout(grace, server).await };
    let (served, ()) = tokio::join!(http, pool.shutdown(grace));
    let _ = reaper.await;
    let _ = expander.await;
    match served {
        Ok(served) => served.context("the HTTP server task panicked")?,
        Err(_) => tracing::warn!(
            ?grace,
            "open requests still running after the grace period: exiting without them"
        ),
    }
    tracing::info!("shut down");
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
        assert_eq!(cfg.limits.max_points, 1_000_000);
        assert_eq!(cfg.shutdown_grace, Duration::from_secs(15));
        assert!(cfg.workers >= 1);
    }
}
