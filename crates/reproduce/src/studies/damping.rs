//! The damping scale of eq. 12: fig. 1 with the paper's scale 2 zeta / s against the
//! dimensional one.

use std::fmt::Write as _;

use crate::markdown::{conclusions, table};

use super::shared::*;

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
    /// Points computed: the dimensional sweep (the paper's is fig. 1 itself).
    pub points: usize,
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
    let dimensional_points = dimensional.params.len();
    let dimensional_eval = evaluate(pool, &dimensional, statements);
    let distance = diagram_distance(&paper.results, &dimensional.results);
    DampingStudy {
        paper: paper.clone(),
        paper_eval: paper_eval.clone(),
        dimensional,
        dimensional_eval,
        distance,
        ratio,
        points: dimensional_points,
    }
}

/// The damping study on the computed fig. 1 (`fig1`, `fig1_eval`; `statements`: the paper's
/// about it), with its figure `study-damping.png` drawn into `fig_dir`.
pub fn run(
    pool: &ThreadPool,
    fig1: &Sweep,
    fig1_eval: &Evaluation,
    statements: &[&'static Statement],
    fig_dir: &Path,
) -> Result<(DampingStudy, PathBuf), ReproduceError> {
    let damping = damping_study(pool, fig1, fig1_eval, statements);
    let path = fig_dir.join("study-damping.png");
    figures::stack(
        &path,
        "Fig. 1 (X): damping scale of eq. 12",
        "s",
        &[
            ("paper scale 2 zeta / s".to_owned(), &damping.paper),
            (
                "dimensional scale 2 zeta s^(alpha-2) omega_n^(alpha-1)".to_owned(),
                &damping.dimensional,
            ),
        ],
    )?;
    Ok((damping, path))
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

impl DampingStudy {
    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let d = self;
        let _ = writeln!(o, "### The damping scale of eq. 12\n");
        let _ = writeln!(
            o,
            "Fig. 1 at its own resolution ({} points) with the paper's scale (the figure above) and \
             with the dimensional scale (omega_n = {:.4} 1/s from the physical set).\n",
            d.paper.params.len(),
            rotorsweep_kernel::Physical::PAPER.omega_n()
        );
        let rows = vec![
            score_row("paper (2 zeta / s)".into(), &d.paper, &d.paper_eval),
            score_row(
                "dimensional (2 zeta s^(alpha-2) omega_n^(alpha-1))".into(),
                &d.dimensional,
                &d.dimensional_eval,
            ),
        ];
        o.push_str(&table(&score_header("damping scale"), &rows));
        o.push('\n');
        let _ = writeln!(o, "![fig. 1 by damping scale](figures/study-damping.png)\n");
        conclusions(o, &d.conclusions());
    }
}
