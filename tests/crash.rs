//! Crash safety of the service through the real binary: kill -9 at random moments while a job
//! runs, restart on the same database, and the job still ends with every point stored exactly
//! once, bitwise equal to `rotorsweep sweep`; SIGTERM during a sweep exits 0 and leaves no
//! point leased.

mod common;

use std::collections::BTreeSet;
use std::time::{Duration, Instant, SystemTime};

use common::{block_on, local_sweep, user_add, Server};
use rotorsweep_store::Store;
use serde_json::{json, Value};

/// A tiny xorshift generator: random kill moments without a dependency; the seed is printed so
/// that a failing run can be replayed with ROTORSWEEP_TEST_SEED.
struct Rng(u64);

impl Rng {
    fn from_env_or_clock() -> Rng {
        let seed = std::env::var("ROTORSWEEP_TEST_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| {
                SystemTime::now()
                    .duration_since(SystemTime::UNIX_EPOCH)
                    .unwrap()
                    .as_nanos() as u64
            });
        eprintln!("ROTORSWEEP_TEST_SEED={seed}");
        Rng(seed | 1)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

/// POINTS points over s with the paper's numerics and the Lyapunov exponent (several ms each), so
/// that the job runs for a second or more on two workers: long enough to be killed in the
/// middle several times.
/// Points of the crash job: enough for three kills mid-run when each kill can interrupt
/// [`IN_FLIGHT`] points.
const POINTS: u64 = 1000;
/// Points a server has leased at once, at most: its one loop holds three leases (reporting,
/// computing, prefetched; crates/worker's pipeline), each at most a sixteenth of the job
/// (rotorsweep_worker::JOB_SHARE).
const IN_FLIGHT: u64 = 3 * POINTS.div_ceil(16);

fn crash_spec() -> Value {
    let values: Vec<f64> = (0..POINTS).map(|i| 0.1 + 0.004 * i as f64).collect();
    json!({
        "name": "crash test",
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 500, "discard": 50, "keep": 100},
        "outputs": {"lyapunov": true},
        "sweep": [{"param": "s", "values": values}]
    })
}

fn progress(db: &std::path::Path, id: &str) -> rotorsweep_store::Progress {
    block_on(async {
        let store = Store::open(db).await.unwrap();
        let job = store.job(id.parse().unwrap()).await.unwrap();
        store.close().await;
        job.progress
    })
}

#[test]
fn kill_9_at_random_moments_loses_and_duplicates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("crash.db");
    let token = user_add(&db, "alice", false);
    let spec = crash_spec();
    let mut rng = Rng::from_env_or_clock();

    let id = {
        let server = Server::start(&db, 2);
        server.submit(&spec, &token)
    }; // killed here, before or while its workers start on it

    let mut kills_mid_run = 0;
    let mut done_at_last_kill = 0;
    let mut restarts = 0;
    while kills_mid_run < 3 {
        restarts += 1;
        assert!(
            restarts < 40,
            "the job never ran long enough to be killed 3 times"
        );
        let mut server = Server::start(&db, 2);
        // Let the run get past the points the last kill interrupted (they are leased again
        // first: the lowest queued indices, IN_FLIGHT of them at most), so that no point is
        // caught in flight by every kill (each lease counts as an attempt; the third fails the
        // point), then kill at a random moment of the next 80 ms.
        let start = Instant::now();
        loop {
            let job = server.job(&id, &token);
            let done = job["progress"]["done"].as_u64().unwrap();
            if job["state"] == "done" || done >= done_at_last_kill + IN_FLIGHT {
                break;
            }
            assert!(start.elapsed() < Duration::from_secs(60), "{job}");
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(rng.below(80)));
        server.kill9();
        let p = progress(&db, &id);
        done_at_last_kill = p.done;
        if p.done < p.total {
            kills_mid_run += 1;
            eprintln!("kill {kills_mid_run}: {} of {} done", p.done, p.total);
        } else {
            panic!("the job finished before 3 kills ({kills_mid_run} so far); make it longer");
        }
    }

    let mut server = Server::start(&db, 2);
    let job = server.wait_done(&id, &token, Duration::from_secs(120));
    assert_eq!(job["progress"]["done"], POINTS, "{job}");
    assert_eq!(job["progress"]["failed"], 0, "{job}");

    // Every point exactly once, in index order, across pages of an odd size.
    let served = server.all_points(&id, &token, 37);
    let indices: Vec<u64> = served
        .iter()
        .map(|p| p["index"].as_u64().unwrap())
        .collect();
    assert_eq!(indices, (0..POINTS).collect::<Vec<_>>());
    // Bitwise the results of a local sweep (JSON floats round-trip, so Value equality is
    // equality of the f64 bits for every finite number).
    let local = local_sweep(dir.path(), &spec, "crash");
    assert_eq!(served.len(), local.len());
    for (s, l) in served.iter().zip(&local) {
        assert_eq!(s, l, "point {} differs from `rotorsweep sweep`", l["index"]);
    }

    let status = server.terminate(Duration::from_secs(30));
    assert!(status.success(), "{status:?}");
    block_on(async {
        let store = Store::open(&db).await.unwrap();
        assert!(
            store.integrity_check().await.unwrap(),
            "PRAGMA integrity_check"
        );
        let m = store.metrics().await.unwrap();
        assert_eq!(m.running, 0);
        assert_eq!(m.done, POINTS);
        let recount = store.recount(id.parse().unwrap()).await.unwrap();
        assert_eq!(recount.done, POINTS);
        store.close().await;
    });
}

