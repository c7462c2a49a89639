//! A plain job's points without rows until they are needed (migrations 0013, 0014).
//!
//! Creating a job once inserted a row for each of its points, with its random cache key into
//! `points_cache_key`, and looked each key up in the cache, all in the creating transaction: a
//! job of a million points held the one writer for tens of seconds (37 s on a 2-core machine),
//! and no report of anyone's was stored meanwhile. Now a plain job's points from
//! `jobs.expanded` on are queued without a row. Rows are written a slice at a time where the
//! cache serves a slice's points: by the creation for its first [`EXPAND_SLICE`], by the
//! server's expander ([`Store::expand_next`], between any other writes, while the job has fewer
//! than [`EXPAND_AHEAD`] queued rows, so that a resubmitted job is served whole without a
//! worker) and by a lease that finds some of its next points in the cache
//! ([`Store::extend_lease`]). The points the cache does not serve are taken by leases as
//! ranges without rows (crate::chunk), and get their rows as they are reported.
//!
//! What stays true: the job counters count an unwritten point as queued (so progress, quotas
//! and the job's state are as before), a lease still takes the lowest queued indices (every
//! unwritten index is above every written one), a cached result found later takes completion
//! numbers above every result already readable (the cursor of `results_since` misses nothing),
//! and a slice is one transaction (a crash leaves the job's rows and ranges below `expanded`,
//! and nothing above it). Continuation and refine jobs are written whole at creation: their
//! chains and rounds read every point's row.

use rotorsweep_spec::JobSpec;
use sqlx::{Row, SqliteConnection};

use crate::cache::{keys_of, CACHE_KEY_LEN};
use crate::chunk::{any_cached, claim_range, shared_origin};
use crate::db::to_i64;
use crate::ledger;
use crate::points::set_result_from;
use crate::{Store, StoreError};

/// The points whose rows one transaction writes: 80-250 ms of the writer on a loaded 2-core
/// machine (rows and their random cache keys, 20-25 us a point; the cache lookups, about 8),
/// the most a report waits behind a slice (`create_job_time` example). A job this small whose
/// points the cache serves in part is written whole when it is created.
pub const EXPAND_SLICE: u64 = 4_096;

/// The expander writes a job's next slice only while fewer of its points than this are queued
/// with a row: it takes the cache as far as it serves, but it does not spend the writer on the
/// queued rows of slices the cache serves in part beyond what leases need soon (a job of ten
/// million points would otherwise take minutes of the writer from everyone's reports).
pub const EXPAND_AHEAD: u64 = 16 * EXPAND_SLICE;

/// How long the expander trusts that a job's next slice has no cache hit: another job's
/// results stored since may be hits. A probe is a key's hash and an index probe a point of
/// the slice, off the writer.
const PROBE_AGAIN: std::time::Duration = std::time::Duration::from_secs(5);

/// Most points a lease writes while it looks for points to claim: a lease of a job whose
/// next points are all in the cache writes slices until it finds work, but not without end.
const LEASE_EXPAND_MAX: u64 = 4 * EXPAND_SLICE;

