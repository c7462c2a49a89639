//! Leases that only their holder can touch, on a real SQLite file: random tokens, the holder
//! check, renewal by the granted length, releases that give the attempt back, and priority
//! within a user.

use std::collections::HashSet;
use std::time::{SystemTime, UNIX_EPOCH};

use rotorsweep_spec::JobSpec;
use rotorsweep_store::{remote_holder, PointOutcome, Store, User, LOCAL_HOLDER};

async fn store() -> (tempfile::TempDir, Store) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("l.db")).await.unwrap();
    (dir, store)
}

fn spec(n: usize, extra: &str) -> JobSpec {
    JobSpec::parse(&format!(
        r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}}, {extra}
            "sweep": [{{"param": "s", "start": 1, "stop": {n}, "step": 1}}]}}"#
    ))
    .unwrap()
}

async fn user(store: &Store, name: &str) -> User {
    store.add_user(name, false).await.unwrap().0
}

fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_millis() as i64
}

#[tokio::test]
async fn ten_thousand_lease_tokens_are_distinct_random_and_not_sequential() {
    let (_dir, store) = store().await;
    let alice = user(&store, "alice").await;
    store.create_job(&alice, &spec(10_000, "")).await.unwrap();
    let mut tokens = Vec::with_capacity(10_000);
    // Leases that outlast the test (10,000 of them take a minute or more on a loaded
    // machine; an expired one would hand its point out again).
    while let Some(lease) = store.lease("w-0", 1, 3_600).await.unwrap() {
        tokens.push(lease.token);
    }
    assert_eq!(tokens.len(), 10_000);
    let distinct: HashSet<&String> = tokens.iter().collect();
    assert_eq!(
        distinct.len(),
        tokens.len(),
        "a lease token was given twice"
    );
    for t in &tokens {
        // At least 128 bits: 32 hex digits or more.
        assert!(
            t.len() >= 32 && t.chars().all(|c| c.is_ascii_hexdigit()),
            "{t}"
        );
    }
    // Not a sequence: consecutive tokens, read as numbers, are not a small step apart (for
    // random 128-bit prefixes, a gap below 2^64 has probability 2^-64 per pair).
    let prefix = |t: &str| u128::from_str_radix(&t[..32], 16).unwrap();
    for pair in tokens.windows(2) {
        let (a, b) = (prefix(&pair[0]), prefix(&pair[1]));
        assert!(a.abs_diff(b) > 1u128 << 64, "{} then {}", pair[0], pair[1]);
    }
}

#[tokio::test]
async fn a_lease_exists_only_for_the_holder_that_took_it() {
    let (_dir, store) = store().await;
    let alice = user(&store, "alice").await;
    let job = store.create_job(&alice, &spec(8, "")).await.unwrap();
    let a1 = remote_holder("rs_alices_first_token");
    let a2 = remote_holder("rs_alices_second_token");
    let lease = store.lease_for(&a1, "w", 4, 60).await.unwrap().unwrap();
    let found = store.lease_of(&lease.token, &a1).await.unwrap().unwrap();
    assert_eq!(found.indices, lease.indices);
    assert_eq!(found.job_id, job.id);
    assert_eq!(found.seconds, 60);
    assert!(store.lease_of(&lease.token, &a2).await.unwrap().is_none());
    assert!(store
        .lease_of(&lease.token, LOCAL_HOLDER)
        .await
        .unwrap()
        .is_none());
    // The server's own leases are no remote caller's.
    let local = store.lease("local-0", 4, 60).await.unwrap().unwrap();
    assert!(store.lease_of(&local.token, &a1).await.unwrap().is_none());
    assert!(store
        .lease_of(&local.token, LOCAL_HOLDER)
        .await
        .unwrap()
        .is_some());
    assert!(store.lease_of("00ff", &a1).await.unwrap().is_none());
}

#[tokio::test]
async fn renew_extends_by_the_granted_length() {
    let (_dir, store) = store().await;
    let alice = user(&store, "alice").await;
    store.create_job(&alice, &spec(4, "")).await.unwrap();
    let lease = store.lease("w", 4, 7).await.unwrap().unwrap();
    assert_eq!(lease.seconds, 7);
    let before = now_ms();
    assert!(store.renew(&lease, lease.seconds).await.unwrap());
    let after = now_ms();
    let expires = store.lease_expires_at(&lease.token).await.unwrap().unwrap();
    assert!(
        (before + 7000..=after + 7000).contains(&expires),
        "renewed to {} ms from now",
        expires - after
    );
}

#[tokio::test]
async fn release_gives_the_attempt_back() {
    let (_dir, store) = store().await;
    let alice = user(&store, "alice").await;
    let job = store.create_job(&alice, &spec(1, "")).await.unwrap();
    // Far more releases than attempts: none of them counts.
    for _ in 0..10 {
        let lease = store.lease("w", 1, 60).await.unwrap().unwrap();
        store.release(&lease).await.unwrap();
        // A released lease's token names nothing any more.
        assert!(!store.renew(&lease, 60).await.unwrap());
    }
    let lease = store.lease("w", 1, 60).await.unwrap().unwrap();
    let stored = store
        .complete(&lease, &[(0, PointOutcome::Error("boom".into()))])
        .await
        .unwrap();
    assert_eq!(stored, 1);
    let info = store.job(job.id).await.unwrap();
    // First real attempt failed: queued again, not failed.
    assert_eq!(info.progress.failed, 0, "{info:?}");
    assert_eq!(info.progress.queued, 1, "{info:?}");
}

#[tokio::test]
async fn priority_orders_a_users_jobs_and_not_the_users() {
    let (_dir, store) = store().await;
    let alice = user(&store, "alice").await;
    let bob = user(&store, "bob").await;
    let low = store.create_job(&alice, &spec(4, "")).await.unwrap();
    let high = store
        .create_job(&alice, &spec(4, r#""priority": 5,"#))
        .await
        .unwrap();
    let bobs = store.create_job(&bob, &spec(4, "")).await.unwrap();
    let order: Vec<i64> = {
        let mut v = Vec::new();
        while let Some(l) = store.lease("w", 2, 60).await.unwrap() {
            v.push(l.job_id);
        }
        v
    };
    // Round robin between alice and bob; within alice, the higher priority first.
    assert_eq!(
        order,
        vec![high.id, bobs.id, high.id, bobs.id, low.id, low.id]
    );
}
