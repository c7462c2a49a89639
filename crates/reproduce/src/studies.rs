//! The studies of the paper's missing or questionable inputs, each computed by the kernel: the
//! friction coefficient f, the damping scale of eq. 12, the CFE operator against
//! Gruenwald-Letnikov and other CFE orders, and the time step (fig. 1 against fig. 2). Each
//! study also writes its conclusions as sentences built from its own numbers.

use rayon::ThreadPool;
use rotorsweep_kernel::operator::{cfe_frequency_response, cfe_static_gain, gl_weights};
use rotorsweep_kernel::{
    DampingScale, Operator, Physical, PointParams, PointResult, RegimeKind, Status,
    DEFAULT_FRICTION,
};

use crate::paper::Statement;
use crate::regimes::{compare_interval, compare_kinds, count_kinds, score, Comparison, Score};
use crate::run::{compute, compute_sweep, set_param, Sweep};

/// How our sweep compares with the paper's statements about it.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// The statements.
    pub statements: Vec<&'static Statement>,
    /// One comparison per statement.
    pub comparisons: Vec<Comparison>,
    /// For statements at one value: the point computed there (None for interval statements).
    pub at_points: Vec<Option<PointResult>>,
    /// The score over all statements.
    pub score: Score,
}

/// Compares `sweep` with `statements`: an interval statement with our sweep points inside it,
/// a statement at one value with a point computed exactly there (the sweep's other parameters).
pub fn evaluate(pool: &ThreadPool, sweep: &Sweep, statements: &[&'static Statement]) -> Evaluation {
    let base = sweep.params.first().copied();
    let mut extra: Vec<PointParams> = Vec::new();
    for st in statements.iter().filter(|s| s.is_point()) {
        if let Some(mut p) = base {
            set_param(&mut p, sweep.param, st.lo);
            extra.push(p);
        }
    }
    let mut extra_results = compute(pool, &extra).into_iter();
    let kinds = sweep.kinds();
    let mut comparisons = Vec::new();
    let mut at_points = Vec::new();
    for st in statements {
        if st.is_point() {
            let r = extra_results.next();
            let k: Vec<RegimeKind> = r.iter().map(|r| r.regime.kind).collect();
            comparisons.push(compare_kinds(st, &k));
            at_points.push(r);
        } else {
            comparisons.push(compare_interval(st, &sweep.xs, &kinds));
            at_points.push(None);
        }
    }
    let score = score(&comparisons);
    Evaluation {
        statements: statements.to_vec(),
        comparisons,
        at_points,
        score,
    }
}

/// Quantiles at which two sample sets are compared.
const QUANTILES: usize = 256;

/// The first Wasserstein distance between the empirical distributions of two sample sets (the
/// mean absolute difference of their quantile functions), or None if either is empty.
pub fn w1(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let q = |v: &[f64], u: f64| v[((u * v.len() as f64) as usize).min(v.len() - 1)];
    let sum: f64 = (0..QUANTILES)
        .map(|k| {
            let u = (k as f64 + 0.5) / QUANTILES as f64;
            (q(&a, u) - q(&b, u)).abs()
        })
        .sum();
    Some(sum / QUANTILES as f64)
}

/// The distance between two points' Poincare samples: the mean of the W1 distances of their X
/// and of their Y samples; None when either diverged or has no samples.
pub fn point_distance(a: &PointResult, b: &PointResult) -> Option<f64> {
    if a.status != Status::Ok || b.status != Status::Ok {
        return None;
    }
    Some(0.5 * (w1(&a.poincare.x, &b.poincare.x)? + w1(&a.poincare.y, &b.poincare.y)?))
}

/// How far two diagrams on the same grid are apart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiagramDistance {
    /// Grid points.
    pub points: usize,
    /// Points with the same regime in both.
    pub same_regime: usize,
    /// Points bounded in both (where a distance is defined).
    pub compared: usize,
    /// Mean point distance over the compared points (0 if none).
    pub mean: f64,
    /// Median point distance over the compared points (0 if none).
    pub median: f64,
    /// Largest point distance (0 if none).
    pub max: f64,
}

