//! The worker pool against a real store on a SQLite file.

mod common;
use common::{store, wait_done};

use std::sync::Arc;
use std::time::{Duration, Instant};

use rotorsweep_kernel::compute_point;
use rotorsweep_lease::WorkSource;
use rotorsweep_spec::{Axis, AxisParam, JobSpec};
use rotorsweep_store::StoreSource;
use rotorsweep_store::{results_bitwise_eq, JobState, Lease, PointOutcome, Store, StoredOutcome};
use rotorsweep_worker::{compute_lease, spawn_pool, PoolConfig};

/// `n` points over s with the given numerics JSON.
fn spec(n: usize, numerics: &str) -> JobSpec {
    let values: Vec<String> = (0..n)
        .map(|i| format!("{}", 0.6 + 2.0 * i as f64 / n as f64))
        .collect();
    let spec = JobSpec::parse(&format!(
        r#"{{"numerics": {numerics}, "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        values.join(", ")
    ))
    .unwrap();
    assert_eq!(spec.point_count(), n);
    spec
}

const SMALL: &str = r#"{"discard": 2, "keep": 5, "steps_per_period": 64}"#;

fn config(workers: usize, batch_size: usize) -> PoolConfig {
    PoolConfig {
        workers,
        batch_size,
        lease_seconds: 30,
        poll_interval: Duration::from_millis(20),
        exit_when_idle: None,
        name: "test".into(),
        compute_threads: None,
        ..PoolConfig::default()
    }
}

