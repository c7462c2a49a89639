//! The stored form of a kernel [`PointResult`] in its point's row: scalar columns plus the
//! Poincare arrays as one little-endian f64 BLOB (x, xdot, y, ydot one after the other). Every
//! result stored before migration 0012 has this form; since, a row holds the status and regime
//! columns and its result lives in a chunk record (`crate::records`).
//!
//! Every value comes back bitwise as it went in. The BLOB holds the raw bits. The float
//! columns are declared without a type (no affinity): a column of REAL affinity would store an
//! integral double as an integer and give -0.0 back as 0.0. SQLite cannot hold a NaN as a
//! value (binding one gives NULL), so [`StoredF64`] writes a NaN as the 8-byte BLOB of its bits
//! and reads it back; every other double is an ordinary SQL REAL that queries can compare.

use rotorsweep_kernel::{PointResult, Regime, RegimeKind, Status};
use rotorsweep_record::names;
use rotorsweep_record::poincare::{poincare_bytes, poincare_from_bytes};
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
    /// The rows in the layout of `rotorsweep_record::poincare`.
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
    let period = period.map(|p| to_usize(p, "period")).transpose()?;
    names::regime_from_name(kind, period).map_err(|e| CodecError(e.message))
}

impl ResultColumns {
    /// The columns of a result computed in `elapsed`.
    pub fn from_result(r: &PointResult, elapsed: std::time::Duration) -> ResultColumns {
        let diverged_period = match r.status {
            Status::Ok => None,
            Status::Diverged { period } => Some(to_i64(period)),
        };
        ResultColumns {
            status: names::status_name(r.status),
            diverged_period,
            regime_kind: names::regime_name(r.regime.kind),
            regime_period: names::regime_period(r.regime.kind).map(to_i64),
            best_period: r.regime.best_period.map(|(p, _)| to_i64(p)),
            best_residual: r.regime.best_period.map(|(_, res)| res),
            stretching: r.regime.stretching,
            regime_lle: r.regime.lle,
            lle: r.lle,
            max_r: r.max_r,
            rub_fraction: r.rub_fraction,
            compute_ns: i64::try_from(elapsed.as_nanos()).unwrap_or(i64::MAX),
            poincare_rows: to_i64(r.poincare.len()),
            poincare: poincare_bytes(&r.poincare),
        }
    }

    /// The result and its compute time.
    pub fn into_result(self) -> Result<(PointResult, std::time::Duration), CodecError> {
        let status = match (self.status, self.diverged_period) {
            (names::STATUS_OK, _) => Status::Ok,
            (names::STATUS_DIVERGED, Some(p)) => Status::Diverged {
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
        let poincare =
            poincare_from_bytes(&self.poincare, Some(rows)).map_err(|e| CodecError(e.message))?;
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
                // The column form predates the convergence mode: its results ran the fixed
                // discard (a result of the mode lives in a chunk record).
                convergence: None,
            },
            elapsed,
        ))
    }

    /// Maps a status string read from the database to the static form ("?" for a word of no
    /// table, which [`ResultColumns::into_result`] refuses).
    pub(crate) fn static_status(s: &str) -> &'static str {
        names::static_status_name(s).unwrap_or("?")
    }

    /// Maps a regime kind string read from the database to the static form (as above).
    pub(crate) fn static_kind(s: &str) -> &'static str {
        names::static_regime_name(s).unwrap_or("?")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rotorsweep_kernel::{compute_point, PointParams};
    use rotorsweep_record::results_bitwise_eq;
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
