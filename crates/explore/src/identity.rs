//! Attractor identity: two points went to the same attractor when their Poincare sets lie
//! within a distance derived from the sets themselves. The regime kind is a label of a group
//! (its members' most common kind), never part of its identity: a cycle still settling and the
//! same cycle settled, or a torus whose Lyapunov exponent flickers around the chaos threshold,
//! are one attractor.
//!
//! A point's Poincare set is its last [`SET_ROWS`] rows (fewer if it kept fewer), whatever its
//! regime: a converged period-p cycle's rows are its p points repeated, a torus section's or a
//! chaotic set's a sample of it. Sets are compared by their Hausdorff distance in
//! (X, X', Y, Y').
//!
//! # The threshold
//!
//! Each set carries its own **tolerance**, an estimate of its Hausdorff distance from the
//! attractor it samples (the set K it would tend to if run for ever): the larger of
//! - its **drift**: the Hausdorff distance between the first and the second half of its rows.
//!   A set still converging changes over its own window, and its older half lies farther from
//!   K than its newer one; a settled set's halves differ only by their sampling;
//! - its **sampling scale**: the largest distance from one of its rows to the nearest other
//!   row. For a settled cycle that is the distance between a cycle point and its return one
//!   cycle later (near zero); for a torus or chaotic sample it is the gap between samples, and
//!   every point of K lies within about half a gap of the sample (its covering radius).
//!
//! Two sets A and B are one attractor when d_H(A, B) <= tol(A) + tol(B) + [`Tolerance::floor`]
//! times the orbit's scale (max |component| of both, at least 1). By the triangle inequality
//! d_H(A, B) <= d_H(A, K) + d_H(K, B) when both sample K, and each term is what the set's
//! tolerance estimates; the floor (1e-6, below the period test's 1e-5) covers two computations
//! of one exactly settled cycle, whose tolerances are rounding. The calibration is tested on the
//! kernel's own orbits (`crates/explore/tests/identity.rs`): two halves of one long run are always one
//! attractor, coexisting and neighbouring attractors are not, and members of one group run far
//! longer end within the threshold of each other. What the rule cannot do: separate two
//! attractors closer than their own sampling (two chaotic sets interleaved within their sample
//! gap are one here), or join two samples of one set still far from it (a transient longer than
//! the window: converge first, `rotorsweep_kernel`'s convergence mode).
//!
//! # Sets cut to fewer rows
//!
//! A basin map of many points cannot hold 64 rows a point within its memory budget
//! (`crate::cost::plan`), so it keeps each point's last r rows (r at least [`MIN_SET_ROWS`]),
//! [`Signature::kept`]. The tolerance of such a cut set C of the window W (its 64 rows) is
//! derived from the whole window, not from C's own rows: C is part of W, so
//! d_H(C, W) is the directed distance from W to C (the window's **coverage** by the kept
//! rows), and by the triangle inequality d_H(C, K) <= d_H(W, K) + d_H(W, C): the window's
//! tolerance (its drift and sampling scale over all 64 rows) plus its coverage. Its own rows
//! would give worse terms: the drift of two halves of 8 rows misses a transient slower than 8
//! periods, and the nearest other row of a period-p cycle cut to fewer than 2p rows is another
//! point of the cycle. A settled cycle of period at most 16 cut to 16 rows or more keeps all
//! its points, so its coverage is its return distance (rounding); a torus or chaotic sample
//! cut to r rows has a coverage near the gap of an r-point sample, so two cut samples of one
//! set are still one attractor, and attractors closer than that gap are no longer told apart
//! (the price of the budget). Tested in `crates/explore/tests/identity.rs`: the README's
//! basins example groups the same from 16 rows as from 64.
//!
//! # Unconverged points
//!
//! A point of the kernel's convergence mode (`numerics.converge`) that reached its cap before
//! its Poincare set stopped changing is still on its transient: its rows say where it was, not
//! which attractor it goes to. Such a point is [`Signature::is_unconverged`]; the summaries
//! (`crate::summary`) leave it out of every grouping and count it apart (`unconverged`), so it
//! is neither merged with an attractor nor split off as one of its own. A point of the fixed
//! discard has no such outcome and is grouped as it always was.
//!
//! The grouping of many sets into attractors is `crate::grouping`'s.
//!
//! All diverged points are one "attractor" (escape to infinity); points without rows are one
//! other.

use rotorsweep_kernel::{PointResult, RegimeKind, Status};

