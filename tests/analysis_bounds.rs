//! Bounded analyses and bounded text, against the real `rotorsweep serve` (issue 18, findings
//! 5 and 6): an analysis is planned by its cost model before any work (refused at once, or
//! given a cap on the attractors it may form), an abandoned one frees its compute permit at
//! once, an unchanged job's answer comes from the cache; over-long names and error texts are
//! 400s naming the field, and a job listing holds no spec unless asked.

mod common;

use std::time::{Duration, Instant};

use common::{assert_error, user_add, Server};
use reqwest::Method;
use serde_json::{json, Value};

/// A two-axis basin map over initial conditions of `side` x `side` points.
fn basin_map(side: u32, numerics: Value) -> Value {
    let stop = (side - 1) as f64 * 0.01;
    json!({"model": {"alpha": 0.5, "s": 2.0}, "numerics": numerics,
           "sweep": [{"param": "x0", "start": 0.0, "stop": stop, "step": 0.01},
                     {"param": "y0", "start": 0.0, "stop": stop, "step": 0.01}]})
}

/// GET `path` as (status, x-analysis-cache header, body).
fn analysis(s: &Server, path: &str, token: &str) -> (u16, Option<String>, Value) {
    let r = s.req(Method::GET, path, Some(token)).send().unwrap();
    let status = r.status().as_u16();
    let cache = r
        .headers()
        .get("x-analysis-cache")
        .map(|v| v.to_str().unwrap().to_owned());
    (status, cache, r.json().unwrap())
}

/// A job at the 250,000-point cap of the analyses: with a work limit that not even one
/// attractor fits in, /attractors is refused at once (no point is read); under the default
/// limits it is planned with its sets cut to the rows that fit (it holds every set) and
/// answered, within its bound; with too few bytes for even 16 rows a set it is refused again.
#[test]
fn an_analysis_at_the_point_cap_is_refused_before_work_or_answered_within_its_bound() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("cap.db");
    let token = user_add(&db, "alice", false);
    let id = {
        let s = Server::start_with(&db, 0, &["--max-analysis-work", "10000000000"]);
        let id = s.submit(&basin_map(500, json!({})), &token);
        assert_eq!(s.job(&id, &token)["progress"]["total"], 250_000);
        let t = Instant::now();
        let (status, _, body) = analysis(&s, &format!("/api/v1/jobs/{id}/attractors"), &token);
        let took = t.elapsed();
        assert_eq!(status, 409, "{body}");
        assert_error(&body, "analysis_too_expensive", None);
        let message = body["error"]["message"].as_str().unwrap();
        assert!(message.contains("250000 points"), "{message}");
        assert!(took < Duration::from_secs(2), "refused after {took:?}");
        id
    };
    // 150 MiB: 250,000 sets of even 16 rows (about 190 MB held) do not fit, refused before
    // work, the message naming the fewest rows.
    {
        let s = Server::start_with(&db, 0, &["--max-analysis-bytes", "157286400"]);
        let (status, _, body) = analysis(&s, &format!("/api/v1/jobs/{id}/attractors"), &token);
        assert_eq!(status, 409, "{body}");
        assert_error(&body, "analysis_too_expensive", None);
        let message = body["error"]["message"].as_str().unwrap();
        assert!(message.contains("sets of 16 rows"), "{message}");
    }
    // Under the default limits: the sets are cut to the rows that fit in the default
    // --max-analysis-bytes (25 of 64), planned, read, answered (nothing computed yet: every
    // point null).
    let s = Server::start(&db, 0);
    let t = Instant::now();
    let (status, cache, body) = analysis(&s, &format!("/api/v1/jobs/{id}/attractors"), &token);
    let took = t.elapsed();
    assert_eq!(status, 200, "{body}");
    assert_eq!(cache.as_deref(), Some("miss"));
    let points = body["points"].as_array().unwrap();
    assert_eq!(points.len(), 250_000);
    assert!(points.iter().all(Value::is_null));
    eprintln!("/attractors of 250,000 queued points: {took:?}");
    assert!(took < Duration::from_secs(30), "{took:?}");
}

