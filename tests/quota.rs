//! The limits of issue 18 against the real `rotorsweep serve` binary over a real SQLite file and
//! real HTTP: the queued-points and running-jobs quotas hold on every path that queues points
//! (a retry, a resume, and a submission while points are leased), a user's tokens share one
//! request budget, a member's active tokens are capped, a token never mints one that outlives
//! it, and anonymous readers of a `--public-read` server are rate limited per address and
//! never reach the costly routes.

mod common;

use std::net::IpAddr;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{assert_error, user_add, Server, BIN};
use reqwest::blocking::Client;
use reqwest::Method;
use serde_json::{json, Value};

/// A spec of `n` points that take about a millisecond each.
fn cheap(n: usize) -> Value {
    let values: Vec<f64> = (0..n).map(|i| 0.5 + 0.01 * i as f64).collect();
    json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 5, "keep": 10},
        "sweep": [{"param": "s", "values": values}]
    })
}

fn submit(server: &Server, token: &str, n: usize) -> (u16, Value) {
    server.post("/api/v1/jobs", token, &cheap(n))
}

/// POST /api/v1/jobs/{id}/{action}.
fn act(server: &Server, id: &str, action: &str, token: &str) -> (u16, Value) {
    server.call(Method::POST, &format!("/api/v1/jobs/{id}/{action}"), token)
}

fn progress(server: &Server, id: &str, token: &str) -> Value {
    server.job(id, token)["progress"].clone()
}

/// A worker token of the caller's user, made over HTTP.
fn worker_token(server: &Server, token: &str) -> String {
    let (s, t) = server.post(
        "/api/v1/tokens",
        token,
        &json!({"name": "w", "role": "worker"}),
    );
    assert_eq!(s, 201, "{t}");
    t["token"].as_str().unwrap().to_owned()
}

/// Leases up to `max` points with `worker`; the lease's answer.
fn lease(server: &Server, worker: &str, max: u64) -> Value {
    let (s, l) = server.post(
        "/api/v1/leases",
        worker,
        &json!({"worker": "q", "max_points": max}),
    );
    assert_eq!(s, 200, "{l}");
    l
}

/// Fails every point of job `id` (of `n` points): leases and reports an error for all of them
/// as often as the server allows attempts, with a real lease each time.
fn fail_all(server: &Server, worker: &str, id: &str, n: u64, owner: &str) {
    while progress(server, id, owner)["failed"] != n {
        let l = lease(server, worker, n);
        assert_eq!(l["job_id"], id);
        let points: Vec<Value> = l["indices"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| json!({"index": i, "error": "made to fail"}))
            .collect();
        let (s, b) = server.post(
            &format!("/api/v1/leases/{}/complete", l["token"].as_str().unwrap()),
            worker,
            &json!({"job_id": id, "points": points}),
        );
        assert_eq!(s, 200, "{b}");
    }
}

fn assert_quota(body: &Value, name: &str, value: u64, current: u64, requested: u64) {
    assert_error(body, "quota_exceeded", None);
    assert_eq!(
        body["error"]["limit"],
        json!({"name": name, "value": value, "current": current, "requested": requested}),
        "{body}"
    );
}

#[test]
fn a_retry_past_the_quota_is_refused_and_re_queues_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("q.db");
    let alice = user_add(&db, "alice", false);
    let server = Server::start_with(
        &db,
        0,
        &["--max-queued-points", "10", "--max-running-jobs", "2"],
    );
    let worker = worker_token(&server, &alice);
    let (s, a) = submit(&server, &alice, 6);
    assert_eq!(s, 201, "{a}");
    let a = a["id"].as_str().unwrap().to_owned();
    fail_all(&server, &worker, &a, 6, &alice);
    assert_eq!(server.job(&a, &alice)["state"], "done");

    // 8 queued elsewhere: the 6 failed points queued again would make 14 > 10.
    let (s, b) = submit(&server, &alice, 8);
    assert_eq!(s, 201, "{b}");
    let b = b["id"].as_str().unwrap().to_owned();
    let before = progress(&server, &a, &alice);
    let (s, body) = act(&server, &a, "retry", &alice);
    assert_eq!(s, 429, "{body}");
    assert_quota(&body, "queued_points", 10, 8, 6);
    assert_eq!(progress(&server, &a, &alice), before, "nothing re-queued");
    assert_eq!(server.job(&a, &alice)["state"], "done");

    // A second open job: retrying the done job would make it a third (limit 2).
    let (s, c) = submit(&server, &alice, 1);
    assert_eq!(s, 201, "{c}");
    let c = c["id"].as_str().unwrap().to_owned();
    let (s, body) = act(&server, &a, "retry", &alice);
    assert_eq!(s, 429, "{body}");
    assert_quota(&body, "running_jobs", 2, 2, 1);
    assert_eq!(progress(&server, &a, &alice), before);

    // Within the limits again, the retry goes through.
    for id in [&b, &c] {
        assert_eq!(act(&server, id, "cancel", &alice).0, 200);
    }
    let (s, job) = act(&server, &a, "retry", &alice);
    assert_eq!(s, 200, "{job}");
    assert_eq!(job["progress"]["queued"], 6, "{job}");
    assert_eq!(job["progress"]["failed"], 0, "{job}");
}

