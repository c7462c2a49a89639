//! The job spec's serde form, validation and expansion.

use rotorsweep_kernel::{
    DampingScale, InitialState, LyapunovOptions, Model, Numerics, Operator, Physical, PointParams,
    DEFAULT_FRICTION,
};
use serde::{Deserialize, Serialize};

use crate::error::{SpecError, SpecErrorKind};
use crate::limits::Limits;
use crate::sweeps::{Basins, Continuation, Refine};

/// The default limit on points per job (docs/api.md: 1,000,000).
pub const DEFAULT_MAX_POINTS: usize = 1_000_000;

/// The physical parameter set (SI units), docs/api.md `model.physical`.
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

/// docs/api.md `model`.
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
    /// The initial conditions (X0, X'0, Y0, Y'0); each component left out is 0 (rest, the
    /// paper's start). The fractional operators' history before T = 0 is zero whatever the
    /// start (docs/model.md's convention).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial: Option<InitialSpec>,
}

/// docs/api.md `model.initial`: the start of every point's trajectory, non-dimensional like the
/// state (X = x / delta, T = omega_n t).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// X0, default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    /// X'0, default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub xdot: Option<f64>,
    /// Y0, default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    /// Y'0, default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ydot: Option<f64>,
}

impl InitialSpec {
    /// The initial state: each component given, else +0.0 (so that an empty object is rest,
    /// bitwise).
    pub fn resolve(&self) -> InitialState {
        InitialState {
            x: self.x.unwrap_or(0.0),
            xdot: self.xdot.unwrap_or(0.0),
            y: self.y.unwrap_or(0.0),
            ydot: self.ydot.unwrap_or(0.0),
        }
    }

    fn merged_over(self, base: InitialSpec) -> InitialSpec {
        InitialSpec {
            x: self.x.or(base.x),
            xdot: self.xdot.or(base.xdot),
            y: self.y.or(base.y),
            ydot: self.ydot.or(base.ydot),
        }
    }
}

/// docs/api.md `numerics`.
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

/// docs/api.md `outputs`.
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
    /// Initial displacement X0 (`model.initial.x`).
    X0,
    /// Initial velocity X'0 (`model.initial.xdot`).
    Xdot0,
    /// Initial displacement Y0 (`model.initial.y`).
    Y0,
    /// Initial velocity Y'0 (`model.initial.ydot`).
    Ydot0,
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
    /// Continuation along this axis (at most one axis of a sweep): each point starts from the
    /// final state of its neighbour instead of the model's initial conditions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuation: Option<Continuation>,
}

/// A job spec, docs/api.md: the body of POST /api/v1/jobs and the file of `rotorsweep sweep --spec`.
/// A parsed `JobSpec` is validated and has its preset (if any) resolved into the fields.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobSpec {
    /// Optional label.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A named preset (docs/model.md section 6) whose fields the rest of the spec overrides.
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
    /// Leasing order among the jobs of one user: higher first (default 0, within
    /// [`PRIORITY_RANGE`]). Between users, leasing stays round robin, so a priority never lets
    /// one user take another's turn.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub priority: i32,
    /// Adaptive refinement of the regime boundaries of a one-axis grid sweep.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<Refine>,
    /// Basin fractions along a one-axis sweep: K sampled initial conditions at every value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub basins: Option<Basins>,
}

/// The priorities a spec may give.
pub const PRIORITY_RANGE: std::ops::RangeInclusive<i32> = -1000..=1000;

fn is_zero(v: &i32) -> bool {
    *v == 0
}

/// alpha when a spec gives none and does not sweep it.
pub const DEFAULT_ALPHA: f64 = 0.5;
/// s when a spec gives none and does not sweep it.
pub const DEFAULT_S: f64 = 1.0;
/// The largest CFE order a spec may ask for (the convergent's coefficients lose all precision
/// long before this).
pub const MAX_ORDER: u32 = 64;

/// An axis length, or a count of points, when it is too large to represent: counts are kept in
/// u128 so that the product of two axes never wraps.
fn axis_len_f64(start: f64, stop: f64, step: f64) -> f64 {
    // docs/api.md: i = 0 ..= floor((stop - start)/step + 1e-9); the 1e-9 keeps a stop that is on the
    // grid but lands a few ulps short of an integer quotient (0.09 / 0.0005) in the grid.
    ((stop - start) / step + 1e-9).floor() + 1.0
}

