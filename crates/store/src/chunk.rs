//! Leases of a range of points without a row each (migration 0014).
//!
//! A plain job's points that nobody has leased have no row (crate::expand: they begin at
//! `jobs.expanded`). A lease that finds no queued row takes the next of them as one range,
//! `leases.chunk_start .. chunk_stop`, when none of them is in the cache: one row written for
//! the lease, however many points it holds, where claiming points one by one wrote a queued
//! row for each and then moved each to running (a row and four index entries a point, twice).
//! The range's points without a row are the points the lease holds. A reported result inserts
//! its point's row, done ([`insert_done_sql`]), so that every read of results reads rows as
//! before. A lease that ends any other way (expired, released, given back, its holder
//! rejected, an error reported) first has the range's points left without a row written out
//! as its running rows ([`write_out`]), and then ends through the statements every lease's
//! points go through: attempts, retries and failures keep their meaning per point.
//!
//! A range's points were never leased before (they come from the unwritten part), so each has
//! made one attempt, the lease's.

use rotorsweep_spec::JobSpec;
use sqlx::{Row, SqliteConnection};

use crate::cache::{cache_key, CACHE_KEY_LEN};
use crate::db::to_i64;
use crate::points::STORED_COLUMNS;
use crate::{Store, StoreError};

/// The condition, over the candidate origin `c`, that a done point may give its result to a
/// point of another job owned by `?{owner}` (crate::trust): the server's own and verified
/// results with everyone, a result the owner's own worker reported only with the same owner,
/// pool results never.
pub(crate) fn shared_origin(owner: &str) -> String {
    format!(
        "c.state = 'done' AND (c.trust IN ('local', 'verified') \
           OR (c.trust = 'owner' AND c.reporter_id = {owner}))"
    )
}

/// Whether some point whose key is in `keys` ([`crate::cache::keys_of`]) has a result in another job that
/// the cache would give it: if none has, its range may be leased without rows.
pub(crate) async fn any_cached(
    conn: &mut SqliteConnection,
    job_id: i64,
    owner_id: i64,
    keys: &[u8],
) -> Result<bool, StoreError> {
    let n = (keys.len() / CACHE_KEY_LEN) as i64;
    Ok(sqlx::query_scalar(&any_cached_sql())
        .bind(keys)
        .bind(n)
        .bind(job_id)
        .bind(owner_id)
        .fetch_one(&mut *conn)
        .await?)
}

/// The statement of [`any_cached`]: `?1` the keys, `?2` how many, `?3` the job, `?4` its owner.
/// One probe of points_cache_key a key (the plan is held by this module's tests).
pub(crate) fn any_cached_sql() -> String {
    format!(
        "WITH RECURSIVE series(i) AS (SELECT 0 WHERE ?2 > 0 \
             UNION ALL SELECT i + 1 FROM series WHERE i + 1 < ?2) \
         SELECT EXISTS (SELECT 1 FROM series, points AS c \
           WHERE c.cache_key = substr(?1, i * {CACHE_KEY_LEN} + 1, {CACHE_KEY_LEN}) \
             AND c.job_id <> ?3 AND {})",
        shared_origin("?4")
    )
}

/// Gives the lease `seq` the points `from..to` of job `job_id` (`total` points), the next
/// unwritten ones, as its range, and moves the job's `expanded` past them (NULL once that is
/// every point). The caller holds the write transaction and has read `expanded` = `from` in it.
pub(crate) async fn claim_range(
    conn: &mut SqliteConnection,
    job_id: i64,
    seq: i64,
    (from, to, total): (u64, u64, u64),
) -> Result<(), StoreError> {
    sqlx::query("UPDATE leases SET chunk_start = ?, chunk_stop = ? WHERE seq = ?")
        .bind(to_i64(from))
        .bind(to_i64(to))
        .bind(seq)
        .execute(&mut *conn)
        .await?;
    sqlx::query("UPDATE jobs SET expanded = ? WHERE id = ?")
        .bind((to < total).then(|| to_i64(to)))
        .bind(job_id)
        .execute(&mut *conn)
        .await?;
    Ok(())
}

/// The range of the lease `seq`, if it holds one.
pub(crate) async fn range_of(
    conn: &mut SqliteConnection,
    seq: i64,
) -> Result<Option<(i64, i64)>, StoreError> {
    let row = sqlx::query(
        "SELECT chunk_start, chunk_stop FROM leases WHERE seq = ? AND chunk_start IS NOT NULL",
    )
    .bind(seq)
    .fetch_optional(&mut *conn)
    .await?;
    row.map(|r| Ok((r.try_get("chunk_start")?, r.try_get("chunk_stop")?)))
        .transpose()
}

