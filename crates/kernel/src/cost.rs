//! What a point costs before it runs: the work and the memory of every stage, modelled from
//! what this crate allocates and loops over.
//!
//! The model lives here, beside the code it describes, so that a change to an operator's
//! storage or to the classification changes the model in the same commit. Everything is
//! computed in `u64` with saturating arithmetic: a hostile spec (`memory` near `usize::MAX`,
//! `keep` = 2^32 - 1) gives `u64::MAX`, never a wrapped small number, so a limit compared with
//! it refuses it.
//!
//! Units: **work** counts the floating-point operations of the inner loops (one multiply-add
//! is 2, an RK4 step with its contact force about [`RK4_STEP_WORK`]); **bytes** are the peak
//! heap bytes the stage allocates, including the slack of growing vectors. The bench
//! (`cargo run --release -p rotorsweep-kernel --example cost`) prints the model beside measured
//! time and peak memory for a spread of specs; the README quotes the factor it finds.
//!
//! The stages of a point ([`point_cost`]):
//!
//! 1. Integration: `(discard + cap + keep) * N` RK4 steps (cap: the convergence phase at its
//!    most, 0 without the mode), each feeding both fractional operators
//!    (a CFE filter of order n: 2 (2n + 1) multiply-adds; GL: the sum over the history it holds,
//!    at most `min(memory + 1, step)` terms, plus shifting that history).
//! 2. The operators' memory: a CFE filter holds 4 (n + 1) numbers; GL its weights and history,
//!    which grow with the steps run up to the memory length (never beyond the steps of the run,
//!    whatever `memory` says).
//! 3. Lyapunov: a second trajectory over the kept window (the same per-step work and a copy of
//!    the operators), and a renormalisation over the whole state every `renormalise_every`
//!    periods.
//! 4. Poincare rows (`keep` of them, 4 numbers each) and classifying them: the period tests
//!    are linear in the rows (16 periods, three passes); the stretching test compares rows with
//!    rows, so it looks at the last [`crate::regime::MAX_STRETCH_ROWS`] rows only and its cost is
//!    bounded by that cap squared.
//! 5. The stored result: the Poincare rows as four little-endian f64 BLOBs and a fixed record.
//!
//! On demand ([`trajectory_cost`], [`spectrum_cost`]), the point is recomputed and its kept
//! window recorded every `stride` steps: rows of (T, X, X', Y, Y'), and for the spectrum a real
//! FFT over the X column.

pub use crate::operator::GL_INITIAL_WEIGHTS;
use crate::params::{Operator, PointParams};
use crate::regime::{MAX_PERIOD, MAX_STRETCH_ROWS};

/// Work of one RK4 step of (X, X', Y, Y') with the contact force (four accelerations, the
/// stage updates and the divergence test).
pub const RK4_STEP_WORK: u64 = 80;
/// Bytes of the per-point constants, forcing table aside (coefficients, state, bookkeeping).
pub const FIXED_BYTES: u64 = 4096;
/// Bytes of a stored point besides its Poincare rows (the row, its indicators, the regime).
pub const RESULT_FIXED_BYTES: u64 = 512;
/// Bytes one trajectory row takes while it is answered: five f64 columns, and in the JSON
/// answer five numbers as a JSON tree and as text (about 24 characters each).
pub const TRAJECTORY_ROW_BYTES: u64 = 5 * 8 + 5 * 32 + 5 * 26;
/// Work of encoding one trajectory row as JSON (five floats printed shortest-round-trip).
pub const TRAJECTORY_ROW_WORK: u64 = 5 * 200;

/// The modelled cost of one point, stage by stage (module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PointCost {
    /// RK4 steps of the reference trajectory, `(discard + cap + keep) * N`.
    pub steps: u64,
    /// RK4 steps of the perturbed trajectory (the kept window when the LLE is computed, else 0).
    pub lyapunov_steps: u64,
    /// The most history entries one fractional operator holds.
    pub operator_len: u64,
    /// Work of the integration, both trajectories, both operators.
    pub integration_work: u64,
    /// Work of the Lyapunov renormalisations.
    pub lyapunov_work: u64,
    /// Peak bytes of the operators (both axes, both trajectories) and the forcing table.
    pub operator_bytes: u64,
    /// Poincare rows recorded (`keep`).
    pub poincare_rows: u64,
    /// Work of classifying the rows (period tests and the capped stretching test) and of the
    /// convergence phase's set comparisons.
    pub classify_work: u64,
    /// Peak bytes of the rows and of classifying them.
    pub rows_bytes: u64,
    /// Bytes of the stored result.
    pub result_bytes: u64,
}

