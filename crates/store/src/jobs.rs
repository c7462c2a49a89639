//! Jobs: creation, reading, state changes, results.

use std::sync::Arc;

use futures_util::Stream;
use rotorsweep_spec::JobSpec;
use sqlx::sqlite::SqliteRow;
use sqlx::{Row, SqliteConnection};

use crate::cache::{cache_key, CACHE_KEY_LEN};
use crate::db::NOW_SQL;
use crate::ledger::{self, Transition};
use crate::points::{point_columns, point_from_row, set_result_from, PointState};
use crate::{
    JobAction, JobFilter, JobInfo, JobState, Progress, QueueMetrics, Quota, QuotaExceeded,
    QuotaKind, Store, StoreError, StoredPoint, User, STREAM_PAGE,
};

/// The derived job state, in SQL over a `jobs` row aliased `j`: the paused / cancelled flag
/// wins; else done when nothing is queued or running; running when any point has started.
pub(crate) const STATE_SQL: &str = "(CASE WHEN j.flag IS NOT NULL THEN j.flag \
     WHEN j.queued + j.running = 0 THEN 'done' \
     WHEN j.done + j.failed + j.running > 0 THEN 'running' ELSE 'queued' END)";

/// The points an owner has queued or running (leased) over its jobs that can still run (not
/// cancelled), in SQL over `jobs` rows aliased `j`: what the queued-points quota limits. Leased
/// points count: a lease that is released or expires puts them back in the queue, so leaving
/// them out would let lease, submit, release pass the limit (issue 18).
pub(crate) const OWNER_QUEUED_SQL: &str =
    "COALESCE(SUM(CASE WHEN j.flag IS NULL OR j.flag = 'paused' \
     THEN j.queued + j.running ELSE 0 END), 0)";

/// An owner's use of the [`Quota`]: points queued or running over its jobs that can still run,
/// and its jobs not done or cancelled.
#[derive(Clone, Copy, Debug)]
struct OwnerUse {
    points: u64,
    jobs: u64,
}

