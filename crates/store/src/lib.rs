//! SQLite persistence of rotorsweep (docs/architecture.md): users and API tokens, jobs, points, and
//! the queue of points leased to workers.
//!
//! The main type is [`Store`], opened with [`Store::open`] (creating and migrating the file).
//!
//! - Users: [`Store::add_user`] returns a [`User`] and its API token (`rs_` + 64 hex digits;
//!   only its SHA-256 is stored), [`Store::authenticate`] maps a token back to its user.
//! - Tokens: [`Store::create_token`] (named, a [`TokenRole`], an optional expiry),
//!   [`Store::tokens`], [`Store::revoke_token_id`], [`Store::authenticate_token`] (an
//!   [`Identity`]); users: [`Store::set_user_disabled`], [`Store::user_infos`].
//! - The audit log: [`Store::record_audit`], [`Store::audit`]; backups: [`Store::backup_to`].
//! - Jobs: [`Store::create_job`] (or [`Store::create_job_within`] a [`Quota`]) stores a validated [`JobSpec`] with all its points queued
//!   (a large plain job's point rows are written [`EXPAND_SLICE`] at a time afterwards:
//!   [`Store::expand_next`]);
//!   [`Store::job`] / [`Store::list_jobs`] give [`JobInfo`] (state and [`Progress`] come from
//!   counters in the job row, never from counting points); [`Store::change_job`] applies a
//!   [`JobAction`]; [`Store::retry_failed`], [`Store::delete_job`] (the job is gone at once; its rows are
//!   deleted a slice at a time afterwards: [`Store::purge_next`]).
//! - Results: [`Store::points`] pages through finished points ([`StoredPoint`]),
//!   [`Store::stream_points`] streams them all with flat memory, [`Store::results_since`] reads
//!   them in completion order from a cursor (what a live diagram fetches).
//! - The queue: [`Store::lease`] hands out a [`Lease`] (a batch of points of one job, chosen
//!   round robin between users, fenced by a new token), [`Store::complete`] stores
//!   [`PointOutcome`]s if the lease still holds, [`Store::renew`], [`Store::release`],
//!   [`Store::requeue_expired`], [`Store::release_workers`], [`Store::give_back_workers`].
//!   A lease's token is random and the lease belongs to its holder: [`Store::lease_for`]
//!   leases for a remote caller ([`remote_holder`]), [`Store::lease_of`] finds a lease for
//!   its holder only ([`LOCAL_HOLDER`] for the server's own workers). Each stored result
//!   keeps the holder that reported it; [`Store::reject_reporter`] stops a holder caught
//!   reporting a wrong result (its token disabled, its results in the job queued again).
//! - In process: [`StoreSource`] is the store as a `rotorsweep_lease::WorkSource`, the
//!   source of the server's own worker pool.
//!
//! # Concurrency
//!
//! All writes go through one connection (a pool of one) and start with `BEGIN IMMEDIATE`, so a
//! write transaction takes SQLite's write lock at its start instead of failing with
//! `SQLITE_BUSY` when a read inside it upgrades. Reads use a separate pool of read-only
//! connections; in WAL mode they never wait for the writer. Other processes on the same file
//! (`rotorsweep user add` while the server runs) wait up to the 5 s busy timeout.
//!
//! # Bitwise results
//!
//! A [`PointResult`](rotorsweep_kernel::PointResult) comes back from the store bitwise as it
//! was computed: the Poincare arrays are little-endian f64 BLOBs, the scalars REAL columns
//! ([`codec`]).
//!
//! # Layout
//!
//! - `db`: opening the file, the pools, migrations, the spot-check secret; `specs`: the stored specs and their cache.
//! - `users`, `audit`: accounts, tokens and the audit log, with their types.
//! - `jobs`: creating, reading and changing jobs ([`JobInfo`], [`JobState`], [`JobAction`]);
//!   `quota`: the per-user limits checked when they are created; `results`: reading their
//!   finished points; `metrics`: the queue-wide numbers of /metrics.
//! - `expand`: a plain job's point rows written a slice a transaction after its creation, as
//!   far as the cache serves them; `chunk`: the rest leased as ranges without a row a point.
//! - `queue`: leasing and renewing points (fenced by the lease); `report`: storing what a
//!   lease's holder reports; `reclaim`: points back to the queue (released, expired, given
//!   back, a chain's tail).
//! - `points`: point states ([`PointState`]), the result columns and the decoding of a row
//!   into a [`StoredPoint`]; [`codec`]: the bitwise form of a result's values.
//! - `ledger`: the job counters, moved by one transition per change of the points' states.
//! - `refine`: the refinement rounds of `refine` jobs, inserted by the transaction that leaves
//!   such a job with nothing queued or running.
//! - `cache`: the result cache's key; `source`: [`StoreSource`].
#![deny(missing_docs)]

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use rotorsweep_spec::JobSpec;
use sqlx::SqlitePool;

mod audit;
mod cache;
mod chunk;
pub mod codec;
mod db;
mod expand;
mod fence;
mod jobs;
mod ledger;
mod metrics;
mod points;
mod purge;
mod queue;
mod quota;
mod reclaim;
mod records;
mod refine;
mod rekey;
mod report;
mod results;
mod source;
mod specs;
mod trust;
mod users;