impl PointCost {
    /// All the work of the point.
    pub fn work(&self) -> u64 {
        self.integration_work
            .saturating_add(self.lyapunov_work)
            .saturating_add(self.classify_work)
    }

    /// The peak bytes the point allocates while it computes.
    pub fn bytes(&self) -> u64 {
        self.operator_bytes
            .saturating_add(self.rows_bytes)
            .saturating_add(FIXED_BYTES)
    }
}

/// The modelled cost of an on-demand trajectory or spectrum: the point recomputed, plus its
/// recorded rows (and the FFT).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DetailCost {
    /// The recomputed point.
    pub point: PointCost,
    /// Rows recorded over the kept window.
    pub rows: u64,
    /// FFT length (0 for a trajectory).
    pub fft_len: u64,
    /// Work of recording and answering the rows (and of the FFT).
    pub extra_work: u64,
    /// Peak bytes of the rows, the FFT and the answer.
    pub extra_bytes: u64,
}

impl DetailCost {
    /// All the work.
    pub fn work(&self) -> u64 {
        self.point.work().saturating_add(self.extra_work)
    }

    /// The peak bytes.
    pub fn bytes(&self) -> u64 {
        self.point.bytes().saturating_add(self.extra_bytes)
    }
}

fn u(v: usize) -> u64 {
    u64::try_from(v).unwrap_or(u64::MAX)
}

/// Sum over k = 1..=steps of min(k, len): the history terms a bounded operator sums.
fn history_terms(steps: u64, len: u64) -> u64 {
    let len = len.min(steps);
    // The ramp 1 + 2 + ... + len, then len for each step after it.
    let ramp = len.saturating_mul(len.saturating_add(1)) / 2;
    ramp.saturating_add(steps.saturating_sub(len).saturating_mul(len))
}

