//! Boundary refinement rounds of `refine` jobs (issue 12), run by the store itself.
//!
//! A refine job starts with its grid. Whenever a transaction leaves such a job with no point
//! queued and none running (the completion of its last point, an error or an expiry that fails
//! it, a job created with every point from the cache), that same transaction inserts the next
//! round: [`refinement_round`] over the job's done points (the rule the local runner applies,
//! in one home), each new lattice point a queued point whose index the spec's lattice gives,
//! counted in the job's total and queue through the ledger. The job is done when a round adds
//! nothing: every bracket between points of different regimes (or, with `refine.jump`, of one
//! regime on attractors apart: `rotorsweep_explore::boundary`) is one lattice step, at most the
//! tolerance. Since the round is inserted in the transaction that ends the previous one, a
//! crash never loses a round: after a restart the job has either the round's points queued, or
//! the previous round still running (and its completion inserts the round then).
//!
//! Determinism: a round is a function of the set of done points and their regimes only (with
//! `refine.jump`, their results: max R and Poincare sets, decoded from their records as the
//! points routes read them), and it runs only when nothing is queued or running, so each round sees all of the previous round's
//! results whatever the number of workers, their batch sizes or the order results arrive in.
//! The final set of points (and each point's result, a function of its parameters) therefore
//! depends only on the results, as in `rotorsweep_explore::local::run`.
//!
//! Failed points are left out of a round (their neighbours bracket across them), and
//! unconverged ones (`numerics.converge`) are no side of a bracket, as
//! [`refinement_round`] asks; a midpoint that is already a point of the job (a failed one) is
//! not inserted again. A round's points count against the owner's queued-points limit in force
//! when the job was submitted (`jobs.refine_quota`): a round that would pass it is not inserted
//! at all (all or nothing, so the points are always whole rounds) and the job is marked
//! `refine_cut` (done, its brackets coarser than the tolerance). The rounds are bounded by the
//! lattice: [`JobSpec::refine_midpoint`](rotorsweep_spec::JobSpec::refine_midpoint) gives
//! nothing for a bracket of one step, so a job never has more than `max_index` points.

use std::collections::HashSet;

use rotorsweep_explore::local::{refinement_round, RefinePoint};
use rotorsweep_spec::JobSpec;
use sqlx::{Row, SqliteConnection};

use crate::cache::{cache_key, CACHE_KEY_LEN};
use crate::codec::regime_kind_of;
use crate::db::NOW_SQL;
use crate::ledger::{Ledger, OWNER_QUEUED_SQL};
use crate::points::{point_columns, point_from_row};
use crate::records::Slots;
use crate::{Store, StoreError, StoredOutcome, STREAM_PAGE};

/// The indices of every point of the job (whatever its state), and its done points as a round
/// compares them by regime: the regime columns only, no result decoded.
async fn done_regimes(
    conn: &mut SqliteConnection,
    job_id: i64,
) -> Result<(HashSet<u64>, Vec<RefinePoint>), StoreError> {
    let rows =
        sqlx::query("SELECT idx, state, regime_kind, regime_period FROM points WHERE job_id = ?")
            .bind(job_id)
            .fetch_all(&mut *conn)
            .await?;
    let mut existing = HashSet::with_capacity(rows.len());
    let mut done = Vec::with_capacity(rows.len());
    for row in &rows {
        let idx = row.try_get::<i64, _>("idx")? as u64;
        existing.insert(idx);
        let state: String = row.try_get("state")?;
        if state == "done" {
            let kind: String = row.try_get("regime_kind")?;
            let period: Option<i64> = row.try_get("regime_period")?;
            done.push(RefinePoint::regime(idx, regime_kind_of(&kind, period)?));
        }
    }
    Ok((existing, done))
}

/// [`done_regimes`] for a job that refines on jumps (`refine.jump`) or converges
/// (`numerics.converge`): each done point's whole result decoded (from its record, as the
/// points routes read it), so that the round compares the max R, Poincare sets and convergence
/// outcomes the local runner compares, bitwise the same results. Read a page of
/// [`STREAM_PAGE`] points at a time, so that only their orbits (16 rows each, none without
/// `jump`) are held, not every result; the spec bounds the points of a jump job
/// (`MAX_JUMP_POINTS`).
async fn done_orbits(
    conn: &mut SqliteConnection,
    spec: &JobSpec,
    job_id: i64,
) -> Result<(HashSet<u64>, Vec<RefinePoint>), StoreError> {
    let existing: HashSet<u64> =
        sqlx::query_scalar::<_, i64>("SELECT idx FROM points WHERE job_id = ?")
            .bind(job_id)
            .fetch_all(&mut *conn)
            .await?
            .into_iter()
            .map(|i| i as u64)
            .collect();
    let mut done = Vec::with_capacity(existing.len());
    let mut after = -1i64;
    loop {
        let rows = sqlx::query(&format!(
            "SELECT {columns} FROM points WHERE job_id = ? AND state = 'done' AND idx > ? \
             ORDER BY idx LIMIT ?",
            columns = point_columns()
        ))
        .bind(job_id)
        .bind(after)
        .bind(STREAM_PAGE as i64)
        .fetch_all(&mut *conn)
        .await?;
        let Some(last) = rows.last() else { break };
        after = last.try_get("idx")?;
        let mut slots = Slots::of_rows(conn, &rows).await?;
        for row in &rows {
            let point = point_from_row(row, &mut slots)?;
            if let StoredOutcome::Result(r, _) = &point.outcome {
                done.push(RefinePoint::of(spec, point.index, r));
            }
        }
    }
    Ok((existing, done))
}

