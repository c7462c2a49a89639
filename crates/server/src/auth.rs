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
//! Verified tokens are cached for [`TOKEN_CACHE_TTL`] so that a polling dashboard does not pay
//! a database lookup per request. The cache is keyed by the store's auth epoch, which every
//! revocation and user disabling through the server bumps, so those take effect at once; a
//! revocation by `rotorsweep token revoke` in another process reaches a running server within
//! the TTL.

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use axum::extract::{ConnectInfo, FromRequestParts, Request, State};
use axum::http::header::AUTHORIZATION;
use axum::http::request::Parts;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use rotorsweep_store::{token_hash, Identity, JobInfo, TokenRole, User};

use crate::error::ApiError;
use crate::state::AppState;

/// How long a verified token is trusted without asking the database again (see the module
/// docs for what this means for revocation).
pub const TOKEN_CACHE_TTL: Duration = Duration::from_secs(2);

/// How often a token's last-use time is written at most.
pub const LAST_USED_EVERY: Duration = Duration::from_secs(60);

/// The most tokens the cache holds; past it the cache is emptied (a flood of distinct valid
/// tokens is not a pattern worth an LRU).
const CACHE_CAPACITY: usize = 10_000;

/// The most rate buckets kept. Past it the full ones (idle long enough to have refilled, so
/// forgetting them changes nothing) are dropped; if that is not enough (a flood from distinct
/// addresses), all are, which forgives the callers of the moment once.
const BUCKET_CAPACITY: usize = 100_000;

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

/// A token bucket: `per_second` requests a second on average, bursts of `burst` (the limit of
/// a token, of a user, or of an anonymous caller's address).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RateLimit {
    /// Refill rate, requests per second (> 0).
    pub per_second: u32,
    /// Bucket size, requests (>= 1).
    pub burst: u32,
}

/// Whose request budget a bucket holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Bucket {
    /// A token, by id.
    Token(i64),
    /// A user, by id: all of the user's tokens together.
    User(i64),
    /// Anonymous readers from one address ([`address_key`]; None: no address known).
    Address(Option<IpAddr>),
}

/// The key of an anonymous caller's address: an IPv4 address (an IPv4-mapped IPv6 one as its
/// IPv4 form) whole, an IPv6 address by its /64 (one host usually holds a whole /64, so
/// keying by the full address would give it 2^64 buckets).
pub(crate) fn address_key(ip: IpAddr) -> IpAddr {
    match ip {
        IpAddr::V4(v4) => IpAddr::V4(v4),
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => IpAddr::V4(v4),
            None => {
                let s = v6.segments();
                IpAddr::V6(std::net::Ipv6Addr::new(s[0], s[1], s[2], s[3], 0, 0, 0, 0))
            }
        },
    }
}

/// The authentication caches of one server: verified tokens, rate buckets, last-use writes.
#[derive(Debug, Default)]
pub(crate) struct AuthCache {
    /// SHA-256 of the token -> identity, when verified, at which auth epoch.
    verified: Mutex<HashMap<String, (Identity, Instant, u64)>>,
    /// Bucket -> (requests left, last refill, its limit).
    buckets: Mutex<HashMap<Bucket, (f64, Instant, RateLimit)>>,
    /// Token id -> when its last use was last written.
    touched: Mutex<HashMap<i64, Instant>>,
}

impl AuthCache {
    /// The identity of `token`, from the cache or the store; None when it does not
    /// authenticate (unknown, revoked, expired, disabled by a failed verification, user disabled).
    pub(crate) async fn verify(
        &self,
        state: &AppState,
        token: &str,
    ) -> Result<Option<Identity>, ApiError> {
        let hash = token_hash(token);
        let epoch = state.store().auth_epoch();
        let now = Instant::now();
        let now_ms = unix_ms();
        if let Some((id, at, e)) = self.verified.lock().expect("token cache").get(&hash) {
            let expired = id.expires_at_ms.is_some_and(|ms| ms <= now_ms);
            if *e == epoch && now.duration_since(*at) < TOKEN_CACHE_TTL && !expired {
                return Ok(Some(id.clone()));
            }
        }
        let found = state.store().authenticate_token(token).await?;
        let mut cache = self.verified.lock().expect("token cache");
        match &found {
            // An epoch that moved while the store was asked may mean a revocation raced this
            // lookup: answer from the lookup, but do not cache it.
            Some(id) if state.store().auth_epoch() == epoch => {
                if cache.len() >= CACHE_CAPACITY {
                    cache.clear();
                }
                cache.insert(hash, (id.clone(), now, epoch));
            }
            _ => {
                cache.remove(&hash);
            }
        }
        Ok(found)
    }

