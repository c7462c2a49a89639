//! Attractor identity on the paper's model, checked against far longer runs of the kernel: the
//! README's basins example (alpha 0.5, s 1.8 .. 2.2, 64 starts in x0, y0 in [-1, 1]) grouped
//! from the paper's 50 discarded periods, and every pair of its starts run 600 periods more.

use rayon::prelude::*;
use rotorsweep_explore::{
    basin_fractions, identity::MIN_SET_ROWS, same_attractor, AttractorMap, Attractors, Signature,
    Summary, Tolerance,
};
use rotorsweep_kernel::{compute_point, PointResult, RegimeKind};
use rotorsweep_spec::JobSpec;
use serde_json::json;

fn spec(v: serde_json::Value) -> JobSpec {
    JobSpec::parse_with_limit(&v.to_string(), 100_000_000).unwrap()
}

/// The README's basins job at `values` of s, discarding `discard` periods.
fn basins(values: &[f64], discard: usize) -> (JobSpec, Vec<PointResult>) {
    let job = spec(json!({
        "model": {"alpha": 0.5},
        "numerics": {"discard": discard, "keep": 100},
        "basins": {"samples": 64, "seed": 1, "x0": [-1, 1], "y0": [-1, 1]},
        "sweep": [{"param": "s", "values": values}]
    }));
    let results = (0..job.point_count())
        .into_par_iter()
        .map(|i| compute_point(&job.point(i)))
        .collect();
    (job, results)
}

/// Groups of the paper's numerics (50 periods discarded) against the same starts run 650
/// periods, at every 0.05 of the example's s: members of one group end within the identity
/// threshold of each other, members of different groups do not; the count at each value is
/// the long runs'; where every start ends on one orbit there is one attractor with share 1.0;
/// and the groups do not depend on the order of the starts.
#[test]
fn groups_are_what_far_longer_runs_say() {
    // Every 0.05 of the example's range.
    let values = [1.8, 1.85, 1.9, 1.95, 2.0, 2.05, 2.1, 2.15, 2.2];
    let (job, short) = basins(&values, 50);
    let (long_job, long) = basins(&values, 650);
    // The same starts: the sample's initial state depends on the seed and j only.
    for i in 0..job.point_count() {
        assert_eq!(job.point(i).model.initial, long_job.point(i).model.initial);
    }
    let tol = Tolerance::default();
    let k = 64;
    let mut per_value = Vec::new();
    let mut converged = Vec::new();
    for (v, &s) in values.iter().enumerate() {
        let sigs: Vec<Signature> = short[v * k..(v + 1) * k]
            .iter()
            .map(Signature::of)
            .collect();
        let ends: Vec<Signature> = long[v * k..(v + 1) * k].iter().map(Signature::of).collect();
        let g = Attractors::group(&sigs, &tol);
        for i in 0..k {
            for j in 0..k {
                let one = same_attractor(&ends[i], &ends[j], &tol);
                assert_eq!(
                    g.ids[i] == g.ids[j],
                    one,
                    "s = {s}, starts {i} and {j}: grouped {} and {}, far longer runs one \
                     attractor: {one}",
                    g.ids[i],
                    g.ids[j]
                );
            }
        }
        // The long runs have settled: a cycle's tolerance is rounding, not transient (a torus
        // or chaotic set keeps its sampling gap, at 1.85 about 0.05).
        for e in &ends {
            if matches!(e.kind(), RegimeKind::Periodic(_)) {
                assert!(e.tolerance(&tol) < 1e-6, "s = {s}: {}", e.tolerance(&tol));
            }
        }
        // Sets cut to the fewest rows a large basin map keeps (16, their tolerances from their
        // whole 64-row windows): the same groups, with the same ids and counts.
        let cut: Vec<Signature> = short[v * k..(v + 1) * k]
            .iter()
            .map(|r| Signature::kept(r, MIN_SET_ROWS))
            .collect();
        assert!(cut.iter().all(|c| c.rows().len() == MIN_SET_ROWS));
        let c = Attractors::group(&cut, &tol);
        assert_eq!(c.ids, g.ids, "s = {s}: 16 rows against 64");
        let counts = |g: &rotorsweep_explore::Grouping| -> Vec<(u64, String)> {
            g.attractors
                .iter()
                .map(|a| (a.count, a.kind.label()))
                .collect()
        };
        assert_eq!(counts(&c), counts(&g), "s = {s}");
        // Permuted starts: the same groups, ids and representatives.
        let perm: Vec<usize> = (0..k).map(|i| (i * 37 + 11) % k).collect();
        let shuffled: Vec<Signature> = perm.iter().map(|&i| sigs[i].clone()).collect();
        let h = Attractors::group(&shuffled, &tol);
        assert_eq!(h.attractors, g.attractors, "s = {s}");
        for (p, &i) in perm.iter().enumerate() {
            assert_eq!(h.ids[p], g.ids[i]);
        }
        per_value.push((s, sigs.into_iter().map(Some).collect::<Vec<_>>()));
        converged.push(Attractors::group(&ends, &tol).attractors.len());
    }
    let f = basin_fractions(per_value, &tol);
    // The count at each value is the count the converged runs support; where every start ends
    // on one orbit, that is one attractor holding every start.
    for (v, fr) in f.values.iter().enumerate() {
        eprintln!(
            "s = {}: {} attractors, far longer runs {}",
            fr.value,
            fr.attractors.len(),
            converged[v]
        );
        assert_eq!(fr.attractors.len(), converged[v], "s = {}", fr.value);
        if converged[v] == 1 {
            assert_eq!(fr.attractors[0].share, 1.0, "s = {}", fr.value);
            assert_eq!(fr.attractors[0].count, 64);
        }
    }
    // s = 1.9 holds two attractors (a period-2 and a period-1 orbit, in the long runs too);
    // from 1.95 on every start ends on the one period-1 orbit.
    assert_eq!(f.values[2].attractors.len(), 2, "{:?}", f.values[2]);
    for v in &f.values[3..] {
        assert_eq!(v.attractors.len(), 1, "s = {}: {:?}", v.value, v.attractors);
    }
}