/// Every finished point's result is bitwise the kernel's for its parameters; returns how many.
async fn check_results(store: &Store, job: i64) -> usize {
    let spec = store.job_spec(job).await.unwrap();
    let (points, next) = store.points(job, 0, 1_000_000).await.unwrap();
    assert_eq!(next, None);
    for p in &points {
        let StoredOutcome::Result(r, _) = &p.outcome else {
            panic!("point {} failed: {:?}", p.index, p.outcome)
        };
        let expected = compute_point(&spec.point(p.index as usize));
        assert!(results_bitwise_eq(r, &expected), "point {}", p.index);
    }
    points.len()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pool_computes_a_job_bitwise() {
    let (_dir, store, alice) = store().await;
    let job = store.create_job(&alice, &spec(20, SMALL)).await.unwrap();
    let source = Arc::new(StoreSource::new(store.clone(), 30));
    let pool = spawn_pool(source, config(2, 3));
    assert_eq!(pool.workers(), 2);
    wait_done(&store, job.id, Duration::from_secs(60)).await;
    let stats = pool.stats_handle();
    pool.shutdown().await;

    let info = store.job(job.id).await.unwrap();
    assert_eq!(info.progress.done, 20);
    assert_eq!(info.progress.failed, 0);
    assert_eq!(store.recount(job.id).await.unwrap(), info.progress);
    for i in 0..20 {
        // Leased once, computed once.
        assert_eq!(store.point_attempts(job.id, i).await.unwrap(), Some(1));
    }
    assert_eq!(check_results(&store, job.id).await, 20);
    let s = stats.get();
    assert_eq!(s.points_computed, 20);
    assert!(s.batches >= 7, "{s:?}");
    assert!(s.compute_seconds_total > 0.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn loops_sharing_compute_threads_compute_a_job_bitwise() {
    let (_dir, store, alice) = store().await;
    let job = store.create_job(&alice, &spec(40, SMALL)).await.unwrap();
    let source = Arc::new(StoreSource::new(store.clone(), 30));
    let pool = spawn_pool(
        source,
        PoolConfig {
            compute_threads: Some(3),
            compute_nice: 7,
            ..config(2, 7)
        },
    );
    wait_done(&store, job.id, Duration::from_secs(60)).await;
    // The compute threads run at the nice value asked for (this is the only test of this
    // binary with compute threads, so every rotorsweep-compute thread is this pool's).
    let nice = compute_thread_nice();
    assert_eq!(nice, [7, 7, 7], "nice values of the compute threads");
    pool.shutdown().await;
    assert_eq!(store.job(job.id).await.unwrap().progress.done, 40);
    assert_eq!(check_results(&store, job.id).await, 40);
}

/// The nice values of this process's threads named rotorsweep-compute-* (the kernel keeps 15
/// bytes of a thread's name), from /proc: field 19 of each thread's stat.
fn compute_thread_nice() -> Vec<i64> {
    let mut nice = Vec::new();
    for task in std::fs::read_dir("/proc/self/task").unwrap() {
        let dir = task.unwrap().path();
        let comm = std::fs::read_to_string(dir.join("comm")).unwrap_or_default();
        if !comm.starts_with("rotorsweep-comp") {
            continue;
        }
        let stat = std::fs::read_to_string(dir.join("stat")).unwrap();
        // After the name's closing parenthesis: field 3 (state) onwards, so nice (19) is the
        // 17th.
        let rest = &stat[stat.rfind(')').unwrap() + 2..];
        nice.push(rest.split(' ').nth(16).unwrap().parse().unwrap());
    }
    nice
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_new_job_wakes_idle_loops_before_their_poll() {
    let (_dir, store, alice) = store().await;
    let source = Arc::new(StoreSource::new(store.clone(), 30));
    // A poll interval far longer than the test: only the store's work signal can start them.
    let pool = spawn_pool(
        source,
        PoolConfig {
            poll_interval: Duration::from_secs(3600),
            ..config(2, 4)
        },
    );
    tokio::time::sleep(Duration::from_millis(100)).await;
    let job = store.create_job(&alice, &spec(8, SMALL)).await.unwrap();
    wait_done(&store, job.id, Duration::from_secs(30)).await;
    pool.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_mid_job_leaves_nothing_running() {
    let (_dir, store, alice) = store().await;
    // Paper numerics: a few ms a point, so the job is far from done at shutdown.
    let job = store
        .create_job(&alice, &spec(400, r#"{"discard": 50, "keep": 100}"#))
        .await
        .unwrap();
    let source = Arc::new(StoreSource::new(store.clone(), 30));
    let pool = spawn_pool(source.clone(), config(2, 8));
    let t = Instant::now();
    while store.job(job.id).await.unwrap().progress.done < 16 {
        assert!(t.elapsed() < Duration::from_secs(60));
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    pool.shutdown().await;
    let info = store.job(job.id).await.unwrap();
    assert_eq!(info.progress.running, 0, "{info:?}");
    assert_eq!(store.recount(job.id).await.unwrap(), info.progress);
    assert!(store.running_points().await.unwrap().is_empty());
    assert!(info.progress.done >= 16);
    assert_eq!(info.progress.done + info.progress.queued, 400);
    let done_at_shutdown = info.progress.done;

    // Another pool finishes the job; nothing was computed twice.
    let pool = spawn_pool(source, config(2, 16));
    wait_done(&store, job.id, Duration::from_secs(120)).await;
    pool.shutdown().await;
    assert!(store.job(job.id).await.unwrap().progress.done > done_at_shutdown);
    for i in (0..400).step_by(7) {
        assert_eq!(store.point_attempts(job.id, i).await.unwrap(), Some(1));
    }
    assert_eq!(check_results(&store, job.id).await, 400);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn renewal_keeps_a_long_batch() {
    let (_dir, store, alice) = store().await;
    // One point that computes for well over the 1 s lease.
    let job = store
        .create_job(
            &alice,
            &spec(
                1,
                r#"{"discard": 100, "keep": 100, "steps_per_period": 100000}"#,
            ),
        )
        .await
        .unwrap();
    let source = Arc::new(StoreSource::new(store.clone(), 1));
    let mut cfg = config(1, 1);
    cfg.lease_seconds = 1;
    let t = Instant::now();
    let pool = spawn_pool(source, cfg);
    while store.job(job.id).await.unwrap().progress.running == 0 {
        assert!(t.elapsed() < Duration::from_secs(30));
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    // A thief leases (which first requeues expired leases) until the job is done: it must never
    // get the point while the first worker renews.
    loop {
        if let Some(l) = store.lease("thief", 1, 60).await.unwrap() {
            panic!("the point was re-leased after {:?}: {l:?}", t.elapsed());
        }
        if store.job(job.id).await.unwrap().state == JobState::Done {
            break;
        }
        assert!(t.elapsed() < Duration::from_secs(120));
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let elapsed = t.elapsed();
    pool.shutdown().await;
    assert!(
        elapsed > Duration::from_millis(1200),
        "too fast to test renewal: {elapsed:?}"
    );
    assert_eq!(store.point_attempts(job.id, 0).await.unwrap(), Some(1));
    assert_eq!(check_results(&store, job.id).await, 1);
}

#[tokio::test]
async fn exit_when_idle_ends_the_pool() {
    let (_dir, store, alice) = store().await;
    let job = store.create_job(&alice, &spec(5, SMALL)).await.unwrap();
    let source = Arc::new(StoreSource::new(store.clone(), 30));
    let mut cfg = config(3, 2);
    cfg.exit_when_idle = Some(Duration::from_millis(300));
    let t = Instant::now();
    let pool = spawn_pool(source, cfg);
    let stats = pool.stats_handle();
    tokio::time::timeout(Duration::from_secs(60), pool.wait())
        .await
        .expect("the pool did not exit when idle");
    assert!(t.elapsed() >= Duration::from_millis(300));
    // It did the work before going idle.
    assert_eq!(store.job(job.id).await.unwrap().state, JobState::Done);
    assert_eq!(stats.get().points_computed, 5);
}

#[tokio::test]
async fn zero_workers_is_an_empty_pool() {
    let (_dir, store, _) = store().await;
    let pool = spawn_pool(Arc::new(StoreSource::new(store, 30)), config(0, 2));
    assert_eq!(pool.workers(), 0);
    pool.wait().await;
}

#[tokio::test]
async fn store_source_names_and_fences() {
    let (_dir, store, alice) = store().await;
    let job = store.create_job(&alice, &spec(4, SMALL)).await.unwrap();
    let mut source = StoreSource::new(store.clone(), 30);
    source.worker_name = "server-7-".into();
    let source: Arc<dyn WorkSource> = Arc::new(source);
    let lease = source.lease("local-0", 2).await.unwrap().unwrap();
    let running = store.running_points().await.unwrap();
    assert!(running.iter().all(|(_, _, w, _)| w == "server-7-local-0"));
    assert!(source.renew(&lease).await.unwrap());
    let outcomes = compute_lease(&lease);
    assert_eq!(source.complete(&lease, &outcomes).await.unwrap(), 2);
    assert!(!source.renew(&lease).await.unwrap());
    let second = source.lease("local-0", 2).await.unwrap().unwrap();
    source.release(&second).await.unwrap();
    let info = store.job(job.id).await.unwrap();
    assert_eq!((info.progress.done, info.progress.queued), (2, 2));
}

#[tokio::test]
async fn compute_lease_matches_the_kernel_and_reports_bad_indices() {
    let (_dir, store, alice) = store().await;
    let job = store.create_job(&alice, &spec(3, SMALL)).await.unwrap();
    let lease = store.lease("w", 3, 30).await.unwrap().unwrap();
    let mut tampered = lease.clone();
    tampered.indices = vec![0, 2, 99, u64::MAX];
    let out = compute_lease(&tampered);
    assert_eq!(
        out.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
        tampered.indices
    );
    for (i, o) in &out[..2] {
        let PointOutcome::Computed(r, _) = o else {
            panic!("{o:?}")
        };
        assert!(results_bitwise_eq(
            r,
            &compute_point(&lease.spec.point(*i as usize))
        ));
    }
    for (_, o) in &out[2..] {
        let PointOutcome::Error(msg) = o else {
            panic!("{o:?}")
        };
        assert!(msg.contains("out of range"), "{msg}");
    }
    // An index error goes through the store's retry path like any error.
    assert_eq!(store.complete(&lease, &out[..2]).await.unwrap(), 2);
    let info = store.job(job.id).await.unwrap();
    assert_eq!((info.progress.done, info.progress.running), (2, 1));
}

#[test]
fn compute_lease_survives_a_spec_that_panics() {
    // An unvalidated spec whose axis has neither a grid nor values.
    let spec = JobSpec {
        sweep: vec![Axis {
            param: AxisParam::S,
            start: None,
            stop: None,
            step: None,
            values: None,
            continuation: None,
        }],
        ..Default::default()
    };
    let lease = Lease {
        token: "1".into(),
        job_id: 1,
        spec: Arc::new(spec),
        indices: vec![0, 1],
        segments: Vec::new(),
        worker: "w".into(),
        seconds: 60,
    };
    let out = compute_lease(&lease);
    assert_eq!(out.len(), 2);
    assert!(out.iter().all(|(_, o)| matches!(o, PointOutcome::Error(_))));
}
