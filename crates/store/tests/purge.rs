//! Deleting a job on a real SQLite file: the job is gone for readers, leases and reports when
//! the request returns, and its rows go a slice a transaction afterwards (each bounded by
//! PURGE_SLICE), records that another job's cached copy names surviving; a purge cut short by
//! closing the store (what a crash between two slices leaves) resumes on the next open.

use std::path::Path;

use rotorsweep_spec::JobSpec;
use rotorsweep_store::{JobFilter, Store, StoreError, PURGE_SLICE};
use sqlx::sqlite::{SqliteConnectOptions, SqlitePool};

/// A job of `n` points at s = from/1000, (from+1)/1000, ... (cheap numerics: a point is well
/// under a millisecond). Jobs that share a value share its point bitwise, and so its cache key.
fn spec(n: usize, from: usize) -> JobSpec {
    let values: Vec<String> = (from..from + n)
        .map(|m| format!("{}.{:03}", m / 1000, m % 1000))
        .collect();
    JobSpec::parse(&format!(
        r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 32}},
            "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        values.join(", ")
    ))
    .unwrap()
}

mod support;

/// Leases and completes every queued point, computing them for real.
async fn run_all(store: &Store) -> usize {
    let mut n = 0;
    while let Some(lease) = store.lease("w", 1000, 60).await.unwrap() {
        let outcomes = support::computed(&lease);
        n += outcomes.len();
        store.complete(&lease, &outcomes).await.unwrap();
    }
    n
}

/// A second connection on the file, to count rows the store's API does not show.
async fn rows(path: &Path) -> SqlitePool {
    SqlitePool::connect_with(SqliteConnectOptions::new().filename(path).read_only(true))
        .await
        .unwrap()
}

async fn count(pool: &SqlitePool, sql: &str) -> i64 {
    sqlx::query_scalar(sql).fetch_one(pool).await.unwrap()
}

#[tokio::test]
async fn a_deleted_job_is_gone_at_once_and_its_rows_a_slice_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.db");
    let store = Store::open(&path).await.unwrap();
    let (alice, _) = store.add_user("alice", false).await.unwrap();
    let (bob, _) = store.add_user("bob", false).await.unwrap();
    const N: usize = 5_000;
    let a = store.create_job(&alice, &spec(N, 1_000)).await.unwrap();
    assert_eq!(run_all(&store).await, N);
    // bob's job overlaps a's last 1,000 points (s = 5.000 .. 5.999): cached copies naming a's records.
    let b = store.create_job(&bob, &spec(1_500, 5_000)).await.unwrap();
    assert!(
        b.cached >= 900,
        "bob's job copies a's results: {}",
        b.cached
    );
    run_all(&store).await;
    let (b_before, _) = store.points(b.id, 0, 2_000).await.unwrap();
    // A third job of alice's, running: one of its leases is out when a is deleted.
    let c = store.create_job(&alice, &spec(10, 7_000)).await.unwrap();

    let pool = rows(&path).await;
    let a_rows = format!("SELECT COUNT(*) FROM points WHERE job_id = {}", a.id);
    assert_eq!(count(&pool, &a_rows).await, N as i64);
    let records_before = count(&pool, "SELECT COUNT(*) FROM records").await;

    store.delete_job(a.id).await.unwrap();
    // Gone for every reader at once, while its rows are still there.
    assert!(matches!(store.job(a.id).await, Err(StoreError::NotFound)));
    assert!(matches!(
        store.points(a.id, 0, 10).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        store.job_spec(a.id).await,
        Err(StoreError::NotFound)
    ));
    let listed: Vec<i64> = store
        .list_jobs(&JobFilter::default())
        .await
        .unwrap()
        .iter()
        .map(|j| j.id)
        .collect();
    assert_eq!(listed, vec![c.id, b.id]);
    assert!(matches!(
        store.delete_job(a.id).await,
        Err(StoreError::NotFound)
    ));
    assert_eq!(store.pending_deletions().await.unwrap(), 1);
    assert_eq!(count(&pool, &a_rows).await, N as i64);
    // No lease takes its points; c's are leased.
    let l = store.lease("w", 1000, 60).await.unwrap().unwrap();
    assert_eq!(l.job_id, c.id);

    // Slice by slice, each within PURGE_SLICE indices.
    let mut points = 0;
    let mut slices = 0;
    loop {
        let step = store.purge_next().await.unwrap();
        if step.is_idle() {
            break;
        }
        assert!(step.points <= PURGE_SLICE, "{step:?}");
        points += step.points;
        slices += 1;
    }
    assert_eq!(points, N as u64);
    assert_eq!(
        slices,
        N.div_ceil(PURGE_SLICE as usize) + 1,
        "and the row last"
    );
    assert_eq!(count(&pool, &a_rows).await, 0);
    assert_eq!(store.pending_deletions().await.unwrap(), 0);
    assert_eq!(
        count(
            &pool,
            &format!("SELECT COUNT(*) FROM jobs WHERE id = {}", a.id)
        )
        .await,
        0
    );
    // bob's copies are bitwise what they were, and the records they name stayed: every
    // record left is named by some point.
    let (b_after, _) = store.points(b.id, 0, 2_000).await.unwrap();
    assert_eq!(b_after, b_before);
    let orphans = count(
        &pool,
        "SELECT COUNT(*) FROM records r \
         WHERE NOT EXISTS (SELECT 1 FROM points p WHERE p.record_id = r.id)",
    )
    .await;
    assert_eq!(orphans, 0);
    let records_after = count(&pool, "SELECT COUNT(*) FROM records").await;
    assert!(
        records_after < records_before && records_after > 0,
        "{records_before} -> {records_after}"
    );
    // c goes on as if nothing happened.
    let outcomes = support::computed(&l);
    assert_eq!(store.complete(&l, &outcomes).await.unwrap(), 10);
    assert!(store.integrity_check().await.unwrap());
}

