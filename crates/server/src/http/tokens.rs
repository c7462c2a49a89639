//! API tokens: a user lists, creates and revokes their own; an admin everyone's. A token's
//! text is shown once, in the answer that creates it; listings show its id, name, role and
//! times, never the text or its hash.
//!
//! Two rules keep a token from multiplying what it may do: a token created with a token that
//! expires expires no later than it (asked for no expiry, it gets its parent's), so a stolen
//! short-lived token cannot mint a lasting one; and a member holds at most
//! `--max-tokens-per-user` active tokens (429 `quota_exceeded`, limit `active_tokens`).
//! Admins are exempt from the cap (they can add users, so it would bound nothing), also when
//! they create a token for a member; `rotorsweep token create` (the database's owner) too.

use axum::extract::State;
use axum::http::{Method, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use rotorsweep_store::{AuditAction, StoreError, TokenInfo, TokenRole};
use serde::Deserialize;
use serde_json::{json, Value};

use super::users::{check_name, parse_body};
use super::Route;
use crate::auth::{Caller, CallerToken};
use crate::auth_cache::unix_ms;
use crate::error::ApiError;
use crate::extract::{parse_decimal, JsonText, Params};
use crate::state::AppState;

/// The longest expiry a token may ask for: ten years, in seconds.
pub(crate) const MAX_EXPIRES_IN: u64 = 10 * 366 * 24 * 3600;

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::GET, "/api/v1/tokens", list),
        Route::new(Method::POST, "/api/v1/tokens", create),
        Route::new(Method::DELETE, "/api/v1/tokens/{id}", revoke),
    ]
}

/// The API form of a token.
pub(crate) fn token_json(t: &TokenInfo) -> Value {
    let state = t.state();
    json!({
        "id": t.id.to_string(),
        "name": t.name,
        "role": t.role.as_str(),
        "pool": t.pool,
        "user": t.user,
        "state": state,
        "created_at": t.created_at,
        "expires_at": t.expires_at,
        "last_used_at": t.last_used_at,
        "revoked_at": t.revoked_at,
    })
}

/// The user id whose tokens `caller` asks for with `user` (a name): their own unless they are
/// an admin. A member naming someone else is a 403; an unknown name a 404.
async fn target_user(
    state: &AppState,
    caller: &Caller,
    user: Option<&str>,
) -> Result<i64, ApiError> {
    match user {
        None => Ok(caller.0.id),
        Some(name) if name == caller.0.name => Ok(caller.0.id),
        Some(_) if !caller.0.admin => Err(ApiError::Denied(
            "only an admin may manage another user's tokens".into(),
        )),
        Some(name) => state
            .store()
            .user_by_name(name)
            .await?
            .map(|u| u.id)
            .ok_or_else(|| ApiError::NotFound("no user with that name".into())),
    }
}

/// GET /api/v1/tokens?user=NAME: the caller's tokens; an admin's listing without `user` has
/// everyone's.
async fn list(
    caller: Caller,
    State(state): State<AppState>,
    params: Params,
) -> Result<Json<Value>, ApiError> {
    let user = match params.text("user") {
        None if caller.0.admin => None,
        other => Some(target_user(&state, &caller, other).await?),
    };
    let tokens = state.store().tokens(user).await?;
    Ok(Json(
        json!({ "tokens": tokens.iter().map(token_json).collect::<Vec<_>>() }),
    ))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NewToken {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    role: Option<String>,
    #[serde(default)]
    expires_in_seconds: Option<u64>,
    #[serde(default)]
    user: Option<String>,
}

/// The expiry of a token created with `parent` (unix ms; None: never) when `asked` (unix ms;
/// None: never): never later than the parent's.
pub(crate) fn child_expiry(parent: Option<i64>, asked: Option<i64>) -> Option<i64> {
    match (parent, asked) {
        (Some(p), Some(a)) => Some(p.min(a)),
        (Some(p), None) => Some(p),
        (None, a) => a,
    }
}

/// POST /api/v1/tokens `{"name", "role", "expires_in_seconds", "user"}`: 201 with the token's
/// listing and its text (`token`), shown only here.
async fn create(
    caller: Caller,
    CallerToken(parent): CallerToken,
    State(state): State<AppState>,
    JsonText(body): JsonText,
) -> Result<Response, ApiError> {
    let req: NewToken = parse_body(&body)?;
    if let Some(name) = &req.name {
        check_name("name", name)?;
    }
    let role = match req.role.as_deref() {
        None => TokenRole::User,
        Some(r) => TokenRole::parse(r).ok_or_else(|| {
            ApiError::invalid_parameter("role", "role must be \"user\" or \"worker\"")
        })?,
    };
    let expires_at_ms = match req.expires_in_seconds {
        None => None,
        Some(s) if (1..=MAX_EXPIRES_IN).contains(&s) => Some(unix_ms() + (s as i64) * 1000),
        Some(_) => {
            return Err(ApiError::out_of_range(
                "expires_in_seconds",
                format!("expires_in_seconds must be in 1..={MAX_EXPIRES_IN}"),
            ))
        }
    };
    let expires_at_ms = child_expiry(parent.expires_at_ms, expires_at_ms);
    let user_id = target_user(&state, &caller, req.user.as_deref()).await?;
    let cap = if caller.0.admin {
        None
    } else {
        state.max_tokens_per_user()
    };
    let (info, token) = state
        .store()
        .create_token_within(user_id, req.name.as_deref(), role, expires_at_ms, cap)
        .await
        .map_err(|e| match e {
            StoreError::NotFound => ApiError::NotFound("no user with that name".into()),
            e => e.into(),
        })?;
    super::audit::record(
        &state,
        &caller,
        AuditAction::TokenCreate,
        &format!("token {}", info.id),
        &format!(
            "{} for {}, role {}",
            info.name,
            info.user,
            info.role.as_str()
        ),
    )
    .await;
    let mut body = token_json(&info);
    body["token"] = Value::String(token);
    Ok((StatusCode::CREATED, Json(body)).into_response())
}

/// DELETE /api/v1/tokens/{id}: revokes it (204). Someone else's token is, to a member, a token
/// that does not exist (404): members do not learn other users' token ids.
async fn revoke(
    caller: Caller,
    State(state): State<AppState>,
    axum::extract::Path(id): axum::extract::Path<String>,
) -> Result<StatusCode, ApiError> {
    let no_token = || ApiError::NotFound("no token with that id".into());
    let id = parse_decimal(&id)
        .and_then(|v| i64::try_from(v).ok())
        .ok_or_else(no_token)?;
    let token = state.store().token(id).await?.ok_or_else(no_token)?;
    if token.user_id != caller.0.id && !caller.0.admin {
        return Err(no_token());
    }
    let info = state.store().revoke_token_id(id).await?;
    super::audit::record(
        &state,
        &caller,
        AuditAction::TokenRevoke,
        &format!("token {id}"),
        &format!("{} of {}", info.name, info.user),
    )
    .await;
    Ok(StatusCode::NO_CONTENT)
}

#[cfg(test)]
mod tests {
    use super::child_expiry;

    #[test]
    fn a_child_token_never_outlives_its_parent() {
        assert_eq!(child_expiry(Some(10), None), Some(10));
        assert_eq!(child_expiry(Some(10), Some(99)), Some(10));
        assert_eq!(child_expiry(Some(10), Some(5)), Some(5));
        assert_eq!(child_expiry(None, Some(5)), Some(5));
        assert_eq!(child_expiry(None, None), None);
    }
}
