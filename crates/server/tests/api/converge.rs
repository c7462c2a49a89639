//! A basins job of the convergence mode (`numerics.converge`) through the real server: the
//! spec's option checked with a 400 naming the field, every served point carrying its
//! convergence outcome (the kernel's, bitwise through the store), the CSV's columns, and the
//! analysis routes counting unconverged points apart; a new analysis job converging by
//! default (its stored spec says `{}`), `false` keeping the fixed discard, and a job stored
//! before the default keeping its spec and its cache keys.

use super::*;

/// The README's basins example (alpha 0.5, x0, y0 in [-1, 1]) at two values of s, 8 starts,
/// short numerics, a short cap so that some starts do not converge.
fn converging_spec(converge: Value) -> Value {
    json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 100, "discard": 10, "keep": 20, "converge": converge},
        "basins": {"samples": 8, "seed": 1, "x0": [-1, 1], "y0": [-1, 1]},
        "sweep": [{"param": "s", "values": [1.9, 2.2]}]
    })
}

#[tokio::test]
async fn a_converging_basins_job_serves_its_outcomes_and_counts_the_unconverged_apart() {
    let s = Service::start().await;
    let (status, body) = s
        .submit(&converging_spec(json!({"block": 1})), &s.alice)
        .await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    assert_error(&body, "out_of_range", Some("numerics.converge.block"));
    let (status, body) = s
        .submit(&converging_spec(json!({"tolerance": "small"})), &s.alice)
        .await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");

    let spec = converging_spec(json!({"block": 16, "tolerance": 1e-3, "cap": 32}));
    let id = s.submit_ok(&spec, &s.alice).await;
    s.compute_all().await;
    let parsed = rotorsweep_spec::JobSpec::parse(&spec.to_string()).unwrap();
    let (status, page) = s
        .get(&format!("/api/v1/jobs/{id}/points?limit=100"), &s.bob)
        .await;
    assert_eq!(status, StatusCode::OK, "{page}");
    let points = page["points"].as_array().unwrap();
    assert_eq!(points.len(), 16);
    let mut unconverged = [0u64; 2];
    for p in points {
        let i = p["index"].as_u64().unwrap() as usize;
        let params = parsed.point(i);
        let r = compute_point(&params);
        let expected = rotorsweep_spec::output::point_json(i, &params, &r);
        // Served with its basin sample's tag, which the plain point object has not.
        let mut served = without_provenance(p);
        assert_eq!(served["sample"], (i % 8) as u64);
        served.as_object_mut().unwrap().remove("sample");
        assert_eq!(&served, &expected, "point {i}");
        let c = &p["convergence"];
        assert_eq!(c["periods"].as_u64().unwrap() % 16, 0, "{c}");
        assert_eq!(p["params"]["converge"]["cap"], 32);
        if c["converged"] == false {
            unconverged[i / 8] += 1;
        }
    }
    assert!(
        unconverged.iter().sum::<u64>() > 0,
        "the short cap leaves some unconverged"
    );

    let (status, a) = s
        .get(&format!("/api/v1/jobs/{id}/attractors"), &s.bob)
        .await;
    assert_eq!(status, StatusCode::OK, "{a}");
    assert_eq!(a["unconverged"], unconverged.iter().sum::<u64>());
    let (status, b) = s.get(&format!("/api/v1/jobs/{id}/basins"), &s.bob).await;
    assert_eq!(status, StatusCode::OK, "{b}");
    for (v, n) in unconverged.iter().enumerate() {
        assert_eq!(b["values"][v]["unconverged"], *n, "{b}");
    }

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
    let csv = r.text().await.unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with(",computed_by_user,converge_periods,converge_residual,converged"),
        "{header}"
    );
    let first = csv.lines().nth(1).unwrap();
    assert!(
        first.ends_with(",true") || first.ends_with(",false"),
        "{first}"
    );

    // The same job with the fixed discard: nothing cached from this one.
    let plain = converging_spec(json!(false));
    let (status, job) = s.submit(&plain, &s.alice).await;
    assert_eq!(status, StatusCode::CREATED, "{job}");
    assert_eq!(job["progress"]["queued"], 16, "{job}");
}