/// A grouping given fewer attractors than its points form stops with 409
/// `too_many_attractors` (and the same job under a larger cap is answered).
#[test]
fn a_grouping_past_its_cap_of_attractors_is_a_409() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("groups.db");
    let token = user_add(&db, "alice", false);
    // Cycles at ten speeds: ten distinct orbits.
    let spec = json!({"model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 100, "discard": 20, "keep": 20},
        "sweep": [{"param": "s", "start": 0.3, "stop": 0.75, "step": 0.05}]});
    let id = {
        let s = Server::start_with(&db, 2, &["--max-attractors", "3"]);
        let id = s.submit(&spec, &token);
        s.wait_done(&id, &token, Duration::from_secs(120));
        let (status, _, body) = analysis(&s, &format!("/api/v1/jobs/{id}/attractors"), &token);
        assert_eq!(status, 409, "{body}");
        assert_error(&body, "too_many_attractors", None);
        assert!(
            body["error"]["message"]
                .as_str()
                .unwrap()
                .contains("more than 3"),
            "{body}"
        );
        id
    };
    let s = Server::start(&db, 0);
    let (status, _, body) = analysis(&s, &format!("/api/v1/jobs/{id}/attractors"), &token);
    assert_eq!(status, 200, "{body}");
    let found = body["attractors"].as_array().unwrap().len();
    assert!(found > 3, "{found} attractors: {body}");
}

/// Requests that give up in the middle of a long analysis (40,000 points of 64-row sets with
/// no cap to speak of: seconds of reading and grouping) stop it at the next point or the
/// grouping's next set: the compute permits are free at once, so that a patient request is
/// served promptly.
#[test]
fn an_abandoned_analysis_frees_its_permit_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("gone.db");
    let token = user_add(&db, "alice", false);
    let s = Server::start_with(
        &db,
        2,
        &[
            "--max-attractors",
            "100000",
            "--max-analysis-work",
            "1000000000000000000",
            "--max-analysis-bytes",
            "100000000000",
        ],
    );
    // Transients (no periods discarded) at 40,000 speeds: thousands of distinct sets.
    let long = s.submit(
        &json!({"numerics": {"steps_per_period": 32, "discard": 0, "keep": 64},
                "sweep": [{"param": "s", "start": 0.5, "stop": 4.4999, "step": 0.0001}]}),
        &token,
    );
    let short = s.submit(
        &json!({"numerics": {"steps_per_period": 32, "discard": 0, "keep": 64},
                "sweep": [{"param": "s", "values": [1.0, 1.1]}]}),
        &token,
    );
    s.wait_done(&long, &token, Duration::from_secs(300));
    s.wait_done(&short, &token, Duration::from_secs(60));
    // More impatient clients than permits (one a core).
    let impatient = reqwest::blocking::Client::builder()
        .timeout(Duration::from_millis(1500))
        .build()
        .unwrap();
    let url = format!("{}/api/v1/jobs/{long}/attractors", s.base);
    let clients: Vec<_> = (0..4)
        .map(|_| {
            let (client, url, token) = (impatient.clone(), url.clone(), token.clone());
            std::thread::spawn(move || client.get(url).bearer_auth(token).send().is_err())
        })
        .collect();
    for c in clients {
        assert!(c.join().unwrap(), "the long analysis answered within 1.5 s");
    }
    let t = Instant::now();
    let (status, _, body) = analysis(&s, &format!("/api/v1/jobs/{short}/attractors"), &token);
    let took = t.elapsed();
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["points"].as_array().unwrap().len(), 2);
    eprintln!("served {took:?} after four abandoned analyses");
    assert!(took < Duration::from_secs(5), "{took:?}");
}

