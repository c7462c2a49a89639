//! The convergence mode (docs/model.md, "Convergence"): after the discard, a point runs in
//! blocks of periods until its Poincare set stops changing, or a cap is reached, and only then
//! starts its kept window. Without [`ConvergeOptions`] a point runs the fixed discard, bitwise
//! as before.
//!
//! # The criterion
//!
//! The Poincare rows (X, X', Y, Y') of the convergence phase are taken in blocks of `block`
//! rows. After each block from the second on, the last block A and the one before it B are
//! compared as sets, never row by row (a torus section or a chaotic set never repeats
//! pointwise):
//!
//! - d = d_H(A, B), their Hausdorff distance (the most either set moved);
//! - s = the larger sampling scale of A and B, a set's largest distance from one of its rows to
//!   the nearest other row: for a settled cycle its return distance (rounding), for a torus or
//!   chaotic sample the gap between samples, the distance by which two samples of one and the
//!   same set can differ without the set having moved;
//! - the **residual** is max(0, d - s) / scale, scale the orbit's (the largest |component| of
//!   A and B, at least 1, as attractor identity's in `rotorsweep_explore`).
//!
//! The point has converged when the residual is at most `tolerance`. A period-p cycle still
//! settling moves by its drift over a whole block while its rows lie only p periods of drift
//! apart, so it is held until its change per block is below the tolerance; a sampled torus or
//! chaotic set passes once two blocks differ by no more than their own sampling. What the test
//! cannot see: a transient so slow that one block's rows look like a sample of a set (a
//! spiral whose radius shrinks by less than its angular spacing in a block); a larger block
//! sees more of it.
//!
//! The phase ends at the first block boundary where the point has converged, or when another
//! block would pass `cap` periods (at least two blocks always run); the kept window starts at
//! that period's row. The scalar path and the SIMD lanes feed the same rows through the same
//! [`Converger`], so they take the same decisions with the same floating-point operations.

/// How a point converges before its kept window (spec `numerics.converge`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergeOptions {
    /// Periods a block (rows compared as one set), at least 1.
    pub block: usize,
    /// The largest residual (relative to the orbit's scale) that counts as converged.
    pub tolerance: f64,
    /// The most periods the convergence phase runs after the discard (at least two blocks run
    /// whatever it says).
    pub cap: usize,
}

impl ConvergeOptions {
    /// The defaults: blocks of 64 periods (the rows attractor identity compares), a tolerance
    /// of 1e-4 of the orbit's scale, a cap of 2,000 periods.
    pub const DEFAULT: ConvergeOptions = ConvergeOptions {
        block: 64,
        tolerance: 1e-4,
        cap: 2000,
    };

    /// The block length the kernel runs (at least 1).
    pub fn block_periods(&self) -> usize {
        self.block.max(1)
    }

    /// The most periods the phase can run: the cap rounded down to whole blocks, at least two.
    pub fn max_periods(&self) -> usize {
        let b = self.block_periods();
        (self.cap / b).max(2).saturating_mul(b)
    }
}

impl Default for ConvergeOptions {
    fn default() -> Self {
        ConvergeOptions::DEFAULT
    }
}

/// How a point's convergence phase ended (None on a point without the mode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Convergence {
    /// Periods the phase ran after the discard (a multiple of the block; fewer if the point
    /// diverged in it).
    pub periods: usize,
    /// The residual of the last comparison of two blocks (module docs); None if the point
    /// diverged before two blocks ran.
    pub residual: Option<f64>,
    /// The residual was at most the tolerance. False for a point that reached the cap, and for
    /// one that diverged before converging.
    pub converged: bool,
}

/// The convergence phase of one point: the rows of its last two blocks and the decision.
#[derive(Clone, Debug)]
pub(crate) struct Converger {
    options: ConvergeOptions,
    /// The rows of the current comparison window (at most two blocks).
    rows: Vec<[f64; 4]>,
    /// Rows taken so far (periods of the phase).
    periods: usize,
    residual: Option<f64>,
    converged: bool,
    done: bool,
}

impl Converger {
    pub(crate) fn new(options: ConvergeOptions) -> Converger {
        Converger {
            options,
            rows: Vec::with_capacity(options.block_periods().saturating_mul(2).min(1 << 16)),
            periods: 0,
            residual: None,
            converged: false,
            done: false,
        }
    }

