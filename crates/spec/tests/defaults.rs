//! The defaults of a new job (issue 19): an analysis job (basins, a basin map, a continuation)
//! created without `numerics.converge` converges, and its spec says so (`{}`); `false` keeps
//! the paper's fixed discard and is kept in the spec; a plain sweep, refined or not, is
//! created exactly as it is read. A stored spec is read without defaults, so a job stored
//! before them resolves as it did.

use rotorsweep_kernel::ConvergeOptions;
use rotorsweep_spec::{Converge, ConvergeSpec, JobSpec, SpecErrorKind};

const BASINS: &str = r#""basins": {"samples": 4, "seed": 1, "x0": [-1, 1], "y0": [-1, 1]},
    "sweep": [{"param": "s", "values": [1.9, 2.0]}]"#;
const MAP: &str = r#""sweep": [{"param": "x0", "values": [-0.5, 0.5]},
    {"param": "y0", "values": [-0.5, 0.5]}]"#;
const CHAIN: &str = r#""sweep": [{"param": "s", "values": [1.0, 1.5], "continuation": "both"}]"#;
const PLAIN: &str = r#""sweep": [{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5}]"#;
const REFINED: &str = r#""refine": {"tolerance": 0.01, "jump": 0.2},
    "sweep": [{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5}]"#;

fn spec(body: &str, numerics: &str) -> String {
    format!(r#"{{"model": {{"alpha": 0.5}}, "numerics": {{{numerics}}}, {body}}}"#)
}

#[test]
fn a_new_analysis_job_converges_by_default_and_its_spec_says_so() {
    for body in [BASINS, MAP, CHAIN] {
        let json = spec(body, r#""keep": 20"#);
        let new = JobSpec::parse_new(&json).unwrap();
        assert!(new.is_analysis(), "{json}");
        assert_eq!(
            new.numerics.converge,
            Some(Converge::On(ConvergeSpec::default())),
            "{json}"
        );
        for i in 0..new.point_count() {
            assert_eq!(
                new.point(i).numerics.converge,
                Some(ConvergeOptions::DEFAULT)
            );
        }
        // The stored form says it, and reads back as the same job (a fixed point both ways).
        let stored = new.to_json();
        assert!(stored.contains(r#""converge":{}"#), "{stored}");
        assert_eq!(JobSpec::parse(&stored).unwrap(), new);
        assert_eq!(JobSpec::parse_new(&stored).unwrap(), new);
        // The same text read as a stored spec (a job stored before the default): no mode.
        let old = JobSpec::parse(&json).unwrap();
        assert_eq!(old.numerics.converge, None);
        assert_eq!(old.point(0).numerics.converge, None);
        // `null` is absent, as for every optional field.
        let null = JobSpec::parse_new(&spec(body, r#""keep": 20, "converge": null"#)).unwrap();
        assert_eq!(null, new);
    }
}

#[test]
fn converge_false_keeps_the_fixed_discard_and_is_kept_in_the_spec() {
    for body in [BASINS, MAP, CHAIN] {
        let json = spec(body, r#""keep": 20, "converge": false"#);
        let new = JobSpec::parse_new(&json).unwrap();
        assert_eq!(new.numerics.converge, Some(Converge::Off));
        let old = JobSpec::parse(&spec(body, r#""keep": 20"#)).unwrap();
        // Point by point the job stored before the default: the same kernel parameters.
        assert_eq!(new.point_count(), old.point_count());
        for i in 0..new.point_count() {
            assert_eq!(new.point(i), old.point(i), "{json} point {i}");
        }
        let stored = new.to_json();
        assert!(stored.contains(r#""converge":false"#), "{stored}");
        assert_eq!(JobSpec::parse_new(&stored).unwrap(), new);
    }
    // `true` is not a second spelling of `{}`.
    let e = JobSpec::parse_new(&spec(BASINS, r#""converge": true"#)).unwrap_err();
    assert_eq!(e.kind, SpecErrorKind::Syntax, "{e}");
    assert_eq!(e.field.as_deref(), Some("numerics.converge"), "{e}");
    assert!(e.message.contains("or false"), "{e}");
    // An object is read by its own fields, at their own path, as before.
    let e = JobSpec::parse_new(&spec(BASINS, r#""converge": {"blocks": 8}"#)).unwrap_err();
    assert!(e.message.contains("unknown field `blocks`"), "{e}");
    let e = JobSpec::parse_new(&spec(BASINS, r#""converge": {"block": 1}"#)).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("numerics.converge.block"), "{e}");
    // A given object is the job's, not merged with the default.
    let given = JobSpec::parse_new(&spec(BASINS, r#""converge": {"cap": 256}"#)).unwrap();
    assert_eq!(given.point(0).numerics.converge.unwrap().cap, 256);
}

#[test]
fn a_plain_sweep_is_created_as_it_is_read() {
    for body in [PLAIN, REFINED] {
        let json = spec(body, r#""keep": 20"#);
        let new = JobSpec::parse_new(&json).unwrap();
        assert!(!new.is_analysis(), "{json}");
        assert_eq!(new, JobSpec::parse(&json).unwrap());
        assert_eq!(new.numerics.converge, None);
        assert!(!new.to_json().contains("converge"), "{}", new.to_json());
    }
    for preset in ["fig1", "fig3", "fig26"] {
        let json = format!(r#"{{"preset": "{preset}"}}"#);
        assert_eq!(
            JobSpec::parse_new(&json).unwrap(),
            JobSpec::parse(&json).unwrap()
        );
    }
    // `false` on a plain sweep is allowed and means what absent does.
    let off = JobSpec::parse_new(&spec(PLAIN, r#""converge": false"#)).unwrap();
    let plain = JobSpec::parse(&spec(PLAIN, "")).unwrap();
    assert_eq!(off.point(1), plain.point(1));
}

#[test]
fn a_limit_the_default_alone_breaks_says_how_to_turn_it_off() {
    // Full-memory GL: quadratic in the steps, within the work limit for the paper's 150
    // periods (about 1.7e10), far past it with the default cap's 2,000 more.
    let gl = r#""operator": "gl", "memory": null"#;
    let e = JobSpec::parse_new(&spec(BASINS, gl)).unwrap_err();
    assert_eq!(e.kind, SpecErrorKind::OutOfRange, "{e}");
    assert!(e.message.contains("on by default"), "{e}");
    assert!(e.message.contains("false"), "{e}");
    JobSpec::parse_new(&spec(BASINS, &format!(r#"{gl}, "converge": false"#))).unwrap();
    // The same numerics on a plain sweep pass; given explicitly, the mode has no hint.
    JobSpec::parse_new(&spec(PLAIN, gl)).unwrap();
    let e = JobSpec::parse_new(&spec(PLAIN, &format!(r#"{gl}, "converge": {{}}"#))).unwrap_err();
    assert!(!e.message.contains("on by default"), "{e}");
}
