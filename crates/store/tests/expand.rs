//! A plain job's points without rows until they are needed (migrations 0013, 0014), on a real
//! SQLite file: its creation writes no row when the cache has none of its first points; leases
//! take the unwritten points as ranges, the lowest indices first and each once, and a point's
//! row is written when its result is stored; a range that ends any other way (released,
//! expired, an error reported) becomes the rows of its points with their attempts; the
//! expander writes the slices the cache serves, each with completion numbers that a reader at
//! the job's cursor finds, and stays a bounded distance ahead; the counters agree with the
//! rows all along.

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

/// The lease of `batch` points of the next unwritten range (none written on the way).
async fn lease(store: &Store, batch: usize) -> rotorsweep_store::Lease {
    store.lease("w", batch, 60).await.unwrap().unwrap()
}

/// The kernel's results for every point of `lease`.
fn computed(lease: &rotorsweep_store::Lease) -> Vec<(u64, PointOutcome)> {
    lease
        .indices
        .iter()
        .map(|&i| {
            let r = compute_point(&lease.spec.point(i as usize));
            (i, PointOutcome::Computed(r, Duration::from_micros(3)))
        })
        .collect()
}

/// The points `lease` still holds, as its holder finds them.
async fn held(store: &Store, lease: &rotorsweep_store::Lease) -> Vec<u64> {
    store
        .lease_of(&lease.token, rotorsweep_store::LOCAL_HOLDER)
        .await
        .unwrap()
        .unwrap()
        .indices
}

/// The leases that still hold a range: (start, stop) each.
async fn ranges(pool: &SqlitePool) -> Vec<(i64, i64)> {
    sqlx::query_as("SELECT chunk_start, chunk_stop FROM leases WHERE chunk_start IS NOT NULL")
        .fetch_all(pool)
        .await
        .unwrap()
}

#[tokio::test]
async fn leases_take_ranges_without_rows_and_every_point_once_in_index_order() {
    let d = db().await;
    let pool = rows_pool(&d).await;
    let alice = user(&d.store, "alice").await;
    let job = d
        .store
        .create_job(&alice, &cheap_spec(POINTS))
        .await
        .unwrap();
    assert_progress(job.progress, POINTS, 0, 0, 0, POINTS);
    // Nothing in the cache: no row at all; the counters (and a recount) say every point is
    // queued.
    assert_eq!(written(&pool, job.id).await, (0, Some(0)));
    counters_agree(&d.store, job.id).await;

    // A lease of 5,000 is one range and writes no row; its points are running.
    let first = lease(&d.store, 5_000).await;
    assert_eq!(first.indices, (0..5_000).collect::<Vec<_>>());
    assert_eq!(written(&pool, job.id).await, (0, Some(5_000)));
    assert_eq!(ranges(&pool).await, [(0, 5_000)]);
    assert_progress(
        d.store.job(job.id).await.unwrap().progress,
        POINTS,
        0,
        0,
        5_000,
        POINTS - 5_000,
    );
    counters_agree(&d.store, job.id).await;
    // What the lease holds, to its holder and in the diagnosis, are the range's points.
    assert_eq!(held(&d.store, &first).await, first.indices);
    assert_eq!(d.store.running_points().await.unwrap().len(), 5_000);

    // A report of a part stores those rows, done; the rest stays the lease's.
    let outcomes = computed(&first);
    let (part, rest) = outcomes.split_at(1_234);
    assert_eq!(d.store.complete(&first, part).await.unwrap(), part.len());
    assert_eq!(written(&pool, job.id).await, (1_234, Some(5_000)));
    assert_eq!(
        held(&d.store, &first).await,
        (1_234..5_000).collect::<Vec<_>>()
    );
    assert!(d.store.renew(&first, 60).await.unwrap());
    counters_agree(&d.store, job.id).await;
    // A point reported twice is stored once.
    assert_eq!(d.store.complete(&first, part).await.unwrap(), 0);
    assert_eq!(d.store.complete(&first, rest).await.unwrap(), rest.len());
    assert!(
        ranges(&pool).await.is_empty(),
        "a range with every row is over"
    );
    assert!(!d.store.renew(&first, 60).await.unwrap());

    // The rest in leases of 4,096: each point once, in index order, each stored bitwise.
    let mut order = first.indices.clone();
    order.extend(run_all(&d.store, 4_096).await);
    assert_eq!(order, (0..POINTS).collect::<Vec<_>>());
    assert_eq!(written(&pool, job.id).await, (POINTS as i64, None));
    let info = d.store.job(job.id).await.unwrap();
    assert_eq!(info.state, JobState::Done);
    assert_progress(info.progress, POINTS, POINTS, 0, 0, 0);
    counters_agree(&d.store, job.id).await;
    let spec = cheap_spec(POINTS);
    for i in (0..POINTS).step_by(977) {
        let p = d.store.point(job.id, i).await.unwrap().unwrap();
        match &p.outcome {
            StoredOutcome::Result(r, _) => assert!(
                results_bitwise_eq(r, &compute_point(&spec.point(i as usize))),
                "point {i}"
            ),
            other => panic!("point {i}: {other:?}"),
        }
    }
}