#[test]
fn sigterm_during_a_sweep_exits_0_and_leaves_no_point_running() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("term.db");
    let token = user_add(&db, "alice", false);
    let mut server = Server::start(&db, 2);
    let id = server.submit(&crash_spec(), &token);

    // Wait until the workers are in the middle of it.
    let start = Instant::now();
    loop {
        let job = server.job(&id, &token);
        if job["progress"]["done"].as_u64().unwrap() > 0 {
            assert_ne!(job["state"], "done", "too short to be interrupted: {job}");
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "{job}");
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = server.terminate(Duration::from_secs(30));
    assert_eq!(status.code(), Some(0), "log:\n{}", server.log_text());

    let before = block_on(async {
        let store = Store::open(&db).await.unwrap();
        let running = store.running_points().await.unwrap();
        assert!(running.is_empty(), "points left leased: {running:?}");
        assert_eq!(store.metrics().await.unwrap().running, 0);
        let job = store.job(id.parse().unwrap()).await.unwrap();
        assert_eq!(job.progress.running, 0);
        assert!(store.integrity_check().await.unwrap());
        store.close().await;
        job.progress
    });
    assert!(before.done < before.total, "{before:?}");

    // And the rest is computed after a restart, each point once.
    let server = Server::start(&db, 2);
    server.wait_done(&id, &token, Duration::from_secs(120));
    let indices: BTreeSet<u64> = server
        .all_points(&id, &token, 1000)
        .iter()
        .map(|p| p["index"].as_u64().unwrap())
        .collect();
    assert_eq!(indices.len() as u64, POINTS);
}

#[test]
fn sigterm_while_a_point_computes_for_ever_still_exits_0_and_requeues_it() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("stuck.db");
    let token = user_add(&db, "alice", false);
    // The cost limit lifted, as a lab's admin may for a long run: the test needs a point that
    // computes for hours, which the default limits refuse at submission.
    let mut server = Server::start_with(&db, 1, &["--max-point-work", &u64::MAX.to_string()]);
    // 10^8 steps (the most a point may have) of a GL operator with a memory of 10^5 steps:
    // 10^13 multiply-adds, hours of computing.
    let spec = json!({
        "numerics": {"operator": "gl", "memory": 100_000, "steps_per_period": 100_000,
                     "discard": 0, "keep": 1000},
        "sweep": [{"param": "s", "values": [1.0]}]
    });
    let id = server.submit(&spec, &token);
    let start = Instant::now();
    while server.job(&id, &token)["progress"]["running"] != 1 {
        assert!(start.elapsed() < Duration::from_secs(30));
        std::thread::sleep(Duration::from_millis(10));
    }
    let start = Instant::now();
    let status = server.terminate(Duration::from_secs(40));
    assert_eq!(status.code(), Some(0), "log:\n{}", server.log_text());
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
    block_on(async {
        let store = Store::open(&db).await.unwrap();
        assert!(store.running_points().await.unwrap().is_empty());
        let job = store.job(id.parse().unwrap()).await.unwrap();
        assert_eq!(job.progress.queued, 1, "{:?}", job.progress);
        store.close().await;
    });
}
