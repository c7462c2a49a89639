//! The security headers every response carries: API answers, the dashboard page and its
//! assets, figures, 304s and every error (404 fallback, 405, 401, 413) alike, because the
//! middleware sits outermost in [`crate::router`].
//!
//! Why each one:
//!
//! - `Content-Security-Policy` ([`CONTENT_SECURITY_POLICY`]): the page may run only the
//!   scripts and style sheets it loads from this origin, talk only to this origin, and be
//!   framed by nobody. A string that escaped into markup (a job name, a path segment) could
//!   then not run: there is no inline script, no inline style, no `on...=` handler, no
//!   `eval`. The dashboard is built for it (its assets set `element.style` from script, which
//!   the policy allows, and never write markup from data). The same policy on an SVG figure
//!   or a JSON answer opened directly keeps them inert too.
//! - `Referrer-Policy: no-referrer`: no request the page makes says which address it came
//!   from, so that a token an old `/?token=` link put into the address cannot reach the
//!   server's assets' logs or any other site in a `Referer`.
//! - `X-Content-Type-Options: nosniff`: a JSON or CSV answer that holds a user's strings is
//!   never taken for a script or a page.
//! - `X-Frame-Options: DENY`: `frame-ancestors 'none'` for browsers that predate it
//!   (clickjacking the owner's delete button).
//!
//! A handler that sets one of these itself keeps its own value.

use axum::extract::Request;
use axum::http::{header, HeaderName, HeaderValue};
use axum::middleware::Next;
use axum::response::Response;

/// The dashboard's policy: everything from this origin only, images also from `data:` (the
/// page's empty icon) and `blob:` (downloads), no plugins, no `<base>`, forms post here only,
/// and no framing.
pub(crate) const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self'; \
     style-src 'self'; img-src 'self' data: blob:; connect-src 'self'; object-src 'none'; \
     base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

/// Every header this module adds, with its value.
pub(crate) fn headers() -> [(HeaderName, HeaderValue); 4] {
    [
        (
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(CONTENT_SECURITY_POLICY),
        ),
        (
            header::REFERRER_POLICY,
            HeaderValue::from_static("no-referrer"),
        ),
        (
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        ),
        (header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY")),
    ]
}

/// The middleware: adds [`headers`] to the response unless the handler set them.
pub(crate) async fn add_headers(request: Request, next: Next) -> Response {
    let mut response = next.run(request).await;
    let h = response.headers_mut();
    for (name, value) in headers() {
        h.entry(name).or_insert(value);
    }
    response
}
