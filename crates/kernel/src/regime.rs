//! Regime classification of a point from its Poincare samples (docs/model.md section 5).
//!
//! The rules, in order:
//!
//! 1. **Diverged** if the run diverged.
//! 2. **Period-p** for the smallest p in 1..=16 such that every kept row equals the row p later
//!    to within `PERIOD_TOLERANCE` times the orbit's scale (max-norm over X, X', Y, Y'; the scale
//!    is the largest absolute sample, at least 1). At least two full cycles (2p rows) are needed.
//!    Failing that, also **period-p** when the samples visibly *converge* to a period-p cycle
//!    within the window: the residuals |P_{i+p} - P_i| split into four consecutive blocks have
//!    strictly decreasing maxima, still falling by 10% or more from the third block to the last
//!    (an orbit settling onto a torus levels off instead), the last block's below a tenth of the
//!    first's and below `CONVERGING_TOLERANCE` times the scale (at least 8p rows are needed). Weakly damped orbits
//!    (LLE around -0.005 per unit of T) are still settling after the paper's 50 discarded
//!    periods; without this rule they would read as quasi-periodic. Such a point is reported with
//!    its `best_period` residual above `PERIOD_TOLERANCE`, which is how to tell it from one that
//!    repeats.
//! 3. Otherwise the motion is **chaotic** or **quasi-periodic**:
//!    - with the largest Lyapunov exponent: chaotic when LLE > `LLE_CHAOS_THRESHOLD`, else
//!      quasi-periodic;
//!    - without it: from the Poincare rows alone, by the nearest-neighbour stretching of the
//!      Poincare map. For each row i, take its nearest other row j (in X, X', Y, Y'); the ratio
//!      |P_{i+1} - P_{j+1}| / |P_i - P_j| is how much one map iteration separates two nearby
//!      points. On the invariant circle of quasi-periodic motion the map is a smooth rotation and
//!      the median log-ratio is near 0; on a chaotic attractor nearby points separate and it is
//!      clearly positive. Chaotic when the median log-ratio exceeds `STRETCH_CHAOS_THRESHOLD`.
//!      This is a heuristic on 100 samples; the Lyapunov exponent is the measurement to trust.
//!      Comparing every row with every other is quadratic in the rows, so the test looks at the
//!      last `MAX_STRETCH_ROWS` rows only (the most settled ones): its cost is bounded whatever
//!      `keep` is, and a point with at most that many rows is classified as before.

use crate::poincare::{Poincare, Status};

/// Relative tolerance of the period test.
pub const PERIOD_TOLERANCE: f64 = 1e-5;
/// Relative size under which the residual of a converging period-p cycle must have fallen by the
/// end of the window.
pub const CONVERGING_TOLERANCE: f64 = 0.1;
/// The largest period tested.
pub const MAX_PERIOD: usize = 16;
/// The most Poincare rows (the last ones) the nearest-neighbour stretching test compares with
/// each other: it is quadratic in them (`crate::cost` models it).
pub const MAX_STRETCH_ROWS: usize = 2048;
/// LLE (per unit of T) above which a non-periodic point is chaotic.
pub const LLE_CHAOS_THRESHOLD: f64 = 0.01;
/// Median nearest-neighbour log-stretching above which a non-periodic point is chaotic when no
/// LLE was computed.
pub const STRETCH_CHAOS_THRESHOLD: f64 = 0.25;

/// The kind of motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RegimeKind {
    /// The Poincare samples repeat with this period (1..=16).
    Periodic(usize),
    /// Bounded, not periodic, not chaotic.
    QuasiPeriodic,
    /// Bounded, not periodic, with sensitive dependence.
    Chaotic,
    /// The run diverged.
    Diverged,
}

impl RegimeKind {
    /// A short label: "period-2", "quasi-periodic", "chaotic", "diverged".
    pub fn label(&self) -> String {
        match self {
            RegimeKind::Periodic(p) => format!("period-{p}"),
            RegimeKind::QuasiPeriodic => "quasi-periodic".into(),
            RegimeKind::Chaotic => "chaotic".into(),
            RegimeKind::Diverged => "diverged".into(),
        }
    }
}

/// A regime with the evidence it was decided on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Regime {
    /// The classification.
    pub kind: RegimeKind,
    /// The smallest relative period residual found over p = 1..=16, and the p that gave it.
    pub best_period: Option<(usize, f64)>,
    /// Median nearest-neighbour log-stretching of the Poincare map (if enough rows).
    pub stretching: Option<f64>,
    /// The LLE the decision used, if any.
    pub lle: Option<f64>,
}

