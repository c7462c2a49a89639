//! The sweep protocols: how a figure's points are started. The paper says only that "the
//! initial state is set to X(0) = 0, Y(0) = 0"; a diagram drawn in one simulation run, each
//! value started from the last, starts only its first point there.
//!
//! - from rest: every point from rest, the main report's protocol;
//! - continuation up: each diagram as one chain up its axis, each point from its neighbour's
//!   final state (`rotorsweep_kernel::compute_chain`), the held-out figures of its family
//!   inserted at their values, so they carry the state the chain brought;
//! - continuation down: the same chain down the axis;
//! - the paper's figure order: the diagrams as drawn, left to right (the up chains), and the
//!   single-point figures as one run in the order the paper shows them (fig. 4, 5, ..., 29),
//!   each started from the previous figure's final state.

use rayon::prelude::*;
use rotorsweep_kernel::{
    compute_chain, compute_point_from, power_spectrum, trajectory_from, ContinuationState,
    PointParams, PointResult, RegimeKind, StateError,
};
use rotorsweep_plot::SPECTRUM_MAX_ORDER;
use rotorsweep_spec::AxisParam;

use crate::run::{single_point, sweep_points, Grid, Settings, Single};

use super::super::shared::{compute, ReproduceError, ThreadPool};
use super::candidates::JointReading;
use super::holdout::{family, HeldOutPoint};

/// The s step of the joint study's diagrams over s (the paper's is 0.003; three times it cuts
/// the chains, sequential and scalar, to a third, and still resolves a transition to 0.0045,
/// finer than every tolerance but 2.285's).
pub const JOINT_S_STEP: f64 = 0.009;

/// A sweep protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// Every point from rest.
    FromRest,
    /// One chain up each diagram's axis.
    Up,
    /// One chain down it.
    Down,
    /// The diagrams as drawn (up), the single-point figures as one run in the paper's order.
    FigureOrder,
}

/// Every protocol, in the report's order.
pub const PROTOCOLS: &[Protocol] = &[
    Protocol::FromRest,
    Protocol::Up,
    Protocol::Down,
    Protocol::FigureOrder,
];

impl Protocol {
    /// In words.
    pub fn label(&self) -> &'static str {
        match self {
            Protocol::FromRest => "from rest",
            Protocol::Up => "continuation up",
            Protocol::Down => "continuation down",
            Protocol::FigureOrder => "paper's figure order",
        }
    }
}

/// A diagram's points under a reading, not yet computed.
#[derive(Clone, Debug)]
pub struct DiagramPoints {
    /// The preset.
    pub preset: &'static str,
    /// The swept parameter.
    pub param: AxisParam,
    /// The swept values, ascending.
    pub xs: Vec<f64>,
    /// Each value's parameters (the reading applied).
    pub params: Vec<PointParams>,
}

/// A computed diagram.
#[derive(Clone, Debug)]
pub struct Diagram {
    /// The preset.
    pub preset: &'static str,
    /// The swept parameter.
    pub param: AxisParam,
    /// The swept values, ascending.
    pub xs: Vec<f64>,
    /// Each value's parameters.
    pub params: Vec<PointParams>,
    /// Each value's result, in ascending order whatever the protocol.
    pub results: Vec<PointResult>,
}

impl Diagram {
    /// Our regime at each value.
    pub fn kinds(&self) -> Vec<RegimeKind> {
        self.results.iter().map(|r| r.regime.kind).collect()
    }

    /// Points that diverged.
    pub fn diverged(&self) -> usize {
        self.results
            .iter()
            .filter(|r| r.regime.kind == RegimeKind::Diverged)
            .count()
    }

    /// As a `run::Sweep`, for the figures.
    pub fn as_sweep(&self) -> crate::run::Sweep {
        crate::run::Sweep {
            param: self.param,
            xs: self.xs.clone(),
            params: self.params.clone(),
            results: self.results.clone(),
            seconds: 0.0,
        }
    }
}

/// The grid the joint study draws `preset` on: [`JOINT_S_STEP`] for the diagrams over s at
/// the paper's 0.003 (figs. 1-3), the preset's own grid otherwise.
pub fn joint_grid(preset: &str) -> Grid {
    match preset {
        "fig1" | "fig2" | "fig3" => Grid::Step(JOINT_S_STEP),
        _ => Grid::Preset,
    }
}

/// `preset`'s points on [`joint_grid`] under `reading`.
pub fn diagram_points(
    preset: &'static str,
    settings: Settings,
    reading: &JointReading,
) -> Result<DiagramPoints, ReproduceError> {
    let (param, mut params) = sweep_points(preset, settings, joint_grid(preset))?;
    let apply = reading.applier(preset)?;
    params.iter_mut().for_each(&apply);
    Ok(DiagramPoints {
        preset,
        param,
        xs: params.iter().map(|p| param.value(&p.model)).collect(),
        params,
    })
}

