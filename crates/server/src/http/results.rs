//! GET /api/v1/jobs/{id}/results.bin: a job's results in completion order from a cursor, in a
//! compact little-endian binary layout, so that a live bifurcation diagram fetches only what is
//! new and a 250,000-point job's samples arrive as typed arrays instead of text to parse.
//!
//! The layout (openapi.yaml repeats it) is a 24-byte header
//!
//! ```text
//! 0  "RSR1"     magic
//! 4  u32        n, the points that follow
//! 8  u32        1 if more results follow this page (ask again with after = cursor), else 0
//! 12 u32        the job's axis count (1 or 2)
//! 16 f64        cursor: the completion number of the last point here (or `after` if none)
//! ```
//!
//! and then n records of a 40-byte head and the samples
//!
//! ```text
//! 0  u32 index        4  u32 rows m (0 with samples=0)
//! 8  u8 status (0 ok, 1 diverged)          9  u8 regime (0 periodic, 1 quasi-periodic,
//! 10 u16 period (periodic; else 0)            2 chaotic, 3 diverged)
//! 12 f32 LLE (NaN when not computed)       16 f64 first axis value
//! 24 f64 second axis value (NaN: one axis) 32 f32 max R
//! 36 u32 diverged period (0 if none)       40 m f32 Poincare X, then m f32 Poincare Y
//! ```
//!
//! Every record's length is a multiple of 4, so a reader can view the sample arrays in place
//! as `Float32Array`s. The samples are rounded to single precision: enough for any drawing,
//! half the bytes; the points listing and the downloads have the exact values.
//!
//! `samples=2` asks for the drawing form, the dashboard's: the header's magic is "RSR2" and a
//! record with m > 0 rows has, after the same 40-byte head,
//!
//! ```text
//! 40 f32 X low    44 f32 X step    48 f32 Y low    52 f32 Y step
//! 56 m u16 X codes, then m u16 Y codes
//! ```
//!
//! a sample being low + code x step (code 65535: not a finite number). The codes span each
//! point's own range in 65,534 steps, so a sample is off by at most half a step (a 65,534th
//! of that point's spread) plus single-precision rounding: far below a pixel at any zoom the
//! page offers, at half the bytes of f32. And a periodic orbit's repeated samples get equal
//! codes, which gzip then sends almost for free (f32s differ in their last bits and do not
//! repeat): fig. 1's page is a fraction of its f32 form on the wire.
//!
//! Caching: an answer is fixed by its job, its query and the job's results (a job's id is
//! never reused), so it carries a weak ETag made of the job, the query and what the job's row
//! says of its results (its latest completion number, its done count, its last change) and
//! `Cache-Control: private, no-cache`: a browser that reloads a job asks again with
//! `If-None-Match` and gets a body-less 304, read from the job's row alone, unless a result
//! arrived or was withdrawn. (Weak: the compression layer may send the same answer
//! gzip-encoded or not.)

use axum::extract::State;
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use rotorsweep_kernel::{PointResult, RegimeKind, Status};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{StoredOutcome, StoredPoint};

use super::dashboard::fnv1a;
use super::Route;
use crate::error::ApiError;
use crate::extract::{JobId, Params};
use crate::state::AppState;

/// The default number of points of one answer.
pub(crate) const DEFAULT_RESULTS: u64 = 2000;
/// The most points of one answer (paper-sized points: about 17 MB).
pub(crate) const MAX_RESULTS: u64 = 20_000;
/// A drawing-form code that stands for a sample that is not a finite number.
pub const NOT_FINITE: u16 = u16::MAX;
/// The steps of a drawing-form point's range (codes 0..=DRAWN_STEPS).
const DRAWN_STEPS: f64 = (NOT_FINITE - 1) as f64;

/// How a page sends the Poincare samples (the query's `samples`).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Samples {
    /// None (m = 0): for regime and LLE maps.
    None,
    /// f32 each ("RSR1").
    Single,
    /// 16-bit codes over each point's range ("RSR2"), for drawing.
    Drawn,
}

/// The header's length in bytes.
pub const HEADER_BYTES: usize = 24;
/// A record head's length in bytes.
pub const RECORD_HEAD_BYTES: usize = 40;

pub(super) fn routes() -> Vec<Route> {
    vec![Route::new(
        Method::GET,
        "/api/v1/jobs/{id}/results.bin",
        results,
    )]
}

/// The regime code of the layout.
fn regime_code(kind: RegimeKind) -> (u8, u16) {
    match kind {
        RegimeKind::Periodic(p) => (0, u16::try_from(p).unwrap_or(u16::MAX)),
        RegimeKind::QuasiPeriodic => (1, 0),
        RegimeKind::Chaotic => (2, 0),
        RegimeKind::Diverged => (3, 0),
    }
}

