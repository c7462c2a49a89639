//! Continuation (issue 12) against independent references: continuing a point is running it
//! longer, no start state is compute_point, a chain is the loop of its points, and the state's
//! encoding round-trips and refuses garbage without panicking.

use rotorsweep_kernel::{
    compute_chain, compute_point, compute_point_from, state_bytes, trajectory, trajectory_from,
    ContinuationState, InitialState, LyapunovOptions, Operator, PointParams, PointResult,
    StateErrorKind, Status, Trajectory,
};

/// A small seeded generator (xorshift64*), so that the random cases are the same every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// A short point (N = 100) so that the debug-build tests stay fast.
fn short(alpha: f64, s: f64, operator: Operator, discard: usize, keep: usize) -> PointParams {
    let mut p = PointParams::paper(alpha, s);
    p.numerics.operator = operator;
    p.numerics.steps_per_period = 100;
    p.numerics.discard = discard;
    p.numerics.keep = keep;
    p
}

/// Out of contact: small unbalance and no gravity keep R well below 1.
fn no_contact(mut p: PointParams) -> PointParams {
    p.model.beta = 0.05;
    p.model.big_g = 0.0;
    p
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Bitwise equality of two results: every Poincare column and the LLE by their bits, the rest
/// by its debug form (shortest round-trip floats, so equal strings are equal bits but NaN's).
fn assert_same(a: &PointResult, b: &PointResult, what: &str) {
    assert_eq!(bits(&a.poincare.x), bits(&b.poincare.x), "{what}: X");
    assert_eq!(bits(&a.poincare.xdot), bits(&b.poincare.xdot), "{what}: X'");
    assert_eq!(bits(&a.poincare.y), bits(&b.poincare.y), "{what}: Y");
    assert_eq!(bits(&a.poincare.ydot), bits(&b.poincare.ydot), "{what}: Y'");
    assert_eq!(
        a.lle.map(f64::to_bits),
        b.lle.map(f64::to_bits),
        "{what}: LLE"
    );
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}");
}

fn end_state(p: &PointParams) -> ContinuationState {
    let (_, end) = compute_point_from(p, None).expect("no start state");
    end.expect("the point does not diverge")
}

#[test]
fn continuing_a_point_is_running_it_longer() {
    let non_rest = InitialState {
        x: 0.3,
        xdot: -0.2,
        y: -0.4,
        ydot: 0.1,
    };
    let cfe = Operator::CfeEuler { order: 10 };
    // Memory 300 is reached within A; 5000 is not, so the history grows across the two points.
    let gl_short = Operator::Gl { memory: Some(300) };
    let gl_long = Operator::Gl { memory: Some(5000) };
    let cases: Vec<(&str, PointParams, bool)> = vec![
        ("CFE in contact", short(0.5, 1.3, cfe, 12, 7), true),
        (
            "CFE out of contact",
            no_contact(short(0.5, 0.7, cfe, 12, 7)),
            false,
        ),
        (
            "GL L=300 in contact",
            short(0.8, 2.4, gl_short, 12, 7),
            true,
        ),
        (
            "GL L=300 out of contact",
            no_contact(short(1.2, 1.6, gl_short, 12, 7)),
            false,
        ),
        (
            "GL L=5000 in contact",
            short(0.5, 3.2, gl_long, 12, 7),
            true,
        ),
        (
            "CFE non-rest start",
            {
                let mut p = short(0.6, 2.1, cfe, 12, 7);
                p.model.initial = non_rest;
                p
            },
            true,
        ),
        (
            "GL non-rest start, out of contact",
            {
                let mut p = no_contact(short(0.5, 0.9, gl_short, 12, 7));
                p.model.initial = non_rest;
                p
            },
            false,
        ),
    ];
    for (what, a, contact) in cases {
        let (d, k, k2) = (a.numerics.discard, a.numerics.keep, 9);
        let start = end_state(&a);

        let mut b = a;
        b.numerics.discard = 0;
        b.numerics.keep = k2;
        b.lyapunov = Some(LyapunovOptions::default());
        let (continued, continued_end) =
            compute_point_from(&b, Some(&start)).expect("same numerics");

        let mut long = a;
        long.numerics.discard = d + k;
        long.numerics.keep = k2;
        long.lyapunov = Some(LyapunovOptions::default());
        let (once, once_end) = compute_point_from(&long, None).expect("no start state");

        assert_eq!(continued.status, Status::Ok, "{what}");
        assert_eq!(continued.poincare.len(), k2, "{what}");
        assert_eq!(continued.rub_fraction > 0.0, contact, "{what}: contact");
        assert!(continued.lle.is_some(), "{what}");
        assert_same(&continued, &once, what);
        assert_eq!(continued_end, once_end, "{what}: final state");
        // The state is the physical state the long run passes through at period D + K.
        assert_eq!(
            bits(&start.physical()),
            bits(&once.poincare.row(0)),
            "{what}"
        );
    }
}

