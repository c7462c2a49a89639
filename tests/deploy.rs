//! The Kubernetes manifests of deploy/kubernetes checked for shape: every YAML document of every
//! file parses, names its kind, apiVersion and metadata.name, and every rotorsweep container
//! says what a worker needs (an image, an explicit command, the server's URL, the token from a
//! Secret rather than in the manifest, CPU and memory resources, and as many compute threads as
//! CPUs). A cluster is not needed to find a manifest that could never have worked.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_yaml::Value;

fn manifests() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/kubernetes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml" || e == "yml"))
        .collect();
    files.sort();
    files
}

/// Every document of a YAML file (`---` separated); empty documents are skipped.
fn documents(text: &str) -> Result<Vec<Value>, serde_yaml::Error> {
    let mut out = Vec::new();
    for doc in serde_yaml::Deserializer::from_str(text) {
        let v = Value::deserialize(doc)?;
        if !v.is_null() {
            out.push(v);
        }
    }
    Ok(out)
}

fn get<'a>(v: &'a Value, path: &[&str]) -> Option<&'a Value> {
    path.iter().try_fold(v, |v, key| v.get(*key))
}

fn nonempty_str(v: Option<&Value>) -> bool {
    v.and_then(Value::as_str)
        .is_some_and(|s| !s.trim().is_empty())
}

/// The pod spec of a workload, if the kind has one.
fn pod_spec(doc: &Value) -> Option<&Value> {
    match doc.get("kind")?.as_str()? {
        "Pod" => doc.get("spec"),
        "Job" | "Deployment" | "StatefulSet" | "DaemonSet" | "ReplicaSet" => {
            get(doc, &["spec", "template", "spec"])
        }
        "CronJob" => get(doc, &["spec", "jobTemplate", "spec", "template", "spec"]),
        _ => None,
    }
}

/// A CPU quantity in whole cores ("2", 2, "2000m").
fn cores(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => match s.strip_suffix('m') {
            Some(milli) => milli.parse::<f64>().ok().map(|m| m / 1000.0),
            None => s.parse().ok(),
        },
        _ => None,
    }
}

/// What is wrong with one document (empty: nothing).
fn problems(doc: &Value) -> Vec<String> {
    let mut p = Vec::new();
    for field in [&["kind"][..], &["apiVersion"], &["metadata", "name"]] {
        if !nonempty_str(get(doc, field)) {
            p.push(format!("no {}", field.join(".")));
        }
    }
    let Some(spec) = pod_spec(doc) else {
        return p;
    };
    let containers = spec.get("containers").and_then(Value::as_sequence);
    let Some(containers) = containers.filter(|c| !c.is_empty()) else {
        p.push("a workload without containers".into());
        return p;
    };
    for c in containers {
        let name = c
            .get("name")
            .and_then(Value::as_str)
            .unwrap_or("?")
            .to_owned();
        let mut bad = |what: &str| p.push(format!("container {name}: {what}"));
        if !nonempty_str(c.get("image")) {
            bad("no image");
        }
        let command: Vec<&str> = c
            .get("command")
            .and_then(Value::as_sequence)
            .map(|s| s.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        if command.is_empty() {
            bad("no command (do not rely on the image's entry point)");
        }
        let env = c
            .get("env")
            .and_then(Value::as_sequence)
            .cloned()
            .unwrap_or_default();
        let var = |n: &str| {
            env.iter()
                .find(|e| e.get("name").and_then(Value::as_str) == Some(n))
        };
        if command.contains(&"worker") {
            match var("ROTORSWEEP_SERVER") {
                Some(e) if nonempty_str(e.get("value")) || e.get("valueFrom").is_some() => {}
                _ => bad("no ROTORSWEEP_SERVER"),
            }
            match var("ROTORSWEEP_TOKEN") {
                Some(e) if e.get("value").is_some() => {
                    bad("ROTORSWEEP_TOKEN written in the manifest: take it from a Secret")
                }
                Some(e)
                    if nonempty_str(get(e, &["valueFrom", "secretKeyRef", "name"]))
                        && nonempty_str(get(e, &["valueFrom", "secretKeyRef", "key"])) => {}
                _ => bad("ROTORSWEEP_TOKEN not from a Secret (valueFrom.secretKeyRef)"),
            }
        }
        let cpu = get(c, &["resources", "requests", "cpu"]).and_then(cores);
        if cpu.is_none() {
            bad("no resources.requests.cpu");
        }
        for field in [["requests", "memory"], ["limits", "memory"]] {
            if get(c, &["resources", field[0], field[1]]).is_none_or(Value::is_null) {
                bad(&format!("no resources.{}.{}", field[0], field[1]));
            }
        }
        // A worker computes on --threads threads (default: every core of the node it lands
        // on), so without the flag a 2-CPU pod on a 64-core node runs 64 threads, throttled.
        if command.contains(&"worker") {
            let threads = command
                .iter()
                .position(|a| *a == "--threads")
                .and_then(|i| command.get(i + 1))
                .and_then(|t| t.parse::<f64>().ok());
            match (threads, cpu) {
                (Some(t), Some(c)) if t == c.ceil() => {}
                (Some(t), Some(c)) => bad(&format!("--threads {t} for {c} CPUs requested")),
                (None, _) => bad("no --threads (it would default to the node's cores)"),
                _ => {}
            }
        }
    }
    p
}

#[test]
fn every_kubernetes_document_has_the_fields_a_worker_needs() {
    let files = manifests();
    assert!(!files.is_empty(), "no manifests in deploy/kubernetes");
    let mut workers = 0;
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let docs = documents(&text).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        assert!(!docs.is_empty(), "{}: no document", file.display());
        for (i, doc) in docs.iter().enumerate() {
            let p = problems(doc);
            assert!(p.is_empty(), "{} document {i}: {p:?}", file.display());
            workers += pod_spec(doc).map_or(0, |s| s["containers"].as_sequence().unwrap().len());
        }
    }
    assert!(workers > 0, "no workload among {files:?}");
}

