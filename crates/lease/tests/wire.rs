//! The report's wire form against the kernel's own results: a computed point reported as
//! `rotorsweep worker` reports it (Poincare rows as bytes) and as decimal floats (the form a
//! report may also take) comes back bitwise the same result; malformed bytes are errors naming
//! the field.

use std::time::Duration;

use rotorsweep_kernel::{compute_point, Poincare, PointResult};
use rotorsweep_lease::wire::ReportedPoint;
use rotorsweep_lease::PointOutcome;
use rotorsweep_record::poincare::{bytes_from_hex, poincare_bytes, poincare_from_bytes};
use rotorsweep_spec::{output, JobSpec};

fn spec() -> JobSpec {
    JobSpec::parse(
        r#"{"numerics": {"discard": 5, "keep": 12, "steps_per_period": 64},
            "sweep": [{"param": "s", "values": [0.8, 1.9, 3.7]}]}"#,
    )
    .unwrap()
}

fn bits(p: &Poincare) -> Vec<u64> {
    [&p.x, &p.xdot, &p.y, &p.ydot]
        .iter()
        .flat_map(|a| a.iter().map(|v| v.to_bits()))
        .collect()
}

fn same(a: &PointResult, b: &PointResult) -> bool {
    bits(&a.poincare) == bits(&b.poincare)
        && a.status == b.status
        && a.regime.kind == b.regime.kind
        && a.lle.map(f64::to_bits) == b.lle.map(f64::to_bits)
        && a.max_r.to_bits() == b.max_r.to_bits()
        && a.rub_fraction.to_bits() == b.rub_fraction.to_bits()
}

