//! Leases no one else can touch, against the real `rotorsweep serve` (port 0, no in-process
//! workers) over a real SQLite file: another user, or another token of the same user, cannot
//! renew, complete or release a lease (404, nothing changes), nor the server's own leases; a
//! report that does not match its lease is a 400 and stores nothing; the right report is
//! stored bitwise as `rotorsweep sweep` computes it.

mod common;

use common::{assert_error, block_on, local_sweep, user_add, Server};
use reqwest::Method;
use serde_json::{json, Value};

fn post(server: &Server, path: &str, token: &str, body: &Value) -> (u16, Value) {
    post_bytes(
        server,
        path,
        token,
        "application/json",
        body.to_string().into_bytes(),
    )
}

/// A POST of `body` as `content_type`; the status and the JSON answer (null if none).
fn post_bytes(
    server: &Server,
    path: &str,
    token: &str,
    content_type: &str,
    body: Vec<u8>,
) -> (u16, Value) {
    let r = server
        .req(Method::POST, path, Some(token))
        .header("Content-Type", content_type)
        .body(body)
        .send()
        .unwrap();
    let status = r.status().as_u16();
    let text = r.text().unwrap();
    (status, serde_json::from_str(&text).unwrap_or(Value::Null))
}

/// The six-point job both report tests use.
fn six_points() -> Value {
    json!({
        "numerics": {"steps_per_period": 64, "discard": 2, "keep": 5},
        "sweep": [{"param": "s", "values": [0.5, 0.9, 1.3, 1.7, 2.1, 2.5]}]
    })
}

/// Every way of touching the lease `lease` (of job `job`) with `token`: each must be a 404.
fn assert_untouchable(server: &Server, lease: &str, job: &str, token: &str, report: &Value) {
    let job_ref = json!({"job_id": job});
    for (route, body) in [
        ("renew", &job_ref),
        ("complete", report),
        ("release", &job_ref),
    ] {
        let (status, body) = post(
            server,
            &format!("/api/v1/leases/{lease}/{route}"),
            token,
            body,
        );
        assert_eq!(status, 404, "{route} by another caller: {body}");
        assert_error(&body, "not_found", None);
    }
}

fn progress(server: &Server, job: &str, token: &str) -> Value {
    server.job(job, token)["progress"].clone()
}

