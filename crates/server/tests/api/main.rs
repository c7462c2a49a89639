//! The HTTP API over a real SQLite file, served on 127.0.0.1:0 and called with real HTTP. Points
//! are computed by a plain lease/compute/complete loop over the store (the worker crate's job
//! in the binary), so that these tests need nothing but this crate's router.

#[path = "../support/mod.rs"]
mod support;

use std::time::{Duration, Instant};

use reqwest::{Client, Method, StatusCode};
use rotorsweep_kernel::compute_point;
use rotorsweep_server::{router, AppState};
use rotorsweep_store::{PointOutcome, Store};
use serde_json::{json, Value};

/// A served router with two users and an admin.
struct Service {
    base: String,
    store: Store,
    http: Client,
    alice: String,
    bob: String,
    admin: String,
    _dir: tempfile::TempDir,
}

/// A cheap spec: `n` points along s, numerics small enough that a point takes a millisecond.
fn cheap_spec(n: usize) -> Value {
    let values: Vec<f64> = (0..n).map(|i| 0.5 + 0.1 * i as f64).collect();
    json!({
        "name": "cheap",
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 5, "keep": 10},
        "sweep": [{"param": "s", "values": values}]
    })
}

impl Service {
    async fn start_with_limit(max_points: usize) -> Service {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("api.db")).await.unwrap();
        let (_, alice) = store.add_user("alice", false).await.unwrap();
        let (_, bob) = store.add_user("bob", false).await.unwrap();
        let (_, admin) = store.add_user("root", true).await.unwrap();
        let app = router(AppState::new(store.clone(), max_points));
        let base = support::serve(app).await;
        Service {
            base,
            store,
            http: Client::new(),
            alice,
            bob,
            admin,
            _dir: dir,
        }
    }

    async fn start() -> Service {
        Service::start_with_limit(1000).await
    }

    fn req(&self, method: Method, path: &str, token: Option<&str>) -> reqwest::RequestBuilder {
        let r = self.http.request(method, format!("{}{path}", self.base));
        match token {
            Some(t) => r.bearer_auth(t),
            None => r,
        }
    }

    async fn call(&self, method: Method, path: &str, token: &str) -> (StatusCode, Value) {
        let r = self.req(method, path, Some(token)).send().await.unwrap();
        let status = r.status();
        let text = r.text().await.unwrap();
        (
            status,
            serde_json::from_str(&text).unwrap_or(Value::String(text)),
        )
    }

    async fn get(&self, path: &str, token: &str) -> (StatusCode, Value) {
        self.call(Method::GET, path, token).await
    }

    async fn submit(&self, spec: &Value, token: &str) -> (StatusCode, Value) {
        let r = self
            .req(Method::POST, "/api/v1/jobs", Some(token))
            .json(spec)
            .send()
            .await
            .unwrap();
        let status = r.status();
        (status, r.json().await.unwrap())
    }

    async fn submit_ok(&self, spec: &Value, token: &str) -> String {
        let (status, job) = self.submit(spec, token).await;
        assert_eq!(status, StatusCode::CREATED, "{job}");
        job["id"].as_str().unwrap().to_owned()
    }

    /// Computes every queued point of every runnable job, as a worker would.
    async fn compute_all(&self) {
        while let Some(lease) = self.store.lease("test-worker", 8, 60).await.unwrap() {
            let outcomes: Vec<_> = lease
                .indices
                .iter()
                .map(|&i| {
                    let t = Instant::now();
                    let r = compute_point(&lease.spec.point(i as usize));
                    (i, PointOutcome::Computed(r, t.elapsed()))
                })
                .collect();
            self.store.complete(&lease, &outcomes).await.unwrap();
        }
    }
}

/// Asserts the error shape with `code` (and `field`, if given).
fn assert_error(body: &Value, code: &str, field: Option<&str>) {
    let e = &body["error"];
    assert_eq!(e["code"], code, "{body}");
    assert!(
        e["message"].as_str().is_some_and(|m| !m.is_empty()),
        "{body}"
    );
    assert!(e.as_object().unwrap().contains_key("field"), "{body}");
    if let Some(f) = field {
        assert_eq!(e["field"], f, "{body}");
    }
}

