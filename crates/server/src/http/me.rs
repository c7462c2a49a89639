//! GET /api/v1/me: who the token belongs to, so that a client (the dashboard) can show only the
//! actions its user may take. The server still checks every change itself.

use axum::http::Method;
use axum::Json;
use serde_json::{json, Value};

use super::Route;
use crate::auth::Caller;

pub(super) fn routes() -> Vec<Route> {
    vec![Route::new(Method::GET, "/api/v1/me", me)]
}

/// GET /api/v1/me: `{"name", "admin"}`.
async fn me(caller: Caller) -> Json<Value> {
    Json(json!({ "name": caller.0.name, "admin": caller.0.admin }))
}