#[tokio::test]
async fn a_range_that_ends_unreported_becomes_rows_with_their_attempts() {
    let mut d = db().await;
    d.store.set_max_attempts(2);
    let pool = rows_pool(&d).await;
    let alice = user(&d.store, "alice").await;
    let job = d.store.create_job(&alice, &cheap_spec(300)).await.unwrap();

    // Released after a part is reported: the rest are queued rows, their attempt given back,
    // and the next lease takes them first, lowest first.
    let a = lease(&d.store, 100).await;
    let outcomes = computed(&a);
    d.store.complete(&a, &outcomes[..10]).await.unwrap();
    d.store.release(&a).await.unwrap();
    assert!(ranges(&pool).await.is_empty());
    assert_eq!(written(&pool, job.id).await, (100, Some(100)));
    assert_eq!(d.store.point_attempts(job.id, 50).await.unwrap(), Some(0));
    counters_agree(&d.store, job.id).await;
    let b = lease(&d.store, 120).await;
    assert_eq!(b.indices, (10..130).collect::<Vec<_>>());
    counters_agree(&d.store, job.id).await;

    // An error report: the range's rows are written, the point retried with its attempt; the
    // others reported with it are stored.
    let mut outcomes = computed(&b);
    outcomes[5].1 = PointOutcome::Error("bad point".into());
    assert_eq!(d.store.complete(&b, &outcomes).await.unwrap(), 120);
    assert_eq!(d.store.point_attempts(job.id, 15).await.unwrap(), Some(1));
    assert_eq!(written(&pool, job.id).await, (130, Some(130)));
    counters_agree(&d.store, job.id).await;

    // Expired: the range's points are rows with their attempt counted, and one attempt more
    // (the limit is two) fails them with the reason.
    let c = d.store.lease("w", 50, 0).await.unwrap().unwrap();
    assert_eq!(c.indices.first(), Some(&15));
    assert_eq!(c.indices.len(), 50);
    assert_eq!(d.store.requeue_expired().await.unwrap(), 50);
    assert!(ranges(&pool).await.is_empty());
    assert_eq!(d.store.point_attempts(job.id, 15).await.unwrap(), Some(2));
    assert_eq!(d.store.point_attempts(job.id, 150).await.unwrap(), Some(1));
    counters_agree(&d.store, job.id).await;
    // The late report of the expired lease stores nothing.
    assert_eq!(d.store.complete(&c, &computed(&c)).await.unwrap(), 0);
    let info = d.store.job(job.id).await.unwrap();
    assert_eq!(info.progress.failed, 1, "point 15 used its two attempts");
    counters_agree(&d.store, job.id).await;

    // The server's workers lost (a crash): counted; given back at shutdown: not.
    let e = d.store.lease("local-0", 40, 60).await.unwrap().unwrap();
    assert_eq!(d.store.release_workers("local-").await.unwrap(), 40);
    counters_agree(&d.store, job.id).await;
    let f = d.store.lease("local-1", 500, 60).await.unwrap().unwrap();
    assert!(f.indices.len() > 40);
    let given = d.store.give_back_workers("local-").await.unwrap();
    assert_eq!(given, f.indices.len() as u64);
    assert!(ranges(&pool).await.is_empty());
    counters_agree(&d.store, job.id).await;
    drop(e);

    // Then every point ends once: done or failed, none lost.
    run_all(&d.store, 64).await;
    let info = d.store.job(job.id).await.unwrap();
    assert_eq!(info.state, JobState::Done);
    assert_eq!(info.progress.done + info.progress.failed, 300);
    assert_eq!(written(&pool, job.id).await, (300, None));
    counters_agree(&d.store, job.id).await;
}

