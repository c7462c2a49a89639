//! The joint study's conclusions and its section of the report.

use std::fmt::Write as _;

use crate::computed::figure_label;
use crate::markdown::{conclusions, fmt_lle, fmt_x, table};
use crate::paper::point_statement;

use super::candidates::{JointReading, Scale, ZetaBeta, F_GRID};
use super::holdout::{checks, named_orders, HeldOutPoint, HELD_OUT};
use super::lle_units::{LleFit, UNITS};
use super::protocol::JOINT_S_STEP;
use super::study::{JointStudy, Scored, CLEAR_MARGIN, CLEAR_P, OVERWHELMING_SHARE};
use super::transitions::{Measured, ABOUT_WIDENING, CAP_FRACTION, FIT_DIAGRAMS};

fn opt3(v: Option<f64>) -> String {
    v.map_or("none".into(), |v| format!("{v:.3}"))
}

fn yes_no(b: Option<bool>) -> String {
    match b {
        Some(true) => "yes".into(),
        Some(false) => "no".into(),
        None => "not stated".into(),
    }
}

fn held_of<'a>(points: &'a [HeldOutPoint], preset: &str) -> Option<&'a HeldOutPoint> {
    points.iter().find(|p| p.preset == preset)
}

impl JointStudy {
    /// "zeta, beta of sec. 4, scale 2 zeta / s, f = 0.05, from rest".
    pub fn entry_label(&self, i: usize) -> String {
        let (r, p) = self.entry(i);
        format!("{}, {}", r.label(), p.label())
    }

    fn passed(&self, r: &JointReading) -> bool {
        self.constraint
            .iter()
            .any(|c| c.reading == *r && c.passed())
    }

    /// The f values that pass the constraint for one (zeta/beta, scale): "f = 0, 0.02".
    fn passing_f(&self, zb: ZetaBeta, scale: Scale) -> String {
        let ok: Vec<String> = self
            .constraint
            .iter()
            .filter(|c| c.reading.zeta_beta == zb && c.reading.scale == scale && c.passed())
            .map(|c| fmt_x(c.reading.f))
            .collect();
        if ok.is_empty() {
            "no f".into()
        } else {
            format!("f = {}", ok.join(", "))
        }
    }

