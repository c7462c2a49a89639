//! The work queue of the lane engines: which points may share lanes ([`simd_key`]), the order
//! in which engines on several threads take them ([`Queue`]). The two decisions that keep the
//! lanes busy (refilling a free lane with the next point at a period boundary, and, once the
//! queue is drained, moving the live lanes down to a narrower vector) are `Lanes::refill` and
//! `Lanes::narrow`, in `lanes`, beside the rest of the engine's bookkeeping.

use std::ops::Range;
use std::sync::{Mutex, MutexGuard};

use crate::params::{Operator, PointParams};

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
    pub(super) fn first(&self) -> Option<&'a PointParams> {
        self.indices.first().map(|&i| &self.points[i])
    }

    fn lock(&self, part: usize) -> MutexGuard<'_, Range<usize>> {
        // A poisoned part only means another engine panicked; the range itself is consistent.
        self.parts[part]
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Points left in engine `home`'s own part.
    pub(super) fn own_len(&self, home: usize) -> usize {
        self.lock(home % self.parts.len()).len()
    }

    /// The next point for engine `home`: (index into the caller's points, the point).
    pub(super) fn pop(&self, home: usize) -> Option<(usize, &'a PointParams)> {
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
