//! Jobs: submit, list, read, pause, resume, cancel, retry failed points, delete.

use axum::extract::State;
use axum::http::{header, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{AuditAction, JobAction, JobFilter, JobInfo, JobState};
use serde_json::{json, Value};

use super::Route;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::{JobId, JsonText, Params};
use crate::state::AppState;

/// The largest `limit` of a job listing with `spec=true` (a stored spec may be up to a
/// body's 1 MiB, so a page of them is bounded by this many).
pub(crate) const MAX_LIMIT_WITH_SPEC: u64 = 20;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::POST, "/api/v1/jobs", create),
        Route::new(Method::GET, "/api/v1/jobs", list),
        Route::new(Method::GET, "/api/v1/jobs/{id}", read),
        Route::new(Method::DELETE, "/api/v1/jobs/{id}", delete),
        Route::new(Method::POST, "/api/v1/jobs/{id}/pause", pause),
        Route::new(Method::POST, "/api/v1/jobs/{id}/resume", resume),
        Route::new(Method::POST, "/api/v1/jobs/{id}/cancel", cancel),
        Route::new(Method::POST, "/api/v1/jobs/{id}/retry", retry),
    ]
}

/// The job object of the API: the store's job with its spec.
pub(crate) fn job_json(job: &JobInfo, spec: &JobSpec) -> Value {
    let mut v = listed_job_json(job);
    v["spec"] = serde_json::to_value(spec).unwrap_or(Value::Null);
    // A refine job's rounds grow progress.total as the server inserts them; `cut_by_quota`
    // says a round was left out because it would have passed the owner's queued-points limit.
    if spec.refine().is_some() {
        v["refinement"] = json!({ "cut_by_quota": job.refinement_cut });
    }
    v
}

/// The job object of a listing without `spec=true`: the job's own fields, without its spec
/// (and so without `refinement`, which the spec decides).
fn listed_job_json(job: &JobInfo) -> Value {
    let p = &job.progress;
    json!({
        "id": job.id.to_string(),
        "name": job.name,
        "owner": job.owner,
        "state": job.state.as_str(),
        "progress": {
            "total": p.total,
            "done": p.done,
            "failed": p.failed,
            "running": p.running,
            "queued": p.queued,
            "cached": job.cached,
        },
        "created_at": job.created_at,
        "updated_at": job.updated_at,
        // The completion number of the latest result: a client holding a results.bin cursor
        // equal to it has everything.
        "result_seq": job.result_seq,
    })
}

/// The job object of a stored job, reading its spec.
async fn stored_job_json(state: &AppState, job: &JobInfo) -> Result<Value, ApiError> {
    let spec = state.store().job_spec(job.id).await?;
    Ok(job_json(job, &spec))
}

/// POST /api/v1/jobs: validates the spec against the ranges and every limit of the cost model
/// (400 with the field at fault) and queues every point.
async fn create(
    caller: Caller,
    State(state): State<AppState>,
    JsonText(body): JsonText,
) -> Result<Response, ApiError> {
    // A new job: its defaults (an analysis job converges) are written into the stored spec.
    let spec = JobSpec::parse_new_with_limits(&body, state.limits())?;
    let job = state
        .store()
        .create_job_within(&caller.0, &spec, &state.quota())
        .await?;
    tracing::info!(job = job.id, owner = %job.owner, points = job.progress.total, "job created");
    super::audit::record(
        &state,
        &caller,
        AuditAction::Submit,
        &format!("job {}", job.id),
        &format!("{} points", job.progress.total),
    )
    .await;
    let location = format!("/api/v1/jobs/{}", job.id);
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(job_json(&job, &spec)),
    )
        .into_response())
}

/// GET /api/v1/jobs?state=&owner=&limit=&offset=&spec=: newest first. Each job object without
/// its `spec` unless `spec=true` (a listing is polled by every open dashboard: its size must
/// follow the number of jobs, not what their specs hold), then at most
/// [`MAX_LIMIT_WITH_SPEC`] a page.
async fn list(State(state): State<AppState>, params: Params) -> Result<Json<Value>, ApiError> {
    let job_state = match params.text("state") {
        None => None,
        Some(s) => Some(JobState::parse(s).ok_or_else(|| {
            ApiError::invalid_parameter(
                "state",
                "state must be one of queued, running, paused, done, cancelled",
            )
        })?),
    };
    let with_spec = params.flag("spec", false)?;
    // With specs a page holds at most MAX_LIMIT_WITH_SPEC jobs whatever `limit` asks (a valid
    // limit is never refused: the answer's `next_offset` pages on).
    let mut page = params.page()?;
    if with_spec {
        page.limit = page.limit.min(MAX_LIMIT_WITH_SPEC);
    }
    let filter = JobFilter {
        state: job_state,
        owner: params.text("owner").map(str::to_owned),
        limit: Some(page.fetch()),
        offset: Some(page.offset),
    };
    let mut jobs = state.store().list_jobs(&filter).await?;
    let next_offset = page.cut(&mut jobs);
    let mut out = Vec::with_capacity(jobs.len());
    for job in &jobs {
        if !with_spec {
            out.push(listed_job_json(job));
            continue;
        }
        match stored_job_json(&state, job).await {
            Ok(v) => out.push(v),
            // Deleted between the listing and the spec read: leave it out.
            Err(ApiError::NotFound(_)) => {}
            Err(e) => return Err(e),
        }
    }
    Ok(Json(json!({ "jobs": out, "next_offset": next_offset })))
}

