//! Finished points over HTTP: pages, one point, the CSV download, and the trajectory and
//! spectrum recomputed on demand.

use super::*;

#[tokio::test]
async fn points_pages_one_point_and_csv_hold_the_computed_results() {
    let s = Service::start().await;
    let spec = cheap_spec(7);
    let (status, job) = s.submit(&spec, &s.alice).await;
    assert_eq!(status, StatusCode::CREATED);
    assert_eq!(job["state"], "queued");
    assert_eq!(job["progress"]["total"], 7);
    assert_eq!(job["progress"]["queued"], 7);
    assert_eq!(job["name"], "cheap");
    let id = job["id"].as_str().unwrap().to_owned();

    // Before any compute: empty pages, 404 for the point.
    let (_, page) = s.get(&format!("/api/v1/jobs/{id}/points"), &s.bob).await;
    assert_eq!(page, json!({"points": [], "next_offset": null}));
    s.compute_all().await;

    let parsed = rotorsweep_spec::JobSpec::parse(&spec.to_string()).unwrap();
    let mut seen = Vec::new();
    let mut offset = Some(0u64);
    while let Some(o) = offset {
        let (status, page) = s
            .get(
                &format!("/api/v1/jobs/{id}/points?offset={o}&limit=3"),
                &s.bob,
            )
            .await;
        assert_eq!(status, StatusCode::OK, "{page}");
        for p in page["points"].as_array().unwrap() {
            let i = p["index"].as_u64().unwrap() as usize;
            let params = parsed.point(i);
            let expected = rotorsweep_spec::output::point_json(i, &params, &compute_point(&params));
            assert_eq!(p["computed_by"]["trust"], "local", "{p}");
            assert_eq!(&without_provenance(p), &expected, "point {i}");
            seen.push(i);
        }
        offset = page["next_offset"].as_u64();
    }
    assert_eq!(seen, (0..7).collect::<Vec<_>>());

    let (status, one) = s.get(&format!("/api/v1/jobs/{id}/points/4"), &s.bob).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(one["index"], 4);
    assert_eq!(one["params"]["s"].as_f64(), Some(0.5 + 0.1 * 4.0));

    let r = s
        .req(
            Method::GET,
            &format!("/api/v1/jobs/{id}/points.csv"),
            Some(&s.bob),
        )
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/csv"));
    let csv = r.text().await.unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 8, "{csv}");
    // The table of `rotorsweep sweep`, then who computed each point.
    assert_eq!(
        lines[0],
        format!(
            "{},computed_by_worker,computed_by_user",
            rotorsweep_spec::output::csv_header()
        )
    );
    let p3 = parsed.point(3);
    assert_eq!(
        lines[4],
        format!(
            "{},test-worker,",
            rotorsweep_spec::output::csv_row(3, &p3, Some(&compute_point(&p3)))
        )
    );

    for (query, field) in [
        ("limit=0", "limit"),
        ("limit=1001", "limit"),
        ("offset=x", "offset"),
    ] {
        let (status, body) = s
            .get(&format!("/api/v1/jobs/{id}/points?{query}"), &s.bob)
            .await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{query}: {body}");
        assert_eq!(body["error"]["field"], field);
    }
}

#[tokio::test]
async fn trajectory_and_spectrum_are_recomputed_for_any_point() {
    let s = Service::start().await;
    let id = s.submit_ok(&cheap_spec(3), &s.alice).await;
    // Not computed yet: the detail does not need a stored result.
    let (status, tr) = s
        .get(
            &format!("/api/v1/jobs/{id}/points/1/trajectory?stride=4"),
            &s.bob,
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{tr}");
    // keep 10 periods of 64 steps, every 4th step.
    assert_eq!(tr["x"].as_array().unwrap().len(), 160);
    assert_eq!(tr["t"].as_array().unwrap().len(), 160);
    assert_eq!(tr["stride"], 4);
    let spec = rotorsweep_spec::JobSpec::parse(&cheap_spec(3).to_string()).unwrap();
    let (expected, _) = rotorsweep_kernel::trajectory(&spec.point(1), 4);
    assert_eq!(tr["x"][17].as_f64(), Some(expected.x[17]));

    let (status, sp) = s
        .get(
            &format!("/api/v1/jobs/{id}/points/1/spectrum?max_order=2"),
            &s.bob,
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{sp}");
    let orders = sp["order"].as_array().unwrap();
    assert!(orders.last().unwrap().as_f64().unwrap() <= 2.0);
    assert!(!sp["peaks"].as_array().unwrap().is_empty());

    for (path, field) in [
        ("trajectory?stride=0", "stride"),
        ("spectrum?stride=3", "stride"),
        ("spectrum?max_order=0", "max_order"),
        ("spectrum?max_order=nan", "max_order"),
    ] {
        let (status, body) = s
            .get(&format!("/api/v1/jobs/{id}/points/1/{path}"), &s.bob)
            .await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{path}: {body}");
        assert_eq!(body["error"]["field"], field, "{path}: {body}");
    }

    // A point too costly to recompute on demand is refused, not run (it is within the limit of
    // a queued point, ten times the on-demand limit by default).
    let huge = json!({
        "numerics": {"operator": "gl", "memory": 5000, "steps_per_period": 1000,
                     "discard": 0, "keep": 3000},
        "sweep": [{"param": "s", "values": [1.0]}]
    });
    let big = s.submit_ok(&huge, &s.alice).await;
    let started = Instant::now();
    let (status, body) = s
        .get(
            &format!("/api/v1/jobs/{big}/points/0/trajectory?stride=1000"),
            &s.bob,
        )
        .await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    assert_error(&body, "too_expensive", Some("numerics"));
    assert!(started.elapsed() < Duration::from_secs(5));
}
