//! What the studies share: distances between diagrams (W1 between Poincare samples), the
//! rows of a table of sweep variants scored against the paper, and small formatters. Each
//! study imports what it uses from here; nothing here knows a study.

// The names every study uses, imported once for them (`use super::shared::*`): the kernel's
// point types, the run and its errors, the paper's statements and their evaluation.
pub(super) use std::path::{Path, PathBuf};

pub(super) use rayon::ThreadPool;
pub(super) use rotorsweep_kernel::{
    DampingScale, Operator, Physical, PointParams, PointResult, RegimeKind, Status,
    DEFAULT_FRICTION,
};

pub(super) use crate::error::ReproduceError;
pub(super) use crate::evaluation::{evaluate, Evaluation};
pub(super) use crate::figures;
pub(super) use crate::paper::Statement;
pub(super) use crate::regimes::{compare_interval, count_kinds, score, Score};
pub(super) use crate::run::{compute, compute_sweep, sweep_points, Grid, Settings, Sweep};

/// Quantiles at which two sample sets are compared.
const QUANTILES: usize = 256;

/// The first Wasserstein distance between the empirical distributions of two sample sets (the
/// mean absolute difference of their quantile functions), or None if either is empty.
pub fn w1(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let q = |v: &[f64], u: f64| v[((u * v.len() as f64) as usize).min(v.len() - 1)];
    let sum: f64 = (0..QUANTILES)
        .map(|k| {
            let u = (k as f64 + 0.5) / QUANTILES as f64;
            (q(&a, u) - q(&b, u)).abs()
        })
        .sum();
    Some(sum / QUANTILES as f64)
}

/// The distance between two points' Poincare samples: the mean of the W1 distances of their X
/// and of their Y samples; None when either diverged or has no samples.
pub fn point_distance(a: &PointResult, b: &PointResult) -> Option<f64> {
    if a.status != Status::Ok || b.status != Status::Ok {
        return None;
    }
    Some(0.5 * (w1(&a.poincare.x, &b.poincare.x)? + w1(&a.poincare.y, &b.poincare.y)?))
}

/// How far two diagrams on the same grid are apart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiagramDistance {
    /// Grid points.
    pub points: usize,
    /// Points with the same regime in both.
    pub same_regime: usize,
    /// Points bounded in both (where a distance is defined).
    pub compared: usize,
    /// Mean point distance over the compared points (0 if none).
    pub mean: f64,
    /// Median point distance over the compared points (0 if none).
    pub median: f64,
    /// Largest point distance (0 if none).
    pub max: f64,
}

impl DiagramDistance {
    /// "the same regime at S of N {unit} (P%){distance}M (median D, largest X)": the part of a
    /// conclusion that every comparison of two diagrams shares.
    pub fn sentence(&self, unit: &str, distance: &str) -> String {
        format!(
            "the same regime at {} of {} {unit} ({:.0}%){distance}{:.3} (median {:.3}, largest {:.3})",
            self.same_regime,
            self.points,
            100.0 * self.same_share(),
            self.mean,
            self.median,
            self.max
        )
    }

    /// The share of points with the same regime.
    pub fn same_share(&self) -> f64 {
        if self.points == 0 {
            0.0
        } else {
            self.same_regime as f64 / self.points as f64
        }
    }
}

/// The distance between two diagrams computed on the same grid, point by point.
pub fn diagram_distance(a: &[PointResult], b: &[PointResult]) -> DiagramDistance {
    let points = a.len().min(b.len());
    let same_regime = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.regime.kind == y.regime.kind)
        .count();
    let mut d: Vec<f64> = a
        .iter()
        .zip(b)
        .filter_map(|(x, y)| point_distance(x, y))
        .collect();
    d.sort_by(f64::total_cmp);
    let compared = d.len();
    DiagramDistance {
        points,
        same_regime,
        compared,
        mean: if compared == 0 {
            0.0
        } else {
            d.iter().sum::<f64>() / compared as f64
        },
        median: if compared == 0 { 0.0 } else { d[compared / 2] },
        max: d.last().copied().unwrap_or(0.0),
    }
}

/// Mean of max R over the bounded points of a sweep (0 if none).
pub fn mean_max_r(results: &[PointResult]) -> f64 {
    let v: Vec<f64> = results
        .iter()
        .filter(|r| r.status == Status::Ok)
        .map(|r| r.max_r)
        .collect();
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// "chaotic 40%, period-1 30%, quasi-periodic 20%" over a sweep's points.
pub fn describe_counts(kinds: &[RegimeKind], top: usize) -> String {
    let n = kinds.len().max(1) as f64;
    let counts = count_kinds(kinds);
    let mut parts: Vec<String> = counts
        .iter()
        .take(top)
        .map(|(k, c)| format!("{} {:.0}%", k.label(), 100.0 * *c as f64 / n))
        .collect();
    if counts.len() > top {
        let more = counts.len() - top;
        parts.push(format!(
            "{more} more regime{}",
            if more == 1 { "" } else { "s" }
        ));
    }
    if parts.is_empty() {
        "no point".into()
    } else {
        parts.join(", ")
    }
}

/// The points of `base` with one change made to each (a study's variant of a figure).
pub(super) fn varied(base: &Sweep, change: impl Fn(&mut PointParams)) -> Vec<PointParams> {
    base.params
        .iter()
        .map(|p| {
            let mut p = *p;
            change(&mut p);
            p
        })
        .collect()
}

/// The header of a table of sweep variants scored against the paper ([`score_row`]).
pub(super) fn score_header(variant: &str) -> [&str; 6] {
    [
        variant,
        "score",
        "statements agreeing",
        "diverged",
        "mean max R",
        "our regimes",
    ]
}

/// A variant's row: its score against the paper's statements, diverged points, mean max R and
/// its regimes.
pub(super) fn score_row(variant: String, s: &Sweep, e: &Evaluation) -> Vec<String> {
    vec![
        variant,
        format!("{:.3}", e.score.mean_share),
        format!("{} of {}", e.score.majority, e.score.statements),
        format!("{} of {}", s.diverged(), s.params.len()),
        format!("{:.3}", mean_max_r(&s.results)),
        describe_counts(&s.kinds(), 3),
    ]
}

/// Fig. 1's points on `grid` under `settings`, not yet computed: a study's base.
pub(super) fn empty_sweep(settings: Settings, grid: Grid) -> Result<Sweep, ReproduceError> {
    let (param, params) = sweep_points("fig1", settings, grid)?;
    Ok(Sweep {
        param,
        xs: params.iter().map(|p| param.value(&p.model)).collect(),
        params,
        results: Vec::new(),
        seconds: 0.0,
    })
}

/// "0.05", "0", "0.1": f as the report writes it.
pub fn fmt_f(f: f64) -> String {
    let s = format!("{f}");
    s
}

pub(super) fn join_or(items: &[String]) -> String {
    match items.len() {
        0 => String::new(),
        1 => format!("f = {}", items[0]),
        n => format!(
            "f = {} and f = {}",
            items[..n - 1].join(", f = "),
            items[n - 1]
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn w1_of_a_shift_is_the_shift() {
        let a: Vec<f64> = (0..100).map(|i| i as f64 / 100.0).collect();
        let b: Vec<f64> = a.iter().map(|v| v + 0.25).collect();
        assert!((w1(&a, &b).unwrap() - 0.25).abs() < 1e-12);
        assert_eq!(w1(&a, &[]), None);
    }
}
