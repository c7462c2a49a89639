//! The rotorsweep job spec (docs/api.md "Job spec"): parsing with clear errors, validation,
//! expansion into indexed points, the paper's presets, and the JSON / CSV form of a point.
//!
//! A [`JobSpec`] is what a user submits: a model, numerics, outputs and one or two sweep axes
//! (or a named preset). [`JobSpec::parse`] turns JSON into a validated spec, or a [`SpecError`]
//! naming the field at fault (`model.alpha: must be in (0, 2), got 2.5`). A validated spec
//! numbers its points from 0, first axis outermost, and [`JobSpec::point`] gives the kernel's
//! [`rotorsweep_kernel::PointParams`] of any one of them without building the grid.
//! [`output`] writes a computed point as the API's point object or a CSV row, and reads a
//! point object back bitwise.
//!
//! ```
//! use rotorsweep_spec::JobSpec;
//!
//! let spec = JobSpec::parse(
//!     r#"{"model": {"alpha": 0.8},
//!         "sweep": [{"param": "s", "start": 1.0, "stop": 2.0, "step": 0.5},
//!                   {"param": "beta", "values": [0.3, 0.6]}]}"#,
//! )?;
//! assert_eq!(spec.point_count(), 6);
//! let p = spec.point(3); // s = 1.5, beta = 0.6
//! assert_eq!((p.model.s, p.model.beta, p.model.alpha), (1.5, 0.6, 0.8));
//! assert_eq!(p.numerics.steps_per_period, 500);
//!
//! let err = JobSpec::parse(r#"{"model": {"alpha": 2.5}, "preset": "fig1"}"#).unwrap_err();
//! assert_eq!(err.to_string(), "model.alpha: must be in (0, 2), got 2.5");
//! # Ok::<(), rotorsweep_spec::SpecError>(())
//! ```
//!
//! # Main items (other crates are written against these; keep their signatures)
//!
//! - [`JobSpec::parse`], [`JobSpec::parse_with_limit`], [`JobSpec::parse_with_limits`],
//!   [`JobSpec::validate`], [`JobSpec::validate_with`]: JSON -> validated
//!   spec, unknown fields rejected, presets resolved; [`JobSpec::parse_new`],
//!   [`JobSpec::parse_new_with_limits`] for a job being created (its defaults written in: an
//!   analysis job, [`JobSpec::is_analysis`], converges unless it says `"converge": false`)
//! - [`JobSpec::point_count`], [`JobSpec::point`] (index -> kernel `PointParams`, no allocation
//!   of the whole grid), [`JobSpec::points`] (iterator over all), [`JobSpec::to_json`]
//! - sweep kinds: [`JobSpec::continuation`], [`JobSpec::chain_count`], [`JobSpec::chain_of`],
//!   [`JobSpec::chain`], [`JobSpec::branch`]; [`JobSpec::refine`], [`JobSpec::refine_midpoint`],
//!   [`JobSpec::axis_position`], [`JobSpec::max_index`]; [`JobSpec::basins`],
//!   [`JobSpec::sample_of`]; [`JobSpec::point_tag`] for the point objects
//! - [`output::point_json`], [`output::failed_point_json`], [`output::params_json`],
//!   [`output::point_result_from_json`], [`output::point_params_from_json`],
//!   [`output::csv_header`], [`output::csv_row`]
//! - [`presets::preset`], [`presets::PRESET_NAMES`], [`presets::preset_description`],
//!   [`presets::is_single_point`]
//!
//! # Defaults
//!
//! A field left out takes docs/model.md's value: zeta, beta, kappa and G derived in full double
//! precision from `model.physical` (itself defaulting to the paper's set,
//! [`rotorsweep_kernel::Physical::PAPER`]), f = [`rotorsweep_kernel::DEFAULT_FRICTION`],
//! alpha 0.5 and s 1.0 when not swept, [`rotorsweep_kernel::Numerics::PAPER`], no Lyapunov
//! exponent. A swept parameter's axis value overrides the model's field.
//!
//! # Layout
//!
//! - `spec`: [`JobSpec`] and point expansion; `sections`: the model, numerics and outputs with
//!   their defaults; `axis`: the sweep axes.
//! - `parse`: JSON -> validated spec (preset resolution, then `check`).
//! - `check`: the validation rules (ranges, axes, the point limit).
//! - `sweeps`: the sweep kinds beyond the grid (continuation chains, the refinement lattice,
//!   basin samples); `indexing`: the numbering of their points.
//! - [`Limits`]: every limit of a point, a job and an on-demand computation, checked against
//!   the kernel's cost model (`rotorsweep_kernel::cost`).
//! - `diagnose`: JSON -> spec with the path of the field at fault (serde_path_to_error over
//!   the serde derives).
//! - [`presets`]: the paper's figures.
//! - [`output`]: the point object and the CSV table.
//!
//! This crate does no I/O and no computation beyond arithmetic on parameters.
#![deny(missing_docs)]

mod axis;
mod check;
mod diagnose;
mod error;
mod indexing;
mod limits;
pub mod output;
mod parse;
pub mod presets;
mod sections;
mod spec;
mod sweeps;

pub use axis::{Axis, AxisParam, Continuation};
pub use error::{SpecError, SpecErrorKind};
pub use limits::{
    Limits, DEFAULT_MAX_POINTS, MAX_ATTRACTORS, MAX_CHAIN_POINTS, MAX_NAME_CHARS,
    MAX_STEPS_PER_POINT,
};
pub use sections::{
    Converge, ConvergeSpec, InitialSpec, ModelSpec, NumericsSpec, OutputsSpec, PhysicalSpec,
    DEFAULT_ALPHA, DEFAULT_S, MAX_ORDER,
};
pub use spec::{JobSpec, PRIORITY_RANGE};
pub use sweeps::{
    splitmix64, Basins, Branch, Refine, MAX_BASIN_SAMPLES, MAX_JUMP_POINTS, MAX_REFINE_STEPS,
};
