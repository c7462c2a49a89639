//! One point: run the discrete system of docs/model.md section 4 and report section 5's results.

use crate::benettin::Benettin;
use crate::continuation::{ContinuationState, StateError};
use crate::converge::{Convergence, Converger};
use crate::params::{LyapunovOptions, PointParams};
use crate::poincare::{Poincare, Status};
use crate::regime::{classify, Regime};
use crate::rotor::{Coefficients, ForcingTable, Rotor};

/// What one point reports (docs/model.md section 5).
#[derive(Clone, Debug, PartialEq)]
pub struct PointResult {
    /// Ok or diverged.
    pub status: Status,
    /// The Poincare rows recorded (all finite; fewer than `keep` if diverged).
    pub poincare: Poincare,
    /// The regime with its evidence.
    pub regime: Regime,
    /// The largest Lyapunov exponent per unit of T, if asked for and the point did not diverge.
    pub lle: Option<f64>,
    /// max R over the kept window (over the steps reached, if diverged; 0 if none).
    pub max_r: f64,
    /// Fraction of the kept window's steps with R >= 1 (of the steps reached, if diverged).
    pub rub_fraction: f64,
    /// How the convergence phase ended (None without the mode, `Numerics::converge`).
    pub convergence: Option<Convergence>,
}

/// The raw outcome of running a point's trajectory, before classification.
pub(crate) struct Run {
    pub status: Status,
    pub poincare: Poincare,
    pub lle: Option<f64>,
    pub max_r2: f64,
    pub rub_steps: usize,
    pub kept_steps: usize,
    pub convergence: Option<Convergence>,
}

/// Runs one point from `rotor` (its state at T_0 = 0, step counter 0: [`Rotor::new`] for the
/// point's initial conditions, or a continuation state), calling `observe(k, j, state)` with
/// the state at T_k for every step k of the kept window (its j-th step, before that step is
/// taken). Returns the raw outcome and the rotor as the run left it (after the last step
/// taken).
///
/// The kept window starts after the discard, or with the convergence mode where the
/// [`Converger`] says, at a period start; it lasts `keep` periods.
pub(crate) fn run(
    p: &PointParams,
    mut rotor: Rotor,
    mut observe: impl FnMut(usize, usize, &[f64; 4]),
) -> (Run, Rotor) {
    let c = Coefficients::new(p);
    let n = p.numerics.steps_per_period;
    let table = ForcingTable::new(n);
    let discard_steps = p.numerics.discard.saturating_mul(n);
    let kept_len = p.numerics.keep.saturating_mul(n);
    // N = 0 runs no step: the mode has no periods to compare.
    let mut converger = p.numerics.converge.filter(|_| n > 0).map(Converger::new);
    let mut first_kept = match converger {
        None => Some(discard_steps),
        Some(_) => None,
    };
    let mut poincare = Poincare::with_capacity(p.numerics.keep);
    let mut max_r2: f64 = 0.0;
    let mut rub_steps = 0usize;
    let mut kept_steps = 0usize;
    let mut status = Status::Ok;
    let mut lyap = p.lyapunov.map(Lyapunov::new);

    let mut k = 0usize;
    loop {
        if first_kept.is_none() && k >= discard_steps && k.is_multiple_of(n) {
            let conv = converger.as_mut().expect("converging");
            if conv.at_boundary(&rotor.state) {
                first_kept = Some(k);
            }
        }
        if let Some(first) = first_kept.filter(|&f| k >= f) {
            if k - first == kept_len {
                break;
            }
            let s = &rotor.state;
            if k.is_multiple_of(n) {
                poincare.push(s);
            }
            let r2 = s[0] * s[0] + s[2] * s[2];
            max_r2 = max_r2.max(r2);
            rub_steps += usize::from(r2 >= 1.0);
            kept_steps += 1;
            observe(k, k - first, s);
            if k == first {
                if let Some(l) = lyap.as_mut() {
                    l.start(&rotor);
                }
            }
        }
        if rotor.step(&c, &table, n) {
            status = Status::Diverged { period: k / n };
            break;
        }
        if let Some(l) = lyap.as_mut() {
            // Not started before the kept window (then `first_kept` is set).
            l.step(&rotor, &c, &table, n, first_kept.unwrap_or(0));
        }
        k += 1;
    }
    let lle = match (status, lyap) {
        (Status::Ok, Some(l)) => l.exponent(),
        _ => None,
    };
    let run = Run {
        status,
        poincare,
        lle,
        max_r2,
        rub_steps,
        kept_steps,
        convergence: converger.map(|c| c.outcome()),
    };
    (run, rotor)
}

/// Benettin's two-trajectory estimate of the largest Lyapunov exponent over the kept window, on
/// the whole discrete state (docs/model.md section 5): the perturbed trajectory beside the
/// [`Benettin`] accumulator the SIMD lanes share.
struct Lyapunov {
    benettin: Benettin,
    /// Started at the first kept step; stepped after the reference.
    perturbed: Option<Rotor>,
}

impl Lyapunov {
    fn new(options: LyapunovOptions) -> Lyapunov {
        Lyapunov {
            benettin: Benettin::new(options),
            perturbed: None,
        }
    }

