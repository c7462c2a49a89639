//! The report's summary: every diagram and single-point figure against the paper in two
//! tables, and the studies' findings in a list.

use super::*;

impl Report<'_> {
    pub(super) fn summary(&self, o: &mut String) {
        let _ = writeln!(o, "## Summary\n");
        let _ = writeln!(
            o,
            "### The bifurcation diagrams against the paper's statements\n"
        );
        let rows: Vec<Vec<String>> = self
            .sweeps
            .iter()
            .map(|s| {
                let sc = s.eval.score;
                vec![
                    format!(
                        "[{}](#{})",
                        figure_label(s.figure.preset),
                        anchor(s.figure.preset)
                    ),
                    s.sweep.params.len().to_string(),
                    s.sweep.diverged().to_string(),
                    describe_counts(&s.sweep.kinds(), 3),
                    {
                        let (qp, c) = contracting_qp(&s.sweep.results);
                        format!("{c} of {qp}")
                    },
                    if sc.statements == 0 {
                        "the paper states none".into()
                    } else {
                        sc.statements.to_string()
                    },
                    if sc.statements == 0 {
                        "not scored".into()
                    } else {
                        format!("{:.3}", sc.mean_share)
                    },
                    if sc.statements == 0 {
                        "not scored".into()
                    } else {
                        format!("{} of {}", sc.majority, sc.statements)
                    },
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "figure",
                "points",
                "diverged",
                "our regimes",
                "quasi-periodic with LLE < -0.005",
                "paper's statements",
                "score",
                "statements agreeing",
            ],
            &rows,
        ));
        o.push('\n');
        let (qp, c) = self.sweeps.iter().fold((0, 0), |(a, b), s| {
            let (q, k) = contracting_qp(&s.sweep.results);
            (a + q, b + k)
        });
        if qp > 0 {
            let _ = writeln!(
                o,
                "Of our {qp} quasi-periodic points over all diagrams, {c} ({}) have an LLE below \
                 -{CONTRACTING_LLE}: they contract onto an attractor rather than wander on a torus \
                 (whose LLE is 0), most likely a periodic orbit that has not settled to the period \
                 test's {PERIOD_TOLERANCE:e} within the discarded periods. Read *quasi-periodic* in the tables \
                 with that in mind.\n",
                fmt_pct(c as f64 / qp as f64)
            );
        }
        let total: usize = self.sweeps.iter().map(|s| s.eval.score.statements).sum();
        let agree: usize = self.sweeps.iter().map(|s| s.eval.score.majority).sum();
        if total > 0 {
            let _ = writeln!(
                o,
                "Over the {total} statements the paper makes about its bifurcation diagrams, our \
                 points agree on a majority of their points for {agree} ({}).\n",
                fmt_pct(agree as f64 / total as f64)
            );
        }

        let _ = writeln!(
            o,
            "### The single-point figures and the paper's Lyapunov exponents\n"
        );
        let rows: Vec<Vec<String>> = self
            .singles
            .iter()
            .map(|s| {
                let st = s.statement;
                let stated = st
                    .map(|p| p.regime.label())
                    .unwrap_or_else(|| "not stated".into());
                let ours = s.result.regime.kind;
                vec![
                    format!(
                        "[{}](#{})",
                        figure_label(s.figure.preset),
                        anchor(s.figure.preset)
                    ),
                    point_params(&s.params),
                    stated,
                    ours.label(),
                    match st {
                        Some(p) if p.regime.agrees(ours) => "yes".into(),
                        Some(_) => "no".into(),
                        None => "not stated".into(),
                    },
                    st.and_then(|p| p.lle)
                        .map_or("not stated".into(), |v| format!("{v}")),
                    fmt_lle(s.result.lle),
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "figure",
                "point",
                "paper's regime",
                "our regime",
                "same",
                "paper's LLE",
                "our LLE (per unit T)",
            ],
            &rows,
        ));
        o.push('\n');
        let stated: Vec<&SingleFigure> = self
            .singles
            .iter()
            .filter(|s| s.statement.is_some())
            .collect();
        let same = stated
            .iter()
            .filter(|s| {
                s.statement
                    .is_some_and(|p| p.regime.agrees(s.result.regime.kind))
            })
            .count();
        if !stated.is_empty() {
            let _ = writeln!(
                o,
                "Our regime is the paper's at {same} of its {} single-point figures.",
                stated.len()
            );
        }
        let with_lle: Vec<&SingleFigure> = self
            .singles
            .iter()
            .filter(|s| s.statement.and_then(|p| p.lle).is_some())
            .collect();
        if !with_lle.is_empty() {
            let sign_agrees = with_lle
                .iter()
                .filter(|s| {
                    let p = s.statement.and_then(|p| p.lle).unwrap_or(0.0);
                    match s.result.lle {
                        Some(l) => (p > LLE_CHAOS_THRESHOLD) == (l > LLE_CHAOS_THRESHOLD),
                        None => false,
                    }
                })
                .count();
            let _ = writeln!(
                o,
                "Of the {} points where the paper gives an LLE, ours is on the same side of the \
                 chaos threshold {LLE_CHAOS_THRESHOLD} at {sign_agrees}.",
                with_lle.len()
            );
        }
        o.push('\n');
        if let Some(st) = self.studies {
            let _ = writeln!(o, "### Findings of the studies\n");
            // The joint reading's fit and its margin, held-out test, verdict and answer (its
            // 2nd, 3rd, 5th, 6th and last sentences).
            let joint = st.joint.conclusions();
            let joint_findings = joint
                .iter()
                .enumerate()
                .filter(|(i, _)| [1, 2, 4, 5, joint.len() - 1].contains(i))
                .map(|(_, s)| s);
            for s in
                st.f.conclusions()
                    .iter()
                    .take(2)
                    .chain(st.damping.conclusions().iter().skip(1).take(1))
                    .chain(st.operator.finding().iter())
                    .chain(st.time_step.conclusions().iter().take(1))
                    .chain(st.readings.conclusions().iter().take(1))
                    .chain(st.hysteresis.conclusions().iter().take(1))
                    .chain(st.refinement.conclusions().iter().take(1))
                    .chain(joint_findings)
            {
                let _ = writeln!(o, "- {s}");
            }
            o.push('\n');
        } else {
            let _ = writeln!(
                o,
                "The studies were skipped: they run only when every figure is reproduced (no `--figures`).\n"
            );
        }
    }
}