impl DiagramDistance {
    /// "the same regime at S of N {unit} (P%){distance}M (median D, largest X)": the part of a
    /// conclusion that every comparison of two diagrams shares.
    pub fn sentence(&self, unit: &str, distance: &str) -> String {
        format!(
            "the same regime at {} of {} {unit} ({:.0}%){distance}{:.3} (median {:.3}, largest {:.3})",
            self.same_regime,
            self.points,
            100.0 * self.same_share(),
            self.mean,
            self.median,
            self.max
        )
    }

    /// The share of points with the same regime.
    pub fn same_share(&self) -> f64 {
        if self.points == 0 {
            0.0
        } else {
            self.same_regime as f64 / self.points as f64
        }
    }
}

/// The distance between two diagrams computed on the same grid, point by point.
pub fn diagram_distance(a: &[PointResult], b: &[PointResult]) -> DiagramDistance {
    let points = a.len().min(b.len());
    let same_regime = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.regime.kind == y.regime.kind)
        .count();
    let mut d: Vec<f64> = a
        .iter()
        .zip(b)
        .filter_map(|(x, y)| point_distance(x, y))
        .collect();
    d.sort_by(f64::total_cmp);
    let compared = d.len();
    DiagramDistance {
        points,
        same_regime,
        compared,
        mean: if compared == 0 {
            0.0
        } else {
            d.iter().sum::<f64>() / compared as f64
        },
        median: if compared == 0 { 0.0 } else { d[compared / 2] },
        max: d.last().copied().unwrap_or(0.0),
    }
}

