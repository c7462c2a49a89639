//! The analysis routes against the real server and real workers: /attractors (a basin map over
//! (X0, Y0)), /basins (basin fractions, the same on 1 and on 3 remote worker processes),
//! /boundaries (regime changes in axis order) and /branches (a continuation "both" job), and
//! their errors for a job of the wrong kind.

mod common;

use std::process::Child;
use std::time::Duration;

use common::{assert_error, user_add, Server};
use serde_json::{json, Value};

/// Short runs: the low-speed orbit settles well within them.
fn numerics() -> Value {
    json!({"discard": 30, "keep": 20})
}

fn start_workers(server: &Server, token: &str, n: usize) -> Vec<Child> {
    common::worker::spawn_quiet(server, token, n, 1, 2, "w")
}

#[test]
fn a_basin_map_at_low_speed_has_one_attractor_taking_every_point() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 2);
    let spec = json!({
        "model": {"alpha": 0.5, "s": 0.5},
        "numerics": numerics(),
        "sweep": [{"param": "x0", "start": -0.6, "stop": 0.6, "step": 0.3},
                  {"param": "y0", "start": -0.6, "stop": 0.6, "step": 0.3}]
    });
    let id = server.submit(&spec, &token);
    server.wait_done(&id, &token, Duration::from_secs(120));
    let (status, map) = server.get(&format!("/api/v1/jobs/{id}/attractors"), &token);
    assert_eq!(status, 200, "{map}");
    let attractors = map["attractors"].as_array().unwrap();
    assert_eq!(attractors.len(), 1, "{map}");
    assert_eq!(attractors[0]["count"], 25);
    assert_eq!(attractors[0]["regime"], "period-1");
    // Its representative is one of its points' Poincare sets (all 20 rows, X and Y as the
    // point's own record has them).
    let rep = attractors[0]["poincare"].as_array().unwrap();
    assert_eq!(rep.len(), 20);
    let rep_x: Vec<&Value> = rep.iter().map(|r| &r[0]).collect();
    let rep_y: Vec<&Value> = rep.iter().map(|r| &r[2]).collect();
    let found = (0..25).any(|i| {
        let (_, p) = server.get(&format!("/api/v1/jobs/{id}/points/{i}"), &token);
        let x: Vec<&Value> = p["poincare"]["x"].as_array().unwrap().iter().collect();
        let y: Vec<&Value> = p["poincare"]["y"].as_array().unwrap().iter().collect();
        x == rep_x && y == rep_y
    });
    assert!(found, "the representative is no point's set: {map}");
    let points = map["points"].as_array().unwrap();
    assert_eq!(points.len(), 25);
    assert!(points.iter().all(|p| p == 0), "{map}");

    // A one-axis grid is not a basins job, a continuation job, and a two-axis job has no
    // boundaries: 409 with a code naming why; an unknown job is 404.
    for (route, code) in [
        ("basins", "not_a_basins_job"),
        ("branches", "not_a_continuation_both_job"),
        ("boundaries", "not_one_axis"),
    ] {
        let (status, body) = server.get(&format!("/api/v1/jobs/{id}/{route}"), &token);
        assert_eq!(status, 409, "{route}: {body}");
        assert_error(&body, code, None);
    }
    let (status, body) = server.get("/api/v1/jobs/999/attractors", &token);
    assert_eq!(status, 404, "{body}");
    // Read access like GET job: no token, no answer.
    let r = server
        .req(
            reqwest::Method::GET,
            &format!("/api/v1/jobs/{id}/attractors"),
            None,
        )
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 401);
}

/// A basins job at two single-attractor speeds.
fn basins_spec() -> Value {
    json!({
        "model": {"alpha": 0.5},
        "numerics": numerics(),
        "basins": {"samples": 6, "seed": 7, "x0": [-0.6, 0.6], "y0": [-0.6, 0.6]},
        "sweep": [{"param": "s", "values": [0.4, 0.5]}]
    })
}

/// The basins job computed by `workers` remote worker processes; its /basins answer.
fn basins_on(workers: usize) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    let id = server.submit(&basins_spec(), &token);
    let children = start_workers(&server, &token, workers);
    server.wait_done(&id, &token, Duration::from_secs(180));
    for mut c in children {
        let status = common::wait_exit(&mut c, Duration::from_secs(60), || {
            "a worker did not leave when idle".into()
        });
        assert!(status.success());
    }
    let (status, body) = server.get(&format!("/api/v1/jobs/{id}/basins"), &token);
    assert_eq!(status, 200, "{body}");
    body
}