/// True for a computed point of the convergence mode that reached its cap unconverged (module
/// docs, "Unconverged points"); a diverged point is diverged whatever its phase said. What
/// [`Signature::is_unconverged`] says, for the callers that hold no signature (refinement,
/// `/boundaries`).
pub fn is_unconverged(r: &PointResult) -> bool {
    !matches!(r.status, Status::Diverged { .. })
        && r.regime.kind != RegimeKind::Diverged
        && r.convergence.is_some_and(|c| !c.converged)
}

/// Rows of a point's Poincare set (its last ones).
pub const SET_ROWS: usize = 64;

/// The fewest rows a set may be cut to ([`Signature::kept`], a large basin map's sets): every
/// cycle the regime test can name (period at most `rotorsweep_kernel::regime::MAX_PERIOD`,
/// 16) still has each of its points among 16 consecutive rows, so a settled cycle cut to them
/// keeps a tolerance of rounding (its window's coverage by the kept rows is its return
/// distance).
pub const MIN_SET_ROWS: usize = 16;

/// The constants of the identity threshold (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Added to the two sets' tolerances, times the orbit's scale: two computations of one
    /// settled cycle.
    pub floor: f64,
    /// A set's sampling scale counts this many times in its tolerance.
    pub sampling: f64,
}

impl Default for Tolerance {
    /// A floor of 1e-6 of the scale, the sampling scale once.
    fn default() -> Self {
        Tolerance {
            floor: 1e-6,
            sampling: 1.0,
        }
    }
}

/// What identifies a point's attractor: its Poincare set (and its regime, as a label).
#[derive(Clone, Debug, PartialEq)]
pub struct Signature {
    pub(crate) kind: RegimeKind,
    pub(crate) rows: Vec<[f64; 4]>,
    /// For a set cut from a longer window ([`Signature::kept`]): what its tolerance is
    /// derived from. None: from its own rows.
    pub(crate) window: Option<Window>,
    /// The point ran the convergence mode and reached its cap (or diverged) before its set
    /// stopped changing: its rows are a transient's (module docs, "Unconverged points").
    pub(crate) unconverged: bool,
}

/// What a set cut from a longer window keeps of that window for its tolerance (module docs,
/// "Sets cut to fewer rows").
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Window {
    /// The window's drift (between its halves).
    drift: f64,
    /// The window's sampling scale.
    sampling: f64,
    /// The directed distance from the window's rows to the kept ones.
    coverage: f64,
}

impl Signature {
    /// The signature of a computed point: its last [`SET_ROWS`] rows (none if it diverged).
    pub fn of(r: &PointResult) -> Signature {
        let kind = match r.status {
            Status::Diverged { .. } => RegimeKind::Diverged,
            Status::Ok => r.regime.kind,
        };
        let n = r.poincare.len();
        let take = match kind {
            RegimeKind::Diverged => 0,
            _ => SET_ROWS.min(n),
        };
        let rows = (n - take..n).map(|i| r.poincare.row(i)).collect();
        Signature {
            kind,
            rows,
            window: None,
            unconverged: is_unconverged(r),
        }
    }

    /// True for a point of the convergence mode that did not converge (module docs,
    /// "Unconverged points"): the summaries count it apart and never group it.
    pub fn is_unconverged(&self) -> bool {
        self.unconverged
    }

    /// The signature of a computed point holding only the last `rows` rows of its
    /// [`Signature::of`] set (at least one; all of them when it has no more), its tolerance
    /// derived from the whole window (module docs, "Sets cut to fewer rows"). A large basin
    /// map keeps sets cut so (`crate::cost::plan`), at least [`MIN_SET_ROWS`] rows each.
    pub fn kept(r: &PointResult, rows: usize) -> Signature {
        Signature::of(r).cut(rows)
    }

    /// This set cut to its last `rows` rows (at least one), its tolerance derived from the
    /// whole of it; itself if it has no more rows or is already cut.
    pub fn cut(self, rows: usize) -> Signature {
        let rows = rows.max(1);
        if self.rows.len() <= rows || self.window.is_some() {
            return self;
        }
        let (drift, sampling) = spread(&self.rows);
        let kept = self.rows[self.rows.len() - rows..].to_vec();
        let coverage = directed(&self.rows, &kept);
        Signature {
            kind: self.kind,
            rows: kept,
            window: Some(Window {
                drift,
                sampling,
                coverage,
            }),
            unconverged: self.unconverged,
        }
    }

    /// A signature from its parts (rows as (X, X', Y, Y')).
    pub fn new(kind: RegimeKind, rows: Vec<[f64; 4]>) -> Signature {
        Signature {
            kind,
            rows,
            window: None,
            unconverged: false,
        }
    }