/// Mean of max R over the bounded points of a sweep (0 if none).
pub fn mean_max_r(results: &[PointResult]) -> f64 {
    let v: Vec<f64> = results
        .iter()
        .filter(|r| r.status == Status::Ok)
        .map(|r| r.max_r)
        .collect();
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// "chaotic 40%, period-1 30%, quasi-periodic 20%" over a sweep's points.
pub fn describe_counts(kinds: &[RegimeKind], top: usize) -> String {
    let n = kinds.len().max(1) as f64;
    let counts = count_kinds(kinds);
    let mut parts: Vec<String> = counts
        .iter()
        .take(top)
        .map(|(k, c)| format!("{} {:.0}%", k.label(), 100.0 * *c as f64 / n))
        .collect();
    if counts.len() > top {
        let more = counts.len() - top;
        parts.push(format!(
            "{more} more regime{}",
            if more == 1 { "" } else { "s" }
        ));
    }
    if parts.is_empty() {
        "no point".into()
    } else {
        parts.join(", ")
    }
}

// ---------------------------------------------------------------------------------------------
// The friction coefficient.

/// The friction coefficients the f study sweeps.
pub const F_VALUES: &[f64] = &[0.0, 0.01, 0.02, 0.03, 0.05, 0.08, 0.1, 0.15];

/// One f of the f study.
#[derive(Clone, Debug)]
pub struct FRow {
    /// The friction coefficient.
    pub f: f64,
    /// Fig. 1's sweep at this f.
    pub sweep: Sweep,
    /// Against the paper's fig. 1 statements.
    pub eval: Evaluation,
}

/// Which f best matches the regimes the paper states along fig. 1.
#[derive(Clone, Debug)]
pub struct FStudy {
    /// One row per f, in [`F_VALUES`] order.
    pub rows: Vec<FRow>,
}

/// The points of `base` with one change made to each (a study's variant of a figure).
fn varied(base: &Sweep, change: impl Fn(&mut PointParams)) -> Vec<PointParams> {
    base.params
        .iter()
        .map(|p| {
            let mut p = *p;
            change(&mut p);
            p
        })
        .collect()
}

/// Runs the f study: fig. 1's sweep on `base` (its points, f replaced) for every f of
/// [`F_VALUES`], each scored against `statements`.
pub fn f_study(pool: &ThreadPool, base: &Sweep, statements: &[&'static Statement]) -> FStudy {
    let rows = F_VALUES
        .iter()
        .map(|&f| {
            let sweep = compute_sweep(pool, base.param, varied(base, |p| p.model.f = f));
            let eval = evaluate(pool, &sweep, statements);
            FRow { f, sweep, eval }
        })
        .collect();
    FStudy { rows }
}

impl FStudy {
    /// The rows with the highest mean share (several on a tie).
    pub fn best(&self) -> Vec<&FRow> {
        let top = self
            .rows
            .iter()
            .map(|r| r.eval.score.mean_share)
            .fold(f64::NEG_INFINITY, f64::max);
        self.rows
            .iter()
            .filter(|r| (r.eval.score.mean_share - top).abs() < 1e-12)
            .collect()
    }

    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let mut out = Vec::new();
        let best = self.best();
        let Some(first) = best.first() else {
            return out;
        };
        let n_points = first.sweep.xs.len();
        let fs: Vec<String> = best.iter().map(|r| fmt_f(r.f)).collect();
        out.push(format!(
            "Of the f values tried, {} {} the paper's fig. 1 statements best: a score of {:.3}, with {} of {} statements agreeing on a majority of their points.",
            join_or(&fs),
            if best.len() == 1 { "matches" } else { "match (equally)" },
            first.eval.score.mean_share,
            first.eval.score.majority,
            first.eval.score.statements
        ));
        if let Some(d) = self.rows.iter().find(|r| r.f == DEFAULT_FRICTION) {
            if best.iter().any(|b| b.f == DEFAULT_FRICTION) {
                out.push(format!(
                    "The default f = {} (rotorsweep_kernel::DEFAULT_FRICTION) is among the best-scoring values.",
                    fmt_f(DEFAULT_FRICTION)
                ));
            } else {
                out.push(format!(
                    "The default f = {} (rotorsweep_kernel::DEFAULT_FRICTION) scores {:.3}, {:.3} below the best.",
                    fmt_f(DEFAULT_FRICTION),
                    d.eval.score.mean_share,
                    first.eval.score.mean_share - d.eval.score.mean_share
                ));
            }
        }
        let div: Vec<String> = self
            .rows
            .iter()
            .map(|r| format!("{} at f = {}", r.sweep.diverged(), fmt_f(r.f)))
            .collect();
        out.push(format!(
            "Diverged points (of {n_points} per f): {}.",
            div.join(", ")
        ));
        let (lo, hi) = self.rows.iter().fold((usize::MAX, 0), |(lo, hi), r| {
            (lo.min(r.sweep.diverged()), hi.max(r.sweep.diverged()))
        });
        if hi > lo {
            let most: Vec<String> = self
                .rows
                .iter()
                .filter(|r| r.sweep.diverged() == hi)
                .map(|r| fmt_f(r.f))
                .collect();
            out.push(format!(
                "The most divergence ({hi} of {n_points} points, {:.0}%) is at {}.",
                100.0 * hi as f64 / n_points as f64,
                join_or(&most)
            ));
        } else {
            out.push(format!(
                "Every f tried diverges at the same number of points ({hi})."
            ));
        }
        if first.eval.score.mean_share < 1.0 {
            out.push(format!(
                "No f tried scores above {:.3}, so over these values the choice of f alone does not bring our fig. 1 into full agreement with the paper's statements.",
                first.eval.score.mean_share
            ));
        }
        out
    }
}

// ---------------------------------------------------------------------------------------------
// The damping scale.

/// How the damping scale of eq. 12 changes fig. 1.
#[derive(Clone, Debug)]
pub struct DampingStudy {
    /// Fig. 1 with the paper's scale (the figure itself).
    pub paper: Sweep,
    /// Against the paper's statements.
    pub paper_eval: Evaluation,
    /// Fig. 1 with the dimensional scale.
    pub dimensional: Sweep,
    /// Against the paper's statements.
    pub dimensional_eval: Evaluation,
    /// Point by point between the two.
    pub distance: DiagramDistance,
    /// The smallest and largest ratio dimensional / paper of the damping coefficient over the
    /// sweep.
    pub ratio: (f64, f64),
}

/// Runs the damping-scale study on fig. 1 (`paper` is the computed figure).
pub fn damping_study(
    pool: &ThreadPool,
    paper: &Sweep,
    paper_eval: &Evaluation,
    statements: &[&'static Statement],
) -> DampingStudy {
    let omega_n = Physical::PAPER.omega_n();
    let params = varied(paper, |p| {
        p.model.damping = DampingScale::Dimensional { omega_n }
    });
    let ratio = paper
        .params
        .iter()
        .zip(&params)
        .map(|(a, b)| b.model.damping_coefficient() / a.model.damping_coefficient())
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
            (lo.min(r), hi.max(r))
        });
    let dimensional = compute_sweep(pool, paper.param, params);
    let dimensional_eval = evaluate(pool, &dimensional, statements);
    let distance = diagram_distance(&paper.results, &dimensional.results);
    DampingStudy {
        paper: paper.clone(),
        paper_eval: paper_eval.clone(),
        dimensional,
        dimensional_eval,
        distance,
        ratio,
    }
}

