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
//! Caching: an answer is fixed by its job, its query and the completion number of its last
//! point (results are only ever appended, a job's id is never reused), so it carries a weak
//! ETag made of those and `Cache-Control: private, no-cache`: a browser that reloads a job
//! asks again with `If-None-Match` and gets a body-less 304 unless a result arrived. (Weak:
//! the compression layer may send the same answer gzip-encoded or not.)

use axum::extract::State;
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use rotorsweep_kernel::{PointResult, RegimeKind, Status};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{StoredOutcome, StoredPoint};

use super::Route;
use crate::error::ApiError;
use crate::extract::{JobId, Params};
use crate::state::AppState;

/// The default number of points of one answer.
pub(crate) const DEFAULT_RESULTS: u64 = 2000;
/// The most points of one answer (paper-sized points: about 17 MB).
pub(crate) const MAX_RESULTS: u64 = 20_000;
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
fn record(out: &mut Vec<u8>, spec: &JobSpec, index: u64, r: &PointResult, samples: bool) {
    let axes = spec.axis_values(index as usize);
    let rows = if samples { r.poincare.len() } else { 0 };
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
    for v in r.poincare.x.iter().chain(&r.poincare.y).take(2 * rows) {
        out.extend_from_slice(&(*v as f32).to_le_bytes());
    }
}

/// The whole answer for a page of `(seq, point)`.
fn encode(
    spec: &JobSpec,
    page: &[(u64, StoredPoint)],
    after: u64,
    more: bool,
    samples: bool,
) -> Vec<u8> {
    let cursor = page.last().map_or(after, |(seq, _)| *seq);
    let mut out = Vec::with_capacity(HEADER_BYTES + page.len() * (RECORD_HEAD_BYTES + 800));
    out.extend_from_slice(b"RSR1");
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

/// GET /api/v1/jobs/{id}/results.bin?after=SEQ&limit=N&samples=1.
async fn results(
    State(state): State<AppState>,
    JobId(id): JobId,
    headers: HeaderMap,
    params: Params,
) -> Result<Response, ApiError> {
    // Completion numbers are exact in the header's f64 up to 2^53.
    let after = params.int("after", 0, 0, 1 << 53)?;
    let limit = params.int("limit", DEFAULT_RESULTS, 1, MAX_RESULTS)?;
    let samples = params.int("samples", 1, 0, 1)? == 1;
    let spec = state.store().job_spec(id).await?;
    let (page, more) = state.store().results_since(id, after, limit).await?;
    let cursor = page.last().map_or(after, |(seq, _)| *seq);
    let etag = format!(
        "W/\"r{id}-{after}-{limit}-{}-{cursor}-{}-{}\"",
        u8::from(samples),
        page.len(),
        u8::from(more)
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