/// The points of `start..stop` of job `job_id` that have no row: those a range still holds.
pub(crate) async fn rowless(
    conn: &mut SqliteConnection,
    job_id: i64,
    (start, stop): (i64, i64),
) -> Result<Vec<i64>, StoreError> {
    let with_rows: Vec<i64> =
        sqlx::query_scalar("SELECT idx FROM points WHERE job_id = ? AND idx >= ? AND idx < ?")
            .bind(job_id)
            .bind(start)
            .bind(stop)
            .fetch_all(&mut *conn)
            .await?;
    let mut with_rows = with_rows.into_iter().peekable();
    let mut out = Vec::new();
    for i in start..stop {
        if with_rows.next_if_eq(&i).is_some() {
            continue;
        }
        out.push(i);
    }
    Ok(out)
}

/// The points the range of the lease `seq` of job `job_id` still holds (none if it has no
/// range), in index order.
pub(crate) async fn range_points(
    conn: &mut SqliteConnection,
    job_id: i64,
    seq: i64,
) -> Result<Vec<i64>, StoreError> {
    match range_of(&mut *conn, seq).await? {
        Some(range) => rowless(conn, job_id, range).await,
        None => Ok(Vec::new()),
    }
}

/// Ends the range of the lease `seq` (every point of it has its row now).
pub(crate) async fn clear_range(conn: &mut SqliteConnection, seq: i64) -> Result<(), StoreError> {
    sqlx::query("UPDATE leases SET chunk_start = NULL, chunk_stop = NULL WHERE seq = ?")
        .bind(seq)
        .execute(&mut *conn)
        .await?;
    Ok(())
}

/// The one parameter (`?1`) of a [`write_out`] condition.
pub(crate) enum Param {
    Int(i64),
    Text(String),
}

/// Writes out the ranges of the leases matched by `condition` (SQL over `leases` with one
/// parameter `?1`): each point of a range without a row gets its row as the lease's running
/// point (its key, the lease's worker and expiry, its one attempt), and the range ends. The
/// leases' points are then all rows, for the statements that end leases. Returns how many
/// rows were written.
pub(crate) async fn write_out(
    store: &Store,
    conn: &mut SqliteConnection,
    condition: &str,
    param: Param,
) -> Result<u64, StoreError> {
    let sql = write_out_sql(condition);
    let q = sqlx::query(&sql);
    let q = match param {
        Param::Int(v) => q.bind(v),
        Param::Text(v) => q.bind(v),
    };
    let leases = q.fetch_all(&mut *conn).await?;
    let mut written = 0u64;
    for lease in &leases {
        let seq: i64 = lease.try_get("seq")?;
        let job_id: i64 = lease.try_get("job_id")?;
        let range = (lease.try_get("chunk_start")?, lease.try_get("chunk_stop")?);
        let points = rowless(&mut *conn, job_id, range).await?;
        if !points.is_empty() {
            let spec = store.spec_on(&mut *conn, job_id).await?;
            let keys = keys_at(&spec, &points);
            let list = serde_json::to_string(&points)
                .map_err(|e| StoreError::Corrupt(format!("range points: {e}")))?;
            // json_each's key of an array element is its position: the place of its key.
            written += sqlx::query(&format!(
                "INSERT INTO points (job_id, idx, state, lease_token, lease_expires_at, worker, \
                   attempts, cache_key) \
                 SELECT ?1, p.value, 'running', ?2, ?3, ?4, 1, \
                   substr(?5, p.key * {CACHE_KEY_LEN} + 1, {CACHE_KEY_LEN}) \
                 FROM json_each(?6) AS p"
            ))
            .bind(job_id)
            .bind(seq)
            .bind(lease.try_get::<i64, _>("expires_at")?)
            .bind(lease.try_get::<String, _>("worker")?)
            .bind(keys)
            .bind(list)
            .execute(&mut *conn)
            .await?
            .rows_affected();
        }
        clear_range(&mut *conn, seq).await?;
    }
    Ok(written)
}

/// The leases [`write_out`] writes out: those with a range that `condition` matches, found
/// from leases_chunk_expiry (0014; in no particular order: sorting by `seq` made SQLite walk
/// every live lease instead).
fn write_out_sql(condition: &str) -> String {
    format!(
        "SELECT seq, job_id, worker, expires_at, chunk_start, chunk_stop FROM leases \
         WHERE chunk_start IS NOT NULL AND {condition}"
    )
}

