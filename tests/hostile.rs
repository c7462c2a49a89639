//! Hostile input against the real `rotorsweep serve` with its real in-process workers: every
//! request that would crash, hog or stall the server is refused with a 4xx or served within its
//! bound. After each case the server still has the same pid, /healthz answers at once, its peak
//! RSS (VmHWM) stays under [`PEAK_RSS_BOUND_KB`], and at the end SIGTERM, sent while on-demand
//! computations run, ends it within its grace period.

mod common;

use std::time::{Duration, Instant};

use common::{assert_error, user_add, Server};
use reqwest::Method;
use serde_json::{json, Value};

/// The stated bound on the server's peak resident memory over the whole suite.
const PEAK_RSS_BOUND_KB: u64 = 500 * 1024;
/// The `--shutdown-grace` of the server under test, seconds.
const GRACE_SECONDS: u64 = 4;

fn status_kb(pid: u32, key: &str) -> u64 {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with(key))
        .unwrap_or_else(|| panic!("no {key} in /proc/{pid}/status"));
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// Still alive, same process, /healthz at once (the best of ten tries, so that a noisy shared
/// machine's scheduling hiccup does not count), peak RSS under the bound.
fn assert_healthy(s: &mut Server, pid: u32, case: &str) {
    assert!(
        s.child.try_wait().unwrap().is_none(),
        "{case}: the server died; log:\n{}",
        s.log_text()
    );
    assert_eq!(s.child.id(), pid, "{case}");
    // A client of its own without a connection pool: a keep-alive connection that an earlier
    // case's refusal closed (a 413 answered before the body was read) would be reset on reuse,
    // which says nothing about the server's health.
    let probe = reqwest::blocking::Client::builder()
        .pool_max_idle_per_host(0)
        .timeout(Duration::from_secs(10))
        .build()
        .unwrap();
    let url = format!("{}/healthz", s.base);
    let best = (0..10)
        .map(|_| {
            let t = Instant::now();
            let r = probe.get(&url).send().unwrap();
            assert_eq!(r.status().as_u16(), 200, "{case}");
            t.elapsed()
        })
        .min()
        .unwrap();
    assert!(
        best < Duration::from_millis(100),
        "{case}: /healthz took {best:?}"
    );
    let hwm = status_kb(pid, "VmHWM:");
    eprintln!("{case}: healthz {best:?}, VmHWM {} MB", hwm / 1024);
    assert!(hwm < PEAK_RSS_BOUND_KB, "{case}: VmHWM {hwm} kB");
}

