//! The convergence mode (`Numerics::converge`): its points against far longer plain runs of the
//! same starts (an independent reference: the fixed-discard path, run hundreds of periods
//! more), a cap that leaves a slow transient unconverged and says so, and bitwise equality of
//! the scalar path, every SIMD engine, any batch position and size and any thread count.

use rotorsweep_kernel::{
    available_engines, compute_batch_with, compute_point, compute_point_from,
    compute_points_parallel_with, ConvergeOptions, Engine, InitialState, LyapunovOptions, Numerics,
    PointParams, PointResult,
};

fn rows(r: &PointResult) -> Vec<[f64; 4]> {
    (0..r.poincare.len()).map(|i| r.poincare.row(i)).collect()
}

fn distance(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    (0..4).map(|j| (a[j] - b[j]).powi(2)).sum::<f64>().sqrt()
}

/// max over `from` of the distance to the nearest row of `to`.
fn directed(from: &[[f64; 4]], to: &[[f64; 4]]) -> f64 {
    from.iter()
        .map(|a| {
            to.iter()
                .map(|b| distance(a, b))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

fn scale(a: &[[f64; 4]]) -> f64 {
    a.iter().flatten().fold(1.0f64, |m, v| m.max(v.abs()))
}

/// The paper's model at alpha 0.5 (the README's basins example), N = 200 so that a debug
/// run of thousands of periods stays quick, from a start (x0, y0).
fn point(s: f64, x0: f64, y0: f64) -> PointParams {
    let mut p = PointParams::paper(0.5, s);
    p.numerics.steps_per_period = 200;
    p.model.initial = InitialState {
        x: x0,
        xdot: 0.0,
        y: y0,
        ydot: 0.0,
    };
    p
}

/// Converged points end within their tolerance of the set the same start reaches when run
/// far longer with the plain fixed discard: the kept rows' directed distance to the long
/// run's rows, beyond the long set's own sampling, is at most the tolerance of the scale
/// (measured: 4e-11 .. 7e-7 with residuals of 1e-6 .. 9e-5; the 50-period discard leaves up
/// to 0.12).
/// Where the plain 50-period discard still shows the transient, the converged point does not.
#[test]
fn converged_points_end_on_the_far_longer_runs_sets() {
    let tolerance = 1e-4;
    let opts = ConvergeOptions {
        block: 64,
        tolerance,
        cap: 1500,
    };
    let starts = [
        (1.9, 0.0, 0.0),
        (1.9, 0.9, -0.7),
        (2.0, -0.8, 0.6),
        (2.1, 0.5, 0.5),
        (2.2, -0.9, -0.9),
    ];
    let mut worst_plain: f64 = 0.0;
    for &(s, x0, y0) in &starts {
        let mut c = point(s, x0, y0);
        c.numerics.converge = Some(opts);
        let conv = compute_point(&c);
        let outcome = conv.convergence.expect("the mode reports its outcome");
        assert!(outcome.converged, "s {s} ({x0}, {y0}): {outcome:?}");
        assert!(outcome.residual.unwrap() <= tolerance);
        assert!(outcome.periods.is_multiple_of(64) && outcome.periods >= 128);
        // The reference: the plain path from the same start, 3,000 periods past the point
        // where the converged point's kept window began.
        let mut long = point(s, x0, y0);
        long.numerics.discard = 50 + outcome.periods + 3000;
        long.numerics.keep = 100;
        let reference = compute_point(&long);
        assert!(reference.convergence.is_none());
        let (a, b) = (rows(&conv), rows(&reference));
        let sc = scale(&b);
        let gap = directed(&b, &b[1..]).min(directed(&b[..b.len() - 1], &b));
        let d = directed(&a, &b);
        println!(
            "s {s} ({x0}, {y0}): {} periods, residual {:.2e}, to the long set {:.2e} of the \
             scale (its sampling {:.2e})",
            outcome.periods,
            outcome.residual.unwrap(),
            d / sc,
            gap / sc
        );
        assert!(
            d <= tolerance * sc + gap,
            "s {s} ({x0}, {y0}): {:.3e} from the long set",
            d / sc
        );
        // The plain discard of 50 periods from the same start, for comparison.
        let plain = compute_point(&point(s, x0, y0));
        worst_plain = worst_plain.max(directed(&rows(&plain), &b) / sc);
    }
    println!("plain 50-period discard: worst {worst_plain:.2e} of the scale from the long sets");
    assert!(
        worst_plain > 100.0 * tolerance,
        "the starts are meant to show a transient at 50 periods"
    );
}

/// A cap too short for a slow transient: the point says it did not converge, ran its cap in
/// whole blocks, and its residual is above the tolerance; its kept window still follows.
#[test]
fn a_capped_transient_is_reported_unconverged() {
    let mut p = point(2.0, 0.9, -0.9);
    p.numerics.discard = 0;
    p.numerics.keep = 20;
    p.numerics.converge = Some(ConvergeOptions {
        block: 16,
        tolerance: 1e-9,
        cap: 50,
    });
    let r = compute_point(&p);
    let o = r.convergence.unwrap();
    assert!(!o.converged, "{o:?}");
    assert_eq!(o.periods, 48);
    assert!(o.residual.unwrap() > 1e-9);
    assert_eq!(r.poincare.len(), 20);
    // The kept window is the plain run's after 48 periods: the same rows bitwise.
    let mut plain = p;
    plain.numerics.converge = None;
    plain.numerics.discard = 48;
    let q = compute_point(&plain);
    assert!(q.convergence.is_none());
    let with_outcome = bits(&r);
    assert_eq!(with_outcome[..with_outcome.len() - 3], bits(&q)[..]);
}

fn bits(r: &PointResult) -> Vec<u64> {
    let mut v: Vec<u64> = rows(r).iter().flatten().map(|x| x.to_bits()).collect();
    v.push(r.max_r.to_bits());
    v.push(r.rub_fraction.to_bits());
    v.push(r.lle.map_or(1, f64::to_bits));
    v.push(format!("{:?}", r.status).len() as u64);
    v.push(
        r.regime
            .best_period
            .map_or(2, |(p, x)| p as u64 ^ x.to_bits()),
    );
    if let Some(c) = r.convergence {
        v.push(c.periods as u64);
        v.push(c.residual.map_or(3, f64::to_bits));
        v.push(u64::from(c.converged));
    }
    v
}

/// A mixed batch: plain points and converging ones with small blocks and caps (some converge,
/// some reach the cap, some diverge in the phase or in the kept window, some keep no rows),
/// with and without the Lyapunov exponent.
fn mixed_batch(len: usize) -> Vec<PointParams> {
    let mut out = Vec::with_capacity(len);
    let mut z: u64 = 0x1234_5678;
    let mut next = || {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut x = z;
        x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((x ^ (x >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..len {
        let mut p = PointParams::paper(0.3 + 1.2 * next(), 0.3 + 4.0 * next());
        p.model.initial = InitialState {
            x: next() - 0.5,
            xdot: 0.0,
            y: next() - 0.5,
            ydot: 0.0,
        };
        p.numerics = Numerics {
            steps_per_period: 60,
            discard: 3,
            keep: [6, 6, 0, 9][i % 4],
            divergence_radius: [1e3, 1e3, 1.7, 2.5][(i / 4) % 4],
            ..Numerics::PAPER
        };
        if i % 5 != 0 {
            p.numerics.converge = Some(ConvergeOptions {
                block: [3, 4, 5][i % 3],
                tolerance: [1e-2, 1e-4, 1e-9][(i / 3) % 3],
                cap: [12, 20, 31][(i / 2) % 3],
            });
        }
        if i % 3 == 1 {
            p.lyapunov = Some(LyapunovOptions {
                d0: 1e-8,
                renormalise_every: [1, 2][i % 2],
            });
        }
        out.push(p);
    }
    out
}

/// The scalar path against every SIMD engine this CPU offers, in batches of every size and
/// position and on pools of 1, 2 and 3 threads: bitwise the same results, the convergence
/// outcome included.
#[test]
fn converging_points_are_bitwise_on_every_engine_batch_and_thread_count() {
    let points = mixed_batch(96);
    let want: Vec<Vec<u64>> = points.iter().map(|p| bits(&compute_point(p))).collect();
    let outcomes: Vec<_> = points
        .iter()
        .filter_map(|p| compute_point(p).convergence)
        .collect();
    // The batch covers the cases it claims to.
    assert!(outcomes.iter().any(|o| o.converged));
    assert!(outcomes
        .iter()
        .any(|o| !o.converged && o.residual.is_some()));
    assert!(outcomes.iter().any(|o| o.residual.is_none()));
    for engine in available_engines() {
        let got = compute_batch_with(engine, &points);
        for (i, r) in got.iter().enumerate() {
            assert_eq!(bits(r), want[i], "{} point {i}", engine.name());
        }
        // Sub-batches: every point at another position, in batches of other sizes.
        for size in [1, 7, 33] {
            for (c, chunk) in points.chunks(size).enumerate().rev() {
                let got = compute_batch_with(engine, chunk);
                for (j, r) in got.iter().enumerate() {
                    assert_eq!(bits(r), want[c * size + j], "{} size {size}", engine.name());
                }
            }
        }
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let got = pool.install(|| compute_points_parallel_with(engine, &points));
            for (i, r) in got.iter().enumerate() {
                assert_eq!(bits(r), want[i], "{} {threads} threads", engine.name());
            }
        }
    }
    let _ = Engine::Auto;
}

/// A continuation point converges from the state it is handed, as a point from rest does.
#[test]
fn a_continuation_point_converges_from_its_state() {
    let mut p = point(2.0, 0.3, 0.3);
    p.numerics.converge = Some(ConvergeOptions {
        block: 32,
        tolerance: 1e-4,
        cap: 800,
    });
    let (first, end) = compute_point_from(&p, None).unwrap();
    assert_eq!(bits(&first), bits(&compute_point(&p)));
    let (next, _) = compute_point_from(&p, end.as_ref()).unwrap();
    let o = next.convergence.unwrap();
    // Started on the converged orbit: two blocks suffice.
    assert!(o.converged && o.periods == 64, "{o:?}");
}
