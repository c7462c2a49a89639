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
//! - Jobs: [`Store::create_job`] (or [`Store::create_job_within`] a [`Quota`]) stores a validated [`JobSpec`] with all its points queued;
//!   [`Store::job`] / [`Store::list_jobs`] give [`JobInfo`] (state and [`Progress`] come from
//!   counters in the job row, never from counting points); [`Store::change_job`] applies a
//!   [`JobAction`]; [`Store::retry_failed`], [`Store::delete_job`].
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
//! - `db`: opening the file, the pools, migrations; `specs`: the stored specs and their cache.
//! - `users`, `audit`: accounts, tokens and the audit log.
//! - `jobs`: creating, reading and changing jobs, reading their results.
//! - `queue`: leasing, renewing, completing and releasing points (fenced by the lease).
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
pub mod codec;
mod db;
mod jobs;
mod ledger;
mod points;
mod queue;
mod refine;
mod source;
mod specs;
mod trust;
mod users;

pub use audit::SERVER_ACTOR;
pub use cache::{cache_key, cache_key_with_version, CACHE_KEY_LEN};
pub use codec::results_bitwise_eq;
pub use points::{ComputedBy, PointSource, PointState, StoredOutcome, StoredPoint};
pub use queue::{remote_holder, LOCAL_HOLDER};
/// The lease vocabulary, defined below the store so that workers need not link it.
pub use rotorsweep_lease::{Lease, PointOutcome};
pub use source::StoreSource;
pub use trust::{
    Completed, LeaseScope, Rejection, Reporter, Trust, MAX_ERRORS_PER_LEASE, SECRET_LEN,
};
pub use users::{token_hash, valid_name, MAX_NAME_CHARS, TOKEN_PREFIX};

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

/// Which per-user limit a refused job would pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QuotaKind {
    /// Points queued over the user's jobs (`serve --max-queued-points`).
    QueuedPoints,
    /// Jobs not yet done or cancelled: queued, running or paused (`serve --max-running-jobs`).
    RunningJobs,
    /// Tokens that authenticate: not revoked, disabled or expired (`serve --max-tokens-per-user`).
    ActiveTokens,
}

impl QuotaKind {
    /// "queued_points", "running_jobs", "active_tokens": the `limit` of the API's error.
    pub fn as_str(&self) -> &'static str {
        match self {
            QuotaKind::QueuedPoints => "queued_points",
            QuotaKind::RunningJobs => "running_jobs",
            QuotaKind::ActiveTokens => "active_tokens",
        }
    }
}

/// A refused job: the limit, the user's use before it, and what the job asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QuotaExceeded {
    /// The limit passed.
    pub kind: QuotaKind,
    /// Its value.
    pub limit: u64,
    /// The user's use now (queued points, or jobs not finished).
    pub current: u64,
    /// What the job would add (its points, or 1 job).
    pub requested: u64,
}

impl std::fmt::Display for QuotaExceeded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.kind {
            QuotaKind::QueuedPoints => write!(
                f,
                "quota exceeded: at most {} queued or running points per user; you have {} and \
                 this adds {}",
                self.limit, self.current, self.requested
            ),
            QuotaKind::RunningJobs => write!(
                f,
                "quota exceeded: at most {} running jobs (queued, running or paused) per user; \
                 you have {}",
                self.limit, self.current
            ),
            QuotaKind::ActiveTokens => write!(
                f,
                "quota exceeded: at most {} active tokens per user; you have {} (revoke one \
                 first)",
                self.limit, self.current
            ),
        }
    }
}

/// Per-user limits checked when a job is created, in the transaction that creates it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Quota {
    /// The most points queued over a user's jobs (None: no limit).
    pub max_queued_points: Option<u64>,
    /// The most jobs of a user not yet done or cancelled (None: no limit).
    pub max_running_jobs: Option<u64>,
}

/// What a token may do beyond authenticating.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TokenRole {
    /// The user's own rights (admin or member).
    User,
    /// The lease routes only (a remote worker's token).
    Worker,
}

impl TokenRole {
    /// "user" or "worker".
    pub fn as_str(&self) -> &'static str {
        match self {
            TokenRole::User => "user",
            TokenRole::Worker => "worker",
        }
    }

    /// Parses [`TokenRole::as_str`]'s form.
    pub fn parse(s: &str) -> Option<TokenRole> {
        match s {
            "user" => Some(TokenRole::User),
            "worker" => Some(TokenRole::Worker),
            _ => None,
        }
    }
}

