//! The batch interface: many parameter sets in, results out, in the same order.
//!
//! Callers hand over a slice of points and get one result per point. How the batch is computed
//! (the scalar reference path, or SIMD lanes advancing several points in lockstep) is this
//! module's business; every path gives bitwise the same result for a point, whatever batch it
//! sits in or where.

use crate::params::PointParams;
use crate::point::{compute_point, PointResult};

/// Which implementation computes a batch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Engine {
    /// The fastest path this CPU offers.
    #[default]
    Auto,
    /// The scalar reference path, one point at a time.
    Scalar,
}

/// Computes every point of `points` on the calling thread, with the given engine.
pub fn compute_batch_with(engine: Engine, points: &[PointParams]) -> Vec<PointResult> {
    match engine {
        Engine::Auto | Engine::Scalar => points.iter().map(compute_point).collect(),
    }
}

/// Computes every point of `points` on the calling thread with the fastest path.
pub fn compute_batch(points: &[PointParams]) -> Vec<PointResult> {
    compute_batch_with(Engine::Auto, points)
}