impl AxisParam {
    /// Every parameter, model parameters first, in the order of the enum.
    pub const ALL: [AxisParam; 9] = [
        AxisParam::S,
        AxisParam::Alpha,
        AxisParam::Beta,
        AxisParam::Zeta,
        AxisParam::F,
        AxisParam::X0,
        AxisParam::Xdot0,
        AxisParam::Y0,
        AxisParam::Ydot0,
    ];

    /// The parameter's name as the spec writes it: "s", "alpha", "beta", "zeta", "f", "x0",
    /// "xdot0", "y0", "ydot0".
    pub fn name(self) -> &'static str {
        match self {
            AxisParam::S => "s",
            AxisParam::Alpha => "alpha",
            AxisParam::Beta => "beta",
            AxisParam::Zeta => "zeta",
            AxisParam::F => "f",
            AxisParam::X0 => "x0",
            AxisParam::Xdot0 => "xdot0",
            AxisParam::Y0 => "y0",
            AxisParam::Ydot0 => "ydot0",
        }
    }

    /// The paper's symbol for the parameter, as figures label their axes: "s", "α", "β", "ζ",
    /// "f", "X0", "X'0", "Y0", "Y'0".
    pub fn symbol(self) -> &'static str {
        match self {
            AxisParam::S => "s",
            AxisParam::Alpha => "α",
            AxisParam::Beta => "β",
            AxisParam::Zeta => "ζ",
            AxisParam::F => "f",
            AxisParam::X0 => "X0",
            AxisParam::Xdot0 => "X'0",
            AxisParam::Y0 => "Y0",
            AxisParam::Ydot0 => "Y'0",
        }
    }

    /// True for the initial-condition axes (x0, xdot0, y0, ydot0), which set
    /// `model.initial` rather than a parameter of the equations.
    pub fn is_initial(self) -> bool {
        matches!(
            self,
            AxisParam::X0 | AxisParam::Xdot0 | AxisParam::Y0 | AxisParam::Ydot0
        )
    }

    /// This parameter's value in a model.
    pub fn value(self, model: &Model) -> f64 {
        match self {
            AxisParam::S => model.s,
            AxisParam::Alpha => model.alpha,
            AxisParam::Beta => model.beta,
            AxisParam::Zeta => model.zeta,
            AxisParam::F => model.f,
            AxisParam::X0 => model.initial.x,
            AxisParam::Xdot0 => model.initial.xdot,
            AxisParam::Y0 => model.initial.y,
            AxisParam::Ydot0 => model.initial.ydot,
        }
    }

    /// Sets this parameter of a model.
    pub fn apply(self, model: &mut Model, value: f64) {
        match self {
            AxisParam::S => model.s = value,
            AxisParam::Alpha => model.alpha = value,
            AxisParam::Beta => model.beta = value,
            AxisParam::Zeta => model.zeta = value,
            AxisParam::F => model.f = value,
            AxisParam::X0 => model.initial.x = value,
            AxisParam::Xdot0 => model.initial.xdot = value,
            AxisParam::Y0 => model.initial.y = value,
            AxisParam::Ydot0 => model.initial.ydot = value,
        }
    }
}

impl Axis {
    /// A grid axis `start, start + step, ...` up to `stop` (included when on the grid).
    pub fn grid(param: AxisParam, start: f64, stop: f64, step: f64) -> Axis {
        Axis {
            param,
            start: Some(start),
            stop: Some(stop),
            step: Some(step),
            values: None,
            continuation: None,
        }
    }

    /// An axis of explicit values.
    pub fn list(param: AxisParam, values: Vec<f64>) -> Axis {
        Axis {
            param,
            start: None,
            stop: None,
            step: None,
            values: Some(values),
            continuation: None,
        }
    }

