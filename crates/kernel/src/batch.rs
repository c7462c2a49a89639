//! The batch interface: many parameter sets in, results out, in the same order.
//!
//! Callers hand over a slice of points and get one result per point. How the batch is computed
//! (the scalar reference path, or SIMD lanes advancing several points in lockstep) is this
//! module's business; every path gives bitwise the same result for a point, whatever batch it
//! sits in or where.
//!
//! The SIMD engines take CFE-Euler points (the paper's operator); the points of a batch are
//! grouped by numerics (operator order, N, discard, keep, divergence radius) and by whether they
//! compute a Lyapunov exponent, and each group runs on its own lanes. Gruenwald-Letnikov points
//! (and the degenerate numerics listed at [`Engine`]) take the scalar path whatever the engine.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::params::PointParams;
use crate::point::{compute_point, PointResult};
use crate::simd::{self, simd_key, Queue, SimdEngine};

/// Which implementation computes a batch.
///
/// The SIMD engines run CFE-Euler points with order >= 1, N >= 1 and (with a Lyapunov
/// exponent) `renormalise_every >= 1`; any other point of a batch takes the scalar path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Engine {
    /// The fastest engine this CPU offers: AVX-512, else AVX2, else portable (on an AVX-512 CPU,
    /// AVX2 for groups of at most 4 points a thread, which cannot fill a 512-bit vector).
    #[default]
    Auto,
    /// The scalar reference path, one point at a time.
    Scalar,
    /// Portable SIMD (`wide::f64x4`, the target's baseline features: SSE2 on x86-64, NEON on
    /// aarch64), 8 lanes; runs on every CPU.
    Portable,
    /// AVX2, 8 lanes (two `__m256d`); x86-64 CPUs with AVX2 only.
    Avx2,
    /// AVX-512F, 16 lanes (two `__m512d`); x86-64 CPUs with AVX-512F only.
    Avx512,
}

impl Engine {
    /// Whether this CPU can run the engine (always true for `Auto`, `Scalar` and `Portable`).
    pub fn is_supported(self) -> bool {
        match self.simd() {
            Some(e) => e.is_supported(),
            None => true,
        }
    }

    /// The engine `Auto` stands for on this CPU; any other engine is itself.
    pub fn resolve(self) -> Engine {
        match self {
            Engine::Auto if Engine::Avx512.is_supported() => Engine::Avx512,
            Engine::Auto if Engine::Avx2.is_supported() => Engine::Avx2,
            Engine::Auto => Engine::Portable,
            e => e,
        }
    }

    /// A short lowercase name: "auto", "scalar", "portable", "avx2", "avx512".
    pub fn name(self) -> &'static str {
        match self {
            Engine::Auto => "auto",
            Engine::Scalar => "scalar",
            Engine::Portable => "portable",
            Engine::Avx2 => "avx2",
            Engine::Avx512 => "avx512",
        }
    }

    fn simd(self) -> Option<SimdEngine> {
        match self.resolve() {
            Engine::Portable => Some(SimdEngine::Portable),
            Engine::Avx2 => Some(SimdEngine::Avx2),
            Engine::Avx512 => Some(SimdEngine::Avx512),
            Engine::Auto | Engine::Scalar => None,
        }
    }
}

/// The engines this CPU can run, slowest first: always `Scalar` and `Portable`, then `Avx2`
/// and `Avx512` where the CPU has them (`Auto` is not listed).
pub fn available_engines() -> Vec<Engine> {
    [
        Engine::Scalar,
        Engine::Portable,
        Engine::Avx2,
        Engine::Avx512,
    ]
    .into_iter()
    .filter(|e| e.is_supported())
    .collect()
}

/// The SIMD engine for a group of which each engine runs about `per_engine` points: the
/// resolved engine, except that `Auto` takes AVX2's 4-lane vectors over AVX-512's 8 for groups of
/// at most 4 points a thread (too few to fill a `__m512d`; the shorter latency of 256-bit sqrt
/// and division wins). Every engine gives the same bits, so this only changes the speed.
fn group_engine(requested: Engine, resolved: SimdEngine, per_engine: usize) -> SimdEngine {
    if requested == Engine::Auto
        && resolved == SimdEngine::Avx512
        && per_engine <= 4
        && SimdEngine::Avx2.is_supported()
    {
        SimdEngine::Avx2
    } else {
        resolved
    }
}

