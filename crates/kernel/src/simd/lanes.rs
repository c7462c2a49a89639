//! The lane engine's bookkeeping: up to `L` CFE-Euler points advanced in lockstep, one point
//! per lane, and everything that happens between vector steps.
//!
//! All lanes of an engine share the numerics (operator order n, N, discard, keep, divergence
//! radius) and so the time step and the forcing phase: every lane starts its point at a period
//! boundary, so T_k of every lane has the same phase k mod N and the forcing table entries are
//! broadcast, not gathered. The lanes have their own model parameters (and so their own filter
//! coefficients).
//!
//! Memory: one aligned row of `L` f64 per quantity (structure of arrays): the per-lane constants,
//! the filter coefficients, the state, the four filter histories as ring buffers of 2n rows (each
//! value written twice, at i and i + n, so that the n newest values are always the contiguous
//! window `head .. head + n`, newest first), and the kept-window accounting. The vector step
//! (`step`) keeps the state in registers for a whole period and only leaves it at events, which
//! this module handles: the end of a period (Poincare sample, Lyapunov renormalisation, finished
//! points, refill) and a divergence.
//!
//! Retiring lanes: a lane whose point diverges is "parked" at once (all its rows zeroed, its
//! coefficients too, so it stays exactly at rest, never touches the stator and never diverges);
//! a lane whose point finished is parked at the period boundary. Parked lanes are refilled with
//! the next point of the queue at the next period boundary (at most one period of idle lane time
//! per divergence). When the queue is drained and few lanes are left, the live lanes are moved
//! into the low lanes and the engine continues on a narrower vector type (16 -> 8 lanes on
//! AVX-512, 8 -> 4 on AVX2 and portable), so a batch's tail does not pay for empty lanes. Both
//! decisions are the work queue's (`Lanes::refill`, `Lanes::narrow`, below). The engine's memory
//! is `layout`.
//!
//! Lyapunov: the perturbed trajectory of every lane is a second discrete state (with its own
//! histories) in the same lanes, stepped after the reference with the same coefficients
//! whenever at least one lane has a running perturbed trajectory; its renormalisation once a
//! period is done lane by lane in scalar code, in `Rotor::distance`/`rescale_towards`'s order,
//! with the [`Benettin`] accumulator of the scalar path.

use super::layout::{DiscreteState, LaneLyapunov, Lanes, Row, Slot, Stats};
use super::queue::Queue;
use super::{step, Simd};
use crate::benettin::Benettin;
use crate::converge::Converger;
use crate::operator::CfeFilter;
use crate::params::{Operator, PointParams};
use crate::poincare::{Poincare, Status};
use crate::point::{finish, PointResult, Run};
use crate::rotor::{Coefficients, ForcingTable};

impl<'q, 'a, const L: usize> Lanes<'q, 'a, L> {
    fn new(queue: &'q Queue<'a>, home: usize, first: &PointParams, width: usize) -> Self {
        let Operator::CfeEuler { order } = first.numerics.operator else {
            unreachable!("simd_key admits CFE-Euler points only");
        };
        let c = Coefficients::new(first);
        let nm = &first.numerics;
        Lanes {
            queue,
            home,
            drained: false,
            order,
            steps: nm.steps_per_period,
            discard: nm.discard,
            keep: nm.keep,
            h: c.h,
            h2: c.h2,
            h6: c.h6,
            radius2: c.radius2,
            table: ForcingTable::new(nm.steps_per_period),
            coefficients: [Row::ZERO; 6],
            hp: vec![Row::ZERO; order + 1],
            q: vec![Row::ZERO; order + 1],
            reference: DiscreteState::new(order),
            perturbed: DiscreteState::new(order),
            r2: Row::ZERO,
            max_r2: Row::ZERO,
            rub: Row::ZERO,
            kept: Row::ZERO,
            active: Row::ZERO,
            head: 0,
            width,
            slots: (0..L).map(|_| None).collect(),
            live: 0,
            running_lyapunov: 0,
            stats: Stats::default(),
        }
    }

