//! Who may compute whose points, and what a cheater can do: the attacks of a hostile lab member
//! against the real `rotorsweep serve` (real SQLite file, real HTTP on port 0), with the test as
//! the cheating worker over the real lease routes.
//!
//! - a member's worker token leases only its own user's jobs; a pool token (an admin's grant)
//!   every user's;
//! - a cheater who knows this code cannot pick the points the spot check skips: its forgeries
//!   are caught at the configured rate;
//! - a forged continuation point is caught (recomputed from its chain's state), and an end
//!   state that is not finite is refused;
//! - after a catch no forged result survives in any job, cached copies included, and the job
//!   finishes bitwise equal to `rotorsweep sweep`;
//! - error reports are bounded per lease and cannot fail a colleague's points;
//! - 2,000 parked long polls cost no CPU while nothing can be leased.

#[path = "../common/mod.rs"]
mod common;

use std::time::{Duration, Instant};

use common::{assert_error, local_sweep, user_add, Server};
use reqwest::Method;
use rotorsweep_kernel::compute_point_from;
use rotorsweep_lease::wire::ReportedPoint;
use rotorsweep_lease::PointOutcome;
use rotorsweep_spec::JobSpec;
use serde_json::{json, Value};

/// `n` cheap points over s.
fn spec(n: usize, name: &str) -> Value {
    json!({
        "name": name,
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 4, "keep": 8},
        "sweep": [{"param": "s", "values": (0..n).map(|i| 0.5 + 0.01 * i as f64).collect::<Vec<_>>()}]
    })
}

/// A new member `name` (made by the admin over the API): its user token.
fn member(server: &Server, admin: &str, name: &str) -> String {
    let (status, body) = server.post("/api/v1/users", admin, &json!({ "name": name }));
    assert_eq!(status, 201, "{body}");
    body["token"].as_str().unwrap().to_owned()
}

/// A worker token of `user` made by the admin; a pool token when `pool`.
fn worker_token(server: &Server, admin: &str, user: &str, name: &str, pool: bool) -> String {
    let (status, body) = server.post(
        "/api/v1/tokens",
        admin,
        &json!({"name": name, "role": "worker", "user": user}),
    );
    assert_eq!(status, 201, "{body}");
    if pool {
        let id = body["id"].as_str().unwrap();
        let (status, t) = server.send_json(
            Method::PUT,
            &format!("/api/v1/tokens/{id}/pool"),
            admin,
            &json!({"pool": true}),
        );
        assert_eq!(status, 200, "{t}");
        assert_eq!(t["pool"], true, "{t}");
    }
    body["token"].as_str().unwrap().to_owned()
}

/// Leases up to `n` points: the lease's JSON, or None for 204.
fn lease(server: &Server, token: &str, n: u64) -> Option<Value> {
    let (status, l) = server.post(
        "/api/v1/leases",
        token,
        &json!({"worker": "w", "max_points": n}),
    );
    match status {
        200 => Some(l),
        204 => None,
        _ => panic!("lease: {status} {l}"),
    }
}

fn indices(lease: &Value) -> Vec<u64> {
    lease["indices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap())
        .collect()
}

/// Reports point objects (results) for a lease: status and body.
fn report(server: &Server, token: &str, lease: &Value, points: &[Value]) -> (u16, Value) {
    let points: Vec<Value> = points
        .iter()
        .map(|p| json!({"index": p["index"], "result": p, "compute_ns": 1}))
        .collect();
    report_raw(server, token, lease, points)
}

fn report_raw(server: &Server, token: &str, lease: &Value, points: Vec<Value>) -> (u16, Value) {
    server.post(
        &format!(
            "/api/v1/leases/{}/complete",
            lease["token"].as_str().unwrap()
        ),
        token,
        &json!({"job_id": lease["job_id"], "points": points}),
    )
}

/// The point with the last bit of its `max_r` flipped: wrong, and bitwise close.
fn forged(p: &Value) -> Value {
    let mut p = p.clone();
    let r = p["max_r"].as_f64().unwrap();
    p["max_r"] = json!(f64::from_bits(r.to_bits() ^ 1));
    p
}

/// Whether every served point of job `id` is the reference's, bitwise; and how many there are.
fn served_match(server: &Server, id: &str, token: &str, reference: &[Value]) -> (bool, usize) {
    let points = server.all_points(id, token, 100);
    let ok = points
        .iter()
        .all(|p| *p == reference[p["index"].as_u64().unwrap() as usize]);
    (ok, points.len())
}

/// The choice of checked points as the code before the server's secret made it: a public
/// function of (job, index) (SplitMix64's finaliser), which a cheater could evaluate.
fn public_choice(job: i64, index: u64, fraction: f64) -> bool {
    fn mix(mut x: u64) -> u64 {
        x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
        x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        x ^ (x >> 31)
    }
    let u = (mix(mix(job as u64) ^ index) >> 11) as f64 / (1u64 << 53) as f64;
    u < fraction
}

/// The cheap continuation spec of the chain test and its parsed form.
fn chain_spec() -> (Value, JobSpec) {
    let v = json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 4, "keep": 8},
        "sweep": [{"param": "s", "start": 1.0, "stop": 1.5, "step": 0.1, "continuation": "up"}]
    });
    // As the server creates it (a continuation converges by default).
    let spec = JobSpec::parse_new(&v.to_string()).unwrap();
    (v, spec)
}

