//! A pool of worker loops: its configuration, its handle and its counters. The loop itself
//! is crate::pipeline.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use tokio::sync::watch;
use tokio::task::JoinHandle;

use rotorsweep_lease::WorkSource;
use rotorsweep_spec::Limits;

/// The work an adaptively sized lease holds ([`PoolConfig::lease_target`]): long next to a
/// lease's fixed costs (two store transactions; two round trips for a remote worker, a few
/// milliseconds), short enough that the last lease of a job, or the work a lost worker takes
/// with it, is seconds.
pub const LEASE_TARGET: Duration = Duration::from_secs(2);

/// How a pool of worker loops runs.
#[derive(Clone, Debug, PartialEq)]
pub struct PoolConfig {
    /// Concurrent worker loops. Each computes one batch at a time, and meanwhile holds at most
    /// one more lease prefetched and reports its previous batch: at most three leases per
    /// loop. One loop keeps a pool of compute threads busy ([`PoolConfig::compute_threads`]).
    /// 0 starts none.
    pub workers: usize,
    /// Points per lease: every lease asks for this many, or with
    /// [`PoolConfig::lease_target`] at most this many.
    pub batch_size: usize,
    /// `Some(t)`: size each lease to about `t` of work, measured per job (crate::sizer):
    /// from one point per compute thread (the first lease of a job) up to `batch_size`.
    /// `None`: every lease asks for `batch_size`.
    pub lease_target: Option<Duration>,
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
    /// all of them (the server and the remote worker run one loop this way: it leases the next
    /// batch and reports the last one while the threads compute). `None`: each loop computes
    /// its batch on one blocking thread.
    pub compute_threads: Option<usize>,
    /// The nice value the compute threads of [`PoolConfig::compute_threads`] give themselves
    /// (Linux, where it is a per-thread attribute; 0 leaves them as they are). The server sets
    /// it so that its HTTP and database threads, which wake for a fraction of a millisecond
    /// per request, run at once instead of queueing behind cores full of kernel work.
    pub compute_nice: i32,
    /// The limits each leased point is checked against before it is computed (a point past one
    /// is reported as failed with the reason, never run): a lease may come from a server whose
    /// limits are not this worker's, and a point that cannot be computed must fail alone.
    pub limits: Limits,
}

impl Default for PoolConfig {
    /// One loop per core, batches of 16 (not adaptive), 60 s leases, 200 ms poll, no idle
    /// exit, name "worker", the default limits.
    fn default() -> Self {
        PoolConfig {
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            batch_size: 16,
            lease_target: None,
            lease_seconds: 60,
            poll_interval: Duration::from_millis(200),
            exit_when_idle: None,
            name: "worker".to_owned(),
            compute_threads: None,
            compute_nice: 0,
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
pub(crate) struct Counters {
    pub(crate) points: AtomicU64,
    pub(crate) compute_ns: AtomicU64,
    pub(crate) batches: AtomicU64,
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

    /// Stops taking leases; each loop releases its prefetched lease at once, finishes the
    /// batch in hand and reports it (or releases it if the report fails); returns when every
    /// loop has ended and its reports are in.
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

/// Gives the calling thread the nice value `nice` (nothing for 0). A failure is logged and
/// ignored: a priority is a preference, never a reason not to compute.
fn lower_priority(nice: i32) {
    if nice == 0 {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        // SAFETY: both calls only read their integer arguments. Under Linux's threads the nice
        // value belongs to each thread, and PRIO_PROCESS with a thread id sets that thread's.
        let rc = unsafe {
            let tid = libc::gettid();
            libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, nice)
        };
        if rc != 0 {
            tracing::debug!(nice, error = %std::io::Error::last_os_error(), "setpriority failed");
        }
    }
}

/// Starts `cfg.workers` worker loops on the current tokio runtime, leasing from `source`.
/// Loop i is named `{cfg.name}-{i}`.
pub fn spawn_pool(source: Arc<dyn WorkSource>, cfg: PoolConfig) -> PoolHandle {
    let (stop, stop_rx) = watch::channel(false);
    let counters = Arc::new(Counters::default());
    let nice = cfg.compute_nice;
    let threads = cfg.compute_threads.filter(|_| cfg.workers > 0).map(|n| {
        Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .thread_name(|i| format!("rotorsweep-compute-{i}"))
                .start_handler(move |_| lower_priority(nice))
                .build()
                .expect("the compute threads start"),
        )
    });
    let cfg = Arc::new(cfg);
    let tasks = (0..cfg.workers)
        .map(|i| {
            let name = format!("{}-{i}", cfg.name);
            tokio::spawn(crate::pipeline::run(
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
