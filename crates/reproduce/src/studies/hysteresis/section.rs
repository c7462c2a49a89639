//! The hysteresis study's conclusions and its section of the report.

use std::fmt::Write as _;

use rotorsweep_explore::{Attractor, BranchInterval};
use rotorsweep_kernel::RegimeKind;

use crate::computed::figure_label;
use crate::markdown::{conclusions, fmt_pct, fmt_x, table};

use super::basins::*;
use super::branches::*;
use super::study::*;

impl HysteresisStudy {
    /// The conclusions, from the numbers.
    pub fn conclusions(&self) -> Vec<String> {
        let mut out = Vec::new();
        // The values whose two branches are compared: a value where either chain restarted
        // after a lost branch is not (the table's restarted column).
        let values: usize = self.sweeps.iter().map(|s| s.xs.len()).sum();
        let restarted: usize = self.sweeps.iter().map(|s| s.restarted).sum();
        let compared = values - restarted;
        let left_out = if restarted == 0 {
            String::new()
        } else {
            format!(
                " ({restarted} more of the {values} values are not compared: a chain diverged or failed before them and restarted from rest)"
            )
        };
        let differing: usize = self.sweeps.iter().map(BranchSweep::differing).sum();
        let intervals: usize = self.sweeps.iter().map(|s| s.intervals.len()).sum();
        let names: Vec<String> = self.sweeps.iter().map(|s| figure_label(s.preset)).collect();
        if intervals == 0 {
            let largest = self
                .sweeps
                .iter()
                .filter_map(|s| s.largest.map(|l| (s, l)))
                .max_by(|a, b| a.1.distance.hausdorff.total_cmp(&b.1.distance.hausdorff));
            let mut s = format!(
                "No hysteresis: over the {compared} values of s of {} whose branches are compared{left_out}, the up and down branches went to the same attractor at every one",
                names.join(", ")
            );
            if let Some((sw, l)) = largest {
                let _ = write!(
                    s,
                    "; the largest Hausdorff distance between their Poincare sets is {:.2e} (at s = {} of {}), {:.2} of the bound {:.2e} within which two sets are one attractor",
                    l.distance.hausdorff,
                    fmt_x(l.value),
                    figure_label(sw.preset),
                    l.distance.ratio(),
                    l.distance.bound
                );
            }
            s.push('.');
            out.push(s);
        } else {
            let cycles: usize = self
                .sweeps
                .iter()
                .map(BranchSweep::differing_with_cycle)
                .sum();
            let firm = if cycles == 0 {
                "at none of them is a branch on a cycle, so each may be one quasi-periodic or chaotic set sampled twice (or a point at the chaos threshold classified twice) rather than two coexisting attractors".to_owned()
            } else {
                let two: usize = self
                    .sweeps
                    .iter()
                    .flat_map(|s| &s.intervals)
                    .map(two_cycle_count)
                    .sum();
                format!(
                    "at {cycles} of them a branch is on a cycle that the other is not on ({two} with both branches on cycles: two coexisting cycles), a firm sign of coexisting motions; at the other {} both branches are quasi-periodic, chaotic or diverged, where two samples of one set can also differ",
                    differing - cycles
                )
            };
            out.push(format!(
                "The up and down branches differ at {differing} of the {compared} values of s whose branches are compared{left_out}, in {intervals} intervals ({}); {firm}.",
                self.sweeps
                    .iter()
                    .map(|s| format!(
                        "{} at {} of {} values compared in {} interval{}",
                        figure_label(s.preset),
                        s.differing(),
                        s.xs.len() - s.restarted,
                        s.intervals.len(),
                        if s.intervals.len() == 1 { "" } else { "s" }
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            for s in &self.sweeps {
                let Some(longest) = s.intervals.iter().max_by_key(|iv| iv.pairs.len()) else {
                    continue;
                };
                let same = s
                    .intervals
                    .iter()
                    .map(BranchInterval::same_regime_count)
                    .sum::<usize>();
                out.push(format!(
                    "In {} ({}) the branches differ at {} values, {} of them with a branch on a cycle and {same} with the same regime on another Poincare set; the longest interval is s = {} .. {} ({} values: {}){}.",
                    figure_label(s.preset),
                    s.label(),
                    s.differing(),
                    s.differing_with_cycle(),
                    fmt_x(longest.first),
                    fmt_x(longest.last),
                    longest.pairs.len(),
                    pair_counts(longest),
                    if s.restarted == 0 {
                        String::new()
                    } else {
                        format!(
                            "; {} values where a chain restarted after a divergence are left out of the intervals",
                            s.restarted
                        )
                    },
                ));
            }
        }
        if let Some(b) = &self.basins {
            let at = match b.choice {
                BasinChoice::Hysteresis { first, last } => format!(
                    "inside the interval s = {} .. {}",
                    fmt_x(first),
                    fmt_x(last)
                ),
                BasinChoice::Closest(d) => format!(
                    "where the branches came closest to differing (set distance {:.2} of the bound)",
                    d.ratio()
                ),
            };
            let largest = b
                .attractors
                .iter()
                .max_by_key(|a| a.count)
                .map(|a| attractor_label(b, a))
                .unwrap_or_default();
            let branches = match (b.up, b.down) {
                (Some(u), Some(d)) if u == d => {
                    format!("both branches' orbits are attractor {u}")
                }
                (Some(u), Some(d)) => {
                    format!("the up branch's orbit is attractor {u}, the down branch's {d}")
                }
                (Some(u), None) => format!(
                    "the up branch's orbit is attractor {u}; the down branch's is none of the map's"
                ),
                (None, Some(d)) => format!(
                    "the down branch's orbit is attractor {d}; the up branch's is none of the map's"
                ),
                (None, None) => "neither branch's orbit is among the map's attractors".into(),
            };
            out.push(format!(
                "At s = {} of {} ({at}) the {} starts of the basin map go to {} attractor{}; the largest basin is {largest}; {branches}.",
                fmt_x(b.s()),
                figure_label(b.preset),
                b.results.len(),
                b.attractors.len(),
                if b.attractors.len() == 1 { "" } else { "s" },
            ));
            let loose = b
                .attractors
                .iter()
                .filter(|a| matches!(a.kind, RegimeKind::QuasiPeriodic | RegimeKind::Chaotic))
                .count();
            if loose > 1 {
                out.push(format!(
                    "{loose} of these attractors are quasi-periodic or chaotic; the grouping joins two such sets only within their own sampling scale (the largest gap of 64 samples), so two of them closer than that would be one, and two samples of one set still drifting after the discarded periods may be two."
                ));
            }
        }
        out
    }

    /// This study's section of the report.
    pub fn section(&self, o: &mut String) {
        let _ = writeln!(
            o,
            "### Hysteresis: the diagrams continued up and down in s\n"
        );
        let _ = writeln!(
            o,
            "Each diagram over s is recomputed as two continuation chains on its own grid and \
             numerics: up the grid and down it, every point starting from the full discrete \
             state (X, X', Y, Y' and both operators' histories) its neighbour ended in, the \
             first from rest. A chain whose point diverges (or fails) has lost its branch: its \
             next point starts from rest again, so every value after it on that chain is \
             counted as restarted and not compared (`rotorsweep_explore::restarted`), and the \
             table's same, differing and restarted columns add up to its values. At each value the two branches' points are compared as \
             attractors (`rotorsweep_explore::same_attractor`: Poincare sets, the last 64 rows, \
             within the sum of their own tolerances, each the larger of the set's drift \
             between its two halves and its sampling scale, plus 1e-6 of the orbit's scale; \
             the regime is a label, not part of the identity). Hausdorff distances are in (X, X', Y, Y'), \
             in units of the clearance; the ratio is the distance over the bound within which \
             two sets are one attractor.\n"
        );
        let rows: Vec<Vec<String>> = self
            .sweeps
            .iter()
            .map(|s| {
                let dist = |d: Option<BranchDistance>| {
                    d.map_or("none".into(), |d| {
                        format!(
                            "{:.2e} at s = {} (ratio {:.2})",
                            d.distance.hausdorff,
                            fmt_x(d.value),
                            d.distance.ratio()
                        )
                    })
                };
                vec![
                    format!("[{}](#{})", figure_label(s.preset), s.preset),
                    s.label(),
                    s.xs.len().to_string(),
                    s.same.to_string(),
                    s.differing().to_string(),
                    s.restarted.to_string(),
                    s.intervals.len().to_string(),
                    s.same_regime.to_string(),
                    dist(s.largest),
                    dist(s.closest),
                ]
            })
            .collect();
        o.push_str(&table(
            &[
                "diagram",
                "parameters",
                "values of s",
                "same attractor",
                "branches differ",
                "restarted (after a divergence, not compared)",
                "intervals",
                "both bounded (sets compared)",
                "largest set distance",
                "closest to differing (one attractor)",
            ],
            &rows,
        ));
        o.push('\n');
        let rows: Vec<Vec<String>> = self
            .sweeps
            .iter()
            .flat_map(|s| {
                s.intervals.iter().map(|iv| {
                    vec![
                        figure_label(s.preset),
                        format!("{} .. {}", fmt_x(iv.first), fmt_x(iv.last)),
                        iv.pairs.len().to_string(),
                        two_cycle_count(iv).to_string(),
                        cycle_count(iv).to_string(),
                        iv.same_regime_count().to_string(),
                        pair_counts(iv),
                    ]
                })
            })
            .collect();
        if rows.is_empty() {
            let _ = writeln!(o, "The branches differ nowhere.\n");
        } else {
            let _ = writeln!(o, "Every interval where the branches differ:\n");
            o.push_str(&table(
                &[
                    "diagram",
                    "s",
                    "values",
                    "both on cycles",
                    "with a branch on a cycle",
                    "same regime, other set",
                    "regimes (up / down) and values",
                ],
                &rows,
            ));
            o.push('\n');
        }
        for s in &self.sweeps {
            let _ = writeln!(
                o,
                "![{} up and down](figures/{})\n",
                figure_label(s.preset),
                branch_file(s.preset)
            );
        }
        if let Some(b) = &self.basins {
            let _ = writeln!(
                o,
                "**Basin map at s = {}** ({}, {}): {} x {} starts (X0, Y0) in [{}, {}]^2 at rest \
                 velocities, each computed from its initial conditions with the diagram's \
                 numerics and grouped into attractors (the connected components of \
                 `same_attractor`, the same in any order of the starts).\n",
                fmt_x(b.s()),
                figure_label(b.preset),
                self.sweeps
                    .iter()
                    .find(|s| s.preset == b.preset)
                    .map_or_else(String::new, BranchSweep::label),
                b.x0.len(),
                b.y0.len(),
                fmt_x(BASIN_RANGE[0]),
                fmt_x(BASIN_RANGE[1]),
            );
            // The largest basins first; the many one-start sets a chaotic region can give are
            // counted, not listed.
            let mut order: Vec<&Attractor> = b.attractors.iter().collect();
            order.sort_by(|x, y| y.count.cmp(&x.count).then(x.id.cmp(&y.id)));
            let rest = &order[order.len().min(BASIN_ROWS)..];
            let rows: Vec<Vec<String>> = order
                .iter()
                .take(BASIN_ROWS)
                .map(|a| {
                    let mut whose = Vec::new();
                    if b.up == Some(a.id) {
                        whose.push("up");
                    }
                    if b.down == Some(a.id) {
                        whose.push("down");
                    }
                    vec![
                        a.id.to_string(),
                        a.kind.label(),
                        a.count.to_string(),
                        fmt_pct(b.share(a.id)),
                        if whose.is_empty() {
                            "neither".into()
                        } else {
                            whose.join(", ")
                        },
                        x_range(a),
                    ]
                })
                .collect();
            o.push_str(&table(
                &[
                    "attractor",
                    "regime",
                    "starts",
                    "basin share",
                    "branch at this s",
                    "Poincare set",
                ],
                &rows,
            ));
            o.push('\n');
            if !rest.is_empty() {
                let starts: u64 = rest.iter().map(|a| a.count).sum();
                let _ = writeln!(
                    o,
                    "And {} more attractors with {starts} starts in all, at most {} each.\n",
                    rest.len(),
                    rest.iter().map(|a| a.count).max().unwrap_or(0)
                );
            }
            let _ = writeln!(o, "![basin map](figures/{BASIN_FILE})\n");
        }
        conclusions(o, &self.conclusions());
    }
}
