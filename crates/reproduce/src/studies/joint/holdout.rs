//! The held-out test: the paper's single-point figures (their regimes, the spectrum orders it
//! names, the Lyapunov exponents it gives), none of which the fit sees. The split is fixed
//! here, before anything is computed: the fit reads only the transition values of the
//! diagrams' interval statements (`transitions`), and every single-point figure is held out,
//! including those the paper also names on a diagram (fig. 8's s = 2.45, fig. 9's 2.53, ...).

use rotorsweep_kernel::regime::LLE_CHAOS_THRESHOLD;
use rotorsweep_kernel::{ContinuationState, Peak, PointParams, PointResult};

use crate::paper::{point_statement, PointStatement, Stated};

/// Every single-point figure, held out of the fit, in the paper's order.
pub const HELD_OUT: &[&str] = &[
    "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig13", "fig14", "fig15",
    "fig16", "fig17", "fig18", "fig19", "fig20", "fig21", "fig23", "fig24", "fig25", "fig28",
    "fig29",
];

/// A named spectrum order counts as present when one of our peaks is this close (in
/// multiples of the rotation frequency; the kept 100 periods resolve 0.01).
pub const ORDER_TOLERANCE: f64 = 0.02;

/// The fit diagram a held-out figure lies on, whose continuation chain carries it: figs. 4-11
/// on fig. 1 (s), figs. 13-16, 17-19 and 20-21 on fig. 12a, b and c (alpha), figs. 23-24 on
/// fig. 22 (zeta). Fig. 25 (zeta = 0.04 at s = 2.8) and figs. 28-29 (beta) lie on no fit
/// diagram: the continuation protocols compute them from rest.
pub fn family(preset: &str) -> Option<&'static str> {
    Some(match preset {
        "fig4" | "fig5" | "fig6" | "fig7" | "fig8" | "fig9" | "fig10" | "fig11" => "fig1",
        "fig13" | "fig14" | "fig15" | "fig16" => "fig12a",
        "fig17" | "fig18" | "fig19" => "fig12b",
        "fig20" | "fig21" => "fig12c",
        "fig23" | "fig24" => "fig22",
        _ => return None,
    })
}

/// One held-out figure computed under a reading and a protocol.
#[derive(Clone, Debug)]
pub struct HeldOutPoint {
    /// The preset.
    pub preset: &'static str,
    /// The point's parameters (the reading applied).
    pub params: PointParams,
    /// The state it started from (None: from rest).
    pub start: Option<ContinuationState>,
    /// Its result.
    pub result: PointResult,
    /// The spectrum peaks of X over the kept window, strongest first.
    pub peaks: Vec<Peak>,
}

/// The spectrum orders the paper names for a figure ("1x, 0.5x" -> [1.0, 0.5]; "0.48x above
/// 1x" -> [0.48, 1.0]); empty when it names none ("continuous", "five peaks").
pub fn named_orders(st: &PointStatement) -> Vec<f64> {
    st.peaks
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter_map(|w| w.strip_suffix('x'))
        .filter_map(|n| n.parse::<f64>().ok())
        .collect()
}

/// The held-out checks of one figure: None where the paper states nothing to check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Checks {
    /// Our regime is the paper's.
    pub regime: Option<bool>,
    /// Our LLE is on the paper's side of the chaos threshold (where it gives one).
    pub lle: Option<bool>,
    /// Every spectrum order it names is among our peaks (where it names orders).
    pub spectrum: Option<bool>,
}

impl Checks {
    /// The checks in a fixed order (regime, LLE, spectrum), for a paired comparison.
    pub fn list(&self) -> [Option<bool>; 3] {
        [self.regime, self.lle, self.spectrum]
    }
}

/// The checks of one computed held-out figure against the paper's statement.
pub fn checks(p: &HeldOutPoint) -> Checks {
    let Some(st) = point_statement(p.preset) else {
        return Checks {
            regime: None,
            lle: None,
            spectrum: None,
        };
    };
    let lle = st.lle.map(|paper| {
        let ours = p.result.lle.unwrap_or(f64::NAN);
        if paper > LLE_CHAOS_THRESHOLD {
            ours > LLE_CHAOS_THRESHOLD
        } else {
            ours <= LLE_CHAOS_THRESHOLD
        }
    });
    let orders = named_orders(st);
    let spectrum = (!orders.is_empty()).then(|| {
        orders.iter().all(|o| {
            p.peaks
                .iter()
                .any(|pk| (pk.order - o).abs() <= ORDER_TOLERANCE)
        })
    });
    Checks {
        regime: Some(st.regime.agrees(p.result.regime.kind)),
        lle,
        spectrum,
    }
}

