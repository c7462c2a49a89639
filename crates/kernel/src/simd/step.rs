//! The vector step: the lanes' filters and RK4 step (`rotor::Rotor::step` lane-wise) over the
//! rest of a period, generic over the vector type, with the state held in registers.
//!
//! Every operation is the scalar path's, in its order (see the `simd` module documentation); the
//! step is compiled twice, with and without the perturbed (Lyapunov) trajectory, so that a
//! period in which no lane runs one carries no second state through the loop.

use super::layout::{Lanes, Row, BETA, DAMP, FRICTION, GRAV, INV_S2, KAPPA_S2};
use super::Simd;

/// `rotor::Coefficients` as vectors (one point's constants per lane), the shared step sizes,
/// and the constants the step needs.
struct LaneCoefficients<S> {
    /// beta, the unbalance forcing amplitude.
    beta: S,
    /// 1 / s^2.
    inv_s2: S,
    /// -kappa / s^2: the contact force's sign on its stiffness, negated once per call (exact:
    /// see `rotor::acceleration`).
    neg_kappa_s2: S,
    /// G / s^2, the gravity term.
    grav: S,
    /// f, the friction coefficient.
    f: S,
    /// The coefficient of D^alpha.
    damp: S,
    /// h, h / 2, h / 6 (shared by every lane).
    h: S,
    h2: S,
    h6: S,
    zero: S,
    one: S,
    two: S,
}

/// cos and sin of the forcing at T_k, T_k + h/2 and T_k + h (`rk4_step`'s table entries), the
/// same for every lane.
struct Forcing<S> {
    cos_start: S,
    sin_start: S,
    cos_mid: S,
    sin_mid: S,
    cos_end: S,
    sin_end: S,
}

/// `rotor::acceleration`, lane-wise: the contact force only where R^2 >= 1 (blended with +0.0
/// elsewhere, so out-of-contact lanes add the scalar path's explicit +0.0), and no square root
/// or division at all when no lane is in contact. (Deciding that per hardware vector of a
/// [`super::Multi`] was measured slower: one well-predicted branch beats two.)
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn acceleration<S: Simd>(
    co: &LaneCoefficients<S>,
    x: S,
    y: S,
    r2: S,
    cos_t: S,
    sin_t: S,
    dx: S,
    dy: S,
) -> (S, S) {
    let contact = r2.ge(co.one);
    let (fx, fy) = if S::bits(contact) != 0 {
        let r = r2.sqrt();
        // -(R - 1)/R kappa/s^2, the radial factor of eq. 12's (Fx, Fy).
        let force_factor = (r - co.one) / r * co.neg_kappa_s2;
        let fx = force_factor * (x - co.f * y);
        let fy = force_factor * (co.f * x + y);
        (
            S::select(contact, fx, co.zero),
            S::select(contact, fy, co.zero),
        )
    } else {
        (co.zero, co.zero)
    };
    let ax = co.beta * cos_t + fx - dx - x * co.inv_s2;
    let ay = co.beta * sin_t + fy - dy - y * co.inv_s2 - co.grav;
    (ax, ay)
}

/// `rotor::rk4_step`, lane-wise, with `r2` = x^2 + y^2 of the state already known.
#[inline(always)]
fn rk4<S: Simd>(
    co: &LaneCoefficients<S>,
    t: &Forcing<S>,
    [x, v, y, w]: [S; 4],
    r2: S,
    dx: S,
    dy: S,
) -> [S; 4] {
    let (a1x, a1y) = acceleration(co, x, y, r2, t.cos_start, t.sin_start, dx, dy);
    let (x2, v2, y2, w2) = (
        x + co.h2 * v,
        v + co.h2 * a1x,
        y + co.h2 * w,
        w + co.h2 * a1y,
    );
    let r2 = x2 * x2 + y2 * y2;
    let (a2x, a2y) = acceleration(co, x2, y2, r2, t.cos_mid, t.sin_mid, dx, dy);
    let (x3, v3, y3, w3) = (
        x + co.h2 * v2,
        v + co.h2 * a2x,
        y + co.h2 * w2,
        w + co.h2 * a2y,
    );
    let r2 = x3 * x3 + y3 * y3;
    let (a3x, a3y) = acceleration(co, x3, y3, r2, t.cos_mid, t.sin_mid, dx, dy);
    let (x4, v4, y4, w4) = (x + co.h * v3, v + co.h * a3x, y + co.h * w3, w + co.h * a3y);
    let r2 = x4 * x4 + y4 * y4;
    let (a4x, a4y) = acceleration(co, x4, y4, r2, t.cos_end, t.sin_end, dx, dy);
    [
        x + co.h6 * (v + co.two * (v2 + v3) + v4),
        v + co.h6 * (a1x + co.two * (a2x + a3x) + a4x),
        y + co.h6 * (w + co.two * (w2 + w3) + w4),
        w + co.h6 * (a1y + co.two * (a2y + a3y) + a4y),
    ]
}