/// The modelled cost of computing `p` (module documentation).
pub fn point_cost(p: &PointParams) -> PointCost {
    let nm = &p.numerics;
    let n = u(nm.steps_per_period);
    let keep = u(nm.keep);
    // The convergence phase counts at its cap (`Numerics::max_periods`): the most it runs.
    let steps = u(nm.max_periods()).saturating_mul(n);
    let lyapunov_steps = if p.lyapunov.is_some() {
        keep.saturating_mul(n)
    } else {
        0
    };
    let trajectories: u64 = if p.lyapunov.is_some() { 2 } else { 1 };

    // Per operator: the history it holds at most, the work of its steps, its peak bytes.
    let (operator_len, op_work_ref, op_work_lyap, op_bytes) = match nm.operator {
        Operator::CfeEuler { order } => {
            let order = u(order);
            let per_step = order.saturating_mul(2).saturating_add(1).saturating_mul(4);
            // hp, q, u_hist, d_hist.
            let bytes = order.saturating_add(1).saturating_mul(4 * 8);
            (
                order,
                steps.saturating_mul(per_step),
                lyapunov_steps.saturating_mul(per_step),
                bytes,
            )
        }
        Operator::Gl { memory } => {
            // The history holds at most memory + 1 samples, and never more than the run's
            // steps, whatever memory says (a memory near usize::MAX is full memory).
            let len = memory
                .map_or(u64::MAX, |m| u(m).saturating_add(1))
                .min(steps.saturating_add(1));
            // Each step sums the history (a multiply-add a term) and shifts it by one.
            let work = |s: u64, offset: u64| {
                history_terms(s.saturating_add(offset), len)
                    .saturating_sub(history_terms(offset, len))
                    .saturating_mul(3)
            };
            let reference = work(steps, 0);
            // The perturbed trajectory starts at the kept window with the reference's history.
            let lyap = if p.lyapunov.is_some() {
                work(lyapunov_steps, steps.saturating_sub(lyapunov_steps))
            } else {
                0
            };
            // Weights: doubled from GL_INITIAL_WEIGHTS up to 2 len, the old copy alive while
            // the new one is computed; the history: a vector of len + 1 grown by doubling.
            let weights = GL_INITIAL_WEIGHTS.max(len.saturating_mul(2));
            let old = (GL_INITIAL_WEIGHTS / 2).max(len);
            let history = len.saturating_add(1).saturating_mul(2);
            let bytes = weights
                .saturating_add(old)
                .saturating_add(history)
                .saturating_mul(8);
            (len, reference, lyap, bytes)
        }
    };
    let integration_work = steps
        .saturating_add(lyapunov_steps)
        .saturating_mul(RK4_STEP_WORK)
        .saturating_add(op_work_ref.saturating_add(op_work_lyap).saturating_mul(2));
    // Forcing table: cos and sin at 2N half steps.
    let table_bytes = n.saturating_mul(2 * 2 * 8);
    let operator_bytes = op_bytes
        .saturating_mul(2 * trajectories)
        .saturating_add(table_bytes);

    // A renormalisation measures and rescales the whole discrete state (4 + both histories).
    let lyapunov_work = match p.lyapunov {
        Some(options) => {
            let every = u(options.renormalise_every.max(1));
            let count = (keep / every).saturating_add(1);
            let state = operator_len.saturating_mul(4).saturating_add(4);
            count.saturating_mul(state).saturating_mul(6)
        }
        None => 0,
    };

    // Period tests: residuals for p = 1..=16 (period_residuals, detect_period and the
    // converging test, which also collects the residuals), four components a row; the scale
    // pass; the capped nearest-neighbour stretching (about 12 operations a pair).
    let period_work = keep
        .saturating_mul(MAX_PERIOD as u64)
        .saturating_mul(3 * 4 * 2);
    let window = keep.min(MAX_STRETCH_ROWS as u64);
    let stretch_work = window.saturating_mul(window).saturating_mul(12);
    // The convergence phase compares two blocks of B rows at each of its blocks: two directed
    // distances and two sampling scales, B^2 pairs each (about 12 operations a pair); it holds
    // two blocks of rows.
    let (converge_work, converge_bytes) = match nm.converge {
        Some(c) => {
            let b = u(c.block_periods());
            let blocks = u(c.max_periods()) / b.max(1);
            let work = blocks
                .saturating_mul(b.saturating_mul(b))
                .saturating_mul(4 * 12);
            (work, b.saturating_mul(2 * 4 * 8))
        }
        None => (0, 0),
    };
    let classify_work = period_work
        .saturating_add(keep.saturating_mul(8))
        .saturating_add(stretch_work)
        .saturating_add(converge_work);
    // The rows (4 f64 each, grown by doubling: up to twice that), the converging test's
    // residuals, the stretching's log-ratios, the convergence phase's two blocks.
    let rows_bytes = keep
        .saturating_mul(4 * 8 * 2)
        .saturating_add(keep.saturating_mul(8))
        .saturating_add(window.saturating_mul(8))
        .saturating_add(converge_bytes);
    let result_bytes = keep
        .saturating_mul(4 * 8)
        .saturating_add(RESULT_FIXED_BYTES);

    PointCost {
        steps,
        lyapunov_steps,
        operator_len,
        integration_work,
        lyapunov_work,
        operator_bytes,
        poincare_rows: keep,
        classify_work,
        rows_bytes,
        result_bytes,
    }
}

/// The bytes a point of a continuation chain holds beyond [`point_cost`]'s: the state it starts
/// from, the operators' copy of its histories (point_cost models a GL history as growing from
/// empty, a chain's starts full), the final state it returns, and that state's encoding, each
/// at most [`crate::state_bytes`].
pub fn continuation_bytes(p: &PointParams) -> u64 {
    u(crate::continuation::state_bytes(&p.numerics)).saturating_mul(4)
}

/// Rows of the kept window recorded every `stride` steps.
fn detail_rows(p: &PointParams, stride: u64) -> u64 {
    let kept = u(p.numerics.keep).saturating_mul(u(p.numerics.steps_per_period));
    kept.div_ceil(stride.max(1))
}

/// The modelled cost of [`crate::trajectory`] of `p` at `stride`, answered as JSON.
pub fn trajectory_cost(p: &PointParams, stride: u64) -> DetailCost {
    let rows = detail_rows(p, stride);
    DetailCost {
        point: point_cost(p),
        rows,
        fft_len: 0,
        extra_work: rows.saturating_mul(TRAJECTORY_ROW_WORK),
        // The columns grow by doubling: up to twice their length while recorded.
        extra_bytes: rows.saturating_mul(TRAJECTORY_ROW_BYTES + 5 * 8),
    }
}

