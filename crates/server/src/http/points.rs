//! Finished points of a job: pages of point objects, one stored point, and the downloads (the
//! points table as CSV, the point objects as JSON, the long table of Poincare samples as CSV)
//! streamed from the database page by page.

use std::sync::Arc;

use axum::body::{Body, Bytes};
use axum::extract::State;
use axum::http::{header, Method};
use axum::response::{IntoResponse, Response};
use futures_util::stream::{self, StreamExt};
use rotorsweep_spec::output::{
    csv_header, csv_row, failed_point_json_tagged, point_json_tagged, tidy_header, tidy_rows,
};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{PointSource, StoredOutcome, StoredPoint};
use serde_json::{json, Value};

use super::Route;
use crate::error::ApiError;
use crate::extract::{JobId, JobPoint, Params};
use crate::state::AppState;

/// Points read from the database per download chunk: large enough that a chunk is one indexed range
/// read, small enough that memory stays flat (a page of paper-sized points is a few MB).
pub(super) const CSV_PAGE: u64 = 500;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::GET, "/api/v1/jobs/{id}/points", page),
        Route::new(Method::GET, "/api/v1/jobs/{id}/points.csv", csv),
        Route::new(Method::GET, "/api/v1/jobs/{id}/points.json", json_download),
        Route::new(Method::GET, "/api/v1/jobs/{id}/samples.csv", tidy),
        Route::new(Method::GET, "/api/v1/jobs/{id}/points/{index}", one),
    ]
}

/// The API point object of a stored point (docs/api.md), the same form `rotorsweep sweep` writes.
pub(crate) fn stored_point_json(spec: &JobSpec, point: &StoredPoint) -> Value {
    let index = point.index as usize;
    let params = spec.point(index);
    // A continuation point's branch, a basin point's sample (nothing for a plain sweep).
    let tag = spec.point_tag(point.index);
    let mut v = match &point.outcome {
        StoredOutcome::Result(result, _) => point_json_tagged(index, &params, result, tag),
        StoredOutcome::Failed(message) => failed_point_json_tagged(index, &params, message, tag),
    };
    if let Value::Object(map) = &mut v {
        map.insert("source".into(), source_json(point.source));
        map.insert("computed_by".into(), computed_by_json(point));
    }
    v
}

/// The point's `computed_by`: the worker, the user it acted for (null for the server's own)
/// and the result's trust; null for a point stored before workers were recorded.
fn computed_by_json(point: &StoredPoint) -> Value {
    match &point.computed_by {
        Some(c) => json!({ "worker": c.worker, "user": c.user, "trust": c.trust.as_str() }),
        None => Value::Null,
    }
}

