//! The lease protocol of remote workers (`rotorsweep worker`, crates/remote): lease a batch of
//! points, renew it while computing, report the outcomes, or give the batch back. The bodies
//! are `rotorsweep_lease::wire`'s types, so the server and the worker cannot drift apart.
//!
//! Any authenticated user may run a worker; it leases only its own user's jobs, unless its token
//! is a pool token (admin-granted), which serves every user's jobs. A user caught reporting a
//! wrong result leases nothing until an admin enables them again. A remote worker's points are
//! stored under the name `remote:{user}:{worker}`, so that no remote worker can be taken for
//! one of the server's own (`local-N`), whose leases a restart returns to the queue at once.
//!
//! A lease belongs to the API token that took it (`rotorsweep_store::remote_holder`): renew,
//! complete and release look the path's token up for that holder first, and to anyone else
//! (another user, another token of the same user) the lease does not exist (404) and nothing
//! changes. The server's own leases have a holder no HTTP caller has. Every report is then
//! fenced by the lease: a worker whose lease expired and was re-leased stores nothing.
//!
//! A share of the reported results is recomputed before anything is stored (crate::verify:
//! `--verify-fraction` for pool workers' results for others' jobs, `--verify-own-fraction`
//! for the owner's own); a report with a result that differs is a 403 `verification_failed`,
//! and its user's worker tokens are disabled. Every stored result records who reported it and
//! whether it was verified (rotorsweep_store::Trust).

use std::time::Duration;

