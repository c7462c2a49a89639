//! Continuation chains in the queue, on a real SQLite file: segments in chain order, one holder
//! per chain at a time, each starting from the end state its predecessor stored, and an expired
//! lease resuming where the stored results end.

use std::sync::Arc;
use std::time::Duration;

use rotorsweep_kernel::compute_point_from;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{PointOutcome, Store};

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
