//! The API reference, served by the server itself so that it works offline and always
//! describes the binary that serves it: `GET /api/docs` is a page of our own
//! (assets/reference.html and assets/reference.js) that renders every operation of
//! openapi.yaml from `GET /api/openapi.json`; `GET /api/openapi.yaml` is the document
//! as written.
//!
//! The document is the one the server already embeds to read each route's `x-access`
//! (`crate::auth::OPENAPI`), so the reference, the access classes and the router cannot come
//! from different files. The JSON form is converted once, on first request, from the parsed
//! YAML (serde_yaml's value serialised by serde_json: YAML's integer keys such as the response
//! codes become the strings JSON needs). The page, like the dashboard, builds every element
//! from data as text (assets/dom.js), so it runs under the same Content-Security-Policy.

use std::sync::OnceLock;

use axum::http::{HeaderMap, Method};
use axum::response::Response;

use super::dashboard::cached;
use super::Route;
use crate::auth::OPENAPI;
use crate::error::ApiError;

/// The reference page (its script draws the operations).
const PAGE: &str = include_str!("../../assets/reference.html");

pub(super) fn routes() -> Vec<Route> {
    vec![
        Route::new(Method::GET, "/api/docs", page),
        Route::new(Method::GET, "/api/openapi.json", openapi_json),
        Route::new(Method::GET, "/api/openapi.yaml", openapi_yaml),
    ]
}

/// A strong ETag of `body` (the bytes change only with the binary).
fn etag(body: &str) -> String {
    format!("\"{:016x}\"", super::dashboard::fnv1a(body.as_bytes()))
}

/// openapi.yaml as JSON text with its ETag, converted once; an error if the embedded
/// document does not parse (which the openapi test would have caught first).
fn json_form() -> Result<&'static (String, String), String> {
    static JSON: OnceLock<Result<(String, String), String>> = OnceLock::new();
    JSON.get_or_init(|| {
        let doc: serde_yaml::Value = serde_yaml::from_str(OPENAPI).map_err(|e| e.to_string())?;
        let text = serde_json::to_string(&doc).map_err(|e| e.to_string())?;
        let tag = etag(&text);
        Ok((text, tag))
    })
    .as_ref()
    .map_err(Clone::clone)
}

/// GET /api/docs: the reference page.
async fn page(headers: HeaderMap) -> Response {
    static TAG: OnceLock<String> = OnceLock::new();
    let tag = TAG.get_or_init(|| etag(PAGE));
    cached(&headers, "text/html; charset=utf-8", tag, PAGE)
}

/// GET /api/openapi.json: the contract as JSON.
async fn openapi_json(headers: HeaderMap) -> Result<Response, ApiError> {
    let (text, tag) = json_form().map_err(|e| {
        ApiError::Internal(anyhow::anyhow!(
            "the embedded openapi.yaml does not parse: {e}"
        ))
    })?;
    Ok(cached(&headers, "application/json", tag, text))
}

/// GET /api/openapi.yaml: the contract as written.
async fn openapi_yaml(headers: HeaderMap) -> Response {
    static TAG: OnceLock<String> = OnceLock::new();
    let tag = TAG.get_or_init(|| etag(OPENAPI));
    cached(&headers, "application/yaml", tag, OPENAPI)
}