/// A served point object without its `computed_by` (who computed it is not part of the
/// result `rotorsweep_spec::output` writes).
fn without_provenance(p: &Value) -> Value {
    let mut p = p.clone();
    if let Some(map) = p.as_object_mut() {
        map.remove("computed_by");
    }
    p
}

mod converge;
mod leases;
mod points;

#[tokio::test]
async fn health_and_metrics_are_public_and_api_calls_need_a_valid_token() {
    let s = Service::start().await;
    let r = s.req(Method::GET, "/healthz", None).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let r = s.req(Method::GET, "/metrics", None).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let text = r.text().await.unwrap();
    for name in [
        "rotorsweep_queue_depth",
        "rotorsweep_points_done",
        "rotorsweep_points_failed",
        "rotorsweep_points_running",
        "rotorsweep_point_compute_seconds_total",
        "rotorsweep_point_compute_count",
    ] {
        assert!(
            text.contains(&format!("\n{name} ")),
            "{name} missing:\n{text}"
        );
    }
    let r = s.req(Method::GET, "/", None).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    // The page loads the dashboard's modules (tests/dashboard.rs checks them further).
    assert!(r.text().await.unwrap().contains("/assets/app.js"));

    for token in [None, Some("wrong"), Some("")] {
        let r = s
            .req(Method::GET, "/api/v1/jobs", token)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::UNAUTHORIZED, "{token:?}");
        assert_eq!(r.headers()["www-authenticate"], "Bearer");
        assert_error(&r.json().await.unwrap(), "unauthorized", None);
    }
    // Authentication comes before everything else, even a body that would be a 400.
    let r = s
        .req(Method::POST, "/api/v1/jobs", Some("wrong"))
        .body("{")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    let (status, _) = s.get("/api/v1/jobs", &s.alice).await;
    assert_eq!(status, StatusCode::OK);
}

