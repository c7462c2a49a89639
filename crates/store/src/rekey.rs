//! Cache keys of the second format for results stored before it (migration 0016).
//!
//! A key of the first format was the SHA-256 of a point's whole parameters: random, so every
//! stored result inserted its key on a leaf of `points_cache_key` of its own, and a report of
//! 256 results dirtied 256 leaves of 16 KiB (4 MiB of WAL for 0.9 MiB of results, written
//! again at the checkpoint). The second format ([`crate::cache`]) ends with alpha, s, beta and
//! zeta in order, the parameters jobs sweep, so that the keys of a job lie together in the index.
//!
//! The migration lists the jobs whose rows hold first-format keys in `rekey`;
//! [`Store::open`] rewrites their keys before it returns, [`REKEY_SLICE`] rows a transaction
//! with the keys computed before the writer is taken, so an open cut short by a crash goes on
//! where it stopped (once: 1,000,000 results took 86 s with a copy of the 3.3 GB file on a quiet
//! 2-core machine, 170 s on one busy with builds; `bench/capacity.sh` with `BASE_BIN` migrates
//! its template this way). Until
//! a row is rewritten the cache does not find it, and a miss computes the point again, which is
//! never wrong. A key is rewritten only when it is the first-format key of its point's
//! parameters as its job's spec gives them (under result version 1, the only one there was);
//! any other key is cleared, so that no rewrite makes a result answer for parameters it was not
//! computed with.

use crate::cache::{cache_key, legacy_cache_key};
use crate::{Store, StoreError};

/// Rows a rekey transaction rewrites: about 10 ms of the writer (an index entry deleted and
/// one inserted a row), short against a report's own time.
pub const REKEY_SLICE: i64 = 512;

impl Store {
    /// Rewrites the next slice of first-format cache keys (module docs). Returns the rows it
    /// looked at (at least 1 while a job is left); 0 when no job is left to rekey.
    async fn rekey_next(&self) -> Result<u64, StoreError> {
        let next: Option<(i64, i64)> =
            sqlx::query_as("SELECT job_id, next_idx FROM rekey ORDER BY job_id LIMIT 1")
                .fetch_optional(&self.inner.read)
                .await?;
        let Some((job, from)) = next else {
            return Ok(0);
        };
        let spec = match self.job_spec(job).await {
            Ok(spec) => spec,
            // Being deleted: its rows go with the purge; it needs no rekeying.
            Err(StoreError::NotFound) => {
                let mut tx = self.begin_write().await?;
                sqlx::query("DELETE FROM rekey WHERE job_id = ?")
                    .bind(job)
                    .execute(&mut *tx)
                    .await?;
                tx.commit().await?;
                return Ok(1);
            }
            Err(e) => return Err(e),
        };
        let rows: Vec<(i64, Vec<u8>)> = sqlx::query_as(
            "SELECT idx, cache_key FROM points \
             WHERE job_id = ? AND idx >= ? AND cache_key IS NOT NULL \
             ORDER BY idx LIMIT ?",
        )
        .bind(job)
        .bind(from)
        .bind(REKEY_SLICE)
        .fetch_all(&self.inner.read)
        .await?;
        let rekeyed: Vec<(i64, Vec<u8>, Option<Vec<u8>>)> = rows
            .into_iter()
            .map(|(idx, old)| {
                let new = usize::try_from(idx)
                    .ok()
                    .filter(|&i| i < spec.point_count())
                    .map(|i| spec.point(i))
                    .filter(|params| legacy_cache_key(params)[..] == old[..])
                    .map(|params| cache_key(&params).to_vec());
                (idx, old, new)
            })
            .collect();
        let mut tx = self.begin_write().await?;
        for (idx, old, new) in &rekeyed {
            // Only the key that was read: a row written again meanwhile keeps what it has.
            sqlx::query(
                "UPDATE points SET cache_key = ? WHERE job_id = ? AND idx = ? AND cache_key = ?",
            )
            .bind(new)
            .bind(job)
            .bind(idx)
            .bind(old)
            .execute(&mut *tx)
            .await?;
        }
        match rekeyed.last() {
            Some((last, _, _)) if rekeyed.len() as i64 == REKEY_SLICE => {
                sqlx::query("UPDATE rekey SET next_idx = ? WHERE job_id = ?")
                    .bind(last + 1)
                    .bind(job)
                    .execute(&mut *tx)
                    .await?;
            }
            _ => {
                sqlx::query("DELETE FROM rekey WHERE job_id = ?")
                    .bind(job)
                    .execute(&mut *tx)
                    .await?;
            }
        }
        tx.commit().await?;
        Ok(rekeyed.len().max(1) as u64)
    }

    /// Rewrites every first-format key left (module docs; [`Store::open`] calls it); the rows
    /// looked at.
    pub async fn rekey_all(&self) -> Result<u64, StoreError> {
        let mut rows = 0;
        let mut logged = 0;
        loop {
            match self.rekey_next().await? {
                0 => return Ok(rows),
                n => rows += n,
            }
            if rows >= logged + 100_000 {
                logged = rows;
                tracing::info!(rows, "rewriting the cache keys of earlier results");
            }
        }
    }

    /// Jobs whose first-format keys are not all rewritten yet.
    pub async fn pending_rekeys(&self) -> Result<u64, StoreError> {
        let n: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM rekey")
            .fetch_one(&self.inner.read)
            .await?;
        Ok(n as u64)
    }
}
