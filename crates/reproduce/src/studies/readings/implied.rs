//! The intervals the paper implies without bounding them, every reading of their ends the
//! text allows, each scored against fig. 1.

use std::fmt::Write as _;

use crate::computed::SweepFigure;
use crate::markdown::fmt_x;
use crate::paper::{Stated, Statement};
use crate::regimes::{Block, Comparison};

use super::super::shared::*;
use super::reading::*;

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
pub(super) fn interval_readings(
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