#[tokio::test]
async fn invalid_specs_are_400_with_the_field_at_fault() {
    let s = Service::start_with_limit(50).await;
    let post = |body: &'static str, content_type: &'static str| {
        s.req(Method::POST, "/api/v1/jobs", Some(&s.alice))
            .header("content-type", content_type)
            .body(body)
            .send()
    };
    let r = post("{\"sweep\": [", "application/json").await.unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    assert_error(&r.json().await.unwrap(), "invalid_json", None);

    let r = post(
        r#"{"sweep": [{"param": "s", "values": [1]}], "colour": "red"}"#,
        "application/json",
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    assert_error(&r.json().await.unwrap(), "invalid_json", Some("colour"));

    let r = post(
        r#"{"model": {"alpha": 2.5}, "sweep": [{"param": "s", "values": [1]}]}"#,
        "application/json",
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    assert_error(
        &r.json().await.unwrap(),
        "out_of_range",
        Some("model.alpha"),
    );

    let r = post(
        r#"{"sweep": [{"param": "s", "start": 0.1, "stop": 4.5, "step": 0.003}]}"#,
        "application/json",
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    assert_error(&r.json().await.unwrap(), "too_many_points", None);

    let r = post(
        r#"{"sweep": [{"param": "s", "values": [1]}]}"#,
        "text/plain",
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE);
    assert_error(&r.json().await.unwrap(), "unsupported_media_type", None);

    // Past the body limit, with a Content-Length and without one (chunked).
    let big = format!(
        r#"{{"name": "{}", "sweep": [{{"param": "s", "values": [1]}}]}}"#,
        "x".repeat(rotorsweep_server::BODY_LIMIT)
    );
    let r = s
        .req(Method::POST, "/api/v1/jobs", Some(&s.alice))
        .header("content-type", "application/json")
        .body(big.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::PAYLOAD_TOO_LARGE);
    assert_error(&r.json().await.unwrap(), "payload_too_large", None);
    let chunks = futures_util::stream::iter(
        big.into_bytes()
            .chunks(64 * 1024)
            .map(|c| Ok::<_, std::io::Error>(c.to_vec()))
            .collect::<Vec<_>>(),
    );
    let r = s
        .req(Method::POST, "/api/v1/jobs", Some(&s.alice))
        .header("content-type", "application/json")
        .body(reqwest::Body::wrap_stream(chunks))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::PAYLOAD_TOO_LARGE);
    assert_error(&r.json().await.unwrap(), "payload_too_large", None);

    // Nothing was stored.
    let (_, list) = s.get("/api/v1/jobs", &s.alice).await;
    assert_eq!(list["jobs"].as_array().unwrap().len(), 0);
}

#[tokio::test]
async fn unknown_jobs_points_and_routes_are_404_whatever_their_form() {
    let s = Service::start().await;
    let id = s.submit_ok(&cheap_spec(3), &s.alice).await;
    for path in [
        "/api/v1/jobs/999".to_owned(),
        "/api/v1/jobs/abc".to_owned(),
        format!("/api/v1/jobs/0{id}"),
        format!("/api/v1/jobs/+{id}"),
        "/api/v1/jobs/-1".to_owned(),
        "/api/v1/jobs/99999999999999999999999".to_owned(),
        "/api/v1/jobs/%FF".to_owned(),
        "/api/v1/jobs/999/points".to_owned(),
        "/api/v1/jobs/abc/points.csv".to_owned(),
        format!("/api/v1/jobs/{id}/points/3"),
        format!("/api/v1/jobs/{id}/points/x"),
        format!("/api/v1/jobs/{id}/points/0"),
        format!("/api/v1/jobs/{id}/points/7/trajectory"),
        "/api/v1/nothing".to_owned(),
    ] {
        let (status, body) = s.get(&path, &s.alice).await;
        assert_eq!(status, StatusCode::NOT_FOUND, "{path}: {body}");
        assert_error(&body, "not_found", None);
    }
    for path in ["/api/v1/jobs/abc/pause", "/api/v1/jobs/999/cancel"] {
        let (status, body) = s.call(Method::POST, path, &s.alice).await;
        assert_eq!(status, StatusCode::NOT_FOUND, "{path}: {body}");
    }
    let (status, _) = s.call(Method::DELETE, "/api/v1/jobs/abc", &s.alice).await;
    assert_eq!(status, StatusCode::NOT_FOUND);

    // A method the path does not serve: 405 with the shape and an Allow header.
    let r = s
        .req(Method::PATCH, &format!("/api/v1/jobs/{id}"), Some(&s.alice))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::METHOD_NOT_ALLOWED);
    assert!(r.headers().contains_key("allow"));
    assert_error(&r.json().await.unwrap(), "method_not_allowed", None);
}

#[tokio::test]
async fn only_the_owner_or_an_admin_changes_a_job_and_the_state_decides_what_is_allowed() {
    let s = Service::start().await;
    let id = s.submit_ok(&cheap_spec(4), &s.alice).await;
    let path = |action: &str| format!("/api/v1/jobs/{id}/{action}");

    // Everyone reads, only alice (owner) and root (admin) change.
    let (status, job) = s.get(&format!("/api/v1/jobs/{id}"), &s.bob).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(job["owner"], "alice");
    for action in ["pause", "resume", "cancel", "retry"] {
        let (status, body) = s.call(Method::POST, &path(action), &s.bob).await;
        assert_eq!(status, StatusCode::FORBIDDEN, "{action}: {body}");
        assert_error(&body, "forbidden", None);
    }
    let (status, _) = s
        .call(Method::DELETE, &format!("/api/v1/jobs/{id}"), &s.bob)
        .await;
    assert_eq!(status, StatusCode::FORBIDDEN);

    // queued: resume and retry are conflicts, pause works, twice is a conflict.
    let (status, body) = s.call(Method::POST, &path("resume"), &s.alice).await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    assert_error(&body, "conflict", None);
    let (status, body) = s.call(Method::POST, &path("retry"), &s.alice).await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    let (status, job) = s.call(Method::POST, &path("pause"), &s.alice).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(job["state"], "paused");
    let (status, _) = s.call(Method::POST, &path("pause"), &s.alice).await;
    assert_eq!(status, StatusCode::CONFLICT);

    // A paused job is not computed.
    s.compute_all().await;
    let (_, job) = s.get(&format!("/api/v1/jobs/{id}"), &s.alice).await;
    assert_eq!(job["progress"]["done"], 0, "{job}");

    // The admin resumes it; it runs to done; then every change but delete is a conflict.
    let (status, job) = s.call(Method::POST, &path("resume"), &s.admin).await;
    assert_eq!(status, StatusCode::OK, "{job}");
    s.compute_all().await;
    let (_, job) = s.get(&format!("/api/v1/jobs/{id}"), &s.alice).await;
    assert_eq!(job["state"], "done", "{job}");
    assert_eq!(job["progress"]["done"], 4);
    for action in ["pause", "resume", "cancel", "retry"] {
        let (status, body) = s.call(Method::POST, &path(action), &s.alice).await;
        assert_eq!(status, StatusCode::CONFLICT, "{action}: {body}");
    }

    // Cancel another one, then delete both. (Another alpha: the same points would come from
    // the shared result cache, done at once, and a done job cannot be cancelled.)
    let mut spec = cheap_spec(2);
    spec["model"]["alpha"] = json!(0.6);
    let other = s.submit_ok(&spec, &s.alice).await;
    let (status, job) = s
        .call(
            Method::POST,
            &format!("/api/v1/jobs/{other}/cancel"),
            &s.alice,
        )
        .await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(job["state"], "cancelled");
    for (job, token) in [(&id, &s.alice), (&other, &s.admin)] {
        let r = s
            .req(Method::DELETE, &format!("/api/v1/jobs/{job}"), Some(token))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::NO_CONTENT);
        let (status, _) = s.get(&format!("/api/v1/jobs/{job}"), &s.alice).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
    }
}

