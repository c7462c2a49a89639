//! The lease protocol of remote workers (`rotorsweep worker`, crates/remote): lease a batch of
//! points, renew it while computing, report the outcomes, or give the batch back. The bodies
//! are `rotorsweep_lease::wire`'s types, so the server and the worker cannot drift apart.
//!
//! Any authenticated user may run a worker. A remote worker's points are stored under the name
//! `remote:{user}:{worker}`, so that no remote worker can be taken for one of the server's own
//! (`local-N`), whose leases a restart returns to the queue at once. Every report is fenced by
//! the lease token: a worker whose lease expired and was re-leased stores nothing.

use std::sync::Arc;

use axum::extract::{FromRequestParts, Path, State};
use axum::http::request::Parts;
use axum::http::{Method, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use rotorsweep_lease::wire::{
    CompleteRequest, CompleteResponse, LeaseRef, LeaseRequest, LeaseResponse, RenewResponse,
};
use rotorsweep_lease::Lease;
use rotorsweep_spec::JobSpec;
use serde::de::DeserializeOwned;

use super::Route;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::{parse_decimal, JsonText};
use crate::state::AppState;

/// The most points one lease may hold.
pub(crate) const MAX_LEASE_POINTS: u64 = 1024;
/// The lease lengths a worker may ask for, seconds.
pub(crate) const LEASE_SECONDS: std::ops::RangeInclusive<u64> = 5..=3600;
/// The body limit of a report: a batch of points with long Poincare windows is far larger than
/// a job spec (1,024 paper-sized points are about 8 MB of JSON).
pub(crate) const REPORT_BODY_LIMIT: usize = 256 * 1024 * 1024;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::POST, "/api/v1/leases", lease),
        Route::new(Method::POST, "/api/v1/leases/{token}/renew", renew),
        Route::new(Method::POST, "/api/v1/leases/{token}/complete", complete)
            .body_limit(REPORT_BODY_LIMIT),
        Route::new(Method::POST, "/api/v1/leases/{token}/release", release),
    ]
}

/// A JSON body of a wire type; a body that does not fit it is a 400 `invalid_json`.
fn parse<T: DeserializeOwned>(text: &str) -> Result<T, ApiError> {
    serde_json::from_str(text).map_err(|e| ApiError::BadRequest {
        code: "invalid_json",
        message: e.to_string(),
        field: None,
    })
}

/// The lease token from the path: a canonical decimal, or the lease does not exist (404).
#[derive(Clone, Copy, Debug)]
struct LeaseToken(i64);

impl<S: Send + Sync> FromRequestParts<S> for LeaseToken {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<LeaseToken, ApiError> {
        Path::<String>::from_request_parts(parts, state)
            .await
            .ok()
            .and_then(|Path(s)| parse_decimal(&s))
            .and_then(|v| i64::try_from(v).ok())
            .map(LeaseToken)
            .ok_or_else(|| ApiError::NotFound("no lease with that token".into()))
    }
}

/// The store's lease for (token, job), or None when the job id is not a job id (then no point
/// holds the lease: renew answers false, complete stores nothing, release does nothing).
/// Renewing, completing and releasing are fenced by the token and the job alone, so the lease
/// need not be read back: its spec and indices are not used by those calls.
fn lease_of(token: i64, job_id: &str) -> Option<Lease> {
    let job_id = parse_decimal(job_id).and_then(|v| i64::try_from(v).ok())?;
    Some(Lease {
        token,
        job_id,
        spec: Arc::new(JobSpec::default()),
        indices: Vec::new(),
        worker: String::new(),
    })
}

/// POST /api/v1/leases: up to `max_points` queued points of one job (chosen fairly between
/// users), 200 with the lease; 204 when nothing is queued.
async fn lease(
    caller: Caller,
    State(state): State<AppState>,
    JsonText(body): JsonText,
) -> Result<Response, ApiError> {
    let req: LeaseRequest = parse(&body)?;
    let worker = req.worker.as_str();
    if worker.is_empty() || worker.chars().count() > 200 {
        return Err(ApiError::out_of_range(
            "worker",
            "worker must be a name of 1 to 200 characters",
        ));
    }
    if !(1..=MAX_LEASE_POINTS).contains(&req.max_points) {
        return Err(ApiError::out_of_range(
            "max_points",
            format!("max_points must be in 1..={MAX_LEASE_POINTS}"),
        ));
    }
    let seconds = req
        .lease_seconds
        .unwrap_or(state.lease_seconds())
        .clamp(*LEASE_SECONDS.start(), *LEASE_SECONDS.end());
    let holder = format!("remote:{}:{worker}", caller.0.name);
    let granted = state
        .store()
        .lease(&holder, req.max_points as usize, seconds)
        .await?;
    let Some(lease) = granted else {
        return Ok(StatusCode::NO_CONTENT.into_response());
    };
    tracing::debug!(
        worker = %holder,
        job = lease.job_id,
        points = lease.indices.len(),
        "lease granted"
    );
    let spec = serde_json::to_value(&*lease.spec).map_err(|e| ApiError::Internal(e.into()))?;
    Ok(Json(LeaseResponse {
        token: lease.token.to_string(),
        job_id: lease.job_id.to_string(),
        spec,
        indices: lease.indices,
        lease_seconds: seconds,
    })
    .into_response())
}

/// POST /api/v1/leases/{token}/renew: `{"renewed": false}` once the lease no longer holds.
async fn renew(
    _caller: Caller,
    State(state): State<AppState>,
    LeaseToken(token): LeaseToken,
    JsonText(body): JsonText,
) -> Result<Json<RenewResponse>, ApiError> {
    let req: LeaseRef = parse(&body)?;
    let renewed = match lease_of(token, &req.job_id) {
        Some(lease) => {
            let seconds = state.lease_seconds().max(*LEASE_SECONDS.start());
            state.store().renew(&lease, seconds).await?
        }
        None => false,
    };
    Ok(Json(RenewResponse { renewed }))
}

/// POST /api/v1/leases/{token}/complete: stores the reported points whose lease still holds.
async fn complete(
    _caller: Caller,
    State(state): State<AppState>,
    LeaseToken(token): LeaseToken,
    JsonText(body): JsonText,
) -> Result<Json<CompleteResponse>, ApiError> {
    // Parsing a large report (and its floats) is CPU work: off the async threads.
    let parsed = tokio::task::spawn_blocking(move || {
        let req: CompleteRequest = parse(&body)?;
        let outcomes = req
            .points
            .iter()
            .map(|p| Ok((p.index, p.outcome()?)))
            .collect::<Result<Vec<_>, ApiError>>()?;
        Ok::<_, ApiError>((req.job_id, outcomes))
    })
    .await
    .map_err(|e| ApiError::Internal(e.into()))?;
    let (job_id, outcomes) = parsed?;
    let stored = match lease_of(token, &job_id) {
        Some(lease) => state.store().complete(&lease, &outcomes).await?,
        None => 0,
    };
    Ok(Json(CompleteResponse {
        stored: stored as u64,
    }))
}

/// POST /api/v1/leases/{token}/release: the lease's unreported points go back to the queue.
async fn release(
    _caller: Caller,
    State(state): State<AppState>,
    LeaseToken(token): LeaseToken,
    JsonText(body): JsonText,
) -> Result<StatusCode, ApiError> {
    let req: LeaseRef = parse(&body)?;
    if let Some(lease) = lease_of(token, &req.job_id) {
        state.store().release(&lease).await?;
    }
    Ok(StatusCode::NO_CONTENT)
}
