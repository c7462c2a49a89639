//! Points back to the queue: a lease released by its holder, leases expired or lost with
//! their worker (counted as an attempt: a point that crashes its workers fails after the retry
//! limit), points given back at shutdown (not counted), and a chain's tail sent back when the
//! state it was computed from is gone ([`requeue_chain_tails`]).

use sqlx::{Row, SqliteConnection};

use crate::chunk::{write_out, Param};
use crate::db::now_ms;
use crate::fence::lease_seq;
use crate::ledger::{self, Transition};
use crate::points::clear_result;
use crate::{Lease, Store, StoreError};

/// Ends leases matched by `condition` (SQL over `points` with one parameter `?2`), counting
/// them as attempts: back to the queue, or failed when the attempts are used up. A refine job
/// whose last points failed this way gets its next round ([`crate::refine`]).
async fn end_leases_counted(
    store: &Store,
    conn: &mut SqliteConnection,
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
    let q = sqlx::query(&sql).bind(i64::from(store.max_attempts));
    let q = match param {
        Param::Int(v) => q.bind(v),
        Param::Text(v) => q.bind(v),
    };
    let rows = q.fetch_all(&mut *conn).await?;
    let n = ledger::record_ended(conn, &rows).await?;
    let failed_jobs = rows
        .iter()
        .filter(|r| r.try_get::<String, _>("state").is_ok_and(|s| s == "failed"))
        .map(|r| r.try_get::<i64, _>("job_id"))
        .collect::<Result<Vec<_>, _>>()?;
    store.refine_jobs_at_rest(conn, failed_jobs).await?;
    Ok(n)
}

/// Back to the queue the points whose lease has expired at `now`, counted as an attempt;
/// the expired lease rows deleted.
pub(crate) async fn requeue_expired_on(
    store: &Store,
    conn: &mut SqliteConnection,
    now: i64,
) -> Result<u64, StoreError> {
    write_out(store, conn, "expires_at <= ?1", Param::Int(now)).await?;
    let n = end_leases_counted(
        store,
        conn,
        "lease_expires_at <= ?2",
        "lease expired",
        Param::Int(now),
    )
    .await?;
    // Their points are back in the queue (or failed): the lease rows name nothing any more.
    sqlx::query("DELETE FROM leases WHERE expires_at <= ?")
        .bind(now)
        .execute(&mut *conn)
        .await?;
    Ok(n)
}

/// Back to the queue with the attempt given back (the point did nothing wrong: released,
/// given back at shutdown, or its holder rejected), as SQL assignments over `points`.
pub(crate) const GIVE_BACK: &str =
    "state = 'queued', lease_token = NULL, lease_expires_at = NULL, \
     attempts = MAX(attempts - 1, 0)";

/// SQL: whether a point of `points` is at or after a chain position named in the parameter
/// `param`, a JSON array of [chain, position] pairs ([`Store::reject_reporter`]'s chain tails).
fn in_tail(param: &str) -> String {
    format!(
        "chain IS NOT NULL AND EXISTS (SELECT 1 FROM json_each({param}) AS t \
         WHERE json_extract(t.value, '$[0]') = points.chain \
           AND points.chain_pos >= json_extract(t.value, '$[1]'))"
    )
}

/// Sends every point of `points` at or after the chain positions `tails` (JSON [[chain,
/// position], ...], see [`in_tail`]) back to the queue, as if never computed: they were, or
/// are being, computed from a state the chain no longer has (a rejected result, a failed point
/// retried). Done ones lose their result (Reject); running ones go back with the attempt given
/// back, their holder having done nothing wrong (its report is then fenced out); failed ones
/// get their attempts back, as a retry gives them, since they may have failed of their start.
/// Returns how many points moved.
pub(crate) async fn requeue_chain_tails(
    conn: &mut SqliteConnection,
    job_id: i64,
    tails: &str,
) -> Result<u64, StoreError> {
    let done = sqlx::query(&format!(
        "UPDATE points SET {GIVE_BACK}, error = NULL, {}, result_seq = NULL, \
           completed_by = NULL, end_state = NULL, trust = NULL, reporter_id = NULL, \
           reporter = NULL \
         WHERE job_id = ?1 AND state = 'done' AND {}",
        clear_result(),
        in_tail("?2")
    ))
    .bind(job_id)
    .bind(tails)
    .execute(&mut *conn)
    .await?
    .rows_affected() as i64;
    ledger::record(conn, job_id, Transition::Reject, done).await?;
    let rows = sqlx::query(&format!(
        "UPDATE points SET {GIVE_BACK} \
         WHERE job_id = ?1 AND state = 'running' AND {} RETURNING job_id, state",
        in_tail("?2")
    ))
    .bind(job_id)
    .bind(tails)
    .fetch_all(&mut *conn)
    .await?;
    let running = ledger::record_ended(conn, &rows).await?;
    let failed = sqlx::query(&format!(
        "UPDATE points SET state = 'queued', attempts = 0, error = NULL, trust = NULL, \
           reporter_id = NULL, reporter = NULL \
         WHERE job_id = ?1 AND state = 'failed' AND {}",
        in_tail("?2")
    ))
    .bind(job_id)
    .bind(tails)
    .execute(&mut *conn)
    .await?
    .rows_affected() as i64;
    ledger::record(conn, job_id, Transition::Retry, failed).await?;
    Ok(done as u64 + running + failed as u64)
}

