//! The paper's figures as presets (docs/model.md section 6).
//!
//! A preset is a [`JobSpec`] without a `preset` field; a spec that names it takes the preset's
//! fields as defaults and overrides them field by field (see [`JobSpec::validate`]). Every
//! parameter a figure does not state is left out, so it takes docs/model.md section 4's value (and
//! f the project's [`rotorsweep_kernel::DEFAULT_FRICTION`]).
//!
//! Bifurcation diagrams sweep a grid:
//!
//! | preset | sweep | fixed |
//! |---|---|---|
//! | fig1 | s 0.1..4.5 step 0.003 | alpha 0.5 |
//! | fig2 | s 0.1..4.5 step 0.003 | alpha 0.5, steps_per_period 300 |
//! | fig3 | s 0.1..4.5 step 0.003 | alpha 1.0 |
//! | fig12a, fig12b, fig12c | alpha 0.4..1.4 step 0.007 | s 2.4, 3.2, 4.1 |
//! | fig22 | zeta 0.03..0.12 step 0.0005 | s 2.3, alpha 0.5, beta 0.3 |
//! | fig26 | s 0.1..4.5 step 0.02 | zeta 0.06, alpha 0.5, beta 0.3 |
//! | fig27a | beta 0.2..1.2 step 0.01 | s 3.2, alpha 0.5 |
//! | fig27b | beta 0.2..1.2 step 0.01 | s 3.2, alpha 0.8 |
//! | fig27c | beta 0.2..1.2 step 0.01 | s 4.1, alpha 0.5 |
//! | fig27d | beta 0.2..1.2 step 0.01 | s 4.1, alpha 0.8 |
//!
//! (The paper's fig. 27 has the four (s, alpha) panels; the letters are this project's.)
//!
//! Single-point figures (trajectory, Poincare map, spectrum) are one-point specs: an explicit
//! one-value axis over the parameter their figure family varies, with `outputs.lyapunov` on:
//! fig4..fig11 (axis s; alpha 0.5), fig13..fig16 (axis alpha; s 2.4), fig17..fig19 (axis alpha;
//! s 3.2), fig20, fig21 (axis alpha; s 4.1), fig23..fig25 (axis zeta; alpha 0.5, beta 0.3, s
//! given), fig28, fig29 (axis beta; s 3.2, alpha given).

use crate::axis::{Axis, AxisParam};
use crate::sections::{ModelSpec, NumericsSpec, OutputsSpec};
use crate::spec::JobSpec;

/// Every preset name, in figure order: the names of the table `DEFS`, read from it at compile
/// time, so that a preset added to the table is listed without a second edit.
pub const PRESET_NAMES: &[&str] = &names();

const fn names() -> [&'static str; DEFS.len()] {
    let mut out = [""; DEFS.len()];
    let mut i = 0;
    while i < DEFS.len() {
        out[i] = DEFS[i].name;
        i += 1;
    }
    out
}

/// What a preset is: its human title, its sweep, its fixed model parameters, N if not 500.
struct Def {
    name: &'static str,
    title: &'static str,
    axis: AxisDef,
    s: Option<f64>,
    alpha: Option<f64>,
    beta: Option<f64>,
    zeta: Option<f64>,
    steps_per_period: Option<u32>,
}

enum AxisDef {
    Grid(AxisParam, f64, f64, f64),
    One(AxisParam, f64),
}

use AxisDef::{Grid, One};
use AxisParam::{Alpha, Beta, Zeta, S};

const fn d(name: &'static str, title: &'static str, axis: AxisDef) -> Def {
    Def {
        name,
        title,
        axis,
        s: None,
        alpha: None,
        beta: None,
        zeta: None,
        steps_per_period: None,
    }
}

const S_GRID: AxisDef = Grid(S, 0.1, 4.5, 0.003);
const ALPHA_GRID: AxisDef = Grid(Alpha, 0.4, 1.4, 0.007);
const BETA_GRID: AxisDef = Grid(Beta, 0.2, 1.2, 0.01);