#[test]
fn no_start_state_is_compute_point() {
    let mut rng = Rng(0x5eed_0012);
    for i in 0..24 {
        let operator = match rng.below(3) {
            0 => Operator::CfeEuler {
                order: 1 + rng.below(12) as usize,
            },
            1 => Operator::Gl {
                memory: Some(rng.below(800) as usize),
            },
            _ => Operator::Gl { memory: None },
        };
        let mut p = short(
            rng.uniform(0.3, 1.5),
            rng.uniform(0.3, 4.0),
            operator,
            rng.below(6) as usize,
            1 + rng.below(8) as usize,
        );
        p.numerics.steps_per_period = 50 + rng.below(100) as usize;
        p.model.f = rng.uniform(0.0, 0.15);
        if rng.below(2) == 0 {
            p.lyapunov = Some(LyapunovOptions::default());
        }
        if rng.below(3) == 0 {
            p.model.initial.x = rng.uniform(-0.5, 0.5);
            p.model.initial.ydot = rng.uniform(-0.5, 0.5);
        }
        let (r, end) = compute_point_from(&p, None).expect("no start state");
        assert_same(&r, &compute_point(&p), &format!("point {i}: {p:?}"));
        assert_eq!(end.is_none(), r.status != Status::Ok, "point {i}");
    }
}

/// A short continuation along s, as a spec would expand it.
fn chain_along_s(operator: Operator) -> Vec<PointParams> {
    (0..6)
        .map(|i| short(0.5, 1.2 + 0.15 * i as f64, operator, 4, 5))
        .collect()
}

#[test]
fn a_chain_is_the_loop_of_its_points() {
    for operator in [
        Operator::CfeEuler { order: 10 },
        Operator::Gl { memory: Some(400) },
    ] {
        let points = chain_along_s(operator);
        let seed = end_state(&short(0.5, 1.0, operator, 3, 3));
        for start in [None, Some(&seed)] {
            let chain = compute_chain(&points, start).expect("one numerics");
            assert_eq!(chain.len(), points.len());
            let mut previous = start.cloned();
            for (i, (p, (r, end))) in points.iter().zip(&chain).enumerate() {
                let (want, want_end) = compute_point_from(p, previous.as_ref()).expect("fits");
                assert_same(r, &want, &format!("{operator:?} point {i}"));
                assert_eq!(end, &want_end, "{operator:?} point {i}");
                previous = want_end;
            }
            // Continuation is not a restart: from the second point on, the chain differs from
            // computing every point from rest (else the test above could not tell them apart).
            let from_rest = compute_point(&points[1]);
            assert_ne!(bits(&chain[1].0.poincare.x), bits(&from_rest.poincare.x));
        }
    }
}

#[test]
fn after_a_diverged_point_the_chain_restarts_from_initial_conditions() {
    let cfe = Operator::CfeEuler { order: 10 };
    let mut points = chain_along_s(cfe);
    // Gravity alone carries Y below -0.5 within the first periods.
    points[2].numerics.divergence_radius = 0.5;
    points[3].model.initial = InitialState {
        x: 0.1,
        xdot: 0.0,
        y: 0.0,
        ydot: 0.2,
    };
    let chain = compute_chain(&points, None).expect("one numerics");
    assert!(matches!(chain[2].0.status, Status::Diverged { .. }));
    assert!(chain[2].1.is_none());
    // Point 3 starts from its own initial state with zero histories: compute_point.
    assert_same(
        &chain[3].0,
        &compute_point(&points[3]),
        "after the divergence",
    );
    // And the chain goes on continuing from there.
    let (want, _) = compute_point_from(&points[4], chain[3].1.as_ref()).expect("fits");
    assert_same(&chain[4].0, &want, "the point after");
    // compute_point_from says the same on its own.
    let (r, end) = compute_point_from(&points[2], chain[1].1.as_ref()).expect("fits");
    assert!(matches!(r.status, Status::Diverged { .. }));
    assert!(end.is_none());
}