    /// The regime (a label: identity does not depend on it).
    pub fn kind(&self) -> RegimeKind {
        self.kind
    }

    /// The Poincare set, (X, X', Y, Y') rows.
    pub fn rows(&self) -> &[[f64; 4]] {
        &self.rows
    }

    /// The set's own tolerance (module docs): the larger of its drift and its sampling scale
    /// times `tol.sampling`. 0 without rows.
    pub fn tolerance(&self, tol: &Tolerance) -> f64 {
        Shape::of(self, tol).tolerance
    }

    /// True when every row of `other` lies within the identity threshold of this set (the
    /// directed half of [`same_attractor`]'s test): `other`'s attractor is part of this one,
    /// as when two attractors merge into one that covers both. Diverged covers only diverged.
    pub fn covers(&self, other: &Signature, tol: &Tolerance) -> bool {
        match (self.class(), other.class()) {
            (Class::Diverged, Class::Diverged) => true,
            (Class::Rows, Class::Rows) => {
                let (a, b) = (Shape::of(self, tol), Shape::of(other, tol));
                directed_within(&other.rows, &self.rows, threshold(&a, &b, tol))
            }
            _ => false,
        }
    }

    pub(crate) fn class(&self) -> Class {
        if self.kind == RegimeKind::Diverged {
            Class::Diverged
        } else if self.rows.is_empty() {
            Class::Empty
        } else {
            Class::Rows
        }
    }
}

/// What kind of set a signature is, for grouping: diverged points are one attractor, points
/// without rows another, and sets of rows are compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Class {
    Diverged,
    Empty,
    Rows,
}

fn distance(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The larger of the two directed distances. Infinite when exactly one set is empty.
fn hausdorff(a: &[[f64; 4]], b: &[[f64; 4]]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return if a.is_empty() && b.is_empty() {
            0.0
        } else {
            f64::INFINITY
        };
    }
    directed(a, b).max(directed(b, a))
}

/// The largest distance from a row of `from` to its nearest row of `to`.
fn directed(from: &[[f64; 4]], to: &[[f64; 4]]) -> f64 {
    from.iter()
        .map(|p| {
            to.iter()
                .map(|q| distance(p, q))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// Whether every row of `from` has a row of `to` within `bound` (the directed distance is at
/// most `bound`), stopping at the first row that has none. A NaN is never within.
pub(crate) fn directed_within(from: &[[f64; 4]], to: &[[f64; 4]], bound: f64) -> bool {
    from.iter()
        .all(|p| to.iter().any(|q| distance(p, q) <= bound))
}

/// A set's drift (the Hausdorff distance between its halves) and its sampling scale (its
/// largest nearest-neighbour distance), module docs.
fn spread(rows: &[[f64; 4]]) -> (f64, f64) {
    // The sampling scale: each row's nearest other row, one distance a pair.
    let mut nearest = vec![f64::INFINITY; rows.len()];
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            let d = distance(&rows[i], &rows[j]);
            nearest[i] = nearest[i].min(d);
            nearest[j] = nearest[j].min(d);
        }
    }
    let sampling = if rows.len() < 2 {
        0.0
    } else {
        nearest.iter().fold(0.0f64, |m, &d| m.max(d))
    };
    let half = rows.len() / 2;
    let drift = if half == 0 {
        0.0
    } else {
        hausdorff(&rows[..half], &rows[half..])
    };
    (drift, sampling)
}

/// What the grouping keeps of a set besides its rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Shape {
    /// Per coordinate, the smallest and the largest value over the rows.
    pub(crate) lo: [f64; 4],
    pub(crate) hi: [f64; 4],
    /// max |component|, at least 1.
    pub(crate) scale: f64,
    /// The set's own tolerance (module docs).
    pub(crate) tolerance: f64,
}

impl Shape {
    pub(crate) fn of(s: &Signature, tol: &Tolerance) -> Shape {
        let rows = &s.rows;
        let mut lo = [f64::INFINITY; 4];
        let mut hi = [f64::NEG_INFINITY; 4];
        let mut scale = 1.0f64;
        for r in rows {
            for c in 0..4 {
                lo[c] = lo[c].min(r[c]);
                hi[c] = hi[c].max(r[c]);
                scale = scale.max(r[c].abs());
            }
        }
        let tolerance = match s.window {
            // The window's tolerance, plus how far the window lies from the rows kept.
            Some(w) => w.drift.max(tol.sampling * w.sampling) + w.coverage,
            None => {
                let (drift, sampling) = spread(rows);
                drift.max(tol.sampling * sampling)
            }
        };
        Shape {
            lo,
            hi,
            scale,
            tolerance,
        }
    }

