//! The readings study's conclusions and its section of the report.

use std::fmt::Write as _;

use crate::computed::{figure_label, stated_interval};
use crate::markdown::{conclusions, fmt_lle, fmt_x, table};
use crate::regimes::Comparison;

use super::super::shared::*;
use super::study::*;

impl ReadingsStudy {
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
                    crate::computed::point_params(&s.params),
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
