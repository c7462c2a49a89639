//! Who may call what, against the real `rotorsweep serve` binary over real SQLite: the
//! authorization matrix over every operation of openapi.yaml (driven by each operation's
//! `x-access`, so routes added later are covered once annotated), the quotas, the rate limit,
//! and a backup taken while a job runs.

mod common;

use std::collections::BTreeMap;
use std::process::Command;
use std::time::Duration;

use common::{block_on, user_add, Server, BIN};
use reqwest::Method;
use rotorsweep_store::{results_bitwise_eq, Store, StoredOutcome, TokenRole};
use serde_json::{json, Value};

/// A spec whose points take about a millisecond each.
fn cheap(n: usize) -> Value {
    let values: Vec<f64> = (0..n).map(|i| 0.5 + 0.01 * i as f64).collect();
    json!({
        "name": "cheap",
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 5, "keep": 10},
        "sweep": [{"param": "s", "values": values}]
    })
}

/// Runs the binary; asserts success; returns stdout.
fn run(args: &[&str]) -> String {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn last_line(s: &str) -> String {
    s.lines().last().unwrap().trim().to_owned()
}

/// Every (METHOD, path, x-access) of openapi.yaml.
fn operations() -> Vec<(Method, String, String)> {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml")).unwrap();
    let doc: serde_yaml::Value = serde_yaml::from_str(&text).unwrap();
    let mut out = Vec::new();
    for (path, item) in doc["paths"].as_mapping().unwrap() {
        for (method, op) in item.as_mapping().unwrap() {
            let m = method.as_str().unwrap();
            if ["get", "post", "delete", "put", "patch"].contains(&m) {
                let access = op["x-access"]
                    .as_str()
                    .unwrap_or_else(|| panic!("{m} {path:?} has no x-access"));
                out.push((
                    m.to_uppercase().parse().unwrap(),
                    path.as_str().unwrap().to_owned(),
                    access.to_owned(),
                ));
            }
        }
    }
    out
}

/// The identities of the matrix.
const IDENTITIES: [&str; 11] = [
    "owner",
    "member",
    "admin",
    "worker",
    "pool",
    "none",
    "wrong",
    "revoked",
    "expired",
    "disabled",
    "public_reader",
];

/// What a cell must answer: `Ok` (the operation's own success, or for an operation whose
/// fixture this test does not know, anything but 401, 403, 429 and 5xx), or exactly a status.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    Allowed,
    Status(u16),
}

/// openapi.yaml's description of the classes, as a table.
fn expected(access: &str, who: &str) -> Expect {
    use Expect::*;
    let bad = ["none", "wrong", "revoked", "expired", "disabled"];
    match access {
        "public" => Allowed,
        _ if bad.contains(&who) => Status(401),
        "read" => match who {
            "worker" | "pool" => Status(403),
            _ => Allowed,
        },
        "lease" => match who {
            "public_reader" => Status(401),
            _ => Allowed,
        },
        _ if who == "public_reader" => Status(401),
        _ if who == "worker" || who == "pool" => Status(403),
        // A costly read: signed in, never anonymous (a public-read server's 401).
        "member" | "read-costly" => Allowed,
        "owner" => match who {
            "member" => Status(403),
            _ => Allowed,
        },
        "admin" => match who {
            "admin" => Allowed,
            _ => Status(403),
        },
        other => panic!("unknown x-access {other}"),
    }
}

struct Lab {
    _dir: tempfile::TempDir,
    db: std::path::PathBuf,
    server: Server,
    public: Server,
    tokens: BTreeMap<&'static str, String>,
    done_job: String,
}

impl Lab {
    fn token(&self, who: &str) -> Option<&str> {
        self.tokens.get(who).map(String::as_str)
    }

    fn admin(&self) -> &str {
        self.token("admin").unwrap()
    }

    /// A fresh job of alice's, queued (no server computes: `--workers 0`).
    fn fresh_job(&self) -> String {
        self.server.submit(&cheap(3), self.token("owner").unwrap())
    }

