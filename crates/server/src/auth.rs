//! Bearer-token authentication and the rule of who may change a job.

use axum::extract::FromRequestParts;
use axum::http::header::AUTHORIZATION;
use axum::http::request::Parts;
use rotorsweep_store::{JobInfo, User};

use crate::error::ApiError;
use crate::state::AppState;

/// The authenticated caller of an /api/v1 route. Extracting it answers 401 when the
/// `Authorization: Bearer TOKEN` header is missing, malformed, or names no user; handlers take it
/// as their first argument so that authentication comes before every other check.
#[derive(Clone, Debug)]
pub struct Caller(pub User);

impl Caller {
    /// Whether the caller may change (pause, resume, cancel, retry, delete) `job`: its owner or
    /// an admin. Everyone may read every job (a lab shares its results).
    pub fn may_change(&self, job: &JobInfo) -> bool {
        self.0.admin || self.0.id == job.owner_id
    }

    /// [`Caller::may_change`] as a 403.
    pub fn check_may_change(&self, job: &JobInfo) -> Result<(), ApiError> {
        if self.may_change(job) {
            Ok(())
        } else {
            Err(ApiError::Forbidden)
        }
    }
}

/// The token of an `Authorization` header value: `Bearer TOKEN`, the scheme case-insensitive.
pub(crate) fn bearer_token(value: &str) -> Option<&str> {
    let (scheme, token) = value.trim().split_once(' ')?;
    let token = token.trim();
    (scheme.eq_ignore_ascii_case("bearer") && !token.is_empty()).then_some(token)
}

impl FromRequestParts<AppState> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Caller, ApiError> {
        let token = parts
            .headers
            .get(AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(bearer_token)
            .ok_or(ApiError::Unauthorized)?;
        match state.store().authenticate(token).await? {
            Some(user) => Ok(Caller(user)),
            None => Err(ApiError::Unauthorized),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::bearer_token;

    #[test]
    fn bearer_scheme_is_case_insensitive_and_needs_a_token() {
        assert_eq!(bearer_token("Bearer abc"), Some("abc"));
        assert_eq!(bearer_token("bearer  abc "), Some("abc"));
        assert_eq!(bearer_token("Basic abc"), None);
        assert_eq!(bearer_token("Bearer "), None);
        assert_eq!(bearer_token("Bearer"), None);
    }
}
