//! A large plain job's point rows written a slice at a time after its creation (migration
//! 0013), on a real SQLite file: its creation writes the first slice, leases write on as they
//! need and still take the lowest indices, once each; the expander writes the rest; a slice
//! written later takes the cache like the creation did, with completion numbers that a reader
//! at the job's cursor finds; the counters agree with the rows all along.

use std::collections::HashSet;
use std::time::Duration;

use rotorsweep_kernel::compute_point;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{
    results_bitwise_eq, JobState, PointOutcome, Store, StoredOutcome, EXPAND_SLICE,
};
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
use sqlx::SqlitePool;

mod support;
use support::*;

/// Two slices and a part of a third.
const POINTS: u64 = 2 * EXPAND_SLICE + 100;

/// `n` points over s with the cheapest numerics (the kernel runs them all).
fn cheap_spec(n: u64) -> JobSpec {
    JobSpec::parse(&format!(
        r#"{{"numerics": {{"discard": 1, "keep": 2, "steps_per_period": 16}},
            "sweep": [{{"param": "s", "start": 0.5, "step": 0.0001, "stop": {}}}]}}"#,
        0.5 + 0.0001 * (n as f64 - 1.0) + 0.00001
    ))
    .unwrap()
}

/// A read-only pool on the store's file, to look at its rows.
async fn rows_pool(d: &Db) -> SqlitePool {
    SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(
            SqliteConnectOptions::new()
                .filename(&d.path)
                .read_only(true),
        )
        .await
        .unwrap()
}

/// The job's point rows and its `expanded`.
async fn written(pool: &SqlitePool, job: i64) -> (i64, Option<i64>) {
    let rows: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM points WHERE job_id = ?")
        .bind(job)
        .fetch_one(pool)
        .await
        .unwrap();
    let expanded: Option<i64> = sqlx::query_scalar("SELECT expanded FROM jobs WHERE id = ?")
        .bind(job)
        .fetch_one(pool)
        .await
        .unwrap();
    (rows, expanded)
}

/// Leases of `batch` until none, each completed with the kernel's results; the indices in the
/// order they were leased.
async fn run_all(store: &Store, batch: usize) -> Vec<u64> {
    let mut order = Vec::new();
    while let Some(lease) = store.lease("w", batch, 60).await.unwrap() {
        let outcomes: Vec<(u64, PointOutcome)> = lease
            .indices
            .iter()
            .map(|&i| {
                let r = compute_point(&lease.spec.point(i as usize));
                (i, PointOutcome::Computed(r, Duration::from_micros(3)))
            })
            .collect();
        order.extend(&lease.indices);
        assert_eq!(
            store.complete(&lease, &outcomes).await.unwrap(),
            outcomes.len()
        );
    }
    order
}

#[tokio::test]
async fn leases_write_the_rows_they_need_and_take_every_point_once_in_index_order() {
    let d = db().await;
    let pool = rows_pool(&d).await;
    let alice = user(&d.store, "alice").await;
    let job = d
        .store
        .create_job(&alice, &cheap_spec(POINTS))
        .await
        .unwrap();
    assert_progress(job.progress, POINTS, 0, 0, 0, POINTS);
    // Only the first slice has rows; the counters (and a recount) say every point is queued.
    assert_eq!(
        written(&pool, job.id).await,
        (EXPAND_SLICE as i64, Some(EXPAND_SLICE as i64))
    );
    counters_agree(&d.store, job.id).await;

    // Leases of 5,000 cross the slice ends: each writes what it lacks.
    let order = run_all(&d.store, 5_000).await;
    assert_eq!(order, (0..POINTS).collect::<Vec<_>>());
    assert_eq!(written(&pool, job.id).await, (POINTS as i64, None));
    let info = d.store.job(job.id).await.unwrap();
    assert_eq!(info.state, JobState::Done);
    assert_progress(info.progress, POINTS, POINTS, 0, 0, 0);
    counters_agree(&d.store, job.id).await;
}