/// A report point through JSON text and back, as the server reads it.
fn round_trip(p: &ReportedPoint) -> PointResult {
    let text = serde_json::to_string(p).unwrap();
    let back: ReportedPoint = serde_json::from_str(&text).unwrap();
    match back.outcome().unwrap() {
        PointOutcome::Computed(r, t) => {
            assert_eq!(t, Duration::from_nanos(1234));
            r
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn both_forms_of_the_rows_give_the_computed_result_bitwise() {
    let spec = spec();
    for i in 0..spec.point_count() {
        let r = compute_point(&spec.point(i));
        let outcome = PointOutcome::Computed(r.clone(), Duration::from_nanos(1234));
        let as_bytes = ReportedPoint::new(&spec, i as u64, &outcome);
        assert!(as_bytes.poincare_bytes.is_some());
        assert!(as_bytes.result.as_ref().unwrap().get("poincare").is_none());
        assert!(same(&round_trip(&as_bytes), &r), "point {i}, bytes");
        let as_floats = ReportedPoint {
            result: Some(output::point_json(i, &spec.point(i), &r)),
            poincare_bytes: None,
            ..as_bytes
        };
        assert!(same(&round_trip(&as_floats), &r), "point {i}, floats");
    }
}

#[test]
fn the_bytes_keep_every_bit_of_awkward_doubles() {
    let awkward = vec![-0.0, 5e-324, f64::MAX, -1.0 / 3.0, f64::MIN_POSITIVE];
    let p = Poincare {
        x: awkward.clone(),
        xdot: awkward.iter().rev().copied().collect(),
        y: awkward.iter().map(|v| -v).collect(),
        ydot: awkward,
    };
    let bytes = poincare_bytes(&p);
    assert_eq!(bytes.len(), 32 * 5);
    assert_eq!(bits(&poincare_from_bytes(&bytes, None).unwrap()), bits(&p));
    assert!(poincare_from_bytes(&bytes[..31], None).is_err());
}

#[test]
fn malformed_rows_are_errors_naming_the_field() {
    let spec = spec();
    let r = compute_point(&spec.point(0));
    let ok = ReportedPoint::new(&spec, 0, &PointOutcome::Computed(r.clone(), Duration::ZERO));
    let field = |p: ReportedPoint| p.outcome().unwrap_err().field;
    // Not hex, and not a whole number of rows.
    for bad in ["zz".to_owned(), "00".repeat(33)] {
        let p = ReportedPoint {
            poincare_bytes: Some(bad),
            ..ok.clone()
        };
        assert_eq!(field(p).as_deref(), Some("poincare_bytes"));
    }
    // The rows both ways at once.
    let both = ReportedPoint {
        result: Some(output::point_json(0, &spec.point(0), &r)),
        ..ok.clone()
    };
    assert_eq!(field(both).as_deref(), Some("poincare"));
    // Bytes on a failed point.
    let failed = ReportedPoint {
        result: None,
        error: Some("boom".into()),
        ..ok
    };
    assert_eq!(field(failed).as_deref(), Some("poincare_bytes"));
}

#[test]
fn the_hex_decoder_agrees_with_the_hex_crate() {
    let bytes: Vec<u8> = (0..=255u8).chain((0..=255u8).rev()).collect();
    let lower = hex::encode(&bytes);
    assert_eq!(bytes_from_hex(&lower).unwrap(), bytes);
    assert_eq!(bytes_from_hex(&lower.to_uppercase()).unwrap(), bytes);
    assert_eq!(bytes_from_hex("").unwrap(), Vec::<u8>::new());
    for bad in ["0", "0g", "g0", "12 4", "é0"] {
        assert!(bytes_from_hex(bad).is_err(), "{bad:?}");
        assert!(hex::decode(bad).is_err(), "{bad:?}");
    }
}

#[test]
fn a_workers_over_long_error_message_is_cut_to_the_servers_bound() {
    use rotorsweep_lease::wire::MAX_ERROR_CHARS;
    let long = PointOutcome::Error("é".repeat(MAX_ERROR_CHARS + 10));
    let p = ReportedPoint::new(&spec(), 0, &long);
    assert_eq!(
        p.error.as_deref().map(|m| m.chars().count()),
        Some(MAX_ERROR_CHARS)
    );
    let short = PointOutcome::Error("no".into());
    assert_eq!(
        ReportedPoint::new(&spec(), 0, &short).error.as_deref(),
        Some("no")
    );
}

/// A binary report of a job of the convergence mode passes with the kernel's outcomes and is
/// refused (a `convergence` field at fault) when an outcome is missing, claims convergence
/// above the tolerance, or runs part of a block; a plain job refuses an outcome it never asked
/// for.
#[test]
fn convergence_outcomes_are_checked_against_the_lease() {
    use rotorsweep_lease::wire::{chunk_outcomes_for, chunk_report};
    let job = |converge: &str| {
        std::sync::Arc::new(
            JobSpec::parse(&format!(
                r#"{{"numerics": {{"discard": 2, "keep": 6, "steps_per_period": 64{converge}}},
                    "sweep": [{{"param": "s", "values": [1.9, 2.2]}}]}}"#
            ))
            .unwrap(),
        )
    };
    let lease = |spec: std::sync::Arc<JobSpec>| rotorsweep_lease::Lease {
        token: "t".into(),
        job_id: 7,
        spec,
        indices: vec![0, 1],
        segments: Vec::new(),
        worker: "w".into(),
        seconds: 60,
    };
    let converging = lease(job(
        r#", "converge": {"block": 4, "tolerance": 1e-3, "cap": 16}"#,
    ));
    let honest: Vec<(u64, PointOutcome)> = (0..2u64)
        .map(|i| {
            let r = compute_point(&converging.spec.point(i as usize));
            assert!(r.convergence.is_some());
            (i, PointOutcome::Computed(r, Duration::from_nanos(1)))
        })
        .collect();
    assert!(chunk_outcomes_for(&chunk_report(&honest), "7", &converging).is_ok());
    let tampered = |f: &dyn Fn(&mut PointResult)| {
        let mut o = honest.clone();
        if let PointOutcome::Computed(r, _) = &mut o[1].1 {
            f(r);
        }
        o
    };
    let refused = |o: &[(u64, PointOutcome)], lease: &rotorsweep_lease::Lease| {
        let e = chunk_outcomes_for(&chunk_report(o), "7", lease).unwrap_err();
        assert!(e.field.contains("convergence"), "{e:?}");
    };
    refused(&tampered(&|r| r.convergence = None), &converging);
    refused(
        &tampered(&|r| {
            let c = r.convergence.as_mut().unwrap();
            c.converged = true;
            c.residual = Some(0.5);
        }),
        &converging,
    );
    refused(
        &tampered(&|r| r.convergence.as_mut().unwrap().periods += 1),
        &converging,
    );
    refused(
        &tampered(&|r| r.convergence.as_mut().unwrap().periods = 20),
        &converging,
    );
    let plain = lease(job(""));
    let mut o = honest.clone();
    for (i, (_, outcome)) in o.iter_mut().enumerate() {
        let mut r = compute_point(&plain.spec.point(i));
        r.convergence = honest_convergence(&honest[i].1);
        *outcome = PointOutcome::Computed(r, Duration::from_nanos(1));
    }
    refused(&o, &plain);
}

fn honest_convergence(o: &PointOutcome) -> Option<rotorsweep_kernel::Convergence> {
    match o {
        PointOutcome::Computed(r, _) => r.convergence,
        _ => None,
    }
}
