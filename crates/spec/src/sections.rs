//! The sections of a job spec besides its sweep: the model (physical set or non-dimensional
//! parameters, initial state), the numerics and the outputs, each with its defaults
//! (`resolve`) and the preset merge (`merged_over`).

use rotorsweep_kernel::{
    ConvergeOptions, DampingScale, InitialState, LyapunovOptions, Model, Numerics, Operator,
    Physical, DEFAULT_FRICTION,
};
use serde::{Deserialize, Serialize};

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

    pub(crate) fn merged_over(self, base: InitialSpec) -> InitialSpec {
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
    /// Converge before the kept window (docs/api.md `numerics.converge`): an object turns the
    /// mode on, `false` keeps the paper's fixed discard. Absent: the fixed discard too, except
    /// that a new analysis job is given `{}` at creation ([`crate::JobSpec::parse_new`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub converge: Option<Converge>,
}

/// docs/api.md `numerics.converge` as a spec writes it: the mode's options, or `false`.
///
/// `false` exists because a new analysis job (basins, basin maps, continuation) converges by
/// default and its stored spec says so (`{}`); a job that wants the paper's fixed discard
/// states it, so that its stored spec, submitted again, is the same job. Absent and `false`
/// resolve alike (no mode), so a job stored before either existed means what it meant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Converge {
    /// `false`: the paper's fixed discard, stated.
    Off,
    /// An object: the mode, a field left out taking its default.
    On(ConvergeSpec),
}

impl Converge {
    /// The mode's options, if it is on.
    pub fn options(&self) -> Option<&ConvergeSpec> {
        match self {
            Converge::Off => None,
            Converge::On(c) => Some(c),
        }
    }
}

impl Serialize for Converge {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Converge::Off => s.serialize_bool(false),
            Converge::On(c) => c.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Converge {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Setting;
        impl<'de> serde::de::Visitor<'de> for Setting {
            type Value = Converge;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object of the mode's options ({} for its defaults) or false")
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<Converge, E> {
                if v {
                    // `true` would be a second spelling of `{}`: one form a setting.
                    return Err(E::invalid_value(serde::de::Unexpected::Bool(true), &self));
                }
                Ok(Converge::Off)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Converge, A::Error> {
                // The derive reads the object, so its unknown fields and types are refused as
                // before, at their own path.
                ConvergeSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(Converge::On)
            }
        }
        d.deserialize_any(Setting)
    }
}

/// docs/api.md `numerics.converge`: blocks of periods after the discard until the Poincare set
/// stops changing (`rotorsweep_kernel::ConvergeOptions`); a field left out takes its default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergeSpec {
    /// Periods a block, 2..=1024, default 64.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub block: Option<u32>,
    /// The residual (relative to the orbit's scale) that counts as converged, in
    /// [1e-12, 0.5], default 1e-4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// The most periods of the phase, at least two blocks and at most 100,000, default 2000.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cap: Option<u32>,
}

impl ConvergeSpec {
    /// The kernel's options: the defaults overridden by the fields given.
    pub fn resolve(&self) -> ConvergeOptions {
        let d = ConvergeOptions::DEFAULT;
        ConvergeOptions {
            block: self.block.map_or(d.block, |b| b as usize),
            tolerance: self.tolerance.unwrap_or(d.tolerance),
            cap: self.cap.map_or(d.cap, |c| c as usize),
        }
    }

    pub(crate) fn merged_over(self, base: ConvergeSpec) -> ConvergeSpec {
        ConvergeSpec {
            block: self.block.or(base.block),
            tolerance: self.tolerance.or(base.tolerance),
            cap: self.cap.or(base.cap),
        }
    }
}

/// docs/api.md `outputs`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputsSpec {
    /// Compute the largest Lyapunov exponent for every point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<bool>,
}

/// alpha when a spec gives none and does not sweep it.
pub const DEFAULT_ALPHA: f64 = 0.5;

/// s when a spec gives none and does not sweep it.
pub const DEFAULT_S: f64 = 1.0;

/// The largest CFE order a spec may ask for (the convergent's coefficients lose all precision
/// long before this).
pub const MAX_ORDER: u32 = 64;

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

    pub(crate) fn merged_over(self, base: PhysicalSpec) -> PhysicalSpec {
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

    pub(crate) fn merged_over(self, base: ModelSpec) -> ModelSpec {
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
            converge: self.converge_options().map(ConvergeSpec::resolve),
        }
    }

    pub(crate) fn merged_over(self, base: NumericsSpec) -> NumericsSpec {
        NumericsSpec {
            operator: self.operator.or(base.operator),
            order: self.order.or(base.order),
            memory: self.memory.or(base.memory),
            steps_per_period: self.steps_per_period.or(base.steps_per_period),
            discard: self.discard.or(base.discard),
            keep: self.keep.or(base.keep),
            divergence_radius: self.divergence_radius.or(base.divergence_radius),
            converge: match (self.converge, base.converge) {
                (Some(Converge::On(u)), Some(Converge::On(b))) => {
                    Some(Converge::On(u.merged_over(b)))
                }
                (u, b) => u.or(b),
            },
        }
    }

    /// The options of `converge` when the mode is on (absent and `false` are off).
    pub fn converge_options(&self) -> Option<&ConvergeSpec> {
        self.converge.as_ref().and_then(Converge::options)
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
