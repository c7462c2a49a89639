//! The SIMD fast path: CFE-Euler points advanced in lockstep, one point per lane.
//!
//! Every lane performs exactly the IEEE operations of the scalar reference path
//! ([`crate::rotor::rk4_step`], [`crate::rotor::acceleration`], [`crate::rotor::is_diverged`],
//! [`crate::operator::CfeFilter::push`], `point::run`) in the same order: the same association,
//! no fused multiply-add, the contact force blended to an explicit +0.0 out of contact, the same
//! filter summation order, the same forcing table entries. IEEE 754 makes add, sub, mul, div and
//! sqrt correctly rounded, so each lane's result is bitwise the scalar one whatever the vector
//! width. The tests in `tests/simd.rs` check that on every engine the CPU offers.
//!
//! Layout:
//!
//! - this module: the [`Native`] vector trait (one hardware vector), [`Multi`] (several hardware
//!   vectors used as one wider vector, so that independent dependency chains interleave and hide
//!   the latency of the serial filter and RK4 chains), and the per-engine entry points;
//! - `portable`: `wide::f64x4`, compiled for the target's baseline (SSE2 on x86-64, NEON on
//!   aarch64);
//! - `x86`: AVX2 (`__m256d`) and AVX-512F (`__m512d`) intrinsics, the only `unsafe` code;
//! - `queue`: the work queue (which points share lanes, which engine takes which point, lane
//!   refill and narrowing);
//! - `step`: the vector step over a period (filters, RK4, divergence test), generic over the
//!   vector type and compiled with and without the Lyapunov trajectory;
//! - `lanes`: the lane bookkeeping between steps (slots, Poincare rows, divergence, Lyapunov
//!   renormalisation, finished points) and the engine's driver loop.

use std::ops::{Add, Div, Mul, Sub};

mod lanes;
mod layout;
mod portable;
mod queue;
mod step;
#[cfg(target_arch = "x86_64")]
mod x86;

pub(crate) use layout::Stats;
pub(crate) use queue::{simd_key, Queue};

use crate::point::PointResult;

/// One vector of `LANES` f64 with the operations the kernel needs, each a single IEEE operation
/// per lane (never fused).
pub(crate) trait Native: Copy {
    /// Number of f64 lanes.
    const LANES: usize;
    /// A per-lane boolean.
    type Mask: Copy;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// The first `LANES` values of `s` (panics if `s` is shorter).
    fn load(s: &[f64]) -> Self;
    /// Writes the lanes to the first `LANES` values of `s` (panics if `s` is shorter).
    fn store(self, s: &mut [f64]);
    /// a + b.
    fn add(self, o: Self) -> Self;
    /// a - b.
    fn sub(self, o: Self) -> Self;
    /// a * b.
    fn mul(self, o: Self) -> Self;
    /// a / b.
    fn div(self, o: Self) -> Self;
    /// Correctly rounded square root.
    fn sqrt(self) -> Self;
    /// -a: flips the sign bit (so -(+0.0) = -0.0, as Rust's unary minus).
    fn neg(self) -> Self;
    /// |a|: clears the sign bit.
    fn abs(self) -> Self;
    /// a >= b (false if either is NaN).
    fn ge(self, o: Self) -> Self::Mask;
    /// a > b (false if either is NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// a <= b (false if either is NaN).
    fn le(self, o: Self) -> Self::Mask;
    /// a < b (false if either is NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// Per lane: `t` where `m`, else `f`.
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;
    /// Lane-wise and.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise or.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise not.
    fn not(a: Self::Mask) -> Self::Mask;
    /// Bit i set when lane i is true.
    fn bits(m: Self::Mask) -> u64;
}

/// `K` hardware vectors used as one vector of `K * B::LANES` lanes. Each operation is applied to
/// the `K` parts in turn; the parts are independent, so their instructions interleave.
#[derive(Clone, Copy)]
pub(crate) struct Multi<B, const K: usize>([B; K]);

macro_rules! multi_binary {
    ($($name:ident),*) => {$(
        #[inline(always)]
        fn $name(self, o: Self) -> Self {
            let mut r = self;
            for j in 0..K {
                r.0[j] = self.0[j].$name(o.0[j]);
            }
            r
        }
    )*};
}

