//! The queue: leasing, renewing, completing and releasing points.
//!
//! A point is claimed by setting its `lease_token` to a fresh value of the lease sequence;
//! everything a lease holder does later (renew, complete, release) names that token in its
//! `WHERE`, so once a lease has expired and the point has been leased again, the old holder's
//! writes match no row. Attempts are counted when a point is leased; an error report or an
//! expiry with attempts used up marks the point failed, so a point that crashes its workers
//! cannot circulate forever.

use std::collections::HashMap;
use std::sync::Arc;

use sqlx::{Row, SqliteConnection};

use crate::codec::{ResultColumns, StoredF64};
use crate::db::{now_ms, parse_spec};
use crate::jobs::{bump, Delta};
use crate::{Lease, PointOutcome, Store, StoreError};

/// Applies the end of a lease to the points that `RETURNING job_id, state` reported: each was
/// running and is now queued or failed.
async fn apply_ended(
    conn: &mut SqliteConnection,
    rows: Vec<sqlx::sqlite::SqliteRow>,
) -> Result<u64, StoreError> {
    let mut by_job: HashMap<i64, Delta> = HashMap::new();
    let n = rows.len() as u64;
    for row in rows {
        let job: i64 = row.try_get("job_id")?;
        let state: String = row.try_get("state")?;
        let d = by_job.entry(job).or_default();
        d.running -= 1;
        if state == "failed" {
            d.failed += 1;
        } else {
            d.queued += 1;
        }
    }
    for (job, d) in by_job {
        bump(conn, job, d).await?;
    }
    Ok(n)
}

/// The one parameter (`?2`) of an [`end_leases_counted`] condition.
enum Param {
    Int(i64),
    Text(String),
}

/// Ends leases matched by `condition` (SQL over `points` with one parameter `?2`), counting
/// them as attempts: back to the queue, or failed when the attempts are used up.
async fn end_leases_counted(
    conn: &mut SqliteConnection,
    max_attempts: u32,
    condition: &str,
    reason: &str,
    param: Param,
) -> Result<u64, StoreError> {
    let sql = format!(
        "UPDATE points SET \
           state = CASE WHEN attempts >= ?1 THEN 'failed' ELSE 'queued' END, \
           error = CASE WHEN attempts >= ?1 \
             THEN '{reason} on attempt ' || attempts || ' (worker ' || COALESCE(worker, '?') || ')' \
             ELSE error END, \
           lease_token = NULL, lease_expires_at = NULL \
         WHERE state = 'running' AND {condition} RETURNING job_id, state"
    );
    let q = sqlx::query(&sql).bind(i64::from(max_attempts));
    let q = match param {
        Param::Int(v) => q.bind(v),
        Param::Text(v) => q.bind(v),
    };
    let rows = q.fetch_all(&mut *conn).await?;
    apply_ended(conn, rows).await
}

async fn requeue_expired_on(
    conn: &mut SqliteConnection,
    max_attempts: u32,
    now: i64,
) -> Result<u64, StoreError> {
    end_leases_counted(
        conn,
        max_attempts,
        "lease_expires_at <= ?2",
        "lease expired",
        Param::Int(now),
    )
    .await
}

fn index_i64(i: u64) -> Option<i64> {
    i64::try_from(i).ok()
}

