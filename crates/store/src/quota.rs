//! Per-user limits ([`Quota`]): how many points a user's jobs may hold queued and running, and
//! how many of them may be open, checked in the transaction that creates, resumes or retries a
//! job (and the token cap, [`QuotaKind::ActiveTokens`], in the one that creates a token).

use sqlx::SqliteConnection;

use crate::ledger::{count, OWNER_QUEUED_SQL, STATE_SQL};
use crate::StoreError;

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

/// An owner's use of the [`Quota`]: points queued or running over its jobs that can still run,
/// and its jobs not done or cancelled.
#[derive(Clone, Copy, Debug)]
pub(crate) struct OwnerUse {
    pub(crate) points: u64,
    pub(crate) jobs: u64,
}

/// The owner's use, read on `conn` (the writer, inside the transaction that changes it).
pub(crate) async fn owner_use(
    conn: &mut SqliteConnection,
    owner_id: i64,
) -> Result<OwnerUse, StoreError> {
    let row = sqlx::query(&format!(
        "SELECT {OWNER_QUEUED_SQL} AS queued, COALESCE(SUM(CASE WHEN {STATE_SQL} IN \
         ('queued', 'running', 'paused') THEN 1 ELSE 0 END), 0) AS open FROM jobs j \
         WHERE j.owner_id = ?"
    ))
    .bind(owner_id)
    .fetch_one(conn)
    .await?;
    Ok(OwnerUse {
        points: count(&row, "queued")?,
        jobs: count(&row, "open")?,
    })
}

/// Refuses a change that brings the owner's use from `current` to `current` plus `requested`
/// past a limit of `quota` (a change that adds nothing passes whatever the use).
pub(crate) fn check_quota(
    quota: &Quota,
    current: OwnerUse,
    requested: OwnerUse,
) -> Result<(), StoreError> {
    let over = |kind, limit: Option<u64>, current: u64, requested: u64| match limit {
        Some(limit) if requested > 0 && current.saturating_add(requested) > limit => {
            Err(StoreError::QuotaExceeded(QuotaExceeded {
                kind,
                limit,
                current,
                requested,
            }))
        }
        _ => Ok(()),
    };
    over(
        QuotaKind::RunningJobs,
        quota.max_running_jobs,
        current.jobs,
        requested.jobs,
    )?;
    over(
        QuotaKind::QueuedPoints,
        quota.max_queued_points,
        current.points,
        requested.points,
    )
}