/// The same basins job with `numerics.converge` replaced (`None`: left out).
fn basins_spec(converge: Option<Value>) -> Value {
    let mut v = converging_spec(Value::Null);
    let numerics = v["numerics"].as_object_mut().unwrap();
    numerics.remove("converge");
    if let Some(c) = converge {
        numerics.insert("converge".into(), c);
    }
    v
}

#[tokio::test]
async fn a_new_basins_job_converges_by_default_and_false_keeps_the_fixed_discard() {
    let s = Service::start().await;
    let alice = s.store.authenticate(&s.alice).await.unwrap().unwrap();
    // A job stored before the default: its spec read as a stored one is (no mode).
    let before = rotorsweep_spec::JobSpec::parse(&basins_spec(None).to_string()).unwrap();
    let old = s.store.create_job(&alice, &before).await.unwrap().id;
    s.compute_all().await;

    // Created without `converge`: the stored spec says `{}`, every point converged or not.
    let id = s.submit_ok(&basins_spec(None), &s.alice).await;
    let (status, job) = s.get(&format!("/api/v1/jobs/{id}"), &s.bob).await;
    assert_eq!(status, StatusCode::OK, "{job}");
    assert_eq!(job["spec"]["numerics"]["converge"], json!({}), "{job}");
    assert_eq!(
        job["progress"]["queued"], 16,
        "nothing shared with the plain job: {job}"
    );
    s.compute_all().await;
    let (_, page) = s
        .get(&format!("/api/v1/jobs/{id}/points?limit=100"), &s.bob)
        .await;
    let points = page["points"].as_array().unwrap();
    assert_eq!(points.len(), 16);
    let stored = rotorsweep_spec::JobSpec::parse(&job["spec"].to_string()).unwrap();
    for p in points {
        let i = p["index"].as_u64().unwrap() as usize;
        let params = stored.point(i);
        assert_eq!(
            params.numerics.converge,
            Some(rotorsweep_kernel::ConvergeOptions::DEFAULT)
        );
        let mut served = without_provenance(p);
        served.as_object_mut().unwrap().remove("sample");
        let expected = rotorsweep_spec::output::point_json(i, &params, &compute_point(&params));
        assert_eq!(&served, &expected, "point {i}");
        assert_eq!(p["params"]["converge"]["cap"], 2000, "{p}");
        assert!(p["convergence"]["periods"].as_u64().unwrap() >= 128, "{p}");
    }
    let (_, a) = s
        .get(&format!("/api/v1/jobs/{id}/attractors"), &s.bob)
        .await;
    assert!(a["unconverged"].is_u64(), "{a}");

    // `false`: kept in the stored spec, no convergence served, and every point the cache
    // hit of the job stored before the default (the same keys: the mode is not in them).
    let off = s
        .submit_ok(&basins_spec(Some(json!(false))), &s.alice)
        .await;
    let (_, job) = s.get(&format!("/api/v1/jobs/{off}"), &s.bob).await;
    assert_eq!(job["spec"]["numerics"]["converge"], false, "{job}");
    assert_eq!(job["progress"]["queued"], 0, "every point cached: {job}");
    assert_eq!(job["progress"]["cached"], 16, "{job}");
    assert_eq!(job["state"], "done", "{job}");
    let (_, page) = s
        .get(&format!("/api/v1/jobs/{off}/points?limit=100"), &s.bob)
        .await;
    let (_, old_page) = s
        .get(&format!("/api/v1/jobs/{old}/points?limit=100"), &s.bob)
        .await;
    let (points, old_points) = (
        page["points"].as_array().unwrap(),
        old_page["points"].as_array().unwrap(),
    );
    assert_eq!(points.len(), 16);
    for (p, q) in points.iter().zip(old_points) {
        assert!(p.get("convergence").is_none(), "{p}");
        assert!(p["params"].get("converge").is_none(), "{p}");
        assert_eq!(p["source"]["kind"], "cached", "{p}");
        let (mut p, mut q) = (without_provenance(p), without_provenance(q));
        p.as_object_mut().unwrap().remove("source");
        q.as_object_mut().unwrap().remove("source");
        assert_eq!(p, q);
    }
    // The old job's spec is served as it was stored: still without the mode.
    let (_, job) = s.get(&format!("/api/v1/jobs/{old}"), &s.bob).await;
    assert!(job["spec"]["numerics"].get("converge").is_none(), "{job}");
}
