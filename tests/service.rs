//! The service through the real binary: the newcomer curl session of docs/getting-started.md, and every class of
//! error a client can meet.

mod common;

use std::time::Duration;

use common::{assert_error, local_sweep, user_add, Server};
use reqwest::Method;
use serde_json::{json, Value};

/// docs/getting-started.md "A first job, with curl": submit, poll until done, page with offset/limit,
/// export CSV; the results are those of `rotorsweep sweep` on the same spec.
#[test]
fn readme_curl_session_submit_poll_page_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 2);

    // Health needs no token.
    let r = server.req(Method::GET, "/healthz", None).send().unwrap();
    assert_eq!(r.status().as_u16(), 200);

    let spec = json!({
        "name": "first look",
        "model": {"alpha": 0.5},
        "sweep": [{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.02}]
    });
    let r = server
        .req(Method::POST, "/api/v1/jobs", Some(&token))
        .header("content-type", "application/json")
        .body(spec.to_string())
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 201);
    let job: Value = r.json().unwrap();
    assert_eq!(job["state"], "queued");
    assert_eq!(job["name"], "first look");
    assert_eq!(job["owner"], "alice");
    assert_eq!(job["progress"]["total"], 51);
    let id = job["id"].as_str().unwrap().to_owned();

    let done = server.wait_done(&id, &token, Duration::from_secs(120));
    assert_eq!(done["progress"]["done"], 51, "{done}");
    assert_eq!(done["progress"]["queued"], 0);
    assert_eq!(done["progress"]["running"], 0);

    // Listing: the job, newest first, with the state filter.
    let (_, list) = server.get("/api/v1/jobs?state=done", &token);
    assert_eq!(list["jobs"][0]["id"], id.as_str());
    let (_, list) = server.get("/api/v1/jobs?state=running", &token);
    assert_eq!(list["jobs"].as_array().unwrap().len(), 0);

    // Pages of 20: 0..20 (next 20), 20..40 (next 40), 40..51 (next null).
    let (_, p1) = server.get(
        &format!("/api/v1/jobs/{id}/points?offset=0&limit=20"),
        &token,
    );
    assert_eq!(p1["points"].as_array().unwrap().len(), 20);
    assert_eq!(p1["next_offset"], 20);
    let (_, p2) = server.get(
        &format!("/api/v1/jobs/{id}/points?offset=20&limit=20"),
        &token,
    );
    assert_eq!(p2["points"][0]["index"], 20);
    assert_eq!(p2["next_offset"], 40);
    let (_, p3) = server.get(
        &format!("/api/v1/jobs/{id}/points?offset=40&limit=20"),
        &token,
    );
    assert_eq!(p3["points"].as_array().unwrap().len(), 11);
    assert_eq!(p3["next_offset"], Value::Null);

    let served = server.all_points(&id, &token, 20);
    let local = local_sweep(dir.path(), &spec, "first-look");
    assert_eq!(served.len(), local.len());
    for (s, l) in served.iter().zip(&local) {
        assert_eq!(s, l, "point {} differs from `rotorsweep sweep`", l["index"]);
    }

    let r = server
        .req(
            Method::GET,
            &format!("/api/v1/jobs/{id}/points.csv"),
            Some(&token),
        )
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 200);
    let csv = r.text().unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 52, "header + 51 rows");
    assert!(lines[0].starts_with("index,"), "{}", lines[0]);
    for (i, line) in lines[1..].iter().enumerate() {
        assert!(line.starts_with(&format!("{i},")), "{line}");
    }

    // Per-point detail recomputed on demand.
    let (status, tr) = server.get(
        &format!("/api/v1/jobs/{id}/points/5/trajectory?stride=10"),
        &token,
    );
    assert_eq!(status, 200, "{tr}");
    assert_eq!(tr["x"].as_array().unwrap().len(), 100 * 500 / 10);
    let (status, sp) = server.get(
        &format!("/api/v1/jobs/{id}/points/5/spectrum?max_order=3"),
        &token,
    );
    assert_eq!(status, 200, "{sp}");
    assert!(!sp["peaks"].as_array().unwrap().is_empty());

    // Metrics count what the workers did.
    let metrics = server
        .req(Method::GET, "/metrics", None)
        .send()
        .unwrap()
        .text()
        .unwrap();
    assert!(
        metrics.contains("\nrotorsweep_points_done 51\n"),
        "{metrics}"
    );
    assert!(
        metrics.contains("\nrotorsweep_point_compute_count 51\n"),
        "{metrics}"
    );
}

