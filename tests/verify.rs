//! Spot checks of remote results (`serve --verify-fraction`), with the real server on port 0,
//! a real SQLite file, a real `rotorsweep worker` process as the honest worker, and the test
//! itself as a cheating pool worker over the real lease routes: its altered result is caught,
//! its token refused from then on, the event audited and counted in /metrics, and the job still
//! finishes bitwise equal to `rotorsweep sweep`.

mod common;

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::{assert_error, local_sweep, user_add, Server, BIN};
use serde_json::{json, Value};

fn spec() -> Value {
    json!({
        "name": "verified",
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 200, "discard": 20, "keep": 30},
        "outputs": {"lyapunov": true},
        "sweep": [{"param": "s", "start": 0.5, "stop": 1.28, "step": 0.02}]
    })
}

/// Leases up to `n` points with `token`: (lease token, indices).
fn lease(server: &Server, token: &str, n: u64) -> (String, Vec<u64>) {
    let (status, l) = server.post(
        "/api/v1/leases",
        token,
        &json!({"worker": "cheat", "max_points": n}),
    );
    assert_eq!(status, 200, "{l}");
    let indices = l["indices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap())
        .collect();
    (l["token"].as_str().unwrap().to_owned(), indices)
}

/// Reports `points` (the API's point objects) for a lease: status and body.
fn report(server: &Server, token: &str, job: &str, lease: &str, points: &[Value]) -> (u16, Value) {
    let points: Vec<Value> = points
        .iter()
        .map(|p| json!({"index": p["index"], "result": p, "compute_ns": 1}))
        .collect();
    server.post(
        &format!("/api/v1/leases/{lease}/complete"),
        token,
        &json!({"job_id": job, "points": points}),
    )
}

fn honest_worker(server: &Server, token: &str) -> Child {
    Command::new(BIN)
        .args(["worker", "--threads", "1", "--batch", "8"])
        .args(["--exit-when-idle", "2", "--name", "honest"])
        .env("ROTORSWEEP_SERVER", &server.base)
        .env("ROTORSWEEP_TOKEN", token)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the worker starts")
}

fn assert_bitwise(server: &Server, id: &str, token: &str, local: &[Value]) {
    let remote = server.all_points(id, token, 50);
    assert_eq!(remote.len(), local.len());
    for (r, l) in remote.iter().zip(local) {
        // serde_json's float_roundtrip: equal JSON numbers are equal bits.
        assert_eq!(r, l, "point {}", r["index"]);
    }
}

#[test]
fn a_worker_reporting_a_flipped_bit_is_caught_disabled_and_its_points_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let admin = user_add(&db, "root", true);
    let alice = user_add(&db, "alice", false);
    let mallory_user = user_add(&db, "mallory", false);
    // Mallory's pool worker token: it serves every user's jobs (the admin's grant).
    let out = Command::new(BIN)
        .args([
            "token", "create", "--user", "mallory", "--pool", "--name", "pool", "--db",
        ])
        .arg(&db)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = String::from_utf8(out.stdout).unwrap();
    let mallory = out.lines().last().unwrap().trim().to_owned();
    let server = Server::start_with(&db, 0, &["--verify-fraction", "1"]);
    let spec = spec();
    let local = local_sweep(dir.path(), &spec, "local");
    let total = local.len() as u64;
    assert_eq!(total, 40);
    let id = server.submit(&spec, &alice);
    let (status, mine) = server.get("/api/v1/tokens", &mallory_user);
    assert_eq!(status, 200, "{mine}");
    let mallory_token_id = mine["tokens"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["pool"] == true)
        .unwrap()["id"]
        .as_str()
        .unwrap()
        .to_owned();

    // First an honest report: checked, agreed, stored.
    let (first, indices) = lease(&server, &mallory, 5);
    let honest: Vec<Value> = indices.iter().map(|&i| local[i as usize].clone()).collect();
    let (status, body) = report(&server, &mallory, &id, &first, &honest);
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["stored"], 5, "{body}");
    assert_eq!(server.job(&id, &alice)["progress"]["done"], 5);
    assert_eq!(
        server.metric_as("rotorsweep_verification_checks_total", Some(&admin)),
        5.0
    );

    // Then real results with the last bit of one max_r flipped.
    let (second, indices) = lease(&server, &mallory, 5);
    let mut altered: Vec<Value> = indices.iter().map(|&i| local[i as usize].clone()).collect();
    let bad = indices[0];
    let max_r = altered[0]["max_r"].as_f64().unwrap();
    let flipped = f64::from_bits(max_r.to_bits() ^ 1);
    assert_ne!(flipped.to_bits(), max_r.to_bits());
    altered[0]["max_r"] = json!(flipped);
    let (status, body) = report(&server, &mallory, &id, &second, &altered);
    assert_eq!(status, 403, "{body}");
    assert_error(&body, "verification_failed", None);

    // The token is refused at once, on every route; her user token stays, but leases nothing.
    let (status, body) = server.get("/api/v1/me", &mallory);
    assert_eq!(status, 401, "{body}");
    let (status, body) = server.post(
        "/api/v1/leases",
        &mallory_user,
        &json!({"worker": "cheat", "max_points": 1}),
    );
    assert_eq!(status, 403, "{body}");
    let (status, _) = server.post(
        "/api/v1/leases",
        &mallory,
        &json!({"worker": "cheat", "max_points": 1}),
    );
    assert_eq!(status, 401);
    // Nothing of the altered report was stored and its lease gave its points back; the five
    // earlier results were each recomputed and found equal, so they stay (verified): all
    // counters agree.
    let job = server.job(&id, &alice);
    assert_eq!(job["progress"]["done"], 5, "{job}");
    assert_eq!(job["progress"]["running"], 0, "{job}");
    assert_eq!(job["progress"]["queued"], total - 5, "{job}");
    let served = server.all_points_as_served(&id, &alice, 50);
    assert_eq!(served.len(), 5);
    for p in &served {
        assert_eq!(p["computed_by"]["trust"], "verified", "{p}");
        assert_eq!(p["computed_by"]["user"], "mallory", "{p}");
    }
    // The admin listing says the token is disabled.
    let (status, all) = server.get("/api/v1/tokens?user=mallory", &admin);
    assert_eq!(status, 200, "{all}");
    let states: Vec<&str> = all["tokens"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["state"].as_str().unwrap())
        .collect();
    assert_eq!(states, ["active", "disabled"], "{all}");

    // Audited under the token's user, naming job, index and token.
    let (status, audit) = server.get("/api/v1/audit?action=verification_failed", &admin);
    assert_eq!(status, 200, "{audit}");
    let entries = audit["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 1, "{audit}");
    let e = &entries[0];
    assert_eq!(e["actor"], "mallory", "{e}");
    assert_eq!(e["target"], format!("job {id}"), "{e}");
    let detail = e["detail"].as_str().unwrap();
    assert!(detail.contains(&format!("job {id}")), "{detail}");
    assert!(detail.contains(&format!("index {bad}")), "{detail}");
    assert!(
        detail.contains(&format!("token {mallory_token_id}")),
        "{detail}"
    );
    assert_eq!(
        server.metric_as("rotorsweep_verification_failures_total", Some(&admin)),
        1.0
    );

    // The honest worker recomputes everything, every result checked and agreeing.
    // (Alice's own worker: its results are checked at --verify-own-fraction, default 0.)
    let worker = honest_worker(&server, &alice);
    let job = server.wait_done(&id, &alice, Duration::from_secs(180));
    assert_eq!(job["progress"]["done"], total, "{job}");
    assert_eq!(job["progress"]["failed"], 0, "{job}");
    let out = worker.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "worker failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_bitwise(&server, &id, &alice, &local);
    assert_eq!(
        server.metric_as("rotorsweep_verification_failures_total", Some(&admin)),
        1.0
    );
    // 5 agreed, 1 differed (the first of the altered report); the owner's own worker is not
    // checked by default.
    assert_eq!(
        server.metric_as("rotorsweep_verification_checks_total", Some(&admin)),
        (5 + 1) as f64
    );
    let (status, _) = server.get("/api/v1/me", &alice);
    assert_eq!(status, 200, "the honest token stays valid");
}

