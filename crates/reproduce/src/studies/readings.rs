//! The paper's other possible readings: zeta = 0.06 and beta = 0.3 (the values of figs. 22-26)
//! as the defaults of figs. 1-21 and 27-29, and the intervals the paper implies without bounding
//! them (the chaotic stretch ending at s = 3.79, the second chaotic region after s = 2.53, the
//! quasi-periodic zone around s = 2.7).
//!
//! Section 4 of the paper gives the physical set from which zeta = 0.134 and beta = 0.5 follow,
//! but figs. 22-26 are drawn at zeta = 0.06 (or swept zeta) and beta = 0.3, and a reader may
//! wonder whether those were the values behind the other figures too. This study recomputes the
//! figures under that reading and scores them exactly as the main report scores the default one
//! ([`evaluate`] against the same statements), so that the two scores stand side by side.
//!
//! The implied intervals are scored against fig. 1's sweep as the main report computed it: every
//! candidate start and end the text allows (the neighbouring stated values, the midpoints
//! between them, and where our own sweep enters or leaves the stated regime inside the allowed
//! bracket), each pair compared with our points like an interval statement.

use std::fmt::Write as _;

use rotorsweep_spec::AxisParam;

use crate::markdown::{conclusions, fmt_lle, fmt_x, table};
use crate::paper::{Stated, Statement};
use crate::regimes::{Block, Comparison};
use crate::report::{figure_label, stated_interval, SingleFigure, SweepFigure};
use crate::run::preset_spec;

use super::*;

/// The diagrams this study recomputes under the alternate reading: every diagram of figs. 1-21
/// and 27-29 (fig. 2 is fig. 1 at N = 300; figs. 22 and 26 already use zeta = 0.06 and beta =
/// 0.3, or sweep zeta, so they are not re-read).
pub const READING_DIAGRAMS: &[&str] = &[
    "fig1", "fig2", "fig3", "fig12a", "fig12b", "fig12c", "fig27a", "fig27b", "fig27c", "fig27d",
];

/// The single-point figures this study recomputes under the alternate reading (figs. 23-25 set
/// zeta and beta themselves).
pub const READING_SINGLES: &[&str] = &[
    "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig13", "fig14", "fig15",
    "fig16", "fig17", "fig18", "fig19", "fig20", "fig21", "fig28", "fig29",
];

/// One reading of the parameters the paper's figures leave to section 4: the damping ratio
/// zeta, and the eccentricity ratio beta where a figure does not set beta itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// Damping ratio zeta.
    pub zeta: f64,
    /// Eccentricity ratio beta (kept at the figure's own value when beta is its axis).
    pub beta: f64,
}

impl Reading {
    /// Section 4's reading, the one every figure of the main report uses: zeta and beta derived
    /// in full precision from the paper's physical set.
    pub fn section_4() -> Reading {
        Reading {
            zeta: Physical::PAPER.zeta(),
            beta: Physical::PAPER.beta(),
        }
    }

    /// The values of figs. 22-26 (zeta = 0.06, beta = 0.3), read from fig. 26's preset, the one
    /// figure that fixes both.
    pub fn figs_22_to_26() -> Result<Reading, ReproduceError> {
        let spec = preset_spec("fig26")?;
        if spec.point_count() == 0 {
            return Err(ReproduceError::NotASweep("fig26".into()));
        }
        let m = spec.point(0).model;
        Ok(Reading {
            zeta: m.zeta,
            beta: m.beta,
        })
    }

    /// Puts this reading on a point of a figure whose own axis is `own`: zeta always, beta
    /// unless the figure sets beta itself (fig. 27 sweeps it, figs. 28 and 29 fix it).
    pub fn apply(&self, p: &mut PointParams, own: AxisParam) {
        AxisParam::Zeta.apply(&mut p.model, self.zeta);
        if own != AxisParam::Beta {
            AxisParam::Beta.apply(&mut p.model, self.beta);
        }
    }

