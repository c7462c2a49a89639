//! What a job found beyond its grid, from its finished points (`rotorsweep_explore::summary`,
//! the same answers `rotorsweep sweep --summary` writes):
//!
//! - GET /api/v1/jobs/{id}/attractors: every finished point's attractor (a basin map for a
//!   two-axis sweep over initial conditions);
//! - GET /api/v1/jobs/{id}/basins: the basin fractions per value of a `basins` job, and where
//!   attractors are born, vanish or merge;
//! - GET /api/v1/jobs/{id}/boundaries: the regime boundaries of a one-axis job in axis order
//!   (a refinement job's refined points included);
//! - GET /api/v1/jobs/{id}/branches: a continuation "both" job's two branches per value, and
//!   the intervals where they differ (hysteresis).
//!
//! The points are read from the store page by page in index order (as the diagrams read them)
//! on a detail thread under a detail permit; what the summary keeps is bounded by
//! `MAX_SUMMARY_POINTS` (a larger job is a 409 `too_many_points`). A job of the wrong kind is a
//! 409 with its own code (`not_a_basins_job`, `not_a_continuation_both_job`, `not_one_axis`).
//! A running job is summarised as it stands.

use axum::extract::State;
use axum::http::{header, Method};
use axum::response::{IntoResponse, Response};
use rotorsweep_explore::{
    AttractorMap, BasinSummary, BoundarySummary, BranchSummary, Summary, SummaryError,
};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::StoredOutcome;
use tokio::runtime::Handle;

use super::detail::compute;
use super::Route;
use crate::error::ApiError;
use crate::extract::JobId;
use crate::state::AppState;

/// Points read from the store per page.
const PAGE: u64 = 500;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/attractors",
            |s: State<AppState>, id: JobId| answer(s, id, AttractorMap::new),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/basins",
            |s: State<AppState>, id: JobId| answer(s, id, BasinSummary::new),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/boundaries",
            |s: State<AppState>, id: JobId| answer(s, id, BoundarySummary::new),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/branches",
            |s: State<AppState>, id: JobId| answer(s, id, BranchSummary::new),
        ),
    ]
}

fn unsuitable(e: SummaryError) -> ApiError {
    ApiError::Unsuitable {
        code: e.code,
        message: e.message,
    }
}

/// The summary `make` builds for job `id`, fed every finished point in index order.
async fn answer<S: Summary + Send + 'static>(
    State(state): State<AppState>,
    JobId(id): JobId,
    make: fn(&JobSpec) -> Result<S, SummaryError>,
) -> Result<Response, ApiError> {
    let spec = state.store().job_spec(id).await?;
    let mut summary = make(&spec).map_err(unsuitable)?;
    let store = state.store().clone();
    let handle = Handle::current();
    let body = compute(&state, move || -> Result<Vec<u8>, ApiError> {
        let mut offset = 0;
        loop {
            let (points, next) = handle.block_on(store.points(id, offset, PAGE))?;
            for point in &points {
                match &point.outcome {
                    StoredOutcome::Result(r, _) => summary.add(point.index, Some(r)),
                    StoredOutcome::Failed(_) => summary.add(point.index, None),
                }
            }
            match next {
                Some(n) => offset = n,
                None => break,
            }
        }
        serde_json::to_vec(&summary.finish()).map_err(|e| ApiError::Internal(e.into()))
    })
    .await??;
    Ok(([(header::CONTENT_TYPE, "application/json")], body).into_response())
}
