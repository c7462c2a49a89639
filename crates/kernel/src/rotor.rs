//! The discrete-time system of docs/model.md section 4: the state (X, X', Y, Y'), the two
//! fractional operators' histories, and one step (feed the filters, then one RK4 step with the
//! fractional term held).

use crate::operator::FractionalOperator;
use crate::params::PointParams;

/// Per-point constants of eq. 12, computed once so that a step does no division but the
/// contact force's.
#[derive(Clone, Copy, Debug)]
pub struct Coefficients {
    /// beta, the unbalance forcing amplitude.
    pub beta: f64,
    /// 1 / s^2.
    pub inv_s2: f64,
    /// kappa / s^2, the stator stiffness term.
    pub kappa_s2: f64,
    /// G / s^2, the gravity term.
    pub grav: f64,
    /// f, the friction coefficient.
    pub f: f64,
    /// The coefficient of D^alpha (2 zeta / s in the paper's scale).
    pub damp: f64,
    /// The time step h.
    pub h: f64,
    /// h / 2.
    pub h2: f64,
    /// h / 6.
    pub h6: f64,
    /// The squared divergence radius.
    pub radius2: f64,
}

impl Coefficients {
    /// The constants of one point.
    pub fn new(p: &PointParams) -> Coefficients {
        let m = &p.model;
        let h = p.numerics.h();
        let inv_s2 = 1.0 / (m.s * m.s);
        Coefficients {
            beta: m.beta,
            inv_s2,
            kappa_s2: m.kappa * inv_s2,
            grav: m.big_g * inv_s2,
            f: m.f,
            damp: m.damping_coefficient(),
            h,
            h2: 0.5 * h,
            h6: h / 6.0,
            radius2: p.numerics.divergence_radius * p.numerics.divergence_radius,
        }
    }
}

/// cos and sin of the forcing phase at the half steps: entry j is the phase pi j / N, so that
/// T_k = k h has index 2 (k mod N) and T_k + h/2 the next one. Reducing the phase modulo the
/// period keeps the forcing exact however long a run is, and every path (scalar, SIMD) reads the
/// same table, so they agree bitwise.
#[derive(Clone, Debug)]
pub struct ForcingTable {
    /// cos(pi j / N), j = 0 .. 2N-1.
    pub cos: Vec<f64>,
    /// sin(pi j / N), j = 0 .. 2N-1.
    pub sin: Vec<f64>,
}

impl ForcingTable {
    /// The table for N steps per period.
    pub fn new(steps_per_period: usize) -> ForcingTable {
        let n2 = 2 * steps_per_period;
        let mut cos = Vec::with_capacity(n2);
        let mut sin = Vec::with_capacity(n2);
        for j in 0..n2 {
            let phase = std::f64::consts::PI * j as f64 / steps_per_period as f64;
            cos.push(phase.cos());
            sin.push(phase.sin());
        }
        ForcingTable { cos, sin }
    }
}

/// The accelerations (X'', Y'') of eq. 12 at position (x, y), with the forcing phase given by
/// (cos T, sin T) and the held damping terms `dx` = damp d^x_k, `dy` = damp d^y_k.
///
/// The contact test is R^2 >= 1, which needs no square root; at R = 1 the force (R - 1)/R is zero
/// either way. Out of contact the force is an explicit +0.0 added like any other, so that a path
/// that skips the square root produces the same bits, signed zeros included.
///
/// The minus sign of the contact force sits on kappa / s^2 rather than on each component: IEEE
/// multiplication is sign-symmetric (-(a b) and (-a) b are the same bits, zeros and infinities
/// included), so this is exact, and a vector path can negate kappa / s^2 once per call instead of
/// twice per RK4 stage.
#[inline(always)]
pub fn acceleration(
    c: &Coefficients,
    x: f64,
    y: f64,
    cos_t: f64,
    sin_t: f64,
    dx: f64,
    dy: f64,
) -> (f64, f64) {
    let r2 = x * x + y * y;
    let (fx, fy) = if r2 >= 1.0 {
        let r = r2.sqrt();
        let g = (r - 1.0) / r * -c.kappa_s2;
        (g * (x - c.f * y), g * (c.f * x + y))
    } else {
        (0.0, 0.0)
    };
    let ax = c.beta * cos_t + fx - dx - x * c.inv_s2;
    let ay = c.beta * sin_t + fy - dy - y * c.inv_s2 - c.grav;
    (ax, ay)
}

