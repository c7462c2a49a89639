//! Who computed a result and how far it is trusted: the provenance every finished point keeps,
//! the server's secret that keys the choice of spot-checked points, and what happens to a user
//! whose worker is caught reporting a wrong result ([`Store::reject_reporter`]).
//!
//! The rules, in one place (README's trust model states them for users):
//!
//! - The server's own workers compute every job; a remote token leases only its own user's
//!   jobs, unless it is a pool token (admin-granted), which serves every user's jobs
//!   ([`LeaseScope`]).
//! - A stored result is [`Trust::Local`] (the server computed it), [`Trust::Verified`] (a
//!   remote result the server recomputed and found bitwise equal), [`Trust::Owner`] (reported
//!   by the job owner's own worker, unchecked) or [`Trust::Pool`] (reported by a pool worker
//!   for someone else's job, unchecked).
//! - The result cache copies a result into another user's job only if it is local or
//!   verified; an owner's result only into that owner's jobs; a pool result never. A copy
//!   keeps its origin's provenance, so that a catch finds copies too.
//! - A catch disables the reporting token and every worker token of its user, bars the user
//!   from leasing until an admin enables them again, and sends every unverified result the
//!   user's workers reported, in every job and every copy, back to the queue.

use sqlx::Row;

use crate::db::NOW_SQL;
use crate::ledger::{self, Transition};
use crate::points::clear_result;
use crate::reclaim::{requeue_chain_tails, GIVE_BACK};
// The docs name the trust levels, which crate::points defines.
#[cfg(doc)]
use crate::points::Trust;
use crate::{Store, StoreError};

/// Whose jobs a lease may take points from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LeaseScope {
    /// Every user's (the server's own workers, pool tokens).
    Any,
    /// Only the jobs this user (by id) owns.
    Owner(i64),
}

/// Who reported a remote lease's outcomes, as [`Store::complete_reported`] records them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reporter {
    /// The user the worker acts for (the API token's user).
    pub user_id: i64,
    /// That user's name.
    pub user: String,
    /// The indices whose reported results the server recomputed and found equal
    /// ([`Trust::Verified`]); the others are [`Trust::Owner`] or [`Trust::Pool`] by whose job
    /// it is.
    pub verified: std::collections::HashSet<u64>,
}

/// The most error reports one lease may turn into attempts: past it, a report's further errors
/// give their points back without counting an attempt (and are audited), so that a member's
/// worker cannot fail a colleague's points with errors of its choosing faster than this.
pub const MAX_ERRORS_PER_LEASE: i64 = 2;

/// What a catch changed ([`Store::reject_reporter`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rejection {
    /// Tokens disabled (the caught one and the user's other worker tokens).
    pub tokens: u64,
    /// Points sent back to the queue in every job (results, copies, chain tails, points the
    /// user's errors failed, and points its leases held).
    pub requeued: u64,
    /// Jobs those points belong to.
    pub jobs: u64,
}

impl Store {
    /// The key of the spot-check choice (made when the database was created).
    pub fn verify_secret(&self) -> &[u8] {
        &self.inner.verify_secret
    }

