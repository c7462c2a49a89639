//! Jobs: creation, reading, state changes; the job types ([`JobInfo`], [`JobState`],
//! [`JobAction`], [`JobFilter`], [`Progress`]). Their results are read in crate::results.

use std::sync::Arc;

use rotorsweep_spec::JobSpec;
use sqlx::sqlite::SqliteRow;
use sqlx::{Row, SqliteConnection};

use crate::db::{to_i64, NOW_SQL};
use crate::ledger::{self, count, Transition, STATE_SQL};
use crate::points::PointState;
use crate::quota::{check_quota, owner_use, OwnerUse};
use crate::{chunk, expand};
use crate::{Quota, Store, StoreError, User};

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

fn job_select() -> String {
    format!(
        "SELECT j.id, j.name, u.name AS owner, j.owner_id, {STATE_SQL} AS state, j.total, j.done, \
         j.failed, j.running, j.queued, j.cached, j.created_at, j.updated_at, j.result_seq, \
         j.refine_cut \
         FROM jobs j JOIN users u ON u.id = j.owner_id \
           AND NOT EXISTS (SELECT 1 FROM deletions d WHERE d.job_id = j.id)"
    )
}

fn job_from_row(row: &SqliteRow) -> Result<JobInfo, StoreError> {
    let state: String = row.try_get("state")?;
    Ok(JobInfo {
        id: row.try_get("id")?,
        name: row.try_get("name")?,
        owner: row.try_get("owner")?,
        owner_id: row.try_get("owner_id")?,
        state: JobState::parse(&state)
            .ok_or_else(|| StoreError::Corrupt(format!("job state {state:?}")))?,
        progress: Progress {
            total: count(row, "total")?,
            done: count(row, "done")?,
            failed: count(row, "failed")?,
            running: count(row, "running")?,
            queued: count(row, "queued")?,
        },
        cached: count(row, "cached")?,
        created_at: row.try_get("created_at")?,
        updated_at: row.try_get("updated_at")?,
        result_seq: count(row, "result_seq")?,
        refinement_cut: row.try_get::<i64, _>("refine_cut")? != 0,
    })
}

/// The job, read on `conn` (a reader, or the writer inside a transaction).
pub(crate) async fn job_on(conn: &mut SqliteConnection, id: i64) -> Result<JobInfo, StoreError> {
    let row = sqlx::query(&format!("{} WHERE j.id = ?", job_select()))
        .bind(id)
        .fetch_optional(conn)
        .await?;
    match row {
        Some(row) => job_from_row(&row),
        None => Err(StoreError::NotFound),
    }
}

pub(crate) async fn job_exists(conn: &mut SqliteConnection, id: i64) -> Result<(), StoreError> {
    // A deleted job is gone at once, while its rows are purged (crate::purge).
    let found: Option<i64> = sqlx::query_scalar(
        "SELECT id FROM jobs WHERE id = ?1 AND NOT EXISTS (SELECT 1 FROM deletions WHERE job_id = ?1)",
    )
        .bind(id)
        .fetch_optional(conn)
        .await?;
    found.map(|_| ()).ok_or(StoreError::NotFound)
}

impl Store {
    /// Creates a job with every point of `spec` queued (the spec must be validated). The
    /// points are generated inside SQLite (a recursive series) in the same transaction.
    pub async fn create_job(&self, owner: &User, spec: &JobSpec) -> Result<JobInfo, StoreError> {
        self.create_job_within(owner, spec, &Quota::default()).await
    }

