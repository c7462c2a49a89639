//! Property tests over the spec parser and validator: arbitrary JSON-ish specs (the spec's own
//! field names with values of every kind and magnitude, and noise) never make parsing or
//! validation panic, and no spec that is accepted has a modelled cost past the limits. The
//! sweep kinds (initial conditions, continuation, refinement, basins) are drawn too, and an
//! accepted spec's chains, lattice and samples are consistent at a few indices.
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
        prop::sample::select(vec![
            "s", "alpha", "beta", "zeta", "f", "x0", "xdot0", "y0", "ydot0", "bogus",
        ]),
        prop_oneof![
            (number(), number(), number())
                .prop_map(|(a, b, c)| json!({"start": a, "stop": b, "step": c})),
            prop::collection::vec(number(), 0..6).prop_map(|v| json!({ "values": v })),
        ],
        prop::sample::select(vec![
            None,
            None,
            Some("up"),
            Some("down"),
            Some("both"),
            Some("x"),
        ]),
    )
        .prop_map(|(param, mut a, continuation)| {
            a["param"] = json!(param);
            if let Some(c) = continuation {
                a["continuation"] = json!(c);
            }
            a
        })
}

/// A range of initial conditions: mostly [lo, hi], sometimes of the wrong shape.
fn range() -> impl Strategy<Value = Value> {
    prop_oneof![
        3 => (number(), number()).prop_map(|(a, b)| json!([a, b])),
        1 => leaf(),
    ]
}

/// The top-level sweep kinds: `refine`, `basins`, either, both or neither.
fn kinds() -> impl Strategy<Value = (Option<Value>, Option<Value>)> {
    let refine = prop_oneof![
        2 => number().prop_map(|t| json!({ "tolerance": t })),
        1 => leaf(),
    ];
    let basins = (
        number(),
        number(),
        prop::collection::vec(
            (
                prop::sample::select(vec!["x0", "xdot0", "y0", "ydot0", "z0"]),
                range(),
            ),
            0..3,
        ),
    )
        .prop_map(|(samples, seed, ranges)| {
            let mut b = Map::new();
            b.insert("samples".into(), samples);
            b.insert("seed".into(), seed);
            for (k, v) in ranges {
                b.insert(k.to_owned(), v);
            }
            Value::Object(b)
        });
    (prop::option::of(refine), prop::option::of(basins))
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
        prop::option::of(object(&["x", "xdot", "y", "ydot", "z"])),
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
        kinds(),
    )
        .prop_map(
            |(mut model, initial, numerics, outputs, sweep, preset, noise, kinds)| {
                let mut m = Map::new();
                if let (Some(i), Some(o)) = (initial, model.as_object_mut()) {
                    o.insert("initial".into(), i);
                }
                m.insert("model".into(), model);
                let (refine, basins) = kinds;
                if let Some(r) = refine {
                    m.insert("refine".into(), r);
                }
                if let Some(b) = basins {
                    m.insert("basins".into(), b);
                }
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
            },
        )
}