#[test]
fn a_state_is_refused_by_a_point_with_other_numerics() {
    let cfe10 = Operator::CfeEuler { order: 10 };
    let gl300 = Operator::Gl { memory: Some(300) };
    let from_cfe = end_state(&short(0.5, 1.3, cfe10, 2, 2));
    let from_gl = end_state(&short(0.5, 1.3, gl300, 2, 2));
    let refusals = [
        (
            &from_cfe,
            short(0.5, 1.3, Operator::CfeEuler { order: 8 }, 2, 2),
        ),
        (&from_cfe, short(0.5, 1.3, gl300, 2, 2)),
        (&from_gl, short(0.5, 1.3, cfe10, 2, 2)),
        (
            &from_gl,
            short(0.5, 1.3, Operator::Gl { memory: Some(301) }, 2, 2),
        ),
        (
            &from_gl,
            short(0.5, 1.3, Operator::Gl { memory: None }, 2, 2),
        ),
        (&from_cfe, {
            let mut p = short(0.5, 1.3, cfe10, 2, 2);
            p.numerics.steps_per_period = 200;
            p
        }),
    ];
    for (state, p) in refusals {
        let e = compute_point_from(&p, Some(state)).expect_err("other numerics");
        assert_eq!(e.kind(), StateErrorKind::Mismatch, "{e}");
        let e = compute_chain(&[p], Some(state)).expect_err("other numerics");
        assert_eq!(e.kind(), StateErrorKind::Mismatch, "{e}");
    }
    // Another alpha, s or discard is a continuation, not a mismatch.
    let other = short(1.1, 2.0, cfe10, 0, 3);
    assert!(compute_point_from(&other, Some(&from_cfe)).is_ok());
}

/// Real states of each operator kind, including a full-memory GL one.
fn sample_states() -> Vec<ContinuationState> {
    vec![
        end_state(&short(0.5, 1.3, Operator::CfeEuler { order: 10 }, 2, 2)),
        end_state(&short(0.5, 1.3, Operator::CfeEuler { order: 1 }, 1, 1)),
        end_state(&short(0.7, 2.4, Operator::Gl { memory: Some(150) }, 2, 2)),
        end_state(&short(0.7, 2.4, Operator::Gl { memory: Some(0) }, 1, 1)),
        end_state(&short(0.7, 2.4, Operator::Gl { memory: None }, 1, 2)),
    ]
}

#[test]
fn encoding_round_trips_bitwise() {
    for s in sample_states() {
        let b = s.to_bytes();
        assert_eq!(b.len(), s.encoded_len());
        let back = ContinuationState::from_bytes(&b).expect("its own encoding");
        assert_eq!(back, s);
        assert_eq!(back.to_bytes(), b);
        // Odd floats in the physical state (offset 24..56): a NaN payload, -0.0, infinity.
        let odd = [
            f64::from_bits(0x7ff8_dead_beef_0001),
            -0.0,
            f64::from_bits(0xfff0_0000_0000_0001),
            f64::NEG_INFINITY,
        ];
        let mut b2 = b.clone();
        for (i, v) in odd.iter().enumerate() {
            b2[24 + 8 * i..32 + 8 * i].copy_from_slice(&v.to_bits().to_le_bytes());
        }
        let odd_state = ContinuationState::from_bytes(&b2).expect("any float is a state");
        assert_eq!(bits(&odd_state.physical()), bits(&odd));
        assert_eq!(odd_state.to_bytes(), b2);
        // Equality is bitwise: the same NaN equals itself, -0.0 is not +0.0.
        assert_eq!(odd_state, odd_state.clone());
        assert_ne!(odd_state, s);
    }
}

