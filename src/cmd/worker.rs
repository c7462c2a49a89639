//! `rotorsweep worker`: a remote worker. It leases points from a server over HTTP, computes
//! them, renews its lease while it works and posts the results: the same worker loop as the
//! server's in-process pool, over `rotorsweep_remote::HttpSource`.
//!
//! A server that is away is retried with backoff (`--retry-seconds` per call, logged). SIGTERM
//! or SIGINT gives the leases in hand back at once, so that their points are queued again
//! within a second, and ends the process without waiting for the batch being computed.

use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use clap::Args;
use rotorsweep_lease::wire::MAX_LEASE_POINTS;
use rotorsweep_remote::{HttpSource, RetryPolicy};
use rotorsweep_server::process::{init_logging, shutdown_signal};
use rotorsweep_worker::{spawn_pool, PoolConfig, LEASE_TARGET};

use super::CliError;

/// Flags of `rotorsweep worker`.
#[derive(Args, Debug)]
pub struct WorkerArgs {
    /// The server's URL, e.g. http://lab-server:8080.
    #[arg(long, env = "ROTORSWEEP_SERVER")]
    server: String,
    /// An API token (better given in ROTORSWEEP_TOKEN: command lines are visible in `ps`).
    #[arg(long, env = "ROTORSWEEP_TOKEN", hide_env_values = true)]
    token: String,
    /// Compute threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Exit once the server has had no work for this many seconds (default: run until killed).
    #[arg(long)]
    exit_when_idle: Option<u64>,
    /// Points per lease, every lease (default: sized to about 2 s of work, measured per job,
    /// from one point per compute thread up to 1024, the protocol's most).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_LEASE_POINTS as u64))]
    batch: Option<u64>,
    /// Lease length to ask for, seconds (renewed every third of it while computing).
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u64).range(5..=3600))]
    lease_seconds: u64,
    /// Keep retrying a server that is away (connection refused, 5xx, timeouts) for this many
    /// seconds per call, with exponential backoff and jitter, before counting it as no work.
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u64).range(0..=86400))]
    retry_seconds: u64,
    /// While idle, ask the server to hold each lease request up to this many seconds until
    /// work arrives (a long poll: a new job starts at once; 0: ask twice a second instead).
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u64).range(0..=30))]
    lease_wait: u64,
    /// The worker's name in the server's records (default: host name and process id).
    #[arg(long, env = "ROTORSWEEP_WORKER_NAME")]
    name: Option<String>,
}

fn default_name() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_owned())
        .unwrap_or_else(|_| "worker".into());
    // Slurm array tasks and Kubernetes pods get names that say where they run.
    match (
        std::env::var("SLURM_ARRAY_JOB_ID"),
        std::env::var("SLURM_ARRAY_TASK_ID"),
    ) {
        (Ok(job), Ok(task)) => format!("slurm-{job}-{task}-{host}"),
        _ => format!("remote-{host}-{}", std::process::id()),
    }
}

/// Runs `rotorsweep worker` until it is idle for `--exit-when-idle` or gets SIGTERM/SIGINT.
pub fn run(args: WorkerArgs) -> Result<(), CliError> {
    if !(args.server.starts_with("http://") || args.server.starts_with("https://")) {
        return Err(CliError::Input(format!(
            "--server {}: give a URL such as http://lab-server:8080",
            args.server
        )));
    }
    if args.threads == Some(0) {
        return Err(CliError::Input("--threads must be at least 1".into()));
    }
    init_logging(false);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    let result = runtime.block_on(async {
        // Installed before the first lease, so that a signal right after start is not lost.
        let signal = shutdown_signal().context("cannot install the signal handlers")?;
        let retry = RetryPolicy::default().with_budget(Duration::from_secs(args.retry_seconds));
        let source = Arc::new(
            HttpSource::new(&args.server, &args.token, args.lease_seconds)
                .map_err(|e| CliError::Runtime(anyhow::anyhow!("{e}")))?
                .with_retry(retry)
                // Never past --exit-when-idle, which would otherwise wait out a whole poll.
                .with_lease_wait(
                    args.exit_when_idle
                        .map_or(args.lease_wait, |idle| idle.min(args.lease_wait)),
                ),
        );
        let threads = args
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        // One loop over one pool of compute threads: it leases the next batch and reports the
        // last one while the threads compute.
        let cfg = PoolConfig {
            workers: 1,
            compute_threads: Some(threads),
            // Nothing here serves requests: the compute threads keep their priority (a user
            // wanting a gentler worker runs it under `nice`).
            compute_nice: 0,
            batch_size: args.batch.map_or(MAX_LEASE_POINTS, |b| b as usize),
            lease_target: args.batch.is_none().then_some(LEASE_TARGET),
            lease_seconds: args.lease_seconds,
            poll_interval: Duration::from_millis(500),
            exit_when_idle: args.exit_when_idle.map(Duration::from_secs),
            name: args.name.clone().unwrap_or_else(default_name),
            // A point past the default limits fails alone instead of exhausting this machine.
            limits: rotorsweep_spec::Limits::default(),
        };
        let sizing = match cfg.lease_target {
            Some(t) => format!(
                "leases of about {t:?} of work (at most {} points)",
                cfg.batch_size
            ),
            None => format!("leases of {} points", cfg.batch_size),
        };
        eprintln!(
            "rotorsweep worker {}: {threads} compute threads, {sizing} from {}",
            cfg.name, args.server
        );
        let pool = spawn_pool(source.clone(), cfg);
        let stats = pool.stats_handle();
        let stopper = pool.stopper();
        tokio::select! {
            // The loops have been idle for --exit-when-idle.
            () = pool.wait() => {}
            name = signal => {
                // Give the points in hand back now rather than after computing them: the
                // signal may be Slurm's end of the task's time, or a node being drained, and
                // other workers can take the points at once. The compute threads are left
                // behind; the process ends without waiting for them.
                stopper.stop();
                let released = source.release_held().await;
                eprintln!("rotorsweep worker: {name}: released {released} leases, stopping");
            }
        }
        let s = stats.get();
        eprintln!(
            "rotorsweep worker: {} points computed in {:.1} s of compute",
            s.points_computed, s.compute_seconds_total
        );
        Ok(())
    });
    // A batch that was abandoned on a signal may still be computing: do not wait for it.
    runtime.shutdown_background();
    result
}
