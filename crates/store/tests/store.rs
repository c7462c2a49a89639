//! The store on real SQLite files in temporary directories: opening and migrating, users and
//! tokens, jobs (lifecycle of their states, listing, deletion, streaming, a large job).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use rotorsweep_kernel::compute_point;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{JobAction, JobFilter, JobState, PointOutcome, Store, StoreError};

mod support;
use support::*;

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