/// One classical RK4 step of (X, X', Y, Y') over [T_k, T_k + h] with the held damping terms.
/// `phase` is k mod N.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn rk4_step(
    c: &Coefficients,
    table: &ForcingTable,
    phase: usize,
    steps_per_period: usize,
    state: [f64; 4],
    dx: f64,
    dy: f64,
) -> [f64; 4] {
    let [x, v, y, w] = state;
    let j0 = 2 * phase;
    let j1 = j0 + 1;
    let j2 = if phase + 1 == steps_per_period {
        0
    } else {
        j0 + 2
    };
    let (c0, s0) = (table.cos[j0], table.sin[j0]);
    let (c1, s1) = (table.cos[j1], table.sin[j1]);
    let (c2, s2) = (table.cos[j2], table.sin[j2]);

    let (a1x, a1y) = acceleration(c, x, y, c0, s0, dx, dy);
    let (x2, v2, y2, w2) = (x + c.h2 * v, v + c.h2 * a1x, y + c.h2 * w, w + c.h2 * a1y);
    let (a2x, a2y) = acceleration(c, x2, y2, c1, s1, dx, dy);
    let (x3, v3, y3, w3) = (x + c.h2 * v2, v + c.h2 * a2x, y + c.h2 * w2, w + c.h2 * a2y);
    let (a3x, a3y) = acceleration(c, x3, y3, c1, s1, dx, dy);
    let (x4, v4, y4, w4) = (x + c.h * v3, v + c.h * a3x, y + c.h * w3, w + c.h * a3y);
    let (a4x, a4y) = acceleration(c, x4, y4, c2, s2, dx, dy);

    [
        x + c.h6 * (v + 2.0 * (v2 + v3) + v4),
        v + c.h6 * (a1x + 2.0 * (a2x + a3x) + a4x),
        y + c.h6 * (w + 2.0 * (w2 + w3) + w4),
        w + c.h6 * (a1y + 2.0 * (a2y + a3y) + a4y),
    ]
}

/// True when the state after a step counts as diverged: R above the bound, or any component not
/// finite (a NaN fails every comparison, so it lands here too).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a <= b)` is true for NaN, which is the point.
pub fn is_diverged(c: &Coefficients, s: &[f64; 4]) -> bool {
    let r2 = s[0] * s[0] + s[2] * s[2];
    !(r2 <= c.radius2) || !s[1].is_finite() || !s[3].is_finite()
}

/// The whole discrete state of one trajectory: (X, X', Y, Y'), the step index, and both
/// operators' histories.
#[derive(Clone, Debug)]
pub struct Rotor {
    /// (X, X', Y, Y') at T_k.
    pub state: [f64; 4],
    /// The step index k.
    pub k: usize,
    /// The operator on X.
    pub op_x: FractionalOperator,
    /// The operator on Y.
    pub op_y: FractionalOperator,
}

impl Rotor {
    /// A rotor at the point's initial state at T = 0 with empty (zero) operator histories.
    pub fn new(p: &PointParams) -> Rotor {
        let h = p.numerics.h();
        let alpha = p.model.alpha;
        Rotor {
            state: p.model.initial.as_array(),
            k: 0,
            op_x: FractionalOperator::new(p.numerics.operator, alpha, h),
            op_y: FractionalOperator::new(p.numerics.operator, alpha, h),
        }
    }

    /// Steps 2 and 3 of docs/model.md section 4: feed X_k, Y_k to the operators, then one RK4 step
    /// with the fractional terms held. Returns whether the new state diverged.
    #[inline]
    pub fn step(&mut self, c: &Coefficients, table: &ForcingTable, n: usize) -> bool {
        let dxk = self.op_x.push(self.state[0]);
        let dyk = self.op_y.push(self.state[2]);
        let phase = self.k % n;
        self.state = rk4_step(c, table, phase, n, self.state, c.damp * dxk, c.damp * dyk);
        self.k += 1;
        is_diverged(c, &self.state)
    }

    /// Visits every component of the discrete state (physical states, then histories).
    pub(crate) fn components(&self) -> impl Iterator<Item = f64> + '_ {
        let [hx0, hx1] = self.op_x.history();
        let [hy0, hy1] = self.op_y.history();
        self.state
            .iter()
            .chain(hx0)
            .chain(hx1)
            .chain(hy0)
            .chain(hy1)
            .copied()
    }

    /// Sets this trajectory to `reference + (self - reference) * factor`, component-wise over the
    /// whole discrete state.
    pub(crate) fn rescale_towards(&mut self, reference: &Rotor, factor: f64) {
        for (a, b) in self.state.iter_mut().zip(reference.state.iter()) {
            *a = b + (*a - b) * factor;
        }
        let pairs = [
            (&mut self.op_x, &reference.op_x),
            (&mut self.op_y, &reference.op_y),
        ];
        for (mine, theirs) in pairs {
            let theirs = theirs.history();
            for (m, t) in mine.history_mut().into_iter().zip(theirs) {
                for (a, b) in m.iter_mut().zip(t.iter()) {
                    *a = b + (*a - b) * factor;
                }
            }
        }
    }

    /// Euclidean distance between two trajectories over the whole discrete state.
    pub(crate) fn distance(&self, other: &Rotor) -> f64 {
        self.components()
            .zip(other.components())
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt()
    }
}
