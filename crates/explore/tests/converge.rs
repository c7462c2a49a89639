//! Identity on points of the convergence mode (`numerics.converge`): the README's basins
//! example converged first, its groups checked against the same starts run far longer with
//! the plain fixed discard; and points that reach their cap unconverged, reported apart by
//! `/attractors` and `/basins` and grouped nowhere.

use std::time::Instant;

use rayon::prelude::*;
use rotorsweep_explore::{
    same_attractor, AttractorMap, Attractors, BasinSummary, Signature, Summary, Tolerance,
};
use rotorsweep_kernel::{compute_point, PointResult};
use rotorsweep_spec::JobSpec;
use serde_json::{json, Value};

fn spec(v: Value) -> JobSpec {
    JobSpec::parse_with_limit(&v.to_string(), 100_000_000).unwrap()
}

/// The README's basins job (alpha 0.5, 64 starts in x0, y0 in [-1, 1], the paper's numerics)
/// at `values` of s, with numerics.converge `converge`.
fn basins(values: &[f64], converge: Value) -> (JobSpec, Vec<PointResult>) {
    let job = spec(json!({
        "model": {"alpha": 0.5},
        "numerics": {"discard": 50, "keep": 100, "converge": converge},
        "basins": {"samples": 64, "seed": 1, "x0": [-1, 1], "y0": [-1, 1]},
        "sweep": [{"param": "s", "values": values}]
    }));
    let results = (0..job.point_count())
        .into_par_iter()
        .map(|i| compute_point(&job.point(i)))
        .collect();
    (job, results)
}

fn summary(results: &[PointResult], mut s: impl Summary) -> Value {
    for (i, r) in results.iter().enumerate() {
        s.add(i as u64, Some(r)).unwrap();
    }
    s.finish().unwrap()
}

/// Converged with the defaults (blocks of 64, 1e-4, cap 2,000), every start of the example at
/// every 0.05 of s = 1.8 .. 2.2 but 1.85 converges (in 128 .. 320 periods), and at each value the groups are what the same starts
/// say when run 600 periods past their convergence with the plain discard: members of one
/// group end within the identity threshold of each other, members of different groups do not.
/// Where every start ends on one orbit there is exactly one attractor, share 1.0; the basin
/// summary counts no unconverged sample.
#[test]
fn converged_groups_are_what_far_longer_runs_say() {
    // Not 1.85: a torus there whose 64-row samples, run far longer from different starts,
    // are not always one attractor to each other (the identity rule's sampling limit, not a
    // transient; crates/explore/tests/identity.rs checks it with equal run lengths).
    let values = [1.8, 1.9, 1.95, 2.0, 2.05, 2.1, 2.15, 2.2];
    let t = Instant::now();
    let (job, results) = basins(&values, json!({}));
    eprintln!("{} points converged in {:.1?}", results.len(), t.elapsed());
    let k = 64;
    let tol = Tolerance::default();
    for r in &results {
        let c = r
            .convergence
            .expect("every point of the job converges or says not");
        assert!(c.converged, "{c:?}");
    }
    let periods: Vec<usize> = results
        .iter()
        .map(|r| r.convergence.unwrap().periods)
        .collect();
    eprintln!(
        "periods of the phase: {} .. {}",
        periods.iter().min().unwrap(),
        periods.iter().max().unwrap()
    );
    // The reference: each start run with the plain discard 600 periods past its convergence.
    let ends: Vec<Signature> = (0..job.point_count())
        .into_par_iter()
        .map(|i| {
            let mut p = job.point(i);
            p.numerics.converge = None;
            p.numerics.discard = 50 + periods[i] + 600;
            Signature::of(&compute_point(&p))
        })
        .collect();
    let b = summary(&results, BasinSummary::new(&job).unwrap());
    for (v, &s) in values.iter().enumerate() {
        let sigs: Vec<Signature> = results[v * k..(v + 1) * k]
            .iter()
            .map(Signature::of)
            .collect();
        let g = Attractors::group(&sigs, &tol);
        let long = &ends[v * k..(v + 1) * k];
        for i in 0..k {
            for j in 0..k {
                let one = same_attractor(&long[i], &long[j], &tol);
                assert_eq!(g.ids[i] == g.ids[j], one, "s = {s}, starts {i} and {j}");
            }
        }
        let long_count = Attractors::group(long, &tol).attractors.len();
        let at = &b["values"][v];
        let n = at["attractors"].as_array().unwrap().len();
        eprintln!("s = {s}: {n} attractors, far longer runs {long_count}");
        assert_eq!(n, long_count, "s = {s}");
        assert_eq!(at["unconverged"], 0);
        if long_count == 1 {
            assert_eq!(at["attractors"][0]["share"], 1.0);
            assert_eq!(at["attractors"][0]["count"], 64);
        }
    }
}

/// A cap too short for the transients (two blocks of 16 periods, a tolerance of 1e-3; 90 of
/// the 128 points do not converge): the
/// points that did not converge are in no attractor of `/attractors` (their entries null) and
/// in no share of `/basins`; both count them as `unconverged`, and the shares of the others
/// still add up to 1.
#[test]
fn unconverged_points_are_reported_apart() {
    let values = [1.9, 2.2];
    let (job, results) = basins(&values, json!({"block": 16, "tolerance": 1e-3, "cap": 32}));
    let unconverged: Vec<bool> = results
        .iter()
        .map(|r| !r.convergence.unwrap().converged)
        .collect();
    let total = unconverged.iter().filter(|&&u| u).count();
    eprintln!("{total} of {} unconverged", results.len());
    assert!(total > 0 && total < results.len());
    let a = summary(&results, AttractorMap::new(&job).unwrap());
    assert_eq!(a["unconverged"], total);
    let points = a["points"].as_array().unwrap();
    for (i, u) in unconverged.iter().enumerate() {
        assert_eq!(points[i].is_null(), *u, "point {i}");
    }
    let grouped: u64 = a["attractors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["count"].as_u64().unwrap())
        .sum();
    assert_eq!(grouped as usize, results.len() - total);
    let b = summary(&results, BasinSummary::new(&job).unwrap());
    for (v, at) in b["values"].as_array().unwrap().iter().enumerate() {
        let here = unconverged[v * 64..(v + 1) * 64]
            .iter()
            .filter(|&&u| u)
            .count();
        assert_eq!(at["unconverged"], here);
        assert_eq!(at["failed"], 0);
        let atts = at["attractors"].as_array().unwrap();
        let counted: u64 = atts.iter().map(|x| x["count"].as_u64().unwrap()).sum();
        assert_eq!(counted as usize, 64 - here);
        if here < 64 {
            let shares: f64 = atts.iter().map(|x| x["share"].as_f64().unwrap()).sum();
            assert!((shares - 1.0).abs() < 1e-12, "{shares}");
        }
    }
    // The same job without the mode groups every point (nothing is unconverged).
    let (plain, plain_results) = basins(&values, Value::Null);
    let a = summary(&plain_results, AttractorMap::new(&plain).unwrap());
    assert_eq!(a["unconverged"], 0);
}