    /// Everything a refused call must leave alone, read by the admin: every job with its
    /// progress and times, the fixture job's points, the users, the tokens (but their last-use
    /// times, which a refused but authenticated call may update), the audit log.
    fn snapshot(&self, job: Option<&str>) -> Value {
        let admin = self.admin();
        let (_, jobs) = self.server.get("/api/v1/jobs?limit=1000", admin);
        let (_, users) = self.server.get("/api/v1/users", admin);
        let (_, mut tokens) = self.server.get("/api/v1/tokens", admin);
        for t in tokens["tokens"].as_array_mut().unwrap() {
            t.as_object_mut().unwrap().remove("last_used_at");
        }
        let (_, audit) = self.server.get("/api/v1/audit?limit=1000", admin);
        let points = job.map(|id| self.server.all_points(id, admin, 1000));
        json!({"jobs": jobs, "users": users, "tokens": tokens, "audit": audit, "points": points})
    }
}

fn lab() -> Lab {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let dbs = db.to_str().unwrap().to_owned();
    let mut tokens = BTreeMap::new();
    tokens.insert("owner", user_add(&db, "alice", false));
    tokens.insert("member", user_add(&db, "bob", false));
    tokens.insert("admin", user_add(&db, "root", true));
    user_add(&db, "dave", false);
    let worker = run(&[
        "token", "create", "--user", "alice", "--worker", "--name", "w", "--db", &dbs,
    ]);
    tokens.insert("worker", last_line(&worker));
    // A pool worker token (every user's jobs), granted on the server's database, of a user
    // of its own (the matrix disables dave).
    user_add(&db, "erin", false);
    let pool = run(&[
        "token", "create", "--user", "erin", "--pool", "--name", "p", "--db", &dbs,
    ]);
    assert!(pool.contains("pool"), "{pool}");
    tokens.insert("pool", last_line(&pool));
    let revoked = run(&[
        "token", "create", "--user", "alice", "--name", "gone", "--db", &dbs,
    ]);
    let revoked_id = revoked.split_whitespace().nth(2).unwrap().to_owned();
    tokens.insert("revoked", last_line(&revoked));
    run(&["token", "revoke", &revoked_id, "--db", &dbs]);
    tokens.insert("disabled", user_add(&db, "carol", false));
    run(&["user", "disable", "carol", "--db", &dbs]);
    // An expired token: made through the store, with an expiry already past.
    let expired = block_on(async {
        let store = Store::open(&db).await.unwrap();
        let alice = store.user_by_name("alice").await.unwrap().unwrap();
        let past = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_millis() as i64
            - 1000;
        let (_, t) = store
            .create_token(alice.id, Some("old"), TokenRole::User, Some(past))
            .await
            .unwrap();
        store.close().await;
        t
    });
    tokens.insert("expired", expired);
    tokens.insert("wrong", format!("rs_{}", "0123456789abcdef".repeat(4)));
    let open = [
        "--rate-limit",
        "0",
        "--max-running-jobs",
        "0",
        "--max-queued-points",
        "0",
    ];
    let server = Server::start_with(&db, 0, &open);
    let mut public_flags = open.to_vec();
    public_flags.push("--public-read");
    let public = Server::start_with(&db, 0, &public_flags);
    // One finished job for the read routes, computed by a real remote worker process.
    let done_job = server.submit(&cheap(2), &tokens["owner"]);
    let status = Command::new(BIN)
        .args(["worker", "--threads", "1", "--exit-when-idle", "1"])
        .args(["--server", &server.base, "--token", &tokens["worker"]])
        .status()
        .unwrap();
    assert!(status.success());
    server.wait_done(&done_job, &tokens["owner"], Duration::from_secs(60));
    Lab {
        _dir: dir,
        db,
        server,
        public,
        tokens,
        done_job,
    }
}

/// The request of one cell: its path with parameters filled, its body, the job it touches,
/// and the status an allowed caller gets (None: unknown operation, see [`Expect::Allowed`]).
struct Cell {
    path: String,
    body: Option<Value>,
    job: Option<String>,
    ok: Option<u16>,
}