/// Every error class of docs/api.md, each with the error shape.
#[test]
fn every_error_class_has_its_status_and_the_error_shape() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("errors.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    let server = Server::start_with(&db, 1, &["--max-points", "1000"]);
    let post = |body: &str| {
        let r = server
            .req(Method::POST, "/api/v1/jobs", Some(&alice))
            .header("content-type", "application/json")
            .body(body.to_owned())
            .send()
            .unwrap();
        (r.status().as_u16(), r.json::<Value>().unwrap())
    };

    // Malformed JSON, unknown field, out of range (with the field), too many points.
    let (status, body) = post(r#"{"sweep": [{"param": "s", "values": [1.0]}"#);
    assert_eq!(status, 400);
    assert_error(&body, "invalid_json", None);
    let (status, body) = post(r#"{"sweep": [{"param": "s", "values": [1.0], "colour": 1}]}"#);
    assert_eq!(status, 400);
    assert_error(&body, "invalid_json", Some("sweep[0].colour"));
    let (status, body) =
        post(r#"{"model": {"alpha": 0}, "sweep": [{"param": "s", "values": [1.0]}]}"#);
    assert_eq!(status, 400);
    assert_error(&body, "out_of_range", Some("model.alpha"));
    let (status, body) =
        post(r#"{"sweep": [{"param": "s", "start": 0.1, "stop": 4.5, "step": 0.001}]}"#);
    assert_eq!(status, 400);
    assert_error(&body, "too_many_points", None);
    // Not JSON at all (content type).
    let r = server
        .req(Method::POST, "/api/v1/jobs", Some(&alice))
        .header("content-type", "text/plain")
        .body("hello")
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 415);
    assert_error(&r.json().unwrap(), "unsupported_media_type", None);

    // Missing or wrong token.
    let r = server
        .req(Method::GET, "/api/v1/jobs", None)
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 401);
    assert_error(&r.json().unwrap(), "unauthorized", None);
    let (status, body) = server.get("/api/v1/jobs", "rs_not-a-token");
    assert_eq!(status, 401);
    assert_error(&body, "unauthorized", None);

    // Unknown job ids, numeric or not.
    for id in ["424242", "abc", "1.0", "0x1"] {
        let (status, body) = server.get(&format!("/api/v1/jobs/{id}"), &alice);
        assert_eq!(status, 404, "{id}: {body}");
        assert_error(&body, "not_found", None);
    }

    // A small job to change: bob may read it but not cancel it (403); once done, resume is 409.
    let spec = json!({
        "numerics": {"steps_per_period": 64, "discard": 5, "keep": 10},
        "sweep": [{"param": "s", "values": [0.8, 1.2]}]
    });
    let id = server.submit(&spec, &alice);
    let (status, _) = server.get(&format!("/api/v1/jobs/{id}"), &bob);
    assert_eq!(status, 200);
    let (status, body) = server.call(Method::POST, &format!("/api/v1/jobs/{id}/cancel"), &bob);
    assert_eq!(status, 403, "{body}");
    assert_error(&body, "forbidden", None);
    server.wait_done(&id, &alice, Duration::from_secs(60));
    let (status, body) = server.call(Method::POST, &format!("/api/v1/jobs/{id}/resume"), &alice);
    assert_eq!(status, 409, "{body}");
    assert_error(&body, "conflict", None);

    // Bad paging parameters name the parameter.
    let (status, body) = server.get(&format!("/api/v1/jobs/{id}/points?limit=0"), &alice);
    assert_eq!(status, 400);
    assert_error(&body, "out_of_range", Some("limit"));
    let (status, body) = server.get(&format!("/api/v1/jobs/{id}/points?limit=5000"), &alice);
    assert_eq!(status, 400);
    assert_error(&body, "out_of_range", Some("limit"));
}
