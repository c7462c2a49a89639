//! The pipelined worker loop against a real store on a SQLite file: the leases it holds at
//! once, the sizes it asks for, and what a stop does with the lease it prefetched. Every lease
//! is the store's own (a wrapper around `StoreSource` only writes down what the store granted
//! and when each lease ended).

mod common;
use common::{store, wait_done};

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rotorsweep_kernel::compute_point;
use rotorsweep_lease::{BoxFuture, Lease, PointOutcome, SourceError, WorkSource};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{results_bitwise_eq, Store, StoreSource, StoredOutcome};
use rotorsweep_worker::{spawn_pool, PoolConfig, JOB_SHARE};

/// What the store granted, in order, and how many leases were held at once.
#[derive(Debug, Default)]
struct Record {
    /// (job id, points, token) of every lease granted, in order.
    granted: Vec<(i64, usize, String)>,
    /// Leases granted and not yet completed or released.
    held: usize,
    /// The most `held` ever was.
    max_held: usize,
}

/// A `StoreSource` that writes down what passes through it.
struct Recording {
    inner: StoreSource,
    record: Mutex<Record>,
}

impl Recording {
    fn new(store: &Store) -> Arc<Recording> {
        Arc::new(Recording {
            inner: StoreSource::new(store.clone(), 30),
            record: Mutex::default(),
        })
    }

    fn ended(&self) {
        self.record.lock().unwrap().held -= 1;
    }

    fn granted(&self) -> Vec<(i64, usize, String)> {
        self.record.lock().unwrap().granted.clone()
    }

    fn max_held(&self) -> usize {
        self.record.lock().unwrap().max_held
    }
}

impl WorkSource for Recording {
    fn lease<'a>(
        &'a self,
        worker: &'a str,
        max: usize,
    ) -> BoxFuture<'a, Result<Option<Lease>, SourceError>> {
        Box::pin(async move {
            let lease = self.inner.lease(worker, max).await?;
            if let Some(l) = &lease {
                let mut r = self.record.lock().unwrap();
                r.granted.push((l.job_id, l.indices.len(), l.token.clone()));
                r.held += 1;
                r.max_held = r.max_held.max(r.held);
            }
            Ok(lease)
        })
    }

    fn renew<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<bool, SourceError>> {
        self.inner.renew(lease)
    }

    fn complete<'a>(
        &'a self,
        lease: &'a Lease,
        outcomes: &'a [(u64, PointOutcome)],
    ) -> BoxFuture<'a, Result<usize, SourceError>> {
        Box::pin(async move {
            let n = self.inner.complete(lease, outcomes).await?;
            self.ended();
            Ok(n)
        })
    }

    fn release<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<(), SourceError>> {
        Box::pin(async move {
            self.inner.release(lease).await?;
            self.ended();
            Ok(())
        })
    }

    fn work_signal(&self) -> Option<Arc<tokio::sync::Notify>> {
        self.inner.work_signal()
    }
}

/// `n` points over s from `start` with the given numerics and outputs JSON (jobs of one test
/// start apart, so that the result cache serves none of their points).
fn spec(start: f64, n: usize, numerics: &str, outputs: &str) -> JobSpec {
    let values: Vec<String> = (0..n)
        .map(|i| format!("{}", start + 0.5 * i as f64 / n as f64))
        .collect();
    JobSpec::parse(&format!(
        r#"{{"numerics": {numerics}, "outputs": {outputs},
             "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        values.join(", ")
    ))
    .unwrap()
}

/// Eight RK4 steps a point: microseconds.
const TINY: &str = r#"{"discard": 0, "keep": 1, "steps_per_period": 8}"#;
/// The paper's numerics (75,000 steps), with the LLE: milliseconds a point.
const PAPER: &str = r#"{"discard": 50, "keep": 100}"#;
const LLE: &str = r#"{"lyapunov": true}"#;
const NO_LLE: &str = "{}";

/// One loop over two compute threads, leases sized to `target` of work (the server's and the
/// remote worker's shape).
fn adaptive(target: Duration) -> PoolConfig {
    PoolConfig {
        workers: 1,
        compute_threads: Some(2),
        batch_size: 1024,
        lease_target: Some(target),
        lease_seconds: 30,
        poll_interval: Duration::from_millis(20),
        name: "pipe".into(),
        ..PoolConfig::default()
    }
}