impl DampingStudy {
    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let mut out = Vec::new();
        let (lo, hi) = self.ratio;
        out.push(format!(
            "Over fig. 1's range of s (alpha = 0.5), the dimensional scale multiplies the damping coefficient by {lo:.4} to {hi:.4}: it damps {:.1} to {:.1} times less than eq. 12 as printed.",
            1.0 / hi,
            1.0 / lo
        ));
        let d = &self.distance;
        out.push(format!(
            "With the dimensional scale, {} of fig. 1's {} points ({:.1}%) change regime; the mean Poincare distance between the two diagrams is {:.3} (median {:.3}, over the {} points bounded in both).",
            d.points - d.same_regime,
            d.points,
            100.0 * (1.0 - d.same_share()),
            d.mean,
            d.median,
            d.compared
        ));
        out.push(format!(
            "Diverged points: {} with the paper's scale, {} with the dimensional one; mean max R over bounded points: {:.3} and {:.3}.",
            self.paper.diverged(),
            self.dimensional.diverged(),
            mean_max_r(&self.paper.results),
            mean_max_r(&self.dimensional.results)
        ));
        let (a, b) = (
            self.paper_eval.score.mean_share,
            self.dimensional_eval.score.mean_share,
        );
        let verdict = if a > b {
            "the paper's scale matches the paper's statements better"
        } else if b > a {
            "the dimensional scale matches the paper's statements better"
        } else {
            "both match the paper's statements equally"
        };
        out.push(format!(
            "Scored against the paper's fig. 1 statements: {a:.3} with the paper's scale, {b:.3} with the dimensional one; {verdict}."
        ));
        out
    }
}

// ---------------------------------------------------------------------------------------------
// The operator.

/// The CFE orders the operator study compares.
pub const CFE_ORDERS: &[usize] = &[4, 6, 8, 10, 12];

/// One operator of the operator study.
#[derive(Clone, Debug)]
pub struct OperatorRow {
    /// The operator.
    pub operator: Operator,
    /// Fig. 1's sweep on the study's grid with this operator.
    pub sweep: Sweep,
    /// Against the paper's fig. 1 statements.
    pub eval: Evaluation,
    /// Point by point against CFE order 10.
    pub to_cfe10: DiagramDistance,
    /// Point by point against Gruenwald-Letnikov.
    pub to_gl: DiagramDistance,
}

/// How far the paper's order-10 CFE-Euler diagram is from Gruenwald-Letnikov and from other
/// CFE orders.
#[derive(Clone, Debug)]
pub struct OperatorStudy {
    /// CFE orders 4..12, then GL.
    pub rows: Vec<OperatorRow>,
    /// The GL memory length used (None: full memory).
    pub gl_memory: Option<usize>,
}

/// A short name of an operator: "CFE n=10", "GL full memory", "GL memory 400".
pub fn operator_label(op: Operator) -> String {
    match op {
        Operator::CfeEuler { order } => format!("CFE-Euler n = {order}"),
        Operator::Gl { memory: None } => "GL, full memory".into(),
        Operator::Gl { memory: Some(m) } => format!("GL, memory {m} steps"),
    }
}

