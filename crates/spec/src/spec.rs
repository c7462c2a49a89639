//! The job spec's serde form, validation and expansion.

use rotorsweep_kernel::PointParams;
use serde::{Deserialize, Serialize};

use crate::error::SpecError;

/// The default limit on points per job (API.md: 1,000,000).
pub const DEFAULT_MAX_POINTS: usize = 1_000_000;

/// The physical parameter set (SI units), API.md `model.physical`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct PhysicalSpec {
    /// Disk mass, kg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub M: Option<f64>,
    /// Shaft stiffness, N/m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub k: Option<f64>,
    /// Stator stiffness, N/m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kc: Option<f64>,
    /// Damping coefficient.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c: Option<f64>,
    /// Clearance, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delta: Option<f64>,
    /// Eccentricity, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub e_M: Option<f64>,
    /// Gravity, N/kg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub g: Option<f64>,
}

/// API.md `model`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct ModelSpec {
    /// The physical set that zeta, beta, kappa, G derive from unless given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub physical: Option<PhysicalSpec>,
    /// Fractional order, (0, 2). Default 0.5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Speed ratio, > 0. Default 1.0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub s: Option<f64>,
    /// Eccentricity ratio.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// Damping ratio.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zeta: Option<f64>,
    /// Stiffness ratio.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kappa: Option<f64>,
    /// Gravity number.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub G: Option<f64>,
    /// Friction coefficient; default `rotorsweep_kernel::DEFAULT_FRICTION`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f: Option<f64>,
    /// "paper" (default) or "dimensional".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_scale: Option<String>,
}

/// API.md `numerics`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsSpec {
    /// "cfe-euler" (default) or "gl".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub operator: Option<String>,
    /// CFE order n >= 1, default 10.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order: Option<u32>,
    /// GL memory length in steps; null for full memory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub memory: Option<u64>,
    /// Steps per forcing period, >= 8, default 500.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps_per_period: Option<u32>,
    /// Periods discarded, default 50.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub discard: Option<u32>,
    /// Periods kept, >= 1, default 100.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub keep: Option<u32>,
    /// Divergence bound on R, > 1, default 1000.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub divergence_radius: Option<f64>,
}

/// API.md `outputs`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputsSpec {
    /// Compute the largest Lyapunov exponent for every point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<bool>,
}

/// A sweepable parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisParam {
    /// Speed ratio.
    S,
    /// Fractional order.
    Alpha,
    /// Eccentricity ratio.
    Beta,
    /// Damping ratio.
    Zeta,
    /// Friction coefficient.
    F,
}

/// One sweep axis: `start`/`stop`/`step` or explicit `values`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The swept parameter.
    pub param: AxisParam,
    /// First value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// Last value (included when on the grid).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop: Option<f64>,
    /// Grid step, > 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    /// Explicit values instead of a grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
}

/// A job spec, API.md: the body of POST /api/v1/jobs and the file of `rotorsweep sweep --spec`.
/// A parsed `JobSpec` is validated and has its preset (if any) resolved into the fields.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobSpec {
    /// Optional label.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A named preset (MODEL.md section 6) whose fields the rest of the spec overrides.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// The model.
    #[serde(default)]
    pub model: ModelSpec,
    /// The numerics.
    #[serde(default)]
    pub numerics: NumericsSpec,
    /// The outputs.
    #[serde(default)]
    pub outputs: OutputsSpec,
    /// One or two axes.
    #[serde(default)]
    pub sweep: Vec<Axis>,
}

impl JobSpec {
    /// Parses and validates a spec from JSON with the default point limit.
    pub fn parse(json: &str) -> Result<JobSpec, SpecError> {
        JobSpec::parse_with_limit(json, DEFAULT_MAX_POINTS)
    }

    /// Parses and validates a spec from JSON; more than `max_points` points is an error.
    pub fn parse_with_limit(_json: &str, _max_points: usize) -> Result<JobSpec, SpecError> {
        todo!("spec helper")
    }

    /// Validates an already-deserialised spec (resolving its preset).
    pub fn validate(self, _max_points: usize) -> Result<JobSpec, SpecError> {
        todo!("spec helper")
    }

    /// Number of points (product of the axes' lengths).
    pub fn point_count(&self) -> usize {
        todo!("spec helper")
    }

    /// The parameters of point `index` (first axis outermost), computed directly.
    /// Panics if `index >= point_count()`.
    pub fn point(&self, _index: usize) -> PointParams {
        todo!("spec helper")
    }

    /// Every point in index order.
    pub fn points(&self) -> impl Iterator<Item = PointParams> + '_ {
        (0..self.point_count()).map(|i| self.point(i))
    }

    /// The canonical JSON of this spec (round-trips through [`JobSpec::parse`]).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a spec always serialises")
    }
}
