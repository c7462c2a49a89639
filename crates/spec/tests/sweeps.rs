//! The sweep kinds of issue 12 as the spec numbers them: initial conditions and their axes,
//! continuation chains, the refinement lattice, basin samples; their validation errors (each
//! naming its field) and their round trip through `to_json`.

use std::collections::BTreeSet;

use rotorsweep_kernel::{compute_point, InitialState};
use rotorsweep_spec::output::{
    csv_header, csv_header_for, csv_row, csv_row_tagged, params_json, point_json,
    point_json_tagged, point_params_from_json, PointTag,
};
use rotorsweep_spec::{
    splitmix64, AxisParam, Branch, Continuation, JobSpec, Limits, SpecError, MAX_CHAIN_POINTS,
};

fn parse(json: &str) -> JobSpec {
    JobSpec::parse(json).unwrap_or_else(|e| panic!("{json}: {e}"))
}

fn field_of(json: &str) -> String {
    let e: SpecError = JobSpec::parse(json).expect_err(json);
    assert!(!e.message.contains('\n'), "one line: {e}");
    assert!(!e.message.contains("  "), "no run of spaces: {e:?}");
    e.field
        .clone()
        .unwrap_or_else(|| panic!("{json}: no field in {e}"))
}

fn round_trip(spec: &JobSpec) {
    let again = parse(&spec.to_json());
    assert_eq!(&again, spec);
}

// ---- initial conditions ------------------------------------------------------------------

#[test]
fn model_initial_sets_the_start_and_defaults_to_rest() {
    let spec = parse(
        r#"{"model": {"initial": {"x": 0.5, "ydot": -0.25}},
            "sweep": [{"param": "s", "values": [1.0]}]}"#,
    );
    let p = spec.point(0);
    assert_eq!(
        p.model.initial,
        InitialState {
            x: 0.5,
            xdot: 0.0,
            y: 0.0,
            ydot: -0.25
        }
    );
    round_trip(&spec);
    let rest = parse(r#"{"sweep": [{"param": "s", "values": [1.0]}]}"#);
    assert!(rest.point(0).model.initial.is_rest());
    let empty = parse(r#"{"model": {"initial": {}}, "sweep": [{"param": "s", "values": [1.0]}]}"#);
    assert!(empty.point(0).model.initial.is_rest());
}

#[test]
fn a_two_axis_sweep_over_x0_and_y0_is_a_basin_map() {
    let spec = parse(
        r#"{"model": {"s": 2.0, "initial": {"xdot": 0.1}},
            "sweep": [{"param": "x0", "start": -1.0, "stop": 1.0, "step": 0.5},
                      {"param": "y0", "values": [-0.5, 0.5]}]}"#,
    );
    assert_eq!(spec.point_count(), 10);
    for index in 0..10 {
        let p = spec.point(index);
        let (x, y) = (-1.0 + (index / 2) as f64 * 0.5, [-0.5, 0.5][index % 2]);
        assert_eq!((p.model.initial.x, p.model.initial.y), (x, y));
        assert_eq!(p.model.initial.xdot, 0.1);
        assert_eq!(p.model.s, 2.0);
        assert_eq!(
            spec.axis_values(index),
            vec![(AxisParam::X0, x), (AxisParam::Y0, y)]
        );
    }
    let names: Vec<_> = [
        AxisParam::X0,
        AxisParam::Xdot0,
        AxisParam::Y0,
        AxisParam::Ydot0,
    ]
    .iter()
    .map(|p| (p.name(), p.symbol(), p.is_initial()))
    .collect();
    assert_eq!(
        names,
        [
            ("x0", "X0", true),
            ("xdot0", "X'0", true),
            ("y0", "Y0", true),
            ("ydot0", "Y'0", true)
        ]
    );
    // apply and value are inverse on every axis.
    for p in AxisParam::ALL {
        let mut m = spec.point(0).model;
        p.apply(&mut m, 0.375);
        assert_eq!(p.value(&m), 0.375, "{}", p.name());
    }
}

