//! The analyses' JSON answers on points the kernel computes: which jobs each applies to (the
//! codes the server's 409s carry), and that each answer agrees with the analysis function it
//! wraps, fed the same points another way.

use rotorsweep_explore::{
    boundaries, AttractorMap, BasinSummary, BoundarySummary, BranchSummary, Summary,
    MAX_SUMMARY_POINTS,
};
use rotorsweep_kernel::{compute_point, RegimeKind, Status};
use rotorsweep_spec::JobSpec;
use serde_json::json;

fn spec(v: serde_json::Value) -> JobSpec {
    JobSpec::parse(&v.to_string()).unwrap()
}

#[test]
fn each_summary_refuses_the_jobs_it_does_not_apply_to() {
    let plain = spec(json!({"sweep": [{"param": "s", "values": [0.5, 0.6]}]}));
    assert_eq!(
        BasinSummary::new(&plain).err().unwrap().code,
        "not_a_basins_job"
    );
    assert_eq!(
        BranchSummary::new(&plain).err().unwrap().code,
        "not_a_continuation_both_job"
    );
    let map = spec(json!({"sweep": [{"param": "x0", "values": [0.0, 0.1]},
                                    {"param": "y0", "values": [0.0, 0.1]}]}));
    assert_eq!(
        BoundarySummary::new(&map).err().unwrap().code,
        "not_one_axis"
    );
    assert!(AttractorMap::new(&map).is_ok());
    // One point above the limit.
    let n = MAX_SUMMARY_POINTS + 1;
    let big = json!({"sweep": [{"param": "s", "start": 1.0, "stop": 1.0 + (n - 1) as f64 * 1e-6, "step": 1e-6}]});
    let big = JobSpec::parse_with_limit(&big.to_string(), 10_000_000).unwrap();
    assert_eq!(big.max_index(), n);
    assert_eq!(
        AttractorMap::new(&big).err().unwrap().code,
        "too_many_points"
    );
}

#[test]
fn boundaries_and_attractors_answer_what_the_points_say() {
    let job = spec(json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 200, "discard": 20, "keep": 30},
        "sweep": [{"param": "s", "start": 0.9, "stop": 1.6, "step": 0.1}]
    }));
    let results: Vec<_> = (0..job.point_count())
        .map(|i| compute_point(&job.point(i)))
        .collect();
    let mut b = BoundarySummary::new(&job).unwrap();
    let mut a = AttractorMap::new(&job).unwrap();
    for (i, r) in results.iter().enumerate() {
        b.add(i as u64, Some(r)).unwrap();
        a.add(i as u64, Some(r)).unwrap();
    }
    // The reference: the boundaries function on (value, regime) in index order.
    let kinds: Vec<(f64, RegimeKind)> = results
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let k = match r.status {
                Status::Diverged { .. } => RegimeKind::Diverged,
                Status::Ok => r.regime.kind,
            };
            (job.point(i).model.s, k)
        })
        .collect();
    let expected: Vec<_> = boundaries(&kinds)
        .iter()
        .map(|x| {
            json!({"from": x.from.label(), "to": x.to.label(), "lo": x.lo, "hi": x.hi,
                   "unconverged": 0})
        })
        .collect();
    let got = b.finish().unwrap();
    assert_eq!(got["boundaries"], json!(expected));
    assert_eq!(got["points"], results.len());
    assert_eq!(got["unconverged"], 0);
    let map = a.finish().unwrap();
    let ids = map["points"].as_array().unwrap();
    assert_eq!(ids.len(), results.len());
    // An attractor's regime is a label: the most common of its points' regimes.
    for (a, att) in map["attractors"].as_array().unwrap().iter().enumerate() {
        let members: Vec<String> = ids
            .iter()
            .zip(&kinds)
            .filter(|(id, _)| id.as_u64() == Some(a as u64))
            .map(|(_, k)| k.1.label())
            .collect();
        let most = members
            .iter()
            .map(|l| members.iter().filter(|m| *m == l).count())
            .max()
            .unwrap();
        let label = att["regime"].as_str().unwrap();
        assert_eq!(
            members.iter().filter(|m| *m == label).count(),
            most,
            "{label} of {members:?}"
        );
    }
    let total: u64 = map["attractors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["count"].as_u64().unwrap())
        .sum();
    assert_eq!(total, results.len() as u64);
}

/// A continuation "both" job whose chains diverge (friction 0.1 above s ~ 2: the dry-friction
/// backward whirl grows without bound): the answer marks each point where a chain lost its
/// branch, flags the points after it as restarted (they are the kernel's points computed from
/// their own initial conditions, bit for bit), and leaves every pair with a restarted point out
/// of the hysteresis intervals.
#[test]
fn a_chain_that_diverges_is_marked_and_what_follows_is_left_out() {
    let job = spec(json!({
        "model": {"alpha": 0.5, "f": 0.1},
        "numerics": {"steps_per_period": 200, "discard": 30, "keep": 20},
        "sweep": [{"param": "s", "start": 1.6, "stop": 2.6, "step": 0.05,
                   "continuation": "both"}]
    }));
    let results = rotorsweep_explore::local::run(&job).unwrap();
    let mut b = BranchSummary::new(&job).unwrap();
    for (i, r) in &results {
        b.add(*i, Some(r)).unwrap();
    }
    let answer = b.finish().unwrap();
    let grid = job.grid_count() as u64;
    let diverged = |i: u64| matches!(results[i as usize].1.status, Status::Diverged { .. });
    let lost = answer["lost"].as_array().unwrap();
    let expected: usize = (0..2 * grid).filter(|&i| diverged(i)).count();
    assert!(expected > 0, "no point diverged: the test needs one");
    assert_eq!(lost.len(), expected, "{answer}");
    assert!(lost.iter().all(|l| l["cause"] == "diverged"));
    let mut restarted_seen = 0;
    for c in 0..job.chain_count() {
        let chain = job.chain(c);
        let mut after_loss = false;
        for &i in &chain {
            let g = (i % grid) as usize;
            let field = if i < grid {
                "up_restarted"
            } else {
                "down_restarted"
            };
            assert_eq!(answer["pairs"][g][field], after_loss, "point {i}");
            if after_loss {
                restarted_seen += 1;
            }
            after_loss |= diverged(i);
        }
    }
    assert!(restarted_seen > 0, "no chain went on after a divergence");
    // The point right after a divergence is the point computed from rest: a restart.
    for c in 0..job.chain_count() {
        let chain = job.chain(c);
        for w in chain.windows(2) {
            if diverged(w[0]) {
                let fresh = compute_point(&job.point(w[1] as usize));
                assert_eq!(results[w[1] as usize].1, fresh, "point {}", w[1]);
            }
        }
    }
    // No interval holds a value where either branch is restarted.
    for iv in answer["intervals"].as_array().unwrap() {
        for p in iv["pairs"].as_array().unwrap() {
            let g = answer["pairs"]
                .as_array()
                .unwrap()
                .iter()
                .position(|q| q["value"] == p["value"])
                .unwrap();
            let pair = &answer["pairs"][g];
            assert_eq!(pair["up_restarted"], false, "{pair}");
            assert_eq!(pair["down_restarted"], false, "{pair}");
        }
    }
}
