//! Per-point detail recomputed on demand (docs/architecture.md: a point costs milliseconds, so
//! trajectories and spectra are not stored): the phase trajectory over the kept window and the
//! power spectrum of X(T). The kernel runs on tokio's blocking threads, never on the async ones.
//! A continuation chain's point is recomputed from the state its run started in ([`detail_point`]).

use axum::extract::State;
use axum::http::Method;
use axum::Json;
use rotorsweep_kernel::{
    power_spectrum, trajectory_from, ContinuationState, PointParams, PointResult, Status,
    Trajectory,
};
use rotorsweep_spec::output::params_json;
use rotorsweep_spec::SpecError;
use rotorsweep_store::PointState;
use serde_json::{json, Value};

use super::Route;
use crate::error::ApiError;
use crate::extract::{JobPoint, Params};
use crate::state::AppState;

/// The largest `stride`.
pub(crate) const MAX_STRIDE: u64 = 1_000_000;
/// The default `max_order` of a spectrum (the paper reads peaks up to 1x; 3x shows harmonics).
pub(crate) const DEFAULT_MAX_ORDER: f64 = 3.0;
/// The largest `max_order`.
pub(crate) const MAX_MAX_ORDER: f64 = 1000.0;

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

/// A point to recompute on demand: its parameters and the state its run starts from.
pub(super) struct DetailPoint {
    /// The point's parameters, as the spec expands them.
    pub(super) params: PointParams,
    /// None: the point's own initial conditions with zero histories (every point of a job
    /// without continuation, the first point of a chain, and a chain point whose predecessor
    /// diverged or failed); else its chain predecessor's stored end state.
    pub(super) start: Option<ContinuationState>,
}

impl DetailPoint {
    /// The trajectory and result of the point's run ([`trajectory_from`]): bitwise the run
    /// that computed the stored result.
    pub(super) fn trajectory(&self, stride: usize) -> Result<(Trajectory, PointResult), ApiError> {
        trajectory_from(&self.params, stride, self.start.as_ref()).map_err(|e| {
            // The worker refused the same state, so the point itself failed: nothing to show.
            ApiError::Conflict(format!(
                "the point's start state (its chain predecessor's end state) is refused: {e}"
            ))
        })
    }
}

/// Point `index` of job `id` as its run started (404 for either). A continuation chain's
/// point starts where the worker started it (the store's queue, `leasable_segments`): from
/// its predecessor's stored end state, or from its own initial conditions after a predecessor
/// that diverged or failed; while the predecessor has not finished, the start is not known,
/// and the answer is 409 `predecessor_pending` rather than an orbit from rest, which would be
/// another orbit.
pub(super) async fn detail_point(
    state: &AppState,
    id: i64,
    index: u64,
) -> Result<DetailPoint, ApiError> {
    let spec = state.store().job_spec(id).await?;
    // A refine job's points number on past the grid's (max_index), but only those its rounds
    // inserted are points of the job.
    let refined = index >= spec.point_count() as u64
        && index < spec.max_index()
        && state.store().point_end_state(id, index).await?.is_some();
    if index >= spec.point_count() as u64 && !refined {
        return Err(ApiError::NotFound(format!(
            "job {id} has {} grid points and no refined point {index}",
            spec.point_count()
        )));
    }
    let params = spec.point(index as usize);
    let start = match spec.chain_of(index) {
        Some((chain, position)) if position > 0 => {
            let predecessor = spec.chain(chain)[position as usize - 1];
            chain_start(state, id, index, predecessor).await?
        }
        _ => None,
    };
    Ok(DetailPoint { params, start })
}

