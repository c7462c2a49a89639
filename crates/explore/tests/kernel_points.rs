//! Attractor identity on points the kernel computes: starts that converge to one orbit are one
//! attractor, distinct regimes are distinct, and basin fractions at a value with a single
//! attractor are 1.0.

use rayon::prelude::*;
use rotorsweep_explore::{basin_fractions, same_attractor, Signature, Tolerance};
use rotorsweep_kernel::{compute_point, InitialState, Numerics, PointParams, RegimeKind};

fn short(alpha: f64, s: f64) -> PointParams {
    let mut p = PointParams::paper(alpha, s);
    p.numerics = Numerics {
        discard: 40,
        keep: 24,
        ..Numerics::PAPER
    };
    p
}

/// Starts spread over the clearance and the velocities (a fixed, reproducible set).
fn starts(n: usize) -> Vec<InitialState> {
    (0..n)
        .map(|j| {
            let t = std::f64::consts::TAU * j as f64 / n as f64;
            InitialState {
                x: 0.8 * t.cos(),
                xdot: 0.3 * (2.0 * t).sin(),
                y: 0.8 * t.sin(),
                ydot: -0.3 * (3.0 * t).cos(),
            }
        })
        .collect()
}

#[test]
fn a_single_attractor_takes_every_sample() {
    // Low speed (s = 0.5): the orbit stays clear of the stator and the linear part attracts
    // every start to the one forced cycle.
    let tol = Tolerance::default();
    let values = [0.45, 0.5];
    let per_value: Vec<(f64, Vec<Option<Signature>>)> = values
        .iter()
        .map(|&s| {
            let sigs = starts(12)
                .par_iter()
                .map(|ic| {
                    let mut p = short(0.5, s);
                    p.model.initial = *ic;
                    let r = compute_point(&p);
                    assert_eq!(r.regime.kind, RegimeKind::Periodic(1), "s = {s}, {ic:?}");
                    Some(Signature::of(&r))
                })
                .collect();
            (s, sigs)
        })
        .collect();
    let f = basin_fractions(per_value, &tol);
    for v in &f.values {
        assert_eq!(v.attractors.len(), 1, "s = {}", v.value);
        assert_eq!(v.attractors[0].share, 1.0);
        assert_eq!(v.attractors[0].count, 12);
    }
    assert!(f.events.is_empty());
}

#[test]
fn distinct_regimes_and_distinct_cycles_differ() {
    let tol = Tolerance::default();
    let p1 = Signature::of(&compute_point(&short(0.5, 0.5)));
    let p1_far = Signature::of(&compute_point(&short(0.5, 1.0)));
    assert_eq!(p1.kind(), p1_far.kind());
    assert!(!same_attractor(&p1, &p1_far, &tol), "two different cycles");
    // Every regime kind the paper's fig. 1 shows against the low-speed cycle.
    for s in [1.3, 1.7, 2.1] {
        let other = Signature::of(&compute_point(&short(0.5, s)));
        assert!(
            !same_attractor(&p1, &other, &tol),
            "s = {s}: {:?}",
            other.kind()
        );
        assert!(same_attractor(&other, &other, &tol));
    }
}