/// The modelled cost of the power spectrum of `p`'s X over the kept window at `stride`
/// ([`crate::spectrum::power_spectrum`] after [`crate::trajectory`]).
pub fn spectrum_cost(p: &PointParams, stride: u64) -> DetailCost {
    let rows = detail_rows(p, stride);
    // realfft plans a complex FFT of half the length; a length with large prime factors goes
    // through Bluestein's algorithm, a power-of-two FFT of at least twice the length. Model
    // that worst case: buffers of 2^ceil(log2(2 len)) complex numbers (16 bytes), four of them
    // (input, output, scratch, twiddles).
    let fft = rows
        .saturating_mul(2)
        .checked_next_power_of_two()
        .unwrap_or(u64::MAX);
    let log = u64::from(64 - fft.leading_zeros());
    let fft_work = fft.saturating_mul(log).saturating_mul(5);
    let fft_bytes = fft.saturating_mul(16 * 4);
    // The trajectory's five columns (grown by doubling), the windowed input, the output bins.
    let rows_bytes = rows.saturating_mul(5 * 8 * 2 + 8 + 16);
    DetailCost {
        point: point_cost(p),
        rows,
        fft_len: rows,
        extra_work: fft_work.saturating_add(rows.saturating_mul(20)),
        extra_bytes: rows_bytes.saturating_add(fft_bytes),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::LyapunovOptions;

    fn gl(memory: Option<usize>) -> PointParams {
        let mut p = PointParams::paper(0.5, 1.0);
        p.numerics.operator = Operator::Gl { memory };
        p
    }

    #[test]
    fn memory_near_usize_max_is_full_memory_not_a_wrapped_zero() {
        let huge = point_cost(&gl(Some(usize::MAX)));
        let full = point_cost(&gl(None));
        assert_eq!(huge, full);
        assert_eq!(huge.operator_len, 75_001);
        assert!(huge.bytes() > 75_000 * 8 * 4);
    }

    #[test]
    fn gl_memory_never_costs_more_than_the_run_holds() {
        let p = gl(Some(1_000_000_000_000_000));
        assert_eq!(point_cost(&p), point_cost(&gl(None)));
        assert!(point_cost(&p).bytes() < 16 << 20);
    }

    #[test]
    fn history_terms_is_the_sum_of_min_k_len() {
        for (steps, len) in [(0, 5), (3, 5), (5, 5), (10, 3), (100, 1), (7, 0)] {
            let want: u64 = (1..=steps).map(|k| k.min(len)).sum();
            assert_eq!(history_terms(steps, len), want, "{steps} {len}");
        }
    }

    #[test]
    fn every_stage_saturates_instead_of_wrapping() {
        let mut p = gl(Some(usize::MAX));
        p.numerics.steps_per_period = usize::MAX;
        p.numerics.keep = usize::MAX;
        p.numerics.discard = usize::MAX;
        p.lyapunov = Some(LyapunovOptions::default());
        let c = point_cost(&p);
        assert_eq!(c.steps, u64::MAX);
        assert_eq!(c.work(), u64::MAX);
        assert_eq!(c.bytes(), u64::MAX);
        assert_eq!(c.result_bytes, u64::MAX);
        assert_eq!(spectrum_cost(&p, 1).bytes(), u64::MAX);
        assert_eq!(trajectory_cost(&p, 1).rows, u64::MAX);
    }

    #[test]
    fn lyapunov_doubles_about_the_kept_window() {
        let mut p = PointParams::paper(0.5, 1.0);
        let without = point_cost(&p);
        p.lyapunov = Some(LyapunovOptions::default());
        let with = point_cost(&p);
        assert_eq!(with.lyapunov_steps, 50_000);
        assert!(with.work() > without.work() * 3 / 2);
        assert!(with.operator_bytes > without.operator_bytes);
    }

    #[test]
    fn classification_is_capped_at_the_stretching_window() {
        let mut p = PointParams::paper(0.5, 1.0);
        p.numerics.keep = 1_000_000;
        p.numerics.discard = 0;
        p.numerics.steps_per_period = 8;
        let c = point_cost(&p);
        let cap = MAX_STRETCH_ROWS as u64;
        assert!(c.classify_work < 1_000_000 * 400 + cap * cap * 12);
    }
}