    /// Visits every row that holds one value per lane.
    pub(super) fn for_each_row(&mut self, mut f: impl FnMut(&mut Row<L>)) {
        self.coefficients.iter_mut().for_each(&mut f);
        self.hp.iter_mut().for_each(&mut f);
        self.q.iter_mut().for_each(&mut f);
        self.reference.for_each_row(&mut f);
        self.perturbed.for_each_row(&mut f);
        for row in [
            &mut self.r2,
            &mut self.max_r2,
            &mut self.rub,
            &mut self.kept,
            &mut self.active,
        ] {
            f(row);
        }
    }

    /// Zeroes every value of lane i: at rest, no forcing, no gravity, no filter.
    pub(super) fn park(&mut self, i: usize) {
        self.for_each_row(|r| r.0[i] = 0.0);
    }

    /// Starts point `p` (caller's index `index`) in parked lane i, at its initial state with
    /// empty histories.
    pub(super) fn load(&mut self, i: usize, index: usize, p: &PointParams) {
        debug_assert!(self.slots[i].is_none());
        self.park(i);
        let [x0, _, y0, _] = p.model.initial.as_array();
        for (row, v) in self
            .reference
            .state
            .iter_mut()
            .zip(p.model.initial.as_array())
        {
            row.0[i] = v;
        }
        // The step reads R^2 of the state it starts from; at rest it is the parked 0.0.
        self.r2.0[i] = x0 * x0 + y0 * y0;
        let c = Coefficients::new(p);
        debug_assert_eq!(c.h.to_bits(), self.h.to_bits());
        for (k, v) in [c.beta, c.inv_s2, c.kappa_s2, c.grav, c.f, c.damp]
            .into_iter()
            .enumerate()
        {
            self.coefficients[k].0[i] = v;
        }
        let filter = CfeFilter::new(p.model.alpha, self.order, self.h);
        for (row, v) in self.hp.iter_mut().zip(filter.scaled_numerator()) {
            row.0[i] = *v;
        }
        for (row, v) in self.q.iter_mut().zip(filter.denominator()) {
            row.0[i] = *v;
        }
        self.active.0[i] = 1.0;
        let rows = self.keep;
        let converger = p.numerics.converge.map(Converger::new);
        self.slots[i] = Some(Slot {
            index,
            period: 0,
            first_kept: match converger {
                None => Some(self.discard),
                Some(_) => None,
            },
            converger,
            poincare: Poincare::with_capacity(rows),
            lyapunov: p.lyapunov.map(|options| LaneLyapunov {
                benettin: Benettin::new(options),
                running: false,
            }),
        });
        self.live += 1;
        self.stats.loads += 1;
    }

    /// Ends lane i's point with `status`, hands its result to `out`, parks the lane.
    pub(super) fn finish_lane(
        &mut self,
        i: usize,
        status: Status,
        kept_steps: usize,
        out: &mut Vec<(usize, PointResult)>,
    ) {
        let slot = self.slots[i].take().expect("a live lane");
        self.live -= 1;
        if slot.lyapunov.as_ref().is_some_and(|l| l.running) {
            self.running_lyapunov -= 1;
        }
        let lle = match (status, &slot.lyapunov) {
            (Status::Ok, Some(l)) => l.benettin.exponent(),
            _ => None,
        };
        let run = Run {
            status,
            poincare: slot.poincare,
            lle,
            max_r2: self.max_r2.0[i],
            rub_steps: self.rub.0[i] as usize,
            kept_steps,
            convergence: slot.converger.as_ref().map(|c| c.outcome()),
        };
        out.push((slot.index, finish(run)));
        self.park(i);
    }

    /// Lanes in `bits` diverged on the step at `phase` of their current period.
    fn diverge(&mut self, bits: u64, phase: usize, out: &mut Vec<(usize, PointResult)>) {
        for i in 0..self.width {
            if bits & (1 << i) == 0 {
                continue;
            }
            let slot = self.slots[i].as_ref().expect("a live lane");
            let period = slot.period;
            let k = period * self.steps + phase;
            let kept_steps = match slot.first_kept {
                Some(f) if k >= f * self.steps => k - f * self.steps + 1,
                _ => 0,
            };
            self.finish_lane(i, Status::Diverged { period }, kept_steps, out);
            self.stats.divergences += 1;
        }
    }

