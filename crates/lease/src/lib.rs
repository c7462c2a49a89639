//! The vocabulary of the lease protocol, below every crate that speaks it (docs/architecture.md):
//! the store hands out leases, the worker loop computes them, the remote worker carries them
//! over HTTP, and all of them know the queue only through these types.
//!
//! - [`Lease`]: a batch of points of one job held by one worker, named by its token.
//! - [`PointOutcome`]: what a worker reports for one leased point.
//! - [`WorkSource`]: the four calls of the protocol (lease, renew, complete, release) as the
//!   worker loop sees them, object safe; the store implements it in process, the remote crate
//!   over HTTP. Its faults are [`SourceError`]s.
//! - [`wire`]: the JSON bodies of the `/api/v1/leases` routes, shared by the server and the
//!   remote worker so that the two cannot drift apart.
//!
//! ```
//! use std::sync::Arc;
//! use rotorsweep_lease::{Lease, PointOutcome};
//!
//! let lease = Lease {
//!     token: "5f0c".repeat(16),
//!     job_id: 1,
//!     spec: Arc::new(rotorsweep_spec::JobSpec::default()),
//!     indices: vec![0, 1],
//!     segments: Vec::new(),
//!     worker: "w-0".into(),
//!     seconds: 60,
//! };
//! let report = [(0, PointOutcome::Error("out of memory".into()))];
//! assert_eq!(lease.indices.len(), 2);
//! assert!(matches!(report[0].1, PointOutcome::Error(_)));
//! ```
//!
//! This crate must not know SQLite, HTTP or the kernel's computation: it depends on the spec
//! (a lease carries its job's spec) and serde only.
#![deny(missing_docs)]

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;

use rotorsweep_kernel::PointResult;
use rotorsweep_spec::JobSpec;
use tokio::sync::Notify;

pub mod wire;

/// A batch of points of one job, leased to one worker. Renewing, completing and releasing it
/// name `token`, which is new at each lease: once a lease has expired and its points are leased
/// again, the old token holds none of them (fencing).
#[derive(Clone, Debug)]
pub struct Lease {
    /// The lease token: at least 128 random bits (hex), never a sequence number, so that no
    /// one can guess a lease they were not given.
    pub token: String,
    /// The job the points belong to.
    pub job_id: i64,
    /// The job's spec (parsed once, shared).
    pub spec: Arc<JobSpec>,
    /// The leased point indices, ascending.
    pub indices: Vec<u64>,
    /// For a continuation job, the chain segments the indices make up (each in computation
    /// order, with its start state); empty for other jobs. Set when the lease is granted; a
    /// lease found again by its token ([`Lease`] of the store's `lease_of`) has none.
    pub segments: Vec<Segment>,
    /// Who holds it.
    pub worker: String,
    /// The length granted, seconds: each renewal extends the lease by it.
    pub seconds: u64,
}

/// A run of consecutive points of one continuation chain, computed in order as one unit: the
/// first starts from `start`, each next one from its predecessor's final state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Segment {
    /// The points in computation order.
    pub indices: Vec<u64>,
    /// The kernel's `ContinuationState` bytes the first point starts from: the stored end
    /// state of the chain's previous point. None: the point's own initial conditions (the
    /// chain's first point, or the one after a diverged or failed point).
    pub start: Option<Arc<[u8]>>,
}

/// What a worker reports for one leased point.
// Not boxed: the size is a few words next to the Poincare vectors it owns.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum PointOutcome {
    /// Computed (ok or diverged), with its compute time.
    Computed(PointResult, std::time::Duration),
    /// A point of a continuation segment computed, with the state it ended in (the kernel's
    /// `ContinuationState` bytes; None if it diverged): where the chain's next point starts.
    Continued(PointResult, std::time::Duration, Option<Vec<u8>>),
    /// The computation failed (panic, error); retried up to the store's attempt limit, then
    /// failed.
    Error(String),
}

/// A boxed future, so that [`WorkSource`] is object safe (`Arc<dyn WorkSource>`).
pub type BoxFuture<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;

/// A fault of a work source (the store, or the network for a remote worker). The loop logs it
/// and tries again after its poll interval; it never ends a worker.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SourceError(Box<dyn std::error::Error + Send + Sync>);

impl SourceError {
    /// An error from a message.
    pub fn other(message: impl Into<String>) -> SourceError {
        SourceError(message.into().into())
    }

    /// An error wrapping another (the store's, the HTTP client's).
    pub fn new(error: impl std::error::Error + Send + Sync + 'static) -> SourceError {
        SourceError(Box::new(error))
    }
}

/// The lease protocol as the worker loop sees it: lease a batch, renew it while computing,
/// report it, or give it back. The store implements it in process, the remote crate over
/// HTTP, so the loop never knows which it talks to.
pub trait WorkSource: Send + Sync {
    /// Leases up to `max` points for the worker named `worker`; `None` when there is no work.
    fn lease<'a>(
        &'a self,
        worker: &'a str,
        max: usize,
    ) -> BoxFuture<'a, Result<Option<Lease>, SourceError>>;

    /// [`WorkSource::lease`] for a loop with nothing to do: the source may hold the call until
    /// work arrives or a wait of its own choosing ends (a remote server long-polls), so that
    /// an idle worker learns of new work at once without asking again and again. The loop may
    /// drop this call when it is told to stop (it holds nothing yet). By default, a plain lease.
    fn lease_waiting<'a>(
        &'a self,
        worker: &'a str,
        max: usize,
    ) -> BoxFuture<'a, Result<Option<Lease>, SourceError>> {
        self.lease(worker, max)
    }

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