#[test]
fn leases_belong_to_their_caller_and_reports_must_match_them() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    let alice_second = block_on(async {
        let store = rotorsweep_store::Store::open(&db).await.unwrap();
        let user = store.authenticate(&alice).await.unwrap().unwrap();
        store.add_token(user.id).await.unwrap()
    });
    let server = Server::start(&db, 0);
    let spec = six_points();
    let job = server.submit(&spec, &alice);
    let reference = local_sweep(dir.path(), &spec, "reference");

    let (status, lease) = post(
        &server,
        "/api/v1/leases",
        &alice,
        &json!({"worker": "w", "max_points": 4}),
    );
    assert_eq!(status, 200, "{lease}");
    let token = lease["token"].as_str().unwrap().to_owned();
    assert!(token.len() >= 32, "{token}");
    assert_eq!(lease["indices"], json!([0, 1, 2, 3]));
    let report_of = |indices: &[usize]| {
        json!({"job_id": job, "points": indices.iter().map(|&i| json!({
            "index": i, "result": reference[i], "compute_ns": 1
        })).collect::<Vec<_>>()})
    };
    let good = report_of(&[0, 1, 2, 3]);
    let before = progress(&server, &job, &alice);
    assert_eq!(before["running"], 4, "{before}");

    // Another user, and another token of the same user: the lease does not exist for them.
    assert_untouchable(&server, &token, &job, &bob, &good);
    assert_untouchable(&server, &token, &job, &alice_second, &good);
    assert_eq!(progress(&server, &job, &alice), before);

    // The server's own (in-process) leases are no HTTP caller's.
    let local = block_on(async {
        let store = rotorsweep_store::Store::open(&db).await.unwrap();
        store.lease("local-0", 1, 60).await.unwrap().unwrap()
    });
    assert_untouchable(&server, &local.token, &job, &alice, &report_of(&[4]));
    let before = progress(&server, &job, &alice);
    assert_eq!(before["running"], 5, "{before}");

    // Reports that do not match the lease: 400, nothing stored.
    let complete = format!("/api/v1/leases/{token}/complete");
    let mut bad = Vec::new();
    bad.push(("missing point", report_of(&[0, 1, 2])));
    bad.push(("point of another lease", report_of(&[0, 1, 2, 4])));
    bad.push(("a point twice", report_of(&[0, 1, 2, 2])));
    let mut wrong_keep = good.clone();
    for a in ["x", "xdot", "y", "ydot"] {
        wrong_keep["points"][1]["result"]["poincare"][a]
            .as_array_mut()
            .unwrap()
            .pop();
    }
    bad.push(("one Poincare row short", wrong_keep));
    let mut nan = good.clone();
    // A non-finite number is written as null.
    nan["points"][2]["result"]["poincare"]["y"][0] = Value::Null;
    bad.push(("NaN in an ok point", nan));
    let mut huge = good.clone();
    huge["points"][0]["result"]["max_r"] = json!(1e300);
    bad.push(("max_r past the divergence radius", huge));
    let mut other_job = good.clone();
    other_job["job_id"] = json!("999");
    bad.push(("another job", other_job));
    for (what, body) in &bad {
        let (status, answer) = post(&server, &complete, &alice, body);
        assert_eq!(status, 400, "{what}: {answer}");
    }
    // A body far larger than its lease is refused without being parsed.
    let padding = "x".repeat(8 << 20);
    let (status, answer) = post(
        &server,
        &complete,
        &alice,
        &json!({"job_id": job, "points": [], "padding": padding}),
    );
    assert_eq!(status, 400, "{answer}");
    assert_error(&answer, "report_too_large", None);
    assert_eq!(progress(&server, &job, &alice), before);
    let (_, page) = server.get(&format!("/api/v1/jobs/{job}/points"), &alice);
    assert_eq!(
        page["points"],
        json!([]),
        "nothing of a refused report is stored"
    );

    // The holder's own, matching report is stored, bitwise as computed locally.
    let (status, answer) = post(&server, &complete, &alice, &good);
    assert_eq!(status, 200, "{answer}");
    assert_eq!(answer["stored"], 4);
    let (_, page) = server.get(&format!("/api/v1/jobs/{job}/points"), &alice);
    let stored = page["points"].as_array().unwrap();
    assert_eq!(stored.len(), 4);
    for p in stored {
        let i = p["index"].as_u64().unwrap() as usize;
        for field in ["poincare", "max_r", "rub_fraction", "regime", "status"] {
            assert_eq!(p[field], reference[i][field], "point {i} {field}");
        }
    }
}

/// The cheap job the long-poll tests submit.
fn small_job() -> Value {
    json!({"numerics": {"discard": 2, "keep": 4, "steps_per_period": 32},
           "sweep": [{"param": "s", "values": [1.0, 1.5, 2.0]}]})
}