/// The cache keys of `spec`'s points `points`, one after the other.
pub(crate) fn keys_at(spec: &JobSpec, points: &[i64]) -> Vec<u8> {
    let mut keys = Vec::with_capacity(points.len() * CACHE_KEY_LEN);
    for &i in points {
        keys.extend_from_slice(&cache_key(&spec.point(i.max(0) as usize)));
    }
    keys
}

/// One statement that inserts `rows` results of points a lease's range holds, done: the
/// columns [`crate::points::store_results_sql`] sets on a leased row, and those a row gets
/// when it is claimed (its one attempt, its worker, its key).
///
/// Parameters, in order: for each row its `idx`, `result_seq`, `end_state`, `trust`, the
/// [`STORED_COLUMNS`] ([`crate::points::bind_stored_row`]) and its cache key; then the job,
/// the lease's worker, `completed_by`, `reporter_id`, `reporter`.
pub(crate) fn insert_done_sql(rows: usize) -> String {
    let row = format!("({})", vec!["?"; 5 + STORED_COLUMNS.len()].join(", "));
    let columns = STORED_COLUMNS.join(", ");
    format!(
        "WITH v(idx, result_seq, end_state, trust, {columns}, cache_key) AS (VALUES {values}) \
         INSERT INTO points (job_id, idx, state, attempts, worker, completed_by, reporter_id, \
           reporter, result_seq, end_state, trust, cache_key, {columns}) \
         SELECT ?, v.idx, 'done', 1, ?, ?, ?, ?, v.result_seq, v.end_state, v.trust, \
           v.cache_key, {v_columns} FROM v",
        values = vec![row; rows].join(", "),
        v_columns = STORED_COLUMNS
            .iter()
            .map(|c| format!("v.{c}"))
            .collect::<Vec<_>>()
            .join(", "),
    )
}

impl Store {
    /// How many points the ranges of job `job_id`'s leases hold (running points without a
    /// row), for [`Store::recount`].
    pub(crate) async fn range_running(
        &self,
        conn: &mut SqliteConnection,
        job_id: i64,
    ) -> Result<u64, StoreError> {
        let n: i64 = sqlx::query_scalar(
            "SELECT COALESCE(SUM(l.chunk_stop - l.chunk_start - (SELECT COUNT(*) FROM points p \
               WHERE p.job_id = l.job_id AND p.idx >= l.chunk_start AND p.idx < l.chunk_stop)), 0) \
             FROM leases l WHERE l.job_id = ? AND l.chunk_start IS NOT NULL",
        )
        .bind(job_id)
        .fetch_one(&mut *conn)
        .await?;
        Ok(n.max(0) as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cache probe of a range must find each key from points_cache_key, never scan points.
    #[tokio::test]
    async fn a_range_probes_the_key_index() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
        let binds = [Some(0), Some(3), Some(1), Some(1)];
        let steps = crate::db::query_plan(&store, &any_cached_sql(), &binds).await;
        assert!(
            steps
                .iter()
                .any(|s| s.contains("USING INDEX points_cache_key (cache_key=?)")),
            "{steps:?}"
        );
        assert!(!steps.iter().any(|s| s == "SCAN c"), "{steps:?}");
    }

    /// Every lease attempt writes out the expired ranges first: the plan must search the
    /// ranges' expiry index, not read every live lease (10,000 leases of one point took
    /// 30 ms each when it did).
    #[tokio::test]
    async fn expired_ranges_are_found_from_their_index() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
        let sql = write_out_sql("expires_at <= ?1");
        let steps = crate::db::query_plan(&store, &sql, &[Some(0)]).await;
        assert_eq!(
            steps,
            ["SEARCH leases USING INDEX leases_chunk_expiry (expires_at<?)"],
            "{steps:?}"
        );
    }

    #[test]
    fn the_insert_binds_every_row_and_names_each_stored_column_in_its_three_places() {
        for rows in [1, 5, 256] {
            let sql = insert_done_sql(rows);
            assert_eq!(
                sql.matches('?').count(),
                rows * (5 + STORED_COLUMNS.len()) + 5,
                "{sql}"
            );
            for c in STORED_COLUMNS {
                assert_eq!(crate::points::word_count(&sql, c), 3, "{c} in {sql}");
            }
        }
    }
}
