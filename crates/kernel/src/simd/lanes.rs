//! The lane engine: up to `L` CFE-Euler points advanced in lockstep, one point per lane.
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
//! window `head .. head + n`, newest first), and the kept-window accounting. The step loop keeps
//! the state in registers for a whole period and only leaves it at events: the end of a period
//! (Poincare sample, Lyapunov renormalisation, finished points, refill) and a divergence.
//!
//! Retiring lanes: a lane whose point diverges is "parked" at once (all its rows zeroed, its
//! coefficients too, so it stays exactly at rest, never touches the stator and never diverges);
//! a lane whose point finished is parked at the period boundary. Parked lanes are refilled with
//! the next point of the queue at the next period boundary (at most one period of idle lane time
//! per divergence). When the queue is drained and few lanes are left, the live lanes are moved
//! into the low lanes and the engine continues on a narrower vector type (16 -> 8 lanes on
//! AVX-512, 8 -> 4 on AVX2 and portable), so a batch's tail does not pay for empty lanes.
//!
//! Lyapunov: the perturbed trajectory of every lane is a second state (with its own histories)
//! in the same lanes, stepped after the reference with the same coefficients whenever at least
//! one lane has a running perturbed trajectory; its renormalisation once a period is done lane by
//! lane in scalar code, in `Rotor::distance`/`rescale_towards`'s order.

use std::ops::Range;
use std::sync::{Mutex, MutexGuard};

use super::Simd;
use crate::operator::CfeFilter;
use crate::params::{LyapunovOptions, Operator, PointParams};
use crate::point::{finish, Poincare, PointResult, Run, Status};
use crate::rotor::{Coefficients, ForcingTable};

/// What points of one lane engine must share.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct GroupKey {
    order: usize,
    steps_per_period: usize,
    discard: usize,
    keep: usize,
    radius_bits: u64,
    lyapunov: bool,
}

/// The group a point's lanes belong to, or `None` when the SIMD path does not handle it (GL
/// operators, order 0, N = 0, renormalising every 0 periods) and it takes the scalar path.
///
/// Lyapunov and plain points go to different groups, so that plain points never pay for a
/// second trajectory.
pub(crate) fn simd_key(p: &PointParams) -> Option<GroupKey> {
    let Operator::CfeEuler { order } = p.numerics.operator else {
        return None;
    };
    if order == 0 || p.numerics.steps_per_period == 0 {
        return None;
    }
    if p.lyapunov.is_some_and(|l| l.renormalise_every == 0) {
        return None;
    }
    Some(GroupKey {
        order,
        steps_per_period: p.numerics.steps_per_period,
        discard: p.numerics.discard,
        keep: p.numerics.keep,
        radius_bits: p.numerics.divergence_radius.to_bits(),
        lyapunov: p.lyapunov.is_some(),
    })
}

/// The points of one group, handed out one at a time to one or several engines (threads).
///
/// The indices are split into as many contiguous parts as there are engines; engine `home`
/// takes points from the front of its own part and, once that is empty, steals from the back of
/// the fullest other part, so engines on different threads stay busy until the group's end and
/// finish at about the same time.
pub(crate) struct Queue<'a> {
    points: &'a [PointParams],
    indices: &'a [usize],
    parts: Vec<Mutex<Range<usize>>>,
}

impl<'a> Queue<'a> {
    /// The points `points[i]` for i in `indices`, which must all have the same [`simd_key`],
    /// for `engines` engines (at least 1).
    pub(crate) fn new(points: &'a [PointParams], indices: &'a [usize], engines: usize) -> Self {
        debug_assert!(indices
            .windows(2)
            .all(|w| simd_key(&points[w[0]]) == simd_key(&points[w[1]])));
        let engines = engines.max(1);
        let parts = (0..engines)
            .map(|e| Mutex::new(e * indices.len() / engines..(e + 1) * indices.len() / engines))
            .collect();
        Queue {
            points,
            indices,
            parts,
        }
    }