/// Classifies a point by the rules of this module's documentation.
pub fn classify(poincare: &Poincare, status: Status, lle: Option<f64>) -> Regime {
    let best_period = period_residuals(poincare);
    if let Status::Diverged { .. } = status {
        return Regime {
            kind: RegimeKind::Diverged,
            best_period,
            stretching: None,
            lle: None,
        };
    }
    if let Some(p) = detect_period(poincare) {
        return Regime {
            kind: RegimeKind::Periodic(p),
            best_period,
            stretching: None,
            lle,
        };
    }
    let stretching = nearest_neighbour_stretching(poincare);
    let chaotic = match lle {
        Some(l) => l > LLE_CHAOS_THRESHOLD,
        None => stretching.is_some_and(|s| s > STRETCH_CHAOS_THRESHOLD),
    };
    Regime {
        kind: if chaotic {
            RegimeKind::Chaotic
        } else {
            RegimeKind::QuasiPeriodic
        },
        best_period,
        stretching,
        lle,
    }
}

fn scale(poincare: &Poincare) -> f64 {
    (0..poincare.len())
        .flat_map(|i| poincare.row(i))
        .fold(1.0f64, |m, v| m.max(v.abs()))
}

/// Relative residual max_i |P_{i+p} - P_i|_inf / scale for period p, or None if fewer than 2p rows.
fn residual(poincare: &Poincare, p: usize, scale: f64) -> Option<f64> {
    let n = poincare.len();
    if n < 2 * p {
        return None;
    }
    let mut worst = 0.0f64;
    for i in 0..n - p {
        let a = poincare.row(i);
        let b = poincare.row(i + p);
        for c in 0..4 {
            worst = worst.max((a[c] - b[c]).abs());
        }
    }
    Some(worst / scale)
}

/// The smallest p in 1..=16 whose residual is within the tolerance, else the smallest p whose
/// cycle the samples converge to (see the module documentation).
pub fn detect_period(poincare: &Poincare) -> Option<usize> {
    let s = scale(poincare);
    (1..=MAX_PERIOD)
        .find(|&p| residual(poincare, p, s).is_some_and(|r| r <= PERIOD_TOLERANCE))
        .or_else(|| (1..=MAX_PERIOD).find(|&p| converges_to_period(poincare, p, s)))
}

/// True when the residuals |P_{i+p} - P_i| fall block by block over four blocks, still falling
/// at the end, ending below a tenth of where they started and below `CONVERGING_TOLERANCE` of
/// the scale.
fn converges_to_period(poincare: &Poincare, p: usize, scale: f64) -> bool {
    let n = poincare.len();
    if n < 8 * p {
        return false;
    }
    let residuals: Vec<f64> = (0..n - p)
        .map(|i| {
            let (a, b) = (poincare.row(i), poincare.row(i + p));
            (0..4).fold(0.0f64, |m, c| m.max((a[c] - b[c]).abs()))
        })
        .collect();
    let block = residuals.len() / 4;
    let maxima: Vec<f64> = (0..4)
        .map(|j| {
            residuals[j * block..(j + 1) * block]
                .iter()
                .fold(0.0f64, |m, &r| m.max(r))
        })
        .collect();
    maxima.windows(2).all(|w| w[1] < w[0])
        && maxima[3] < 0.9 * maxima[2]
        && maxima[3] < 0.1 * maxima[0]
        && maxima[3] < CONVERGING_TOLERANCE * scale
}

fn period_residuals(poincare: &Poincare) -> Option<(usize, f64)> {
    let s = scale(poincare);
    (1..=MAX_PERIOD)
        .filter_map(|p| residual(poincare, p, s).map(|r| (p, r)))
        .fold(None, |best: Option<(usize, f64)>, (p, r)| match best {
            Some((_, br)) if br <= r => best,
            _ => Some((p, r)),
        })
}

