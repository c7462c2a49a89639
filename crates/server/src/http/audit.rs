//! The audit log: `GET /api/v1/audit` for admins, and [`record`], which every audited handler
//! calls after its change succeeded.

use axum::extract::State;
use axum::http::Method;
use axum::Json;
use rotorsweep_store::{AuditAction, AuditEntry, AuditFilter};
use serde_json::{json, Value};

use super::Route;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::Params;
use crate::state::AppState;

pub(super) fn routes() -> Vec<Route> {
    vec![Route::new(Method::GET, "/api/v1/audit", list)]
}

/// Appends an audit entry for a change that has been made. A failure to record is logged, not
/// answered: the change itself stands, and failing the request would make the client retry a
/// change that already happened.
pub(crate) async fn record(
    state: &AppState,
    caller: &Caller,
    action: AuditAction,
    target: &str,
    detail: &str,
) {
    if let Err(e) = state
        .store()
        .record_audit(Some(&caller.0), action, target, detail)
        .await
    {
        tracing::error!(error = %e, action = action.as_str(), target, "recording an audit entry failed");
    }
}

/// The API form of an entry.
pub(crate) fn entry_json(e: &AuditEntry) -> Value {
    json!({
        "id": e.id.to_string(),
        "at": e.at,
        "actor": e.actor,
        "action": e.action.as_str(),
        "target": e.target,
        "detail": e.detail,
    })
}

/// GET /api/v1/audit?actor=&action=&target=&since=&limit=&offset=: newest first.
async fn list(
    _admin: Caller,
    State(state): State<AppState>,
    params: Params,
) -> Result<Json<Value>, ApiError> {
    let action = match params.text("action") {
        None => None,
        Some(a) => Some(AuditAction::parse(a).ok_or_else(|| {
            let all: Vec<&str> = AuditAction::ALL.iter().map(|a| a.as_str()).collect();
            ApiError::invalid_parameter(
                "action",
                format!("action must be one of {}", all.join(", ")),
            )
        })?),
    };
    let page = params.page()?;
    let filter = AuditFilter {
        actor: params.text("actor").map(str::to_owned),
        action,
        target: params.text("target").map(str::to_owned),
        since: params.text("since").map(str::to_owned),
        before_id: None,
        limit: Some(page.fetch()),
        offset: Some(page.offset),
    };
    let mut entries = state.store().audit(&filter).await?;
    let next_offset = page.cut(&mut entries);
    Ok(Json(json!({
        "entries": entries.iter().map(entry_json).collect::<Vec<_>>(),
        "next_offset": next_offset,
    })))
}
