//! Deleting a job without holding the writer for it (migration 0015).
//!
//! [`Store::delete_job`] only marks the job deleted (a row in `deletions`), drops it from the
//! queue and ends its leases, in one short transaction: from its commit on the job is gone for
//! every reader and every lease. [`Store::purge_next`] then deletes the job's points (and the
//! records no other job's point names) [`PURGE_SLICE`] indices a transaction, and the job's row
//! last. The server calls it between any other writes, as it writes the point rows of large
//! jobs, so a deleted job of a million results no longer keeps everyone's reports waiting for
//! the 25 s its cascade took; a deletion cut short by a crash resumes when the server next runs.

use crate::db::{to_i64, NOW_SQL};
use crate::{Store, StoreError};

/// Point indices a purge transaction covers. A stored point costs SQLite 40-75 us to delete on
/// a database of a million results (its row and four or five index entries, one of them the
/// random cache key; `delete_job_time`): 512 hold the writer for about 20-40 ms, short against
/// a lease's or a report's own time, and a job of 250,000 results is gone in well under a minute.
pub const PURGE_SLICE: u64 = 512;

/// What one call of [`Store::purge_next`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Purged {
    /// Point rows deleted.
    pub points: u64,
    /// Records deleted (no other job's point named them).
    pub records: u64,
    /// Jobs whose last rows went, their job row with them.
    pub jobs: u64,
}

impl Purged {
    /// Whether the call found nothing to delete.
    pub fn is_idle(&self) -> bool {
        *self == Purged::default()
    }
}

/// Runs a purge statement over the indices `from..to` of `job_id` (`?1`, `?2`, `?3`); the rows
/// it deleted.
async fn delete_in_slice(
    conn: &mut sqlx::SqliteConnection,
    sql: &str,
    (job_id, from, to): (i64, i64, i64),
) -> Result<u64, StoreError> {
    Ok(sqlx::query(sql)
        .bind(job_id)
        .bind(from)
        .bind(to)
        .execute(conn)
        .await?
        .rows_affected())
}

impl Store {
    /// Deletes a job: at once for readers, leases and reports (it answers not found, its leases
    /// stop holding), and its stored points and records afterwards, a slice at a time
    /// ([`Store::purge_next`]). Errors: [`StoreError::NotFound`] for a job that does not exist
    /// or is being deleted already.
    pub async fn delete_job(&self, id: i64) -> Result<(), StoreError> {
        let mut tx = self.begin_write().await?;
        let marked = sqlx::query(&format!(
            "INSERT INTO deletions (job_id, requested_at) \
             SELECT id, {NOW_SQL} FROM jobs WHERE id = ?1 \
               AND NOT EXISTS (SELECT 1 FROM deletions WHERE job_id = ?1)"
        ))
        .bind(id)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        if marked == 0 {
            return Err(StoreError::NotFound);
        }
        // Out of the queue and of the owner's use at once: no lease takes its points (flag), a
        // lease held on it stops holding (its row gone, its reports fenced off), and the
        // owner's queued points and open jobs no longer count it (the quota reads the counters).
        sqlx::query(
            "UPDATE jobs SET flag = 'cancelled', queued = 0, running = 0, expanded = NULL \
             WHERE id = ?",
        )
        .bind(id)
        .execute(&mut *tx)
        .await?;
        sqlx::query("DELETE FROM leases WHERE job_id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        self.forget_spec(id);
        // The server's expander loop purges; wake it.
        self.signal_work();
        Ok(())
    }

    /// Deletes the next slice of a deleted job: its next [`PURGE_SLICE`] indices' point rows
    /// and the records only they named, or, when it has no point left, its remaining records and
    /// its row. One write transaction; [`Purged::is_idle`] when no deletion is pending.
    pub async fn purge_next(&self) -> Result<Purged, StoreError> {
        // The reader finds the work; the writer re-reads it inside its transaction (another
        // process's purge may have done it since).
        let pending: Option<i64> =
            sqlx::query_scalar("SELECT job_id FROM deletions ORDER BY job_id LIMIT 1")
                .fetch_optional(self.read_pool())
                .await?;
        let Some(job_id) = pending else {
            return Ok(Purged::default());
        };
        let mut tx = self.begin_write().await?;
        let first: Option<i64> = sqlx::query_scalar("SELECT MIN(idx) FROM points WHERE job_id = ?")
            .bind(job_id)
            .fetch_one(&mut *tx)
            .await?;
        let mut done = Purged::default();
        match first {
            Some(from) => {
                let to = from.saturating_add(to_i64(PURGE_SLICE));
                // Records first, while the slice's points still name them: those no point
                // outside the slice names (a record that spans two slices goes with the second).
                done.records = delete_in_slice(
                    &mut tx,
                    "DELETE FROM records WHERE id IN ( \
                       SELECT record_id FROM points \
                       WHERE job_id = ?1 AND idx >= ?2 AND idx < ?3 AND record_id IS NOT NULL) \
                     AND NOT EXISTS (SELECT 1 FROM points p WHERE p.record_id = records.id \
                       AND NOT (p.job_id = ?1 AND p.idx >= ?2 AND p.idx < ?3))",
                    (job_id, from, to),
                )
                .await?;
                done.points = delete_in_slice(
                    &mut tx,
                    "DELETE FROM points WHERE job_id = ?1 AND idx >= ?2 AND idx < ?3",
                    (job_id, from, to),
                )
                .await?;
            }
            None => {
                // No point left: the records its points never named (a report's record whose
                // points were all refused) unless another job's copy names them, then the job
                // row, whose cascade takes the deletion mark and anything else keyed by it.
                done.records = crate::records::delete_for_job(&mut tx, job_id).await?;
                done.jobs = sqlx::query("DELETE FROM jobs WHERE id = ?")
                    .bind(job_id)
                    .execute(&mut *tx)
                    .await?
                    .rows_affected();
                if done.jobs == 0 {
                    // A mark without its job (not possible through the store): drop it.
                    sqlx::query("DELETE FROM deletions WHERE job_id = ?")
                        .bind(job_id)
                        .execute(&mut *tx)
                        .await?;
                }
            }
        }
        tx.commit().await?;
        Ok(done)
    }

    /// Runs [`Store::purge_next`] until no deletion is pending; what it deleted in all.
    /// For the CLI and tests: the server purges between its other writes instead.
    pub async fn purge_all(&self) -> Result<Purged, StoreError> {
        let mut all = Purged::default();
        loop {
            let step = self.purge_next().await?;
            if step.is_idle() {
                return Ok(all);
            }
            all.points += step.points;
            all.records += step.records;
            all.jobs += step.jobs;
        }
    }

    /// How many deleted jobs still have rows to purge.
    pub async fn pending_deletions(&self) -> Result<u64, StoreError> {
        let n: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM deletions")
            .fetch_one(self.read_pool())
            .await?;
        Ok(n.max(0) as u64)
    }
}
