//! Continuation chains under a cheater: a forged chain point is caught (recomputed from its
//! chain's state), and an end state that is not finite is refused.

use super::*;

#[test]
fn a_forged_chain_point_is_caught_and_an_end_state_that_is_not_finite_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let admin = user_add(&db, "root", true);
    let server = Server::start_with(&db, 0, &["--verify-fraction", "1"]);
    let alice = member(&server, &admin, "alice");
    member(&server, &admin, "mallory");
    let pool = worker_token(&server, &admin, "mallory", "pool", true);
    let (v, spec) = chain_spec();
    let id = server.submit(&v, &alice);
    let l = lease(&server, &pool, 3).unwrap();
    assert_eq!(indices(&l), [0, 1, 2]);
    let honest = honest_chain(&spec, 3);

    // An end state with a NaN where X was: refused before anything is stored.
    let mut nan = honest.clone();
    if let PointOutcome::Continued(_, _, Some(end)) = &mut nan[1].1 {
        // magic 4, version 2, operator tag 2, parameter 8, N 8: then X.
        end[24..32].copy_from_slice(&f64::NAN.to_le_bytes());
    }
    let (status, body) = report_raw(&server, &pool, &l, wire(&spec, &nan));
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "report_mismatch", Some("points[1].end_state"));
    assert!(
        body["error"]["message"]
            .as_str()
            .unwrap()
            .contains("not finite"),
        "{body}"
    );

    // The middle point's result altered by one bit, its end state honest: caught.
    let mut bad = honest.clone();
    if let PointOutcome::Continued(r, _, _) = &mut bad[1].1 {
        r.max_r = f64::from_bits(r.max_r.to_bits() ^ 1);
    }
    let (status, body) = report_raw(&server, &pool, &l, wire(&spec, &bad));
    assert_eq!(status, 403, "{body}");
    assert_error(&body, "verification_failed", None);
    assert_eq!(server.job(&id, &alice)["progress"]["done"], 0);
    let (status, _) = server.post(
        "/api/v1/leases",
        &pool,
        &json!({"worker": "w", "max_points": 1}),
    );
    assert_eq!(status, 401, "the pool token is disabled");

    // An honest pool worker's chain is verified point by point and stored.
    member(&server, &admin, "bob");
    let honest_pool = worker_token(&server, &admin, "bob", "pool", true);
    let l = lease(&server, &honest_pool, 3).unwrap();
    assert_eq!(indices(&l), [0, 1, 2]);
    let (status, body) = report_raw(&server, &honest_pool, &l, wire(&spec, &honest));
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["stored"], 3);
    for p in server.all_points_as_served(&id, &alice, 10) {
        assert_eq!(p["computed_by"]["trust"], "verified", "{p}");
        assert_eq!(p["computed_by"]["user"], "bob", "{p}");
    }
}
