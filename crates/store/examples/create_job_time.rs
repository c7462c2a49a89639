//! Times the creation of a 250,000-point job, three times on the same database (none of its
//! points is ever computed, so each creation hashes every key and finds no hit in the cache):
//! `cargo run --release -p rotorsweep-store --example create_job_time`.

use std::time::Instant;

use rotorsweep_spec::JobSpec;
use rotorsweep_store::Store;

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let store = Store::open(&dir.path().join("bench.db"))
        .await
        .expect("open store");
    let (user, _) = store.add_user("bench", false).await.expect("user");
    // 500 x 500 = 250,000 points over (alpha, s).
    let spec = JobSpec::parse(
        r#"{"sweep": [{"param": "alpha", "start": 0.1, "stop": 0.599, "step": 0.001},
                      {"param": "s", "start": 0.5, "stop": 2.4965, "step": 0.004}]}"#,
    )
    .expect("spec");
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
    }
    store.close().await;
}
