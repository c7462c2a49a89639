//! Boundary refinement through the service: the real server inserts refinement rounds as a
//! job's points complete (in-process workers, remote worker processes, and across a kill -9),
//! and ends with exactly the points of `rotorsweep sweep` (the local runner), whose boundaries
//! are brackets of the uniform sweep at the lattice spacing, at a fraction of its points; and a
//! job that refines on jumps (`refine.jump`) brackets a jump between two period-1 orbits to the
//! tolerance, with the CLI's points.
//!
//! The grid step (0.125) and the tolerance (0.125 / 16) are powers of two, so that a lattice
//! point's value (grid value + r sub-steps) and the uniform grid's value (start + k sub-steps)
//! are the same double: the uniform sweep is then an independent, bitwise reference for every
//! refined point.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Child;
use std::time::{Duration, Instant};

use common::{user_add, Server};
use serde_json::{json, Value};

const TOLERANCE: f64 = 0.125 / 16.0;

/// Short numerics: milliseconds a point.
fn short() -> Value {
    json!({"steps_per_period": 100, "discard": 20, "keep": 16})
}

fn model_and_numerics(numerics: Value, sweep: Value) -> Value {
    json!({"model": {"alpha": 0.5}, "numerics": numerics, "sweep": [sweep]})
}

/// A refine job over s in [0.5, 3.5], where these short runs change regime several times.
fn refine_spec_with(numerics: Value) -> Value {
    let grid = json!({"param": "s", "start": 0.5, "stop": 3.5, "step": 0.125});
    let mut spec = model_and_numerics(numerics, grid);
    spec["refine"] = json!({ "tolerance": TOLERANCE });
    spec
}

fn refine_spec() -> Value {
    refine_spec_with(short())
}

/// The same range as a plain grid at the lattice spacing.
fn uniform_spec() -> Value {
    let lattice = json!({"param": "s", "start": 0.5, "stop": 3.5, "step": TOLERANCE});
    model_and_numerics(short(), lattice)
}

/// `rotorsweep sweep --spec SPEC --out NAME.json --summary NAME.summary.json`: the points and
/// the summary.
fn cli(dir: &Path, spec: &Value, name: &str) -> (Vec<Value>, Value) {
    common::local_sweep_with_summary(dir, spec, name)
}

/// What the CLI computes for the refine spec and the uniform sweep, once per test.
struct Reference {
    points: Vec<Value>,
    boundaries: Value,
}

fn reference(dir: &Path, spec: &Value) -> Reference {
    let (points, boundaries) = cli(dir, spec, "refine");
    Reference { points, boundaries }
}

/// The parts of a point object that the computation determines (the server adds `source`).
fn computed(p: &Value) -> Value {
    let mut p = p.clone();
    if let Value::Object(m) = &mut p {
        m.remove("source");
    }
    p
}

/// Every point of job `id` equals the CLI's, index for index and bitwise (JSON floats
/// round-trip, so equal values are equal bits).
fn assert_same_points(server: &Server, id: &str, token: &str, want: &[Value]) {
    let served = server.all_points(id, token, 41);
    assert_eq!(served.len(), want.len(), "point count");
    for (s, w) in served.iter().zip(want) {
        assert_eq!(
            computed(s),
            computed(w),
            "point {} differs from the CLI's",
            w["index"]
        );
    }
}

