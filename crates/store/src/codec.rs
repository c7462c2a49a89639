//! The stored form of a kernel [`PointResult`]: scalar columns plus the Poincare arrays as one
//! little-endian f64 BLOB (x, xdot, y, ydot one after the other).
//!
//! Every value comes back bitwise as it went in. The BLOB holds the raw bits. The float
//! columns are declared without a type (no affinity): a column of REAL affinity would store an
//! integral double as an integer and give -0.0 back as 0.0. SQLite cannot hold a NaN as a
//! value (binding one gives NULL), so [`StoredF64`] writes a NaN as the 8-byte BLOB of its bits
//! and reads it back; every other double is an ordinary SQL REAL that queries can compare.

use rotorsweep_kernel::{Poincare, PointResult, Regime, RegimeKind, Status};
use sqlx::error::BoxDynError;
use sqlx::sqlite::{SqliteArgumentValue, SqliteTypeInfo, SqliteValueRef};
use sqlx::{Decode, Encode, Sqlite, Type, TypeInfo, ValueRef};

/// An f64 as a column value that round-trips bitwise: a REAL, or for a NaN the 8-byte
/// little-endian BLOB of its bits.
#[derive(Clone, Copy, Debug)]
pub struct StoredF64(pub f64);

impl Type<Sqlite> for StoredF64 {
    fn type_info() -> SqliteTypeInfo {
        <f64 as Type<Sqlite>>::type_info()
    }

    fn compatible(ty: &SqliteTypeInfo) -> bool {
        matches!(ty.name(), "REAL" | "BLOB" | "INTEGER")
    }
}

impl<'q> Encode<'q, Sqlite> for StoredF64 {
    fn encode_by_ref(
        &self,
        args: &mut Vec<SqliteArgumentValue<'q>>,
    ) -> Result<sqlx::encode::IsNull, BoxDynError> {
        if self.0.is_nan() {
            args.push(SqliteArgumentValue::Blob(
                self.0.to_le_bytes().to_vec().into(),
            ));
        } else {
            args.push(SqliteArgumentValue::Double(self.0));
        }
        Ok(sqlx::encode::IsNull::No)
    }
}

impl<'r> Decode<'r, Sqlite> for StoredF64 {
    fn decode(value: SqliteValueRef<'r>) -> Result<StoredF64, BoxDynError> {
        if value.type_info().name() == "BLOB" {
            let bytes = <&[u8] as Decode<Sqlite>>::decode(value)?;
            let bits: [u8; 8] = bytes
                .try_into()
                .map_err(|_| format!("float BLOB of {} bytes", bytes.len()))?;
            Ok(StoredF64(f64::from_le_bytes(bits)))
        } else {
            Ok(StoredF64(<f64 as Decode<Sqlite>>::decode(value)?))
        }
    }
}

/// A stored result that cannot be decoded (a damaged or foreign row).
#[derive(Debug, thiserror::Error)]
#[error("bad stored point: {0}")]
pub struct CodecError(pub String);

