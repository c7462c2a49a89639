//! Refinement rounds run by the store: a refine job computed through leases ends with the
//! points and results of the local runner (`rotorsweep_explore::local::run`, the independent
//! reference), whatever the lease sizes; a failed point and an expired lease end a round as a
//! completion does; the owner's queued-points limit cuts refinement instead of passing it; a
//! job that refines on jumps (`refine.jump`) brackets a magnitude jump between two period-1
//! orbits to the tolerance from the results it stores.

use std::time::Duration;

use rotorsweep_kernel::compute_point;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{
    results_bitwise_eq, JobState, Lease, PointOutcome, Quota, Store, StoredOutcome,
};

fn refine_spec() -> JobSpec {
    JobSpec::parse(
        r#"{"numerics": {"discard": 20, "keep": 16, "steps_per_period": 64},
            "sweep": [{"param": "s", "start": 0.5, "stop": 3.0, "step": 0.25}],
            "refine": {"tolerance": 0.02}}"#,
    )
    .unwrap()
}

fn computed(lease: &Lease, index: u64) -> (u64, PointOutcome) {
    let r = compute_point(&lease.spec.point(index as usize));
    (index, PointOutcome::Computed(r, Duration::from_micros(1)))
}

async fn open() -> (tempfile::TempDir, Store, rotorsweep_store::User) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
    let (alice, _) = store.add_user("alice", false).await.unwrap();
    (dir, store, alice)
}

/// Computes every leasable point in leases of `batch`.
async fn drain(store: &Store, batch: usize) {
    while let Some(lease) = store.lease("w", batch, 60).await.unwrap() {
        let outcomes: Vec<_> = lease.indices.iter().map(|&i| computed(&lease, i)).collect();
        store.complete(&lease, &outcomes).await.unwrap();
    }
}

async fn stored(store: &Store, job: i64) -> Vec<(u64, StoredOutcome)> {
    let (points, next) = store.points(job, 0, 100_000).await.unwrap();
    assert!(next.is_none());
    points.into_iter().map(|p| (p.index, p.outcome)).collect()
}

#[tokio::test]
async fn a_refine_job_through_the_store_equals_the_local_runner_bitwise() {
    let spec = refine_spec();
    let local = rotorsweep_explore::local::run(&spec).unwrap();
    assert!(local.len() > spec.point_count(), "the spec refines nothing");
    for batch in [1, 4, 1000] {
        let (_dir, store, alice) = open().await;
        let job = store.create_job(&alice, &spec).await.unwrap().id;
        drain(&store, batch).await;
        let points = stored(&store, job).await;
        assert_eq!(points.len(), local.len(), "batch {batch}");
        for ((i, outcome), (j, want)) in points.iter().zip(&local) {
            assert_eq!(i, j, "batch {batch}");
            match outcome {
                StoredOutcome::Result(r, _) => assert!(results_bitwise_eq(r, want), "point {i}"),
                StoredOutcome::Failed(m) => panic!("point {i} failed: {m}"),
            }
        }
        let info = store.job(job).await.unwrap();
        assert_eq!(info.state, JobState::Done);
        assert_eq!(info.progress.total, local.len() as u64);
        assert_eq!(info.progress, store.recount(job).await.unwrap());
    }
}

#[tokio::test]
async fn a_round_ends_when_its_last_point_fails_or_its_lease_expires() {
    let spec = refine_spec();
    let grid = spec.point_count() as u64;
    // Failed by an error report on its last attempt.
    let (_dir, mut store, alice) = open().await;
    store.set_max_attempts(1);
    let job = store.create_job(&alice, &spec).await.unwrap().id;
    let lease = store.lease("w", 1000, 60).await.unwrap().unwrap();
    let last = *lease.indices.last().unwrap();
    let mut outcomes: Vec<_> = lease
        .indices
        .iter()
        .filter(|&&i| i != last)
        .map(|&i| computed(&lease, i))
        .collect();
    outcomes.push((last, PointOutcome::Error("boom".into())));
    store.complete(&lease, &outcomes).await.unwrap();
    let p = store.job(job).await.unwrap().progress;
    assert_eq!(p.failed, 1);
    assert!(p.total > grid && p.queued == p.total - grid, "{p:?}");
    assert_eq!(p, store.recount(job).await.unwrap());

    // Failed by an expiry (the lease swept by `requeue_expired`).
    let (_dir2, mut store, alice) = open().await;
    store.set_max_attempts(1);
    let job = store.create_job(&alice, &spec).await.unwrap().id;
    let lease = store
        .lease("w", grid as usize - 1, 60)
        .await
        .unwrap()
        .unwrap();
    let outcomes: Vec<_> = lease.indices.iter().map(|&i| computed(&lease, i)).collect();
    store.complete(&lease, &outcomes).await.unwrap();
    assert_eq!(store.job(job).await.unwrap().progress.total, grid);
    store.lease("w", 1, 0).await.unwrap().unwrap();
    assert_eq!(store.requeue_expired().await.unwrap(), 1);
    let p = store.job(job).await.unwrap().progress;
    assert_eq!(p.failed, 1);
    assert!(p.total > grid, "{p:?}");
    assert_eq!(p, store.recount(job).await.unwrap());
    // The rest runs to the end; the failed point is bracketed across and never inserted again.
    drain(&store, 8).await;
    let info = store.job(job).await.unwrap();
    assert_eq!(info.state, JobState::Done);
    assert_eq!(info.progress, store.recount(job).await.unwrap());
}

