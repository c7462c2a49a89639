//! A pool's counters: the atomics its loops add to (crate::pipeline) and what a reader of
//! them sees ([`PoolStats`], through a [`StatsHandle`] or the pool's handle).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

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
    pub(crate) fn get(&self) -> PoolStats {
        PoolStats {
            points_computed: self.points.load(Ordering::Relaxed),
            compute_seconds_total: self.compute_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            batches: self.batches.load(Ordering::Relaxed),
        }
    }
}

/// A cloneable reader of a pool's counters that outlives
/// [`PoolHandle::shutdown`](crate::PoolHandle::shutdown) (for a /metrics route that does not
/// own the pool).
#[derive(Clone, Debug)]
pub struct StatsHandle(pub(crate) Arc<Counters>);

impl StatsHandle {
    /// The counters now.
    pub fn get(&self) -> PoolStats {
        self.0.get()
    }
}
