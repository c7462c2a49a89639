//! The fractional operators against independent references (docs/model.md section 3): the
//! Gruenwald-Letnikov series, the backward difference, stability, (i w)^alpha, and the
//! Mittag-Leffler solution of a fractional relaxation problem.

use rotorsweep_kernel::operator::{
    cfe_coefficients, cfe_frequency_response, cfe_static_gain, gl_weights, series_of_ratio,
    CfeFilter, GlOperator,
};

const ALPHAS: [f64; 5] = [0.3, 0.5, 1.0, 1.4, 1.9];

#[test]
fn series_of_p_over_q_equals_gruenwald_letnikov_weights_to_order_2n() {
    for &alpha in &ALPHAS {
        for n in [1usize, 4, 10] {
            let (p, q) = cfe_coefficients(alpha, n);
            let series = series_of_ratio(&p, &q, 2 * n + 1);
            let gl = gl_weights(alpha, 2 * n + 1);
            for j in 0..=2 * n {
                let tol = 1e-10 * gl[j].abs().max(1.0);
                assert!(
                    (series[j] - gl[j]).abs() <= tol,
                    "alpha {alpha} n {n} j {j}: series {} vs GL {}",
                    series[j],
                    gl[j]
                );
            }
        }
    }
}

#[test]
fn closed_form_matches_the_values_model_md_gives_for_alpha_half() {
    let (p, q) = cfe_coefficients(0.5, 10);
    for (got, want) in p.iter().zip([1.0, -5.25, 11.8125, -14.875]) {
        assert!((got - want).abs() < 1e-12, "p: {got} vs {want}");
    }
    for (got, want) in q.iter().zip([1.0, -4.75, 9.5625]) {
        assert!((got - want).abs() < 1e-12, "q: {got} vs {want}");
    }
}

#[test]
fn alpha_one_is_the_backward_difference() {
    for n in [1usize, 3, 10] {
        let (p, q) = cfe_coefficients(1.0, n);
        // P = (1 - x) Q, coefficient by coefficient.
        for k in 0..=n {
            let want = q[k] - if k > 0 { q[k - 1] } else { 0.0 };
            assert!((p[k] - want).abs() < 1e-12, "n {n} k {k}");
        }
        // Through the IIR recursion it holds to rounding: d_k = (u_k - u_{k-1}) / h.
        let h = 0.01;
        let mut f = CfeFilter::new(1.0, n, h);
        let mut prev = 0.0;
        for k in 0..2000 {
            let u = (0.37 * k as f64 * h).sin() + 0.2 * (3.1 * k as f64 * h).cos();
            let d = f.push(u);
            let want = (u - prev) / h;
            assert!(
                (d - want).abs() < 1e-8 * want.abs().max(1.0),
                "n {n} k {k}: {d} vs {want}"
            );
            prev = u;
        }
    }
}

#[test]
fn cfe_filter_is_stable_over_the_whole_range_of_alpha() {
    let h = 2.0 * std::f64::consts::PI / 500.0;
    for i in 1..40 {
        let alpha = i as f64 * 0.05;
        let mut f = CfeFilter::new(alpha, 10, h);
        let mut response = Vec::with_capacity(20_000);
        response.push(f.push(1.0));
        for _ in 1..20_000 {
            response.push(f.push(0.0));
        }
        let peak = response.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tail = response[15_000..]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            tail < 1e-9 * peak,
            "alpha {alpha}: impulse response does not decay (tail {tail}, peak {peak})"
        );
    }
}

/// (i w)^alpha as (re, im).
fn exact_response(alpha: f64, w: f64) -> (f64, f64) {
    let mag = w.powf(alpha);
    let ph = alpha * std::f64::consts::FRAC_PI_2;
    (mag * ph.cos(), mag * ph.sin())
}

fn relative_error(alpha: f64, w: f64) -> f64 {
    let h = 2.0 * std::f64::consts::PI / 500.0;
    let (r, i) = cfe_frequency_response(alpha, 10, h, w);
    let (er, ei) = exact_response(alpha, w);
    ((r - er).powi(2) + (i - ei).powi(2)).sqrt() / (er * er + ei * ei).sqrt()
}

#[test]
fn frequency_response_is_within_the_documented_error_band() {
    // docs/model.md section 3: about 7% at the forcing frequency, 18% at the half frequency, far
    // larger below w = 0.1; within 2% in the band w = 2..5, and the Euler rule degrades it again
    // towards the Nyquist frequency (9% at w = 30).
    let at_1 = relative_error(0.5, 1.0);
    let at_half = relative_error(0.5, 0.5);
    let at_tenth = relative_error(0.5, 0.05);
    assert!(
        (0.05..0.09).contains(&at_1),
        "w = 1: {at_1} (w 0.5: {at_half}, w 0.05: {at_tenth})"
    );
    assert!((0.15..0.21).contains(&at_half), "w = 0.5: {at_half}");
    assert!(at_tenth > 0.5, "w = 0.05: {at_tenth}");
    for w in [2.0, 5.0] {
        let e = relative_error(0.5, w);
        assert!(e < 0.02, "w = {w}: {e}");
    }
}