    /// The number of values, saturating at `u128::MAX` for absurd grids (a validated axis is
    /// always small enough for usize).
    fn len_u128(&self) -> u128 {
        if let Some(v) = &self.values {
            return v.len() as u128;
        }
        match (self.start, self.stop, self.step) {
            (Some(a), Some(b), Some(h)) => {
                let n = axis_len_f64(a, b, h);
                if n.is_nan() || n < 1.0 {
                    0
                } else if n >= u128::MAX as f64 {
                    u128::MAX
                } else {
                    n as u128
                }
            }
            _ => 0,
        }
    }

    /// The grid length as f64 (may be huge or not finite before validation), or the list length.
    pub(crate) fn len_for_check(&self) -> f64 {
        match (&self.values, self.start, self.stop, self.step) {
            (Some(v), ..) => v.len() as f64,
            (None, Some(a), Some(b), Some(h)) => axis_len_f64(a, b, h),
            _ => 0.0,
        }
    }

    /// The number of values of the axis (0 for an axis that is neither a grid nor a list).
    pub fn len(&self) -> usize {
        usize::try_from(self.len_u128()).unwrap_or(usize::MAX)
    }

    /// True when the axis has no value (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.len_u128() == 0
    }

    /// Value `i` of the axis: `values[i]`, or `start + i * step` (computed, not accumulated, so
    /// that no rounding builds up along the grid).
    pub fn value(&self, i: usize) -> f64 {
        match &self.values {
            Some(v) => v[i],
            None => {
                let (start, step) = (
                    self.start.expect("a grid axis has a start"),
                    self.step.expect("a grid axis has a step"),
                );
                start + i as f64 * step
            }
        }
    }
}

impl PhysicalSpec {
    /// The physical set, with the paper's value for every field not given.
    pub fn resolve(&self) -> Physical {
        let p = Physical::PAPER;
        Physical {
            m: self.M.unwrap_or(p.m),
            k: self.k.unwrap_or(p.k),
            kc: self.kc.unwrap_or(p.kc),
            c: self.c.unwrap_or(p.c),
            delta: self.delta.unwrap_or(p.delta),
            e_m: self.e_M.unwrap_or(p.e_m),
            g: self.g.unwrap_or(p.g),
        }
    }

    fn merged_over(self, base: PhysicalSpec) -> PhysicalSpec {
        PhysicalSpec {
            M: self.M.or(base.M),
            k: self.k.or(base.k),
            kc: self.kc.or(base.kc),
            c: self.c.or(base.c),
            delta: self.delta.or(base.delta),
            e_M: self.e_M.or(base.e_M),
            g: self.g.or(base.g),
        }
    }
}

impl ModelSpec {
    /// The model before the sweep axes apply: defaults (Physical::PAPER-derived zeta, beta,
    /// kappa, G in full precision; alpha 0.5, s 1.0, f = DEFAULT_FRICTION, paper damping scale)
    /// overridden by the fields given.
    pub fn resolve(&self) -> Model {
        let physical = self.physical.clone().unwrap_or_default().resolve();
        Model {
            alpha: self.alpha.unwrap_or(DEFAULT_ALPHA),
            s: self.s.unwrap_or(DEFAULT_S),
            beta: self.beta.unwrap_or_else(|| physical.beta()),
            zeta: self.zeta.unwrap_or_else(|| physical.zeta()),
            kappa: self.kappa.unwrap_or_else(|| physical.kappa()),
            big_g: self.G.unwrap_or_else(|| physical.big_g()),
            f: self.f.unwrap_or(DEFAULT_FRICTION),
            damping: match self.damping_scale.as_deref() {
                Some("dimensional") => DampingScale::Dimensional {
                    omega_n: physical.omega_n(),
                },
                _ => DampingScale::Paper,
            },
            initial: self
                .initial
                .as_ref()
                .map_or(InitialState::REST, InitialSpec::resolve),
        }
    }

    fn merged_over(self, base: ModelSpec) -> ModelSpec {
        let physical = match (self.physical, base.physical) {
            (Some(u), Some(b)) => Some(u.merged_over(b)),
            (u, b) => u.or(b),
        };
        let initial = match (self.initial, base.initial) {
            (Some(u), Some(b)) => Some(u.merged_over(b)),
            (u, b) => u.or(b),
        };
        ModelSpec {
            physical,
            alpha: self.alpha.or(base.alpha),
            s: self.s.or(base.s),
            beta: self.beta.or(base.beta),
            zeta: self.zeta.or(base.zeta),
            kappa: self.kappa.or(base.kappa),
            G: self.G.or(base.G),
            f: self.f.or(base.f),
            damping_scale: self.damping_scale.or(base.damping_scale),
            initial,
        }
    }
}

