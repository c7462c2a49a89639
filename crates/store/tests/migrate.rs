//! A database of the schema before chunk records (migrations 0001..0011, results in their
//! points' columns), written as that schema's store wrote it, opened by this store: it migrates
//! (nothing rewritten), serves the old results bitwise, serves a cached copy of them, stores new
//! results as records beside them, and deletes a job's records only once no copy names them.
//! Its cache keys, of the first format, are rewritten in the second (0016) before the cache
//! serves them, and a key that is not its point's is cleared rather than rewritten.

mod support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use rotorsweep_kernel::compute_point;
use rotorsweep_store::codec::{ResultColumns, StoredF64};
use rotorsweep_store::{
    cache_key, legacy_cache_key, results_bitwise_eq, PointSource, Store, StoredOutcome,
};
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
use support::{computed, spec};

/// The migrations of the schema before 0012, copied into `dir`.
fn previous_migrations(dir: &Path) {
    let all = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../migrations");
    std::fs::create_dir_all(dir).unwrap();
    for entry in std::fs::read_dir(all).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_owned();
        let version: u32 = name[..4].parse().unwrap_or(u32::MAX);
        if name.ends_with(".sql") && version <= 11 {
            std::fs::copy(&path, dir.join(&name)).unwrap();
        }
    }
}

/// Writes, in the 0011 schema, a user and a finished job of `spec` whose results sit in their
/// rows' columns, as the store of that schema left them. Returns the job id.
async fn old_database(db: &Path, migrations: &Path, spec: &rotorsweep_spec::JobSpec) -> i64 {
    let options = SqliteConnectOptions::new()
        .filename(db)
        .create_if_missing(true);
    let pool = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(options)
        .await
        .unwrap();
    let migrator = sqlx::migrate::Migrator::new(migrations).await.unwrap();
    assert_eq!(migrator.iter().count(), 11);
    migrator.run(&pool).await.unwrap();
    let owner: i64 = sqlx::query_scalar(
        "INSERT INTO users (name, created_at) VALUES ('alice', '2026-12-01T00:00:00Z') \
         RETURNING id",
    )
    .fetch_one(&pool)
    .await
    .unwrap();
    let n = spec.point_count() as i64;
    let job: i64 = sqlx::query_scalar(
        "INSERT INTO jobs (owner_id, spec_json, total, done, queued, created_at, updated_at, \
           result_seq) VALUES (?, ?, ?, ?, 0, '2026-12-01T00:00:00Z', '2026-12-01T00:00:00Z', ?) \
         RETURNING id",
    )
    .bind(owner)
    .bind(spec.to_json())
    .bind(n)
    .bind(n)
    .bind(n)
    .fetch_one(&pool)
    .await
    .unwrap();
    for i in 0..spec.point_count() {
        let r = compute_point(&spec.point(i));
        let c = ResultColumns::from_result(&r, Duration::from_micros(100 + i as u64));
        sqlx::query(
            "INSERT INTO points (job_id, idx, state, worker, attempts, status, diverged_period, \
               regime_kind, regime_period, best_period, best_residual, stretching, regime_lle, \
               lle, max_r, rub_fraction, compute_ns, poincare_rows, poincare, result_seq, \
               completed_by, cache_key, trust) \
             VALUES (?, ?, 'done', 'local-0', 1, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, \
               'local-0', ?, 'local')",
        )
        .bind(job)
        .bind(i as i64)
        .bind(c.status)
        .bind(c.diverged_period)
        .bind(c.regime_kind)
        .bind(c.regime_period)
        .bind(c.best_period)
        .bind(c.best_residual.map(StoredF64))
        .bind(c.stretching.map(StoredF64))
        .bind(c.regime_lle.map(StoredF64))
        .bind(c.lle.map(StoredF64))
        .bind(StoredF64(c.max_r))
        .bind(StoredF64(c.rub_fraction))
        .bind(c.compute_ns)
        .bind(c.poincare_rows)
        .bind(c.poincare)
        .bind(i as i64 + 1)
        .bind(legacy_cache_key(&spec.point(i)).to_vec())
        .execute(&pool)
        .await
        .unwrap();
    }
    pool.close().await;
    job
}

/// A database of the 0011 schema in a new temporary directory, holding a finished job of
/// `spec(n)` (`old_database`): the directory, the file, the spec and the job's id.
async fn old_db(n: usize) -> (tempfile::TempDir, PathBuf, rotorsweep_spec::JobSpec, i64) {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("old.db");
    let migrations = dir.path().join("migrations-0011");
    previous_migrations(&migrations);
    let old_spec = spec(n);
    let old_job = old_database(&db, &migrations, &old_spec).await;
    (dir, db, old_spec, old_job)
}

/// A read-only connection of its own to `db`.
async fn read_only(db: &Path) -> sqlx::SqlitePool {
    let options = SqliteConnectOptions::new().filename(db).read_only(true);
    SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(options)
        .await
        .unwrap()
}

/// The rows of `records`, read on a connection of its own.
async fn record_count(db: &Path) -> i64 {
    let pool = read_only(db).await;
    let n = sqlx::query_scalar("SELECT COUNT(*) FROM records")
        .fetch_one(&pool)
        .await
        .unwrap();
    pool.close().await;
    n
}

/// The cache keys of `job`'s rows in index order, read on a connection of its own.
async fn keys(db: &Path, job: i64) -> Vec<Option<Vec<u8>>> {
    let pool = read_only(db).await;
    let keys = sqlx::query_scalar("SELECT cache_key FROM points WHERE job_id = ? ORDER BY idx")
        .bind(job)
        .fetch_all(&pool)
        .await
        .unwrap();
    pool.close().await;
    keys
}

