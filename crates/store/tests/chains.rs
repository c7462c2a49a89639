//! Continuation chains in the queue, on a real SQLite file: segments in chain order, one holder
//! per chain at a time, each starting from the end state its predecessor stored, and an expired
//! lease resuming where the stored results end.

use std::sync::Arc;
use std::time::Duration;

use rotorsweep_kernel::compute_point_from;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{remote_holder, Lease, PointOutcome, Store};

mod common;
use common::{reject, report};

fn chain_spec() -> JobSpec {
    JobSpec::parse(
        r#"{"numerics": {"discard": 2, "keep": 4, "steps_per_period": 32},
            "sweep": [{"param": "s", "start": 1, "stop": 2, "step": 0.25, "continuation": "both"}]}"#,
    )
    .unwrap()
}

/// The outcome a worker reports for `index` started from `start`: the kernel's own.
fn computed(spec: &JobSpec, index: u64, start: Option<&[u8]>) -> (PointOutcome, Option<Vec<u8>>) {
    let start = start.map(|b| rotorsweep_kernel::ContinuationState::from_bytes(b).unwrap());
    let (r, end) = compute_point_from(&spec.point(index as usize), start.as_ref()).unwrap();
    let end = end.map(|s| s.to_bytes());
    (
        PointOutcome::Continued(r, Duration::from_micros(1), end.clone()),
        end,
    )
}

#[tokio::test]
async fn chains_are_leased_as_segments_that_start_from_the_stored_end_state() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("c.db")).await.unwrap();
    let alice = store.add_user("alice", false).await.unwrap().0;
    let spec = chain_spec();
    assert_eq!(spec.chain_count(), 2);
    let job = store.create_job(&alice, &spec).await.unwrap();

    // Three points: the first segment of chain 0 (the up branch), from rest.
    let a = store.lease("w", 3, 60).await.unwrap().unwrap();
    assert_eq!(a.segments.len(), 1);
    assert_eq!(a.segments[0].indices, spec.chain(0)[..3]);
    assert_eq!(a.segments[0].start, None);
    // Chain 0 is running: the next lease takes chain 1 whole (5 points), never chain 0's tail.
    let b = store.lease("w", 8, 60).await.unwrap().unwrap();
    assert_eq!(b.segments.len(), 1);
    assert_eq!(b.segments[0].indices, spec.chain(1));
    // Both chains running: nothing to lease although points are queued.
    assert!(store.lease("w", 8, 60).await.unwrap().is_none());

    let mut last = None;
    let mut outcomes = Vec::new();
    for &i in &a.segments[0].indices {
        let (o, end) = computed(&spec, i, last.as_deref());
        outcomes.push((i, o));
        last = end;
    }
    assert_eq!(store.complete(&a, &outcomes).await.unwrap(), 3);
    // The tail of chain 0 starts from the state its third point stored.
    let c = store.lease("w", 8, 60).await.unwrap().unwrap();
    assert_eq!(c.segments[0].indices, spec.chain(0)[3..]);
    assert_eq!(c.segments[0].start, last.map(Arc::<[u8]>::from));
    // A released (or expired) lease gives the tail back; the next starts from the same
    // stored state.
    store.release(&c).await.unwrap();
    let d = store.lease("w", 8, 60).await.unwrap().unwrap();
    assert_eq!(d.segments[0], c.segments[0]);
    let _ = job;
}

/// A chain of six points, s = 1 .. 2.25 going up: chain 0, positions = indices.
fn six_up() -> JobSpec {
    JobSpec::parse(
        r#"{"numerics": {"discard": 2, "keep": 4, "steps_per_period": 32},
            "sweep": [{"param": "s", "start": 1, "stop": 2.25, "step": 0.25, "continuation": "up"}]}"#,
    )
    .unwrap()
}

/// The outcomes of a lease's one segment, computed in order from its start state, and the
/// state the last one ended in.
fn run_segment(lease: &Lease) -> (Vec<(u64, PointOutcome)>, Option<Vec<u8>>) {
    assert_eq!(lease.segments.len(), 1, "{:?}", lease.segments);
    let mut last = lease.segments[0].start.as_deref().map(<[u8]>::to_vec);
    let mut outcomes = Vec::new();
    for &i in &lease.segments[0].indices {
        let (o, end) = computed(&lease.spec, i, last.as_deref());
        outcomes.push((i, o));
        last = end;
    }
    (outcomes, last)
}

/// The stored end state of each done point of job `job`'s chain 0 (None: not done).
async fn done_points(store: &Store, job: i64, n: u64) -> Vec<bool> {
    let mut out = Vec::new();
    for i in 0..n {
        out.push(store.point(job, i).await.unwrap().is_some());
    }
    out
}

