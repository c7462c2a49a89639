//! The chunk record against real kernel results: bitwise round trips, the canonical form, and
//! hostile bytes (every truncation, every flipped bit of a small record) refused or read without
//! a panic.

use rotorsweep_kernel::{compute_point, PointParams, PointResult, Status};
use rotorsweep_record::chunk::{decode, encode, ChunkView, HEADER_BYTES, POINT_COLUMN_BYTES};
use rotorsweep_record::{results_bitwise_eq, ChunkPoint, ChunkWriter, Outcome};

fn small(alpha: f64, s: f64) -> PointParams {
    let mut p = PointParams::paper(alpha, s);
    p.numerics.discard = 5;
    p.numerics.keep = 12;
    p.numerics.steps_per_period = 100;
    p
}

/// Ok points with and without an LLE, a diverged one, a failed one, a chain end state.
fn mixed() -> Vec<ChunkPoint> {
    let plain = compute_point(&small(0.5, 1.3));
    let mut with_lle = small(0.7, 2.1);
    with_lle.lyapunov = Some(Default::default());
    let with_lle = compute_point(&with_lle);
    let mut diverging = small(0.5, 1.3);
    diverging.numerics.divergence_radius = plain.max_r * 0.5;
    let diverged = compute_point(&diverging);
    assert!(matches!(diverged.status, Status::Diverged { .. }));
    assert!(with_lle.lle.is_some());
    let computed = |index, result: &PointResult, ns, end: Option<Vec<u8>>| ChunkPoint {
        index,
        outcome: Outcome::Computed {
            result: result.clone(),
            compute_ns: ns,
            end_state: end,
        },
    };
    vec![
        computed(7, &plain, 123_456, None),
        ChunkPoint {
            index: 3,
            outcome: Outcome::Error("kernel panicked: ünïcode ✓".into()),
        },
        computed(9, &with_lle, 1, Some(vec![1, 2, 3, 255])),
        computed(10, &diverged, u64::MAX, None),
        computed(1 << 40, &plain, 0, Some(Vec::new())),
    ]
}

fn same(a: &[ChunkPoint], b: &[ChunkPoint]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.index == y.index
                && match (&x.outcome, &y.outcome) {
                    (
                        Outcome::Computed {
                            result: r,
                            compute_ns: t,
                            end_state: e,
                        },
                        Outcome::Computed {
                            result: s,
                            compute_ns: u,
                            end_state: f,
                        },
                    ) => results_bitwise_eq(r, s) && t == u && e == f,
                    (Outcome::Error(m), Outcome::Error(n)) => m == n,
                    _ => false,
                }
        })
}

#[test]
fn a_record_round_trips_bitwise_and_is_canonical() {
    let points = mixed();
    let bytes = encode(&points);
    let back = decode(&bytes, points.len()).unwrap();
    assert!(same(&points, &back), "{points:?}\n{back:?}");
    assert_eq!(
        encode(&back),
        bytes,
        "read back and written again: the same bytes"
    );
    // One point at a time gives the same as all at once.
    let view = ChunkView::parse(&bytes, 5).unwrap();
    for (k, p) in points.iter().enumerate() {
        assert_eq!(view.index(k), p.index);
        assert!(same(std::slice::from_ref(p), &[view.point(k).unwrap()]));
    }
    let rows: usize = points
        .iter()
        .map(|p| match &p.outcome {
            Outcome::Computed {
                result, end_state, ..
            } => 32 * result.poincare.len() + end_state.as_ref().map_or(0, Vec::len),
            Outcome::Error(m) => m.len(),
        })
        .sum();
    assert_eq!(bytes.len(), HEADER_BYTES + 5 * POINT_COLUMN_BYTES + rows);
}

#[test]
fn odd_floats_round_trip_bitwise() {
    let mut r = compute_point(&small(0.5, 1.3));
    r.poincare.x[0] = -0.0;
    r.poincare.y[1] = f64::MIN_POSITIVE / 3.0;
    r.poincare.ydot[2] = f64::NAN;
    r.max_r = f64::INFINITY;
    r.rub_fraction = -0.0;
    r.lle = Some(-0.0);
    r.regime.stretching = Some(f64::from_bits(1));
    let mut w = ChunkWriter::new();
    w.push_computed(0, &r, 5, None);
    let back = decode(&w.finish(), 1).unwrap();
    match &back[0].outcome {
        Outcome::Computed { result, .. } => assert!(results_bitwise_eq(&r, result)),
        o => panic!("{o:?}"),
    }
}

#[test]
fn the_empty_record_is_twelve_bytes() {
    let bytes = ChunkWriter::new().finish();
    assert_eq!(bytes.len(), HEADER_BYTES);
    assert!(decode(&bytes, 0).unwrap().is_empty());
}

#[test]
fn more_points_than_expected_are_refused_before_reading() {
    let bytes = encode(&mixed());
    let e = decode(&bytes, 4).unwrap_err();
    assert!(e.message.contains("5 points"), "{e}");
    // A count that the bytes cannot hold is refused by length, not allocated.
    let mut huge = bytes.clone();
    huge[4..8].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(decode(&huge, usize::MAX).is_err());
}