#[test]
fn a_resume_past_the_limits_in_force_now_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("q.db");
    let alice = user_add(&db, "alice", false);
    let mut server = Server::start_with(&db, 0, &["--max-queued-points", "10"]);
    let (s, d) = submit(&server, &alice, 8);
    assert_eq!(s, 201, "{d}");
    let d = d["id"].as_str().unwrap().to_owned();
    assert_eq!(act(&server, &d, "pause", &alice).0, 200);
    assert!(server.terminate(Duration::from_secs(30)).success());

    // The operator lowers the limit: the paused job's 8 points are past 5, resuming it would
    // let it run past what everyone else is held to.
    let mut server = Server::start_with(&db, 0, &["--max-queued-points", "5"]);
    let (s, body) = act(&server, &d, "resume", &alice);
    assert_eq!(s, 429, "{body}");
    assert_quota(&body, "queued_points", 5, 0, 8);
    assert_eq!(server.job(&d, &alice)["state"], "paused", "nothing changed");
    // Pausing (which queues nothing) and cancelling stay allowed; a new job is refused too.
    let (s, body) = submit(&server, &alice, 1);
    assert_eq!(s, 429, "{body}");
    assert_quota(&body, "queued_points", 5, 8, 1);
    assert!(server.terminate(Duration::from_secs(30)).success());

    // Under a limit it fits, the same resume goes through.
    let server = Server::start_with(&db, 0, &["--max-queued-points", "8"]);
    let (s, job) = act(&server, &d, "resume", &alice);
    assert_eq!(s, 200, "{job}");
    assert_eq!(job["state"], "queued", "{job}");
}

#[test]
fn leased_points_count_so_lease_submit_release_does_not_pass_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("q.db");
    let alice = user_add(&db, "alice", false);
    let server = Server::start_with(&db, 0, &["--max-queued-points", "10"]);
    let worker = worker_token(&server, &alice);
    let (s, a) = submit(&server, &alice, 8);
    assert_eq!(s, 201, "{a}");
    let a = a["id"].as_str().unwrap().to_owned();
    let l = lease(&server, &worker, 8);
    assert_eq!(l["indices"].as_array().unwrap().len(), 8, "{l}");
    let p = progress(&server, &a, &alice);
    assert_eq!(
        (p["running"].as_u64(), p["queued"].as_u64()),
        (Some(8), Some(0))
    );

    // The 8 leased points still count: 8 more would make 16.
    let (s, body) = submit(&server, &alice, 8);
    assert_eq!(s, 429, "{body}");
    assert_quota(&body, "queued_points", 10, 8, 8);
    let (s, small) = submit(&server, &alice, 2);
    assert_eq!(s, 201, "{small}");

    // Released, the points are queued again: the user holds exactly the limit, not past it.
    let (s, b) = server.post(
        &format!("/api/v1/leases/{}/release", l["token"].as_str().unwrap()),
        &worker,
        &json!({"job_id": a}),
    );
    assert_eq!(s, 204, "{b}");
    assert_eq!(progress(&server, &a, &alice)["queued"], 8);
    let (s, body) = submit(&server, &alice, 1);
    assert_eq!(s, 429, "{body}");
    assert_quota(&body, "queued_points", 10, 10, 1);
}

fn token_create(db: &std::path::Path, user: &str, name: &str) -> String {
    let out = Command::new(BIN)
        .args(["token", "create", "--user", user, "--name", name, "--db"])
        .arg(db)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .last()
        .unwrap()
        .trim()
        .to_owned()
}

