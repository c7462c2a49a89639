//! The API reference the server serves (docs/api.md, "The reference page"), against the real
//! `rotorsweep serve` binary: `/api/openapi.json` is openapi.yaml parsed, value for value;
//! `/api/openapi.yaml` is the file byte for byte; `/api/docs` and its script are served
//! without a token, with the security headers every answer carries, and revalidate as 304s.
//! (That the page draws every operation, with no console error or CSP violation, is the
//! browser test's: tests/browser/test_dashboard.py.)

mod common;

use common::Server;
use reqwest::header::{CONTENT_TYPE, ETAG, IF_NONE_MATCH};
use reqwest::Method;
use serde_json::Value as Json;
use serde_yaml::Value as Yaml;

/// The headers every answer must carry (crates/server/src/http/security.rs).
const SECURITY_HEADERS: &[(&str, &str)] = &[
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

fn openapi_text() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml")).unwrap()
}

/// Asserts that `json` holds what `yaml` holds, walking both: a mapping's keys as JSON's
/// strings (YAML's `200:` is the number 200, JSON's key "200"), numbers equal as numbers,
/// strings, booleans, nulls and sequences element by element. `at` names the place.
fn assert_same(yaml: &Yaml, json: &Json, at: &str) {
    match (yaml, json) {
        (Yaml::Null, Json::Null) => {}
        (Yaml::Bool(a), Json::Bool(b)) => assert_eq!(a, b, "{at}"),
        (Yaml::String(a), Json::String(b)) => assert_eq!(a, b, "{at}"),
        (Yaml::Number(a), Json::Number(b)) => {
            if let (Some(x), Some(y)) = (a.as_i64(), b.as_i64()) {
                assert_eq!(x, y, "{at}");
            } else {
                let (x, y) = (a.as_f64().unwrap(), b.as_f64().unwrap());
                assert_eq!(x.to_bits(), y.to_bits(), "{at}: {x} vs {y}");
            }
        }
        (Yaml::Sequence(a), Json::Array(b)) => {
            assert_eq!(a.len(), b.len(), "{at}: length");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert_same(x, y, &format!("{at}[{i}]"));
            }
        }
        (Yaml::Mapping(a), Json::Object(b)) => {
            assert_eq!(a.len(), b.len(), "{at}: number of keys");
            for (k, v) in a {
                let key = match k {
                    Yaml::String(s) => s.clone(),
                    Yaml::Number(n) => n.to_string(),
                    Yaml::Bool(b) => b.to_string(),
                    other => panic!("{at}: a key of another kind: {other:?}"),
                };
                let got = b
                    .get(&key)
                    .unwrap_or_else(|| panic!("{at}: key {key:?} missing from the JSON"));
                assert_same(v, got, &format!("{at}.{key}"));
            }
        }
        (a, b) => panic!("{at}: YAML {a:?} against JSON {b:?}"),
    }
}

fn assert_security_headers(r: &reqwest::blocking::Response, what: &str) {
    for (name, value) in SECURITY_HEADERS {
        let got = r.headers().get(*name).map(|v| v.to_str().unwrap());
        assert_eq!(got, Some(*value), "{what}: {name}");
    }
}

#[test]
fn served_openapi_json_is_the_yaml_parsed_and_the_page_carries_the_security_headers() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&dir.path().join("reference.db"), 0);

    // The JSON form, without a token: the YAML's every value.
    let r = server
        .req(Method::GET, "/api/openapi.json", None)
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_security_headers(&r, "openapi.json");
    assert!(
        r.headers()[CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("application/json"),
        "{:?}",
        r.headers()[CONTENT_TYPE]
    );
    let served: Json = r.json().unwrap();
    let yaml: Yaml = serde_yaml::from_str(&openapi_text()).unwrap();
    assert_same(&yaml, &served, "$");
    // Every operation is there with its access class (what the page shows beside each).
    let ops: usize = served["paths"]
        .as_object()
        .unwrap()
        .values()
        .map(|item| {
            item.as_object()
                .unwrap()
                .iter()
                .filter(|(k, _)| k.as_str() != "parameters")
                .inspect(|(k, op)| assert!(op["x-access"].is_string(), "{k}: no x-access"))
                .count()
        })
        .sum();
    assert_eq!(ops, rotorsweep_server::route_list().len());
    assert_eq!(
        served["paths"]["/api/docs"]["get"]["x-access"], "public",
        "the reference itself is documented"
    );

    // The YAML as written, byte for byte.
    let r = server
        .req(Method::GET, "/api/openapi.yaml", None)
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_security_headers(&r, "openapi.yaml");
    assert_eq!(r.text().unwrap(), openapi_text());

    // The page and its script: public, the headers, and the script it loads is ours.
    let r = server.req(Method::GET, "/api/docs", None).send().unwrap();
    assert_eq!(r.status(), 200);
    assert_security_headers(&r, "/api/docs");
    assert!(r.headers()[CONTENT_TYPE]
        .to_str()
        .unwrap()
        .starts_with("text/html"));
    let tag = r.headers()[ETAG].clone();
    let page = r.text().unwrap();
    assert!(
        page.contains(r#"<script type="module" src="/assets/reference.js">"#),
        "{page}"
    );
    assert!(!page.contains("<script>"), "no inline script: {page}");
    let r = server
        .req(Method::GET, "/assets/reference.js", None)
        .send()
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_security_headers(&r, "reference.js");
    let script = r.text().unwrap();
    assert!(
        script.contains("/api/openapi.json"),
        "reads the served JSON"
    );
    assert!(!script.contains("innerHTML"), "builds no markup from data");

    // Revalidation: the page's ETag answers 304, with the headers still on.
    let r = server
        .req(Method::GET, "/api/docs", None)
        .header(IF_NONE_MATCH, tag)
        .send()
        .unwrap();
    assert_eq!(r.status(), 304);
    assert_security_headers(&r, "/api/docs 304");
}