/// Median over rows of ln(|P_{i+1} - P_{j+1}| / |P_i - P_j|), j the nearest neighbour of i,
/// over the last [`MAX_STRETCH_ROWS`] rows.
pub fn nearest_neighbour_stretching(poincare: &Poincare) -> Option<f64> {
    let n = poincare.len();
    let first = n.saturating_sub(MAX_STRETCH_ROWS);
    if n - first < 8 {
        return None;
    }
    let dist = |a: [f64; 4], b: [f64; 4]| {
        (0..4)
            .map(|c| (a[c] - b[c]) * (a[c] - b[c]))
            .sum::<f64>()
            .sqrt()
    };
    let mut logs = Vec::with_capacity(n - first - 1);
    for i in first..n - 1 {
        let pi = poincare.row(i);
        let mut best: Option<(usize, f64)> = None;
        for j in first..n - 1 {
            if j == i {
                continue;
            }
            let d = dist(pi, poincare.row(j));
            if d > 0.0 && best.is_none_or(|(_, bd)| d < bd) {
                best = Some((j, d));
            }
        }
        if let Some((j, d)) = best {
            let d1 = dist(poincare.row(i + 1), poincare.row(j + 1));
            if d1 > 0.0 {
                logs.push((d1 / d).ln());
            }
        }
    }
    if logs.is_empty() {
        return None;
    }
    logs.sort_by(f64::total_cmp);
    Some(logs[logs.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poincare(rows: impl Iterator<Item = [f64; 4]>) -> Poincare {
        let mut p = Poincare::default();
        for r in rows {
            p.push(&r);
        }
        p
    }

    #[test]
    fn exact_cycle_is_periodic_with_its_period() {
        let cycle = [
            [0.3, 0.1, -1.0, 0.2],
            [0.5, -0.2, -1.1, 0.0],
            [0.1, 0.0, -0.9, 0.1],
        ];
        let p = poincare((0..100).map(|i| cycle[i % 3]));
        let r = classify(&p, Status::Ok, None);
        assert_eq!(r.kind, RegimeKind::Periodic(3));
        assert!(r.best_period.unwrap().1 <= PERIOD_TOLERANCE);
    }

    #[test]
    fn slowly_settling_orbit_is_periodic_with_a_residual_above_tolerance() {
        // A fixed point approached along an eigenvalue of -0.96: a slow alternating spiral.
        let p = poincare((0..100).map(|i| {
            let e = 0.3 * (-0.96f64).powi(i);
            [1.0 + e, 0.2 - e, -1.0 + 0.5 * e, 0.1]
        }));
        let r = classify(&p, Status::Ok, None);
        assert_eq!(r.kind, RegimeKind::Periodic(1));
        assert!(r.best_period.unwrap().1 > PERIOD_TOLERANCE);
    }

    #[test]
    fn rotation_on_a_circle_is_quasi_periodic() {
        let w = 2.0 * std::f64::consts::PI * (5f64.sqrt() - 1.0) / 2.0;
        let p = poincare((0..100).map(|i| {
            let t = w * i as f64;
            [
                1.5 * t.cos(),
                0.7 * t.sin(),
                -1.0 + 0.3 * t.sin(),
                0.2 * t.cos(),
            ]
        }));
        let r = classify(&p, Status::Ok, None);
        assert_eq!(r.kind, RegimeKind::QuasiPeriodic, "{r:?}");
        assert!(r.stretching.unwrap().abs() < 0.1);
        // An LLE decides instead of the stretching when there is one.
        assert_eq!(
            classify(&p, Status::Ok, Some(0.5)).kind,
            RegimeKind::Chaotic
        );
    }

    #[test]
    fn logistic_map_orbit_is_chaotic_from_its_stretching() {
        let mut x = 0.123456789f64;
        let p = poincare((0..100).map(|_| {
            x = 4.0 * x * (1.0 - x);
            [x, 0.5 * x, -1.0 + 0.2 * x, 0.0]
        }));
        let r = classify(&p, Status::Ok, None);
        assert_eq!(r.kind, RegimeKind::Chaotic, "{r:?}");
        assert!(r.stretching.unwrap() > STRETCH_CHAOS_THRESHOLD);
        assert_eq!(
            classify(&p, Status::Ok, Some(-0.1)).kind,
            RegimeKind::QuasiPeriodic
        );
    }

    #[test]
    fn orbit_settling_onto_a_circle_is_not_called_periodic() {
        // Spirals out from the centre onto an invariant circle: residuals level off.
        let w = 2.0 * std::f64::consts::PI * (5f64.sqrt() - 1.0) / 2.0;
        let p = poincare((0..100).map(|i| {
            let t = w * i as f64;
            let r = 1.0 - 0.9 * (-0.2 * i as f64).exp();
            [r * t.cos(), r * t.sin(), -1.0, 0.0]
        }));
        assert_eq!(
            classify(&p, Status::Ok, None).kind,
            RegimeKind::QuasiPeriodic
        );
    }

    #[test]
    fn diverged_wins_over_everything() {
        let p = poincare((0..3).map(|_| [0.0; 4]));
        let r = classify(&p, Status::Diverged { period: 7 }, Some(0.3));
        assert_eq!(r.kind, RegimeKind::Diverged);
        assert_eq!(r.lle, None);
    }
}
