//! Storing what a lease's holder reports ([`Store::complete`], [`Store::complete_reported`]):
//! results of the points the lease still holds, in one write transaction fenced by the lease,
//! each with who reported it and how far it is trusted; error reports become attempts.

use std::collections::{HashMap, HashSet};

use rotorsweep_kernel::PointResult;
use sqlx::query::Query;
use sqlx::sqlite::SqliteArguments;
use sqlx::{Row, Sqlite, SqliteConnection};

use crate::cache::{cache_key, CACHE_KEY_LEN};
use crate::chunk::{self, insert_done_sql};
use crate::expand::expands_later;
use crate::fence::LEASE_POINTS;
use crate::ledger::{self, Ledger, Transition};
use crate::points::{
    bind_stored_row, store_results_sql, PointState, StoredColumns, Trust, STORE_CHUNK,
};
use crate::reclaim::GIVE_BACK;
use crate::records;
use crate::trust::{Completed, Reporter, MAX_ERRORS_PER_LEASE};
use crate::{Lease, PointOutcome, Store, StoreError};

/// One result to store: its index, its completion seq, its end state, its trust, the result and
/// its compute time.
type ResultRow<'a> = (
    i64,
    i64,
    Option<&'a [u8]>,
    Trust,
    &'a PointResult,
    std::time::Duration,
);

fn index_i64(i: u64) -> Option<i64> {
    i64::try_from(i).ok()
}

/// Stores results of points the lease `seq` holds (checked by the caller in this
/// transaction): appends them as chunk records ([`records::append`]), then marks the rows of
/// those held by row done with the columns SQL reads and their record slots, and inserts the
/// rows of those its range holds (crate::chunk), done, a few hundred rows a statement. The
/// statements are of power-of-two sizes, so that a handful of statement texts serve every
/// report and stay prepared in sqlx's cache.
async fn store_results(
    conn: &mut SqliteConnection,
    (job_id, seq): (i64, i64),
    by: &By<'_>,
    results: Vec<ResultRow<'_>>,
    ranged: Vec<(ResultRow<'_>, [u8; CACHE_KEY_LEN])>,
) -> Result<(), StoreError> {
    let appended: Vec<records::Appended<'_>> = results
        .iter()
        .chain(ranged.iter().map(|(r, _)| r))
        .map(|(idx, _, _, _, r, t)| (*idx, *r, *t))
        .collect();
    let mut placed = records::append(conn, job_id, &appended).await?.into_iter();
    let mut rest = results
        .into_iter()
        .zip(placed.by_ref().take(appended.len() - ranged.len()));
    let mut left = rest.len();
    while left > 0 {
        let rows = STORE_CHUNK.min(1 << left.ilog2());
        let sql = store_results_sql(rows);
        let mut q = sqlx::query(&sql);
        for (row, at) in rest.by_ref().take(rows) {
            q = bind_result(q, row, at);
        }
        let n = q
            .bind(by.holder)
            .bind(by.reporter.map(|r| r.user_id))
            .bind(by.reporter.map(|r| r.user.as_str()))
            .bind(job_id)
            .bind(seq)
            .execute(&mut *conn)
            .await?
            .rows_affected();
        if n != rows as u64 {
            // Every row was seen held in this transaction: a miss is a broken invariant, and
            // the error rolls the whole report back.
            return Err(StoreError::Corrupt(format!(
                "stored {n} of {rows} results held by lease {seq} of job {job_id}"
            )));
        }
        left -= rows;
    }
    let mut rest = ranged.into_iter().zip(placed);
    let mut left = rest.len();
    while left > 0 {
        let rows = STORE_CHUNK.min(1 << left.ilog2());
        let sql = insert_done_sql(rows);
        let mut q = sqlx::query(&sql);
        for ((row, key), at) in rest.by_ref().take(rows) {
            q = bind_result(q, row, at).bind(key.to_vec());
        }
        q.bind(job_id)
            .bind(by.worker)
            .bind(by.holder)
            .bind(by.reporter.map(|r| r.user_id))
            .bind(by.reporter.map(|r| r.user.as_str()))
            .execute(&mut *conn)
            .await?;
        left -= rows;
    }
    Ok(())
}

/// Binds one result of [`store_results`]'s statements (both take a row of
/// [`bind_stored_row`] first), stored in record slot `at`.
fn bind_result<'q>(
    q: Query<'q, Sqlite, SqliteArguments<'q>>,
    (idx, result_seq, end_state, trust, r, _): ResultRow<'q>,
    at: (i64, i64),
) -> Query<'q, Sqlite, SqliteArguments<'q>> {
    bind_stored_row(
        q,
        idx,
        result_seq,
        end_state,
        trust,
        StoredColumns::of(r, at),
    )
}

