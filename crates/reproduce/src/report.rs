//! The REPRODUCTION.md writer: markdown tables, image links relative to the report, and the
//! conclusions the studies generate from their numbers.

use std::fmt::Write as _;

use crate::markdown::{fmt_lle, fmt_pct};
pub use crate::markdown::{fmt_x, table};

use rotorsweep_kernel::regime::{LLE_CHAOS_THRESHOLD, MAX_PERIOD, PERIOD_TOLERANCE};
use rotorsweep_kernel::Numerics;
use rotorsweep_kernel::{
    DampingScale, Peak, PointParams, PointResult, RegimeKind, Status, DEFAULT_FRICTION,
};
use rotorsweep_spec::AxisParam;

use crate::paper::{self, Figure, PointStatement};
use crate::regimes::Block;
use crate::run::{Single, Sweep};
use crate::studies::{
    self, cfe_conclusions, describe_counts, operator_label, CfeNumbers, DampingStudy, Evaluation,
    FStudy, HysteresisStudy, OperatorStudy, ReadingsStudy, RefinementStudy, TimeStepStudy,
};

/// A computed bifurcation diagram with what the report says about it.
#[derive(Clone, Debug)]
pub struct SweepFigure {
    /// The paper's figure.
    pub figure: &'static Figure,
    /// Its PNG's file name under `figures/`.
    pub file: String,
    /// The computed sweep.
    pub sweep: Sweep,
    /// Against the paper's statements.
    pub eval: Evaluation,
    /// Our regimes along the sweep, condensed.
    pub blocks: Vec<Block>,
    /// The shortest run that stands as its own block.
    pub min_run: usize,
}

/// A computed single-point figure (without its trajectory, which only the picture needs).
#[derive(Clone, Debug)]
pub struct SingleFigure {
    /// The paper's figure.
    pub figure: &'static Figure,
    /// Its PNG's file name under `figures/`.
    pub file: String,
    /// The point's parameters.
    pub params: PointParams,
    /// The result (with the LLE).
    pub result: PointResult,
    /// The spectrum peaks of X up to 3x, strongest first.
    pub peaks: Vec<Peak>,
    /// What the paper says about it.
    pub statement: Option<&'static PointStatement>,
}

impl SingleFigure {
    /// Keeps what the report needs of a computed point.
    pub fn new(figure: &'static Figure, file: String, point: Single) -> SingleFigure {
        SingleFigure {
            figure,
            file,
            params: point.params,
            result: point.result,
            peaks: point.spectrum.peaks,
            statement: paper::point_statement(figure.preset),
        }
    }
}

/// The studies' results.
#[derive(Clone, Debug)]
pub struct Studies {
    /// Friction coefficient.
    pub f: FStudy,
    /// Damping scale.
    pub damping: DampingStudy,
    /// Operator.
    pub operator: OperatorStudy,
    /// Time step.
    pub time_step: TimeStepStudy,
    /// The paper's other possible readings.
    pub readings: ReadingsStudy,
    /// Hysteresis: the diagrams over s continued up and down, and a basin map.
    pub hysteresis: HysteresisStudy,
    /// Boundary refinement against a uniform sweep.
    pub refinement: RefinementStudy,
    /// The CFE operator's numbers.
    pub cfe: Vec<CfeNumbers>,
}

/// Everything the report is written from.
#[derive(Clone, Copy, Debug)]
pub struct Report<'a> {
    /// Quick mode.
    pub quick: bool,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the run up to the report, seconds.
    pub seconds: f64,
    /// Points computed.
    pub points: usize,
    /// Wall time per stage.
    pub stages: &'a [(String, f64)],
    /// The bifurcation diagrams.
    pub sweeps: &'a [SweepFigure],
    /// The single-point figures.
    pub singles: &'a [SingleFigure],
    /// The studies (None when a figure selection was given).
    pub studies: Option<&'a Studies>,
    /// The figure selection, if any.
    pub selection: Option<&'a [String]>,
}

