//! The readings study: the figures recomputed under the alternate reading, and its totals.

use crate::computed::{SingleFigure, SweepFigure};
use crate::paper::Stated;

use super::super::shared::*;
use super::implied::*;
use super::reading::*;

/// One diagram under both readings.
#[derive(Clone, Debug)]
pub struct DiagramReading {
    /// The preset.
    pub preset: &'static str,
    /// The main report's sweep (section 4's reading).
    pub default: Sweep,
    /// Its evaluation, as the main report computed it.
    pub default_eval: Evaluation,
    /// The same grid under the alternate reading.
    pub alternate: Sweep,
    /// Against the same statements.
    pub alternate_eval: Evaluation,
    /// Point by point between the two readings.
    pub distance: DiagramDistance,
}

/// One single-point figure under both readings.
#[derive(Clone, Debug)]
pub struct SingleReading {
    /// The preset.
    pub preset: &'static str,
    /// The regime the paper states there.
    pub stated: Option<Stated>,
    /// The main report's result (section 4's reading).
    pub default: PointResult,
    /// The point under the alternate reading.
    pub params: PointParams,
    /// Its result.
    pub alternate: PointResult,
}

/// What the study found.
#[derive(Clone, Debug)]
pub struct ReadingsStudy {
    /// The alternate reading (zeta and beta of figs. 22-26).
    pub reading: Reading,
    /// Section 4's reading, the main report's.
    pub default: Reading,
    /// The diagrams of [`READING_DIAGRAMS`] that were computed, in that order.
    pub diagrams: Vec<DiagramReading>,
    /// The single-point figures of [`READING_SINGLES`] that were computed, in that order.
    pub singles: Vec<SingleReading>,
    /// The implied intervals of [`IMPLIED`], scored against fig. 1 (empty without fig. 1).
    pub intervals: Vec<IntervalReadings>,
    /// Points computed: the alternate diagrams, their stated points, the single points.
    pub points: usize,
}

/// Recomputes `sweeps` and `singles` (the main report's, those this study re-reads) under
/// `reading`, scores them against the paper's statements as the main report does, and scores
/// the implied intervals against fig. 1 under both readings.
pub fn readings_study(
    pool: &ThreadPool,
    sweeps: &[SweepFigure],
    singles: &[SingleFigure],
    reading: Reading,
) -> Result<ReadingsStudy, ReproduceError> {
    let mut points = 0;
    let mut diagrams = Vec::new();
    for name in READING_DIAGRAMS {
        let Some(fig) = sweeps.iter().find(|s| s.figure.preset == *name) else {
            continue;
        };
        let base = &fig.sweep;
        let own = base.param;
        let alternate = compute_sweep(pool, own, varied(base, |p| reading.apply(p, own)));
        let alternate_eval = evaluate(pool, &alternate, &fig.eval.statements);
        points += alternate.params.len() + alternate_eval.at_points.iter().flatten().count();
        diagrams.push(DiagramReading {
            preset: fig.figure.preset,
            distance: diagram_distance(&base.results, &alternate.results),
            default: base.clone(),
            default_eval: fig.eval.clone(),
            alternate,
            alternate_eval,
        });
    }

    let chosen: Vec<&SingleFigure> = READING_SINGLES
        .iter()
        .filter_map(|name| singles.iter().find(|s| s.figure.preset == *name))
        .collect();
    let mut params = Vec::with_capacity(chosen.len());
    for s in &chosen {
        let mut p = s.params;
        reading.apply(&mut p, own_axis(s.figure.preset)?);
        params.push(p);
    }
    let results = compute(pool, &params);
    points += results.len();
    let singles = chosen
        .iter()
        .zip(params)
        .zip(results)
        .map(|((s, params), alternate)| SingleReading {
            preset: s.figure.preset,
            stated: s.statement.map(|p| p.regime),
            default: s.result.clone(),
            params,
            alternate,
        })
        .collect();

    let intervals = match (
        sweeps.iter().find(|s| s.figure.preset == "fig1"),
        diagrams.iter().find(|d| d.preset == "fig1"),
    ) {
        (Some(fig1), Some(alt)) => IMPLIED
            .iter()
            .map(|iv| interval_readings(iv, fig1, &alt.alternate))
            .collect(),
        _ => Vec::new(),
    };

    Ok(ReadingsStudy {
        reading,
        default: Reading::section_4(),
        diagrams,
        singles,
        intervals,
        points,
    })
}

/// The study with its figure `study-readings.png` (fig. 1 under the alternate reading) drawn
/// into `fig_dir`; `sweeps` and `singles` are the main report's computed figures.
pub fn run(
    pool: &ThreadPool,
    sweeps: &[SweepFigure],
    singles: &[SingleFigure],
    fig_dir: &Path,
) -> Result<(ReadingsStudy, PathBuf), ReproduceError> {
    let study = readings_study(pool, sweeps, singles, Reading::figs_22_to_26()?)?;
    let path = fig_dir.join("study-readings.png");
    let fig1 = study
        .diagrams
        .iter()
        .find(|d| d.preset == "fig1")
        .ok_or_else(|| ReproduceError::UnknownFigure("fig1".into()))?;
    figures::bifurcation(
        &path,
        &format!(
            "Fig. 1 (rotorsweep) with {} (the values of figs. 22-26)",
            study.reading.label()
        ),
        fig1.alternate.param.name(),
        &fig1.alternate,
    )?;
    Ok((study, path))
}

/// Agreeing points over all statements of an evaluation: (agreeing, considered).
pub(super) fn agreeing_points(e: &Evaluation) -> (usize, usize) {
    e.comparisons
        .iter()
        .fold((0, 0), |(a, p), c| (a + c.agreeing, p + c.points))
}

/// Totals over the scored diagrams and the stated single points of one reading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Totals {
    /// Statements scored over the diagrams.
    pub statements: usize,
    /// Of those, agreeing on a majority of their points.
    pub majority: usize,
    /// Points agreeing over every statement.
    pub agreeing_points: usize,
    /// Points considered over every statement.
    pub points: usize,
    /// Single-point figures with a stated regime.
    pub singles: usize,
    /// Of those, where our regime is the paper's.
    pub singles_same: usize,
}

impl Totals {
    /// Statements and single points the reading agrees with, together.
    pub fn agreeing(&self) -> usize {
        self.majority + self.singles_same
    }

    /// Statements and single points scored, together.
    pub fn scored(&self) -> usize {
        self.statements + self.singles
    }
}

impl ReadingsStudy {
    /// The totals of section 4's reading (`false`) or the alternate one (`true`).
    pub fn totals(&self, alternate: bool) -> Totals {
        let mut t = Totals::default();
        for d in &self.diagrams {
            let e = if alternate {
                &d.alternate_eval
            } else {
                &d.default_eval
            };
            t.statements += e.score.statements;
            t.majority += e.score.majority;
            let (a, p) = agreeing_points(e);
            t.agreeing_points += a;
            t.points += p;
        }
        for s in &self.singles {
            if let Some(st) = s.stated {
                t.singles += 1;
                let r = if alternate { &s.alternate } else { &s.default };
                if st.agrees(r.regime.kind) {
                    t.singles_same += 1;
                }
            }
        }
        t
    }
}