    /// Takes one request from each of `wanted`'s buckets, all of them or none (a refusal costs
    /// no bucket anything); Err(seconds until every one has a request again) when one is empty.
    pub(crate) fn take(&self, wanted: &[(Bucket, RateLimit)]) -> Result<(), u64> {
        let now = Instant::now();
        let mut buckets = self.buckets.lock().expect("rate buckets");
        if buckets.len() >= BUCKET_CAPACITY && wanted.iter().any(|(b, _)| !buckets.contains_key(b))
        {
            // The full buckets are the idle ones: dropping them changes no answer.
            buckets.retain(|_, (left, last, limit)| {
                *left + now.duration_since(*last).as_secs_f64() * f64::from(limit.per_second)
                    < f64::from(limit.burst)
            });
            if buckets.len() >= BUCKET_CAPACITY {
                buckets.clear();
            }
        }
        let mut wait = 0u64;
        for (bucket, limit) in wanted {
            let rate = f64::from(limit.per_second.max(1));
            let burst = f64::from(limit.burst.max(1));
            let (left, last, kept) = buckets.entry(*bucket).or_insert((burst, now, *limit));
            let refill = now.duration_since(*last).as_secs_f64() * rate;
            *left = (*left + refill).min(burst);
            *last = now;
            *kept = *limit;
            if *left < 1.0 {
                wait = wait.max(((1.0 - *left) / rate).ceil().max(1.0) as u64);
            }
        }
        if wait > 0 {
            return Err(wait);
        }
        for (bucket, _) in wanted {
            if let Some((left, _, _)) = buckets.get_mut(bucket) {
                *left -= 1.0;
            }
        }
        Ok(())
    }

    /// Whether the token's last use is due to be written now (and marks it written).
    fn due_for_touch(&self, id: &Identity) -> bool {
        let now = Instant::now();
        let mut touched = self.touched.lock().expect("touch times");
        if let Some(at) = touched.get(&id.token_id) {
            if now.duration_since(*at) < LAST_USED_EVERY {
                return false;
            }
        } else if id
            .last_used_ms
            .is_some_and(|ms| unix_ms() - ms < LAST_USED_EVERY.as_millis() as i64)
        {
            touched.insert(id.token_id, now);
            return false;
        }
        touched.insert(id.token_id, now);
        true
    }
}

fn unix_ms() -> i64 {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    i64::try_from(d.as_millis()).unwrap_or(i64::MAX)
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
        .verify(state, token)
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

    #[test]
    fn token_bucket_allows_the_burst_then_asks_to_wait() {
        let cache = AuthCache::default();
        let limit = RateLimit {
            per_second: 1,
            burst: 3,
        };
        for _ in 0..3 {
            assert_eq!(cache.take(&[(Bucket::Token(7), limit)]), Ok(()));
        }
        // Empty: one request needs up to 1 s of refill (less the instant that passed).
        assert_eq!(cache.take(&[(Bucket::Token(7), limit)]), Err(1));
        // Another token has its own bucket.
        assert_eq!(cache.take(&[(Bucket::Token(8), limit)]), Ok(()));
    }

    #[test]
    fn a_user_bucket_is_shared_by_the_users_tokens_and_a_refusal_costs_nothing() {
        let cache = AuthCache::default();
        let token = RateLimit {
            per_second: 1,
            burst: 3,
        };
        let user = RateLimit {
            per_second: 1,
            burst: 4,
        };
        let call = |t: i64| cache.take(&[(Bucket::Token(t), token), (Bucket::User(1), user)]);
        // Four tokens of user 1: the user's 4 requests, then none, whichever token asks.
        for t in 0..4 {
            assert_eq!(call(t), Ok(()));
        }
        assert!(call(4).is_err());
        assert!(call(0).is_err());
        // The refused calls took nothing from token 5's bucket: it still holds 3 for user 2.
        for _ in 0..3 {
            assert_eq!(
                cache.take(&[(Bucket::Token(5), token), (Bucket::User(2), user)]),
                Ok(())
            );
        }
    }

    #[test]
    fn an_ipv6_host_is_keyed_by_its_64_and_a_mapped_ipv4_by_its_ipv4() {
        let a: IpAddr = "2001:db8:1:2:aaaa::1".parse().unwrap();
        let b: IpAddr = "2001:db8:1:2:ffff::9".parse().unwrap();
        let c: IpAddr = "2001:db8:1:3::1".parse().unwrap();
        assert_eq!(address_key(a), address_key(b));
        assert_ne!(address_key(a), address_key(c));
        let mapped: IpAddr = "::ffff:192.0.2.7".parse().unwrap();
        assert_eq!(address_key(mapped), "192.0.2.7".parse::<IpAddr>().unwrap());
    }
}