    /// [`Store::create_job`] within the owner's [`Quota`]: the owner's use is read and the job
    /// inserted in one write transaction, so two submissions at once cannot both slip under a
    /// limit, and a refused job ([`StoreError::QuotaExceeded`]) leaves nothing behind.
    pub async fn create_job_within(
        &self,
        owner: &User,
        spec: &JobSpec,
        quota: &Quota,
    ) -> Result<JobInfo, StoreError> {
        let total = to_i64(spec.point_count() as u64);
        let json = spec.to_json();
        // The keys are hashed before the write transaction, off the async threads: the writer
        // is held only for the inserts.
        // A continuation point's result depends on its chain, not on its parameters alone:
        // it has no key (NULL), so it is neither served from the cache nor a cache entry.
        // Instead each has its chain and position, as JSON [[chain, position], ...].
        let chained = spec.continuation().is_some();
        // A plain job's rows are written a slice at a time (crate::expand): its creation writes
        // the first slice; others' are written whole.
        let written = if expand::expands_later(spec) {
            total.min(expand::EXPAND_SLICE as i64)
        } else {
            total
        };
        let (keys, chains) = {
            let spec = spec.clone();
            tokio::task::spawn_blocking(move || {
                if chained {
                    let chains: Vec<(u64, u64)> = (0..spec.point_count() as u64)
                        .map(|i| {
                            spec.chain_of(i)
                                .expect("a continuation job's point has a chain")
                        })
                        .collect();
                    return (None, Some(serde_json::to_string(&chains).expect("numbers")));
                }
                (Some(crate::cache::keys_of(&spec, 0, written as u64)), None)
            })
            .await
            .map_err(|e| StoreError::Corrupt(format!("hashing the points' keys: {e}")))?
        };
        // A plain job whose first slice the cache has nothing for writes no row at all: its
        // points are leased as ranges (crate::chunk). Probed before the writer is taken; a
        // result stored meanwhile is computed again rather than copied, bitwise the same.
        let written = match &keys {
            Some(keys) if expand::expands_later(spec) => {
                let mut conn = self.read_pool().acquire().await?;
                if chunk::any_cached(&mut conn, 0, owner.id, keys).await? {
                    written
                } else {
                    0
                }
            }
            _ => written,
        };
        let mut tx = self.begin_write().await?;
        if quota.max_queued_points.is_some() || quota.max_running_jobs.is_some() {
            let current = owner_use(&mut tx, owner.id).await?;
            let requested = OwnerUse {
                points: spec.point_count() as u64,
                jobs: 1,
            };
            check_quota(quota, current, requested)?;
        }
        let id: i64 = sqlx::query_scalar(&format!(
            "INSERT INTO jobs (owner_id, name, spec_json, total, queued, created_at, updated_at, \
               priority, refine_quota) \
             VALUES (?, ?, ?, ?, ?, {NOW_SQL}, {NOW_SQL}, ?, ?) RETURNING id"
        ))
        .bind(owner.id)
        .bind(spec.name.as_deref())
        .bind(&json)
        .bind(total)
        .bind(total)
        .bind(spec.priority)
        // The limit later refinement rounds count against (crate::refine).
        .bind(quota.max_queued_points.map(to_i64))
        .fetch_one(&mut *tx)
        .await
        .map_err(|e| match &e {
            sqlx::Error::Database(d) if d.is_foreign_key_violation() => StoreError::NotFound,
            _ => StoreError::Database(e),
        })?;
        match (&keys, &chains) {
            (Some(_), _) if written == 0 => {
                sqlx::query("UPDATE jobs SET expanded = 0 WHERE id = ? AND total > 0")
                    .bind(id)
                    .execute(&mut *tx)
                    .await?;
            }
            (Some(keys), _) => {
                expand::write_slice(
                    &mut tx,
                    id,
                    owner.id,
                    (0, written as u64, total as u64),
                    keys,
                )
                .await?;
            }
            (None, chains) => {
                // Continuation points have no key: they neither take from the cache nor are
                // entries of it.
                sqlx::query(
                    "INSERT INTO points (job_id, idx) \
                     WITH RECURSIVE series(i) AS (SELECT 0 WHERE ?2 > 0 \
                         UNION ALL SELECT i + 1 FROM series WHERE i + 1 < ?2) \
                     SELECT ?1, i FROM series",
                )
                .bind(id)
                .bind(total)
                .execute(&mut *tx)
                .await?;
                if let Some(chains) = chains {
                    // json_each's key of an array element is its position: the point's index.
                    sqlx::query(
                        "UPDATE points AS p SET chain = json_extract(c.value, '$[0]'), \
                           chain_pos = json_extract(c.value, '$[1]') \
                         FROM json_each(?2) AS c WHERE p.job_id = ?1 AND p.idx = c.key",
                    )
                    .bind(id)
                    .bind(chains)
                    .execute(&mut *tx)
                    .await?;
                }
            }
        }
        // A refine job whose grid came whole from the cache starts with its first round.
        // (The spec is cached only once committed, so the test is on the one in hand.)
        if spec.refine().is_some() {
            self.refine_at_rest(&mut tx, id).await?;
        }
        let info = job_on(&mut tx, id).await?;
        tx.commit().await?;
        // Continuation points have no key: neither hits nor misses. The slices written later
        // count their own.
        if !chained {
            self.count_cache(info.cached, written as u64 - info.cached);
        }
        self.cache_spec(id, Arc::new(spec.clone()));
        if info.progress.queued > 0 {
            self.signal_work();
        }
        Ok(info)
    }