/// The statement that copies, into every point `?3 <= idx < ?4` of job ?1 whose key equals a
/// done point's, that point's result and where it came from. The origin is a computed point
/// when there is one (the oldest job's), so that `source` names the job that computed it; the
/// key's index (every keyed point, migration 0011) makes each lookup one probe, the done ones
/// read from it. A cached point's completion number is `?5` (the job's counter when the slice
/// is written, crate::expand) plus its place in the slice, plus one: unique in the job and
/// above every result readable before; at creation its index + 1. The points computed later
/// number on from the job's counter, set above them.
///
/// Only trusted results are shared (crate::trust): the server's own and verified ones with
/// everyone, a result the owner's own worker reported only with the same owner (`?2`), pool
/// results never. A copy keeps its origin's provenance (worker, reporter, trust, holder), so
/// that a catch of its reporter finds the copy too.
pub(crate) fn cache_fill_sql() -> String {
    format!(
        "UPDATE points AS p SET state = 'done', {}, \
         source_job = COALESCE(o.source_job, o.job_id), source_idx = COALESCE(o.source_idx, o.idx), \
         worker = o.worker, completed_by = o.completed_by, reporter_id = o.reporter_id, \
         reporter = o.reporter, trust = o.trust, \
         result_seq = ?5 + p.idx - ?3 + 1 \
         FROM points AS o \
         WHERE p.job_id = ?1 AND p.idx >= ?3 AND p.idx < ?4 \
           AND o.rowid = (SELECT c.rowid FROM points AS c \
             WHERE c.cache_key = p.cache_key AND c.job_id <> ?1 AND {} \
             ORDER BY c.source_job IS NOT NULL, c.job_id, c.idx LIMIT 1)",
        set_result_from("o"),
        shared_origin("?2")
    )
}

/// Whether the rows of `spec`'s points may be written after its creation: a plain job's
/// (continuation chains and refinement rounds read every point's row).
pub(crate) fn expands_later(spec: &JobSpec) -> bool {
    spec.continuation().is_none() && spec.refine().is_none()
}

/// Writes the rows of points `from..to` of job `job_id` (owned by `owner_id`; `total` points)
/// with their cache `keys` ([`keys_of`]), gives each the result the cache holds for it, moves
/// the job's counters by the hits and its `expanded` to `to` (NULL once that is every point).
/// Returns the cache hits. The caller holds the write transaction and has checked that
/// `expanded` is `from` in it.
pub(crate) async fn write_slice(
    conn: &mut SqliteConnection,
    job_id: i64,
    owner_id: i64,
    (from, to, total): (u64, u64, u64),
    keys: &[u8],
) -> Result<i64, StoreError> {
    // The rows come from a series inside SQLite, each key cut from one blob of them all: one
    // statement and one bound value whatever the slice's size.
    sqlx::query(
        "INSERT INTO points (job_id, idx, cache_key) \
         WITH RECURSIVE series(i) AS (SELECT ?2 WHERE ?2 < ?3 \
             UNION ALL SELECT i + 1 FROM series WHERE i + 1 < ?3) \
         SELECT ?1, i, substr(?4, (i - ?2) * ?5 + 1, ?5) FROM series",
    )
    .bind(job_id)
    .bind(to_i64(from))
    .bind(to_i64(to))
    .bind(keys)
    .bind(CACHE_KEY_LEN as i64)
    .execute(&mut *conn)
    .await?;
    // A hit's completion number comes after every result of the job readable now, so that a
    // reader at the job's cursor finds it (at creation: the index + 1, as ever).
    let base: i64 = sqlx::query_scalar("SELECT result_seq FROM jobs WHERE id = ?")
        .bind(job_id)
        .fetch_one(&mut *conn)
        .await?;
    let hits = sqlx::query(&cache_fill_sql())
        .bind(job_id)
        .bind(owner_id)
        .bind(to_i64(from))
        .bind(to_i64(to))
        .bind(base)
        .execute(&mut *conn)
        .await?
        .rows_affected() as i64;
    ledger::record_cached(&mut *conn, job_id, hits, from > 0).await?;
    sqlx::query("UPDATE jobs SET expanded = ? WHERE id = ?")
        .bind((to < total).then(|| to_i64(to)))
        .bind(job_id)
        .execute(&mut *conn)
        .await?;
    Ok(hits)
}

/// Where job `job_id`'s unwritten points begin and how many it has, if some are unwritten.
async fn unwritten(
    conn: &mut SqliteConnection,
    job_id: i64,
) -> Result<Option<(u64, u64)>, StoreError> {
    let row = sqlx::query("SELECT expanded, total FROM jobs WHERE id = ?")
        .bind(job_id)
        .fetch_optional(&mut *conn)
        .await?;
    let Some(row) = row else {
        return Ok(None);
    };
    let expanded: Option<i64> = row.try_get("expanded")?;
    let total: i64 = row.try_get("total")?;
    Ok(expanded.map(|e| (e.max(0) as u64, total.max(0) as u64)))
}

