//! `rotorsweep serve`: the service.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::{Args, ValueEnum};
use rotorsweep_server::{ServeConfig, TlsFiles};
use rotorsweep_spec::Limits;

use super::CliError;

/// Log output format.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line.
    Json,
}

/// Flags of `rotorsweep serve`.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// The SQLite database (created and migrated if new).
    #[arg(long, env = "ROTORSWEEP_DB", default_value = "rotorsweep.db")]
    db: PathBuf,
    /// Address to listen on (port 0: any free port, printed on stdout).
    #[arg(long, env = "ROTORSWEEP_BIND", default_value = "127.0.0.1:8080")]
    bind: SocketAddr,
    /// In-process workers (default: one per core; 0 = none, leave the work to remote workers).
    #[arg(long)]
    workers: Option<usize>,
    /// Lease length in seconds.
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u64).range(1..))]
    lease_seconds: u64,
    /// The longest a remote worker's lease request waits for work when nothing is queued
    /// (its `wait_seconds`, a long poll), seconds; 0: every request answers at once.
    #[arg(long, default_value_t = rotorsweep_server::MAX_LEASE_WAIT_SECONDS,
          value_parser = clap::value_parser!(u64).range(0..=rotorsweep_server::MAX_LEASE_WAIT_SECONDS))]
    max_lease_wait: u64,
    /// The most points one job may have.
    #[arg(long, default_value_t = rotorsweep_spec::DEFAULT_MAX_POINTS)]
    max_points: usize,
    /// The most RK4 steps of one point, (discard + keep) * steps_per_period.
    #[arg(long, default_value_t = Limits::default().max_steps_per_point)]
    max_steps_per_point: u64,
    /// The most work of one point in the cost model's units (about one flop; every stage).
    #[arg(long, default_value_t = Limits::default().max_point_work)]
    max_point_work: u64,
    /// The most bytes one point may allocate while it computes.
    #[arg(long, default_value_t = Limits::default().max_point_bytes)]
    max_point_bytes: u64,
    /// The most bytes of one point's stored result.
    #[arg(long, default_value_t = Limits::default().max_result_bytes)]
    max_result_bytes: u64,
    /// The most bytes of one job's stored results.
    #[arg(long, default_value_t = Limits::default().max_job_result_bytes)]
    max_job_result_bytes: u64,
    /// The most work of one on-demand trajectory or spectrum.
    #[arg(long, default_value_t = Limits::default().max_detail_work)]
    max_detail_work: u64,
    /// The most bytes of one on-demand trajectory or spectrum.
    #[arg(long, default_value_t = Limits::default().max_detail_bytes)]
    max_detail_bytes: u64,
    /// The most rows of one trajectory answer.
    #[arg(long, default_value_t = Limits::default().max_trajectory_rows)]
    max_trajectory_rows: u64,
    /// The most points of one continuation chain (a chain is computed in order, one unit of
    /// work).
    #[arg(long, default_value_t = Limits::default().max_chain_points)]
    max_chain_points: u64,
    /// The most characters of a job's name (no control characters either).
    #[arg(long, default_value_t = Limits::default().max_name_chars)]
    max_name_chars: usize,
    /// The most work of one analysis answer (/attractors, /basins, /boundaries, /branches), in
    /// the cost model's units.
    #[arg(long, default_value_t = Limits::default().max_analysis_work)]
    max_analysis_work: u64,
    /// The most bytes one analysis answer holds while it is computed.
    #[arg(long, default_value_t = Limits::default().max_analysis_bytes)]
    max_analysis_bytes: u64,
    /// The most attractors one analysis may form (fewer where a job's size leaves room for
    /// fewer within --max-analysis-work).
    #[arg(long, default_value_t = Limits::default().max_attractors,
          value_parser = clap::value_parser!(u64).range(1..))]
    max_attractors: u64,
    /// Serve HTTPS with this PEM certificate chain (with --tls-key); else plain HTTP, for
    /// loopback or behind a TLS reverse proxy.
    #[arg(long, requires = "tls_key", env = "ROTORSWEEP_TLS_CERT")]
    tls_cert: Option<PathBuf>,
    /// The PEM private key of --tls-cert.
    #[arg(long, requires = "tls_cert", env = "ROTORSWEEP_TLS_KEY")]
    tls_key: Option<PathBuf>,
    /// Seconds a shutdown waits for open requests and batches in hand before it exits anyway.
    #[arg(long, default_value_t = 15)]
    shutdown_grace: u64,
    /// Log format (filter with RUST_LOG, e.g. RUST_LOG=rotorsweep=debug,tower_http=info).
    #[arg(long, value_enum, default_value = "text")]
    log_format: LogFormat,
    /// Let anyone read jobs and results (the GET routes of class `read`) without a token,
    /// e.g. for a read-only dashboard on a lab screen.
    #[arg(long)]
    public_read: bool,
    /// The most points queued over one user's jobs (0: no limit).
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_MAX_QUEUED_POINTS)]
    max_queued_points: u64,
    /// The most jobs of one user that are not done or cancelled (0: no limit).
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_MAX_RUNNING_JOBS)]
    max_running_jobs: u64,
    /// Requests per second per token, on average (0: no limit).
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_RATE_LIMIT.per_second)]
    rate_limit: u32,
    /// Requests per token in a burst (the token bucket's size).
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_RATE_LIMIT.burst,
          value_parser = clap::value_parser!(u32).range(1..))]
    rate_burst: u32,
    /// Requests per second per user, over all of the user's tokens together (0: no limit).
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_USER_RATE_LIMIT.per_second)]
    user_rate_limit: u32,
    /// Requests per user in a burst.
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_USER_RATE_LIMIT.burst,
          value_parser = clap::value_parser!(u32).range(1..))]
    user_rate_burst: u32,
    /// Anonymous requests per second per client address under --public-read (IPv6 by /64;
    /// 0: no limit).
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_ANON_RATE_LIMIT.per_second)]
    anon_rate_limit: u32,
    /// Anonymous requests per address in a burst.
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_ANON_RATE_LIMIT.burst,
          value_parser = clap::value_parser!(u32).range(1..))]
    anon_rate_burst: u32,
    /// The most active (unrevoked, unexpired) tokens a member may hold when creating one over
    /// HTTP; admins and `rotorsweep token create` are exempt (0: no cap).
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_MAX_TOKENS_PER_USER)]
    max_tokens_per_user: u64,
    /// The share (0 to 1) of the results pool workers report for other users' jobs that the
    /// server recomputes and compares bitwise, chosen by a secret kept in the database; a
    /// mismatch disables the reporting user's worker tokens and queues their unverified
    /// results, in every job, again.
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_VERIFY_FRACTION,
          value_parser = parse_fraction)]
    verify_fraction: f64,
    /// The same share for the results a user's own remote workers report for that user's jobs.
    #[arg(long, default_value_t = 0.0, value_parser = parse_fraction)]
    verify_own_fraction: f64,
    /// Seconds a request's header may take to arrive, and a keep-alive connection may wait for
    /// its next request; a connection that sends no request in this time is closed.
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_HEADER_TIMEOUT_SECONDS,
          value_parser = clap::value_parser!(u64).range(1..))]
    header_timeout: u64,
    /// Seconds a connection may stay open with no request in progress and no traffic.
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_IDLE_TIMEOUT_SECONDS,
          value_parser = clap::value_parser!(u64).range(1..))]
    idle_timeout: u64,
    /// Seconds a TLS handshake may take.
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_TLS_HANDSHAKE_TIMEOUT_SECONDS,
          value_parser = clap::value_parser!(u64).range(1..))]
    tls_handshake_timeout: u64,
    /// The most client connections open at once; one over it is closed at once (default: the
    /// open-file limit, raised to its hard limit at start, less 256, at most 16384).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    max_connections: Option<u64>,
    /// The most client connections open at once from one address (an IPv6 /64).
    #[arg(long, default_value_t = rotorsweep_server::DEFAULT_MAX_CONNECTIONS_PER_ADDRESS as u64,
          value_parser = clap::value_parser!(u64).range(1..))]
    max_connections_per_address: u64,
}