    /// Whether two sets' bounding boxes allow a Hausdorff distance within `bound` (a
    /// necessary condition: each bound of a box moves by at most that distance).
    pub(crate) fn boxes_within(&self, other: &Shape, bound: f64) -> bool {
        (0..4).all(|c| {
            (self.lo[c] - other.lo[c]).abs() <= bound && (self.hi[c] - other.hi[c]).abs() <= bound
        })
    }
}

/// The identity threshold of two sets (module docs).
pub(crate) fn threshold(a: &Shape, b: &Shape, tol: &Tolerance) -> f64 {
    a.tolerance + b.tolerance + tol.floor * a.scale.max(b.scale)
}

/// True when `a` and `b` are one attractor: both diverged, both without rows, or sets within
/// the identity threshold of each other (module docs). The regimes are not compared.
pub fn same_attractor(a: &Signature, b: &Signature, tol: &Tolerance) -> bool {
    match (a.class(), b.class()) {
        (Class::Rows, Class::Rows) => {
            let bound = threshold(&Shape::of(a, tol), &Shape::of(b, tol), tol);
            directed_within(&a.rows, &b.rows, bound) && directed_within(&b.rows, &a.rows, bound)
        }
        (x, y) => x == y,
    }
}

/// How far apart two points' Poincare sets are, beside the distance within which
/// [`same_attractor`] calls them one: the evidence behind a match or a mismatch, so that a
/// report can say how near two branches came to differing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetDistance {
    /// The Hausdorff distance between the two sets in (X, X', Y, Y').
    pub hausdorff: f64,
    /// The largest distance at which they are one attractor (module docs).
    pub bound: f64,
}

impl SetDistance {
    /// `hausdorff / bound`: at most 1 for one attractor.
    pub fn ratio(&self) -> f64 {
        self.hausdorff / self.bound
    }
}

