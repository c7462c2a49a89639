//! The queue: leasing, renewing, completing and releasing points.
//!
//! A lease is a row of `leases`: a random token (what the holder names it by), the holder,
//! the granted length, and `seq`, a fresh value of the lease sequence. A point is claimed by
//! setting its `lease_token` to that `seq`; everything a lease holder does later (renew,
//! complete, release) finds the `seq` by the token and names it in its `WHERE`, so once a lease
//! has expired and the point has been leased again, the old holder's writes match no row.
//! [`Store::lease_of`] finds a lease only for the holder that took it, so no one else can act
//! on it at all. Attempts are counted when a point is leased; an error report or an
//! expiry with attempts used up marks the point failed, so a point that crashes its workers
//! cannot circulate forever.

use std::collections::HashSet;
use std::sync::Arc;

use rand::RngCore;
use rotorsweep_lease::Segment;
use sqlx::{Row, SqliteConnection};

use crate::codec::ResultColumns;
use crate::db::now_ms;
use crate::ledger::{self, Ledger, Transition};
use crate::points::{bind_stored_row, clear_result, store_results_sql, PointState, STORE_CHUNK};
use crate::trust::{Completed, LeaseScope, Reporter, Trust, MAX_ERRORS_PER_LEASE};
use crate::{Lease, PointOutcome, Store, StoreError};

/// The one parameter (`?2`) of an [`end_leases_counted`] condition.
enum Param {
    Int(i64),
    Text(String),
}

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