macro_rules! multi_unary {
    ($($name:ident),*) => {$(
        #[inline(always)]
        fn $name(self) -> Self {
            let mut r = self;
            for j in 0..K {
                r.0[j] = self.0[j].$name();
            }
            r
        }
    )*};
}

macro_rules! multi_compare {
    ($($name:ident),*) => {$(
        #[inline(always)]
        fn $name(self, o: Self) -> Self::Mask {
            let mut m = [self.0[0].$name(o.0[0]); K];
            for j in 1..K {
                m[j] = self.0[j].$name(o.0[j]);
            }
            m
        }
    )*};
}

macro_rules! multi_mask_binary {
    ($($name:ident),*) => {$(
        #[inline(always)]
        fn $name(a: Self::Mask, b: Self::Mask) -> Self::Mask {
            let mut m = a;
            for (mj, bj) in m.iter_mut().zip(b) {
                *mj = B::$name(*mj, bj);
            }
            m
        }
    )*};
}

impl<B: Native, const K: usize> Native for Multi<B, K> {
    const LANES: usize = B::LANES * K;
    type Mask = [B::Mask; K];

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Multi([B::splat(x); K])
    }

    #[inline(always)]
    fn load(s: &[f64]) -> Self {
        let s = &s[..Self::LANES];
        let mut r = [B::splat(0.0); K];
        for (j, part) in r.iter_mut().enumerate() {
            *part = B::load(&s[j * B::LANES..]);
        }
        Multi(r)
    }

    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        let s = &mut s[..Self::LANES];
        for (j, part) in self.0.iter().enumerate() {
            part.store(&mut s[j * B::LANES..]);
        }
    }

    multi_binary!(add, sub, mul, div);
    multi_unary!(sqrt, neg, abs);
    multi_compare!(ge, gt, le, lt);
    multi_mask_binary!(and, or);

    #[inline(always)]
    fn select(m: Self::Mask, t: Self, f: Self) -> Self {
        let mut r = f;
        for ((rj, mj), tj) in r.0.iter_mut().zip(m).zip(t.0) {
            *rj = B::select(mj, tj, *rj);
        }
        r
    }

    #[inline(always)]
    fn not(a: Self::Mask) -> Self::Mask {
        let mut m = a;
        for mj in m.iter_mut() {
            *mj = B::not(*mj);
        }
        m
    }

    #[inline(always)]
    fn bits(m: Self::Mask) -> u64 {
        let mut b = 0;
        for (j, part) in m.iter().enumerate() {
            b |= B::bits(*part) << (j * B::LANES);
        }
        b
    }
}

macro_rules! multi_op {
    ($($tr:ident $name:ident),*) => {$(
        impl<B: Native, const K: usize> $tr for Multi<B, K> {
            type Output = Self;
            #[inline(always)]
            fn $name(self, o: Self) -> Self {
                Native::$name(self, o)
            }
        }
    )*};
}
multi_op!(Add add, Sub sub, Mul mul, Div div);

/// The vector types the lane engine runs on: [`Multi`] gives them the arithmetic operators.
pub(crate) trait Simd:
    Native + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
}

impl<B: Native, const K: usize> Simd for Multi<B, K> {}

/// The SIMD engines (the scalar reference path is not one of them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SimdEngine {
    /// `wide::f64x4` at the target's baseline features.
    Portable,
    /// AVX2 `__m256d`.
    Avx2,
    /// AVX-512F `__m512d`.
    Avx512,
}

impl SimdEngine {
    /// Whether this CPU can run the engine.
    pub(crate) fn is_supported(self) -> bool {
        match self {
            SimdEngine::Portable => true,
            #[cfg(target_arch = "x86_64")]
            SimdEngine::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            SimdEngine::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            SimdEngine::Avx2 | SimdEngine::Avx512 => false,
        }
    }
}