/// GET /api/v1/jobs/{id}.
///
/// Served from crate::job_reads while the database has not changed since the body was read:
/// a poll then costs no database read.
async fn read(State(state): State<AppState>, JobId(id): JobId) -> Result<Response, ApiError> {
    let reads = state.job_reads();
    let body = match reads.get(id) {
        Some(body) => body,
        None => {
            let version = reads.version();
            let job = state.store().job(id).await?;
            let value = stored_job_json(&state, &job).await?;
            let body = axum::body::Bytes::from(
                serde_json::to_vec(&value).map_err(|e| ApiError::Internal(e.into()))?,
            );
            reads.keep(id, version, body.clone());
            body
        }
    };
    Ok(([(header::CONTENT_TYPE, "application/json")], body).into_response())
}

/// The job after checking that the caller may change it (404, then 403).
async fn changeable(state: &AppState, caller: &Caller, id: i64) -> Result<JobInfo, ApiError> {
    let job = state.store().job(id).await?;
    caller.check_may_change(&job)?;
    Ok(job)
}

async fn act(
    caller: Caller,
    state: AppState,
    id: i64,
    action: JobAction,
) -> Result<Json<Value>, ApiError> {
    changeable(&state, &caller, id).await?;
    // A resume is held to the owner's limits in force now (Store::change_job_within).
    let job = state
        .store()
        .change_job_within(id, action, &state.quota())
        .await?;
    tracing::info!(job = id, ?action, by = %caller.0.name, "job changed");
    let audited = match action {
        JobAction::Pause => AuditAction::Pause,
        JobAction::Resume => AuditAction::Resume,
        JobAction::Cancel => AuditAction::Cancel,
    };
    super::audit::record(&state, &caller, audited, &format!("job {id}"), "").await;
    Ok(Json(stored_job_json(&state, &job).await?))
}

/// POST /api/v1/jobs/{id}/pause: queued/running -> paused (409 otherwise).
async fn pause(
    caller: Caller,
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<Json<Value>, ApiError> {
    act(caller, state, id, JobAction::Pause).await
}

/// POST /api/v1/jobs/{id}/resume: paused -> queued/running (409 otherwise; 429 past the
/// owner's limits).
async fn resume(
    caller: Caller,
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<Json<Value>, ApiError> {
    act(caller, state, id, JobAction::Resume).await
}

/// POST /api/v1/jobs/{id}/cancel: queued/running/paused -> cancelled (409 otherwise).
async fn cancel(
    caller: Caller,
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<Json<Value>, ApiError> {
    act(caller, state, id, JobAction::Cancel).await
}

/// POST /api/v1/jobs/{id}/retry: re-queues the failed points (409 if none failed; 429 past
/// the owner's limits, nothing re-queued).
async fn retry(
    caller: Caller,
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<Json<Value>, ApiError> {
    changeable(&state, &caller, id).await?;
    // The points it queues again count against the owner's limits like a submission's.
    let job = state
        .store()
        .retry_failed_within(id, &state.quota())
        .await?;
    tracing::info!(job = id, by = %caller.0.name, "failed points re-queued");
    super::audit::record(
        &state,
        &caller,
        AuditAction::Retry,
        &format!("job {id}"),
        &format!("{} points queued now", job.progress.queued),
    )
    .await;
    Ok(Json(stored_job_json(&state, &job).await?))
}

/// DELETE /api/v1/jobs/{id}: the job and its points; 204.
async fn delete(
    caller: Caller,
    State(state): State<AppState>,
    JobId(id): JobId,
) -> Result<StatusCode, ApiError> {
    let job = changeable(&state, &caller, id).await?;
    state.store().delete_job(id).await?;
    tracing::info!(job = id, by = %caller.0.name, "job deleted");
    super::audit::record(
        &state,
        &caller,
        AuditAction::Delete,
        &format!("job {id}"),
        &format!("owner {}", job.owner),
    )
    .await;
    Ok(StatusCode::NO_CONTENT)
}