#[test]
fn a_long_polling_lease_request_answers_when_work_arrives_and_waits_out_its_time_otherwise() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("poll.db");
    let alice = user_add(&db, "alice", false);
    // A server holding polls at most 3 s (--max-lease-wait), so that the clamping shows.
    let server = std::sync::Arc::new(Server::start_with(&db, 0, &["--max-lease-wait", "3"]));
    let ask = |wait: u64| json!({"worker": "poller", "max_points": 8, "wait_seconds": wait});

    // Nothing queued: a 1 s wait answers 204 after it (and no earlier), a plain one at once.
    let t = std::time::Instant::now();
    let (status, _) = post(&server, "/api/v1/leases", &alice, &ask(1));
    assert_eq!(status, 204);
    assert!(
        t.elapsed() >= std::time::Duration::from_millis(900),
        "{:?}",
        t.elapsed()
    );
    let t = std::time::Instant::now();
    let (status, _) = post(
        &server,
        "/api/v1/leases",
        &alice,
        &json!({"worker": "w", "max_points": 8}),
    );
    assert_eq!(status, 204);
    assert!(
        t.elapsed() < std::time::Duration::from_millis(900),
        "{:?}",
        t.elapsed()
    );

    // A job submitted while a poll waits: the poll answers with its points at once.
    let poll = {
        let (server, alice) = (server.clone(), alice.clone());
        std::thread::spawn(move || {
            let t = std::time::Instant::now();
            let answer = post(&server, "/api/v1/leases", &alice, &ask(25));
            (answer, t.elapsed())
        })
    };
    std::thread::sleep(std::time::Duration::from_millis(700));
    let job = server.submit(&small_job(), &alice);
    let ((status, lease), took) = poll.join().unwrap();
    assert_eq!(status, 200, "{lease}");
    assert_eq!(lease["job_id"], job.as_str());
    assert_eq!(lease["indices"], json!([0, 1, 2]));
    assert!(took >= std::time::Duration::from_millis(600), "{took:?}");
    assert!(
        took < std::time::Duration::from_secs(10),
        "answered only after {took:?}"
    );
    // Nothing queued again: a wait past the server's limit is clamped to it, not refused.
    let t = std::time::Instant::now();
    let (status, body) = post(
        &server,
        "/api/v1/leases",
        &alice,
        &json!({"worker": "w", "max_points": 1, "wait_seconds": u64::MAX}),
    );
    assert_eq!(status, 204, "{body}");
    let took = t.elapsed();
    assert!(took >= std::time::Duration::from_millis(2900), "{took:?}");
    assert!(took < std::time::Duration::from_secs(10), "{took:?}");
}

#[test]
fn a_server_stopping_ends_its_long_polls_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("stop.db");
    let alice = user_add(&db, "alice", false);
    let mut server = Server::start(&db, 0);
    let base = server.base.clone();
    let poll = std::thread::spawn(move || {
        let r = reqwest::blocking::Client::new()
            .post(format!("{base}/api/v1/leases"))
            .bearer_auth(&alice)
            .header("Content-Type", "application/json")
            .body(json!({"worker": "poller", "max_points": 8, "wait_seconds": 30}).to_string())
            .timeout(std::time::Duration::from_secs(60))
            .send();
        r.map(|r| r.status().as_u16())
    });
    std::thread::sleep(std::time::Duration::from_millis(500));
    let t = std::time::Instant::now();
    let status = server.terminate(std::time::Duration::from_secs(20));
    assert_eq!(status.code(), Some(0), "log:\n{}", server.log_text());
    // Not held up by the poll (the shutdown grace is 15 s; the poll would last 30).
    assert!(
        t.elapsed() < std::time::Duration::from_secs(5),
        "{:?}",
        t.elapsed()
    );
    assert_eq!(poll.join().unwrap().ok(), Some(204));
}