async fn requeue_expired_on(
    store: &Store,
    conn: &mut SqliteConnection,
    now: i64,
) -> Result<u64, StoreError> {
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

/// The holder of the server's own (in-process) leases. Remote callers are `token:` and their
/// API token's hash, so no HTTP caller is ever this holder.
pub const LOCAL_HOLDER: &str = "local";

/// The holder of the leases that a remote caller takes with the API token `api_token`: its
/// hash, so that another token, even of the same user, is another holder.
pub fn remote_holder(api_token: &str) -> String {
    format!("token:{}", crate::token_hash(api_token))
}

/// A new lease token: 32 bytes from the OS RNG, hex (256 bits; the contract asks for 128).
fn new_lease_token() -> String {
    let mut bytes = [0u8; 32];
    rand::rngs::OsRng.fill_bytes(&mut bytes);
    hex::encode(bytes)
}

/// The fencing value (`seq`) of the lease named `token`, if it exists.
async fn lease_seq(conn: &mut SqliteConnection, token: &str) -> Result<Option<i64>, StoreError> {
    Ok(sqlx::query_scalar("SELECT seq FROM leases WHERE token = ?")
        .bind(token)
        .fetch_optional(&mut *conn)
        .await?)
}

/// The points a lease (`?2`, its `seq`) of job `?1` still holds, in index order: read on every
/// report and renew of a remote worker, so it must come from points_lease alone (0008 put
/// `idx` in it; the plan is checked in this module's tests). A report stores results only
/// for these.
const LEASE_POINTS: &str = "SELECT idx FROM points \
     WHERE job_id = ?1 AND lease_token = ?2 AND state = 'running' ORDER BY idx";

fn expiry(now: i64, lease_seconds: u64) -> i64 {
    now.saturating_add(i64::try_from(lease_seconds.saturating_mul(1000)).unwrap_or(i64::MAX))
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

/// The chain segments of job `job_id` that can be leased now, at most `max` points in all: for
/// each chain with no running point, its queued points in chain order from its first queued
/// position (a run of consecutive positions), with the start state that position's
/// predecessor stored. Chains in order of their number, so that leases are deterministic in
/// what they hand out (results are deterministic anyway: each point starts from its
/// predecessor's stored state, whoever computes it).
async fn leasable_segments(
    conn: &mut SqliteConnection,
    job_id: i64,
    max: usize,
) -> Result<Vec<Segment>, StoreError> {
    let rows = sqlx::query(
        "SELECT idx, chain, chain_pos FROM points \
         WHERE job_id = ?1 AND state = 'queued' AND chain IS NOT NULL \
           AND chain NOT IN (SELECT chain FROM points \
             WHERE job_id = ?1 AND state = 'running' AND chain IS NOT NULL) \
         ORDER BY chain, chain_pos LIMIT ?2",
    )
    .bind(job_id)
    .bind(i64::try_from(max).unwrap_or(i64::MAX))
    .fetch_all(&mut *conn)
    .await?;
    // (chain, first position, indices)
    let mut runs: Vec<(i64, i64, Vec<u64>)> = Vec::new();
    let mut last: Option<(i64, i64)> = None;
    for row in &rows {
        let idx: i64 = row.try_get("idx")?;
        let chain: i64 = row.try_get("chain")?;
        let pos: i64 = row.try_get("chain_pos")?;
        match (last, runs.last_mut()) {
            (Some((c, p)), Some(run)) if c == chain && p + 1 == pos => run.2.push(idx as u64),
            // A gap: the chain's later queued points wait for the points between.
            (Some((c, _)), _) if c == chain => continue,
            _ => runs.push((chain, pos, vec![idx as u64])),
        }
        last = Some((chain, pos));
    }
    let mut segments = Vec::with_capacity(runs.len());
    for (chain, first, indices) in runs {
        let start = if first == 0 {
            None
        } else {
            // The predecessor is done (its end state; NULL if it diverged) or failed (NULL:
            // a failed point breaks its chain, the next starts from its initial conditions,
            // as the kernel does after a diverged point).
            let end: Option<Option<Vec<u8>>> = sqlx::query_scalar(
                "SELECT end_state FROM points \
                 WHERE job_id = ? AND chain = ? AND chain_pos = ? AND state = 'done'",
            )
            .bind(job_id)
            .bind(chain)
            .bind(first - 1)
            .fetch_optional(&mut *conn)
            .await?;
            end.flatten().map(Arc::<[u8]>::from)
        };
        segments.push(Segment { indices, start });
    }
    Ok(segments)
}

/// One result to store: its index, its completion seq, its end state, its trust and its columns.
type ResultRow<'a> = (i64, i64, Option<&'a [u8]>, Trust, ResultColumns);

fn index_i64(i: u64) -> Option<i64> {
    i64::try_from(i).ok()
}

/// Stores results of points the lease `seq` holds (checked by the caller in this
/// transaction), a few hundred rows a statement. The chunks are of power-of-two sizes, so
/// that a handful of statement texts serve every report and stay prepared in sqlx's cache.
async fn store_results(
    conn: &mut SqliteConnection,
    job_id: i64,
    seq: i64,
    holder: &str,
    reporter: Option<&Reporter>,
    results: Vec<ResultRow<'_>>,
) -> Result<(), StoreError> {
    let mut rest = results.into_iter();
    let mut left = rest.len();
    while left > 0 {
        let rows = STORE_CHUNK.min(1 << left.ilog2());
        let sql = store_results_sql(rows);
        let mut q = sqlx::query(&sql);
        for (idx, result_seq, end_state, trust, c) in rest.by_ref().take(rows) {
            q = bind_stored_row(q, idx, result_seq, end_state, trust, c);
        }
        let n = q
            .bind(holder)
            .bind(reporter.map(|r| r.user_id))
            .bind(reporter.map(|r| r.user.as_str()))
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
    Ok(())
}

impl Store {
    /// The work signal's generation ([`Store::signal_work`] moves it).
    fn work_generation(&self) -> u64 {
        self.inner
            .work_gen
            .load(std::sync::atomic::Ordering::SeqCst)
    }

    /// Whether an attempt of `scope` found nothing at this `generation` and no lease has
    /// expired since (so this one would find nothing either).
    fn known_idle(&self, scope: LeaseScope, generation: u64, now: i64) -> bool {
        let memo = self.inner.no_work.lock().unwrap_or_else(|e| e.into_inner());
        memo.get(&scope)
            .is_some_and(|&(g, until)| g == generation && now < until)
    }

    /// Records that `scope` had nothing to lease at `generation`, until `until` (unix ms).
    fn note_idle(&self, scope: LeaseScope, generation: u64, until: i64) {
        let mut memo = self.inner.no_work.lock().unwrap_or_else(|e| e.into_inner());
        // One entry per user with a remote worker; a flood of scopes is not worth an LRU.
        if memo.len() >= 10_000 {
            memo.clear();
        }
        memo.insert(scope, (generation, until));
    }

    /// Leases up to `max` queued points of one job, chosen round robin between users with
    /// queued work (within a user, the highest spec `priority` first, then the oldest job),
    /// for `lease_seconds`. None: no work.
    ///
    /// In one write transaction: expired leases go back to the queue, the user whose last
    /// lease is oldest (among users with queued points in a job that is neither paused nor
    /// cancelled) is picked, then that user's first such job, and its lowest queued indices
    /// are claimed with a new fencing token.
    ///
    /// The lease belongs to [`LOCAL_HOLDER`] (the server's own workers); [`Store::lease_for`]
    /// leases for another holder.
    pub async fn lease(
        &self,
        worker: &str,
        max: usize,
        lease_seconds: u64,
    ) -> Result<Option<Lease>, StoreError> {
        self.lease_for(LOCAL_HOLDER, worker, max, lease_seconds)
            .await
    }

    /// [`Store::lease`] for `holder`: only [`Store::lease_of`] with the same holder finds the
    /// lease again. Any user's job may be leased ([`LeaseScope::Any`]).
    pub async fn lease_for(
        &self,
        holder: &str,
        worker: &str,
        max: usize,
        lease_seconds: u64,
    ) -> Result<Option<Lease>, StoreError> {
        self.lease_scoped(holder, worker, max, lease_seconds, LeaseScope::Any)
            .await
    }

    /// [`Store::lease_for`] from the jobs `scope` allows: a remote token's own user's jobs, or
    /// every user's for the server's own workers and pool tokens.
    ///
    /// Idle workers and parked long polls ask often: "no work" is answered without the writer
    /// when nothing can have changed since an attempt of the same scope found nothing (no work
    /// signal since, no lease expired since), or from one read when no job in scope has queued
    /// points and no lease has expired, so that they never take the one write lock from the
    /// workers that are reporting results.
    pub async fn lease_scoped(
        &self,
        holder: &str,
        worker: &str,
        max: usize,
        lease_seconds: u64,
        scope: LeaseScope,
    ) -> Result<Option<Lease>, StoreError> {
        if max == 0 {
            return Ok(None);
        }
        let now = now_ms();
        let expires = expiry(now, lease_seconds);
        let generation = self.work_generation();
        if self.known_idle(scope, generation, now) {
            return Ok(None);
        }
        let owner = match scope {
            LeaseScope::Any => None,
            LeaseScope::Owner(id) => Some(id),
        };
        let row = sqlx::query(
            "SELECT EXISTS (SELECT 1 FROM jobs WHERE flag IS NULL AND queued > 0 \
                 AND (?1 IS NULL OR owner_id = ?1)) AS queued, \
               (SELECT MIN(lease_expires_at) FROM points WHERE state = 'running') AS next_expiry",
        )
        .bind(owner)
        .fetch_one(self.read_pool())
        .await?;
        let queued: bool = row.try_get("queued")?;
        let next_expiry: i64 = row
            .try_get::<Option<i64>, _>("next_expiry")?
            .unwrap_or(i64::MAX);
        if !queued && next_expiry > now {
            self.note_idle(scope, generation, next_expiry);
            return Ok(None);
        }
        let mut tx = self.begin_write().await?;
        requeue_expired_on(self, &mut tx, now).await?;
        // Candidates in lease order; a continuation job whose chains are all running has
        // queued points but nothing to lease, and is passed over for the next.
        let picks = sqlx::query(
            "SELECT j.id, j.owner_id FROM jobs j JOIN users u ON u.id = j.owner_id \
             WHERE j.flag IS NULL AND j.queued > 0 AND (?1 IS NULL OR j.owner_id = ?1) \
             ORDER BY u.last_lease_seq, u.id, j.priority DESC, j.id LIMIT 64",
        )
        .bind(owner)
        .fetch_all(&mut *tx)
        .await?;
        let mut chosen = None;
        for pick in &picks {
            let job_id: i64 = pick.try_get("id")?;
            // The spec before claiming: a spec that cannot be read leases nothing.
            let spec = self.spec_on(&mut tx, job_id).await?;
            if spec.continuation().is_none() {
                chosen = Some((pick, spec, None));
                break;
            }
            let segments = leasable_segments(&mut tx, job_id, max).await?;
            if !segments.is_empty() {
                chosen = Some((pick, spec, Some(segments)));
                break;
            }
        }
        let Some((pick, spec, segments)) = chosen else {
            tx.commit().await?;
            // Queued points, none leasable (every chain running): idle until a signal.
            self.note_idle(scope, generation, next_expiry.max(now.saturating_add(1)));
            return Ok(None);
        };
        let job_id: i64 = pick.try_get("id")?;
        let owner_id: i64 = pick.try_get("owner_id")?;
        let seq: i64 = sqlx::query_scalar(
            "UPDATE lease_seq SET value = value + 1 WHERE id = 1 RETURNING value",
        )
        .fetch_one(&mut *tx)
        .await?;
        let token = new_lease_token();
        sqlx::query(
            "INSERT INTO leases (seq, token, job_id, holder, worker, seconds, expires_at) \
             VALUES (?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(seq)
        .bind(&token)
        .bind(job_id)
        .bind(holder)
        .bind(worker)
        .bind(i64::try_from(lease_seconds).unwrap_or(i64::MAX))
        .bind(expires)
        .execute(&mut *tx)
        .await?;
        let claimed: Vec<i64> = match &segments {
            None => {
                sqlx::query_scalar(
                    "UPDATE points SET state = 'running', lease_token = ?1, \
                       lease_expires_at = ?2, worker = ?3, attempts = attempts + 1 \
                     WHERE job_id = ?4 AND idx IN (SELECT idx FROM points \
                       WHERE job_id = ?4 AND state = 'queued' ORDER BY idx LIMIT ?5) \
                     RETURNING idx",
                )
                .bind(seq)
                .bind(expires)
                .bind(worker)
                .bind(job_id)
                .bind(i64::try_from(max).unwrap_or(i64::MAX))
                .fetch_all(&mut *tx)
                .await?
            }
            Some(segments) => {
                let wanted: Vec<u64> = segments.iter().flat_map(|s| s.indices.clone()).collect();
                let list = serde_json::to_string(&wanted)
                    .map_err(|e| StoreError::Corrupt(format!("segment list: {e}")))?;
                sqlx::query_scalar(
                    "UPDATE points SET state = 'running', lease_token = ?1, \
                       lease_expires_at = ?2, worker = ?3, attempts = attempts + 1 \
                     WHERE job_id = ?4 AND state = 'queued' \
                       AND idx IN (SELECT value FROM json_each(?5)) \
                     RETURNING idx",
                )
                .bind(seq)
                .bind(expires)
                .bind(worker)
                .bind(job_id)
                .bind(list)
                .fetch_all(&mut *tx)
                .await?
            }
        };
        ledger::record(&mut tx, job_id, Transition::Lease, claimed.len() as i64).await?;
        sqlx::query("UPDATE jobs SET last_leased_at = ? WHERE id = ?")
            .bind(seq)
            .bind(job_id)
            .execute(&mut *tx)
            .await?;
        sqlx::query("UPDATE users SET last_lease_seq = ? WHERE id = ?")
            .bind(seq)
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
            segments: segments.unwrap_or_default(),
            worker: worker.to_owned(),
            seconds: lease_seconds,
        }))
    }

    /// The lease named `token` if `holder` took it and it has not ended (expired and
    /// requeued, or released); None otherwise, whoever else holds it: to anyone but its
    /// holder, a lease does not exist. Its indices are the points it still holds.
    pub async fn lease_of(&self, token: &str, holder: &str) -> Result<Option<Lease>, StoreError> {
        let row =
            sqlx::query("SELECT seq, job_id, holder, worker, seconds FROM leases WHERE token = ?")
                .bind(token)
                .fetch_optional(self.read_pool())
                .await?;
        let Some(row) = row else {
            return Ok(None);
        };
        let owner: String = row.try_get("holder")?;
        if owner != holder {
            return Ok(None);
        }
        let seq: i64 = row.try_get("seq")?;
        let job_id: i64 = row.try_get("job_id")?;
        let indices: Vec<i64> = sqlx::query_scalar(LEASE_POINTS)
            .bind(job_id)
            .bind(seq)
            .fetch_all(self.read_pool())
            .await?;
        let spec = match self.job_spec(job_id).await {
            Ok(spec) => spec,
            // Deleted since: its lease rows went with it.
            Err(StoreError::NotFound) => return Ok(None),
            Err(e) => return Err(e),
        };
        Ok(Some(Lease {
            token: token.to_owned(),
            job_id,
            spec,
            indices: indices.into_iter().map(|i| i as u64).collect(),
            segments: Vec::new(),
            worker: row.try_get("worker")?,
            seconds: row.try_get::<i64, _>("seconds")?.max(0) as u64,
        }))
    }

    /// Extends a lease; false if the token no longer holds (expired and re-leased, or every
    /// point of it already reported).
    pub async fn renew(&self, lease: &Lease, lease_seconds: u64) -> Result<bool, StoreError> {
        let expires = expiry(now_ms(), lease_seconds);
        let mut tx = self.begin_write().await?;
        let Some(seq) = lease_seq(&mut tx, &lease.token).await? else {
            return Ok(false);
        };
        let n = sqlx::query(
            "UPDATE points SET lease_expires_at = ? \
             WHERE job_id = ? AND lease_token = ? AND state = 'running'",
        )
        .bind(expires)
        .bind(lease.job_id)
        .bind(seq)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        sqlx::query("UPDATE leases SET expires_at = MAX(expires_at, ?) WHERE seq = ?")
            .bind(expires)
            .bind(seq)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(n > 0)
    }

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
        let mut tx = self.begin_write().await?;
        let row = sqlx::query("SELECT seq, holder, errors FROM leases WHERE token = ?")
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
        // The results to store, with their seqs in report order; written together below.
        let mut results: Vec<ResultRow<'_>> = Vec::new();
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
                    if !held.remove(&idx) {
                        continue;
                    }
                    let end_state = match outcome {
                        PointOutcome::Continued(_, _, end) => end.as_deref(),
                        _ => None,
                    };
                    result_seq += 1;
                    results.push((
                        idx,
                        result_seq,
                        end_state,
                        trust_of(*index),
                        ResultColumns::from_result(result, *elapsed),
                    ));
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
        stored += results.len();
        let results_stored = !results.is_empty();
        store_results(&mut tx, lease.job_id, seq, &holder, reporter, results).await?;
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

    /// Returns a lease's unfinished points to the queue (no attempt counted).
    pub async fn release(&self, lease: &Lease) -> Result<(), StoreError> {
        let mut tx = self.begin_write().await?;
        let Some(seq) = lease_seq(&mut tx, &lease.token).await? else {
            return Ok(());
        };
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

    /// When the lease named `token` expires (unix milliseconds), if it exists: for diagnosis
    /// and for tests of renewal.
    pub async fn lease_expires_at(&self, token: &str) -> Result<Option<i64>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT expires_at FROM leases WHERE token = ?")
                .bind(token)
                .fetch_optional(self.read_pool())
                .await?,
        )
    }

    /// The leases that have not ended by expiry or release, as (lease sequence number, job
    /// id), in the order they were granted: for diagnosis, and for tests of the lease order.
    pub async fn live_leases(&self) -> Result<Vec<(i64, i64)>, StoreError> {
        let rows = sqlx::query("SELECT seq, job_id FROM leases ORDER BY seq")
            .fetch_all(self.read_pool())
            .await?;
        rows.iter()
            .map(|r| Ok((r.try_get("seq")?, r.try_get("job_id")?)))
            .collect()
    }

    /// The points currently leased, as (job id, index, worker, lease token), for diagnosis.
    pub async fn running_points(&self) -> Result<Vec<(i64, u64, String, String)>, StoreError> {
        let rows = sqlx::query(
            "SELECT p.job_id, p.idx, COALESCE(p.worker, '') AS worker, \
               COALESCE(l.token, '') AS lease_token \
             FROM points p LEFT JOIN leases l ON l.seq = p.lease_token \
             WHERE p.state = 'running' ORDER BY p.job_id, p.idx",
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

#[cfg(test)]
mod plans {
    use super::*;

    /// SQLite's plan of `sql` with `job` and `seq` bound as `?1`, `?2`: one line per step.
    async fn plan(store: &Store, sql: &str, job: i64, seq: i64) -> Vec<String> {
        let rows = sqlx::query(&format!("EXPLAIN QUERY PLAN {sql}"))
            .bind(job)
            .bind(seq)
            .fetch_all(store.read_pool())
            .await
            .unwrap();
        rows.iter().map(|r| r.get("detail")).collect()
    }

    fn spec(n: usize) -> rotorsweep_spec::JobSpec {
        rotorsweep_spec::JobSpec::parse(&format!(
            r#"{{"numerics": {{"discard": 1, "keep": 2, "steps_per_period": 16}},
                "sweep": [{{"param": "s", "start": 0.5, "step": 0.001, "stop": {stop}}}]}}"#,
            stop = 0.5 + 0.001 * (n as f64 - 1.0)
        ))
        .unwrap()
    }

    /// The planner once read a lease's points by walking the whole job in primary-key order
    /// (0.3 s a report on a 250,000-point job): the plan must search points_lease on both
    /// terms and take the order from it (no sort step), without reading the rows.
    #[tokio::test]
    async fn a_lease_lists_its_points_from_its_index() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
        let (alice, _) = store.add_user("alice", false).await.unwrap();
        let job = store.create_job(&alice, &spec(5_000)).await.unwrap().id;
        let lease = store.lease("w", 16, 60).await.unwrap().unwrap();
        let seq: i64 = sqlx::query_scalar("SELECT seq FROM leases WHERE token = ?")
            .bind(&lease.token)
            .fetch_one(store.read_pool())
            .await
            .unwrap();
        let steps = plan(&store, LEASE_POINTS, job, seq).await;
        assert_eq!(
            steps,
            ["SEARCH points USING COVERING INDEX points_lease (job_id=? AND lease_token=?)"],
            "{steps:?}"
        );
        // And the statement finds what the lease holds.
        let found = store
            .lease_of(&lease.token, LOCAL_HOLDER)
            .await
            .unwrap()
            .unwrap();
        assert_eq!(found.indices, lease.indices);
    }
}
