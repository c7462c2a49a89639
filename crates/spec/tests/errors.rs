//! Every class of bad input gives its error kind and names the field at fault.

use rotorsweep_spec::{JobSpec, SpecError, SpecErrorKind};

const SWEEP: &str = r#""sweep": [{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5}]"#;

fn err(json: &str) -> SpecError {
    JobSpec::parse(json).expect_err(&format!("expected an error for {json}"))
}

fn expect(json: &str, kind: SpecErrorKind, field: Option<&str>) -> SpecError {
    let e = err(json);
    assert_eq!(e.kind, kind, "{json}: {e}");
    assert_eq!(e.field.as_deref(), field, "{json}: {e}");
    assert!(!e.message.contains('\n'), "message is one line: {e}");
    e
}

fn with_model(model: &str) -> String {
    format!(r#"{{"model": {model}, {SWEEP}}}"#)
}

fn with_numerics(numerics: &str) -> String {
    format!(r#"{{"numerics": {numerics}, {SWEEP}}}"#)
}

fn with_sweep(sweep: &str) -> String {
    format!(r#"{{"sweep": {sweep}}}"#)
}

#[test]
fn a_valid_spec_parses() {
    let spec = JobSpec::parse(&format!("{{{SWEEP}}}")).unwrap();
    assert_eq!(spec.point_count(), 3);
}

#[test]
fn malformed_json_is_a_syntax_error_with_line_and_column() {
    let e = expect("{\n \"sweep\": [", SpecErrorKind::Syntax, None);
    assert!(e.message.contains("line 2"), "{e}");
    assert!(e.message.contains("column"), "{e}");
    expect("", SpecErrorKind::Syntax, None);
    expect("[1, 2]", SpecErrorKind::Syntax, None);
}

#[test]
fn a_number_too_large_for_f64_is_a_syntax_error() {
    // JSON cannot hold NaN or infinity; 1e999 is the nearest thing, and serde_json refuses it.
    let e = expect(
        &with_model(r#"{"alpha": 1e999}"#),
        SpecErrorKind::Syntax,
        None,
    );
    assert!(e.message.contains("number out of range"), "{e}");
    assert!(e.message.contains("column"), "{e}");
}

#[test]
fn unknown_field_at_the_top_names_it() {
    let e = expect(
        &format!(r#"{{"nmae": "x", {SWEEP}}}"#),
        SpecErrorKind::Syntax,
        Some("nmae"),
    );
    assert!(e.message.contains("unknown field `nmae`"), "{e}");
    assert_eq!(e.code(), "invalid_json");
}

#[test]
fn unknown_field_nested_names_its_path() {
    expect(
        &with_model(r#"{"alpah": 0.5}"#),
        SpecErrorKind::Syntax,
        Some("model.alpah"),
    );
    expect(
        &with_model(r#"{"physical": {"m": 30}}"#),
        SpecErrorKind::Syntax,
        Some("model.physical.m"),
    );
    expect(
        &with_numerics(r#"{"steps": 100}"#),
        SpecErrorKind::Syntax,
        Some("numerics.steps"),
    );
    expect(
        &with_sweep(r#"[{"param": "s", "values": [1], "stpe": 1}]"#),
        SpecErrorKind::Syntax,
        Some("sweep[0].stpe"),
    );
}

#[test]
fn wrong_types_name_the_field() {
    expect(
        &with_model(r#"{"alpha": "half"}"#),
        SpecErrorKind::Syntax,
        Some("model.alpha"),
    );
    expect(
        &with_numerics(r#"{"keep": -1}"#),
        SpecErrorKind::Syntax,
        Some("numerics.keep"),
    );
    expect(
        &with_numerics(r#"{"order": 2.5}"#),
        SpecErrorKind::Syntax,
        Some("numerics.order"),
    );
    expect(
        &with_sweep(r#"[{"param": "s", "values": [1.0, 2.0, 3.0, "4"]}]"#),
        SpecErrorKind::Syntax,
        Some("sweep[0].values[3]"),
    );
    expect(
        &with_sweep(r#"[{"param": "kappa", "values": [1.0]}]"#),
        SpecErrorKind::Syntax,
        Some("sweep[0].param"),
    );
    expect(
        &with_sweep(r#"[{"values": [1.0]}]"#),
        SpecErrorKind::Syntax,
        Some("sweep[0].param"),
    );
    expect(
        r#"{"sweep": {"param": "s"}}"#,
        SpecErrorKind::Syntax,
        Some("sweep"),
    );
}

#[test]
fn alpha_out_of_range_names_the_range() {
    let e = expect(
        &with_model(r#"{"alpha": 2.5}"#),
        SpecErrorKind::OutOfRange,
        Some("model.alpha"),
    );
    assert_eq!(e.to_string(), "model.alpha: must be in (0, 2), got 2.5");
    assert_eq!(e.code(), "out_of_range");
    expect(
        &with_model(r#"{"alpha": 0}"#),
        SpecErrorKind::OutOfRange,
        Some("model.alpha"),
    );
    expect(
        &with_model(r#"{"alpha": 2.0}"#),
        SpecErrorKind::OutOfRange,
        Some("model.alpha"),
    );
    expect(
        &with_sweep(r#"[{"param": "alpha", "values": [0.5, 1.0, 2.0]}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0].values[2]"),
    );
    // Only the grid's last value (1.8) counts, not the stop past it...
    assert!(JobSpec::parse(&with_sweep(
        r#"[{"param": "alpha", "start": 0.4, "stop": 2.1, "step": 0.7}]"#
    ))
    .is_ok());
    // ...but a grid whose last value leaves (0, 2) is refused at its stop.
    expect(
        &with_sweep(r#"[{"param": "alpha", "start": 0.5, "stop": 2.0, "step": 0.5}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0].stop"),
    );
    expect(
        &with_sweep(r#"[{"param": "alpha", "start": 0.0, "stop": 1.0, "step": 0.5}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0].start"),
    );
}

#[test]
fn s_must_be_positive() {
    let e = expect(
        &with_model(r#"{"s": 0}"#),
        SpecErrorKind::OutOfRange,
        Some("model.s"),
    );
    assert!(e.message.contains("> 0"), "{e}");
    expect(
        &with_model(r#"{"s": -1.5}"#),
        SpecErrorKind::OutOfRange,
        Some("model.s"),
    );
    expect(
        &with_sweep(r#"[{"param": "s", "start": 0, "stop": 1, "step": 0.5}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0].start"),
    );
    expect(
        &with_sweep(r#"[{"param": "s", "values": [1, -1]}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0].values[1]"),
    );
}

#[test]
fn other_model_ranges() {
    for (model, field) in [
        (r#"{"beta": -0.1}"#, "model.beta"),
        (r#"{"zeta": -0.1}"#, "model.zeta"),
        (r#"{"kappa": -1}"#, "model.kappa"),
        (r#"{"f": -0.05}"#, "model.f"),
        (r#"{"damping_scale": "exact"}"#, "model.damping_scale"),
        (r#"{"physical": {"M": 0}}"#, "model.physical.M"),
        (r#"{"physical": {"k": -5}}"#, "model.physical.k"),
        (r#"{"physical": {"delta": 0}}"#, "model.physical.delta"),
        (r#"{"physical": {"g": -9.8}}"#, "model.physical.g"),
        (
            r#"{"physical": {"kc": 1e308, "k": 1e-308}}"#,
            "model.physical",
        ),
    ] {
        expect(&with_model(model), SpecErrorKind::OutOfRange, Some(field));
    }
    // Zero gravity, zero damping, zero friction are allowed.
    JobSpec::parse(&with_model(
        r#"{"physical": {"g": 0, "c": 0}, "f": 0, "beta": 0, "G": -1}"#,
    ))
    .unwrap();
    for (axis, field) in [
        (r#"{"param": "beta", "values": [-1]}"#, "sweep[0].values[0]"),
        (
            r#"{"param": "zeta", "start": -0.1, "stop": 0.1, "step": 0.1}"#,
            "sweep[0].start",
        ),
        (
            r#"{"param": "f", "values": [0.1, -0.1]}"#,
            "sweep[0].values[1]",
        ),
    ] {
        expect(
            &with_sweep(&format!("[{axis}]")),
            SpecErrorKind::OutOfRange,
            Some(field),
        );
    }
}

#[test]
fn non_finite_numbers_are_refused_by_validate() {
    // JSON cannot carry them, but a spec built in code can.
    let mut spec = JobSpec::parse(&format!("{{{SWEEP}}}")).unwrap();
    spec.model.zeta = Some(f64::NAN);
    let e = spec.clone().validate(1000).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("model.zeta"));
    assert!(e.message.contains("finite"), "{e}");
    spec.model.zeta = None;
    spec.model.G = Some(f64::INFINITY);
    let e = spec.clone().validate(1000).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("model.G"));
    spec.model.G = None;
    spec.sweep[0].step = Some(f64::NAN);
    let e = spec.validate(1000).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("sweep[0].step"));
}

#[test]
fn numerics_ranges() {
    let e = expect(
        &with_numerics(r#"{"steps_per_period": 7}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.steps_per_period"),
    );
    assert!(e.message.contains(">= 8"), "{e}");
    JobSpec::parse(&with_numerics(r#"{"steps_per_period": 8}"#)).unwrap();
    expect(
        &with_numerics(r#"{"keep": 0}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.keep"),
    );
    expect(
        &with_numerics(r#"{"order": 0}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.order"),
    );
    expect(
        &with_numerics(r#"{"order": 65}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.order"),
    );
    expect(
        &with_numerics(r#"{"operator": "euler"}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.operator"),
    );
    expect(
        &with_numerics(r#"{"operator": "gl", "memory": 0}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.memory"),
    );
    expect(
        &with_numerics(r#"{"memory": 100}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.memory"),
    );
    expect(
        &with_numerics(r#"{"operator": "gl", "order": 10}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.order"),
    );
    expect(
        &with_numerics(r#"{"divergence_radius": 1}"#),
        SpecErrorKind::OutOfRange,
        Some("numerics.divergence_radius"),
    );
    // docs/api.md's example writes "memory": null with the default operator.
    JobSpec::parse(&with_numerics(
        r#"{"operator": "cfe-euler", "memory": null}"#,
    ))
    .unwrap();
    JobSpec::parse(&with_numerics(r#"{"operator": "gl", "memory": 500}"#)).unwrap();
    expect(
        &with_numerics(
            r#"{"discard": 4294967295, "keep": 4294967295, "steps_per_period": 4294967295}"#,
        ),
        SpecErrorKind::OutOfRange,
        Some("numerics"),
    );
}

#[test]
fn step_must_be_positive() {
    for step in ["0", "-0.1"] {
        let e = expect(
            &with_sweep(&format!(
                r#"[{{"param": "s", "start": 1, "stop": 2, "step": {step}}}]"#
            )),
            SpecErrorKind::OutOfRange,
            Some("sweep[0].step"),
        );
        assert!(e.message.contains("> 0"), "{e}");
    }
}

#[test]
fn stop_below_start_is_refused() {
    let e = expect(
        &with_sweep(r#"[{"param": "s", "start": 2, "stop": 1, "step": 0.1}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0].stop"),
    );
    assert!(e.message.contains(">= start"), "{e}");
}

#[test]
fn an_axis_is_a_grid_or_a_list_not_both_nor_neither() {
    expect(
        &with_sweep(r#"[{"param": "s", "start": 1, "stop": 2, "step": 0.5, "values": [1]}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0]"),
    );
    expect(
        &with_sweep(r#"[{"param": "s"}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0]"),
    );
    expect(
        &with_sweep(r#"[{"param": "s", "start": 1, "stop": 2}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0].step"),
    );
    expect(
        &with_sweep(r#"[{"param": "s", "values": []}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[0].values"),
    );
}

#[test]
fn one_or_two_axes_over_distinct_parameters() {
    expect(
        &with_sweep(
            r#"[{"param": "s", "values": [1]}, {"param": "alpha", "values": [0.5]},
                {"param": "beta", "values": [0.5]}]"#,
        ),
        SpecErrorKind::OutOfRange,
        Some("sweep"),
    );
    let e = expect(
        &with_sweep(r#"[{"param": "s", "values": [1]}, {"param": "s", "values": [2]}]"#),
        SpecErrorKind::OutOfRange,
        Some("sweep[1].param"),
    );
    assert!(e.message.contains("different"), "{e}");
    expect("{}", SpecErrorKind::Syntax, Some("sweep"));
    expect(r#"{"sweep": []}"#, SpecErrorKind::Syntax, Some("sweep"));
}

#[test]
fn too_many_points_gives_count_and_limit() {
    let json = with_sweep(
        r#"[{"param": "s", "start": 0.1, "stop": 4.5, "step": 0.003},
            {"param": "alpha", "values": [0.5, 0.8]}]"#,
    );
    let e = JobSpec::parse_with_limit(&json, 2000).unwrap_err();
    assert_eq!(e.kind, SpecErrorKind::TooManyPoints);
    assert_eq!(e.field.as_deref(), Some("sweep"));
    assert!(e.message.contains("2934"), "{e}");
    assert!(e.message.contains("2000"), "{e}");
    assert_eq!(e.code(), "too_many_points");
    assert_eq!(
        JobSpec::parse_with_limit(&json, 2934)
            .unwrap()
            .point_count(),
        2934
    );
}

#[test]
fn an_astronomical_grid_is_counted_without_allocating_or_wrapping() {
    // 1e300 values per axis: the product overflows every integer type, and must not wrap.
    let json = with_sweep(
        r#"[{"param": "s", "start": 1, "stop": 1e290, "step": 1e-10},
            {"param": "beta", "start": 0, "stop": 1e290, "step": 1e-10}]"#,
    );
    let e = err(&json);
    assert_eq!(e.kind, SpecErrorKind::TooManyPoints, "{e}");
    // 2^32 + 1001 times 2^32 points: more than u64 holds.
    let json = with_sweep(
        r#"[{"param": "s", "start": 1, "stop": 4294968296, "step": 1},
            {"param": "beta", "start": 0, "stop": 4294967295, "step": 1}]"#,
    );
    assert_eq!(err(&json).kind, SpecErrorKind::TooManyPoints);
}

#[test]
fn unknown_preset() {
    let e = expect(
        r#"{"preset": "fig99"}"#,
        SpecErrorKind::UnknownPreset,
        Some("preset"),
    );
    assert!(e.message.contains("fig1"), "lists the known presets: {e}");
    assert_eq!(e.code(), "unknown_preset");
}

#[test]
fn a_point_that_would_run_for_hours_is_refused() {
    // 1e9 steps a point: (10,000 + 90,000) periods of 10,000 steps.
    let e = expect(
        r#"{"numerics": {"steps_per_period": 10000, "discard": 10000, "keep": 90000},
            "sweep": [{"param": "s", "values": [1.0]}]}"#,
        SpecErrorKind::OutOfRange,
        Some("numerics"),
    );
    assert!(e.message.contains("at most"), "{e}");
    // Full-memory GL is quadratic in the steps: the paper's 75,000 pass, 20 times that not.
    let ok = r#"{"numerics": {"operator": "gl"}, "sweep": [{"param": "s", "values": [1.0]}]}"#;
    assert!(JobSpec::parse(ok).is_ok());
    expect(
        r#"{"numerics": {"operator": "gl", "keep": 2950},
            "sweep": [{"param": "s", "values": [1.0]}]}"#,
        SpecErrorKind::OutOfRange,
        Some("numerics.memory"),
    );
    let with_memory = r#"{"numerics": {"operator": "gl", "keep": 2950, "memory": 5000},
        "sweep": [{"param": "s", "values": [1.0]}]}"#;
    assert!(JobSpec::parse(with_memory).is_ok());
}

#[test]
fn priority_is_an_integer_in_its_range() {
    let sweep = r#""sweep": [{"param": "s", "values": [1.0]}]"#;
    let ok = rotorsweep_spec::JobSpec::parse(&format!(r#"{{"priority": -7, {sweep}}}"#)).unwrap();
    assert_eq!(ok.priority, -7);
    // Round-trips through the stored JSON, and the default is not written.
    assert_eq!(rotorsweep_spec::JobSpec::parse(&ok.to_json()).unwrap(), ok);
    let plain = rotorsweep_spec::JobSpec::parse(&format!("{{{sweep}}}")).unwrap();
    assert_eq!(plain.priority, 0);
    assert!(!plain.to_json().contains("priority"));
    expect(
        &format!(r#"{{"priority": 1001, {sweep}}}"#),
        SpecErrorKind::OutOfRange,
        Some("priority"),
    );
    let e = rotorsweep_spec::JobSpec::parse(&format!(r#"{{"priority": 1.5, {sweep}}}"#));
    assert!(e.is_err());
}

#[test]
fn numerics_converge_is_checked_field_by_field() {
    let out = SpecErrorKind::OutOfRange;
    let conv = |c: &str| with_numerics(&format!(r#"{{"converge": {c}}}"#));
    let e = expect(
        &conv(r#"{"block": 1}"#),
        out,
        Some("numerics.converge.block"),
    );
    assert!(e.message.contains("2..=1024"), "{e}");
    expect(
        &conv(r#"{"block": 2000}"#),
        out,
        Some("numerics.converge.block"),
    );
    expect(
        &conv(r#"{"tolerance": 0}"#),
        out,
        Some("numerics.converge.tolerance"),
    );
    expect(
        &conv(r#"{"tolerance": 0.9}"#),
        out,
        Some("numerics.converge.tolerance"),
    );
    let e = expect(
        &conv(r#"{"block": 64, "cap": 100}"#),
        out,
        Some("numerics.converge.cap"),
    );
    assert!(e.message.contains("two blocks"), "{e}");
    expect(
        &conv(r#"{"cap": 100001}"#),
        out,
        Some("numerics.converge.cap"),
    );
    // The default block (64) needs a cap of 128 at least.
    expect(&conv(r#"{"cap": 100}"#), out, Some("numerics.converge.cap"));
    let e = err(&conv(r#"{"blocks": 8}"#));
    assert!(e.message.contains("unknown field `blocks`"), "{e}");
    expect(
        &conv(r#"{"block": -3}"#),
        SpecErrorKind::Syntax,
        Some("numerics.converge.block"),
    );
    // `{}` takes every default; the fields given override them; absent is the fixed discard.
    let spec = JobSpec::parse(&conv("{}")).unwrap();
    assert_eq!(
        spec.point(0).numerics.converge,
        Some(rotorsweep_kernel::ConvergeOptions::DEFAULT)
    );
    let spec = JobSpec::parse(&conv(r#"{"block": 8, "tolerance": 1e-6, "cap": 16}"#)).unwrap();
    let c = spec.point(0).numerics.converge.unwrap();
    assert_eq!((c.block, c.tolerance, c.cap), (8, 1e-6, 16));
    let spec = JobSpec::parse(&format!("{{{SWEEP}}}")).unwrap();
    assert_eq!(spec.point(0).numerics.converge, None);
    // A cap that makes the point too long for the step limit is refused as the numerics.
    expect(
        &with_numerics(r#"{"steps_per_period": 4000, "converge": {"cap": 100000}}"#),
        out,
        Some("numerics"),
    );
}