#[test]
fn every_truncation_and_extension_is_refused() {
    let bytes = encode(&mixed());
    for len in 0..bytes.len() {
        assert!(
            decode(&bytes[..len], 5).is_err(),
            "{len} of {} bytes",
            bytes.len()
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(decode(&longer, 5).is_err());
}

#[test]
fn a_flipped_bit_is_refused_or_read_as_another_canonical_record() {
    // Every bit of the header and columns (the data's bits are free floats and bytes).
    let points = mixed();
    let bytes = encode(&points);
    let columns = HEADER_BYTES + points.len() * POINT_COLUMN_BYTES;
    let mut refused = 0;
    for byte in 0..columns {
        for bit in 0..8 {
            let mut b = bytes.clone();
            b[byte] ^= 1 << bit;
            match decode(&b, 5) {
                Err(_) => refused += 1,
                Ok(back) => assert_eq!(encode(&back), b, "byte {byte} bit {bit}"),
            }
        }
    }
    assert!(refused > 0);
}

#[test]
fn non_canonical_forms_are_refused() {
    let points = mixed();
    let bytes = encode(&points);
    let cols = HEADER_BYTES;
    let n = points.len();
    let set = |at: usize, v: u8| {
        let mut b = bytes.clone();
        b[at] = v;
        b
    };
    // Point 0 (ok, no LLE): an LLE slot that is not zero.
    let lle_col = cols + (27 + 8 * 3) * n;
    assert!(decode(&set(lle_col, 1), n).is_err());
    // Point 1 (an error): a regime code.
    assert!(decode(&set(cols + 10 * n + 1, 0), n).is_err());
    // Point 0: an outcome code of no kind, and a regime code of none.
    assert!(decode(&set(cols + 8 * n, 3), n).is_err());
    assert!(decode(&set(cols + 10 * n, 9), n).is_err());
    // The flags word.
    assert!(decode(&set(8, 1), n).is_err());
    // An error message that is not UTF-8.
    let mut b = bytes.clone();
    let at = b.len() - 1;
    b[at] = 0xff;
    assert!(decode(&b, n).is_err());
}

/// Points of the convergence mode (converged, capped, diverged in the phase) beside plain and
/// failed points round-trip bitwise through flag 1's columns; a record of plain points keeps
/// flag 0 and its old size; a convergence column that breaks the canonical form is refused.
#[test]
fn convergence_columns_round_trip_and_stay_canonical() {
    let conv = |block, tolerance, cap, radius| {
        let mut p = small(0.5, 1.9);
        p.numerics.converge = Some(rotorsweep_kernel::ConvergeOptions {
            block,
            tolerance,
            cap,
        });
        p.numerics.divergence_radius = radius;
        compute_point(&p)
    };
    let converged = conv(4, 0.5, 40, 1e3);
    let capped = conv(16, 1e-12, 32, 1e3);
    let diverged = conv(16, 1e-12, 32, 0.2);
    assert!(converged.convergence.unwrap().converged);
    assert!(!capped.convergence.unwrap().converged);
    assert_eq!(diverged.convergence.unwrap().residual, None);
    let plain = compute_point(&small(0.5, 1.3));
    let point = |index, result: &PointResult| ChunkPoint {
        index,
        outcome: Outcome::Computed {
            result: result.clone(),
            compute_ns: 9,
            end_state: None,
        },
    };
    let points = vec![
        point(0, &converged),
        point(1, &plain),
        point(2, &capped),
        ChunkPoint {
            index: 3,
            outcome: Outcome::Error("boom".into()),
        },
        point(4, &diverged),
    ];
    let bytes = encode(&points);
    assert_eq!(bytes[8..12], 1u32.to_le_bytes());
    let back = decode(&bytes, 10).unwrap();
    for (a, b) in points.iter().zip(&back) {
        match (&a.outcome, &b.outcome) {
            (Outcome::Computed { result: x, .. }, Outcome::Computed { result: y, .. }) => {
                assert!(results_bitwise_eq(x, y), "point {}", a.index)
            }
            (x, y) => assert_eq!(x, y),
        }
    }
    assert_eq!(encode(&back), bytes);
    // Plain points only: flag 0, no convergence columns.
    let plain_only = encode(&points[1..2]);
    assert_eq!(plain_only[8..12], 0u32.to_le_bytes());
    let data = plain.poincare.len() * rotorsweep_record::poincare::ROW_BYTES;
    assert_eq!(plain_only.len(), HEADER_BYTES + POINT_COLUMN_BYTES + data);
    // Flag 1 without a point of the mode, an unknown bit, a residual without its bit.
    let mut flagged = plain_only.clone();
    flagged[8] = 1;
    flagged.extend_from_slice(&[0u8; 13]);
    assert!(ChunkView::parse(&flagged, 10).is_err());
    let n = points.len();
    let conv_at = bytes.len() - 13 * n;
    let mut unknown = bytes.clone();
    unknown[conv_at] |= 8;
    assert!(ChunkView::parse(&unknown, 10).is_err());
    let mut residual = bytes.clone();
    // Point 4 diverged before two blocks: no residual bit, its residual column must be 0.
    residual[conv_at + 5 * n + 8 * 4] = 1;
    assert!(ChunkView::parse(&residual, 10).is_err());
    let mut failed = bytes.clone();
    failed[conv_at + 3] = 1;
    assert!(ChunkView::parse(&failed, 10).is_err());
    // Every truncation of the convergence columns is refused.
    for cut in conv_at..bytes.len() {
        assert!(ChunkView::parse(&bytes[..cut], 10).is_err());
    }
}