#[tokio::test]
async fn the_queued_points_quota_cuts_refinement_instead_of_passing_it() {
    let spec = refine_spec();
    let grid = spec.point_count();
    let local = rotorsweep_explore::local::run(&spec).unwrap().len() as u64;
    // The limit is on points queued or running at once over the owner's jobs, the one in
    // force when the refine job was submitted: the refine job's grid is leased, then another
    // job of the same owner, submitted without a limit (leased points count, so under this one
    // it would be refused), fills the queue to the limit, so the first round has no room.
    let limit = 20;
    let quota = Quota {
        max_queued_points: Some(limit),
        max_running_jobs: None,
    };
    let (_dir, store, alice) = open().await;
    let job = store
        .create_job_within(&alice, &spec, &quota)
        .await
        .unwrap()
        .id;
    let lease = store.lease("w", 1000, 60).await.unwrap().unwrap();
    assert_eq!((lease.job_id, lease.indices.len()), (job, grid));
    let values: Vec<String> = (0..limit)
        .map(|i| format!("{}", 0.5 + 0.01 * i as f64))
        .collect();
    let filler = JobSpec::parse(&format!(
        r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
            "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        values.join(", ")
    ))
    .unwrap();
    assert!(matches!(
        store.create_job_within(&alice, &filler, &quota).await,
        Err(rotorsweep_store::StoreError::QuotaExceeded(_))
    ));
    let filler = store.create_job(&alice, &filler).await.unwrap().id;
    let outcomes: Vec<_> = lease.indices.iter().map(|&i| computed(&lease, i)).collect();
    store.complete(&lease, &outcomes).await.unwrap();
    let info = store.job(job).await.unwrap();
    assert_eq!(info.state, JobState::Done);
    assert!(info.refinement_cut);
    assert_eq!(info.progress.total, grid as u64);
    assert_eq!(info.progress, store.recount(job).await.unwrap());
    assert_eq!(store.job(filler).await.unwrap().progress.queued, limit);

    // Without a limit the same spec refines to the end and is not marked.
    let job = store.create_job(&alice, &spec).await.unwrap().id;
    drain(&store, 1000).await;
    let info = store.job(job).await.unwrap();
    assert!(!info.refinement_cut);
    assert_eq!(info.progress.total, local);
}

#[tokio::test]
async fn a_refine_job_whose_grid_is_cached_starts_with_its_first_round() {
    let spec = refine_spec();
    let plain = JobSpec::parse(
        r#"{"numerics": {"discard": 20, "keep": 16, "steps_per_period": 64},
            "sweep": [{"param": "s", "start": 0.5, "stop": 3.0, "step": 0.25}]}"#,
    )
    .unwrap();
    let (_dir, store, alice) = open().await;
    store.create_job(&alice, &plain).await.unwrap();
    drain(&store, 1000).await;
    let info = store.create_job(&alice, &spec).await.unwrap();
    assert_eq!(info.cached, spec.point_count() as u64);
    assert!(info.progress.queued > 0, "{:?}", info.progress);
    assert_eq!(info.progress, store.recount(info.id).await.unwrap());
    drain(&store, 1000).await;
    let local = rotorsweep_explore::local::run(&spec).unwrap();
    assert_eq!(stored(&store, info.id).await.len(), local.len());
}

/// The refine job of `crates/explore/tests/whirls.rs` around the fold of the analytic case
/// (alpha 1, f 0, G 0; the fold at s = 3.31051 by its closed form), from the upper contact
/// whirl's state at the fold (the start that test derives and prints): every point is
/// period-1, the orbit drops from the contact whirl (max R about 5.6) to the free one (0.55)
/// at the fold.
fn jump_spec(jump: Option<f64>) -> JobSpec {
    let mut refine = serde_json::json!({"tolerance": 0.125 / 128.0});
    if let Some(j) = jump {
        refine["jump"] = serde_json::json!(j);
    }
    let spec = serde_json::json!({
        "model": {"alpha": 1.0, "f": 0.0, "G": 0.0,
                  "initial": {"x": -2.56711615711994, "xdot": 4.585423612554026,
                              "y": -4.793531589648172, "ydot": -2.955712582525851}},
        "numerics": {"discard": 400, "keep": 64},
        "sweep": [{"param": "s", "start": 2.75045, "stop": 3.75045, "step": 0.125}],
        "refine": refine
    });
    JobSpec::parse(&spec.to_string()).unwrap()
}

