//! The shared result cache through the real binary and its in-process workers: the same spec
//! submitted by two users is computed once (counted by the workers' own counter in /metrics and
//! by each point's `source`), both jobs return bitwise the same results, a change of a model
//! parameter, a numerics field or outputs.lyapunov misses, and deleting the job that computed
//! the results leaves the copies whole.

mod common;

use std::time::Duration;

use common::{user_add, Server};
use reqwest::Method;
use serde_json::{json, Value};

const POINTS: usize = 6;

fn spec() -> Value {
    let values: Vec<f64> = (0..POINTS).map(|i| 0.8 + 0.1 * i as f64).collect();
    json!({
        "model": {"alpha": 0.5, "beta": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 4, "keep": 8},
        "outputs": {"lyapunov": false},
        "sweep": [{"param": "s", "values": values}]
    })
}

/// POST /api/v1/jobs; the created job (201 asserted).
fn post(server: &Server, spec: &Value, token: &str) -> Value {
    let r = server
        .req(Method::POST, "/api/v1/jobs", Some(token))
        .json(spec)
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 201);
    r.json().unwrap()
}

/// The points without their `source` (the rest must be equal, bitwise: serde_json writes and
/// reads an f64 exactly).
fn results(points: &[Value]) -> Vec<Value> {
    points
        .iter()
        .map(|p| {
            let mut p = p.clone();
            p.as_object_mut().unwrap().remove("source");
            p
        })
        .collect()
}

#[test]
fn the_same_spec_is_computed_once_for_two_users_and_any_change_misses() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("cache.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    let server = Server::start(&db, 2);
    let timeout = Duration::from_secs(120);

    let a = post(&server, &spec(), &alice);
    assert_eq!(a["progress"]["cached"], 0, "{a}");
    let a_id = a["id"].as_str().unwrap().to_owned();
    server.wait_done(&a_id, &alice, timeout);
    let a_points = server.all_points(&a_id, &alice, 100);
    assert_eq!(a_points.len(), POINTS);
    for p in &a_points {
        assert_eq!(p["source"], json!({"kind": "computed"}), "{p}");
    }
    let computed = server.metric("rotorsweep_point_compute_count");
    assert_eq!(computed, POINTS as f64);
    assert_eq!(
        server.metric("rotorsweep_cache_misses_total"),
        POINTS as f64
    );
    assert_eq!(server.metric("rotorsweep_cache_hits_total"), 0.0);

    // Bob's job is done at creation, every point copied from Alice's.
    let b = post(&server, &spec(), &bob);
    assert_eq!(b["state"], "done", "{b}");
    assert_eq!(b["progress"]["cached"], POINTS, "{b}");
    assert_eq!(b["progress"]["done"], POINTS, "{b}");
    assert_eq!(b["progress"]["queued"], 0, "{b}");
    let b_id = b["id"].as_str().unwrap().to_owned();
    let b_points = server.all_points(&b_id, &bob, 100);
    assert_eq!(results(&b_points), results(&a_points));
    for (i, p) in b_points.iter().enumerate() {
        assert_eq!(
            p["source"],
            json!({"kind": "cached", "job": a_id, "index": i}),
            "{p}"
        );
    }
    assert_eq!(server.metric("rotorsweep_cache_hits_total"), POINTS as f64);
    assert_eq!(server.metric("rotorsweep_point_compute_count"), computed);

    // A change of a model parameter, a numerics field or the outputs misses every point.
    let mut changed = Vec::new();
    let mut model = spec();
    model["model"]["beta"] = json!(0.6);
    changed.push(model);
    let mut numerics = spec();
    numerics["numerics"]["discard"] = json!(5);
    changed.push(numerics);
    let mut outputs = spec();
    outputs["outputs"]["lyapunov"] = json!(true);
    changed.push(outputs);
    for (n, s) in changed.iter().enumerate() {
        let job = post(&server, s, &bob);
        assert_eq!(job["progress"]["cached"], 0, "{job}");
        assert_eq!(job["progress"]["queued"], POINTS, "{job}");
        let id = job["id"].as_str().unwrap();
        server.wait_done(id, &bob, timeout);
        for p in server.all_points(id, &bob, 100) {
            assert_eq!(p["source"], json!({"kind": "computed"}), "{p}");
        }
        assert_eq!(
            server.metric("rotorsweep_point_compute_count"),
            computed + ((n + 1) * POINTS) as f64
        );
    }
    assert_eq!(server.metric("rotorsweep_cache_hits_total"), POINTS as f64);
    assert_eq!(
        server.metric("rotorsweep_cache_misses_total"),
        (4 * POINTS) as f64
    );

    // Deleting the origin leaves Bob's copy whole.
    let (status, body) = server.call(Method::DELETE, &format!("/api/v1/jobs/{a_id}"), &alice);
    assert!((200..300).contains(&status), "{status} {body}");
    assert_eq!(server.get(&format!("/api/v1/jobs/{a_id}"), &alice).0, 404);
    let after = server.all_points(&b_id, &bob, 100);
    assert_eq!(after, b_points);
    let b_again = server.job(&b_id, &bob);
    assert_eq!(b_again["state"], "done", "{b_again}");
    assert_eq!(b_again["progress"]["done"], POINTS, "{b_again}");
}

/// A job larger than a slice of point rows (the first written at creation, the rest by the
/// server's expander after it, crate::expand of the store) resubmitted to a server with no
/// worker at all: the creation answers with the first slice's points cached, and the expander
/// serves the rest from the cache until the job is done, bitwise the results of the first.
#[test]
fn a_large_resubmitted_job_is_served_from_the_cache_slice_by_slice_with_no_worker() {
    let points = rotorsweep_store::EXPAND_SLICE as usize + 3_000;
    let spec = json!({
        "numerics": {"steps_per_period": 16, "discard": 1, "keep": 2},
        "sweep": [{"param": "s", "start": 0.5, "step": 0.0001,
                   "stop": 0.5 + 0.0001 * (points as f64 - 1.0) + 0.00001}]
    });
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("large.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    let timeout = Duration::from_secs(600);

    let mut computing = Server::start(&db, 2);
    let a = post(&computing, &spec, &alice);
    assert_eq!(a["progress"]["queued"], points, "{a}");
    let a_id = a["id"].as_str().unwrap().to_owned();
    computing.wait_done(&a_id, &alice, timeout);
    let a_points = computing.all_points(&a_id, &alice, 1000);
    assert_eq!(a_points.len(), points);
    assert!(computing.terminate(Duration::from_secs(60)).success());

    let server = Server::start(&db, 0);
    let b = post(&server, &spec, &bob);
    assert_eq!(
        b["progress"]["cached"],
        rotorsweep_store::EXPAND_SLICE,
        "{b}"
    );
    let b_id = b["id"].as_str().unwrap().to_owned();
    let done = server.wait_done(&b_id, &bob, timeout);
    assert_eq!(done["progress"]["cached"], points, "{done}");
    let b_points = server.all_points(&b_id, &bob, 1000);
    assert_eq!(results(&b_points), results(&a_points));
    assert_eq!(server.metric("rotorsweep_cache_hits_total"), points as f64);
    assert_eq!(server.metric("rotorsweep_point_compute_count"), 0.0);
}