    /// At the start of a period of the phase, with the state there: true when the kept window
    /// starts at this row (converged, or the cap reached); otherwise the row is taken.
    pub(crate) fn at_boundary(&mut self, row: &[f64; 4]) -> bool {
        debug_assert!(!self.done);
        let b = self.options.block_periods();
        if self.periods >= 2 * b && self.periods.is_multiple_of(b) {
            let (older, last) = self.rows.split_at(self.rows.len() - b);
            let residual = residual(older, last);
            self.residual = Some(residual);
            // `<=` is false for NaN: a set with non-finite rows never converges.
            self.converged = residual <= self.options.tolerance;
            if self.converged || self.periods.saturating_add(b) > self.options.max_periods() {
                self.done = true;
                return true;
            }
            self.rows.drain(..b);
        }
        self.rows.push(*row);
        self.periods += 1;
        false
    }

    /// The outcome so far (final once `at_boundary` returned true or the point diverged).
    pub(crate) fn outcome(&self) -> Convergence {
        Convergence {
            periods: self.periods,
            residual: self.residual,
            converged: self.converged,
        }
    }
}

fn distance2(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + d[3] * d[3]
}

/// The squared directed distance from `from` to `to`: max over `from` of the nearest in `to`.
fn directed2(from: &[[f64; 4]], to: &[[f64; 4]]) -> f64 {
    let mut worst: f64 = 0.0;
    for a in from {
        let nearest = to
            .iter()
            .map(|b| distance2(a, b))
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(nearest);
    }
    worst
}

/// The squared sampling scale of a set: the largest distance from a row to its nearest other
/// row (0 for one row).
fn sampling2(set: &[[f64; 4]]) -> f64 {
    let mut worst: f64 = 0.0;
    for (i, a) in set.iter().enumerate() {
        let mut nearest = f64::INFINITY;
        for (j, b) in set.iter().enumerate() {
            if i != j {
                nearest = nearest.min(distance2(a, b));
            }
        }
        if nearest.is_finite() {
            worst = worst.max(nearest);
        }
    }
    worst
}

/// The residual of two consecutive blocks (module docs). NaN if a row is not finite.
pub(crate) fn residual(older: &[[f64; 4]], last: &[[f64; 4]]) -> f64 {
    let hausdorff = directed2(older, last).max(directed2(last, older)).sqrt();
    let sampling = sampling2(older).max(sampling2(last)).sqrt();
    let mut scale: f64 = 1.0;
    for row in older.iter().chain(last) {
        for v in row {
            scale = scale.max(v.abs());
        }
    }
    if older.iter().chain(last).flatten().any(|v| !v.is_finite()) {
        return f64::NAN;
    }
    (hausdorff - sampling).max(0.0) / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeating_cycle_converges_at_the_second_block() {
        let opts = ConvergeOptions {
            block: 4,
            tolerance: 1e-9,
            cap: 100,
        };
        let mut c = Converger::new(opts);
        let cycle = [[1.0, 0.0, 0.5, 0.0], [-1.0, 0.0, -0.5, 0.0]];
        let mut started = None;
        for m in 0..100 {
            if c.at_boundary(&cycle[m % 2]) {
                started = Some(m);
                break;
            }
        }
        assert_eq!(started, Some(8));
        let o = c.outcome();
        assert_eq!((o.periods, o.converged), (8, true));
        assert_eq!(o.residual, Some(0.0));
    }

    #[test]
    fn a_drifting_point_reaches_the_cap_unconverged() {
        let opts = ConvergeOptions {
            block: 4,
            tolerance: 1e-6,
            cap: 22,
        };
        let mut c = Converger::new(opts);
        let mut m = 0;
        while !c.at_boundary(&[m as f64 * 1e-3, 0.0, 0.0, 0.0]) {
            m += 1;
        }
        // The cap rounds down to 5 blocks.
        assert_eq!(m, 20);
        let o = c.outcome();
        assert!(!o.converged);
        assert_eq!(o.periods, 20);
        // Blocks 4 rows apart at 1e-3 a row move 4e-3, sampled 1e-3 apart: 3e-3.
        let r = o.residual.unwrap();
        assert!((r - 3e-3).abs() < 1e-12, "{r}");
    }

    #[test]
    fn a_non_finite_row_never_converges() {
        let r = residual(&[[f64::NAN, 0.0, 0.0, 0.0]], &[[0.0; 4]]);
        assert!(r.is_nan());
    }
}