/// Runs the points of `queue` (one numerics group) on `engine` as the queue's engine `home`
/// until the queue is drained, appending (index, result) pairs to `out`. Several threads may
/// share one queue, each with its own `home`.
///
/// Returns what the run did (for tests).
///
/// # Panics
///
/// If the CPU does not support `engine`.
pub(crate) fn run(
    engine: SimdEngine,
    queue: &Queue<'_>,
    home: usize,
    out: &mut Vec<(usize, PointResult)>,
) -> Stats {
    assert!(
        engine.is_supported(),
        "the {engine:?} engine is not supported by this CPU"
    );
    match engine {
        SimdEngine::Portable => portable::run(queue, home, out),
        #[cfg(target_arch = "x86_64")]
        // Safety: `is_supported` checked above that the CPU has AVX2.
        SimdEngine::Avx2 => unsafe { x86::run_avx2(queue, home, out) },
        #[cfg(target_arch = "x86_64")]
        // Safety: `is_supported` checked above that the CPU has AVX-512F.
        SimdEngine::Avx512 => unsafe { x86::run_avx512(queue, home, out) },
        #[cfg(not(target_arch = "x86_64"))]
        SimdEngine::Avx2 | SimdEngine::Avx512 => unreachable!("checked by is_supported"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Numerics, PointParams};
    use crate::point::compute_point;

    /// 24 points in one group, alternately bounded (low speed, small orbit) and diverging in
    /// their first period (near resonance against a divergence radius of 0.5): lanes retire
    /// early and are refilled, the queue drains while lanes are still busy, and the engine must
    /// narrow. Results bitwise equal to the scalar path.
    #[test]
    fn refill_and_narrowing_paths_run_and_match_scalar() {
        let numerics = Numerics {
            steps_per_period: 100,
            discard: 3,
            keep: 6,
            divergence_radius: 0.5,
            ..Numerics::PAPER
        };
        let points: Vec<PointParams> = (0..24)
            .map(|i| {
                let mut p = if i % 2 == 0 {
                    let mut p = PointParams::paper(0.5, 0.3 + 0.01 * i as f64);
                    p.model.beta = 0.2;
                    p.model.big_g = 0.2;
                    p
                } else {
                    PointParams::paper(0.5, 0.95 + 0.01 * i as f64)
                };
                p.numerics = numerics;
                p
            })
            .collect();
        let want: Vec<PointResult> = points.iter().map(compute_point).collect();
        let indices: Vec<usize> = (0..points.len()).collect();
        for engine in [SimdEngine::Portable, SimdEngine::Avx2, SimdEngine::Avx512] {
            if !engine.is_supported() {
                continue;
            }
            let mut out = Vec::new();
            let stats = run(engine, &Queue::new(&points, &indices, 1), 0, &mut out);
            assert_eq!(stats.loads, 24, "{engine:?}");
            assert_eq!(stats.divergences, 12, "{engine:?}");
            assert!(stats.narrowings >= 1, "{engine:?}: {stats:?}");
            assert_eq!(out.len(), 24);
            for (i, r) in out {
                assert_eq!(
                    format!("{:?}", r),
                    format!("{:?}", want[i]),
                    "{engine:?} point {i}"
                );
                assert_eq!(r.max_r.to_bits(), want[i].max_r.to_bits());
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&r.poincare.x), bits(&want[i].poincare.x));
                assert_eq!(bits(&r.poincare.ydot), bits(&want[i].poincare.ydot));
            }
        }
    }

    /// Two engines sharing one queue (as on two threads) compute every point exactly once.
    #[test]
    fn engines_sharing_a_queue_take_each_point_once() {
        let points: Vec<PointParams> = (0..37)
            .map(|i| {
                let mut p = PointParams::paper(0.5, 0.5 + 0.05 * i as f64);
                p.numerics = Numerics {
                    steps_per_period: 50,
                    discard: 2,
                    keep: 3,
                    ..Numerics::PAPER
                };
                p
            })
            .collect();
        let indices: Vec<usize> = (0..points.len()).collect();
        let queue = Queue::new(&points, &indices, 3);
        let mut outs = [Vec::new(), Vec::new(), Vec::new()];
        // Engine 0 drains its own part and steals from the others before they start.
        let s0 = run(SimdEngine::Portable, &queue, 0, &mut outs[0]);
        let s1 = run(SimdEngine::Portable, &queue, 1, &mut outs[1]);
        let s2 = run(SimdEngine::Portable, &queue, 2, &mut outs[2]);
        assert_eq!(s0.loads + s1.loads + s2.loads, 37);
        assert_eq!(
            s0.loads, 37,
            "engine 0 steals what the others have not started"
        );
        let mut seen: Vec<usize> = outs.iter().flatten().map(|(i, _)| *i).collect();
        seen.sort_unstable();
        assert_eq!(seen, indices);
    }
}
