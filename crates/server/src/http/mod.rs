//! The routes, one module per resource, each with its own `routes()` list; [`routes`] merges
//! them, and `crate::router` builds the axum router from that one list (which the openapi test
//! compares with openapi.yaml).

use axum::handler::Handler;
use axum::http::Method;
use axum::routing::{on, MethodFilter, MethodRouter};

use crate::state::AppState;

mod analysis;
mod audit;
pub(crate) mod dashboard;
mod detail;
mod figures;
mod health;
mod jobs;
mod leases;
mod me;
mod parquet;
mod points;
mod pool;
mod reference;
mod results;
pub(crate) mod security;
mod tokens;
mod users;

/// One route: a method, an axum path (the same `{param}` syntax as OpenAPI), and its handler.
pub(crate) struct Route {
    /// The HTTP method.
    pub method: Method,
    /// The path template.
    pub path: &'static str,
    /// The handler for exactly this method.
    pub handler: MethodRouter<AppState>,
    /// The largest request body this route reads ([`crate::BODY_LIMIT`] unless it says more).
    pub body_limit: usize,
}

impl Route {
    /// A route whose handler answers `method` only, so that the method in the list is the one
    /// the router serves.
    pub fn new<H, T>(method: Method, path: &'static str, handler: H) -> Route
    where
        H: Handler<T, AppState>,
        T: 'static,
    {
        let filter = MethodFilter::try_from(method.clone())
            .unwrap_or_else(|_| panic!("{method} is not a method axum can route"));
        Route {
            method,
            path,
            handler: on(filter, handler),
            body_limit: crate::BODY_LIMIT,
        }
    }

    /// The same route with another body limit.
    pub fn body_limit(mut self, limit: usize) -> Route {
        self.body_limit = limit;
        self
    }
}

/// Every route of the service.
pub(crate) fn routes() -> Vec<Route> {
    let mut all = Vec::new();
    all.extend(health::routes());
    all.extend(dashboard::routes());
    all.extend(jobs::routes());
    all.extend(me::routes());
    all.extend(points::routes());
    all.extend(parquet::routes());
    all.extend(results::routes());
    all.extend(detail::routes());
    all.extend(figures::routes());
    all.extend(analysis::routes());
    all.extend(leases::routes());
    all.extend(users::routes());
    all.extend(tokens::routes());
    all.extend(pool::routes());
    all.extend(audit::routes());
    all.extend(reference::routes());
    all
}