/// The second request of an unchanged job is served from the cache (the header and /metrics
/// say so, the body is the same); a new result makes the next one a miss with the new point.
#[test]
fn an_unchanged_jobs_analysis_comes_from_the_cache_and_a_change_is_seen() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("cache.db");
    let token = user_add(&db, "alice", false);
    let s = Server::start(&db, 0);
    let spec = json!({"numerics": {"steps_per_period": 100, "discard": 10, "keep": 10},
        "sweep": [{"param": "s", "values": [0.5, 0.6, 0.7]}]});
    let id = s.submit(&spec, &token);
    let path = format!("/api/v1/jobs/{id}/boundaries");
    let (status, cache, first) = analysis(&s, &path, &token);
    assert_eq!((status, cache.as_deref()), (200, Some("miss")), "{first}");
    assert_eq!(first["points"], 0);
    let (status, cache, second) = analysis(&s, &path, &token);
    assert_eq!((status, cache.as_deref()), (200, Some("hit")));
    assert_eq!(second, first);
    assert_eq!(s.metric("rotorsweep_analysis_cache_hits_total"), 1.0);
    assert_eq!(s.metric("rotorsweep_analysis_cache_misses_total"), 1.0);
    // Another route of the same job is another answer.
    let (_, cache, _) = analysis(&s, &format!("/api/v1/jobs/{id}/attractors"), &token);
    assert_eq!(cache.as_deref(), Some("miss"));

    // A real worker computes the points: the job changed, so the answer is computed again.
    let mut workers = common::worker::spawn_quiet(&s, &token, 1, 3, 1, "w");
    s.wait_done(&id, &token, Duration::from_secs(120));
    for w in &mut workers {
        w.wait().unwrap();
    }
    let (status, cache, third) = analysis(&s, &path, &token);
    assert_eq!((status, cache.as_deref()), (200, Some("miss")), "{third}");
    assert_eq!(third["points"], 3);
    let (_, cache, fourth) = analysis(&s, &path, &token);
    assert_eq!(cache.as_deref(), Some("hit"));
    assert_eq!(fourth, third);
}

fn post(s: &Server, path: &str, token: &str, body: &Value) -> (u16, Value) {
    let r = s
        .req(Method::POST, path, Some(token))
        .json(body)
        .send()
        .unwrap();
    let status = r.status().as_u16();
    (status, r.json().unwrap_or(Value::Null))
}

/// Names and texts a user writes are bounded: a job's name (200 characters, no control
/// characters), a token's and a user's name (64), a worker's name (200), a remote worker's
/// error text for a point (2,000): past the bound, 400 naming the field and nothing stored.
#[test]
fn over_long_names_and_error_texts_are_400s_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("text.db");
    let admin = user_add(&db, "root", true);
    let token = user_add(&db, "alice", false);
    let s = Server::start(&db, 0);
    let one = |name: Value| json!({"name": name, "sweep": [{"param": "s", "values": [1.0]}]});

    let (status, body) = post(&s, "/api/v1/jobs", &token, &one(json!("n".repeat(201))));
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "out_of_range", Some("name"));
    let (status, body) = post(&s, "/api/v1/jobs", &token, &one(json!("two\nlines")));
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "out_of_range", Some("name"));
    // 900 KB, as in the issue: refused, not stored.
    let (status, body) = post(&s, "/api/v1/jobs", &token, &one(json!("x".repeat(900_000))));
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "out_of_range", Some("name"));
    let (_, list) = s.get("/api/v1/jobs", &token);
    assert_eq!(list["jobs"].as_array().unwrap().len(), 0, "nothing stored");
    let (status, body) = post(&s, "/api/v1/jobs", &token, &one(json!("é".repeat(200))));
    assert_eq!(status, 201, "200 characters (400 bytes) are a name: {body}");

    let (status, body) = post(
        &s,
        "/api/v1/tokens",
        &token,
        &json!({"name": "t".repeat(65)}),
    );
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "out_of_range", Some("name"));
    let (status, body) = post(
        &s,
        "/api/v1/users",
        &admin,
        &json!({"name": "u".repeat(65)}),
    );
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "out_of_range", Some("name"));

    // A worker's name, then a point's error text.
    let (status, body) = post(
        &s,
        "/api/v1/leases",
        &token,
        &json!({"worker": "w".repeat(201), "max_points": 1}),
    );
    assert_eq!(status, 400, "{body}");
    assert_eq!(body["error"]["field"], "worker", "{body}");
    let (status, lease) = post(
        &s,
        "/api/v1/leases",
        &token,
        &json!({"worker": "w".repeat(200), "max_points": 1}),
    );
    assert_eq!(status, 200, "{lease}");
    let job = lease["job_id"].as_str().unwrap().to_owned();
    let complete = format!(
        "/api/v1/leases/{}/complete",
        lease["token"].as_str().unwrap()
    );
    let report = |error: String| json!({"job_id": job, "points": [{"index": lease["indices"][0], "error": error}]});
    let (status, body) = post(&s, &complete, &token, &report("e".repeat(2001)));
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "report_mismatch", Some("points[0].error"));
    assert_eq!(
        s.job(&job, &token)["progress"]["failed"],
        0,
        "nothing stored"
    );
    let (status, body) = post(&s, &complete, &token, &report("e".repeat(2000)));
    assert_eq!(status, 200, "{body}");
}

