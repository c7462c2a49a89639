//! A search for hysteresis in the paper's model (issue 12): every diagram the paper sweeps s
//! in (fig. 1 and fig. 26 at alpha = 0.5, fig. 3 at alpha = 1.0) recomputed as two
//! continuation chains, one up the s grid and one down it, each point starting from the whole
//! discrete state its neighbour ended in (`rotorsweep_kernel::compute_chain`), with the
//! diagram's own numerics and grid. Where the two branches end on different attractors
//! (`rotorsweep_explore::branch_differences`: another regime, or the same regime on another
//! Poincare set) the rotor has two coexisting motions at that speed, and which one it shows
//! depends on the way it came.
//!
//! A basin map then looks at one such s from the other side: a grid of starts (X0, Y0) at rest
//! velocities, each computed as a point from its initial conditions, grouped into attractors
//! (`rotorsweep_explore::Attractors`), each attractor matched against the two branches' orbits.
//! Without a hysteresis interval the map is drawn where the branches came closest to differing.

use std::fmt::Write as _;

use rayon::prelude::*;
use rotorsweep_explore::{
    branch_differences, same_attractor, set_distance, Attractor, Attractors, BranchInterval,
    BranchPair, SetDistance, Signature, Tolerance,
};
use rotorsweep_kernel::{compute_chain, RegimeKind};
use rotorsweep_plot::{render_file, BasinMap, BranchDiagram};

use crate::markdown::{conclusions, fmt_pct, fmt_x, table};
use crate::report::figure_label;

use super::*;

/// The diagrams over s the paper draws, each searched for hysteresis: fig. 1 (alpha = 0.5),
/// fig. 3 (alpha = 1.0) and fig. 26 (alpha = 0.5 with zeta = 0.06, beta = 0.3). Fig. 2 is
/// fig. 1 at N = 300, a time-step check rather than another diagram of the model.
pub const HYSTERESIS_DIAGRAMS: &[&str] = &["fig1", "fig3", "fig26"];

/// Starts per side of the basin map (41 x 41 over [`BASIN_RANGE`]: a step of 0.075, with the
/// rest start (0, 0) on the grid).
pub const BASIN_SIDE: usize = 41;
/// Starts per side of the basin map in quick mode.
pub const QUICK_BASIN_SIDE: usize = 7;
/// Attractors of the basin map the report lists one by one (the largest basins).
pub const BASIN_ROWS: usize = 12;
/// The range of X0 and of Y0 of the basin map (in units of the clearance; X'0 = Y'0 = 0).
pub const BASIN_RANGE: [f64; 2] = [-1.5, 1.5];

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
    /// Values where both branches have the same bounded regime (their sets compared).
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
        let mut same = 0;
        let mut same_regime = 0;
        let mut largest: Option<BranchDistance> = None;
        let mut closest: Option<BranchDistance> = None;
        for (i, (u, d)) in up_sig.iter().zip(&down_sig).enumerate() {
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
    /// The attractors, in order of discovery.
    pub attractors: Vec<Attractor>,
    /// The attractor the up branch's point at this s is on, if it is one of the map's.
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
/// attractors in index order.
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
    let mut groups = Attractors::new(tol);
    let ids: Vec<usize> = results
        .iter()
        .map(|r| groups.assign(Signature::of(r)))
        .collect();
    let attractors = groups.list().to_vec();
    let matching = |r: &PointResult| {
        let s = Signature::of(r);
        attractors
            .iter()
            .find(|a| same_attractor(&a.representative, &s, &tol))
            .map(|a| a.id)
    };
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

/// What the study found.
#[derive(Clone, Debug)]
pub struct HysteresisStudy {
    /// One per diagram of [`HYSTERESIS_DIAGRAMS`].
    pub sweeps: Vec<BranchSweep>,
    /// The basin map.
    pub basins: Option<BasinStudy>,
    /// Points computed: both chains of every diagram and the basin map's starts.
    pub points: usize,
    /// Wall time of the chains, seconds.
    pub chain_seconds: f64,
    /// Wall time of the basin map, seconds.
    pub basin_seconds: f64,
}

/// Computes the study.
pub fn hysteresis_study(
    pool: &ThreadPool,
    settings: Settings,
) -> Result<HysteresisStudy, ReproduceError> {
    let t = std::time::Instant::now();
    let sweeps = branch_sweeps(pool, settings, HYSTERESIS_DIAGRAMS)?;
    let chain_seconds = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let side = if settings.quick {
        QUICK_BASIN_SIDE
    } else {
        BASIN_SIDE
    };
    let basins = basin_site(&sweeps)
        .map(|(d, index, choice)| basin_study(pool, &sweeps[d], index, choice, side));
    let points = sweeps.iter().map(|s| 2 * s.xs.len()).sum::<usize>()
        + basins.as_ref().map_or(0, |b| b.results.len());
    Ok(HysteresisStudy {
        sweeps,
        basins,
        points,
        chain_seconds,
        basin_seconds: t.elapsed().as_secs_f64(),
    })
}

/// The branch figure's file of a diagram.
pub fn branch_file(preset: &str) -> String {
    format!("study-hysteresis-{preset}.png")
}

/// The basin map's file.
pub const BASIN_FILE: &str = "study-basins.png";

fn plot_error(path: &Path) -> impl FnOnce(rotorsweep_plot::PlotError) -> ReproduceError + '_ {
    move |source| ReproduceError::Plot {
        path: path.to_path_buf(),
        source,
    }
}