#[test]
fn static_gain_is_not_zero_as_documented() {
    let h = 2.0 * std::f64::consts::PI / 500.0;
    let g05 = cfe_static_gain(0.5, 10, h);
    let g14 = cfe_static_gain(1.4, 10, h);
    assert!((g05 - 0.42).abs() < 0.01, "alpha 0.5: {g05}");
    assert!((g14 + 0.21).abs() < 0.01, "alpha 1.4: {g14}");
}

/// Gamma function by the Lanczos approximation (g = 7, 9 terms), with reflection.
fn gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return std::f64::consts::PI / ((std::f64::consts::PI * x).sin() * gamma(1.0 - x));
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

/// Two-parameter Mittag-Leffler function by its power series (fine for |z| <= 3).
fn mittag_leffler(a: f64, b: f64, z: f64) -> f64 {
    (0..120).map(|k| z.powi(k) / gamma(a * k as f64 + b)).sum()
}

/// u(t) = t^alpha E_{alpha, alpha+1}(-t^alpha) solves D^alpha u = 1 - u, u(0) = 0.
fn relaxation(alpha: f64, t: f64) -> f64 {
    t.powf(alpha) * mittag_leffler(alpha, alpha + 1.0, -t.powf(alpha))
}

#[test]
fn lanczos_gamma_is_accurate_enough_for_the_reference() {
    assert!((gamma(5.0) - 24.0).abs() < 1e-12);
    assert!((gamma(0.5) - std::f64::consts::PI.sqrt()).abs() < 1e-13);
    // E_{1,1}(z) = e^z.
    assert!((mittag_leffler(1.0, 1.0, -1.5) - (-1.5f64).exp()).abs() < 1e-13);
}

/// Max error over t in [0.5, 2] of the GL operator applied to the exact relaxation solution,
/// against the right-hand side 1 - u.
fn gl_residual(alpha: f64, h: f64, memory: Option<usize>) -> f64 {
    let mut op = GlOperator::new(alpha, h, memory);
    let steps = (2.0 / h).round() as usize;
    let mut worst = 0.0f64;
    for k in 0..=steps {
        let t = k as f64 * h;
        let u = relaxation(alpha, t);
        let d = op.push(u);
        if t >= 0.5 {
            worst = worst.max((d - (1.0 - u)).abs());
        }
    }
    worst
}

/// Max error over [0.5, 2] (away from the t^alpha singularity at 0) of the implicit GL solution of D^alpha u = 1 - u with the operator's
/// weights, against the Mittag-Leffler solution.
fn gl_solution_error(alpha: f64, h: f64) -> f64 {
    let steps = (2.0 / h).round() as usize;
    let w = gl_weights(alpha, steps + 1);
    let scale = h.powf(-alpha);
    let mut u: Vec<f64> = vec![0.0];
    let mut worst = 0.0f64;
    for k in 1..=steps {
        let history: f64 = (1..=k).map(|j| w[j] * u[k - j]).sum();
        let uk = (1.0 - scale * history) / (scale + 1.0);
        u.push(uk);
        let t = k as f64 * h;
        if t >= 0.5 {
            worst = worst.max((uk - relaxation(alpha, t)).abs());
        }
    }
    worst
}

#[test]
fn gl_operator_error_on_the_mittag_leffler_solution_shrinks_with_h() {
    for alpha in [0.3, 0.5, 0.8] {
        let coarse = gl_residual(alpha, 0.02, None);
        let fine = gl_residual(alpha, 0.005, None);
        assert!(fine < 0.02, "alpha {alpha}: residual {fine} at h = 0.005");
        assert!(
            fine < coarse / 3.0,
            "alpha {alpha}: residual does not shrink (h 0.02: {coarse}, h 0.005: {fine})"
        );
        let coarse = gl_solution_error(alpha, 0.02);
        let fine = gl_solution_error(alpha, 0.005);
        assert!(fine < 0.01, "alpha {alpha}: error {fine}");
        assert!(fine < coarse / 3.0, "alpha {alpha}: {coarse} -> {fine}");
    }
}

#[test]
fn gl_with_memory_agrees_with_full_memory_within_the_memory() {
    let h = 0.01;
    let mut full = GlOperator::new(0.5, h, None);
    let mut short = GlOperator::new(0.5, h, Some(50));
    for k in 0..=50 {
        let u = (k as f64 * h).cos();
        assert_eq!(full.push(u).to_bits(), short.push(u).to_bits(), "k {k}");
    }
    // Beyond the memory the short operator forgets; the difference is the tail of the sum.
    let u = 1.0;
    let (a, b) = (full.push(u), short.push(u));
    assert_ne!(a, b);
}

#[test]
#[ignore = "prints the error table; run with --ignored --nocapture"]
fn print_frequency_response_errors() {
    for w in [0.01, 0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 30.0, 100.0] {
        println!("w {w:>6}: {:.4}", relative_error(0.5, w));
    }
}
