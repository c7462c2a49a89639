//! Where a worker gets its points from and reports them to.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;

use tokio::sync::Notify;

use rotorsweep_store::{Lease, PointOutcome, Store, StoreError};

/// A boxed future, so that [`WorkSource`] is object safe (`Arc<dyn WorkSource>`).
pub type BoxFuture<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;

/// A fault of a work source (the store, or the network for a remote worker). The loop logs it
/// and tries again after its poll interval; it never ends a worker.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SourceError {
    /// The local store failed.
    #[error("store: {0}")]
    Store(#[from] StoreError),
    /// Any other fault (a remote source's HTTP error, say).
    #[error("{0}")]
    Other(Box<dyn std::error::Error + Send + Sync>),
}

impl SourceError {
    /// An error from a message.
    pub fn other(message: impl Into<String>) -> SourceError {
        SourceError::Other(message.into().into())
    }
}

/// The lease protocol as the worker loop sees it: lease a batch, renew it while computing,
/// report it, or give it back. The in-process source is [`StoreSource`]; a remote worker
/// implements the same four calls over HTTP, so the loop never knows which it talks to.
pub trait WorkSource: Send + Sync {
    /// Leases up to `max` points for the worker named `worker`; `None` when there is no work.
    fn lease<'a>(
        &'a self,
        worker: &'a str,
        max: usize,
    ) -> BoxFuture<'a, Result<Option<Lease>, SourceError>>;

    /// Extends the lease; false when it no longer holds (expired and taken by someone else, or
    /// its job deleted): the loop stops renewing, and its report will store nothing.
    fn renew<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<bool, SourceError>>;

    /// Reports the outcomes of the lease's points; returns how many were accepted.
    fn complete<'a>(
        &'a self,
        lease: &'a Lease,
        outcomes: &'a [(u64, PointOutcome)],
    ) -> BoxFuture<'a, Result<usize, SourceError>>;

    /// Gives the lease's unreported points back to the queue.
    fn release<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<(), SourceError>>;

    /// A signal that work may have arrived, if the source can give one (the in-process store
    /// can; a remote server cannot, so remote workers poll). An idle loop waits on it as well as
    /// on its poll interval.
    fn work_signal(&self) -> Option<Arc<Notify>> {
        None
    }
}

/// The in-process source: a [`Store`] on the same database as the server.
#[derive(Clone, Debug)]
pub struct StoreSource {
    /// The store.
    pub store: Store,
    /// Prefixed to the loop's worker name in the store's `worker` column (the loops of a
    /// pool are named `{PoolConfig::name}-{i}`; leave this empty to use those names as they
    /// are, which is what [`StoreSource::new`] does). `Store::release_workers` matches on the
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
        Box::pin(async move { Ok(self.store.renew(lease, self.lease_seconds).await?) })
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