#[test]
fn ten_tokens_of_one_user_share_the_users_request_budget() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("r.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    let mut tokens = vec![alice];
    for i in 1..10 {
        tokens.push(token_create(&db, "alice", &format!("t{i}")));
    }
    let (rate, user_burst) = (5.0, 10.0);
    let server = Server::start_with(
        &db,
        0,
        &[
            "--rate-limit",
            "5",
            "--rate-burst",
            "5",
            "--user-rate-limit",
            "5",
            "--user-rate-burst",
            "10",
        ],
    );
    // Round robin over the 10 tokens: each token's own bucket (5, +5/s) would admit 50 at
    // once, ten times what one token gets; the user's bucket (10, +5/s) admits its own.
    let start = Instant::now();
    let mut ok = 0;
    let mut refused = None;
    for i in 0..100 {
        let r = server
            .req(Method::GET, "/api/v1/me", Some(&tokens[i % 10]))
            .send()
            .unwrap();
        match r.status().as_u16() {
            200 => ok += 1,
            429 => {
                let retry = r.headers()["retry-after"].to_str().unwrap().to_owned();
                refused = Some((retry, r.json::<Value>().unwrap()));
            }
            s => panic!("status {s}"),
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let bound = user_burst + rate * elapsed + 1.0;
    assert!(
        (ok as f64) <= bound,
        "{ok} requests admitted in {elapsed:.2} s; the user's bucket allows {bound:.1}"
    );
    assert!(ok >= 10, "the user's burst is admitted: {ok}");
    let (retry, body) = refused.expect("some calls were refused");
    assert!(retry.parse::<u64>().unwrap() >= 1);
    assert_error(&body, "rate_limited", None);
    // Another user has a budget of their own.
    assert_eq!(server.get("/api/v1/me", &bob).0, 200);
}

#[test]
fn a_members_tokens_are_capped_and_a_child_never_outlives_its_parent() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("t.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    let root = user_add(&db, "root", true);
    let server = Server::start_with(&db, 0, &["--max-tokens-per-user", "4"]);
    let create = |token: &str, body: Value| server.post("/api/v1/tokens", token, &body);
    let active = |user: &str| {
        let (s, list) = server.get(&format!("/api/v1/tokens?user={user}"), &root);
        assert_eq!(s, 200, "{list}");
        list["tokens"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|t| t["state"] == "active")
            .count()
    };

    // alice holds her default token and 3 more: the 5th is refused, nothing is created.
    let mut made = Vec::new();
    for i in 0..3 {
        let (s, t) = create(&alice, json!({"name": format!("a{i}")}));
        assert_eq!(s, 201, "{t}");
        made.push(t["id"].as_str().unwrap().to_owned());
    }
    let (s, body) = create(&alice, json!({"name": "a3"}));
    assert_eq!(s, 429, "{body}");
    assert_quota(&body, "active_tokens", 4, 4, 1);
    assert_eq!(active("alice"), 4);
    // A revoked token frees its place.
    let (s, _) = server.call(
        Method::DELETE,
        &format!("/api/v1/tokens/{}", made[0]),
        &alice,
    );
    assert_eq!(s, 204);
    let (s, t) = create(&alice, json!({"name": "a3"}));
    assert_eq!(s, 201, "{t}");
    // Admins are exempt, also creating a token for a member at the cap.
    let (s, t) = create(&root, json!({"name": "extra", "user": "alice"}));
    assert_eq!(s, 201, "{t}");
    assert_eq!(active("alice"), 5);

    // bob's 3 s token mints two children: asked for none and for an hour, both get its expiry.
    let (s, parent) = create(&bob, json!({"name": "short", "expires_in_seconds": 3}));
    assert_eq!(s, 201, "{parent}");
    let parent_text = parent["token"].as_str().unwrap().to_owned();
    let expires = parent["expires_at"].as_str().unwrap().to_owned();
    let (s, forever) = create(&parent_text, json!({"name": "forever"}));
    assert_eq!(s, 201, "{forever}");
    let (s, hour) = create(
        &parent_text,
        json!({"name": "hour", "expires_in_seconds": 3600}),
    );
    assert_eq!(s, 201, "{hour}");
    assert_eq!(forever["expires_at"], expires, "{forever}");
    assert_eq!(hour["expires_at"], expires, "{hour}");
    let children = [
        forever["token"].as_str().unwrap().to_owned(),
        hour["token"].as_str().unwrap().to_owned(),
    ];
    for child in &children {
        assert_eq!(server.get("/api/v1/me", child).0, 200);
    }
    // Once the parent has expired, so have they (the token cache checks the expiry too).
    std::thread::sleep(Duration::from_millis(3500));
    for t in children.iter().chain([&parent_text]) {
        let (s, body) = server.get("/api/v1/me", t);
        assert_eq!(s, 401, "{body}");
    }
    // bob's own token, without an expiry, still mints tokens without one.
    let (s, t) = create(&bob, json!({"name": "lasting"}));
    assert_eq!(s, 201, "{t}");
    assert_eq!(t["expires_at"], Value::Null, "{t}");
}

/// A client whose connections come from `source` (a loopback address other than 127.0.0.1 is
/// another peer to the server).
fn client_from(source: &str) -> Client {
    Client::builder()
        .local_address(source.parse::<IpAddr>().unwrap())
        .timeout(Duration::from_secs(60))
        .build()
        .unwrap()
}

#[test]
fn anonymous_readers_are_limited_per_address_and_never_reach_costly_routes() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("p.db");
    let alice = user_add(&db, "alice", false);
    let server = Server::start_with(
        &db,
        0,
        &[
            "--public-read",
            "--anon-rate-limit",
            "1",
            "--anon-rate-burst",
            "5",
        ],
    );
    let id = server.submit(&cheap(3), &alice);

    // The costly routes: a 401 for an anonymous caller even on a public-read server; a
    // signed-in one passes the guard (the job has no finished point: 409, or 200).
    let costly = [
        format!("/api/v1/jobs/{id}/diagram.png"),
        format!("/api/v1/jobs/{id}/diagram.svg"),
        format!("/api/v1/jobs/{id}/points/0/figure.png"),
        format!("/api/v1/jobs/{id}/points/0/figure.svg"),
        format!("/api/v1/jobs/{id}/points/0/trajectory"),
        format!("/api/v1/jobs/{id}/points/0/spectrum"),
        format!("/api/v1/jobs/{id}/attractors"),
        format!("/api/v1/jobs/{id}/basins"),
        format!("/api/v1/jobs/{id}/boundaries"),
        format!("/api/v1/jobs/{id}/branches"),
    ];
    let third = client_from("127.0.0.3");
    for path in &costly {
        let r = third.get(format!("{}{path}", server.base)).send().unwrap();
        assert_eq!(r.status().as_u16(), 401, "{path}");
        assert_error(&r.json::<Value>().unwrap(), "unauthorized", None);
        let (s, body) = server.get(path, &alice);
        assert!(
            ![401, 403, 429].contains(&s) && s < 500,
            "{path}: {s} {body}"
        );
    }

    // 20 anonymous reads from one address: its bucket (5, +1/s) admits a few.
    let read = format!("{}/api/v1/jobs/{id}", server.base);
    let first = client_from("127.0.0.1");
    let start = Instant::now();
    let mut ok = 0;
    let mut refused = None;
    for _ in 0..20 {
        let r = first.get(&read).send().unwrap();
        match r.status().as_u16() {
            200 => ok += 1,
            429 => {
                let retry = r.headers()["retry-after"].to_str().unwrap().to_owned();
                refused = Some((retry, r.json::<Value>().unwrap()));
            }
            s => panic!("status {s}"),
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    assert!(ok >= 5, "the burst is admitted: {ok}");
    assert!(
        (ok as f64) <= 5.0 + elapsed + 1.0,
        "{ok} anonymous reads admitted in {elapsed:.2} s"
    );
    let (retry, body) = refused.expect("some anonymous reads were refused");
    assert!(retry.parse::<u64>().unwrap() >= 1);
    assert_error(&body, "rate_limited", None);
    // Still refused from that address; another address, and a signed-in caller from the same
    // one, have budgets of their own.
    assert_eq!(first.get(&read).send().unwrap().status().as_u16(), 429);
    let second = client_from("127.0.0.2");
    assert_eq!(second.get(&read).send().unwrap().status().as_u16(), 200);
    let r = first.get(&read).bearer_auth(&alice).send().unwrap();
    assert_eq!(r.status().as_u16(), 200);
}
