//! Property tests over the spec parser and validator: arbitrary JSON-ish specs (the spec's own
//! field names with values of every kind and magnitude, and noise) never make parsing or
//! validation panic, and no spec that is accepted has a modelled cost past the limits.
//!
//! The case count is bounded so that the suite stays fast; raise it with PROPTEST_CASES.

use proptest::prelude::*;
use rotorsweep_kernel::cost::point_cost;
use rotorsweep_spec::{JobSpec, Limits};
use serde_json::{json, Map, Value};

/// Numbers where the limits and the arithmetic break: zero, one, around the limits, u32 and
/// u64 bounds, floats, negatives.
fn number() -> impl Strategy<Value = Value> {
    prop_oneof![
        (0u64..20).prop_map(|v| json!(v)),
        (0u64..100_000).prop_map(|v| json!(v)),
        prop::sample::select(vec![
            0u64,
            1,
            7,
            8,
            1_000,
            65_536,
            100_000_000,
            u32::MAX as u64,
            u32::MAX as u64 + 1,
            1_000_000_000_000_000,
            u64::MAX / 2,
            u64::MAX,
        ])
        .prop_map(|v| json!(v)),
        any::<f64>().prop_map(|v| if v.is_finite() { json!(v) } else { json!(null) }),
        (-1000i64..1000).prop_map(|v| json!(v)),
        (0.0f64..5.0).prop_map(|v| json!(v)),
    ]
}

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        4 => number(),
        1 => Just(Value::Null),
        1 => any::<bool>().prop_map(Value::Bool),
        1 => prop::sample::select(vec!["gl", "cfe-euler", "paper", "dimensional", "s", "alpha",
            "beta", "zeta", "f", "fig1", "fig4", "x", ""])
            .prop_map(|s| json!(s)),
    ]
}

fn object(keys: &'static [&'static str]) -> impl Strategy<Value = Value> {
    prop::collection::vec(
        (prop::sample::select(keys.to_vec()), leaf()),
        0..keys.len() + 1,
    )
    .prop_map(|kv| Value::Object(kv.into_iter().map(|(k, v)| (k.to_owned(), v)).collect()))
}

fn axis() -> impl Strategy<Value = Value> {
    (
        prop::sample::select(vec!["s", "alpha", "beta", "zeta", "f", "bogus"]),
        prop_oneof![
            (number(), number(), number())
                .prop_map(|(a, b, c)| json!({"start": a, "stop": b, "step": c})),
            prop::collection::vec(number(), 0..6).prop_map(|v| json!({ "values": v })),
        ],
    )
        .prop_map(|(param, mut a)| {
            a["param"] = json!(param);
            a
        })
}

fn spec() -> impl Strategy<Value = Value> {
    (
        object(&[
            "alpha",
            "s",
            "beta",
            "zeta",
            "kappa",
            "G",
            "f",
            "damping_scale",
        ]),
        object(&[
            "operator",
            "order",
            "memory",
            "steps_per_period",
            "discard",
            "keep",
            "divergence_radius",
        ]),
        object(&["lyapunov"]),
        prop::collection::vec(axis(), 0..3),
        prop::option::of(prop::sample::select(vec!["fig1", "fig4", "fig12a", "nope"])),
        any::<u8>(),
    )
        .prop_map(|(model, numerics, outputs, sweep, preset, noise)| {
            let mut m = Map::new();
            m.insert("model".into(), model);
            m.insert("numerics".into(), numerics);
            m.insert("outputs".into(), outputs);
            m.insert("sweep".into(), json!(sweep));
            if let Some(p) = preset {
                m.insert("preset".into(), json!(p));
            }
            // Now and then a field that does not exist, or a part of the wrong type.
            match noise % 16 {
                0 => {
                    m.insert("unknown".into(), json!(1));
                }
                1 => {
                    m.insert("numerics".into(), json!([1, 2]));
                }
                _ => {}
            }
            Value::Object(m)
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(512),
        ..ProptestConfig::default()
    })]

    #[test]
    fn no_spec_panics_and_no_accepted_spec_exceeds_the_limits(v in spec()) {
        let limits = Limits::default();
        let text = v.to_string();
        if let Ok(spec) = JobSpec::parse_with_limits(&text, &limits) {
            let count = spec.point_count();
            prop_assert!(count >= 1 && count <= limits.max_points, "{count} points: {text}");
            for index in [0, count / 2, count - 1] {
                let p = spec.point(index);
                let c = point_cost(&p);
                prop_assert!(c.steps <= limits.max_steps_per_point, "{text}");
                prop_assert!(c.work() <= limits.max_point_work, "{text}");
                prop_assert!(c.bytes() <= limits.max_point_bytes, "{text}");
                prop_assert!(c.result_bytes <= limits.max_result_bytes, "{text}");
                prop_assert!(limits.check_point(&p).is_ok(), "{text}");
            }
            // Accepted specs are fixed points of validation.
            let again = JobSpec::parse_with_limits(&spec.to_json(), &limits);
            prop_assert_eq!(again.as_ref().ok(), Some(&spec));
        }
    }

    #[test]
    fn arbitrary_text_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = JobSpec::parse(&text);
    }
}
