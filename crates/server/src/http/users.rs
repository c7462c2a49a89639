//! Users, for admins: list, create (with a first token), disable, enable.

use axum::extract::{Path, State};
use axum::http::{header, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use rotorsweep_store::{valid_name, AuditAction, StoreError, UserInfo, MAX_NAME_CHARS};
use serde::Deserialize;
use serde_json::{json, Value};

use super::Route;
use crate::auth::Caller;
use crate::error::ApiError;
use crate::extract::JsonText;
use crate::state::AppState;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::GET, "/api/v1/users", list),
        Route::new(Method::POST, "/api/v1/users", create),
        Route::new(Method::POST, "/api/v1/users/{name}/disable", disable),
        Route::new(Method::POST, "/api/v1/users/{name}/enable", enable),
    ]
}

/// The API form of a user.
pub(crate) fn user_json(u: &UserInfo) -> Value {
    json!({
        "id": u.user.id.to_string(),
        "name": u.user.name,
        "role": if u.user.admin { "admin" } else { "member" },
        "created_at": u.created_at,
        "disabled_at": u.disabled_at,
        "caught_at": u.caught_at,
    })
}

/// A JSON object body of type `T`; one that does not fit is a 400 `invalid_json`. The body
/// must be an object: serde's derived structs would also take an array of the fields in order.
pub(crate) fn parse_body<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ApiError> {
    let invalid = |message: String| ApiError::BadRequest {
        code: "invalid_json",
        message,
        field: None,
    };
    let value: Value = serde_json::from_str(text).map_err(|e| invalid(e.to_string()))?;
    if !value.is_object() {
        return Err(invalid("the body must be a JSON object".into()));
    }
    serde_json::from_value(value).map_err(|e| invalid(e.to_string()))
}

/// A name check as a 400 naming `field`.
pub(crate) fn check_name(field: &str, name: &str) -> Result<(), ApiError> {
    if valid_name(name) {
        Ok(())
    } else {
        Err(ApiError::out_of_range(
            field,
            format!(
                "{field} must be 1 to {MAX_NAME_CHARS} letters, digits, '.', '_' or '-', not {name:?}"
            ),
        ))
    }
}

/// GET /api/v1/users.
async fn list(_admin: Caller, State(state): State<AppState>) -> Result<Json<Value>, ApiError> {
    let users = state.store().user_infos().await?;
    Ok(Json(
        json!({ "users": users.iter().map(user_json).collect::<Vec<_>>() }),
    ))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NewUser {
    name: String,
    #[serde(default)]
    admin: bool,
}

/// POST /api/v1/users `{"name", "admin"}`: 201 with the user and its first token (shown once).
async fn create(
    admin: Caller,
    State(state): State<AppState>,
    JsonText(body): JsonText,
) -> Result<Response, ApiError> {
    let req: NewUser = parse_body(&body)?;
    check_name("name", &req.name)?;
    let (user, token) = state.store().add_user(&req.name, req.admin).await?;
    let info = state
        .store()
        .user_infos()
        .await?
        .into_iter()
        .find(|u| u.user.id == user.id)
        .ok_or_else(|| ApiError::Internal(anyhow::anyhow!("a new user vanished")))?;
    super::audit::record(
        &state,
        &admin,
        AuditAction::UserAdd,
        &format!("user {}", user.name),
        if user.admin { "admin" } else { "member" },
    )
    .await;
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, "/api/v1/users".to_owned())],
        Json(json!({ "user": user_json(&info), "token": token })),
    )
        .into_response())
}

async fn set_disabled(
    admin: Caller,
    state: AppState,
    name: String,
    disabled: bool,
) -> Result<Json<Value>, ApiError> {
    let info = state
        .store()
        .set_user_disabled(&name, disabled)
        .await
        .map_err(|e| match e {
            StoreError::NotFound => ApiError::NotFound("no user with that name".into()),
            e => e.into(),
        })?;
    let action = if disabled {
        AuditAction::UserDisable
    } else {
        AuditAction::UserEnable
    };
    super::audit::record(&state, &admin, action, &format!("user {name}"), "").await;
    Ok(Json(user_json(&info)))
}

/// POST /api/v1/users/{name}/disable: no token of theirs authenticates any more.
async fn disable(
    admin: Caller,
    State(state): State<AppState>,
    Path(name): Path<String>,
) -> Result<Json<Value>, ApiError> {
    set_disabled(admin, state, name, true).await
}

/// POST /api/v1/users/{name}/enable.
async fn enable(
    admin: Caller,
    State(state): State<AppState>,
    Path(name): Path<String>,
) -> Result<Json<Value>, ApiError> {
    set_disabled(admin, state, name, false).await
}