    /// Euclidean distance between lane i's perturbed and reference trajectories over the whole
    /// discrete state, in `Rotor::distance`'s order: the 4 states, then the X filter's u and d
    /// histories, then the Y filter's, each newest first, summed left to right from -0.0 (as
    /// `Iterator::sum`).
    fn distance(&self, i: usize) -> f64 {
        let (p, r) = (&self.perturbed, &self.reference);
        let mut acc = -0.0f64;
        for (a, b) in p.state.iter().zip(r.state.iter()) {
            let d = a.0[i] - b.0[i];
            acc += d * d;
        }
        let window = self.head..self.head + self.order;
        for (pa, ra) in p.history.iter().zip(r.history.iter()) {
            for (a, b) in pa[window.clone()].iter().zip(ra[window.clone()].iter()) {
                let d = a.0[i] - b.0[i];
                acc += d * d;
            }
        }
        acc.sqrt()
    }

    /// Lane i's perturbed trajectory := reference + (perturbed - reference) * factor, over the
    /// whole discrete state (`Rotor::rescale_towards`; both copies of the ring values get the
    /// same value, so the rings stay consistent).
    fn rescale(&mut self, i: usize, factor: f64) {
        let (p, r) = (&mut self.perturbed, &self.reference);
        for (a, b) in p.state.iter_mut().zip(r.state.iter()) {
            a.0[i] = b.0[i] + (a.0[i] - b.0[i]) * factor;
        }
        for (pa, ra) in p.history.iter_mut().zip(r.history.iter()) {
            for (a, b) in pa.iter_mut().zip(ra.iter()) {
                a.0[i] = b.0[i] + (a.0[i] - b.0[i]) * factor;
            }
        }
    }

    /// After the last step of a period: Lyapunov renormalisation, then every lane's period
    /// count moves on.
    fn end_of_period(&mut self) {
        for i in 0..self.width {
            let Some(slot) = self.slots[i].as_mut() else {
                continue;
            };
            // Periods completed with this one (the kept window began at `first_kept`; a
            // running Lyapunov lane is in it).
            let completed = slot.period + 1;
            slot.period += 1;
            let first = slot.first_kept.unwrap_or(0);
            let due = match &slot.lyapunov {
                Some(l) if l.running => l.benettin.due(completed - first),
                _ => false,
            };
            if !due {
                continue;
            }
            let d = self.distance(i);
            let slot = self.slots[i].as_mut().expect("a live lane");
            let l = slot.lyapunov.as_mut().expect("a Lyapunov lane");
            match l.benettin.renormalise(d) {
                Some(factor) => self.rescale(i, factor),
                None => {
                    // Zeroed, so that a stopped trajectory cannot feed NaNs or denormals into
                    // the vector loop.
                    l.running = false;
                    self.running_lyapunov -= 1;
                    self.perturbed
                        .for_each_row(&mut |r: &mut Row<L>| r.0[i] = 0.0);
                }
            }
        }
    }

    /// At T_k with k mod N = 0: finished points out, new points in, Poincare samples, the
    /// perturbed trajectories of lanes entering their kept window; then maybe a narrower width.
    fn boundary(&mut self, widths: &[usize; 3], out: &mut Vec<(usize, PointResult)>) {
        for i in 0..self.width {
            self.refill_and_converge(i, out);
            let state = self.reference.state.map(|r| r.0[i]);
            let Some(slot) = self.slots[i].as_mut() else {
                continue;
            };
            let Some(first) = slot.first_kept.filter(|&f| slot.period >= f) else {
                continue;
            };
            self.kept.0[i] = 1.0;
            slot.poincare.push(&state);
            if slot.period == first {
                if let Some(l) = slot.lyapunov.as_mut() {
                    // `Lyapunov::start`: a copy of the reference displaced by d0 in X.
                    l.running = true;
                    self.running_lyapunov += 1;
                    self.perturbed.copy_lane(i, &self.reference);
                    self.perturbed.state[0].0[i] += l.benettin.d0();
                }
            }
        }
        if self.drained {
            self.narrow(widths);
        }
    }
}