#[tokio::test]
async fn the_expander_writes_the_rest_and_a_later_slice_takes_the_cache_above_the_cursor() {
    let d = db().await;
    let pool = rows_pool(&d).await;
    let alice = user(&d.store, "alice").await;
    let bob = user(&d.store, "bob").await;
    let spec = cheap_spec(POINTS);
    let first = d.store.create_job(&alice, &spec).await.unwrap().id;
    // The expander alone writes every row; then the job is computed.
    let mut calls = 0;
    while d.store.expand_next().await.unwrap() > 0 {
        calls += 1;
        counters_agree(&d.store, first).await;
    }
    assert_eq!(calls, 2, "two slices after the creation's");
    assert_eq!(written(&pool, first).await, (POINTS as i64, None));
    assert_eq!(run_all(&d.store, 4_096).await.len() as u64, POINTS);

    // The same points again: the creation takes the first slice's from the cache, at numbers
    // 1..=EXPAND_SLICE, and a reader takes them.
    let second = d.store.create_job(&bob, &spec).await.unwrap();
    assert_eq!(second.cached, EXPAND_SLICE);
    assert_progress(
        second.progress,
        POINTS,
        EXPAND_SLICE,
        0,
        0,
        POINTS - EXPAND_SLICE,
    );
    let (seen, more) = d
        .store
        .results_since(second.id, 0, EXPAND_SLICE + 10)
        .await
        .unwrap();
    assert!(!more);
    let cursor = seen.iter().map(|(seq, _)| *seq).max().unwrap();
    assert_eq!(seen.len() as u64, EXPAND_SLICE);

    // The expander's slices take the rest from the cache: the job is done without a lease,
    // and the reader at its cursor finds every later one, each once, bitwise the original.
    while d.store.expand_next().await.unwrap() > 0 {
        counters_agree(&d.store, second.id).await;
    }
    let info = d.store.job(second.id).await.unwrap();
    assert_eq!(info.state, JobState::Done);
    assert_eq!(info.cached, POINTS);
    assert!(d.store.lease("w", 10, 60).await.unwrap().is_none());
    let (later, more) = d
        .store
        .results_since(second.id, cursor, POINTS)
        .await
        .unwrap();
    assert!(!more);
    assert_eq!(later.len() as u64, POINTS - EXPAND_SLICE);
    let mut indices = HashSet::new();
    for (seq, p) in &later {
        assert!(*seq > cursor);
        assert!(indices.insert(p.index));
    }
    assert_eq!(
        indices,
        (EXPAND_SLICE..POINTS).collect::<HashSet<_>>(),
        "the later slices' points, each once"
    );
    for (_, p) in later.iter().step_by(997) {
        let original = d.store.point(first, p.index).await.unwrap().unwrap();
        match (&p.outcome, &original.outcome) {
            (StoredOutcome::Result(a, _), StoredOutcome::Result(b, _)) => {
                assert!(results_bitwise_eq(a, b), "point {}", p.index)
            }
            other => panic!("point {}: {other:?}", p.index),
        }
    }
}

#[tokio::test]
async fn a_small_job_is_written_whole_and_a_cancelled_job_is_not_written_on() {
    let d = db().await;
    let pool = rows_pool(&d).await;
    let alice = user(&d.store, "alice").await;
    let small = d.store.create_job(&alice, &cheap_spec(100)).await.unwrap();
    assert_eq!(written(&pool, small.id).await, (100, None));

    let big = d
        .store
        .create_job(&alice, &cheap_spec(POINTS))
        .await
        .unwrap();
    d.store
        .change_job(big.id, rotorsweep_store::JobAction::Cancel)
        .await
        .unwrap();
    assert_eq!(d.store.expand_next().await.unwrap(), 0);
    assert_eq!(
        written(&pool, big.id).await,
        (EXPAND_SLICE as i64, Some(EXPAND_SLICE as i64))
    );
    counters_agree(&d.store, big.id).await;
    d.store.delete_job(big.id).await.unwrap();
    assert_eq!(written_rows(&pool).await, 100);
}

/// Every point row in the database.
async fn written_rows(pool: &SqlitePool) -> i64 {
    sqlx::query_scalar("SELECT COUNT(*) FROM points")
        .fetch_one(pool)
        .await
        .unwrap()
}

#[tokio::test]
async fn the_expander_stays_a_bounded_distance_ahead_of_the_leases() {
    use rotorsweep_store::EXPAND_AHEAD;
    let d = db().await;
    let pool = rows_pool(&d).await;
    let alice = user(&d.store, "alice").await;
    let points = EXPAND_AHEAD + 3 * EXPAND_SLICE;
    let job = d
        .store
        .create_job(&alice, &cheap_spec(points))
        .await
        .unwrap();
    while d.store.expand_next().await.unwrap() > 0 {}
    // Rows for EXPAND_AHEAD queued points, and no more: none of them is leased yet.
    assert_eq!(
        written(&pool, job.id).await,
        (EXPAND_AHEAD as i64, Some(EXPAND_AHEAD as i64))
    );
    // Leases take points (here, and the lease's points stay running): the expander writes on
    // until EXPAND_AHEAD are queued with a row again.
    let lease = d
        .store
        .lease("w", 2 * EXPAND_SLICE as usize, 60)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(lease.indices, (0..2 * EXPAND_SLICE).collect::<Vec<_>>());
    while d.store.expand_next().await.unwrap() > 0 {}
    let ahead = EXPAND_AHEAD + 2 * EXPAND_SLICE;
    assert_eq!(
        written(&pool, job.id).await,
        (ahead as i64, Some(ahead as i64))
    );
    counters_agree(&d.store, job.id).await;
}
