//! The worker loop and a pool of them.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use rotorsweep_lease::{Lease, PointOutcome};
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tokio::time::Instant;

use crate::compute::compute_lease_within;
use rotorsweep_lease::WorkSource;
use rotorsweep_spec::Limits;

/// Points leased per compute thread: two rounds of AVX-512's 16 lanes, so that a lease is tens
/// of milliseconds of work and its lease and report transactions cost little beside it, while
/// the last lease of a job stays short. The in-process pool and the remote worker both size
/// their leases with it.
pub const BATCH_PER_THREAD: usize = 32;

/// How a pool of worker loops runs.
#[derive(Clone, Debug, PartialEq)]
pub struct PoolConfig {
    /// Concurrent worker loops (each computes one batch at a time on a blocking thread).
    /// 0 starts none.
    pub workers: usize,
    /// Points per lease.
    pub batch_size: usize,
    /// The lease length the source grants; the loop renews every third of it while computing.
    pub lease_seconds: u64,
    /// Sleep between lease attempts when there is no work (or the source failed).
    pub poll_interval: Duration,
    /// Stop a loop once it has found no work for this long (None: run until shut down).
    /// A source that keeps failing counts as no work.
    pub exit_when_idle: Option<Duration>,
    /// Loop i leases as `{name}-{i}`.
    pub name: String,
    /// `Some(n)`: the loops share a pool of n compute threads, and each batch is spread over
    /// all of them; two loops then keep the threads busy while one of them reports and leases
    /// (the server and the remote worker run this way). `None`: each loop computes its batch
    /// on one blocking thread.
    pub compute_threads: Option<usize>,
    /// The limits each leased point is checked against before it is computed (a point past one
    /// is reported as failed with the reason, never run): a lease may come from a server whose
    /// limits are not this worker's, and a point that cannot be computed must fail alone.
    pub limits: Limits,
}

impl Default for PoolConfig {
    /// One loop per core, batches of 16, 60 s leases, 200 ms poll, no idle exit, name
    /// "worker", the default limits.
    fn default() -> Self {
        PoolConfig {
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            batch_size: 16,
            lease_seconds: 60,
            poll_interval: Duration::from_millis(200),
            exit_when_idle: None,
            name: "worker".to_owned(),
            compute_threads: None,
            limits: Limits::default(),
        }
    }
}

/// Counters of a pool, for Prometheus.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PoolStats {
    /// Points computed (with a result; errors not counted), whether or not the report was
    /// accepted.
    pub points_computed: u64,
    /// Wall time spent computing batches, summed over the loops.
    pub compute_seconds_total: f64,
    /// Batches computed.
    pub batches: u64,
}

#[derive(Debug, Default)]
struct Counters {
    points: AtomicU64,
    compute_ns: AtomicU64,
    batches: AtomicU64,
}

impl Counters {
    fn get(&self) -> PoolStats {
        PoolStats {
            points_computed: self.points.load(Ordering::Relaxed),
            compute_seconds_total: self.compute_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            batches: self.batches.load(Ordering::Relaxed),
        }
    }
}

/// A cloneable reader of a pool's counters that outlives [`PoolHandle::shutdown`] (for a
/// /metrics route that does not own the pool).
#[derive(Clone, Debug)]
pub struct StatsHandle(Arc<Counters>);

impl StatsHandle {
    /// The counters now.
    pub fn get(&self) -> PoolStats {
        self.0.get()
    }
}

/// Asks a pool's loops to stop taking leases; see [`PoolHandle::stopper`].
#[derive(Clone, Debug)]
pub struct Stopper(Arc<watch::Sender<bool>>);

impl Stopper {
    /// Stop taking leases; the loops finish (or release) the batch in hand and end.
    pub fn stop(&self) {
        self.0.send_replace(true);
    }
}

/// A running pool. Dropping it stops the loops as [`PoolHandle::shutdown`] does, without
/// waiting for them.
#[derive(Debug)]
pub struct PoolHandle {
    stop: Arc<watch::Sender<bool>>,
    tasks: Vec<JoinHandle<()>>,
    counters: Arc<Counters>,
}

impl PoolHandle {
    /// The counters now.
    pub fn stats(&self) -> PoolStats {
        self.counters.get()
    }

    /// A reader of the counters.
    pub fn stats_handle(&self) -> StatsHandle {
        StatsHandle(self.counters.clone())
    }

    /// The number of loops started.
    pub fn workers(&self) -> usize {
        self.tasks.len()
    }

    /// Asks the loops to stop taking leases (what `shutdown` does first), without waiting.
    pub fn stop(&self) {
        self.stop.send_replace(true);
    }

    /// A handle that can ask the loops to stop while another task waits on the pool (a signal
    /// handler beside [`PoolHandle::wait`]).
    pub fn stopper(&self) -> Stopper {
        Stopper(self.stop.clone())
    }

    /// Stops taking leases; each loop finishes the batch in hand and reports it (or releases
    /// it if the report fails); returns when every loop has ended.
    pub async fn shutdown(self) {
        self.stop();
        self.join().await;
    }

    /// Waits until every loop has ended by itself ([`PoolConfig::exit_when_idle`]).
    pub async fn wait(self) {
        self.join().await;
    }

    async fn join(mut self) {
        for t in std::mem::take(&mut self.tasks) {
            if let Err(e) = t.await {
                tracing::error!(error = %e, "worker loop ended abnormally");
            }
        }
    }
}