impl NumericsSpec {
    /// The numerics: Numerics::PAPER overridden by the fields given.
    pub fn resolve(&self) -> Numerics {
        let d = Numerics::PAPER;
        let default_order = match d.operator {
            Operator::CfeEuler { order } => order,
            Operator::Gl { .. } => 10,
        };
        Numerics {
            operator: match self.operator.as_deref() {
                Some("gl") => Operator::Gl {
                    memory: self.memory.map(|m| m as usize),
                },
                _ => Operator::CfeEuler {
                    order: self.order.map_or(default_order, |n| n as usize),
                },
            },
            steps_per_period: self
                .steps_per_period
                .map_or(d.steps_per_period, |n| n as usize),
            discard: self.discard.map_or(d.discard, |n| n as usize),
            keep: self.keep.map_or(d.keep, |n| n as usize),
            divergence_radius: self.divergence_radius.unwrap_or(d.divergence_radius),
        }
    }

    fn merged_over(self, base: NumericsSpec) -> NumericsSpec {
        NumericsSpec {
            operator: self.operator.or(base.operator),
            order: self.order.or(base.order),
            memory: self.memory.or(base.memory),
            steps_per_period: self.steps_per_period.or(base.steps_per_period),
            discard: self.discard.or(base.discard),
            keep: self.keep.or(base.keep),
            divergence_radius: self.divergence_radius.or(base.divergence_radius),
        }
    }
}

impl OutputsSpec {
    /// The Lyapunov options of every point: `Some(default)` when `lyapunov` is true.
    pub fn resolve(&self) -> Option<LyapunovOptions> {
        self.lyapunov
            .unwrap_or(false)
            .then(LyapunovOptions::default)
    }
}

impl JobSpec {
    /// Parses and validates a spec from JSON with the default point limit.
    pub fn parse(json: &str) -> Result<JobSpec, SpecError> {
        JobSpec::parse_with_limit(json, DEFAULT_MAX_POINTS)
    }

    /// Parses and validates a spec from JSON; more than `max_points` points is an error.
    pub fn parse_with_limit(json: &str, max_points: usize) -> Result<JobSpec, SpecError> {
        JobSpec::parse_with_limits(json, &Limits::with_max_points(max_points))
    }

    /// Parses and validates a spec from JSON against every limit of `limits` (the point count
    /// and each stage of the cost model).
    pub fn parse_with_limits(json: &str, limits: &Limits) -> Result<JobSpec, SpecError> {
        crate::diagnose::from_json(json)?.validate_with(limits)
    }

    /// Validates an already-deserialised spec (resolving its preset).
    ///
    /// The preset's fields are the defaults and the spec's own fields override them, field by
    /// field (inside `model`, `model.physical`, `numerics` and `outputs`); a non-empty `sweep`
    /// replaces the preset's sweep as a whole. The result keeps the preset's name in `preset`
    /// and is a fixed point: validating it again gives the same spec.
    pub fn validate(self, max_points: usize) -> Result<JobSpec, SpecError> {
        self.validate_with(&Limits::with_max_points(max_points))
    }

    /// [`JobSpec::validate`] against every limit of `limits`.
    pub fn validate_with(self, limits: &Limits) -> Result<JobSpec, SpecError> {
        let spec = self.resolve_preset()?;
        crate::check::check(&spec, limits)?;
        Ok(spec)
    }