#[tokio::test]
async fn the_expander_writes_what_the_cache_serves_and_a_later_slice_takes_it_above_the_cursor() {
    let d = db().await;
    let pool = rows_pool(&d).await;
    let alice = user(&d.store, "alice").await;
    let bob = user(&d.store, "bob").await;
    let spec = cheap_spec(POINTS);
    let first = d.store.create_job(&alice, &spec).await.unwrap().id;
    // Nothing in the cache: the expander writes no row; leases compute the job.
    assert_eq!(d.store.expand_next().await.unwrap(), 0);
    assert_eq!(written(&pool, first).await, (0, Some(0)));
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
async fn a_cancelled_job_is_not_written_on() {
    let d = db().await;
    let pool = rows_pool(&d).await;
    let alice = user(&d.store, "alice").await;
    let spec = cheap_spec(POINTS);
    let first = d.store.create_job(&alice, &spec).await.unwrap();
    run_all(&d.store, 4_096).await;
    // The same points: the cache serves them all, but the job is cancelled before the
    // expander comes to it.
    let big = d.store.create_job(&alice, &spec).await.unwrap();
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
    d.store.purge_all().await.unwrap();
    assert_eq!(written_rows(&pool).await, POINTS as i64);
    d.store.delete_job(first.id).await.unwrap();
    d.store.purge_all().await.unwrap();
    assert_eq!(written_rows(&pool).await, 0);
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
    let spec = cheap_spec(points);
    // One point in 1,000 computed before (a job of exactly those values), so that every slice
    // of the job has a few points the cache serves and the rest queued.
    let sampled: Vec<String> = (0..points)
        .step_by(1_000)
        .map(|i| format!("{:?}", spec.point(i as usize).model.s))
        .collect();
    let sample = JobSpec::parse(&format!(
        r#"{{"numerics": {{"discard": 1, "keep": 2, "steps_per_period": 16}},
            "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        sampled.join(", ")
    ))
    .unwrap();
    d.store.create_job(&alice, &sample).await.unwrap();
    run_all(&d.store, 1_000).await;
    let job = d.store.create_job(&alice, &spec).await.unwrap();
    let cached = |info: &rotorsweep_store::JobInfo| info.cached;
    while d.store.expand_next().await.unwrap() > 0 {}
    // Rows for EXPAND_AHEAD queued points and less than a slice more: none is leased yet.
    let (rows, expanded) = written(&pool, job.id).await;
    let hits = cached(&d.store.job(job.id).await.unwrap()) as i64;
    assert!(hits > 0);
    let queued_rows = rows - hits;
    assert!(
        queued_rows >= EXPAND_AHEAD as i64 && queued_rows < (EXPAND_AHEAD + EXPAND_SLICE) as i64,
        "{queued_rows} queued rows"
    );
    assert_eq!(expanded, Some(rows));
    // Leases take points (here, and the lease's points stay running): the expander writes on
    // until EXPAND_AHEAD are queued with a row again.
    let lease = d
        .store
        .lease("w", 2 * EXPAND_SLICE as usize, 60)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(lease.indices.len() as u64, 2 * EXPAND_SLICE);
    // Point 0 came from the cache.
    assert_eq!(lease.indices[0], 1);
    while d.store.expand_next().await.unwrap() > 0 {}
    let (rows, _) = written(&pool, job.id).await;
    let hits = cached(&d.store.job(job.id).await.unwrap()) as i64;
    let queued_rows = rows - hits - 2 * EXPAND_SLICE as i64;
    assert!(
        queued_rows >= EXPAND_AHEAD as i64 && queued_rows < (EXPAND_AHEAD + EXPAND_SLICE) as i64,
        "{queued_rows} queued rows"
    );
    counters_agree(&d.store, job.id).await;
}