/// Runs the operator study on `base` (fig. 1's points on the study's grid).
pub fn operator_study(
    pool: &ThreadPool,
    base: &Sweep,
    statements: &[&'static Statement],
    gl_memory: Option<usize>,
) -> OperatorStudy {
    let mut ops: Vec<Operator> = CFE_ORDERS
        .iter()
        .map(|&order| Operator::CfeEuler { order })
        .collect();
    ops.push(Operator::Gl { memory: gl_memory });
    let sweeps: Vec<(Operator, Sweep, Evaluation)> = ops
        .iter()
        .map(|&op| {
            let sweep = compute_sweep(pool, base.param, varied(base, |p| p.numerics.operator = op));
            let eval = evaluate(pool, &sweep, statements);
            (op, sweep, eval)
        })
        .collect();
    let find = |target: Operator| {
        sweeps
            .iter()
            .find(|(op, _, _)| *op == target)
            .map(|(_, s, _)| s.results.clone())
            .unwrap_or_default()
    };
    let cfe10 = find(Operator::CfeEuler { order: 10 });
    let gl = find(Operator::Gl { memory: gl_memory });
    let rows = sweeps
        .into_iter()
        .map(|(operator, sweep, eval)| {
            let to_cfe10 = diagram_distance(&sweep.results, &cfe10);
            let to_gl = diagram_distance(&sweep.results, &gl);
            OperatorRow {
                operator,
                sweep,
                eval,
                to_cfe10,
                to_gl,
            }
        })
        .collect();
    OperatorStudy { rows, gl_memory }
}

impl OperatorStudy {
    fn row(&self, op: Operator) -> Option<&OperatorRow> {
        self.rows.iter().find(|r| r.operator == op)
    }

    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let mut out = Vec::new();
        let gl_op = Operator::Gl {
            memory: self.gl_memory,
        };
        let (Some(c10), Some(gl)) = (self.row(Operator::CfeEuler { order: 10 }), self.row(gl_op))
        else {
            return out;
        };
        let d = &c10.to_gl;
        out.push(format!(
            "Against the Gruenwald-Letnikov reference ({}), the paper's order-10 CFE-Euler diagram has {}.",
            operator_label(gl_op),
            d.sentence("grid points", " and a mean Poincare distance of ")
        ));
        let others: Vec<&OperatorRow> = self
            .rows
            .iter()
            .filter(|r| matches!(r.operator, Operator::CfeEuler { order } if order != 10))
            .collect();
        let parts: Vec<String> = others
            .iter()
            .map(|r| {
                format!(
                    "order {} at {:.3} ({} of {} regimes the same)",
                    order_of(r.operator),
                    r.to_cfe10.mean,
                    r.to_cfe10.same_regime,
                    r.to_cfe10.points
                )
            })
            .collect();
        out.push(format!(
            "From order 10, the other CFE orders lie at mean distances of: {}.",
            parts.join("; ")
        ));
        let closer: Vec<String> = others
            .iter()
            .filter(|r| r.to_cfe10.mean < d.mean)
            .map(|r| order_of(r.operator).to_string())
            .collect();
        let farther: Vec<String> = others
            .iter()
            .filter(|r| r.to_cfe10.mean >= d.mean)
            .map(|r| order_of(r.operator).to_string())
            .collect();
        let list = |v: &[String]| {
            if v.is_empty() {
                "none".to_owned()
            } else {
                v.join(", ")
            }
        };
        out.push(format!(
            "Measured from order 10, the CFE orders closer than GL ({:.3}) are: {}; those as far or farther: {}.",
            d.mean,
            list(&closer),
            list(&farther)
        ));
        let cfe: Vec<&OperatorRow> = self
            .rows
            .iter()
            .filter(|r| matches!(r.operator, Operator::CfeEuler { .. }))
            .collect();
        if let Some(closest) = cfe
            .iter()
            .min_by(|a, b| a.to_gl.mean.total_cmp(&b.to_gl.mean))
        {
            out.push(format!(
                "The CFE order closest to GL by mean distance is {} ({:.3}).",
                order_of(closest.operator),
                closest.to_gl.mean
            ));
        }
        out.push(format!(
            "Scored against the paper's fig. 1 statements on this grid: order 10 {:.3}, GL {:.3}.",
            c10.eval.score.mean_share, gl.eval.score.mean_share
        ));
        out
    }
}

fn order_of(op: Operator) -> usize {
    match op {
        Operator::CfeEuler { order } => order,
        Operator::Gl { .. } => 0,
    }
}

