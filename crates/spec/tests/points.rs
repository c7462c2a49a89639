//! Grids, point order, defaults and presets.

use rotorsweep_kernel::{
    DampingScale, InitialState, LyapunovOptions, Model, Numerics, Operator, Physical,
    DEFAULT_FRICTION,
};
use rotorsweep_spec::{presets, AxisParam, JobSpec};

fn parse(json: &str) -> JobSpec {
    JobSpec::parse(json).unwrap_or_else(|e| panic!("{json}: {e}"))
}

fn s_values(spec: &JobSpec) -> Vec<f64> {
    spec.points().map(|p| p.model.s).collect()
}

#[test]
fn fig1_grid_has_1467_points_from_0_1_to_4_498() {
    let spec = parse(r#"{"sweep": [{"param": "s", "start": 0.1, "stop": 4.5, "step": 0.003}]}"#);
    assert_eq!(spec.point_count(), 1467);
    assert_eq!(spec.point(0).model.s, 0.1);
    // 4.4 / 0.003 = 1466.67: the stop 4.5 is not on the grid, so the last value is
    // 0.1 + 1466 * 0.003 = 4.498, computed as start + i * step (not accumulated).
    let last = spec.point(1466).model.s;
    assert_eq!(last, 0.1 + 1466.0 * 0.003);
    assert!((last - 4.498).abs() < 1e-12, "{last}");
}

#[test]
fn a_stop_on_the_grid_is_included_despite_rounding() {
    // (0.7 - 0.1) / 0.1 is 5.999999999999999 in f64: the 1e-9 of docs/api.md's formula keeps 0.7.
    let (start, stop, step) = (std::hint::black_box(0.1f64), 0.7f64, 0.1f64);
    assert!((stop - start) / step < 6.0);
    let spec = parse(r#"{"sweep": [{"param": "s", "start": 0.1, "stop": 0.7, "step": 0.1}]}"#);
    assert_eq!(spec.point_count(), 7);
    assert!((spec.point(6).model.s - 0.7).abs() < 1e-12);
    let spec = parse(r#"{"sweep": [{"param": "s", "start": 0.1, "stop": 4.6, "step": 0.003}]}"#);
    assert_eq!(spec.point_count(), 1501);
    assert!((spec.point(1500).model.s - 4.6).abs() < 1e-12);
    // Same for zeta 0.03..0.12 step 0.0005 (fig. 22).
    let spec =
        parse(r#"{"sweep": [{"param": "zeta", "start": 0.03, "stop": 0.12, "step": 0.0005}]}"#);
    assert_eq!(spec.point_count(), 181);
    assert!((spec.point(180).model.zeta - 0.12).abs() < 1e-12);
}

#[test]
fn a_stop_off_the_grid_is_excluded() {
    let spec = parse(r#"{"sweep": [{"param": "s", "start": 1.0, "stop": 1.29, "step": 0.1}]}"#);
    assert_eq!(s_values(&spec), [1.0, 1.1, 1.0 + 2.0 * 0.1]);
    let spec = parse(r#"{"sweep": [{"param": "s", "start": 1.0, "stop": 1.0, "step": 0.1}]}"#);
    assert_eq!(s_values(&spec), [1.0]);
}

#[test]
fn two_axes_run_first_axis_outermost() {
    let spec = parse(
        r#"{"sweep": [{"param": "alpha", "values": [0.3, 0.6, 0.9]},
                      {"param": "s", "start": 1, "stop": 2, "step": 0.5}]}"#,
    );
    assert_eq!(spec.point_count(), 9);
    let got: Vec<(f64, f64)> = spec.points().map(|p| (p.model.alpha, p.model.s)).collect();
    let mut want = Vec::new();
    for a in [0.3, 0.6, 0.9] {
        for s in [1.0, 1.5, 2.0] {
            want.push((a, s));
        }
    }
    assert_eq!(got, want);
    assert_eq!(
        spec.axis_values(5),
        vec![(AxisParam::Alpha, 0.6), (AxisParam::S, 2.0)]
    );
}

#[test]
#[should_panic(expected = "out of range")]
fn point_past_the_end_panics() {
    let spec = parse(r#"{"sweep": [{"param": "s", "values": [1, 2]}]}"#);
    spec.point(2);
}

#[test]
fn defaults_are_the_paper_values_derived_bitwise() {
    let spec = parse(r#"{"sweep": [{"param": "s", "values": [2.1]}]}"#);
    let p = spec.point(0);
    let paper = Physical::PAPER;
    let want = Model {
        alpha: 0.5,
        s: 2.1,
        beta: paper.beta(),
        zeta: paper.zeta(),
        kappa: paper.kappa(),
        big_g: paper.big_g(),
        f: DEFAULT_FRICTION,
        damping: DampingScale::Paper,
        initial: InitialState::REST,
    };
    for (got, want) in [
        (p.model.alpha, want.alpha),
        (p.model.s, want.s),
        (p.model.beta, want.beta),
        (p.model.zeta, want.zeta),
        (p.model.kappa, want.kappa),
        (p.model.big_g, want.big_g),
        (p.model.f, want.f),
    ] {
        assert_eq!(got.to_bits(), want.to_bits());
    }
    assert_eq!(p.model, want);
    assert_eq!(p.model, Model::paper(0.5, 2.1));
    assert_eq!(p.numerics, Numerics::PAPER);
    assert_eq!(p.lyapunov, None);
    // The not-swept s defaults to 1.0.
    let spec = parse(r#"{"sweep": [{"param": "alpha", "values": [0.7]}]}"#);
    assert_eq!(spec.point(0).model.s, 1.0);
}

#[test]
fn given_values_override_the_derivation() {
    let spec = parse(
        r#"{"model": {"zeta": 0.1342, "physical": {"M": 40, "e_M": 5e-5}, "f": 0.1,
                      "damping_scale": "dimensional"},
            "numerics": {"operator": "gl", "memory": 2000, "steps_per_period": 300,
                         "discard": 10, "keep": 20, "divergence_radius": 50},
            "outputs": {"lyapunov": true},
            "sweep": [{"param": "beta", "values": [0.7]}]}"#,
    );
    let p = spec.point(0);
    let phys = Physical {
        m: 40.0,
        e_m: 5e-5,
        ..Physical::PAPER
    };
    assert_eq!(
        p.model.zeta, 0.1342,
        "explicit zeta wins over the physical set"
    );
    assert_ne!(p.model.zeta, phys.zeta());
    assert_eq!(p.model.beta, 0.7, "the axis wins over the physical set");
    assert_eq!(p.model.kappa.to_bits(), phys.kappa().to_bits());
    assert_eq!(p.model.big_g.to_bits(), phys.big_g().to_bits());
    assert_eq!(p.model.f, 0.1);
    assert_eq!(
        p.model.damping,
        DampingScale::Dimensional {
            omega_n: phys.omega_n()
        }
    );
    assert_eq!(
        p.numerics,
        Numerics {
            operator: Operator::Gl { memory: Some(2000) },
            steps_per_period: 300,
            discard: 10,
            keep: 20,
            divergence_radius: 50.0,
            converge: None,
        }
    );
    assert_eq!(p.lyapunov, Some(LyapunovOptions::default()));
    let spec = parse(r#"{"numerics": {"order": 6}, "sweep": [{"param": "f", "values": [0.2]}]}"#);
    assert_eq!(
        spec.point(0).numerics.operator,
        Operator::CfeEuler { order: 6 }
    );
    assert_eq!(spec.point(0).model.f, 0.2);
}

#[test]
fn the_api_md_example_parses() {
    let spec = parse(
        r#"{
      "name": "optional label",
      "model": {
        "physical": { "M": 30, "k": 5.6e5, "kc": 6.5e6, "c": 1100, "delta": 2e-4, "e_M": 1e-4, "g": 9.8 },
        "alpha": 0.5, "s": 1.0, "beta": 0.5, "zeta": 0.13418626003042333, "kappa": 11.607142857142858,
        "G": 2.625, "f": 0.05, "damping_scale": "paper"
      },
      "numerics": { "operator": "cfe-euler", "order": 10, "memory": null, "steps_per_period": 500,
                    "discard": 50, "keep": 100, "divergence_radius": 1000 },
      "outputs":  { "lyapunov": false },
      "sweep":    [ { "param": "s", "start": 0.1, "stop": 4.5, "step": 0.003 } ]
    }"#,
    );
    assert_eq!(spec.point_count(), 1467);
    let p = spec.point(300);
    let mut want = Model::paper(0.5, 0.1 + 300.0 * 0.003);
    // The example's rounded G is not the derived one; everything else is.
    want.big_g = 2.625;
    assert_eq!(p.model, want);
    assert_eq!(p.numerics, Numerics::PAPER);
}

#[test]
fn every_preset_parses_validates_and_is_described() {
    assert_eq!(presets::PRESET_NAMES.len(), 34);
    for &name in presets::PRESET_NAMES {
        let raw = presets::preset(name).expect(name);
        assert_eq!(raw.preset, None);
        let title = presets::preset_description(name).expect(name);
        assert_eq!(raw.name.as_deref(), Some(title));
        raw.clone()
            .validate(1_000_000)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let spec = parse(&format!(r#"{{"preset": "{name}"}}"#));
        assert_eq!(spec.preset.as_deref(), Some(name));
        assert_eq!(spec.name.as_deref(), Some(title));
        let single = presets::is_single_point(name);
        assert_eq!(single, spec.point_count() == 1, "{name}");
        assert_eq!(spec.point(0).lyapunov.is_some(), single, "{name}");
    }
    assert!(presets::preset("fig30").is_none());
    assert!(presets::preset_description("fig30").is_none());
    assert!(!presets::is_single_point("fig30"));
    assert!(!presets::is_single_point("fig1"));
}

fn preset_point(name: &str, index: usize) -> rotorsweep_kernel::PointParams {
    parse(&format!(r#"{{"preset": "{name}"}}"#)).point(index)
}

#[test]
fn preset_sizes_match_model_md() {
    for (name, count) in [
        ("fig1", 1467),
        ("fig2", 1467),
        ("fig3", 1467),
        ("fig12a", 143),
        ("fig12b", 143),
        ("fig12c", 143),
        ("fig22", 181),
        ("fig26", 221),
        ("fig27a", 101),
        ("fig27d", 101),
    ] {
        assert_eq!(
            parse(&format!(r#"{{"preset": "{name}"}}"#)).point_count(),
            count,
            "{name}"
        );
    }
}

#[test]
fn preset_parameters_match_model_md() {
    let p = preset_point("fig2", 0);
    assert_eq!((p.model.alpha, p.numerics.steps_per_period), (0.5, 300));
    assert_eq!(preset_point("fig1", 0).numerics.steps_per_period, 500);
    assert_eq!(preset_point("fig3", 7).model.alpha, 1.0);
    let p = preset_point("fig12c", 142);
    assert_eq!(p.model.s, 4.1);
    assert!((p.model.alpha - 1.394).abs() < 1e-12);
    let p = preset_point("fig22", 0);
    assert_eq!(
        (p.model.s, p.model.alpha, p.model.beta, p.model.zeta),
        (2.3, 0.5, 0.3, 0.03)
    );
    let p = preset_point("fig26", 220);
    assert_eq!(
        (p.model.zeta, p.model.alpha, p.model.beta),
        (0.06, 0.5, 0.3)
    );
    assert!((p.model.s - 4.5).abs() < 1e-12);
    for (name, s, alpha) in [
        ("fig27a", 3.2, 0.5),
        ("fig27b", 3.2, 0.8),
        ("fig27c", 4.1, 0.5),
        ("fig27d", 4.1, 0.8),
    ] {
        let p = preset_point(name, 100);
        assert_eq!((p.model.s, p.model.alpha), (s, alpha), "{name}");
        assert!((p.model.beta - 1.2).abs() < 1e-12);
    }
    let singles: &[(&str, f64, f64, f64, Option<f64>)] = &[
        ("fig4", 0.5, 0.5, 0.5, None),
        ("fig5", 1.3, 0.5, 0.5, None),
        ("fig6", 1.68, 0.5, 0.5, None),
        ("fig7", 2.1, 0.5, 0.5, None),
        ("fig8", 2.45, 0.5, 0.5, None),
        ("fig9", 2.53, 0.5, 0.5, None),
        ("fig10", 2.7, 0.5, 0.5, None),
        ("fig11", 3.05, 0.5, 0.5, None),
        ("fig13", 2.4, 0.45, 0.5, None),
        ("fig14", 2.4, 0.6, 0.5, None),
        ("fig15", 2.4, 0.76, 0.5, None),
        ("fig16", 2.4, 1.15, 0.5, None),
        ("fig17", 3.2, 0.45, 0.5, None),
        ("fig18", 3.2, 0.8, 0.5, None),
        ("fig19", 3.2, 1.35, 0.5, None),
        ("fig20", 4.1, 0.6, 0.5, None),
        ("fig21", 4.1, 1.3, 0.5, None),
        ("fig23", 2.3, 0.5, 0.3, Some(0.04)),
        ("fig24", 2.3, 0.5, 0.3, Some(0.09)),
        ("fig25", 2.8, 0.5, 0.3, Some(0.04)),
        ("fig28", 3.2, 0.5, 0.8, None),
        ("fig29", 3.2, 0.8, 0.4, None),
    ];
    for &(name, s, alpha, beta, zeta) in singles {
        let p = preset_point(name, 0);
        assert_eq!(
            (p.model.s, p.model.alpha, p.model.beta),
            (s, alpha, beta),
            "{name}"
        );
        assert_eq!(
            p.model.zeta,
            zeta.unwrap_or(Physical::PAPER.zeta()),
            "{name}"
        );
        assert_eq!(p.numerics, Numerics::PAPER, "{name}");
        assert_eq!(p.lyapunov, Some(LyapunovOptions::default()), "{name}");
    }
    // Every single-point figure of docs/model.md section 6 is there, and nothing else is one.
    let n_single = presets::PRESET_NAMES
        .iter()
        .filter(|n| presets::is_single_point(n))
        .count();
    assert_eq!(n_single, singles.len());
}

#[test]
fn a_preset_with_overrides() {
    let spec = parse(r#"{"preset": "fig1", "numerics": {"keep": 10}, "name": "mine"}"#);
    assert_eq!(spec.point_count(), 1467);
    let p = spec.point(0);
    assert_eq!(p.numerics.keep, 10);
    assert_eq!(p.numerics.discard, 50);
    assert_eq!(p.model.alpha, 0.5);
    assert_eq!(spec.name.as_deref(), Some("mine"));
    // A sweep of one's own replaces the preset's; the rest of the preset stays.
    let spec = parse(
        r#"{"preset": "fig2", "model": {"f": 0.1},
            "sweep": [{"param": "s", "values": [1.5, 2.5]}]}"#,
    );
    assert_eq!(s_values(&spec), [1.5, 2.5]);
    assert_eq!(spec.point(1).numerics.steps_per_period, 300);
    assert_eq!(spec.point(1).model.f, 0.1);
    // A single-point preset with the Lyapunov exponent turned off.
    let spec = parse(r#"{"preset": "fig6", "outputs": {"lyapunov": false}}"#);
    assert_eq!(spec.point(0).lyapunov, None);
    // Overrides are validated like any field.
    let e = JobSpec::parse(r#"{"preset": "fig1", "numerics": {"keep": 0}}"#).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("numerics.keep"));
}

#[test]
fn to_json_round_trips_to_an_equal_spec() {
    let specs = [
        parse(
            r#"{"name": "x", "model": {"physical": {"M": 31.5, "g": 0}, "zeta": 0.1342, "G": -0.0,
                 "damping_scale": "dimensional"},
                "numerics": {"operator": "gl", "memory": 7, "keep": 3},
                "outputs": {"lyapunov": true},
                "sweep": [{"param": "s", "start": 0.1, "stop": 4.5, "step": 0.003},
                          {"param": "zeta", "values": [0.1, 0.30000000000000004, 1e-7]}]}"#,
        ),
        parse(r#"{"preset": "fig1", "numerics": {"keep": 10}}"#),
        parse(r#"{"preset": "fig23"}"#),
    ];
    for spec in specs {
        let json = spec.to_json();
        let again = parse(&json);
        assert_eq!(again, spec, "{json}");
        assert_eq!(again.to_json(), json);
        assert_eq!(
            again.point(again.point_count() - 1),
            spec.point(spec.point_count() - 1)
        );
    }
}