/// The wire form of chain points 0..n computed one by one from rest: each from the state its
/// predecessor ended in.
fn honest_chain(spec: &JobSpec, n: u64) -> Vec<(u64, PointOutcome)> {
    let mut state = None;
    let mut out = Vec::new();
    for i in 0..n {
        let (r, end) = compute_point_from(&spec.point(i as usize), state.as_ref()).unwrap();
        out.push((
            i,
            PointOutcome::Continued(
                r,
                Duration::from_micros(1),
                end.as_ref().map(|e| e.to_bytes()),
            ),
        ));
        state = end;
    }
    out
}

fn wire(spec: &JobSpec, outcomes: &[(u64, PointOutcome)]) -> Vec<Value> {
    outcomes
        .iter()
        .map(|(i, o)| serde_json::to_value(ReportedPoint::new(spec, *i, o)).unwrap())
        .collect()
}

/// Raises this process's soft limit of open files to `n` (or the hard limit), so that it can
/// hold thousands of sockets; the server raises its own at start.
fn raise_open_files(n: u64) {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // Safety: getrlimit and setrlimit read and write the struct given, nothing else.
    unsafe {
        assert_eq!(libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim), 0);
        lim.rlim_cur = lim.rlim_max.min(n).max(lim.rlim_cur);
        assert_eq!(libc::setrlimit(libc::RLIMIT_NOFILE, &lim), 0);
    }
}

/// User plus system CPU time of process `pid`, from /proc (clock ticks of 10 ms).
fn cpu_time(pid: u32) -> Duration {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // Fields after the command (which is in parentheses and may hold spaces).
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap();
    Duration::from_millis(ticks * 10)
}

mod chains;
mod parked;

#[test]
fn a_members_worker_leases_only_its_own_users_jobs_and_a_pool_token_every_users() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let admin = user_add(&db, "root", true);
    let server = Server::start_with(&db, 0, &[]);
    let alice = member(&server, &admin, "alice");
    let mallory = member(&server, &admin, "mallory");
    let job = server.submit(&spec(4, "alice's"), &alice);
    let worker = worker_token(&server, &admin, "mallory", "w", false);
    // Neither mallory's user token nor her worker token sees alice's queued job, at once or
    // after a long poll.
    assert!(lease(&server, &mallory, 4).is_none());
    assert!(lease(&server, &worker, 4).is_none());
    let (status, _) = server.post(
        "/api/v1/leases",
        &worker,
        &json!({"worker": "w", "max_points": 4, "wait_seconds": 1}),
    );
    assert_eq!(status, 204);
    // A worker name with a control character is refused (it is shown with every point).
    let (status, body) = server.post(
        "/api/v1/leases",
        &worker,
        &json!({"worker": "w\r\nforged: line", "max_points": 1}),
    );
    assert_eq!(status, 400, "{body}");
    assert_error(&body, "out_of_range", Some("worker"));
    // Her own job she leases.
    let own = server.submit(&spec(2, "mallory's"), &mallory);
    let l = lease(&server, &worker, 4).expect("her own job");
    assert_eq!(l["job_id"], own);
    assert!(
        lease(&server, &worker, 4).is_none(),
        "alice's job stays alice's"
    );
    // A pool token (the admin's grant) leases alice's job.
    let pool = worker_token(&server, &admin, "mallory", "p", true);
    let l = lease(&server, &pool, 4).expect("a pool token serves every user's jobs");
    assert_eq!(l["job_id"], job);
    // Only an admin grants it, and only to a worker token.
    let (status, mine) = server.get("/api/v1/tokens", &mallory);
    assert_eq!(status, 200);
    let ids: Vec<String> = mine["tokens"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["id"].as_str().unwrap().to_owned())
        .collect();
    let user_token_id = mine["tokens"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["role"] == "user")
        .unwrap()["id"]
        .as_str()
        .unwrap()
        .to_owned();
    for id in &ids {
        let (status, body) = server.send_json(
            Method::PUT,
            &format!("/api/v1/tokens/{id}/pool"),
            &mallory,
            &json!({"pool": true}),
        );
        assert_eq!(status, 403, "{body}");
    }
    let (status, body) = server.send_json(
        Method::PUT,
        &format!("/api/v1/tokens/{user_token_id}/pool"),
        &admin,
        &json!({"pool": true}),
    );
    assert_eq!(status, 409, "{body}");
    let (status, audit) = server.get("/api/v1/audit?action=token_pool", &admin);
    assert_eq!(status, 200);
    assert_eq!(audit["entries"].as_array().unwrap().len(), 1, "{audit}");
}

