//! `Store::reject_reporter`, the store's side of a failed verification: the caught token is
//! refused from then on, every unverified result its user reported is queued again, its live
//! leases end, and nobody else's results or tokens change; the counters agree with the points.

use std::time::Duration;

use rotorsweep_kernel::compute_point;
use rotorsweep_store::{remote_holder, Lease, PointOutcome, Store};

mod common;
use common::{reject, report, spec};

fn computed(lease: &Lease) -> Vec<(u64, PointOutcome)> {
    lease
        .indices
        .iter()
        .map(|&i| {
            let r = compute_point(&lease.spec.point(i as usize));
            (i, PointOutcome::Computed(r, Duration::from_micros(1)))
        })
        .collect()
}

#[tokio::test]
async fn a_rejected_holder_loses_its_token_its_results_and_its_leases_and_no_one_else_does() {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("lab.db")).await.unwrap();
    let (alice, honest) = store.add_user("alice", false).await.unwrap();
    let (_, cheat) = store.add_user("mallory", false).await.unwrap();
    let job = store.create_job(&alice, &spec(10)).await.unwrap();
    let (h, c) = (remote_holder(&honest), remote_holder(&cheat));

    let a = store
        .lease_for(&h, "remote:alice:w", 3, 60)
        .await
        .unwrap()
        .unwrap();
    report(&store, &a, &computed(&a), &honest).await;
    let b = store
        .lease_for(&c, "remote:mallory:w", 3, 60)
        .await
        .unwrap()
        .unwrap();
    report(&store, &b, &computed(&b), &cheat).await;
    let live = store
        .lease_for(&c, "remote:mallory:w", 2, 60)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(store.job(job.id).await.unwrap().progress.done, 6);

    let requeued = reject(&store, &cheat).await;
    assert_eq!(requeued, 3 + 2);
    assert!(store.authenticate(&cheat).await.unwrap().is_none());
    assert!(store.authenticate(&honest).await.unwrap().is_some());
    assert!(store.lease_of(&live.token, &c).await.unwrap().is_none());

    let p = store.job(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.running, p.queued, p.failed), (3, 0, 7, 0));
    assert_eq!(p, store.recount(job.id).await.unwrap());
    for &i in &a.indices {
        assert!(
            store.point(job.id, i).await.unwrap().is_some(),
            "alice's {i} kept"
        );
    }
    for &i in &b.indices {
        assert!(
            store.point(job.id, i).await.unwrap().is_none(),
            "mallory's {i} gone"
        );
    }
    let tokens = store.tokens(None).await.unwrap();
    let state = |user: &str| tokens.iter().find(|t| t.user == user).unwrap().state();
    assert_eq!(state("mallory"), "disabled");
    assert_eq!(state("alice"), "active");

    // The requeued points are leased and stored again, by the honest holder.
    let again = store
        .lease_for(&h, "remote:alice:w", 10, 60)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(again.indices.len(), 7);
    report(&store, &again, &computed(&again), &honest).await;
    let p = store.job(job.id).await.unwrap().progress;
    assert_eq!((p.done, p.queued), (10, 0));
}
