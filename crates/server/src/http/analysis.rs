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
//! on a detail thread under a detail permit. Before any of that, the cost model of the
//! analyses (`rotorsweep_explore::cost`) plans the answer under the server's limits: a job
//! whose answer would pass them even with a single attractor is a 409 `analysis_too_expensive`
//! at once, and a grouping (`/attractors`, `/basins`) is given the most attractors that fit
//! (at most `--max-attractors`): a point that would found one more ends it with a 409
//! `too_many_attractors`. A client that goes away stops the computation at the next point, or
//! at the grouping's next set (the handler's drop guard sets the flag the loop and the grouping
//! read), so that abandoned requests free their permits at once. What the summary keeps is bounded by `MAX_SUMMARY_POINTS` (a larger job
//! is a 409 `too_many_points`). A job of the wrong kind is a 409 with its own code
//! (`not_a_basins_job`, `not_a_continuation_both_job`, `not_one_axis`). A running job is
//! summarised as it stands. An answer is kept per job state (crate::analysis_cache; the
//! `x-analysis-cache: hit | miss` header says which).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::State;
use axum::http::{header, HeaderName, Method};
use axum::response::{IntoResponse, Response};
use rotorsweep_explore::cost::{plan, Analysis};
use rotorsweep_explore::{
    AttractorMap, BasinSummary, BoundarySummary, BranchSummary, DynSummary, SummaryError,
};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::StoredOutcome;
use tokio::runtime::Handle;

use super::detail::compute;
use super::Route;
use crate::analysis_cache::AnalysisKey;
use crate::error::ApiError;
use crate::extract::JobId;
use crate::state::AppState;

/// Points read from the store per page, at most.
const PAGE: u64 = 500;
/// The stored results one page may hold, bytes (a page of points with long Poincare windows
/// is fewer points).
const PAGE_BYTES: u64 = 16 << 20;

/// The response header that says whether the answer came from the cache.
pub(crate) const CACHE_HEADER: HeaderName = HeaderName::from_static("x-analysis-cache");

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/attractors",
            |s: State<AppState>, id: JobId| answer(s, id, Analysis::Attractors),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/basins",
            |s: State<AppState>, id: JobId| answer(s, id, Analysis::Basins),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/boundaries",
            |s: State<AppState>, id: JobId| answer(s, id, Analysis::Boundaries),
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/branches",
            |s: State<AppState>, id: JobId| answer(s, id, Analysis::Branches),
        ),
    ]
}

fn unsuitable(e: SummaryError) -> ApiError {
    ApiError::Unsuitable {
        code: e.code,
        message: e.message,
    }
}

/// The summary of `analysis` for `spec`, with the cap on attractors `cap` and, for
/// `/attractors`, sets of `rows` rows.
fn summary_of(
    analysis: Analysis,
    spec: &JobSpec,
    cap: usize,
    rows: usize,
) -> Result<Box<dyn DynSummary + Send>, SummaryError> {
    Ok(match analysis {
        Analysis::Attractors => Box::new(AttractorMap::with_cap(spec, cap)?.with_rows(rows)),
        Analysis::Basins => Box::new(BasinSummary::with_cap(spec, cap)?),
        Analysis::Boundaries => Box::new(BoundarySummary::new(spec)?),
        Analysis::Branches => Box::new(BranchSummary::new(spec)?),
    })
}

/// Sets its flag when dropped: the handler's future holds it, so the flag turns true when the
/// client goes away (hyper drops the future) as well as when the answer is sent.
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

fn json_response(body: Bytes, cache: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, "application/json"),
            (CACHE_HEADER, cache),
        ],
        body,
    )
        .into_response()
}

/// The answer of `analysis` for job `id`, fed every finished point in index order.
async fn answer(
    State(state): State<AppState>,
    JobId(id): JobId,
    analysis: Analysis,
) -> Result<Response, ApiError> {
    let job = state.store().job(id).await?;
    let key = AnalysisKey::of(&job, analysis);
    if let Some(body) = state.analysis_cache().get(&key) {
        return Ok(json_response(body, "hit"));
    }
    let spec = state.store().job_spec(id).await?;
    let mut summary = summary_of(analysis, &spec, usize::MAX, usize::MAX).map_err(unsuitable)?;
    // The cost model, before any work: refused at once, or the cap on attractors (and the
    // rows a set of /attractors keeps) that keeps the work and memory within the limits.
    let planned = plan(analysis, &spec, state.limits()).map_err(unsuitable)?;
    if analysis.groups() {
        let cap = usize::try_from(planned.attractors).unwrap_or(usize::MAX);
        let rows = usize::try_from(planned.set_rows).unwrap_or(usize::MAX);
        summary = summary_of(analysis, &spec, cap, rows).map_err(unsuitable)?;
    }
    let result_bytes = rotorsweep_kernel::cost::point_cost(&spec.point(0)).result_bytes;
    let page = (PAGE_BYTES / result_bytes.max(1)).clamp(1, PAGE);
    let store = state.store().clone();
    let handle = Handle::current();
    let gone = Arc::new(AtomicBool::new(false));
    let _guard = CancelOnDrop(gone.clone());
    let body = compute(&state, move || -> Result<Vec<u8>, ApiError> {
        let cancelled = || ApiError::Unavailable("the client went away".into());
        let mut offset = 0;
        loop {
            if gone.load(Ordering::Relaxed) {
                return Err(cancelled());
            }
            let (points, next) = handle.block_on(store.points(id, offset, page))?;
            for point in &points {
                if gone.load(Ordering::Relaxed) {
                    return Err(cancelled());
                }
                let result = match &point.outcome {
                    StoredOutcome::Result(r, _) => Some(r),
                    StoredOutcome::Failed(_) => None,
                };
                summary.add(point.index, result).map_err(unsuitable)?;
            }
            match next {
                Some(n) => offset = n,
                None => break,
            }
        }
        // The grouping of /attractors happens here, over every set read: it asks the flag too.
        let stop = || gone.load(Ordering::Relaxed);
        let answer = summary
            .finish_boxed_until(&stop)
            .map_err(unsuitable)?
            .ok_or_else(cancelled)?;
        serde_json::to_vec(&answer).map_err(|e| ApiError::Internal(e.into()))
    })
    .await??;
    let body = Bytes::from(body);
    // Kept only if the job has not changed while it was read (the answer may hold points
    // stored after the key's counters were read).
    if state
        .store()
        .job(id)
        .await
        .is_ok_and(|now| AnalysisKey::of(&now, analysis) == key)
    {
        state.analysis_cache().keep(key, body.clone());
    }
    Ok(json_response(body, "miss"))
}