#[test]
fn a_cheater_who_knows_the_code_cannot_pick_the_points_the_spot_check_skips() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let admin = user_add(&db, "root", true);
    let server = Server::start_with(&db, 0, &["--verify-fraction", "0.5"]);
    let alice = member(&server, &admin, "alice");
    // One job a cheater, each of its own points (the choice is per job and index, so a point
    // requeued by a catch would be the same draw again): the reference computes them all.
    const K: usize = 6;
    let values =
        |c: usize| -> Vec<f64> { (0..K).map(|k| 0.5 + 0.001 * (c * K + k) as f64).collect() };
    let all: Vec<f64> = (0..40).flat_map(values).collect();
    let reference = local_sweep(
        dir.path(),
        &json!({"model": {"alpha": 0.5},
                "numerics": {"steps_per_period": 64, "discard": 4, "keep": 8},
                "sweep": [{"param": "s", "values": all}]}),
        "reference",
    );
    // 40 cheaters, each with a pool token: each reports honestly what the public choice says
    // is checked, and forges the first point it says is not; the server's secret decides.
    let (mut forged_n, mut caught) = (0u32, 0u32);
    let mut jobs = Vec::new();
    for c in 0..40 {
        let id = server.submit(
            &json!({"name": format!("job {c}"), "model": {"alpha": 0.5},
                    "numerics": {"steps_per_period": 64, "discard": 4, "keep": 8},
                    "sweep": [{"param": "s", "values": values(c)}]}),
            &alice,
        );
        let job: i64 = id.parse().unwrap();
        let of = |i: u64| {
            let mut p = reference[c * K + i as usize].clone();
            p["index"] = json!(i);
            p
        };
        let name = format!("cheater{c}");
        member(&server, &admin, &name);
        let token = worker_token(&server, &admin, &name, "pool", true);
        loop {
            let l = lease(&server, &token, 1).expect("work left");
            assert_eq!(l["job_id"], id);
            let i = indices(&l)[0];
            if public_choice(job, i, 0.5) {
                let (status, body) = report(&server, &token, &l, &[of(i)]);
                assert_eq!(status, 200, "{body}");
                continue;
            }
            forged_n += 1;
            let (status, body) = report(&server, &token, &l, &[forged(&of(i))]);
            match status {
                200 => {}
                403 => {
                    assert_error(&body, "verification_failed", None);
                    caught += 1;
                }
                _ => panic!("{status} {body}"),
            }
            break;
        }
        // Nothing of this job is leased again: the next cheater gets the next job.
        let (status, _) = server.post(&format!("/api/v1/jobs/{id}/cancel"), &alice, &json!({}));
        assert_eq!(status, 200);
        jobs.push((id, c));
    }
    assert_eq!(forged_n, 40);
    // Caught at about the configured rate (binomial(40, 0.5): 10..=30 with probability
    // 0.998); the public choice would have let every one through.
    assert!(
        (10..=30).contains(&caught),
        "{caught} of 40 forgeries caught"
    );
    // The counters are an admin's to see.
    assert!(!server
        .req(Method::GET, "/metrics", None)
        .send()
        .unwrap()
        .text()
        .unwrap()
        .contains("verification"));
    assert_eq!(
        server.metric_as("rotorsweep_verification_failures_total", Some(&admin)),
        caught as f64
    );
    // Every stored result of the job is the reference's or a forgery that went unchecked; no
    // caught cheater's result is left.
    let (status, users) = server.get("/api/v1/users", &admin);
    assert_eq!(status, 200);
    let caught_users: Vec<String> = users["users"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|u| !u["caught_at"].is_null())
        .map(|u| u["name"].as_str().unwrap().to_owned())
        .collect();
    assert_eq!(caught_users.len() as u32, caught, "{users}");
    for (id, c) in &jobs {
        for p in server.all_points_as_served(id, &alice, 100) {
            let by = p["computed_by"]["user"].as_str().unwrap().to_owned();
            let trust = p["computed_by"]["trust"].as_str().unwrap();
            assert!(["pool", "verified"].contains(&trust), "{p}");
            // A caught cheater keeps only what the server recomputed and found equal.
            assert!(
                trust == "verified" || !caught_users.contains(&by),
                "{by}'s unverified result survived: {p}"
            );
            assert_eq!(p["computed_by"]["worker"], format!("remote:{by}:w"));
            let mut bare = p.clone();
            bare.as_object_mut().unwrap().remove("computed_by");
            let i = p["index"].as_u64().unwrap() as usize;
            let mut want = reference[c * K + i].clone();
            want["index"] = json!(i);
            if trust == "verified" {
                assert_eq!(bare, want);
            }
        }
    }
}