/// The table of docs/model.md section 6, in figure order.
const DEFS: &[Def] = &[
    Def {
        alpha: Some(0.5),
        ..d(
            "fig1",
            "Fig. 1: bifurcation diagram over s, alpha = 0.5",
            S_GRID,
        )
    },
    Def {
        alpha: Some(0.5),
        steps_per_period: Some(300),
        ..d(
            "fig2",
            "Fig. 2: bifurcation diagram over s, alpha = 0.5, N = 300",
            S_GRID,
        )
    },
    Def {
        alpha: Some(1.0),
        ..d(
            "fig3",
            "Fig. 3: bifurcation diagram over s, alpha = 1.0",
            S_GRID,
        )
    },
    Def {
        alpha: Some(0.5),
        ..d("fig4", "Fig. 4: s = 0.5, alpha = 0.5", One(S, 0.5))
    },
    Def {
        alpha: Some(0.5),
        ..d("fig5", "Fig. 5: s = 1.3, alpha = 0.5", One(S, 1.3))
    },
    Def {
        alpha: Some(0.5),
        ..d("fig6", "Fig. 6: s = 1.68, alpha = 0.5", One(S, 1.68))
    },
    Def {
        alpha: Some(0.5),
        ..d("fig7", "Fig. 7: s = 2.1, alpha = 0.5", One(S, 2.1))
    },
    Def {
        alpha: Some(0.5),
        ..d("fig8", "Fig. 8: s = 2.45, alpha = 0.5", One(S, 2.45))
    },
    Def {
        alpha: Some(0.5),
        ..d("fig9", "Fig. 9: s = 2.53, alpha = 0.5", One(S, 2.53))
    },
    Def {
        alpha: Some(0.5),
        ..d("fig10", "Fig. 10: s = 2.7, alpha = 0.5", One(S, 2.7))
    },
    Def {
        alpha: Some(0.5),
        ..d("fig11", "Fig. 11: s = 3.05, alpha = 0.5", One(S, 3.05))
    },
    Def {
        s: Some(2.4),
        ..d(
            "fig12a",
            "Fig. 12a: bifurcation diagram over alpha, s = 2.4",
            ALPHA_GRID,
        )
    },
    Def {
        s: Some(3.2),
        ..d(
            "fig12b",
            "Fig. 12b: bifurcation diagram over alpha, s = 3.2",
            ALPHA_GRID,
        )
    },
    Def {
        s: Some(4.1),
        ..d(
            "fig12c",
            "Fig. 12c: bifurcation diagram over alpha, s = 4.1",
            ALPHA_GRID,
        )
    },
    Def {
        s: Some(2.4),
        ..d("fig13", "Fig. 13: s = 2.4, alpha = 0.45", One(Alpha, 0.45))
    },
    Def {
        s: Some(2.4),
        ..d("fig14", "Fig. 14: s = 2.4, alpha = 0.6", One(Alpha, 0.6))
    },
    Def {
        s: Some(2.4),
        ..d("fig15", "Fig. 15: s = 2.4, alpha = 0.76", One(Alpha, 0.76))
    },
    Def {
        s: Some(2.4),
        ..d("fig16", "Fig. 16: s = 2.4, alpha = 1.15", One(Alpha, 1.15))
    },
    Def {
        s: Some(3.2),
        ..d("fig17", "Fig. 17: s = 3.2, alpha = 0.45", One(Alpha, 0.45))
    },
    Def {
        s: Some(3.2),
        ..d("fig18", "Fig. 18: s = 3.2, alpha = 0.8", One(Alpha, 0.8))
    },
    Def {
        s: Some(3.2),
        ..d("fig19", "Fig. 19: s = 3.2, alpha = 1.35", One(Alpha, 1.35))
    },
    Def {
        s: Some(4.1),
        ..d("fig20", "Fig. 20: s = 4.1, alpha = 0.6", One(Alpha, 0.6))
    },
    Def {
        s: Some(4.1),
        ..d("fig21", "Fig. 21: s = 4.1, alpha = 1.3", One(Alpha, 1.3))
    },
    Def {
        s: Some(2.3),
        alpha: Some(0.5),
        beta: Some(0.3),
        ..d(
            "fig22",
            "Fig. 22: bifurcation diagram over zeta, s = 2.3, alpha = 0.5, beta = 0.3",
            Grid(Zeta, 0.03, 0.12, 0.0005),
        )
    },
    Def {
        s: Some(2.3),
        alpha: Some(0.5),
        beta: Some(0.3),
        ..d(
            "fig23",
            "Fig. 23: zeta = 0.04, s = 2.3, alpha = 0.5, beta = 0.3",
            One(Zeta, 0.04),
        )
    },
    Def {
        s: Some(2.3),
        alpha: Some(0.5),
        beta: Some(0.3),
        ..d(
            "fig24",
            "Fig. 24: zeta = 0.09, s = 2.3, alpha = 0.5, beta = 0.3",
            One(Zeta, 0.09),
        )
    },
    Def {
        s: Some(2.8),
        alpha: Some(0.5),
        beta: Some(0.3),
        ..d(
            "fig25",
            "Fig. 25: zeta = 0.04, s = 2.8, alpha = 0.5, beta = 0.3",
            One(Zeta, 0.04),
        )
    },
    Def {
        zeta: Some(0.06),
        alpha: Some(0.5),
        beta: Some(0.3),
        ..d(
            "fig26",
            "Fig. 26: bifurcation diagram over s, zeta = 0.06, alpha = 0.5, beta = 0.3",
            Grid(S, 0.1, 4.5, 0.02),
        )
    },
    Def {
        s: Some(3.2),
        alpha: Some(0.5),
        ..d(
            "fig27a",
            "Fig. 27 (a): bifurcation diagram over beta, s = 3.2, alpha = 0.5",
            BETA_GRID,
        )
    },
    Def {
        s: Some(3.2),
        alpha: Some(0.8),
        ..d(
            "fig27b",
            "Fig. 27 (b): bifurcation diagram over beta, s = 3.2, alpha = 0.8",
            BETA_GRID,
        )
    },
    Def {
        s: Some(4.1),
        alpha: Some(0.5),
        ..d(
            "fig27c",
            "Fig. 27 (c): bifurcation diagram over beta, s = 4.1, alpha = 0.5",
            BETA_GRID,
        )
    },
    Def {
        s: Some(4.1),
        alpha: Some(0.8),
        ..d(
            "fig27d",
            "Fig. 27 (d): bifurcation diagram over beta, s = 4.1, alpha = 0.8",
            BETA_GRID,
        )
    },
    Def {
        s: Some(3.2),
        alpha: Some(0.5),
        ..d(
            "fig28",
            "Fig. 28: beta = 0.8, s = 3.2, alpha = 0.5",
            One(Beta, 0.8),
        )
    },
    Def {
        s: Some(3.2),
        alpha: Some(0.8),
        ..d(
            "fig29",
            "Fig. 29: beta = 0.4, s = 3.2, alpha = 0.8",
            One(Beta, 0.4),
        )
    },
];