    /// The job with this id.
    pub async fn job(&self, id: i64) -> Result<JobInfo, StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_on(&mut conn, id).await
    }

    /// Newest first.
    pub async fn list_jobs(&self, filter: &JobFilter) -> Result<Vec<JobInfo>, StoreError> {
        let rows = sqlx::query(&format!(
            "{} WHERE (?1 IS NULL OR {STATE_SQL} = ?1) AND (?2 IS NULL OR u.name = ?2) \
             ORDER BY j.id DESC LIMIT ?3 OFFSET ?4",
            job_select()
        ))
        .bind(filter.state.map(|s| s.as_str()))
        .bind(filter.owner.as_deref())
        .bind(to_i64(filter.limit.unwrap_or(100)))
        .bind(to_i64(filter.offset.unwrap_or(0)))
        .fetch_all(self.read_pool())
        .await?;
        rows.iter().map(job_from_row).collect()
    }

    /// Applies a state change (docs/api.md: 409 when the job's state does not allow it).
    pub async fn change_job(&self, id: i64, action: JobAction) -> Result<JobInfo, StoreError> {
        self.change_job_within(id, action, &Quota::default()).await
    }

    /// [`Store::change_job`] within the owner's [`Quota`]: a resume is refused
    /// ([`StoreError::QuotaExceeded`], nothing changed) when the owner's use with the job's
    /// remaining points would be past a limit in force now. A paused job's points count against
    /// the limits already, so this refuses only a use that is past them anyway: limits lowered
    /// since the job was paused (a restart with a smaller `--max-queued-points`), or use left
    /// from before leased points were counted. Resuming such a job would let it run past the
    /// limit the others are held to; the owner cancels or deletes something first.
    pub async fn change_job_within(
        &self,
        id: i64,
        action: JobAction,
        quota: &Quota,
    ) -> Result<JobInfo, StoreError> {
        let mut tx = self.begin_write().await?;
        let info = job_on(&mut tx, id).await?;
        use JobState::*;
        if action == JobAction::Resume && info.state == Paused {
            let left = info.progress.queued + info.progress.running;
            if left > 0 {
                let all = owner_use(&mut tx, info.owner_id).await?;
                let job = OwnerUse {
                    points: left,
                    jobs: 1,
                };
                let others = OwnerUse {
                    points: all.points.saturating_sub(job.points),
                    jobs: all.jobs.saturating_sub(1),
                };
                check_quota(quota, others, job)?;
            }
        }
        let flag = match (action, info.state) {
            (JobAction::Pause, Queued | Running) => Some("paused"),
            (JobAction::Resume, Paused) => None,
            (JobAction::Cancel, Queued | Running | Paused) => Some("cancelled"),
            (action, state) => {
                return Err(StoreError::Conflict(format!(
                    "cannot {} a {} job",
                    match action {
                        JobAction::Pause => "pause",
                        JobAction::Resume => "resume",
                        JobAction::Cancel => "cancel",
                    },
                    state.as_str()
                )))
            }
        };
        sqlx::query(&format!(
            "UPDATE jobs SET flag = ?, updated_at = {NOW_SQL} WHERE id = ?"
        ))
        .bind(flag)
        .bind(id)
        .execute(&mut *tx)
        .await?;
        let info = job_on(&mut tx, id).await?;
        tx.commit().await?;
        self.signal_work();
        Ok(info)
    }

    /// Re-queues failed points (resetting attempts). 409 if none failed or the job is
    /// cancelled.
    pub async fn retry_failed(&self, id: i64) -> Result<JobInfo, StoreError> {
        self.retry_failed_within(id, &Quota::default()).await
    }

    /// [`Store::retry_failed`] within the owner's [`Quota`]: the points it queues again (the
    /// failed ones and the chain tails after them) and the job itself, if it was done, count
    /// as a submission would; past a limit it is refused ([`StoreError::QuotaExceeded`]) and
    /// the transaction rolled back, so nothing is re-queued.
    pub async fn retry_failed_within(&self, id: i64, quota: &Quota) -> Result<JobInfo, StoreError> {
        let mut tx = self.begin_write().await?;
        let info = job_on(&mut tx, id).await?;
        let before = owner_use(&mut tx, info.owner_id).await?;
        if info.state == JobState::Cancelled {
            return Err(StoreError::Conflict("cannot retry a cancelled job".into()));
        }
        if info.progress.failed == 0 {
            return Err(StoreError::Conflict("no failed point to retry".into()));
        }
        // A failed point broke its chain: the points after it started from the initial
        // conditions (crates/kernel's chain rule). Retried, it may succeed, and then they must
        // start from its end state instead, as in a run where it never failed: they go back to
        // the queue too, from the first failed position of each chain on.
        let tails: String = sqlx::query_scalar(
            "SELECT COALESCE(json_group_array(json_array(chain, first + 1)), '[]') FROM \
               (SELECT chain, MIN(chain_pos) AS first FROM points \
                WHERE job_id = ? AND state = 'failed' AND chain IS NOT NULL GROUP BY chain)",
        )
        .bind(id)
        .fetch_one(&mut *tx)
        .await?;
        crate::reclaim::requeue_chain_tails(&mut tx, id, &tails).await?;
        let n = sqlx::query(
            "UPDATE points SET state = 'queued', attempts = 0, error = NULL \
             WHERE job_id = ? AND state = 'failed'",
        )
        .bind(id)
        .execute(&mut *tx)
        .await?
        .rows_affected() as i64;
        ledger::record(&mut tx, id, Transition::Retry, n).await?;
        // Counted after the change, in its transaction: exactly what it queued (dropping the
        // transaction on a refusal rolls all of it back).
        let after = owner_use(&mut tx, info.owner_id).await?;
        let added = OwnerUse {
            points: after.points.saturating_sub(before.points),
            jobs: after.jobs.saturating_sub(before.jobs),
        };
        check_quota(quota, before, added)?;
        let info = job_on(&mut tx, id).await?;
        tx.commit().await?;
        self.signal_work();
        Ok(info)
    }

    /// The job's point counts by state, counted from the points themselves (slow for big
    /// jobs: for checks; [`JobInfo::progress`] is the fast, kept form of the same numbers).
    pub async fn recount(&self, job_id: i64) -> Result<Progress, StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        let rows =
            sqlx::query("SELECT state, COUNT(*) AS n FROM points WHERE job_id = ? GROUP BY state")
                .bind(job_id)
                .fetch_all(&mut *conn)
                .await?;
        let mut p = Progress::default();
        for row in rows {
            let n = count(&row, "n")?;
            match PointState::from_row(&row)? {
                PointState::Queued => p.queued = n,
                PointState::Running => p.running = n,
                PointState::Done => p.done = n,
                PointState::Failed => p.failed = n,
            }
        }
        // Points from `expanded` on are queued without a row yet (crate::expand).
        let unwritten: Option<i64> =
            sqlx::query_scalar("SELECT total - expanded FROM jobs WHERE id = ?")
                .bind(job_id)
                .fetch_one(&mut *conn)
                .await?;
        p.queued += unwritten.unwrap_or(0).max(0) as u64;
        // And the points leases hold as ranges have none yet either (crate::chunk).
        p.running += self.range_running(&mut conn, job_id).await?;
        p.total = p.queued + p.running + p.done + p.failed;
        Ok(p)
    }
}