/// Appends one point's record.
fn record(out: &mut Vec<u8>, spec: &JobSpec, index: u64, r: &PointResult, samples: Samples) {
    let axes = spec.axis_values(index as usize);
    let rows = if samples == Samples::None {
        0
    } else {
        r.poincare.len()
    };
    let (status, diverged_period) = match r.status {
        Status::Ok => (0u8, 0u32),
        Status::Diverged { period } => (1, u32::try_from(period).unwrap_or(u32::MAX)),
    };
    let (regime, period) = regime_code(r.regime.kind);
    out.extend_from_slice(&(index as u32).to_le_bytes());
    out.extend_from_slice(&(rows as u32).to_le_bytes());
    out.push(status);
    out.push(regime);
    out.extend_from_slice(&period.to_le_bytes());
    out.extend_from_slice(&(r.lle.unwrap_or(f64::NAN) as f32).to_le_bytes());
    let axis = |k: usize| axes.get(k).map_or(f64::NAN, |a| a.1);
    out.extend_from_slice(&axis(0).to_le_bytes());
    out.extend_from_slice(&axis(1).to_le_bytes());
    out.extend_from_slice(&(r.max_r as f32).to_le_bytes());
    out.extend_from_slice(&diverged_period.to_le_bytes());
    match samples {
        Samples::Single => {
            for v in r.poincare.x.iter().chain(&r.poincare.y).take(2 * rows) {
                out.extend_from_slice(&(*v as f32).to_le_bytes());
            }
        }
        Samples::Drawn if rows > 0 => {
            let (x, y) = (&r.poincare.x[..rows], &r.poincare.y[..rows]);
            let (qx, qy) = (Quantised::of(x), Quantised::of(y));
            for q in [&qx, &qy] {
                out.extend_from_slice(&q.low.to_le_bytes());
                out.extend_from_slice(&q.step.to_le_bytes());
            }
            for (q, vs) in [(&qx, x), (&qy, y)] {
                for &v in vs {
                    out.extend_from_slice(&q.code(v).to_le_bytes());
                }
            }
        }
        // Samples::Drawn with no rows: the head alone, as in "RSR1".
        Samples::None | Samples::Drawn => {}
    }
}

/// A point's samples of one variable as 16-bit codes: low + code x step.
struct Quantised {
    low: f32,
    step: f32,
}

impl Quantised {
    /// The range of the finite values of `vs` in DRAWN_STEPS steps (step 0 if they are all
    /// equal or none is finite). Low and step are what the reader gets (f32), so the codes are
    /// computed from those, not from the exact range.
    fn of(vs: &[f64]) -> Self {
        let finite = || vs.iter().copied().filter(|v| v.is_finite());
        let lo = finite().fold(f64::INFINITY, f64::min);
        let hi = finite().fold(f64::NEG_INFINITY, f64::max);
        let low = lo as f32;
        if lo > hi || !low.is_finite() || !(hi as f32).is_finite() {
            // Nothing finite (or beyond f32, which no orbit inside the divergence radius is):
            // every code says "not finite".
            return Self {
                low: f32::NAN,
                step: 0.0,
            };
        }
        // Rounded up to an f32 that covers the range: low + DRAWN_STEPS x step >= hi (low may
        // have rounded above lo, hi - low below 0: a step of 0 then).
        let mut step = ((hi - f64::from(low)).max(0.0) / DRAWN_STEPS) as f32;
        while f64::from(low) + DRAWN_STEPS * f64::from(step) < hi {
            step = f32::from_bits(step.to_bits() + 1);
        }
        Self { low, step }
    }

    fn code(&self, v: f64) -> u16 {
        if !v.is_finite() || self.low.is_nan() {
            return NOT_FINITE;
        }
        if self.step == 0.0 {
            return 0;
        }
        let c = ((v - f64::from(self.low)) / f64::from(self.step)).round();
        c.clamp(0.0, DRAWN_STEPS) as u16
    }
}

/// The whole answer for a page of `(seq, point)`.
fn encode(
    spec: &JobSpec,
    page: &[(u64, StoredPoint)],
    after: u64,
    more: bool,
    samples: Samples,
) -> Vec<u8> {
    let cursor = page.last().map_or(after, |(seq, _)| *seq);
    let mut out = Vec::with_capacity(HEADER_BYTES + page.len() * (RECORD_HEAD_BYTES + 800));
    out.extend_from_slice(if samples == Samples::Drawn {
        b"RSR2"
    } else {
        b"RSR1"
    });
    out.extend_from_slice(&(page.len() as u32).to_le_bytes());
    out.extend_from_slice(&u32::from(more).to_le_bytes());
    out.extend_from_slice(&(spec.sweep.len() as u32).to_le_bytes());
    out.extend_from_slice(&(cursor as f64).to_le_bytes());
    for (_, point) in page {
        // Only points with a result have a completion number; a failed one never appears.
        if let StoredOutcome::Result(r, _) = &point.outcome {
            record(&mut out, spec, point.index, r, samples);
        }
    }
    out
}

