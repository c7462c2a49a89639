//! The local runner against independent references: a continuation chain against the points
//! computed one by one from their neighbour's final state, refinement against a uniform sweep
//! at the lattice spacing, and thread counts.

use rotorsweep_explore::{boundaries, local};
use rotorsweep_kernel::{compute_point_from, PointResult, RegimeKind};
use rotorsweep_spec::JobSpec;

fn spec(json: &str) -> JobSpec {
    JobSpec::parse(json).unwrap_or_else(|e| panic!("{json}: {e}"))
}

fn bits(r: &PointResult) -> Vec<u64> {
    let p = &r.poincare;
    p.x.iter()
        .chain(&p.xdot)
        .chain(&p.y)
        .chain(&p.ydot)
        .chain([r.max_r, r.rub_fraction].iter())
        .map(|v| v.to_bits())
        .collect()
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

const NUMERICS: &str = r#""numerics": {"steps_per_period": 120, "discard": 20, "keep": 16}"#;

#[test]
fn continuation_equals_the_neighbour_by_neighbour_reference() {
    let s = spec(&format!(
        r#"{{"sweep": [{{"param": "s", "start": 1.0, "stop": 1.9, "step": 0.1, "continuation": "both"}}], {NUMERICS}}}"#
    ));
    let got = in_pool(3, || local::run(&s)).unwrap();
    assert_eq!(got.len(), 20);
    for c in 0..s.chain_count() {
        let mut state = None;
        for i in s.chain(c) {
            let (r, end) = compute_point_from(&s.point(i as usize), state.as_ref()).unwrap();
            assert_eq!(got[i as usize].0, i);
            assert_eq!(bits(&got[i as usize].1), bits(&r), "chain {c} point {i}");
            state = end;
        }
    }
    assert_eq!(
        in_pool(1, || local::run(&s))
            .unwrap()
            .iter()
            .map(|(i, r)| (*i, bits(r)))
            .collect::<Vec<_>>(),
        got.iter().map(|(i, r)| (*i, bits(r))).collect::<Vec<_>>(),
        "one thread and three"
    );
}

#[test]
fn refinement_finds_the_uniform_sweeps_brackets() {
    // s over a stretch of fig. 1 where the regime changes (short numerics); the lattice has
    // M = 8 sub-steps a grid interval.
    let coarse = spec(&format!(
        r#"{{"sweep": [{{"param": "s", "start": 1.0, "stop": 2.2, "step": 0.08}}], "refine": {{"tolerance": 0.01}}, {NUMERICS}}}"#
    ));
    let m = coarse.refine_steps().unwrap();
    assert_eq!(m, 8);
    let refined = local::run(&coarse).unwrap();
    let grid = coarse.point_count();
    assert!(refined.len() > grid, "refinement added points");
    let kinds = |pts: &[(u64, PointResult)], s: &JobSpec| {
        let mut v: Vec<(f64, RegimeKind, u64)> = pts
            .iter()
            .map(|(i, r)| {
                (
                    s.lattice_value(s.axis_position(*i)),
                    r.regime.kind,
                    s.axis_position(*i),
                )
            })
            .collect();
        v.sort_by_key(|p| p.2);
        v
    };
    let ours = kinds(&refined, &coarse);
    let ours_b = boundaries(&ours.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>());
    // The uniform sweep over the whole lattice: every lattice position as a point.
    let lattice: Vec<(f64, RegimeKind)> = (0..=(grid as u64 - 1) * m)
        .map(|q| {
            let mut p = coarse.point(0);
            p.model.s = coarse.lattice_value(q);
            (p.model.s, rotorsweep_kernel::compute_point(&p).regime.kind)
        })
        .collect();
    let uniform_b = boundaries(&lattice);
    for b in &ours_b {
        assert!(b.width() <= 0.01 + 1e-12, "{b:?}");
        assert!(
            uniform_b
                .iter()
                .any(|u| u.lo == b.lo && u.hi == b.hi && u.from == b.from && u.to == b.to),
            "refined bracket {b:?} is a uniform one"
        );
    }
    // A grid interval whose ends differ holds at least one uniform change, and refinement
    // brackets one of them; the uniform sweep may show more (changes that return within one
    // grid interval), which the test counts rather than hides.
    assert!(!ours_b.is_empty());
    eprintln!(
        "refined: {} points, {} boundaries; uniform: {} points, {} boundaries",
        refined.len(),
        ours_b.len(),
        lattice.len(),
        uniform_b.len()
    );
    assert!(refined.len() < lattice.len());
}

#[test]
fn basin_samples_and_the_grid_come_back_by_index() {
    let s = spec(&format!(
        r#"{{"sweep": [{{"param": "s", "values": [0.5, 0.6]}}], "basins": {{"samples": 5, "seed": 7, "x0": [-0.8, 0.8], "y0": [-0.8, 0.8]}}, {NUMERICS}}}"#
    ));
    let got = local::run(&s).unwrap();
    assert_eq!(
        got.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
        (0..10).collect::<Vec<_>>()
    );
    for (i, r) in &got {
        assert_eq!(
            bits(r),
            bits(&rotorsweep_kernel::compute_point(&s.point(*i as usize)))
        );
    }
}
