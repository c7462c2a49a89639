//! The bookkeeping of Benettin's two-trajectory estimate of the largest Lyapunov exponent
//! (docs/model.md section 5), shared by the scalar reference path (`point::Lyapunov`) and the SIMD
//! lanes, so that both take the same decisions and perform the same floating-point operations in
//! the same order: what makes their exponents bitwise equal.
//!
//! Each path owns its perturbed trajectory and measures its distance to the reference over the
//! whole discrete state; this accumulator says when a renormalisation is due, takes the measured
//! distance d, adds ln(d / d0) to the sum, and returns the factor d0 / d by which the path pulls
//! its perturbed trajectory back towards the reference. A distance that is zero or not finite
//! ends the estimate: the exponent is then `None`, as it is when no renormalisation happened.

use crate::params::LyapunovOptions;

/// The running sum of one point's Benettin estimate.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Benettin {
    /// The initial separation d0 and the renormalisation interval, in periods.
    options: LyapunovOptions,
    /// Sum of ln(d / d0) over the renormalisations so far.
    sum_log: f64,
    /// Renormalisations so far.
    renormalisations: usize,
    /// A distance was zero or not finite: the estimate is void.
    failed: bool,
}

impl Benettin {
    /// An empty estimate.
    pub(crate) fn new(options: LyapunovOptions) -> Benettin {
        Benettin {
            options,
            sum_log: 0.0,
            renormalisations: 0,
            failed: false,
        }
    }

    /// The initial separation: the perturbed trajectory starts d0 away from the reference in X.
    pub(crate) fn d0(&self) -> f64 {
        self.options.d0
    }

    /// Whether the estimate was voided by a zero or non-finite distance.
    pub(crate) fn failed(&self) -> bool {
        self.failed
    }

    /// Whether a renormalisation is due at the end of the period that completes `periods`
    /// periods of the kept window (every `renormalise_every` periods; never when that is 0).
    pub(crate) fn due(&self, periods: usize) -> bool {
        periods.is_multiple_of(self.options.renormalise_every)
    }

    /// Records the distance `d` between the perturbed and the reference trajectory at a due
    /// renormalisation. Returns the factor d0 / d to rescale the perturbed trajectory's
    /// separation by, or `None` when `d` is zero or not finite (the estimate is then failed and
    /// the perturbed trajectory can stop).
    pub(crate) fn renormalise(&mut self, d: f64) -> Option<f64> {
        if !d.is_finite() || d == 0.0 {
            self.failed = true;
            return None;
        }
        self.sum_log += (d / self.options.d0).ln();
        self.renormalisations += 1;
        Some(self.options.d0 / d)
    }

    /// The exponent per unit of T: the sum of logs over the time it covers (renormalisations x
    /// interval x 2 pi), or `None` if the estimate failed or never renormalised.
    pub(crate) fn exponent(&self) -> Option<f64> {
        if self.failed || self.renormalisations == 0 {
            return None;
        }
        let t = self.renormalisations as f64
            * self.options.renormalise_every as f64
            * 2.0
            * std::f64::consts::PI;
        Some(self.sum_log / t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(d0: f64, renormalise_every: usize) -> LyapunovOptions {
        LyapunovOptions {
            d0,
            renormalise_every,
        }
    }

    /// A separation that grows by e^(lambda * 2 pi * every) between renormalisations gives
    /// lambda back (a closed form, not the accumulator's own arithmetic).
    #[test]
    fn constant_growth_rate_is_recovered() {
        for (lambda, every) in [(0.068, 1), (-0.3, 2), (1.9673, 3)] {
            let mut b = Benettin::new(options(1e-8, every));
            let growth = (lambda * 2.0 * std::f64::consts::PI * every as f64).exp();
            for _ in 0..50 {
                let factor = b.renormalise(1e-8 * growth).expect("a finite distance");
                assert!((factor * growth - 1.0).abs() < 1e-12);
            }
            let got = b.exponent().expect("50 renormalisations");
            assert!((got - lambda).abs() < 1e-9, "{got} vs {lambda}");
        }
    }

    #[test]
    fn no_renormalisation_gives_no_exponent() {
        assert_eq!(Benettin::new(options(1e-8, 1)).exponent(), None);
    }

    #[test]
    fn zero_or_non_finite_distance_voids_the_estimate() {
        for bad in [0.0, f64::NAN, f64::INFINITY] {
            let mut b = Benettin::new(options(1e-8, 1));
            assert!(b.renormalise(2e-8).is_some());
            assert_eq!(b.renormalise(bad), None);
            assert!(b.failed());
            assert_eq!(b.exponent(), None, "after a distance of {bad}");
        }
    }

    #[test]
    fn due_every_interval_and_never_for_zero() {
        let b = Benettin::new(options(1e-8, 3));
        let due: Vec<usize> = (1..10).filter(|&p| b.due(p)).collect();
        assert_eq!(due, [3, 6, 9]);
        let never = Benettin::new(options(1e-8, 0));
        assert!((1..10).all(|p| !never.due(p)));
    }
}