    /// Any point of the group (they share the numerics).
    fn first(&self) -> Option<&'a PointParams> {
        self.indices.first().map(|&i| &self.points[i])
    }

    fn lock(&self, part: usize) -> MutexGuard<'_, Range<usize>> {
        // A poisoned part only means another engine panicked; the range itself is consistent.
        self.parts[part]
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Points left in engine `home`'s own part.
    fn own_len(&self, home: usize) -> usize {
        self.lock(home % self.parts.len()).len()
    }

    /// The next point for engine `home`: (index into the caller's points, the point).
    fn pop(&self, home: usize) -> Option<(usize, &'a PointParams)> {
        let home = home % self.parts.len();
        let take = |i: usize| (self.indices[i], &self.points[self.indices[i]]);
        if let Some(i) = self.lock(home).next() {
            return Some(take(i));
        }
        let fullest = (0..self.parts.len())
            .filter(|&p| p != home)
            .max_by_key(|&p| self.lock(p).len())?;
        self.lock(fullest).next_back().map(take)
    }
}

/// One quantity for every lane, aligned for full-width vector loads.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Row<const L: usize>([f64; L]);

impl<const L: usize> Row<L> {
    const ZERO: Row<L> = Row([0.0; L]);
}

/// Indices of the per-lane constants in `Lanes::coef`.
const BETA: usize = 0;
const INV_S2: usize = 1;
const KAPPA_S2: usize = 2;
const GRAV: usize = 3;
const FRICTION: usize = 4;
const DAMP: usize = 5;

/// The discrete state of one trajectory per lane.
struct Traj<const L: usize> {
    /// X, X', Y, Y' at T_k.
    state: [Row<L>; 4],
    /// Ring buffers of 2n rows: u and d histories of the X filter, then of the Y filter.
    ring: [Vec<Row<L>>; 4],
}

impl<const L: usize> Traj<L> {
    fn new(order: usize) -> Traj<L> {
        let ring = || vec![Row::ZERO; 2 * order];
        Traj {
            state: [Row::ZERO; 4],
            ring: [ring(), ring(), ring(), ring()],
        }
    }

    fn for_each_row(&mut self, f: &mut impl FnMut(&mut Row<L>)) {
        self.state.iter_mut().for_each(&mut *f);
        for ring in self.ring.iter_mut() {
            ring.iter_mut().for_each(&mut *f);
        }
    }
}

/// Benettin's method for one lane (`point::Lyapunov`'s bookkeeping).
struct LaneLyap {
    options: LyapunovOptions,
    running: bool,
    sum_log: f64,
    renormalisations: usize,
    failed: bool,
}

impl LaneLyap {
    /// `point::Lyapunov::exponent`, the same operations.
    fn exponent(&self) -> Option<f64> {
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

/// The point a lane is running.
struct Slot {
    /// Index into the caller's points.
    index: usize,
    /// Periods completed: the lane is at k = period N + phase.
    period: usize,
    poincare: Poincare,
    lyap: Option<LaneLyap>,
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
struct Lanes<'q, 'a, const L: usize> {
    queue: &'q Queue<'a>,
    /// This engine's part of the queue.
    home: usize,
    drained: bool,
    order: usize,
    steps: usize,
    discard: usize,
    /// discard + keep.
    total: usize,
    keep: usize,
    h: f64,
    h2: f64,
    h6: f64,
    radius2: f64,
    table: ForcingTable,
    /// beta, 1/s^2, kappa/s^2, G/s^2, f, damp.
    coef: [Row<L>; 6],
    /// h^-alpha p_0 .. h^-alpha p_n.
    hp: Vec<Row<L>>,
    /// q_0 .. q_n (q_0 unused).
    q: Vec<Row<L>>,
    /// The reference trajectory.
    r: Traj<L>,
    /// The perturbed trajectory (Lyapunov).
    p: Traj<L>,
    /// X^2 + Y^2 of the reference state.
    r2: Row<L>,
    max_r2: Row<L>,
    rub: Row<L>,
    /// 1.0 for lanes in their kept window, else 0.0.
    kept: Row<L>,
    /// 1.0 for lanes running a point, else 0.0.
    active: Row<L>,
    /// Ring buffer head: the histories are `ring[head .. head + n]`, newest first.
    head: usize,
    /// Lanes in use (the vector width of the current engine); lanes >= width are parked.
    width: usize,
    slots: Vec<Option<Slot>>,
    live: usize,
    running_lyap: usize,
    stats: Stats,
}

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
            total: nm.discard + nm.keep,
            keep: nm.keep,
            h: c.h,
            h2: c.h2,
            h6: c.h6,
            radius2: c.radius2,
            table: ForcingTable::new(nm.steps_per_period),
            coef: [Row::ZERO; 6],
            hp: vec![Row::ZERO; order + 1],
            q: vec![Row::ZERO; order + 1],
            r: Traj::new(order),
            p: Traj::new(order),
            r2: Row::ZERO,
            max_r2: Row::ZERO,
            rub: Row::ZERO,
            kept: Row::ZERO,
            active: Row::ZERO,
            head: 0,
            width,
            slots: (0..L).map(|_| None).collect(),
            live: 0,
            running_lyap: 0,
            stats: Stats::default(),
        }
    }

