//! Finished points of a job: pages of point objects, one stored point, and the CSV export
//! streamed from the database page by page.

use std::sync::Arc;

use axum::body::{Body, Bytes};
use axum::extract::State;
use axum::http::{header, Method};
use axum::response::{IntoResponse, Response};
use futures_util::stream;
use rotorsweep_spec::output::{csv_header, csv_row, failed_point_json, point_json};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{StoredOutcome, StoredPoint};
use serde_json::{json, Value};

use super::jobs::{DEFAULT_LIMIT, MAX_LIMIT, MAX_OFFSET};
use super::Route;
use crate::error::ApiError;
use crate::extract::{JobId, JobPoint, Params};
use crate::state::AppState;

/// Points read from the database per CSV chunk: large enough that a chunk is one indexed range
/// read, small enough that memory stays flat (a page of paper-sized points is a few MB).
const CSV_PAGE: u64 = 500;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::GET, "/api/v1/jobs/{id}/points", page),
        Route::new(Method::GET, "/api/v1/jobs/{id}/points.csv", csv),
        Route::new(Method::GET, "/api/v1/jobs/{id}/points/{index}", one),
    ]
}

/// The API point object of a stored point (API.md), the same form `rotorsweep sweep` writes.
pub(crate) fn stored_point_json(spec: &JobSpec, point: &StoredPoint) -> Value {
    let index = point.index as usize;
    let params = spec.point(index);
    match &point.outcome {
        StoredOutcome::Result(result, _) => point_json(index, &params, result),
        StoredOutcome::Failed(message) => failed_point_json(index, &params, message),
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
    let offset = params.int("offset", 0, 0, MAX_OFFSET)?;
    let limit = params.int("limit", DEFAULT_LIMIT, 1, MAX_LIMIT)?;
    let spec = state.store().job_spec(id).await?;
    let (points, next_offset) = state.store().points(id, offset, limit).await?;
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
    if index >= spec.point_count() as u64 {
        return Err(ApiError::NotFound(format!(
            "job {id} has {} points; there is no point {index}",
            spec.point_count()
        )));
    }
    match state.store().point(id, index).await? {
        Some(point) => Ok(axum::Json(stored_point_json(&spec, &point))),
        None => Err(ApiError::NotFound(format!(
            "point {index} of job {id} has not finished yet"
        ))),
    }
}

/// Where the CSV stream is.
enum Cursor {
    /// Before the header line.
    Header,
    /// Next: the finished points from this index on.
    Page(u64),
    /// After the last row.
    End,
}

/// GET /api/v1/jobs/{id}/points.csv: every finished point as one CSV row, in index order,
/// read from the database one page at a time while the client downloads, so that the
/// server's memory does not grow with the job.
async fn csv(State(state): State<AppState>, JobId(id): JobId) -> Result<Response, ApiError> {
    let spec = state.store().job_spec(id).await?;
    let store = state.store().clone();
    let rows = stream::unfold(Cursor::Header, move |cursor| {
        let store = store.clone();
        let spec = Arc::clone(&spec);
        async move {
            match cursor {
                Cursor::Header => {
                    let line = format!("{}\n", csv_header());
                    Some((Ok(Bytes::from(line)), Cursor::Page(0)))
                }
                Cursor::Page(offset) => match store.points(id, offset, CSV_PAGE).await {
                    Ok((points, next)) => {
                        let chunk = tokio::task::spawn_blocking(move || csv_chunk(&spec, &points))
                            .await
                            .map_err(std::io::Error::other);
                        let cursor = match (&chunk, next) {
                            (Ok(_), Some(next)) => Cursor::Page(next),
                            _ => Cursor::End,
                        };
                        Some((chunk, cursor))
                    }
                    Err(e) => {
                        // The status line is long gone: all that is left is to cut the
                        // download short, so that the client sees an incomplete body.
                        tracing::error!(job = id, error = %e, "CSV export failed");
                        Some((Err(std::io::Error::other(e)), Cursor::End))
                    }
                },
                Cursor::End => None,
            }
        }
    });
    let filename = format!("attachment; filename=\"job-{id}.csv\"");
    Ok((
        [
            (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_owned()),
            (header::CONTENT_DISPOSITION, filename),
        ],
        Body::from_stream(rows),
    )
        .into_response())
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
        out.push('\n');
    }
    Bytes::from(out)
}