/// A LIKE pattern (with `ESCAPE '\\'`) matching the names that start with `prefix`: the
/// prefix's own % and _ escaped.
fn like_prefix(prefix: &str) -> String {
    prefix
        .chars()
        .flat_map(|c| match c {
            '%' | '_' | '\\' => vec!['\\', c],
            c => vec![c],
        })
        .chain(std::iter::once('%'))
        .collect()
}

impl Store {
    /// Returns a lease's unfinished points to the queue (no attempt counted).
    pub async fn release(&self, lease: &Lease) -> Result<(), StoreError> {
        let mut tx = self.begin_write().await?;
        let Some(seq) = lease_seq(&mut tx, &lease.token).await? else {
            return Ok(());
        };
        write_out(self, &mut tx, "seq = ?1", Param::Int(seq)).await?;
        let n = sqlx::query(&format!(
            "UPDATE points SET {GIVE_BACK} \
             WHERE job_id = ? AND lease_token = ? AND state = 'running'"
        ))
        .bind(lease.job_id)
        .bind(seq)
        .execute(&mut *tx)
        .await?
        .rows_affected() as i64;
        // A released lease has ended: its token names nothing from now on.
        sqlx::query("DELETE FROM leases WHERE seq = ?")
            .bind(seq)
            .execute(&mut *tx)
            .await?;
        ledger::record(&mut tx, lease.job_id, Transition::Requeue, n).await?;
        tx.commit().await?;
        self.signal_work();
        Ok(())
    }

    /// Returns every expired lease's points to the queue; returns how many points. The lease
    /// counted as an attempt: a point whose attempts are used up is failed instead ("lease
    /// expired on attempt N"). [`Store::lease`] does this itself first.
    pub async fn requeue_expired(&self) -> Result<u64, StoreError> {
        let mut tx = self.begin_write().await?;
        let n = requeue_expired_on(self, &mut tx, now_ms()).await?;
        tx.commit().await?;
        if n > 0 {
            self.signal_work();
        }
        Ok(n)
    }

    /// Returns to the queue every point leased by a worker whose name starts with `prefix`,
    /// giving its attempt back as [`Store::release`] does: a graceful shutdown that outlasted
    /// its grace period interrupted the computation, the point did nothing wrong. Returns how
    /// many points.
    pub async fn give_back_workers(&self, prefix: &str) -> Result<u64, StoreError> {
        let mut tx = self.begin_write().await?;
        let by_worker = "worker LIKE ?1 ESCAPE '\\'";
        write_out(self, &mut tx, by_worker, Param::Text(like_prefix(prefix))).await?;
        let rows = sqlx::query(&format!(
            "UPDATE points SET {GIVE_BACK} \
             WHERE state = 'running' AND worker LIKE ? ESCAPE '\\' RETURNING job_id, state"
        ))
        .bind(like_prefix(prefix))
        .fetch_all(&mut *tx)
        .await?;
        let n = ledger::record_ended(&mut tx, &rows).await?;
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
        let pattern = like_prefix(prefix);
        let mut tx = self.begin_write().await?;
        let by_worker = "worker LIKE ?1 ESCAPE '\\'";
        write_out(self, &mut tx, by_worker, Param::Text(pattern.clone())).await?;
        let n = end_leases_counted(
            self,
            &mut tx,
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
}