    /// Starts the perturbed trajectory at the start of the kept window: a copy of the reference
    /// displaced by d0 in X.
    fn start(&mut self, reference: &Rotor) {
        let mut p = reference.clone();
        p.state[0] += self.benettin.d0();
        self.perturbed = Some(p);
    }

    /// Advances the perturbed trajectory with the reference (already stepped) and renormalises
    /// at the end of every `renormalise_every` periods.
    fn step(
        &mut self,
        reference: &Rotor,
        c: &Coefficients,
        table: &ForcingTable,
        n: usize,
        first_kept: usize,
    ) {
        let Some(p) = self.perturbed.as_mut() else {
            return;
        };
        if self.benettin.failed() {
            return;
        }
        p.step(c, table, n);
        let since = reference.k - first_kept;
        if since.is_multiple_of(n) && self.benettin.due(since / n) {
            if let Some(factor) = self.benettin.renormalise(p.distance(reference)) {
                p.rescale_towards(reference, factor);
            }
        }
    }

    fn exponent(&self) -> Option<f64> {
        self.benettin.exponent()
    }
}

/// Computes one point with the scalar reference path.
pub fn compute_point(p: &PointParams) -> PointResult {
    let (run, _) = run(p, Rotor::new(p), |_, _, _| {});
    finish(run)
}

/// Classifies a raw run and assembles the result.
pub(crate) fn finish(run: Run) -> PointResult {
    let regime = classify(&run.poincare, run.status, run.lle);
    PointResult {
        status: run.status,
        poincare: run.poincare,
        regime,
        lle: run.lle,
        max_r: run.max_r2.sqrt(),
        rub_fraction: if run.kept_steps == 0 {
            0.0
        } else {
            run.rub_steps as f64 / run.kept_steps as f64
        },
        convergence: run.convergence,
    }
}

/// The phase trajectory over the kept window: one row per step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// T of each row.
    pub t: Vec<f64>,
    /// X(T).
    pub x: Vec<f64>,
    /// X'(T).
    pub xdot: Vec<f64>,
    /// Y(T).
    pub y: Vec<f64>,
    /// Y'(T).
    pub ydot: Vec<f64>,
}

/// Recomputes a point and returns its trajectory over the kept window, every `stride`-th step
/// (stride 1: all N keep rows), with the point's result.
pub fn trajectory(p: &PointParams, stride: usize) -> (Trajectory, PointResult) {
    sampled(p, Rotor::new(p), stride)
}

/// [`trajectory`] of a point started from `start` (None: exactly [`trajectory`]), the on-demand
/// detail of a continuation chain's point. The run is [`compute_point_from`]'s, step for
/// step, so the result (its Poincare rows included) is bitwise that function's, and the rows
/// at the period starts are those Poincare rows. A state of other numerics than `p`'s is
/// refused as [`compute_point_from`] refuses it.
pub fn trajectory_from(
    p: &PointParams,
    stride: usize,
    start: Option<&ContinuationState>,
) -> Result<(Trajectory, PointResult), StateError> {
    let rotor = match start {
        Some(s) => s.rotor_for(p)?,
        None => Rotor::new(p),
    };
    Ok(sampled(p, rotor, stride))
}

/// Runs `p` starting from `start` (None: `p.model.initial` with zero histories, exactly
/// [`compute_point`]`(p)`); returns the result and the final state (None if the point
/// diverged). A state of other numerics than `p`'s is refused (module documentation).
pub fn compute_point_from(
    p: &PointParams,
    start: Option<&ContinuationState>,
) -> Result<(PointResult, Option<ContinuationState>), StateError> {
    let rotor = match start {
        Some(s) => s.rotor_for(p)?,
        None => Rotor::new(p),
    };
    let (raw, rotor) = run(p, rotor, |_, _, _| {});
    let end = match raw.status {
        Status::Ok => Some(ContinuationState::of_rotor(&p.numerics, &rotor)),
        Status::Diverged { .. } => None,
    };
    Ok((finish(raw), end))
}

/// A chain computed in order: point i starts from point i - 1's final state, the first from
/// `start`. After a diverged point the next starts again from its own initial conditions with
/// zero histories. Stops at the first point that refuses the state it is given.
pub fn compute_chain(
    points: &[PointParams],
    start: Option<&ContinuationState>,
) -> Result<Vec<(PointResult, Option<ContinuationState>)>, StateError> {
    let mut out: Vec<(PointResult, Option<ContinuationState>)> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let from = match i {
            0 => start,
            _ => out[i - 1].1.as_ref(),
        };
        out.push(compute_point_from(p, from)?);
    }
    Ok(out)
}

/// Runs `p` from `rotor` and keeps every `stride`-th row of the kept window. The step counter
/// restarts at 0 for a continuation state too, so T = k h whatever the start.
fn sampled(p: &PointParams, rotor: Rotor, stride: usize) -> (Trajectory, PointResult) {
    let stride = stride.max(1);
    let h = p.numerics.h();
    let mut tr = Trajectory::default();
    let (run, _) = run(p, rotor, |k, j, s| {
        if j.is_multiple_of(stride) {
            tr.t.push(k as f64 * h);
            tr.x.push(s[0]);
            tr.xdot.push(s[1]);
            tr.y.push(s[2]);
            tr.ydot.push(s[3]);
        }
    });
    (tr, finish(run))
}
