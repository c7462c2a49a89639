//! What every handler shares: the store, the limits, the compute-time counters of the in-process
//! worker pool, and the permits that bound on-demand recomputation.

use std::sync::Arc;
use std::time::Duration;

use rotorsweep_store::Store;
use tokio::sync::Semaphore;

/// Counters of the in-process worker pool, as /metrics reports them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ComputeStats {
    /// In-process workers.
    pub workers: usize,
    /// Points they computed with a result (ok or diverged) since the server started.
    pub points: u64,
    /// Compute time of those points, summed.
    pub compute_time: Duration,
    /// Batches they computed.
    pub batches: u64,
}

/// A source of [`ComputeStats`] (the worker pool's handle, or nothing when there is no pool).
pub type StatsFn = Arc<dyn Fn() -> ComputeStats + Send + Sync>;

/// The state of the service: cheap to clone (one `Arc`).
#[derive(Clone)]
pub struct AppState {
    inner: Arc<Inner>,
}

#[derive(Clone)]
struct Inner {
    /// The database.
    store: Store,
    /// The most points one job may have (`--max-points`).
    max_points: usize,
    /// The default lease length for remote workers (`--lease-seconds`).
    lease_seconds: u64,
    /// The pool's counters for /metrics.
    stats: StatsFn,
    /// Bounds trajectories and spectra computed at once, so that a burst of detail requests
    /// queues instead of taking every blocking thread (and all memory) at once.
    detail_permits: Arc<Semaphore>,
    /// Bounds the report bodies read at once, in MiB of their lease's bound, so that memory
    /// stays flat under many concurrent large reports (they queue instead).
    report_budget: Arc<Semaphore>,
}

/// The report bodies the server holds at once, MiB (see `report_budget`).
pub(crate) const REPORT_BUDGET_MIB: u32 = 512;

impl std::fmt::Debug for AppState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AppState")
            .field("store", &self.inner.store)
            .field("max_points", &self.inner.max_points)
            .finish_non_exhaustive()
    }
}

impl AppState {
    /// A state over `store` with a limit of `max_points` per job, 60 s leases for remote
    /// workers, and no worker pool (its counters read zero until [`AppState::with_stats`]).
    pub fn new(store: Store, max_points: usize) -> AppState {
        let permits = std::thread::available_parallelism().map_or(2, |n| n.get());
        AppState {
            inner: Arc::new(Inner {
                store,
                max_points,
                lease_seconds: 60,
                stats: Arc::new(ComputeStats::default),
                detail_permits: Arc::new(Semaphore::new(permits)),
                report_budget: Arc::new(Semaphore::new(REPORT_BUDGET_MIB as usize)),
            }),
        }
    }

    /// The state with `f` applied (a copy if it is already shared).
    fn map(mut self, f: impl FnOnce(&mut Inner)) -> AppState {
        f(Arc::make_mut(&mut self.inner));
        self
    }

    /// The same state, its /metrics reading the pool counters from `stats`.
    pub fn with_stats(self, stats: StatsFn) -> AppState {
        self.map(|i| i.stats = stats)
    }

    /// The same state, granting remote workers leases of `lease_seconds` unless they ask for
    /// another length.
    pub fn with_lease_seconds(self, lease_seconds: u64) -> AppState {
        self.map(|i| i.lease_seconds = lease_seconds)
    }

    /// The store.
    pub fn store(&self) -> &Store {
        &self.inner.store
    }

    /// The point limit per job.
    pub fn max_points(&self) -> usize {
        self.inner.max_points
    }

    /// The default lease length of remote workers, seconds.
    pub fn lease_seconds(&self) -> u64 {
        self.inner.lease_seconds
    }

    /// The pool's counters now.
    pub fn compute_stats(&self) -> ComputeStats {
        (self.inner.stats)()
    }

    /// The MiB permits of report bodies in memory.
    pub(crate) fn report_budget(&self) -> &Semaphore {
        &self.inner.report_budget
    }

    /// The permits for on-demand recomputation.
    pub(crate) fn detail_permits(&self) -> &Semaphore {
        &self.inner.detail_permits
    }
}
