//! The rotorsweep job spec (API.md): parsing with clear errors, validation, expansion into
//! indexed points, the paper's presets, and the JSON / CSV form of a point.
//!
//! CONTRACT (other crates are written against these signatures; keep them):
//!
//! - [`JobSpec::parse`] (`&str` JSON -> validated spec, unknown fields rejected, presets resolved)
//! - [`JobSpec::point_count`], [`JobSpec::point`] (index -> kernel `PointParams`, no allocation
//!   of the whole grid), [`JobSpec::points`] (iterator over all), [`JobSpec::to_json`]
//! - [`output::point_json`], [`output::failed_point_json`], [`output::params_json`],
//!   [`output::csv_header`], [`output::csv_row`]
//! - [`presets::preset`], [`presets::PRESET_NAMES`]
#![deny(missing_docs)]

mod error;
pub mod output;
pub mod presets;
mod spec;

pub use error::{SpecError, SpecErrorKind};
pub use spec::{
    Axis, AxisParam, JobSpec, ModelSpec, NumericsSpec, OutputsSpec, PhysicalSpec,
    DEFAULT_MAX_POINTS,
};
