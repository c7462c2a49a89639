//! The one error type of the HTTP API and its JSON shape.
//!
//! Every 4xx and 5xx response of the service has the body
//! `{"error": {"code": "...", "message": "...", "field": "model.alpha" | null}}` (docs/api.md).
//! Handlers return [`ApiError`]; responses that axum or tower-http produce on their own (405,
//! a 413 from the body limit layer) are rewritten into the same shape by [`ensure_error_shape`].

use axum::extract::Request;
use axum::http::{header, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use rotorsweep_spec::SpecError;
use rotorsweep_store::StoreError;
use serde_json::json;

/// An error of the HTTP API: one variant per kind of answer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ApiError {
    /// 401: no `Authorization: Bearer` header, or a token that names no user.
    #[error("a valid `Authorization: Bearer TOKEN` header is required")]
    Unauthorized,
    /// 403: the caller may read the job but not change it (neither its owner nor an admin).
    #[error("only the job's owner or an admin may change it")]
    Forbidden,
    /// 403: the caller is signed in but the route is not for them (a worker token on a
    /// non-lease route, a member on an admin route, someone else's token). The text says why.
    #[error("{0}")]
    Denied(String),
    /// 403 `verification_failed`: a reported result differed from the server's recomputation
    /// (`serve --verify-fraction`); the token that reported it is disabled from now on.
    #[error("{0}")]
    VerificationFailed(String),
    /// 429 `rate_limited`: a request budget is spent (the token's, its user's, or an anonymous
    /// reader's address's); `Retry-After` says when to come back.
    #[error(
        "too many requests (from this token, its user or, anonymous, this address): retry \
         after {retry_after} s"
    )]
    RateLimited {
        /// Seconds until one request is allowed again.
        retry_after: u64,
    },
    /// 429 `quota_exceeded`: a per-user limit; nothing was created.
    #[error("{0}")]
    Quota(rotorsweep_store::QuotaExceeded),
    /// 404: no such job, point or route. The text says what was not found.
    #[error("{0}")]
    NotFound(String),
    /// 405: the path exists, the method does not.
    #[error("method not allowed")]
    MethodNotAllowed,
    /// 409: the job's state does not allow the change.
    #[error("{0}")]
    Conflict(String),
    /// 409 with its own code: the job is of a kind (or size) the analysis does not apply to,
    /// e.g. `not_a_basins_job`.
    #[error("{message}")]
    Unsuitable {
        /// The machine-readable code.
        code: &'static str,
        /// What is wrong.
        message: String,
    },
    /// 400: the job spec is invalid (syntax, unknown field, range, too many points, preset).
    #[error("{0}")]
    Spec(SpecError),
    /// 400: a bad query parameter or body outside the spec.
    #[error("{message}")]
    BadRequest {
        /// The machine-readable code, e.g. `out_of_range`.
        code: &'static str,
        /// What is wrong and what is allowed.
        message: String,
        /// The parameter at fault.
        field: Option<String>,
    },
    /// 413: the body is larger than the route accepts.
    #[error("the request body is too large (a job spec may have at most 1 MiB)")]
    PayloadTooLarge,
    /// 415: a body that is not `application/json`.
    #[error("the body must be JSON: send `Content-Type: application/json`")]
    UnsupportedMediaType,
    /// 503: the server is shutting down or a resource is exhausted; try again.
    #[error("{0}")]
    Unavailable(String),
    /// 500: the server's own fault. Logged in full, never sent to the client.
    #[error("internal error")]
    Internal(#[source] anyhow::Error),
}

impl ApiError {
    /// A 404 for a job id that names no job.
    pub fn no_job() -> ApiError {
        ApiError::NotFound("no job with that id".into())
    }

    /// A 400 for a query parameter outside its range.
    pub fn out_of_range(field: &str, message: impl Into<String>) -> ApiError {
        ApiError::BadRequest {
            code: "out_of_range",
            message: message.into(),
            field: Some(field.to_owned()),
        }
    }

    /// A 400 for a query parameter that does not parse.
    pub fn invalid_parameter(field: &str, message: impl Into<String>) -> ApiError {
        ApiError::BadRequest {
            code: "invalid_parameter",
            message: message.into(),
            field: Some(field.to_owned()),
        }
    }

