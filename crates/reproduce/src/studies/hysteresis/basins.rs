//! The basin map: a grid of starts (X0, Y0) at one s, grouped into attractors, and where the map
//! goes.

use rotorsweep_explore::{
    Attractor, Attractors, BranchInterval, BranchPair, SetDistance, Signature, Tolerance,
};

use super::super::shared::*;
use super::branches::*;

/// Starts per side of the basin map (41 x 41 over [`BASIN_RANGE`]: a step of 0.075, with the
/// rest start (0, 0) on the grid).
pub const BASIN_SIDE: usize = 41;
/// Starts per side of the basin map in quick mode.
pub const QUICK_BASIN_SIDE: usize = 7;
/// Attractors of the basin map the report lists one by one (the largest basins).
pub const BASIN_ROWS: usize = 12;
/// The range of X0 and of Y0 of the basin map (in units of the clearance; X'0 = Y'0 = 0).
pub const BASIN_RANGE: [f64; 2] = [-1.5, 1.5];

/// Why the basin map is drawn at its s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BasinChoice {
    /// The middle value of the longest hysteresis interval (the first of the longest).
    Hysteresis {
        /// The interval's first value.
        first: f64,
        /// Its last value.
        last: f64,
    },
    /// No interval: where the branches came closest to differing.
    Closest(SetDistance),
}

/// A basin map at one s of one diagram.
#[derive(Clone, Debug)]
pub struct BasinStudy {
    /// The diagram.
    pub preset: &'static str,
    /// Why this s.
    pub choice: BasinChoice,
    /// The point's parameters (rest start); every start of the map changes only X0 and Y0.
    pub base: PointParams,
    /// The values of X0 (the map's x axis).
    pub x0: Vec<f64>,
    /// The values of Y0 (its y axis).
    pub y0: Vec<f64>,
    /// Each start's result, X0 outermost.
    pub results: Vec<PointResult>,
    /// Each start's attractor.
    pub ids: Vec<usize>,
    /// The attractors, by id (the canonical order of their sets).
    pub attractors: Vec<Attractor>,
    /// The attractor the up branch's point at this s is on, if it is one of the map's (a
    /// member within the identity threshold of it: `Grouping::which`).
    pub up: Option<usize>,
    /// The same for the down branch.
    pub down: Option<usize>,
}

impl BasinStudy {
    /// The swept s.
    pub fn s(&self) -> f64 {
        self.base.model.s
    }

    /// Attractor `id`'s share of the starts.
    pub fn share(&self, id: usize) -> f64 {
        self.attractors
            .get(id)
            .map_or(0.0, |a| a.count as f64 / self.results.len().max(1) as f64)
    }
}

/// Where the basin map goes: inside the interval with the most values where both branches are
/// on cycles ([`two_cycles`]), then with the most where one is ([`with_cycle`]), then the
/// longest (the first on a tie), at the middle of its firmest values; without an interval, at
/// the value closest to differing. A map where the branches are two cycles has a few basins
/// with clear edges; one at a chaotic branch splits into as many "attractors" as the grouping's
/// heuristic cannot join. Returns (diagram, grid index, why); None only for diagrams without
/// values.
pub fn basin_site(sweeps: &[BranchSweep]) -> Option<(usize, usize, BasinChoice)> {
    let mut best: Option<(usize, &BranchInterval)> = None;
    let rank = |iv: &BranchInterval| (two_cycle_count(iv), cycle_count(iv), iv.pairs.len());
    for (d, s) in sweeps.iter().enumerate() {
        for iv in &s.intervals {
            if best.is_none_or(|(_, b)| rank(iv) > rank(b)) {
                best = Some((d, iv));
            }
        }
    }
    if let Some((d, iv)) = best {
        let firm: fn(&BranchPair) -> bool = if two_cycle_count(iv) > 0 {
            two_cycles
        } else if cycle_count(iv) > 0 {
            with_cycle
        } else {
            |_| true
        };
        let chosen: Vec<&BranchPair> = iv.pairs.iter().filter(|p| firm(p)).collect();
        let value = chosen[chosen.len() / 2].value;
        let index = sweeps[d].xs.iter().position(|x| *x == value)?;
        return Some((
            d,
            index,
            BasinChoice::Hysteresis {
                first: iv.first,
                last: iv.last,
            },
        ));
    }
    sweeps
        .iter()
        .enumerate()
        .filter_map(|(d, s)| s.closest.map(|c| (d, c)))
        .max_by(|a, b| a.1.distance.ratio().total_cmp(&b.1.distance.ratio()))
        .map(|(d, c)| (d, c.index, BasinChoice::Closest(c.distance)))
}

/// `side` evenly spaced values over [`BASIN_RANGE`], ends included.
pub fn basin_axis(side: usize) -> Vec<f64> {
    let [lo, hi] = BASIN_RANGE;
    let n = side.max(2);
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

/// The basin map at grid index `index` of `sweep`: `side` x `side` starts, grouped into
/// attractors (`Attractors::group`: the same in any order of the starts).
pub fn basin_study(
    pool: &ThreadPool,
    sweep: &BranchSweep,
    index: usize,
    choice: BasinChoice,
    side: usize,
) -> BasinStudy {
    let base = sweep.params[index];
    let x0 = basin_axis(side);
    let y0 = basin_axis(side);
    let starts: Vec<PointParams> = x0
        .iter()
        .flat_map(|&x| {
            y0.iter().map(move |&y| {
                let mut p = base;
                p.model.initial.x = x;
                p.model.initial.y = y;
                p.model.initial.xdot = 0.0;
                p.model.initial.ydot = 0.0;
                p
            })
        })
        .collect();
    let results = compute(pool, &starts);
    let tol = Tolerance::default();
    let sets: Vec<Signature> = results.iter().map(Signature::of).collect();
    let grouping = Attractors::group(&sets, &tol);
    let ids = grouping.ids.clone();
    let attractors = grouping.attractors.clone();
    let matching = |r: &PointResult| grouping.which(&sets, &Signature::of(r), &tol);
    BasinStudy {
        preset: sweep.preset,
        choice,
        base,
        up: matching(&sweep.up[index]),
        down: matching(&sweep.down[index]),
        x0,
        y0,
        results,
        ids,
        attractors,
    }
}