/// The study with its figures drawn into `fig_dir`: one branch diagram per diagram and the
/// basin map.
pub fn run(
    pool: &ThreadPool,
    settings: Settings,
    fig_dir: &Path,
) -> Result<(HysteresisStudy, Vec<PathBuf>), ReproduceError> {
    let study = hysteresis_study(pool, settings)?;
    let mut files = Vec::new();
    for s in &study.sweeps {
        let path = fig_dir.join(branch_file(s.preset));
        let marked: Vec<(f64, f64)> = s.intervals.iter().map(|iv| (iv.first, iv.last)).collect();
        let mut figure = BranchDiagram {
            title: format!(
                "{} continued up (blue) and down (orange) in s, {}; grey: the branches differ",
                figure_label(s.preset),
                s.label()
            ),
            param: "s".into(),
            xs: &s.xs,
            branches: [("up", &s.up), ("down", &s.down)],
            marked: &marked,
            size: (1200, 900),
        };
        render_file(&mut figure, &path).map_err(plot_error(&path))?;
        files.push(path);
    }
    if let Some(b) = &study.basins {
        let path = fig_dir.join(BASIN_FILE);
        let labels: Vec<String> = b.attractors.iter().map(|a| attractor_label(b, a)).collect();
        let ids: Vec<Option<usize>> = b.ids.iter().map(|&i| Some(i)).collect();
        let mut figure = BasinMap {
            title: format!(
                "Basins at s = {} ({}), X'0 = Y'0 = 0",
                fmt_x(b.s()),
                figure_label(b.preset)
            ),
            x: ("X0".into(), &b.x0),
            y: ("Y0".into(), &b.y0),
            ids: &ids,
            labels: &labels,
            size: (900, 860),
        };
        render_file(&mut figure, &path).map_err(plot_error(&path))?;
        files.push(path);
    }
    Ok((study, files))
}

/// "attractor 0: period-1, 62% (the up branch's)".
fn attractor_label(b: &BasinStudy, a: &Attractor) -> String {
    let mut whose = Vec::new();
    if b.up == Some(a.id) {
        whose.push("the up branch's");
    }
    if b.down == Some(a.id) {
        whose.push("the down branch's");
    }
    let whose = if whose.is_empty() {
        String::new()
    } else {
        format!(" ({})", whose.join(", "))
    };
    format!(
        "attractor {}: {}, {}{whose}",
        a.id,
        a.representative.kind().label(),
        fmt_pct(b.share(a.id))
    )
}

