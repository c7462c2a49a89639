//! PUT /api/v1/tokens/{id}/pool: an admin makes a worker token a pool token (it leases the
//! points of every user's jobs, its results for others spot-checked at `--verify-fraction`), or
//! an ordinary worker token again. Who computes whose points is the lab's decision, taken here.

use axum::extract::{Path, State};
use axum::http::Method;
use axum::Json;
use rotorsweep_store::{AuditAction, StoreError};
use serde::Deserialize;
use serde_json::Value;

use super::tokens::token_json;
use super::users::parse_body;
use super::Route;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::{parse_decimal, JsonText};
use crate::state::AppState;

pub(super) fn routes() -> Vec<Route> {
    vec![Route::new(
        Method::PUT,
        "/api/v1/tokens/{id}/pool",
        set_pool,
    )]
}

/// The body: `{"pool": true}` or `{"pool": false}`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PoolBody {
    pool: bool,
}

/// 200 with the token's listing; 404 for no such token, 409 for a token that is not a worker
/// token. Admin only (the route's `x-access`).
async fn set_pool(
    caller: Caller,
    State(state): State<AppState>,
    Path(id): Path<String>,
    JsonText(body): JsonText,
) -> Result<Json<Value>, ApiError> {
    let no_token = || ApiError::NotFound("no token with that id".into());
    let id = parse_decimal(&id)
        .and_then(|v| i64::try_from(v).ok())
        .ok_or_else(no_token)?;
    let req: PoolBody = parse_body(&body)?;
    let info = match state.store().set_token_pool(id, req.pool).await {
        Err(StoreError::NotFound) => return Err(no_token()),
        other => other?,
    };
    super::audit::record(
        &state,
        &caller,
        AuditAction::TokenPool,
        &format!("token {id}"),
        &format!(
            "{} of {}: {}",
            info.name,
            info.user,
            if info.pool { "pool" } else { "not pool" }
        ),
    )
    .await;
    Ok(Json(token_json(&info)))
}
