//! The Parquet downloads of the real server and `rotorsweep sweep --out x.parquet`, read back
//! with the parquet crate's reader: every value bitwise equal to the JSON of the same points
//! (the server's points.json, the sweep's --out x.json), and the routes' errors those of the
//! CSV downloads.

mod common;

#[path = "../crates/parquet/tests/readback/mod.rs"]
mod readback;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use common::{user_add, Server, BIN};
use reqwest::Method;
use rotorsweep_spec::JobSpec;
use serde_json::{json, Value};

fn spec() -> Value {
    json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 10, "keep": 24},
        "outputs": {"lyapunov": true},
        "sweep": [{"param": "s", "start": 0.5, "stop": 3.0, "step": 0.05}]
    })
}

/// GET `path` with `token`: the status, the Content-Type and the body.
fn download(server: &Server, path: &str, token: Option<&str>) -> (u16, String, Vec<u8>) {
    let r = server.req(Method::GET, path, token).send().unwrap();
    let status = r.status().as_u16();
    let kind = r
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_owned())
        .unwrap_or_default();
    (status, kind, r.bytes().unwrap().to_vec())
}

#[test]
fn the_servers_parquet_downloads_are_its_points_json_bitwise() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let alice = user_add(&db, "alice", false);
    let server = Server::start(&db, 2);
    let spec = spec();
    let id = server.submit(&spec, &alice);
    server.wait_done(&id, &alice, Duration::from_secs(120));

    let (status, _, body) = download(
        &server,
        &format!("/api/v1/jobs/{id}/points.json"),
        Some(&alice),
    );
    assert_eq!(status, 200);
    let json: Value = serde_json::from_slice(&body).unwrap();
    let points = json["points"].as_array().unwrap();
    assert_eq!(points.len(), 51);
    let spec = JobSpec::parse(&spec.to_string()).unwrap();

    for (table, name) in [("points", "points.parquet"), ("samples", "samples.parquet")] {
        let (status, kind, body) =
            download(&server, &format!("/api/v1/jobs/{id}/{name}"), Some(&alice));
        assert_eq!(status, 200, "{name}");
        assert_eq!(kind, "application/vnd.apache.parquet");
        let path = dir.path().join(name);
        std::fs::write(&path, &body).unwrap();
        let file = readback::read(&path);
        assert_eq!(file.metadata["rotorsweep.job"], id);
        match table {
            "points" => readback::check_points(&file, &spec, points, true),
            _ => readback::check_samples(&file, points),
        }
    }
}

#[test]
fn parquet_downloads_answer_errors_as_the_csv_downloads_do() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    let server = Server::start(&db, 0);
    let id = server.submit(&spec(), &alice);
    for (path, token) in [
        (format!("/api/v1/jobs/{id}/"), None),
        (format!("/api/v1/jobs/{id}/"), Some(bob.as_str())),
        ("/api/v1/jobs/999/".to_owned(), Some(alice.as_str())),
        ("/api/v1/jobs/abc/".to_owned(), Some(alice.as_str())),
    ] {
        for (csv, parquet) in [
            ("points.csv", "points.parquet"),
            ("samples.csv", "samples.parquet"),
        ] {
            let (want, _, want_body) = download(&server, &format!("{path}{csv}"), token);
            let (got, kind, got_body) = download(&server, &format!("{path}{parquet}"), token);
            assert_eq!(got, want, "{path}{parquet}");
            if want != 200 {
                assert!(kind.starts_with("application/json"), "{kind}");
                let want: Value = serde_json::from_slice(&want_body).unwrap();
                let got: Value = serde_json::from_slice(&got_body).unwrap();
                assert_eq!(
                    got["error"]["code"], want["error"]["code"],
                    "{path}{parquet}"
                );
                assert_eq!(
                    got["error"]["field"], want["error"]["field"],
                    "{path}{parquet}"
                );
            }
        }
    }
    // A job with no finished point yet (no worker runs) is a file with the columns, no row.
    let (status, _, body) = download(
        &server,
        &format!("/api/v1/jobs/{id}/points.parquet"),
        Some(&alice),
    );
    assert_eq!(status, 200);
    let path = dir.path().join("empty.parquet");
    std::fs::write(&path, body).unwrap();
    let file = readback::read(&path);
    assert!(file.rows.is_empty());
    assert_eq!(file.columns[0].0, "index");
}

/// `rotorsweep sweep --spec SPEC --out DIR/NAME`.
fn sweep(dir: &Path, spec: &Value, name: &str) {
    let spec_path = dir.join("spec.json");
    std::fs::write(&spec_path, spec.to_string()).unwrap();
    let out = Command::new(BIN)
        .args(["sweep", "--threads", "2", "--spec"])
        .arg(&spec_path)
        .arg("--out")
        .arg(dir.join(name))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "sweep --out {name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn sweep_out_parquet_is_its_out_json_bitwise() {
    let dir = tempfile::tempdir().unwrap();
    // A continuation job: its points have a branch, and go through the chain runner. A new
    // continuation job converges by default, so its table has the convergence columns too.
    let spec = json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 10, "keep": 16},
        "sweep": [{"param": "s", "start": 0.5, "stop": 2.0, "step": 0.1, "continuation": "both"}]
    });
    for name in ["c.json", "c.parquet", "c.samples.parquet", "c.samples.csv"] {
        sweep(dir.path(), &spec, name);
    }
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("c.json")).unwrap()).unwrap();
    let points = json["points"].as_array().unwrap();
    let parsed = JobSpec::parse_new(&spec.to_string()).unwrap();
    let file = readback::read(&dir.path().join("c.parquet"));
    readback::check_points(&file, &parsed, points, false);
    assert!(!file.metadata.contains_key("rotorsweep.job"));
    readback::check_samples(
        &readback::read(&dir.path().join("c.samples.parquet")),
        points,
    );

    // --out x.samples.csv is the server's samples.csv table: the same rows, the same floats.
    let csv = std::fs::read_to_string(dir.path().join("c.samples.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(rotorsweep_spec::output::tidy_header()));
    let every_sample: Vec<(&Value, usize)> = points
        .iter()
        .flat_map(|p| (0..p["poincare"]["x"].as_array().unwrap().len()).map(move |k| (p, k)))
        .collect();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), every_sample.len());
    for (line, (p, k)) in rows.iter().zip(every_sample) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[0], p["index"].to_string());
        assert_eq!(cells[7], k.to_string());
        for (c, name) in ["x", "xdot", "y", "ydot"].iter().enumerate() {
            let v: f64 = cells[8 + c].parse().unwrap();
            assert_eq!(
                v.to_bits(),
                p["poincare"][name][k].as_f64().unwrap().to_bits()
            );
        }
    }

    // Any other name is refused before a point is computed.
    let o = Command::new(BIN)
        .args(["sweep", "--preset", "fig1", "--out"])
        .arg(dir.path().join("c.arrow"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".parquet"));
}
