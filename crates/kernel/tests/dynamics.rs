//! The time stepping and the point's results against independent references: the linear
//! no-rub steady state, energy conservation of an undamped rubbing orbit, Lyapunov exponents,
//! divergence, and determinism.

use rotorsweep_kernel::operator::cfe_frequency_response;
use rotorsweep_kernel::rotor::{rk4_step, Coefficients, ForcingTable};
use rotorsweep_kernel::{
    compute_batch, compute_point, trajectory, LyapunovOptions, Numerics, PointParams, RegimeKind,
    Status,
};

/// A complex number as (re, im), enough for the closed forms here.
#[derive(Clone, Copy, Debug)]
struct C(f64, f64);

impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn scale(self, k: f64) -> C {
        C(self.0 * k, self.1 * k)
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
    fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
}

/// The fundamental (complex amplitude at w = 1) of samples taken at T_k = k h over whole periods.
fn fundamental(t: &[f64], x: &[f64]) -> C {
    let n = x.len() as f64;
    let mut acc = C(0.0, 0.0);
    for (ti, xi) in t.iter().zip(x) {
        acc = acc.add(C(ti.cos(), -ti.sin()).scale(*xi));
    }
    acc.scale(2.0 / n)
}

/// A linear point: small unbalance, no gravity, so R < 1 throughout and eq. 12 is linear.
fn linear_point(alpha: f64, s: f64) -> PointParams {
    let mut p = PointParams::paper(alpha, s);
    p.model.beta = 0.05;
    p.model.big_g = 0.0;
    p.numerics.discard = 150;
    p.numerics.keep = 20;
    p
}

#[test]
fn no_rub_steady_state_matches_the_closed_form_of_the_discrete_operator() {
    for (alpha, s) in [(0.5, 0.7), (1.0, 0.7), (1.4, 1.6), (0.5, 2.5)] {
        let p = linear_point(alpha, s);
        let (tr, r) = trajectory(&p, 1);
        assert_eq!(
            r.rub_fraction, 0.0,
            "alpha {alpha} s {s}: must stay out of contact"
        );
        assert_eq!(r.regime.kind, RegimeKind::Periodic(1));
        let h = p.numerics.h();
        let damp = p.model.damping_coefficient();
        // The held filter output d_k = H(e^{ih}) X_k acts as a zero-order hold, whose fundamental
        // is d (1 - e^{-ih}) / (ih).
        let (hr, hi) = cfe_frequency_response(alpha, 10, h, 1.0);
        let hold = C(1.0 - h.cos(), h.sin()).div(C(0.0, h));
        let discrete = C(hr, hi).mul(hold);
        let stiffness = C(1.0 / (s * s) - 1.0, 0.0);
        let predicted = C(p.model.beta, 0.0).div(stiffness.add(discrete.scale(damp)));
        let measured = fundamental(&tr.t, &tr.x);
        let err = measured.sub(predicted).abs() / predicted.abs();
        assert!(
            err < 1e-4,
            "alpha {alpha} s {s}: X1 {measured:?} vs {predicted:?} ({err})"
        );
        // Y is forced by beta sin T: the same amplitude, a quarter period behind.
        let measured_y = fundamental(&tr.t, &tr.y);
        let err_y = measured_y.sub(predicted.mul(C(0.0, -1.0))).abs() / predicted.abs();
        assert!(
            err_y < 1e-4,
            "alpha {alpha} s {s}: Y1 {measured_y:?} ({err_y})"
        );
        // Against the exact operator (i)^alpha the discrete one is off by its documented error.
        let ph = alpha * std::f64::consts::FRAC_PI_2;
        let exact = C(ph.cos(), ph.sin());
        let ideal = C(p.model.beta, 0.0).div(stiffness.add(exact.scale(damp)));
        let loose = measured.sub(ideal).abs() / ideal.abs();
        assert!(loose < 0.1, "alpha {alpha} s {s}: vs (i)^alpha {loose}");
    }
}

/// Energy of the conservative rubbing rotor (zeta = beta = G = f = 0).
fn energy(state: &[f64; 4], s: f64, kappa: f64) -> f64 {
    let [x, v, y, w] = *state;
    let r = (x * x + y * y).sqrt();
    let pen = (r - 1.0).max(0.0);
    0.5 * (v * v + w * w) + 0.5 * r * r / (s * s) + 0.5 * kappa * pen * pen / (s * s)
}

fn energy_drift(steps_per_period: usize, periods: usize) -> (f64, usize) {
    let mut p = PointParams::paper(0.5, 1.2);
    p.model.zeta = 0.0;
    p.model.beta = 0.0;
    p.model.big_g = 0.0;
    p.model.f = 0.0;
    p.numerics.steps_per_period = steps_per_period;
    let c = Coefficients::new(&p);
    let table = ForcingTable::new(steps_per_period);
    // An eccentric orbit that enters and leaves the stator every revolution.
    let mut state = [1.3, 0.0, 0.0, 0.6];
    let e0 = energy(&state, p.model.s, p.model.kappa);
    let mut worst = 0.0f64;
    let mut contacts = 0;
    let mut was_in = true;
    for k in 0..steps_per_period * periods {
        state = rk4_step(
            &c,
            &table,
            k % steps_per_period,
            steps_per_period,
            state,
            0.0,
            0.0,
        );
        let inside = state[0] * state[0] + state[2] * state[2] >= 1.0;
        contacts += usize::from(inside && !was_in);
        was_in = inside;
        worst = worst.max((energy(&state, p.model.s, p.model.kappa) - e0).abs() / e0);
    }
    (worst, contacts)
}

