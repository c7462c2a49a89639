//! The time step: fig. 1 (N = 500) against fig. 2 (N = 300), point by point.

use std::fmt::Write as _;

use crate::markdown::{conclusions, table};

use super::shared::*;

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
    /// Points computed of its own: none counted (fig. 1 and fig. 2 are the figures'; its
    /// evaluation of fig. 2 at the paper's stated points is not counted, as before the split).
    pub points: usize,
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
        points: 0,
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

impl TimeStepStudy {
    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let t = self;
        let _ = writeln!(o, "### The time step: fig. 1 against fig. 2\n");
        let _ = writeln!(
            o,
            "The paper draws fig. 1 at h = 2 pi/{} and fig. 2 at h = 2 pi/{} and prefers the \
             smaller step. Both are computed above on the same s grid; here they are compared point \
             by point, and fig. 2 is scored against the paper's fig. 1 statements.\n",
            t.steps.0, t.steps.1
        );
        let rows = vec![
            vec![
                format!("fig. 1, N = {}", t.steps.0),
                format!("{:.3}", t.fig1.score.mean_share),
                format!("{} of {}", t.fig1.score.majority, t.fig1.score.statements),
                t.diverged.0.to_string(),
            ],
            vec![
                format!("fig. 2, N = {}", t.steps.1),
                format!("{:.3}", t.fig2.score.mean_share),
                format!("{} of {}", t.fig2.score.majority, t.fig2.score.statements),
                t.diverged.1.to_string(),
            ],
        ];
        o.push_str(&table(
            &[
                "diagram",
                "score vs fig. 1 statements",
                "statements agreeing",
                "diverged",
            ],
            &rows,
        ));
        o.push('\n');
        conclusions(o, &t.conclusions());
    }
}
