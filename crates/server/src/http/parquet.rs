//! The columnar downloads: GET /api/v1/jobs/{id}/points.parquet and .../samples.parquet, the
//! tables of points.csv and samples.csv as Parquet files (rotorsweep-parquet, docs/export.md).
//!
//! A Parquet file ends in its footer (the schema and where each row group lies), so it cannot
//! be written row by row like the CSV. But everything before the footer can go out as soon as
//! it is written: the points are read from the store page by page as the CSV routes read
//! them, handed to the writer, and each row group it completes is sent as a chunk of the body;
//! the footer is the last chunk. Memory stays one row group (a few MiB) whatever the job's
//! size, and no temporary file is written, so none is left behind by a client that hangs up.

use std::sync::Arc;

use axum::body::{Body, Bytes};
use axum::extract::State;
use axum::http::{header, Method};
use axum::response::{IntoResponse, Response};
use futures_util::stream::{self, StreamExt};
use rotorsweep_parquet::{ComputedBy, Options, Point, Table, Writer, CONTENT_TYPE};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{StoredOutcome, StoredPoint};

use super::points::CSV_PAGE;
use super::Route;
use crate::error::ApiError;
use crate::extract::JobId;
use crate::state::AppState;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::GET, "/api/v1/jobs/{id}/points.parquet", points),
        Route::new(Method::GET, "/api/v1/jobs/{id}/samples.parquet", samples),
    ]
}

/// GET /api/v1/jobs/{id}/points.parquet: every finished point as one row, in index order.
async fn points(State(state): State<AppState>, JobId(id): JobId) -> Result<Response, ApiError> {
    download(state, id, Table::Points).await
}

/// GET /api/v1/jobs/{id}/samples.parquet: one row per Poincare sample of every finished point.
async fn samples(State(state): State<AppState>, JobId(id): JobId) -> Result<Response, ApiError> {
    download(state, id, Table::Samples).await
}

/// Where a download is: the writer travels with the cursor, into the blocking task that
/// encodes a page and back.
enum Cursor {
    /// Next: the finished points from this index on.
    Page(u64, Box<Writer<Vec<u8>>>),
    /// Every point is in: the last row group and the footer.
    Footer(Box<Writer<Vec<u8>>>),
    /// After the last byte.
    End,
}

/// Hands a page of stored points to the writer; the bytes it has completed.
fn encode(
    spec: &JobSpec,
    writer: &mut Writer<Vec<u8>>,
    page: &[StoredPoint],
) -> anyhow::Result<Bytes> {
    for point in page {
        let params = spec.point(point.index as usize);
        writer.push(&Point {
            index: point.index,
            params: &params,
            result: match &point.outcome {
                StoredOutcome::Result(r, _) => Some(r),
                StoredOutcome::Failed(_) => None,
            },
            tag: spec.point_tag(point.index),
            computed_by: point.computed_by.as_ref().map(|c| ComputedBy {
                worker: &c.worker,
                user: c.user.as_deref(),
            }),
        })?;
    }
    Ok(Bytes::from(writer.take_bytes()?))
}

/// Every finished point of job `id` as `table`, streamed (see the module doc).
async fn download(state: AppState, id: i64, table: Table) -> Result<Response, ApiError> {
    let spec = state.store().job_spec(id).await?;
    let options = Options {
        job: Some(id),
        provenance: true,
    };
    let writer =
        Writer::new(Vec::new(), table, &spec, options).map_err(|e| ApiError::Internal(e.into()))?;
    let store = state.store().clone();
    let chunks = stream::unfold(Cursor::Page(0, Box::new(writer)), move |cursor| {
        let store = store.clone();
        let spec = Arc::clone(&spec);
        async move {
            let (chunk, next) = match cursor {
                Cursor::Page(offset, mut writer) => {
                    match store.points(id, offset, CSV_PAGE).await {
                        Ok((page, more)) => {
                            let done = tokio::task::spawn_blocking(move || {
                                let chunk = encode(&spec, &mut writer, &page);
                                (chunk, writer)
                            })
                            .await;
                            match done {
                                Ok((Ok(chunk), writer)) => (
                                    Ok(chunk),
                                    match more {
                                        Some(next) => Cursor::Page(next, writer),
                                        None => Cursor::Footer(writer),
                                    },
                                ),
                                Ok((Err(e), _)) => (Err(e), Cursor::End),
                                Err(e) => (Err(e.into()), Cursor::End),
                            }
                        }
                        Err(e) => (Err(e.into()), Cursor::End),
                    }
                }
                Cursor::Footer(writer) => {
                    let done = tokio::task::spawn_blocking(move || writer.finish()).await;
                    match done {
                        Ok(Ok(tail)) => (Ok(Bytes::from(tail)), Cursor::End),
                        Ok(Err(e)) => (Err(e.into()), Cursor::End),
                        Err(e) => (Err(e.into()), Cursor::End),
                    }
                }
                Cursor::End => return None,
            };
            // The status line is long gone: all that is left on an error is to cut the
            // download short, so that the client sees an incomplete body (a file without
            // its footer, which no reader takes for a complete one).
            let chunk = chunk.map_err(|e: anyhow::Error| {
                tracing::error!(job = id, error = %e, "parquet download failed");
                std::io::Error::other(e)
            });
            Some((chunk, next))
        }
    });
    let extension = match table {
        Table::Points => "parquet",
        Table::Samples => "samples.parquet",
    };
    let filename = format!("attachment; filename=\"job-{id}.{extension}\"");
    Ok((
        [
            (header::CONTENT_TYPE, CONTENT_TYPE.to_owned()),
            (header::CONTENT_DISPOSITION, filename),
        ],
        // Fused: the compression layer may poll the body once more after its end, which an
        // unfold stream answers with a panic ("must not be polled after it returned None").
        Body::from_stream(chunks.fuse()),
    )
        .into_response())
}
