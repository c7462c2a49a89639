//! Regime boundaries along one axis: where neighbouring points (in axis order) have different
//! regimes, the boundary lies in the bracket between them. And jumps: where neighbouring points
//! of one regime lie on attractors far apart (the paper's "magnitude skip" between two cycles),
//! [`is_jump`], the rule a `refine` job with a `jump` bisects on besides regime changes.
//!
//! # When two neighbours of one regime jump
//!
//! A bracket between two points of one regime is a jump of relative size J (the spec's
//! `refine.jump`) when, with the orbits' **size** L = the larger max R of the two, at least 1
//! (the clearance: an orbit smaller than that is measured against it),
//! - both are cycles (of one period) and their max R differ by more than J L, or
//! - their Poincare sets are farther apart (Hausdorff distance in (X, X', Y, Y')) than the
//!   identity threshold of [`same_attractor`](crate::same_attractor) plus J L.
//!
//! Why a size and not identity alone: an orbit moves with the parameter, so two neighbouring
//! values are never exactly one attractor (a settled cycle's identity threshold is rounding),
//! and bisecting every bracket whose ends are not one attractor would refine the whole axis to
//! the lattice. Along a branch that moves continuously the distance between neighbours shrinks
//! with the bracket, so bisection stops once it is below J L; across a jump it stays at the
//! jump's size, so the bracket is bisected to one lattice step (the tolerance), as a regime
//! change is. Relative, because the rotor's orbits span more than a decade of radii (a free
//! whirl of 0.5 clearances, a contact whirl of 6): a fixed distance would bisect a large orbit's
//! ordinary motion to the lattice. The identity threshold in the set test keeps the sampling
//! of a torus or a chaotic set (whose sets differ from value to value by their samples) from
//! counting as a jump; max R is compared for cycles only, since the max of a torus or chaotic
//! orbit over the kept window is a sample too. Diverged points (no set) never jump: a
//! divergence is a regime of its own.

use rotorsweep_kernel::{PointResult, RegimeKind};

use crate::identity::{set_distance, Signature, Tolerance, MIN_SET_ROWS};

/// A change of regime between two neighbouring points of an axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Boundary {
    /// The regime below the bracket.
    pub from: RegimeKind,
    /// The regime above it.
    pub to: RegimeKind,
    /// The axis value of the lower point.
    pub lo: f64,
    /// The axis value of the upper point.
    pub hi: f64,
}

impl Boundary {
    /// The bracket's width, `hi - lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
}

/// The boundaries of points given as (axis value, regime) in ascending axis order (a point
/// that failed to compute is left out by the caller: its neighbours then bracket across it).
pub fn boundaries(points: &[(f64, RegimeKind)]) -> Vec<Boundary> {
    points
        .windows(2)
        .filter(|w| w[0].1 != w[1].1)
        .map(|w| Boundary {
            from: w[0].1,
            to: w[1].1,
            lo: w[0].0,
            hi: w[1].0,
        })
        .collect()
}

/// What a jump is measured on: a point's max R and Poincare set (its [`Signature`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Orbit {
    /// `PointResult::max_r`.
    pub max_r: f64,
    /// The point's last Poincare rows, with its regime as a label.
    pub set: Signature,
}

impl Orbit {
    /// The orbit of a computed point: its max R and its Poincare set cut to its last
    /// [`MIN_SET_ROWS`] rows, the tolerance still derived from its whole 64-row window
    /// ([`Signature::kept`]). A round holds every done point's orbit (the store's in its write
    /// transaction), so 16 rows keep that to about 0.6 KB a point; a jump is many times a set's
    /// sampling, so the coarser sets lose nothing here.
    pub fn of(r: &PointResult) -> Orbit {
        Orbit {
            max_r: r.max_r,
            set: Signature::kept(r, MIN_SET_ROWS),
        }
    }
}

/// True when two neighbouring points of the same regime `kind` are on attractors apart by more
/// than `jump` times their size (module docs). The caller compares the regimes: points of
/// different regimes are a boundary whatever this says.
pub fn is_jump(kind: RegimeKind, a: &Orbit, b: &Orbit, jump: f64) -> bool {
    let size = a.max_r.max(b.max_r).max(1.0);
    if matches!(kind, RegimeKind::Periodic(_)) && (a.max_r - b.max_r).abs() > jump * size {
        return true;
    }
    set_distance(&a.set, &b.set, &Tolerance::default())
        .is_some_and(|d| d.hausdorff > d.bound + jump * size)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cycle(x: f64, max_r: f64) -> Orbit {
        Orbit {
            max_r,
            set: Signature::new(RegimeKind::Periodic(1), vec![[x, 0.0, x, 0.0]; 8]),
        }
    }

    #[test]
    fn a_jump_is_a_distance_past_the_size_not_a_difference() {
        let p1 = RegimeKind::Periodic(1);
        // Orbits below the clearance are measured against it (size 1). A cycle that moved by
        // less than the jump: no jump, however exact the sets.
        assert!(!is_jump(p1, &cycle(0.5, 0.7), &cycle(0.52, 0.73), 0.05));
        // Max R apart by more than the jump, the Poincare points not: a jump.
        assert!(is_jump(p1, &cycle(0.5, 0.7), &cycle(0.51, 0.8), 0.05));
        // Poincare points apart by more than the jump: a jump (the max R alike).
        assert!(is_jump(p1, &cycle(0.5, 0.7), &cycle(0.6, 0.7), 0.05));
        // Relative to a large orbit's max R: the same moves at six clearances are no jump,
        // six times them are.
        assert!(!is_jump(p1, &cycle(3.0, 6.0), &cycle(3.1, 6.2), 0.05));
        assert!(is_jump(p1, &cycle(3.0, 6.0), &cycle(3.0, 6.4), 0.05));
        assert!(is_jump(p1, &cycle(3.0, 6.0), &cycle(3.5, 6.0), 0.05));
        // Max R is not compared for a torus: its samples' max is itself a sample.
        let torus = |max_r| Orbit {
            max_r,
            set: Signature::new(RegimeKind::QuasiPeriodic, vec![[0.5, 0.0, 0.5, 0.0]; 8]),
        };
        assert!(!is_jump(
            RegimeKind::QuasiPeriodic,
            &torus(0.7),
            &torus(0.9),
            0.05
        ));
        // Diverged points have no set.
        let gone = Orbit {
            max_r: f64::INFINITY,
            set: Signature::new(RegimeKind::Diverged, Vec::new()),
        };
        assert!(!is_jump(RegimeKind::Diverged, &gone, &gone.clone(), 0.05));
    }

    #[test]
    fn each_change_is_one_bracket() {
        use RegimeKind::*;
        let pts = [
            (0.0, Periodic(1)),
            (0.1, Periodic(1)),
            (0.2, Periodic(2)),
            (0.3, Chaotic),
            (0.4, Chaotic),
            (0.5, Periodic(1)),
        ];
        let b = boundaries(&pts);
        assert_eq!(b.len(), 3);
        assert_eq!(
            (b[0].from, b[0].to, b[0].lo, b[0].hi),
            (Periodic(1), Periodic(2), 0.1, 0.2)
        );
        assert_eq!((b[1].lo, b[1].hi), (0.2, 0.3));
        assert_eq!((b[2].from, b[2].to), (Chaotic, Periodic(1)));
        assert!(boundaries(&pts[..2]).is_empty());
        assert!(boundaries(&[]).is_empty());
    }
}
