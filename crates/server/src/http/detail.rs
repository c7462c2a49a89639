//! Per-point detail recomputed on demand (ARCHITECTURE.md: a point costs milliseconds, so
//! trajectories and spectra are not stored): the phase trajectory over the kept window and the
//! power spectrum of X(T). The kernel runs on tokio's blocking threads, never on the async ones.

use axum::extract::State;
use axum::http::Method;
use axum::Json;
use rotorsweep_kernel::{power_spectrum, trajectory, Operator, PointParams, Status};
use rotorsweep_spec::output::params_json;
use serde_json::{json, Value};

use super::Route;
use crate::error::ApiError;
use crate::extract::{JobPoint, Params};
use crate::state::AppState;

/// The most rows a trajectory answer may hold (a larger one needs a larger stride): about 10 MB
/// of JSON.
pub(crate) const MAX_TRAJECTORY_ROWS: u64 = 200_000;
/// The largest `stride`.
pub(crate) const MAX_STRIDE: u64 = 1_000_000;
/// The default `max_order` of a spectrum (the paper reads peaks up to 1x; 3x shows harmonics).
pub(crate) const DEFAULT_MAX_ORDER: f64 = 3.0;
/// The largest `max_order`.
pub(crate) const MAX_MAX_ORDER: f64 = 1000.0;
/// The most work ([`detail_work`]) one on-demand recomputation may take: a few seconds. The
/// paper's point is about 6e6, a full-memory GL point of the paper's numerics about 6e9.
pub(crate) const MAX_DETAIL_WORK: f64 = 1e10;

/// A rough count of the multiply-adds of recomputing `p`: steps times the operator's cost per
/// step (a CFE filter of order n: a few n; GL: its memory, the whole history if unbounded),
/// twice with the Lyapunov exponent (a second trajectory).
pub(crate) fn detail_work(p: &PointParams) -> f64 {
    let steps = p.numerics.total_steps() as f64;
    let per_step = match p.numerics.operator {
        Operator::CfeEuler { order } => 4.0 * order as f64 + 40.0,
        Operator::Gl { memory } => {
            let history = memory.map_or(steps / 2.0, |m| (m as f64).min(steps));
            2.0 * history + 40.0
        }
    };
    let trajectories = if p.lyapunov.is_some() { 2.0 } else { 1.0 };
    steps * per_step * trajectories
}

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/points/{index}/trajectory",
            trajectory_of,
        ),
        Route::new(
            Method::GET,
            "/api/v1/jobs/{id}/points/{index}/spectrum",
            spectrum_of,
        ),
    ]
}

/// The parameters of point `index` of job `id` (404 for either).
pub(super) async fn point_params(
    state: &AppState,
    id: i64,
    index: u64,
) -> Result<PointParams, ApiError> {
    let spec = state.store().job_spec(id).await?;
    if index >= spec.point_count() as u64 {
        return Err(ApiError::NotFound(format!(
            "job {id} has {} points; there is no point {index}",
            spec.point_count()
        )));
    }
    let p = spec.point(index as usize);
    if detail_work(&p) > MAX_DETAIL_WORK {
        return Err(ApiError::BadRequest {
            code: "too_expensive",
            message: format!(
                "point {index} of job {id} costs too much to recompute on demand \
                 ({} steps of the {} operator)",
                p.numerics.total_steps(),
                match p.numerics.operator {
                    Operator::CfeEuler { .. } => "cfe-euler",
                    Operator::Gl { .. } => "gl",
                }
            ),
            field: Some("numerics".into()),
        });
    }
    Ok(p)
}

/// Runs `f` on a blocking thread once a detail permit is free.
pub(super) async fn compute<T: Send + 'static>(
    state: &AppState,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, ApiError> {
    let _permit = state
        .detail_permits()
        .acquire()
        .await
        .map_err(|_| ApiError::Unavailable("the server is shutting down".into()))?;
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ApiError::Internal(anyhow::anyhow!("detail computation failed: {e}")))
}

fn status_str(status: Status) -> &'static str {
    match status {
        Status::Ok => "ok",
        Status::Diverged { .. } => "diverged",
    }
}

/// The kept window's step count.
fn kept_steps(p: &PointParams) -> u64 {
    p.numerics.keep as u64 * p.numerics.steps_per_period as u64
}

/// GET /api/v1/jobs/{id}/points/{index}/trajectory?stride=N: (T, X, X', Y, Y') at every N-th
/// step of the kept window (of the steps reached, if the point diverged).
async fn trajectory_of(
    State(state): State<AppState>,
    JobPoint(id, index): JobPoint,
    params: Params,
) -> Result<Json<Value>, ApiError> {
    let stride = params.int("stride", 1, 1, MAX_STRIDE)?;
    let p = point_params(&state, id, index).await?;
    let rows = kept_steps(&p).div_ceil(stride);
    if rows > MAX_TRAJECTORY_ROWS {
        return Err(ApiError::out_of_range(
            "stride",
            format!(
                "stride {stride} gives {rows} rows, more than {MAX_TRAJECTORY_ROWS}; \
                 use a stride of at least {}",
                kept_steps(&p).div_ceil(MAX_TRAJECTORY_ROWS)
            ),
        ));
    }
    let (tr, result) = compute(&state, move || trajectory(&p, stride as usize)).await?;
    Ok(Json(json!({
        "index": index,
        "stride": stride,
        "params": params_json(&p),
        "status": status_str(result.status),
        "regime": result.regime.kind.label(),
        "t": tr.t,
        "x": tr.x,
        "xdot": tr.xdot,
        "y": tr.y,
        "ydot": tr.ydot,
    })))
}

/// GET /api/v1/jobs/{id}/points/{index}/spectrum?max_order=3&stride=1: the power spectrum of
/// X(T) over the kept window, frequencies in multiples of the rotation frequency. The stride
/// must divide steps_per_period so that the samples stay evenly spaced in whole periods.
async fn spectrum_of(
    State(state): State<AppState>,
    JobPoint(id, index): JobPoint,
    params: Params,
) -> Result<Json<Value>, ApiError> {
    let max_order = params.number("max_order", DEFAULT_MAX_ORDER, 0.0, MAX_MAX_ORDER)?;
    let stride = params.int("stride", 1, 1, MAX_STRIDE)?;
    let p = point_params(&state, id, index).await?;
    let n = p.numerics.steps_per_period as u64;
    if !n.is_multiple_of(stride) {
        return Err(ApiError::out_of_range(
            "stride",
            format!("stride must divide steps_per_period ({n}); {stride} does not"),
        ));
    }
    let per_period = (n / stride) as usize;
    let (spectrum, result) = compute(&state, move || {
        let (tr, result) = trajectory(&p, stride as usize);
        (power_spectrum(&tr.x, per_period, max_order), result)
    })
    .await?;
    let peaks: Vec<Value> = spectrum
        .peaks
        .iter()
        .map(|pk| json!({ "order": pk.order, "power": pk.power }))
        .collect();
    Ok(Json(json!({
        "index": index,
        "stride": stride,
        "max_order": max_order,
        "params": params_json(&p),
        "status": status_str(result.status),
        "regime": result.regime.kind.label(),
        "order": spectrum.order,
        "power": spectrum.power,
        "peaks": peaks,
    })))
}