    /// Stops user `user_id` after a result reported through the API token whose hash is
    /// `token_hash` failed a spot check, in one write transaction:
    ///
    /// - that token and every worker token of the user are disabled, and the user is marked
    ///   caught (`users.caught_at`): no token of theirs leases until an admin enables them;
    /// - every result the user's workers reported that was not verified, in every job, cached
    ///   copies included, goes back to the queue as if never computed, and in a continuation
    ///   job the rest of each such chain with it (those points started from its state);
    /// - every point an error report of theirs failed is queued again with its attempts;
    /// - every lease of any of the user's tokens ends, its points queued with the attempt given
    ///   back.
    ///
    /// The job counters move with the points.
    pub async fn reject_reporter(
        &self,
        user_id: i64,
        token_hash: &str,
    ) -> Result<Rejection, StoreError> {
        let mut tx = self.begin_write().await?;
        let tokens = sqlx::query(&format!(
            "UPDATE tokens SET disabled_at = COALESCE(disabled_at, {NOW_SQL}) \
             WHERE disabled_at IS NULL AND (hash = ?1 OR (user_id = ?2 AND role = 'worker'))"
        ))
        .bind(token_hash)
        .bind(user_id)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        sqlx::query(&format!(
            "UPDATE users SET caught_at = COALESCE(caught_at, {NOW_SQL}) WHERE id = ?"
        ))
        .bind(user_id)
        .execute(&mut *tx)
        .await?;
        let mut requeued = 0u64;
        // The chain tails its unverified results began, per job, found before the results go.
        let tails = sqlx::query(
            "SELECT job_id, COALESCE(json_group_array(json_array(chain, first)), '[]') AS tails \
             FROM (SELECT job_id, chain, MIN(chain_pos) AS first FROM points \
                   WHERE reporter_id = ? AND state = 'done' AND trust <> 'verified' \
                     AND chain IS NOT NULL GROUP BY job_id, chain) \
             GROUP BY job_id",
        )
        .bind(user_id)
        .fetch_all(&mut *tx)
        .await?;
        for row in &tails {
            let job_id: i64 = row.try_get("job_id")?;
            let list: String = row.try_get("tails")?;
            requeued += requeue_chain_tails(&mut tx, job_id, &list).await?;
        }
        // The cached copies among them, per job (read before the update clears the source).
        let copies = sqlx::query(
            "SELECT job_id, COUNT(*) AS n FROM points WHERE reporter_id = ? AND state = 'done' \
               AND trust <> 'verified' AND source_job IS NOT NULL GROUP BY job_id",
        )
        .bind(user_id)
        .fetch_all(&mut *tx)
        .await?;
        for row in &copies {
            // A removed copy is no longer one of the job's cached points.
            sqlx::query("UPDATE jobs SET cached = MAX(cached - ?, 0) WHERE id = ?")
                .bind(row.try_get::<i64, _>("n")?)
                .bind(row.try_get::<i64, _>("job_id")?)
                .execute(&mut *tx)
                .await?;
        }
        // Its unverified results everywhere (a copy carries its origin's reporter).
        let rows = sqlx::query(&format!(
            "UPDATE points SET {GIVE_BACK}, error = NULL, {}, result_seq = NULL, \
               completed_by = NULL, end_state = NULL, trust = NULL, reporter_id = NULL, \
               reporter = NULL, source_job = NULL, source_idx = NULL \
             WHERE reporter_id = ? AND state = 'done' AND trust <> 'verified' \
             RETURNING job_id",
            clear_result(),
        ))
        .bind(user_id)
        .fetch_all(&mut *tx)
        .await?;
        let mut jobs: std::collections::BTreeMap<i64, i64> = Default::default();
        for row in &rows {
            *jobs.entry(row.try_get::<i64, _>("job_id")?).or_default() += 1;
        }
        for (&job, &n) in &jobs {
            ledger::record(&mut tx, job, Transition::Reject, n).await?;
            requeued += n as u64;
        }
        // Points its error reports failed: their attempts back, as a retry gives them.
        let rows = sqlx::query(
            "UPDATE points SET state = 'queued', attempts = 0, error = NULL, trust = NULL, \
               reporter_id = NULL, reporter = NULL \
             WHERE reporter_id = ? AND state = 'failed' RETURNING job_id",
        )
        .bind(user_id)
        .fetch_all(&mut *tx)
        .await?;
        let mut failed: std::collections::BTreeMap<i64, i64> = Default::default();
        for row in &rows {
            *failed.entry(row.try_get::<i64, _>("job_id")?).or_default() += 1;
        }
        for (&job, &n) in &failed {
            ledger::record(&mut tx, job, Transition::Retry, n).await?;
            requeued += n as u64;
            jobs.entry(job).or_default();
        }
        // Every live lease of the user's tokens: it can no longer report them.
        let holders = "SELECT 'token:' || hash FROM tokens WHERE user_id = ?";
        let of_user = "holder IN (SELECT 'token:' || hash FROM tokens WHERE user_id = ?1)";
        crate::chunk::write_out(self, &mut tx, of_user, crate::chunk::Param::Int(user_id)).await?;
        let rows = sqlx::query(&format!(
            "UPDATE points SET {GIVE_BACK} \
             WHERE state = 'running' AND lease_token IN \
               (SELECT seq FROM leases WHERE holder IN ({holders})) \
             RETURNING job_id, state"
        ))
        .bind(user_id)
        .fetch_all(&mut *tx)
        .await?;
        for row in &rows {
            jobs.entry(row.try_get::<i64, _>("job_id")?).or_default();
        }
        requeued += ledger::record_ended(&mut tx, &rows).await?;
        sqlx::query(&format!("DELETE FROM leases WHERE holder IN ({holders})"))
            .bind(user_id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        self.bump_auth_epoch();
        self.signal_work();
        Ok(Rejection {
            tokens,
            requeued,
            jobs: jobs.len() as u64,
        })
    }
}

/// What [`Store::complete_reported`] did with a report.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Completed {
    /// Outcomes stored (results, and errors recorded as attempts).
    pub stored: usize,
    /// Errors past the lease's budget ([`MAX_ERRORS_PER_LEASE`]): their points went back to
    /// the queue without an attempt counted.
    pub errors_refused: u64,
}
