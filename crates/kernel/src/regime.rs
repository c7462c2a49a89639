//! Regime classification of a point from its Poincare samples (MODEL.md section 5).
//!
//! The rules, in order:
//!
//! 1. **Diverged** if the run diverged.
//! 2. **Period-p** for the smallest p in 1..=16 such that every kept row equals the row p later
//!    to within `PERIOD_TOLERANCE` times the orbit's scale (max-norm over X, X', Y, Y'; the scale
//!    is the largest absolute sample, at least 1). At least two full cycles (2p rows) are needed.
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

use crate::point::{Poincare, Status};

/// Relative tolerance of the period test.
pub const PERIOD_TOLERANCE: f64 = 1e-5;
/// The largest period tested.
pub const MAX_PERIOD: usize = 16;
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

/// The smallest p in 1..=16 whose residual is within the tolerance.
pub fn detect_period(poincare: &Poincare) -> Option<usize> {
    let s = scale(poincare);
    (1..=MAX_PERIOD).find(|&p| residual(poincare, p, s).is_some_and(|r| r <= PERIOD_TOLERANCE))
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

/// Median over rows of ln(|P_{i+1} - P_{j+1}| / |P_i - P_j|), j the nearest neighbour of i.
pub fn nearest_neighbour_stretching(poincare: &Poincare) -> Option<f64> {
    let n = poincare.len();
    if n < 8 {
        return None;
    }
    let dist = |a: [f64; 4], b: [f64; 4]| {
        (0..4)
            .map(|c| (a[c] - b[c]) * (a[c] - b[c]))
            .sum::<f64>()
            .sqrt()
    };
    let mut logs = Vec::with_capacity(n - 1);
    for i in 0..n - 1 {
        let pi = poincare.row(i);
        let mut best: Option<(usize, f64)> = None;
        for j in 0..n - 1 {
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
