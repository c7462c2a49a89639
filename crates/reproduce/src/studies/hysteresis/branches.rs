//! The two continuation chains of a diagram over s, and where they end on different attractors.

use rayon::prelude::*;
use rotorsweep_explore::{
    branch_differences, restarted, same_attractor, set_distance, BranchInterval, BranchPair,
    SetDistance, Signature, Tolerance,
};
use rotorsweep_kernel::{compute_chain, RegimeKind, Status};

use crate::markdown::fmt_x;

use super::super::shared::*;

/// The diagrams over s the paper draws, each searched for hysteresis: fig. 1 (alpha = 0.5),
/// fig. 3 (alpha = 1.0) and fig. 26 (alpha = 0.5 with zeta = 0.06, beta = 0.3). Fig. 2 is
/// fig. 1 at N = 300, a time-step check rather than another diagram of the model.
pub const HYSTERESIS_DIAGRAMS: &[&str] = &["fig1", "fig3", "fig26"];

/// One value of a diagram and how far apart the two branches' Poincare sets are there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BranchDistance {
    /// The position in the grid.
    pub index: usize,
    /// The value of s.
    pub value: f64,
    /// The set distance and the bound it is weighed against.
    pub distance: SetDistance,
}

/// One diagram computed up and down.
#[derive(Clone, Debug)]
pub struct BranchSweep {
    /// The preset.
    pub preset: &'static str,
    /// The values of s, ascending.
    pub xs: Vec<f64>,
    /// Each value's parameters (the preset's under this run's settings).
    pub params: Vec<PointParams>,
    /// The up chain's results, in ascending s.
    pub up: Vec<PointResult>,
    /// The down chain's results, also in ascending s.
    pub down: Vec<PointResult>,
    /// Where the branches differ.
    pub intervals: Vec<BranchInterval>,
    /// Values where both branches went to the same attractor.
    pub same: usize,
    /// Values where either branch restarted from rest after its chain diverged (not compared:
    /// `rotorsweep_explore::branches`).
    pub restarted: usize,
    /// Values where both branches are bounded and compared (their sets' distance weighed).
    pub same_regime: usize,
    /// The largest set distance between the branches over the values of the same bounded
    /// regime.
    pub largest: Option<BranchDistance>,
    /// Where the branches, on one attractor, came closest to differing: the largest ratio of
    /// distance to bound below 1.
    pub closest: Option<BranchDistance>,
}

impl BranchSweep {
    /// Compares the two branches of one diagram (`up[i]` and `down[i]` at `xs[i]`).
    pub fn new(
        preset: &'static str,
        xs: Vec<f64>,
        params: Vec<PointParams>,
        up: Vec<PointResult>,
        down: Vec<PointResult>,
    ) -> BranchSweep {
        let tol = Tolerance::default();
        let up_sig: Vec<Option<Signature>> = up.iter().map(|r| Some(Signature::of(r))).collect();
        let down_sig: Vec<Option<Signature>> =
            down.iter().map(|r| Some(Signature::of(r))).collect();
        let intervals = branch_differences(&xs, &up_sig, &down_sig, &tol);
        let lost = |r: &PointResult| matches!(r.status, Status::Diverged { .. });
        let up_restarted = restarted(up.iter().map(lost));
        let mut down_restarted = restarted(down.iter().rev().map(lost));
        down_restarted.reverse();
        let mut same = 0;
        let mut restarted_values = 0;
        let mut same_regime = 0;
        let mut largest: Option<BranchDistance> = None;
        let mut closest: Option<BranchDistance> = None;
        for (i, (u, d)) in up_sig.iter().zip(&down_sig).enumerate() {
            if up_restarted[i] || down_restarted[i] {
                restarted_values += 1;
                continue;
            }
            let (Some(u), Some(d)) = (u, d) else { continue };
            if same_attractor(u, d, &tol) {
                same += 1;
            }
            let Some(distance) = set_distance(u, d, &tol) else {
                continue;
            };
            same_regime += 1;
            let at = BranchDistance {
                index: i,
                value: xs[i],
                distance,
            };
            if largest.is_none_or(|l| distance.hausdorff > l.distance.hausdorff) {
                largest = Some(at);
            }
            if distance.ratio() <= 1.0
                && closest.is_none_or(|c| distance.ratio() > c.distance.ratio())
            {
                closest = Some(at);
            }
        }
        BranchSweep {
            preset,
            xs,
            params,
            up,
            down,
            intervals,
            same,
            restarted: restarted_values,
            same_regime,
            largest,
            closest,
        }
    }