#[test]
fn state_bytes_is_the_size_of_the_state_a_point_ends_in() {
    // GL memory 150 is reached within the run (the cap is the chain's bound); full memory holds
    // every step of one point from rest.
    for s in [
        short(0.5, 1.3, Operator::CfeEuler { order: 10 }, 2, 2),
        short(0.7, 2.4, Operator::Gl { memory: Some(150) }, 2, 2),
        short(0.7, 2.4, Operator::Gl { memory: None }, 1, 2),
    ] {
        assert_eq!(
            state_bytes(&s.numerics),
            end_state(&s).encoded_len(),
            "{s:?}"
        );
    }
    let mut huge = short(
        0.5,
        1.0,
        Operator::Gl {
            memory: Some(usize::MAX),
        },
        1,
        1,
    );
    assert_eq!(state_bytes(&huge.numerics), usize::MAX);
    huge.numerics.operator = Operator::Gl { memory: None };
    huge.numerics.keep = usize::MAX;
    assert_eq!(state_bytes(&huge.numerics), usize::MAX);
}

#[test]
fn decoding_refuses_truncated_extended_and_random_bytes_without_panicking() {
    for s in sample_states() {
        let b = s.to_bytes();
        for len in 0..b.len() {
            let e = ContinuationState::from_bytes(&b[..len]).expect_err("truncated");
            assert!(
                matches!(
                    e.kind(),
                    StateErrorKind::Truncated | StateErrorKind::NotAState
                ),
                "{len}: {e}"
            );
        }
        for extra in [&[0u8][..], &[0; 8], &[1, 2, 3]] {
            let mut longer = b.clone();
            longer.extend_from_slice(extra);
            let e = ContinuationState::from_bytes(&longer).expect_err("extended");
            assert_eq!(e.kind(), StateErrorKind::Invalid, "{e}");
        }
    }

    // Huge length claims: a valid header, then a history count the bytes cannot hold. Decoding
    // must refuse them before allocating (8 * 2^40 bytes would abort the test process).
    let b = sample_states()[0].to_bytes();
    for claim in [
        1u64 << 40,
        u64::MAX,
        u64::MAX / 8,
        (usize::MAX / 8) as u64 + 1,
    ] {
        let mut bad = b[..56].to_vec();
        bad.extend_from_slice(&claim.to_le_bytes());
        bad.extend_from_slice(&[0; 64]);
        let e = ContinuationState::from_bytes(&bad).expect_err("huge claim");
        assert!(
            matches!(
                e.kind(),
                StateErrorKind::Truncated | StateErrorKind::Invalid
            ),
            "{claim}: {e}"
        );
    }

    // Wrong version, unknown operator, nonzero reserved byte, N = 0, inconsistent lengths.
    let patch = |at: usize, with: &[u8]| {
        let mut bad = b.clone();
        bad[at..at + with.len()].copy_from_slice(with);
        ContinuationState::from_bytes(&bad)
            .expect_err("patched")
            .kind()
    };
    assert_eq!(
        patch(4, &2u16.to_le_bytes()),
        StateErrorKind::UnsupportedVersion
    );
    assert_eq!(patch(6, &[9]), StateErrorKind::Invalid);
    assert_eq!(patch(7, &[1]), StateErrorKind::Invalid);
    assert_eq!(patch(16, &0u64.to_le_bytes()), StateErrorKind::Invalid);
    assert_eq!(patch(8, &9u64.to_le_bytes()), StateErrorKind::Invalid);
    assert_eq!(patch(0, b"RSCT"), StateErrorKind::NotAState);

    // Random bytes, and random bytes behind a valid prefix, of many lengths: never a panic,
    // and never a state unless it re-encodes to the same bytes.
    let mut rng = Rng(0xdead_0012);
    for i in 0..4000 {
        let len = rng.below(300) as usize;
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        if i % 2 == 1 {
            let keep = (rng.below(b.len() as u64) as usize).min(bytes.len());
            bytes[..keep].copy_from_slice(&b[..keep]);
        }
        if let Ok(s) = ContinuationState::from_bytes(&bytes) {
            assert_eq!(s.to_bytes(), bytes);
        }
    }
}

/// The rows of a trajectory at the period starts of its kept window (stride must divide N):
/// what the Poincare section samples.
fn section(tr: &Trajectory, p: &PointParams, stride: usize) -> [Vec<u64>; 4] {
    let per_period = p.numerics.steps_per_period / stride;
    let at = |v: &[f64]| bits(&v.iter().copied().step_by(per_period).collect::<Vec<_>>());
    [at(&tr.x), at(&tr.xdot), at(&tr.y), at(&tr.ydot)]
}