    /// "zeta = 0.06, beta = 0.3".
    pub fn label(&self) -> String {
        format!("zeta = {}, beta = {}", fmt_x(self.zeta), fmt_x(self.beta))
    }
}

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

/// One end of an implied interval that the text supports, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct End {
    /// The value of s.
    pub value: f64,
    /// Where it comes from, in the report's words.
    pub why: &'static str,
}

/// An interval the paper implies without giving both ends.
#[derive(Clone, Copy, Debug)]
pub struct ImpliedInterval {
    /// What the paper implies, in the report's words.
    pub label: &'static str,
    /// The regime it names.
    pub regime: Stated,
    /// The paper's words.
    pub quote: &'static str,
    /// The starts the text supports.
    pub lo: &'static [End],
    /// The ends the text supports.
    pub hi: &'static [End],
    /// The range in which the text allows the start; our sweep's entries into the regime
    /// inside it are candidate starts too.
    pub lo_bracket: (f64, f64),
    /// The range in which the text allows the end; our sweep's exits from the regime inside it
    /// are candidate ends too.
    pub hi_bracket: (f64, f64),
}

/// Midway between fig. 9 (s = 2.53) and fig. 10 (s = 2.7).
const MID_9_10: f64 = (2.53 + 2.7) / 2.0;
/// Midway between fig. 10 (s = 2.7) and fig. 11 (s = 3.05).
const MID_10_11: f64 = (2.7 + 3.05) / 2.0;

/// The three intervals of section 4.1 the paper implies without bounding them. Every stated
/// value here is one of fig. 1's statements in `paper` (a test checks it).
pub const IMPLIED: &[ImpliedInterval] = &[
    ImpliedInterval {
        label: "the chaotic stretch ending at s = 3.79",
        regime: Stated::Chaotic,
        quote: "After undergoing quasi-periodic zone, ... the system becomes unstable and suddenly enters into the chaotic motion ... Chaotic motion at s = 3.05 ... As s further increased, the system vibration response suddenly leaves the chaotic motion and comes into the periodic motion. The periodic two motion exists in the region of 3.79 < s < 4.5",
        lo: &[
            End { value: 2.7, why: "fig. 10 (the last value stated quasi-periodic)" },
            End { value: MID_10_11, why: "midway between fig. 10 and fig. 11" },
            End { value: 3.05, why: "fig. 11 (the first value stated chaotic)" },
        ],
        hi: &[End { value: 3.79, why: "where the stated period-2 region begins" }],
        lo_bracket: (2.7, 3.05),
        hi_bracket: (3.79, 3.79),
    },
    ImpliedInterval {
        label: "the second chaotic region after s = 2.53",
        regime: Stated::Chaotic,
        quote: "the system motion comes into the second chaotic region through a route of period doubling bifurcation and leaves chaos through a route of sudden transition from the chaotic to the periodic motion ... The periodic four motion at s = 2.53",
        lo: &[End { value: 2.53, why: "fig. 9 (period-4, the last period doubling shown)" }],
        hi: &[
            End { value: MID_9_10, why: "midway between fig. 9 and fig. 10" },
            End { value: 2.7, why: "fig. 10 (stated quasi-periodic)" },
            End {
                value: 3.79,
                why: "3.79, if the region is the one left by the sudden transition to period-2 at s = 3.79",
            },
        ],
        lo_bracket: (2.53, 2.7),
        hi_bracket: (2.53, 2.7),
    },
    ImpliedInterval {
        label: "the quasi-periodic zone around s = 2.7",
        regime: Stated::QuasiPeriodic,
        quote: "As the speed increases, the rotor response becomes quasi-periodic, with a closed circle in the Poincare map in Fig. 10. After undergoing quasi-periodic zone, the half frequency motion gradually dominates the rotor response",
        lo: &[
            End { value: 2.53, why: "fig. 9 (period-4)" },
            End { value: MID_9_10, why: "midway between fig. 9 and fig. 10" },
            End { value: 2.7, why: "fig. 10 itself" },
        ],
        hi: &[
            End { value: 2.7, why: "fig. 10 itself" },
            End { value: MID_10_11, why: "midway between fig. 10 and fig. 11" },
            End { value: 3.05, why: "fig. 11 (stated chaotic)" },
        ],
        lo_bracket: (2.53, 2.7),
        hi_bracket: (2.7, 3.05),
    },
];

