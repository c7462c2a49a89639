//! The store as a work source: the server's in-process workers lease from it directly.

use std::sync::Arc;

use rotorsweep_lease::{BoxFuture, Lease, PointOutcome, SourceError, WorkSource};
use tokio::sync::Notify;

use crate::{Store, StoreError};

impl From<StoreError> for SourceError {
    fn from(e: StoreError) -> SourceError {
        SourceError::new(e)
    }
}

/// The in-process source: a [`Store`] on the same database as the server.
#[derive(Clone, Debug)]
pub struct StoreSource {
    /// The store.
    pub store: Store,
    /// Prefixed to the loop's worker name in the store's `worker` column (the loops of a
    /// pool are named `{PoolConfig::name}-{i}`; leave this empty to use those names as they
    /// are, which is what [`StoreSource::new`] does). [`Store::release_workers`] matches on the
    /// whole stored name.
    pub worker_name: String,
    /// How long a lease (and each renewal) lasts.
    pub lease_seconds: u64,
}

impl StoreSource {
    /// A source over `store` with leases of `lease_seconds`, the loops' names unprefixed.
    pub fn new(store: Store, lease_seconds: u64) -> StoreSource {
        StoreSource {
            store,
            worker_name: String::new(),
            lease_seconds,
        }
    }

    fn holder(&self, worker: &str) -> String {
        format!("{}{worker}", self.worker_name)
    }
}

impl WorkSource for StoreSource {
    fn lease<'a>(
        &'a self,
        worker: &'a str,
        max: usize,
    ) -> BoxFuture<'a, Result<Option<Lease>, SourceError>> {
        Box::pin(async move {
            Ok(self
                .store
                .lease(&self.holder(worker), max, self.lease_seconds)
                .await?)
        })
    }

    fn renew<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<bool, SourceError>> {
        Box::pin(async move { Ok(self.store.renew(lease, lease.seconds).await?) })
    }

    fn complete<'a>(
        &'a self,
        lease: &'a Lease,
        outcomes: &'a [(u64, PointOutcome)],
    ) -> BoxFuture<'a, Result<usize, SourceError>> {
        Box::pin(async move { Ok(self.store.complete(lease, outcomes).await?) })
    }

    fn release<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<(), SourceError>> {
        Box::pin(async move { Ok(self.store.release(lease).await?) })
    }

    fn work_signal(&self) -> Option<Arc<Notify>> {
        Some(self.store.work_signal())
    }
}