#[tokio::test]
async fn a_rejected_holder_takes_the_rest_of_its_chains_with_it_whoever_computed_them() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("r.db")).await.unwrap();
    let (alice, honest) = store.add_user("alice", false).await.unwrap();
    let (_, cheat) = store.add_user("mallory", false).await.unwrap();
    let (h, c) = (remote_holder(&honest), remote_holder(&cheat));
    let spec = six_up();
    assert_eq!(spec.chain(0), (0..6).collect::<Vec<u64>>());
    let job = store.create_job(&alice, &spec).await.unwrap();

    // Points 0..1 by the honest holder, 2..3 by the cheater, 4..5 by the honest one again
    // (from the state the cheater's point 3 handed on).
    let lease = |holder: &str| {
        let (store, holder) = (store.clone(), holder.to_owned());
        async move {
            store
                .lease_for(&holder, "remote:w", 2, 60)
                .await
                .unwrap()
                .unwrap()
        }
    };
    let a = lease(&h).await;
    let (outcomes, after_1) = run_segment(&a);
    report(&store, &a, &outcomes, &honest).await;
    let b = lease(&c).await;
    assert_eq!(b.segments[0].indices, [2, 3]);
    report(&store, &b, &run_segment(&b).0, &cheat).await;
    let d = lease(&h).await;
    assert_eq!(d.segments[0].indices, [4, 5]);
    report(&store, &d, &run_segment(&d).0, &honest).await;
    assert_eq!(store.job(job.id).await.unwrap().progress.done, 6);

    // The cheater's two results and the honest two computed after them.
    assert_eq!(reject(&store, &cheat).await, 4);
    assert_eq!(
        done_points(&store, job.id, 6).await,
        [true, true, false, false, false, false]
    );
    let p = store.job(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.running, p.queued, p.failed), (2, 0, 4, 0));
    assert_eq!(p, store.recount(job.id).await.unwrap());
    // The chain resumes at 2, from the state point 1 stored.
    let e = store
        .lease_for(&h, "remote:w", 8, 60)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(e.segments[0].indices, [2, 3, 4, 5]);
    assert_eq!(e.segments[0].start, after_1.map(Arc::<[u8]>::from));
}

#[tokio::test]
async fn a_rejection_fences_out_an_honest_lease_on_the_rest_of_the_chain() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("f.db")).await.unwrap();
    let (alice, honest) = store.add_user("alice", false).await.unwrap();
    let (_, cheat) = store.add_user("mallory", false).await.unwrap();
    let (h, c) = (remote_holder(&honest), remote_holder(&cheat));
    let job = store.create_job(&alice, &six_up()).await.unwrap();

    let b = store
        .lease_for(&c, "remote:m", 2, 60)
        .await
        .unwrap()
        .unwrap();
    let (outcomes, _) = run_segment(&b);
    report(&store, &b, &outcomes, &cheat).await;
    // The honest holder is computing 2..5 from the cheater's state when the cheat is caught.
    let d = store
        .lease_for(&h, "remote:a", 8, 60)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(d.segments[0].indices, [2, 3, 4, 5]);
    assert_eq!(reject(&store, &cheat).await, 2 + 4);
    let p = store.job(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.running, p.queued), (0, 0, 6));
    assert_eq!(p, store.recount(job.id).await.unwrap());
    // Its report, computed from the rejected state, stores nothing; its lease is gone.
    assert_eq!(report(&store, &d, &run_segment(&d).0, &honest).await, 0);
    assert!(!store.renew(&d, 60).await.unwrap());
    assert_eq!(done_points(&store, job.id, 6).await, [false; 6]);
    // The chain starts again from rest, the honest holder's attempt given back.
    let e = store
        .lease_for(&h, "remote:a", 8, 60)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(e.segments[0].indices, (0..6).collect::<Vec<u64>>());
    assert_eq!(e.segments[0].start, None);
    for i in 0..6 {
        assert_eq!(
            store.point_attempts(job.id, i).await.unwrap(),
            Some(1),
            "{i}"
        );
    }
    assert_eq!(
        store.recount(job.id).await.unwrap(),
        store.job(job.id).await.unwrap().progress
    );
}

/// Leases chain 0 of [`six_up`] up to position 1 and stores it; returns the stored end state
/// of point 1.
async fn first_two(store: &Store) -> Option<Vec<u8>> {
    let a = store.lease("w", 2, 60).await.unwrap().unwrap();
    assert_eq!(a.segments[0].indices, [0, 1]);
    let (outcomes, end) = run_segment(&a);
    assert_eq!(store.complete(&a, &outcomes).await.unwrap(), 2);
    end
}

#[tokio::test]
async fn an_expired_lease_after_a_partial_report_gives_back_the_tail_from_the_last_stored_state() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("e.db")).await.unwrap();
    let alice = store.add_user("alice", false).await.unwrap().0;
    let job = store.create_job(&alice, &six_up()).await.unwrap();
    first_two(&store).await;
    // A one-second lease of 2..5; the holder reports 2..3 and is lost.
    let b = store.lease("w", 8, 1).await.unwrap().unwrap();
    assert_eq!(b.segments[0].indices, [2, 3, 4, 5]);
    let (outcomes, _) = run_segment(&b);
    assert_eq!(store.complete(&b, &outcomes[..2]).await.unwrap(), 2);
    let after_3 = match &outcomes[1].1 {
        PointOutcome::Continued(_, _, end) => end.clone(),
        o => panic!("{o:?}"),
    };
    // While it holds 4..5 the chain is its own: no one else gets the tail.
    assert!(store.lease("other", 8, 60).await.unwrap().is_none());
    tokio::time::sleep(Duration::from_millis(1100)).await;
    // Expired: the tail starts again from the state point 3 stored, not from point 1's.
    let c = store.lease("other", 8, 60).await.unwrap().unwrap();
    assert_eq!(c.segments[0].indices, [4, 5]);
    assert_eq!(c.segments[0].start, after_3.map(Arc::<[u8]>::from));
    // The late holder's report of 4..5 is fenced out.
    assert_eq!(store.complete(&b, &outcomes[2..]).await.unwrap(), 0);
    let p = store.job(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.running, p.queued), (4, 2, 0));
    assert_eq!(p, store.recount(job.id).await.unwrap());
}