/// One reading of an implied interval, scored against fig. 1.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// Start of the interval (s).
    pub lo: f64,
    /// End of the interval (s).
    pub hi: f64,
    /// Where the start comes from.
    pub lo_from: String,
    /// Where the end comes from.
    pub hi_from: String,
    /// Fig. 1's points inside it (section 4's reading).
    pub default: Comparison,
    /// The same under the alternate reading.
    pub alternate: Comparison,
    /// Fig. 1's score (section 4's reading) with this interval added to its statements.
    pub fig1_score: Score,
}

/// Every reading of one implied interval.
#[derive(Clone, Debug)]
pub struct IntervalReadings {
    /// The interval.
    pub interval: &'static ImpliedInterval,
    /// One per pair of a candidate start and a later candidate end.
    pub candidates: Vec<Candidate>,
    /// Not a reading of the text but our answer beside them: fig. 1's block of the stated
    /// regime that overlaps the widest reading most, or lies nearest it, scored the same way;
    /// None when fig. 1 has no such block.
    pub our_block: Option<Candidate>,
    /// Fig. 1's score without any reading of this interval (the main report's).
    pub fig1_base: Score,
}

impl IntervalReadings {
    /// The candidate with the largest agreeing share under section 4's reading (on a tie, the
    /// one with more points inside it, then the first).
    pub fn best(&self) -> Option<&Candidate> {
        best_by(&self.candidates, |c| &c.default)
    }

    /// The same under the alternate reading.
    pub fn best_alternate(&self) -> Option<&Candidate> {
        best_by(&self.candidates, |c| &c.alternate)
    }
}