#[test]
fn trajectory_from_no_state_is_trajectory() {
    for operator in [
        Operator::CfeEuler { order: 10 },
        Operator::Gl { memory: Some(300) },
    ] {
        let p = short(0.5, 1.68, operator, 3, 4);
        for stride in [1, 7, 100] {
            let (tr, r) = trajectory(&p, stride);
            let (tr_from, r_from) = trajectory_from(&p, stride, None).expect("no state");
            assert_eq!(
                bits(&tr.t),
                bits(&tr_from.t),
                "{operator:?} stride {stride}"
            );
            assert_eq!(
                bits(&tr.x),
                bits(&tr_from.x),
                "{operator:?} stride {stride}"
            );
            assert_eq!(bits(&tr.xdot), bits(&tr_from.xdot));
            assert_eq!(bits(&tr.y), bits(&tr_from.y));
            assert_eq!(bits(&tr.ydot), bits(&tr_from.ydot));
            assert_same(&r, &r_from, &format!("{operator:?} stride {stride}"));
        }
    }
}

#[test]
fn a_chain_points_trajectory_from_its_predecessors_state_samples_its_poincare_rows() {
    for operator in [
        Operator::CfeEuler { order: 10 },
        Operator::Gl { memory: Some(400) },
    ] {
        let points = chain_along_s(operator);
        let chain = compute_chain(&points, None).expect("one numerics");
        for i in 1..points.len() {
            let p = &points[i];
            let start = chain[i - 1].1.as_ref();
            assert!(start.is_some(), "{operator:?}: point {} diverged", i - 1);
            for stride in [1, 4, 25] {
                let (tr, r) = trajectory_from(p, stride, start).expect("fits");
                // The section the trajectory's rows give is the chain point's Poincare set,
                // bit for bit: the same run, not another orbit.
                let want = &chain[i].0.poincare;
                let [x, xdot, y, ydot] = section(&tr, p, stride);
                let what = format!("{operator:?} point {i} stride {stride}");
                assert_eq!(x, bits(&want.x), "{what}: X");
                assert_eq!(xdot, bits(&want.xdot), "{what}: X'");
                assert_eq!(y, bits(&want.y), "{what}: Y");
                assert_eq!(ydot, bits(&want.ydot), "{what}: Y'");
                assert_same(&r, &chain[i].0, &what);
                // T restarts at 0 with the point: the kept window starts at discard periods.
                let t0 =
                    p.numerics.discard as f64 * p.numerics.steps_per_period as f64 * p.numerics.h();
                assert_eq!(tr.t[0].to_bits(), t0.to_bits(), "{what}: T");
            }
            // From rest the trajectory is another orbit (else the comparison above could not
            // tell a continued point from a restarted one).
            let (rest, _) = trajectory(p, 1);
            assert_ne!(section(&rest, p, 1)[0], bits(&chain[i].0.poincare.x));
        }
    }
}

#[test]
fn trajectory_from_refuses_a_state_of_other_numerics() {
    let cfe10 = Operator::CfeEuler { order: 10 };
    let from_cfe = end_state(&short(0.5, 1.3, cfe10, 2, 2));
    let from_gl = end_state(&short(0.5, 1.3, Operator::Gl { memory: Some(300) }, 2, 2));
    let mut other_n = short(0.5, 1.3, cfe10, 2, 2);
    other_n.numerics.steps_per_period = 200;
    let refusals = [
        (
            &from_cfe,
            short(0.5, 1.3, Operator::CfeEuler { order: 8 }, 2, 2),
        ),
        (&from_gl, short(0.5, 1.3, cfe10, 2, 2)),
        (&from_cfe, other_n),
    ];
    for (state, p) in refusals {
        let want = compute_point_from(&p, Some(state)).expect_err("other numerics");
        let e = trajectory_from(&p, 1, Some(state)).expect_err("other numerics");
        assert_eq!(e, want, "the same refusal as compute_point_from");
        assert_eq!(e.kind(), StateErrorKind::Mismatch, "{e}");
    }
}
