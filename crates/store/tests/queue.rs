//! The store's queue on real SQLite files: leasing, fencing, completing, releasing, expiry,
//! retries, round robin between users, and concurrent workers.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use rotorsweep_kernel::{compute_point, PointResult, Status};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{
    results_bitwise_eq, JobAction, JobState, PointOutcome, Store, StoreError, StoredOutcome,
};

mod support;
use support::*;

#[tokio::test]
async fn job_lifecycle_lease_complete_progress() {
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let s = spec(20);
    let job = d.store.create_job(&alice, &s).await.unwrap();
    assert_eq!(job.state, JobState::Queued);
    assert_eq!(job.owner, "alice");
    assert_eq!(job.owner_id, alice.id);
    assert_eq!(job.name.as_deref(), Some("test 20"));
    assert_progress(job.progress, 20, 0, 0, 0, 20);
    assert!(job.created_at.ends_with('Z') && job.created_at.contains('T'));
    assert_eq!(*d.store.job_spec(job.id).await.unwrap(), s);
    assert_eq!(
        JobSpec::parse(&d.store.job_spec_json(job.id).await.unwrap()).unwrap(),
        s
    );

    let lease = d.store.lease("w-0", 8, 60).await.unwrap().unwrap();
    assert_eq!(lease.job_id, job.id);
    assert_eq!(lease.indices, (0..8).collect::<Vec<u64>>());
    assert_eq!(lease.worker, "w-0");
    let info = d.store.job(job.id).await.unwrap();
    assert_eq!(info.state, JobState::Running);
    assert_progress(info.progress, 20, 0, 0, 8, 12);
    let running = d.store.running_points().await.unwrap();
    assert_eq!(running.len(), 8);
    assert!(running
        .iter()
        .all(|(j, _, w, t)| *j == job.id && w == "w-0" && *t == lease.token));

    let outcomes = computed(&lease);
    assert_eq!(d.store.complete(&lease, &outcomes).await.unwrap(), 8);
    // Completing again stores nothing: the points are no longer under this lease.
    assert_eq!(d.store.complete(&lease, &outcomes).await.unwrap(), 0);
    let info = d.store.job(job.id).await.unwrap();
    assert_progress(info.progress, 20, 8, 0, 0, 12);
    assert_eq!(info.state, JobState::Running);
    counters_agree(&d.store, job.id).await;

    let (page, next) = d.store.points(job.id, 0, 5).await.unwrap();
    assert_eq!(
        page.iter().map(|p| p.index).collect::<Vec<_>>(),
        vec![0, 1, 2, 3, 4]
    );
    assert_eq!(next, Some(5));
    let (page, next) = d.store.points(job.id, 5, 5).await.unwrap();
    assert_eq!(
        page.iter().map(|p| p.index).collect::<Vec<_>>(),
        vec![5, 6, 7]
    );
    assert_eq!(next, None);
    let (page, next) = d.store.points(job.id, 3, 5).await.unwrap();
    assert_eq!(page.len(), 5);
    assert_eq!(next, None, "nothing finished beyond index 7");
    for p in &page {
        let StoredOutcome::Result(r, t) = &p.outcome else {
            panic!("{p:?}")
        };
        assert!(results_bitwise_eq(r, &compute(&lease, p.index)));
        assert_eq!(*t, Duration::from_micros(1234 + p.index));
    }
    assert!(d.store.point(job.id, 7).await.unwrap().is_some());
    assert!(d.store.point(job.id, 8).await.unwrap().is_none());
    assert!(d.store.point(job.id, u64::MAX).await.unwrap().is_none());

    // The rest, in two more leases.
    let mut leases = 1;
    while let Some(l) = d.store.lease("w-0", 8, 60).await.unwrap() {
        assert_eq!(
            d.store.complete(&l, &computed(&l)).await.unwrap(),
            l.indices.len()
        );
        leases += 1;
    }
    assert_eq!(leases, 3);
    let info = d.store.job(job.id).await.unwrap();
    assert_eq!(info.state, JobState::Done);
    assert_progress(info.progress, 20, 20, 0, 0, 0);
    counters_agree(&d.store, job.id).await;
    let (all, next) = d.store.points(job.id, 0, 1000).await.unwrap();
    assert_eq!(all.len(), 20);
    assert_eq!(next, None);
    let metrics = d.store.metrics().await.unwrap();
    assert_eq!((metrics.done, metrics.queued, metrics.running), (20, 0, 0));

    // Unknown ids.
    assert!(matches!(
        d.store.job(job.id + 100).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        d.store.job_spec(-1).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        d.store.points(999, 0, 10).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        d.store.point(999, 0).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        d.store.change_job(999, JobAction::Pause).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        d.store.retry_failed(999).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        d.store.delete_job(999).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        d.store.recount(999).await,
        Err(StoreError::NotFound)
    ));
    assert!(d.store.integrity_check().await.unwrap());
}