fn best_by(cands: &[Candidate], pick: impl Fn(&Candidate) -> &Comparison) -> Option<&Candidate> {
    cands
        .iter()
        .filter(|c| pick(c).points > 0)
        .fold(None, |best: Option<&Candidate>, c| match best {
            Some(b) if (pick(b).share(), pick(b).points) >= (pick(c).share(), pick(c).points) => {
                Some(b)
            }
            _ => Some(c),
        })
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

/// The parameter that preset `preset` itself varies (its axis).
fn own_axis(preset: &str) -> Result<AxisParam, ReproduceError> {
    preset_spec(preset)?
        .sweep
        .first()
        .map(|a| a.param)
        .ok_or_else(|| ReproduceError::NotASweep(preset.to_owned()))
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

/// The statement an implied interval makes under one reading of its ends.
fn as_statement(iv: &'static ImpliedInterval, lo: f64, hi: f64) -> Statement {
    Statement {
        figure: "fig1",
        section: "4.1",
        lo,
        hi,
        regime: iv.regime,
        implied: true,
        when: None,
        quote: iv.quote,
    }
}

/// The candidate ends of one side: the text's, then our sweep's inside the bracket (a block of
/// the stated regime starting there for a start, ending there for an end), without repeats.
fn candidate_ends(
    text: &[End],
    bracket: (f64, f64),
    ours: impl Iterator<Item = f64>,
    what: &str,
) -> Vec<(f64, String)> {
    let mut out: Vec<(f64, String)> = text.iter().map(|e| (e.value, e.why.to_owned())).collect();
    for x in ours {
        let inside = x >= bracket.0 - 1e-9 && x <= bracket.1 + 1e-9;
        if inside && !out.iter().any(|(v, _)| (v - x).abs() < 1e-9) {
            out.push((x, format!("our fig. 1: {what} at s = {}", fmt_x(x))));
        }
    }
    out
}

/// Every reading of `iv` against fig. 1 (`fig1`: the main report's; `alternate`: fig. 1 under
/// the alternate reading, on the same grid).
fn interval_readings(
    iv: &'static ImpliedInterval,
    fig1: &SweepFigure,
    alternate: &Sweep,
) -> IntervalReadings {
    let sweep = &fig1.sweep;
    let kinds = sweep.kinds();
    let alt_kinds = alternate.kinds();
    let target = iv.regime.as_kind();
    let ours: Vec<&Block> = fig1
        .blocks
        .iter()
        .filter(|b| b.kind == Some(target))
        .collect();
    let los = candidate_ends(
        iv.lo,
        iv.lo_bracket,
        ours.iter().map(|b| sweep.xs[b.first]),
        &format!("{} begins", target.label()),
    );
    let his = candidate_ends(
        iv.hi,
        iv.hi_bracket,
        ours.iter().map(|b| sweep.xs[b.last]),
        &format!("{} ends", target.label()),
    );
    let candidate = |lo: f64, hi: f64, lo_from: String, hi_from: String| {
        let st = as_statement(iv, lo, hi);
        let default = compare_interval(&st, &sweep.xs, &kinds);
        let alternate = compare_interval(&st, &alternate.xs, &alt_kinds);
        let mut with = fig1.eval.comparisons.clone();
        with.push(default.clone());
        Candidate {
            lo,
            hi,
            lo_from,
            hi_from,
            fig1_score: score(&with),
            default,
            alternate,
        }
    };
    let mut candidates = Vec::new();
    for (lo, lo_from) in &los {
        for (hi, hi_from) in &his {
            if lo < hi {
                candidates.push(candidate(*lo, *hi, lo_from.clone(), hi_from.clone()));
            }
        }
    }
    // Our own block of the regime: the one that overlaps the widest reading most, else the
    // nearest to it.
    let wlo = iv
        .lo
        .iter()
        .map(|e| e.value)
        .fold(iv.lo_bracket.0, f64::min);
    let whi = iv
        .hi
        .iter()
        .map(|e| e.value)
        .fold(iv.hi_bracket.1, f64::max);
    let overlap = |b: &Block| {
        let (a, z) = (sweep.xs[b.first], sweep.xs[b.last]);
        z.min(whi) - a.max(wlo)
    };
    let our = ours
        .iter()
        .copied()
        .max_by(|a, b| overlap(a).total_cmp(&overlap(b)));
    let our_block = our.map(|b| {
        let from = format!("our fig. 1's {} block ({} points)", target.label(), b.len());
        candidate(sweep.xs[b.first], sweep.xs[b.last], from.clone(), from)
    });
    IntervalReadings {
        interval: iv,
        candidates,
        our_block,
        fig1_base: fig1.eval.score,
    }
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
fn agreeing_points(e: &Evaluation) -> (usize, usize) {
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

    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let mut out = Vec::new();
        let (d, a) = (self.totals(false), self.totals(true));
        let (dl, al) = (
            format!("section 4's reading ({})", self.default.label()),
            format!("the reading {}", self.reading.label()),
        );
        let share = |t: &Totals| {
            if t.points == 0 {
                0.0
            } else {
                t.agreeing_points as f64 / t.points as f64
            }
        };
        let verdict = match d.agreeing().cmp(&a.agreeing()) {
            std::cmp::Ordering::Greater => format!("the paper's statements favour {dl}"),
            std::cmp::Ordering::Less => format!("the paper's statements favour {al}"),
            std::cmp::Ordering::Equal => match share(&d).total_cmp(&share(&a)) {
                std::cmp::Ordering::Greater => format!(
                    "the two agree with as many statements, and {dl} with more of their points"
                ),
                std::cmp::Ordering::Less => format!(
                    "the two agree with as many statements, and {al} with more of their points"
                ),
                std::cmp::Ordering::Equal => {
                    "the paper's statements favour neither reading".to_owned()
                }
            },
        };
        out.push(format!(
            "Over the {} statements about these {} diagrams and the {} stated single-point figures, {dl} agrees with {} (statements: {}, single-point figures: {}; points: {} of {}, {:.1}%) and {al} with {} (statements: {}, single-point figures: {}; points: {} of {}, {:.1}%): {verdict}.",
            d.statements,
            self.diagrams.len(),
            d.singles,
            d.agreeing(),
            d.majority,
            d.singles_same,
            d.agreeing_points,
            d.points,
            100.0 * share(&d),
            a.agreeing(),
            a.majority,
            a.singles_same,
            a.agreeing_points,
            a.points,
            100.0 * share(&a),
        ));
        let best = d.agreeing().max(a.agreeing());
        let scored = d.scored().max(a.scored());
        if 2 * best <= scored {
            out.push(format!(
                "Neither reading brings our figures near the paper: the better agrees with {best} of {scored} statements and single points."
            ));
        }
        let changed: Vec<String> = self
            .diagrams
            .iter()
            .map(|r| {
                format!(
                    "{} {} of {}",
                    figure_label(r.preset),
                    r.distance.points - r.distance.same_regime,
                    r.distance.points
                )
            })
            .collect();
        if !changed.is_empty() {
            out.push(format!(
                "Points whose regime changes between the readings: {}.",
                changed.join(", ")
            ));
        }
        for r in &self.intervals {
            out.push(r.conclusion(&self.reading));
        }
        out
    }
}

impl IntervalReadings {
    /// What the readings of this interval change, from the numbers.
    pub fn conclusion(&self, reading: &Reading) -> String {
        let iv = self.interval;
        let regime = iv.regime.label();
        let n = self.candidates.len();
        let Some(best) = self.best() else {
            return format!(
                "For {}, none of the {n} readings holds a point of our fig. 1 grid.",
                iv.label
            );
        };
        let majority = self
            .candidates
            .iter()
            .filter(|c| c.default.majority())
            .count();
        let base = self.fig1_base.mean_share;
        let mut s = format!(
            "For {} ({n} readings), the best for the paper is s = {} .. {}: {} of its {} points of our fig. 1 ({:.0}%) are {regime}, and with it fig. 1's score would be {:.3} (from {base:.3}); ",
            iv.label,
            fmt_x(best.lo),
            fmt_x(best.hi),
            best.default.agreeing,
            best.default.points,
            100.0 * best.default.share(),
            best.fig1_score.mean_share,
        );
        if majority == 0 {
            let _ = write!(s, "no reading has a majority of its points {regime}");
        } else {
            let _ = write!(
                s,
                "{majority} of the {n} readings have a majority of their points {regime}"
            );
        }
        if let Some(alt) = self.best_alternate() {
            let _ = write!(
                s,
                "; under {} the best is s = {} .. {} with {} of {} ({:.0}%)",
                reading.label(),
                fmt_x(alt.lo),
                fmt_x(alt.hi),
                alt.alternate.agreeing,
                alt.alternate.points,
                100.0 * alt.alternate.share()
            );
        }
        match &self.our_block {
            Some(c) => {
                let (lo_ok, lo_text) = allowed(c.lo, iv.lo_bracket, iv.lo);
                let (hi_ok, hi_text) = allowed(c.hi, iv.hi_bracket, iv.hi);
                let _ = write!(
                    s,
                    ". Our own {regime} block nearest it is s = {} .. {} ({} points of our grid): its start is {} the range the text allows ({lo_text}), its end {} ({hi_text}).",
                    fmt_x(c.lo),
                    fmt_x(c.hi),
                    c.default.points,
                    if lo_ok { "inside" } else { "outside" },
                    if hi_ok { "inside" } else { "outside" },
                );
            }
            None => {
                let _ = write!(
                    s,
                    ". Our fig. 1 has no {regime} run long enough to stand as its own block."
                );
            }
        }
        s
    }
}

/// Whether `x` is an end the text allows (inside `bracket`, or one of the stated `ends`), and
/// those allowed ends in words: "2.53 .. 2.7 or 3.79".
fn allowed(x: f64, bracket: (f64, f64), ends: &[End]) -> (bool, String) {
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let in_bracket = |v: f64| v >= bracket.0 - 1e-9 && v <= bracket.1 + 1e-9;
    let mut text = if near(bracket.0, bracket.1) {
        fmt_x(bracket.0)
    } else {
        format!("{} .. {}", fmt_x(bracket.0), fmt_x(bracket.1))
    };
    for e in ends.iter().filter(|e| !in_bracket(e.value)) {
        let _ = write!(text, " or {}", fmt_x(e.value));
    }
    let ok = in_bracket(x) || ends.iter().any(|e| near(e.value, x));
    (ok, text)
}

fn share_cell(c: &Comparison) -> String {
    if c.points == 0 {
        "no point".into()
    } else {
        format!("{} of {} ({:.0}%)", c.agreeing, c.points, 100.0 * c.share())
    }
}

fn eval_cells(e: &Evaluation) -> [String; 3] {
    if e.score.statements == 0 {
        return [
            "not scored".into(),
            "not scored".into(),
            "not scored".into(),
        ];
    }
    let (a, p) = agreeing_points(e);
    [
        format!("{} of {}", e.score.majority, e.score.statements),
        format!("{a} of {p}"),
        format!("{:.3}", e.score.mean_share),
    ]
}

impl ReadingsStudy {
    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let alt = self.reading.label();
        let _ = writeln!(o, "### The paper's other possible readings\n");
        let _ = writeln!(
            o,
            "**zeta and beta.** Section 4's physical set gives {}; figs. 22-26 use {alt}. Here \
             every diagram and single-point figure that leaves them to section 4 is recomputed \
             with {alt} on the main report's grid (fig. 27 sweeps beta and figs. 28-29 fix it: \
             they keep their beta and take zeta only), and scored against the same statements as \
             above.\n",
            self.default.label()
        );
        let rows: Vec<Vec<String>> = self
            .diagrams
            .iter()
            .map(|d| {
                let mut row = vec![
                    format!("[{}](#{})", figure_label(d.preset), d.preset),
                    d.default.params.len().to_string(),
                ];
                row.extend(eval_cells(&d.default_eval));
                row.extend(eval_cells(&d.alternate_eval));
                row.push(format!(
                    "{}, {}",
                    d.default.diverged(),
                    d.alternate.diverged()
                ));
                row.push(format!(
                    "{} of {}",
                    d.distance.same_regime, d.distance.points
                ));
                row.push(describe_counts(&d.alternate.kinds(), 3));
                row
            })
            .collect();
        let h_default_st = "section 4: statements agreeing";
        let h_alt_st = format!("{alt}: statements agreeing");
        let h_alt_pts = format!("{alt}: points agreeing");
        let h_alt_score = format!("{alt}: score");
        let h_alt_regimes = format!("our regimes, {alt}");
        o.push_str(&table(
            &[
                "figure",
                "points",
                h_default_st,
                "section 4: points agreeing",
                "section 4: score",
                &h_alt_st,
                &h_alt_pts,
                &h_alt_score,
                "diverged (section 4, alternate)",
                "same regime in both readings",
                &h_alt_regimes,
            ],
            &rows,
        ));
        o.push('\n');

        let _ = writeln!(o, "Each statement under both readings:\n");
        let mut rows: Vec<Vec<String>> = Vec::new();
        for d in &self.diagrams {
            let p = d.default.param.name();
            for ((st, a), b) in d
                .default_eval
                .statements
                .iter()
                .zip(&d.default_eval.comparisons)
                .zip(&d.alternate_eval.comparisons)
            {
                rows.push(vec![
                    figure_label(d.preset),
                    st.regime.label(),
                    stated_interval(st, p),
                    share_cell(a),
                    share_cell(b),
                    b.describe(),
                ]);
            }
        }
        o.push_str(&table(
            &[
                "figure",
                "paper's regime",
                "interval",
                "agreeing, section 4",
                &format!("agreeing, {alt}"),
                &format!("our regimes there, {alt}"),
            ],
            &rows,
        ));
        o.push('\n');

        let rows: Vec<Vec<String>> = self
            .singles
            .iter()
            .map(|s| {
                vec![
                    format!("[{}](#{})", figure_label(s.preset), s.preset),
                    crate::report::point_params(&s.params),
                    s.stated.map_or("not stated".into(), |r| r.label()),
                    s.default.regime.kind.label(),
                    s.alternate.regime.kind.label(),
                    fmt_lle(s.alternate.lle),
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "figure",
                &format!("point, {alt}"),
                "paper's regime",
                "ours, section 4",
                &format!("ours, {alt}"),
                &format!("our LLE, {alt}"),
            ],
            &rows,
        ));
        o.push('\n');
        let _ = writeln!(o, "![fig. 1 with {alt}](figures/study-readings.png)\n");

        let _ = writeln!(o, "**The intervals the paper implies.** Each reading pairs a start and a later end that the text allows: the stated values around the interval, the midpoints between them, and where our fig. 1 (the main report's, and so on its grid) enters or leaves the stated regime inside the allowed bracket; the last row is not a reading of the text but our own block of the regime nearest the interval, for comparison. Each is compared with our fig. 1 points inside it (ends included), and the last column is fig. 1's score (section 4's reading) with the reading added to its statements.\n");
        for r in &self.intervals {
            let iv = r.interval;
            let _ = writeln!(
                o,
                "*{}* ({}; sec. 4.1: \"{}\"):\n",
                iv.label,
                iv.regime.label(),
                iv.quote
            );
            let rows: Vec<Vec<String>> = r
                .candidates
                .iter()
                .chain(&r.our_block)
                .map(|c| {
                    vec![
                        format!("{} .. {}", fmt_x(c.lo), fmt_x(c.hi)),
                        if c.lo_from == c.hi_from {
                            format!("{} (ours, not the text's)", c.lo_from)
                        } else {
                            format!("{}; {}", c.lo_from, c.hi_from)
                        },
                        share_cell(&c.default),
                        c.default.describe(),
                        share_cell(&c.alternate),
                        format!(
                            "{:.3} ({} of {})",
                            c.fig1_score.mean_share, c.fig1_score.majority, c.fig1_score.statements
                        ),
                    ]
                })
                .collect();
            o.push_str(&table(
                &[
                    "s interval",
                    "start; end",
                    "agreeing, section 4",
                    "our regimes there, section 4",
                    &format!("agreeing, {alt}"),
                    "fig. 1 score with it (statements agreeing)",
                ],
                &rows,
            ));
            o.push('\n');
        }
        conclusions(o, &self.conclusions());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::statements_for;

    #[test]
    fn every_stated_end_of_an_implied_interval_is_one_of_fig1s_statements() {
        let fig1 = statements_for("fig1", 1.0, 0.5);
        let stated = |v: f64| {
            fig1.iter()
                .any(|s| (s.lo - v).abs() < 1e-12 || (s.hi - v).abs() < 1e-12)
        };
        for iv in IMPLIED {
            for e in iv.lo.iter().chain(iv.hi) {
                let midpoint = e.why.starts_with("midway");
                assert!(midpoint || stated(e.value), "{}: {}", iv.label, e.why);
            }
            assert!(iv.lo_bracket.0 <= iv.lo_bracket.1 && iv.hi_bracket.0 <= iv.hi_bracket.1);
        }
    }

    #[test]
    fn the_alternate_reading_is_fig26s_and_keeps_a_beta_axis() {
        let r = Reading::figs_22_to_26().unwrap();
        assert_eq!((r.zeta, r.beta), (0.06, 0.3));
        let mut p = PointParams::paper(0.5, 3.2);
        p.model.beta = 0.8;
        r.apply(&mut p, AxisParam::Beta);
        assert_eq!((p.model.zeta, p.model.beta), (0.06, 0.8));
        r.apply(&mut p, AxisParam::S);
        assert_eq!(p.model.beta, 0.3);
    }
}
