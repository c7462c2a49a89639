//! A pool of worker loops: starting them and its handle. Its configuration is crate::config,
//! its counters crate::stats, the loop itself crate::pipeline.

use std::sync::Arc;

use tokio::sync::watch;
use tokio::task::JoinHandle;

use rotorsweep_lease::WorkSource;

use crate::config::PoolConfig;
use crate::stats::{Counters, PoolStats, StatsHandle};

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