/// The point of single-point figure `preset` under `reading`.
pub fn held_out_params(
    preset: &str,
    settings: Settings,
    reading: &JointReading,
) -> Result<PointParams, ReproduceError> {
    let mut p = single_point(preset, settings)?;
    (reading.applier(preset)?)(&mut p);
    Ok(p)
}

/// A held-out figure run from `start` (None: rest), with its spectrum; the run is the chain's
/// own (`trajectory_from` is step for step `compute_point_from`).
pub fn held_out_point(
    preset: &'static str,
    params: PointParams,
    start: Option<ContinuationState>,
) -> Result<HeldOutPoint, StateError> {
    let (tr, result) = trajectory_from(&params, 1, start.as_ref())?;
    let spectrum = power_spectrum(&tr.x, params.numerics.steps_per_period, SPECTRUM_MAX_ORDER);
    Ok(HeldOutPoint {
        preset,
        params,
        start,
        result,
        peaks: spectrum.peaks,
    })
}

/// A held-out figure's full single-point computation (trajectory and spectrum), for its
/// picture.
pub fn held_out_single(p: &HeldOutPoint) -> Result<Single, StateError> {
    let (trajectory, result) = trajectory_from(&p.params, 1, p.start.as_ref())?;
    let spectrum = power_spectrum(
        &trajectory.x,
        p.params.numerics.steps_per_period,
        SPECTRUM_MAX_ORDER,
    );
    Ok(Single {
        params: p.params,
        trajectory,
        result,
        spectrum,
    })
}