impl Store {
    /// Inserts the next refinement round of each job in `job_ids` that has come to rest (see
    /// the module doc), in the caller's write transaction; returns how many points were added.
    pub(crate) async fn refine_jobs_at_rest(
        &self,
        conn: &mut SqliteConnection,
        job_ids: impl IntoIterator<Item = i64>,
    ) -> Result<u64, StoreError> {
        let mut ids: Vec<i64> = job_ids.into_iter().collect();
        ids.sort_unstable();
        ids.dedup();
        let mut added = 0;
        for id in ids {
            added += self.refine_at_rest(conn, id).await?;
        }
        Ok(added)
    }

    /// [`Store::refine_jobs_at_rest`] for one job.
    pub(crate) async fn refine_at_rest(
        &self,
        conn: &mut SqliteConnection,
        job_id: i64,
    ) -> Result<u64, StoreError> {
        // The spec first: it is almost always in memory, and most jobs do not refine, so the
        // completions of every other job (the store's hot path) read nothing more here.
        let spec = match self.spec_on(conn, job_id).await {
            Ok(spec) => spec,
            // A deleted job has no rounds.
            Err(StoreError::NotFound) => return Ok(0),
            Err(e) => return Err(e),
        };
        if spec.refine().is_none() {
            return Ok(0);
        }
        let row = sqlx::query(
            "SELECT queued, running, flag, owner_id, refine_quota FROM jobs WHERE id = ?",
        )
        .bind(job_id)
        .fetch_optional(&mut *conn)
        .await?;
        // A deleted job has no rounds; a cancelled one computes nothing more.
        let Some(row) = row else {
            return Ok(0);
        };
        let queued: i64 = row.try_get("queued")?;
        let running: i64 = row.try_get("running")?;
        let flag: Option<String> = row.try_get("flag")?;
        if queued + running > 0 || flag.as_deref() == Some("cancelled") {
            return Ok(0);
        }
        let jumps = spec.refine().is_some_and(|r| r.jump.is_some());
        // A job of the convergence mode needs each point's outcome too (an unconverged point
        // is no side of a bracket), which only its decoded result holds.
        let converges = spec.numerics.converge_options().is_some();
        let (existing, done) = if jumps || converges {
            done_orbits(conn, &spec, job_id).await?
        } else {
            done_regimes(conn, job_id).await?
        };
        let mut new = refinement_round(&spec, done);
        new.retain(|i| !existing.contains(i));
        if new.is_empty() {
            return Ok(0);
        }
        let n = new.len() as i64;
        let quota: Option<i64> = row.try_get("refine_quota")?;
        if let Some(limit) = quota {
            let owner: i64 = row.try_get("owner_id")?;
            let owner_queued: i64 = sqlx::query_scalar(&format!(
                "SELECT {OWNER_QUEUED_SQL} FROM jobs j WHERE j.owner_id = ?"
            ))
            .bind(owner)
            .fetch_one(&mut *conn)
            .await?;
            if owner_queued.saturating_add(n) > limit {
                sqlx::query(&format!(
                    "UPDATE jobs SET refine_cut = 1, updated_at = {NOW_SQL} WHERE id = ?"
                ))
                .bind(job_id)
                .execute(&mut *conn)
                .await?;
                tracing::info!(
                    job_id,
                    round = n,
                    limit,
                    "refinement cut: the next round would pass the owner's queued points limit"
                );
                return Ok(0);
            }
        }
        // The new points are cache entries for later jobs like any grid point (their keys), but
        // take nothing from the cache themselves: a cached result's completion number is its
        // index + 1, which only the points present at creation can have without a clash.
        let mut keys = Vec::with_capacity(new.len() * CACHE_KEY_LEN);
        for &i in &new {
            keys.extend_from_slice(&cache_key(&spec.point(i as usize)));
        }
        let list = serde_json::to_string(&new)
            .map_err(|e| StoreError::Corrupt(format!("refinement round: {e}")))?;
        // json_each's key is the position in the list: the position of the point's key.
        sqlx::query(
            "INSERT INTO points (job_id, idx, cache_key) \
             SELECT ?1, n.value, substr(?3, n.key * ?4 + 1, ?4) FROM json_each(?2) AS n",
        )
        .bind(job_id)
        .bind(list)
        .bind(keys)
        .bind(CACHE_KEY_LEN as i64)
        .execute(&mut *conn)
        .await?;
        sqlx::query("UPDATE jobs SET refine_cut = 0 WHERE id = ?")
            .bind(job_id)
            .execute(&mut *conn)
            .await?;
        let mut ledger = Ledger::default();
        ledger.record_added(job_id, n);
        ledger.write(conn).await?;
        Ok(n as u64)
    }
}