#[test]
fn after_a_catch_no_forged_result_survives_in_any_job_copies_included() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let admin = user_add(&db, "root", true);
    let s = spec(6, "shared");
    let reference = local_sweep(dir.path(), &s, "reference");
    let forgeries: Vec<Value> = reference.iter().map(forged).collect();
    let (alice, bob, mallory, own, pool);
    {
        // No spot checks at all: the forgeries go in.
        let server = Server::start_with(&db, 0, &["--verify-fraction", "0"]);
        alice = member(&server, &admin, "alice");
        bob = member(&server, &admin, "bob");
        mallory = member(&server, &admin, "mallory");
        own = worker_token(&server, &admin, "mallory", "own", false);
        pool = worker_token(&server, &admin, "mallory", "pool", true);
        // Her own job, forged by her own worker (trust "owner").
        let m1 = server.submit(&s, &mallory);
        let l = lease(&server, &own, 6).unwrap();
        assert_eq!(report(&server, &own, &l, &forgeries).0, 200);
        // Her second job takes them from the cache (her own results, her own job) ...
        let m2 = server.submit(&s, &mallory);
        assert_eq!(server.job(&m2, &mallory)["progress"]["cached"], 6);
        // ... alice's does not (an owner's unchecked results are not shared).
        let a1 = server.submit(&s, &alice);
        assert_eq!(server.job(&a1, &alice)["progress"]["cached"], 0);
        // Her pool token forges alice's job too (trust "pool"), which bob's does not copy.
        let l = lease(&server, &pool, 6).unwrap();
        assert_eq!(l["job_id"], a1);
        assert_eq!(report(&server, &pool, &l, &forgeries).0, 200);
        let b1 = server.submit(&s, &bob);
        assert_eq!(server.job(&b1, &bob)["progress"]["cached"], 0);
        for (id, t) in [(&m1, &mallory), (&m2, &mallory), (&a1, &alice)] {
            assert_eq!(server.job(id, t)["progress"]["done"], 6, "job {id}");
        }
        let copy = server.all_points_as_served(&m2, &mallory, 10);
        assert_eq!(copy[0]["source"]["kind"], "cached");
        assert_eq!(copy[0]["computed_by"]["user"], "mallory");
        assert_eq!(copy[0]["computed_by"]["trust"], "owner");
    }
    // The lab turns spot checks on; her next forgery, in bob's job, is caught.
    let server = Server::start_with(&db, 0, &["--verify-fraction", "1"]);
    let l = lease(&server, &pool, 6).unwrap();
    let (status, body) = report(&server, &pool, &l, &forgeries);
    assert_eq!(status, 403, "{body}");
    // Every worker token of hers is disabled; her user token stays but leases nothing.
    let (status, _) = server.post(
        "/api/v1/leases",
        &own,
        &json!({"worker": "w", "max_points": 1}),
    );
    assert_eq!(status, 401);
    let (status, body) = server.post(
        "/api/v1/leases",
        &mallory,
        &json!({"worker": "w", "max_points": 1}),
    );
    assert_eq!(status, 403, "{body}");
    // A new worker token does not undo the catch.
    let fresh = worker_token(&server, &admin, "mallory", "fresh", false);
    let (status, _) = server.post(
        "/api/v1/leases",
        &fresh,
        &json!({"worker": "w", "max_points": 1}),
    );
    assert_eq!(status, 403);
    // No forged result is left anywhere: her jobs, the copies, alice's.
    let (status, jobs) = server.get("/api/v1/jobs?limit=100", &admin);
    assert_eq!(status, 200);
    let ids: Vec<(String, String)> = jobs["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| {
            (
                j["id"].as_str().unwrap().to_owned(),
                j["owner"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    assert_eq!(ids.len(), 4);
    for (id, _) in &ids {
        let (ok, n) = served_match(&server, id, &admin, &reference);
        assert!(ok, "job {id} still serves a forgery");
        assert_eq!(n, 0, "job {id}: every result was hers");
        let job = server.job(id, &admin);
        assert_eq!(job["progress"]["queued"], 6, "{job}");
        assert_eq!(job["progress"]["cached"], 0, "{job}");
    }
    // The admin sees the catch.
    let (_, users) = server.get("/api/v1/users", &admin);
    let m = users["users"]
        .as_array()
        .unwrap()
        .iter()
        .find(|u| u["name"] == "mallory")
        .unwrap()
        .clone();
    assert!(m["caught_at"].is_string(), "{m}");
    drop(server);
    // The server's own workers compute everything again, bitwise the local sweep.
    let server = Server::start(&db, 2);
    for (id, _) in &ids {
        server.wait_done(id, &admin, Duration::from_secs(120));
        let (ok, n) = served_match(&server, id, &admin, &reference);
        assert!(ok && n == 6, "job {id}");
    }
    let _ = bob;
}

#[test]
fn error_reports_are_bounded_per_lease_and_cannot_fail_a_colleagues_points() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let admin = user_add(&db, "root", true);
    let server = Server::start_with(&db, 0, &["--verify-fraction", "0"]);
    let alice = member(&server, &admin, "alice");
    member(&server, &admin, "mallory");
    let pool = worker_token(&server, &admin, "mallory", "pool", true);
    let id = server.submit(&spec(10, "target"), &alice);
    let errors = |l: &Value| -> Vec<Value> {
        indices(l)
            .iter()
            .map(|i| json!({"index": i, "error": "the kernel failed (honestly!)"}))
            .collect()
    };
    // One lease of 10, all reported as errors: 2 count as attempts, 8 go back untouched.
    let l = lease(&server, &pool, 10).unwrap();
    let (status, body) = report_raw(&server, &pool, &l, errors(&l));
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["stored"], 2);
    let (_, audit) = server.get("/api/v1/audit?action=errors_refused", &admin);
    assert_eq!(audit["entries"].as_array().unwrap().len(), 1, "{audit}");
    assert_eq!(audit["entries"][0]["actor"], "mallory");
    // Keep claiming errors: the error that would fail a point is checked by the server,
    // which computes the point, and the claim catches her.
    let mut caught = false;
    for _ in 0..40 {
        let Some(l) = lease(&server, &pool, 10) else {
            break;
        };
        let (status, body) = report_raw(&server, &pool, &l, errors(&l));
        match status {
            200 => {}
            403 => {
                assert_error(&body, "verification_failed", None);
                caught = true;
                break;
            }
            _ => panic!("{status} {body}"),
        }
    }
    assert!(caught, "the false error claims were never caught");
    let job = server.job(&id, &alice);
    assert_eq!(job["progress"]["failed"], 0, "{job}");
    assert_eq!(job["progress"]["queued"], 10, "{job}");
}