/// Starts `cfg.workers` worker loops on the current tokio runtime, leasing from `source`.
/// Loop i is named `{cfg.name}-{i}`.
pub fn spawn_pool(source: Arc<dyn WorkSource>, cfg: PoolConfig) -> PoolHandle {
    let (stop, stop_rx) = watch::channel(false);
    let counters = Arc::new(Counters::default());
    let threads = cfg.compute_threads.filter(|_| cfg.workers > 0).map(|n| {
        Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .thread_name(|i| format!("rotorsweep-compute-{i}"))
                .build()
                .expect("the compute threads start"),
        )
    });
    let cfg = Arc::new(cfg);
    let tasks = (0..cfg.workers)
        .map(|i| {
            let name = format!("{}-{i}", cfg.name);
            tokio::spawn(worker_loop(
                source.clone(),
                name,
                cfg.clone(),
                threads.clone(),
                stop_rx.clone(),
                counters.clone(),
            ))
        })
        .collect();
    PoolHandle {
        stop: Arc::new(stop),
        tasks,
        counters,
    }
}

/// Renew a third of the way through a lease (never more often than every 50 ms).
fn renew_interval(lease_seconds: u64) -> Duration {
    Duration::from_millis(lease_seconds.saturating_mul(1000) / 3).max(Duration::from_millis(50))
}

async fn worker_loop(
    source: Arc<dyn WorkSource>,
    name: String,
    cfg: Arc<PoolConfig>,
    threads: Option<Arc<rayon::ThreadPool>>,
    mut stop: watch::Receiver<bool>,
    counters: Arc<Counters>,
) {
    tracing::debug!(worker = %name, "worker loop started");
    let mut idle_since: Option<Instant> = None;
    let signal = source.work_signal();
    loop {
        if *stop.borrow() {
            break;
        }
        // Registered before the lease attempt, so that work arriving between an empty lease
        // and the wait below still wakes this loop.
        let woken = signal.as_ref().map(|n| n.notified());
        tokio::pin!(woken);
        if let Some(w) = woken.as_mut().as_pin_mut() {
            w.enable();
        }
        match source.lease(&name, cfg.batch_size.max(1)).await {
            Ok(Some(lease)) => {
                idle_since = None;
                run_lease(&*source, &name, lease, &cfg, threads.clone(), &counters).await;
                continue;
            }
            Ok(None) => {}
            Err(e) => tracing::warn!(worker = %name, error = %e, "lease failed"),
        }
        let since = *idle_since.get_or_insert_with(Instant::now);
        if let Some(limit) = cfg.exit_when_idle {
            if since.elapsed() >= limit {
                tracing::info!(worker = %name, "no work for {limit:?}: exiting");
                break;
            }
        }
        tokio::select! {
            _ = tokio::time::sleep(cfg.poll_interval) => {}
            Some(()) = async { match woken.as_mut().as_pin_mut() {
                Some(w) => { w.await; Some(()) }
                None => None,
            } } => {}
            changed = stop.changed() => {
                // Err: the handle was dropped, which stops the pool too.
                if changed.is_err() {
                    break;
                }
            }
        }
    }
    tracing::debug!(worker = %name, "worker loop ended");
}

/// Computes one lease on a blocking thread, renewing it meanwhile, and reports it.
async fn run_lease(
    source: &dyn WorkSource,
    name: &str,
    lease: Lease,
    cfg: &PoolConfig,
    threads: Option<Arc<rayon::ThreadPool>>,
    counters: &Counters,
) {
    let lease = Arc::new(lease);
    let for_compute = lease.clone();
    let limits = cfg.limits;
    let mut compute = tokio::task::spawn_blocking(move || {
        let t = std::time::Instant::now();
        let outcomes = compute_lease_within(&for_compute, threads.as_deref(), &limits);
        (outcomes, t.elapsed())
    });
    // Every third of the length the source granted (which may differ from what was asked).
    let every = renew_interval(lease.seconds);
    let mut ticker = tokio::time::interval_at(Instant::now() + every, every);
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut held = true;
    let computed = loop {
        tokio::select! {
            r = &mut compute => break r,
            _ = ticker.tick(), if held => match source.renew(&lease).await {
                Ok(true) => {}
                Ok(false) => {
                    held = false;
                    tracing::warn!(worker = %name, job = lease.job_id, token = lease.token,
                        "lease lost while computing; its report will be ignored");
                }
                Err(e) => tracing::warn!(worker = %name, error = %e, "renew failed"),
            },
        }
    };
    let outcomes = match computed {
        Ok((outcomes, elapsed)) => {
            let ok = outcomes
                .iter()
                .filter(|(_, o)| matches!(o, PointOutcome::Computed(..)))
                .count() as u64;
            counters.points.fetch_add(ok, Ordering::Relaxed);
            counters.batches.fetch_add(1, Ordering::Relaxed);
            counters.compute_ns.fetch_add(
                u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX),
                Ordering::Relaxed,
            );
            outcomes
        }
        Err(e) => {
            // compute_lease catches panics per point, so this is the runtime shutting down.
            tracing::error!(worker = %name, error = %e, "compute task failed; releasing");
            release(source, name, &lease).await;
            return;
        }
    };
    // A few tries with growing pauses, then give the points back.
    let mut pause = cfg.poll_interval.max(Duration::from_millis(50));
    for attempt in 1..=3 {
        match source.complete(&lease, &outcomes).await {
            Ok(stored) => {
                if stored < outcomes.len() {
                    tracing::info!(worker = %name, job = lease.job_id, stored,
                        reported = outcomes.len(), "part of the report was not accepted (lease lost)");
                }
                return;
            }
            Err(e) => {
                tracing::warn!(worker = %name, attempt, error = %e, "report failed");
                tokio::time::sleep(pause).await;
                pause *= 2;
            }
        }
    }
    release(source, name, &lease).await;
}

async fn release(source: &dyn WorkSource, name: &str, lease: &Lease) {
    if let Err(e) = source.release(lease).await {
        tracing::warn!(worker = %name, error = %e, "release failed; the lease will expire");
    }
}