/// One chain along `d` (down the axis when `down`), with the held-out figures `held` (preset,
/// parameters) inserted at their values. Returns the diagram and the held-out points, each
/// started from the state the chain brought to it.
pub fn chain(
    d: &DiagramPoints,
    held: &[(&'static str, PointParams)],
    down: bool,
) -> Result<(Diagram, Vec<HeldOutPoint>), StateError> {
    #[derive(Clone, Copy)]
    enum Item {
        Grid(usize),
        Held(usize),
    }
    let mut items: Vec<(f64, Item)> =
        d.xs.iter()
            .enumerate()
            .map(|(i, &x)| (x, Item::Grid(i)))
            .chain(
                held.iter()
                    .enumerate()
                    .map(|(j, (_, p))| (d.param.value(&p.model), Item::Held(j))),
            )
            .collect();
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    if down {
        items.reverse();
    }
    let params: Vec<PointParams> = items
        .iter()
        .map(|(_, it)| match *it {
            Item::Grid(i) => d.params[i],
            Item::Held(j) => held[j].1,
        })
        .collect();
    let out = compute_chain(&params, None)?;
    let mut results: Vec<Option<PointResult>> = vec![None; d.xs.len()];
    let mut held_out: Vec<Option<HeldOutPoint>> = vec![None; held.len()];
    for (k, (_, it)) in items.iter().enumerate() {
        match *it {
            Item::Grid(i) => results[i] = Some(out[k].0.clone()),
            Item::Held(j) => {
                let start = k.checked_sub(1).and_then(|prev| out[prev].1.clone());
                held_out[j] = Some(held_out_point(held[j].0, held[j].1, start)?);
            }
        }
    }
    Ok((
        Diagram {
            preset: d.preset,
            param: d.param,
            xs: d.xs.clone(),
            params: d.params.clone(),
            results: results.into_iter().flatten().collect(),
        },
        held_out.into_iter().flatten().collect(),
    ))
}

/// The held-out figures as one run in the paper's order, each from the previous one's final
/// state (the first from rest; after a diverged figure, the next from rest).
pub fn figure_order(held: &[(&'static str, PointParams)]) -> Result<Vec<HeldOutPoint>, StateError> {
    let mut out = Vec::with_capacity(held.len());
    let mut state: Option<ContinuationState> = None;
    for &(preset, p) in held {
        out.push(held_out_point(preset, p, state.clone())?);
        state = compute_point_from(&p, state.as_ref())?.1;
    }
    Ok(out)
}

/// One reading under every protocol.
#[derive(Clone, Debug)]
pub struct ProtocolRuns {
    /// The reading.
    pub reading: JointReading,
    /// One per [`PROTOCOLS`] entry: the fit diagrams and the held-out figures (in
    /// `HELD_OUT` order).
    pub runs: Vec<(Vec<Diagram>, Vec<HeldOutPoint>)>,
}

/// Computes `readings` under every protocol: the fit diagrams `fit` and the held-out figures
/// `held` (in order), all chains in parallel on `pool`. Also returns the kernel runs made
/// (diagram points, chain points, held-out runs).
pub fn run_protocols(
    pool: &ThreadPool,
    settings: Settings,
    readings: &[JointReading],
    fit: &[&'static str],
    held: &[&'static str],
) -> Result<(Vec<ProtocolRuns>, usize), ReproduceError> {
    // Every reading's points, not yet computed.
    let mut diagrams: Vec<Vec<DiagramPoints>> = Vec::new();
    let mut helds: Vec<Vec<(&'static str, PointParams)>> = Vec::new();
    for r in readings {
        diagrams.push(
            fit.iter()
                .map(|&p| diagram_points(p, settings, r))
                .collect::<Result<_, _>>()?,
        );
        helds.push(
            held.iter()
                .map(|&p| held_out_params(p, settings, r).map(|q| (p, q)))
                .collect::<Result<_, _>>()?,
        );
    }

    // From rest: every diagram point in one batch (the SIMD lanes stay full).
    let all: Vec<PointParams> = diagrams
        .iter()
        .flatten()
        .flat_map(|d| d.params.iter().copied())
        .collect();
    let mut rest = compute(pool, &all).into_iter();
    let mut points = all.len();

    // The chains and the held-out runs, each a job of its own.
    #[derive(Clone, Copy)]
    enum Job {
        Chain(usize, usize, bool),
        Rest(usize, usize),
        Order(usize),
    }
    let mut jobs = Vec::new();
    for r in 0..readings.len() {
        for d in 0..fit.len() {
            jobs.push(Job::Chain(r, d, false));
            jobs.push(Job::Chain(r, d, true));
        }
        for h in 0..held.len() {
            jobs.push(Job::Rest(r, h));
        }
        jobs.push(Job::Order(r));
    }
    enum Done {
        Chain(Diagram, Vec<HeldOutPoint>),
        Held(Vec<HeldOutPoint>),
    }
    let done: Vec<Done> = pool.install(|| {
        jobs.par_iter()
            .map(|&job| match job {
                Job::Chain(r, d, down) => {
                    let dp = &diagrams[r][d];
                    let family: Vec<(&'static str, PointParams)> = helds[r]
                        .iter()
                        .filter(|(p, _)| family(p) == Some(dp.preset))
                        .copied()
                        .collect();
                    chain(dp, &family, down).map(|(d, h)| Done::Chain(d, h))
                }
                Job::Rest(r, h) => {
                    let (preset, p) = helds[r][h];
                    held_out_point(preset, p, None).map(|h| Done::Held(vec![h]))
                }
                Job::Order(r) => figure_order(&helds[r]).map(Done::Held),
            })
            .collect::<Result<Vec<_>, StateError>>()
    })?;

    let mut done = done.into_iter();
    let mut out = Vec::with_capacity(readings.len());
    for (r, reading) in readings.iter().enumerate() {
        let rest_diagrams: Vec<Diagram> = diagrams[r]
            .iter()
            .map(|d| Diagram {
                preset: d.preset,
                param: d.param,
                xs: d.xs.clone(),
                params: d.params.clone(),
                results: rest.by_ref().take(d.params.len()).collect(),
            })
            .collect();
        let (mut up, mut down) = (Vec::new(), Vec::new());
        let (mut up_held, mut down_held) = (Vec::new(), Vec::new());
        for _ in 0..fit.len() {
            for (dir, into, into_held) in [
                (false, &mut up, &mut up_held),
                (true, &mut down, &mut down_held),
            ] {
                if let Some(Done::Chain(d, h)) = done.next() {
                    points += d.results.len() + 2 * h.len();
                    into.push(d);
                    into_held.extend(h);
                } else {
                    unreachable!("two chains per diagram, in job order (down: {dir})");
                }
            }
        }
        let mut rest_held = Vec::new();
        for _ in 0..held.len() {
            if let Some(Done::Held(h)) = done.next() {
                points += h.len();
                rest_held.extend(h);
            }
        }
        let order_held = match done.next() {
            Some(Done::Held(h)) => {
                points += 2 * h.len();
                h
            }
            _ => unreachable!("one figure-order run per reading"),
        };
        // A held-out figure on no fit diagram runs from rest under the continuation protocols.
        let complete = |mut chained: Vec<HeldOutPoint>| -> Vec<HeldOutPoint> {
            for h in &rest_held {
                if !chained.iter().any(|c| c.preset == h.preset) {
                    chained.push(h.clone());
                }
            }
            chained.sort_by_key(|c| held.iter().position(|p| *p == c.preset));
            chained
        };
        let runs = vec![
            (rest_diagrams, rest_held.clone()),
            (up.clone(), complete(up_held)),
            (down, complete(down_held)),
            (up, order_held),
        ];
        out.push(ProtocolRuns {
            reading: *reading,
            runs,
        });
    }
    Ok((out, points))
}