    /// The HTTP status of this error.
    pub fn status(&self) -> StatusCode {
        match self {
            ApiError::Unauthorized => StatusCode::UNAUTHORIZED,
            ApiError::Forbidden | ApiError::Denied(_) | ApiError::VerificationFailed(_) => {
                StatusCode::FORBIDDEN
            }
            ApiError::RateLimited { .. } | ApiError::Quota(_) => StatusCode::TOO_MANY_REQUESTS,
            ApiError::NotFound(_) => StatusCode::NOT_FOUND,
            ApiError::MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
            ApiError::Conflict(_) | ApiError::Unsuitable { .. } => StatusCode::CONFLICT,
            ApiError::Spec(_) | ApiError::BadRequest { .. } => StatusCode::BAD_REQUEST,
            ApiError::PayloadTooLarge => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::UnsupportedMediaType => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            ApiError::Unavailable(_) => StatusCode::SERVICE_UNAVAILABLE,
            ApiError::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    /// The machine-readable code of this error.
    pub fn code(&self) -> &'static str {
        match self {
            ApiError::Unauthorized => "unauthorized",
            ApiError::Forbidden | ApiError::Denied(_) => "forbidden",
            ApiError::VerificationFailed(_) => "verification_failed",
            ApiError::RateLimited { .. } => "rate_limited",
            ApiError::Quota(_) => "quota_exceeded",
            ApiError::NotFound(_) => "not_found",
            ApiError::MethodNotAllowed => "method_not_allowed",
            ApiError::Conflict(_) => "conflict",
            ApiError::Unsuitable { code, .. } => code,
            ApiError::Spec(e) => e.code(),
            ApiError::BadRequest { code, .. } => code,
            ApiError::PayloadTooLarge => "payload_too_large",
            ApiError::UnsupportedMediaType => "unsupported_media_type",
            ApiError::Unavailable(_) => "unavailable",
            ApiError::Internal(_) => "internal",
        }
    }

    /// The field at fault, if one is.
    pub fn field(&self) -> Option<&str> {
        match self {
            ApiError::Spec(e) => e.field.as_deref(),
            ApiError::BadRequest { field, .. } => field.as_deref(),
            _ => None,
        }
    }

    /// The message sent to the client.
    fn message(&self) -> String {
        match self {
            ApiError::Spec(e) => e.message.clone(),
            other => other.to_string(),
        }
    }

    /// The error for a response status that some layer produced without a body of the shape.
    fn for_status(status: StatusCode) -> ApiError {
        match status {
            StatusCode::UNAUTHORIZED => ApiError::Unauthorized,
            StatusCode::FORBIDDEN => ApiError::Forbidden,
            StatusCode::NOT_FOUND => ApiError::NotFound("no such resource".into()),
            StatusCode::METHOD_NOT_ALLOWED => ApiError::MethodNotAllowed,
            StatusCode::PAYLOAD_TOO_LARGE => ApiError::PayloadTooLarge,
            StatusCode::UNSUPPORTED_MEDIA_TYPE => ApiError::UnsupportedMediaType,
            s if s.is_server_error() => {
                ApiError::Internal(anyhow::anyhow!("a layer answered {s} without a body"))
            }
            s => ApiError::BadRequest {
                code: "bad_request",
                message: s
                    .canonical_reason()
                    .unwrap_or("the request was rejected")
                    .to_owned(),
                field: None,
            },
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> ApiError {
        match e {
            StoreError::NotFound => ApiError::no_job(),
            StoreError::Conflict(m) => ApiError::Conflict(m),
            StoreError::QuotaExceeded(q) => ApiError::Quota(q),
            // Contention, not a fault: the client may come back (503 with Retry-After).
            e if e.is_busy() => {
                ApiError::Unavailable("the database is busy; try again shortly".into())
            }
            other => ApiError::Internal(other.into()),
        }
    }
}

impl From<SpecError> for ApiError {
    fn from(e: SpecError) -> ApiError {
        ApiError::Spec(e)
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status();
        if let ApiError::Internal(e) = &self {
            // The cause stays in the log (inside the request's span); the client learns only
            // that it was the server's fault.
            tracing::error!(error = format!("{e:#}"), "internal error");
        }
        let mut body = json!({
            "error": {
                "code": self.code(),
                "message": self.message(),
                "field": self.field(),
            }
        });
        if let ApiError::Quota(q) = &self {
            body["error"]["limit"] = json!({
                "name": q.kind.as_str(),
                "value": q.limit,
                "current": q.current,
                "requested": q.requested,
            });
        }
        let mut response = (status, axum::Json(body)).into_response();
        if let ApiError::RateLimited { retry_after } = &self {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(*retry_after));
        }
        if let ApiError::Unavailable(_) = &self {
            // Shutting down, busy, or a client gone: a second is the right order for all three.
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        if status == StatusCode::UNAUTHORIZED {
            response
                .headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        response
    }
}

/// Middleware: rewrites an error response that is not JSON (axum's 405, tower-http's 413, a
/// rejection some extractor produced as plain text) into the error shape, keeping its status.
pub(crate) async fn ensure_error_shape(request: Request, next: Next) -> Response {
    let response = next.run(request).await;
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let is_json = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json") || v.starts_with("text/html"));
    // JSON has the shape already; HTML is the dashboard's own 404 page for a browser.
    if is_json {
        return response;
    }
    let allow = response.headers().get(header::ALLOW).cloned();
    let mut shaped = ApiError::for_status(status).into_response();
    *shaped.status_mut() = status;
    if let Some(allow) = allow {
        shaped.headers_mut().insert(header::ALLOW, allow);
    }
    shaped
}