/// Who a valid token stands for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Identity {
    /// The token's user (enabled).
    pub user: User,
    /// The token's id (its public handle).
    pub token_id: i64,
    /// The token's role.
    pub role: TokenRole,
    /// Unix milliseconds of its last recorded use.
    pub last_used_ms: Option<i64>,
    /// Unix milliseconds of its expiry, if it has one.
    pub expires_at_ms: Option<i64>,
    /// A pool token: leases the points of every user's jobs (else only its user's).
    pub pool: bool,
    /// Its user was caught reporting a wrong result: no token of theirs may lease.
    pub caught: bool,
}

/// A token as listings show it (never its text or hash).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TokenInfo {
    /// Its id.
    pub id: i64,
    /// Its name, unique per user.
    pub name: String,
    /// Its role.
    pub role: TokenRole,
    /// Its user's name.
    pub user: String,
    /// Its user's id.
    pub user_id: i64,
    /// RFC 3339 UTC.
    pub created_at: String,
    /// RFC 3339 UTC, if it expires.
    pub expires_at: Option<String>,
    /// Whether the expiry has passed.
    pub expired: bool,
    /// RFC 3339 UTC of the last use (recorded at most once a minute), if used.
    pub last_used_at: Option<String>,
    /// RFC 3339 UTC, if revoked.
    pub revoked_at: Option<String>,
    /// RFC 3339 UTC, if the server disabled it after a failed verification
    /// ([`Store::reject_reporter`]).
    pub disabled_at: Option<String>,
    /// A pool token (admin-granted; [`Store::set_token_pool`]): leases every user's jobs.
    pub pool: bool,
}

impl TokenInfo {
    /// Its state as listings show it: `revoked`, `disabled` (by a failed verification),
    /// `expired` or `active`, the first that applies.
    pub fn state(&self) -> &'static str {
        if self.revoked_at.is_some() {
            "revoked"
        } else if self.disabled_at.is_some() {
            "disabled"
        } else if self.expired {
            "expired"
        } else {
            "active"
        }
    }
}

/// A user as listings show it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UserInfo {
    /// The user.
    pub user: User,
    /// RFC 3339 UTC.
    pub created_at: String,
    /// RFC 3339 UTC, if disabled.
    pub disabled_at: Option<String>,
    /// RFC 3339 UTC, if a result one of their workers reported failed a spot check: none of
    /// their tokens leases until an admin enables them ([`Store::reject_reporter`]).
    pub caught_at: Option<String>,
}

/// What an audit entry records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum AuditAction {
    /// A job was submitted.
    Submit,
    /// A job was paused.
    Pause,
    /// A job was resumed.
    Resume,
    /// A job was cancelled.
    Cancel,
    /// A job's failed points were re-queued.
    Retry,
    /// A job was deleted.
    Delete,
    /// A token was created.
    TokenCreate,
    /// A token was revoked.
    TokenRevoke,
    /// A user was created.
    UserAdd,
    /// A user was disabled.
    UserDisable,
    /// A user was enabled again.
    UserEnable,
    /// A remote worker's reported result did not match the server's recomputation.
    VerificationFailed,
    /// A remote worker reported more errors than its lease's budget (the rest given back).
    ErrorsRefused,
    /// An admin made a worker token a pool token, or an ordinary one again.
    TokenPool,
}

impl AuditAction {
    /// Every action, for listings and parsing.
    pub const ALL: [AuditAction; 14] = [
        AuditAction::Submit,
        AuditAction::Pause,
        AuditAction::Resume,
        AuditAction::Cancel,
        AuditAction::Retry,
        AuditAction::Delete,
        AuditAction::TokenCreate,
        AuditAction::TokenRevoke,
        AuditAction::UserAdd,
        AuditAction::UserDisable,
        AuditAction::UserEnable,
        AuditAction::VerificationFailed,
        AuditAction::ErrorsRefused,
        AuditAction::TokenPool,
    ];

    /// The stored and API form: "submit", "token_create", "verification_failed", ...
    pub fn as_str(&self) -> &'static str {
        match self {
            AuditAction::Submit => "submit",
            AuditAction::Pause => "pause",
            AuditAction::Resume => "resume",
            AuditAction::Cancel => "cancel",
            AuditAction::Retry => "retry",
            AuditAction::Delete => "delete",
            AuditAction::TokenCreate => "token_create",
            AuditAction::TokenRevoke => "token_revoke",
            AuditAction::UserAdd => "user_add",
            AuditAction::UserDisable => "user_disable",
            AuditAction::UserEnable => "user_enable",
            AuditAction::VerificationFailed => "verification_failed",
            AuditAction::ErrorsRefused => "errors_refused",
            AuditAction::TokenPool => "token_pool",
        }
    }

    /// Parses [`AuditAction::as_str`]'s form.
    pub fn parse(s: &str) -> Option<AuditAction> {
        AuditAction::ALL.into_iter().find(|a| a.as_str() == s)
    }
}

