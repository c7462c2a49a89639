//! A sweep axis ([`Axis`]): the parameter it sweeps ([`AxisParam`]) and its values (a grid or
//! an explicit list), counted without ever wrapping.

use rotorsweep_kernel::Model;
use serde::{Deserialize, Serialize};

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
    pub(crate) fn len_u128(&self) -> u128 {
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

/// The direction(s) of a continuation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Continuation {
    /// Along the axis in ascending value order.
    Up,
    /// Along the axis in descending value order.
    Down,
    /// Both chains, each keeping its own results.
    Both,
}
