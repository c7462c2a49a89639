//! One point: run the discrete system of MODEL.md section 4 and report section 5's results.

use crate::params::{LyapunovOptions, PointParams};
use crate::regime::{classify, Regime};
use crate::rotor::{Coefficients, ForcingTable, Rotor};

/// Whether a point ran to the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Ran all (discard + keep) periods inside the divergence bound.
    Ok,
    /// The state became non-finite or left the divergence radius during this period (0-based).
    Diverged {
        /// The forcing period (k / N) of the step that diverged.
        period: usize,
    },
}

/// Poincare samples (X, X', Y, Y') at T = 2 pi m, one row per kept period, in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Poincare {
    /// X samples.
    pub x: Vec<f64>,
    /// X' samples.
    pub xdot: Vec<f64>,
    /// Y samples.
    pub y: Vec<f64>,
    /// Y' samples.
    pub ydot: Vec<f64>,
}

impl Poincare {
    /// Empty, with room for `rows` rows reserved up to a few thousand (more grow as they come,
    /// so a spec's `keep` never decides a large allocation up front).
    pub fn with_capacity(rows: usize) -> Poincare {
        let rows = rows.min(4096);
        Poincare {
            x: Vec::with_capacity(rows),
            xdot: Vec::with_capacity(rows),
            y: Vec::with_capacity(rows),
            ydot: Vec::with_capacity(rows),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends a row.
    pub fn push(&mut self, s: &[f64; 4]) {
        self.x.push(s[0]);
        self.xdot.push(s[1]);
        self.y.push(s[2]);
        self.ydot.push(s[3]);
    }

    /// Row i as (X, X', Y, Y').
    pub fn row(&self, i: usize) -> [f64; 4] {
        [self.x[i], self.xdot[i], self.y[i], self.ydot[i]]
    }
}

/// What one point reports (MODEL.md section 5).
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
}

/// The raw outcome of running a point's trajectory, before classification.
pub(crate) struct Run {
    pub status: Status,
    pub poincare: Poincare,
    pub lle: Option<f64>,
    pub max_r2: f64,
    pub rub_steps: usize,
    pub kept_steps: usize,
}

/// Runs one point from `rotor` (its state at T_0 = 0, step counter 0: [`Rotor::new`] for the
/// point's initial conditions, or a continuation state), calling `observe(k, state)` with the
/// state at T_k for every step k of the kept window (before that step is taken). Returns the
/// raw outcome and the rotor as the run left it (after the last step taken).
pub(crate) fn run(
    p: &PointParams,
    mut rotor: Rotor,
    mut observe: impl FnMut(usize, &[f64; 4]),
) -> (Run, Rotor) {
    let c = Coefficients::new(p);
    let n = p.numerics.steps_per_period;
    let table = ForcingTable::new(n);
    let total = p.numerics.total_steps();
    let first_kept = p.numerics.discard * n;
    let mut poincare = Poincare::with_capacity(p.numerics.keep);
    let mut max_r2: f64 = 0.0;
    let mut rub_steps = 0usize;
    let mut kept_steps = 0usize;
    let mut status = Status::Ok;
    let mut lyap = p.lyapunov.map(Lyapunov::new);

    for k in 0..total {
        if k >= first_kept {
            let s = &rotor.state;
            if k % n == 0 {
                poincare.push(s);
            }
            let r2 = s[0] * s[0] + s[2] * s[2];
            max_r2 = max_r2.max(r2);
            rub_steps += usize::from(r2 >= 1.0);
            kept_steps += 1;
            observe(k, s);
            if k == first_kept {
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
            l.step(&rotor, &c, &table, n, first_kept);
        }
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
    };
    (run, rotor)
}

/// Benettin's two-trajectory estimate of the largest Lyapunov exponent over the kept window, on
/// the whole discrete state (MODEL.md section 5).
struct Lyapunov {
    options: LyapunovOptions,
    perturbed: Option<Rotor>,
    sum_log: f64,
    renormalisations: usize,
    failed: bool,
}

impl Lyapunov {
    fn new(options: LyapunovOptions) -> Lyapunov {
        Lyapunov {
            options,
            perturbed: None,
            sum_log: 0.0,
            renormalisations: 0,
            failed: false,
        }
    }

    /// Starts the perturbed trajectory at the start of the kept window: a copy of the reference
    /// displaced by d0 in X.
    fn start(&mut self, reference: &Rotor) {
        let mut p = reference.clone();
        p.state[0] += self.options.d0;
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
        if self.failed {
            return;
        }
        p.step(c, table, n);
        let since = reference.k - first_kept;
        if since.is_multiple_of(self.options.renormalise_every * n) {
            let d = p.distance(reference);
            if !d.is_finite() || d == 0.0 {
                self.failed = true;
                return;
            }
            self.sum_log += (d / self.options.d0).ln();
            self.renormalisations += 1;
            p.rescale_towards(reference, self.options.d0 / d);
        }
    }

    fn exponent(&self) -> Option<f64> {
        if self.failed || self.renormalisations == 0 {
            return None;
        }
        let t = self.renormalisations as f64
            * self.options.renormalise_every as f64
            * 2.0
            * std::f64::consts::PI;
        Some(self.sum_log / t)
    }
}

/// Computes one point with the scalar reference path.
pub fn compute_point(p: &PointParams) -> PointResult {
    let (run, _) = run(p, Rotor::new(p), |_, _| {});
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
    let stride = stride.max(1);
    let h = p.numerics.h();
    let first = p.numerics.discard * p.numerics.steps_per_period;
    let mut tr = Trajectory::default();
    let (run, _) = run(p, Rotor::new(p), |k, s| {
        if (k - first).is_multiple_of(stride) {
            tr.t.push(k as f64 * h);
            tr.x.push(s[0]);
            tr.xdot.push(s[1]);
            tr.y.push(s[2]);
            tr.ydot.push(s[3]);
        }
    });
    (tr, finish(run))
}
