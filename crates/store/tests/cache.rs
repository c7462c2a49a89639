//! The shared result cache on a real SQLite file: a job created after another finished takes
//! its results for the points with equal keys (and only those), in the creating transaction;
//! the counters agree with the points; deleting the origin leaves the copies.

use std::time::Duration;

use rotorsweep_kernel::compute_point;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{JobState, PointOutcome, PointSource, Store, StoredOutcome};

fn spec(values: &[f64]) -> JobSpec {
    let v: Vec<String> = values.iter().map(|x| format!("{x}")).collect();
    JobSpec::parse(&format!(
        r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
            "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        v.join(", ")
    ))
    .unwrap()
}

/// Leases and completes every queued point of every job, computing them for real.
async fn run_all(store: &Store) -> usize {
    let mut n = 0;
    while let Some(lease) = store.lease("w", 100, 60).await.unwrap() {
        let outcomes: Vec<(u64, PointOutcome)> = lease
            .indices
            .iter()
            .map(|&i| {
                let r = compute_point(&lease.spec.point(i as usize));
                (i, PointOutcome::Computed(r, Duration::from_micros(7)))
            })
            .collect();
        n += outcomes.len();
        store.complete(&lease, &outcomes).await.unwrap();
    }
    n
}

#[tokio::test]
async fn overlapping_jobs_take_the_done_points_and_queue_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("c.db")).await.unwrap();
    let (alice, _) = store.add_user("alice", false).await.unwrap();
    let (bob, _) = store.add_user("bob", false).await.unwrap();

    let a = store
        .create_job(&alice, &spec(&[0.8, 0.9, 1.0, 1.1]))
        .await
        .unwrap();
    assert_eq!(a.cached, 0);
    assert_eq!(run_all(&store).await, 4);

    // Overlaps a at s = 1.0 and 1.1 (its indices 2 and 3), new at 1.2 and 1.3.
    let b = store
        .create_job(&bob, &spec(&[1.0, 1.1, 1.2, 1.3]))
        .await
        .unwrap();
    assert_eq!(b.cached, 2);
    assert_eq!(
        (b.progress.done, b.progress.queued, b.progress.total),
        (2, 2, 4)
    );
    // Some points are done: the job counts as started.
    assert_eq!(b.state, JobState::Running);
    let recount = store.recount(b.id).await.unwrap();
    assert_eq!((recount.done, recount.queued), (2, 2));
    assert_eq!(b.result_seq, 2);
    let m = store.metrics().await.unwrap();
    assert_eq!((m.cache_hits, m.cache_misses), (2, 6));

    // Only the two misses are computed; the job then counts 4 done, seqs all distinct.
    assert_eq!(run_all(&store).await, 2);
    let b = store.job(b.id).await.unwrap();
    assert_eq!(b.state, JobState::Done);
    assert_eq!((b.progress.done, b.cached), (4, 2));
    let (since, _) = store.results_since(b.id, 0, 100).await.unwrap();
    let mut seqs: Vec<u64> = since.iter().map(|(s, _)| *s).collect();
    seqs.dedup();
    assert_eq!(seqs.len(), 4);

    let (a_points, _) = store.points(a.id, 0, 100).await.unwrap();
    let (b_points, _) = store.points(b.id, 0, 100).await.unwrap();
    for (bi, ai) in [(0usize, 2usize), (1, 3)] {
        assert_eq!(
            b_points[bi].source,
            PointSource::Cached {
                job: a.id,
                index: ai as u64
            }
        );
        assert_eq!(b_points[bi].outcome, a_points[ai].outcome);
    }
    for p in &b_points[2..] {
        assert_eq!(p.source, PointSource::Computed);
    }

    // Deleting a leaves b's copies, bitwise.
    store.delete_job(a.id).await.unwrap();
    store.purge_all().await.unwrap();
    let (after, _) = store.points(b.id, 0, 100).await.unwrap();
    assert_eq!(after, b_points);
    assert!(matches!(after[0].outcome, StoredOutcome::Result(..)));

    // A third job equal to b is all hits, done at once, nothing to lease; its sources name
    // the job that computed each result (a, though deleted, for the first two).
    let c = store
        .create_job(&alice, &spec(&[1.0, 1.1, 1.2, 1.3]))
        .await
        .unwrap();
    assert_eq!(c.state, JobState::Done);
    assert_eq!((c.cached, c.progress.done, c.progress.queued), (4, 4, 0));
    assert!(store.lease("w", 100, 60).await.unwrap().is_none());
    let (c_points, _) = store.points(c.id, 0, 100).await.unwrap();
    assert_eq!(
        c_points[0].source,
        PointSource::Cached {
            job: a.id,
            index: 2
        }
    );
    assert_eq!(
        c_points[3].source,
        PointSource::Cached {
            job: b.id,
            index: 3
        }
    );
    for (x, y) in c_points.iter().zip(&b_points) {
        assert_eq!(x.outcome, y.outcome);
    }
    store.close().await;
}