use axum::body::Body;
use axum::extract::{FromRequestParts, Path, State};
use axum::http::header::{AUTHORIZATION, CONTENT_TYPE};
use axum::http::request::Parts;
use axum::http::{HeaderMap, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use futures_util::StreamExt;
use rotorsweep_lease::wire::{
    chunk_outcomes_for, max_chunk_report_bytes, max_report_bytes, CompleteRequest,
    CompleteResponse, LeaseRef, LeaseRequest, LeaseResponse, RenewResponse, CHUNK_MEDIA_TYPE,
    MAX_LEASE_WAIT_SECONDS, MAX_REPORT_BYTES,
};
use rotorsweep_lease::{Lease, PointOutcome};
use rotorsweep_store::{AuditAction, Identity, LeaseScope, Reporter};
use serde::de::DeserializeOwned;

use super::Route;
use crate::auth::{bearer_token, Caller, CallerToken};
use crate::error::ApiError;
use crate::extract::{is_json, media_essence, JsonText, Params};
use crate::state::{AppState, REPORT_BUDGET_MIB};
use crate::verify::check_report;

/// The most points one lease may hold (the lease protocol's bound, which every worker asks within).
pub(crate) const MAX_LEASE_POINTS: u64 = rotorsweep_lease::wire::MAX_LEASE_POINTS as u64;
/// The lease lengths a worker may ask for, seconds.
pub(crate) const LEASE_SECONDS: std::ops::RangeInclusive<u64> = 5..=3600;
/// The route's body limit of a report; each report is bounded by its own lease below it.
pub(crate) const REPORT_BODY_LIMIT: usize = MAX_REPORT_BYTES;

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
fn parse<T: DeserializeOwned>(text: &[u8]) -> Result<T, ApiError> {
    serde_json::from_slice(text).map_err(|e| ApiError::BadRequest {
        code: "invalid_json",
        message: e.to_string(),
        field: None,
    })
}

fn no_lease() -> ApiError {
    ApiError::NotFound("no lease with that token".into())
}

/// The lease holder of the request: its API token's hash (the request is authenticated, so the
/// header is there; without one, no lease is anyone's).
fn holder(headers: &HeaderMap) -> Option<String> {
    let token = headers
        .get(AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(bearer_token)?;
    Some(rotorsweep_store::remote_holder(token))
}

/// The lease named by the path's token, if the caller took it: 404 otherwise, before any body
/// is read.
struct HeldLease(Lease);

impl FromRequestParts<AppState> for HeldLease {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<HeldLease, ApiError> {
        let Path(token) = Path::<String>::from_request_parts(parts, state)
            .await
            .map_err(|_| no_lease())?;
        // Lease tokens are hex; anything else names no lease (and is not looked up).
        if token.is_empty() || token.len() > 128 || !token.chars().all(|c| c.is_ascii_hexdigit()) {
            return Err(no_lease());
        }
        let holder = holder(&parts.headers).ok_or_else(no_lease)?;
        match state.store().lease_of(&token, &holder).await? {
            Some(lease) => Ok(HeldLease(lease)),
            None => Err(no_lease()),
        }
    }
}

/// The body's job id names the lease's job, or the lease does not exist for this call.
fn check_job(lease: &Lease, body: &[u8]) -> Result<(), ApiError> {
    let req: LeaseRef = parse(body)?;
    if req.job_id == lease.job_id.to_string() {
        Ok(())
    } else {
        Err(no_lease())
    }
}

/// POST /api/v1/leases: up to `max_points` queued points of one job (chosen fairly between
/// users), 200 with the lease; 204 when nothing is queued, at once or, with `wait_seconds`,
/// once that long has passed with no work (a long poll, ended early by new work or by the
/// server's shutdown).
async fn lease(
    CallerToken(identity): CallerToken,
    State(state): State<AppState>,
    headers: HeaderMap,
    JsonText(body): JsonText,
) -> Result<Response, ApiError> {
    if identity.caught {
        return Err(ApiError::Denied(format!(
            "a result reported by a worker of {} failed a spot check: no token of theirs \
             leases until an admin enables the user again",
            identity.user.name
        )));
    }
    let scope = if identity.pool {
        LeaseScope::Any
    } else {
        LeaseScope::Owner(identity.user.id)
    };
    let req: LeaseRequest = parse(body.as_bytes())?;
    let worker = req.worker.as_str();
    // Stored with every point it computes and shown to the job's readers: bounded, and free of
    // control characters (no line breaks in a log line or a CSV cell).
    if worker.is_empty() || worker.chars().count() > 200 || worker.chars().any(char::is_control) {
        return Err(ApiError::out_of_range(
            "worker",
            "worker must be a name of 1 to 200 characters, none of them a control character",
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
    // Clamped, as the lease length is: a worker built for another server's limit still works.
    let wait = req
        .wait_seconds
        .unwrap_or(0)
        .min(state.max_lease_wait())
        .min(MAX_LEASE_WAIT_SECONDS);
    let name = format!("remote:{}:{worker}", identity.user.name);
    let holder = holder(&headers).ok_or(ApiError::Unauthorized)?;
    let deadline = tokio::time::Instant::now() + Duration::from_secs(wait);
    let signal = state.store().work_signal();
    let granted = loop {
        // Registered before the attempt, so that work arriving between an empty attempt and
        // the wait below still ends the wait.
        let woken = signal.notified();
        tokio::pin!(woken);
        woken.as_mut().enable();
        let granted = state
            .store()
            .lease_scoped(&holder, &name, req.max_points as usize, seconds, scope)
            .await?;
        let now = tokio::time::Instant::now();
        if granted.is_some() || now >= deadline {
            break granted;
        }
        // The store signals new work in this process (a job created, resumed or retried,
        // points released, requeued or freed in a chain, expired leases requeued by the
        // reaper): a parked request tries again only then, and an attempt that cannot find
        // anything new answers from memory (Store::lease_scoped), so thousands of parked
        // requests cost nothing while nothing changes.
        tokio::select! {
            () = &mut woken => {}
            () = tokio::time::sleep_until(deadline) => {}
            () = state.stopping() => break None,
        }
    };
    let Some(lease) = granted else {
        return Ok(StatusCode::NO_CONTENT.into_response());
    };
    tracing::debug!(
        worker = %name,
        job = lease.job_id,
        points = lease.indices.len(),
        "lease granted"
    );
    let spec = serde_json::to_value(&*lease.spec).map_err(|e| ApiError::Internal(e.into()))?;
    Ok(Json(LeaseResponse {
        token: lease.token,
        job_id: lease.job_id.to_string(),
        spec,
        segments: rotorsweep_lease::wire::WireSegment::of(&lease.segments),
        indices: lease.indices,
        lease_seconds: seconds,
    })
    .into_response())
}

/// POST /api/v1/leases/{token}/renew: extends the lease by the length it was granted;
/// `{"renewed": false}` once it holds no point any more.
async fn renew(
    _caller: Caller,
    State(state): State<AppState>,
    HeldLease(lease): HeldLease,
    JsonText(body): JsonText,
) -> Result<Json<RenewResponse>, ApiError> {
    check_job(&lease, body.as_bytes())?;
    let renewed = state.store().renew(&lease, lease.seconds).await?;
    Ok(Json(RenewResponse { renewed }))
}

/// POST /api/v1/leases/{token}/complete: stores the reported points whose lease still holds.
///
/// The lease is found (for this caller) before the body is read; the body is then read up to
/// the bound its lease implies (`max_report_bytes`: a body far larger than its lease is a 400
/// without being parsed), under a share of the report budget so that concurrent large reports
/// queue instead of filling memory, and parsed off the async threads. A report that does not
/// match its lease (`CompleteRequest::outcomes_for`) is a 400 and stores nothing.
async fn complete(
    CallerToken(identity): CallerToken,
    State(state): State<AppState>,
    HeldLease(lease): HeldLease,
    params: Params,
    headers: HeaderMap,
    body: Body,
) -> Result<Response, ApiError> {
    if lease.indices.is_empty() {
        // Every point of it was reported already: a repeated report stores nothing.
        return Ok(Json(CompleteResponse { stored: 0 }).into_response());
    }
    let content_type = headers.get(CONTENT_TYPE).and_then(|v| v.to_str().ok());
    // The binary form names its job in the query (a JSON report, in its body).
    let chunk_job = match content_type {
        Some(t) if is_json(t) => None,
        Some(t) if media_essence(t) == CHUNK_MEDIA_TYPE => Some(
            params
                .text("job_id")
                .ok_or_else(|| ApiError::BadRequest {
                    code: "invalid_parameter",
                    message: format!("a report of type {CHUNK_MEDIA_TYPE} names its job_id"),
                    field: Some("job_id".into()),
                })?
                .to_owned(),
        ),
        _ => return Err(ApiError::UnsupportedMediaType),
    };
    let points = lease.indices.len().max(1);
    let limit = match chunk_job {
        None => max_report_bytes(&lease.spec, points),
        Some(_) => max_chunk_report_bytes(&lease.spec, points),
    }
    .min(MAX_REPORT_BYTES);
    let mib = u32::try_from(limit.div_ceil(1 << 20))
        .unwrap_or(u32::MAX)
        .clamp(1, REPORT_BUDGET_MIB);
    let _budget = state
        .report_budget()
        .acquire_many(mib)
        .await
        .map_err(|e| ApiError::Internal(e.into()))?;
    let too_large = || ApiError::BadRequest {
        code: "report_too_large",
        message: format!(
            "a report of this lease ({} points) has at most {limit} bytes",
            lease.indices.len()
        ),
        field: None,
    };
    // A declared length past the bound is refused before a byte is read.
    let declared = headers
        .get(axum::http::header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit as u64) {
        return Err(too_large());
    }
    let mut bytes = Vec::with_capacity(declared.map_or(0, |n| n as usize));
    let mut stream = body.into_data_stream();
    while let Some(chunk) = stream.next().await {
        let chunk = chunk.map_err(|e| ApiError::BadRequest {
            code: "invalid_body",
            message: format!("could not read the body: {e}"),
            field: None,
        })?;
        if bytes.len() + chunk.len() > limit {
            return Err(too_large());
        }
        bytes.extend_from_slice(&chunk);
    }
    let (lease, outcomes) = tokio::task::spawn_blocking(move || {
        let outcomes = match chunk_job {
            None => parse::<CompleteRequest>(&bytes)?.outcomes_for(&lease),
            Some(job_id) => chunk_outcomes_for(&bytes, &job_id, &lease),
        }
        .map_err(|e| ApiError::BadRequest {
            code: "report_mismatch",
            message: e.message,
            field: Some(e.field),
        })?;
        Ok::<_, ApiError>((lease, outcomes))
    })
    .await
    .map_err(|e| ApiError::Internal(e.into()))??;
    let (lease, outcomes, reporter) =
        spot_check(&state, &identity, &headers, lease, outcomes).await?;
    let done = state
        .store()
        .complete_reported(&lease, &outcomes, Some(&reporter))
        .await?;
    if done.errors_refused > 0 {
        tracing::warn!(
            job = lease.job_id,
            token = identity.token_id,
            user = %identity.user.name,
            refused = done.errors_refused,
            "error reports past the lease's budget: points given back"
        );
        state
            .store()
            .record_audit(
                Some(&identity.user),
                AuditAction::ErrorsRefused,
                &format!("job {}", lease.job_id),
                &format!(
                    "token {}: {} error reports past the budget of {} a lease; their points \
                     went back to the queue without an attempt",
                    identity.token_id,
                    done.errors_refused,
                    rotorsweep_store::MAX_ERRORS_PER_LEASE
                ),
            )
            .await?;
    }
    Ok(Json(CompleteResponse {
        stored: done.stored as u64,
    })
    .into_response())
}

/// Recomputes the report's chosen points (crate::verify) on a blocking thread, before the
/// store's writer is taken, at `--verify-fraction` when the job is another user's (a pool
/// worker's report) or `--verify-own-fraction` when it is the reporter's own, and hands the
/// report back with its [`Reporter`] (the verified indices) when they agree. On a mismatch
/// nothing of the report is stored: the user is caught (`Store::reject_reporter`: worker
/// tokens disabled, unverified results everywhere queued again, leases ended), the failure is
/// counted and audited (actor: the token's user), and the answer is a 403
/// `verification_failed`.
async fn spot_check(
    state: &AppState,
    identity: &Identity,
    headers: &HeaderMap,
    lease: Lease,
    outcomes: Vec<(u64, PointOutcome)>,
) -> Result<(Lease, Vec<(u64, PointOutcome)>, Reporter), ApiError> {
    let mut reporter = Reporter {
        user_id: identity.user.id,
        user: identity.user.name.clone(),
        verified: Default::default(),
    };
    let has_errors = outcomes
        .iter()
        .any(|(_, o)| matches!(o, PointOutcome::Error(_)));
    // Nothing to check at all (both fractions 0, no error to confirm): no read on the report's
    // path beyond the store's own.
    if state.verify_fraction() <= 0.0 && state.verify_own_fraction() <= 0.0 && !has_errors {
        return Ok((lease, outcomes, reporter));
    }
    let owner_id = state.store().job(lease.job_id).await?.owner_id;
    let own = owner_id == identity.user.id;
    let fraction = if own {
        state.verify_own_fraction()
    } else {
        state.verify_fraction()
    };
    // Errors of another user's points that would fail them for good are checked whatever the
    // fraction: a worker must not be able to fail a colleague's points by claiming errors.
    let mut final_errors = std::collections::HashSet::new();
    if !own {
        for (index, outcome) in &outcomes {
            if matches!(outcome, PointOutcome::Error(_)) {
                let attempts = state
                    .store()
                    .point_attempts(lease.job_id, *index)
                    .await?
                    .unwrap_or(0);
                if attempts >= state.store().max_attempts() {
                    final_errors.insert(*index);
                }
            }
        }
    }
    if fraction <= 0.0 && final_errors.is_empty() {
        return Ok((lease, outcomes, reporter));
    }
    // A chain point whose predecessor is not in this report starts from the state the
    // predecessor stored (the start of its lease segment).
    let mut stored_starts = std::collections::HashMap::new();
    let reported: std::collections::HashSet<u64> = outcomes.iter().map(|(i, _)| *i).collect();
    for (index, _) in &outcomes {
        let Some(before) = crate::verify::chain_predecessor(&lease, *index) else {
            continue;
        };
        if reported.contains(&before) {
            continue;
        }
        if let Some((rotorsweep_store::PointState::Done, end)) =
            state.store().point_end_state(lease.job_id, before).await?
        {
            stored_starts.insert(*index, end.map(std::sync::Arc::<[u8]>::from));
        }
    }
    let limits = *state.limits();
    let secret = state.store().verify_secret().to_vec();
    let (lease, outcomes, found) = tokio::task::spawn_blocking(move || {
        let found = check_report(
            &secret,
            &lease,
            &outcomes,
            fraction,
            &final_errors,
            &stored_starts,
            &limits,
        );
        (lease, outcomes, found)
    })
    .await
    .map_err(|e| ApiError::Internal(e.into()))?;
    let compared = found.verified.len() as u64 + u64::from(found.mismatch.is_some());
    state
        .verify_counters()
        .add(compared, u64::from(found.mismatch.is_some()));
    let Some(index) = found.mismatch else {
        reporter.verified = found.verified.into_iter().collect();
        return Ok((lease, outcomes, reporter));
    };
    let token = headers
        .get(AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(bearer_token)
        .ok_or(ApiError::Unauthorized)?;
    let caught = state
        .store()
        .reject_reporter(identity.user.id, &rotorsweep_store::token_hash(token))
        .await?;
    let detail = format!(
        "job {}, index {index}, token {}: the reported result differs from the server's \
         recomputation; {} worker tokens disabled, {} points in {} jobs queued again",
        lease.job_id, identity.token_id, caught.tokens, caught.requeued, caught.jobs
    );
    tracing::warn!(
        job = lease.job_id,
        index,
        token = identity.token_id,
        user = %identity.user.name,
        requeued = caught.requeued,
        "verification failed: the user's worker tokens are disabled"
    );
    state
        .store()
        .record_audit(
            Some(&identity.user),
            AuditAction::VerificationFailed,
            &format!("job {}", lease.job_id),
            &detail,
        )
        .await?;
    Err(ApiError::VerificationFailed(format!(
        "the result of point {index} differs from the server's recomputation: this token and \
         every worker token of {} are disabled, and their unverified results are queued again",
        identity.user.name
    )))
}

/// POST /api/v1/leases/{token}/release: the lease's unreported points go back to the queue,
/// their attempt given back (a release is not a failed attempt).
async fn release(
    _caller: Caller,
    State(state): State<AppState>,
    HeldLease(lease): HeldLease,
    JsonText(body): JsonText,
) -> Result<StatusCode, ApiError> {
    check_job(&lease, body.as_bytes())?;
    state.store().release(&lease).await?;
    Ok(StatusCode::NO_CONTENT)
}
