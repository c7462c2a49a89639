//! Times the creation of a large job, three times on the same database (none of its points is
//! ever computed, so the cache has no hit), and then the expander writing every point row of a
//! smaller one, slice by slice, with the longest any slice held the writer (what a report may
//! wait behind): `cargo run --release -p rotorsweep-store --example create_job_time -- [POINTS]
//! [EXPANDED]` (defaults 10,000,000 and 1,000,000).

use std::time::{Duration, Instant};

use rotorsweep_spec::JobSpec;
use rotorsweep_store::Store;

/// A grid of `rows` x 2,000 points over (alpha, s).
fn grid(rows: u64) -> JobSpec {
    JobSpec::parse_with_limits(
        &format!(
            r#"{{"sweep": [{{"param": "alpha", "start": 0.1, "stop": {}, "step": 0.0001}},
                       {{"param": "s", "start": 0.5, "stop": 2.49951, "step": 0.001}}]}}"#,
            0.1 + 0.0001 * (rows as f64 - 1.0) + 0.00001
        ),
        &rotorsweep_spec::Limits::unlimited(),
    )
    .expect("spec")
}

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let mut args = std::env::args()
        .skip(1)
        .map(|a| a.parse::<u64>().expect("a count"));
    let points = args.next().unwrap_or(10_000_000);
    let expanded = args.next().unwrap_or(1_000_000);
    let dir = tempfile::tempdir().expect("temporary directory");
    let store = Store::open(&dir.path().join("bench.db"))
        .await
        .expect("open store");
    let (user, _) = store.add_user("bench", false).await.expect("user");
    let spec = grid(points.div_ceil(2000));
    println!("points: {}", spec.point_count());
    for run in 1..=3 {
        let t = Instant::now();
        let job = store.create_job(&user, &spec).await.expect("create");
        println!(
            "run {run}: created job {} ({} points) in {:.3} s",
            job.id,
            job.progress.total,
            t.elapsed().as_secs_f64()
        );
        store
            .change_job(job.id, rotorsweep_store::JobAction::Cancel)
            .await
            .expect("cancel");
    }
    let spec = grid(expanded.div_ceil(2000));
    store.create_job(&user, &spec).await.expect("create");
    let t = Instant::now();
    let (mut slices, mut longest) = (0u32, Duration::ZERO);
    loop {
        let s = Instant::now();
        if store.expand_next().await.expect("expand") == 0 {
            break;
        }
        slices += 1;
        longest = longest.max(s.elapsed());
    }
    println!(
        "expanded the rows of {} points in {:.3} s: {slices} slices, the longest {:.1} ms",
        spec.point_count(),
        t.elapsed().as_secs_f64(),
        longest.as_secs_f64() * 1e3
    );
    store.close().await;
}