/// What a lease found past a job's written points ([`Store::extend_lease`]).
pub(crate) enum Extension {
    /// Nothing more to claim: every point is written or leased, or this lease has written
    /// [`LEASE_EXPAND_MAX`] points looking for work.
    Nothing,
    /// Rows written (some from the cache): the lease claims the queued ones among them.
    Rows,
    /// The points `from..to`, none in the cache, are the lease's range now (crate::chunk).
    Range(u64, u64),
}

impl Store {
    /// In a lease's write transaction (the lease `seq` of job `job_id`, owned by `owner_id`):
    /// what the lease takes past the job's written points, if it has unwritten ones. The next
    /// `want` of them become the lease's range when the cache has none of them (crate::chunk);
    /// else their rows are written with what the cache gives them (a slice of at least a
    /// thousand, so that small leases do not write a slice each), for the lease to claim the
    /// rest, until this lease has written [`LEASE_EXPAND_MAX`] (`written` so far, moved).
    pub(crate) async fn extend_lease(
        &self,
        conn: &mut SqliteConnection,
        (job_id, owner_id, seq): (i64, i64, i64),
        spec: &JobSpec,
        want: u64,
        written: &mut u64,
    ) -> Result<Extension, StoreError> {
        let Some((from, total)) = unwritten(&mut *conn, job_id).await? else {
            return Ok(Extension::Nothing);
        };
        // The range's keys, hashed with the writer held (about a microsecond a point): only
        // the range's, since a range is what a lease takes nearly always; the larger slice
        // written instead when the cache has some of it hashes its own (a lease of 256 had
        // hashed 1,024 keys, four a leased point).
        let to = total.min(from + want.max(1));
        let keys = keys_of(spec, from, to);
        if !any_cached(&mut *conn, job_id, owner_id, &keys).await? {
            claim_range(&mut *conn, job_id, seq, (from, to, total)).await?;
            self.count_cache(0, to - from);
            return Ok(Extension::Range(from, to));
        }
        if *written >= LEASE_EXPAND_MAX {
            return Ok(Extension::Nothing);
        }
        let range_to = to;
        let to = total.min(from + want.clamp(1024, EXPAND_SLICE));
        let keys = if to == range_to {
            keys
        } else {
            keys_of(spec, from, to)
        };
        let hits = write_slice(conn, job_id, owner_id, (from, to, total), &keys).await?;
        self.count_cache(hits as u64, to - from - hits as u64);
        *written += to - from;
        Ok(Extension::Rows)
    }