#[test]
fn the_shape_check_finds_what_a_broken_manifest_lacks() {
    let broken = r#"
apiVersion: batch/v1
kind: Job
metadata: {name: w}
spec:
  template:
    spec:
      containers:
        - name: worker
          image: rotorsweep:latest
          command: [rotorsweep, worker]
          env:
            - {name: ROTORSWEEP_TOKEN, value: rs_secret}
          resources:
            requests: {cpu: "2"}
---
kind: Service
metadata: {}
"#;
    let docs = documents(broken).unwrap();
    assert_eq!(docs.len(), 2);
    let p = problems(&docs[0]).join("; ");
    for expected in [
        "no ROTORSWEEP_SERVER",
        "ROTORSWEEP_TOKEN written in the manifest",
        "no resources.requests.memory",
        "no resources.limits.memory",
        "no --threads",
    ] {
        assert!(p.contains(expected), "{expected:?} not in {p:?}");
    }
    let p = problems(&docs[1]).join("; ");
    assert!(
        p.contains("no apiVersion") && p.contains("no metadata.name"),
        "{p}"
    );
    // And the millicore form of a CPU quantity.
    assert_eq!(cores(&Value::String("1500m".into())), Some(1.5));
}

/// The value of `key=` in the `[Service]` section of a systemd unit (the last one wins, as
/// in systemd).
fn unit_setting(unit: &str, key: &str) -> Option<String> {
    let mut section = "";
    let mut found = None;
    for line in unit.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line;
        } else if section == "[Service]" && !line.starts_with('#') {
            if let Some((k, v)) = line.split_once('=') {
                if k.trim() == key {
                    found = Some(v.trim().to_owned());
                }
            }
        }
    }
    found
}

#[test]
fn the_server_unit_keeps_its_files_private_and_has_descriptors_for_its_connections() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/systemd/rotorsweep.service");
    let unit = std::fs::read_to_string(path).unwrap();
    assert_eq!(unit_setting(&unit, "UMask").as_deref(), Some("0077"));
    let nofile: u64 = unit_setting(&unit, "LimitNOFILE")
        .expect("no LimitNOFILE")
        .parse()
        .expect("LimitNOFILE is one number");
    // Above the 1,024 at which a thousand idle sockets starved /healthz (issue 18).
    assert!(nofile >= 16_384, "LimitNOFILE={nofile}");
    assert_eq!(
        unit_setting("[Service]\nUMask=0022\n# UMask=0077\n", "UMask").as_deref(),
        Some("0022")
    );
}
