//! End-to-end tests of the local commands, `rotorsweep point` and `rotorsweep sweep`, through
//! the real binary.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn rotorsweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotorsweep"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

/// A cheap sweep over s (and f, so that some points rub and some diverge).
const SPEC: &str = r#"{
  "name": "cli test",
  "model": { "alpha": 0.5 },
  "numerics": { "steps_per_period": 100, "discard": 10, "keep": 20 },
  "outputs": { "lyapunov": true },
  "sweep": [ { "param": "f", "values": [0.0, 0.3] },
             { "param": "s", "start": 0.5, "stop": 3.0, "step": 0.5 } ]
}"#;

fn sweep_json(spec: &str, threads: &str, dir: &Path, name: &str) -> Value {
    let out = dir.join(name);
    let o = rotorsweep(&[
        "sweep",
        "--spec",
        spec,
        "--threads",
        threads,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "sweep failed: {}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn sweep_output_is_bitwise_the_same_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "spec.json", SPEC);
    let one = sweep_json(&spec, "1", dir.path(), "one.json");
    let two = sweep_json(&spec, "2", dir.path(), "two.json");
    let three = sweep_json(&spec, "3", dir.path(), "three.json");
    let points = one["points"].as_array().unwrap();
    assert_eq!(points.len(), 12);
    for (i, p) in points.iter().enumerate() {
        assert_eq!(p["index"], i);
    }
    // serde_json's float_roundtrip makes equal JSON text equal bits.
    assert_eq!(one, two);
    assert_eq!(one, three);
    let statuses: Vec<&str> = points
        .iter()
        .map(|p| p["status"].as_str().unwrap())
        .collect();
    assert!(
        statuses.contains(&"ok") && statuses.contains(&"diverged"),
        "{statuses:?}"
    );
}

#[test]
fn point_equals_the_same_point_of_a_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "spec.json", SPEC);
    let swept = sweep_json(&spec, "2", dir.path(), "out.json");
    // Index 7: f = 0.3 (second value of the outer axis), s = 1.0 (second of the inner one).
    let o = rotorsweep(&[
        "point",
        "--s",
        "1.0",
        "--alpha",
        "0.5",
        "--f",
        "0.3",
        "--steps-per-period",
        "100",
        "--discard",
        "10",
        "--keep",
        "20",
        "--lyapunov",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut single: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let mut from_sweep = swept["points"][7].clone();
    single["index"] = Value::Null;
    from_sweep["index"] = Value::Null;
    assert_eq!(single, from_sweep);
}

#[test]
fn sweep_writes_csv_with_a_header_and_one_row_per_point() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write(dir.path(), "spec.json", SPEC);
    let out = dir.path().join("x.csv");
    let o = rotorsweep(&["sweep", "--spec", &spec, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 13);
    assert!(lines[0].starts_with("index,"), "{}", lines[0]);
    assert!(lines[1].starts_with("0,"));
}

#[test]
fn bad_input_is_one_line_exit_code_two_and_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("{", "invalid JSON"),
        (
            r#"{"sweep": [{"param": "s", "values": [1.0]}], "bogus": 1}"#,
            "bogus",
        ),
        (
            r#"{"model": {"alpha": 2.5}, "sweep": [{"param": "s", "values": [1.0]}]}"#,
            "model.alpha",
        ),
        (
            r#"{"numerics": {"steps_per_period": 4}, "sweep": [{"param": "s", "values": [1.0]}]}"#,
            "numerics.steps_per_period",
        ),
        (
            r#"{"sweep": [{"param": "s", "start": 0.1, "stop": 4.5, "step": 0}]}"#,
            "sweep[0].step",
        ),
        (
            r#"{"sweep": [{"param": "s", "start": 1e-9, "stop": 1e9, "step": 1e-9}]}"#,
            "sweep",
        ),
    ];
    for (i, (spec, needle)) in cases.iter().enumerate() {
        let path = write(dir.path(), &format!("bad{i}.json"), spec);
        let out = dir.path().join(format!("bad{i}.json.out.json"));
        let o = rotorsweep(&["sweep", "--spec", &path, "--out", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "case {i}: {}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "case {i}: {err}");
        assert!(
            err.contains(needle),
            "case {i}: {err:?} should name {needle}"
        );
        assert!(!err.contains("panicked"), "case {i}: {err}");
        assert!(!out.exists(), "case {i}: partial output left behind");
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty());
    // Flags: out of range, and an output format that does not exist.
    let o = rotorsweep(&["point", "--s", "-1", "--alpha", "0.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("s"), "{}", stderr(&o));
    let spec = write(dir.path(), "good.json", SPEC);
    let o = rotorsweep(&["sweep", "--spec", &spec, "--out", "x.txt"]);
    assert_eq!(o.status.code(), Some(2));
    let o = rotorsweep(&["sweep", "--spec", "/nonexistent/spec.json"]);
    assert_eq!(o.status.code(), Some(2));
    let o = rotorsweep(&["sweep", "--preset", "fig99"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn point_prints_regime_and_lyapunov_for_people() {
    let o = rotorsweep(&["point", "--s", "0.5", "--alpha", "0.5", "--lyapunov"]);
    assert!(o.status.success());
    let text = stdout(&o);
    assert!(text.contains("period-1"), "{text}");
    assert!(text.contains("LLE"), "{text}");
}
