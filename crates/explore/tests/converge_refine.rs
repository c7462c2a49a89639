//! Refinement and `/boundaries` on points of the convergence mode (`numerics.converge`): a
//! point that reached its cap unconverged is no side of a bracket. A real refine job of the
//! paper's model (alpha 0.5, s 1 .. 3) with a cap short enough that some points stay on their
//! transient: the rounds bisect only between converged points of different regimes (or, with
//! `jump`, on attractors apart), at both ends of the unconverged points between them, and
//! `/boundaries` reports brackets of converged points, counting the unconverged ones inside.

use rotorsweep_explore::local::{self, RefinePoint};
use rotorsweep_explore::{BoundarySummary, Summary};
use rotorsweep_kernel::{PointResult, RegimeKind};
use rotorsweep_spec::JobSpec;
use serde_json::{json, Value};

/// The refine job: a short convergence phase (blocks of 16 periods, tolerance 1e-3, cap 32)
/// that leaves part of the axis unconverged, on a lattice of 8 sub-steps a grid step.
fn job(jump: Option<f64>) -> JobSpec {
    let mut refine = json!({"tolerance": 0.1 / 8.0});
    if let Some(j) = jump {
        refine["jump"] = json!(j);
    }
    JobSpec::parse(
        &json!({
            "model": {"alpha": 0.5},
            "numerics": {"steps_per_period": 200, "discard": 20, "keep": 32,
                         "converge": {"block": 16, "tolerance": 1e-3, "cap": 32}},
            "refine": refine,
            "sweep": [{"param": "s", "start": 1.0, "stop": 3.0, "step": 0.1}]
        })
        .to_string(),
    )
    .unwrap()
}

fn unconverged(r: &PointResult) -> bool {
    rotorsweep_explore::identity::is_unconverged(r)
}

/// The points in axis order: (lattice position, value, regime, unconverged).
fn in_axis_order(spec: &JobSpec, done: &[(u64, PointResult)]) -> Vec<(u64, f64, RegimeKind, bool)> {
    let mut v: Vec<_> = done
        .iter()
        .map(|(i, r)| {
            let value = spec.axis_values(*i as usize)[0].1;
            (spec.axis_position(*i), value, r.regime.kind, unconverged(r))
        })
        .collect();
    v.sort_by_key(|p| p.0);
    v
}

fn boundaries(spec: &JobSpec, done: &[(u64, PointResult)]) -> Value {
    let mut s = BoundarySummary::new(spec).unwrap();
    for (i, r) in done {
        s.add(*i, Some(r)).unwrap();
    }
    s.finish().unwrap()
}

#[test]
fn unconverged_points_are_no_side_of_a_boundary_or_a_jump() {
    for jump in [None, Some(0.2)] {
        let spec = job(jump);
        let done = local::run(&spec).unwrap();
        let pts = in_axis_order(&spec, &done);
        let n_unconverged = pts.iter().filter(|p| p.3).count();
        let grid = spec.point_count() as u64;
        eprintln!(
            "jump {jump:?}: {} points ({grid} grid), {n_unconverged} unconverged",
            pts.len()
        );
        assert!(
            n_unconverged > 0,
            "the short cap leaves some points unconverged"
        );
        assert!(n_unconverged < pts.len(), "and converges others");

        // The old rule would bisect a bracket with an unconverged side of another regime:
        // some such bracket is still wider than a lattice step (so this test can tell).
        let wide_unconverged_side = pts
            .windows(2)
            .filter(|w| w[0].3 != w[1].3 && w[0].2 != w[1].2 && w[1].0 - w[0].0 >= 2)
            .count();
        assert!(
            wide_unconverged_side > 0,
            "pick a job where an unconverged point neighbours another regime"
        );

        // The rule with unconverged points: no round adds anything at the end, and every
        // bracket of converged points of different regimes is one lattice step from the
        // points inside it (all unconverged), or one step wide.
        let compared: Vec<RefinePoint> = done
            .iter()
            .map(|(i, r)| RefinePoint::of(&spec, *i, r))
            .collect();
        assert!(local::refinement_round(&spec, compared).is_empty());
        let converged: Vec<usize> = (0..pts.len()).filter(|&k| !pts[k].3).collect();
        let mut changes = 0;
        for w in converged.windows(2) {
            let (a, b) = (pts[w[0]], pts[w[1]]);
            if a.2 == b.2 {
                continue;
            }
            changes += 1;
            let (first, last) = (pts[w[0] + 1], pts[w[1] - 1]);
            assert_eq!(
                first.0 - a.0,
                1,
                "bracket {a:?} .. {b:?} not bisected below"
            );
            assert_eq!(b.0 - last.0, 1, "bracket {a:?} .. {b:?} not bisected above");
        }
        assert!(changes > 0);

        // /boundaries: brackets of converged neighbours only, each counting the unconverged
        // points inside it; the job's count of them.
        let answer = boundaries(&spec, &done);
        assert_eq!(answer["unconverged"], n_unconverged, "{answer}");
        assert_eq!(answer["points"], pts.len());
        let list = answer["boundaries"].as_array().unwrap();
        assert_eq!(list.len(), changes, "{answer}");
        for b in list {
            let (lo, hi) = (b["lo"].as_f64().unwrap(), b["hi"].as_f64().unwrap());
            let side = |v: f64| pts.iter().find(|p| p.1 == v).unwrap();
            assert!(!side(lo).3 && !side(hi).3, "a side unconverged: {b}");
            let inside = pts.iter().filter(|p| p.1 > lo && p.1 < hi).count();
            assert_eq!(b["unconverged"], inside, "{b}");
            assert!(
                pts.iter().filter(|p| p.1 > lo && p.1 < hi).all(|p| p.3),
                "{b}"
            );
        }
    }
}
