//! Attractor identity: two points went to the same attractor when they have the same regime
//! and the same Poincare set within a tolerance.
//!
//! A point's Poincare set is its last Poincare rows: for a period-p orbit the last p rows (one
//! cycle: the set of its p points, in whatever phase the cycle was sampled), otherwise the last
//! [`SET_ROWS`] rows (a sample of the torus section or the chaotic set). Sets are compared by
//! their Hausdorff distance in (X, X', Y, Y'):
//! - periodic: at most `periodic` times the orbit's scale (max |component|, at least 1): a
//!   converged cycle repeats to the period test's 1e-5, so 1e-3 separates coexisting cycles
//!   and joins two samplings of one;
//! - quasi-periodic and chaotic: at most `set_fraction` of the union's diameter plus the
//!   periodic bound: two samples of one invariant set interleave along it, so every point of
//!   one has a neighbour of the other within a fraction of the set's size, while a distinct
//!   attractor lies apart. This is a heuristic: two attractors that overlap in the Poincare
//!   section closer than that fraction are one attractor here.
//!
//! All diverged points are one "attractor" (escape to infinity).

use rotorsweep_kernel::{PointResult, RegimeKind, Status};

/// Rows of a non-periodic point's Poincare set.
pub const SET_ROWS: usize = 64;

/// The tolerances of [`same_attractor`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Periodic sets: Hausdorff distance over the orbit's scale (max |component|, at least 1).
    pub periodic: f64,
    /// Quasi-periodic and chaotic sets: Hausdorff distance over the union's diameter.
    pub set_fraction: f64,
}

impl Default for Tolerance {
    /// 1e-3 for cycles, a tenth of the set's diameter for the others.
    fn default() -> Self {
        Tolerance {
            periodic: 1e-3,
            set_fraction: 0.1,
        }
    }
}

/// What identifies a point's attractor: its regime and its Poincare set.
#[derive(Clone, Debug, PartialEq)]
pub struct Signature {
    kind: RegimeKind,
    rows: Vec<[f64; 4]>,
}

impl Signature {
    /// The signature of a computed point.
    pub fn of(r: &PointResult) -> Signature {
        let kind = match r.status {
            Status::Diverged { .. } => RegimeKind::Diverged,
            Status::Ok => r.regime.kind,
        };
        let n = r.poincare.len();
        let take = match kind {
            RegimeKind::Diverged => 0,
            RegimeKind::Periodic(p) => p.min(n),
            _ => SET_ROWS.min(n),
        };
        let rows = (n - take..n).map(|i| r.poincare.row(i)).collect();
        Signature { kind, rows }
    }

    /// A signature from its parts (rows as (X, X', Y, Y')).
    pub fn new(kind: RegimeKind, rows: Vec<[f64; 4]>) -> Signature {
        Signature { kind, rows }
    }

    /// The regime.
    pub fn kind(&self) -> RegimeKind {
        self.kind
    }

    /// The Poincare set, (X, X', Y, Y') rows.
    pub fn rows(&self) -> &[[f64; 4]] {
        &self.rows
    }

    /// True when every row of `other` lies near this set (the directed half of
    /// [`same_attractor`]'s distance, with this set's bound): `other`'s attractor is part of
    /// this one, as when two attractors merge into one that covers both. Diverged covers only
    /// diverged.
    pub fn covers(&self, other: &Signature, tol: &Tolerance) -> bool {
        match (self.kind, other.kind) {
            (RegimeKind::Diverged, k) | (k, RegimeKind::Diverged) => {
                k == RegimeKind::Diverged && self.kind == other.kind
            }
            _ if self.rows.is_empty() || other.rows.is_empty() => false,
            _ => {
                directed(&other.rows, &self.rows) <= bound(self.kind, &self.rows, &other.rows, tol)
            }
        }
    }
}

