//! Times the deletion of the largest job of a database: the request's own transaction (what a
//! DELETE waits for), then the purge slice by slice, with the longest any slice held the writer
//! (what a report may wait behind) and the median. Run it on a copy (the job is deleted):
//! `cp big.db /tmp/copy.db && cargo run --release -p rotorsweep-store --example
//! delete_job_time -- /tmp/copy.db`. Without a path it makes a database of 200,000 stored
//! points itself (rows as a report writes them, results of cheap numerics).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use rotorsweep_kernel::compute_point;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{JobFilter, PointOutcome, Store};

/// Fills a new store with one job of `n` computed points (cheap numerics), through leases.
async fn filled(store: &Store, n: u64) {
    let (user, _) = store.add_user("bench", false).await.expect("user");
    let spec = JobSpec::parse_with_limits(
        &format!(
            r#"{{"numerics": {{"discard": 1, "keep": 4, "steps_per_period": 16}},
                "sweep": [{{"param": "s", "start": 0.5, "step": 0.00001, "stop": {}}}]}}"#,
            0.5 + 0.00001 * (n as f64 - 0.5)
        ),
        &rotorsweep_spec::Limits::unlimited(),
    )
    .expect("spec");
    store.create_job(&user, &spec).await.expect("create");
    while let Some(lease) = store.lease("bench", 4096, 600).await.expect("lease") {
        let outcomes: Vec<(u64, PointOutcome)> = lease
            .indices
            .iter()
            .map(|&i| {
                let r = compute_point(&lease.spec.point(i as usize));
                (i, PointOutcome::Computed(r, Duration::from_micros(1)))
            })
            .collect();
        store.complete(&lease, &outcomes).await.expect("complete");
    }
}

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| dir.path().join("bench.db"));
    let store = Store::open(&path).await.expect("open store");
    if store
        .list_jobs(&JobFilter::default())
        .await
        .expect("jobs")
        .is_empty()
    {
        filled(&store, 200_000).await;
    }
    let jobs = store
        .list_jobs(&JobFilter {
            limit: Some(10_000),
            ..Default::default()
        })
        .await
        .expect("jobs");
    let job = jobs
        .iter()
        .max_by_key(|j| j.progress.done + j.progress.failed)
        .expect("a job");
    println!(
        "job {}: {} points, {} stored",
        job.id,
        job.progress.total,
        job.progress.done + job.progress.failed
    );
    let t = Instant::now();
    store.delete_job(job.id).await.expect("delete");
    println!(
        "delete request: {:.2} ms (the job answers not found from here on)",
        t.elapsed().as_secs_f64() * 1e3
    );
    let t = Instant::now();
    let mut holds = Vec::new();
    let (mut points, mut records) = (0u64, 0u64);
    loop {
        let s = Instant::now();
        let step = store.purge_next().await.expect("purge");
        if step.is_idle() {
            break;
        }
        holds.push(s.elapsed());
        points += step.points;
        records += step.records;
    }
    holds.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "purged {points} points and {records} records in {:.2} s: {} slices, median {:.1} ms, \
         longest {:.1} ms",
        t.elapsed().as_secs_f64(),
        holds.len(),
        ms(holds[holds.len() / 2]),
        ms(*holds.last().expect("a slice")),
    );
    store.close().await;
}
