//! A basins job of the convergence mode (`numerics.converge`) through the real server: the
//! spec's option checked with a 400 naming the field, every served point carrying its
//! convergence outcome (the kernel's, bitwise through the store), the CSV's columns, and the
//! analysis routes counting unconverged points apart.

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

    // The same job without the mode: nothing cached from this one, no convergence served.
    let plain = converging_spec(Value::Null);
    let (status, job) = s.submit(&plain, &s.alice).await;
    assert_eq!(status, StatusCode::CREATED, "{job}");
    assert_eq!(job["progress"]["queued"], 16, "{job}");
}
