//! The security headers (crates/server/src/http/security.rs) on every answer of the real router
//! over a real SQLite file and real HTTP: every route of `route_list` without a token and with
//! a member's, the fallback's 404, a 405, a 413, a 304, and the dashboard page under an old
//! `/?token=` link, which must not echo the token.

mod support;

use std::collections::BTreeSet;

use reqwest::{Client, Method, StatusCode};
use rotorsweep_server::{route_list, router, AppState};
use rotorsweep_store::Store;

/// What every response must carry, exactly.
const EXPECTED: &[(&str, &str)] = &[
    (
        "content-security-policy",
        "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; \
         connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; \
         frame-ancestors 'none'",
    ),
    ("referrer-policy", "no-referrer"),
    ("x-content-type-options", "nosniff"),
    ("x-frame-options", "DENY"),
];

struct Service {
    base: String,
    http: Client,
    alice: String,
    _dir: tempfile::TempDir,
}

async fn start() -> Service {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("headers.db")).await.unwrap();
    let (_, alice) = store.add_user("alice", false).await.unwrap();
    let app = router(AppState::new(store, 100_000));
    let base = support::serve(app).await;
    Service {
        base,
        http: Client::new(),
        alice,
        _dir: dir,
    }
}

/// A concrete path for a template: every `{param}` filled with a value of its kind.
fn fill(template: &str) -> String {
    template
        .split('/')
        .map(|part| match part {
            "{file}" => "app.js",
            // Names nothing (a token id 1 would be alice's own, which DELETE would end).
            p if p.starts_with('{') => "999",
            p => p,
        })
        .collect::<Vec<_>>()
        .join("/")
}

/// Asserts the headers on `r`, with `what` in the message; returns the status.
fn check(r: &reqwest::Response, what: &str) -> StatusCode {
    for (name, value) in EXPECTED {
        let got = r.headers().get(*name).map(|v| v.to_str().unwrap());
        assert_eq!(got, Some(*value), "{what} ({}): {name}", r.status());
        assert_eq!(
            r.headers().get_all(*name).iter().count(),
            1,
            "{what}: {name} once"
        );
    }
    r.status()
}

#[tokio::test]
async fn every_answer_carries_the_security_headers() {
    let s = start().await;
    // The fallback, a method a path does not have, a body past the
    // limit, an asset revalidated, and the page of an old sign-in link.
    let r = s.http.get(format!("{}/no/such/page", s.base)).send().await;
    assert_eq!(check(&r.unwrap(), "fallback"), StatusCode::NOT_FOUND);
    let r = s.http.delete(format!("{}/healthz", s.base)).send().await;
    assert_eq!(
        check(&r.unwrap(), "DELETE /healthz"),
        StatusCode::METHOD_NOT_ALLOWED
    );
    let r = s
        .http
        .post(format!("{}/api/v1/jobs", s.base))
        .bearer_auth(&s.alice)
        .header("content-type", "application/json")
        .body(vec![b' '; rotorsweep_server::BODY_LIMIT + 1])
        .send()
        .await;
    assert_eq!(
        check(&r.unwrap(), "a body past the limit"),
        StatusCode::PAYLOAD_TOO_LARGE
    );
    let first = s
        .http
        .get(format!("{}/assets/app.js", s.base))
        .send()
        .await
        .unwrap();
    let etag = first.headers()["etag"].clone();
    let r = s
        .http
        .get(format!("{}/assets/app.js", s.base))
        .header("if-none-match", etag)
        .send()
        .await;
    assert_eq!(
        check(&r.unwrap(), "revalidated asset"),
        StatusCode::NOT_MODIFIED
    );
    let secret = "rs_0123456789abcdef_secret";
    let r = s
        .http
        .get(format!("{}/?token={secret}", s.base))
        .send()
        .await
        .unwrap();
    assert_eq!(check(&r, "/?token="), StatusCode::OK);
    for (name, value) in r.headers() {
        assert!(
            !value.to_str().unwrap_or("").contains(secret),
            "header {name} echoes the token"
        );
    }
    assert!(
        !r.text().await.unwrap().contains(secret),
        "the page echoes the token"
    );

    let mut statuses = BTreeSet::new();
    let routes = route_list();
    assert!(routes.len() > 30, "{} routes", routes.len());
    for (method, template) in &routes {
        let url = format!("{}{}", s.base, fill(template));
        for token in [None, Some(&s.alice)] {
            let mut req = s.http.request(method.clone(), &url);
            if let Some(t) = token {
                req = req.bearer_auth(t);
            }
            if [Method::POST, Method::PUT, Method::PATCH].contains(method) {
                // A body no route accepts: its 400 (or the 404 of what the path names).
                req = req
                    .header("content-type", "application/json")
                    .body(r#"{"no_such_field": 1}"#);
            }
            let r = req.send().await.unwrap();
            let what = format!("{method} {template} (token: {})", token.is_some());
            statuses.insert(check(&r, &what));
        }
    }

    // The routes alone answered all of these, so every layer's own answer was seen too.
    for status in [200, 400, 401, 403, 404] {
        let status = StatusCode::from_u16(status).unwrap();
        assert!(statuses.contains(&status), "no {status} among {statuses:?}");
    }
}

#[tokio::test]
async fn a_head_request_and_an_options_request_carry_them_too() {
    let s = start().await;
    for (method, path) in [
        (Method::HEAD, "/"),
        (Method::HEAD, "/api/v1/jobs"),
        (Method::OPTIONS, "/api/v1/jobs"),
    ] {
        let r = s
            .http
            .request(method.clone(), format!("{}{path}", s.base))
            .send()
            .await
            .unwrap();
        check(&r, &format!("{method} {path}"));
    }
}