fn post_json(s: &Server, token: &str, body: String) -> (u16, Value) {
    let r = s
        .req(Method::POST, "/api/v1/jobs", Some(token))
        .header("Content-Type", "application/json")
        .body(body)
        .send()
        .unwrap();
    let status = r.status().as_u16();
    let text = r.text().unwrap();
    (
        status,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

fn one_point(numerics: Value, outputs: Value) -> Value {
    json!({"numerics": numerics, "outputs": outputs,
           "sweep": [{"param": "s", "values": [1.0]}]})
}

#[test]
fn hostile_requests_are_refused_or_bounded_and_the_server_survives() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("hostile.db");
    let token = user_add(&db, "mallory", false);
    let grace = GRACE_SECONDS.to_string();
    // A lower on-demand work limit than the default, so that the point too costly to recompute
    // is cheap for the workers (it is computed once like any other).
    let mut s = Server::start_with(
        &db,
        2,
        &["--shutdown-grace", &grace, "--max-detail-work", "300000000"],
    );
    let pid = s.child.id();

    // The issue's spec: GL with a petabyte of memory, tiny numerics, one point. It used to abort
    // the process on an 8 PB allocation; a memory longer than the run costs what the run holds,
    // so it is accepted and computed like full memory.
    for memory in [1_000_000_000_000_000u64, u64::MAX] {
        let spec = one_point(
            json!({"operator": "gl", "memory": memory, "steps_per_period": 8,
                   "discard": 1, "keep": 1}),
            json!({}),
        );
        let id = s.submit(&spec, &token);
        let job = s.wait_done(&id, &token, Duration::from_secs(120));
        assert_eq!(job["progress"]["done"], 1, "memory {memory}: {job}");
        assert_healthy(&mut s, pid, &format!("GL memory {memory}"));
    }

    // Specs whose modelled cost exceeds a limit: 400 naming the field and the limit.
    let refused = [
        // Huge operator memory actually used: a GL history of 10 million steps.
        (
            one_point(
                json!({"operator": "gl", "memory": 1_000_000_000_000_000u64,
                       "steps_per_period": 100_000, "discard": 0, "keep": 100}),
                json!({}),
            ),
            "numerics.memory",
        ),
        // Huge keep: 2^32 - 1 periods.
        (
            one_point(
                json!({"steps_per_period": 8, "keep": 4_294_967_295u64}),
                json!({}),
            ),
            "numerics",
        ),
        // Huge keep within the step limit: its stored result is past the limit.
        (
            one_point(
                json!({"steps_per_period": 8, "discard": 0, "keep": 1_000_000}),
                json!({}),
            ),
            "numerics.keep",
        ),
        // Huge discard.
        (
            one_point(json!({"discard": 4_294_967_295u64}), json!({})),
            "numerics",
        ),
        // Huge steps per period.
        (
            one_point(json!({"steps_per_period": 4_294_967_295u64}), json!({})),
            "numerics",
        ),
        // The Lyapunov pass doubles a point that alone fits.
        (
            one_point(
                json!({"operator": "gl", "memory": 5000, "steps_per_period": 1000,
                       "discard": 0, "keep": 3000}),
                json!({"lyapunov": true}),
            ),
            "outputs.lyapunov",
        ),
        // Huge CFE order.
        (
            one_point(json!({"order": 4_294_967_295u64}), json!({})),
            "numerics.order",
        ),
    ];
    for (spec, field) in &refused {
        let (status, body) = post_json(&s, &token, spec.to_string());
        assert_eq!(status, 400, "{spec}: {body}");
        assert_error(&body, "out_of_range", Some(field));
        let message = body["error"]["message"].as_str().unwrap();
        assert!(
            message.contains("at most") || message.contains("limit") || message.contains("in 1..="),
            "names the limit: {message}"
        );
    }
    assert_healthy(&mut s, pid, "costly specs");

    // A huge job body (past the 1 MiB limit): 413 with the error shape.
    let huge: String = format!(
        r#"{{"sweep": [{{"param": "s", "values": [{}1.0]}}]}}"#,
        "1.0, ".repeat(400_000)
    );
    let (status, body) = post_json(&s, &token, huge);
    assert_eq!(status, 413, "{body}");
    assert_healthy(&mut s, pid, "huge body");

    // Many concurrent large bodies just under the limit, each invalid at its end (so that
    // nothing is queued): each is parsed into the typed spec and refused, memory stays flat.
    let large = format!(
        r#"{{"sweep": [{{"param": "s", "values": [{}-1.0]}}]}}"#,
        "1.0, ".repeat(200_000)
    );
    assert!(large.len() < 1024 * 1024);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..24)
            .map(|_| scope.spawn(|| post_json(&s, &token, large.clone())))
            .collect();
        for h in handles {
            let (status, body) = h.join().unwrap();
            assert_eq!(status, 400, "{body}");
            assert_error(&body, "out_of_range", Some("sweep[0].values[200000]"));
        }
    });
    assert_healthy(&mut s, pid, "concurrent large bodies");

    // On-demand detail past its bounds: a spectrum whose FFT would take gigabytes, a trajectory
    // of millions of rows, a point too costly to recompute.
    let wide = s.submit(
        &one_point(
            json!({"steps_per_period": 100_000, "discard": 0, "keep": 20}),
            json!({}),
        ),
        &token,
    );
    for (path, code, field) in [
        ("spectrum", "out_of_range", "stride"),
        ("trajectory", "out_of_range", "stride"),
        ("spectrum?stride=10", "too_expensive", "numerics"),
    ] {
        let (status, body) = s.get(&format!("/api/v1/jobs/{wide}/points/0/{path}"), &token);
        assert_eq!(status, 400, "{path}: {body}");
        assert_error(&body, code, Some(field));
    }
    // 2,000,000 steps of about 250 units: past the server's 3e8.
    let costly = s.submit(
        &one_point(
            json!({"steps_per_period": 500, "discard": 0, "keep": 4000}),
            json!({}),
        ),
        &token,
    );
    let (status, body) = s.get(
        &format!("/api/v1/jobs/{costly}/points/0/trajectory?stride=1000"),
        &token,
    );
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "too_expensive", Some("numerics"));
    assert_healthy(&mut s, pid, "costly detail");

    // Clients that disconnect in the middle of an on-demand computation (500,000 steps, a few
    // tenths of a second): the computations finish within their bound and free their permits,
    // so that a patient client is served afterwards.
    let slow = s.submit(
        &one_point(
            json!({"steps_per_period": 500, "discard": 0, "keep": 1000}),
            json!({}),
        ),
        &token,
    );
    let detail = format!("/api/v1/jobs/{slow}/points/0/trajectory?stride=100");
    let impatient = reqwest::blocking::Client::builder()
        .timeout(Duration::from_millis(50))
        .build()
        .unwrap();
    for _ in 0..8 {
        let r = impatient
            .get(format!("{}{detail}", s.base))
            .bearer_auth(&token)
            .send();
        assert!(r.is_err() || r.unwrap().status().is_success());
    }
    assert_healthy(&mut s, pid, "disconnecting clients");
    let (status, body) = s.get(&detail, &token);
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["t"].as_array().unwrap().len(), 5_000);
    assert_healthy(&mut s, pid, "after the disconnects");

    // SIGTERM while on-demand computations run (four of a second or so, two at a time): the
    // server exits within its grace period.
    let busy = s.submit(
        &one_point(
            json!({"steps_per_period": 500, "discard": 0, "keep": 1500}),
            json!({}),
        ),
        &token,
    );
    let base = s.base.clone();
    let runners: Vec<_> = (0..4)
        .map(|_| {
            let url = format!("{base}/api/v1/jobs/{busy}/points/0/spectrum?stride=10");
            let token = token.clone();
            std::thread::spawn(move || {
                let _ = reqwest::blocking::Client::new()
                    .get(url)
                    .bearer_auth(token)
                    .send();
            })
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    assert_healthy(&mut s, pid, "before SIGTERM");
    let status = s.terminate(Duration::from_secs(GRACE_SECONDS + 10));
    assert!(status.success(), "{status:?}; log:\n{}", s.log_text());
    for r in runners {
        r.join().unwrap();
    }
    let log = s.log_text();
    assert!(!log.contains("token="), "a token reached the log");
}

#[test]
fn the_request_log_never_holds_the_query_string() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("log.db");
    let token = user_add(&db, "alice", false);
    // Debug level: the response of every request is logged inside its span, so a span that
    // held the query would show it. (The child inherits the variable; any other test's server
    // only logs more.)
    std::env::set_var("RUST_LOG", "debug");
    let mut s = Server::start_with(&db, 0, &[]);
    // An old dashboard link signs in with ?token=; a request span with the query would log it.
    let secret = "s3cret-token-value";
    let _ = s
        .req(Method::GET, &format!("/?token={secret}"), None)
        .send()
        .unwrap();
    let _ = s.get(&format!("/api/v1/jobs?token={secret}&limit=1"), &token);
    let status = s.terminate(Duration::from_secs(30));
    assert!(status.success());
    let log = s.log_text();
    assert!(!log.contains(secret), "the query reached the log:\n{log}");
    assert!(!log.contains(&token), "the bearer token reached the log");
}

