//! Remote workers as real processes: `rotorsweep serve --workers 0` computes nothing itself,
//! two `rotorsweep worker` processes (one of them started by deploy/slurm/workers.sbatch, run
//! as an array task would run it) lease, compute and report over HTTP, and leave when the
//! queue has stayed empty; the results are bitwise those of `rotorsweep sweep`.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{local_sweep, user_add, Server, BIN};
use serde_json::json;

#[test]
fn two_worker_processes_finish_a_job_bitwise_and_exit_when_idle() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    let spec = json!({
        "name": "remote",
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 200, "discard": 20, "keep": 30},
        "outputs": {"lyapunov": true},
        "sweep": [{"param": "s", "start": 0.5, "stop": 3.5, "step": 0.02}]
    });
    let id = server.submit(&spec, &token);
    let started = Instant::now();
    // One worker started by hand, one by the Slurm array script as an array task would run it
    // (bash, with the variables Slurm sets); the token through the environment in both.
    let by_hand = Command::new(BIN)
        .args(["worker", "--threads", "1", "--batch", "8"])
        .args(["--exit-when-idle", "2", "--name", "by-hand"])
        .env("ROTORSWEEP_SERVER", &server.base)
        .env("ROTORSWEEP_TOKEN", &token)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the worker starts");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/deploy/slurm/workers.sbatch");
    let array_task = Command::new("bash")
        .arg(script)
        .env("ROTORSWEEP_SERVER", &server.base)
        .env("ROTORSWEEP_TOKEN", &token)
        .env("ROTORSWEEP_BIN", BIN)
        .env("ROTORSWEEP_IDLE_SECONDS", "2")
        .env("SLURM_ARRAY_JOB_ID", "7")
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_CPUS_PER_TASK", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the script starts");
    let workers = [by_hand, array_task];
    let job = server.wait_done(&id, &token, Duration::from_secs(120));
    assert_eq!(job["progress"]["done"], 151, "{job}");
    assert_eq!(job["progress"]["failed"], 0, "{job}");
    let mut computed = Vec::new();
    for w in workers {
        let out = w.wait_with_output().unwrap();
        let log = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "worker failed: {log}");
        // "rotorsweep worker: N points computed in ..."
        let n: u64 = log
            .lines()
            .find_map(|l| l.strip_prefix("rotorsweep worker: "))
            .and_then(|l| l.split_whitespace().next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no summary line: {log}"));
        computed.push(n);
    }
    // Both took part, and together they computed every point once.
    assert!(computed.iter().all(|&n| n > 0), "{computed:?}");
    assert_eq!(computed.iter().sum::<u64>(), 151, "{computed:?}");
    // They left by themselves once the queue had been empty for 2 s.
    assert!(started.elapsed() < Duration::from_secs(120));

    let remote = server.all_points(&id, &token, 50);
    let local = local_sweep(dir.path(), &spec, "local");
    assert_eq!(remote.len(), local.len());
    for (r, l) in remote.iter().zip(&local) {
        // serde_json's float_roundtrip: equal JSON numbers are equal bits.
        assert_eq!(r, l, "point {}", r["index"]);
    }
}

#[test]
fn an_idle_worker_long_polls_takes_a_new_job_at_once_and_stops_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("idle.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    // The default --lease-wait (20 s): the worker waits inside one request.
    let mut worker = common::worker::Worker::start(dir.path(), &server, &token, "idle", &[]);
    std::thread::sleep(Duration::from_millis(1500));
    let spec = json!({"numerics": {"discard": 2, "keep": 4, "steps_per_period": 32},
                      "sweep": [{"param": "s", "values": [1.0, 1.5, 2.0, 2.5]}]});
    let submitted = Instant::now();
    let id = server.submit(&spec, &token);
    server.wait_done(&id, &token, Duration::from_secs(60));
    // Woken by the job, not by the end of its 20 s wait.
    assert!(
        submitted.elapsed() < Duration::from_secs(8),
        "{:?}; log:\n{}",
        submitted.elapsed(),
        worker.log_text()
    );
    // Idle again, inside a long poll: SIGTERM ends it within a second or two, not 20.
    std::thread::sleep(Duration::from_millis(1000));
    let stopping = Instant::now();
    worker.stop();
    assert!(
        stopping.elapsed() < Duration::from_secs(3),
        "{:?}",
        stopping.elapsed()
    );
    assert_eq!(worker.points_computed(), 4, "{}", worker.log_text());
}
