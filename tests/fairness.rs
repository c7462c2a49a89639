//! Fair share with real worker processes: while user A's 20,000-point job runs on two
//! `rotorsweep worker` processes, user B submits 100 points. Leasing is round robin between
//! users with queued work, so from B's first lease to its last, A gets at most one lease per
//! lease of B, plus one per worker already asking when B's job arrived: B is done after
//! about 2 * 13 leases, not after A's 2,500.

mod common;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{block_on, pool_token, user_add, Server, BIN};
use serde_json::json;

const WORKERS: usize = 2;
const BATCH: usize = 8;

fn worker(server: &Server, token: &str, name: &str) -> Child {
    Command::new(BIN)
        .args(["worker", "--threads", "1", "--batch", &BATCH.to_string()])
        .args(["--exit-when-idle", "2", "--name", name])
        .env("ROTORSWEEP_SERVER", &server.base)
        .env("ROTORSWEEP_TOKEN", token)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the worker starts")
}

#[test]
fn a_small_job_is_not_starved_by_a_large_one() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    // Server::start turns the per-token rate limit off: the test polls as fast as it can.
    let server = Server::start(&db, 0);
    let numerics = json!({"steps_per_period": 64, "discard": 2, "keep": 5});
    let big = server.submit(
        &json!({"numerics": numerics,
                "sweep": [{"param": "s", "start": 0.5, "stop": 3.0, "step": 0.000125}]}),
        &alice,
    );
    assert!(
        server.job(&big, &alice)["progress"]["total"]
            .as_u64()
            .unwrap()
            >= 20_000
    );
    // The lab's pool workers: they serve every user's jobs (a member's own workers would
    // serve only that member's).
    let pool = pool_token(&db, "lab");
    let mut workers: Vec<Child> = (0..WORKERS)
        .map(|i| worker(&server, &pool, &format!("w{i}")))
        .collect();
    // A's job is under way before B submits.
    let t = Instant::now();
    while server.job(&big, &alice)["progress"]["done"]
        .as_u64()
        .unwrap()
        < 200
    {
        assert!(
            t.elapsed() < Duration::from_secs(120),
            "A's job does not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let values: Vec<f64> = (0..100).map(|i| 1.0 + 0.01 * i as f64).collect();
    let small = server.submit(
        &json!({"numerics": numerics, "sweep": [{"param": "s", "values": values}]}),
        &bob,
    );
    let done = server.wait_done(&small, &bob, Duration::from_secs(120));
    assert_eq!(done["progress"]["done"], 100, "{done}");
    let big_job = server.job(&big, &alice);
    assert_ne!(big_job["state"], "done", "B finished before A: {big_job}");
    for w in &mut workers {
        let _ = w.kill();
        let _ = w.wait();
    }

    // The leases granted since (those not yet expired: all of them, at 60 s each).
    let small_id: i64 = small.parse().unwrap();
    let leases = block_on(async {
        let store = rotorsweep_store::Store::open(&db).await.unwrap();
        store.live_leases().await.unwrap()
    });
    let first = leases.iter().position(|&(_, j)| j == small_id).unwrap();
    let last = leases.iter().rposition(|&(_, j)| j == small_id).unwrap();
    let window = &leases[first..=last];
    let of_b = window.iter().filter(|&&(_, j)| j == small_id).count();
    let of_a = window.len() - of_b;
    // The bound fairness implies: B needs ceil(100 / 8) = 13 leases; round robin gives A at
    // most one lease between two of B's, plus one per worker in flight.
    assert_eq!(of_b, 100usize.div_ceil(BATCH));
    assert!(
        of_a <= of_b + WORKERS,
        "A got {of_a} leases while B's {of_b} were granted: {window:?}"
    );
}