#[test]
fn serve_speaks_tls_with_the_given_certificate() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tls.db");
    let token = user_add(&db, "alice", false);
    // A self-signed certificate for 127.0.0.1, made here.
    let key = rcgen::KeyPair::generate().unwrap();
    let params = rcgen::CertificateParams::new(vec!["127.0.0.1".to_owned()]).unwrap();
    let cert = params.self_signed(&key).unwrap();
    let cert_path = dir.path().join("cert.pem");
    let key_path = dir.path().join("key.pem");
    std::fs::write(&cert_path, cert.pem()).unwrap();
    std::fs::write(&key_path, key.serialize_pem()).unwrap();

    let mut s = Server::start_with(
        &db,
        0,
        &[
            "--tls-cert",
            cert_path.to_str().unwrap(),
            "--tls-key",
            key_path.to_str().unwrap(),
        ],
    );
    assert!(s.base.starts_with("https://127.0.0.1:"), "{}", s.base);
    let trusted = reqwest::blocking::Client::builder()
        .use_rustls_tls()
        .add_root_certificate(reqwest::Certificate::from_pem(cert.pem().as_bytes()).unwrap())
        .build()
        .unwrap();
    let r = trusted
        .get(format!("{}/api/v1/jobs", s.base))
        .bearer_auth(&token)
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 200);
    // A client that does not trust the certificate refuses the connection, and plain HTTP on
    // the TLS port gets no answer.
    let untrusting = reqwest::blocking::Client::builder()
        .use_rustls_tls()
        .build()
        .unwrap();
    assert!(untrusting
        .get(format!("{}/healthz", s.base))
        .send()
        .is_err());
    let plain = s.base.replacen("https://", "http://", 1);
    let answer = reqwest::blocking::Client::builder()
        .timeout(Duration::from_secs(5))
        .build()
        .unwrap()
        .get(format!("{plain}/healthz"))
        .send();
    assert!(answer.is_err() || !answer.unwrap().status().is_success());
    let status = s.terminate(Duration::from_secs(30));
    assert!(status.success());
}
