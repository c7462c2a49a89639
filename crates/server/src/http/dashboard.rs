//! GET /: a minimal dashboard page (static HTML and JS compiled into the binary). It lists the
//! jobs with progress bars, polling /api/v1/jobs. Opening `/?token=TOKEN` stores the token in
//! the browser's localStorage and sends it as `Authorization: Bearer`; the page itself needs no
//! token, every API call it makes does.

use axum::http::{header, Method};
use axum::response::IntoResponse;

use super::Route;

/// The page (assets/dashboard.html).
const PAGE: &str = include_str!("../../assets/dashboard.html");

pub(super) fn routes() -> Vec<Route> {
    vec![Route::new(Method::GET, "/", page)]
}

/// GET /.
async fn page() -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            // The page holds no data; the API answers are never cached either way.
            (header::CACHE_CONTROL, "no-cache"),
        ],
        PAGE,
    )
}
