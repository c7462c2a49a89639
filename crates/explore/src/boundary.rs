//! Regime boundaries along one axis: where neighbouring points (in axis order) have different
//! regimes, the boundary lies in the bracket between them.

use rotorsweep_kernel::RegimeKind;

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

#[cfg(test)]
mod tests {
    use super::*;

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
