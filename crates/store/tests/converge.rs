//! A basins job of the convergence mode through the real store on a real SQLite file: every
//! point comes back bitwise as the kernel computed it, its convergence outcome included; the
//! mode is part of the cache key (the same job without it shares no result, the same job with
//! it shares all).

use std::time::Duration;

use rotorsweep_kernel::compute_point;
use rotorsweep_record::results_bitwise_eq;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{PointOutcome, Store, StoredOutcome};

/// The README's basins example (alpha 0.5, x0, y0 in [-1, 1]) at two values of s, 6 starts
/// each, short numerics; `converge` is the numerics.converge JSON or empty.
fn spec(converge: &str) -> JobSpec {
    let converge = if converge.is_empty() {
        String::new()
    } else {
        format!(r#", "converge": {converge}"#)
    };
    JobSpec::parse(&format!(
        r#"{{"model": {{"alpha": 0.5}},
            "numerics": {{"discard": 10, "keep": 20, "steps_per_period": 100{converge}}},
            "basins": {{"samples": 6, "seed": 1, "x0": [-1, 1], "y0": [-1, 1]}},
            "sweep": [{{"param": "s", "values": [1.9, 2.2]}}]}}"#
    ))
    .unwrap()
}

async fn run_all(store: &Store) -> usize {
    let mut n = 0;
    while let Some(lease) = store.lease("w", 5, 60).await.unwrap() {
        let outcomes: Vec<(u64, PointOutcome)> = lease
            .indices
            .iter()
            .map(|&i| {
                let r = compute_point(&lease.spec.point(i as usize));
                (i, PointOutcome::Computed(r, Duration::from_micros(3)))
            })
            .collect();
        n += outcomes.len();
        store.complete(&lease, &outcomes).await.unwrap();
    }
    n
}

#[tokio::test]
async fn a_converging_basins_job_is_stored_and_keyed_with_its_outcomes() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("c.db")).await.unwrap();
    let (alice, _) = store.add_user("alice", false).await.unwrap();
    let conv = spec(r#"{"block": 16, "tolerance": 1e-4, "cap": 640}"#);
    let job = store.create_job(&alice, &conv).await.unwrap();
    assert_eq!(run_all(&store).await, 12);
    let (points, _) = store.points(job.id, 0, 100).await.unwrap();
    assert_eq!(points.len(), 12);
    let mut converged = 0;
    for (i, p) in points.iter().enumerate() {
        let StoredOutcome::Result(r, _) = &p.outcome else {
            panic!("point {i}: {:?}", p.outcome);
        };
        let want = compute_point(&conv.point(i));
        assert!(results_bitwise_eq(r, &want), "point {i}");
        let c = r.convergence.expect("a point of the mode has its outcome");
        assert!(c.periods.is_multiple_of(16) && c.periods <= 640);
        converged += usize::from(c.converged);
    }
    // Ten periods of discard leave a transient at these values; the phase removes it.
    assert!(converged >= 10, "{converged} of 12 converged");

    // Without the mode: other keys, nothing cached from the converged job.
    let plain = store.create_job(&alice, &spec("")).await.unwrap();
    assert_eq!(plain.cached, 0);
    assert_eq!(run_all(&store).await, 12);
    let (plain_points, _) = store.points(plain.id, 0, 100).await.unwrap();
    for p in &plain_points {
        let StoredOutcome::Result(r, _) = &p.outcome else {
            panic!("{:?}", p.outcome);
        };
        assert!(r.convergence.is_none());
    }
    // Other options of the mode: other keys. The same options: every result shared.
    let other = store
        .create_job(
            &alice,
            &spec(r#"{"block": 16, "tolerance": 1e-5, "cap": 640}"#),
        )
        .await
        .unwrap();
    assert_eq!(other.cached, 0);
    let again = store.create_job(&alice, &conv).await.unwrap();
    assert_eq!(again.cached, 12);
    let (copies, _) = store.points(again.id, 0, 100).await.unwrap();
    for (a, b) in copies.iter().zip(&points) {
        assert_eq!(a.outcome, b.outcome);
    }
}
