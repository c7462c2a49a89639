//! The rotorsweep HTTP service (docs/api.md, openapi.yaml): an axum router over the SQLite
//! [`Store`](rotorsweep_store::Store), in-process workers that compute the queued points, and the
//! dashboard (ES modules and canvas views compiled into the binary, drawing from the same
//! /api/v1 a curl user calls).
//!
//! [`serve`] is what `rotorsweep serve` runs: it opens the store, returns to the queue the
//! leases its own workers held before a crash, starts the worker pool and a task that
//! re-queues expired leases, binds, prints `listening on http://ADDR`, and serves until SIGTERM
//! or SIGINT, then stops leasing, finishes or releases what the workers hold, and returns.
//! Remote workers (`rotorsweep worker`, crates/remote) lease over `/api/v1/leases`.
//! [`router`] builds the routes over an [`AppState`] alone (no pool), for tests.
//!
//! ```no_run
//! # async fn run() -> anyhow::Result<()> {
//! use rotorsweep_server::{serve, ServeConfig};
//!
//! let mut cfg = ServeConfig::default();
//! cfg.bind = "127.0.0.1:0".parse()?;
//! cfg.workers = 2;
//! serve(cfg).await
//! # }
//! ```
//!
//! # Conventions
//!
//! - Every route's access class is its `x-access` in openapi.yaml ([`Access`], [`access_of`]):
//!   the guard in front of each route authenticates (401), applies the rate limits (per token,
//!   per user, per address of an anonymous reader; 429 with `Retry-After`) and checks the class
//!   (403) before the handler runs. /api/v1 routes need `Authorization: Bearer TOKEN`, but the
//!   `read` ones with `--public-read` (never the `read-costly` ones); / (the dashboard page),
//!   /healthz and /metrics do not.
//! - Every 4xx and 5xx answer is `{"error": {"code", "message", "field"}}` ([`ApiError`]);
//!   internal errors are logged, never sent.
//! - A job id or point index that is not the canonical decimal of an existing one is a 404, not
//!   a 400; a change the caller may not make is a 403, one the state does not allow a 409.
//! - Compute (trajectories, spectra, point JSON of large pages) runs on blocking threads, never
//!   on the async ones.
//!
//! # Layout
//!
//! - `error`: [`ApiError`], its status and JSON shape, and the middleware that gives layers'
//!   own error answers (405, 413) the same shape.
//! - `auth`: the access classes, the guard, the [`Caller`] extractor and who may change a job;
//!   `auth_cache`: what the guard keeps (verified tokens, rate buckets, last-use writes);
//!   `address`: the key an address is counted by.
//! - `extract`: the JSON body, query and path extractors whose rejections have the shape.
//! - `state`: [`AppState`], what every handler shares.
//! - `http`: one module per resource (`jobs`, `points`, `detail` for trajectories and
//!   spectra, `results` for the completion-order cursor, `me` for the caller, `figures` for
//!   the PNG and SVG figures, `leases` for remote workers, `users`, `tokens`, `audit`, `health`
//!   for /healthz and /metrics, `dashboard` for the pages and assets, `security` for the
//!   headers on every response),
//!   each with its `routes()`; the merged list is the one [`router`] is built from and
//!   [`route_list`] reports.
//! - `pool`: the in-process worker pool on a runtime of its own, so that a computation that
//!   cannot finish never keeps the process from exiting.
//! - `verify`: spot checks of remote results (`--verify-fraction`, `--verify-own-fraction`):
//!   [`chosen`] picks the points by a keyed hash, [`check_report`] recomputes and compares
//!   them (a chain point from its chain's state), [`VerifyCounters`] feed /metrics.
//! - `connections`: the accept loop (plain and TLS), the connection caps and timeouts of
//!   [`ConnectionLimits`].
//! - `unread`: `Connection: close` on any answer given before its request's body was read.
//! - `serve`: [`ServeConfig`], [`serve`], the lease reaper, graceful shutdown.
//! - [`process`]: logging and the stop signals, shared with the remote worker's binary.
#![deny(missing_docs)]

mod address;
mod analysis_cache;
mod auth;
mod auth_cache;
mod connections;
mod error;
mod extract;
mod http;
mod job_reads;
mod pool;
pub mod process;
mod serve;
mod state;
mod unread;
mod verify;

use std::convert::Infallible;

use axum::extract::DefaultBodyLimit;
use axum::http::Method;
use axum::Router;
use tower_http::compression::{CompressionLayer, CompressionLevel};
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use tracing::Level;

