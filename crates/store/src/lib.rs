//! SQLite persistence of rotorsweep (ARCHITECTURE.md): users and API tokens, jobs, points, and
//! the queue of points leased to workers.
//!
//! CONTRACT (the server and worker crates are written against these signatures; keep them,
//! add to them freely):
#![deny(missing_docs)]

use std::path::Path;
use std::sync::Arc;

use rotorsweep_kernel::PointResult;
use rotorsweep_spec::JobSpec;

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

/// A job's state (API.md).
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

/// Point counts of a job (API.md `progress`).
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
    /// RFC 3339 UTC creation time.
    pub created_at: String,
    /// RFC 3339 UTC time of the last change of state or progress.
    pub updated_at: String,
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

/// A stored point: its index and, if it has one, its outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredPoint {
    /// Point index within the job.
    pub index: u64,
    /// The outcome.
    pub outcome: StoredOutcome,
}

/// What is stored for a point.
#[derive(Clone, Debug, PartialEq)]
pub enum StoredOutcome {
    /// A result (ok or diverged), bitwise as computed, with the compute time.
    Result(PointResult, std::time::Duration),
    /// Used up its retries; the last error message.
    Failed(String),
}

/// A batch of points of one job, leased to one worker. Completing or renewing it checks
/// `token` (a fencing value, new at each lease).
#[derive(Clone, Debug)]
pub struct Lease {
    /// The fencing token.
    pub token: i64,
    /// The job the points belong to.
    pub job_id: i64,
    /// The job's spec (parsed once, shared).
    pub spec: Arc<JobSpec>,
    /// The leased point indices, ascending.
    pub indices: Vec<u64>,
    /// Who holds it.
    pub worker: String,
}

/// What a worker reports for one leased point.
#[derive(Clone, Debug)]
pub enum PointOutcome {
    /// Computed (ok or diverged), with its compute time.
    Computed(PointResult, std::time::Duration),
    /// The computation failed (panic, error); retried up to `max_attempts`, then failed.
    Error(String),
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
}

/// The store: one writer connection, a pool of readers.
#[derive(Clone, Debug)]
pub struct Store {
    _private: (),
}

#[allow(unused_variables, missing_docs)]
impl Store {
    /// Opens (creating and migrating if new) the database at `path`: WAL, synchronous NORMAL,
    /// busy timeout, foreign keys.
    pub async fn open(path: &Path) -> Result<Store, StoreError> {
        todo!()
    }
    /// Retries before a point is failed (default 3).
    pub fn set_max_attempts(&mut self, n: u32) {
        todo!()
    }
    /// Creates a user; returns it with its new API token (only the hash is stored).
    pub async fn add_user(&self, name: &str, admin: bool) -> Result<(User, String), StoreError> {
        todo!()
    }
    /// The user a token belongs to.
    pub async fn authenticate(&self, token: &str) -> Result<Option<User>, StoreError> {
        todo!()
    }
    /// Creates a job with every point of `spec` queued (the spec must be validated).
    pub async fn create_job(&self, owner: &User, spec: &JobSpec) -> Result<JobInfo, StoreError> {
        todo!()
    }
    pub async fn job(&self, id: i64) -> Result<JobInfo, StoreError> {
        todo!()
    }
    pub async fn job_spec(&self, id: i64) -> Result<Arc<JobSpec>, StoreError> {
        todo!()
    }
    /// Newest first.
    pub async fn list_jobs(&self, filter: &JobFilter) -> Result<Vec<JobInfo>, StoreError> {
        todo!()
    }
    pub async fn change_job(&self, id: i64, action: JobAction) -> Result<JobInfo, StoreError> {
        todo!()
    }
    /// Re-queues failed points (resetting attempts); returns how many. 409 if none failed.
    pub async fn retry_failed(&self, id: i64) -> Result<JobInfo, StoreError> {
        todo!()
    }
    /// Deletes a job and its points.
    pub async fn delete_job(&self, id: i64) -> Result<(), StoreError> {
        todo!()
    }
    /// Finished points (result or failed) with index >= offset, in index order, at most
    /// `limit`; and the offset to ask for next (None when no finished point is beyond).
    pub async fn points(
        &self,
        job_id: i64,
        offset: u64,
        limit: u64,
    ) -> Result<(Vec<StoredPoint>, Option<u64>), StoreError> {
        todo!()
    }
    /// One point, if it has finished.
    pub async fn point(&self, job_id: i64, index: u64) -> Result<Option<StoredPoint>, StoreError> {
        todo!()
    }
    /// Leases up to `max` queued points of one job, chosen round robin between users with
    /// queued work (oldest job first within a user), for `lease_seconds`. None: no work.
    pub async fn lease(
        &self,
        worker: &str,
        max: usize,
        lease_seconds: u64,
    ) -> Result<Option<Lease>, StoreError> {
        todo!()
    }
    /// Extends a lease; false if the token no longer holds (expired and re-leased).
    pub async fn renew(&self, lease: &Lease, lease_seconds: u64) -> Result<bool, StoreError> {
        todo!()
    }
    /// Stores outcomes of leased points in one write transaction, fenced by the token; points
    /// whose lease no longer holds are skipped. Returns how many were stored.
    pub async fn complete(
        &self,
        lease: &Lease,
        outcomes: &[(u64, PointOutcome)],
    ) -> Result<usize, StoreError> {
        todo!()
    }
    /// Returns a lease's unfinished points to the queue (no attempt counted).
    pub async fn release(&self, lease: &Lease) -> Result<(), StoreError> {
        todo!()
    }
    /// Returns every expired lease's points to the queue; returns how many points.
    pub async fn requeue_expired(&self) -> Result<u64, StoreError> {
        todo!()
    }
    /// Returns to the queue every point leased by a worker whose name starts with `prefix`
    /// (the server's in-process workers after a crash), without waiting for expiry.
    pub async fn release_workers(&self, prefix: &str) -> Result<u64, StoreError> {
        todo!()
    }
    pub async fn metrics(&self) -> Result<QueueMetrics, StoreError> {
        todo!()
    }
    /// Runs `PRAGMA integrity_check`; Ok(true) when "ok".
    pub async fn integrity_check(&self) -> Result<bool, StoreError> {
        todo!()
    }
}