/// A basin map near s = 1.897 (fig. 1's numerics, a 9 x 9 grid of starts) grouped through the
/// `/attractors` summary with its axes in either order and with its points added in a shuffled
/// order: the same attractors, and each start on the same one. And the count the converged runs
/// support: the same 81 starts run 600 periods longer (settled: their tolerances are rounding)
/// fall into exactly the map's groups, two starts on one attractor of the map exactly when
/// their long runs end within the identity threshold of each other.
#[test]
fn a_basin_map_with_its_axes_swapped_or_shuffled_is_grouped_as_far_longer_runs_say() {
    let axis = |p: &str| json!({"param": p, "start": -1.5, "stop": 1.5, "step": 0.375});
    let job_of = |axes: [&str; 2], discard: usize| {
        spec(json!({
            "model": {"alpha": 0.5, "s": 1.897},
            "numerics": {"discard": discard},
            "sweep": [axis(axes[0]), axis(axes[1])]
        }))
    };
    let run = |job: &JobSpec| -> Vec<PointResult> {
        (0..job.point_count())
            .into_par_iter()
            .map(|i| compute_point(&job.point(i)))
            .collect()
    };
    let map = |axes: [&str; 2]| {
        let job = job_of(axes, 50);
        let results = run(&job);
        let mut m = AttractorMap::new(&job).unwrap();
        // The same map keeping 16 rows a set, as a map of 250,000 points would.
        let mut m16 = AttractorMap::new(&job).unwrap().with_rows(MIN_SET_ROWS);
        for (i, r) in results.iter().enumerate() {
            m.add(i as u64, Some(r)).unwrap();
            m16.add(i as u64, Some(r)).unwrap();
        }
        let (whole, cut) = (m.finish().unwrap(), m16.finish().unwrap());
        assert_eq!(whole["points"], cut["points"], "16 rows against 64");
        for (a, b) in whole["attractors"]
            .as_array()
            .unwrap()
            .iter()
            .zip(cut["attractors"].as_array().unwrap())
        {
            assert_eq!((&a["id"], &a["count"]), (&b["id"], &b["count"]));
            assert_eq!(b["poincare"].as_array().unwrap().len(), MIN_SET_ROWS);
        }
        // The points added in a shuffled order (as workers finish them): the same answer.
        let n = results.len();
        let mut shuffled = AttractorMap::new(&job).unwrap();
        for i in (0..n).map(|i| (i * 29 + 7) % n) {
            shuffled.add(i as u64, Some(&results[i])).unwrap();
        }
        assert_eq!(
            shuffled.finish().unwrap(),
            whole,
            "{axes:?}: shuffled points"
        );
        let starts: Vec<(f64, f64)> = (0..job.point_count())
            .map(|i| {
                let ic = job.point(i).model.initial;
                (ic.x, ic.y)
            })
            .collect();
        (whole, starts)
    };
    let (a, a_starts) = map(["x0", "y0"]);
    let (b, b_starts) = map(["y0", "x0"]);
    assert_eq!(a["attractors"], b["attractors"]);
    let id = |answer: &serde_json::Value, i: usize| answer["points"][i].as_u64().unwrap();
    for (i, start) in a_starts.iter().enumerate() {
        let j = b_starts.iter().position(|s| s == start).unwrap();
        assert_eq!(id(&a, i), id(&b, j), "start {start:?}");
    }
    // The converged runs: the same starts, 650 periods discarded.
    let long_job = job_of(["x0", "y0"], 650);
    let tol = Tolerance::default();
    let ends: Vec<Signature> = run(&long_job).iter().map(Signature::of).collect();
    for e in &ends {
        assert!(e.tolerance(&tol) < 1e-6, "unsettled: {}", e.tolerance(&tol));
    }
    for i in 0..ends.len() {
        assert_eq!(long_job.point(i).model.initial, {
            let (x, y) = a_starts[i];
            rotorsweep_kernel::InitialState {
                x,
                y,
                ..long_job.point(i).model.initial
            }
        });
        for j in 0..i {
            assert_eq!(
                id(&a, i) == id(&a, j),
                same_attractor(&ends[i], &ends[j], &tol),
                "starts {:?} and {:?}",
                a_starts[i],
                a_starts[j]
            );
        }
    }
    let n = a["attractors"].as_array().unwrap().len();
    let converged = Attractors::group(&ends, &tol).attractors.len();
    eprintln!("basin map at s = 1.897: {n} attractors, far longer runs {converged}");
    assert_eq!(n, converged);
}
