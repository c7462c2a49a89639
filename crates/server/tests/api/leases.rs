//! The lease routes over HTTP: a remote worker leases, computes and reports, and every lease
//! call is fenced and validated.

use super::*;

#[tokio::test]
async fn remote_workers_lease_compute_and_report_over_http() {
    use std::sync::Arc;

    use rotorsweep_remote::HttpSource;
    use rotorsweep_worker::{spawn_pool, PoolConfig};

    let s = Service::start().await;
    let spec = cheap_spec(20);
    let id = s.submit_ok(&spec, &s.alice).await;

    // The remote worker's own source, over real HTTP, with the job owner's token (a member's
    // worker leases only its own user's jobs).
    let source = HttpSource::new(&s.base, &s.alice, 30).unwrap();
    let pool = spawn_pool(
        Arc::new(source),
        PoolConfig {
            workers: 2,
            batch_size: 3,
            lease_seconds: 30,
            poll_interval: Duration::from_millis(20),
            exit_when_idle: Some(Duration::from_millis(300)),
            name: "node7".into(),
            compute_threads: Some(2),
            ..PoolConfig::default()
        },
    );
    tokio::time::timeout(Duration::from_secs(60), pool.wait())
        .await
        .expect("the remote workers finish");

    let (_, job) = s.get(&format!("/api/v1/jobs/{id}"), &s.alice).await;
    assert_eq!(job["state"], "done", "{job}");
    assert_eq!(job["progress"]["done"], 20);
    let parsed = rotorsweep_spec::JobSpec::parse(&spec.to_string()).unwrap();
    let (_, page) = s
        .get(&format!("/api/v1/jobs/{id}/points?limit=1000"), &s.alice)
        .await;
    for p in page["points"].as_array().unwrap() {
        let i = p["index"].as_u64().unwrap() as usize;
        let params = parsed.point(i);
        let expected = rotorsweep_spec::output::point_json(i, &params, &compute_point(&params));
        assert_eq!(p["computed_by"]["user"], "alice", "{p}");
        assert_eq!(p["computed_by"]["trust"], "owner", "{p}");
        assert_eq!(
            &without_provenance(p),
            &expected,
            "point {i} as reported over HTTP"
        );
    }
}

#[tokio::test]
async fn lease_calls_are_fenced_and_validated() {
    let s = Service::start().await;
    let id = s.submit_ok(&cheap_spec(4), &s.alice).await;
    // The job owner's token: a member's worker leases only its own user's jobs.
    let post = |path: String, body: Value| {
        s.req(Method::POST, &path, Some(&s.alice))
            .json(&body)
            .send()
    };

    let r = post(
        "/api/v1/leases".into(),
        json!({"worker": "w", "max_points": 0}),
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    assert_error(&r.json().await.unwrap(), "out_of_range", Some("max_points"));
    let r = post(
        "/api/v1/leases".into(),
        json!({"worker": "w", "max_points": 2, "x": 1}),
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    assert_error(&r.json().await.unwrap(), "invalid_json", None);

    let r = post(
        "/api/v1/leases".into(),
        json!({"worker": "local-0", "max_points": 2}),
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let lease: Value = r.json().await.unwrap();
    assert_eq!(lease["job_id"], id.as_str());
    assert_eq!(lease["indices"], json!([0, 1]));
    let token = lease["token"].as_str().unwrap().to_owned();
    // Held under the remote name: a restart's release of the server's own workers spares it.
    assert_eq!(s.store.release_workers("local-").await.unwrap(), 0);

    let r = post(
        format!("/api/v1/leases/{token}/renew"),
        json!({"job_id": id}),
    )
    .await
    .unwrap();
    assert_eq!(r.json::<Value>().await.unwrap(), json!({"renewed": true}));
    let r = post("/api/v1/leases/abc/renew".into(), json!({"job_id": id}))
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::NOT_FOUND);

    // A report must give exactly the lease's points (a point of no lease of this token, or only
    // part of the lease, is a 400 and stores nothing); a malformed result is a 400; a good one
    // is stored once.
    let parsed = rotorsweep_spec::JobSpec::parse(&cheap_spec(4).to_string()).unwrap();
    let good = |i: usize| {
        let p = parsed.point(i);
        rotorsweep_spec::output::point_json(i, &p, &compute_point(&p))
    };
    let report = |points: &[(u64, Value)]| {
        json!({"job_id": id, "points": points.iter()
            .map(|(i, result)| json!({"index": i, "result": result}))
            .collect::<Vec<_>>()})
    };
    for (what, body) in [
        ("a point of no lease", report(&[(0, good(0)), (3, good(3))])),
        ("part of the lease", report(&[(0, good(0))])),
        (
            "a malformed result",
            report(&[(0, json!({"index": 0})), (1, good(1))]),
        ),
    ] {
        let r = post(format!("/api/v1/leases/{token}/complete"), body)
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::BAD_REQUEST, "{what}");
    }
    let r = post(
        format!("/api/v1/leases/{token}/complete"),
        report(&[(0, good(0)), (1, good(1))]),
    )
    .await
    .unwrap();
    assert_eq!(r.json::<Value>().await.unwrap(), json!({"stored": 2}));
    let r = post(
        format!("/api/v1/leases/{token}/complete"),
        report(&[(0, good(0)), (1, good(1))]),
    )
    .await
    .unwrap();
    assert_eq!(
        r.json::<Value>().await.unwrap(),
        json!({"stored": 0}),
        "only once"
    );

    // Release ends the lease (its token names nothing afterwards); the next lease gets the
    // rest.
    let r = post(
        format!("/api/v1/leases/{token}/release"),
        json!({"job_id": id}),
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::NO_CONTENT);
    let r = post(
        format!("/api/v1/leases/{token}/renew"),
        json!({"job_id": id}),
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::NOT_FOUND);
    let r = post(
        "/api/v1/leases".into(),
        json!({"worker": "w", "max_points": 10}),
    )
    .await
    .unwrap();
    let lease: Value = r.json().await.unwrap();
    assert_eq!(lease["indices"], json!([2, 3]));
    let r = post(
        "/api/v1/leases".into(),
        json!({"worker": "w", "max_points": 10}),
    )
    .await
    .unwrap();
    assert_eq!(r.status(), StatusCode::NO_CONTENT);
}