/// "Fig. 12a" for "fig12a".
pub fn figure_label(preset: &str) -> String {
    format!("Fig. {}", preset.trim_start_matches("fig"))
}

/// The title of a bifurcation diagram's picture.
pub fn figure_title(fig: &Figure) -> String {
    format!("{} (rotorsweep): {}", figure_label(fig.preset), fig.caption)
}

/// The title of a single-point figure's picture.
pub fn single_title(fig: &Figure, point: &Single) -> String {
    let r = &point.result;
    format!(
        "{} (rotorsweep): {}; ours: {}, LLE {}",
        figure_label(fig.preset),
        point_params(&point.params),
        r.regime.kind.label(),
        fmt_lle(r.lle)
    )
}

/// The parameters that set a single point apart: s, alpha, beta, zeta.
pub fn point_params(p: &PointParams) -> String {
    format!(
        "s = {}, alpha = {}, beta = {}, zeta = {}",
        fmt_x(p.model.s),
        fmt_x(p.model.alpha),
        fmt_x(p.model.beta),
        fmt_x(p.model.zeta)
    )
}

/// Every parameter of a point except `skip`, in one line.
pub fn all_params(p: &PointParams, skip: Option<AxisParam>) -> String {
    let m = &p.model;
    let n = &p.numerics;
    let mut parts = Vec::new();
    for (param, v) in [
        (AxisParam::S, m.s),
        (AxisParam::Alpha, m.alpha),
        (AxisParam::Beta, m.beta),
        (AxisParam::Zeta, m.zeta),
        (AxisParam::F, m.f),
    ] {
        if Some(param) != skip {
            let digits = if param == AxisParam::Zeta { 6 } else { 4 };
            let s = format!("{v:.digits$}");
            let s = s.trim_end_matches('0').trim_end_matches('.').to_owned();
            parts.push(format!("{} = {}", param.name(), s));
        }
    }
    parts.push(format!("kappa = {:.6}", m.kappa));
    parts.push(format!("G = {:.4}", m.big_g));
    parts.push(
        match m.damping {
            DampingScale::Paper => "damping scale paper (2 zeta / s)",
            DampingScale::Dimensional { .. } => "damping scale dimensional",
        }
        .into(),
    );
    parts.push(operator_label(n.operator));
    parts.push(format!(
        "N = {} steps a period, discard {}, keep {}",
        n.steps_per_period, n.discard, n.keep
    ));
    parts.join(", ")
}

