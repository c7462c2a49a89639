//! The SIMD engines against the scalar reference path: bitwise equal results on seeded random
//! parameter sets across regimes (no contact, intermittent contact, permanent rub, divergence at
//! arbitrary steps, Lyapunov), mixed numerics in one batch, lane refill and narrowing, and
//! a few full paper-numerics points; on every engine this CPU offers, each tested explicitly.

use rotorsweep_kernel::{
    available_engines, compute_batch, compute_batch_with, compute_point, compute_points_parallel,
    compute_points_parallel_with, DampingScale, Engine, InitialState, LyapunovOptions, Numerics,
    Operator, PointParams, PointResult, RegimeKind, Status,
};

/// splitmix64: a tiny seeded generator, so the parameter sets are the same on every run.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn chance(&mut self, p: f64) -> bool {
        self.range(0.0, 1.0) < p
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[(self.next_u64() % items.len() as u64) as usize]
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn opt_bits(v: Option<f64>) -> Option<u64> {
    v.map(f64::to_bits)
}

/// Panics unless `a` and `b` are the same bit for bit (floats compared by their bits, so
/// signed zeros and NaN payloads count).
fn assert_bitwise(a: &PointResult, b: &PointResult, what: &str) {
    assert_eq!(a.status, b.status, "{what}: status");
    for (name, x, y) in [
        ("X", &a.poincare.x, &b.poincare.x),
        ("X'", &a.poincare.xdot, &b.poincare.xdot),
        ("Y", &a.poincare.y, &b.poincare.y),
        ("Y'", &a.poincare.ydot, &b.poincare.ydot),
    ] {
        assert_eq!(bits(x), bits(y), "{what}: Poincare {name}");
    }
    assert_eq!(opt_bits(a.lle), opt_bits(b.lle), "{what}: lle");
    assert_eq!(a.max_r.to_bits(), b.max_r.to_bits(), "{what}: max_r");
    assert_eq!(
        a.rub_fraction.to_bits(),
        b.rub_fraction.to_bits(),
        "{what}: rub_fraction"
    );
    assert_eq!(a.regime.kind, b.regime.kind, "{what}: regime");
    assert_eq!(
        a.regime.best_period.map(|(p, r)| (p, r.to_bits())),
        b.regime.best_period.map(|(p, r)| (p, r.to_bits())),
        "{what}: best_period"
    );
    assert_eq!(
        opt_bits(a.regime.stretching),
        opt_bits(b.regime.stretching),
        "{what}: stretching"
    );
    assert_eq!(
        opt_bits(a.regime.lle),
        opt_bits(b.regime.lle),
        "{what}: regime lle"
    );
}

/// Short numerics (debug builds stay quick): N = 100, discard 5, keep 10.
fn short_numerics() -> Numerics {
    Numerics {
        steps_per_period: 100,
        discard: 5,
        keep: 10,
        ..Numerics::PAPER
    }
}

/// A random model around the paper's: alpha 0.3..1.6, s 0.2..4.5, and now and then other beta,
/// zeta, kappa, G, f and the dimensional damping scale.
fn random_point(rng: &mut Rng, numerics: Numerics) -> PointParams {
    let mut p = PointParams::paper(rng.range(0.3, 1.6), rng.range(0.2, 4.5));
    p.numerics = numerics;
    let m = &mut p.model;
    if rng.chance(0.08) {
        // No unbalance and no friction: X is forced by nothing and stays exactly zero, so every
        // step adds and multiplies signed zeros (beta cos T is -0.0 on half of the period).
        m.beta = 0.0;
        m.f = 0.0;
        return p;
    }
    if rng.chance(0.2) {
        // Low speed, small unbalance and sag: these orbits stay clear of the stator.
        m.s = rng.range(0.2, 0.7);
        m.beta = rng.range(0.1, 0.4);
        m.big_g = rng.range(0.0, 0.5);
        m.f = rng.pick(&[0.0, 0.05]);
        return p;
    }
    if rng.chance(0.4) {
        m.beta = rng.range(0.2, 1.5);
    }
    if rng.chance(0.3) {
        m.zeta = rng.range(0.02, 0.2);
    }
    if rng.chance(0.3) {
        m.kappa = rng.range(3.0, 25.0);
    }
    if rng.chance(0.3) {
        m.big_g = rng.range(0.0, 4.0);
    }
    m.f = rng.pick(&[0.0, 0.05, 0.1, 0.3]);
    if rng.chance(0.2) {
        m.damping = DampingScale::Dimensional { omega_n: 136.6 };
    }
    p
}