/// Runs every point of `queue` on lanes of type `Wide` (`L` lanes), narrowing to `Narrower` and
/// then `Narrowest` lanes for the tail, and appends (index, result) to `out`. Several threads
/// may share the queue, each with its own `home` part.
///
/// `#[inline(always)]` so that it is compiled into each engine's `#[target_feature]` function.
#[inline(always)]
pub(crate) fn run<Wide: Simd, Narrower: Simd, Narrowest: Simd, const L: usize>(
    queue: &Queue<'_>,
    home: usize,
    out: &mut Vec<(usize, PointResult)>,
) -> Stats {
    let widths = [Wide::LANES, Narrower::LANES, Narrowest::LANES];
    assert!(
        widths[0] == L && widths[1] <= widths[0] && widths[2] <= widths[1] && L <= 64,
        "lane widths must shrink and fit a u64 mask"
    );
    let Some(first) = queue.first() else {
        return Stats::default();
    };
    let len = queue.own_len(home);
    let width = widths
        .iter()
        .rev()
        .copied()
        .find(|&w| w >= len)
        .unwrap_or(widths[0]);
    let mut lanes = Lanes::<L>::new(queue, home, first, width);
    lanes.boundary(&widths, out);
    let mut phase = 0;
    while lanes.live > 0 {
        let (reached, diverged) = if lanes.width == widths[0] {
            step::advance::<Wide, L>(&mut lanes, phase)
        } else if lanes.width == widths[1] {
            step::advance::<Narrower, L>(&mut lanes, phase)
        } else {
            step::advance::<Narrowest, L>(&mut lanes, phase)
        };
        if diverged != 0 {
            lanes.diverge(diverged, reached - 1, out);
        }
        if reached == lanes.steps {
            lanes.end_of_period();
            phase = 0;
            lanes.boundary(&widths, out);
        } else if lanes.live == 0 {
            // Every lane retired mid-period: restart the period clock for the next points.
            phase = 0;
            lanes.boundary(&widths, out);
        } else {
            phase = reached;
        }
    }
    lanes.stats
}

/// The work queue's two decisions (module docs of `queue`).
impl<const L: usize> Lanes<'_, '_, L> {
    /// At a period boundary: while lane i's point has run all its periods, hands its result to
    /// `out` and loads the next point of the queue into the lane (a point of zero periods
    /// finishes at once, so this loops). Marks the engine drained when the queue is empty.
    pub(super) fn refill(&mut self, i: usize, out: &mut Vec<(usize, PointResult)>) {
        loop {
            match &self.slots[i] {
                Some(s) if s.first_kept.is_some_and(|f| s.period == f + self.keep) => {
                    let kept_steps = self.keep * self.steps;
                    self.finish_lane(i, Status::Ok, kept_steps, out);
                }
                Some(_) => break,
                None if self.drained => break,
                None => match self.queue.pop(self.home) {
                    Some((index, p)) => self.load(i, index, p),
                    None => {
                        self.drained = true;
                        break;
                    }
                },
            }
        }
    }

    /// [`Lanes::refill`], then the convergence phase's step of lane i's point at this boundary
    /// (`point::run`'s order: the converger sees the row before the kept window may start at
    /// it). A point that starts a kept window of 0 periods here finishes at once, and the lane
    /// takes the next point, so this loops.
    fn refill_and_converge(&mut self, i: usize, out: &mut Vec<(usize, PointResult)>) {
        loop {
            self.refill(i, out);
            let state = self.reference.state.map(|r| r.0[i]);
            let Some(slot) = self.slots[i].as_mut() else {
                return;
            };
            if slot.first_kept.is_some() || slot.period < self.discard {
                return;
            }
            let conv = slot.converger.as_mut().expect("a converging lane");
            if !conv.at_boundary(&state) {
                return;
            }
            slot.first_kept = Some(slot.period);
            if self.keep > 0 {
                return;
            }
        }
    }

    /// With the queue drained: while the live lanes fit a narrower width, move them into the
    /// low lanes and switch to it.
    pub(super) fn narrow(&mut self, widths: &[usize; 3]) {
        while let Some(next) = widths.iter().copied().find(|&w| w < self.width) {
            if self.live > next {
                break;
            }
            let mut free = 0;
            for from in next..self.width {
                if self.slots[from].is_none() {
                    continue;
                }
                while self.slots[free].is_some() {
                    free += 1;
                }
                self.for_each_row(|r| r.0[free] = r.0[from]);
                self.park(from);
                self.slots[free] = self.slots[from].take();
            }
            self.width = next;
            self.stats.narrowings += 1;
        }
    }
}