#[test]
fn params_json_has_initial_only_off_rest_and_reads_it_back() {
    let rest = parse(r#"{"sweep": [{"param": "s", "values": [1.0]}]}"#).point(0);
    assert!(params_json(&rest).get("initial").is_none());
    let mut moved = rest;
    moved.model.initial = InitialState {
        x: 0.1,
        xdot: -0.0,
        y: 3e-17,
        ydot: 2.5,
    };
    let v = params_json(&moved);
    assert_eq!(v["initial"]["x"], 0.1);
    let back = point_params_from_json(&v).unwrap();
    assert_eq!(
        back.model.initial.as_array().map(f64::to_bits),
        moved.model.initial.as_array().map(f64::to_bits)
    );
    assert!(point_params_from_json(&params_json(&rest))
        .unwrap()
        .model
        .initial
        .is_rest());
}

// ---- continuation ------------------------------------------------------------------------

/// Every index of the job once, chains in the direction of their branch along the axis.
fn check_chains(spec: &JobSpec) {
    let (axis, c) = spec.continuation().expect("a continuation job");
    let count = spec.point_count() as u64;
    let mut seen = BTreeSet::new();
    for chain in 0..spec.chain_count() {
        let indices = spec.chain(chain);
        assert_eq!(indices.len(), spec.sweep[axis].len());
        let branch = spec.branch(indices[0]).unwrap();
        let values: Vec<f64> = indices
            .iter()
            .map(|&i| spec.axis_values(i as usize)[axis].1)
            .collect();
        for w in values.windows(2) {
            match branch {
                Branch::Up => assert!(w[0] < w[1], "{values:?}"),
                Branch::Down => assert!(w[0] > w[1], "{values:?}"),
            }
        }
        // The other axis stays put along a chain.
        if spec.sweep.len() == 2 {
            let other = 1 - axis;
            let o: BTreeSet<u64> = indices
                .iter()
                .map(|&i| spec.axis_values(i as usize)[other].1.to_bits())
                .collect();
            assert_eq!(o.len(), 1);
        }
        for (position, &index) in indices.iter().enumerate() {
            assert_eq!(spec.chain_of(index), Some((chain, position as u64)));
            assert_eq!(spec.chain_index(chain, position as u64), Some(index));
            assert_eq!(spec.branch(index), Some(branch));
            assert!(seen.insert(index), "index {index} in two chains");
        }
    }
    assert_eq!(seen, (0..count).collect::<BTreeSet<_>>());
    assert_eq!(spec.chain_of(count), None);
    assert_eq!(spec.branch(count), None);
    assert!(spec.chain(spec.chain_count()).is_empty());
    assert_eq!(spec.chain_index(spec.chain_count(), 0), None);
    assert_eq!(spec.chain_index(0, spec.chain(0).len() as u64), None);
    let branches = if c == Continuation::Both { 2 } else { 1 };
    assert_eq!(spec.point_count(), spec.grid_count() * branches);
}

#[test]
fn chains_cover_every_index_once_in_order_up_down_and_both() {
    for c in ["up", "down", "both"] {
        let spec = parse(&format!(
            r#"{{"sweep": [{{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.25,
                "continuation": "{c}"}}]}}"#
        ));
        assert_eq!(spec.continuation().unwrap().0, 0);
        check_chains(&spec);
        match c {
            "up" => assert_eq!(spec.chain(0), vec![0, 1, 2, 3, 4]),
            "down" => assert_eq!(spec.chain(0), vec![4, 3, 2, 1, 0]),
            _ => {
                assert_eq!(spec.chain_count(), 2);
                assert_eq!(spec.chain(0), vec![0, 1, 2, 3, 4]);
                assert_eq!(spec.chain(1), vec![9, 8, 7, 6, 5]);
                // The down branch is the same grid points as the up branch.
                for i in 0..5 {
                    assert_eq!(spec.point(i), spec.point(i + 5));
                    assert_eq!(spec.branch(i as u64), Some(Branch::Up));
                    assert_eq!(spec.branch(i as u64 + 5), Some(Branch::Down));
                }
            }
        }
    }
}

#[test]
fn chains_with_a_second_axis_on_either_side() {
    for (first, second) in [
        (
            r#"{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5, "continuation": "both"}"#,
            r#"{"param": "alpha", "values": [0.5, 0.8, 1.1, 1.4]}"#,
        ),
        (
            r#"{"param": "alpha", "values": [0.5, 0.8, 1.1, 1.4]}"#,
            r#"{"param": "s", "values": [1.0, 1.5, 2.0], "continuation": "down"}"#,
        ),
    ] {
        let spec = parse(&format!(r#"{{"sweep": [{first}, {second}]}}"#));
        check_chains(&spec);
        assert_eq!(
            spec.chain_count(),
            if first.contains("both") { 8 } else { 4 }
        );
    }
    let spec = parse(
        r#"{"sweep": [{"param": "alpha", "values": [0.5, 0.8]},
                      {"param": "s", "values": [1.0, 1.5, 2.0], "continuation": "up"}]}"#,
    );
    assert_eq!(spec.chain(1), vec![3, 4, 5]);
}