/// A CSV cell holding free text (a worker or user name): quoted when it holds a comma, a
/// quote or a line break (RFC 4180), and a leading `=`, `+`, `-` or `@` neutralised with a
/// quote, so that a spreadsheet does not run a name as a formula.
fn csv_text(s: &str) -> String {
    let s = match s.chars().next() {
        Some('=' | '+' | '-' | '@') => format!("'{s}"),
        _ => s.to_owned(),
    };
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// docs/api.md point `source`: computed for this job, or copied from the shared result cache.
fn source_json(source: PointSource) -> Value {
    match source {
        PointSource::Computed => json!({ "kind": "computed" }),
        PointSource::Cached { job, index } => {
            json!({ "kind": "cached", "job": job.to_string(), "index": index })
        }
    }
}

/// A JSON response from an already serialised body.
fn json_response(body: Vec<u8>) -> Response {
    ([(header::CONTENT_TYPE, "application/json")], body).into_response()
}

/// GET /api/v1/jobs/{id}/points?offset=K&limit=L: finished points with index >= K in index
/// order, at most L (1..=1000, default 100), and the offset of the next page or null.
async fn page(
    State(state): State<AppState>,
    JobId(id): JobId,
    params: Params,
) -> Result<Response, ApiError> {
    let page = params.page()?;
    let spec = state.store().job_spec(id).await?;
    let (points, next_offset) = state.store().points(id, page.offset, page.limit).await?;
    // A page of 1000 paper-sized points is 400,000 floats to format: off the async threads.
    let body = tokio::task::spawn_blocking(move || {
        let points: Vec<Value> = points.iter().map(|p| stored_point_json(&spec, p)).collect();
        serde_json::to_vec(&json!({ "points": points, "next_offset": next_offset }))
    })
    .await
    .map_err(|e| ApiError::Internal(e.into()))?
    .map_err(|e| ApiError::Internal(e.into()))?;
    Ok(json_response(body))
}

/// GET /api/v1/jobs/{id}/points/{index}: the stored point; 404 if it has not finished (or
/// does not exist).
async fn one(
    State(state): State<AppState>,
    JobPoint(id, index): JobPoint,
) -> Result<axum::Json<Value>, ApiError> {
    let spec = state.store().job_spec(id).await?;
    // max_index: a refine job's refined points number on past the grid's.
    if index >= spec.max_index() {
        return Err(ApiError::NotFound(format!(
            "job {id} has {} points; there is no point {index}",
            spec.max_index()
        )));
    }
    match state.store().point(id, index).await? {
        Some(point) => Ok(axum::Json(stored_point_json(&spec, &point))),
        None => Err(ApiError::NotFound(format!(
            "point {index} of job {id} has not finished yet"
        ))),
    }
}

/// Where a download stream is.
enum Cursor {
    /// Before the head (the CSV header line, the JSON opening).
    Head,
    /// Next: the finished points from this index on; `first` while no page has been written.
    Page { offset: u64, first: bool },
    /// Before the tail (the JSON closing).
    Tail,
    /// After the last byte.
    End,
}

/// A download's format: its head, one page of points, its tail.
#[derive(Clone, Copy)]
pub(crate) struct Format {
    /// The Content-Type.
    content_type: &'static str,
    /// The file name's extension.
    extension: &'static str,
    /// The bytes before the first point.
    head: fn(&JobSpec) -> String,
    /// The bytes of a page of points (`first`: the first page of the download).
    page: fn(&JobSpec, &[StoredPoint], bool) -> Bytes,
    /// The bytes after the last point.
    tail: &'static str,
}

/// The points table: one row per point, the Poincare samples packed into one cell each.
const CSV: Format = Format {
    content_type: "text/csv; charset=utf-8",
    extension: "csv",
    head: |spec| {
        // A job of the convergence mode adds its columns after the provenance.
        let converge = if spec.numerics.converge_options().is_some() {
            rotorsweep_spec::output::CONVERGENCE_COLUMNS
        } else {
            ""
        };
        format!(
            "{},computed_by_worker,computed_by_user{converge}\n",
            csv_header()
        )
    },
    page: |spec, points, _| csv_chunk(spec, points),
    tail: "",
};

/// `{"points": [point object, ...]}`, the form of `rotorsweep sweep --out x.json`.
const JSON: Format = Format {
    content_type: "application/json",
    extension: "json",
    head: |_| "{\"points\":[".to_owned(),
    page: json_chunk,
    tail: "]}\n",
};

/// The long ("tidy") table: one row per Poincare sample.
const TIDY: Format = Format {
    content_type: "text/csv; charset=utf-8",
    extension: "samples.csv",
    head: |_| format!("{}\n", tidy_header()),
    page: |spec, points, _| tidy_chunk(spec, points),
    tail: "",
};

/// Every finished point of job `id` in `format`, in index order, read from the database one
/// page at a time while the client downloads, so that the server's memory does not grow with
/// the job.
async fn download(state: AppState, id: i64, format: Format) -> Result<Response, ApiError> {
    let spec = state.store().job_spec(id).await?;
    let store = state.store().clone();
    let chunks = stream::unfold(Cursor::Head, move |cursor| {
        let store = store.clone();
        let spec = Arc::clone(&spec);
        async move {
            match cursor {
                Cursor::Head => Some((
                    Ok(Bytes::from((format.head)(&spec))),
                    Cursor::Page {
                        offset: 0,
                        first: true,
                    },
                )),
                Cursor::Page { offset, first } => match store.points(id, offset, CSV_PAGE).await {
                    Ok((points, next)) => {
                        let chunk = tokio::task::spawn_blocking(move || {
                            (format.page)(&spec, &points, first)
                        })
                        .await
                        .map_err(std::io::Error::other);
                        let cursor = match (&chunk, next) {
                            (Ok(_), Some(next)) => Cursor::Page {
                                offset: next,
                                first: false,
                            },
                            (Ok(_), None) => Cursor::Tail,
                            _ => Cursor::End,
                        };
                        Some((chunk, cursor))
                    }
                    Err(e) => {
                        // The status line is long gone: all that is left is to cut the
                        // download short, so that the client sees an incomplete body.
                        tracing::error!(job = id, error = %e, "download failed");
                        Some((Err(std::io::Error::other(e)), Cursor::End))
                    }
                },
                Cursor::Tail => Some((Ok(Bytes::from_static(format.tail.as_bytes())), Cursor::End)),
                Cursor::End => None,
            }
        }
    });
    let filename = format!("attachment; filename=\"job-{id}.{}\"", format.extension);
    Ok((
        [
            (header::CONTENT_TYPE, format.content_type.to_owned()),
            (header::CONTENT_DISPOSITION, filename),
        ],
        // Fused: the compression layer may poll the body once more after its end, which an
        // unfold stream answers with a panic ("must not be polled after it returned None").
        Body::from_stream(chunks.fuse()),
    )
        .into_response())
}

/// GET /api/v1/jobs/{id}/points.csv: every finished point as one CSV row, in index order.
async fn csv(State(state): State<AppState>, JobId(id): JobId) -> Result<Response, ApiError> {
    download(state, id, CSV).await
}

/// GET /api/v1/jobs/{id}/points.json: every finished point as a point object, in index order.
async fn json_download(
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<Response, ApiError> {
    download(state, id, JSON).await
}

/// GET /api/v1/jobs/{id}/samples.csv: one row per Poincare sample of every finished point.
async fn tidy(State(state): State<AppState>, JobId(id): JobId) -> Result<Response, ApiError> {
    download(state, id, TIDY).await
}

/// The CSV lines of a page of points.
fn csv_chunk(spec: &JobSpec, points: &[StoredPoint]) -> Bytes {
    let mut out = String::new();
    for point in points {
        let index = point.index as usize;
        let params = spec.point(index);
        let result = match &point.outcome {
            StoredOutcome::Result(r, _) => Some(r),
            StoredOutcome::Failed(_) => None,
        };
        out.push_str(&csv_row(index, &params, result));
        let (worker, user) = match &point.computed_by {
            Some(c) => (csv_text(&c.worker), c.user.as_deref().map(csv_text)),
            None => (String::new(), None),
        };
        out.push(',');
        out.push_str(&worker);
        out.push(',');
        out.push_str(user.as_deref().unwrap_or(""));
        out.push_str(&rotorsweep_spec::output::convergence_cells(&params, result));
        out.push('\n');
    }
    Bytes::from(out)
}

/// The point objects of a page, comma-separated (and after a comma unless `first`).
fn json_chunk(spec: &JobSpec, points: &[StoredPoint], first: bool) -> Bytes {
    let mut out = Vec::new();
    for (k, point) in points.iter().enumerate() {
        if k > 0 || !first {
            out.push(b',');
        }
        // Writing a Value into a Vec cannot fail.
        let _ = serde_json::to_writer(&mut out, &stored_point_json(spec, point));
    }
    Bytes::from(out)
}

/// The long-table lines of a page of points (a failed point has no sample, so no line).
fn tidy_chunk(spec: &JobSpec, points: &[StoredPoint]) -> Bytes {
    let mut out = String::new();
    for point in points {
        if let StoredOutcome::Result(r, _) = &point.outcome {
            let index = point.index as usize;
            tidy_rows(&mut out, index, &spec.point(index), r);
        }
    }
    Bytes::from(out)
}