#[test]
fn undamped_unforced_rubbing_orbit_conserves_energy() {
    let (drift, contacts) = energy_drift(500, 200);
    assert!(
        contacts > 50,
        "the orbit must keep hitting the stator ({contacts} contacts)"
    );
    assert!(
        drift < 3e-4,
        "relative energy drift {drift} over 200 periods"
    );
    // The drift is the integrator's: it shrinks with the step. The contact force has a kink at
    // R = 1 (its derivative jumps), where RK4 drops to second order: halving h divides the drift
    // by about 4 (measured: 2.1e-3, 5.2e-4, 1.4e-4, 2.8e-5 at N = 125, 250, 500, 1000).
    let (coarse, _) = energy_drift(250, 200);
    let (fine, _) = energy_drift(1000, 200);
    assert!(
        drift < coarse / 3.0,
        "drift {coarse} at N 250 vs {drift} at N 500"
    );
    assert!(
        fine < drift / 3.0,
        "drift {drift} at N 500 vs {fine} at N 1000"
    );
}

#[test]
fn periodic_point_has_a_clearly_negative_lyapunov_exponent() {
    let mut p = PointParams::paper(0.5, 0.5);
    p.lyapunov = Some(LyapunovOptions::default());
    let r = compute_point(&p);
    assert_eq!(r.regime.kind, RegimeKind::Periodic(1));
    let lle = r.lle.expect("computed");
    assert!(lle < -0.03, "LLE {lle}");
}

/// A chaotic point of the default model (alpha 0.5, s 3.3, paper numerics).
fn chaotic(d0: f64, every: usize) -> f64 {
    let mut p = PointParams::paper(0.5, 3.3);
    p.lyapunov = Some(LyapunovOptions {
        d0,
        renormalise_every: every,
    });
    let r = compute_point(&p);
    assert_eq!(r.regime.kind, RegimeKind::Chaotic, "lle {:?}", r.lle);
    r.lle.expect("computed")
}

#[test]
fn chaotic_point_has_a_positive_exponent_stable_against_d0_and_renormalisation() {
    let base = chaotic(1e-8, 1);
    assert!(base > 0.02, "LLE {base}");
    for (d0, every) in [(1e-7, 1), (1e-9, 1), (1e-8, 2)] {
        let other = chaotic(d0, every);
        assert!(
            (other - base).abs() < 0.3 * base,
            "d0 {d0} every {every}: {other} vs {base}"
        );
    }
}

#[test]
fn diverging_point_is_a_result_with_finite_rows_only() {
    let mut p = PointParams::paper(0.5, 2.1);
    p.model.f = 0.3;
    p.lyapunov = Some(LyapunovOptions::default());
    let r = compute_point(&p);
    let Status::Diverged { period } = r.status else {
        panic!("expected divergence, got {:?}", r.status);
    };
    assert!(period < p.numerics.discard + p.numerics.keep);
    assert_eq!(r.regime.kind, RegimeKind::Diverged);
    assert_eq!(r.lle, None);
    let p = &r.poincare;
    for v in p.x.iter().chain(&p.xdot).chain(&p.y).chain(&p.ydot) {
        assert!(v.is_finite());
    }
    assert!(r.max_r.is_finite() && r.rub_fraction.is_finite());
}

fn cheap(s: f64, alpha: f64, f: f64) -> PointParams {
    let mut p = PointParams::paper(alpha, s);
    p.model.f = f;
    p.numerics = Numerics {
        steps_per_period: 100,
        discard: 10,
        keep: 20,
        ..Numerics::PAPER
    };
    p
}

fn bits(r: &rotorsweep_kernel::PointResult) -> Vec<u64> {
    let p = &r.poincare;
    p.x.iter()
        .chain(&p.xdot)
        .chain(&p.y)
        .chain(&p.ydot)
        .chain([r.max_r, r.rub_fraction, r.lle.unwrap_or(0.0)].iter())
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn same_point_alone_in_a_batch_in_any_order_or_thread_gives_the_same_bits() {
    let points: Vec<PointParams> = (0..13)
        .map(|i| {
            let mut p = cheap(
                0.4 + 0.3 * i as f64,
                0.3 + 0.1 * i as f64,
                0.05 * (i % 4) as f64,
            );
            if i % 3 == 0 {
                p.lyapunov = Some(LyapunovOptions::default());
            }
            p
        })
        .collect();
    let alone: Vec<Vec<u64>> = points.iter().map(|p| bits(&compute_point(p))).collect();
    let batch: Vec<Vec<u64>> = compute_batch(&points).iter().map(bits).collect();
    assert_eq!(alone, batch);
    let mut reversed = points.clone();
    reversed.reverse();
    let mut back: Vec<Vec<u64>> = compute_batch(&reversed).iter().map(bits).collect();
    back.reverse();
    assert_eq!(alone, back);
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let par: Vec<Vec<u64>> = pool.install(|| {
            use rayon::prelude::*;
            points
                .par_chunks(threads + 1)
                .flat_map_iter(|c| compute_batch(c).into_iter().map(|r| bits(&r)))
                .collect()
        });
        assert_eq!(alone, par, "{threads} threads");
    }
}

#[test]
#[ignore = "prints the drift table; run with --ignored --nocapture"]
fn print_energy_drift() {
    for n in [125, 250, 500, 1000, 2000] {
        println!("N {n}: {:?}", energy_drift(n, 200));
    }
}
