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
///
/// The work is a point's comparisons with the attractors found so far, so a grouping may be
/// given a cap ([`Attractors::with_cap`]): a point that would found one attractor more is
/// refused ([`Attractors::try_assign`]), which bounds the work by points times the cap
/// (`crate::cost`). A comparison is [`same_attractor`]'s, decided on the same numbers with
/// less work: each representative's own diameter and scale are kept, each point's computed
/// once, and the distances between the two sets computed once (both directed distances and
/// the sets' largest cross distance from one pass), since the union's diameter is the largest
/// of the two diameters and the cross distances.
#[derive(Clone, Debug)]
pub struct Attractors {
    tol: Tolerance,
    list: Vec<Attractor>,
    /// (diameter, scale) of each representative's rows, by id.
    shapes: Vec<(f64, f64)>,
    /// The most attractors (None: no cap).
    cap: Option<usize>,
    /// Scratch: the nearest distance of each row of the point being assigned.
    nearest: Vec<f64>,
}

/// (diameter, scale) of one set of rows, as [`diameter`] and [`scale`] compute them over it.
fn shape(rows: &[[f64; 4]]) -> (f64, f64) {
    (diameter(rows, &[]), scale(rows, &[]))
}

impl Attractors {
    /// An empty grouping.
    pub fn new(tol: Tolerance) -> Attractors {
        Attractors {
            tol,
            list: Vec::new(),
            shapes: Vec::new(),
            cap: None,
            nearest: Vec::new(),
        }
    }

    /// An empty grouping that forms at most `cap` attractors.
    pub fn with_cap(tol: Tolerance, cap: usize) -> Attractors {
        Attractors {
            cap: Some(cap),
            ..Attractors::new(tol)
        }
    }

    /// The most attractors it forms (None: no cap).
    pub fn cap(&self) -> Option<usize> {
        self.cap
    }

    /// Whether representative `k` and `s` (of shape `s_shape`) are one attractor: exactly
    /// [`same_attractor`]'s answer (see the type's docs for how it is computed).
    fn matches(&mut self, k: usize, s: &Signature, s_shape: (f64, f64)) -> bool {
        let a = &self.list[k].representative;
        if a.kind != s.kind {
            return false;
        }
        if a.kind == RegimeKind::Diverged {
            return true;
        }
        let (ra, rb) = (&a.rows, &s.rows);
        let (a_diameter, a_scale) = self.shapes[k];
        let (b_diameter, b_scale) = s_shape;
        // The directed distances a -> b (row minima) and b -> a (column minima), and the
        // largest cross distance, in the order `directed` and `diameter` visit the pairs.
        let (hausdorff, cross) = if ra.is_empty() || rb.is_empty() {
            let h = if ra.is_empty() && rb.is_empty() {
                0.0
            } else {
                f64::INFINITY
            };
            (h, 0.0)
        } else {
            self.nearest.clear();
            self.nearest.resize(rb.len(), f64::INFINITY);
            let (mut a_to_b, mut cross) = (0.0f64, 0.0f64);
            for p in ra {
                let mut near = f64::INFINITY;
                for (q, n) in rb.iter().zip(self.nearest.iter_mut()) {
                    let d = distance(p, q);
                    near = near.min(d);
                    *n = n.min(d);
                    cross = cross.max(d);
                }
                a_to_b = a_to_b.max(near);
            }
            let b_to_a = self.nearest.iter().fold(0.0, |m: f64, v| m.max(*v));
            (a_to_b.max(b_to_a), cross)
        };
        let scale = a_scale.max(b_scale);
        let tol = &self.tol;
        let bound = match a.kind {
            RegimeKind::Diverged => 0.0,
            RegimeKind::Periodic(_) => tol.periodic * scale,
            RegimeKind::QuasiPeriodic | RegimeKind::Chaotic => {
                tol.set_fraction * a_diameter.max(b_diameter).max(cross) + tol.periodic * scale
            }
        };
        hausdorff <= bound
    }

