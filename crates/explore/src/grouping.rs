//! The grouping of points into attractors: the connected components of
//! [`same_attractor`] over a whole set of Poincare sets.
//!
//! [`Attractors`] collects signatures and groups them at the end: the groups are the connected
//! components of the relation "one attractor" over all the sets (single linkage), found by one
//! pass in a canonical order of the sets (sorted by their bounding boxes, then their rows), so
//! that the same sets fed in any order, from any number of workers, give the same groups, ids
//! and representatives. A set's bounding box moves by at most the Hausdorff distance (each
//! coordinate's minimum and maximum over a set are 1-Lipschitz in it), so a bounding box test
//! rules a pair out without its distances; a group is tested member by member (the most
//! recent first, the likeliest to be near in the canonical order) only until one member is
//! near. The pass is capped (`Attractors::with_cap`): at most `cap` groups, and at most `cap`
//! pair tests a set, so its work is within `crate::cost`'s model whatever the sets are.
//!
//! Exact single linkage has a known weakness: a chain of sets each near the next joins two
//! attractors at its ends. Sets of points still far from their attractor are such chains;
//! their own tolerances (their drift) keep them from joining what they are not near.

use rotorsweep_kernel::RegimeKind;

use crate::identity::{
    directed_within, same_attractor, set_distance, threshold, Class, Shape, Signature, Tolerance,
};

/// One attractor of a grouping.
#[derive(Clone, Debug, PartialEq)]
pub struct Attractor {
    /// Its number in the grouping, 0-based, in the canonical order of the sets (the group of
    /// the first set in that order is 0).
    pub id: usize,
    /// Its members' most common regime (ties to the one that sorts first: period-1, ...,
    /// period-16, quasi-periodic, chaotic, diverged): a label, not its identity.
    pub kind: RegimeKind,
    /// Its first member in the canonical order.
    pub representative: Signature,
    /// Points assigned to it.
    pub count: u64,
}

/// A grouping that would pass its cap (`Attractors::with_cap`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooManyAttractors {
    /// The cap.
    pub cap: usize,
}

/// The outcome of a grouping: each set's attractor, in the order the sets were pushed, and the
/// attractors by id.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Grouping {
    /// The attractor of the i-th set pushed.
    pub ids: Vec<usize>,
    /// The attractors, by id.
    pub attractors: Vec<Attractor>,
}

impl Grouping {
    /// The attractor `s` belongs to, if any: the one with a member within the identity
    /// threshold of `s`, the nearest such member's if several are (None for a set near none).
    /// `members` are the grouped sets in push order (the grouping keeps no copy).
    pub fn which(&self, members: &[Signature], s: &Signature, tol: &Tolerance) -> Option<usize> {
        let mut best: Option<(f64, usize)> = None;
        for (m, &id) in members.iter().zip(&self.ids) {
            if !same_attractor(m, s, tol) {
                continue;
            }
            let d = set_distance(m, s, tol).map_or(0.0, |d| d.hausdorff);
            if best.is_none_or(|(bd, bid)| d < bd || (d == bd && id < bid)) {
                best = Some((d, id));
            }
        }
        best.map(|(_, id)| id)
    }
}

/// Sets collected for grouping ([`Attractors::push`]), grouped at the end
/// ([`Attractors::finish`]) into the connected components of [`same_attractor`], whatever the
/// order they came in (module docs).
#[derive(Clone, Debug)]
pub struct Attractors {
    tol: Tolerance,
    sets: Vec<Signature>,
    /// The most attractors, and the most pair tests a set (None: no cap).
    cap: Option<usize>,
}

/// Disjoint sets over positions, the smaller root the representative (so that the root of a
/// group is its first member in the canonical order).
struct UnionFind(Vec<usize>);

impl UnionFind {
    fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }

    fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        let (lo, hi) = (a.min(b), a.max(b));
        self.0[hi] = lo;
    }
}