/// A batch of short-numerics points with mixed numerics: some groups with a small divergence
/// radius (R = 1.6, 2.5, 4) so that lanes diverge at all sorts of steps, inside and before the kept
/// window, and some with other N, discard, keep, operator order.
fn random_batch(seed: u64, len: usize, lyapunov: bool) -> Vec<PointParams> {
    let mut rng = Rng(seed);
    let variants = [
        short_numerics(),
        Numerics {
            divergence_radius: 1.6,
            ..short_numerics()
        },
        Numerics {
            divergence_radius: 2.5,
            ..short_numerics()
        },
        Numerics {
            divergence_radius: 4.0,
            steps_per_period: 64,
            ..short_numerics()
        },
        Numerics {
            operator: Operator::CfeEuler { order: 4 },
            discard: 0,
            keep: 6,
            ..short_numerics()
        },
    ];
    (0..len)
        .map(|_| {
            let numerics = rng.pick(&variants);
            let mut p = random_point(&mut rng, numerics);
            if lyapunov && rng.chance(0.8) {
                p.lyapunov = Some(LyapunovOptions {
                    d0: rng.pick(&[1e-8, 1e-6]),
                    renormalise_every: rng.pick(&[1, 1, 2, 3]),
                });
            }
            p
        })
        .collect()
}

/// Runs `points` on `engine` and checks every result against `compute_point`.
fn check_engine(engine: Engine, points: &[PointParams]) -> Vec<PointResult> {
    let got = compute_batch_with(engine, points);
    assert_eq!(got.len(), points.len());
    for (i, (p, r)) in points.iter().zip(&got).enumerate() {
        let want = compute_point(p);
        assert_bitwise(r, &want, &format!("{} point {i} {:?}", engine.name(), p));
    }
    got
}

/// What a random batch exercised, so that a test can insist on the cases it claims to cover.
#[derive(Debug, Default)]
struct Coverage {
    diverged_before_kept: usize,
    diverged_in_kept: usize,
    never_in_contact: usize,
    /// In contact for part of the kept window only (contact starts and ends).
    intermittent: usize,
    always_in_contact: usize,
    distinct_rub_fractions: usize,
    with_lle: usize,
}

fn coverage(points: &[PointParams], results: &[PointResult]) -> Coverage {
    let mut c = Coverage::default();
    let mut fractions = Vec::new();
    for (p, r) in points.iter().zip(results) {
        match r.status {
            Status::Diverged { period } if period < p.numerics.discard => {
                c.diverged_before_kept += 1
            }
            Status::Diverged { .. } => c.diverged_in_kept += 1,
            Status::Ok => {}
        }
        if r.status == Status::Ok {
            if r.rub_fraction == 0.0 {
                c.never_in_contact += 1;
            } else if r.rub_fraction == 1.0 {
                c.always_in_contact += 1;
            } else {
                c.intermittent += 1;
                fractions.push(r.rub_fraction.to_bits());
            }
        }
        c.with_lle += usize::from(r.lle.is_some());
    }
    fractions.sort_unstable();
    fractions.dedup();
    c.distinct_rub_fractions = fractions.len();
    c
}

fn random_batch_on(engine: Engine) {
    // 150 points over five numerics groups: 30 a group on average, more than the 16 lanes of the
    // widest engine, so lanes are refilled, then narrowed for the tail. Three seeds.
    for seed in [0x5eed_0001, 0x5eed_0011, 0x5eed_0021] {
        let points = random_batch(seed, 150, false);
        let results = check_engine(engine, &points);
        let c = coverage(&points, &results);
        eprintln!("{} seed {seed:x}: {c:?}", engine.name());
        assert!(c.diverged_before_kept >= 3, "{c:?}");
        assert!(c.diverged_in_kept >= 3, "{c:?}");
        assert!(c.never_in_contact >= 3, "{c:?}");
        assert!(c.intermittent >= 10, "{c:?}");
        assert!(c.distinct_rub_fractions >= 10, "{c:?}");
    }
}

fn lyapunov_batch_on(engine: Engine) {
    for seed in [0x5eed_0002, 0x5eed_0012] {
        let points = random_batch(seed, 80, true);
        let results = check_engine(engine, &points);
        let c = coverage(&points, &results);
        eprintln!("{} seed {seed:x}: {c:?}", engine.name());
        assert!(c.with_lle >= 10, "{c:?}");
        assert!(c.diverged_in_kept + c.diverged_before_kept >= 3, "{c:?}");
    }
}

/// An engine the CPU lacks cannot be tested here: the test then passes having checked nothing,
/// and says so loudly ([`say_skipped`]); on this project's machines (AVX-512 and AVX2) none is
/// skipped, and CI prints which engines ran ([`engines_tested_on_this_cpu`]).
fn run_if_supported(engine: Engine, test: fn(Engine)) {
    if engine.is_supported() {
        test(engine);
    } else {
        say_skipped(engine);
    }
}