    /// Assigns a point; returns its attractor's id. On a grouping with a cap, a point that
    /// would found one attractor more panics: use [`Attractors::try_assign`] there.
    pub fn assign(&mut self, s: Signature) -> usize {
        self.try_assign(s)
            .expect("a grouping with a cap is fed through try_assign")
    }

    /// Assigns a point; returns its attractor's id, or None (and changes nothing) when it
    /// matches none and the grouping holds its cap of attractors already.
    pub fn try_assign(&mut self, s: Signature) -> Option<usize> {
        let s_shape = match s.kind {
            RegimeKind::QuasiPeriodic | RegimeKind::Chaotic => shape(&s.rows),
            _ => (0.0, scale(&s.rows, &[])),
        };
        for k in 0..self.list.len() {
            if self.matches(k, &s, s_shape) {
                self.list[k].count += 1;
                return Some(k);
            }
        }
        if self.cap.is_some_and(|cap| self.list.len() >= cap) {
            return None;
        }
        let id = self.list.len();
        self.list.push(Attractor {
            id,
            representative: s,
            count: 1,
        });
        self.shapes.push(s_shape);
        Some(id)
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

    /// The grouping's faster comparison decides exactly as `same_attractor` does, on sets of
    /// every kind and size, near and far (the first-match rule then gives the same ids).
    #[test]
    fn a_grouping_matches_as_same_attractor_does() {
        let tol = Tolerance::default();
        let ring = |r: f64, n: usize, shift: f64| {
            (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / n as f64 + shift;
                    [r * t.cos(), r * t.sin(), 0.1 * r, -0.2]
                })
                .collect::<Vec<_>>()
        };
        let mut sigs = Vec::new();
        for kind in [
            RegimeKind::Chaotic,
            RegimeKind::QuasiPeriodic,
            RegimeKind::Periodic(3),
        ] {
            for (r, shift) in [
                (1.0, 0.0),
                (1.02, 0.3),
                (1.2, 0.1),
                (3.0, 0.0),
                (0.001, 0.0),
            ] {
                let n = if kind == RegimeKind::Periodic(3) {
                    3
                } else {
                    64
                };
                sigs.push(Signature::new(kind, ring(r, n, shift)));
                sigs.push(Signature::new(kind, ring(r, n / 2 + 1, shift)));
            }
        }
        sigs.push(Signature::new(RegimeKind::Diverged, Vec::new()));
        sigs.push(Signature::new(RegimeKind::Diverged, Vec::new()));
        sigs.push(Signature::new(RegimeKind::Chaotic, Vec::new()));
        for a in &sigs {
            for b in &sigs {
                let mut g = Attractors::new(tol);
                g.assign(a.clone());
                let s_shape = match b.kind {
                    RegimeKind::QuasiPeriodic | RegimeKind::Chaotic => shape(&b.rows),
                    _ => (0.0, scale(&b.rows, &[])),
                };
                assert_eq!(
                    g.matches(0, b, s_shape),
                    same_attractor(a, b, &tol),
                    "{a:?} {b:?}"
                );
            }
        }
    }

    #[test]
    fn a_capped_grouping_refuses_one_attractor_more_and_keeps_counting_the_rest() {
        let p1 = |x: f64| Signature::new(RegimeKind::Periodic(1), vec![[x, 0.0, 0.0, 0.0]]);
        let mut g = Attractors::with_cap(Tolerance::default(), 2);
        assert_eq!(g.try_assign(p1(1.0)), Some(0));
        assert_eq!(g.try_assign(p1(2.0)), Some(1));
        assert_eq!(g.try_assign(p1(3.0)), None);
        assert_eq!(g.try_assign(p1(2.0)), Some(1));
        assert_eq!(g.len(), 2);
        assert_eq!(g.list()[1].count, 2);
    }
}
