//! The computed figures the report and the studies share (a bifurcation diagram with its
//! evaluation, a single point with its spectrum peaks) and the labels both write them with.
//! It sits below `report` and `studies` so that neither needs the other for these.

use rotorsweep_kernel::{Peak, PointParams, PointResult, RegimeKind};

use crate::evaluation::Evaluation;
use crate::markdown::{fmt_lle, fmt_x};
use crate::paper::{self, Figure, PointStatement};
use crate::regimes::Block;
use crate::run::{Single, Sweep};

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

/// A statement's interval in words: "s = 2.45", "1.21 .. 1.47 (implied)".
pub fn stated_interval(st: &paper::Statement, param: &str) -> String {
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

/// "P2", "QP", "chaos", "div" for the dense per-point table.
pub fn short_label(k: RegimeKind) -> String {
    match k {
        RegimeKind::Periodic(p) => format!("P{p}"),
        RegimeKind::QuasiPeriodic => "QP".into(),
        RegimeKind::Chaotic => "chaos".into(),
        RegimeKind::Diverged => "div".into(),
    }
}