#[test]
fn refinement_through_the_server_equals_the_cli_and_brackets_the_uniform_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let reference = reference(dir.path(), &refine_spec());
    let grid = 25;
    let (uniform, uniform_summary) = cli(dir.path(), &uniform_spec(), "uniform");
    assert_eq!(uniform.len(), 24 * 16 + 1);

    let db = dir.path().join("lab.db");
    let token = user_add(&db, "ada", false);
    let server = Server::start(&db, 2);
    let id = server.submit(&refine_spec(), &token);
    let job = server.wait_done(&id, &token, Duration::from_secs(300));
    // (a) The rounds grew the job's total to the CLI's point count; every point equals it.
    assert_eq!(job["progress"]["total"], reference.points.len(), "{job}");
    assert_eq!(job["progress"]["failed"], 0, "{job}");
    assert_eq!(job["refinement"]["cut_by_quota"], false, "{job}");
    assert!(reference.points.len() > grid, "the spec refines nothing");
    assert_same_points(&server, &id, &token, &reference.points);

    // (b) The server's boundaries are the CLI summary's.
    let (status, boundaries) = server.get(&format!("/api/v1/jobs/{id}/boundaries"), &token);
    assert_eq!(status, 200, "{boundaries}");
    assert_eq!(boundaries, reference.boundaries);
    let found = boundaries["boundaries"].as_array().unwrap();
    assert!(found.len() >= 3, "several regime changes: {boundaries}");

    // (c) Every bracket is at most the tolerance and is a bracket of the uniform sweep, whose
    // points at the same values are bitwise the refined job's.
    let uniform_by_s: BTreeMap<u64, &Value> = uniform
        .iter()
        .map(|p| (p["params"]["s"].as_f64().unwrap().to_bits(), p))
        .collect();
    for p in &reference.points {
        let s = p["params"]["s"].as_f64().unwrap();
        let u = uniform_by_s
            .get(&s.to_bits())
            .unwrap_or_else(|| panic!("s = {s} is not a lattice value"));
        for k in ["poincare", "regime", "max_r", "rub_fraction", "status"] {
            assert_eq!(p[k], u[k], "s = {s}: {k}");
        }
    }
    let uniform_brackets = uniform_summary["boundaries"].as_array().unwrap();
    for b in found {
        let (lo, hi) = (b["lo"].as_f64().unwrap(), b["hi"].as_f64().unwrap());
        assert!(hi - lo <= TOLERANCE, "bracket {b} wider than {TOLERANCE}");
        assert!(
            uniform_brackets.contains(b),
            "bracket {b} is not one of the uniform sweep's: {uniform_summary}"
        );
    }

    // (d) At a fraction of the uniform sweep's points.
    let fraction = reference.points.len() as f64 / uniform.len() as f64;
    println!(
        "refinement: {} points ({} boundaries) against {} uniform ({:.3})",
        reference.points.len(),
        found.len(),
        uniform.len(),
        fraction
    );
    assert!(fraction < 0.5, "{fraction}");
}

fn start_workers(server: &Server, token: &str, n: usize) -> Vec<Child> {
    common::worker::spawn_quiet(server, token, n, 3, 3, "r")
}

#[test]
fn two_remote_workers_refine_to_the_same_points() {
    let dir = tempfile::tempdir().unwrap();
    let reference = reference(dir.path(), &refine_spec());
    let db = dir.path().join("lab.db");
    let token = user_add(&db, "ada", false);
    let server = Server::start(&db, 0);
    let id = server.submit(&refine_spec(), &token);
    let mut workers = start_workers(&server, &token, 2);
    server.wait_done(&id, &token, Duration::from_secs(300));
    assert_same_points(&server, &id, &token, &reference.points);
    let (_, boundaries) = server.get(&format!("/api/v1/jobs/{id}/boundaries"), &token);
    assert_eq!(boundaries, reference.boundaries);
    for w in &mut workers {
        let _ = w.kill();
        let _ = w.wait();
    }
}

/// The job's kept counters and a recount, read from the database file with the store.
fn progress(db: &Path, id: &str) -> (rotorsweep_store::Progress, rotorsweep_store::Progress) {
    common::block_on(async {
        let store = rotorsweep_store::Store::open(db).await.unwrap();
        let id: i64 = id.parse().unwrap();
        let kept = store.job(id).await.unwrap().progress;
        (kept, store.recount(id).await.unwrap())
    })
}