/// `CfeFilter::push` on the X and Y filters of one trajectory: feeds u_k = (ux, uy), returns
/// (d^x_k, d^y_k). The sums run as in the scalar filter: hp_0 u_k, then + hp_i u_{k-i} for
/// i = 1..n, then - q_i d_{k-i} for i = 1..n.
#[inline(always)]
fn filters<S: Simd, const L: usize>(
    hp: &[Row<L>],
    q: &[Row<L>],
    history: &mut [Vec<Row<L>>; 4],
    head: usize,
    new_head: usize,
    ux: S,
    uy: S,
) -> (S, S) {
    let n = hp.len() - 1;
    let [hux, hdx, huy, hdy] = history;
    let hp0 = S::load(&hp[0].0);
    let mut ax = hp0 * ux;
    let mut ay = hp0 * uy;
    let (hpw, uxw, uyw) = (&hp[1..=n], &hux[head..head + n], &huy[head..head + n]);
    for j in 0..n {
        let c = S::load(&hpw[j].0);
        ax = ax + c * S::load(&uxw[j].0);
        ay = ay + c * S::load(&uyw[j].0);
    }
    let (qw, dxw, dyw) = (&q[1..=n], &hdx[head..head + n], &hdy[head..head + n]);
    for j in 0..n {
        let c = S::load(&qw[j].0);
        ax = ax - c * S::load(&dxw[j].0);
        ay = ay - c * S::load(&dyw[j].0);
    }
    for (buf, v) in [(hux, ux), (hdx, ax), (huy, uy), (hdy, ay)] {
        v.store(&mut buf[new_head].0);
        v.store(&mut buf[new_head + n].0);
    }
    (ax, ay)
}

/// Steps every lane from phase `start` to the end of the period, or until a live lane diverges,
/// with the perturbed trajectories when any lane runs one. Returns the phase reached (the step
/// just taken was at phase - 1) and the diverged lanes.
#[inline(always)]
pub(super) fn advance<S: Simd, const L: usize>(
    lanes: &mut Lanes<'_, '_, L>,
    start: usize,
) -> (usize, u64) {
    if lanes.running_lyapunov > 0 {
        advance_with::<S, L, true>(lanes, start)
    } else {
        advance_with::<S, L, false>(lanes, start)
    }
}

