//! Who may call what: bearer-token authentication, the access class of every route, the
//! request rate limits (per token, per user, and per address for anonymous readers), and the
//! rule of who may change a job.
//!
//! Every operation of openapi.yaml carries an `x-access` class ([`Access`]); that annotation
//! is the one home of a route's class: the server embeds openapi.yaml and reads them from it
//! ([`access_of`]), and the authorization-matrix test drives every route against the same
//! annotations. The router wraps each route in [`authorize`], which runs before the handler
//! and its extractors: it authenticates the token (401), applies the rate limits (429), checks
//! the class (403), and leaves the caller's [`Identity`] in the request for [`Caller`]. A route
//! without an annotation is admin-only: forgetting one fails closed.
//!
//! Rate limits are token buckets ([`RateLimit`]). A signed-in request takes one request from
//! its token's bucket and one from its user's, both or neither, so that a user who mints more
//! tokens does not get more requests. An anonymous read of a `--public-read` server takes one
//! from the bucket of its peer address (IPv6 by its /64, what one host is usually given), read
//! from the connection (`ConnectInfo`, never a header a client could forge); behind a reverse
//! proxy every anonymous reader shares the proxy's bucket. A request whose connection
//! carries no address (a router served without connect info) shares one bucket with the
//! others like it.
//!
//! Verified tokens are cached (crate::auth_cache) for a couple of seconds so that a polling dashboard does not pay
//! a database lookup per request. The cache is keyed by the store's auth epoch, which every
//! revocation and user disabling through the server bumps, so those take effect at once; a
//! revocation by `rotorsweep token revoke` in another process reaches a running server within
//! the TTL.

use std::collections::HashMap;
use std::net::SocketAddr;

use axum::extract::{ConnectInfo, FromRequestParts, Request, State};
use axum::http::header::AUTHORIZATION;
use axum::http::request::Parts;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use rotorsweep_store::{Identity, JobInfo, TokenRole, User};

use crate::address::address_key;
use crate::auth_cache::{Bucket, RateLimit};
use crate::error::ApiError;
use crate::state::AppState;

/// Who may call a route: openapi.yaml's `x-access` classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Access {
    /// No token needed (/healthz, /metrics, the dashboard).
    Public,
    /// Any signed-in admin or member; with `serve --public-read` also anonymous. Worker
    /// tokens are refused.
    Read,
    /// A read that computes (figures, spectra, trajectories, the analyses): any signed-in
    /// admin or member, never anonymous, even with `serve --public-read`, so that an anonymous
    /// caller cannot keep the server's cores busy. Worker tokens are refused.
    ReadCostly,
    /// Any signed-in admin or member, acting for themselves.
    Member,
    /// The job's owner or an admin (the handler checks the job; the layer checks membership).
    Owner,
    /// Admins only.
    Admin,
    /// The lease routes: admin, member or worker tokens.
    Lease,
}

/// openapi.yaml, embedded: the source of every route's class (and of the API reference the
/// server serves, `http::reference`).
pub(crate) const OPENAPI: &str = include_str!("../../../openapi.yaml");

/// The `x-access` class of every (METHOD, path) of openapi.yaml, parsed once.
fn classes() -> &'static HashMap<(String, String), Access> {
    static CLASSES: std::sync::OnceLock<HashMap<(String, String), Access>> =
        std::sync::OnceLock::new();
    CLASSES.get_or_init(|| {
        let doc: serde_yaml::Value = match serde_yaml::from_str(OPENAPI) {
            Ok(doc) => doc,
            Err(e) => {
                // Fails closed: every route becomes admin-only (and the openapi test fails).
                tracing::error!(error = %e, "openapi.yaml does not parse: every route is admin-only");
                return HashMap::new();
            }
        };
        let mut out = HashMap::new();
        if let Some(paths) = doc.get("paths").and_then(|p| p.as_mapping()) {
            for (path, item) in paths {
                let (Some(path), Some(item)) = (path.as_str(), item.as_mapping()) else {
                    continue;
                };
                for (method, op) in item {
                    let class = op
                        .get("x-access")
                        .and_then(|v| v.as_str())
                        .and_then(Access::parse);
                    if let (Some(method), Some(class)) = (method.as_str(), class) {
                        out.insert((method.to_uppercase(), path.to_owned()), class);
                    }
                }
            }
        }
        out
    })
}

/// The class of a route, from its `x-access` in openapi.yaml; [`Access::Admin`] when it has
/// none (fail closed).
pub fn access_of(method: &axum::http::Method, path: &str) -> Access {
    classes()
        .get(&(method.as_str().to_owned(), path.to_owned()))
        .copied()
        .unwrap_or(Access::Admin)
}

impl Access {
    /// Parses openapi.yaml's spelling.
    pub fn parse(s: &str) -> Option<Access> {
        Some(match s {
            "public" => Access::Public,
            "read" => Access::Read,
            "read-costly" => Access::ReadCostly,
            "member" => Access::Member,
            "owner" => Access::Owner,
            "admin" => Access::Admin,
            "lease" => Access::Lease,
            _ => return None,
        })
    }