pub use auth::{access_of, Access, Caller, CallerToken};
pub use auth_cache::RateLimit;
pub use connections::{
    default_max_connections, raise_open_file_limit, ConnectionLimits,
    DEFAULT_HEADER_TIMEOUT_SECONDS, DEFAULT_IDLE_TIMEOUT_SECONDS,
    DEFAULT_MAX_CONNECTIONS_PER_ADDRESS, DEFAULT_TLS_HANDSHAKE_TIMEOUT_SECONDS, FD_HEADROOM,
    MAX_DEFAULT_CONNECTIONS,
};
pub use error::ApiError;
/// The longest wait a long-polling lease request may ask for (`serve --max-lease-wait`).
pub use rotorsweep_lease::wire::MAX_LEASE_WAIT_SECONDS;
pub use serve::{
    serve, ServeConfig, TlsFiles, DEFAULT_ANON_RATE_LIMIT, DEFAULT_MAX_QUEUED_POINTS,
    DEFAULT_MAX_RUNNING_JOBS, DEFAULT_MAX_TOKENS_PER_USER, DEFAULT_RATE_LIMIT,
    DEFAULT_USER_RATE_LIMIT, DEFAULT_VERIFY_FRACTION,
};
pub use state::{AppState, ComputeStats, StatsFn};
pub use verify::{check_report, chosen, CheckOutcome, VerifyCounters};

/// The largest request body accepted (1 MiB; a remote worker's report may be larger); larger
/// ones get a 413 with the error shape. A job spec is a few hundred bytes; an explicit `values`
/// list of 50,000 numbers still fits.
pub const BODY_LIMIT: usize = 1024 * 1024;

/// Every route as (method, path template), in the `{param}` syntax openapi.yaml uses. It is the
/// list [`router`] is built from, so a test can compare it with openapi.yaml.
///
/// Each route's access class is its `x-access` in openapi.yaml ([`access_of`]).
pub fn route_list() -> Vec<(Method, &'static str)> {
    http::routes()
        .into_iter()
        .map(|r| (r.method, r.path))
        .collect()
}

/// The service's router over `state`: every route of [`route_list`], a 404 with the error
/// shape for any other path, per-request tracing spans, and the body limit.
pub fn router(state: AppState) -> Router {
    let mut app = Router::new();
    for route in http::routes() {
        // Each route carries its own body limit: tower-http's layer answers 413 for a
        // Content-Length past it, axum's bounds what an extractor reads of a chunked body.
        let guard = auth::Guard {
            state: state.clone(),
            access: auth::access_of(&route.method, route.path),
        };
        // Outermost, the guard: a caller who may not call the route learns that (401/403/429)
        // before anything of the body is read or waits for the body budget. Inside it, the body
        // budget: a large body waits for its share before it is read.
        let limit = route.body_limit;
        let handler = route
            .handler
            .layer::<_, Infallible>(DefaultBodyLimit::max(limit))
            .layer::<_, Infallible>(RequestBodyLimitLayer::new(limit))
            .layer::<_, Infallible>(axum::middleware::from_fn(move |req, next| {
                extract::body_budget(limit, req, next)
            }))
            .layer::<_, Infallible>(axum::middleware::from_fn_with_state(guard, auth::authorize));
        app = app.route(route.path, handler);
    }
    app.fallback(http::dashboard::fallback)
        .with_state(state)
        // Layers run outside in: the last added sees the request first. The shape middleware
        // sits outside the routes' body limits so that their plain-text 413 gets the shape.
        .layer(axum::middleware::from_fn(error::ensure_error_shape))
        // Answers gzip-encoded when the client accepts it (results.bin, the downloads, the
        // page's modules; never images or tiny bodies), at the fastest level: a job's
        // results.bin shrank by a fifth in the browser test, for a few ms a megabyte.
        .layer(
            CompressionLayer::new()
                .gzip(true)
                .quality(CompressionLevel::Fastest),
        )
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(request_span)
                .on_response(DefaultOnResponse::new().level(Level::DEBUG)),
        )
        // Outermost: the security headers go on every answer, the fallback's 404, the
        // layers' 405 and 413 and the guard's 401 included.
        .layer(axum::middleware::from_fn(http::security::add_headers))
        // And around everything, so that no answer given before its request's body was read
        // leaves the connection open for a client to send its next request on.
        .layer(axum::middleware::from_fn(unread::close_if_unread))
}

/// The span of a request: its method and path, never its query (an old dashboard link signs
/// in with `?token=`, and a token must not reach the logs) nor its headers.
fn request_span(request: &axum::http::Request<axum::body::Body>) -> tracing::Span {
    tracing::info_span!(
        "request",
        method = %request.method(),
        path = %request.uri().path(),
        version = ?request.version(),
    )
}