/// The canonical order of two sets: class, bounding box, then rows (total order on the bits,
/// so that only equal sets tie, and equal sets are interchangeable).
fn canonical(a: (&Signature, &Shape), b: (&Signature, &Shape)) -> std::cmp::Ordering {
    let key = |s: &Shape| {
        [
            s.lo[0], s.lo[1], s.lo[2], s.lo[3], s.hi[0], s.hi[1], s.hi[2], s.hi[3],
        ]
    };
    a.0.class()
        .cmp(&b.0.class())
        .then_with(|| {
            key(a.1)
                .iter()
                .zip(key(b.1).iter())
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .then_with(|| a.0.rows.len().cmp(&b.0.rows.len()))
        .then_with(|| {
            a.0.rows
                .iter()
                .flatten()
                .zip(b.0.rows.iter().flatten())
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .then_with(|| kind_order(a.0.kind).cmp(&kind_order(b.0.kind)))
}

/// Period-1 .. period-16, quasi-periodic, chaotic, diverged.
fn kind_order(k: RegimeKind) -> usize {
    match k {
        RegimeKind::Periodic(p) => p,
        RegimeKind::QuasiPeriodic => usize::MAX - 2,
        RegimeKind::Chaotic => usize::MAX - 1,
        RegimeKind::Diverged => usize::MAX,
    }
}

impl Attractors {
    /// An empty collection.
    pub fn new(tol: Tolerance) -> Attractors {
        Attractors {
            tol,
            sets: Vec::new(),
            cap: None,
        }
    }

    /// An empty collection whose grouping forms at most `cap` attractors (at any stage of the
    /// canonical pass) and makes at most `cap` pair tests a set.
    pub fn with_cap(tol: Tolerance, cap: usize) -> Attractors {
        Attractors {
            cap: Some(cap),
            ..Attractors::new(tol)
        }
    }

    /// The cap (None: none).
    pub fn cap(&self) -> Option<usize> {
        self.cap
    }

    /// Adds a set.
    pub fn push(&mut self, s: Signature) {
        self.sets.push(s);
    }

    /// The sets pushed, in order.
    pub fn sets(&self) -> &[Signature] {
        &self.sets
    }

    /// How many sets.
    pub fn len(&self) -> usize {
        self.sets.len()
    }

    /// True before any set.
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }

    /// Groups the sets (module docs). Err when the grouping would pass its cap.
    pub fn finish(&self) -> Result<Grouping, TooManyAttractors> {
        self.finish_until(&|| false)
            .map(|g| g.expect("a grouping never stopped finishes"))
    }

    /// [`Attractors::finish`], asking `stop` before each set's shape and each set's pass:
    /// Ok(None) as soon as it says true (a server's client went away).
    pub fn finish_until(
        &self,
        stop: &dyn Fn() -> bool,
    ) -> Result<Option<Grouping>, TooManyAttractors> {
        group(&self.sets, &self.tol, self.cap, stop)
    }

    /// Groups `sets` without a cap.
    pub fn group(sets: &[Signature], tol: &Tolerance) -> Grouping {
        group(sets, tol, None, &|| false)
            .ok()
            .flatten()
            .expect("a grouping without a cap, never stopped, finishes")
    }
}

fn group(
    sets: &[Signature],
    tol: &Tolerance,
    cap: Option<usize>,
    stop: &dyn Fn() -> bool,
) -> Result<Option<Grouping>, TooManyAttractors> {
    let limit = cap.unwrap_or(usize::MAX);
    let too_many = || TooManyAttractors {
        cap: cap.unwrap_or(usize::MAX),
    };
    let mut shapes: Vec<Shape> = Vec::with_capacity(sets.len());
    for s in sets {
        if stop() {
            return Ok(None);
        }
        shapes.push(Shape::of(s, tol));
    }
    let mut order: Vec<usize> = (0..sets.len()).collect();
    order.sort_by(|&a, &b| canonical((&sets[a], &shapes[a]), (&sets[b], &shapes[b])));
    // Positions in the canonical order from here on.
    let mut uf = UnionFind((0..sets.len()).collect());
    // The live groups: their members (positions, ascending) and, for a test of the whole
    // group, the range of each bound of their boxes and the largest tolerance and scale.
    struct Live {
        members: Vec<usize>,
        /// Per coordinate: (smallest, largest) of the members' lower bounds, and of their
        /// upper bounds.
        lo: [(f64, f64); 4],
        hi: [(f64, f64); 4],
        tolerance: f64,
        scale: f64,
    }
    let mut live: Vec<Live> = Vec::new();
    for (pos, &i) in order.iter().enumerate() {
        if stop() {
            return Ok(None);
        }
        let (s, sh) = (&sets[i], &shapes[i]);
        let mut linked: Vec<usize> = Vec::new(); // indices into `live`
        let mut tests = 0usize;
        for (g, group) in live.iter().enumerate() {
            let first = order[group.members[0]];
            if sets[first].class() != s.class() {
                continue;
            }
            if s.class() != Class::Rows {
                linked.push(g);
                continue;
            }
            // Each bound of a member's box lies in the group's range of it, and a set near a
            // member has each bound within the pair's threshold of the member's, at most
            // `widest`: a set outside a range widened by it is near no member.
            let widest = sh.tolerance + group.tolerance + tol.floor * sh.scale.max(group.scale);
            let inside = |v: f64, (a, b): (f64, f64)| v >= a - widest && v <= b + widest;
            if !(0..4).all(|c| inside(sh.lo[c], group.lo[c]) && inside(sh.hi[c], group.hi[c])) {
                continue;
            }
            for &m in group.members.iter().rev() {
                tests += 1;
                if tests > limit {
                    return Err(too_many());
                }
                let (ms, msh) = (&sets[order[m]], &shapes[order[m]]);
                let bound = threshold(sh, msh, tol);
                if sh.boxes_within(msh, bound)
                    && directed_within(&s.rows, &ms.rows, bound)
                    && directed_within(&ms.rows, &s.rows, bound)
                {
                    linked.push(g);
                    break;
                }
            }
        }
        let mut joined = Live {
            members: vec![pos],
            lo: sh.lo.map(|v| (v, v)),
            hi: sh.hi.map(|v| (v, v)),
            tolerance: sh.tolerance,
            scale: sh.scale,
        };
        // Merge every linked group with the new set, into the first linked one's place.
        let widen = |a: (f64, f64), b: (f64, f64)| (a.0.min(b.0), a.1.max(b.1));
        for &g in linked.iter().rev() {
            let other = live.remove(g);
            uf.union(other.members[0], pos);
            let mut members = other.members;
            members.extend(joined.members);
            members.sort_unstable();
            for c in 0..4 {
                joined.lo[c] = widen(joined.lo[c], other.lo[c]);
                joined.hi[c] = widen(joined.hi[c], other.hi[c]);
            }
            joined.members = members;
            joined.tolerance = joined.tolerance.max(other.tolerance);
            joined.scale = joined.scale.max(other.scale);
        }
        let at = linked.first().copied().unwrap_or(live.len());
        live.insert(at, joined);
        if live.len() > limit {
            return Err(too_many());
        }
    }
    // Ids in the canonical order of each group's first member.
    let mut roots: Vec<usize> = (0..sets.len()).map(|p| uf.find(p)).collect();
    let mut firsts: Vec<usize> = roots.clone();
    firsts.sort_unstable();
    firsts.dedup();
    for r in roots.iter_mut() {
        *r = firsts.binary_search(r).expect("a root is a first member");
    }
    let mut counts: Vec<Vec<(RegimeKind, u64)>> = vec![Vec::new(); firsts.len()];
    for (pos, &id) in roots.iter().enumerate() {
        let kind = sets[order[pos]].kind;
        match counts[id].iter_mut().find(|(k, _)| *k == kind) {
            Some((_, c)) => *c += 1,
            None => counts[id].push((kind, 1)),
        }
    }
    let attractors = firsts
        .iter()
        .enumerate()
        .map(|(id, &first)| {
            let kinds = &counts[id];
            let kind = kinds
                .iter()
                .max_by(|a, b| a.1.cmp(&b.1).then(kind_order(b.0).cmp(&kind_order(a.0))))
                .map(|(k, _)| *k)
                .expect("a group has a member");
            Attractor {
                id,
                kind,
                representative: sets[order[first]].clone(),
                count: kinds.iter().map(|(_, c)| c).sum(),
            }
        })
        .collect();
    let mut ids = vec![0; sets.len()];
    for (pos, &i) in order.iter().enumerate() {
        ids[i] = roots[pos];
    }
    Ok(Some(Grouping { ids, attractors }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p1(x: f64) -> Signature {
        Signature::new(RegimeKind::Periodic(1), vec![[x, 0.0, 0.0, 0.0]])
    }

    fn ring(r: f64, n: usize, shift: f64) -> Vec<[f64; 4]> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64 + shift;
                [r * t.cos(), r * t.sin(), 0.1 * r, -0.2]
            })
            .collect()
    }

    /// The grouping is single linkage of `same_attractor`: checked against a naive union of
    /// every pair, on sets of every kind near and far, fed in several orders.
    #[test]
    fn a_grouping_is_the_components_of_same_attractor_in_any_order() {
        let tol = Tolerance::default();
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
        // A chain of single rows, each within the floor of the next: one group by linkage.
        for k in 0..5 {
            sigs.push(p1(10.0 + 8e-6 * k as f64));
        }
        // Naive components.
        let n = sigs.len();
        let mut comp: Vec<usize> = (0..n).collect();
        loop {
            let mut changed = false;
            for i in 0..n {
                for j in 0..n {
                    if same_attractor(&sigs[i], &sigs[j], &tol) && comp[j] > comp[i] {
                        comp[j] = comp[i];
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let g = Attractors::group(&sigs, &tol);
        for i in 0..n {
            for j in 0..n {
                assert_eq!(comp[i] == comp[j], g.ids[i] == g.ids[j], "{i} {j}");
            }
        }
        // Permuted: the same groups, ids and representatives, each set keeping its group.
        for seed in [1u64, 7, 12345] {
            let mut perm: Vec<usize> = (0..n).collect();
            let mut x = seed;
            for k in (1..n).rev() {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                perm.swap(k, (x >> 33) as usize % (k + 1));
            }
            let shuffled: Vec<Signature> = perm.iter().map(|&i| sigs[i].clone()).collect();
            let h = Attractors::group(&shuffled, &tol);
            assert_eq!(h.attractors, g.attractors);
            for (k, &i) in perm.iter().enumerate() {
                assert_eq!(h.ids[k], g.ids[i]);
            }
        }
    }

    #[test]
    fn a_group_is_labelled_by_its_most_common_regime() {
        let tol = Tolerance::default();
        let sigs = vec![
            Signature::new(RegimeKind::QuasiPeriodic, vec![[1.0, 0.0, 0.0, 0.0]]),
            p1(1.0),
            p1(1.0),
            Signature::new(RegimeKind::Chaotic, vec![[5.0, 0.0, 0.0, 0.0]]),
            Signature::new(RegimeKind::QuasiPeriodic, vec![[5.0, 0.0, 0.0, 0.0]]),
        ];
        let g = Attractors::group(&sigs, &tol);
        assert_eq!(g.attractors.len(), 2);
        assert_eq!(g.attractors[0].kind, RegimeKind::Periodic(1));
        assert_eq!(g.attractors[0].count, 3);
        // A tie goes to the kind that sorts first.
        assert_eq!(g.attractors[1].kind, RegimeKind::QuasiPeriodic);
    }

    #[test]
    fn a_capped_grouping_refuses_one_attractor_more() {
        let mut g = Attractors::with_cap(Tolerance::default(), 2);
        g.push(p1(1.0));
        g.push(p1(2.0));
        g.push(p1(2.0));
        let ok = g.finish().unwrap();
        assert_eq!(ok.attractors.len(), 2);
        assert_eq!(ok.attractors[1].count, 2);
        g.push(p1(3.0));
        assert_eq!(g.finish(), Err(TooManyAttractors { cap: 2 }));
    }
}
