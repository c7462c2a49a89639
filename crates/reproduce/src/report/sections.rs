//! The report's figure sections: each diagram with the paper's statements beside our regimes
//! and runs, each single-point figure with its regime, LLE and spectrum peaks.

use super::*;

impl Report<'_> {
    pub(super) fn figures(&self, o: &mut String) {
        let _ = writeln!(o, "## Figures\n");
        // In the paper's order, sweeps and single points interleaved.
        for fig in paper::FIGURES {
            if let Some(s) = self.sweeps.iter().find(|s| s.figure.preset == fig.preset) {
                self.sweep_figure(o, s);
            } else if let Some(s) = self.singles.iter().find(|s| s.figure.preset == fig.preset) {
                self.single_figure(o, s);
            }
        }
    }

    fn sweep_figure(&self, o: &mut String, s: &SweepFigure) {
        let p = s.sweep.param.name();
        figure_heading(o, s.figure, &s.file);
        let (lo, hi) = s
            .sweep
            .xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        if let Some(base) = s.sweep.params.first() {
            let _ = writeln!(
                o,
                "{p} from {} to {} at {} points; {}. Computed in {:.2} s.\n",
                fmt_x(lo),
                fmt_x(hi),
                s.sweep.params.len(),
                all_params(base, Some(s.sweep.param)),
                s.sweep.seconds
            );
        }
        if s.eval.statements.is_empty() {
            let _ = writeln!(o, "The paper states no regimes along this figure.\n");
        } else {
            let _ = writeln!(o, "**The paper's statements beside ours:**\n");
            let rows: Vec<Vec<String>> = s
                .eval
                .statements
                .iter()
                .zip(&s.eval.comparisons)
                .map(|(st, c)| {
                    vec![
                        format!("{} (sec. {})", st.regime.label(), st.section),
                        stated_interval(st, p),
                        format!("\"{}\"", st.quote),
                        c.describe(),
                        agrees_mark(c),
                    ]
                })
                .collect();
            o.push_str(&table(
                &[
                    "paper's regime",
                    &format!("{p} interval"),
                    "paper's words",
                    "our regimes there",
                    "agrees",
                ],
                &rows,
            ));
            let _ = writeln!(
                o,
                "\nScore {:.3}; {} of {} statements agree on a majority of their points.\n",
                s.eval.score.mean_share, s.eval.score.majority, s.eval.score.statements
            );
        }
        let _ = writeln!(
            o,
            "**Our regimes along the sweep** (runs of at least {} points; shorter alternating runs \
             merged as mixed):\n",
            s.min_run
        );
        let rows: Vec<Vec<String>> = s
            .blocks
            .iter()
            .map(|b| {
                vec![
                    fmt_x(s.sweep.xs[b.first]),
                    fmt_x(s.sweep.xs[b.last]),
                    b.len().to_string(),
                    b.label(),
                ]
            })
            .collect();
        o.push_str(&table(&["from", "to", "points", "regime"], &rows));
        o.push('\n');
        let on: Vec<&SingleFigure> = self
            .singles
            .iter()
            .filter(|q| on_sweep(&s.sweep, &q.params))
            .collect();
        if !on.is_empty() {
            let _ = writeln!(o, "**The paper's single-point figures on this sweep:**\n");
            let rows: Vec<Vec<String>> = on
                .iter()
                .map(|q| {
                    vec![
                        format!(
                            "[{}](#{})",
                            figure_label(q.figure.preset),
                            anchor(q.figure.preset)
                        ),
                        format!("{p} = {}", fmt_x(s.sweep.param.value(&q.params.model))),
                        q.statement
                            .map_or("not stated".into(), |st| st.regime.label()),
                        q.result.regime.kind.label(),
                        q.statement
                            .and_then(|st| st.lle)
                            .map_or("not stated".into(), |v| format!("{v}")),
                        fmt_lle(q.result.lle),
                    ]
                })
                .collect();
            o.push_str(&table(
                &[
                    "figure",
                    "point",
                    "paper's regime",
                    "our regime",
                    "paper's LLE",
                    "our LLE",
                ],
                &rows,
            ));
            o.push('\n');
        }
    }

    fn single_figure(&self, o: &mut String, s: &SingleFigure) {
        figure_heading(o, s.figure, &s.file);
        let _ = writeln!(o, "{}.\n", all_params(&s.params, None));
        let r = &s.result;
        let st = s.statement;
        let rows = vec![
            vec![
                "regime".into(),
                st.map_or("not stated".into(), |p| p.regime.label()),
                r.regime.kind.label(),
            ],
            vec![
                "largest Lyapunov exponent".into(),
                st.and_then(|p| p.lle)
                    .map_or("not stated".into(), |v| format!("{v}")),
                fmt_lle(r.lle),
            ],
            vec![
                "spectrum peaks of X".into(),
                st.map_or("not stated".into(), |p| {
                    if p.peaks.is_empty() {
                        "not stated".into()
                    } else {
                        p.peaks.to_owned()
                    }
                }),
                peaks_text(&s.peaks, 5),
            ],
            vec![
                "Poincare samples".into(),
                "not stated".into(),
                format!(
                    "{}{}",
                    r.poincare.len(),
                    match r.status {
                        Status::Ok => String::new(),
                        Status::Diverged { period } => format!(" (diverged in period {period})"),
                    }
                ),
            ],
            vec![
                "max R, rub fraction".into(),
                "not stated".into(),
                format!("{:.3}, {:.3}", r.max_r, r.rub_fraction),
            ],
        ];
        o.push_str(&table(&["", "paper", "rotorsweep"], &rows));
        if let Some(p) = st {
            let _ = writeln!(o, "\nThe paper (sec. {}): \"{}\".", p.section, p.quote);
        }
        o.push('\n');
    }
}