/// "chaotic / quasi-periodic 3, period-1 / period-1 2".
fn pair_counts(iv: &BranchInterval) -> String {
    let mut counts: Vec<((RegimeKind, RegimeKind), usize)> = Vec::new();
    for p in &iv.pairs {
        match counts.iter_mut().find(|(k, _)| *k == (p.up, p.down)) {
            Some((_, c)) => *c += 1,
            None => counts.push(((p.up, p.down), 1)),
        }
    }
    counts
        .iter()
        .map(|((u, d), c)| format!("{} / {} {c}", u.label(), d.label()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The range of X over an attractor's Poincare set: "X -0.412 .. 0.981".
fn x_range(a: &Attractor) -> String {
    let rows = a.representative.rows();
    if rows.is_empty() {
        return "no set".into();
    }
    let lo = rows.iter().map(|r| r[0]).fold(f64::INFINITY, f64::min);
    let hi = rows.iter().map(|r| r[0]).fold(f64::NEG_INFINITY, f64::max);
    format!("X {lo:.3} .. {hi:.3}")
}

impl HysteresisStudy {
    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let mut out = Vec::new();
        let compared: usize = self.sweeps.iter().map(|s| s.xs.len()).sum();
        let differing: usize = self.sweeps.iter().map(BranchSweep::differing).sum();
        let intervals: usize = self.sweeps.iter().map(|s| s.intervals.len()).sum();
        let names: Vec<String> = self.sweeps.iter().map(|s| figure_label(s.preset)).collect();
        if intervals == 0 {
            let largest = self
                .sweeps
                .iter()
                .filter_map(|s| s.largest.map(|l| (s, l)))
                .max_by(|a, b| a.1.distance.hausdorff.total_cmp(&b.1.distance.hausdorff));
            let mut s = format!(
                "No hysteresis: over the {compared} values of s of {} the up and down branches went to the same attractor at every value",
                names.join(", ")
            );
            if let Some((sw, l)) = largest {
                let _ = write!(
                    s,
                    "; the largest Hausdorff distance between their Poincare sets is {:.2e} (at s = {} of {}), {:.2} of the bound {:.2e} within which two sets are one attractor",
                    l.distance.hausdorff,
                    fmt_x(l.value),
                    figure_label(sw.preset),
                    l.distance.ratio(),
                    l.distance.bound
                );
            }
            s.push('.');
            out.push(s);
        } else {
            let cycles: usize = self
                .sweeps
                .iter()
                .map(BranchSweep::differing_with_cycle)
                .sum();
            let firm = if cycles == 0 {
                "at none of them is a branch on a cycle, so each may be one quasi-periodic or chaotic set sampled twice (or a point at the chaos threshold classified twice) rather than two coexisting attractors".to_owned()
            } else {
                let two: usize = self
                    .sweeps
                    .iter()
                    .flat_map(|s| &s.intervals)
                    .map(two_cycle_count)
                    .sum();
                format!(
                    "at {cycles} of them a branch is on a cycle that the other is not on ({two} with both branches on cycles: two coexisting cycles), a firm sign of coexisting motions; at the other {} both branches are quasi-periodic, chaotic or diverged, where two samples of one set can also differ",
                    differing - cycles
                )
            };
            out.push(format!(
                "The up and down branches differ at {differing} of {compared} values of s, in {intervals} intervals ({}); {firm}.",
                self.sweeps
                    .iter()
                    .map(|s| format!(
                        "{} at {} of {} values in {} interval{}",
                        figure_label(s.preset),
                        s.differing(),
                        s.xs.len(),
                        s.intervals.len(),
                        if s.intervals.len() == 1 { "" } else { "s" }
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            for s in &self.sweeps {
                let Some(longest) = s.intervals.iter().max_by_key(|iv| iv.pairs.len()) else {
                    continue;
                };
                let same = s
                    .intervals
                    .iter()
                    .map(BranchInterval::same_regime_count)
                    .sum::<usize>();
                out.push(format!(
                    "In {} ({}) the branches differ at {} values, {} of them with a branch on a cycle and {same} with the same regime on another Poincare set; the longest interval is s = {} .. {} ({} values: {}).",
                    figure_label(s.preset),
                    s.label(),
                    s.differing(),
                    s.differing_with_cycle(),
                    fmt_x(longest.first),
                    fmt_x(longest.last),
                    longest.pairs.len(),
                    pair_counts(longest),
                ));
            }
        }
        if let Some(b) = &self.basins {
            let at = match b.choice {
                BasinChoice::Hysteresis { first, last } => format!(
                    "inside the interval s = {} .. {}",
                    fmt_x(first),
                    fmt_x(last)
                ),
                BasinChoice::Closest(d) => format!(
                    "where the branches came closest to differing (set distance {:.2} of the bound)",
                    d.ratio()
                ),
            };
            let largest = b
                .attractors
                .iter()
                .max_by_key(|a| a.count)
                .map(|a| attractor_label(b, a))
                .unwrap_or_default();
            let branches = match (b.up, b.down) {
                (Some(u), Some(d)) if u == d => {
                    format!("both branches' orbits are attractor {u}")
                }
                (Some(u), Some(d)) => {
                    format!("the up branch's orbit is attractor {u}, the down branch's {d}")
                }
                (Some(u), None) => format!(
                    "the up branch's orbit is attractor {u}; the down branch's is none of the map's"
                ),
                (None, Some(d)) => format!(
                    "the down branch's orbit is attractor {d}; the up branch's is none of the map's"
                ),
                (None, None) => "neither branch's orbit is among the map's attractors".into(),
            };
            out.push(format!(
                "At s = {} of {} ({at}) the {} starts of the basin map go to {} attractor{}; the largest basin is {largest}; {branches}.",
                fmt_x(b.s()),
                figure_label(b.preset),
                b.results.len(),
                b.attractors.len(),
                if b.attractors.len() == 1 { "" } else { "s" },
            ));
            let loose = b
                .attractors
                .iter()
                .filter(|a| {
                    matches!(
                        a.representative.kind(),
                        RegimeKind::QuasiPeriodic | RegimeKind::Chaotic
                    )
                })
                .count();
            if loose > 1 {
                out.push(format!(
                    "{loose} of these attractors are quasi-periodic or chaotic; the grouping compares such sets by a heuristic (a tenth of the set's diameter) that can split one set sampled from different starts, so they may be fewer."
                ));
            }
        }
        out
    }

    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let _ = writeln!(
            o,
            "### Hysteresis: the diagrams continued up and down in s\n"
        );
        let _ = writeln!(
            o,
            "Each diagram over s is recomputed as two continuation chains on its own grid and \
             numerics: up the grid and down it, every point starting from the full discrete \
             state (X, X', Y, Y' and both operators' histories) its neighbour ended in, the \
             first from rest. At each value the two branches' points are compared as \
             attractors (`rotorsweep_explore::same_attractor`: the same regime and the same \
             Poincare set within a tolerance, 1e-3 of the orbit's scale for cycles, a tenth of \
             the set's diameter for the others). Hausdorff distances are in (X, X', Y, Y'), \
             in units of the clearance; the ratio is the distance over the bound within which \
             two sets are one attractor.\n"
        );
        let rows: Vec<Vec<String>> = self
            .sweeps
            .iter()
            .map(|s| {
                let dist = |d: Option<BranchDistance>| {
                    d.map_or("none".into(), |d| {
                        format!(
                            "{:.2e} at s = {} (ratio {:.2})",
                            d.distance.hausdorff,
                            fmt_x(d.value),
                            d.distance.ratio()
                        )
                    })
                };
                vec![
                    format!("[{}](#{})", figure_label(s.preset), s.preset),
                    s.label(),
                    s.xs.len().to_string(),
                    s.same.to_string(),
                    s.differing().to_string(),
                    s.intervals.len().to_string(),
                    s.same_regime.to_string(),
                    dist(s.largest),
                    dist(s.closest),
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "diagram",
                "parameters",
                "values of s",
                "same attractor",
                "branches differ",
                "intervals",
                "same regime (sets compared)",
                "largest set distance",
                "closest to differing (one attractor)",
            ],
            &rows,
        ));
        o.push('\n');
        let rows: Vec<Vec<String>> = self
            .sweeps
            .iter()
            .flat_map(|s| {
                s.intervals.iter().map(|iv| {
                    vec![
                        figure_label(s.preset),
                        format!("{} .. {}", fmt_x(iv.first), fmt_x(iv.last)),
                        iv.pairs.len().to_string(),
                        two_cycle_count(iv).to_string(),
                        cycle_count(iv).to_string(),
                        iv.same_regime_count().to_string(),
                        pair_counts(iv),
                    ]
                })
            })
            .collect();
        if rows.is_empty() {
            let _ = writeln!(o, "The branches differ nowhere.\n");
        } else {
            let _ = writeln!(o, "Every interval where the branches differ:\n");
            o.push_str(&table(
                &[
                    "diagram",
                    "s",
                    "values",
                    "both on cycles",
                    "with a branch on a cycle",
                    "same regime, other set",
                    "regimes (up / down) and values",
                ],
                &rows,
            ));
            o.push('\n');
        }
        for s in &self.sweeps {
            let _ = writeln!(
                o,
                "![{} up and down](figures/{})\n",
                figure_label(s.preset),
                branch_file(s.preset)
            );
        }
        if let Some(b) = &self.basins {
            let _ = writeln!(
                o,
                "**Basin map at s = {}** ({}, {}): {} x {} starts (X0, Y0) in [{}, {}]^2 at rest \
                 velocities, each computed from its initial conditions with the diagram's \
                 numerics and grouped into attractors in index order.\n",
                fmt_x(b.s()),
                figure_label(b.preset),
                self.sweeps
                    .iter()
                    .find(|s| s.preset == b.preset)
                    .map_or_else(String::new, BranchSweep::label),
                b.x0.len(),
                b.y0.len(),
                fmt_x(BASIN_RANGE[0]),
                fmt_x(BASIN_RANGE[1]),
            );
            // The largest basins first; the many one-start sets a chaotic region can give are
            // counted, not listed.
            let mut order: Vec<&Attractor> = b.attractors.iter().collect();
            order.sort_by(|x, y| y.count.cmp(&x.count).then(x.id.cmp(&y.id)));
            let rest = &order[order.len().min(BASIN_ROWS)..];
            let rows: Vec<Vec<String>> = order
                .iter()
                .take(BASIN_ROWS)
                .map(|a| {
                    let mut whose = Vec::new();
                    if b.up == Some(a.id) {
                        whose.push("up");
                    }
                    if b.down == Some(a.id) {
                        whose.push("down");
                    }
                    vec![
                        a.id.to_string(),
                        a.representative.kind().label(),
                        a.count.to_string(),
                        fmt_pct(b.share(a.id)),
                        if whose.is_empty() {
                            "neither".into()
                        } else {
                            whose.join(", ")
                        },
                        x_range(a),
                    ]
                })
                .collect();
            o.push_str(&table(
                &[
                    "attractor",
                    "regime",
                    "starts",
                    "basin share",
                    "branch at this s",
                    "Poincare set",
                ],
                &rows,
            ));
            o.push('\n');
            if !rest.is_empty() {
                let starts: u64 = rest.iter().map(|a| a.count).sum();
                let _ = writeln!(
                    o,
                    "And {} more attractors with {starts} starts in all, at most {} each.\n",
                    rest.len(),
                    rest.iter().map(|a| a.count).max().unwrap_or(0)
                );
            }
            let _ = writeln!(o, "![basin map](figures/{BASIN_FILE})\n");
        }
        conclusions(o, &self.conclusions());
    }
}
