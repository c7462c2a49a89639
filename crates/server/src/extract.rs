//! Extractors whose rejections have the API's error shape (axum's own answer in plain text):
//! a JSON body ([`JsonText`]), query parameters ([`Params`]), and path ids ([`JobId`],
//! [`JobPoint`]).

use std::collections::HashMap;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, FromRequestParts, Path, Query, Request};
use axum::http::header::CONTENT_TYPE;
use axum::http::request::Parts;
use axum::http::StatusCode;

use crate::error::ApiError;

/// A JSON request body as text, not yet parsed: the handler parses it with the parser that
/// reports the field at fault (the job spec's). 415 unless `Content-Type` is
/// `application/json` (or `application/*+json`), 413 past the body limit, 400 for non-UTF-8.
#[derive(Debug)]
pub struct JsonText(pub String);

/// A `Content-Type` value's type and subtype, lower case, without its parameters.
pub(crate) fn media_essence(content_type: &str) -> String {
    content_type
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase()
}

/// Whether a `Content-Type` value is JSON.
pub(crate) fn is_json(content_type: &str) -> bool {
    let essence = media_essence(content_type);
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

impl<S: Send + Sync> FromRequest<S> for JsonText {
    type Rejection = ApiError;

    async fn from_request(request: Request, state: &S) -> Result<JsonText, ApiError> {
        let json = request
            .headers()
            .get(CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .is_some_and(is_json);
        if !json {
            return Err(ApiError::UnsupportedMediaType);
        }
        let bytes = Bytes::from_request(request, state)
            .await
            .map_err(|e: BytesRejection| {
                if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                    ApiError::PayloadTooLarge
                } else {
                    ApiError::BadRequest {
                        code: "invalid_body",
                        message: format!("could not read the body: {e}"),
                        field: None,
                    }
                }
            })?;
        // Into a Vec without a copy (the body's buffer is not shared).
        match String::from_utf8(Vec::from(bytes)) {
            Ok(text) => Ok(JsonText(text)),
            Err(_) => Err(ApiError::BadRequest {
                code: "invalid_json",
                message: "the body is not UTF-8 text".into(),
                field: None,
            }),
        }
    }
}

/// The bytes of request bodies all routes together may hold at once (in KiB permits), so that
/// many concurrent large bodies queue instead of growing memory: 64 MiB.
pub(crate) const BODY_BUDGET_KIB: usize = 64 * 1024;

/// The process-wide body budget (one for every router, so that several routers in one test
/// process share it as one server's routes do).
static BODY_BUDGET: tokio::sync::Semaphore = tokio::sync::Semaphore::const_new(BODY_BUDGET_KIB);

/// Middleware of a route whose bodies may be up to `limit` bytes: takes the body's share of the
/// budget (its Content-Length, else the route's limit, at most the whole budget) before the
/// body is read and holds it until the answer is made, which covers the parsed form too.
/// Requests that declare an empty body take nothing.
pub(crate) async fn body_budget(
    limit: usize,
    request: Request,
    next: axum::middleware::Next,
) -> axum::response::Response {
    let declared = request
        .headers()
        .get(axum::http::header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    let bodiless = matches!(
        *request.method(),
        axum::http::Method::GET | axum::http::Method::HEAD
    );
    let bytes = match declared {
        Some(n) => usize::try_from(n).unwrap_or(usize::MAX).min(limit),
        None if bodiless => 0,
        None => limit,
    };
    let kib = bytes.div_ceil(1024).min(BODY_BUDGET_KIB);
    if kib == 0 {
        return next.run(request).await;
    }
    // u32 permits: the budget is far below u32::MAX KiB.
    let Ok(_permit) = BODY_BUDGET.acquire_many(kib as u32).await else {
        return axum::response::IntoResponse::into_response(ApiError::Unavailable(
            "the server is shutting down".into(),
        ));
    };
    next.run(request).await
}

/// The default and the largest `limit` of a listing (jobs, points, audit entries).
pub(crate) const DEFAULT_LIMIT: u64 = 100;
/// See [`DEFAULT_LIMIT`].
pub(crate) const MAX_LIMIT: u64 = 1000;
/// The largest `offset` (SQLite integers are i64).
pub(crate) const MAX_OFFSET: u64 = i64::MAX as u64;

/// The page a listing asks for (`limit`, `offset`), read by [`Params::page`]: every paged
/// route reads it, and answers its `next_offset`, the same way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Page {
    /// At most this many rows (1..=[`MAX_LIMIT`], default [`DEFAULT_LIMIT`]).
    pub limit: u64,
    /// Rows skipped before the page (0..=[`MAX_OFFSET`], default 0).
    pub offset: u64,
}

impl Page {
    /// The rows to ask the store for: one more than the page, which tells whether there is a
    /// next one.
    pub(crate) fn fetch(self) -> u64 {
        self.limit + 1
    }

    /// Cuts `rows`, fetched with [`Page::fetch`], to the page; returns the answer's
    /// `next_offset` (None on the last page).
    pub(crate) fn cut<T>(self, rows: &mut Vec<T>) -> Option<u64> {
        let more = rows.len() as u64 > self.limit;
        rows.truncate(self.limit as usize);
        more.then(|| self.offset + self.limit)
    }
}

/// Query parameters by name, read with typed getters whose errors name the parameter.
/// Unknown parameters are ignored, as is usual for a query string.
#[derive(Debug, Default)]
pub struct Params(HashMap<String, String>);

impl<S: Send + Sync> FromRequestParts<S> for Params {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Params, ApiError> {
        match Query::<HashMap<String, String>>::from_request_parts(parts, state).await {
            Ok(Query(map)) => Ok(Params(map)),
            Err(e) => Err(ApiError::BadRequest {
                code: "invalid_parameter",
                message: format!("the query string does not parse: {e}"),
                field: None,
            }),
        }
    }
}

impl Params {
    /// An integer parameter in `min..=max`, `default` when absent.
    pub fn int(&self, name: &str, default: u64, min: u64, max: u64) -> Result<u64, ApiError> {
        let Some(raw) = self.0.get(name) else {
            return Ok(default);
        };
        let value: u64 = parse_decimal(raw).ok_or_else(|| {
            ApiError::invalid_parameter(name, format!("{name} must be an integer, not {raw:?}"))
        })?;
        if value < min || value > max {
            return Err(ApiError::out_of_range(
                name,
                format!("{name} must be in {min}..={max}, not {value}"),
            ));
        }
        Ok(value)
    }

    /// The page of a listing: `limit` (checked first), then `offset`.
    pub(crate) fn page(&self) -> Result<Page, ApiError> {
        let limit = self.int("limit", DEFAULT_LIMIT, 1, MAX_LIMIT)?;
        let offset = self.int("offset", 0, 0, MAX_OFFSET)?;
        Ok(Page { limit, offset })
    }

    /// A finite number parameter in `(min_exclusive, max]`, `default` when absent.
    pub fn number(
        &self,
        name: &str,
        default: f64,
        min_exclusive: f64,
        max: f64,
    ) -> Result<f64, ApiError> {
        let Some(raw) = self.0.get(name) else {
            return Ok(default);
        };
        let value: f64 = raw.trim().parse().map_err(|_| {
            ApiError::invalid_parameter(name, format!("{name} must be a number, not {raw:?}"))
        })?;
        if !value.is_finite() || value <= min_exclusive || value > max {
            return Err(ApiError::out_of_range(
                name,
                format!("{name} must be greater than {min_exclusive} and at most {max}"),
            ));
        }
        Ok(value)
    }

    /// A boolean parameter (`true` or `1`, `false` or `0`), `default` when absent.
    pub fn flag(&self, name: &str, default: bool) -> Result<bool, ApiError> {
        match self.0.get(name).map(String::as_str) {
            None => Ok(default),
            Some("true" | "1") => Ok(true),
            Some("false" | "0") => Ok(false),
            Some(raw) => Err(ApiError::invalid_parameter(
                name,
                format!("{name} must be true or false, not {raw:?}"),
            )),
        }
    }

    /// A string parameter, if present.
    pub fn text(&self, name: &str) -> Option<&str> {
        self.0.get(name).map(String::as_str)
    }
}

/// A canonical unsigned decimal: ASCII digits only, no sign, no leading zero (except "0").
/// Ids and indices have exactly one spelling, so "017" or "+17" name nothing.
pub(crate) fn parse_decimal(s: &str) -> Option<u64> {
    let canonical =
        !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) && (s == "0" || !s.starts_with('0'));
    if canonical {
        s.parse().ok()
    } else {
        None
    }
}

