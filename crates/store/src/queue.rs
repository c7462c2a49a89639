//! The queue: leasing and renewing points (storing reports: crate::report; points back to
//! the queue: crate::reclaim; the fence of a lease: crate::fence).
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

use std::sync::Arc;

use rand::RngCore;
use rotorsweep_lease::Segment;
use rotorsweep_spec::JobSpec;
use sqlx::{Row, SqliteConnection};

use crate::chunk::range_points;
use crate::db::{now_ms, to_i64};
use crate::expand::Extension;
use crate::fence::{expiry, lease_seq, LEASE_POINTS};
use crate::ledger::{self, Transition};
use crate::reclaim::requeue_expired_on;
use crate::trust::LeaseScope;
use crate::{Lease, Store, StoreError};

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

/// Whether a job in scope (`?1`: its owner, NULL: any) has queued points, and the earliest
/// lease expiry (of a running point's row or of a lease's range, crate::chunk): what every
/// lease attempt and idle poll reads first. Every term comes from an index (jobs_with_work
/// of 0013, points_running, leases_chunk_expiry of 0014), not from every job the server ran.
const MAY_HAVE_WORK: &str = "SELECT EXISTS (SELECT 1 FROM jobs WHERE flag IS NULL AND queued > 0 \
         AND (?1 IS NULL OR owner_id = ?1)) AS queued, \
       MIN(COALESCE((SELECT MIN(lease_expires_at) FROM points WHERE state = 'running'), \
                    9223372036854775807), \
           COALESCE((SELECT MIN(expires_at) FROM leases WHERE chunk_start IS NOT NULL), \
                    9223372036854775807)) AS next_expiry";

/// The candidate jobs of a lease in lease order (the user whose last lease is oldest, then
/// priority, then age), from jobs_with_work.
const PICK_JOBS: &str = "SELECT j.id, j.owner_id FROM jobs j JOIN users u ON u.id = j.owner_id \
     WHERE j.flag IS NULL AND j.queued > 0 AND (?1 IS NULL OR j.owner_id = ?1) \
     ORDER BY u.last_lease_seq, u.id, j.priority DESC, j.id LIMIT 64";

/// The job a lease attempt takes its points from ([`Store::pick_job`]).
struct Pick {
    job_id: i64,
    owner_id: i64,
    spec: Arc<JobSpec>,
    /// For a continuation job, the chain segments to claim; None: the lowest queued indices.
    segments: Option<Vec<Segment>>,
}

/// The owner a lease scope limits the jobs to (None: any user's).
fn scope_owner(scope: LeaseScope) -> Option<i64> {
    match scope {
        LeaseScope::Any => None,
        LeaseScope::Owner(id) => Some(id),
    }
}