async fn assert_results_are_the_kernels(store: &Store, job: i64, spec: &rotorsweep_spec::JobSpec) {
    let (points, next) = store.points(job, 0, 1000).await.unwrap();
    assert_eq!(next, None);
    assert_eq!(points.len(), spec.point_count());
    for p in &points {
        let want = compute_point(&spec.point(p.index as usize));
        match &p.outcome {
            StoredOutcome::Result(r, _) => {
                assert!(results_bitwise_eq(r, &want), "point {}", p.index)
            }
            o => panic!("point {}: {o:?}", p.index),
        }
        let one = store.point(job, p.index).await.unwrap().unwrap();
        assert_eq!(&one, p);
    }
}

#[tokio::test]
async fn a_database_of_the_previous_schema_is_migrated_and_served() {
    let (_dir, db, old_spec, old_job) = old_db(7).await;

    // This store migrates it (0012) and reads the old rows as they are.
    let store = Store::open(&db).await.unwrap();
    let records = record_count(&db).await;
    assert_eq!(records, 0, "nothing is rewritten");
    assert_results_are_the_kernels(&store, old_job, &old_spec).await;
    // Its keys were rewritten in the second format as it opened.
    assert_eq!(store.pending_rekeys().await.unwrap(), 0);
    assert_eq!(store.rekey_all().await.unwrap(), 0);
    assert_eq!(
        keys(&db, old_job).await,
        (0..7)
            .map(|i| Some(cache_key(&old_spec.point(i)).to_vec()))
            .collect::<Vec<_>>()
    );
    let (since, more) = store.results_since(old_job, 3, 100).await.unwrap();
    assert!(!more);
    assert_eq!(
        since.iter().map(|(s, _)| *s).collect::<Vec<_>>(),
        vec![4, 5, 6, 7]
    );

    // A job of the same points is served from the old results (a cached copy of their
    // columns); a job of new points is computed and stored as records.
    let alice = store.user_by_name("alice").await.unwrap().unwrap();
    let copy = store.create_job(&alice, &old_spec).await.unwrap().id;
    assert_results_are_the_kernels(&store, copy, &old_spec).await;
    let new_spec = spec(9);
    let new_job = store.create_job(&alice, &new_spec).await.unwrap();
    // s = 0.5 is a point of both specs: served from the old results.
    assert_eq!(new_job.cached, 1);
    let new_job = new_job.id;
    while let Some(lease) = store.lease("w", 4, 60).await.unwrap() {
        assert_eq!(lease.job_id, new_job);
        store.complete(&lease, &computed(&lease)).await.unwrap();
    }
    let records = record_count(&db).await;
    assert_eq!(records, 2, "one record a report of four points");
    assert_results_are_the_kernels(&store, new_job, &new_spec).await;

    // A copy of the new results names their records: deleting the job that computed them
    // keeps them, deleting the copy as well removes them.
    let new_copy = store.create_job(&alice, &new_spec).await.unwrap().id;
    let (page, _) = store.points(new_copy, 0, 100).await.unwrap();
    let from = |j: i64| {
        page.iter()
            .filter(|p| matches!(p.source, PointSource::Cached { job, .. } if job == j))
            .count()
    };
    assert_eq!((from(new_job), from(old_job)), (8, 1));
    store.delete_job(new_job).await.unwrap();
    store.purge_all().await.unwrap();
    assert_results_are_the_kernels(&store, new_copy, &new_spec).await;
    store.delete_job(new_copy).await.unwrap();
    store.delete_job(old_job).await.unwrap();
    store.purge_all().await.unwrap();
    assert_results_are_the_kernels(&store, copy, &old_spec).await;
    let records = record_count(&db).await;
    assert_eq!(records, 0, "no record outlives every point that named it");
}

#[tokio::test]
async fn a_first_format_key_that_is_not_its_points_is_cleared_not_rewritten() {
    let (_dir, db, old_spec, old_job) = old_db(5).await;
    // Point 2's row claims point 4's key: rewritten, it would answer for point 4's parameters.
    let rw = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(SqliteConnectOptions::new().filename(&db))
        .await
        .unwrap();
    sqlx::query("UPDATE points SET cache_key = ? WHERE job_id = ? AND idx = 2")
        .bind(legacy_cache_key(&old_spec.point(4)).to_vec())
        .bind(old_job)
        .execute(&rw)
        .await
        .unwrap();
    rw.close().await;

    let store = Store::open(&db).await.unwrap();
    let want: Vec<Option<Vec<u8>>> = (0..5)
        .map(|i| (i != 2).then(|| cache_key(&old_spec.point(i)).to_vec()))
        .collect();
    assert_eq!(keys(&db, old_job).await, want);
    // A job of the same points takes the four results whose keys are theirs, and computes
    // point 2 again.
    let alice = store.user_by_name("alice").await.unwrap().unwrap();
    let copy = store.create_job(&alice, &old_spec).await.unwrap();
    assert_eq!(copy.cached, 4);
}

#[tokio::test]
async fn the_keys_of_a_job_longer_than_a_slice_are_all_rewritten() {
    // Two slices and a part, so that the rewriting goes on where each slice stopped.
    let n = 2 * rotorsweep_store::REKEY_SLICE as usize + 77;
    let (_dir, db, old_spec, old_job) = old_db(n).await;
    let store = Store::open(&db).await.unwrap();
    assert_eq!(store.pending_rekeys().await.unwrap(), 0);
    let want: Vec<Option<Vec<u8>>> = (0..n)
        .map(|i| Some(cache_key(&old_spec.point(i)).to_vec()))
        .collect();
    assert_eq!(keys(&db, old_job).await, want);
}
