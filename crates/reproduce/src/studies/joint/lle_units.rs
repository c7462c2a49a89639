//! In which unit the paper's Lyapunov exponents are: every exponent it states beside ours, in
//! each candidate unit, with the factor that fits them and its spread.
//!
//! Ours are per unit of non-dimensional time T (docs/model.md section 5). A unit is a constant
//! factor, so the candidates differ only by that factor: the ratios paper / ours spread the
//! same in every unit, and a unit fits when its factor lies inside that spread.

use std::f64::consts::{LN_2, PI};

use rotorsweep_kernel::regime::LLE_CHAOS_THRESHOLD;

use crate::paper::POINT_STATEMENTS;

use super::holdout::HeldOutPoint;

/// A candidate unit: its name and the factor that turns ours (per unit T) into it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// In words.
    pub name: &'static str,
    /// Ours times this is the exponent in this unit.
    pub factor: f64,
}

/// The units tried: nats and bits, per unit T and per forcing period (2 pi in T).
pub const UNITS: &[Unit] = &[
    Unit {
        name: "per unit T (ours)",
        factor: 1.0,
    },
    Unit {
        name: "per forcing period",
        factor: 2.0 * PI,
    },
    Unit {
        name: "bits per unit T",
        factor: 1.0 / LN_2,
    },
    Unit {
        name: "bits per forcing period",
        factor: 2.0 * PI / LN_2,
    },
];

/// One exponent the paper states, beside ours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LleRow {
    /// The figure.
    pub preset: &'static str,
    /// The paper's value.
    pub paper: f64,
    /// Ours, per unit T (None: the point diverged or was not computed).
    pub ours: Option<f64>,
}

impl LleRow {
    /// Whether the row enters the fit: both exponents positive, ours above the chaos threshold
    /// (a ratio to a negative or vanishing exponent says nothing about a unit).
    pub fn compared(&self) -> bool {
        self.paper > 0.0 && self.ours.is_some_and(|o| o > LLE_CHAOS_THRESHOLD)
    }

    /// paper / ours.
    pub fn ratio(&self) -> Option<f64> {
        self.compared()
            .then(|| self.paper / self.ours.unwrap_or(f64::NAN))
    }
}

/// The factor that fits the compared rows and its spread.
#[derive(Clone, Debug, PartialEq)]
pub struct LleFit {
    /// Every exponent the paper states, in the paper's order.
    pub rows: Vec<LleRow>,
    /// Rows that enter the fit.
    pub compared: usize,
    /// The geometric mean of paper / ours over them (1 if none).
    pub factor: f64,
    /// The geometric standard deviation of the ratios (1 if fewer than two).
    pub spread: f64,
    /// The smallest and the largest ratio.
    pub range: (f64, f64),
}

impl LleFit {
    /// The fit of our exponents at `points` (the held-out figures of one reading and
    /// protocol) to every exponent the paper states.
    pub fn of(points: &[HeldOutPoint]) -> LleFit {
        let rows: Vec<LleRow> = POINT_STATEMENTS
            .iter()
            .filter_map(|st| {
                st.lle.map(|paper| LleRow {
                    preset: st.figure,
                    paper,
                    ours: points
                        .iter()
                        .find(|p| p.preset == st.figure)
                        .and_then(|p| p.result.lle),
                })
            })
            .collect();
        let logs: Vec<f64> = rows.iter().filter_map(LleRow::ratio).map(f64::ln).collect();
        let n = logs.len();
        let mean = if n == 0 {
            0.0
        } else {
            logs.iter().sum::<f64>() / n as f64
        };
        let sd = if n < 2 {
            0.0
        } else {
            (logs.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        };
        let range = logs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &l| {
                (a.min(l.exp()), b.max(l.exp()))
            });
        LleFit {
            rows,
            compared: n,
            factor: mean.exp(),
            spread: sd.exp(),
            range: if n == 0 { (1.0, 1.0) } else { range },
        }
    }

    /// What is left of the fitted factor in unit `u`: paper / (ours in u), its geometric mean.
    pub fn residual(&self, u: &Unit) -> f64 {
        self.factor / u.factor
    }

    /// Whether unit `u` fits: its factor lies within one geometric standard deviation of the
    /// fitted factor (and at least two rows were compared).
    pub fn fits(&self, u: &Unit) -> bool {
        self.compared >= 2 && self.residual(u).ln().abs() <= self.spread.ln() + 1e-12
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_unit_that_is_the_ratio_fits_and_the_others_do_not() {
        let fit = LleFit {
            rows: Vec::new(),
            compared: 2,
            factor: 9.0,
            spread: 1.1,
            range: (8.1, 10.1),
        };
        assert!(fit.fits(&UNITS[3]), "9.06 is within 10% of 9");
        assert!(!fit.fits(&UNITS[1]));
        assert!(!fit.fits(&UNITS[0]));
    }
}