impl Store {
    /// Leases up to `max` queued points of one job, chosen round robin between users with
    /// queued work (oldest job first within a user), for `lease_seconds`. None: no work.
    ///
    /// In one write transaction: expired leases go back to the queue, the user whose last
    /// lease is oldest (among users with queued points in a job that is neither paused nor
    /// cancelled) is picked, then that user's oldest such job, and its lowest queued indices
    /// are claimed with a new fencing token.
    pub async fn lease(
        &self,
        worker: &str,
        max: usize,
        lease_seconds: u64,
    ) -> Result<Option<Lease>, StoreError> {
        if max == 0 {
            return Ok(None);
        }
        let now = now_ms();
        let expires = now
            .saturating_add(i64::try_from(lease_seconds.saturating_mul(1000)).unwrap_or(i64::MAX));
        // Idle workers ask several times a second: answer "no work" from a read when there is
        // none (no runnable job with queued points, no expired lease), so that they do not take
        // the one write lock from the workers that are reporting results.
        let maybe_work: bool = sqlx::query_scalar(
            "SELECT EXISTS (SELECT 1 FROM jobs WHERE flag IS NULL AND queued > 0)                  OR EXISTS (SELECT 1 FROM points WHERE state = 'running' AND lease_expires_at < ?)",
        )
        .bind(now)
        .fetch_one(self.read_pool())
        .await?;
        if !maybe_work {
            return Ok(None);
        }
        let mut tx = self.begin_write().await?;
        requeue_expired_on(&mut tx, self.max_attempts, now).await?;
        let pick = sqlx::query(
            "SELECT j.id, j.owner_id FROM jobs j JOIN users u ON u.id = j.owner_id \
             WHERE j.flag IS NULL AND j.queued > 0 \
             ORDER BY u.last_lease_seq, u.id, j.id LIMIT 1",
        )
        .fetch_optional(&mut *tx)
        .await?;
        let Some(pick) = pick else {
            tx.commit().await?;
            return Ok(None);
        };
        let job_id: i64 = pick.try_get("id")?;
        let owner_id: i64 = pick.try_get("owner_id")?;
        // The spec before claiming: a spec that cannot be read leases nothing.
        let spec = match self.cached_spec(job_id) {
            Some(spec) => spec,
            None => {
                let json: String = sqlx::query_scalar("SELECT spec_json FROM jobs WHERE id = ?")
                    .bind(job_id)
                    .fetch_one(&mut *tx)
                    .await?;
                let spec = Arc::new(parse_spec(&json)?);
                self.cache_spec(job_id, spec.clone());
                spec
            }
        };
        let token: i64 = sqlx::query_scalar(
            "UPDATE lease_seq SET value = value + 1 WHERE id = 1 RETURNING value",
        )
        .fetch_one(&mut *tx)
        .await?;
        let claimed: Vec<i64> = sqlx::query_scalar(
            "UPDATE points SET state = 'running', lease_token = ?1, lease_expires_at = ?2, \
               worker = ?3, attempts = attempts + 1 \
             WHERE job_id = ?4 AND idx IN (SELECT idx FROM points \
               WHERE job_id = ?4 AND state = 'queued' ORDER BY idx LIMIT ?5) \
             RETURNING idx",
        )
        .bind(token)
        .bind(expires)
        .bind(worker)
        .bind(job_id)
        .bind(i64::try_from(max).unwrap_or(i64::MAX))
        .fetch_all(&mut *tx)
        .await?;
        let n = claimed.len() as i64;
        bump(
            &mut tx,
            job_id,
            Delta {
                queued: -n,
                running: n,
                ..Delta::default()
            },
        )
        .await?;
        sqlx::query("UPDATE jobs SET last_leased_at = ? WHERE id = ?")
            .bind(token)
            .bind(job_id)
            .execute(&mut *tx)
            .await?;
        sqlx::query("UPDATE users SET last_lease_seq = ? WHERE id = ?")
            .bind(token)
            .bind(owner_id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        if claimed.is_empty() {
            // The counter said queued but no row was: the counters are off. Report no work
            // rather than an empty lease.
            tracing::warn!(
                job_id,
                "job counter says queued but no queued point was found"
            );
            return Ok(None);
        }
        let mut indices: Vec<u64> = claimed.into_iter().map(|i| i as u64).collect();
        indices.sort_unstable();
        Ok(Some(Lease {
            token,
            job_id,
            spec,
            indices,
            worker: worker.to_owned(),
        }))
    }

    /// Extends a lease; false if the token no longer holds (expired and re-leased, or every
    /// point of it already reported).
    pub async fn renew(&self, lease: &Lease, lease_seconds: u64) -> Result<bool, StoreError> {
        let expires = now_ms()
            .saturating_add(i64::try_from(lease_seconds.saturating_mul(1000)).unwrap_or(i64::MAX));
        let mut tx = self.begin_write().await?;
        let n = sqlx::query(
            "UPDATE points SET lease_expires_at = ? \
             WHERE job_id = ? AND lease_token = ? AND state = 'running'",
        )
        .bind(expires)
        .bind(lease.job_id)
        .bind(lease.token)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        tx.commit().await?;
        Ok(n > 0)
    }

    /// Stores outcomes of leased points in one write transaction, fenced by the token; points
    /// whose lease no longer holds are skipped. Returns how many were stored (a
    /// [`PointOutcome::Error`] counts: it is recorded, and the point queued again or failed).
    pub async fn complete(
        &self,
        lease: &Lease,
        outcomes: &[(u64, PointOutcome)],
    ) -> Result<usize, StoreError> {
        let mut tx = self.begin_write().await?;
        let mut d = Delta::default();
        let mut stored = 0usize;
        // Each stored result takes the next value of the job's completion counter (0004), in
        // this transaction, so that the order of seqs is the order results became readable.
        let mut seq: i64 = sqlx::query_scalar("SELECT result_seq FROM jobs WHERE id = ?")
            .bind(lease.job_id)
            .fetch_optional(&mut *tx)
            .await?
            .unwrap_or(0);
        let first_seq = seq;
        for (index, outcome) in outcomes {
            let Some(idx) = index_i64(*index) else {
                continue;
            };
            match outcome {
                PointOutcome::Computed(result, elapsed) => {
                    let c = ResultColumns::from_result(result, *elapsed);
                    let n = sqlx::query(
                        "UPDATE points SET state = 'done', lease_token = NULL, \
                           lease_expires_at = NULL, error = NULL, status = ?, \
                           diverged_period = ?, regime_kind = ?, regime_period = ?, \
                           best_period = ?, best_residual = ?, stretching = ?, regime_lle = ?, \
                           lle = ?, max_r = ?, rub_fraction = ?, compute_ns = ?, \
                           poincare_rows = ?, poincare = ?, result_seq = ? \
                         WHERE job_id = ? AND idx = ? AND state = 'running' AND lease_token = ?",
                    )
                    .bind(c.status)
                    .bind(c.diverged_period)
                    .bind(c.regime_kind)
                    .bind(c.regime_period)
                    .bind(c.best_period)
                    .bind(c.best_residual.map(StoredF64))
                    .bind(c.stretching.map(StoredF64))
                    .bind(c.regime_lle.map(StoredF64))
                    .bind(c.lle.map(StoredF64))
                    .bind(StoredF64(c.max_r))
                    .bind(StoredF64(c.rub_fraction))
                    .bind(c.compute_ns)
                    .bind(c.poincare_rows)
                    .bind(c.poincare)
                    .bind(seq + 1)
                    .bind(lease.job_id)
                    .bind(idx)
                    .bind(lease.token)
                    .execute(&mut *tx)
                    .await?
                    .rows_affected();
                    if n > 0 {
                        stored += 1;
                        seq += 1;
                        d.running -= 1;
                        d.done += 1;
                    }
                }
                PointOutcome::Error(message) => {
                    let state: Option<String> = sqlx::query_scalar(
                        "UPDATE points SET \
                           state = CASE WHEN attempts >= ? THEN 'failed' ELSE 'queued' END, \
                           error = ?, lease_token = NULL, lease_expires_at = NULL \
                         WHERE job_id = ? AND idx = ? AND state = 'running' AND lease_token = ? \
                         RETURNING state",
                    )
                    .bind(i64::from(self.max_attempts))
                    .bind(message)
                    .bind(lease.job_id)
                    .bind(idx)
                    .bind(lease.token)
                    .fetch_optional(&mut *tx)
                    .await?;
                    if let Some(state) = state {
                        stored += 1;
                        d.running -= 1;
                        if state == "failed" {
                            d.failed += 1;
                        } else {
                            d.queued += 1;
                        }
                    }
                }
            }
        }
        bump(&mut tx, lease.job_id, d).await?;
        if seq != first_seq {
            sqlx::query("UPDATE jobs SET result_seq = ? WHERE id = ?")
                .bind(seq)
                .bind(lease.job_id)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(stored)
    }

    /// Returns a lease's unfinished points to the queue (no attempt counted).
    pub async fn release(&self, lease: &Lease) -> Result<(), StoreError> {
        let mut tx = self.begin_write().await?;
        let n = sqlx::query(
            "UPDATE points SET state = 'queued', lease_token = NULL, lease_expires_at = NULL, \
               attempts = MAX(attempts - 1, 0) \
             WHERE job_id = ? AND lease_token = ? AND state = 'running'",
        )
        .bind(lease.job_id)
        .bind(lease.token)
        .execute(&mut *tx)
        .await?
        .rows_affected() as i64;
        bump(
            &mut tx,
            lease.job_id,
            Delta {
                queued: n,
                running: -n,
                ..Delta::default()
            },
        )
        .await?;
        tx.commit().await?;
        self.signal_work();
        Ok(())
    }

    /// Returns every expired lease's points to the queue; returns how many points. The lease
    /// counted as an attempt: a point whose attempts are used up is failed instead ("lease
    /// expired on attempt N"). [`Store::lease`] does this itself first.
    pub async fn requeue_expired(&self) -> Result<u64, StoreError> {
        let mut tx = self.begin_write().await?;
        let n = requeue_expired_on(&mut tx, self.max_attempts, now_ms()).await?;
        tx.commit().await?;
        if n > 0 {
            self.signal_work();
        }
        Ok(n)
    }

    /// Returns to the queue every point leased by a worker whose name starts with `prefix`
    /// (the server's in-process workers after a crash), without waiting for expiry. As with
    /// an expiry, the lease counted as an attempt (a point that crashes the server fails after
    /// the retry limit instead of crashing it forever).
    pub async fn release_workers(&self, prefix: &str) -> Result<u64, StoreError> {
        // LIKE with the prefix's own % and _ escaped.
        let pattern: String = prefix
            .chars()
            .flat_map(|c| match c {
                '%' | '_' | '\\' => vec!['\\', c],
                c => vec![c],
            })
            .chain(std::iter::once('%'))
            .collect();
        let mut tx = self.begin_write().await?;
        let n = end_leases_counted(
            &mut tx,
            self.max_attempts,
            "worker LIKE ?2 ESCAPE '\\'",
            "worker lost",
            Param::Text(pattern),
        )
        .await?;
        tx.commit().await?;
        if n > 0 {
            self.signal_work();
        }
        Ok(n)
    }

    /// The points currently leased, as (job id, index, worker, token), for diagnosis.
    pub async fn running_points(&self) -> Result<Vec<(i64, u64, String, i64)>, StoreError> {
        let rows = sqlx::query(
            "SELECT job_id, idx, COALESCE(worker, '') AS worker, lease_token FROM points \
             WHERE state = 'running' ORDER BY job_id, idx",
        )
        .fetch_all(self.read_pool())
        .await?;
        rows.iter()
            .map(|r| {
                Ok((
                    r.try_get("job_id")?,
                    r.try_get::<i64, _>("idx")? as u64,
                    r.try_get("worker")?,
                    r.try_get("lease_token")?,
                ))
            })
            .collect()
    }
}