/// A spec that is mostly valid, of one of the sweep kinds, so that many are accepted and their
/// numbering can be checked in full.
fn kind_spec() -> impl Strategy<Value = Value> {
    let param = prop::sample::select(vec!["s", "alpha", "beta", "f", "x0", "ydot0"]);
    let values = prop::collection::vec(0.1f64..1.9, 1..6).prop_map(|mut v| {
        v.sort_by(f64::total_cmp);
        v
    });
    let axis = (
        param,
        prop_oneof![
            (0.1f64..1.0, 0usize..8, 0.01f64..0.3)
                .prop_map(|(a, n, h)| json!({"start": a, "stop": a + n as f64 * h, "step": h})),
            values.prop_map(|v| json!({ "values": v })),
        ],
        prop::sample::select(vec![None, Some("up"), Some("down"), Some("both")]),
    )
        .prop_map(|(p, mut a, c)| {
            a["param"] = json!(p);
            if let Some(c) = c {
                a["continuation"] = json!(c);
            }
            a
        });
    (
        prop::collection::vec(axis, 1..3),
        prop::option::of(prop::sample::select(vec![1.0, 0.5, 0.3, 0.1, 0.0371])),
        prop::option::of((1u32..12, any::<u64>(), -2.0f64..2.0, 0.0f64..1.0)),
    )
        .prop_map(|(mut sweep, refine, basins)| {
            let mut m = Map::new();
            // Refinement and basins take one plain axis (the validation tests cover the rest).
            if refine.is_some() || basins.is_some() {
                sweep.truncate(1);
                let axis = sweep[0].as_object_mut().unwrap();
                axis.remove("continuation");
                if basins.is_some() {
                    axis.insert("param".into(), json!("s"));
                }
            }
            if let Some(frac) = refine {
                let step = sweep[0]["step"].as_f64().unwrap_or(0.1);
                m.insert("refine".into(), json!({ "tolerance": step * frac }));
            }
            m.insert("sweep".into(), json!(sweep));
            if let Some((k, seed, lo, w)) = basins {
                m.insert(
                    "basins".into(),
                    json!({"samples": k, "seed": seed, "x0": [lo, lo + w], "ydot0": [lo, lo]}),
                );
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
            // The sweep kinds number their points consistently.
            let max = spec.max_index();
            prop_assert!(max >= count as u64, "{text}");
            let _ = spec.point((max - 1) as usize);
            let _ = spec.refine_midpoint(0, max - 1);
            for index in [0, count as u64 / 2, count as u64 - 1] {
                if let Some((chain, position)) = spec.chain_of(index) {
                    prop_assert_eq!(spec.chain(chain)[position as usize], index, "{}", text);
                }
                if let (Some(b), Some((i, j))) = (spec.basins(), spec.sample_of(index)) {
                    let ic = spec.point(index as usize).model.initial.as_array();
                    for (d, (_, r)) in b.ranges().iter().enumerate() {
                        if let Some([lo, hi]) = r {
                            prop_assert!(*lo <= ic[d] && ic[d] <= *hi, "{text}");
                        }
                    }
                    prop_assert_eq!(spec.point(j as usize).model.initial, spec.point(index as usize).model.initial);
                    prop_assert!(i < spec.sweep[0].len());
                }
            }
            // Accepted specs are fixed points of validation.
            let again = JobSpec::parse_with_limits(&spec.to_json(), &limits);
            prop_assert_eq!(again.as_ref().ok(), Some(&spec));
        }
    }

    #[test]
    fn sweep_kinds_number_their_points_consistently(v in kind_spec()) {
        let text = v.to_string();
        let Ok(spec) = JobSpec::parse(&text) else { return Ok(()) };
        let count = spec.point_count() as u64;
        // Continuation: the chains partition the indices.
        let mut seen = vec![false; count as usize];
        for chain in 0..spec.chain_count() {
            for (position, index) in spec.chain(chain).into_iter().enumerate() {
                prop_assert!(!seen[index as usize], "{text}");
                seen[index as usize] = true;
                prop_assert_eq!(spec.chain_of(index), Some((chain, position as u64)));
            }
        }
        prop_assert!(spec.chain_count() == 0 || seen.iter().all(|&s| s), "{text}");
        // Refinement: the indices are a bijection onto the lattice, in increasing value order.
        let max = spec.max_index();
        if spec.refine().is_some() {
            let mut by_position = vec![u64::MAX; max as usize];
            for index in 0..max {
                let q = spec.axis_position(index) as usize;
                prop_assert_eq!(by_position[q], u64::MAX, "{}", text);
                by_position[q] = index;
            }
            let values: Vec<f64> =
                by_position.iter().map(|&i| spec.axis_values(i as usize)[0].1).collect();
            prop_assert!(values.windows(2).all(|w| w[0] < w[1]), "{text}");
        } else {
            prop_assert_eq!(max, count);
        }
        // Basins: every value has the same K starts, inside the ranges.
        if let Some(b) = spec.basins() {
            let k = u64::from(b.samples);
            for index in 0..count {
                let (i, j) = spec.sample_of(index).unwrap();
                prop_assert_eq!(index, i as u64 * k + u64::from(j));
                let ic = spec.point(index as usize).model.initial;
                prop_assert_eq!(ic, spec.point(j as usize).model.initial);
                let [lo, hi] = b.x0.unwrap();
                prop_assert!(lo <= ic.x && ic.x <= hi, "{text}");
                prop_assert_eq!(ic.ydot, b.ydot0.unwrap()[0]);
            }
        }
        let again = JobSpec::parse(&spec.to_json());
        prop_assert_eq!(again.as_ref().ok(), Some(&spec));
    }

    #[test]
    fn arbitrary_text_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = JobSpec::parse(&text);
    }
}