/// GET /api/v1/jobs/{id}/results.bin?after=SEQ&limit=N&samples=0|1|2.
async fn results(
    State(state): State<AppState>,
    JobId(id): JobId,
    headers: HeaderMap,
    params: Params,
) -> Result<Response, ApiError> {
    // Completion numbers are exact in the header's f64 up to 2^53.
    let after = params.int("after", 0, 0, 1 << 53)?;
    let limit = params.int("limit", DEFAULT_RESULTS, 1, MAX_RESULTS)?;
    let form = params.int("samples", 1, 0, 2)?;
    let samples = match form {
        0 => Samples::None,
        1 => Samples::Single,
        _ => Samples::Drawn,
    };
    // The tag comes from the job's row alone, read before the results: a revalidation is
    // answered without reading a single result (for fig. 1, reading and decoding its 1,467
    // records was most of a reload). The row's latest completion number grows with every
    // stored result, and its done count falls when one is withdrawn (a distrusted worker's,
    // given back to the queue), so any change to the results past `after` changes the tag;
    // results stored between the two reads only make the tag older than the body, which a
    // later request can never match (the number has grown past it).
    let job = state.store().job(id).await?;
    let etag = format!(
        "W/\"r{id}-{after}-{limit}-{form}-{}-{}-{}\"",
        job.result_seq,
        job.progress.done,
        fnv1a(job.updated_at.as_bytes())
    );
    let tag = HeaderValue::from_str(&etag).map_err(|e| ApiError::Internal(e.into()))?;
    let cache = [
        (
            header::CACHE_CONTROL,
            HeaderValue::from_static("private, no-cache"),
        ),
        (header::ETAG, tag),
    ];
    if matches(&headers, &etag) {
        return Ok((StatusCode::NOT_MODIFIED, cache).into_response());
    }
    let spec = state.store().job_spec(id).await?;
    let (page, more) = state.store().results_since(id, after, limit).await?;
    let body = tokio::task::spawn_blocking(move || encode(&spec, &page, after, more, samples))
        .await
        .map_err(|e| ApiError::Internal(e.into()))?;
    Ok((
        cache,
        [(header::CONTENT_TYPE, "application/octet-stream")],
        body,
    )
        .into_response())
}

/// Whether `If-None-Match` names `etag` (or is `*`), by the weak comparison RFC 9110 asks of
/// it: `W/` prefixes aside. A header that is not text matches nothing.
fn matches(headers: &HeaderMap, etag: &str) -> bool {
    let bare = |t: &str| t.trim().trim_start_matches("W/").to_owned();
    let want = bare(etag);
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|t| t.trim() == "*" || bare(t) == want)
}

#[cfg(test)]
mod tests {
    use super::{Quantised, DRAWN_STEPS, NOT_FINITE};

    fn decoded(q: &Quantised, v: f64) -> f64 {
        f64::from(q.low) + f64::from(q.code(v)) * f64::from(q.step)
    }

    #[test]
    fn codes_cover_the_range_within_half_a_step() {
        // An uneven set, with a low end that f32 cannot hold exactly.
        let vs: Vec<f64> = (0..500)
            .map(|i| -1.273_812_345_678 + 0.029_6 * ((i * 7919) % 500) as f64 / 499.0)
            .collect();
        let q = Quantised::of(&vs);
        let (lo, hi) = (
            vs.iter().copied().fold(f64::INFINITY, f64::min),
            vs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        assert!(f64::from(q.low) + DRAWN_STEPS * f64::from(q.step) >= hi);
        assert!(f64::from(q.step) <= (hi - lo) / DRAWN_STEPS * (1.0 + 1e-5));
        for &v in &vs {
            let err = (decoded(&q, v) - v).abs();
            assert!(err <= 0.5 * f64::from(q.step) + 1e-7, "{v}: {err}");
            assert_ne!(q.code(v), NOT_FINITE);
        }
    }

    #[test]
    fn a_constant_set_has_a_step_near_zero_and_not_finite_samples_their_own_code() {
        // Equal values: a step of zero, or of the f32 rounding of the low end at most.
        let q = Quantised::of(&[0.006_680_45; 4]);
        assert!(q.step < 1e-15, "{}", q.step);
        assert!((decoded(&q, 0.006_680_45) - 0.006_680_45).abs() < 1e-9);
        let q = Quantised::of(&[1.0, f64::NAN, 3.0, f64::INFINITY]);
        assert_eq!(q.code(f64::NAN), NOT_FINITE);
        assert_eq!(q.code(f64::NEG_INFINITY), NOT_FINITE);
        assert_eq!(q.code(1.0), 0);
        assert_eq!(q.code(3.0), DRAWN_STEPS as u16);
        let q = Quantised::of(&[f64::NAN, f64::INFINITY]);
        assert_eq!(q.code(f64::NAN), NOT_FINITE);
        assert_eq!(q.code(2.0), NOT_FINITE);
        // Beyond what f32 holds: not finite either (never inside a divergence radius).
        assert_eq!(Quantised::of(&[1e300, 0.0]).code(0.0), NOT_FINITE);
    }
}
