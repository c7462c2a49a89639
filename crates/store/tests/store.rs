//! The store on real SQLite files in temporary directories.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use rotorsweep_kernel::{compute_point, PointResult, Status};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{
    results_bitwise_eq, JobAction, JobFilter, JobState, Lease, PointOutcome, Progress, Store,
    StoreError, StoredOutcome, User,
};

struct Db {
    _dir: tempfile::TempDir,
    path: PathBuf,
    store: Store,
}

async fn db() -> Db {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rotorsweep.db");
    let store = Store::open(&path).await.unwrap();
    Db {
        _dir: dir,
        path,
        store,
    }
}

/// A spec of `n` points over s, with cheap numerics.
fn spec(n: usize) -> JobSpec {
    spec_with(n, "")
}

fn spec_with(n: usize, extra: &str) -> JobSpec {
    let values: Vec<String> = (0..n)
        .map(|i| format!("{}", 0.5 + 1.5 * i as f64 / n.max(1) as f64))
        .collect();
    let json = format!(
        r#"{{"name": "test {n}", "numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
            {extra}
            "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        values.join(", ")
    );
    let spec = JobSpec::parse(&json).unwrap();
    assert_eq!(spec.point_count(), n);
    spec
}

/// A grid spec of `n` points (no values list, so the JSON stays small for big jobs).
fn grid_spec(n: usize) -> JobSpec {
    let json = format!(
        r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
            "sweep": [{{"param": "s", "start": 0, "stop": {}, "step": 1}}]}}"#,
        n - 1
    );
    // s = 0 may be out of range; shift the grid instead.
    let spec = JobSpec::parse(&json).or_else(|_| {
        JobSpec::parse(&format!(
            r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
                "sweep": [{{"param": "s", "start": 1, "stop": {n}, "step": 1}}]}}"#
        ))
    });
    let spec = spec.unwrap();
    assert_eq!(spec.point_count(), n);
    spec
}

fn compute(lease: &Lease, index: u64) -> PointResult {
    compute_point(&lease.spec.point(index as usize))
}

fn computed(lease: &Lease) -> Vec<(u64, PointOutcome)> {
    lease
        .indices
        .iter()
        .map(|&i| {
            (
                i,
                PointOutcome::Computed(compute(lease, i), Duration::from_micros(1234 + i)),
            )
        })
        .collect()
}

async fn user(store: &Store, name: &str) -> User {
    store.add_user(name, false).await.unwrap().0
}

fn assert_progress(p: Progress, total: u64, done: u64, failed: u64, running: u64, queued: u64) {
    assert_eq!(
        p,
        Progress {
            total,
            done,
            failed,
            running,
            queued
        }
    );
}

/// The kept counters agree with the points themselves.
async fn counters_agree(store: &Store, job: i64) {
    let kept = store.job(job).await.unwrap().progress;
    let counted = store.recount(job).await.unwrap();
    assert_eq!(kept, counted);
}

/// The versions of migrations/NNNN_*.sql, ascending: every one of them is applied once.
fn migration_files() -> Vec<i64> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../migrations");
    let mut v: Vec<i64> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(".sql")
                .and_then(|n| n.split('_').next()?.parse().ok())
        })
        .collect();
    v.sort_unstable();
    v
}

#[tokio::test]
async fn open_is_idempotent_and_creates_directories() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a/b/c/rotorsweep.db");
    let store = Store::open(&path).await.unwrap();
    assert!(path.exists());
    let (alice, _) = store.add_user("alice", true).await.unwrap();
    store.migrate().await.unwrap();
    assert_eq!(store.applied_migrations().await.unwrap(), migration_files());
    store.close().await;
    drop(store);

    let store = Store::open(&path).await.unwrap();
    store.migrate().await.unwrap();
    assert_eq!(store.applied_migrations().await.unwrap(), migration_files());
    assert_eq!(store.user_by_name("alice").await.unwrap(), Some(alice));
    assert!(store.integrity_check().await.unwrap());
    // Two stores on one file (the CLI next to a running server) both work.
    let other = Store::open(&path).await.unwrap();
    other.add_user("bob", false).await.unwrap();
    assert!(store.user_by_name("bob").await.unwrap().is_some());
}