/// The held-out score of one reading under one protocol.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HeldOutScore {
    /// Figures whose regime agrees, and figures with a stated regime.
    pub regimes: (usize, usize),
    /// Stated LLEs on the same side of the threshold, and stated LLEs.
    pub lle: (usize, usize),
    /// Figures whose named orders are all among our peaks, and figures that name orders.
    pub spectra: (usize, usize),
}

impl HeldOutScore {
    /// Checks passed over all three kinds.
    pub fn passed(&self) -> usize {
        self.regimes.0 + self.lle.0 + self.spectra.0
    }

    /// Checks made over all three kinds.
    pub fn checks(&self) -> usize {
        self.regimes.1 + self.lle.1 + self.spectra.1
    }

    /// "9 of 38 (regimes 5/22, LLE 3/8, spectra 1/8)".
    pub fn describe(&self) -> String {
        format!(
            "{} of {} (regimes {}/{}, LLE {}/{}, spectra {}/{})",
            self.passed(),
            self.checks(),
            self.regimes.0,
            self.regimes.1,
            self.lle.0,
            self.lle.1,
            self.spectra.0,
            self.spectra.1
        )
    }
}

/// The held-out score over `points`.
pub fn held_out_score(points: &[HeldOutPoint]) -> HeldOutScore {
    let mut s = HeldOutScore::default();
    let add = |c: Option<bool>, to: &mut (usize, usize)| {
        if let Some(ok) = c {
            to.1 += 1;
            to.0 += usize::from(ok);
        }
    };
    for p in points {
        let c = checks(p);
        add(c.regime, &mut s.regimes);
        add(c.lle, &mut s.lle);
        add(c.spectrum, &mut s.spectra);
    }
    s
}

/// A paired sign test of two readings' checks on the same figures: (checks only `a` passes,
/// checks only `b` passes, the two-sided p-value of so uneven a split if neither were better).
pub fn sign_test(a: &[HeldOutPoint], b: &[HeldOutPoint]) -> (usize, usize, f64) {
    let (mut only_a, mut only_b) = (0usize, 0usize);
    for (x, y) in a.iter().zip(b) {
        for (u, v) in checks(x).list().iter().zip(checks(y).list()) {
            match (u, v) {
                (Some(true), Some(false)) => only_a += 1,
                (Some(false), Some(true)) => only_b += 1,
                _ => {}
            }
        }
    }
    (only_a, only_b, sign_test_p(only_a, only_b))
}

/// The two-sided p-value of the exact sign test of `only_a` wins against `only_b`: P(X >= k)
/// for X ~ Binomial(n, 1/2), k the larger count, n both, doubled and capped at 1.
pub fn sign_test_p(only_a: usize, only_b: usize) -> f64 {
    let n = only_a + only_b;
    let k = only_a.max(only_b);
    let tail: f64 = (k..=n)
        .map(|i| binomial(n, i) * 0.5f64.powi(n as i32))
        .sum();
    (2.0 * tail).min(1.0)
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// The paper's regime for a held-out figure (None for a figure it states nothing about).
pub fn stated(preset: &str) -> Option<Stated> {
    point_statement(preset).map(|p| p.regime)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_orders_are_parsed_from_the_papers_words() {
        let fig9 = point_statement("fig9").unwrap();
        assert_eq!(named_orders(fig9), vec![1.0, 0.5, 0.25, 0.75]);
        let fig17 = point_statement("fig17").unwrap();
        assert_eq!(named_orders(fig17), vec![0.48, 1.0]);
        assert!(named_orders(point_statement("fig6").unwrap()).is_empty());
    }

    #[test]
    fn the_sign_test_of_an_even_split_is_not_significant() {
        assert!((binomial(5, 2) - 10.0).abs() < 1e-12);
        let (a, b, p) = sign_test(&[], &[]);
        assert_eq!((a, b), (0, 0));
        assert!((p - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_sign_test_p_value_is_the_exact_binomial_tail() {
        // Closed forms: 6 against 2 is 2 (C(8,6) + C(8,7) + C(8,8)) / 2^8 = 74 / 256; 5 against
        // 0 is 2 / 2^5; 10 against 0 is 2 / 2^10; a tie is 1, whichever side.
        assert!((sign_test_p(6, 2) - 74.0 / 256.0).abs() < 1e-15);
        assert!((sign_test_p(2, 6) - 74.0 / 256.0).abs() < 1e-15);
        assert!((sign_test_p(5, 0) - 2.0 / 32.0).abs() < 1e-15);
        assert!((sign_test_p(10, 0) - 2.0 / 1024.0).abs() < 1e-15);
        assert_eq!(sign_test_p(3, 3), 1.0);
        // The report's rule needs p < 0.05: 6 against 0 (2 / 64) passes it; 5 against 0
        // (2 / 32) and the report's 6 against 2 do not.
        assert!(sign_test_p(6, 0) < 0.05);
        assert!(sign_test_p(5, 0) > 0.05 && sign_test_p(6, 2) > 0.05);
    }
}