/// The start state of point `index`, whose chain predecessor is `predecessor`.
async fn chain_start(
    state: &AppState,
    id: i64,
    index: u64,
    predecessor: u64,
) -> Result<Option<ContinuationState>, ApiError> {
    let stored = state.store().point_end_state(id, predecessor).await?;
    match stored {
        Some((PointState::Done, Some(bytes))) => ContinuationState::from_bytes(&bytes)
            .map(Some)
            .map_err(|e| {
                ApiError::Conflict(format!(
                    "point {predecessor} of job {id} stored an end state that does not \
                     decode ({e}): point {index} cannot start from it"
                ))
            }),
        // Diverged (a done point without an end state) or failed: the chain starts again
        // from the point's own initial conditions, as the kernel's compute_chain does.
        Some((PointState::Done, None)) | Some((PointState::Failed, _)) => Ok(None),
        Some((PointState::Queued | PointState::Running, _)) | None => Err(ApiError::Unsuitable {
            code: "predecessor_pending",
            message: format!(
                "point {index} of job {id} continues from point {predecessor}, which has \
                     not finished yet: its start state is not known"
            ),
        }),
    }
}

/// A computation the limits refuse: `out_of_range` on `stride` when a larger stride would do,
/// else `too_expensive` (the point itself costs too much to recompute on demand).
fn refused(e: SpecError) -> ApiError {
    match e.field.as_deref() {
        Some("stride") => ApiError::out_of_range("stride", e.message),
        _ => ApiError::BadRequest {
            code: "too_expensive",
            message: e.message,
            field: e.field,
        },
    }
}

/// Runs `f` on a thread of its own once a detail permit is free.
///
/// The permit moves into that thread and is freed when the computation ends, not when the
/// client goes away: a client that disconnects drops this future, but the computation (which
/// the cost model bounded before it started) still holds its permit until it finishes, so that
/// disconnecting and asking again cannot pile up computations. A plain thread rather than
/// tokio's blocking pool: a runtime that shuts down waits for its blocking tasks, and shutdown
/// must not wait for a computation past its grace period.
pub(super) async fn compute<T: Send + 'static>(
    state: &AppState,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, ApiError> {
    let permit = state
        .detail_permits()
        .acquire_owned()
        .await
        .map_err(|_| ApiError::Unavailable("the server is shutting down".into()))?;
    let (tx, rx) = tokio::sync::oneshot::channel();
    std::thread::Builder::new()
        .name("rotorsweep-detail".into())
        .spawn(move || {
            let out = f();
            drop(permit);
            // The client may have gone: nobody to answer.
            let _ = tx.send(out);
        })
        .map_err(|e| ApiError::Unavailable(format!("cannot start the computation: {e}")))?;
    rx.await.map_err(|_| {
        ApiError::Internal(anyhow::anyhow!(
            "detail computation failed (its thread panicked)"
        ))
    })
}

fn status_str(status: Status) -> &'static str {
    match status {
        Status::Ok => "ok",
        Status::Diverged { .. } => "diverged",
    }
}

/// GET /api/v1/jobs/{id}/points/{index}/trajectory?stride=N: (T, X, X', Y, Y') at every N-th
/// step of the kept window (of the steps reached, if the point diverged).
async fn trajectory_of(
    State(state): State<AppState>,
    JobPoint(id, index): JobPoint,
    params: Params,
) -> Result<Json<Value>, ApiError> {
    let stride = params.int("stride", 1, 1, MAX_STRIDE)?;
    let point = detail_point(&state, id, index).await?;
    let p = point.params;
    // Rows, memory and work, before anything runs (the kernel's cost model).
    state
        .limits()
        .check_trajectory(&p, stride)
        .map_err(refused)?;
    let (tr, result) = compute(&state, move || point.trajectory(stride as usize)).await??;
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
    let point = detail_point(&state, id, index).await?;
    let p = point.params;
    let n = p.numerics.steps_per_period as u64;
    if !n.is_multiple_of(stride) {
        return Err(ApiError::out_of_range(
            "stride",
            format!("stride must divide steps_per_period ({n}); {stride} does not"),
        ));
    }
    let per_period = (n / stride) as usize;
    // FFT length, memory and work, before anything runs (the kernel's cost model).
    state.limits().check_spectrum(&p, stride).map_err(refused)?;
    let (spectrum, result) = compute(&state, move || {
        let (tr, result) = point.trajectory(stride as usize)?;
        Ok::<_, ApiError>((power_spectrum(&tr.x, per_period, max_order), result))
    })
    .await??;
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