fn cell(lab: &Lab, method: &Method, path: &str, who: &str, n: usize) -> Cell {
    let owner_of = |who: &str| match who {
        "member" => "bob",
        "admin" => "root",
        _ => "alice",
    };
    let with_id = |id: &str| path.replace("{id}", id).replace("{index}", "0");
    let fresh = |ok: u16| {
        let id = lab.fresh_job();
        Cell {
            path: with_id(&id),
            body: None,
            job: Some(id),
            ok: Some(ok),
        }
    };
    let m = method.as_str();
    match (m, path) {
        ("POST", "/api/v1/jobs") => Cell {
            path: path.into(),
            body: Some(cheap(2)),
            job: None,
            ok: Some(201),
        },
        ("POST", p) if p.ends_with("/pause") || p.ends_with("/cancel") => fresh(200),
        ("POST", p) if p.ends_with("/resume") => {
            let c = fresh(200);
            let id = c.job.clone().unwrap();
            let (s, _) = lab.server.call(
                Method::POST,
                &format!("/api/v1/jobs/{id}/pause"),
                lab.token("owner").unwrap(),
            );
            assert_eq!(s, 200);
            c
        }
        // No point of a fresh job has failed: an allowed caller passes authorization and meets
        // the state check (409); a refused one never gets that far.
        ("POST", p) if p.ends_with("/retry") => fresh(409),
        ("DELETE", "/api/v1/jobs/{id}") => fresh(204),
        ("POST", "/api/v1/users") => Cell {
            path: path.into(),
            body: Some(json!({"name": format!("new-{n}")})),
            job: None,
            ok: Some(201),
        },
        ("POST", "/api/v1/users/{name}/disable") | ("POST", "/api/v1/users/{name}/enable") => {
            Cell {
                path: path.replace("{name}", "dave"),
                body: None,
                job: None,
                ok: Some(200),
            }
        }
        ("POST", "/api/v1/tokens") => Cell {
            path: path.into(),
            body: Some(json!({"name": format!("t-{n}")})),
            job: None,
            ok: Some(201),
        },
        ("DELETE", "/api/v1/tokens/{id}") => {
            // A token of the caller's own user (alice's for callers without one).
            let id = block_on(async {
                let store = Store::open(&lab.db).await.unwrap();
                let u = store.user_by_name(owner_of(who)).await.unwrap().unwrap();
                let (info, _) = store
                    .create_token(u.id, Some(&format!("x-{n}")), TokenRole::User, None)
                    .await
                    .unwrap();
                store.close().await;
                info.id
            });
            Cell {
                path: path.replace("{id}", &id.to_string()),
                body: None,
                job: None,
                ok: Some(204),
            }
        }
        // The finished job is a plain sweep: an allowed caller passes authorization and meets
        // the analysis's kind check (409 not_a_basins_job / not_a_continuation_both_job).
        ("GET", p) if p.ends_with("/basins") || p.ends_with("/branches") => Cell {
            path: with_id(&lab.done_job),
            body: None,
            job: Some(lab.done_job.clone()),
            ok: Some(409),
        },
        ("GET", p) if p.starts_with("/api/v1/jobs") => Cell {
            path: with_id(&lab.done_job),
            body: None,
            job: Some(lab.done_job.clone()),
            ok: Some(200),
        },
        ("GET", "/")
        | ("GET", "/healthz")
        | ("GET", "/metrics")
        | ("GET", "/api/v1/users")
        | ("GET", "/api/v1/tokens")
        | ("GET", "/api/v1/audit") => Cell {
            path: path.into(),
            body: None,
            job: None,
            ok: Some(200),
        },
        ("POST", "/api/v1/leases") => Cell {
            path: path.into(),
            body: Some(json!({"worker": "matrix", "max_points": 1})),
            job: None,
            ok: None,
        },
        ("POST", p) if p.starts_with("/api/v1/leases/") => Cell {
            path: path.replace("{token}", "1"),
            body: Some(json!({"job_id": lab.done_job, "points": []})),
            job: Some(lab.done_job.clone()),
            ok: None,
        },
        // An operation another branch added: the finished job, point 0, an empty JSON body.
        _ => Cell {
            path: with_id(&lab.done_job).replace("{token}", "1"),
            body: (m != "GET" && m != "DELETE").then(|| json!({})),
            job: Some(lab.done_job.clone()),
            ok: None,
        },
    }
}

