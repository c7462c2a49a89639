//! Times lease attempts on a database that holds many finished jobs (what a lab's server
//! accumulates): JOBS one-point jobs, each computed and stored, beside one queued job of 10,000
//! points; then 2,000 leases of 16 points, each released, and 2,000 attempts of a user with no
//! queued work (an idle worker's poll, never answered from the memo of idle scopes); medians in
//! microseconds. Four rounds in one invocation, alternating: with the index of jobs with work
//! (migration 0013), and with it dropped:
//! `cargo run --release -p rotorsweep-store --example lease_time -- [JOBS]` (default 10,000).

use std::time::{Duration, Instant};

use rotorsweep_kernel::compute_point;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{LeaseScope, PointOutcome, Store};

fn spec(s: f64, n: usize) -> JobSpec {
    JobSpec::parse(&format!(
        r#"{{"numerics": {{"discard": 1, "keep": 2, "steps_per_period": 16}},
            "sweep": [{{"param": "s", "start": {s}, "step": 0.000001, "stop": {}}}]}}"#,
        s + 0.000001 * (n as f64 - 1.0) + 0.0000001
    ))
    .expect("spec")
}

fn median(mut v: Vec<Duration>) -> f64 {
    v.sort();
    v[v.len() / 2].as_secs_f64() * 1e6
}

/// (lease + release of 16, an idle user's attempt), medians in us.
async fn measure(store: &Store, round: i64) -> (f64, f64) {
    let mut leases = Vec::new();
    let mut idles = Vec::new();
    for i in 0..2_000 {
        let t = Instant::now();
        let lease = store
            .lease("w", 16, 60)
            .await
            .expect("lease")
            .expect("work");
        store.release(&lease).await.expect("release");
        leases.push(t.elapsed());
        let t = Instant::now();
        // A user with no job, a new one each time: the memo of idle scopes never answers, so
        // each attempt reads the jobs.
        let none = store
            .lease_scoped("w", "w", 16, 60, LeaseScope::Owner(1_000_000 * round + i))
            .await
            .expect("lease");
        assert!(none.is_none());
        idles.push(t.elapsed());
    }
    (median(leases), median(idles))
}

/// Creates or drops the index of jobs with work, on a connection of its own.
async fn set_index(path: &std::path::Path, on: bool) {
    use sqlx::Connection;
    let mut conn = sqlx::SqliteConnection::connect(&format!("sqlite://{}", path.display()))
        .await
        .expect("connect");
    let sql = if on {
        "CREATE INDEX IF NOT EXISTS jobs_with_work ON jobs (owner_id, priority DESC, id) \
         WHERE flag IS NULL AND queued > 0"
    } else {
        "DROP INDEX IF EXISTS jobs_with_work"
    };
    sqlx::query(sql).execute(&mut conn).await.expect("index");
}

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let jobs: usize = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("a count"))
        .unwrap_or(10_000);
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("bench.db");
    let store = Store::open(&path).await.expect("open store");
    let (user, _) = store.add_user("bench", false).await.expect("user");
    let t = Instant::now();
    for j in 0..jobs {
        store
            .create_job(&user, &spec(0.5 + j as f64 * 1e-4, 1))
            .await
            .expect("create");
        let lease = store.lease("w", 1, 60).await.expect("lease").expect("work");
        let r = compute_point(&lease.spec.point(0));
        store
            .complete(&lease, &[(0, PointOutcome::Computed(r, Duration::ZERO))])
            .await
            .expect("complete");
    }
    store
        .create_job(&user, &spec(3.0, 10_000))
        .await
        .expect("create");
    println!(
        "{jobs} finished jobs and one queued in {:.1} s",
        t.elapsed().as_secs_f64()
    );
    // Alternating, twice each: with the index, without it (dropped), with it again...
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for round in 0..4 {
        let on = round % 2 == 0;
        set_index(&path, on).await;
        let m = measure(&store, round + 1).await;
        println!(
            "{}: lease+release {:.0} us, idle attempt {:.0} us",
            if on {
                "with jobs_with_work"
            } else {
                "without it         "
            },
            m.0,
            m.1
        );
        if on {
            with.push(m)
        } else {
            without.push(m)
        }
    }
    let mean =
        |v: &[(f64, f64)], f: fn(&(f64, f64)) -> f64| v.iter().map(f).sum::<f64>() / v.len() as f64;
    println!(
        "ratio (with / without): lease+release x{:.2}, idle attempt x{:.2}",
        mean(&with, |m| m.0) / mean(&without, |m| m.0),
        mean(&with, |m| m.1) / mean(&without, |m| m.1)
    );
    store.close().await;
}
