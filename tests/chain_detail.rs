//! On-demand detail of continuation chain points through the real server: the trajectory,
//! spectrum and figure of a chain point are recomputed from its predecessor's stored end state,
//! so that the trajectory's rows at the period starts are the point's stored Poincare set; a
//! point whose predecessor has not finished answers 409 `predecessor_pending`, never an orbit
//! from rest.

mod common;

use std::time::Duration;

use common::{assert_error, user_add, Server};
use rotorsweep_kernel::{compute_point_from, trajectory};
use rotorsweep_spec::JobSpec;
use serde_json::{json, Value};

/// N, steps per period, of the specs below.
const N: usize = 100;

/// Both branches over a stretch of s where the regime changes, with a divergence radius that
/// some points exceed (R reaches 3.8 at s = 3 on the up branch), so that a chain has a point
/// after a diverged one, which starts again from its initial conditions. The fixed discard,
/// said (a new continuation job would converge by default): the divergences are calibrated on it.
fn chain_spec() -> Value {
    json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": N, "discard": 20, "keep": 12, "divergence_radius": 3.0,
                     "converge": false},
        "sweep": [{"param": "s", "start": 0.5, "step": 0.25, "stop": 3.5, "continuation": "both"}]
    })
}

fn floats(v: &Value) -> Vec<u64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("a number").to_bits())
        .collect()
}

/// The rows of a trajectory answer (stride 1) at the starts of the kept window's periods: what
/// the Poincare section samples.
fn section(tr: &Value, column: &str) -> Vec<u64> {
    floats(&tr[column]).into_iter().step_by(N).collect()
}

/// Asserts that the trajectory of point `i` samples the point's stored Poincare set bitwise.
fn assert_trajectory_samples_stored_poincare(server: &Server, id: &str, token: &str, i: u64) {
    let (status, point) = server.get(&format!("/api/v1/jobs/{id}/points/{i}"), token);
    assert_eq!(status, 200, "{point}");
    let (status, tr) = server.get(&format!("/api/v1/jobs/{id}/points/{i}/trajectory"), token);
    assert_eq!(status, 200, "point {i}: {tr}");
    assert_eq!(tr["status"], point["status"], "point {i}");
    assert_eq!(tr["regime"], point["regime"]["label"], "point {i}");
    for column in ["x", "xdot", "y", "ydot"] {
        assert_eq!(
            section(&tr, column),
            floats(&point["poincare"][column]),
            "point {i}: Poincare {column}"
        );
    }
}