#[tokio::test]
async fn a_lease_out_on_a_deleted_job_stores_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("l.db")).await.unwrap();
    let (alice, _) = store.add_user("alice", false).await.unwrap();
    let a = store.create_job(&alice, &spec(3_000, 1_000)).await.unwrap();
    // A range lease (no rows) and the job deleted under it.
    let l = store.lease("w", 1000, 60).await.unwrap().unwrap();
    assert_eq!(l.job_id, a.id);
    store.delete_job(a.id).await.unwrap();
    let outcomes = support::computed(&l);
    assert_eq!(store.complete(&l, &outcomes).await.unwrap(), 0);
    assert!(!store.renew(&l, 60).await.unwrap());
    store.release(&l).await.unwrap();
    assert!(store.lease("w", 1000, 60).await.unwrap().is_none());
    assert_eq!(store.purge_all().await.unwrap().jobs, 1);
    assert!(store.integrity_check().await.unwrap());
}

#[tokio::test]
async fn a_purge_cut_short_resumes_on_the_next_open() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.db");
    let (id, kept) = {
        let store = Store::open(&path).await.unwrap();
        let (alice, _) = store.add_user("alice", false).await.unwrap();
        let a = store.create_job(&alice, &spec(4_500, 1_000)).await.unwrap();
        let kept = store.create_job(&alice, &spec(20, 9_000)).await.unwrap();
        run_all(&store).await;
        store.delete_job(a.id).await.unwrap();
        let step = store.purge_next().await.unwrap();
        assert_eq!(step.points, PURGE_SLICE);
        (a.id, kept.id)
    };
    // What a crash between two slices leaves: a mark, and part of the job's rows.
    let store = Store::open(&path).await.unwrap();
    assert!(matches!(store.job(id).await, Err(StoreError::NotFound)));
    assert_eq!(store.pending_deletions().await.unwrap(), 1);
    let rest = store.purge_all().await.unwrap();
    assert_eq!((rest.points, rest.jobs), (4_500 - PURGE_SLICE, 1));
    assert_eq!(store.pending_deletions().await.unwrap(), 0);
    let kept = store.job(kept).await.unwrap();
    assert_eq!(kept.progress.done, 20);
    assert_eq!(store.recount(kept.id).await.unwrap(), kept.progress);
    assert!(store.integrity_check().await.unwrap());
}
