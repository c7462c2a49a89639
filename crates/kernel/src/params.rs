//! Parameters of one point: the physical set, its non-dimensional form (docs/model.md section 2),
//! and the numerics (sections 3-4).
use crate::converge::ConvergeOptions;

/// The dimensional parameter set of the paper (section 4), SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Physical {
    /// Disk mass M, kg.
    pub m: f64,
    /// Shaft stiffness k, N/m.
    pub k: f64,
    /// Stator radial stiffness kc, N/m.
    pub kc: f64,
    /// Damping coefficient c of the fractional damper, N s^alpha / m.
    pub c: f64,
    /// Radial clearance delta, m.
    pub delta: f64,
    /// Unbalance eccentricity e_M, m.
    pub e_m: f64,
    /// Gravity g, N/kg.
    pub g: f64,
}

impl Physical {
    /// The paper's values (section 4): M = 30 kg, k = 5.6e5 N/m, kc = 6.5e6 N/m, c = 1100 N s/m,
    /// delta = 0.2 mm, e_M = 0.1 mm, g = 9.8 N/kg.
    pub const PAPER: Physical = Physical {
        m: 30.0,
        k: 5.6e5,
        kc: 6.5e6,
        c: 1100.0,
        delta: 2e-4,
        e_m: 1e-4,
        g: 9.8,
    };

    /// Natural frequency omega_n = sqrt(k / M), 1/s.
    pub fn omega_n(&self) -> f64 {
        (self.k / self.m).sqrt()
    }

    /// Damping ratio zeta = c / (2 sqrt(k M)).
    pub fn zeta(&self) -> f64 {
        self.c / (2.0 * (self.k * self.m).sqrt())
    }

    /// Eccentricity ratio beta = e_M / delta.
    pub fn beta(&self) -> f64 {
        self.e_m / self.delta
    }

    /// Stiffness ratio kappa = kc / k.
    pub fn kappa(&self) -> f64 {
        self.kc / self.k
    }

    /// Gravity number G = g / (omega_n^2 delta).
    pub fn big_g(&self) -> f64 {
        let wn = self.omega_n();
        self.g / (wn * wn * self.delta)
    }
}

/// The friction coefficient used when a spec gives none.
///
/// The paper never states f (docs/model.md section 1). 0.1 makes many alpha = 0.5 points above s ~ 2
/// grow without bound (dry-friction backward whirl against a linear stator spring), which the
/// paper's figures do not show; 0.05 keeps fig. 1 bounded while still coupling the tangential
/// friction into the orbit. The reproduction report (docs/REPRODUCTION.md) scores f from 0 to
/// 0.15 against the regimes the paper states: none reproduces them, and 0.05 is the largest
/// value tried with no diverged point in fig. 1.
pub const DEFAULT_FRICTION: f64 = 0.05;

/// How the fractional damping term is scaled in the non-dimensional equations (docs/model.md section 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DampingScale {
    /// Eq. 12 as printed: 2 zeta / s for every alpha (the default).
    Paper,
    /// The consistent transform of c D_t^alpha x: 2 zeta s^(alpha-2) omega_n^(alpha-1).
    Dimensional {
        /// omega_n in 1/s, from the physical set.
        omega_n: f64,
    },
}

/// The non-dimensional model of docs/model.md section 2 (paper eq. 12).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Fractional order of the damping, in (0, 2).
    pub alpha: f64,
    /// Speed ratio s = omega / omega_n, > 0.
    pub s: f64,
    /// Eccentricity ratio beta = e_M / delta.
    pub beta: f64,
    /// Damping ratio zeta.
    pub zeta: f64,
    /// Stiffness ratio kappa = kc / k.
    pub kappa: f64,
    /// Gravity number G = g / (omega_n^2 delta).
    pub big_g: f64,
    /// Coulomb friction coefficient f between rotor and stator.
    pub f: f64,
    /// Which damping scale multiplies D^alpha.
    pub damping: DampingScale,
    /// The state (X, X', Y, Y') at T = 0; the fractional operators' histories are zero before
    /// T = 0 (docs/model.md's convention), whatever the initial state.
    pub initial: InitialState,
}

/// The initial state (X0, X'0, Y0, Y'0) of a point at T = 0, non-dimensional like the state.
/// Rest ([`InitialState::REST`]) is the paper's, and the default.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InitialState {
    /// X0 = x(0) / delta.
    pub x: f64,
    /// X'0 = dX/dT at T = 0.
    pub xdot: f64,
    /// Y0 = y(0) / delta.
    pub y: f64,
    /// Y'0 = dY/dT at T = 0.
    pub ydot: f64,
}

impl InitialState {
    /// At rest at the origin: every component +0.0.
    pub const REST: InitialState = InitialState {
        x: 0.0,
        xdot: 0.0,
        y: 0.0,
        ydot: 0.0,
    };