/// A job id from the path. Any id that is not the decimal form of an existing job's id is a
/// 404 (docs/api.md: "404 for any job id that names no job, whatever its form"), never a 400; the
/// handler answers 404 for a well-formed id that names no job.
#[derive(Clone, Copy, Debug)]
pub struct JobId(pub i64);

/// A job id and a point index from the path; a malformed index is a 404 like a malformed id.
#[derive(Clone, Copy, Debug)]
pub struct JobPoint(pub i64, pub u64);

/// The named path parameters of the request; none at all if they do not decode.
async fn path_params<S: Send + Sync>(parts: &mut Parts, state: &S) -> HashMap<String, String> {
    Path::<HashMap<String, String>>::from_request_parts(parts, state)
        .await
        .map(|Path(map)| map)
        .unwrap_or_default()
}

fn job_id(params: &HashMap<String, String>) -> Result<i64, ApiError> {
    params
        .get("id")
        .and_then(|s| parse_decimal(s))
        .and_then(|v| i64::try_from(v).ok())
        .ok_or_else(ApiError::no_job)
}

impl<S: Send + Sync> FromRequestParts<S> for JobId {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<JobId, ApiError> {
        Ok(JobId(job_id(&path_params(parts, state).await)?))
    }
}

impl<S: Send + Sync> FromRequestParts<S> for JobPoint {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<JobPoint, ApiError> {
        let params = path_params(parts, state).await;
        let id = job_id(&params)?;
        let index = params
            .get("index")
            .and_then(|s| parse_decimal(s))
            .ok_or_else(|| ApiError::NotFound("no point with that index".into()))?;
        Ok(JobPoint(id, index))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_canonical_decimals_name_an_id() {
        assert_eq!(parse_decimal("17"), Some(17));
        assert_eq!(parse_decimal("0"), Some(0));
        for bad in [
            "",
            "017",
            "+17",
            "-1",
            "1e3",
            "abc",
            " 1",
            "99999999999999999999999",
        ] {
            assert_eq!(parse_decimal(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn json_content_types() {
        assert!(is_json("application/json"));
        assert!(is_json("Application/JSON; charset=utf-8"));
        assert!(is_json("application/merge-patch+json"));
        assert!(!is_json("text/plain"));
        assert!(!is_json("application/jsonx"));
    }
}