#[tokio::test]
async fn results_round_trip_bitwise_through_sqlite() {
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let job = d
        .store
        .create_job(&alice, &spec_with(3, r#""outputs": {"lyapunov": true},"#))
        .await
        .unwrap();
    let lease = d.store.lease("w", 3, 60).await.unwrap().unwrap();
    let mut outcomes = computed(&lease);
    // A diverged point and odd values a real kernel could in principle produce.
    let mut p = lease.spec.point(1);
    p.numerics.divergence_radius = compute_point(&p).max_r * 0.5;
    let diverged = compute_point(&p);
    assert!(matches!(diverged.status, Status::Diverged { .. }));
    outcomes[1].1 = PointOutcome::Computed(diverged.clone(), Duration::from_nanos(1));
    let PointOutcome::Computed(odd, _) = &mut outcomes[2].1 else {
        unreachable!()
    };
    odd.rub_fraction = -0.0;
    odd.max_r = f64::INFINITY;
    odd.poincare.x[0] = -0.0;
    odd.poincare.y[0] = f64::MIN_POSITIVE / 7.0;
    odd.lle = Some(-f64::MAX);
    // A NaN with a payload (SQLite would make a bound NaN NULL).
    odd.regime.stretching = Some(f64::from_bits(0x7ff8_0000_dead_beef));
    let odd = odd.clone();
    assert_eq!(d.store.complete(&lease, &outcomes).await.unwrap(), 3);

    let (points, _) = d.store.points(job.id, 0, 10).await.unwrap();
    let got: Vec<PointResult> = points
        .into_iter()
        .map(|p| match p.outcome {
            StoredOutcome::Result(r, _) => r,
            o => panic!("{o:?}"),
        })
        .collect();
    let first = compute(&lease, 0);
    assert!(first.lle.is_some());
    assert!(results_bitwise_eq(&got[0], &first));
    assert!(results_bitwise_eq(&got[1], &diverged));
    assert!(results_bitwise_eq(&got[2], &odd), "{:?}\n{:?}", got[2], odd);
}

#[tokio::test]
async fn fencing_expired_lease_cannot_overwrite() {
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let job = d.store.create_job(&alice, &spec(4)).await.unwrap();
    let first = d.store.lease("slow", 4, 1).await.unwrap().unwrap();
    assert!(d.store.renew(&first, 1).await.unwrap());
    assert_eq!(
        d.store.requeue_expired().await.unwrap(),
        0,
        "not expired yet"
    );
    tokio::time::sleep(Duration::from_millis(1100)).await;
    assert_eq!(d.store.requeue_expired().await.unwrap(), 4);
    assert_progress(d.store.job(job.id).await.unwrap().progress, 4, 0, 0, 0, 4);
    // The expired holder can no longer renew.
    assert!(!d.store.renew(&first, 60).await.unwrap());

    let second = d.store.lease("fast", 4, 60).await.unwrap().unwrap();
    assert_ne!(second.token, first.token);
    assert_eq!(second.indices, first.indices);
    // The first worker reports late, with wrong numbers: nothing is stored.
    let mut late = computed(&first);
    for (_, o) in late.iter_mut() {
        if let PointOutcome::Computed(r, _) = o {
            r.max_r = 12345.0;
        }
    }
    assert_eq!(d.store.complete(&first, &late).await.unwrap(), 0);
    d.store.release(&first).await.unwrap();
    assert_progress(d.store.job(job.id).await.unwrap().progress, 4, 0, 0, 4, 0);
    assert_eq!(
        d.store.complete(&second, &computed(&second)).await.unwrap(),
        4
    );
    let (points, _) = d.store.points(job.id, 0, 10).await.unwrap();
    for p in points {
        let StoredOutcome::Result(r, _) = p.outcome else {
            panic!()
        };
        assert_ne!(r.max_r, 12345.0);
        assert!(results_bitwise_eq(&r, &compute(&second, p.index)));
    }
    assert_eq!(d.store.job(job.id).await.unwrap().state, JobState::Done);
    counters_agree(&d.store, job.id).await;
}

#[tokio::test]
async fn lease_requeues_expired_itself() {
    let d = db().await;
    assert!(
        d.store.lease("a", 2, 60).await.unwrap().is_none(),
        "no job, no lease"
    );
    let alice = user(&d.store, "alice").await;
    let job = d.store.create_job(&alice, &spec(2)).await.unwrap();
    assert!(d.store.lease("a", 0, 60).await.unwrap().is_none());
    let first = d.store.lease("a", 2, 0).await.unwrap().unwrap();
    // lease_seconds 0: expired at once, and the next lease takes the points back.
    let second = d.store.lease("b", 2, 60).await.unwrap().unwrap();
    assert_eq!(second.indices, first.indices);
    assert_eq!(
        d.store.complete(&first, &computed(&first)).await.unwrap(),
        0
    );
    assert_eq!(d.store.point_attempts(job.id, 0).await.unwrap(), Some(2));
    counters_agree(&d.store, job.id).await;
}

#[tokio::test]
async fn bounded_retries_keep_the_message() {
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let job = d.store.create_job(&alice, &spec(2)).await.unwrap();
    assert_eq!(d.store.max_attempts(), 3);
    for attempt in 1..=3u32 {
        let lease = d.store.lease("w", 1, 60).await.unwrap().unwrap();
        assert_eq!(lease.indices, vec![0]);
        let msg = format!("panicked: boom {attempt}");
        let n = d
            .store
            .complete(&lease, &[(0, PointOutcome::Error(msg))])
            .await
            .unwrap();
        assert_eq!(n, 1);
        assert_eq!(
            d.store.point_attempts(job.id, 0).await.unwrap(),
            Some(attempt)
        );
        let p = d.store.job(job.id).await.unwrap().progress;
        if attempt < 3 {
            assert_progress(p, 2, 0, 0, 0, 2);
            assert!(d.store.point(job.id, 0).await.unwrap().is_none());
        } else {
            assert_progress(p, 2, 0, 1, 0, 1);
        }
    }
    let failed = d.store.point(job.id, 0).await.unwrap().unwrap();
    assert_eq!(
        failed.outcome,
        StoredOutcome::Failed("panicked: boom 3".into())
    );
    // Point 1 is next; the failed one is not leased again.
    let lease = d.store.lease("w", 5, 60).await.unwrap().unwrap();
    assert_eq!(lease.indices, vec![1]);
    d.store.complete(&lease, &computed(&lease)).await.unwrap();
    let info = d.store.job(job.id).await.unwrap();
    assert_eq!(info.state, JobState::Done);
    assert_progress(info.progress, 2, 1, 1, 0, 0);
    let (points, next) = d.store.points(job.id, 0, 10).await.unwrap();
    assert_eq!(points.len(), 2);
    assert_eq!(next, None);
    assert!(matches!(points[0].outcome, StoredOutcome::Failed(_)));

    // retry_failed re-queues it with fresh attempts.
    let info = d.store.retry_failed(job.id).await.unwrap();
    assert_progress(info.progress, 2, 1, 0, 0, 1);
    assert_eq!(info.state, JobState::Running);
    assert_eq!(d.store.point_attempts(job.id, 0).await.unwrap(), Some(0));
    assert!(matches!(
        d.store.retry_failed(job.id).await,
        Err(StoreError::Conflict(_))
    ));
    let lease = d.store.lease("w", 5, 60).await.unwrap().unwrap();
    assert_eq!(lease.indices, vec![0]);
    d.store.complete(&lease, &computed(&lease)).await.unwrap();
    assert_progress(d.store.job(job.id).await.unwrap().progress, 2, 2, 0, 0, 0);
    counters_agree(&d.store, job.id).await;
}

#[tokio::test]
async fn expired_leases_count_as_attempts() {
    let d = db().await;
    let mut store = d.store.clone();
    store.set_max_attempts(2);
    let alice = user(&store, "alice").await;
    let job = store.create_job(&alice, &spec(1)).await.unwrap();
    store.lease("crashy", 1, 0).await.unwrap().unwrap();
    store.lease("crashy", 1, 0).await.unwrap().unwrap();
    assert_eq!(store.requeue_expired().await.unwrap(), 1);
    let info = store.job(job.id).await.unwrap();
    assert_progress(info.progress, 1, 0, 1, 0, 0);
    let Some(p) = store.point(job.id, 0).await.unwrap() else {
        panic!()
    };
    let StoredOutcome::Failed(msg) = p.outcome else {
        panic!()
    };
    assert!(
        msg.contains("lease expired") && msg.contains("crashy"),
        "{msg}"
    );
    // The original handle kept its own limit.
    assert_eq!(d.store.max_attempts(), 3);
}

#[tokio::test]
async fn round_robin_between_users() {
    let d = db().await;
    let a = user(&d.store, "a").await;
    let b = user(&d.store, "b").await;
    let big = d.store.create_job(&a, &spec(200)).await.unwrap();
    let small = d.store.create_job(&b, &spec(5)).await.unwrap();
    let first = d.store.lease("w", 4, 60).await.unwrap().unwrap();
    let second = d.store.lease("w", 4, 60).await.unwrap().unwrap();
    assert!(
        [first.job_id, second.job_id].contains(&small.id),
        "{} {}",
        first.job_id,
        second.job_id
    );
    // Alternating while both have work.
    let mut jobs = vec![first.job_id, second.job_id];
    for _ in 0..2 {
        jobs.push(d.store.lease("w", 1, 60).await.unwrap().unwrap().job_id);
    }
    assert_eq!(jobs, vec![big.id, small.id, big.id, small.id]);
    // b has nothing queued left: a gets every lease.
    for _ in 0..3 {
        assert_eq!(
            d.store.lease("w", 1, 60).await.unwrap().unwrap().job_id,
            big.id
        );
    }
    // Oldest job first within a user.
    let newer = d.store.create_job(&a, &spec(3)).await.unwrap();
    let c = user(&d.store, "c").await;
    let c_job = d.store.create_job(&c, &spec(1)).await.unwrap();
    assert_eq!(
        d.store.lease("w", 1, 60).await.unwrap().unwrap().job_id,
        c_job.id
    );
    assert_eq!(
        d.store.lease("w", 1, 60).await.unwrap().unwrap().job_id,
        big.id
    );
    assert_ne!(newer.id, big.id);
}

#[tokio::test]
async fn release_and_release_workers() {
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let job = d.store.create_job(&alice, &spec(12)).await.unwrap();
    let mine_0 = d
        .store
        .lease("server-1234-0", 3, 600)
        .await
        .unwrap()
        .unwrap();
    let mine_1 = d
        .store
        .lease("server-1234-1", 3, 600)
        .await
        .unwrap()
        .unwrap();
    let remote = d.store.lease("remote_x", 3, 600).await.unwrap().unwrap();
    let tricky = d.store.lease("serverX", 1, 600).await.unwrap().unwrap();
    assert_progress(d.store.job(job.id).await.unwrap().progress, 12, 0, 0, 10, 2);
    assert_eq!(d.store.release_workers("server-1234-").await.unwrap(), 6);
    // LIKE metacharacters in the prefix are literal.
    assert_eq!(d.store.release_workers("server_").await.unwrap(), 0);
    assert_eq!(d.store.release_workers("remote%").await.unwrap(), 0);
    assert_progress(d.store.job(job.id).await.unwrap().progress, 12, 0, 0, 4, 8);
    assert_eq!(
        d.store.complete(&mine_0, &computed(&mine_0)).await.unwrap(),
        0
    );
    assert!(!d.store.renew(&mine_1, 60).await.unwrap());
    assert!(d.store.renew(&remote, 60).await.unwrap());
    // A graceful release does not count an attempt.
    d.store.release(&remote).await.unwrap();
    assert_eq!(
        d.store
            .point_attempts(job.id, remote.indices[0])
            .await
            .unwrap(),
        Some(0)
    );
    assert_eq!(
        d.store
            .point_attempts(job.id, mine_0.indices[0])
            .await
            .unwrap(),
        Some(1)
    );
    assert_progress(d.store.job(job.id).await.unwrap().progress, 12, 0, 0, 1, 11);
    assert_eq!(
        d.store.complete(&tricky, &computed(&tricky)).await.unwrap(),
        1
    );
    counters_agree(&d.store, job.id).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn concurrent_workers_never_double_lease() {
    let d = db().await;
    let a = user(&d.store, "a").await;
    let b = user(&d.store, "b").await;
    let ja = d.store.create_job(&a, &spec(150)).await.unwrap();
    let jb = d.store.create_job(&b, &spec(90)).await.unwrap();
    let stand_in = Arc::new(compute_point(&job_point(&d.store, ja.id, 0).await));
    // Half the workers go through a second store on the same file (another process, as far as
    // SQLite is concerned): its writes wait on the busy timeout instead of failing.
    let other = Store::open(&d.path).await.unwrap();
    let mut tasks = Vec::new();
    for w in 0..8 {
        let store = if w % 2 == 0 {
            d.store.clone()
        } else {
            other.clone()
        };
        let stand_in = stand_in.clone();
        tasks.push(tokio::spawn(async move {
            let mut seen: Vec<(i64, u64)> = Vec::new();
            let name = format!("w-{w}");
            while let Some(l) = store.lease(&name, 1 + w % 5, 60).await.unwrap() {
                let outcomes: Vec<_> = l
                    .indices
                    .iter()
                    .map(|&i| {
                        (
                            i,
                            PointOutcome::Computed((*stand_in).clone(), Duration::ZERO),
                        )
                    })
                    .collect();
                tokio::task::yield_now().await;
                let n = store.complete(&l, &outcomes).await.unwrap();
                assert_eq!(n, l.indices.len());
                seen.extend(l.indices.iter().map(|&i| (l.job_id, i)));
            }
            seen
        }));
    }
    let mut count: HashMap<(i64, u64), usize> = HashMap::new();
    for t in tasks {
        for k in t.await.unwrap() {
            *count.entry(k).or_default() += 1;
        }
    }
    // The two jobs share a few points (s = 0.5, ...): one computed first gives its result to
    // the other's when a lease of that one finds it done, so that one is never leased.
    let cached =
        d.store.job(ja.id).await.unwrap().cached + d.store.job(jb.id).await.unwrap().cached;
    assert_eq!(count.len() as u64 + cached, 240);
    assert!(count.values().all(|&n| n == 1));
    for (job, n) in [(ja.id, 150), (jb.id, 90)] {
        let info = d.store.job(job).await.unwrap();
        assert_eq!(info.state, JobState::Done);
        assert_progress(info.progress, n, n, 0, 0, 0);
        counters_agree(&d.store, job).await;
    }
    assert!(d.store.integrity_check().await.unwrap());
}