/// A listing holds no spec unless asked (`spec=true`, then at most 20 a page), so that its
/// size follows the number of jobs: 40 jobs with the longest names and 1,000-value sweeps
/// list in a few tens of KB.
#[test]
fn a_job_listing_holds_no_spec_unless_asked_and_its_size_is_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("list.db");
    let token = user_add(&db, "alice", false);
    let s = Server::start_with(&db, 0, &["--max-running-jobs", "0"]);
    let values: Vec<f64> = (0..1000).map(|i| 0.5 + i as f64 * 1e-4).collect();
    for k in 0..40 {
        let name = format!("{k:03}{}", "n".repeat(197));
        s.submit(
            &json!({"name": name, "sweep": [{"param": "s", "values": values}]}),
            &token,
        );
    }
    let r = s
        .req(Method::GET, "/api/v1/jobs?limit=1000", Some(&token))
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 200);
    let text = r.text().unwrap();
    let list: Value = serde_json::from_str(&text).unwrap();
    let jobs = list["jobs"].as_array().unwrap();
    assert_eq!(jobs.len(), 40);
    for j in jobs {
        assert!(j.get("spec").is_none(), "{j}");
        assert_eq!(j["name"].as_str().unwrap().chars().count(), 200);
        for field in ["id", "owner", "state", "progress", "created_at"] {
            assert!(j.get(field).is_some(), "the dashboard reads {field}: {j}");
        }
    }
    eprintln!("listing of 40 jobs: {} bytes", text.len());
    assert!(text.len() < 40 * 1024, "{} bytes", text.len());

    let (status, with) = s.get("/api/v1/jobs?spec=true", &token);
    assert_eq!(status, 200);
    let jobs = with["jobs"].as_array().unwrap();
    assert_eq!(jobs.len(), 20, "spec=true pages at most 20");
    assert_eq!(with["next_offset"], 20);
    assert_eq!(
        jobs[0]["spec"]["sweep"][0]["values"]
            .as_array()
            .unwrap()
            .len(),
        1000
    );
    // A larger limit with specs is held to 20 a page (never refused: it is a valid limit).
    let (status, body) = s.get("/api/v1/jobs?spec=true&limit=21", &token);
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["jobs"].as_array().unwrap().len(), 20);
    assert_eq!(body["next_offset"], 20);
    let (status, body) = s.get("/api/v1/jobs?spec=yes", &token);
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "invalid_parameter", Some("spec"));
}
