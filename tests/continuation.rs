//! Continuation chains through the service: the real server, its in-process workers, leases of
//! chain segments carrying start states. Every point must equal the local CLI's and the chain
//! computed one by one from the neighbour's final state (an independent loop over the kernel).

mod common;

use std::time::Duration;

use common::chain::{continuation_matters, reference, same_results};
use common::{local_sweep, user_add, Server};
use rotorsweep_kernel::{compute_point, compute_point_from};
use rotorsweep_spec::{output, JobSpec};
use serde_json::{json, Value};

/// 31 points a branch, up and down, over a stretch of s where the regime changes.
fn chain_spec() -> Value {
    json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 100, "discard": 20, "keep": 16},
        "sweep": [{"param": "s", "start": 0.5, "step": 0.1, "stop": 3.5, "continuation": "both"}]
    })
}

#[test]
fn a_continuation_job_equals_the_chain_computed_one_by_one_and_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let spec_json = chain_spec();
    let spec = JobSpec::validate(
        serde_json::from_value::<JobSpec>(spec_json.clone())
            .unwrap()
            .with_new_job_defaults(),
        usize::MAX,
    )
    .unwrap();
    let reference = reference(&spec);
    // The chains follow attractors: some point differs from its computation from rest.
    assert!(
        continuation_matters(&spec, &reference),
        "pick a spec where continuation changes a point"
    );
    let local = local_sweep(dir.path(), &spec_json, "local");
    for (i, r) in reference.iter().enumerate() {
        assert!(same_results(&local[i], r), "CLI point {i}");
    }
    for workers in [1, 3] {
        let db = dir.path().join(format!("w{workers}.sqlite"));
        let token = user_add(&db, "ada", false);
        let server = Server::start(&db, workers);
        let id = server.submit(&spec_json, &token);
        let job = server.wait_done(&id, &token, Duration::from_secs(300));
        assert_eq!(job["state"], "done", "{job}");
        let points = server.all_points(&id, &token, 100);
        assert_eq!(points.len(), spec.point_count());
        for p in &points {
            let i = p["index"].as_u64().unwrap() as usize;
            assert!(
                same_results(p, &reference[i]),
                "{workers} workers, point {i}"
            );
        }
    }
}

#[test]
fn the_first_point_of_a_chain_at_rest_is_the_ordinary_point() {
    let spec = JobSpec::validate(
        serde_json::from_value::<JobSpec>(chain_spec())
            .unwrap()
            .with_new_job_defaults(),
        usize::MAX,
    )
    .unwrap();
    for c in 0..spec.chain_count() {
        let first = spec.chain(c)[0] as usize;
        let p = spec.point(first);
        let (r, _) = compute_point_from(&p, None).unwrap();
        let a = output::point_json(first, &p, &r);
        let b = output::point_json(first, &p, &compute_point(&p));
        assert_eq!(a, b, "chain {c}");
    }
}