fn peaks_text(peaks: &[Peak], n: usize) -> String {
    if peaks.is_empty() {
        return "no peak above -30 dB".into();
    }
    peaks
        .iter()
        .take(n)
        .map(|p| format!("{:.2}x", p.order))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(crate) fn stated_interval(st: &paper::Statement, param: &str) -> String {
    let core = if st.is_point() {
        format!("{param} = {}", fmt_x(st.lo))
    } else {
        format!("{} .. {}", fmt_x(st.lo), fmt_x(st.hi))
    };
    if st.implied {
        format!("{core} (implied)")
    } else {
        core
    }
}

fn agrees_mark(c: &crate::regimes::Comparison) -> String {
    if c.points == 0 {
        "no point".into()
    } else if c.majority() {
        format!("yes ({}/{})", c.agreeing, c.points)
    } else {
        format!("no ({}/{})", c.agreeing, c.points)
    }
}

/// Whether single point `q` lies on `sweep`: the same parameters but the swept one, inside the
/// sweep's range.
fn on_sweep(sweep: &Sweep, q: &PointParams) -> bool {
    let Some(base) = sweep.params.first() else {
        return false;
    };
    let v = sweep.param.value(&q.model);
    let mut moved = *base;
    sweep.param.apply(&mut moved.model, v);
    let (lo, hi) = sweep
        .xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    moved == *q && v >= lo - 1e-9 && v <= hi + 1e-9
}

impl Report<'_> {
    /// The whole report.
    pub fn render(&self) -> String {
        let mut o = String::new();
        self.header(&mut o);
        self.reading(&mut o);
        self.inputs(&mut o);
        self.summary(&mut o);
        self.figures(&mut o);
        if let Some(st) = self.studies {
            self.studies_section(&mut o, st);
        }
        o
    }

    fn header(&self, o: &mut String) {
        let _ = writeln!(o, "# Reproducing the seed paper with rotorsweep\n");
        let _ = writeln!(
            o,
            "The paper is \"Nonlinear dynamic analysis of fractional order rub-impact rotor system\" \
            ; its model and our numerics are specified in docs/model.md. \
             This file is generated: do not edit it by hand. It was regenerated with\n"
        );
        let flags = match (self.quick, self.selection) {
            (true, Some(sel)) => format!(" --quick --figures {}", sel.join(",")),
            (true, None) => " --quick".to_owned(),
            (false, Some(sel)) => format!(" --figures {}", sel.join(",")),
            (false, None) => String::new(),
        };
        let _ = writeln!(
            o,
            "    cargo run --release -- reproduce --out docs{flags}\n\n\
             That run took **{:.0} s** on this machine ({} threads) for {} points.\n",
            self.seconds, self.threads, self.points
        );
        if self.quick {
            let _ = writeln!(
                o,
                "**Quick mode**: every sweep at {} points, each point discarding 20 and keeping 30 periods at \
                 two fifths of the paper's steps per period, GL with a {}-step memory. The numbers below \
                 check the machinery, not the paper.\n",
                crate::run::QUICK_SWEEP_POINTS,
                crate::QUICK_GL_MEMORY
            );
        }
        let rows: Vec<Vec<String>> = self
            .stages
            .iter()
            .map(|(name, s)| vec![name.clone(), format!("{s:.1}")])
            .collect();
        o.push_str(&table(&["stage", "wall time (s)"], &rows));
        o.push('\n');
    }

    fn reading(&self, o: &mut String) {
        let _ = writeln!(o, "## How to read this report\n");
        let _ = writeln!(
            o,
            "- **Our regimes** are the kernel's classification of each point (docs/model.md section 5, \
             `rotorsweep_kernel::regime`): period-p when the Poincare samples repeat with period \
             p <= {MAX_PERIOD} to a relative {PERIOD_TOLERANCE:e}, or visibly converge onto such a cycle within the kept \
             window (the residual |P(i+p) - P(i)| falling block by block to under a tenth; such a \
             point's best-period residual stays above {PERIOD_TOLERANCE:e}); otherwise chaotic when the largest Lyapunov exponent exceeds \
             {LLE_CHAOS_THRESHOLD} per unit of T, quasi-periodic when not; diverged when the run left R <= {}. \
             The LLE is computed for every point of this report, so no regime rests on the \
             Poincare-map heuristic.\n\
             - **Runs and boundaries.** Along a sweep, consecutive points with the same regime form a \
             run. Runs of at least the figure's stated minimum length stand on their own; consecutive \
             shorter runs are merged into one *mixed* block that lists how many points of each regime \
             it holds. The `from` and `to` columns are the first and last swept value of a block; the \
             boundary between two blocks lies between one block's `to` and the next one's `from`.\n\
             - **The paper's statements** are transcribed from its sections 4.1-4.3 with its words \
             (crates/reproduce/src/paper.rs). An interval statement is compared with our sweep points \
             inside it (ends included); a statement at one value (e.g. period-4 at s = 2.53) with one \
             point computed at exactly that value with the sweep's other parameters. *Implied* marks \
             an interval the paper suggests without giving its ends.\n\
             - **Agreeing share** of a statement: the fraction of those points whose regime is the \
             stated one. **Agrees** says whether more than half do. The **score** of a diagram (and of \
             a value of f in the f study) is the mean agreeing share over its statements, each \
             statement weighing the same whatever its length.\n\
             - **Poincare distance** between two diagrams on the same grid: at each grid point, the \
             first Wasserstein distance between the two points' X samples and between their Y \
             samples (mean absolute difference of the quantile functions at 256 levels), averaged \
             over X and Y; points that diverged in either diagram are left out. 0 means the same \
             samples; its unit is the clearance delta.\n\
             - The paper does not say in which unit its Lyapunov exponents are; ours are per unit of \
             non-dimensional time T (per forcing period they would be 2 pi times larger).\n",
            Numerics::PAPER.divergence_radius
        );
    }

    fn inputs(&self, o: &mut String) {
        let _ = writeln!(o, "## The paper's missing and questionable inputs\n");
        let zeta = self
            .sweeps
            .first()
            .and_then(|s| s.sweep.params.first())
            .map_or(rotorsweep_kernel::Physical::PAPER.zeta(), |p| p.model.zeta);
        let _ = writeln!(
            o,
            "- **Friction coefficient f.** The paper never states it. rotorsweep's default is \
             f = {} (`rotorsweep_kernel::DEFAULT_FRICTION`), used everywhere below except in the \
             f study, which scores other values against the paper.\n\
             - **Damping scale.** Eq. 12 writes the damping coefficient as 2 zeta / s for every alpha, \
             which is exact only for alpha = 1. The figures use the paper's form; the damping study \
             shows fig. 1 with the dimensionally consistent 2 zeta s^(alpha-2) omega_n^(alpha-1).\n\
             - **CFE operator.** The order-n CFE-Euler filter's static gain is not zero, and its \
             frequency response departs from (i w)^alpha at low w. Computed by \
             `rotorsweep_kernel::operator::{{cfe_static_gain, cfe_frequency_response}}`:\n",
            studies::fmt_f(DEFAULT_FRICTION)
        );
        let cfe = studies::cfe_numbers();
        let rows: Vec<Vec<String>> = cfe
            .iter()
            .map(|r| {
                vec![
                    fmt_x(r.alpha),
                    r.order.to_string(),
                    format!("2 pi/{}", r.steps_per_period),
                    format!("{:+.4}", r.static_gain),
                    format!("{:.1}%", 100.0 * r.error_w1),
                    format!("{:.1}%", 100.0 * r.error_w05),
                    format!("{:.1}%", 100.0 * r.error_w01),
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "alpha",
                "CFE order n",
                "h",
                "static gain h^-alpha P(1)/Q(1)",
                "error vs (iw)^alpha at w = 1",
                "at w = 0.5",
                "at w = 0.1",
            ],
            &rows,
        ));
        o.push('\n');
        let run_steps = rotorsweep_kernel::Numerics::PAPER.total_steps();
        for s in cfe_conclusions(&cfe, zeta, run_steps) {
            let _ = writeln!(o, "- {s}");
        }
        o.push('\n');
    }

    fn summary(&self, o: &mut String) {
        let _ = writeln!(o, "## Summary\n");
        let _ = writeln!(
            o,
            "### The bifurcation diagrams against the paper's statements\n"
        );
        let rows: Vec<Vec<String>> = self
            .sweeps
            .iter()
            .map(|s| {
                let sc = s.eval.score;
                vec![
                    format!(
                        "[{}](#{})",
                        figure_label(s.figure.preset),
                        anchor(s.figure.preset)
                    ),
                    s.sweep.params.len().to_string(),
                    s.sweep.diverged().to_string(),
                    describe_counts(&s.sweep.kinds(), 3),
                    {
                        let (qp, c) = contracting_qp(&s.sweep.results);
                        format!("{c} of {qp}")
                    },
                    if sc.statements == 0 {
                        "the paper states none".into()
                    } else {
                        sc.statements.to_string()
                    },
                    if sc.statements == 0 {
                        "not scored".into()
                    } else {
                        format!("{:.3}", sc.mean_share)
                    },
                    if sc.statements == 0 {
                        "not scored".into()
                    } else {
                        format!("{} of {}", sc.majority, sc.statements)
                    },
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "figure",
                "points",
                "diverged",
                "our regimes",
                "quasi-periodic with LLE < -0.005",
                "paper's statements",
                "score",
                "statements agreeing",
            ],
            &rows,
        ));
        o.push('\n');
        let (qp, c) = self.sweeps.iter().fold((0, 0), |(a, b), s| {
            let (q, k) = contracting_qp(&s.sweep.results);
            (a + q, b + k)
        });
        if qp > 0 {
            let _ = writeln!(
                o,
                "Of our {qp} quasi-periodic points over all diagrams, {c} ({}) have an LLE below \
                 -{CONTRACTING_LLE}: they contract onto an attractor rather than wander on a torus \
                 (whose LLE is 0), most likely a periodic orbit that has not settled to the period \
                 test's {PERIOD_TOLERANCE:e} within the discarded periods. Read *quasi-periodic* in the tables \
                 with that in mind.\n",
                fmt_pct(c as f64 / qp as f64)
            );
        }
        let total: usize = self.sweeps.iter().map(|s| s.eval.score.statements).sum();
        let agree: usize = self.sweeps.iter().map(|s| s.eval.score.majority).sum();
        if total > 0 {
            let _ = writeln!(
                o,
                "Over the {total} statements the paper makes about its bifurcation diagrams, our \
                 points agree on a majority of their points for {agree} ({}).\n",
                fmt_pct(agree as f64 / total as f64)
            );
        }

        let _ = writeln!(
            o,
            "### The single-point figures and the paper's Lyapunov exponents\n"
        );
        let rows: Vec<Vec<String>> = self
            .singles
            .iter()
            .map(|s| {
                let st = s.statement;
                let stated = st
                    .map(|p| p.regime.label())
                    .unwrap_or_else(|| "not stated".into());
                let ours = s.result.regime.kind;
                vec![
                    format!(
                        "[{}](#{})",
                        figure_label(s.figure.preset),
                        anchor(s.figure.preset)
                    ),
                    point_params(&s.params),
                    stated,
                    ours.label(),
                    match st {
                        Some(p) if p.regime.agrees(ours) => "yes".into(),
                        Some(_) => "no".into(),
                        None => "not stated".into(),
                    },
                    st.and_then(|p| p.lle)
                        .map_or("not stated".into(), |v| format!("{v}")),
                    fmt_lle(s.result.lle),
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "figure",
                "point",
                "paper's regime",
                "our regime",
                "same",
                "paper's LLE",
                "our LLE (per unit T)",
            ],
            &rows,
        ));
        o.push('\n');
        let stated: Vec<&SingleFigure> = self
            .singles
            .iter()
            .filter(|s| s.statement.is_some())
            .collect();
        let same = stated
            .iter()
            .filter(|s| {
                s.statement
                    .is_some_and(|p| p.regime.agrees(s.result.regime.kind))
            })
            .count();
        if !stated.is_empty() {
            let _ = writeln!(
                o,
                "Our regime is the paper's at {same} of its {} single-point figures.",
                stated.len()
            );
        }
        let with_lle: Vec<&SingleFigure> = self
            .singles
            .iter()
            .filter(|s| s.statement.and_then(|p| p.lle).is_some())
            .collect();
        if !with_lle.is_empty() {
            let sign_agrees = with_lle
                .iter()
                .filter(|s| {
                    let p = s.statement.and_then(|p| p.lle).unwrap_or(0.0);
                    match s.result.lle {
                        Some(l) => (p > LLE_CHAOS_THRESHOLD) == (l > LLE_CHAOS_THRESHOLD),
                        None => false,
                    }
                })
                .count();
            let _ = writeln!(
                o,
                "Of the {} points where the paper gives an LLE, ours is on the same side of the \
                 chaos threshold {LLE_CHAOS_THRESHOLD} at {sign_agrees}.",
                with_lle.len()
            );
        }
        o.push('\n');
        if let Some(st) = self.studies {
            let _ = writeln!(o, "### Findings of the studies\n");
            for s in
                st.f.conclusions()
                    .iter()
                    .take(2)
                    .chain(st.damping.conclusions().iter().skip(1).take(1))
                    .chain(st.operator.conclusions().iter().take(1))
                    .chain(st.time_step.conclusions().iter().take(1))
                    .chain(st.readings.conclusions().iter().take(1))
                    .chain(st.hysteresis.conclusions().iter().take(1))
                    .chain(st.refinement.conclusions().iter().take(1))
            {
                let _ = writeln!(o, "- {s}");
            }
            o.push('\n');
        } else {
            let _ = writeln!(
                o,
                "The studies were skipped: they run only when every figure is reproduced (no `--figures`).\n"
            );
        }
    }

    fn figures(&self, o: &mut String) {
        let _ = writeln!(o, "## Figures\n");
        // In the paper's order, sweeps and single points interleaved.
        for fig in paper::FIGURES {
            if let Some(s) = self.sweeps.iter().find(|s| s.figure.preset == fig.preset) {
                self.sweep_figure(o, s);
            } else if let Some(s) = self.singles.iter().find(|s| s.figure.preset == fig.preset) {
                self.single_figure(o, s);
            }
        }
    }

    fn sweep_figure(&self, o: &mut String, s: &SweepFigure) {
        let p = s.sweep.param.name();
        figure_heading(o, s.figure, &s.file);
        let (lo, hi) = s
            .sweep
            .xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        if let Some(base) = s.sweep.params.first() {
            let _ = writeln!(
                o,
                "{p} from {} to {} at {} points; {}. Computed in {:.2} s.\n",
                fmt_x(lo),
                fmt_x(hi),
                s.sweep.params.len(),
                all_params(base, Some(s.sweep.param)),
                s.sweep.seconds
            );
        }
        if s.eval.statements.is_empty() {
            let _ = writeln!(o, "The paper states no regimes along this figure.\n");
        } else {
            let _ = writeln!(o, "**The paper's statements beside ours:**\n");
            let rows: Vec<Vec<String>> = s
                .eval
                .statements
                .iter()
                .zip(&s.eval.comparisons)
                .map(|(st, c)| {
                    vec![
                        format!("{} (sec. {})", st.regime.label(), st.section),
                        stated_interval(st, p),
                        format!("\"{}\"", st.quote),
                        c.describe(),
                        agrees_mark(c),
                    ]
                })
                .collect();
            o.push_str(&table(
                &[
                    "paper's regime",
                    &format!("{p} interval"),
                    "paper's words",
                    "our regimes there",
                    "agrees",
                ],
                &rows,
            ));
            let _ = writeln!(
                o,
                "\nScore {:.3}; {} of {} statements agree on a majority of their points.\n",
                s.eval.score.mean_share, s.eval.score.majority, s.eval.score.statements
            );
        }
        let _ = writeln!(
            o,
            "**Our regimes along the sweep** (runs of at least {} points; shorter alternating runs \
             merged as mixed):\n",
            s.min_run
        );
        let rows: Vec<Vec<String>> = s
            .blocks
            .iter()
            .map(|b| {
                vec![
                    fmt_x(s.sweep.xs[b.first]),
                    fmt_x(s.sweep.xs[b.last]),
                    b.len().to_string(),
                    b.label(),
                ]
            })
            .collect();
        o.push_str(&table(&["from", "to", "points", "regime"], &rows));
        o.push('\n');
        let on: Vec<&SingleFigure> = self
            .singles
            .iter()
            .filter(|q| on_sweep(&s.sweep, &q.params))
            .collect();
        if !on.is_empty() {
            let _ = writeln!(o, "**The paper's single-point figures on this sweep:**\n");
            let rows: Vec<Vec<String>> = on
                .iter()
                .map(|q| {
                    vec![
                        format!(
                            "[{}](#{})",
                            figure_label(q.figure.preset),
                            anchor(q.figure.preset)
                        ),
                        format!("{p} = {}", fmt_x(s.sweep.param.value(&q.params.model))),
                        q.statement
                            .map_or("not stated".into(), |st| st.regime.label()),
                        q.result.regime.kind.label(),
                        q.statement
                            .and_then(|st| st.lle)
                            .map_or("not stated".into(), |v| format!("{v}")),
                        fmt_lle(q.result.lle),
                    ]
                })
                .collect();
            o.push_str(&table(
                &[
                    "figure",
                    "point",
                    "paper's regime",
                    "our regime",
                    "paper's LLE",
                    "our LLE",
                ],
                &rows,
            ));
            o.push('\n');
        }
    }

    fn single_figure(&self, o: &mut String, s: &SingleFigure) {
        figure_heading(o, s.figure, &s.file);
        let _ = writeln!(o, "{}.\n", all_params(&s.params, None));
        let r = &s.result;
        let st = s.statement;
        let rows = vec![
            vec![
                "regime".into(),
                st.map_or("not stated".into(), |p| p.regime.label()),
                r.regime.kind.label(),
            ],
            vec![
                "largest Lyapunov exponent".into(),
                st.and_then(|p| p.lle)
                    .map_or("not stated".into(), |v| format!("{v}")),
                fmt_lle(r.lle),
            ],
            vec![
                "spectrum peaks of X".into(),
                st.map_or("not stated".into(), |p| {
                    if p.peaks.is_empty() {
                        "not stated".into()
                    } else {
                        p.peaks.to_owned()
                    }
                }),
                peaks_text(&s.peaks, 5),
            ],
            vec![
                "Poincare samples".into(),
                "not stated".into(),
                format!(
                    "{}{}",
                    r.poincare.len(),
                    match r.status {
                        Status::Ok => String::new(),
                        Status::Diverged { period } => format!(" (diverged in period {period})"),
                    }
                ),
            ],
            vec![
                "max R, rub fraction".into(),
                "not stated".into(),
                format!("{:.3}, {:.3}", r.max_r, r.rub_fraction),
            ],
        ];
        o.push_str(&table(&["", "paper", "rotorsweep"], &rows));
        if let Some(p) = st {
            let _ = writeln!(o, "\nThe paper (sec. {}): \"{}\".", p.section, p.quote);
        }
        o.push('\n');
    }

    fn studies_section(&self, o: &mut String, st: &Studies) {
        let _ = writeln!(o, "## Studies\n");
        st.f.section(o);
        st.damping.section(o);
        st.operator.section(o);
        st.time_step.section(o);
        st.readings.section(o);
        st.hysteresis.section(o);
        st.refinement.section(o);
    }
}