#[test]
fn the_own_fraction_checks_an_owners_worker_none_or_all() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec();
    let local = local_sweep(dir.path(), &spec, "local");
    // Alice's own worker on her own job: checked at --verify-own-fraction (0: never, 1: all).
    // A database each, so that the second job is computed, not taken from the cache.
    for (own, checks) in [("0", 0.0), ("1", 40.0)] {
        let db = dir.path().join(format!("lab-{own}.db"));
        let admin = user_add(&db, "root", true);
        let alice = user_add(&db, "alice", false);
        let server = Server::start_with(
            &db,
            0,
            &["--verify-fraction", "0", "--verify-own-fraction", own],
        );
        let id = server.submit(&spec, &alice);
        let worker = honest_worker(&server, &alice);
        let job = server.wait_done(&id, &alice, Duration::from_secs(180));
        assert_eq!(job["progress"]["done"], 40, "{job}");
        assert!(worker.wait_with_output().unwrap().status.success());
        let m = |name| server.metric_as(name, Some(&admin));
        assert_eq!(
            m("rotorsweep_verification_checks_total"),
            checks,
            "own {own}"
        );
        assert_eq!(m("rotorsweep_verification_failures_total"), 0.0);
        assert_bitwise(&server, &id, &alice, &local);
        let trust = if own == "1" { "verified" } else { "owner" };
        for p in server.all_points_as_served(&id, &alice, 50) {
            assert_eq!(p["computed_by"]["trust"], trust, "{p}");
            assert_eq!(p["computed_by"]["user"], "alice", "{p}");
        }
    }
}

#[test]
fn verify_fraction_outside_zero_to_one_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    for bad in ["1.5", "-0.1", "NaN", "lots"] {
        let out = Command::new(BIN)
            .args(["serve", "--workers", "0", "--bind", "127.0.0.1:0"])
            .arg("--db")
            .arg(&db)
            .arg(format!("--verify-fraction={bad}"))
            .output()
            .unwrap();
        assert!(!out.status.success(), "{bad} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("verify-fraction"), "{bad}: {err}");
    }
}
