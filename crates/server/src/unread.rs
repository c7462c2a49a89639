//! Closing the connection after an answer given before the request's body was read to its end.
//!
//! HTTP/1.1 keeps a connection for the next request only once this one's body has been read:
//! the unread rest would be taken for the next request's head. hyper copes by dropping such a
//! connection after the answer, but without saying so, and a client that sent its next request
//! on it in the meantime sees that request fail (reqwest's `IncompleteMessage`). Every answer
//! that refuses a request before its body is read (the guard's 401, 403 and 429, a 413 for a
//! declared length past a route's bound, a 415, a report too large for its lease) therefore says
//! `Connection: close`, so the client opens a new connection for its next request. One layer
//! sees every route, the fallback and the layers' own answers, so no refusal can forget it.

use std::pin::Pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};

use axum::body::{Body, Bytes};
use axum::extract::Request;
use axum::http::{header, HeaderValue};
use axum::middleware::Next;
use axum::response::Response;
use http_body::{Body as _, Frame, SizeHint};

/// A request body that notes when it has been read to its end.
struct Tracked {
    inner: Body,
    ended: Arc<AtomicBool>,
}

impl http_body::Body for Tracked {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        let polled = Pin::new(&mut self.inner).poll_frame(cx);
        match &polled {
            Poll::Ready(None) => self.ended.store(true, Ordering::Relaxed),
            Poll::Ready(Some(Ok(_))) if self.inner.is_end_stream() => {
                self.ended.store(true, Ordering::Relaxed)
            }
            _ => {}
        }
        polled
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}

/// Runs the request with its body tracked, and adds `Connection: close` to the answer when the
/// request had a body that was not read to its end.
pub(crate) async fn close_if_unread(req: Request, next: Next) -> Response {
    let (parts, body) = req.into_parts();
    // No body (a GET, or Content-Length: 0): nothing can be left unread. HTTP/2 has streams, not
    // a byte stream a connection shares, and forbids the header.
    if body.is_end_stream() || parts.version >= axum::http::Version::HTTP_2 {
        return next.run(Request::from_parts(parts, body)).await;
    }
    let ended = Arc::new(AtomicBool::new(false));
    let tracked = Tracked {
        inner: body,
        ended: ended.clone(),
    };
    let mut response = next
        .run(Request::from_parts(parts, Body::new(tracked)))
        .await;
    if !ended.load(Ordering::Relaxed) {
        response
            .headers_mut()
            .insert(header::CONNECTION, HeaderValue::from_static("close"));
    }
    response
}
