//! The JSON and CSV form of a point (API.md "point object").

use rotorsweep_kernel::{PointParams, PointResult};
use serde_json::Value;

/// The `params` object of a point: s, alpha, beta, zeta, f, kappa, G, damping_scale, and the
/// numerics that differ between points of no job (operator, order, steps_per_period...).
pub fn params_json(_p: &PointParams) -> Value {
    todo!("spec helper")
}

/// The API point object of a computed point.
pub fn point_json(_index: usize, _p: &PointParams, _r: &PointResult) -> Value {
    todo!("spec helper")
}

/// The API point object of a point that used up its retries (status "failed").
pub fn failed_point_json(_index: usize, _p: &PointParams, _message: &str) -> Value {
    todo!("spec helper")
}

/// The CSV header line (no newline).
pub fn csv_header() -> &'static str {
    todo!("spec helper")
}

/// One CSV line (no newline) for a point; floats written so that they round-trip.
pub fn csv_row(_index: usize, _p: &PointParams, _r: Option<&PointResult>) -> String {
    todo!("spec helper")
}