/// One row of the operator numbers MODEL.md section 3 asks the report to show.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CfeNumbers {
    /// Order alpha.
    pub alpha: f64,
    /// CFE order n.
    pub order: usize,
    /// Steps per period N (h = 2 pi / N).
    pub steps_per_period: usize,
    /// h^-alpha P(1) / Q(1).
    pub static_gain: f64,
    /// |H(w) - (i w)^alpha| / |(i w)^alpha| at w = 1.
    pub error_w1: f64,
    /// The same at w = 0.5.
    pub error_w05: f64,
    /// The same at w = 0.1.
    pub error_w01: f64,
}

/// The relative error of the CFE operator against (i w)^alpha at w.
pub fn cfe_relative_error(alpha: f64, order: usize, h: f64, w: f64) -> f64 {
    let (re, im) = cfe_frequency_response(alpha, order, h, w);
    let mag = w.powf(alpha);
    let phase = alpha * std::f64::consts::FRAC_PI_2;
    let (er, ei) = (mag * phase.cos(), mag * phase.sin());
    ((re - er).powi(2) + (im - ei).powi(2)).sqrt() / mag
}

/// The operator numbers: static gain and frequency-response error, for alpha 0.5 and 1.4 at
/// orders 4..12 and h = 2 pi / 500, and order 10 at h = 2 pi / 300.
pub fn cfe_numbers() -> Vec<CfeNumbers> {
    let mut rows = Vec::new();
    for &alpha in &[0.5, 1.4] {
        let mut cases: Vec<(usize, usize)> = CFE_ORDERS.iter().map(|&o| (o, 500)).collect();
        cases.push((10, 300));
        for (order, n) in cases {
            let h = 2.0 * std::f64::consts::PI / n as f64;
            rows.push(CfeNumbers {
                alpha,
                order,
                steps_per_period: n,
                static_gain: cfe_static_gain(alpha, order, h),
                error_w1: cfe_relative_error(alpha, order, h, 1.0),
                error_w05: cfe_relative_error(alpha, order, h, 0.5),
                error_w01: cfe_relative_error(alpha, order, h, 0.1),
            });
        }
    }
    rows
}

/// The gain h^-alpha sum_{j <= K} w_j a full-memory GL operator gives a constant input after
/// K steps (it tends to 0 as K grows, as the exact operator's static gain is 0).
pub fn gl_gain_after(alpha: f64, steps_per_period: usize, steps: usize) -> f64 {
    let h = 2.0 * std::f64::consts::PI / steps_per_period as f64;
    h.powf(-alpha) * gl_weights(alpha, steps + 1).iter().sum::<f64>()
}

/// The conclusions about the operator numbers.
pub fn cfe_conclusions(rows: &[CfeNumbers], zeta: f64, run_steps: usize) -> Vec<String> {
    let mut out = Vec::new();
    let get = |alpha: f64| {
        rows.iter()
            .find(|r| r.alpha == alpha && r.order == 10 && r.steps_per_period == 500)
    };
    if let (Some(a), Some(b)) = (get(0.5), get(1.4)) {
        out.push(format!(
            "At h = 2 pi/500 the order-10 CFE operator has a static gain of {:+.4} for alpha = 0.5 and {:+.4} for alpha = 1.4, where the exact operator's is 0.",
            a.static_gain, b.static_gain
        ));
        out.push(format!(
            "With the paper's damping scale this gain acts as a spurious static stiffness 2 zeta g / s beside the shaft's 1 / s^2: {:.1}% of it at s = 1 and {:.1}% at s = 4.5 for alpha = 0.5 (zeta = {zeta:.6}); {:+.1}% and {:+.1}% for alpha = 1.4.",
            100.0 * 2.0 * zeta * a.static_gain,
            100.0 * 2.0 * zeta * a.static_gain * 4.5,
            100.0 * 2.0 * zeta * b.static_gain,
            100.0 * 2.0 * zeta * b.static_gain * 4.5
        ));
        out.push(format!(
            "Its relative error against (i w)^alpha for alpha = 0.5 is {:.1}% at the forcing frequency w = 1, {:.1}% at the half frequency w = 0.5 and {:.1}% at w = 0.1.",
            100.0 * a.error_w1,
            100.0 * a.error_w05,
            100.0 * a.error_w01
        ));
        out.push(format!(
            "A full-memory GL operator's gain for a constant input after the {run_steps} steps of a paper run is {:+.4} (alpha = 0.5), {:.0} times smaller than the CFE filter's.",
            gl_gain_after(0.5, 500, run_steps),
            a.static_gain / gl_gain_after(0.5, 500, run_steps)
        ));
    }
    out
}

