//! One home for a computed point: the kernel's `PointResult` in every form the service writes
//! and reads it (docs/architecture.md, "crates").
//!
//! - [`names`]: the words and codes of statuses and regimes, for every form below;
//! - [`poincare`]: the byte layout of a point's Poincare rows, and hex for the JSON wire;
//! - [`json`]: the result fields of the API's point object, written and read back bitwise;
//! - [`chunk`]: the chunk record, many points' outcomes as one columnar binary record (a
//!   lease's binary report, and what the store keeps);
//! - [`results_bitwise_eq`]: the equality determinism, the cache and spot checks promise.
//!
//! A new result field is added here, and nowhere else: the spec, lease and store crates take
//! every form from this one, and the kernel below knows none of them.

pub mod chunk;
mod error;
pub mod json;
pub mod names;
pub mod poincare;

mod bitwise;

pub use bitwise::results_bitwise_eq;
pub use chunk::{ChunkPoint, ChunkView, ChunkWriter, Outcome};
pub use error::RecordError;