    /// Writes the next slice of [`EXPAND_SLICE`] point rows of the oldest job whose next
    /// unwritten points the cache serves in part (not a cancelled job's: its points never
    /// run; not while the job has [`EXPAND_AHEAD`] queued rows), in a write transaction of its
    /// own, the keys hashed and the cache probed before it, off the writer. Points the cache
    /// does not serve are left to leases, which take them as ranges without rows
    /// (crate::chunk); a job whose next slice had no hit is probed again only once its
    /// unwritten part has moved. Returns how many points it wrote: 0 when no job needs any
    /// now. The server calls it until then, between any other writes, and again on the work
    /// signal or a second later.
    pub async fn expand_next(&self) -> Result<u64, StoreError> {
        let rows = sqlx::query(
            "SELECT id, owner_id, expanded, total FROM jobs \
             WHERE expanded IS NOT NULL AND (flag IS NULL OR flag <> 'cancelled') \
               AND queued - (total - expanded) < ? \
             ORDER BY id LIMIT 64",
        )
        .bind(to_i64(EXPAND_AHEAD))
        .fetch_all(self.read_pool())
        .await?;
        for row in &rows {
            let job_id: i64 = row.try_get("id")?;
            let owner_id: i64 = row.try_get("owner_id")?;
            let from = row.try_get::<i64, _>("expanded")?.max(0) as u64;
            let total = row.try_get::<i64, _>("total")?.max(0) as u64;
            if self.probed_without_hit(job_id, from) {
                continue;
            }
            let to = total.min(from + EXPAND_SLICE);
            let spec = match self.job_spec(job_id).await {
                Ok(spec) => spec,
                Err(StoreError::NotFound) => continue,
                Err(e) => return Err(e),
            };
            let keys = tokio::task::spawn_blocking(move || keys_of(&spec, from, to))
                .await
                .map_err(|e| StoreError::Corrupt(format!("hashing the points' keys: {e}")))?;
            let mut conn = self.read_pool().acquire().await?;
            if !any_cached(&mut conn, job_id, owner_id, &keys).await? {
                self.note_probed_without_hit(job_id, from);
                continue;
            }
            drop(conn);
            let mut tx = self.begin_write().await?;
            // A lease may have taken the slice meanwhile, or the job gone: then this one is
            // someone else's work, and the next call finds the job's new end.
            if unwritten(&mut tx, job_id).await? != Some((from, total)) {
                tx.commit().await?;
                return Ok(to - from);
            }
            let hits = write_slice(&mut tx, job_id, owner_id, (from, to, total), &keys).await?;
            tx.commit().await?;
            self.count_cache(hits as u64, to - from - hits as u64);
            return Ok(to - from);
        }
        Ok(0)
    }

    /// Whether the expander found no cache hit in job `job_id`'s slice at `from` less than
    /// [`PROBE_AGAIN`] ago (results computed since, by other jobs, may be hits now).
    fn probed_without_hit(&self, job_id: i64, from: u64) -> bool {
        let memo = self.inner.probed.lock().unwrap_or_else(|e| e.into_inner());
        memo.get(&job_id)
            .is_some_and(|&(at, when)| at == from && when.elapsed() < PROBE_AGAIN)
    }

    /// Records that job `job_id`'s slice at `from` had no cache hit.
    fn note_probed_without_hit(&self, job_id: i64, from: u64) {
        let mut memo = self.inner.probed.lock().unwrap_or_else(|e| e.into_inner());
        // One entry a job still being written; finished and deleted jobs' entries are
        // dropped all at once past a bound.
        if memo.len() >= 10_000 {
            memo.clear();
        }
        memo.insert(job_id, (from, std::time::Instant::now()));
    }
}

#[cfg(test)]
mod plans {
    use super::cache_fill_sql;
    use crate::Store;

    /// A cache fill probes the key's index once a point (migration 0011 made it cover every
    /// keyed point, so that storing a result does not write it): the plan must search
    /// points_cache_key by key, never scan points for the origin.
    #[tokio::test]
    async fn a_cache_fill_probes_the_key_index() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
        let (alice, _) = store.add_user("alice", false).await.unwrap();
        let spec = rotorsweep_spec::JobSpec::parse(
            r#"{"numerics": {"discard": 1, "keep": 2, "steps_per_period": 16},
                "sweep": [{"param": "s", "start": 0.5, "step": 0.001, "stop": 0.6}]}"#,
        )
        .unwrap();
        let job = store.create_job(&alice, &spec).await.unwrap().id;
        let binds = [Some(job), Some(alice.id), Some(0), Some(101), Some(0)];
        let steps = crate::db::query_plan(&store, &cache_fill_sql(), &binds).await;
        assert!(
            steps
                .iter()
                .any(|s| s.contains("USING INDEX points_cache_key (cache_key=?)")),
            "{steps:?}"
        );
        assert!(!steps.iter().any(|s| s.starts_with("SCAN")), "{steps:?}");
    }
}