#[tokio::test]
async fn job_listing_filters_by_state_and_pages() {
    let s = Service::start().await;
    let mut ids = Vec::new();
    for _ in 0..5 {
        ids.push(s.submit_ok(&cheap_spec(1), &s.alice).await);
    }
    s.call(
        Method::POST,
        &format!("/api/v1/jobs/{}/pause", ids[1]),
        &s.alice,
    )
    .await;
    let (status, page) = s.get("/api/v1/jobs?limit=2", &s.bob).await;
    assert_eq!(status, StatusCode::OK);
    let got: Vec<&str> = page["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["id"].as_str().unwrap())
        .collect();
    assert_eq!(got, [ids[4].as_str(), ids[3].as_str()], "newest first");
    assert_eq!(page["next_offset"], 2);
    let (_, page) = s.get("/api/v1/jobs?limit=2&offset=4", &s.bob).await;
    assert_eq!(page["jobs"].as_array().unwrap().len(), 1);
    assert_eq!(page["next_offset"], Value::Null);

    let (_, page) = s.get("/api/v1/jobs?state=paused", &s.bob).await;
    let jobs = page["jobs"].as_array().unwrap();
    assert_eq!(jobs.len(), 1);
    assert_eq!(jobs[0]["id"], ids[1].as_str());
    assert_eq!(jobs[0]["state"], "paused");
    assert!(jobs[0].get("spec").is_none(), "no spec unless asked");
    let (_, page) = s.get("/api/v1/jobs?state=paused&spec=true", &s.bob).await;
    assert!(page["jobs"][0]["spec"]["sweep"].is_array());

    for (query, field) in [
        ("state=sleeping", "state"),
        ("limit=0", "limit"),
        ("limit=1001", "limit"),
        ("spec=true&limit=1001", "limit"),
        ("spec=maybe", "spec"),
        ("limit=ten", "limit"),
        ("offset=-1", "offset"),
    ] {
        let (status, body) = s.get(&format!("/api/v1/jobs?{query}"), &s.bob).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{query}: {body}");
        assert_eq!(body["error"]["field"], field, "{query}: {body}");
    }
}

#[tokio::test]
async fn the_router_builds_and_answers_unknown_paths_with_the_error_shape() {
    let s = Service::start().await;
    let r = s.req(Method::GET, "/nope", None).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::NOT_FOUND);
    assert_error(&r.json().await.unwrap(), "not_found", None);
}
