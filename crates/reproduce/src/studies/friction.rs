//! Which friction coefficient f matches the paper (it never states one): fig. 1 for each f in
//! [`F_VALUES`], scored against the paper's fig. 1 statements.

use std::fmt::Write as _;

use crate::computed::stated_interval;
use crate::markdown::{conclusions, fmt_x, table};

use super::shared::*;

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
    /// The s step of the grid (None: quick mode's coarse grid).
    pub step: Option<f64>,
    /// Points computed: every row's sweep and the paper's stated points.
    pub points: usize,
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
        .collect::<Vec<FRow>>();
    let points =
        rows.len() * (base.params.len() + statements.iter().filter(|s| s.is_point()).count());
    FStudy {
        rows,
        step: None,
        points,
    }
}

/// The step of fig. 1's s grid in the f study (the figure's own is 0.003).
pub const F_STUDY_STEP: f64 = 0.005;

/// The f study on fig. 1 (`statements`: the paper's about fig. 1), with its figure
/// `study-friction.png` drawn into `fig_dir`.
pub fn run(
    pool: &ThreadPool,
    settings: Settings,
    statements: &[&'static Statement],
    fig_dir: &Path,
) -> Result<(FStudy, PathBuf), ReproduceError> {
    let base = empty_sweep(settings, Grid::Step(F_STUDY_STEP))?;
    let mut f = f_study(pool, &base, statements);
    f.step = (!settings.quick).then_some(F_STUDY_STEP);
    let panels: Vec<(String, &Sweep)> = f
        .rows
        .iter()
        .map(|r| (format!("f = {}", fmt_f(r.f)), &r.sweep))
        .collect();
    let path = fig_dir.join("study-friction.png");
    figures::stack(
        &path,
        "Fig. 1 (X) for each friction coefficient f",
        "s",
        &panels,
    )?;
    Ok((f, path))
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

impl FStudy {
    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let f = self;
        let _ = writeln!(o, "### Which friction coefficient f matches the paper\n");
        let n = f.rows.first().map_or(0, |r| r.sweep.params.len());
        let grid = match self.step {
            Some(step) => format!(
                "s step {} ({} points) instead of the figure's 0.003",
                fmt_x(step),
                n
            ),
            None => format!("the quick grid ({n} points)"),
        };
        let _ = writeln!(
            o,
            "Fig. 1 (alpha = 0.5, every other parameter the figure's) for f in {{{}}}, on {grid}; \
             each f scored against the paper's {} fig. 1 statements as defined above.\n",
            F_VALUES
                .iter()
                .map(|v| fmt_f(*v))
                .collect::<Vec<_>>()
                .join(", "),
            f.rows.first().map_or(0, |r| r.eval.statements.len())
        );
        let rows: Vec<Vec<String>> = f
            .rows
            .iter()
            .map(|r| score_row(fmt_f(r.f), &r.sweep, &r.eval))
            .collect();
        o.push_str(&table(&score_header("f"), &rows));
        o.push('\n');
        let _ = writeln!(o, "Agreeing share of each statement, by f:\n");
        if let Some(first) = f.rows.first() {
            let mut header: Vec<String> = vec!["paper's statement".into()];
            header.extend(f.rows.iter().map(|r| format!("f = {}", fmt_f(r.f))));
            let rows: Vec<Vec<String>> = first
                .eval
                .statements
                .iter()
                .enumerate()
                .map(|(i, stm)| {
                    let mut row = vec![format!(
                        "{}: {}",
                        stm.regime.label(),
                        stated_interval(stm, "s")
                    )];
                    row.extend(f.rows.iter().map(|r| {
                        let c = &r.eval.comparisons[i];
                        if c.points == 0 {
                            "no point".into()
                        } else {
                            format!("{:.2}", c.share())
                        }
                    }));
                    row
                })
                .collect();
            let h: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
            o.push_str(&table(&h, &rows));
            o.push('\n');
        }
        let _ = writeln!(o, "![fig. 1 for each f](figures/study-friction.png)\n");
        conclusions(o, &f.conclusions());
    }
}