    fn resolve_preset(self) -> Result<JobSpec, SpecError> {
        let Some(name) = self.preset.clone() else {
            return Ok(self);
        };
        let Some(base) = crate::presets::preset(&name) else {
            return Err(SpecError::new(
                SpecErrorKind::UnknownPreset,
                Some("preset"),
                format!(
                    "unknown preset `{name}`; known presets: {}",
                    crate::presets::PRESET_NAMES.join(", ")
                ),
            ));
        };
        Ok(JobSpec {
            name: self.name.or(base.name),
            preset: Some(name),
            model: self.model.merged_over(base.model),
            numerics: self.numerics.merged_over(base.numerics),
            outputs: OutputsSpec {
                lyapunov: self.outputs.lyapunov.or(base.outputs.lyapunov),
            },
            sweep: if self.sweep.is_empty() {
                base.sweep
            } else {
                self.sweep
            },
            priority: self.priority,
            refine: self.refine,
            basins: self.basins,
        })
    }

    /// The number of grid points as u128 (the product of the axes' lengths; never wraps).
    pub(crate) fn grid_count_u128(&self) -> u128 {
        self.sweep
            .iter()
            .try_fold(1u128, |acc, a| acc.checked_mul(a.len_u128()))
            .unwrap_or(u128::MAX)
    }

    /// The number of points as u128: the grid's, twice for a continuation "both" (one per
    /// branch), K times for basins (one per sample); never wraps.
    pub(crate) fn point_count_u128(&self) -> u128 {
        self.grid_count_u128()
            .saturating_mul(u128::from(self.points_per_grid_point()))
    }

    /// Number of points of the job as submitted: the product of the axes' lengths, times 2
    /// for a continuation "both", times `basins.samples` for basins. The points that
    /// refinement adds later are not counted (see [`JobSpec::max_index`]).
    pub fn point_count(&self) -> usize {
        if self.sweep.is_empty() {
            return 0;
        }
        usize::try_from(self.point_count_u128()).unwrap_or(usize::MAX)
    }

    /// The number of grid points (the product of the axes' lengths).
    pub fn grid_count(&self) -> usize {
        if self.sweep.is_empty() {
            return 0;
        }
        usize::try_from(self.grid_count_u128()).unwrap_or(usize::MAX)
    }

    /// Calls `visit(axis, i)` with the index along each axis of grid point `grid` (row-major:
    /// the first axis outermost, the last varying fastest), last axis first. Allocates nothing.
    fn for_each_axis_index<'a>(&'a self, grid: usize, mut visit: impl FnMut(&'a Axis, usize)) {
        let mut rest = grid;
        for axis in self.sweep.iter().rev() {
            let n = axis.len();
            visit(axis, rest % n);
            rest /= n;
        }
    }

    /// Calls `visit(param, value)` for each swept parameter of point `index`, last axis
    /// first. Panics if the index is not one of the spec's (see [`JobSpec::max_index`]).
    fn for_each_axis_value(&self, index: usize, mut visit: impl FnMut(AxisParam, f64)) {
        let limit = self.max_index();
        assert!(
            (index as u64) < limit,
            "point index {index} out of range (the spec has {limit} points)"
        );
        if let Some(q) = self.refined_position(index as u64) {
            let axis = &self.sweep[0];
            visit(axis.param, self.lattice_value(q));
            return;
        }
        let grid = self.grid_index(index);
        self.for_each_axis_index(grid, |a, i| visit(a.param, a.value(i)));
    }

    /// The swept parameters' values at point `index`, one per axis, in axis order (for a
    /// refined point, its lattice value; for a basin sample, the value it samples at).
    /// Panics if `index >= max_index()`.
    pub fn axis_values(&self, index: usize) -> Vec<(AxisParam, f64)> {
        let mut out = Vec::with_capacity(self.sweep.len());
        self.for_each_axis_value(index, |p, v| out.push((p, v)));
        out.reverse();
        out
    }

    /// The parameters of point `index` (first axis outermost), computed directly: the model,
    /// the swept values over it, and for a basin sample its sampled initial conditions.
    /// Panics if `index >= max_index()`.
    pub fn point(&self, index: usize) -> PointParams {
        let mut model = self.model.resolve();
        // The axes sweep distinct parameters, so the order they are applied in does not matter.
        self.for_each_axis_value(index, |p, v| p.apply(&mut model, v));
        if let (Some(b), Some((_, j))) = (&self.basins, self.sample_of(index as u64)) {
            model.initial = b.initial(model.initial, j);
        }
        PointParams {
            model,
            numerics: self.numerics.resolve(),
            lyapunov: self.outputs.resolve(),
        }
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