/// The LLE below which a quasi-periodic point is counted as contracting.
pub const CONTRACTING_LLE: f64 = 0.005;

/// (quasi-periodic points, those among them whose LLE is below -[`CONTRACTING_LLE`]).
pub fn contracting_qp(results: &[PointResult]) -> (usize, usize) {
    let qp: Vec<&PointResult> = results
        .iter()
        .filter(|r| r.regime.kind == RegimeKind::QuasiPeriodic)
        .collect();
    let c = qp
        .iter()
        .filter(|r| r.lle.is_some_and(|l| l < -CONTRACTING_LLE))
        .count();
    (qp.len(), c)
}

/// "P2", "QP", "chaos", "div" for the dense per-point table.
pub(crate) fn short_label(k: RegimeKind) -> String {
    match k {
        RegimeKind::Periodic(p) => format!("P{p}"),
        RegimeKind::QuasiPeriodic => "QP".into(),
        RegimeKind::Chaotic => "chaos".into(),
        RegimeKind::Diverged => "div".into(),
    }
}

/// The HTML anchor of a figure's section.
fn anchor(preset: &str) -> String {
    preset.to_owned()
}

/// A figure's section heading with its anchor, the paper's caption, and our picture.
fn figure_heading(o: &mut String, figure: &Figure, file: &str) {
    let label = figure_label(figure.preset);
    let _ = writeln!(
        o,
        "### {label}\n\n<a id=\"{}\"></a>*Paper's caption:* {}\n",
        anchor(figure.preset),
        figure.caption
    );
    let _ = writeln!(o, "![{label} by rotorsweep](figures/{file})\n");
}