/// The distance [`same_attractor`] decides on, for two signatures with rows (None when either
/// diverged or has none: there is no set distance to weigh).
pub fn set_distance(a: &Signature, b: &Signature, tol: &Tolerance) -> Option<SetDistance> {
    if a.class() != Class::Rows || b.class() != Class::Rows {
        return None;
    }
    Some(SetDistance {
        hausdorff: hausdorff(&a.rows, &b.rows),
        bound: threshold(&Shape::of(a, tol), &Shape::of(b, tol), tol),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p1(x: f64) -> Signature {
        Signature::new(RegimeKind::Periodic(1), vec![[x, 0.0, 0.0, 0.0]])
    }

    #[test]
    fn set_distance_decides_as_same_attractor_does() {
        let tol = Tolerance::default();
        // Single rows: no drift, no sampling scale: the floor alone.
        let near = set_distance(&p1(1.0), &p1(1.0 + 5e-7), &tol).unwrap();
        assert!(near.ratio() <= 1.0 && same_attractor(&p1(1.0), &p1(1.0 + 5e-7), &tol));
        let far = set_distance(&p1(1.0), &p1(1.0001), &tol).unwrap();
        assert!(far.ratio() > 1.0 && !same_attractor(&p1(1.0), &p1(1.0001), &tol));
        // The regime is a label: a chaotic-labelled copy of the same row is the same set.
        let chaos = Signature::new(RegimeKind::Chaotic, vec![[1.0, 0.0, 0.0, 0.0]]);
        assert!(same_attractor(&p1(1.0), &chaos, &tol));
        let gone = Signature::new(RegimeKind::Diverged, Vec::new());
        assert_eq!(set_distance(&gone, &gone, &tol), None);
        assert!(same_attractor(&gone, &gone, &tol) && !same_attractor(&gone, &p1(0.0), &tol));
    }

    #[test]
    fn a_set_tolerance_is_its_drift_or_its_sampling_scale() {
        let tol = Tolerance::default();
        // A torus section sampled by a rotation (golden angle): 128 rows of one run, its
        // first and its last 64 two sets of one attractor.
        let w = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let rotation = |r: f64, from: usize| -> Vec<[f64; 4]> {
            (from..from + 64)
                .map(|k| {
                    let t = w * k as f64;
                    [r * t.cos(), r * t.sin(), 0.1 * r, -0.2]
                })
                .collect()
        };
        let (a, b) = (
            Signature::new(RegimeKind::QuasiPeriodic, rotation(1.0, 0)),
            Signature::new(RegimeKind::QuasiPeriodic, rotation(1.0, 64)),
        );
        // Its tolerance is the larger of its drift and twice its sampling scale, computed
        // here the naive way.
        let rows = a.rows();
        let nearest = (0..64)
            .map(|i| {
                (0..64)
                    .filter(|&j| j != i)
                    .map(|j| distance(&rows[i], &rows[j]))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0f64, f64::max);
        let drift = hausdorff(&rows[..32], &rows[32..]);
        assert_eq!(a.tolerance(&tol), drift.max(nearest));
        assert!(
            a.tolerance(&tol) < 0.5,
            "a fraction of the ring's radius: {}",
            a.tolerance(&tol)
        );
        assert!(same_attractor(&a, &b, &tol));
        // A ring a third larger is another attractor; one a tenth larger is not told apart
        // from 64 samples (the rule's limit: within the sampling scale, 0.13 here).
        let near = Signature::new(RegimeKind::QuasiPeriodic, rotation(1.1, 64));
        assert!(same_attractor(&a, &near, &tol));
        for r in [2.0, 1.33] {
            let other = Signature::new(RegimeKind::QuasiPeriodic, rotation(r, 64));
            assert!(!same_attractor(&a, &other, &tol), "r = {r}");
        }
        // A cycle still converging: its first half lies farther out than its second.
        let settling: Vec<[f64; 4]> = (0..64)
            .map(|i| [1.0 + 0.1 * 0.9f64.powi(i), 0.0, 0.0, 0.0])
            .collect();
        let drift = hausdorff(&settling[..32], &settling[32..]);
        let s = Signature::new(RegimeKind::Periodic(1), settling);
        assert!((s.tolerance(&tol) - drift).abs() < 1e-15 && drift > 0.05);
    }

    #[test]
    fn a_cut_set_keeps_its_windows_tolerance_and_its_coverage() {
        let tol = Tolerance::default();
        // A settled period-16 cycle, 64 rows: cut to 16 rows it keeps every cycle point, so
        // its tolerance stays rounding (its own 16 rows would have a sampling scale of a
        // cycle step: each point appears once).
        let cycle: Vec<[f64; 4]> = (0..64)
            .map(|i| {
                let t = (i % 16) as f64 * std::f64::consts::TAU / 16.0;
                [t.cos(), t.sin(), 0.5, 0.0]
            })
            .collect();
        let full = Signature::new(RegimeKind::Periodic(16), cycle.clone());
        let cut = full.clone().cut(MIN_SET_ROWS);
        assert_eq!(cut.rows().len(), 16);
        assert_eq!(cut.rows(), &cycle[48..]);
        assert!(cut.tolerance(&tol) < 1e-12, "{}", cut.tolerance(&tol));
        assert!(same_attractor(&full, &cut, &tol));
        let own = Signature::new(RegimeKind::Periodic(16), cycle[48..].to_vec());
        assert!(own.tolerance(&tol) > 0.3, "{}", own.tolerance(&tol));
        // Cutting to the whole set, or twice, changes nothing.
        assert_eq!(full.clone().cut(64), full);
        assert_eq!(cut.clone().cut(8), cut);
        // A torus sample (golden-angle rotation) cut to 16 rows: the window's tolerance plus
        // the coverage, computed here the naive way; two cuts of one run are one attractor.
        // The price of 16 rows: the coverage is 0.27 of the radius (against a sampling scale
        // of 0.13 for 64 rows), so a ring twice as large is no longer told apart (thresholds
        // 0.4 and 0.8 of a unit radius); one three times as large still is.
        let w = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let ring = |r: f64, from: usize| -> Signature {
            Signature::new(
                RegimeKind::QuasiPeriodic,
                (from..from + 64)
                    .map(|k| {
                        let t = w * k as f64;
                        [r * t.cos(), r * t.sin(), 0.0, 0.0]
                    })
                    .collect(),
            )
        };
        let a = ring(1.0, 0);
        let a16 = a.clone().cut(16);
        let coverage = directed(a.rows(), a16.rows());
        assert_eq!(a16.tolerance(&tol), a.tolerance(&tol) + coverage);
        assert!(same_attractor(&a16, &ring(1.0, 64).cut(16), &tol));
        assert!(same_attractor(&a16, &ring(1.0, 64), &tol));
        assert!(coverage > 0.2 && coverage < 0.3, "{coverage}");
        assert!(same_attractor(&a16, &ring(2.0, 64).cut(16), &tol));
        assert!(!same_attractor(&a16, &ring(3.0, 64).cut(16), &tol));
    }
}