#[tokio::test]
async fn wal_and_pragmas() {
    let d = db().await;
    // A WAL database has its -wal file next to it while open.
    d.store.add_user("x", false).await.unwrap();
    let wal = PathBuf::from(format!("{}-wal", d.path.display()));
    assert!(wal.exists(), "no WAL file at {}", wal.display());
}

#[tokio::test]
async fn users_and_tokens() {
    let d = db().await;
    let (alice, token) = d.store.add_user("alice", true).await.unwrap();
    assert!(alice.admin);
    assert!(token.starts_with("rs_"));
    assert_eq!(token.len(), 3 + 64);
    assert!(token[3..].chars().all(|c| c.is_ascii_hexdigit()));
    let (bob, bob_token) = d.store.add_user("bob", false).await.unwrap();
    assert_ne!(token, bob_token);
    assert!(!bob.admin);

    assert_eq!(
        d.store.authenticate(&token).await.unwrap(),
        Some(alice.clone())
    );
    assert_eq!(
        d.store.authenticate(&bob_token).await.unwrap(),
        Some(bob.clone())
    );
    assert_eq!(d.store.authenticate("rs_00").await.unwrap(), None);
    assert_eq!(d.store.authenticate("").await.unwrap(), None);
    let mut wrong = token.clone();
    wrong.pop();
    wrong.push(if token.ends_with('0') { '1' } else { '0' });
    assert_eq!(d.store.authenticate(&wrong).await.unwrap(), None);

    assert!(matches!(
        d.store.add_user("alice", false).await,
        Err(StoreError::Conflict(_))
    ));
    let second = d.store.add_token(bob.id).await.unwrap();
    assert_eq!(
        d.store.authenticate(&second).await.unwrap(),
        Some(bob.clone())
    );
    assert!(d.store.revoke_token(&second).await.unwrap());
    assert_eq!(d.store.authenticate(&second).await.unwrap(), None);
    assert!(matches!(
        d.store.add_token(9999).await,
        Err(StoreError::NotFound)
    ));
    assert_eq!(d.store.users().await.unwrap(), vec![alice, bob]);

    // The token is nowhere in the files, its hash is (so the search looks in the right place).
    let mut bytes = Vec::new();
    for suffix in ["", "-wal"] {
        if let Ok(b) = std::fs::read(format!("{}{suffix}", d.path.display())) {
            bytes.extend(b);
        }
    }
    let contains = |needle: &[u8]| bytes.windows(needle.len()).any(|w| w == needle);
    assert!(!contains(token.as_bytes()));
    assert!(!contains(&token.as_bytes()[3..]));
    assert!(contains(rotorsweep_store::token_hash(&token).as_bytes()));
}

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
async fn a_spec_stored_under_raised_limits_reads_back_after_a_restart() {
    // An admin may lift the cost limits (`serve --max-point-work`); the stored spec must stay
    // readable by a store that holds nothing in memory, and by the job's own creation (a spec
    // re-validated against the defaults there failed as "corrupt": a 500).
    let json = r#"{"numerics": {"operator": "gl", "memory": 100000, "steps_per_period": 100000,
                   "discard": 0, "keep": 1000},
                   "sweep": [{"param": "s", "values": [1.0, 1.5]}]}"#;
    assert!(
        JobSpec::parse(json).is_err(),
        "the default limits refuse it"
    );
    let raised = rotorsweep_spec::Limits {
        max_point_work: u64::MAX,
        ..rotorsweep_spec::Limits::default()
    };
    let s = JobSpec::parse_with_limits(json, &raised).unwrap();
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let job = d.store.create_job(&alice, &s).await.unwrap();
    assert_eq!(job.progress.queued, 2);
    d.store.close().await;
    let store = Store::open(&d.path).await.unwrap();
    assert_eq!(*store.job_spec(job.id).await.unwrap(), s);
    let lease = store.lease("w", 2, 60).await.unwrap().unwrap();
    assert_eq!(lease.indices.len(), 2);
    store.close().await;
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