// ---------------------------------------------------------------------------------------------
// The time step.

/// How fig. 1 (N = 500) and fig. 2 (N = 300) differ.
#[derive(Clone, Debug)]
pub struct TimeStepStudy {
    /// Steps per period of the two figures.
    pub steps: (usize, usize),
    /// Point by point.
    pub distance: DiagramDistance,
    /// Fig. 1 against the paper's fig. 1 statements.
    pub fig1: Evaluation,
    /// Fig. 2 against the same statements.
    pub fig2: Evaluation,
    /// Diverged points in each.
    pub diverged: (usize, usize),
}

/// Compares the computed fig. 1 and fig. 2 (same s grid).
pub fn time_step_study(
    pool: &ThreadPool,
    fig1: &Sweep,
    fig1_eval: &Evaluation,
    fig2: &Sweep,
    statements: &[&'static Statement],
) -> TimeStepStudy {
    TimeStepStudy {
        steps: (
            fig1.params
                .first()
                .map_or(0, |p| p.numerics.steps_per_period),
            fig2.params
                .first()
                .map_or(0, |p| p.numerics.steps_per_period),
        ),
        distance: diagram_distance(&fig1.results, &fig2.results),
        fig1: fig1_eval.clone(),
        fig2: evaluate(pool, fig2, statements),
        diverged: (fig1.diverged(), fig2.diverged()),
    }
}

impl TimeStepStudy {
    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let d = &self.distance;
        let (a, b) = (self.fig1.score.mean_share, self.fig2.score.mean_share);
        vec![
            format!(
                "Fig. 1 (N = {}) and fig. 2 (N = {}) have {}.",
                self.steps.0,
                self.steps.1,
                d.sentence("values of s", "; the mean Poincare distance between them is ")
            ),
            format!(
                "Diverged points: {} in fig. 1, {} in fig. 2. Scored against the paper's fig. 1 statements: {a:.3} for N = {}, {b:.3} for N = {}.",
                self.diverged.0, self.diverged.1, self.steps.0, self.steps.1
            ),
        ]
    }
}

/// "0.05", "0", "0.1": f as the report writes it.
pub fn fmt_f(f: f64) -> String {
    let s = format!("{f}");
    s
}

fn join_or(items: &[String]) -> String {
    match items.len() {
        0 => String::new(),
        1 => format!("f = {}", items[0]),
        n => format!(
            "f = {} and f = {}",
            items[..n - 1].join(", f = "),
            items[n - 1]
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn w1_of_a_shift_is_the_shift() {
        let a: Vec<f64> = (0..100).map(|i| i as f64 / 100.0).collect();
        let b: Vec<f64> = a.iter().map(|v| v + 0.25).collect();
        assert!((w1(&a, &b).unwrap() - 0.25).abs() < 1e-12);
        assert_eq!(w1(&a, &[]), None);
    }

    #[test]
    fn cfe_error_is_small_at_the_forcing_frequency_and_gain_matches_model_md() {
        let rows = cfe_numbers();
        let r = rows
            .iter()
            .find(|r| r.alpha == 0.5 && r.order == 10 && r.steps_per_period == 500)
            .unwrap();
        // MODEL.md section 3: +0.42 static gain, about 7% error at w = 1, 18% at w = 0.5.
        assert!((r.static_gain - 0.42).abs() < 0.01, "{}", r.static_gain);
        assert!(r.error_w1 > 0.05 && r.error_w1 < 0.09, "{}", r.error_w1);
        assert!(r.error_w05 > 0.15 && r.error_w05 < 0.21, "{}", r.error_w05);
        let g = gl_gain_after(0.5, 500, 75_000);
        assert!(g > 0.0 && g < 0.05, "{g}");
    }
}
