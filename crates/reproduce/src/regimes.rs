//! A sweep's classification as runs of equal regime, their boundaries, and how our points on an
//! interval compare with what the paper states there.

use rotorsweep_kernel::RegimeKind;

use crate::paper::Statement;

/// A maximal run of consecutive sweep points with the same regime.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// The regime of every point of the run.
    pub kind: RegimeKind,
    /// Index of the first point.
    pub first: usize,
    /// Index of the last point (inclusive).
    pub last: usize,
}

impl Run {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.last - self.first + 1
    }

    /// Never true: a run has at least one point (for clippy's `len_without_is_empty`).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// The maximal runs of equal regime, in sweep order.
pub fn runs(kinds: &[RegimeKind]) -> Vec<Run> {
    let mut out: Vec<Run> = Vec::new();
    for (i, &k) in kinds.iter().enumerate() {
        match out.last_mut() {
            Some(r) if r.kind == k => r.last = i,
            _ => out.push(Run {
                kind: k,
                first: i,
                last: i,
            }),
        }
    }
    out
}

/// A block of the condensed segmentation: either a run at least `min_run` points long, or a
/// stretch of shorter runs that alternate too fast to name one regime (a "mixed" block, with how
/// many points of each regime it holds).
#[derive(Clone, Debug, PartialEq)]
pub struct Block {
    /// Index of the first point.
    pub first: usize,
    /// Index of the last point (inclusive).
    pub last: usize,
    /// The regime, or None for a mixed block.
    pub kind: Option<RegimeKind>,
    /// Points per regime in the block, most frequent first.
    pub counts: Vec<(RegimeKind, usize)>,
}

impl Block {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.last - self.first + 1
    }

    /// Never true: a block has at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// "period-2", or "mixed: chaotic 12, quasi-periodic 5, period-7 1".
    pub fn label(&self) -> String {
        match self.kind {
            Some(k) => k.label(),
            None => {
                let parts: Vec<String> = self
                    .counts
                    .iter()
                    .map(|(k, n)| format!("{} {n}", k.label()))
                    .collect();
                format!("mixed: {}", parts.join(", "))
            }
        }
    }
}

/// Condenses the runs: runs of at least `min_run` points stand alone; consecutive shorter runs
/// are merged into one mixed block (a single short run between two long ones stays itself).
pub fn condense(kinds: &[RegimeKind], min_run: usize) -> Vec<Block> {
    let mut out: Vec<Block> = Vec::new();
    let mut pending: Vec<Run> = Vec::new();
    let flush = |pending: &mut Vec<Run>, out: &mut Vec<Block>| {
        if pending.is_empty() {
            return;
        }
        let first = pending[0].first;
        let last = pending[pending.len() - 1].last;
        let counts = count_kinds(&kinds[first..=last]);
        let kind = if pending.len() == 1 {
            Some(pending[0].kind)
        } else {
            None
        };
        out.push(Block {
            first,
            last,
            kind,
            counts,
        });
        pending.clear();
    };
    for r in runs(kinds) {
        if r.len() >= min_run {
            flush(&mut pending, &mut out);
            out.push(Block {
                first: r.first,
                last: r.last,
                kind: Some(r.kind),
                counts: vec![(r.kind, r.len())],
            });
        } else {
            pending.push(r);
        }
    }
    flush(&mut pending, &mut out);
    out
}

/// Points per regime, most frequent first (ties in the order of first appearance).
pub fn count_kinds(kinds: &[RegimeKind]) -> Vec<(RegimeKind, usize)> {
    let mut counts: Vec<(RegimeKind, usize)> = Vec::new();
    for &k in kinds {
        match counts.iter_mut().find(|(c, _)| *c == k) {
            Some((_, n)) => *n += 1,
            None => counts.push((k, 1)),
        }
    }
    // A stable sort keeps first-appearance order among equal counts.
    counts.sort_by_key(|c| std::cmp::Reverse(c.1));
    counts
}

/// How our points compare with one of the paper's statements.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Our points considered: those with lo <= x <= hi, or the one point computed at the
    /// statement's value for a statement at one value.
    pub points: usize,
    /// How many of them have the stated regime.
    pub agreeing: usize,
    /// Our regimes on the interval, most frequent first.
    pub counts: Vec<(RegimeKind, usize)>,
}

impl Comparison {
    /// The agreeing fraction (0 when no point was considered).
    pub fn share(&self) -> f64 {
        if self.points == 0 {
            0.0
        } else {
            self.agreeing as f64 / self.points as f64
        }
    }