    /// (X, X', Y, Y') in the state's order.
    pub fn as_array(&self) -> [f64; 4] {
        [self.x, self.xdot, self.y, self.ydot]
    }

    /// True when every component is bitwise +0.0 (the paper's start; -0.0 is not rest, since
    /// it can change a result's signed zeros).
    pub fn is_rest(&self) -> bool {
        self.as_array().iter().all(|v| v.to_bits() == 0)
    }
}

impl Model {
    /// The model with every parameter derived from `physical` in full precision, at the given
    /// alpha and s, with the default friction and the paper's damping scale.
    pub fn from_physical(physical: &Physical, alpha: f64, s: f64) -> Model {
        Model {
            alpha,
            s,
            beta: physical.beta(),
            zeta: physical.zeta(),
            kappa: physical.kappa(),
            big_g: physical.big_g(),
            f: DEFAULT_FRICTION,
            damping: DampingScale::Paper,
            initial: InitialState::REST,
        }
    }

    /// The paper's model (section 4 values) at the given alpha and s.
    pub fn paper(alpha: f64, s: f64) -> Model {
        Model::from_physical(&Physical::PAPER, alpha, s)
    }

    /// The coefficient that multiplies D^alpha X in eq. 12.
    pub fn damping_coefficient(&self) -> f64 {
        match self.damping {
            DampingScale::Paper => 2.0 * self.zeta / self.s,
            DampingScale::Dimensional { omega_n } => {
                2.0 * self.zeta * self.s.powf(self.alpha - 2.0) * omega_n.powf(self.alpha - 1.0)
            }
        }
    }
}

/// Which discrete operator replaces D^alpha (docs/model.md section 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Operator {
    /// The n-th diagonal CFE convergent of the Euler operator, as an IIR filter (the paper's).
    CfeEuler {
        /// Order n >= 1 (the paper uses 10).
        order: usize,
    },
    /// Gruenwald-Letnikov, the accuracy reference.
    Gl {
        /// Memory length in steps; `None` is full memory.
        memory: Option<usize>,
    },
}

/// Numerics of one point (docs/model.md sections 3-4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Numerics {
    /// The fractional operator.
    pub operator: Operator,
    /// N, RK4 steps per forcing period; h = 2 pi / N.
    pub steps_per_period: usize,
    /// Periods run before Poincare samples are recorded.
    pub discard: usize,
    /// Periods recorded (one Poincare row each).
    pub keep: usize,
    /// A point whose R exceeds this bound is diverged.
    pub divergence_radius: f64,
    /// `Some`: after the discard, run blocks of periods until the Poincare set stops changing
    /// (or a cap) before the kept window (crate::converge's criterion); `None`: the fixed
    /// discard (the paper's mode).
    pub converge: Option<ConvergeOptions>,
}

impl Numerics {
    /// The paper's numerics: CFE-Euler order 10, N = 500, discard 50, keep 100, bound 1e3.
    pub const PAPER: Numerics = Numerics {
        operator: Operator::CfeEuler { order: 10 },
        steps_per_period: 500,
        discard: 50,
        keep: 100,
        divergence_radius: 1e3,
        converge: None,
    };

    /// The time step h = 2 pi / N.
    pub fn h(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.steps_per_period as f64
    }

    /// Total RK4 steps of a point: (discard + keep) N, with the convergence phase at its
    /// most (its cap in whole blocks) when the mode is on.
    pub fn total_steps(&self) -> usize {
        self.max_periods().saturating_mul(self.steps_per_period)
    }

    /// The most periods a point runs: discard + keep, plus the convergence phase's cap.
    pub fn max_periods(&self) -> usize {
        let phase = self.converge.map_or(0, |c| c.max_periods());
        self.discard.saturating_add(phase).saturating_add(self.keep)
    }
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics::PAPER
    }
}

/// Parameters of the largest-Lyapunov-exponent computation (Benettin's method).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LyapunovOptions {
    /// Initial separation d0 of the two trajectories (Euclidean norm of the whole state).
    pub d0: f64,
    /// Renormalise every this many forcing periods.
    pub renormalise_every: usize,
}

impl Default for LyapunovOptions {
    fn default() -> Self {
        LyapunovOptions {
            d0: 1e-8,
            renormalise_every: 1,
        }
    }
}

/// Everything one point needs: the model, the numerics and whether to compute the LLE.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointParams {
    /// The non-dimensional model.
    pub model: Model,
    /// The numerics.
    pub numerics: Numerics,
    /// `Some` computes the largest Lyapunov exponent with these options.
    pub lyapunov: Option<LyapunovOptions>,
}

impl PointParams {
    /// The paper's model and numerics at (alpha, s), no Lyapunov exponent.
    pub fn paper(alpha: f64, s: f64) -> PointParams {
        PointParams {
            model: Model::paper(alpha, s),
            numerics: Numerics::PAPER,
            lyapunov: None,
        }
    }
}