/// The binary report (the chunk record, `application/vnd.rotorsweep.chunk`) passes the same
/// checks as a JSON one: a damaged, foreign or mismatched record is a 400 and stores nothing, a
/// body past its lease's bound is refused unread, and the holder's record is stored bitwise.
#[test]
fn a_binary_report_is_checked_like_a_json_one_and_stored_bitwise() {
    use rotorsweep_lease::wire::{chunk_report, CHUNK_MEDIA_TYPE};
    use rotorsweep_lease::PointOutcome;
    use std::time::Duration;

    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let alice = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    let spec = six_points();
    let job = server.submit(&spec, &alice);
    let reference = local_sweep(dir.path(), &spec, "reference");
    let (status, lease) = post(
        &server,
        "/api/v1/leases",
        &alice,
        &json!({"worker": "w", "max_points": 4}),
    );
    assert_eq!(status, 200, "{lease}");
    let token = lease["token"].as_str().unwrap().to_owned();
    let outcome = |i: usize| {
        let r = rotorsweep_spec::output::point_result_from_json(&reference[i]).unwrap();
        (i as u64, PointOutcome::Computed(r, Duration::from_nanos(7)))
    };
    let outcomes: Vec<_> = (0..4).map(outcome).collect();
    let good = chunk_report(&outcomes);
    let complete = format!("/api/v1/leases/{token}/complete?job_id={job}");
    let before = progress(&server, &job, &alice);

    let mut nan = outcomes.clone();
    if let PointOutcome::Computed(r, _) = &mut nan[2].1 {
        r.poincare.y[0] = f64::NAN;
    }
    let mut short = outcomes.clone();
    if let PointOutcome::Computed(r, _) = &mut short[1].1 {
        for a in [
            &mut r.poincare.x,
            &mut r.poincare.xdot,
            &mut r.poincare.y,
            &mut r.poincare.ydot,
        ] {
            a.pop();
        }
    }
    let mut flipped = good.clone();
    flipped[12 + 8 * 4] = 7; // point 0's outcome code
    let bad: Vec<(&str, String, Vec<u8>)> = vec![
        (
            "missing point",
            complete.clone(),
            chunk_report(&outcomes[..3]),
        ),
        (
            "a point twice",
            complete.clone(),
            chunk_report(&[
                outcomes[0].clone(),
                outcomes[1].clone(),
                outcomes[2].clone(),
                outcomes[2].clone(),
            ]),
        ),
        (
            "a point of no lease",
            complete.clone(),
            chunk_report(&[
                outcomes[0].clone(),
                outcomes[1].clone(),
                outcomes[2].clone(),
                outcome(5),
            ]),
        ),
        ("NaN in an ok point", complete.clone(), chunk_report(&nan)),
        (
            "one Poincare row short",
            complete.clone(),
            chunk_report(&short),
        ),
        (
            "truncated",
            complete.clone(),
            good[..good.len() - 1].to_vec(),
        ),
        ("an unknown outcome code", complete.clone(), flipped),
        (
            "JSON sent as a chunk",
            complete.clone(),
            b"{\"job_id\": \"1\", \"points\": []}".to_vec(),
        ),
        (
            "another job",
            format!("/api/v1/leases/{token}/complete?job_id=999"),
            good.clone(),
        ),
        (
            "no job named",
            format!("/api/v1/leases/{token}/complete"),
            good.clone(),
        ),
    ];
    for (what, path, body) in bad {
        let (status, answer) = post_bytes(&server, &path, &alice, CHUNK_MEDIA_TYPE, body);
        assert_eq!(status, 400, "{what}: {answer}");
    }
    let (status, answer) = post_bytes(
        &server,
        &complete,
        &alice,
        "application/octet-stream",
        good.clone(),
    );
    assert_eq!(status, 415, "{answer}");
    let (status, answer) = post_bytes(
        &server,
        &complete,
        &alice,
        CHUNK_MEDIA_TYPE,
        // Past the bound (about 33 KB for this lease), and small enough to be sent whole before
        // the server answers without reading it.
        vec![0; 64 << 10],
    );
    assert_eq!(status, 400, "{answer}");
    assert_error(&answer, "report_too_large", None);
    assert_eq!(progress(&server, &job, &alice), before);
    let (_, page) = server.get(&format!("/api/v1/jobs/{job}/points"), &alice);
    assert_eq!(
        page["points"],
        json!([]),
        "nothing of a refused report is stored"
    );

    // The content type's parameters and case do not matter.
    let (status, answer) = post_bytes(
        &server,
        &complete,
        &alice,
        "Application/Vnd.Rotorsweep.Chunk; version=1",
        good,
    );
    assert_eq!(status, 200, "{answer}");
    assert_eq!(answer["stored"], 4);
    let (_, page) = server.get(&format!("/api/v1/jobs/{job}/points"), &alice);
    let stored = page["points"].as_array().unwrap();
    assert_eq!(stored.len(), 4);
    for p in stored {
        let i = p["index"].as_u64().unwrap() as usize;
        for field in [
            "poincare",
            "max_r",
            "rub_fraction",
            "regime",
            "status",
            "lle",
        ] {
            assert_eq!(p[field], reference[i][field], "point {i} {field}");
        }
    }
}
