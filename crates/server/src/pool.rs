//! The in-process worker pool (crates/worker) as the server runs it: loops named `local-0`,
//! `local-1`, ... leasing from the server's own store.
//!
//! The pool runs on a runtime of its own, apart from the one that serves HTTP. A point's
//! computation cannot be interrupted (the kernel is plain code on a blocking thread), and a
//! tokio runtime that is dropped waits for its blocking threads forever; with a runtime of its
//! own, a shutdown that outlasts [`SHUTDOWN_GRACE`] can give the unfinished leases back and
//! leave the stuck computation behind, so that SIGTERM always ends the process.

use std::sync::Arc;
use std::time::Duration;

use rotorsweep_lease::wire::MAX_LEASE_POINTS;
use rotorsweep_store::{Store, StoreSource};
use rotorsweep_worker::{spawn_pool, PoolConfig, PoolHandle, LEASE_TARGET};

use crate::state::{ComputeStats, StatsFn};

/// The loops' name prefix: loop i is `local-{i}`.
pub(crate) const NAME: &str = "local";
/// The `Store::release_workers` prefix of this server's loops (with the dash, so that no other
/// worker name that merely starts with "local" is taken for one of them; remote workers are
/// stored as `remote:USER:NAME` anyway).
pub(crate) const LOCAL_WORKERS: &str = "local-";
/// Worker loops over the shared compute threads: one, which leases the next batch and reports
/// the last one while the threads compute (crates/worker's pipeline).
pub(crate) const LOOPS: usize = 1;
/// The compute threads' nice value: the HTTP handlers and the database threads share the cores
/// with them, and a request that waits a scheduler slice behind the kernel is a polling
/// latency of milliseconds (issue 11's p99). At nice 10 a woken request thread has about nine
/// times the compute threads' weight; the kernel loses only what the requests use.
pub(crate) const COMPUTE_NICE: i32 = 10;
/// How long a shutdown waits for the batches in hand before it returns them to the queue.
pub(crate) const SHUTDOWN_GRACE: Duration = Duration::from_secs(15);

/// The running pool and its runtime.
pub(crate) struct LocalPool {
    runtime: tokio::runtime::Runtime,
    handle: PoolHandle,
    store: Store,
    /// Compute threads (what `--workers` asked for).
    threads: usize,
}

impl LocalPool {
    /// Starts the in-process workers: `workers` compute threads (0: none) fed by one loop
    /// leasing from `store` for `lease_seconds` at a time, each lease sized to about
    /// [`LEASE_TARGET`] of work, each point checked against `limits` before it is computed.
    pub(crate) fn start(
        store: &Store,
        workers: usize,
        lease_seconds: u64,
        limits: rotorsweep_spec::Limits,
    ) -> std::io::Result<LocalPool> {
        // One thread drives the loops (they only wait: on the store, on their batch); the
        // computation itself runs on the runtime's blocking threads.
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("rotorsweep-pool")
            .enable_all()
            .build()?;
        let source = Arc::new(StoreSource::new(store.clone(), lease_seconds));
        let handle = {
            let _in_pool_runtime = runtime.enter();
            spawn_pool(
                source,
                PoolConfig {
                    // One loop over `workers` compute threads: it prefetches the next lease
                    // and reports the last one while the threads compute.
                    workers: if workers == 0 { 0 } else { LOOPS },
                    compute_threads: Some(workers),
                    compute_nice: COMPUTE_NICE,
                    batch_size: MAX_LEASE_POINTS,
                    lease_target: Some(LEASE_TARGET),
                    lease_seconds,
                    limits,
                    name: NAME.to_owned(),
                    ..PoolConfig::default()
                },
            )
        };
        Ok(LocalPool {
            runtime,
            handle,
            store: store.clone(),
            threads: workers,
        })
    }

    /// The pool's counters as /metrics reads them.
    pub(crate) fn stats_fn(&self) -> StatsFn {
        let workers = self.threads;
        let handle = self.handle.stats_handle();
        Arc::new(move || {
            let s = handle.get();
            ComputeStats {
                workers,
                points: s.points_computed,
                compute_time: Duration::from_secs_f64(s.compute_seconds_total.max(0.0)),
                batches: s.batches,
            }
        })
    }

    /// Stops leasing and waits up to `grace` for the loops to finish and report their batches.
    /// Past it, the points still leased by this server's loops go back to the queue with their
    /// attempt given back (a deploy is not the point's fault) and the computations are left to
    /// die with the process.
    pub(crate) async fn shutdown(self, grace: Duration) {
        let LocalPool {
            runtime,
            handle,
            store,
            ..
        } = self;
        if tokio::time::timeout(grace, handle.shutdown())
            .await
            .is_err()
        {
            match store.give_back_workers(LOCAL_WORKERS).await {
                Ok(n) => tracing::warn!(
                    points = n,
                    "batches still computing after {grace:?}: returned to the queue"
                ),
                Err(e) => tracing::error!(
                    error = %e,
                    "batches still computing after {grace:?}, and releasing them failed \
                     (they return to the queue when their lease expires)"
                ),
            }
        }
        // Does not wait for the blocking threads (dropping the runtime would).
        runtime.shutdown_background();
    }
}