/// The owner's use, read on `conn` (the writer, inside the transaction that changes it).
async fn owner_use(conn: &mut SqliteConnection, owner_id: i64) -> Result<OwnerUse, StoreError> {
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
fn check_quota(quota: &Quota, current: OwnerUse, requested: OwnerUse) -> Result<(), StoreError> {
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

fn job_select() -> String {
    format!(
        "SELECT j.id, j.name, u.name AS owner, j.owner_id, {STATE_SQL} AS state, j.total, j.done, \
         j.failed, j.running, j.queued, j.cached, j.created_at, j.updated_at, j.result_seq, \
         j.refine_cut \
         FROM jobs j JOIN users u ON u.id = j.owner_id"
    )
}

fn count(row: &SqliteRow, col: &str) -> Result<u64, StoreError> {
    let v: i64 = row.try_get(col)?;
    u64::try_from(v).map_err(|_| StoreError::Corrupt(format!("negative {col} counter: {v}")))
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

/// The statement that copies, into every point of job ?1 whose key equals a done point's,
/// that point's result and where it came from. The origin is a computed point when there is one (the oldest job's),
/// so that `source` names the job that computed it; the key's partial index makes each lookup
/// one probe. A cached point's completion number is its index + 1 (unique in the job; the
/// points computed later number on from the job's counter, set above them).
///
/// Only trusted results are shared (crate::trust): the server's own and verified ones with
/// everyone, a result the owner's own worker reported only with the same owner (`?2`), pool
/// results never. A copy keeps its origin's provenance (worker, reporter, trust, holder), so
/// that a catch of its reporter finds the copy too.
fn cache_fill_sql() -> String {
    format!(
        "UPDATE points AS p SET state = 'done', {}, \
         source_job = COALESCE(o.source_job, o.job_id), source_idx = COALESCE(o.source_idx, o.idx), \
         worker = o.worker, completed_by = o.completed_by, reporter_id = o.reporter_id, \
         reporter = o.reporter, trust = o.trust, \
         result_seq = p.idx + 1 \
         FROM points AS o \
         WHERE p.job_id = ?1 AND o.rowid = (SELECT c.rowid FROM points AS c \
             WHERE c.cache_key = p.cache_key AND c.state = 'done' AND c.job_id <> ?1 \
               AND (c.trust IN ('local', 'verified') \
                 OR (c.trust = 'owner' AND c.reporter_id = ?2)) \
             ORDER BY c.source_job IS NOT NULL, c.job_id, c.idx LIMIT 1)",
        set_result_from("o")
    )
}

fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

async fn job_exists(conn: &mut SqliteConnection, id: i64) -> Result<(), StoreError> {
    let found: Option<i64> = sqlx::query_scalar("SELECT id FROM jobs WHERE id = ?")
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
                let mut keys = Vec::with_capacity(spec.point_count() * CACHE_KEY_LEN);
                for i in 0..spec.point_count() {
                    keys.extend_from_slice(&cache_key(&spec.point(i)));
                }
                (Some(keys), None)
            })
            .await
            .map_err(|e| StoreError::Corrupt(format!("hashing the points' keys: {e}")))?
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
        // The points are generated inside SQLite (a recursive series), each key cut from one
        // blob of them all: one statement and one bound value whatever the job's size.
        sqlx::query(
            "INSERT INTO points (job_id, idx, cache_key) \
             WITH RECURSIVE series(i) AS (SELECT 0 WHERE ?2 > 0 \
                 UNION ALL SELECT i + 1 FROM series WHERE i + 1 < ?2) \
             SELECT ?1, i, substr(?3, i * ?4 + 1, ?4) FROM series",
        )
        .bind(id)
        .bind(total)
        .bind(keys.as_deref())
        .bind(CACHE_KEY_LEN as i64)
        .execute(&mut *tx)
        .await?;
        if let Some(chains) = &chains {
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
        let hits = sqlx::query(&cache_fill_sql())
            .bind(id)
            .bind(owner.id)
            .execute(&mut *tx)
            .await?
            .rows_affected() as i64;
        ledger::record_cached_at_creation(&mut tx, id, hits).await?;
        // A refine job whose grid came whole from the cache starts with its first round.
        // (The spec is cached only once committed, so the test is on the one in hand.)
        if spec.refine().is_some() {
            self.refine_at_rest(&mut tx, id).await?;
        }
        let info = job_on(&mut tx, id).await?;
        tx.commit().await?;
        self.count_cache(info.cached, info.progress.total - info.cached);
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
        crate::queue::requeue_chain_tails(&mut tx, id, &tails).await?;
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

    /// Deletes a job and its points. Leases on its points stop holding.
    pub async fn delete_job(&self, id: i64) -> Result<(), StoreError> {
        let mut tx = self.begin_write().await?;
        let n = sqlx::query("DELETE FROM jobs WHERE id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?
            .rows_affected();
        tx.commit().await?;
        self.forget_spec(id);
        if n == 0 {
            Err(StoreError::NotFound)
        } else {
            Ok(())
        }
    }

    /// Finished points (result or failed) with index >= offset, in index order, at most
    /// `limit`; and the offset to ask for next (None when no finished point is beyond).
    pub async fn points(
        &self,
        job_id: i64,
        offset: u64,
        limit: u64,
    ) -> Result<(Vec<StoredPoint>, Option<u64>), StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        // One more than asked: whether a finished point lies beyond the page.
        let rows = sqlx::query(&format!(
            "SELECT {columns} FROM points \
             WHERE job_id = ? AND idx >= ? AND state IN ('done', 'failed') ORDER BY idx LIMIT ?",
            columns = point_columns()
        ))
        .bind(job_id)
        .bind(to_i64(offset))
        .bind(to_i64(limit.saturating_add(1)))
        .fetch_all(&mut *conn)
        .await?;
        let more = rows.len() as u64 > limit;
        let mut points = rows
            .iter()
            .take(limit as usize)
            .map(point_from_row)
            .collect::<Result<Vec<_>, _>>()?;
        points.shrink_to_fit();
        let next = match (more, points.last()) {
            (false, _) => None,
            (true, Some(last)) => Some(last.index + 1),
            (true, None) => Some(offset),
        };
        Ok((points, next))
    }

    /// Points with a result stored after completion number `after` (0: from the first), in
    /// completion order, at most `limit`, each with its completion number; and whether more
    /// follow. Failed points have no completion number and are not listed.
    pub async fn results_since(
        &self,
        job_id: i64,
        after: u64,
        limit: u64,
    ) -> Result<(Vec<(u64, StoredPoint)>, bool), StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        let rows = sqlx::query(&format!(
            "SELECT result_seq, {columns} FROM points \
             WHERE job_id = ? AND result_seq > ? ORDER BY result_seq LIMIT ?",
            columns = point_columns()
        ))
        .bind(job_id)
        .bind(to_i64(after))
        .bind(to_i64(limit.saturating_add(1)))
        .fetch_all(&mut *conn)
        .await?;
        let more = rows.len() as u64 > limit;
        let points = rows
            .iter()
            .take(limit as usize)
            .map(|row| Ok((count(row, "result_seq")?, point_from_row(row)?)))
            .collect::<Result<Vec<_>, StoreError>>()?;
        Ok((points, more))
    }

    /// One point, if it has finished (NotFound if the job does not exist).
    pub async fn point(&self, job_id: i64, index: u64) -> Result<Option<StoredPoint>, StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        let Ok(idx) = i64::try_from(index) else {
            return Ok(None);
        };
        let row = sqlx::query(&format!(
            "SELECT {columns} FROM points \
             WHERE job_id = ? AND idx = ? AND state IN ('done', 'failed')",
            columns = point_columns()
        ))
        .bind(job_id)
        .bind(idx)
        .fetch_optional(&mut *conn)
        .await?;
        row.as_ref().map(point_from_row).transpose()
    }

    /// Every finished point of the job in index order, read in pages of [`STREAM_PAGE`] (one
    /// short read transaction each), so memory stays flat whatever the job's size. A job that
    /// does not exist yields one `Err(NotFound)`; an error ends the stream.
    pub fn stream_points(
        &self,
        job_id: i64,
    ) -> impl Stream<Item = Result<StoredPoint, StoreError>> + Send + 'static {
        use futures_util::stream::{self, StreamExt};
        let store = self.clone();
        stream::unfold(Some(0u64), move |next| {
            let store = store.clone();
            async move {
                let offset = next?;
                let (items, next): (Vec<Result<StoredPoint, StoreError>>, Option<u64>) =
                    match store.points(job_id, offset, STREAM_PAGE).await {
                        Ok((points, next)) => (points.into_iter().map(Ok).collect(), next),
                        Err(e) => (vec![Err(e)], None),
                    };
                Some((stream::iter(items), next))
            }
        })
        .flatten()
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
        p.total = p.queued + p.running + p.done + p.failed;
        Ok(p)
    }

    /// Attempts so far of one point (None if the job has no such point).
    pub async fn point_attempts(&self, job_id: i64, index: u64) -> Result<Option<u32>, StoreError> {
        let v: Option<i64> =
            sqlx::query_scalar("SELECT attempts FROM points WHERE job_id = ? AND idx = ?")
                .bind(job_id)
                .bind(to_i64(index))
                .fetch_optional(self.read_pool())
                .await?;
        Ok(v.map(|v| u32::try_from(v).unwrap_or(u32::MAX)))
    }

    /// A point's queue state and the continuation state it ended in (`end_state`: the bytes a
    /// done, not diverged chain point stored; None for every other point), or None if the job
    /// has no such point. What the on-demand detail of the next point of its chain starts from.
    pub async fn point_end_state(
        &self,
        job_id: i64,
        index: u64,
    ) -> Result<Option<(PointState, Option<Vec<u8>>)>, StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        job_exists(&mut conn, job_id).await?;
        let row = sqlx::query("SELECT state, end_state FROM points WHERE job_id = ? AND idx = ?")
            .bind(job_id)
            .bind(to_i64(index))
            .fetch_optional(&mut *conn)
            .await?;
        row.map(|row| Ok((PointState::from_row(&row)?, row.try_get("end_state")?)))
            .transpose()
    }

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
