//! CFE-Euler order 10 against Gruenwald-Letnikov and other CFE orders on fig. 1, and the
//! operator's numbers (static gain, frequency-response error) behind it.

use std::fmt::Write as _;

use crate::computed::short_label;
use crate::markdown::{conclusions, fmt_x, table};

use super::shared::*;
use rotorsweep_kernel::operator::{cfe_relative_error, cfe_static_gain, gl_gain_after};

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
    /// The s step of the grid (None: quick mode's coarse grid).
    pub step: Option<f64>,
    /// Points computed: every row's sweep and the paper's stated points.
    pub points: usize,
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
        .collect::<Vec<OperatorRow>>();
    let points =
        rows.len() * (base.params.len() + statements.iter().filter(|s| s.is_point()).count());
    OperatorStudy {
        rows,
        gl_memory,
        step: None,
        points,
    }
}

/// The step of fig. 1's s grid in the operator study (45 points over 0.1..4.5).
pub const OPERATOR_STUDY_STEP: f64 = 0.1;
/// The GL memory in quick mode (full memory at the paper's resolution).
pub const QUICK_GL_MEMORY: usize = 400;

/// The operator study on fig. 1 (`statements`: the paper's about it), with its figure
/// `study-operator.png` drawn into `fig_dir`.
pub fn run(
    pool: &ThreadPool,
    settings: Settings,
    statements: &[&'static Statement],
    fig_dir: &Path,
) -> Result<(OperatorStudy, PathBuf), ReproduceError> {
    let base = empty_sweep(settings, Grid::Step(OPERATOR_STUDY_STEP))?;
    let gl_memory = settings.quick.then_some(QUICK_GL_MEMORY);
    let mut operator = operator_study(pool, &base, statements, gl_memory);
    operator.step = (!settings.quick).then_some(OPERATOR_STUDY_STEP);
    let panels: Vec<(String, &Sweep)> = operator
        .rows
        .iter()
        .map(|r| (operator_label(r.operator), &r.sweep))
        .collect();
    let path = fig_dir.join("study-operator.png");
    figures::stack(
        &path,
        "Fig. 1 (X) on a coarse s grid, by fractional operator",
        "s",
        &panels,
    )?;
    Ok((operator, path))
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

/// One row of the operator numbers docs/model.md section 3 asks the report to show.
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

/// The heading of this study's section (a carried section is found by it).
pub const OPERATOR_HEADING: &str =
    "### CFE-Euler order 10 against Gruenwald-Letnikov and other orders";

/// The operator study as this run has it: computed, or carried from an earlier report.
#[derive(Clone, Debug)]
pub enum OperatorStage {
    /// Computed in this run.
    Computed(OperatorStudy),
    /// Carried verbatim from an earlier report (`--carry-operator`).
    Carried(crate::carried::Carried),
}

impl OperatorStage {
    /// The summary's finding: the first conclusion.
    pub fn finding(&self) -> Option<String> {
        match self {
            OperatorStage::Computed(s) => s.conclusions().into_iter().next(),
            OperatorStage::Carried(c) => Some(c.finding.clone()),
        }
    }

    /// The section of the report; a carried one says where it comes from.
    pub fn section(&self, o: &mut String) {
        match self {
            OperatorStage::Computed(s) => s.section(o),
            OperatorStage::Carried(c) => {
                let mut lines = c.section.lines();
                if let Some(h) = lines.next() {
                    let _ = writeln!(
                        o,
                        "{h}
"
                    );
                }
                let _ = writeln!(
                    o,
                    "*Not recomputed in this run: this section is carried verbatim from {} as it stood before this run (see the header).*",
                    c.from.display()
                );
                for l in lines {
                    let _ = writeln!(o, "{l}");
                }
            }
        }
    }
}

impl OperatorStudy {
    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let op = self;
        let _ = writeln!(o, "{OPERATOR_HEADING}\n");
        let n = op.rows.first().map_or(0, |r| r.sweep.params.len());
        let grid = match self.step {
            Some(step) => format!("an s grid of step {} ({n} points)", fmt_x(step)),
            None => format!("the quick grid ({n} points)"),
        };
        let gl = match op.gl_memory {
            None => "full memory (every past sample, O(K^2) per point)".to_owned(),
            Some(m) => format!("a memory of {m} steps"),
        };
        let _ = writeln!(
            o,
            "Fig. 1 on {grid}, every other parameter the figure's, with CFE-Euler orders {} and GL with {gl}.\n",
            CFE_ORDERS
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let rows: Vec<Vec<String>> = op
            .rows
            .iter()
            .map(|r| {
                vec![
                    operator_label(r.operator),
                    format!("{:.3}", r.to_cfe10.mean),
                    format!("{} of {}", r.to_cfe10.same_regime, r.to_cfe10.points),
                    format!("{:.3}", r.to_gl.mean),
                    format!("{} of {}", r.to_gl.same_regime, r.to_gl.points),
                    format!("{} of {}", r.sweep.diverged(), r.sweep.params.len()),
                    format!("{:.3}", r.eval.score.mean_share),
                    format!("{:.1}", r.sweep.seconds),
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "operator",
                "distance to CFE n = 10 (mean)",
                "same regime as n = 10",
                "distance to GL (mean)",
                "same regime as GL",
                "diverged",
                "score vs paper",
                "time (s)",
            ],
            &rows,
        ));
        o.push('\n');
        let _ = writeln!(o, "Regime at each grid point, by operator:\n");
        if let Some(first) = op.rows.first() {
            let mut header: Vec<String> = vec!["s".into()];
            header.extend(op.rows.iter().map(|r| operator_label(r.operator)));
            let rows: Vec<Vec<String>> = first
                .sweep
                .xs
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    let mut row = vec![fmt_x(*x)];
                    row.extend(
                        op.rows
                            .iter()
                            .map(|r| short_label(r.sweep.results[i].regime.kind)),
                    );
                    row
                })
                .collect();
            let h: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
            o.push_str(&table(&h, &rows));
            o.push('\n');
        }
        let _ = writeln!(o, "![fig. 1 by operator](figures/study-operator.png)\n");
        conclusions(o, &op.conclusions());
        let _ = writeln!(
            o,
            "The operator's numbers behind this (static gain, frequency-response error) are in \
             [the paper's missing and questionable inputs](#the-papers-missing-and-questionable-inputs).\n"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorsweep_kernel::operator::gl_gain_after;

    #[test]
    fn cfe_error_is_small_at_the_forcing_frequency_and_gain_matches_model_md() {
        let rows = cfe_numbers();
        let r = rows
            .iter()
            .find(|r| r.alpha == 0.5 && r.order == 10 && r.steps_per_period == 500)
            .unwrap();
        // docs/model.md section 3: +0.42 static gain, about 7% error at w = 1, 18% at w = 0.5.
        assert!((r.static_gain - 0.42).abs() < 0.01, "{}", r.static_gain);
        assert!(r.error_w1 > 0.05 && r.error_w1 < 0.09, "{}", r.error_w1);
        assert!(r.error_w05 > 0.15 && r.error_w05 < 0.21, "{}", r.error_w05);
        let g = gl_gain_after(0.5, 500, 75_000);
        assert!(g > 0.0 && g < 0.05, "{g}");
    }
}