/// Encodes the Poincare arrays: x, then xdot, y, ydot, each `len()` little-endian f64.
pub fn encode_poincare(p: &Poincare) -> Vec<u8> {
    let mut out = Vec::with_capacity(32 * p.len());
    for column in [&p.x, &p.xdot, &p.y, &p.ydot] {
        for v in column.iter() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// Decodes [`encode_poincare`]'s form of `rows` rows.
pub fn decode_poincare(rows: usize, bytes: &[u8]) -> Result<Poincare, CodecError> {
    if bytes.len() != rows * 32 {
        return Err(CodecError(format!(
            "poincare blob of {} bytes for {rows} rows",
            bytes.len()
        )));
    }
    let column = |c: usize| -> Vec<f64> {
        bytes[c * rows * 8..(c + 1) * rows * 8]
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8-byte chunk")))
            .collect()
    };
    Ok(Poincare {
        x: column(0),
        xdot: column(1),
        y: column(2),
        ydot: column(3),
    })
}

/// The columns of a `done` point, as bound into and read from the points table.
#[derive(Clone, Debug, PartialEq)]
pub struct ResultColumns {
    /// "ok" or "diverged".
    pub status: &'static str,
    /// The period of divergence, for "diverged".
    pub diverged_period: Option<i64>,
    /// "periodic", "quasi-periodic", "chaotic", "diverged".
    pub regime_kind: &'static str,
    /// p of "periodic".
    pub regime_period: Option<i64>,
    /// `Regime::best_period`'s p.
    pub best_period: Option<i64>,
    /// `Regime::best_period`'s residual.
    pub best_residual: Option<f64>,
    /// `Regime::stretching`.
    pub stretching: Option<f64>,
    /// `Regime::lle`.
    pub regime_lle: Option<f64>,
    /// `PointResult::lle`.
    pub lle: Option<f64>,
    /// `PointResult::max_r`.
    pub max_r: f64,
    /// `PointResult::rub_fraction`.
    pub rub_fraction: f64,
    /// Compute time in nanoseconds.
    pub compute_ns: i64,
    /// Poincare rows.
    pub poincare_rows: i64,
    /// [`encode_poincare`]'s BLOB.
    pub poincare: Vec<u8>,
}

fn to_i64(v: usize) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

fn to_usize(v: i64, what: &str) -> Result<usize, CodecError> {
    usize::try_from(v).map_err(|_| CodecError(format!("negative {what}: {v}")))
}

/// The regime kind stored as the `regime_kind` and `regime_period` columns (the inverse of
/// [`ResultColumns::from_result`]'s); the refinement rounds read it without the rest of a
/// result.
pub(crate) fn regime_kind_of(kind: &str, period: Option<i64>) -> Result<RegimeKind, CodecError> {
    Ok(match (kind, period) {
        ("periodic", Some(p)) => RegimeKind::Periodic(to_usize(p, "period")?),
        ("quasi-periodic", _) => RegimeKind::QuasiPeriodic,
        ("chaotic", _) => RegimeKind::Chaotic,
        ("diverged", _) => RegimeKind::Diverged,
        (k, p) => return Err(CodecError(format!("regime {k:?} with period {p:?}"))),
    })
}

impl ResultColumns {
    /// The columns of a result computed in `elapsed`.
    pub fn from_result(r: &PointResult, elapsed: std::time::Duration) -> ResultColumns {
        let (status, diverged_period) = match r.status {
            Status::Ok => ("ok", None),
            Status::Diverged { period } => ("diverged", Some(to_i64(period))),
        };
        let (regime_kind, regime_period) = match r.regime.kind {
            RegimeKind::Periodic(p) => ("periodic", Some(to_i64(p))),
            RegimeKind::QuasiPeriodic => ("quasi-periodic", None),
            RegimeKind::Chaotic => ("chaotic", None),
            RegimeKind::Diverged => ("diverged", None),
        };
        ResultColumns {
            status,
            diverged_period,
            regime_kind,
            regime_period,
            best_period: r.regime.best_period.map(|(p, _)| to_i64(p)),
            best_residual: r.regime.best_period.map(|(_, res)| res),
            stretching: r.regime.stretching,
            regime_lle: r.regime.lle,
            lle: r.lle,
            max_r: r.max_r,
            rub_fraction: r.rub_fraction,
            compute_ns: i64::try_from(elapsed.as_nanos()).unwrap_or(i64::MAX),
            poincare_rows: to_i64(r.poincare.len()),
            poincare: encode_poincare(&r.poincare),
        }
    }

    /// The result and its compute time.
    pub fn into_result(self) -> Result<(PointResult, std::time::Duration), CodecError> {
        let status = match (self.status, self.diverged_period) {
            ("ok", _) => Status::Ok,
            ("diverged", Some(p)) => Status::Diverged {
                period: to_usize(p, "diverged period")?,
            },
            (s, p) => return Err(CodecError(format!("status {s:?} with period {p:?}"))),
        };
        let kind = regime_kind_of(self.regime_kind, self.regime_period)?;
        let best_period = match (self.best_period, self.best_residual) {
            (Some(p), Some(r)) => Some((to_usize(p, "best period")?, r)),
            (Some(p), None) => Some((to_usize(p, "best period")?, f64::NAN)),
            (None, _) => None,
        };
        let rows = to_usize(self.poincare_rows, "poincare rows")?;
        let poincare = decode_poincare(rows, &self.poincare)?;
        let elapsed = std::time::Duration::from_nanos(self.compute_ns.max(0) as u64);
        Ok((
            PointResult {
                status,
                poincare,
                regime: Regime {
                    kind,
                    best_period,
                    stretching: self.stretching,
                    lle: self.regime_lle,
                },
                lle: self.lle,
                max_r: self.max_r,
                rub_fraction: self.rub_fraction,
            },
            elapsed,
        ))
    }

    /// Maps a status string read from the database to the static form.
    pub(crate) fn static_status(s: &str) -> &'static str {
        match s {
            "ok" => "ok",
            "diverged" => "diverged",
            _ => "?",
        }
    }

    /// Maps a regime kind string read from the database to the static form.
    pub(crate) fn static_kind(s: &str) -> &'static str {
        match s {
            "periodic" => "periodic",
            "quasi-periodic" => "quasi-periodic",
            "chaotic" => "chaotic",
            "diverged" => "diverged",
            _ => "?",
        }
    }
}

fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

fn same_opt(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => same_f64(a, b),
        (None, None) => true,
        _ => false,
    }
}

fn same_vec(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_f64(*x, *y))
}

/// True when two results are bitwise the same (every f64 compared by `to_bits`, so -0.0 differs
/// from 0.0 and a NaN equals the same NaN), unlike `PartialEq`.
pub fn results_bitwise_eq(a: &PointResult, b: &PointResult) -> bool {
    a.status == b.status
        && same_vec(&a.poincare.x, &b.poincare.x)
        && same_vec(&a.poincare.xdot, &b.poincare.xdot)
        && same_vec(&a.poincare.y, &b.poincare.y)
        && same_vec(&a.poincare.ydot, &b.poincare.ydot)
        && a.regime.kind == b.regime.kind
        && match (a.regime.best_period, b.regime.best_period) {
            (Some((p, r)), Some((q, s))) => p == q && same_f64(r, s),
            (None, None) => true,
            _ => false,
        }
        && same_opt(a.regime.stretching, b.regime.stretching)
        && same_opt(a.regime.lle, b.regime.lle)
        && same_opt(a.lle, b.lle)
        && same_f64(a.max_r, b.max_r)
        && same_f64(a.rub_fraction, b.rub_fraction)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorsweep_kernel::{compute_point, PointParams};
    use std::time::Duration;

    fn small(alpha: f64, s: f64) -> PointParams {
        let mut p = PointParams::paper(alpha, s);
        p.numerics.discard = 5;
        p.numerics.keep = 20;
        p.numerics.steps_per_period = 100;
        p
    }

    fn round_trip(r: &PointResult) {
        let elapsed = Duration::new(3, 141_592_653);
        let cols = ResultColumns::from_result(r, elapsed);
        assert_eq!(cols.poincare.len(), 32 * r.poincare.len());
        let (back, t) = cols.into_result().unwrap();
        assert!(results_bitwise_eq(r, &back), "{r:?}\n{back:?}");
        assert_eq!(t, elapsed);
        for (a, b) in [
            (&r.poincare.x, &back.poincare.x),
            (&r.poincare.xdot, &back.poincare.xdot),
            (&r.poincare.y, &back.poincare.y),
            (&r.poincare.ydot, &back.poincare.ydot),
        ] {
            let a: Vec<u64> = a.iter().map(|v| v.to_bits()).collect();
            let b: Vec<u64> = b.iter().map(|v| v.to_bits()).collect();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn real_result_round_trips_bitwise() {
        let r = compute_point(&small(0.5, 1.3));
        assert_eq!(r.poincare.len(), 20);
        round_trip(&r);
    }

    #[test]
    fn result_with_lle_round_trips_bitwise() {
        let mut p = small(0.5, 1.3);
        p.lyapunov = Some(Default::default());
        let r = compute_point(&p);
        assert!(r.lle.is_some());
        round_trip(&r);
    }

    #[test]
    fn diverged_result_round_trips_bitwise() {
        let mut p = small(0.5, 1.3);
        // Below the orbit's own radius: the run must leave the bound.
        let bounded = compute_point(&p);
        p.numerics.divergence_radius = bounded.max_r * 0.5;
        let r = compute_point(&p);
        assert!(matches!(r.status, Status::Diverged { .. }), "{r:?}");
        assert_eq!(r.regime.kind, RegimeKind::Diverged);
        round_trip(&r);
    }

    #[test]
    fn odd_values_round_trip_bitwise() {
        let mut r = compute_point(&small(0.5, 1.3));
        r.poincare.x[0] = -0.0;
        r.poincare.y[1] = f64::MIN_POSITIVE / 3.0;
        r.poincare.ydot[2] = f64::NAN;
        r.max_r = f64::INFINITY;
        r.rub_fraction = -0.0;
        r.lle = Some(f64::MAX);
        round_trip(&r);
    }

    #[test]
    fn bad_blob_is_an_error() {
        assert!(decode_poincare(2, &[0u8; 63]).is_err());
        assert!(decode_poincare(0, &[]).unwrap().is_empty());
    }

    #[test]
    fn bitwise_eq_sees_the_sign_of_zero() {
        let r = compute_point(&small(0.5, 1.3));
        let mut s = r.clone();
        assert!(results_bitwise_eq(&r, &s));
        s.rub_fraction = if r.rub_fraction == 0.0 {
            -0.0
        } else {
            f64::from_bits(r.rub_fraction.to_bits() + 1)
        };
        assert!(!results_bitwise_eq(&r, &s));
    }
}
