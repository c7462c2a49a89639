//! openapi.yaml (at the workspace root) against the router: the same set of (method, path), and
//! the conventions every documented operation must keep.

use std::collections::BTreeSet;

use serde_yaml::Value;

const METHODS: &[&str] = &[
    "get", "put", "post", "delete", "patch", "head", "options", "trace",
];

fn spec() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../openapi.yaml");
    let text = std::fs::read_to_string(path).expect("openapi.yaml at the workspace root");
    serde_yaml::from_str(&text).expect("openapi.yaml parses")
}

/// Every (METHOD, path) with its operation object.
fn operations(spec: &Value) -> Vec<(String, String, Value)> {
    let mut out = Vec::new();
    let paths = spec["paths"].as_mapping().expect("paths is a mapping");
    for (path, item) in paths {
        let path = path.as_str().expect("path keys are strings");
        for (key, op) in item.as_mapping().expect("a path item is a mapping") {
            let key = key.as_str().expect("keys are strings");
            if METHODS.contains(&key) {
                out.push((key.to_uppercase(), path.to_owned(), op.clone()));
            }
        }
    }
    out
}

/// Follows a local `$ref` (one level is all the document uses for responses).
fn resolve<'a>(spec: &'a Value, v: &'a Value) -> &'a Value {
    match v.get("$ref").and_then(Value::as_str) {
        Some(r) => {
            let mut node = spec;
            for part in r.trim_start_matches("#/").split('/') {
                node = &node[part];
            }
            node
        }
        None => v,
    }
}

#[test]
fn openapi_documents_exactly_the_routes_of_the_router() {
    let spec = spec();
    let documented: BTreeSet<(String, String)> = operations(&spec)
        .into_iter()
        .map(|(m, p, _)| (m, p))
        .collect();
    let served: BTreeSet<(String, String)> = rotorsweep_server::route_list()
        .into_iter()
        .map(|(m, p)| (m.as_str().to_owned(), p.to_owned()))
        .collect();
    let undocumented: Vec<_> = served.difference(&documented).collect();
    let unserved: Vec<_> = documented.difference(&served).collect();
    assert!(
        undocumented.is_empty() && unserved.is_empty(),
        "served but not in openapi.yaml: {undocumented:?}; in openapi.yaml but not served: {unserved:?}"
    );
    assert!(served.len() >= 15, "{served:?}");
}

#[test]
fn route_list_has_no_duplicates() {
    let list = rotorsweep_server::route_list();
    let set: BTreeSet<_> = list.iter().map(|(m, p)| (m.as_str(), *p)).collect();
    assert_eq!(set.len(), list.len());
}

#[test]
fn every_error_response_has_the_error_shape() {
    let spec = spec();
    for (method, path, op) in operations(&spec) {
        for (status, response) in op["responses"].as_mapping().expect("responses") {
            let status = status.as_str().expect("quoted status codes");
            if !(status.starts_with('4') || status.starts_with('5')) {
                continue;
            }
            let response = resolve(&spec, response);
            let schema = &response["content"]["application/json"]["schema"]["$ref"];
            assert_eq!(
                schema.as_str(),
                Some("#/components/schemas/Error"),
                "{method} {path} {status} must use the Error schema"
            );
        }
    }
}

#[test]
fn every_api_call_needs_a_token_and_documents_401_and_500() {
    let spec = spec();
    assert_eq!(
        spec["components"]["securitySchemes"]["bearerAuth"]["scheme"].as_str(),
        Some("bearer")
    );
    for (method, path, op) in operations(&spec) {
        let public = op
            .get("security")
            .and_then(Value::as_sequence)
            .is_some_and(|s| s.is_empty());
        assert_eq!(
            public,
            !path.starts_with("/api/v1"),
            "{method} {path}: /api/v1 needs the token, nothing else does"
        );
        let responses = op["responses"].as_mapping().expect("responses");
        let has = |code: &str| responses.contains_key(Value::from(code));
        if !public {
            assert!(has("401"), "{method} {path} lacks 401");
            assert!(has("500"), "{method} {path} lacks 500");
        }
        if path.contains("{id}") {
            assert!(has("404"), "{method} {path} lacks 404");
        }
        let changes = method == "DELETE"
            || ["pause", "resume", "cancel", "retry"]
                .iter()
                .any(|a| path.ends_with(a));
        if changes {
            assert!(has("403"), "{method} {path} lacks 403");
        }
    }
}

#[test]
fn request_schemas_reject_unknown_fields() {
    let spec = spec();
    let schemas = spec["components"]["schemas"].as_mapping().expect("schemas");
    for name in [
        "JobSpec",
        "ModelSpec",
        "PhysicalSpec",
        "NumericsSpec",
        "OutputsSpec",
        "Axis",
    ] {
        let schema = &schemas[Value::from(name)];
        assert_eq!(
            schema["additionalProperties"].as_bool(),
            Some(false),
            "{name} must set additionalProperties: false (the server rejects unknown fields)"
        );
    }
}

#[test]
fn every_operation_has_an_access_class_and_the_server_applies_it() {
    let spec = spec();
    for (method, path, op) in operations(&spec) {
        let class = op["x-access"].as_str();
        let parsed = class.and_then(rotorsweep_server::Access::parse);
        assert!(
            parsed.is_some(),
            "{method} {path}: x-access must be one of public, read, read-costly, member, owner, admin, lease (is {class:?})"
        );
        let m: reqwest::Method = method.parse().unwrap();
        assert_eq!(
            rotorsweep_server::access_of(&m, &path).as_str(),
            class.unwrap(),
            "{method} {path}"
        );
        let public = class == Some("public");
        let responses = op["responses"].as_mapping().expect("responses");
        if !public {
            for code in ["403", "429"] {
                assert!(
                    responses.contains_key(Value::from(code)),
                    "{method} {path} lacks {code} (worker tokens, rate limit)"
                );
            }
        }
    }
}