#[test]
fn basin_fractions_are_one_at_a_single_attractor_and_the_same_on_one_and_three_workers() {
    let one = basins_on(1);
    assert_eq!(one["samples"], 6);
    assert_eq!(one["param"], "s");
    let values = one["values"].as_array().unwrap();
    assert_eq!(values.len(), 2, "{one}");
    for (v, s) in values.iter().zip([0.4, 0.5]) {
        assert_eq!(v["value"], s);
        let a = v["attractors"].as_array().unwrap();
        assert_eq!(a.len(), 1, "{one}");
        assert_eq!(a[0]["share"], 1.0);
        assert_eq!(a[0]["count"], 6);
        assert_eq!(
            (v["failed"].as_u64(), v["pending"].as_u64()),
            (Some(0), Some(0))
        );
    }
    // The attractor persists: one id, no event.
    assert_eq!(
        values[0]["attractors"][0]["id"],
        values[1]["attractors"][0]["id"]
    );
    assert_eq!(one["events"], json!([]));
    // Bitwise results on any number of workers: the whole answer is the same.
    let three = basins_on(3);
    assert_eq!(one, three);

    // `rotorsweep sweep --summary` writes the route's answer for the same spec.
    let dir = tempfile::tempdir().unwrap();
    let (_, local) = common::local_sweep_with_summary(dir.path(), &basins_spec(), "basins");
    assert_eq!(local, one);
}

#[test]
fn boundaries_follow_the_points_regimes_and_branches_list_every_value_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 2);

    // A plain one-axis sweep across the first regime changes of fig. 1.
    let grid = json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 200, "discard": 20, "keep": 30},
        "sweep": [{"param": "s", "start": 0.9, "stop": 1.6, "step": 0.05}]
    });
    let id = server.submit(&grid, &token);
    server.wait_done(&id, &token, Duration::from_secs(120));
    let (status, b) = server.get(&format!("/api/v1/jobs/{id}/boundaries"), &token);
    assert_eq!(status, 200, "{b}");
    // The reference: neighbours in the points listing (index order is axis order here)
    // whose regime labels differ.
    let points = server.all_points(&id, &token, 100);
    let seq: Vec<(f64, String)> = points
        .iter()
        .map(|p| {
            let label = if p["status"] == "diverged" {
                "diverged".to_owned()
            } else {
                p["regime"]["label"].as_str().unwrap().to_owned()
            };
            (p["params"]["s"].as_f64().unwrap(), label)
        })
        .collect();
    let expected: Vec<Value> = seq
        .windows(2)
        .filter(|w| w[0].1 != w[1].1)
        .map(
            |w| json!({"from": w[0].1, "to": w[1].1, "lo": w[0].0, "hi": w[1].0, "unconverged": 0}),
        )
        .collect();
    assert!(
        !expected.is_empty(),
        "the range crosses a regime change: {seq:?}"
    );
    assert_eq!(b["boundaries"], Value::Array(expected), "{b}");
    assert_eq!(b["points"], points.len());
    // A plain sweep has the fixed discard: no point is unconverged.
    assert_eq!(b["unconverged"], 0, "{b}");
    assert_eq!(b["param"], "s");

    // A continuation "both" job: every value once, with both branches' regimes.
    let both = json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 200, "discard": 20, "keep": 30},
        "sweep": [{"param": "s", "start": 0.5, "stop": 1.0, "step": 0.1, "continuation": "both"}]
    });
    let id = server.submit(&both, &token);
    server.wait_done(&id, &token, Duration::from_secs(120));
    let (status, br) = server.get(&format!("/api/v1/jobs/{id}/branches"), &token);
    assert_eq!(status, 200, "{br}");
    assert_eq!(br["param"], "s");
    assert_eq!(br["other"], Value::Null);
    let pairs = br["pairs"].as_array().unwrap();
    let values: Vec<f64> = pairs.iter().map(|p| p["value"].as_f64().unwrap()).collect();
    let all = server.all_points(&id, &token, 100);
    assert_eq!(all.len(), 12);
    // The up branch's points in index order are the grid's values, each once.
    let grid_values: Vec<f64> = all[..6]
        .iter()
        .map(|p| p["params"]["s"].as_f64().unwrap())
        .collect();
    assert_eq!(values, grid_values);
    for (k, p) in pairs.iter().enumerate() {
        let label = |q: &Value| q["regime"]["label"].clone();
        assert_eq!(all[k]["branch"], "up");
        assert_eq!(all[6 + k]["branch"], "down");
        assert_eq!(p["up"], label(&all[k]), "{p}");
        assert_eq!(p["down"], label(&all[6 + k]), "{p}");
        assert!(p["same"].is_boolean(), "{p}");
    }
    // An interval lists only values where the branches differ.
    for run in br["intervals"].as_array().unwrap() {
        for q in run["pairs"].as_array().unwrap() {
            let v = q["value"].as_f64().unwrap();
            let k = values.iter().position(|&x| x == v).unwrap();
            assert_eq!(pairs[k]["same"], false, "{br}");
        }
    }
    // Its boundaries are per branch.
    let (status, b) = server.get(&format!("/api/v1/jobs/{id}/boundaries"), &token);
    assert_eq!(status, 200, "{b}");
    assert_eq!(b["points"], 12);
    assert!(b["boundaries"]
        .as_array()
        .unwrap()
        .iter()
        .all(|x| x["branch"] == "up" || x["branch"] == "down"));
}