/// The points of a batch sorted by path: the scalar ones, and the SIMD groups (indices into the
/// batch, in input order).
struct Plan {
    scalar: Vec<usize>,
    groups: Vec<Vec<usize>>,
}

fn plan(points: &[PointParams]) -> Plan {
    let mut scalar = Vec::new();
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut by_key = HashMap::new();
    for (i, p) in points.iter().enumerate() {
        match simd_key(p) {
            None => scalar.push(i),
            Some(key) => {
                let g = *by_key.entry(key).or_insert_with(|| {
                    groups.push(Vec::new());
                    groups.len() - 1
                });
                groups[g].push(i);
            }
        }
    }
    Plan { scalar, groups }
}

fn place(
    slots: &mut [Option<PointResult>],
    results: impl IntoIterator<Item = (usize, PointResult)>,
) {
    for (i, r) in results {
        slots[i] = Some(r);
    }
}

fn unwrap_all(slots: Vec<Option<PointResult>>) -> Vec<PointResult> {
    slots
        .into_iter()
        .map(|r| r.expect("every point computed"))
        .collect()
}

/// Computes every point of `points` on the calling thread, with the given engine.
///
/// # Panics
///
/// If the CPU does not support `engine` (see [`Engine::is_supported`]).
pub fn compute_batch_with(engine: Engine, points: &[PointParams]) -> Vec<PointResult> {
    assert!(
        engine.is_supported(),
        "the {} engine is not supported by this CPU",
        engine.name()
    );
    let Some(simd_engine) = engine.simd() else {
        return points.iter().map(compute_point).collect();
    };
    let plan = plan(points);
    let mut slots: Vec<Option<PointResult>> = (0..points.len()).map(|_| None).collect();
    place(
        &mut slots,
        plan.scalar.iter().map(|&i| (i, compute_point(&points[i]))),
    );
    let mut out = Vec::with_capacity(points.len());
    for group in &plan.groups {
        let e = group_engine(engine, simd_engine, group.len());
        simd::run(e, &Queue::new(points, group, 1), 0, &mut out);
    }
    place(&mut slots, out);
    unwrap_all(slots)
}

/// Computes every point of `points` on the calling thread with the fastest path.
pub fn compute_batch(points: &[PointParams]) -> Vec<PointResult> {
    compute_batch_with(Engine::Auto, points)
}

/// Computes every point of `points` on the current rayon thread pool with the fastest path;
/// results in input order, bitwise equal to [`compute_batch`]'s.
pub fn compute_points_parallel(points: &[PointParams]) -> Vec<PointResult> {
    compute_points_parallel_with(Engine::Auto, points)
}

/// Computes every point of `points` on the current rayon thread pool with the given engine;
/// results in input order.
///
/// Each SIMD group runs one lane engine per pool thread; the engines pull points from a shared
/// queue as their lanes free up, so the threads stay busy until the group's last points (which
/// then run on narrower lanes). Scalar points are spread over the pool one by one.
///
/// # Panics
///
/// If the CPU does not support `engine`.
pub fn compute_points_parallel_with(engine: Engine, points: &[PointParams]) -> Vec<PointResult> {
    assert!(
        engine.is_supported(),
        "the {} engine is not supported by this CPU",
        engine.name()
    );
    let Some(simd_engine) = engine.simd() else {
        return points.par_iter().map(compute_point).collect();
    };
    let plan = plan(points);
    let mut slots: Vec<Option<PointResult>> = (0..points.len()).map(|_| None).collect();
    let scalar: Vec<(usize, PointResult)> = plan
        .scalar
        .par_iter()
        .map(|&i| (i, compute_point(&points[i])))
        .collect();
    place(&mut slots, scalar);
    let threads = rayon::current_num_threads().max(1);
    for group in &plan.groups {
        let engines = threads.min(group.len());
        let queue = Queue::new(points, group, engines);
        let e = group_engine(engine, simd_engine, group.len().div_ceil(engines));
        let outs: Vec<Vec<(usize, PointResult)>> = (0..engines)
            .into_par_iter()
            .map(|home| {
                let mut out = Vec::new();
                simd::run(e, &queue, home, &mut out);
                out
            })
            .collect();
        place(&mut slots, outs.into_iter().flatten());
    }
    unwrap_all(slots)
}
