//! Remote workers as real processes: `rotorsweep serve --workers 0` computes nothing itself,
//! two `rotorsweep worker` processes lease, compute and report over HTTP, and leave when the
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
    // The token through the environment, as the Slurm script passes it.
    let workers: Vec<_> = (0..2)
        .map(|i| {
            Command::new(BIN)
                .args([
                    "worker",
                    "--threads",
                    "1",
                    "--batch",
                    "8",
                    "--exit-when-idle",
                    "2",
                ])
                .args(["--name", &format!("test-{i}")])
                .env("ROTORSWEEP_SERVER", &server.base)
                .env("ROTORSWEEP_TOKEN", &token)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("the worker starts")
        })
        .collect();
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