fn distance(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The larger of the two directed distances: every row of one set to its nearest row of the
/// other. Infinite when exactly one set is empty.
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

/// The distance within which two sets of regime `kind` are one.
fn bound(kind: RegimeKind, a: &[[f64; 4]], b: &[[f64; 4]], tol: &Tolerance) -> f64 {
    match kind {
        RegimeKind::Diverged => 0.0,
        RegimeKind::Periodic(_) => tol.periodic * scale(a, b),
        RegimeKind::QuasiPeriodic | RegimeKind::Chaotic => {
            tol.set_fraction * diameter(a, b) + tol.periodic * scale(a, b)
        }
    }
}

fn scale(a: &[[f64; 4]], b: &[[f64; 4]]) -> f64 {
    a.iter()
        .chain(b)
        .flat_map(|r| r.iter())
        .fold(1.0f64, |m, v| m.max(v.abs()))
}

fn diameter(a: &[[f64; 4]], b: &[[f64; 4]]) -> f64 {
    let all: Vec<&[f64; 4]> = a.iter().chain(b).collect();
    let mut d = 0.0f64;
    for (i, p) in all.iter().enumerate() {
        for q in &all[i + 1..] {
            d = d.max(distance(p, q));
        }
    }
    d
}

/// True when `a` and `b` have the same regime and the same Poincare set within `tol` (see the
/// module docs for the distances).
pub fn same_attractor(a: &Signature, b: &Signature, tol: &Tolerance) -> bool {
    if a.kind != b.kind {
        return false;
    }
    if a.kind == RegimeKind::Diverged {
        return true;
    }
    // A NaN distance (never from a stored result: their rows are finite) is not a match.
    hausdorff(&a.rows, &b.rows) <= bound(a.kind, &a.rows, &b.rows, tol)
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

/// The distance [`same_attractor`] decides on, for two signatures of the same bounded regime
/// (None when the regimes differ or both diverged: there is no set distance to weigh).
pub fn set_distance(a: &Signature, b: &Signature, tol: &Tolerance) -> Option<SetDistance> {
    if a.kind != b.kind || a.kind == RegimeKind::Diverged {
        return None;
    }
    Some(SetDistance {
        hausdorff: hausdorff(&a.rows, &b.rows),
        bound: bound(a.kind, &a.rows, &b.rows, tol),
    })
}

/// One attractor of a grouping: the signature of its first point (its representative) and how
/// many points went to it.
#[derive(Clone, Debug, PartialEq)]
pub struct Attractor {
    /// Its number in the grouping, 0-based in order of discovery.
    pub id: usize,
    /// The first point's signature.
    pub representative: Signature,
    /// Points assigned to it.
    pub count: u64,
}

/// Points grouped into attractors: each point joins the first attractor (in discovery order)
/// whose representative it matches, or founds a new one. Deterministic for a given order of
/// points (callers feed them in index order), and memory in the number of attractors, not of
/// points, so a map of any size streams through it.
#[derive(Clone, Debug)]
pub struct Attractors {
    tol: Tolerance,
    list: Vec<Attractor>,
}

impl Attractors {
    /// An empty grouping.
    pub fn new(tol: Tolerance) -> Attractors {
        Attractors {
            tol,
            list: Vec::new(),
        }
    }

    /// Assigns a point; returns its attractor's id.
    pub fn assign(&mut self, s: Signature) -> usize {
        if let Some(a) = self
            .list
            .iter_mut()
            .find(|a| same_attractor(&a.representative, &s, &self.tol))
        {
            a.count += 1;
            return a.id;
        }
        let id = self.list.len();
        self.list.push(Attractor {
            id,
            representative: s,
            count: 1,
        });
        id
    }

    /// The attractors found, in discovery order.
    pub fn list(&self) -> &[Attractor] {
        &self.list
    }

    /// How many attractors.
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// True before any point.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_distance_decides_as_same_attractor_does() {
        let tol = Tolerance::default();
        let p1 = |x: f64| Signature::new(RegimeKind::Periodic(1), vec![[x, 0.0, 0.0, 0.0]]);
        let near = set_distance(&p1(1.0), &p1(1.0005), &tol).unwrap();
        assert!((near.hausdorff - 0.0005).abs() < 1e-12 && near.bound == 1e-3 * 1.0005);
        assert!(near.ratio() <= 1.0 && same_attractor(&p1(1.0), &p1(1.0005), &tol));
        let far = set_distance(&p1(1.0), &p1(1.1), &tol).unwrap();
        assert!(far.ratio() > 1.0 && !same_attractor(&p1(1.0), &p1(1.1), &tol));
        let chaos = Signature::new(RegimeKind::Chaotic, vec![[1.0, 0.0, 0.0, 0.0]]);
        assert_eq!(set_distance(&p1(1.0), &chaos, &tol), None);
        let gone = Signature::new(RegimeKind::Diverged, Vec::new());
        assert_eq!(set_distance(&gone, &gone, &tol), None);
    }
}