#[test]
fn a_chain_points_detail_is_recomputed_from_its_predecessors_end_state() {
    let dir = tempfile::tempdir().unwrap();
    let spec_json = chain_spec();
    let spec = JobSpec::validate(
        serde_json::from_value(spec_json.clone()).unwrap(),
        usize::MAX,
    )
    .unwrap();
    let db = dir.path().join("detail.sqlite");
    let token = user_add(&db, "ada", false);
    let server = Server::start(&db, 2);
    let id = server.submit(&spec_json, &token);
    let job = server.wait_done(&id, &token, Duration::from_secs(300));
    assert_eq!(job["state"], "done", "{job}");

    // An independent reference: each chain computed in order with the kernel (as
    // tests/continuation.rs does), to pick points of each kind: in the middle of a chain, after
    // a diverged predecessor, and the first of a chain.
    let mut middle = Vec::new();
    let mut after_diverged = Vec::new();
    for c in 0..spec.chain_count() {
        let chain = spec.chain(c);
        let mut state = None;
        for (position, &i) in chain.iter().enumerate() {
            let p = spec.point(i as usize);
            let (r, end) = compute_point_from(&p, state.as_ref()).expect("own numerics");
            let ok = end.is_some();
            println!(
                "chain {c} position {position}: point {i}, s {}, {}, max R {}",
                p.model.s,
                r.regime.kind.label(),
                r.max_r
            );
            if position > 0 && state.is_some() && ok {
                // From rest, this point is another orbit: the comparison below tells a
                // continued point from a restarted one.
                let (rest, _) = trajectory(&p, 1);
                let rest_x: Vec<u64> = rest.x.iter().step_by(N).map(|v| v.to_bits()).collect();
                let stored_x: Vec<u64> = r.poincare.x.iter().map(|v| v.to_bits()).collect();
                if rest_x != stored_x {
                    middle.push(i);
                }
            }
            if position > 0 && state.is_none() && ok {
                after_diverged.push(i);
            }
            state = end;
        }
    }
    println!("middle chain points {middle:?}, after a diverged predecessor {after_diverged:?}");
    assert!(
        middle.len() >= 2,
        "pick a spec where continuation changes points"
    );
    assert!(
        !after_diverged.is_empty(),
        "pick a spec with a diverged point followed by one that is not"
    );
    let firsts: Vec<u64> = (0..spec.chain_count()).map(|c| spec.chain(c)[0]).collect();
    for &i in middle.iter().chain(&after_diverged).chain(&firsts) {
        assert_trajectory_samples_stored_poincare(&server, &id, &token, i);
    }

    // A stride: every stride-th row of the same run.
    let i = middle[middle.len() / 2];
    let (_, full) = server.get(&format!("/api/v1/jobs/{id}/points/{i}/trajectory"), &token);
    let (status, strided) = server.get(
        &format!("/api/v1/jobs/{id}/points/{i}/trajectory?stride=4"),
        &token,
    );
    assert_eq!(status, 200, "{strided}");
    let every_fourth: Vec<u64> = floats(&full["x"]).into_iter().step_by(4).collect();
    assert_eq!(floats(&strided["x"]), every_fourth);

    // The spectrum and the figures of a chain point are drawn from the same run.
    let (status, spectrum) = server.get(&format!("/api/v1/jobs/{id}/points/{i}/spectrum"), &token);
    assert_eq!(status, 200, "{spectrum}");
    assert_eq!(spectrum["regime"], full["regime"]);
    assert!(
        !spectrum["peaks"].as_array().unwrap().is_empty(),
        "{spectrum}"
    );
    for (ext, magic) in [("png", &b"\x89PNG"[..]), ("svg", &b"<svg"[..])] {
        let r = server
            .req(
                reqwest::Method::GET,
                &format!("/api/v1/jobs/{id}/points/{i}/figure.{ext}"),
                Some(&token),
            )
            .send()
            .unwrap();
        assert_eq!(r.status().as_u16(), 200, "figure.{ext}");
        let body = r.bytes().unwrap();
        let at = body
            .windows(magic.len())
            .position(|w| w == magic)
            .unwrap_or(usize::MAX);
        assert!(at < 64, "figure.{ext} starts with {magic:?}");
    }
}

#[test]
fn a_chain_point_whose_predecessor_is_pending_answers_409_predecessor_pending() {
    let dir = tempfile::tempdir().unwrap();
    let spec_json = chain_spec();
    let spec = JobSpec::validate(
        serde_json::from_value(spec_json.clone()).unwrap(),
        usize::MAX,
    )
    .unwrap();
    let db = dir.path().join("pending.sqlite");
    let token = user_add(&db, "ada", false);
    // No workers: every point stays queued.
    let server = Server::start(&db, 0);
    let id = server.submit(&spec_json, &token);
    let chain = spec.chain(0);
    let second = chain[1];
    for route in ["trajectory", "spectrum", "figure.png"] {
        let (status, body) = server.get(
            &format!("/api/v1/jobs/{id}/points/{second}/{route}"),
            &token,
        );
        assert_eq!(status, 409, "{route}: {body}");
        assert_error(&body, "predecessor_pending", None);
    }
    // The first point of a chain starts from the initial conditions, known before it runs:
    // its trajectory is today's from rest.
    let first = chain[0];
    let (status, tr) = server.get(
        &format!("/api/v1/jobs/{id}/points/{first}/trajectory?stride=50"),
        &token,
    );
    assert_eq!(status, 200, "{tr}");
    let (want, _) = trajectory(&spec.point(first as usize), 50);
    let want_x: Vec<u64> = want.x.iter().map(|v| v.to_bits()).collect();
    assert_eq!(floats(&tr["x"]), want_x);
}