/// Who stored a report's results: the lease's holder and worker, and the remote worker's
/// user (None: the server's own workers).
struct By<'a> {
    holder: &'a str,
    worker: &'a str,
    reporter: Option<&'a Reporter>,
}

impl Store {
    /// Stores outcomes of leased points in one write transaction, fenced by the token; points
    /// whose lease no longer holds are skipped. Returns how many were stored (a
    /// [`PointOutcome::Error`] counts: it is recorded, and the point queued again or failed).
    /// The results are the server's own ([`Trust::Local`]); a remote worker's report goes
    /// through [`Store::complete_reported`].
    pub async fn complete(
        &self,
        lease: &Lease,
        outcomes: &[(u64, PointOutcome)],
    ) -> Result<usize, StoreError> {
        Ok(self.complete_reported(lease, outcomes, None).await?.stored)
    }

    /// [`Store::complete`] for a remote worker acting for `reporter` (None: the server's own
    /// workers). Each stored result records who reported it and its [`Trust`]: verified for
    /// the indices in `reporter.verified`, else owner or pool by whose job it is. Errors of a
    /// remote report turn into attempts only up to [`MAX_ERRORS_PER_LEASE`] a lease; further
    /// ones give their point back with its attempt (counted in [`Completed::errors_refused`]).
    pub async fn complete_reported(
        &self,
        lease: &Lease,
        outcomes: &[(u64, PointOutcome)],
        reporter: Option<&Reporter>,
    ) -> Result<Completed, StoreError> {
        // The cache keys of the results, which a point a range holds is inserted with (crate::
        // chunk), hashed before the writer is taken: about a microsecond a point.
        let keys: HashMap<u64, [u8; CACHE_KEY_LEN]> = if expands_later(&lease.spec) {
            outcomes
                .iter()
                .filter(|(_, o)| !matches!(o, PointOutcome::Error(_)))
                .filter(|(i, _)| (*i as usize) < lease.spec.point_count())
                .map(|(i, _)| (*i, cache_key(&lease.spec.point(*i as usize))))
                .collect()
        } else {
            HashMap::new()
        };
        let mut tx = self.begin_write().await?;
        let row = sqlx::query("SELECT seq, holder, worker, errors FROM leases WHERE token = ?")
            .bind(&lease.token)
            .fetch_optional(&mut *tx)
            .await?;
        let Some(row) = row else {
            return Ok(Completed::default());
        };
        let seq: i64 = row.try_get("seq")?;
        // Who reported each result (0005), so that a holder caught cheating has its results
        // found again ([`Store::reject_reporter`]).
        let holder: String = row.try_get("holder")?;
        let worker: String = row.try_get("worker")?;
        // A range whose report has errors is written out first (crate::chunk): error reports
        // and give-backs then move rows, as they do for every lease.
        let mut range = chunk::range_of(&mut tx, seq).await?;
        if range.is_some()
            && outcomes
                .iter()
                .any(|(_, o)| matches!(o, PointOutcome::Error(_)))
        {
            chunk::write_out(self, &mut tx, "seq = ?1", chunk::Param::Int(seq)).await?;
            range = None;
        }
        let mut errors_left = match reporter {
            None => i64::MAX,
            Some(_) => MAX_ERRORS_PER_LEASE - row.try_get::<i64, _>("errors")?,
        };
        let mut errors_taken = 0i64;
        let mut errors_refused = 0u64;
        let owner_id: Option<i64> = sqlx::query_scalar("SELECT owner_id FROM jobs WHERE id = ?")
            .bind(lease.job_id)
            .fetch_optional(&mut *tx)
            .await?;
        let trust_of = |idx: u64| match reporter {
            None => Trust::Local,
            Some(r) if r.verified.contains(&idx) => Trust::Verified,
            Some(r) if Some(r.user_id) == owner_id => Trust::Owner,
            Some(_) => Trust::Pool,
        };
        let mut moved = Ledger::default();
        let mut stored = 0usize;
        // Each stored result takes the next value of the job's completion counter (0004), in
        // this transaction, so that the order of seqs is the order results became readable.
        let mut result_seq: i64 = sqlx::query_scalar("SELECT result_seq FROM jobs WHERE id = ?")
            .bind(lease.job_id)
            .fetch_optional(&mut *tx)
            .await?
            .unwrap_or(0);
        let first_seq = result_seq;
        // A continuation job's points are stored in chain order, and a point that goes back
        // to the queue (an error with attempts left) gives back the rest of its chain in this
        // report: they were computed from a state the chain does not have yet, and a chain's
        // stored points are always a prefix (done or failed) followed by queued ones.
        let mut ordered: Vec<&(u64, PointOutcome)> = outcomes.iter().collect();
        let chain_of = |i: u64| lease.spec.chain_of(i);
        if lease.spec.continuation().is_some() {
            ordered.sort_by_key(|(i, _)| (chain_of(*i), *i));
        }
        // The points this lease still holds: a result is stored only for one of them, and
        // once (a report naming an index twice stores the first).
        let mut held: HashSet<i64> = sqlx::query_scalar(LEASE_POINTS)
            .bind(lease.job_id)
            .bind(seq)
            .fetch_all(&mut *tx)
            .await?
            .into_iter()
            .collect();
        // And those its range holds, which have no row yet.
        let mut held_range: HashSet<i64> = match range {
            Some(range) => chunk::rowless(&mut tx, lease.job_id, range)
                .await?
                .into_iter()
                .collect(),
            None => HashSet::new(),
        };
        // The results to store, with their seqs in report order; written together below.
        let mut results: Vec<ResultRow<'_>> = Vec::new();
        let mut ranged: Vec<(ResultRow<'_>, [u8; CACHE_KEY_LEN])> = Vec::new();
        let mut broken: HashSet<u64> = HashSet::new();
        let mut given_back = 0i64;
        let mut requeued_by_error = false;
        for (index, outcome) in ordered {
            let Some(idx) = index_i64(*index) else {
                continue;
            };
            let chain = chain_of(*index).map(|(c, _)| c);
            if chain.is_some_and(|c| broken.contains(&c)) {
                given_back += sqlx::query(&format!(
                    "UPDATE points SET {GIVE_BACK} \
                     WHERE job_id = ? AND idx = ? AND state = 'running' AND lease_token = ?"
                ))
                .bind(lease.job_id)
                .bind(idx)
                .bind(seq)
                .execute(&mut *tx)
                .await?
                .rows_affected() as i64;
                held.remove(&idx);
                continue;
            }
            match outcome {
                PointOutcome::Computed(result, elapsed)
                | PointOutcome::Continued(result, elapsed, _) => {
                    let by_row = held.remove(&idx);
                    if !by_row && !held_range.remove(&idx) {
                        continue;
                    }
                    let end_state = match outcome {
                        PointOutcome::Continued(_, _, end) => end.as_deref(),
                        _ => None,
                    };
                    result_seq += 1;
                    let row = (
                        idx,
                        result_seq,
                        end_state,
                        trust_of(*index),
                        result,
                        *elapsed,
                    );
                    if by_row {
                        results.push(row);
                    } else {
                        let key = keys.get(index).copied().ok_or_else(|| {
                            StoreError::Corrupt(format!("no key for point {index} of a range"))
                        })?;
                        ranged.push((row, key));
                    }
                    moved.record(lease.job_id, Transition::Complete, 1);
                }
                PointOutcome::Error(message) => {
                    if errors_left <= 0 {
                        // Past the lease's error budget: the point goes back as if released.
                        let n = sqlx::query(&format!(
                            "UPDATE points SET {GIVE_BACK} \
                             WHERE job_id = ? AND idx = ? AND state = 'running' \
                               AND lease_token = ?"
                        ))
                        .bind(lease.job_id)
                        .bind(idx)
                        .bind(seq)
                        .execute(&mut *tx)
                        .await?
                        .rows_affected();
                        given_back += n as i64;
                        errors_refused += n;
                        held.remove(&idx);
                        if let (Some(c), 1) = (chain, n) {
                            broken.insert(c);
                        }
                        continue;
                    }
                    let state: Option<String> = sqlx::query_scalar(
                        "UPDATE points SET \
                           state = CASE WHEN attempts >= ? THEN 'failed' ELSE 'queued' END, \
                           error = ?, lease_token = NULL, lease_expires_at = NULL, \
                           reporter_id = ?, reporter = ? \
                         WHERE job_id = ? AND idx = ? AND state = 'running' AND lease_token = ? \
                         RETURNING state",
                    )
                    .bind(i64::from(self.max_attempts))
                    .bind(message)
                    .bind(reporter.map(|r| r.user_id))
                    .bind(reporter.map(|r| r.user.as_str()))
                    .bind(lease.job_id)
                    .bind(idx)
                    .bind(seq)
                    .fetch_optional(&mut *tx)
                    .await?;
                    if state.is_some() {
                        errors_left -= 1;
                        errors_taken += 1;
                    }
                    held.remove(&idx);
                    if let Some(state) = state {
                        stored += 1;
                        if let (Some(c), "queued") = (chain, state.as_str()) {
                            broken.insert(c);
                        }
                        requeued_by_error |= state == "queued";
                        let to = PointState::parse(&state)
                            .ok_or_else(|| StoreError::Corrupt(format!("point state {state:?}")))?;
                        moved.record(lease.job_id, Transition::ending_in(to)?, 1);
                    }
                }
            }
        }
        stored += results.len() + ranged.len();
        let results_stored = !results.is_empty() || !ranged.is_empty();
        let by = By {
            holder: &holder,
            worker: &worker,
            reporter,
        };
        store_results(&mut tx, (lease.job_id, seq), &by, results, ranged).await?;
        if range.is_some() && held_range.is_empty() {
            // Every point of the range has its row: the range is over.
            chunk::clear_range(&mut tx, seq).await?;
        }
        if errors_taken > 0 && reporter.is_some() {
            sqlx::query("UPDATE leases SET errors = errors + ? WHERE seq = ?")
                .bind(errors_taken)
                .bind(seq)
                .execute(&mut *tx)
                .await?;
        }
        moved.write(&mut tx).await?;
        ledger::record(&mut tx, lease.job_id, Transition::Requeue, given_back).await?;
        if result_seq != first_seq {
            sqlx::query("UPDATE jobs SET result_seq = ? WHERE id = ?")
                .bind(result_seq)
                .bind(lease.job_id)
                .execute(&mut *tx)
                .await?;
        }
        // The completion that leaves a refine job at rest inserts its next round, in this
        // transaction: a crash cannot lose the round between the two.
        let added = self.refine_at_rest(&mut tx, lease.job_id).await?;
        tx.commit().await?;
        // New work for someone: a refinement round, points given back or queued again by an
        // error, or (in a continuation job) chains whose running segment just ended. Parked
        // long polls wait for this signal alone.
        let chains_freed = results_stored && lease.spec.continuation().is_some();
        if added > 0 || given_back > 0 || requeued_by_error || chains_freed {
            self.signal_work();
        }
        Ok(Completed {
            stored,
            errors_refused,
        })
    }
}