#[test]
fn authorization_matrix_over_every_route_of_openapi_yaml() {
    let lab = lab();
    let ops = operations();
    assert!(ops.len() >= 25, "{ops:?}");
    let mut failures = Vec::new();
    let mut n = 0;
    for (method, path, access) in &ops {
        for who in IDENTITIES {
            n += 1;
            let c = cell(&lab, method, path, who, n);
            let want = expected(access, who);
            let refused = matches!(want, Expect::Status(_));
            let before = refused.then(|| lab.snapshot(c.job.as_deref()));
            let (server, token) = if who == "public_reader" {
                (&lab.public, None)
            } else {
                (&lab.server, lab.token(who))
            };
            let mut req = server.req(method.clone(), &c.path, token);
            if let Some(body) = &c.body {
                req = req.json(body);
            }
            let resp = req.send().unwrap();
            let status = resp.status().as_u16();
            let text = resp.text().unwrap();
            let good = match want {
                Expect::Status(s) => status == s,
                Expect::Allowed => match c.ok {
                    Some(ok) => status == ok,
                    None => !matches!(status, 401 | 403 | 429) && status < 500,
                },
            };
            if !good {
                failures.push(format!(
                    "{method} {path} ({access}) as {who}: {status}, want {want:?} / {:?}: {text}",
                    c.ok
                ));
                continue;
            }
            if let Some(before) = before {
                let body: Value = serde_json::from_str(&text).unwrap_or(Value::Null);
                let code = body["error"]["code"].as_str().unwrap_or("");
                let want_code = if status == 401 {
                    "unauthorized"
                } else {
                    "forbidden"
                };
                if code != want_code {
                    failures.push(format!("{method} {path} as {who}: code {code:?}: {text}"));
                }
                if lab.snapshot(c.job.as_deref()) != before {
                    failures.push(format!(
                        "{method} {path} as {who}: a refused call changed data"
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} cells wrong:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn quotas_refuse_with_the_limit_and_current_use_and_create_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("q.db");
    let alice = user_add(&db, "alice", false);
    let root = user_add(&db, "root", true);
    let server = Server::start_with(
        &db,
        0,
        &[
            "--max-queued-points",
            "10",
            "--max-running-jobs",
            "2",
            "--rate-limit",
            "0",
        ],
    );
    let jobs = |token: &str| {
        server.get("/api/v1/jobs", token).1["jobs"]
            .as_array()
            .unwrap()
            .len()
    };
    let audits = || {
        server.get("/api/v1/audit", &root).1["entries"]
            .as_array()
            .unwrap()
            .len()
    };
    let submit = |n: usize| {
        let r = server
            .req(Method::POST, "/api/v1/jobs", Some(&alice))
            .json(&cheap(n))
            .send()
            .unwrap();
        let status = r.status().as_u16();
        (status, r.json::<Value>().unwrap())
    };
    assert_eq!(submit(6).0, 201);
    let (jobs0, audits0) = (jobs(&alice), audits());

    // 6 queued + 6 more > 10.
    let (status, body) = submit(6);
    assert_eq!(status, 429, "{body}");
    common::assert_error(&body, "quota_exceeded", None);
    assert_eq!(
        body["error"]["limit"],
        json!({"name": "queued_points", "value": 10, "current": 6, "requested": 6})
    );
    assert_eq!(
        (jobs(&alice), audits()),
        (jobs0, audits0),
        "nothing half-created"
    );

    // 6 + 3 fits; then a third job passes the running-jobs limit of 2.
    let second = submit(3);
    assert_eq!(second.0, 201);
    let (status, body) = submit(1);
    assert_eq!(status, 429, "{body}");
    assert_eq!(
        body["error"]["limit"],
        json!({"name": "running_jobs", "value": 2, "current": 2, "requested": 1})
    );
    assert!(body["error"]["message"]
        .as_str()
        .unwrap()
        .contains("2 running jobs"));
    assert_eq!(jobs(&alice), jobs0 + 1);

    // A cancelled job no longer counts (neither its queued points nor itself).
    let id = second.1["id"].as_str().unwrap();
    let (s, _) = server.call(Method::POST, &format!("/api/v1/jobs/{id}/cancel"), &alice);
    assert_eq!(s, 200);
    assert_eq!(submit(4).0, 201);
    // The limits are per user: another user's jobs do not count against alice.
    let r = server
        .req(Method::POST, "/api/v1/jobs", Some(&root))
        .json(&cheap(10))
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 201);
}

#[test]
fn the_rate_limit_answers_429_with_retry_after_per_token() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("r.db");
    let alice = user_add(&db, "alice", false);
    let bob = user_add(&db, "bob", false);
    let server = Server::start_with(&db, 0, &["--rate-limit", "1", "--rate-burst", "3"]);
    let mut limited = None;
    // The bucket holds 3 and refills at 1 a second: of 20 back-to-back calls most are refused
    // however slow the machine (each refusal also costs nothing from the bucket).
    let mut ok = 0;
    for _ in 0..20 {
        let r = server
            .req(Method::POST, "/api/v1/jobs", Some(&alice))
            .json(&cheap(1))
            .send()
            .unwrap();
        match r.status().as_u16() {
            201 => ok += 1,
            429 => {
                let retry: u64 = r.headers()["retry-after"]
                    .to_str()
                    .unwrap()
                    .parse()
                    .unwrap();
                limited = Some((retry, r.json::<Value>().unwrap()));
            }
            s => panic!("status {s}"),
        }
    }
    let (retry, body) = limited.expect("some calls were rate limited");
    assert!(retry >= 1);
    common::assert_error(&body, "rate_limited", None);
    assert!((3..20).contains(&ok), "{ok}");
    // Only the admitted submissions exist: a refused one created nothing.
    let (s, jobs) = server.get("/api/v1/jobs?limit=1000", &bob);
    assert_eq!(s, 200, "another token has its own bucket");
    assert_eq!(jobs["jobs"].as_array().unwrap().len(), ok);
}

#[test]
fn a_backup_taken_while_a_job_runs_restores_consistently() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let alice = user_add(&db, "alice", false);
    let server = Server::start_with(&db, 1, &["--rate-limit", "0"]);
    let spec = json!({
        "name": "long",
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 100, "discard": 10, "keep": 20},
        "sweep": [{"param": "s", "start": 0.5, "stop": 3.5, "step": 0.002}]
    });
    let id = server.submit(&spec, &alice);
    // Wait until the job is part-way, then back up while the worker writes.
    loop {
        let job = server.job(&id, &alice);
        if job["progress"]["done"].as_u64().unwrap() >= 50 {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let copy = dir.path().join("copy.db");
    run(&[
        "backup",
        "--db",
        db.to_str().unwrap(),
        "--to",
        copy.to_str().unwrap(),
    ]);
    let during = server.job(&id, &alice);
    assert_ne!(
        during["state"], "done",
        "the backup must be taken while the job runs"
    );
    server.wait_done(&id, &alice, Duration::from_secs(300));

    // Restore: the copy is a database of its own; open it as the server would.
    let restored = dir.path().join("restored.db");
    std::fs::copy(&copy, &restored).unwrap();
    block_on(async {
        let back = Store::open(&restored).await.unwrap();
        let orig = Store::open(&db).await.unwrap();
        assert!(back.integrity_check().await.unwrap());
        let jid: i64 = id.parse().unwrap();
        let job = back.job(jid).await.unwrap();
        // One snapshot: the counters in the job row agree with the points' states.
        assert_eq!(back.recount(jid).await.unwrap(), job.progress);
        assert!(job.progress.done > 0 && job.progress.done < job.progress.total);
        assert_eq!(
            back.job_spec_json(jid).await.unwrap(),
            orig.job_spec_json(jid).await.unwrap()
        );
        // Every point finished in the copy is bitwise the original's.
        let (saved, _) = back.points(jid, 0, 100_000).await.unwrap();
        assert_eq!(saved.len() as u64, job.progress.done + job.progress.failed);
        for p in &saved {
            let o = orig.point(jid, p.index).await.unwrap().unwrap();
            match (&o.outcome, &p.outcome) {
                (StoredOutcome::Result(a, ta), StoredOutcome::Result(b, tb)) => {
                    assert!(results_bitwise_eq(a, b) && ta == tb, "point {}", p.index)
                }
                (a, b) => assert_eq!(a, b, "point {}", p.index),
            }
        }
        // The users and their tokens came along: alice's token works on the restored file.
        assert_eq!(
            back.authenticate(&alice).await.unwrap().unwrap().name,
            "alice"
        );
    });
}