fn def(name: &str) -> Option<&'static Def> {
    DEFS.iter().find(|d| d.name == name)
}

/// The preset of that name, unvalidated, or None.
pub fn preset(name: &str) -> Option<JobSpec> {
    let d = def(name)?;
    let single = matches!(d.axis, One(..));
    let axis = match d.axis {
        Grid(p, start, stop, step) => Axis::grid(p, start, stop, step),
        One(p, v) => Axis::list(p, vec![v]),
    };
    Some(JobSpec {
        name: Some(d.title.to_owned()),
        preset: None,
        model: ModelSpec {
            s: d.s,
            alpha: d.alpha,
            beta: d.beta,
            zeta: d.zeta,
            ..ModelSpec::default()
        },
        numerics: NumericsSpec {
            steps_per_period: d.steps_per_period,
            ..NumericsSpec::default()
        },
        outputs: OutputsSpec {
            lyapunov: single.then_some(true),
        },
        sweep: vec![axis],
        priority: 0,
        refine: None,
        basins: None,
    })
}

/// The human title of a preset ("Fig. 1: bifurcation diagram over s, alpha = 0.5"), or None.
pub fn preset_description(name: &str) -> Option<&'static str> {
    def(name).map(|d| d.title)
}

/// True for the presets of single-point figures (trajectory, Poincare map, spectrum), false for
/// bifurcation diagrams and unknown names.
pub fn is_single_point(name: &str) -> bool {
    def(name).is_some_and(|d| matches!(d.axis, One(..)))
}
