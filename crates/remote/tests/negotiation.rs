//! The report's form is negotiated: a worker sends the chunk record, and to a server that
//! answers 415 to it (every server of before the binary report), JSON, once told, from then on.
//!
//! The server of before cannot run here, so a stand-in speaks its side of the protocol: it
//! grants one lease after another of a small job, and takes only `application/json` reports,
//! which it checks with the lease crate's own check, as that server did.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode};
use axum::routing::post;
use axum::{Json, Router};
use rotorsweep_kernel::compute_point;
use rotorsweep_lease::wire::{CompleteRequest, LeaseResponse};
use rotorsweep_lease::{Lease, PointOutcome, WorkSource};
use rotorsweep_remote::HttpSource;
use rotorsweep_spec::JobSpec;
use serde_json::{json, Value};

#[derive(Default)]
struct Seen {
    refused: usize,
    stored: usize,
    leases: u64,
}

fn spec() -> JobSpec {
    JobSpec::parse(
        r#"{"numerics": {"discard": 2, "keep": 5, "steps_per_period": 64},
            "sweep": [{"param": "s", "values": [0.5, 0.9, 1.3, 1.7]}]}"#,
    )
    .unwrap()
}

async fn lease(State(seen): State<Arc<Mutex<Seen>>>) -> Json<Value> {
    let n = {
        let mut s = seen.lock().unwrap();
        s.leases += 1;
        s.leases
    };
    Json(
        serde_json::to_value(LeaseResponse {
            token: format!("token{n}"),
            job_id: "1".into(),
            spec: serde_json::from_str(&spec().to_json()).unwrap(),
            indices: vec![0, 1, 2, 3],
            lease_seconds: 60,
            segments: Vec::new(),
        })
        .unwrap(),
    )
}

async fn complete(
    State(seen): State<Arc<Mutex<Seen>>>,
    Path(token): Path<String>,
    headers: HeaderMap,
    body: axum::body::Bytes,
) -> (StatusCode, Json<Value>) {
    let json = headers
        .get("content-type")
        .is_some_and(|v| v.to_str().unwrap_or("") == "application/json");
    let mut s = seen.lock().unwrap();
    if !json {
        s.refused += 1;
        return (
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            Json(json!({"error": {}})),
        );
    }
    let req: CompleteRequest = serde_json::from_slice(&body).unwrap();
    let lease = Lease {
        token,
        job_id: 1,
        spec: Arc::new(spec()),
        indices: vec![0, 1, 2, 3],
        segments: Vec::new(),
        worker: "w".into(),
        seconds: 60,
    };
    let outcomes = req.outcomes_for(&lease).unwrap();
    s.stored += outcomes.len();
    (StatusCode::OK, Json(json!({"stored": outcomes.len()})))
}

#[tokio::test]
async fn a_server_that_takes_json_only_gets_json_after_one_refusal() {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let app = Router::new()
        .route("/api/v1/leases", post(lease))
        .route("/api/v1/leases/{token}/complete", post(complete))
        .with_state(seen.clone());
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });

    let source = HttpSource::new(&format!("http://{addr}"), "rs_test", 60).unwrap();
    for round in 1..=3 {
        let lease = source.lease("w", 4).await.unwrap().unwrap();
        let outcomes: Vec<(u64, PointOutcome)> = lease
            .indices
            .iter()
            .map(|&i| {
                let r = compute_point(&lease.spec.point(i as usize));
                (i, PointOutcome::Computed(r, Duration::from_micros(5)))
            })
            .collect();
        assert_eq!(
            source.complete(&lease, &outcomes).await.unwrap(),
            4,
            "round {round}"
        );
    }
    let s = seen.lock().unwrap();
    assert_eq!(
        (s.refused, s.stored),
        (1, 12),
        "one refusal, then JSON only"
    );
}
