//! Liveness and metrics. Both are public (no token), as monitoring expects: /healthz for load
//! balancers and orchestrators, /metrics for a Prometheus scraper. Neither reveals a job's
//! content, only counts. The spot-check counters are shown only to a caller with an admin's
//! token: a worker that watched them move could tell which of its reports were checked.

use std::fmt::Write;

use axum::extract::State;
use axum::http::{header, Method};
use axum::response::IntoResponse;
use axum::Json;
use serde_json::{json, Value};

use super::Route;
use crate::error::ApiError;
use crate::state::AppState;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::GET, "/healthz", healthz),
        Route::new(Method::GET, "/metrics", metrics),
    ]
}

/// GET /healthz: 200 while the process serves.
async fn healthz() -> Json<Value> {
    Json(json!({ "status": "ok" }))
}

/// One metric in the Prometheus text format (version 0.0.4).
fn metric(out: &mut String, name: &str, kind: &str, help: &str, value: impl std::fmt::Display) {
    // Writing to a String cannot fail.
    let _ = writeln!(
        out,
        "# HELP {name} {help}\n# TYPE {name} {kind}\n{name} {value}"
    );
}

/// GET /metrics: queue depth and point counts from the database, compute-time counters from the
/// in-process worker pool.
async fn metrics(
    State(state): State<AppState>,
    headers: axum::http::HeaderMap,
) -> Result<impl IntoResponse, ApiError> {
    let q = state.store().metrics().await?;
    let c = state.compute_stats();
    let mut out = String::new();
    metric(
        &mut out,
        "rotorsweep_queue_depth",
        "gauge",
        "Points queued in jobs that can run (not paused or cancelled).",
        q.queued,
    );
    metric(
        &mut out,
        "rotorsweep_points_running",
        "gauge",
        "Points under a lease.",
        q.running,
    );
    metric(
        &mut out,
        "rotorsweep_points_done",
        "gauge",
        "Points with a result (ok or diverged), over all jobs.",
        q.done,
    );
    metric(
        &mut out,
        "rotorsweep_points_failed",
        "gauge",
        "Points that used up their retries, over all jobs.",
        q.failed,
    );
    metric(
        &mut out,
        "rotorsweep_cache_hits_total",
        "counter",
        "Points new jobs took from the shared result cache since start.",
        q.cache_hits,
    );
    metric(
        &mut out,
        "rotorsweep_cache_misses_total",
        "counter",
        "Points new jobs found no cached result for (queued to compute) since start.",
        q.cache_misses,
    );
    metric(
        &mut out,
        "rotorsweep_workers",
        "gauge",
        "In-process workers of this server.",
        c.workers,
    );
    metric(
        &mut out,
        "rotorsweep_point_compute_seconds_total",
        "counter",
        "Compute time of the points the in-process workers computed since start.",
        c.compute_time.as_secs_f64(),
    );
    metric(
        &mut out,
        "rotorsweep_point_compute_count",
        "counter",
        "Points the in-process workers computed (with a result) since start.",
        c.points,
    );
    metric(
        &mut out,
        "rotorsweep_batches_total",
        "counter",
        "Batches the in-process workers computed since start.",
        c.batches,
    );
    let a = state.analysis_cache();
    metric(
        &mut out,
        "rotorsweep_analysis_cache_hits_total",
        "counter",
        "Analysis answers (/attractors, /basins, /boundaries, /branches) served from the cache since start.",
        a.hits(),
    );
    metric(
        &mut out,
        "rotorsweep_analysis_cache_misses_total",
        "counter",
        "Analysis answers computed (not in the cache) since start.",
        a.misses(),
    );
    if is_admin(&state, &headers).await {
        verify_metrics(&mut out, &state);
    }
    Ok((
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        out,
    ))
}

/// Whether the request carries a valid admin token of role user (a bad or missing one is no
/// error on this public route: it just sees the public counters).
async fn is_admin(state: &AppState, headers: &axum::http::HeaderMap) -> bool {
    let Some(token) = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(crate::auth::bearer_token)
    else {
        return false;
    };
    matches!(
        state.auth_cache().verify(state.store(), token).await,
        Ok(Some(identity)) if identity.user.admin && identity.role == rotorsweep_store::TokenRole::User
    )
}

/// The spot-check counters (admins only).
fn verify_metrics(out: &mut String, state: &AppState) {
    let v = state.verify_counters();
    metric(
        out,
        "rotorsweep_verification_checks_total",
        "counter",
        "Results of remote workers recomputed and compared bitwise since start (--verify-fraction).",
        v.checks(),
    );
    metric(
        out,
        "rotorsweep_verification_failures_total",
        "counter",
        "Recomputed results that differed from the reported ones since start (each caught its user).",
        v.failures(),
    );
}
