//! The REPRODUCTION.md writer: markdown tables, image links relative to the report, and the
//! conclusions the studies generate from their numbers. This module holds what the report is
//! written from, its header and reading guide; `summary` writes the summary tables and
//! `sections` the figure sections.

use std::fmt::Write as _;

mod sections;
mod summary;

use crate::markdown::{fmt_lle, fmt_pct};
pub use crate::markdown::{fmt_x, table};

use rotorsweep_kernel::regime::{LLE_CHAOS_THRESHOLD, MAX_PERIOD, PERIOD_TOLERANCE};
use rotorsweep_kernel::Numerics;
use rotorsweep_kernel::{
    DampingScale, Peak, PointParams, PointResult, RegimeKind, Status, DEFAULT_FRICTION,
};
use rotorsweep_spec::AxisParam;

use crate::paper::{self, Figure};
use crate::run::Sweep;

pub use crate::computed::{
    figure_label, figure_title, point_params, short_label, single_title, stated_interval,
    SingleFigure, SweepFigure,
};
use crate::studies::{
    self, cfe_conclusions, describe_counts, operator_label, CfeNumbers, DampingStudy, FStudy,
    HysteresisStudy, JointStudy, OperatorStage, ReadingsStudy, RefinementStudy, TimeStepStudy,
};

/// The studies' results.
#[derive(Clone, Debug)]
pub struct Studies {
    /// Friction coefficient.
    pub f: FStudy,
    /// Damping scale.
    pub damping: DampingStudy,
    /// Operator (computed, or carried from an earlier report).
    pub operator: OperatorStage,
    /// Time step.
    pub time_step: TimeStepStudy,
    /// The paper's other possible readings.
    pub readings: ReadingsStudy,
    /// Hysteresis: the diagrams over s continued up and down, and a basin map.
    pub hysteresis: HysteresisStudy,
    /// Boundary refinement against a uniform sweep.
    pub refinement: RefinementStudy,
    /// The paper read jointly: constraints, readings x protocols, fit and held-out test.
    pub joint: JointStudy,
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
            "The paper is \"Nonlinear dynamic analysis of fractional order rub-impact rotor system\"; \
             its model and our numerics are specified in docs/model.md. \
             This file is generated: do not edit it by hand. It was regenerated with\n"
        );
        let mut flags = match (self.quick, self.selection) {
            (true, Some(sel)) => format!(" --quick --figures {}", sel.join(",")),
            (true, None) => " --quick".to_owned(),
            (false, Some(sel)) => format!(" --figures {}", sel.join(",")),
            (false, None) => String::new(),
        };
        let carried = self.studies.and_then(|st| match &st.operator {
            OperatorStage::Carried(c) => Some(c),
            OperatorStage::Computed(_) => None,
        });
        if let Some(c) = carried {
            let _ = write!(flags, " --carry-operator {}", c.from.display());
        }
        let _ = writeln!(
            o,
            "    cargo run --release -- reproduce --out docs{flags}\n\n\
             That run took **{:.0} s** on this machine ({} threads) for {} points.\n",
            self.seconds, self.threads, self.points
        );
        if cfg!(debug_assertions) {
            let _ = writeln!(
                o,
                "This run's binary was built with the dev profile (`cargo run -- reproduce ...`), \
                 in which the kernel, the spec and the explore crates are optimised as in release \
                 (Cargo.toml's `profile.dev.package`); optimisation does not change the bits \
                 (Rust never contracts or reassociates floats), only the time.\n"
            );
        }
        if let Some(c) = carried {
            let _ = writeln!(
                o,
                "**One stage was not recomputed.** The operator study (GL with full memory against \
                 CFE orders; its inputs are the kernel's operators and fig. 1's statements, which \
                 this run's changes do not touch) is carried verbatim from the earlier report {} \
                 as it stood before this run{}; the run time and point count above exclude it. \
                 Every other number in this report was computed by this run.\n",
                c.from.display(),
                c.seconds
                    .map_or(String::new(), |s| format!(", where it took {s:.0} s"))
            );
        }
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

    fn studies_section(&self, o: &mut String, st: &Studies) {
        let _ = writeln!(o, "## Studies\n");
        st.f.section(o);
        st.damping.section(o);
        st.operator.section(o);
        st.time_step.section(o);
        st.readings.section(o);
        st.hysteresis.section(o);
        st.refinement.section(o);
        st.joint.section(o);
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
