//! The dashboard: one HTML page and its ES modules and style sheet, compiled into the binary
//! (crates/server/assets/), so that the service works offline and ships as one file.
//!
//! Every page path (`/`, `/jobs/{job}`, `/jobs/{job}/points/{index}`) answers the same HTML; the
//! page's script reads the path and draws that view, and moves between views with the History
//! API, so that each view can be linked to, reloaded and left with the back button. The page
//! needs no token; every /api/v1 call it makes sends the one it holds. A sign-in link is
//! `/#token=TOKEN`: the fragment never reaches the server nor any `Referer`; the page stores
//! it in localStorage, removes it from the address bar at once, and asks before it replaces a
//! signed-in user. (The old `/?token=TOKEN` still signs in the same way; the server answers it
//! with the same static page, never echoing the query.)
//!
//! The page and its modules hold no inline script, style or event handler, and build every
//! element from data with `textContent` (assets/dom.js), so that they run under the strict
//! Content-Security-Policy every response carries (`security`).
//!
//! Caching: the assets change only with the binary, but their URLs do not carry a version (ES
//! modules import each other by plain relative names), so they are served with `no-cache` and
//! a strong ETag of their bytes: a browser revalidates and gets a body-less 304 until the
//! server is upgraded.

use std::sync::OnceLock;

use axum::extract::Path;
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::response::{IntoResponse, Response};

use super::Route;
use crate::error::ApiError;

/// The page every view is drawn in.
const PAGE: &str = include_str!("../../assets/index.html");

/// The files under /assets/: name, Content-Type, bytes.
const ASSETS: &[(&str, &str, &str)] = &[
    // A classic script in the page's head: a job page's first requests (assets/early.js).
    ("early.js", JS, include_str!("../../assets/early.js")),
    ("app.js", JS, include_str!("../../assets/app.js")),
    ("api.js", JS, include_str!("../../assets/api.js")),
    ("dom.js", JS, include_str!("../../assets/dom.js")),
    ("list.js", JS, include_str!("../../assets/list.js")),
    ("job.js", JS, include_str!("../../assets/job.js")),
    ("newjob.js", JS, include_str!("../../assets/newjob.js")),
    ("diagram.js", JS, include_str!("../../assets/diagram.js")),
    ("map.js", JS, include_str!("../../assets/map.js")),
    ("analysis.js", JS, include_str!("../../assets/analysis.js")),
    (
        "inspector.js",
        JS,
        include_str!("../../assets/inspector.js"),
    ),
    ("plot.js", JS, include_str!("../../assets/plot.js")),
    ("regimes.js", JS, include_str!("../../assets/regimes.js")),
    // The API reference page's script (`reference`, GET /api/docs).
    (
        "reference.js",
        JS,
        include_str!("../../assets/reference.js"),
    ),
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("../../assets/style.css"),
    ),
];

const JS: &str = "text/javascript; charset=utf-8";

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::GET, "/", page),
        Route::new(Method::GET, "/jobs/{job}", page),
        Route::new(Method::GET, "/jobs/{job}/points/{index}", page),
        Route::new(Method::GET, "/assets/{file}", asset),
    ]
}

/// FNV-1a, 64 bits: an ETag needs to change when the bytes do, not to resist forgery.
pub(super) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The ETags of [`PAGE`] (index 0) and of [`ASSETS`] (index 1 + k), computed once.
fn etags() -> &'static [String] {
    static TAGS: OnceLock<Vec<String>> = OnceLock::new();
    TAGS.get_or_init(|| {
        std::iter::once(PAGE)
            .chain(ASSETS.iter().map(|a| a.2))
            .map(|body| format!("\"{:016x}\"", fnv1a(body.as_bytes())))
            .collect()
    })
}

/// `body` with its type and ETag, or a 304 if the client holds it already.
pub(super) fn cached(
    headers: &HeaderMap,
    content_type: &'static str,
    etag: &str,
    body: &'static str,
) -> Response {
    let tag = HeaderValue::from_str(etag).unwrap_or_else(|_| HeaderValue::from_static("\"\""));
    let fresh = headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.split(',').any(|t| t.trim() == etag));
    let common = [
        (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
        (header::ETAG, tag),
    ];
    if fresh {
        (StatusCode::NOT_MODIFIED, common).into_response()
    } else {
        (
            common,
            [(header::CONTENT_TYPE, HeaderValue::from_static(content_type))],
            body,
        )
            .into_response()
    }
}

/// GET /, /jobs/{job}, /jobs/{job}/points/{index}: the page (the script draws the view).
async fn page(headers: HeaderMap) -> Response {
    cached(&headers, "text/html; charset=utf-8", &etags()[0], PAGE)
}

/// Any address no route serves. A browser's navigation (a GET that accepts HTML, outside
/// `/api/`) gets the page with status 404, whose script says "No such page." with a link to
/// the jobs; anything else, the API's JSON 404.
pub(crate) async fn fallback(method: Method, uri: axum::http::Uri, headers: HeaderMap) -> Response {
    let navigation = method == Method::GET
        && !uri.path().starts_with("/api/")
        && headers
            .get(header::ACCEPT)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.contains("text/html"));
    if navigation {
        return (
            StatusCode::NOT_FOUND,
            [
                (header::CONTENT_TYPE, "text/html; charset=utf-8"),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            PAGE,
        )
            .into_response();
    }
    ApiError::NotFound("no such route".into()).into_response()
}

/// `/assets/palette.js`: the regime palette of the figures (`rotorsweep_plot::palette`) as the
/// module the page's regimes.js imports, generated once from the one table, with its ETag.
fn palette() -> &'static (String, String) {
    static PALETTE: OnceLock<(String, String)> = OnceLock::new();
    PALETTE.get_or_init(|| {
        let body = rotorsweep_plot::palette::js_module();
        let tag = format!("\"{:016x}\"", fnv1a(body.as_bytes()));
        (body, tag)
    })
}

/// GET /assets/{file}.
async fn asset(headers: HeaderMap, Path(file): Path<String>) -> Result<Response, ApiError> {
    if file == "palette.js" {
        let (body, tag) = palette();
        return Ok(cached(&headers, JS, tag, body));
    }
    let (k, (_, content_type, body)) = ASSETS
        .iter()
        .enumerate()
        .find(|(_, a)| a.0 == file)
        .ok_or_else(|| ApiError::NotFound(format!("no asset {file:?}")))?;
    Ok(cached(&headers, content_type, &etags()[k + 1], body))
}