#[tokio::test]
async fn a_lease_renewed_after_a_partial_report_keeps_its_chain_tail() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("n.db")).await.unwrap();
    let alice = store.add_user("alice", false).await.unwrap().0;
    let job = store.create_job(&alice, &six_up()).await.unwrap();
    first_two(&store).await;
    let b = store.lease("w", 8, 60).await.unwrap().unwrap();
    let (outcomes, _) = run_segment(&b);
    assert_eq!(store.complete(&b, &outcomes[..2]).await.unwrap(), 2);
    assert!(store.renew(&b, 60).await.unwrap());
    // Renewed, it still holds 4..5: nothing of the chain can be leased.
    assert!(store.lease("other", 8, 60).await.unwrap().is_none());
    assert_eq!(store.complete(&b, &outcomes[2..]).await.unwrap(), 2);
    let p = store.job(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.running, p.queued), (6, 0, 0));
    assert_eq!(p, store.recount(job.id).await.unwrap());
}

#[tokio::test]
async fn a_point_failing_mid_segment_gives_back_the_rest_and_resumes_from_its_predecessor() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("m.db")).await.unwrap();
    let alice = store.add_user("alice", false).await.unwrap().0;
    let job = store.create_job(&alice, &six_up()).await.unwrap();
    first_two(&store).await;
    let b = store.lease("w", 8, 60).await.unwrap().unwrap();
    let (mut outcomes, _) = run_segment(&b);
    let after_2 = match &outcomes[0].1 {
        PointOutcome::Continued(_, _, end) => end.clone(),
        o => panic!("{o:?}"),
    };
    // Point 3 errs (attempts left); 4..5 were computed from whatever it handed on.
    outcomes[1].1 = PointOutcome::Error("a worker fault".into());
    assert_eq!(store.complete(&b, &outcomes).await.unwrap(), 2);
    let p = store.job(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.running, p.queued), (3, 0, 3));
    assert_eq!(p, store.recount(job.id).await.unwrap());
    let c = store.lease("w", 8, 60).await.unwrap().unwrap();
    assert_eq!(c.segments[0].indices, [3, 4, 5]);
    assert_eq!(c.segments[0].start, after_2.map(Arc::<[u8]>::from));
    // The given-back points' attempt came back; the erring one's counted.
    assert_eq!(store.point_attempts(job.id, 3).await.unwrap(), Some(2));
    assert_eq!(store.point_attempts(job.id, 4).await.unwrap(), Some(1));
}

#[tokio::test]
async fn retrying_a_failed_chain_point_recomputes_the_points_after_it_from_its_state() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = Store::open(&dir.path().join("f.db")).await.unwrap();
    store.set_max_attempts(1);
    let alice = store.add_user("alice", false).await.unwrap().0;
    let job = store.create_job(&alice, &six_up()).await.unwrap();
    let after_1 = first_two(&store).await;
    // Point 2 fails for good; 3..5 then start from the initial conditions (the chain rule
    // after a point with no end state), as a worker computes them.
    let b = store.lease("w", 8, 60).await.unwrap().unwrap();
    assert_eq!(b.segments[0].indices, [2, 3, 4, 5]);
    let mut outcomes = vec![(2, PointOutcome::Error("a worker fault".into()))];
    let mut last: Option<Vec<u8>> = None;
    for i in 3..6 {
        let (o, end) = computed(&b.spec, i, last.as_deref());
        outcomes.push((i, o));
        last = end;
    }
    assert_eq!(store.complete(&b, &outcomes).await.unwrap(), 4);
    let p = store.job(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.failed, p.queued), (5, 1, 0));

    // Retried, point 2 may succeed: 3..5 must then follow from its state, so they go back
    // with it, and the chain resumes at 2 from the state point 1 stored.
    let p = store.retry_failed(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.running, p.queued, p.failed), (2, 0, 4, 0));
    assert_eq!(p, store.recount(job.id).await.unwrap());
    assert_eq!(
        done_points(&store, job.id, 6).await,
        [true, true, false, false, false, false]
    );
    let c = store.lease("w", 8, 60).await.unwrap().unwrap();
    assert_eq!(c.segments[0].indices, [2, 3, 4, 5]);
    assert_eq!(c.segments[0].start, after_1.map(Arc::<[u8]>::from));
}