    /// Visits every row that holds one value per lane.
    fn for_each_row(&mut self, mut f: impl FnMut(&mut Row<L>)) {
        self.coef.iter_mut().for_each(&mut f);
        self.hp.iter_mut().for_each(&mut f);
        self.q.iter_mut().for_each(&mut f);
        self.r.for_each_row(&mut f);
        self.p.for_each_row(&mut f);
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
    fn park(&mut self, i: usize) {
        self.for_each_row(|r| r.0[i] = 0.0);
    }

    /// Starts point `p` (caller's index `index`) in parked lane i, at its initial state with
    /// empty histories.
    fn load(&mut self, i: usize, index: usize, p: &PointParams) {
        debug_assert!(self.slots[i].is_none());
        self.park(i);
        let [x0, _, y0, _] = p.model.initial.as_array();
        for (row, v) in self.r.state.iter_mut().zip(p.model.initial.as_array()) {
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
            self.coef[k].0[i] = v;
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
        self.slots[i] = Some(Slot {
            index,
            period: 0,
            poincare: Poincare::with_capacity(rows),
            lyap: p.lyapunov.map(|options| LaneLyap {
                options,
                running: false,
                sum_log: 0.0,
                renormalisations: 0,
                failed: false,
            }),
        });
        self.live += 1;
        self.stats.loads += 1;
    }

    /// Ends lane i's point with `status`, hands its result to `out`, parks the lane.
    fn finish_lane(
        &mut self,
        i: usize,
        status: Status,
        kept_steps: usize,
        out: &mut Vec<(usize, PointResult)>,
    ) {
        let slot = self.slots[i].take().expect("a live lane");
        self.live -= 1;
        if slot.lyap.as_ref().is_some_and(|l| l.running) {
            self.running_lyap -= 1;
        }
        let lle = match (status, &slot.lyap) {
            (Status::Ok, Some(l)) => l.exponent(),
            _ => None,
        };
        let run = Run {
            status,
            poincare: slot.poincare,
            lle,
            max_r2: self.max_r2.0[i],
            rub_steps: self.rub.0[i] as usize,
            kept_steps,
        };
        out.push((slot.index, finish(run)));
        self.park(i);
    }

    /// Lanes in `bits` diverged on the step at `phase` of their current period.
    fn diverge(&mut self, bits: u64, phase: usize, out: &mut Vec<(usize, PointResult)>) {
        let first_kept = self.discard * self.steps;
        for i in 0..self.width {
            if bits & (1 << i) == 0 {
                continue;
            }
            let period = self.slots[i].as_ref().expect("a live lane").period;
            let k = period * self.steps + phase;
            let kept_steps = if k >= first_kept {
                k - first_kept + 1
            } else {
                0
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
        let mut acc = -0.0f64;
        for (a, b) in self.p.state.iter().zip(self.r.state.iter()) {
            let d = a.0[i] - b.0[i];
            acc += d * d;
        }
        let window = self.head..self.head + self.order;
        for (pa, ra) in self.p.ring.iter().zip(self.r.ring.iter()) {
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
        let (p, r) = (&mut self.p, &self.r);
        for (a, b) in p.state.iter_mut().zip(r.state.iter()) {
            a.0[i] = b.0[i] + (a.0[i] - b.0[i]) * factor;
        }
        for (pa, ra) in p.ring.iter_mut().zip(r.ring.iter()) {
            for (a, b) in pa.iter_mut().zip(ra.iter()) {
                a.0[i] = b.0[i] + (a.0[i] - b.0[i]) * factor;
            }
        }
    }

    /// Zeroes lane i's perturbed trajectory (so a stopped one cannot feed NaNs or denormals
    /// into the vector loop).
    fn clear_perturbed(&mut self, i: usize) {
        self.p.for_each_row(&mut |r: &mut Row<L>| r.0[i] = 0.0);
    }

    /// After the last step of a period: Lyapunov renormalisation, then every lane's period
    /// count moves on.
    fn end_of_period(&mut self) {
        for i in 0..self.width {
            let Some(slot) = self.slots[i].as_ref() else {
                continue;
            };
            let due = match &slot.lyap {
                Some(l) if l.running => {
                    (slot.period + 1 - self.discard).is_multiple_of(l.options.renormalise_every)
                }
                _ => false,
            };
            if due {
                let d = self.distance(i);
                let slot = self.slots[i].as_mut().expect("a live lane");
                let l = slot.lyap.as_mut().expect("a Lyapunov lane");
                if !d.is_finite() || d == 0.0 {
                    l.failed = true;
                    l.running = false;
                    self.running_lyap -= 1;
                    self.clear_perturbed(i);
                } else {
                    l.sum_log += (d / l.options.d0).ln();
                    l.renormalisations += 1;
                    let factor = l.options.d0 / d;
                    self.rescale(i, factor);
                }
            }
            self.slots[i].as_mut().expect("a live lane").period += 1;
        }
    }

    /// At T_k with k mod N = 0: finished points out, new points in, Poincare samples, the
    /// perturbed trajectories of lanes entering their kept window; then maybe a narrower width.
    fn boundary(&mut self, widths: &[usize; 3], out: &mut Vec<(usize, PointResult)>) {
        for i in 0..self.width {
            loop {
                match &self.slots[i] {
                    Some(s) if s.period == self.total => {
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
            let state = self.r.state.map(|r| r.0[i]);
            let Some(slot) = self.slots[i].as_mut() else {
                continue;
            };
            if slot.period < self.discard {
                continue;
            }
            self.kept.0[i] = 1.0;
            slot.poincare.push(&state);
            if slot.period == self.discard {
                if let Some(l) = slot.lyap.as_mut() {
                    // `Lyapunov::start`: a copy of the reference displaced by d0 in X.
                    l.running = true;
                    let d0 = l.options.d0;
                    self.running_lyap += 1;
                    let (p, r) = (&mut self.p, &self.r);
                    for (a, b) in p.state.iter_mut().zip(r.state.iter()) {
                        a.0[i] = b.0[i];
                    }
                    for (pa, ra) in p.ring.iter_mut().zip(r.ring.iter()) {
                        for (a, b) in pa.iter_mut().zip(ra.iter()) {
                            a.0[i] = b.0[i];
                        }
                    }
                    p.state[0].0[i] += d0;
                }
            }
        }
        if self.drained {
            self.narrow(widths);
        }
    }

    /// With the queue drained: while the live lanes fit a narrower width, move them into the
    /// low lanes and switch to it.
    fn narrow(&mut self, widths: &[usize; 3]) {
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

/// The per-lane constants as vectors, plus the shared ones.
struct Co<S> {
    beta: S,
    inv_s2: S,
    kappa_s2: S,
    grav: S,
    f: S,
    damp: S,
    h: S,
    h2: S,
    h6: S,
    zero: S,
    one: S,
    two: S,
}

/// cos and sin of the forcing at T_k, T_k + h/2, T_k + h (`rk4_step`'s table entries).
struct Forcing<S> {
    c0: S,
    s0: S,
    c1: S,
    s1: S,
    c2: S,
    s2: S,
}

/// `rotor::acceleration`, lane-wise: the contact force only where R^2 >= 1 (blended with +0.0
/// elsewhere, so out-of-contact lanes add the scalar path's explicit +0.0), and no square root
/// or division at all when no lane is in contact. (Deciding that per hardware vector of a
/// [`super::Multi`] was measured slower: one well-predicted branch beats two.)
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn acceleration<S: Simd>(
    co: &Co<S>,
    x: S,
    y: S,
    r2: S,
    cos_t: S,
    sin_t: S,
    dx: S,
    dy: S,
) -> (S, S) {
    let contact = r2.ge(co.one);
    let (fx, fy) = if S::bits(contact) != 0 {
        let r = r2.sqrt();
        let g = (r - co.one) / r * co.kappa_s2;
        let fx = (g * (x - co.f * y)).neg();
        let fy = (g * (co.f * x + y)).neg();
        (
            S::select(contact, fx, co.zero),
            S::select(contact, fy, co.zero),
        )
    } else {
        (co.zero, co.zero)
    };
    let ax = co.beta * cos_t + fx - dx - x * co.inv_s2;
    let ay = co.beta * sin_t + fy - dy - y * co.inv_s2 - co.grav;
    (ax, ay)
}

/// `rotor::rk4_step`, lane-wise, with `r2` = x^2 + y^2 of the state already known.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rk4<S: Simd>(co: &Co<S>, t: &Forcing<S>, [x, v, y, w]: [S; 4], r2: S, dx: S, dy: S) -> [S; 4] {
    let (a1x, a1y) = acceleration(co, x, y, r2, t.c0, t.s0, dx, dy);
    let (x2, v2, y2, w2) = (
        x + co.h2 * v,
        v + co.h2 * a1x,
        y + co.h2 * w,
        w + co.h2 * a1y,
    );
    let (a2x, a2y) = acceleration(co, x2, y2, x2 * x2 + y2 * y2, t.c1, t.s1, dx, dy);
    let (x3, v3, y3, w3) = (
        x + co.h2 * v2,
        v + co.h2 * a2x,
        y + co.h2 * w2,
        w + co.h2 * a2y,
    );
    let (a3x, a3y) = acceleration(co, x3, y3, x3 * x3 + y3 * y3, t.c1, t.s1, dx, dy);
    let (x4, v4, y4, w4) = (x + co.h * v3, v + co.h * a3x, y + co.h * w3, w + co.h * a3y);
    let (a4x, a4y) = acceleration(co, x4, y4, x4 * x4 + y4 * y4, t.c2, t.s2, dx, dy);
    [
        x + co.h6 * (v + co.two * (v2 + v3) + v4),
        v + co.h6 * (a1x + co.two * (a2x + a3x) + a4x),
        y + co.h6 * (w + co.two * (w2 + w3) + w4),
        w + co.h6 * (a1y + co.two * (a2y + a3y) + a4y),
    ]
}

/// `CfeFilter::push` on the X and Y filters of one trajectory: feeds u_k = (ux, uy), returns
/// (d^x_k, d^y_k). The sums run as in the scalar filter: hp_0 u_k, then + hp_i u_{k-i} for
/// i = 1..n, then - q_i d_{k-i} for i = 1..n.
#[inline(always)]
fn filters<S: Simd, const L: usize>(
    hp: &[Row<L>],
    q: &[Row<L>],
    ring: &mut [Vec<Row<L>>; 4],
    head: usize,
    new_head: usize,
    ux: S,
    uy: S,
) -> (S, S) {
    let n = hp.len() - 1;
    let [rux, rdx, ruy, rdy] = ring;
    let hp0 = S::load(&hp[0].0);
    let mut ax = hp0 * ux;
    let mut ay = hp0 * uy;
    let (hpw, uxw, uyw) = (&hp[1..=n], &rux[head..head + n], &ruy[head..head + n]);
    for j in 0..n {
        let c = S::load(&hpw[j].0);
        ax = ax + c * S::load(&uxw[j].0);
        ay = ay + c * S::load(&uyw[j].0);
    }
    let (qw, dxw, dyw) = (&q[1..=n], &rdx[head..head + n], &rdy[head..head + n]);
    for j in 0..n {
        let c = S::load(&qw[j].0);
        ax = ax - c * S::load(&dxw[j].0);
        ay = ay - c * S::load(&dyw[j].0);
    }
    for (buf, v) in [(rux, ux), (rdx, ax), (ruy, uy), (rdy, ay)] {
        v.store(&mut buf[new_head].0);
        v.store(&mut buf[new_head + n].0);
    }
    (ax, ay)
}

/// Steps every lane from phase `start` to the end of the period, or until a live lane diverges.
/// Returns the phase reached (the step just taken was at phase - 1) and the diverged lanes.
#[inline(always)]
fn advance<S: Simd, const L: usize>(g: &mut Lanes<'_, '_, L>, start: usize) -> (usize, u64) {
    let load = |r: &Row<L>| S::load(&r.0);
    let co = Co {
        beta: load(&g.coef[BETA]),
        inv_s2: load(&g.coef[INV_S2]),
        kappa_s2: load(&g.coef[KAPPA_S2]),
        grav: load(&g.coef[GRAV]),
        f: load(&g.coef[FRICTION]),
        damp: load(&g.coef[DAMP]),
        h: S::splat(g.h),
        h2: S::splat(g.h2),
        h6: S::splat(g.h6),
        zero: S::splat(0.0),
        one: S::splat(1.0),
        two: S::splat(2.0),
    };
    let radius2 = S::splat(g.radius2);
    let inf = S::splat(f64::INFINITY);
    let kept = load(&g.kept).gt(co.zero);
    let active = load(&g.active).gt(co.zero);
    let lyap = g.running_lyap > 0;
    let (n, steps) = (g.order, g.steps);
    let table = &g.table;

    let mut s = g.r.state.map(|r| S::load(&r.0));
    let mut r2 = load(&g.r2);
    let mut ps = g.p.state.map(|r| S::load(&r.0));
    let mut max_r2 = load(&g.max_r2);
    let mut rub = load(&g.rub);
    let mut head = g.head;
    let mut phase = start;
    let mut diverged = 0;
    while phase < steps {
        // point::run's accounting of the state at T_k (kept window only).
        max_r2 = S::select(S::and(kept, r2.gt(max_r2)), r2, max_r2);
        rub = rub + S::select(S::and(kept, r2.ge(co.one)), co.one, co.zero);

        let j0 = 2 * phase;
        let j2 = if phase + 1 == steps { 0 } else { j0 + 2 };
        let t = Forcing {
            c0: S::splat(table.cos[j0]),
            s0: S::splat(table.sin[j0]),
            c1: S::splat(table.cos[j0 + 1]),
            s1: S::splat(table.sin[j0 + 1]),
            c2: S::splat(table.cos[j2]),
            s2: S::splat(table.sin[j2]),
        };
        let new_head = if head == 0 { n - 1 } else { head - 1 };

        let (dx, dy) = filters::<S, L>(&g.hp, &g.q, &mut g.r.ring, head, new_head, s[0], s[2]);
        s = rk4(&co, &t, s, r2, co.damp * dx, co.damp * dy);
        r2 = s[0] * s[0] + s[2] * s[2];

        if lyap {
            let pr2 = ps[0] * ps[0] + ps[2] * ps[2];
            let (dx, dy) =
                filters::<S, L>(&g.hp, &g.q, &mut g.p.ring, head, new_head, ps[0], ps[2]);
            ps = rk4(&co, &t, ps, pr2, co.damp * dx, co.damp * dy);
        }

        head = new_head;
        phase += 1;

        // rotor::is_diverged: !(r2 <= radius2) || !v.is_finite() || !w.is_finite().
        let finite = |a: S| a.abs().lt(inf);
        let bad = S::or(
            S::not(r2.le(radius2)),
            S::or(S::not(finite(s[1])), S::not(finite(s[3]))),
        );
        let bits = S::bits(S::and(bad, active));
        if bits != 0 {
            diverged = bits;
            break;
        }
    }
    for (row, v) in g.r.state.iter_mut().zip(s) {
        v.store(&mut row.0);
    }
    r2.store(&mut g.r2.0);
    if lyap {
        for (row, v) in g.p.state.iter_mut().zip(ps) {
            v.store(&mut row.0);
        }
    }
    max_r2.store(&mut g.max_r2.0);
    rub.store(&mut g.rub.0);
    g.head = head;
    (phase, diverged)
}

/// Runs every point of `queue` on lanes of type `S1` (`L` lanes), narrowing to `S2` and then
/// `S3` lanes for the tail, and appends (index, result) to `out`. Several threads may share the
/// queue, each with its own `home` part.
///
/// `#[inline(always)]` so that it is compiled into each engine's `#[target_feature]` function.
#[inline(always)]
pub(crate) fn run<S1: Simd, S2: Simd, S3: Simd, const L: usize>(
    queue: &Queue<'_>,
    home: usize,
    out: &mut Vec<(usize, PointResult)>,
) -> Stats {
    let widths = [S1::LANES, S2::LANES, S3::LANES];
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
    let mut g = Lanes::<L>::new(queue, home, first, width);
    g.boundary(&widths, out);
    let mut phase = 0;
    while g.live > 0 {
        let (reached, diverged) = if g.width == widths[0] {
            advance::<S1, L>(&mut g, phase)
        } else if g.width == widths[1] {
            advance::<S2, L>(&mut g, phase)
        } else {
            advance::<S3, L>(&mut g, phase)
        };
        if diverged != 0 {
            g.diverge(diverged, reached - 1, out);
        }
        if reached == g.steps {
            g.end_of_period();
            phase = 0;
            g.boundary(&widths, out);
        } else if g.live == 0 {
            // Every lane retired mid-period: restart the period clock for the next points.
            phase = 0;
            g.boundary(&widths, out);
        } else {
            phase = reached;
        }
    }
    g.stats
}