/// [`advance`], compiled with (`LYAPUNOV`) or without the perturbed trajectory: without it, no
/// second state is loaded, stepped or stored, and the loop's registers hold the reference only.
#[inline(always)]
fn advance_with<S: Simd, const L: usize, const LYAPUNOV: bool>(
    lanes: &mut Lanes<'_, '_, L>,
    start: usize,
) -> (usize, u64) {
    let load = |r: &Row<L>| S::load(&r.0);
    let coef = &lanes.coefficients;
    let co = LaneCoefficients {
        beta: load(&coef[BETA]),
        inv_s2: load(&coef[INV_S2]),
        neg_kappa_s2: load(&coef[KAPPA_S2]).neg(),
        grav: load(&coef[GRAV]),
        f: load(&coef[FRICTION]),
        damp: load(&coef[DAMP]),
        h: S::splat(lanes.h),
        h2: S::splat(lanes.h2),
        h6: S::splat(lanes.h6),
        zero: S::splat(0.0),
        one: S::splat(1.0),
        two: S::splat(2.0),
    };
    let radius2 = S::splat(lanes.radius2);
    let inf = S::splat(f64::INFINITY);
    let kept = load(&lanes.kept).gt(co.zero);
    let active = load(&lanes.active).gt(co.zero);
    let (n, steps) = (lanes.order, lanes.steps);
    let table = &lanes.table;

    let mut s = lanes.reference.state.map(|r| S::load(&r.0));
    let mut r2 = load(&lanes.r2);
    let mut ps = if LYAPUNOV {
        lanes.perturbed.state.map(|r| S::load(&r.0))
    } else {
        [co.zero; 4]
    };
    let mut max_r2 = load(&lanes.max_r2);
    let mut rub = load(&lanes.rub);
    let mut head = lanes.head;
    let mut phase = start;
    let mut diverged = 0;
    while phase < steps {
        // point::run's accounting of the state at T_k (kept window only).
        max_r2 = S::select(S::and(kept, r2.gt(max_r2)), r2, max_r2);
        rub = rub + S::select(S::and(kept, r2.ge(co.one)), co.one, co.zero);

        let j0 = 2 * phase;
        let j2 = if phase + 1 == steps { 0 } else { j0 + 2 };
        let t = Forcing {
            cos_start: S::splat(table.cos[j0]),
            sin_start: S::splat(table.sin[j0]),
            cos_mid: S::splat(table.cos[j0 + 1]),
            sin_mid: S::splat(table.sin[j0 + 1]),
            cos_end: S::splat(table.cos[j2]),
            sin_end: S::splat(table.sin[j2]),
        };
        let new_head = if head == 0 { n - 1 } else { head - 1 };

        let history = &mut lanes.reference.history;
        let (dx, dy) = filters::<S, L>(&lanes.hp, &lanes.q, history, head, new_head, s[0], s[2]);
        s = rk4(&co, &t, s, r2, co.damp * dx, co.damp * dy);
        r2 = s[0] * s[0] + s[2] * s[2];

        if LYAPUNOV {
            let pr2 = ps[0] * ps[0] + ps[2] * ps[2];
            let history = &mut lanes.perturbed.history;
            let (dx, dy) =
                filters::<S, L>(&lanes.hp, &lanes.q, history, head, new_head, ps[0], ps[2]);
            ps = rk4(&co, &t, ps, pr2, co.damp * dx, co.damp * dy);
        }

        head = new_head;
        phase += 1;

        // rotor::is_diverged: !(r2 <= radius2) || !v.is_finite() || !w.is_finite().
        let finite = |a: S| a.abs().lt(inf);
        let bad = S::or(
            S::not(r2.le(radius2)),
            S::or(S::not(finite(s[1])), S::not(finite(s[3]))),
        );
        let bits = S::bits(S::and(bad, active));
        if bits != 0 {
            diverged = bits;
            break;
        }
    }
    for (row, v) in lanes.reference.state.iter_mut().zip(s) {
        v.store(&mut row.0);
    }
    r2.store(&mut lanes.r2.0);
    if LYAPUNOV {
        for (row, v) in lanes.perturbed.state.iter_mut().zip(ps) {
            v.store(&mut row.0);
        }
    }
    max_r2.store(&mut lanes.max_r2.0);
    rub.store(&mut lanes.rub.0);
    lanes.head = head;
    (phase, diverged)
}

#[cfg(test)]
mod tests {
    use super::super::portable::Wide4;
    use super::super::{Multi, Native};

    /// The contact force puts its minus sign on kappa / s^2 (`neg_kappa_s2`) instead of on each
    /// component: exact only because -(a b) and a (-b) have the same bits for every a, b (signed
    /// zeros, subnormals, infinities included). Pinned here on the vector operations the step
    /// uses, against the scalar form of `rotor::acceleration` before the change.
    #[test]
    fn negating_the_stiffness_once_gives_the_bits_of_negating_the_force() {
        type V = Multi<Wide4, 1>;
        let specials = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE / 3.0,
            -f64::MIN_POSITIVE / 7.0,
            1.0,
            -1.0,
            11.607142857142858,
            f64::MAX,
            -f64::INFINITY,
            f64::INFINITY,
        ];
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut values: Vec<f64> = specials.to_vec();
        for _ in 0..2000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let v = f64::from_bits(seed);
            if !v.is_nan() {
                values.push(v);
            }
        }
        // (a, k, m): -((a k) m), the old sign on the force, against (a (-k)) m.
        for t in values.windows(3) {
            let (a, k, m) = (t[0], t[1], t[2]);
            let before = -(a * k * m);
            let mut got = [0.0; 4];
            (V::splat(a) * V::splat(k).neg() * V::splat(m)).store(&mut got);
            if !before.is_nan() {
                assert_eq!(got[0].to_bits(), before.to_bits(), "{a:e} {k:e} {m:e}");
            }
        }
    }
}