#[test]
fn plain_jobs_have_no_chains_branches_or_tags() {
    let spec = parse(r#"{"sweep": [{"param": "s", "values": [1.0, 2.0]}]}"#);
    assert_eq!(spec.continuation(), None);
    assert_eq!(spec.chain_count(), 0);
    assert_eq!(spec.chain_of(0), None);
    assert_eq!(spec.branch(0), None);
    assert_eq!(spec.sample_of(0), None);
    assert_eq!(spec.point_tag(0), PointTag::default());
    assert_eq!(spec.max_index(), 2);
    assert_eq!(csv_header_for(&spec), csv_header());
}

#[test]
fn point_objects_and_csv_rows_carry_branch_and_sample_only_when_tagged() {
    let spec = parse(
        r#"{"numerics": {"steps_per_period": 16, "discard": 1, "keep": 2},
            "sweep": [{"param": "s", "values": [1.0, 2.0], "continuation": "both"}]}"#,
    );
    let p = spec.point(3);
    let r = compute_point(&p);
    let plain = point_json(3, &p, &r);
    assert_eq!(point_json_tagged(3, &p, &r, PointTag::default()), plain);
    let tagged = point_json_tagged(3, &p, &r, spec.point_tag(3));
    assert_eq!(tagged["branch"], "down");
    let mut without = tagged.clone();
    without.as_object_mut().unwrap().remove("branch");
    assert_eq!(without, plain);
    assert_eq!(csv_header_for(&spec), format!("{},branch", csv_header()));
    assert_eq!(
        csv_row_tagged(3, &p, Some(&r), spec.point_tag(3)),
        format!("{},down", csv_row(3, &p, Some(&r)))
    );
    let basins = parse(
        r#"{"sweep": [{"param": "s", "values": [1.0, 2.0]}],
            "basins": {"samples": 3, "seed": 7, "x0": [-1.0, 1.0]}}"#,
    );
    let tag = basins.point_tag(5);
    assert_eq!(
        tag,
        PointTag {
            branch: None,
            sample: Some(2)
        }
    );
    assert_eq!(point_json_tagged(5, &p, &r, tag)["sample"], 2);
    assert_eq!(csv_header_for(&basins), format!("{},sample", csv_header()));
}

// ---- refinement --------------------------------------------------------------------------

fn refined(preset_or_sweep: &str, tolerance: f64) -> JobSpec {
    parse(&format!(
        r#"{{{preset_or_sweep}, "refine": {{"tolerance": {tolerance:?}}}}}"#
    ))
}

/// The lattice is a bijection of the indices below max_index, monotone in axis order, with
/// the grid's points bitwise at multiples of M.
fn check_lattice(spec: &JobSpec, m: u64) {
    let n = spec.point_count() as u64;
    assert_eq!(spec.refine_steps(), Some(m));
    let max = spec.max_index();
    assert_eq!(max, n + (n - 1) * (m - 1));
    let mut positions = vec![u64::MAX; max as usize];
    for index in 0..max {
        let q = spec.axis_position(index);
        assert!(q <= (n - 1) * m);
        assert_eq!(positions[q as usize], u64::MAX, "position {q} twice");
        positions[q as usize] = index;
        if index < n {
            assert_eq!(q, index * m, "grid point {index}");
            assert_eq!(spec.point(index as usize), {
                let plain = JobSpec {
                    refine: None,
                    ..spec.clone()
                };
                plain.point(index as usize)
            });
        }
    }
    let grid = &spec.sweep[0];
    let mut last = f64::NEG_INFINITY;
    for (q, &index) in positions.iter().enumerate() {
        assert_ne!(index, u64::MAX, "position {q} has no index");
        let v = spec.axis_values(index as usize)[0].1;
        assert_eq!(spec.point(index as usize).model.s, v);
        assert_eq!(spec.lattice_value(q as u64).to_bits(), v.to_bits());
        if (q as u64).is_multiple_of(m) {
            assert_eq!(v.to_bits(), grid.value(q / m as usize).to_bits());
        }
        assert!(v > last, "position {q}: {v} after {last}");
        // Within a sub-step's rounding of the ideal lattice.
        let ideal = grid.start.unwrap() + q as f64 * grid.step.unwrap() / m as f64;
        assert!(
            (v - ideal).abs() <= 1e-12 * ideal.abs().max(1.0),
            "{v} vs {ideal}"
        );
        last = v;
    }
}