#[test]
fn a_server_killed_mid_refinement_resumes_its_rounds() {
    let dir = tempfile::tempdir().unwrap();
    // Longer runs, so that the one worker is caught mid-round.
    let spec = refine_spec_with(json!({"steps_per_period": 400, "discard": 150, "keep": 50}));
    let reference = reference(dir.path(), &spec);
    let grid = 25u64;
    let db = dir.path().join("lab.db");
    let token = user_add(&db, "ada", false);
    let mut server = Server::start(&db, 1);
    let id = server.submit(&spec, &token);
    // Kill once a round has been inserted and before the job is done.
    let start = Instant::now();
    loop {
        let job = server.job(&id, &token);
        assert_ne!(
            job["state"], "done",
            "finished before the kill; make it longer: {job}"
        );
        if job["progress"]["total"].as_u64().unwrap() > grid {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(120), "{job}");
        std::thread::sleep(Duration::from_millis(2));
    }
    server.kill9();
    let (kept, counted) = progress(&db, &id);
    assert_eq!(kept, counted);
    assert!(kept.total > grid, "{kept:?}");
    assert!(
        kept.queued + kept.running > 0,
        "the job was done at the kill: {kept:?}"
    );
    eprintln!("killed at {kept:?}");

    let server = Server::start(&db, 2);
    let job = server.wait_done(&id, &token, Duration::from_secs(300));
    assert_eq!(job["progress"]["total"], reference.points.len(), "{job}");
    assert_same_points(&server, &id, &token, &reference.points);
}

/// The refine job of `crates/explore/tests/whirls.rs` around the fold of the analytic case
/// (alpha 1, f 0, G 0; the fold at s = 3.31051 by its closed form, computed there), from the
/// upper contact whirl's state at the fold (the start that test derives and prints): every
/// point is period-1, and the orbit drops from the contact whirl (max R about 5.6) to the free
/// one (0.55) at the fold, which a regime change does not show.
fn jump_spec() -> Value {
    json!({
        "model": {"alpha": 1.0, "f": 0.0, "G": 0.0,
                  "initial": {"x": -2.56711615711994, "xdot": 4.585423612554026,
                              "y": -4.793531589648172, "ydot": -2.955712582525851}},
        "numerics": {"discard": 400, "keep": 64},
        "sweep": [{"param": "s", "start": 2.75045, "stop": 3.75045, "step": 0.125}],
        "refine": {"tolerance": 0.125 / 128.0, "jump": 0.2}
    })
}

#[test]
fn the_server_brackets_a_jump_between_two_cycles_to_the_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let (want, summary) = cli(dir.path(), &jump_spec(), "jump");
    let db = dir.path().join("lab.db");
    let token = user_add(&db, "ada", false);
    let server = Server::start(&db, 2);
    let id = server.submit(&jump_spec(), &token);
    let job = server.wait_done(&id, &token, Duration::from_secs(300));
    assert_eq!(job["spec"]["refine"]["jump"], 0.2, "{job}");
    assert_eq!(job["progress"]["total"], want.len(), "{job}");
    assert!(want.len() > 9, "the grid only: nothing refined");
    assert_same_points(&server, &id, &token, &want);
    // No regime changes to list: the jump is between two period-1 orbits.
    let (_, boundaries) = server.get(&format!("/api/v1/jobs/{id}/boundaries"), &token);
    assert_eq!(boundaries, summary);
    assert_eq!(boundaries["boundaries"], json!([]), "{boundaries}");
    // The served points in axis order: one drop of max R, one lattice step wide, at the fold.
    let mut served = server.all_points(&id, &token, 7);
    served.sort_by(|a, b| {
        let s = |p: &Value| p["params"]["s"].as_f64().unwrap();
        s(a).total_cmp(&s(b))
    });
    let at = |p: &Value| {
        assert_eq!(p["regime"]["label"], "period-1", "{p}");
        (
            p["params"]["s"].as_f64().unwrap(),
            p["max_r"].as_f64().unwrap(),
        )
    };
    let drops: Vec<((f64, f64), (f64, f64))> = served
        .windows(2)
        .map(|w| (at(&w[0]), at(&w[1])))
        .filter(|(a, b)| (a.1 - b.1).abs() > 1.0)
        .collect();
    assert_eq!(drops.len(), 1, "{drops:?}");
    let ((lo, r_lo), (hi, r_hi)) = drops[0];
    println!(
        "jump bracket [{lo}, {hi}]: max R {r_lo} -> {r_hi}, {} points",
        served.len()
    );
    assert!(hi - lo <= 0.125 / 128.0 * (1.0 + 1e-9), "[{lo}, {hi}]");
    assert!(lo < 3.31051 && 3.31051 < hi, "[{lo}, {hi}]");
    assert!(
        r_lo > 1.0 && r_hi < 1.0,
        "contact whirl below, free whirl above"
    );
}
