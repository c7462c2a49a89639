//! Queue-wide numbers for /metrics ([`QueueMetrics`]), read from the job counters.

use crate::ledger::count;
use crate::{Store, StoreError};

/// Queue-wide numbers for /metrics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct QueueMetrics {
    /// Points queued over all jobs that can run (not paused or cancelled).
    pub queued: u64,
    /// Points under a lease.
    pub running: u64,
    /// Points with a result.
    pub done: u64,
    /// Points failed.
    pub failed: u64,
    /// Points that new jobs took from the shared result cache since this store was opened.
    pub cache_hits: u64,
    /// Points that new jobs found no cached result for (queued to compute) since this store
    /// was opened.
    pub cache_misses: u64,
}

impl Store {
    /// Queue-wide numbers for /metrics (from the job counters).
    pub async fn metrics(&self) -> Result<QueueMetrics, StoreError> {
        let row = sqlx::query(
            "SELECT COALESCE(SUM(CASE WHEN flag IS NULL THEN queued ELSE 0 END), 0) AS queued, \
             COALESCE(SUM(running), 0) AS running, COALESCE(SUM(done), 0) AS done, \
             COALESCE(SUM(failed), 0) AS failed FROM jobs",
        )
        .fetch_one(self.read_pool())
        .await?;
        Ok(QueueMetrics {
            queued: count(&row, "queued")?,
            running: count(&row, "running")?,
            done: count(&row, "done")?,
            failed: count(&row, "failed")?,
            cache_hits: self.cache_counts().0,
            cache_misses: self.cache_counts().1,
        })
    }
}