#[tokio::test]
async fn pause_resume_cancel() {
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let job = d.store.create_job(&alice, &spec(6)).await.unwrap();
    assert!(matches!(
        d.store.change_job(job.id, JobAction::Resume).await,
        Err(StoreError::Conflict(_))
    ));
    let held = d.store.lease("w", 2, 60).await.unwrap().unwrap();
    let info = d.store.change_job(job.id, JobAction::Pause).await.unwrap();
    assert_eq!(info.state, JobState::Paused);
    assert!(matches!(
        d.store.change_job(job.id, JobAction::Pause).await,
        Err(StoreError::Conflict(_))
    ));
    assert!(d.store.lease("w", 2, 60).await.unwrap().is_none());
    assert_eq!(d.store.metrics().await.unwrap().queued, 0);
    // A lease held when the job was paused still completes.
    assert_eq!(d.store.complete(&held, &computed(&held)).await.unwrap(), 2);
    assert_eq!(d.store.job(job.id).await.unwrap().state, JobState::Paused);

    let info = d.store.change_job(job.id, JobAction::Resume).await.unwrap();
    assert_eq!(info.state, JobState::Running);
    assert_eq!(d.store.metrics().await.unwrap().queued, 4);
    let l = d.store.lease("w", 2, 60).await.unwrap().unwrap();
    assert_eq!(l.indices, vec![2, 3]);

    let info = d.store.change_job(job.id, JobAction::Cancel).await.unwrap();
    assert_eq!(info.state, JobState::Cancelled);
    assert!(d.store.lease("w", 2, 60).await.unwrap().is_none());
    assert_eq!(d.store.complete(&l, &computed(&l)).await.unwrap(), 2);
    let info = d.store.job(job.id).await.unwrap();
    assert_eq!(info.state, JobState::Cancelled);
    assert_progress(info.progress, 6, 4, 0, 0, 2);
    for action in [JobAction::Pause, JobAction::Resume, JobAction::Cancel] {
        assert!(matches!(
            d.store.change_job(job.id, action).await,
            Err(StoreError::Conflict(_))
        ));
    }

    // A done job can be neither paused, resumed nor cancelled. (With the Lyapunov exponent:
    // spec(1)'s only point equals a done point of the job above, which the result cache
    // would reuse, leaving nothing to lease.)
    let small = d
        .store
        .create_job(&alice, &spec_with(1, r#""outputs": {"lyapunov": true},"#))
        .await
        .unwrap();
    let l = d.store.lease("w", 2, 60).await.unwrap().unwrap();
    d.store.complete(&l, &computed(&l)).await.unwrap();
    assert_eq!(d.store.job(small.id).await.unwrap().state, JobState::Done);
    for action in [JobAction::Pause, JobAction::Resume, JobAction::Cancel] {
        assert!(matches!(
            d.store.change_job(small.id, action).await,
            Err(StoreError::Conflict(_))
        ));
    }
    // Pausing a queued job, cancelling a paused one.
    // (Another model than the jobs above: spec(1) would be a cache hit, done at once.)
    let q = d
        .store
        .create_job(&alice, &spec_with(1, r#""model": {"alpha": 0.7},"#))
        .await
        .unwrap();
    assert_eq!(
        d.store
            .change_job(q.id, JobAction::Pause)
            .await
            .unwrap()
            .state,
        JobState::Paused
    );
    assert_eq!(
        d.store
            .change_job(q.id, JobAction::Resume)
            .await
            .unwrap()
            .state,
        JobState::Queued
    );
    d.store.change_job(q.id, JobAction::Pause).await.unwrap();
    assert_eq!(
        d.store
            .change_job(q.id, JobAction::Cancel)
            .await
            .unwrap()
            .state,
        JobState::Cancelled
    );
}

#[tokio::test]
async fn list_filter_delete() {
    let d = db().await;
    let a = user(&d.store, "a").await;
    let b = user(&d.store, "b").await;
    let j1 = d.store.create_job(&a, &spec(2)).await.unwrap();
    let j2 = d.store.create_job(&b, &spec(2)).await.unwrap();
    let j3 = d.store.create_job(&a, &spec(2)).await.unwrap();
    d.store.change_job(j3.id, JobAction::Pause).await.unwrap();
    let ids = |v: Vec<rotorsweep_store::JobInfo>| v.into_iter().map(|j| j.id).collect::<Vec<_>>();
    let all = d.store.list_jobs(&JobFilter::default()).await.unwrap();
    assert_eq!(ids(all), vec![j3.id, j2.id, j1.id]);
    let of_a = JobFilter {
        owner: Some("a".into()),
        ..Default::default()
    };
    assert_eq!(
        ids(d.store.list_jobs(&of_a).await.unwrap()),
        vec![j3.id, j1.id]
    );
    let paused = JobFilter {
        state: Some(JobState::Paused),
        ..Default::default()
    };
    assert_eq!(ids(d.store.list_jobs(&paused).await.unwrap()), vec![j3.id]);
    let queued = JobFilter {
        state: Some(JobState::Queued),
        ..Default::default()
    };
    assert_eq!(
        ids(d.store.list_jobs(&queued).await.unwrap()),
        vec![j2.id, j1.id]
    );
    let page = JobFilter {
        limit: Some(1),
        offset: Some(1),
        ..Default::default()
    };
    assert_eq!(ids(d.store.list_jobs(&page).await.unwrap()), vec![j2.id]);

    let l = d.store.lease("w", 2, 60).await.unwrap().unwrap();
    assert_eq!(l.job_id, j1.id);
    d.store.delete_job(j1.id).await.unwrap();
    assert!(matches!(
        d.store.job(j1.id).await,
        Err(StoreError::NotFound)
    ));
    assert!(matches!(
        d.store.delete_job(j1.id).await,
        Err(StoreError::NotFound)
    ));
    // The lease on a deleted job holds nothing.
    assert_eq!(d.store.complete(&l, &computed(&l)).await.unwrap(), 0);
    assert!(!d.store.renew(&l, 60).await.unwrap());
    d.store.release(&l).await.unwrap();
    // Ids are not reused.
    let j4 = d.store.create_job(&b, &spec(1)).await.unwrap();
    assert!(j4.id > j3.id);
    assert_eq!(d.store.metrics().await.unwrap().queued, 3);
    assert!(d.store.integrity_check().await.unwrap());
}

#[tokio::test]
async fn stream_points_in_pages() {
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let job = d.store.create_job(&alice, &grid_spec(2500)).await.unwrap();
    // Finish every other point, with a stand-in result (the stream's concern is paging).
    let stand_in = compute_point(&job_point(&d.store, job.id, 0).await);
    loop {
        let Some(l) = d.store.lease("w", 500, 60).await.unwrap() else {
            break;
        };
        let outcomes: Vec<_> = l
            .indices
            .iter()
            .filter(|i| *i % 2 == 0)
            .map(|&i| (i, PointOutcome::Computed(stand_in.clone(), Duration::ZERO)))
            .collect();
        d.store.complete(&l, &outcomes).await.unwrap();
    }
    let got: Vec<u64> = d
        .store
        .stream_points(job.id)
        .map(|p| p.unwrap().index)
        .collect()
        .await;
    assert_eq!(got, (0..2500).step_by(2).collect::<Vec<u64>>());
    let missing: Vec<_> = d.store.stream_points(12345).collect().await;
    assert_eq!(missing.len(), 1);
    assert!(matches!(missing[0], Err(StoreError::NotFound)));
}

async fn job_point(store: &Store, job: i64, i: usize) -> rotorsweep_kernel::PointParams {
    store.job_spec(job).await.unwrap().point(i)
}

/// A 250,000-point job is created, read and leased from correctly. The times are printed
/// (`-- --nocapture`), not asserted: the machines are shared, and speed belongs to benchmarks.
#[tokio::test]
async fn a_250k_point_job_is_created_read_and_leased() {
    let d = db().await;
    let alice = user(&d.store, "alice").await;
    let s = grid_spec(250_000);
    let t = Instant::now();
    let job = d.store.create_job(&alice, &s).await.unwrap();
    let elapsed = t.elapsed();
    eprintln!("create_job of 250,000 points: {elapsed:?}");
    assert_progress(job.progress, 250_000, 0, 0, 0, 250_000);
    // Reading it does not count rows; leasing the middle of a big queue stays fast.
    let t = Instant::now();
    for _ in 0..20 {
        d.store.job(job.id).await.unwrap();
        let l = d.store.lease("w", 16, 60).await.unwrap().unwrap();
        d.store.release(&l).await.unwrap();
    }
    eprintln!(
        "20 reads and leases in a 250,000-point queue: {:?}",
        t.elapsed()
    );
    assert_eq!(d.store.recount(job.id).await.unwrap().queued, 250_000);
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
    assert_eq!(count.len(), 240);
    assert!(count.values().all(|&n| n == 1));
    for (job, n) in [(ja.id, 150), (jb.id, 90)] {
        let info = d.store.job(job).await.unwrap();
        assert_eq!(info.state, JobState::Done);
        assert_progress(info.progress, n, n, 0, 0, 0);
        counters_agree(&d.store, job).await;
    }
    assert!(d.store.integrity_check().await.unwrap());
}

#[tokio::test]
async fn revoked_expired_and_disabled_tokens_do_not_authenticate() {
    use rotorsweep_store::{AuditAction, AuditFilter, TokenRole};
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("t.db")).await.unwrap();
    let (alice, first) = store.add_user("alice", false).await.unwrap();
    let (w, worker) = store
        .create_token(alice.id, Some("slurm"), TokenRole::Worker, None)
        .await
        .unwrap();
    let id = store.authenticate_token(&worker).await.unwrap().unwrap();
    assert_eq!(
        (id.role, id.token_id, id.user.id),
        (TokenRole::Worker, w.id, alice.id)
    );
    assert!(matches!(
        store
            .create_token(alice.id, Some("slurm"), TokenRole::User, None)
            .await,
        Err(StoreError::Conflict(_))
    ));
    let (_, old) = store
        .create_token(alice.id, None, TokenRole::User, Some(1))
        .await
        .unwrap();
    assert_eq!(
        store.authenticate_token(&old).await.unwrap(),
        None,
        "expired"
    );
    let epoch = store.auth_epoch();
    store.revoke_token_id(w.id).await.unwrap();
    assert!(store.auth_epoch() > epoch);
    assert_eq!(
        store.authenticate_token(&worker).await.unwrap(),
        None,
        "revoked"
    );
    let listed = store.tokens(Some(alice.id)).await.unwrap();
    assert_eq!(listed.len(), 3);
    assert!(listed
        .iter()
        .any(|t| t.id == w.id && t.revoked_at.is_some()));
    assert!(listed.iter().any(|t| t.expired));
    store.set_user_disabled("alice", true).await.unwrap();
    assert_eq!(store.authenticate(&first).await.unwrap(), None, "disabled");
    store.set_user_disabled("alice", false).await.unwrap();
    assert_eq!(
        store.authenticate(&first).await.unwrap().unwrap().id,
        alice.id
    );

    // The audit log filters and pages newest first.
    for i in 0..5 {
        store
            .record_audit(Some(&alice), AuditAction::Submit, &format!("job {i}"), "")
            .await
            .unwrap();
    }
    store
        .record_audit(None, AuditAction::VerificationFailed, "job 3", "point 7")
        .await
        .unwrap();
    let all = store.audit(&AuditFilter::default()).await.unwrap();
    assert_eq!(all.len(), 6);
    assert_eq!(all[0].actor, rotorsweep_store::SERVER_ACTOR);
    let page = store
        .audit(&AuditFilter {
            action: Some(AuditAction::Submit),
            limit: Some(2),
            offset: Some(1),
            ..AuditFilter::default()
        })
        .await
        .unwrap();
    let targets: Vec<&str> = page.iter().map(|e| e.target.as_str()).collect();
    assert_eq!(targets, ["job 3", "job 2"]);
}