/// A line on the process's stderr, past the test harness's capture (which takes only what
/// `eprintln!` writes, and shows it only for a failing test): a skipped engine test passes, so
/// a captured line would never be seen.
fn say_uncaptured(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

fn say_skipped(engine: Engine) {
    say_uncaptured(&format!(
        "SKIPPED (NOT TESTED): the {} engine; this CPU lacks it, so its test passed without \
         checking anything",
        engine.name()
    ));
}

/// Runs a small bitwise check on every engine this CPU has and prints one line naming the
/// engines really tested and those skipped (.ci/run shows it): a CPU without AVX-512 must not
/// pass for one that tested it.
#[test]
fn engines_tested_on_this_cpu() {
    let points = random_batch(0x5eed_0010, 24, true);
    let mut tested = Vec::new();
    let mut skipped = Vec::new();
    for engine in [
        Engine::Scalar,
        Engine::Portable,
        Engine::Avx2,
        Engine::Avx512,
    ] {
        if engine.is_supported() {
            check_engine(engine, &points);
            tested.push(engine.name());
        } else {
            say_skipped(engine);
            skipped.push(engine.name());
        }
    }
    let skipped = if skipped.is_empty() {
        "none".to_owned()
    } else {
        skipped.join(" ")
    };
    say_uncaptured(&format!(
        "simd engines tested on this CPU: {}; skipped: {skipped}",
        tested.join(" ")
    ));
}

#[test]
fn available_engines_match_cpu_features() {
    let engines = available_engines();
    assert_eq!(&engines[..2], &[Engine::Scalar, Engine::Portable]);
    #[cfg(target_arch = "x86_64")]
    {
        assert_eq!(
            engines.contains(&Engine::Avx2),
            std::arch::is_x86_feature_detected!("avx2")
        );
        assert_eq!(
            engines.contains(&Engine::Avx512),
            std::arch::is_x86_feature_detected!("avx512f")
        );
    }
    let best = *engines.last().expect("at least two engines");
    if best != Engine::Scalar {
        assert_eq!(Engine::Auto.resolve(), best);
    }
}

#[test]
fn portable_random_batch_bitwise() {
    random_batch_on(Engine::Portable);
}

#[test]
fn avx2_random_batch_bitwise() {
    run_if_supported(Engine::Avx2, random_batch_on);
}

#[test]
fn avx512_random_batch_bitwise() {
    run_if_supported(Engine::Avx512, random_batch_on);
}

#[test]
fn portable_lyapunov_bitwise() {
    lyapunov_batch_on(Engine::Portable);
}

#[test]
fn avx2_lyapunov_bitwise() {
    run_if_supported(Engine::Avx2, lyapunov_batch_on);
}

#[test]
fn avx512_lyapunov_bitwise() {
    run_if_supported(Engine::Avx512, lyapunov_batch_on);
}

#[test]
fn auto_and_scalar_engines_bitwise() {
    let points = random_batch(0x5eed_0003, 40, true);
    check_engine(Engine::Auto, &points);
    check_engine(Engine::Scalar, &points);
    let batch = compute_batch(&points);
    for (i, (a, b)) in batch
        .iter()
        .zip(compute_batch_with(Engine::Auto, &points).iter())
        .enumerate()
    {
        assert_bitwise(a, b, &format!("compute_batch point {i}"));
    }
}

/// A point's result does not depend on the batch it sits in, where, or with how many others:
/// empty, single-point, one-over-full and reversed batches.
#[test]
fn results_independent_of_batch_position_and_size() {
    let points = random_batch(0x5eed_0004, 33, true);
    for engine in available_engines().into_iter().chain([Engine::Auto]) {
        assert!(compute_batch_with(engine, &[]).is_empty());
        let full = check_engine(engine, &points);
        let single = compute_batch_with(engine, &points[7..8]);
        assert_bitwise(&single[0], &full[7], "single-point batch");
        let reversed: Vec<PointParams> = points.iter().rev().copied().collect();
        for (i, r) in compute_batch_with(engine, &reversed)
            .iter()
            .rev()
            .enumerate()
        {
            assert_bitwise(
                r,
                &full[i],
                &format!("{} reversed point {i}", engine.name()),
            );
        }
        for (i, r) in compute_batch_with(engine, &points[4..7]).iter().enumerate() {
            assert_bitwise(
                r,
                &full[4 + i],
                &format!("{} 3-point batch {i}", engine.name()),
            );
        }
        let seventeen = &points[..17];
        for (i, r) in compute_batch_with(engine, seventeen).iter().enumerate() {
            assert_bitwise(
                r,
                &full[i],
                &format!("{} 17-point batch {i}", engine.name()),
            );
        }
    }
}

/// Points the SIMD path does not take (GL operators, order 0) are computed by the scalar path
/// inside a mixed batch, in their place; empty kept windows work on every engine.
#[test]
fn gl_and_degenerate_points_take_scalar_path_in_place() {
    let mut rng = Rng(0x5eed_0005);
    let mut points = random_batch(0x5eed_0006, 12, false);
    for (i, memory) in [(2, Some(40)), (5, None)] {
        points[i] = random_point(
            &mut rng,
            Numerics {
                operator: Operator::Gl { memory },
                ..short_numerics()
            },
        );
    }
    points[9].numerics.operator = Operator::CfeEuler { order: 0 };
    // Empty windows run on the SIMD path too: nothing kept, or nothing at all.
    points[10].numerics.keep = 0;
    points[10].lyapunov = Some(LyapunovOptions::default());
    points[11].numerics.discard = 0;
    points[11].numerics.keep = 0;
    for engine in available_engines() {
        check_engine(engine, &points);
    }
}

#[test]
fn parallel_matches_batch_in_input_order() {
    let points = random_batch(0x5eed_0007, 70, true);
    let serial = compute_batch(&points);
    let parallel = compute_points_parallel(&points);
    assert_eq!(parallel.len(), points.len());
    for (i, (a, b)) in serial.iter().zip(&parallel).enumerate() {
        assert_bitwise(b, a, &format!("parallel point {i}"));
    }
    let scalar = compute_points_parallel_with(Engine::Scalar, &points);
    for (i, (a, b)) in serial.iter().zip(&scalar).enumerate() {
        assert_bitwise(b, a, &format!("parallel scalar point {i}"));
    }
}

/// Full paper numerics (N = 500, discard 50, keep 100) on a few points of fig. 1 (alpha 0.5):
/// period-1 without contact, chaos with rub (with the LLE), and f = 0.3 backward whirl that
/// diverges; on every engine.
#[test]
fn paper_numerics_points_bitwise() {
    let mut points = Vec::new();
    for (s, f, lyapunov) in [
        (0.5, 0.0, false),
        (1.68, 0.05, true),
        (3.05, 0.05, false),
        (4.0, 0.3, false),
    ] {
        let mut p = PointParams::paper(0.5, s);
        p.model.f = f;
        if lyapunov {
            p.lyapunov = Some(LyapunovOptions::default());
        }
        points.push(p);
    }
    let reference: Vec<PointResult> = points.iter().map(compute_point).collect();
    assert_eq!(reference[0].regime.kind, RegimeKind::Periodic(1));
    assert!(reference[1].lle.is_some());
    assert!(reference[1].rub_fraction > 0.0);
    for engine in available_engines() {
        for (i, r) in compute_batch_with(engine, &points).iter().enumerate() {
            assert_bitwise(
                r,
                &reference[i],
                &format!("{} paper point {i}", engine.name()),
            );
        }
    }
}

/// Initial conditions other than rest (inside the clearance, in contact from the first step,
/// moving, with Lyapunov on some): every engine loads them into its lanes exactly as the scalar
/// path starts its rotor, and rest written out explicitly is the default point bit for bit.
#[test]
fn initial_conditions_bitwise_on_every_engine() {
    let mut rng = Rng(0x5eed_1c00);
    let mut points = random_batch(0x5eed_1c01, 70, true);
    for (i, p) in points.iter_mut().enumerate() {
        if i % 5 == 4 {
            continue; // rest, mixed into the same batch
        }
        let r = rng.range(0.0, 1.6);
        let phi = rng.range(0.0, std::f64::consts::TAU);
        p.model.initial = InitialState {
            x: r * phi.cos(),
            xdot: rng.range(-1.0, 1.0),
            y: r * phi.sin(),
            ydot: rng.range(-1.0, 1.0),
        };
    }
    for engine in available_engines() {
        check_engine(engine, &points);
    }
    let rest = PointParams::paper(0.5, 2.1);
    let mut explicit = rest;
    explicit.model.initial = InitialState {
        x: 0.0,
        xdot: 0.0,
        y: 0.0,
        ydot: 0.0,
    };
    let mut short = [rest, explicit];
    for p in short.iter_mut() {
        p.numerics = short_numerics();
    }
    assert_bitwise(
        &compute_point(&short[0]),
        &compute_point(&short[1]),
        "explicit rest",
    );
    // A start away from rest must change the trajectory (the initial state is really used).
    let mut moved = short[0];
    moved.model.initial.x = 0.5;
    assert_ne!(
        bits(&compute_point(&moved).poincare.x),
        bits(&compute_point(&short[0]).poincare.x)
    );
}