/// One audit entry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AuditEntry {
    /// Ascending with time.
    pub id: i64,
    /// RFC 3339 UTC.
    pub at: String,
    /// The user's name at the time, or [`SERVER_ACTOR`].
    pub actor: String,
    /// What was done.
    pub action: AuditAction,
    /// To what: "job 12", "token 3", "user bob".
    pub target: String,
    /// Free text.
    pub detail: String,
}

/// Listing filter of the audit log (all optional; newest first).
#[derive(Clone, Debug, Default)]
pub struct AuditFilter {
    /// Only this actor's entries.
    pub actor: Option<String>,
    /// Only this action.
    pub action: Option<AuditAction>,
    /// Only entries about this target ("job 12").
    pub target: Option<String>,
    /// Only entries at or after this RFC 3339 UTC time (compared as text).
    pub since: Option<String>,
    /// Only entries older than this id (stable paging while entries are added).
    pub before_id: Option<i64>,
    /// At most this many (default 100).
    pub limit: Option<u64>,
    /// Skip this many.
    pub offset: Option<u64>,
}

impl From<codec::CodecError> for StoreError {
    fn from(e: codec::CodecError) -> Self {
        StoreError::Corrupt(e.0)
    }
}

/// A user.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct User {
    /// Database id.
    pub id: i64,
    /// Unique name.
    pub name: String,
    /// May change any job.
    pub admin: bool,
}

/// A job's state (docs/api.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JobState {
    /// No point has started.
    Queued,
    /// Some point is running or done and some still queued.
    Running,
    /// Paused by its owner: no new leases.
    Paused,
    /// No point queued or running.
    Done,
    /// Cancelled: queued points will never run.
    Cancelled,
}

impl JobState {
    /// "queued", "running", "paused", "done", "cancelled".
    pub fn as_str(&self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Paused => "paused",
            JobState::Done => "done",
            JobState::Cancelled => "cancelled",
        }
    }

    /// Parses [`JobState::as_str`]'s form.
    pub fn parse(s: &str) -> Option<JobState> {
        Some(match s {
            "queued" => JobState::Queued,
            "running" => JobState::Running,
            "paused" => JobState::Paused,
            "done" => JobState::Done,
            "cancelled" => JobState::Cancelled,
            _ => return None,
        })
    }
}

/// Point counts of a job (docs/api.md `progress`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Progress {
    /// All points.
    pub total: u64,
    /// Points with a result (ok or diverged).
    pub done: u64,
    /// Points that used up their retries.
    pub failed: u64,
    /// Points under a lease.
    pub running: u64,
    /// Points waiting.
    pub queued: u64,
}

/// A job as the API shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct JobInfo {
    /// The job id (API: a string, here its decimal form).
    pub id: i64,
    /// The spec's name, if any.
    pub name: Option<String>,
    /// The owner's user name.
    pub owner: String,
    /// The owner's user id.
    pub owner_id: i64,
    /// The state.
    pub state: JobState,
    /// The counts.
    pub progress: Progress,
    /// Points stored from the shared result cache when the job was created (docs/api.md
    /// `progress.cached`; they count in `progress.done`).
    pub cached: u64,
    /// RFC 3339 UTC creation time.
    pub created_at: String,
    /// RFC 3339 UTC time of the last change of state or progress.
    pub updated_at: String,
    /// The completion number of the job's latest stored result (0: none yet); see
    /// [`Store::results_since`].
    pub result_seq: u64,
    /// Whether a refinement round was left out because it would have passed the owner's
    /// queued-points limit (`refine` jobs only): the job is done with brackets coarser than
    /// its tolerance.
    pub refinement_cut: bool,
}

/// Changes of a job's state that its owner (or an admin) may ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JobAction {
    /// queued/running -> paused (409 otherwise).
    Pause,
    /// paused -> queued/running (409 otherwise).
    Resume,
    /// queued/running/paused -> cancelled; queued points are dropped from the queue, running
    /// ones finish or expire (409 for done or cancelled).
    Cancel,
}

/// Listing filter for jobs.
#[derive(Clone, Debug, Default)]
pub struct JobFilter {
    /// Only jobs in this state.
    pub state: Option<JobState>,
    /// Only jobs of this owner (user name).
    pub owner: Option<String>,
    /// At most this many (default 100).
    pub limit: Option<u64>,
    /// Skip this many (newest first).
    pub offset: Option<u64>,
}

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