/// Opens a lease of `pick`'s job for `holder`: a fresh fencing `seq` from the lease sequence
/// and a new random token, in `leases`. Returns both.
async fn open_lease(
    tx: &mut SqliteConnection,
    pick: &Pick,
    holder: &str,
    worker: &str,
    lease_seconds: u64,
    expires: i64,
) -> Result<(i64, String), StoreError> {
    let seq: i64 =
        sqlx::query_scalar("UPDATE lease_seq SET value = value + 1 WHERE id = 1 RETURNING value")
            .fetch_one(&mut *tx)
            .await?;
    let token = new_lease_token();
    sqlx::query(
        "INSERT INTO leases (seq, token, job_id, holder, worker, seconds, expires_at) \
         VALUES (?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(seq)
    .bind(&token)
    .bind(pick.job_id)
    .bind(holder)
    .bind(worker)
    .bind(i64::try_from(lease_seconds).unwrap_or(i64::MAX))
    .bind(expires)
    .execute(&mut *tx)
    .await?;
    Ok((seq, token))
}

/// The statement that claims queued points of job `?4` for the lease `?1` (expiry `?2`, worker
/// `?3`, an attempt counted each): those whose index is in `$points`, a subquery. Returns their
/// indices.
macro_rules! claim_sql {
    ($points:literal) => {
        concat!(
            "UPDATE points SET state = 'running', lease_token = ?1, ",
            "lease_expires_at = ?2, worker = ?3, attempts = attempts + 1 ",
            "WHERE job_id = ?4 AND state = 'queued' AND idx IN ",
            $points,
            " RETURNING idx"
        )
    };
}

/// Claims the lowest `max` queued indices of `pick`'s job for the lease `seq` (an attempt
/// counted each). Returns their indices.
async fn claim_lowest(
    tx: &mut SqliteConnection,
    pick: &Pick,
    seq: i64,
    expires: i64,
    worker: &str,
    max: usize,
) -> Result<Vec<i64>, StoreError> {
    Ok(sqlx::query_scalar(claim_sql!(
        "(SELECT idx FROM points WHERE job_id = ?4 AND state = 'queued' ORDER BY idx LIMIT ?5)"
    ))
    .bind(seq)
    .bind(expires)
    .bind(worker)
    .bind(pick.job_id)
    .bind(i64::try_from(max).unwrap_or(i64::MAX))
    .fetch_all(&mut *tx)
    .await?)
}

/// Claims the points of the lease `seq` (an attempt counted each): the chain segments of a
/// continuation job, or else the job's lowest `max` queued indices, going on past its written
/// points when they are too few (crate::expand): the next unwritten ones become the lease's
/// range when the cache has none of them (crate::chunk), else their rows are written first.
/// Every unwritten index is above every written one, so they are still the lowest. Returns
/// their indices, and whether rows were written.
async fn claim_points(
    store: &Store,
    tx: &mut SqliteConnection,
    pick: &Pick,
    seq: i64,
    expires: i64,
    worker: &str,
    max: usize,
) -> Result<(Vec<i64>, bool), StoreError> {
    Ok(match &pick.segments {
        None => {
            let mut claimed = claim_lowest(tx, pick, seq, expires, worker, max).await?;
            let mut written = 0u64;
            while claimed.len() < max {
                let want = (max - claimed.len()) as u64;
                let job = (pick.job_id, pick.owner_id, seq);
                match store
                    .extend_lease(tx, job, &pick.spec, want, &mut written)
                    .await?
                {
                    Extension::Nothing => break,
                    Extension::Range(from, to) => {
                        claimed.extend(to_i64(from)..to_i64(to));
                        break;
                    }
                    Extension::Rows => {
                        let more = max - claimed.len();
                        claimed.extend(claim_lowest(tx, pick, seq, expires, worker, more).await?);
                    }
                }
            }
            (claimed, written > 0)
        }
        Some(segments) => {
            let wanted: Vec<u64> = segments.iter().flat_map(|s| s.indices.clone()).collect();
            let list = serde_json::to_string(&wanted)
                .map_err(|e| StoreError::Corrupt(format!("segment list: {e}")))?;
            let claimed = sqlx::query_scalar(claim_sql!("(SELECT value FROM json_each(?5))"))
                .bind(seq)
                .bind(expires)
                .bind(worker)
                .bind(pick.job_id)
                .bind(list)
                .fetch_all(&mut *tx)
                .await?;
            (claimed, false)
        }
    })
}

/// Records a lease of `claimed` points: the job's counters, and the lease order (the job's
/// and its owner's last lease, which the round robin between users reads).
async fn record_lease(
    tx: &mut SqliteConnection,
    pick: &Pick,
    seq: i64,
    claimed: usize,
) -> Result<(), StoreError> {
    ledger::record(&mut *tx, pick.job_id, Transition::Lease, claimed as i64).await?;
    sqlx::query("UPDATE jobs SET last_leased_at = ? WHERE id = ?")
        .bind(seq)
        .bind(pick.job_id)
        .execute(&mut *tx)
        .await?;
    sqlx::query("UPDATE users SET last_lease_seq = ? WHERE id = ?")
        .bind(seq)
        .bind(pick.owner_id)
        .execute(&mut *tx)
        .await?;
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
        let Some(next_expiry) = self.may_have_work(scope, generation, now).await? else {
            return Ok(None);
        };
        let mut tx = self.begin_write().await?;
        requeue_expired_on(self, &mut tx, now).await?;
        let Some(pick) = self.pick_job(&mut tx, scope, max).await? else {
            tx.commit().await?;
            // Queued points, none leasable (every chain running): idle until a signal.
            self.note_idle(scope, generation, next_expiry.max(now.saturating_add(1)));
            return Ok(None);
        };
        let (seq, token) =
            open_lease(&mut tx, &pick, holder, worker, lease_seconds, expires).await?;
        let (claimed, expanded) =
            claim_points(self, &mut tx, &pick, seq, expires, worker, max).await?;
        record_lease(&mut tx, &pick, seq, claimed.len()).await?;
        tx.commit().await?;
        if claimed.is_empty() {
            // Rows written that all took cached results (the job may be done now; the next
            // attempt writes on), or else the counter said queued but no row was: the counters
            // are off. Either way no work rather than an empty lease.
            if !expanded {
                tracing::warn!(
                    job_id = pick.job_id,
                    "job counter says queued but no queued point was found"
                );
            }
            return Ok(None);
        }
        let mut indices: Vec<u64> = claimed.into_iter().map(|i| i as u64).collect();
        indices.sort_unstable();
        Ok(Some(Lease {
            token,
            job_id: pick.job_id,
            spec: pick.spec,
            indices,
            segments: pick.segments.unwrap_or_default(),
            worker: worker.to_owned(),
            seconds: lease_seconds,
        }))
    }

    /// The cheap answers of a lease attempt: None ("no work", noted for the scope) when an
    /// attempt of `scope` found nothing since the last work signal, or when one read finds no
    /// job in scope with queued points and no lease expired; else the earliest lease expiry
    /// (unix ms; i64::MAX: none), and the attempt goes on to the writer.
    async fn may_have_work(
        &self,
        scope: LeaseScope,
        generation: u64,
        now: i64,
    ) -> Result<Option<i64>, StoreError> {
        if self.known_idle(scope, generation, now) {
            return Ok(None);
        }
        let row = sqlx::query(MAY_HAVE_WORK)
            .bind(scope_owner(scope))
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
        Ok(Some(next_expiry))
    }

    /// The job to lease from, in the writer's transaction: the first candidate in lease order
    /// (the user whose last lease is oldest, then priority, then age) that has something to
    /// lease. A continuation job whose chains are all running has queued points but nothing
    /// to lease, and is passed over for the next. None: nothing leasable.
    async fn pick_job(
        &self,
        tx: &mut SqliteConnection,
        scope: LeaseScope,
        max: usize,
    ) -> Result<Option<Pick>, StoreError> {
        let picks = sqlx::query(PICK_JOBS)
            .bind(scope_owner(scope))
            .fetch_all(&mut *tx)
            .await?;
        for row in &picks {
            let job_id: i64 = row.try_get("id")?;
            let owner_id: i64 = row.try_get("owner_id")?;
            // The spec before claiming: a spec that cannot be read leases nothing.
            let spec = self.spec_on(&mut *tx, job_id).await?;
            let segments = if spec.continuation().is_none() {
                None
            } else {
                let segments = leasable_segments(&mut *tx, job_id, max).await?;
                if segments.is_empty() {
                    continue;
                }
                Some(segments)
            };
            return Ok(Some(Pick {
                job_id,
                owner_id,
                spec,
                segments,
            }));
        }
        Ok(None)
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
        let mut conn = self.read_pool().acquire().await?;
        let mut indices: Vec<i64> = sqlx::query_scalar(LEASE_POINTS)
            .bind(job_id)
            .bind(seq)
            .fetch_all(&mut *conn)
            .await?;
        indices.extend(range_points(&mut conn, job_id, seq).await?);
        indices.sort_unstable();
        drop(conn);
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
        // A range ends once every point of it has a row: while it lasts it holds points.
        let ranged = crate::chunk::range_of(&mut tx, seq).await?.is_some();
        tx.commit().await?;
        Ok(n > 0 || ranged)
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

    /// The points currently leased, as (job id, index, worker, lease token), in job and index
    /// order, for diagnosis: running rows and the points leases hold as ranges.
    pub async fn running_points(&self) -> Result<Vec<(i64, u64, String, String)>, StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        let rows = sqlx::query(
            "SELECT p.job_id, p.idx, COALESCE(p.worker, '') AS worker, \
               COALESCE(l.token, '') AS lease_token \
             FROM points p LEFT JOIN leases l ON l.seq = p.lease_token \
             WHERE p.state = 'running' ORDER BY p.job_id, p.idx",
        )
        .fetch_all(&mut *conn)
        .await?;
        let mut out = rows
            .iter()
            .map(|r| {
                Ok((
                    r.try_get("job_id")?,
                    r.try_get::<i64, _>("idx")? as u64,
                    r.try_get("worker")?,
                    r.try_get("lease_token")?,
                ))
            })
            .collect::<Result<Vec<_>, StoreError>>()?;
        let ranges = sqlx::query(
            "SELECT seq, job_id, worker, token FROM leases WHERE chunk_start IS NOT NULL",
        )
        .fetch_all(&mut *conn)
        .await?;
        for r in &ranges {
            let job_id: i64 = r.try_get("job_id")?;
            let worker: String = r.try_get("worker")?;
            let token: String = r.try_get("token")?;
            for idx in range_points(&mut conn, job_id, r.try_get("seq")?).await? {
                out.push((job_id, idx as u64, worker.clone(), token.clone()));
            }
        }
        out.sort();
        Ok(out)
    }
}

#[cfg(test)]
mod plans {
    use super::{MAY_HAVE_WORK, PICK_JOBS};
    use crate::Store;

    /// Lease attempts once read every job the server ever ran (with 10,000 finished jobs,
    /// 2.5-3 ms an idle poll, 10-14 ms a lease of 16: the lease_time example): both queries
    /// must find the jobs with work from jobs_with_work, for any user and for one.
    #[tokio::test]
    async fn lease_attempts_find_the_jobs_with_work_from_their_index() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
        for sql in [MAY_HAVE_WORK, PICK_JOBS] {
            for owner in [None, Some(1i64)] {
                let steps = crate::db::query_plan(&store, sql, &[owner]).await;
                assert!(
                    steps.iter().any(|s| s.contains("jobs_with_work")),
                    "{sql}: {steps:?}"
                );
                assert!(
                    !steps.iter().any(|s| s == "SCAN jobs" || s == "SCAN j"),
                    "{sql}: {steps:?}"
                );
            }
        }
    }
}