    /// Values where the branches differ.
    pub fn differing(&self) -> usize {
        self.intervals.iter().map(|iv| iv.pairs.len()).sum()
    }

    /// Values where the branches differ and at least one of them is on a cycle.
    pub fn differing_with_cycle(&self) -> usize {
        self.intervals.iter().map(cycle_count).sum()
    }

    /// The alpha of the diagram.
    pub fn alpha(&self) -> f64 {
        self.params.first().map_or(0.0, |p| p.model.alpha)
    }

    /// The diagram's parameters in words: "alpha = 0.5, zeta = 0.1342, beta = 0.5".
    pub fn label(&self) -> String {
        self.params.first().map_or_else(String::new, |p| {
            format!(
                "alpha = {}, zeta = {}, beta = {}",
                fmt_x(p.model.alpha),
                fmt_x(p.model.zeta),
                fmt_x(p.model.beta)
            )
        })
    }
}

/// True when at least one branch of a differing pair is periodic. Such a difference is firm: a
/// cycle has converged to the period test's 1e-5 and the other branch is not on it. Between two
/// non-periodic branches the comparison is weaker: two samples of one chaotic set can lie
/// farther apart than the grouping's tenth of the set's diameter, and a point near the chaos
/// threshold of the LLE can be classified either way.
pub fn with_cycle(p: &BranchPair) -> bool {
    matches!(p.up, RegimeKind::Periodic(_)) || matches!(p.down, RegimeKind::Periodic(_))
}

/// True when both branches of a differing pair are periodic: two coexisting cycles (another
/// period, or the same period on another cycle), the firmest kind of difference.
pub fn two_cycles(p: &BranchPair) -> bool {
    matches!(p.up, RegimeKind::Periodic(_)) && matches!(p.down, RegimeKind::Periodic(_))
}

/// The values of an interval where both branches are on cycles ([`two_cycles`]).
pub fn two_cycle_count(iv: &BranchInterval) -> usize {
    iv.pairs.iter().filter(|p| two_cycles(p)).count()
}

/// The values of an interval where a branch is on a cycle ([`with_cycle`]).
pub fn cycle_count(iv: &BranchInterval) -> usize {
    iv.pairs.iter().filter(|p| with_cycle(p)).count()
}

/// Computes `presets` (sweeps over s) as two continuation chains each, all chains in parallel
/// on `pool` and each in order.
pub fn branch_sweeps(
    pool: &ThreadPool,
    settings: Settings,
    presets: &[&'static str],
) -> Result<Vec<BranchSweep>, ReproduceError> {
    let mut inputs = Vec::with_capacity(presets.len());
    for &name in presets {
        let (param, params) = sweep_points(name, settings, Grid::Preset)?;
        let xs: Vec<f64> = params.iter().map(|p| param.value(&p.model)).collect();
        inputs.push((name, xs, params));
    }
    let chains: Vec<(usize, bool)> = (0..inputs.len())
        .flat_map(|d| [(d, false), (d, true)])
        .collect();
    let results = pool.install(|| {
        chains
            .par_iter()
            .map(|&(d, down)| {
                let mut params = inputs[d].2.clone();
                if down {
                    params.reverse();
                }
                let mut out: Vec<PointResult> = compute_chain(&params, None)?
                    .into_iter()
                    .map(|(r, _)| r)
                    .collect();
                if down {
                    out.reverse();
                }
                Ok(out)
            })
            .collect::<Result<Vec<_>, rotorsweep_kernel::StateError>>()
    })?;
    let mut results = results.into_iter();
    let mut out = Vec::with_capacity(inputs.len());
    for (name, xs, params) in inputs {
        let (Some(up), Some(down)) = (results.next(), results.next()) else {
            unreachable!("two chains per diagram");
        };
        out.push(BranchSweep::new(name, xs, params, up, down));
    }
    Ok(out)
}