#[tokio::test]
async fn a_jump_between_two_cycles_is_bracketed_to_the_tolerance_through_the_store() {
    // On regime changes only: the grid, nothing more (every point is period-1).
    let (_dir, store, alice) = open().await;
    let plain = jump_spec(None);
    let job = store.create_job(&alice, &plain).await.unwrap().id;
    drain(&store, 1000).await;
    assert_eq!(stored(&store, job).await.len(), plain.point_count());

    // On jumps: the local runner's points bitwise, whatever the lease sizes.
    let spec = jump_spec(Some(0.2));
    let local = rotorsweep_explore::local::run(&spec).unwrap();
    assert!(local.len() > spec.point_count(), "the spec refines nothing");
    for batch in [1, 5, 1000] {
        let (_dir, store, alice) = open().await;
        let job = store.create_job(&alice, &spec).await.unwrap().id;
        drain(&store, batch).await;
        let points = stored(&store, job).await;
        assert_eq!(points.len(), local.len(), "batch {batch}");
        let mut by_axis = Vec::new();
        for ((i, outcome), (j, want)) in points.iter().zip(&local) {
            assert_eq!(i, j, "batch {batch}");
            match outcome {
                StoredOutcome::Result(r, _) => {
                    assert!(results_bitwise_eq(r, want), "point {i}");
                    by_axis.push((spec.axis_position(*i), spec.point(*i as usize).model.s, r));
                }
                StoredOutcome::Failed(m) => panic!("point {i} failed: {m}"),
            }
        }
        let info = store.job(job).await.unwrap();
        assert_eq!(info.state, JobState::Done);
        assert_eq!(info.progress.total, local.len() as u64);
        assert_eq!(info.progress, store.recount(job).await.unwrap());
        // From the stored results: one drop of max R, between two period-1 points one lattice
        // step (at most the tolerance) apart, holding the closed form's fold.
        by_axis.sort_by_key(|p| p.0);
        for (_, s, r) in &by_axis {
            assert_eq!(
                r.regime.kind,
                rotorsweep_kernel::RegimeKind::Periodic(1),
                "s = {s}"
            );
        }
        let drops: Vec<_> = by_axis
            .windows(2)
            .filter(|w| (w[0].2.max_r - w[1].2.max_r).abs() > 1.0)
            .map(|w| (w[0].0, w[0].1, w[1].0, w[1].1))
            .collect();
        assert_eq!(drops.len(), 1, "batch {batch}: {drops:?}");
        let (qa, lo, qb, hi) = drops[0];
        assert_eq!(qb - qa, 1);
        assert!(hi - lo <= 0.125 / 128.0 * (1.0 + 1e-9));
        assert!(lo < 3.31051 && 3.31051 < hi, "[{lo}, {hi}]");
    }
}

/// A refine job of the convergence mode (`numerics.converge`, a cap short enough that some
/// points stay on their transient): its rounds read each point's convergence outcome from the
/// stored results, so that an unconverged point is no side of a bracket, and the job ends with
/// the local runner's points bitwise. Had the store compared regimes only (the fixed
/// discard's rule), its first round would differ: the test checks it would.
#[tokio::test]
async fn a_converging_refine_job_leaves_unconverged_points_out_of_its_brackets() {
    let spec = JobSpec::parse(
        r#"{"numerics": {"discard": 20, "keep": 32, "steps_per_period": 200,
                         "converge": {"block": 16, "tolerance": 1e-3, "cap": 32}},
            "sweep": [{"param": "s", "start": 1.0, "stop": 3.0, "step": 0.1}],
            "refine": {"tolerance": 0.0125}}"#,
    )
    .unwrap();
    let local = rotorsweep_explore::local::run(&spec).unwrap();
    let grid = spec.point_count();
    assert!(local.len() > grid, "the spec refines nothing");
    // The grid's first round by each rule: with the outcomes, and by regimes only.
    let on_grid: Vec<_> = local.iter().filter(|(i, _)| (*i as usize) < grid).collect();
    let with: Vec<_> = on_grid
        .iter()
        .map(|(i, r)| rotorsweep_explore::local::RefinePoint::of(&spec, *i, r))
        .collect();
    assert!(
        with.iter().any(|p| p.unconverged),
        "the cap leaves points unconverged"
    );
    let regimes_only: Vec<_> = with
        .iter()
        .map(|p| rotorsweep_explore::local::RefinePoint::regime(p.index, p.kind))
        .collect();
    assert_ne!(
        rotorsweep_explore::local::refinement_round(&spec, with.clone()),
        rotorsweep_explore::local::refinement_round(&spec, regimes_only),
        "the outcomes change the round"
    );
    let (_dir, store, alice) = open().await;
    let job = store.create_job(&alice, &spec).await.unwrap().id;
    drain(&store, 7).await;
    let points = stored(&store, job).await;
    assert_eq!(points.len(), local.len());
    for ((i, outcome), (j, want)) in points.iter().zip(&local) {
        assert_eq!(i, j);
        match outcome {
            StoredOutcome::Result(r, _) => assert!(results_bitwise_eq(r, want), "point {i}"),
            StoredOutcome::Failed(m) => panic!("point {i} failed: {m}"),
        }
    }
    assert_eq!(store.job(job).await.unwrap().state, JobState::Done);
}