/// Every point stored once, leased once, bitwise the kernel's result.
async fn check_job(store: &Store, job: i64, n: u64) {
    let info = store.job(job).await.unwrap();
    assert_eq!(info.progress.done, n, "{info:?}");
    assert_eq!(store.recount(job).await.unwrap(), info.progress);
    let spec = store.job_spec(job).await.unwrap();
    let (points, _) = store.points(job, 0, 1_000_000).await.unwrap();
    assert_eq!(points.len() as u64, n);
    for p in &points {
        let StoredOutcome::Result(r, _) = &p.outcome else {
            panic!("point {} failed: {:?}", p.index, p.outcome)
        };
        assert!(
            results_bitwise_eq(r, &compute_point(&spec.point(p.index as usize))),
            "point {}",
            p.index
        );
        assert_eq!(
            store.point_attempts(job, p.index).await.unwrap(),
            Some(1),
            "point {} of job {job}",
            p.index
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_loop_never_holds_more_than_three_leases() {
    let (_dir, store, alice) = store().await;
    let job = store
        .create_job(&alice, &spec(0.6, 3000, TINY, NO_LLE))
        .await
        .unwrap();
    let source = Recording::new(&store);
    let pool = spawn_pool(source.clone(), adaptive(Duration::from_millis(20)));
    wait_done(&store, job.id, Duration::from_secs(120)).await;
    pool.shutdown().await;
    let granted = source.granted();
    assert!(granted.len() > 10, "too few leases to test: {granted:?}");
    // The one it reports, the one it computes, the one it prefetched.
    assert!(source.max_held() <= 3, "held {} at once", source.max_held());
    // The pipeline did run: a lease was granted while another was held.
    assert!(source.max_held() >= 2, "never prefetched: {granted:?}");
    check_job(&store, job.id, 3000).await;

    // Two loops computing on one blocking thread each: three leases each at most.
    let job = store
        .create_job(&alice, &spec(1.2, 1000, TINY, NO_LLE))
        .await
        .unwrap();
    let source = Recording::new(&store);
    let pool = spawn_pool(
        source.clone(),
        PoolConfig {
            workers: 2,
            compute_threads: None,
            batch_size: 7,
            ..adaptive(Duration::from_millis(20))
        },
    );
    wait_done(&store, job.id, Duration::from_secs(120)).await;
    pool.shutdown().await;
    assert!(source.max_held() <= 6, "held {} at once", source.max_held());
    assert!(source.granted().iter().all(|&(_, n, _)| n <= 7));
    check_job(&store, job.id, 1000).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lease_size_grows_for_fast_points_and_stays_small_for_slow_ones() {
    let (_dir, store, alice) = store().await;
    // Points four orders of magnitude apart in cost, the same target for both: 10 ms of work.
    // The slow job first: a lease is asked for before the source says which job it is of, so
    // it is sized by the job of the latest lease, and a loop's first lease is the smallest.
    let slow = store
        .create_job(&alice, &spec(1.2, 400, PAPER, LLE))
        .await
        .unwrap();
    let source = Recording::new(&store);
    let pool = spawn_pool(source.clone(), adaptive(Duration::from_millis(10)));
    wait_done(&store, slow.id, Duration::from_secs(300)).await;
    let fast = store
        .create_job(&alice, &spec(0.6, 4000, TINY, NO_LLE))
        .await
        .unwrap();
    wait_done(&store, fast.id, Duration::from_secs(120)).await;
    pool.shutdown().await;

    let sizes = |job: i64| -> Vec<usize> {
        source
            .granted()
            .iter()
            .filter(|g| g.0 == job)
            .map(|g| g.1)
            .collect()
    };
    let (slow_sizes, fast_sizes) = (sizes(slow.id), sizes(fast.id));
    // The loop's first lease is one point per compute thread.
    assert_eq!(slow_sizes[0], 2, "{slow_sizes:?}");
    // Slow points (milliseconds each): a 10 ms lease is a handful of them, even on a machine
    // several times faster than this one, and far below the job's share (400 / 16 = 25).
    assert!(slow_sizes.iter().all(|&n| n <= 16), "{slow_sizes:?}");
    // The fast job's first lease is sized by the slow job's rate: small too.
    assert!(fast_sizes[0] <= 16, "{fast_sizes:?}");
    // Fast points: the leases grow, up to the job's share (4000 / 16 = 250 points).
    let largest = *fast_sizes.iter().max().unwrap();
    assert!(largest >= 8 * fast_sizes[0].max(16), "{fast_sizes:?}");
    assert!(largest <= 4000usize.div_ceil(JOB_SHARE), "{fast_sizes:?}");
    check_job(&store, slow.id, 400).await;
    check_job(&store, fast.id, 4000).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stopping_returns_the_prefetched_lease_at_once() {
    let (_dir, store, alice) = store().await;
    // Batches of 96 paper points with the LLE on one thread: a good fraction of a second each,
    // long beside a release.
    let job = store
        .create_job(&alice, &spec(0.6, 400, PAPER, LLE))
        .await
        .unwrap();
    let source = Recording::new(&store);
    let pool = spawn_pool(
        source.clone(),
        PoolConfig {
            compute_threads: Some(1),
            batch_size: 96,
            lease_target: None,
            ..adaptive(Duration::from_secs(2))
        },
    );
    let t = Instant::now();
    while source.granted().len() < 2 {
        assert!(t.elapsed() < Duration::from_secs(30), "no prefetch");
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    let granted = source.granted();
    let (computing, prefetched) = (&granted[0].2, &granted[1].2);
    let of = |running: &[(i64, u64, String, String)], token: &str| {
        running.iter().filter(|r| r.3 == token).count()
    };
    assert_eq!(of(&store.running_points().await.unwrap(), prefetched), 96);

    pool.stop();
    let stopped = Instant::now();
    loop {
        let running = store.running_points().await.unwrap();
        if of(&running, prefetched) == 0 {
            // Given back while the batch in hand still computes.
            assert_eq!(
                of(&running, computing),
                96,
                "the batch in hand ended before the prefetched lease was given back \
                 ({:?} after the stop)",
                stopped.elapsed()
            );
            break;
        }
        assert!(stopped.elapsed() < Duration::from_secs(30));
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    pool.shutdown().await;
    // The batch in hand was finished and reported; the prefetched points are queued with their
    // attempt given back; no lease was taken after the stop.
    let info = store.job(job.id).await.unwrap();
    assert_eq!(info.progress.done, 96, "{info:?}");
    assert_eq!(info.progress.running, 0, "{info:?}");
    assert_eq!(source.granted().len(), 2);
    for i in 96..192 {
        assert_eq!(store.point_attempts(job.id, i).await.unwrap(), Some(0));
    }
    assert_eq!(source.max_held(), 2);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lease_size_grows_for_a_fast_continuation_job_and_its_points_are_counted() {
    let (_dir, store, alice) = store().await;
    // Two chains (up and down) of fast points: each lease is a segment of one or two chains,
    // computed in order, and the sizer measures them like any batch.
    let spec = JobSpec::parse(&format!(
        r#"{{"numerics": {TINY},
             "sweep": [{{"param": "s", "start": 0.6, "step": 0.0004, "stop": 1.3996,
                         "continuation": "both"}}]}}"#
    ))
    .unwrap();
    let n = spec.point_count();
    assert_eq!((spec.chain_count(), n), (2, 4000));
    let job = store.create_job(&alice, &spec).await.unwrap();
    let source = Recording::new(&store);
    let pool = spawn_pool(source.clone(), adaptive(Duration::from_millis(10)));
    wait_done(&store, job.id, Duration::from_secs(120)).await;
    let stats = pool.stats_handle();
    pool.shutdown().await;

    let sizes: Vec<usize> = source.granted().iter().map(|g| g.1).collect();
    assert_eq!(sizes[0], 2, "{sizes:?}");
    // As for a grid job of such points: the leases grow, up to the job's share.
    let largest = *sizes.iter().max().unwrap();
    assert!(largest >= 8 * sizes[0].max(16), "{sizes:?}");
    assert!(largest <= n.div_ceil(JOB_SHARE), "{sizes:?}");
    let info = store.job(job.id).await.unwrap();
    assert_eq!((info.progress.done, info.progress.failed), (n as u64, 0));
    assert_eq!(store.recount(job.id).await.unwrap(), info.progress);
    // Every chain point computed counts as computed (the throughput the pool reports).
    let leased: usize = sizes.iter().sum();
    assert_eq!(
        leased, n,
        "no lease was lost, so each point was computed once"
    );
    assert_eq!(stats.get().points_computed, n as u64);
}