    /// openapi.yaml's spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            Access::Public => "public",
            Access::Read => "read",
            Access::ReadCostly => "read-costly",
            Access::Member => "member",
            Access::Owner => "owner",
            Access::Admin => "admin",
            Access::Lease => "lease",
        }
    }
}

/// The token of an `Authorization` header value: `Bearer TOKEN`, the scheme case-insensitive.
pub(crate) fn bearer_token(value: &str) -> Option<&str> {
    let (scheme, token) = value.trim().split_once(' ')?;
    let token = token.trim();
    (scheme.eq_ignore_ascii_case("bearer") && !token.is_empty()).then_some(token)
}

/// What [`authorize`] needs besides the request: the state and the route's class.
#[derive(Clone, Debug)]
pub(crate) struct Guard {
    /// The service state.
    pub state: AppState,
    /// The route's class.
    pub access: Access,
}

/// Middleware of every route (module docs): 401, 429, 403 in that order, then the handler with
/// the caller's [`Identity`] in the request's extensions (none for an anonymous reader).
pub(crate) async fn authorize(
    State(guard): State<Guard>,
    mut request: Request,
    next: Next,
) -> Response {
    match check(&guard, &mut request).await {
        Ok(()) => next.run(request).await,
        Err(e) => e.into_response(),
    }
}

async fn check(guard: &Guard, request: &mut Request) -> Result<(), ApiError> {
    if guard.access == Access::Public {
        return Ok(());
    }
    let state = &guard.state;
    let header = request.headers().get(AUTHORIZATION);
    if header.is_none() {
        // Only a request with no credentials at all may read anonymously: a bad token is a
        // 401 even on a public-read server, so a client learns its token is wrong.
        if !(guard.access == Access::Read && state.public_read()) {
            return Err(ApiError::Unauthorized);
        }
        if let Some(limit) = state.anon_rate_limit() {
            let peer = request
                .extensions()
                .get::<ConnectInfo<SocketAddr>>()
                .map(|ConnectInfo(addr)| address_key(addr.ip()));
            state
                .auth_cache()
                .take(&[(Bucket::Address(peer), limit)])
                .map_err(|retry_after| ApiError::RateLimited { retry_after })?;
        }
        return Ok(());
    }
    let token = header
        .and_then(|v| v.to_str().ok())
        .and_then(bearer_token)
        .ok_or(ApiError::Unauthorized)?;
    let cache = state.auth_cache();
    let identity = cache
        .verify(state.store(), token)
        .await?
        .ok_or(ApiError::Unauthorized)?;
    let wanted: Vec<(Bucket, RateLimit)> = [
        state
            .rate_limit()
            .map(|l| (Bucket::Token(identity.token_id), l)),
        state
            .user_rate_limit()
            .map(|l| (Bucket::User(identity.user.id), l)),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !wanted.is_empty() {
        cache
            .take(&wanted)
            .map_err(|retry_after| ApiError::RateLimited { retry_after })?;
    }
    if cache.due_for_touch(&identity) {
        let store = state.store().clone();
        let token_id = identity.token_id;
        // Off the request's path: a last-use time a moment late costs nothing.
        tokio::spawn(async move {
            if let Err(e) = store.touch_token(token_id).await {
                tracing::warn!(error = %e, token = token_id, "recording a token's use failed");
            }
        });
    }
    let worker = identity.role == TokenRole::Worker;
    match guard.access {
        Access::Public | Access::Lease => {}
        Access::Read | Access::ReadCostly | Access::Member | Access::Owner if worker => {
            return Err(ApiError::Denied(
                "a worker token may only use the lease routes".into(),
            ))
        }
        Access::Read | Access::ReadCostly | Access::Member | Access::Owner => {}
        Access::Admin if worker || !identity.user.admin => {
            return Err(ApiError::Denied("only an admin may do this".into()))
        }
        Access::Admin => {}
    }
    request.extensions_mut().insert(identity);
    Ok(())
}

/// The authenticated caller of a route (the route's guard ran first). Extracting it answers 401
/// for an anonymous reader of a public-read server, so a handler that needs a user takes it.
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

impl<S: Send + Sync> FromRequestParts<S> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Caller, ApiError> {
        parts
            .extensions
            .get::<Identity>()
            .map(|i| Caller(i.user.clone()))
            .ok_or(ApiError::Unauthorized)
    }
}

/// The caller's whole identity (user, token id, role), for handlers that need the token.
#[derive(Clone, Debug)]
pub struct CallerToken(pub Identity);

impl<S: Send + Sync> FromRequestParts<S> for CallerToken {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<CallerToken, ApiError> {
        parts
            .extensions
            .get::<Identity>()
            .cloned()
            .map(CallerToken)
            .ok_or(ApiError::Unauthorized)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bearer_scheme_is_case_insensitive_and_needs_a_token() {
        assert_eq!(bearer_token("Bearer abc"), Some("abc"));
        assert_eq!(bearer_token("bearer  abc "), Some("abc"));
        assert_eq!(bearer_token("Basic abc"), None);
        assert_eq!(bearer_token("Bearer "), None);
        assert_eq!(bearer_token("Bearer"), None);
    }
}