    /// How sure the study is of its winner, from the fixed rules: "high" when the held-out
    /// test is overwhelming, "moderate" when it is clear, "low" otherwise.
    pub fn confidence(&self) -> &'static str {
        if self.overwhelming() {
            "high"
        } else if self.clear() {
            "moderate"
        } else {
            "low"
        }
    }

    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let mut out = Vec::new();
        let n_pass = self.constraint.iter().filter(|c| c.passed()).count();
        let mut s = format!(
            "Bounded motion wherever the paper draws it (every single-point figure and every{} point of every diagram, from rest) holds for {n_pass} of the {} readings: with section 4's zeta and beta for {} (scale 2 zeta / s) and {} (dimensional scale); with those of figs. 22-26 for {} (scale 2 zeta / s) and {} (dimensional scale).",
            match self.constraint_stride {
                1 => "".to_owned(),
                2 => " second".to_owned(),
                3 => " third".to_owned(),
                n => format!(" {n}th"),
            },
            self.constraint.len(),
            self.passing_f(ZetaBeta::Section4, Scale::Paper),
            self.passing_f(ZetaBeta::Section4, Scale::Dimensional),
            self.passing_f(ZetaBeta::Figs22To26, Scale::Paper),
            self.passing_f(ZetaBeta::Figs22To26, Scale::Dimensional),
        );
        if let Some(d) = self
            .constraint
            .iter()
            .find(|c| c.reading == JointReading::DEFAULT)
        {
            if !d.passed() {
                let _ = write!(
                    s,
                    " The default reading (f = {}) diverges at {} of its {} points ({}).",
                    fmt_x(d.reading.f),
                    d.diverged,
                    d.points,
                    d.by_figure
                        .iter()
                        .map(|(p, bad, of)| format!("{} {bad} of {of}", figure_label(p)))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        if self.relaxed {
            s.push_str(" No reading passes, so the readings with the fewest diverged points compete below; the constraint is then not met by any of them.");
        }
        out.push(s);

        let (w, d) = (&self.scored[self.winner], &self.scored[self.default]);
        let n_t = w.fit.measured.len();
        out.push(format!(
            "The best fit on the paper's {n_t} stated transition values is {}: a mean error of {:.3} of the diagrams' ranges (in s on fig. 1: {}; in alpha on fig. 12: {}), {} of {n_t} within the paper's tolerance, {} not made at all. The default reading from rest: {:.3} (s: {}; alpha: {}), {} within tolerance, {} not made.",
            self.entry_label(self.winner),
            w.fit.error(),
            opt3(w.fit.mean_error("s")),
            opt3(w.fit.mean_error("alpha")),
            w.fit.within(),
            w.fit.missing(),
            d.fit.error(),
            opt3(d.fit.mean_error("s")),
            opt3(d.fit.mean_error("alpha")),
            d.fit.within(),
            d.fit.missing(),
        ));

        // How far the runner-up is: a fit that separates readings by a hair decides little.
        let runner_up = self
            .scored
            .iter()
            .enumerate()
            .filter(|(i, s)| *i != self.winner && s.run < self.competing.max(1))
            .min_by(|a, b| a.1.fit.error().total_cmp(&b.1.fit.error()));
        if let Some((i, r)) = runner_up {
            out.push(format!(
                "The runner-up on the fit is {} at {:.3}, {:.3} behind the winner; the range of fit errors over the {} competing entries is {:.3} .. {:.3}.",
                self.entry_label(i),
                r.fit.error(),
                r.fit.error() - w.fit.error(),
                self.scored.iter().filter(|s| s.run < self.competing.max(1)).count(),
                w.fit.error(),
                self.scored
                    .iter()
                    .filter(|s| s.run < self.competing.max(1))
                    .map(|s| s.fit.error())
                    .fold(0.0, f64::max),
            ));
        }

        let per_protocol: Vec<String> = self
            .scored
            .iter()
            .filter(|s| s.run == w.run)
            .map(|s| {
                format!(
                    "{} {:.3} (s: {})",
                    s.protocol.label(),
                    s.fit.error(),
                    opt3(s.fit.mean_error("s"))
                )
            })
            .collect();
        out.push(format!(
            "Under the winner's reading the protocol changes the fit error so: {}.",
            per_protocol.join(", ")
        ));

        let (only_w, only_d, p) = self.sign;
        out.push(format!(
            "Held out, the single-point figures: the winner passes {}; the default from rest {}. Paired over the same checks, {only_w} pass only for the winner and {only_d} only for the default (two-sided sign test p = {p:.3}); among the {} competing entries the winner ranks {} on the held-out test.",
            w.held.describe(),
            d.held.describe(),
            self.held_rank.1,
            self.held_rank.0,
        ));

        let rule = format!(
            "the fixed rule: at least {CLEAR_MARGIN} more held-out checks than the default and p < {CLEAR_P}"
        );
        out.push(if self.overwhelming() {
            format!(
                "The winner wins clearly and agrees with at least {:.0}% of the figures' regimes ({rule}): the evidence is overwhelming, and it would be offered as the named reading \"{}\".",
                100.0 * OVERWHELMING_SHARE,
                self.entry(self.winner).0.name()
            )
        } else if self.clear() {
            format!(
                "The winner wins clearly on the held-out figures ({rule}); it qualifies as a named reading \"{}\" for the presets, the default unchanged (the evidence is not overwhelming).",
                self.entry(self.winner).0.name()
            )
        } else {
            format!(
                "The winner does not win clearly on the held-out figures ({rule}), so no named reading is offered and the presets' default stays."
            )
        });

        for (who, fit) in [
            ("the default", &self.lle_default),
            ("the winner", &self.lle_winner),
        ] {
            out.push(lle_sentence(who, fit));
        }

        let missed: Vec<String> = w
            .fit
            .measured
            .iter()
            .filter(|m| !m.within())
            .map(|m| m.transition.label())
            .collect();
        let wrong: Vec<String> = self
            .computed(self.winner)
            .1
            .iter()
            .filter(|p| checks(p).regime == Some(false))
            .map(|p| figure_label(p.preset))
            .collect();
        out.push(format!(
            "Which experiment the paper most likely ran, by this grid: {} (confidence: {}). Unexplained under it: {} of the {n_t} transition values outside their tolerance ({}), and the regimes of {} of the {} single-point figures ({}).",
            self.entry_label(self.winner),
            self.confidence(),
            missed.len(),
            if missed.is_empty() {
                "none".into()
            } else if missed.len() == n_t {
                "every one".into()
            } else {
                missed.join("; ")
            },
            wrong.len(),
            w.held.regimes.1,
            if wrong.is_empty() { "none".into() } else { wrong.join(", ") },
        ));
        out
    }

    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let _ = writeln!(
            o,
            "### Which experiment did the paper run? The joint reading\n"
        );
        let _ = writeln!(
            o,
            "The studies above vary one input at a time. Here the paper is read jointly. \
             First a hard constraint: the paper draws bounded motion in every figure, so a \
             reading must not diverge where it does. Within it, every reading (zeta and beta of \
             section 4 or of figs. 22-26, the damping scale 2 zeta / s or dimensional, f in {{{}}}) \
             is crossed with the sweep protocol (from rest; one continuation chain up each \
             diagram's axis; one down it; the paper's figure order: the diagrams as drawn, left to \
             right, and the single-point figures as one run in the paper's order, each from the \
             previous one's final state). Each is **fitted** on the transition values the paper \
             states along its diagrams ({}), as errors in the swept parameter: our transition is \
             the boundary where a run of the stated regime at least {} points long begins or ends, \
             the nearest to the stated value; an error is capped at {:.0}% of the diagram's range, \
             and a transition our diagram does not make counts as the cap. A value's tolerance is \
             half a unit of its last written digit, at least the paper's grid step, {}-fold for \
             \"about\". The fit error is the mean error as a fraction of the range. The \
             single-point figures are **held out** (the split is fixed in code, \
             `studies::joint::holdout::HELD_OUT`): their regimes, the spectrum orders the paper \
             names, and the sides of the chaos threshold of the LLEs it gives test the winner, \
             which is chosen on the fit alone. Figs. 1-3 are drawn at s step {} here.\n",
            F_GRID.iter().map(|f| fmt_x(*f)).collect::<Vec<_>>().join(", "),
            FIT_DIAGRAMS
                .iter()
                .map(|p| figure_label(p))
                .collect::<Vec<_>>()
                .join(", "),
            self.min_run,
            100.0 * CAP_FRACTION,
            ABOUT_WIDENING,
            fmt_x(JOINT_S_STEP),
        );

        let _ = writeln!(o, "**The constraint.**\n");
        let rows: Vec<Vec<String>> = self
            .constraint
            .iter()
            .map(|c| {
                vec![
                    c.reading.label(),
                    c.points.to_string(),
                    c.diverged.to_string(),
                    if c.by_figure.is_empty() {
                        "nowhere".into()
                    } else {
                        c.by_figure
                            .iter()
                            .map(|(p, bad, of)| format!("{} {bad}/{of}", figure_label(p)))
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                    if c.passed() { "yes" } else { "no" }.into(),
                ]
            })
            .collect();
        o.push_str(&table(
            &["reading", "points checked", "diverged", "where", "passed"],
            &rows,
        ));
        o.push('\n');

        let _ = writeln!(
            o,
            "**The joint-reading table** (reading x protocol; **bold**: the winner, chosen on the fit error alone; the default reading is listed even when it fails the constraint, for reference):\n"
        );
        let rows: Vec<Vec<String>> = self
            .scored
            .iter()
            .enumerate()
            .map(|(i, s)| self.grid_row(i, s))
            .collect();
        o.push_str(&table(
            &[
                "reading",
                "protocol",
                "constraint passed",
                "diverged (fit diagrams)",
                "fit error (share of range)",
                "mean error in s (fig. 1)",
                "mean error in alpha (fig. 12)",
                "mean error in zeta (fig. 22)",
                "within tolerance",
                "not made",
                "interval statements agreeing",
                "held-out checks passed",
            ],
            &rows,
        ));
        o.push('\n');

        let (w, d) = (&self.scored[self.winner], &self.scored[self.default]);
        let _ = writeln!(
            o,
            "**Every stated transition**, the default from rest beside the winner ({}):\n",
            self.entry_label(self.winner)
        );
        let cell = |m: &Measured| {
            format!(
                "{} ({:.3}{})",
                m.ours.map_or("none".into(), fmt_x),
                m.error,
                if m.within() { ", within" } else { "" }
            )
        };
        let rows: Vec<Vec<String>> = w
            .fit
            .measured
            .iter()
            .zip(&d.fit.measured)
            .map(|(mw, md)| {
                vec![
                    figure_label(mw.transition.figure),
                    mw.transition.label(),
                    format!("\"{}\"", mw.transition.quote),
                    fmt_x(mw.transition.tolerance),
                    cell(md),
                    cell(mw),
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "figure",
                "transition",
                "paper's words",
                "tolerance",
                "default from rest: ours (error)",
                "winner: ours (error)",
            ],
            &rows,
        ));
        o.push('\n');

        let _ = writeln!(
            o,
            "**The held-out figures**, default from rest beside the winner:\n"
        );
        let (wh, dh) = (
            &self.computed(self.winner).1,
            &self.computed(self.default).1,
        );
        let rows: Vec<Vec<String>> = HELD_OUT
            .iter()
            .filter_map(|&preset| {
                let st = point_statement(preset)?;
                let (pw, pd) = (held_of(wh, preset)?, held_of(dh, preset)?);
                let orders = named_orders(st);
                Some(vec![
                    format!("[{}](#{preset})", figure_label(preset)),
                    st.regime.label(),
                    pd.result.regime.kind.label(),
                    pw.result.regime.kind.label(),
                    st.lle.map_or("not stated".into(), |l| format!("{l}")),
                    fmt_lle(pd.result.lle),
                    fmt_lle(pw.result.lle),
                    if orders.is_empty() {
                        "none named".into()
                    } else {
                        orders
                            .iter()
                            .map(|o| format!("{}x", fmt_x(*o)))
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                    yes_no(checks(pd).spectrum),
                    yes_no(checks(pw).spectrum),
                ])
            })
            .collect();
        o.push_str(&table(
            &[
                "figure",
                "paper's regime",
                "default's",
                "winner's",
                "paper's LLE",
                "default's LLE (per unit T)",
                "winner's LLE",
                "orders the paper names",
                "default has them",
                "winner has them",
            ],
            &rows,
        ));
        o.push('\n');

        let _ = writeln!(
            o,
            "**The LLE unit.** Every exponent the paper states beside ours in each candidate unit (ours are per unit of T; a unit is a factor, so the ratios spread the same in every unit, and a unit fits when its factor lies within one geometric standard deviation of the fitted factor paper / ours). Only exponents positive in the paper and above the chaos threshold in ours enter the fit.\n"
        );
        for (who, fit) in [
            ("default from rest", &self.lle_default),
            ("winner", &self.lle_winner),
        ] {
            let mut header: Vec<String> = vec!["figure".into(), "paper".into()];
            header.extend(UNITS.iter().map(|u| format!("ours ({who}), {}", u.name)));
            header.push("paper / ours (per unit T)".into());
            let rows: Vec<Vec<String>> = fit
                .rows
                .iter()
                .map(|r| {
                    let mut row = vec![figure_label(r.preset), format!("{}", r.paper)];
                    row.extend(UNITS.iter().map(|u| fmt_lle(r.ours.map(|v| v * u.factor))));
                    row.push(
                        r.ratio()
                            .map_or("not compared".into(), |q| format!("{q:.2}")),
                    );
                    row
                })
                .collect();
            let h: Vec<&str> = header.iter().map(String::as_str).collect();
            o.push_str(&table(&h, &rows));
            o.push('\n');
            let rows: Vec<Vec<String>> = UNITS
                .iter()
                .map(|u| {
                    vec![
                        u.name.into(),
                        format!("{:.3}", u.factor),
                        format!("{:.2}", fit.residual(u)),
                        if fit.fits(u) { "yes" } else { "no" }.into(),
                    ]
                })
                .collect();
            let unit = format!("unit ({who})");
            o.push_str(&table(
                &[
                    unit.as_str(),
                    "factor",
                    "paper / ours in this unit (geometric mean)",
                    "fits",
                ],
                &rows,
            ));
            o.push('\n');
        }

        if !self.figures.is_empty() {
            let _ = writeln!(
                o,
                "**Every figure, the default reading (the main report's, from rest) beside the winner** ({}):\n",
                self.entry_label(self.winner)
            );
            let rows: Vec<Vec<String>> = self
                .figures
                .iter()
                .map(|f| {
                    vec![
                        format!("[{}](#{})", figure_label(f.preset), f.preset),
                        format!("![default]({})", f.default),
                        format!("![winner]({})", f.winner),
                    ]
                })
                .collect();
            o.push_str(&table(&["figure", "default", "winner"], &rows));
            o.push('\n');
        }
        conclusions(o, &self.conclusions());
    }

    fn grid_row(&self, i: usize, s: &Scored) -> Vec<String> {
        let (r, p) = self.entry(i);
        let bold = |t: String| {
            if i == self.winner {
                format!("**{t}**")
            } else {
                t
            }
        };
        let mut reading = r.label();
        if *r == JointReading::DEFAULT {
            reading.push_str(" (default)");
        }
        vec![
            bold(reading),
            bold(p.label().into()),
            if self.passed(r) { "yes" } else { "no" }.into(),
            s.diverged.to_string(),
            bold(format!("{:.3}", s.fit.error())),
            opt3(s.fit.mean_error("s")),
            opt3(s.fit.mean_error("alpha")),
            opt3(s.fit.mean_error("zeta")),
            format!("{} of {}", s.fit.within(), s.fit.measured.len()),
            s.fit.missing().to_string(),
            format!(
                "{} of {}",
                s.fit.interval_score.majority, s.fit.interval_score.statements
            ),
            s.held.describe(),
        ]
    }
}

/// One sentence on the LLE unit from one fit.
fn lle_sentence(who: &str, fit: &LleFit) -> String {
    if fit.compared == 0 {
        return format!(
            "For {who}, none of the paper's {} exponents can be compared with ours (ours are not above the chaos threshold where the paper's are positive), so its exponents say nothing about the unit.",
            fit.rows.len()
        );
    }
    let fitting: Vec<&str> = UNITS
        .iter()
        .filter(|u| fit.fits(u))
        .map(|u| u.name)
        .collect();
    format!(
        "For {who}, {} of the paper's {} exponents can be compared: paper / ours (per unit T) is {:.2} (geometric mean; spread x{:.2}, range {:.2} .. {:.2}); {}.",
        fit.compared,
        fit.rows.len(),
        fit.factor,
        fit.spread,
        fit.range.0,
        fit.range.1,
        if fit.compared < 2 {
            "one ratio cannot tell a unit from a discrepancy".to_owned()
        } else if fitting.is_empty() {
            "no candidate unit fits within that spread".to_owned()
        } else {
            format!("within that spread fits: {}", fitting.join(", "))
        }
    )
}

#[cfg(test)]
mod tests {
    use super::super::protocol::Protocol;

    #[test]
    fn protocols_are_labelled_for_the_table() {
        assert_eq!(Protocol::FigureOrder.label(), "paper's figure order");
    }
}