    /// True when more than half of our points have the stated regime.
    pub fn majority(&self) -> bool {
        2 * self.agreeing > self.points
    }

    /// "chaotic 80%, quasi-periodic 20%".
    pub fn describe(&self) -> String {
        if self.points == 0 {
            return "no point".into();
        }
        let parts: Vec<String> = self
            .counts
            .iter()
            .take(3)
            .map(|(k, n)| {
                format!(
                    "{} {:.0}%",
                    k.label(),
                    100.0 * *n as f64 / self.points as f64
                )
            })
            .collect();
        let rest = self.counts.len().saturating_sub(3);
        if rest > 0 {
            format!("{} (+{rest} more)", parts.join(", "))
        } else {
            parts.join(", ")
        }
    }
}

/// Compares the interval statement `st` with the sweep points (`xs`, `kinds`).
pub fn compare_interval(st: &Statement, xs: &[f64], kinds: &[RegimeKind]) -> Comparison {
    // A little slack so that an end written with fewer digits than the grid (2.285 on a 0.003
    // grid) still includes the grid point it names.
    let eps = 1e-9;
    let inside: Vec<RegimeKind> = xs
        .iter()
        .zip(kinds)
        .filter(|(x, _)| **x >= st.lo - eps && **x <= st.hi + eps)
        .map(|(_, k)| *k)
        .collect();
    compare_kinds(st, &inside)
}

/// Compares statement `st` with the given regimes of our points.
pub fn compare_kinds(st: &Statement, kinds: &[RegimeKind]) -> Comparison {
    Comparison {
        points: kinds.len(),
        agreeing: kinds.iter().filter(|k| st.regime.agrees(**k)).count(),
        counts: count_kinds(kinds),
    }
}

/// The score of a set of comparisons: the mean agreeing share over the statements that had at
/// least one point, and how many of those had a majority agreeing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// Mean over statements of the agreeing share.
    pub mean_share: f64,
    /// Statements whose points mostly agree.
    pub majority: usize,
    /// Statements scored.
    pub statements: usize,
}

/// Scores a set of comparisons (statements without points are left out).
pub fn score(comparisons: &[Comparison]) -> Score {
    let scored: Vec<&Comparison> = comparisons.iter().filter(|c| c.points > 0).collect();
    let n = scored.len();
    Score {
        mean_share: if n == 0 {
            0.0
        } else {
            scored.iter().map(|c| c.share()).sum::<f64>() / n as f64
        },
        majority: scored.iter().filter(|c| c.majority()).count(),
        statements: n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::Stated;
    use RegimeKind::*;

    #[test]
    fn runs_split_at_every_change() {
        let k = [Periodic(1), Periodic(1), Chaotic, Periodic(1)];
        let r = runs(&k);
        assert_eq!(r.len(), 3);
        assert_eq!((r[0].first, r[0].last), (0, 1));
        assert_eq!((r[2].first, r[2].last), (3, 3));
    }

    #[test]
    fn short_runs_between_long_ones_merge_into_a_mixed_block() {
        let mut k = vec![Periodic(1); 5];
        k.extend([Chaotic, QuasiPeriodic, Chaotic, Periodic(7)]);
        k.extend(vec![Periodic(2); 5]);
        let b = condense(&k, 3);
        assert_eq!(b.len(), 3);
        assert_eq!(b[1].kind, None);
        assert_eq!((b[1].first, b[1].last), (5, 8));
        assert_eq!(
            b[1].label(),
            "mixed: chaotic 2, quasi-periodic 1, period-7 1"
        );
        assert_eq!(b[2].kind, Some(Periodic(2)));
    }

    #[test]
    fn a_statement_counts_only_the_points_inside_its_interval() {
        let st = Statement {
            figure: "fig1",
            section: "4.1",
            lo: 1.0,
            hi: 2.0,
            regime: Stated::Periodic(2),
            implied: false,
            when: None,
            quote: "",
        };
        let xs = [0.5, 1.0, 1.5, 2.0, 2.5];
        let k = [Periodic(2), Periodic(2), Chaotic, Periodic(2), Periodic(2)];
        let c = compare_interval(&st, &xs, &k);
        assert_eq!((c.points, c.agreeing), (3, 2));
        assert!(c.majority());
        let s = score(&[c, compare_kinds(&st, &[])]);
        assert_eq!(s.statements, 1);
        assert!((s.mean_share - 2.0 / 3.0).abs() < 1e-12);
    }
}
