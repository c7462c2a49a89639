//! The reference of a continuation job: its chains computed one by one with the kernel, each
//! point from its predecessor's final state (an independent loop, not the worker's
//! `compute_chain`), for the tests that compare a service's results with it.

use rotorsweep_kernel::compute_point_from;
use rotorsweep_spec::{output, JobSpec};
use serde_json::Value;

/// The point objects of every point, computed chain by chain in order with the kernel: each
/// from its predecessor's final state, the first from rest.
pub fn reference(spec: &JobSpec) -> Vec<Value> {
    let mut out = vec![Value::Null; spec.point_count()];
    for c in 0..spec.chain_count() {
        let mut state = None;
        for i in spec.chain(c) {
            let p = spec.point(i as usize);
            let (r, end) = compute_point_from(&p, state.as_ref()).expect("own numerics");
            out[i as usize] = output::point_json(i as usize, &p, &r);
            state = end;
        }
    }
    out
}

/// Whether two point objects hold the same results (serde_json's float_roundtrip: equal JSON
/// numbers are equal bits).
pub fn same_results(a: &Value, b: &Value) -> bool {
    ["poincare", "regime", "max_r", "rub_fraction", "status"]
        .iter()
        .all(|k| a[k] == b[k])
}

/// Whether continuation changes some point of `spec` (a point of `reference` differs from the
/// same point computed from rest): else a test could not tell a chain from independent points.
pub fn continuation_matters(spec: &JobSpec, reference: &[Value]) -> bool {
    (0..spec.point_count()).any(|i| {
        let p = spec.point(i);
        !same_results(
            &output::point_json(i, &p, &rotorsweep_kernel::compute_point(&p)),
            &reference[i],
        )
    })
}
