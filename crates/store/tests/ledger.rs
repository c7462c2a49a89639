//! The job counters through every transition of the points' states: after each one, the kept
//! counters (`JobInfo::progress`) equal a count of the points (`Store::recount`), and they
//! moved by what the transition says.

use std::time::Duration;

use rotorsweep_kernel::compute_point;
use rotorsweep_store::{remote_holder, Lease, PointOutcome, Progress, Store};

mod common;
use common::{reject, report, spec};

fn computed(lease: &Lease, index: u64) -> (u64, PointOutcome) {
    let r = compute_point(&lease.spec.point(index as usize));
    (index, PointOutcome::Computed(r, Duration::from_micros(1)))
}

fn error(index: u64) -> (u64, PointOutcome) {
    (index, PointOutcome::Error("boom".into()))
}

/// The kept counters, after checking them against a recount.
async fn progress(store: &Store, job: i64) -> Progress {
    let kept = store.job(job).await.unwrap().progress;
    assert_eq!(kept, store.recount(job).await.unwrap());
    kept
}

/// (queued, running, done, failed) of `p`.
fn q_r_d_f(p: Progress) -> (u64, u64, u64, u64) {
    (p.queued, p.running, p.done, p.failed)
}

#[tokio::test]
async fn every_transition_moves_the_counters_as_a_recount_does() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
    store.set_max_attempts(2);
    let (alice, token) = store.add_user("alice", false).await.unwrap();
    let job = store.create_job(&alice, &spec(8)).await.unwrap().id;
    assert_eq!(q_r_d_f(progress(&store, job).await), (8, 0, 0, 0));

    // Lease: queued -> running.
    let a = store.lease("w-a", 4, 60).await.unwrap().unwrap();
    assert_eq!(a.indices, [0, 1, 2, 3]);
    assert_eq!(q_r_d_f(progress(&store, job).await), (4, 4, 0, 0));

    // Complete, and an error with attempts left: running -> done, running -> queued.
    let n = store
        .complete(&a, &[computed(&a, 0), error(1)])
        .await
        .unwrap();
    assert_eq!(n, 2);
    assert_eq!(q_r_d_f(progress(&store, job).await), (5, 2, 1, 0));

    // Release: running -> queued, attempt given back.
    store.release(&a).await.unwrap();
    assert_eq!(q_r_d_f(progress(&store, job).await), (7, 0, 1, 0));

    // An error on the last attempt: running -> failed. Point 1 had one attempt already.
    let b = store.lease("w-b", 1, 60).await.unwrap().unwrap();
    assert_eq!(b.indices, [1]);
    store.complete(&b, &[error(1)]).await.unwrap();
    assert_eq!(q_r_d_f(progress(&store, job).await), (6, 0, 1, 1));

    // Retry: failed -> queued.
    store.retry_failed(job).await.unwrap();
    assert_eq!(q_r_d_f(progress(&store, job).await), (7, 0, 1, 0));

    // Expiry with an attempt left: running -> queued; then with none left: running -> failed.
    store.lease("w-c", 1, 0).await.unwrap().unwrap();
    assert_eq!(q_r_d_f(progress(&store, job).await), (6, 1, 1, 0));
    assert_eq!(store.requeue_expired().await.unwrap(), 1);
    assert_eq!(q_r_d_f(progress(&store, job).await), (7, 0, 1, 0));
    store.lease("w-c", 1, 0).await.unwrap().unwrap();
    assert_eq!(store.requeue_expired().await.unwrap(), 1);
    assert_eq!(q_r_d_f(progress(&store, job).await), (6, 0, 1, 1));

    // Lost workers (counted as an attempt) and given-back workers (not counted).
    store.lease("lost-0", 2, 600).await.unwrap().unwrap();
    store.lease("gone-0", 2, 600).await.unwrap().unwrap();
    assert_eq!(q_r_d_f(progress(&store, job).await), (2, 4, 1, 1));
    assert_eq!(store.release_workers("lost-").await.unwrap(), 2);
    assert_eq!(q_r_d_f(progress(&store, job).await), (4, 2, 1, 1));
    assert_eq!(store.give_back_workers("gone-").await.unwrap(), 2);
    assert_eq!(q_r_d_f(progress(&store, job).await), (6, 0, 1, 1));

    // Reject: a remote holder's results done -> queued, its live lease running -> queued.
    let holder = remote_holder(&token);
    let r = store
        .lease_for(&holder, "r", 2, 600)
        .await
        .unwrap()
        .unwrap();
    let reported: Vec<_> = r.indices.iter().map(|&i| computed(&r, i)).collect();
    report(&store, &r, &reported, &token).await;
    let live = store
        .lease_for(&holder, "r", 1, 600)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(live.indices.len(), 1);
    assert_eq!(q_r_d_f(progress(&store, job).await), (3, 1, 3, 1));
    assert_eq!(reject(&store, &token).await, 3);
    assert_eq!(q_r_d_f(progress(&store, job).await), (6, 0, 1, 1));

    // A job created over done results: those points start done (and cached).
    let again = store.create_job(&alice, &spec(8)).await.unwrap();
    assert_eq!(again.cached, 1);
    assert_eq!(q_r_d_f(progress(&store, again.id).await), (7, 0, 1, 0));
}

/// A refine job over s with a regime change or more at these numerics (checked below against
/// the local runner, which must refine it too).
fn refine_spec() -> rotorsweep_spec::JobSpec {
    rotorsweep_spec::JobSpec::parse(
        r#"{"numerics": {"discard": 20, "keep": 16, "steps_per_period": 64},
            "sweep": [{"param": "s", "start": 0.5, "stop": 3.0, "step": 0.25}],
            "refine": {"tolerance": 0.02}}"#,
    )
    .unwrap()
}

#[tokio::test]
async fn refinement_rounds_grow_the_total_and_queue_as_a_recount_does() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
    let (alice, _) = store.add_user("alice", false).await.unwrap();
    let spec = refine_spec();
    let grid = spec.point_count() as u64;
    let job = store.create_job(&alice, &spec).await.unwrap().id;
    assert_eq!(progress(&store, job).await.total, grid);
    let mut totals = vec![grid];
    // Small leases, so that a round is reported in several completions and only the last
    // one of each inserts the next round.
    while let Some(lease) = store.lease("w", 3, 60).await.unwrap() {
        let outcomes: Vec<_> = lease.indices.iter().map(|&i| computed(&lease, i)).collect();
        store.complete(&lease, &outcomes).await.unwrap();
        let p = progress(&store, job).await;
        assert_eq!(p.running, 0);
        assert_eq!(p.total, p.queued + p.done);
        if p.total != *totals.last().unwrap() {
            // A round is inserted only when the previous one is all done.
            assert_eq!(p.done, *totals.last().unwrap(), "{p:?}");
            totals.push(p.total);
        }
    }
    let local = rotorsweep_explore::local::run(&spec).unwrap();
    assert!(local.len() as u64 > grid, "the spec refines nothing");
    assert!(totals.len() > 2, "more than one round: {totals:?}");
    let p = progress(&store, job).await;
    assert_eq!(
        (p.total, p.done, p.queued),
        (local.len() as u64, p.total, 0)
    );
    let info = store.job(job).await.unwrap();
    assert_eq!(info.state, rotorsweep_store::JobState::Done);
    assert!(!info.refinement_cut);
    println!("rounds: totals {totals:?}");
}
