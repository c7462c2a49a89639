//! The lane engine's memory: one aligned row of `L` f64 per quantity ([`Row`], structure of
//! arrays), the discrete state of one trajectory per lane, the point each lane runs, and the
//! engine state ([`Lanes`]) that the bookkeeping between vector steps (`lanes`), the vector
//! step itself (`step`) and the work queue's decisions all work on. Data only: it sits below
//! the three so that none of them has to import another for it.

use super::queue::Queue;
use crate::benettin::Benettin;
use crate::converge::Converger;
use crate::poincare::Poincare;
use crate::rotor::ForcingTable;

/// One quantity for every lane, aligned for full-width vector loads.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct Row<const L: usize>(pub(super) [f64; L]);

impl<const L: usize> Row<L> {
    pub(super) const ZERO: Row<L> = Row([0.0; L]);
}

/// Indices of the per-lane constants in [`Lanes::coefficients`] (`rotor::Coefficients`' fields).
pub(super) const BETA: usize = 0;
pub(super) const INV_S2: usize = 1;
pub(super) const KAPPA_S2: usize = 2;
pub(super) const GRAV: usize = 3;
pub(super) const FRICTION: usize = 4;
pub(super) const DAMP: usize = 5;

/// The whole discrete state of one trajectory per lane (`rotor::Rotor` lane-wise, without k).
pub(super) struct DiscreteState<const L: usize> {
    /// X, X', Y, Y' at T_k.
    pub(super) state: [Row<L>; 4],
    /// The filter histories as ring buffers of 2n rows: u and d of the X filter, then u and d
    /// of the Y filter.
    pub(super) history: [Vec<Row<L>>; 4],
}

impl<const L: usize> DiscreteState<L> {
    pub(super) fn new(order: usize) -> DiscreteState<L> {
        let ring = || vec![Row::ZERO; 2 * order];
        DiscreteState {
            state: [Row::ZERO; 4],
            history: [ring(), ring(), ring(), ring()],
        }
    }

    pub(super) fn for_each_row(&mut self, f: &mut impl FnMut(&mut Row<L>)) {
        self.state.iter_mut().for_each(&mut *f);
        for ring in self.history.iter_mut() {
            ring.iter_mut().for_each(&mut *f);
        }
    }

    /// Lane i := the other state's lane i, over the whole discrete state.
    pub(super) fn copy_lane(&mut self, i: usize, from: &DiscreteState<L>) {
        for (a, b) in self.state.iter_mut().zip(from.state.iter()) {
            a.0[i] = b.0[i];
        }
        for (pa, ra) in self.history.iter_mut().zip(from.history.iter()) {
            for (a, b) in pa.iter_mut().zip(ra.iter()) {
                a.0[i] = b.0[i];
            }
        }
    }
}

/// One lane's Lyapunov estimate: the shared accumulator, and whether the lane's perturbed
/// trajectory is being stepped (from the first kept step until the point ends or the estimate
/// fails).
pub(super) struct LaneLyapunov {
    pub(super) benettin: Benettin,
    pub(super) running: bool,
}

/// The point a lane is running.
pub(super) struct Slot {
    /// Index into the caller's points.
    pub(super) index: usize,
    /// Periods completed: the lane is at k = period N + phase.
    pub(super) period: usize,
    /// The period the kept window starts at: the discard, or (convergence mode) None until
    /// the converger decides.
    pub(super) first_kept: Option<usize>,
    /// The convergence phase, for a point with the mode.
    pub(super) converger: Option<Converger>,
    /// The rows recorded so far.
    pub(super) poincare: Poincare,
    /// The Lyapunov estimate, for a point that asks for one.
    pub(super) lyapunov: Option<LaneLyapunov>,
}

/// What an engine run did, for the tests that check the refill and narrowing paths run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Stats {
    /// Points started in a lane.
    pub loads: usize,
    /// Switches to a narrower vector type.
    pub narrowings: usize,
    /// Lanes retired by divergence.
    pub divergences: usize,
}

/// The whole engine state.
pub(super) struct Lanes<'q, 'a, const L: usize> {
    /// Where the points come from.
    pub(super) queue: &'q Queue<'a>,
    /// This engine's part of the queue.
    pub(super) home: usize,
    /// The queue had no point left for this engine.
    pub(super) drained: bool,
    /// The operator order n.
    pub(super) order: usize,
    /// N, steps per period.
    pub(super) steps: usize,
    pub(super) discard: usize,
    pub(super) keep: usize,
    /// h, h / 2, h / 6 and the squared divergence radius (the same for every lane).
    pub(super) h: f64,
    pub(super) h2: f64,
    pub(super) h6: f64,
    pub(super) radius2: f64,
    pub(super) table: ForcingTable,
    /// beta, 1/s^2, kappa/s^2, G/s^2, f, damp (indexed by [`BETA`] ..).
    pub(super) coefficients: [Row<L>; 6],
    /// h^-alpha p_0 .. h^-alpha p_n.
    pub(super) hp: Vec<Row<L>>,
    /// q_0 .. q_n (q_0 unused).
    pub(super) q: Vec<Row<L>>,
    /// The reference trajectory.
    pub(super) reference: DiscreteState<L>,
    /// The perturbed trajectory (Lyapunov).
    pub(super) perturbed: DiscreteState<L>,
    /// X^2 + Y^2 of the reference state.
    pub(super) r2: Row<L>,
    /// max R^2 over the kept window so far.
    pub(super) max_r2: Row<L>,
    /// Kept steps with R >= 1 so far.
    pub(super) rub: Row<L>,
    /// 1.0 for lanes in their kept window, else 0.0.
    pub(super) kept: Row<L>,
    /// 1.0 for lanes running a point, else 0.0.
    pub(super) active: Row<L>,
    /// Ring buffer head: the histories are `history[head .. head + n]`, newest first.
    pub(super) head: usize,
    /// Lanes in use (the vector width of the current engine); lanes >= width are parked.
    pub(super) width: usize,
    /// The point of each lane, `None` for a parked lane.
    pub(super) slots: Vec<Option<Slot>>,
    /// Lanes running a point.
    pub(super) live: usize,
    /// Lanes whose perturbed trajectory is being stepped.
    pub(super) running_lyapunov: usize,
    pub(super) stats: Stats,
}