pub use audit::{AuditAction, AuditEntry, AuditFilter, SERVER_ACTOR};
pub use cache::{
    cache_key, cache_key_with_version, legacy_cache_key, CACHE_KEY_LEN, LEGACY_CACHE_KEY_LEN,
};
pub use db::SECRET_LEN;
pub use expand::{EXPAND_AHEAD, EXPAND_SLICE};
pub use jobs::{JobAction, JobFilter, JobInfo, JobState, Progress};
pub use metrics::QueueMetrics;
pub use points::{ComputedBy, PointSource, PointState, StoredOutcome, StoredPoint, Trust};
pub use purge::{Purged, PURGE_SLICE};
pub use queue::{remote_holder, LOCAL_HOLDER};
pub use quota::{Quota, QuotaExceeded, QuotaKind};
pub use rekey::REKEY_SLICE;
/// The lease vocabulary, defined below the store so that workers need not link it.
pub use rotorsweep_lease::{Lease, PointOutcome};
pub use rotorsweep_record::results_bitwise_eq;
pub use source::StoreSource;
pub use trust::{Completed, LeaseScope, Rejection, Reporter, MAX_ERRORS_PER_LEASE};
pub use users::{
    token_hash, valid_name, Identity, TokenInfo, TokenRole, User, UserInfo, MAX_NAME_CHARS,
    TOKEN_PREFIX,
};

/// A store error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    /// No job (or user) with that id.
    #[error("not found")]
    NotFound,
    /// The job's state does not allow the change (API: 409).
    #[error("conflict: {0}")]
    Conflict(String),
    /// A database fault.
    #[error("database: {0}")]
    Database(#[from] sqlx::Error),
    /// A migration fault.
    #[error("migration: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// Stored data that cannot be read back (a damaged or foreign database).
    #[error("corrupt: {0}")]
    Corrupt(String),
    /// A file system fault while opening (creating the database's directory).
    #[error("io: {0}")]
    Io(#[from] std::io::Error),
    /// A per-user limit would be passed (API: 429 `quota_exceeded`); nothing was created.
    #[error("{0}")]
    QuotaExceeded(QuotaExceeded),
}

impl StoreError {
    /// Whether this is contention, not a fault: no connection came free within the pool's wait,
    /// or SQLite's lock stayed taken past the busy timeout (another process on the file, a long
    /// write). Trying again later may succeed (the API answers 503 with `Retry-After`).
    pub fn is_busy(&self) -> bool {
        match self {
            StoreError::Database(sqlx::Error::PoolTimedOut) => true,
            // SQLITE_BUSY (5) and SQLITE_LOCKED (6), with their extended codes (low byte).
            StoreError::Database(sqlx::Error::Database(d)) => d
                .code()
                .and_then(|c| c.parse::<i32>().ok())
                .is_some_and(|c| matches!(c & 0xff, 5 | 6)),
            _ => false,
        }
    }
}

impl From<codec::CodecError> for StoreError {
    fn from(e: codec::CodecError) -> Self {
        StoreError::Corrupt(e.0)
    }
}

/// The store: one writer connection, a pool of readers. Cheap to clone (clones share the
/// connections); [`Store::set_max_attempts`] applies to the clone it is called on.
#[derive(Clone, Debug)]
pub struct Store {
    inner: Arc<Inner>,
    max_attempts: u32,
}

struct Inner {
    /// max_connections 1: the one writer.
    write: SqlitePool,
    /// Read-only connections.
    read: SqlitePool,
    /// max_connections 1: the checkpointer's (`db::spawn_checkpointer`), so that copying the
    /// WAL into the database file is not done inside the writer's commits.
    checkpoint: SqlitePool,
    /// Parsed specs by job id (a spec never changes once stored).
    specs: Mutex<HashMap<i64, Arc<JobSpec>>>,
    /// Signalled whenever points may have become leasable (a job created, resumed or retried,
    /// a lease released or expired), so that idle in-process workers start at once instead of
    /// at their next poll.
    work: Arc<tokio::sync::Notify>,
    /// Bumped by every revocation and user disabling through this store, so that a cache of
    /// verified tokens above it ([`Store::auth_epoch`]) drops its entries at once.
    auth_epoch: std::sync::atomic::AtomicU64,
    /// Cache hits and misses of the jobs created through this store (/metrics counters).
    cache_hits: std::sync::atomic::AtomicU64,
    cache_misses: std::sync::atomic::AtomicU64,
    /// Moved by every [`Store::signal_work`]: the generation of the work signal.
    work_gen: std::sync::atomic::AtomicU64,
    /// Per lease scope, the work generation at which a lease attempt found nothing to lease,
    /// and the earliest lease expiry then (unix ms; i64::MAX: none): until either moves, another
    /// attempt of that scope answers "no work" without a query (parked long polls).
    no_work: Mutex<HashMap<trust::LeaseScope, (u64, i64)>>,
    /// Per job still being written, where its unwritten points began when the expander last
    /// found none of its next slice in the cache, and when ([`Store::expand_next`]).
    probed: Mutex<HashMap<i64, (u64, std::time::Instant)>>,
    /// The key of the spot-check choice ([`Store::verify_secret`]).
    verify_secret: Vec<u8>,
}

impl std::fmt::Debug for Inner {
    // Not the cached specs: a 250,000-point job's spec would fill a log line.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Inner")
            .field("write", &self.write)
            .field("read", &self.read)
            .finish_non_exhaustive()
    }
}

/// Retries before a point is failed, unless [`Store::set_max_attempts`] says otherwise.
pub const DEFAULT_MAX_ATTEMPTS: u32 = 3;

/// Points per page of [`Store::stream_points`].
pub const STREAM_PAGE: u64 = 1000;