/// A number in 0..=1 (NaN and infinities refused).
fn parse_fraction(s: &str) -> Result<f64, String> {
    let f: f64 = s
        .trim()
        .parse()
        .map_err(|e| format!("{s:?} is not a number: {e}"))?;
    if (0.0..=1.0).contains(&f) {
        Ok(f)
    } else {
        Err(format!("{s} is not in 0..=1"))
    }
}

pub(crate) fn runtime() -> Result<tokio::runtime::Runtime, CliError> {
    Ok(tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?)
}

/// Runs `rotorsweep serve` until SIGTERM or SIGINT.
pub fn serve(args: ServeArgs) -> Result<(), CliError> {
    let defaults = ServeConfig::default();
    let cfg = ServeConfig {
        db: args.db,
        bind: args.bind,
        workers: args.workers.unwrap_or(defaults.workers),
        lease_seconds: args.lease_seconds,
        max_lease_wait: args.max_lease_wait,
        limits: Limits {
            max_points: args.max_points,
            max_steps_per_point: args.max_steps_per_point,
            max_point_work: args.max_point_work,
            max_point_bytes: args.max_point_bytes,
            max_result_bytes: args.max_result_bytes,
            max_job_result_bytes: args.max_job_result_bytes,
            max_detail_work: args.max_detail_work,
            max_detail_bytes: args.max_detail_bytes,
            max_trajectory_rows: args.max_trajectory_rows,
            max_chain_points: args.max_chain_points,
            max_name_chars: args.max_name_chars,
            max_analysis_work: args.max_analysis_work,
            max_analysis_bytes: args.max_analysis_bytes,
            max_attractors: args.max_attractors,
        },
        shutdown_grace: Duration::from_secs(args.shutdown_grace),
        tls: match (args.tls_cert, args.tls_key) {
            (Some(cert), Some(key)) => Some(TlsFiles { cert, key }),
            _ => None,
        },
        log_json: matches!(args.log_format, LogFormat::Json),
        public_read: args.public_read,
        quota: rotorsweep_store::Quota {
            max_queued_points: (args.max_queued_points > 0).then_some(args.max_queued_points),
            max_running_jobs: (args.max_running_jobs > 0).then_some(args.max_running_jobs),
        },
        rate_limit: (args.rate_limit > 0).then_some(rotorsweep_server::RateLimit {
            per_second: args.rate_limit,
            burst: args.rate_burst,
        }),
        user_rate_limit: (args.user_rate_limit > 0).then_some(rotorsweep_server::RateLimit {
            per_second: args.user_rate_limit,
            burst: args.user_rate_burst,
        }),
        anon_rate_limit: (args.anon_rate_limit > 0).then_some(rotorsweep_server::RateLimit {
            per_second: args.anon_rate_limit,
            burst: args.anon_rate_burst,
        }),
        max_tokens_per_user: (args.max_tokens_per_user > 0).then_some(args.max_tokens_per_user),
        verify_fraction: args.verify_fraction,
        verify_own_fraction: args.verify_own_fraction,
        connections: rotorsweep_server::ConnectionLimits {
            header_timeout: Duration::from_secs(args.header_timeout),
            idle_timeout: Duration::from_secs(args.idle_timeout),
            tls_handshake_timeout: Duration::from_secs(args.tls_handshake_timeout),
            max_connections: args
                .max_connections
                .map(|n| usize::try_from(n).unwrap_or(usize::MAX)),
            max_connections_per_address: usize::try_from(args.max_connections_per_address)
                .unwrap_or(usize::MAX),
        },
    };
    let runtime = runtime()?;
    let served = runtime.block_on(rotorsweep_server::serve(cfg));
    // Whatever a request left running past the grace period is not waited for.
    runtime.shutdown_background();
    served?;
    Ok(())
}