#[test]
fn refinement_lattice_of_fig1_at_1e_4_and_0_001() {
    let spec = refined(r#""preset": "fig1""#, 1e-4);
    check_lattice(&spec, 30);
    let spec = refined(r#""preset": "fig1""#, 0.001);
    check_lattice(&spec, 3);
    assert_eq!(spec.point_count(), 1467);
}

#[test]
fn refinement_steps_are_robust_to_a_quotient_just_past_an_integer() {
    assert_eq!(0.07 / 0.0007, 100.00000000000001);
    let spec = refined(
        r#""sweep": [{"param": "s", "start": 1.0, "stop": 1.35, "step": 0.07}]"#,
        0.0007,
    );
    check_lattice(&spec, 100);
    assert_eq!(0.003 / 0.0003, 10.000000000000002);
    check_lattice(&refined(r#""preset": "fig1""#, 0.0003), 10);
    let exact = refined(
        r#""sweep": [{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5}]"#,
        0.5,
    );
    assert_eq!(exact.refine_steps(), Some(1));
    assert_eq!(exact.max_index(), 3);
    assert_eq!(exact.refine_midpoint(0, 1), None);
}

#[test]
fn midpoints_bisect_until_one_lattice_step() {
    let spec = refined(
        r#""sweep": [{"param": "s", "start": 1.0, "stop": 3.0, "step": 1.0}]"#,
        0.125,
    );
    assert_eq!(spec.refine_steps(), Some(8));
    // Bisect the bracket (0, 1) towards its lower end, then towards its upper end.
    let (mut lo, mut hi) = (0u64, 1u64);
    let mut steps = 0;
    while let Some(mid) = spec.refine_midpoint(lo, hi) {
        let (ql, qm, qh) = (
            spec.axis_position(lo),
            spec.axis_position(mid),
            spec.axis_position(hi),
        );
        assert_eq!(qm, (ql + qh) / 2);
        assert_eq!(spec.refine_midpoint(hi, lo), Some(mid), "either order");
        if steps % 2 == 0 {
            hi = mid;
        } else {
            lo = mid;
        }
        steps += 1;
    }
    assert_eq!(steps, 3, "8 sub-steps bisect in 3");
    assert_eq!(spec.axis_position(hi) - spec.axis_position(lo), 1);
    let width = spec.axis_values(hi as usize)[0].1 - spec.axis_values(lo as usize)[0].1;
    assert!(width <= 0.125);
    // A bracket over a grid point bisects onto it.
    assert_eq!(spec.refine_midpoint(0, 2), Some(1));
    assert_eq!(spec.refine_midpoint(0, spec.max_index()), None);
    let plain = parse(r#"{"sweep": [{"param": "s", "values": [1.0, 2.0, 3.0]}]}"#);
    assert_eq!(plain.refine_midpoint(0, 2), None);
    assert_eq!(plain.axis_position(2), 2);
}

// ---- basins ------------------------------------------------------------------------------

fn basins(seed: u64) -> JobSpec {
    parse(&format!(
        r#"{{"model": {{"initial": {{"ydot": 0.75}}}},
            "sweep": [{{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.25}}],
            "basins": {{"samples": 16, "seed": {seed}, "x0": [-1.0, 1.0], "y0": [0.5, 0.5],
                        "xdot0": [0.0, 2.0]}}}}"#
    ))
}

#[test]
fn splitmix64_is_the_reference_generator() {
    // The sequential form of the generator (state += gamma, then mix) beside the random-access
    // one; and its published first output from seed 0.
    let mut state = 12345u64;
    for k in 1..100 {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        assert_eq!(splitmix64(12345, k), z ^ (z >> 31));
    }
    assert_eq!(splitmix64(0, 1), 0xE220_A839_7B1D_CDAF);
}

#[test]
fn basin_samples_share_their_starts_across_values() {
    let spec = basins(42);
    assert_eq!(spec.point_count(), 5 * 16);
    for index in 0..spec.point_count() {
        let (i, j) = spec.sample_of(index as u64).unwrap();
        assert_eq!((i, j), (index / 16, (index % 16) as u32));
        let p = spec.point(index);
        assert_eq!(p.model.s, 1.0 + i as f64 * 0.25);
        assert_eq!(spec.axis_values(index), vec![(AxisParam::S, p.model.s)]);
        let first = spec.point(j as usize).model.initial;
        assert_eq!(p.model.initial, first, "sample {j} at value {i}");
        let ic = p.model.initial;
        assert!((-1.0..=1.0).contains(&ic.x) && (0.0..=2.0).contains(&ic.xdot));
        assert_eq!((ic.y, ic.ydot), (0.5, 0.75));
    }
    assert_eq!(spec.sample_of(80), None);
    let starts: BTreeSet<u64> = (0..16)
        .map(|j| spec.point(j).model.initial.x.to_bits())
        .collect();
    assert_eq!(starts.len(), 16, "distinct starts");
    // Reproducible, and another seed gives other starts.
    assert_eq!(basins(42).point(7), spec.point(7));
    let other = basins(43);
    assert!((0..16).all(|j| other.point(j).model.initial.x != spec.point(j).model.initial.x));
    round_trip(&spec);
}

// ---- validation --------------------------------------------------------------------------

const GRID: &str = r#"{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5}"#;

#[test]
fn every_bad_combination_names_its_field() {
    let cases: Vec<(String, &str)> = vec![
        (
            format!(r#"{{"model": {{"initial": {{"x": 1.0, "z": 2}}}}, "sweep": [{GRID}]}}"#),
            "model.initial.z",
        ),
        (
            r#"{"sweep": [{"param": "s", "values": [1.0], "continuation": "sideways"}]}"#.into(),
            "sweep[0].continuation",
        ),
        (
            r#"{"sweep": [{"param": "s", "values": [1.0, 2.0], "continuation": "up"},
                          {"param": "alpha", "values": [0.5], "continuation": "down"}]}"#
                .into(),
            "sweep[1].continuation",
        ),
        (
            r#"{"sweep": [{"param": "x0", "values": [0.0, 1.0], "continuation": "up"}]}"#.into(),
            "sweep[0].continuation",
        ),
        (
            r#"{"sweep": [{"param": "s", "values": [2.0, 1.0], "continuation": "up"}]}"#.into(),
            "sweep[0].values[1]",
        ),
        (
            r#"{"numerics": {"operator": "gl"},
                "sweep": [{"param": "s", "values": [1.0], "continuation": "both"}]}"#
                .into(),
            "numerics.memory",
        ),
        (
            r#"{"sweep": [{"param": "s", "start": 1.0, "stop": 1.0, "step": 1e-5,
                           "continuation": "up"}]}"#
                .replace("\"stop\": 1.0", "\"stop\": 1.5"),
            "sweep[0].continuation",
        ),
        (
            r#"{"sweep": [{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5,
                           "continuation": "up"}], "refine": {"tolerance": 0.1}}"#
                .into(),
            "refine",
        ),
        (
            r#"{"sweep": [{"param": "s", "values": [1.0], "continuation": "up"}],
                "basins": {"samples": 2, "x0": [0.0, 1.0]}}"#
                .into(),
            "basins",
        ),
        (
            format!(r#"{{"sweep": [{GRID}, {{"param": "alpha", "values": [0.5]}}], "refine": {{"tolerance": 0.1}}}}"#),
            "refine",
        ),
        (
            r#"{"sweep": [{"param": "s", "values": [1.0, 2.0]}], "refine": {"tolerance": 0.1}}"#
                .into(),
            "refine",
        ),
        (format!(r#"{{"sweep": [{GRID}], "refine": {{"tolerance": 0.0}}}}"#), "refine.tolerance"),
        (format!(r#"{{"sweep": [{GRID}], "refine": {{"tolerance": 0.6}}}}"#), "refine.tolerance"),
        (format!(r#"{{"sweep": [{GRID}], "refine": {{"tolerance": 1e-7}}}}"#), "refine.tolerance"),
        (format!(r#"{{"sweep": [{GRID}], "refine": {{"tol": 0.1}}}}"#), "refine.tol"),
        (format!(r#"{{"sweep": [{GRID}], "refine": {{"tolerance": 0.1, "jump": 0.0}}}}"#), "refine.jump"),
        (format!(r#"{{"sweep": [{GRID}], "refine": {{"tolerance": 0.1, "jump": -0.5}}}}"#), "refine.jump"),
        (format!(r#"{{"sweep": [{GRID}], "refine": {{"tolerance": 0.1, "jump": "big"}}}}"#), "refine.jump"),
        (
            r#"{"preset": "fig1", "refine": {"tolerance": 1e-5, "jump": 0.2}}"#.into(),
            "refine.jump",
        ),
        (
            format!(r#"{{"sweep": [{GRID}], "refine": {{"tolerance": 0.1}}, "basins": {{"samples": 2, "x0": [0.0, 1.0]}}}}"#),
            "refine",
        ),
        (format!(r#"{{"sweep": [{GRID}], "basins": {{"samples": 0, "x0": [0.0, 1.0]}}}}"#), "basins.samples"),
        (format!(r#"{{"sweep": [{GRID}], "basins": {{"samples": 4097, "x0": [0.0, 1.0]}}}}"#), "basins.samples"),
        (format!(r#"{{"sweep": [{GRID}], "basins": {{"samples": 4}}}}"#), "basins"),
        (format!(r#"{{"sweep": [{GRID}], "basins": {{"samples": 4, "y0": [1.0, 0.0]}}}}"#), "basins.y0"),
        (format!(r#"{{"sweep": [{GRID}], "basins": {{"samples": 4, "ydot0": [-1e308, 1e308]}}}}"#), "basins.ydot0"),
        (format!(r#"{{"sweep": [{GRID}], "basins": {{"samples": 4, "x0": [0.0]}}}}"#), "basins.x0"),
        (format!(r#"{{"sweep": [{GRID}], "basins": {{"samples": 4, "x1": [0.0, 1.0]}}}}"#), "basins.x1"),
        (
            r#"{"sweep": [{"param": "y0", "values": [0.0]}], "basins": {"samples": 4, "x0": [0.0, 1.0]}}"#.into(),
            "sweep[0].param",
        ),
        (
            format!(r#"{{"sweep": [{GRID}, {{"param": "alpha", "values": [0.5]}}], "basins": {{"samples": 4, "x0": [0.0, 1.0]}}}}"#),
            "basins",
        ),
        (
            r#"{"sweep": [{"param": "s", "start": 0.1, "stop": 4.5, "step": 0.003}],
                "basins": {"samples": 4096, "x0": [0.0, 1.0]}}"#
                .into(),
            "basins.samples",
        ),
    ];
    for (json, field) in cases {
        assert_eq!(field_of(&json), field, "{json}");
    }
}

#[test]
fn chain_length_follows_the_limit() {
    let json = r#"{"sweep": [{"param": "s", "start": 1.0, "stop": 1.099, "step": 0.001,
                              "continuation": "up"}]}"#;
    let limits = Limits {
        max_chain_points: 99,
        ..Limits::default()
    };
    let e = JobSpec::parse_with_limits(json, &limits).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("sweep[0].continuation"), "{e}");
    let limits = Limits {
        max_chain_points: 100,
        ..Limits::default()
    };
    assert!(JobSpec::parse_with_limits(json, &limits).is_ok());
    assert_eq!(Limits::default().max_chain_points, MAX_CHAIN_POINTS);
}

#[test]
fn new_fields_round_trip_through_to_json() {
    for json in [
        r#"{"model": {"initial": {"x": 0.25, "y": -1e-3}},
            "sweep": [{"param": "alpha", "values": [0.5, 0.9]},
                      {"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5,
                       "continuation": "both"}]}"#,
        r#"{"preset": "fig1", "refine": {"tolerance": 1e-4}}"#,
        r#"{"sweep": [{"param": "f", "values": [0.1, 0.2]}],
            "basins": {"samples": 9, "seed": 18446744073709551615, "ydot0": [-0.5, 0.5]}}"#,
        r#"{"sweep": [{"param": "ydot0", "start": -1.0, "stop": 1.0, "step": 0.5}]}"#,
    ] {
        let spec = parse(json);
        round_trip(&spec);
        let v: serde_json::Value = serde_json::from_str(&spec.to_json()).unwrap();
        let again = parse(&v.to_string());
        assert_eq!(again.max_index(), spec.max_index());
        assert_eq!(again.point(1), spec.point(1));
    }
}
