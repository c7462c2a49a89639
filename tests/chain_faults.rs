//! Continuation chains under a cluster's faults, with real processes on loopback: the real
//! `rotorsweep serve --workers 0` over a real SQLite file, real `rotorsweep worker` processes
//! leasing chain segments (a lease holds a few points of a 76-point chain, so every chain
//! passes from lease to lease, often from worker to worker), real signals. Every test ends with
//! the job done, each point stored once, and every result bitwise that of the chains computed
//! one by one with the kernel (tests/common/chain.rs) and of `rotorsweep sweep`.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use common::chain::{continuation_matters, reference, same_results};
use common::worker::{wait_for, Worker};
use common::{block_on, local_sweep, user_add, Server};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::Store;
use serde_json::{json, Value};

/// Four chains (two values of alpha, each swept up and down in s) of 76 points, over a stretch
/// of s where the regime changes; a millisecond or two a point (the fixed discard, said: a
/// new continuation job would converge by default, and these tests are about the chains).
fn chain_spec() -> Value {
    json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 200, "discard": 60, "keep": 20, "converge": false},
        "sweep": [
            {"param": "alpha", "values": [0.5, 0.7]},
            {"param": "s", "start": 0.5, "step": 0.04, "stop": 3.5, "continuation": "both"}
        ]
    })
}
const CHAINS: u64 = 4;
const CHAIN_LEN: u64 = 76;
const POINTS: u64 = CHAINS * CHAIN_LEN;

/// Small leases, as short as a worker may ask for: a lease is a part of one chain.
const WORKER_ARGS: [&str; 4] = ["--batch", "4", "--lease-seconds", "5"];

/// The spec, checked to be the shape the tests count on, and its reference results.
fn spec_and_reference() -> (Value, JobSpec, Vec<Value>) {
    let json = chain_spec();
    let spec =
        JobSpec::validate(serde_json::from_value(json.clone()).unwrap(), usize::MAX).unwrap();
    assert_eq!(spec.chain_count(), CHAINS);
    assert_eq!(spec.point_count() as u64, POINTS);
    assert!((0..CHAINS).all(|c| spec.chain(c).len() as u64 == CHAIN_LEN));
    let reference = reference(&spec);
    assert!(
        continuation_matters(&spec, &reference),
        "pick a spec where continuation changes a point"
    );
    (json, spec, reference)
}

/// A point's row, from the database itself.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    state: String,
    /// The last lease's worker, `remote:{user}:{name}-{loop}`.
    worker: String,
    attempts: i64,
    chain: i64,
    pos: i64,
    /// The completion counter's value when its result was stored (None: not done).
    result_seq: Option<i64>,
}

fn table(db: &Path, id: &str) -> BTreeMap<u64, Row> {
    let url = format!("sqlite://{}?mode=ro", db.display());
    block_on(async {
        use sqlx::{Connection, Row as _};
        let mut conn = sqlx::SqliteConnection::connect(&url).await.unwrap();
        let rows = sqlx::query(
            "SELECT idx, state, COALESCE(worker, '') AS worker, attempts, chain, chain_pos, \
               result_seq FROM points WHERE job_id = ? ORDER BY idx",
        )
        .bind(id.parse::<i64>().unwrap())
        .fetch_all(&mut conn)
        .await
        .unwrap();
        conn.close().await.unwrap();
        rows.iter()
            .map(|r| {
                let row = Row {
                    state: r.get("state"),
                    worker: r.get("worker"),
                    attempts: r.get("attempts"),
                    chain: r.get("chain"),
                    pos: r.get("chain_pos"),
                    result_seq: r.get("result_seq"),
                };
                (r.get::<i64, _>("idx") as u64, row)
            })
            .collect()
    })
}

/// Whether a stored worker name is one of `name`'s loops.
fn by(worker: &str, name: &str) -> bool {
    worker
        .rsplit_once(':')
        .and_then(|(_, loop_name)| loop_name.rsplit_once('-'))
        .is_some_and(|(n, _)| n == name)
}

/// How many points of each chain are done.
fn done_per_chain(t: &BTreeMap<u64, Row>) -> BTreeMap<i64, u64> {
    let mut out = BTreeMap::new();
    for r in t.values() {
        *out.entry(r.chain).or_insert(0) += u64::from(r.state == "done");
    }
    out
}

/// The chains stored part way: some points done, not all.
fn chains_mid_way(t: &BTreeMap<u64, Row>) -> Vec<i64> {
    done_per_chain(t)
        .into_iter()
        .filter(|&(_, n)| n > 0 && n < CHAIN_LEN)
        .map(|(c, _)| c)
        .collect()
}

/// The end of every test: the job is done, every point stored once, each result bitwise the
/// reference's and `rotorsweep sweep`'s, and the database's own counts agree with the API's.
#[allow(clippy::too_many_arguments)]
fn assert_chains_done(
    server: &Server,
    db: &Path,
    dir: &Path,
    id: &str,
    token: &str,
    spec: &Value,
    reference: &[Value],
) {
    let job = server.wait_done(id, token, Duration::from_secs(180));
    assert_eq!(job["progress"]["done"], POINTS, "{job}");
    assert_eq!(job["progress"]["failed"], 0, "{job}");
    let served = server.all_points(id, token, 50);
    let indices: Vec<u64> = served
        .iter()
        .map(|p| p["index"].as_u64().unwrap())
        .collect();
    assert_eq!(
        indices,
        (0..POINTS).collect::<Vec<_>>(),
        "each point once, in order"
    );
    let local = local_sweep(dir, spec, "local");
    assert_eq!(local.len() as u64, POINTS);
    for (i, (s, l)) in served.iter().zip(&local).enumerate() {
        assert!(
            same_results(s, &reference[i]),
            "point {i} differs from the chain reference"
        );
        assert!(
            same_results(l, &reference[i]),
            "CLI point {i} differs from the chain reference"
        );
        assert_eq!(s["branch"], l["branch"], "point {i}");
    }
    block_on(async {
        let store = Store::open(db).await.unwrap();
        let recount = store.recount(id.parse().unwrap()).await.unwrap();
        assert_eq!(
            (
                recount.done,
                recount.running,
                recount.queued,
                recount.failed
            ),
            (POINTS, 0, 0, 0)
        );
        assert!(store.integrity_check().await.unwrap());
        store.close().await;
    });
}

#[test]
fn three_remote_workers_compute_a_continuation_job_bitwise_as_the_chains_one_by_one() {
    let (spec, _, reference) = spec_and_reference();
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("chains.db");
    let token = user_add(&db, "alice", false);
    // Every result the owner's workers report is spot-checked: a chain point is recomputed
    // from the state its chain handed it (from rest it would differ, and an honest worker
    // would be rejected).
    let admin = user_add(&db, "root", true);
    let server = Server::start_with(&db, 0, &["--verify-own-fraction", "1"]);
    let id = server.submit(&spec, &token);
    let idle = [&WORKER_ARGS[..], &["--exit-when-idle", "2"]].concat();
    let mut workers: Vec<Worker> = (0..3)
        .map(|i| Worker::start(dir.path(), &server, &token, &format!("w{i}"), &idle))
        .collect();
    assert_chains_done(&server, &db, dir.path(), &id, &token, &spec, &reference);
    let mut computed = Vec::new();
    for w in &mut workers {
        let status = w.wait(Duration::from_secs(60));
        assert!(status.success(), "{status:?}; log:\n{}", w.log_text());
        computed.push(w.points_computed());
    }
    // Chain points count as computed points; together the workers computed each (a point
    // counts twice only if a lease of it expired under load).
    assert!(computed.iter().sum::<u64>() >= POINTS, "{computed:?}");
    assert!(
        computed.iter().filter(|&&n| n > 0).count() >= 2,
        "{computed:?}"
    );
    let t = table(&db, &id);
    for (i, r) in &t {
        assert!(
            ["w0", "w1", "w2"].iter().any(|n| by(&r.worker, n)),
            "point {i} stored by {}",
            r.worker
        );
    }
    let m = |name| server.metric_as(name, Some(&admin));
    assert_eq!(m("rotorsweep_verification_failures_total"), 0.0);
    assert!(m("rotorsweep_verification_checks_total") >= POINTS as f64);
}

#[test]
fn kill_9_of_a_worker_mid_chain_the_chain_resumes_after_expiry_from_the_stored_state() {
    let (spec, _, reference) = spec_and_reference();
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("kill9.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    let id = server.submit(&spec, &token);

    let mut doomed = Worker::start(dir.path(), &server, &token, "doomed", &WORKER_ARGS);
    // Catch it holding a segment in the middle of a chain whose first points are stored:
    // stop it (so that nothing moves), look, then kill it.
    let held = wait_for(
        Duration::from_secs(60),
        "a mid-chain lease held by the doomed worker",
        || {
            if !table(&db, &id).values().any(|r| r.state == "done") {
                return None;
            }
            doomed.signal("STOP");
            // A request sent just before the stop may still be granted: let it land.
            std::thread::sleep(Duration::from_millis(300));
            let t = table(&db, &id);
            let held: BTreeMap<u64, Row> = t
                .into_iter()
                .filter(|(_, r)| r.state == "running" && by(&r.worker, "doomed"))
                .collect();
            if !held.values().any(|r| r.pos > 0) {
                doomed.signal("CONT");
                return None;
            }
            Some(held)
        },
    );
    doomed.kill9();
    let before = table(&db, &id);
    assert!(
        !chains_mid_way(&before).is_empty(),
        "no chain stored part way: {:?}",
        done_per_chain(&before)
    );
    // Every held segment continues a stored prefix of its chain.
    for (i, r) in &held {
        let stored = before
            .values()
            .filter(|o| o.chain == r.chain && o.pos < r.pos)
            .all(|o| o.state == "done" || by(&o.worker, "doomed"));
        assert!(
            stored,
            "held point {i} does not follow its chain's stored points"
        );
    }

    // No idle exit: the heirs may run out of leasable segments before the dead one's lease
    // expires.
    let mut heirs: Vec<Worker> = (0..2)
        .map(|i| {
            Worker::start(
                dir.path(),
                &server,
                &token,
                &format!("heir{i}"),
                &WORKER_ARGS,
            )
        })
        .collect();
    assert_chains_done(&server, &db, dir.path(), &id, &token, &spec, &reference);
    for h in &mut heirs {
        h.stop();
    }
    let after = table(&db, &id);
    for i in held.keys() {
        let r = &after[i];
        assert!(
            by(&r.worker, "heir0") || by(&r.worker, "heir1"),
            "point {i} stored by {}",
            r.worker
        );
        assert!(r.attempts >= 2, "point {i} leased {} times", r.attempts);
    }
    // What was stored before the kill stayed as it was: the chains went on from it.
    for (i, r) in &before {
        if r.state == "done" {
            assert_eq!(after[i].result_seq, r.result_seq, "point {i} stored again");
        }
    }
}

#[test]
fn server_killed_mid_chain_and_restarted_the_chains_resume_from_the_stored_state() {
    let (spec, _, reference) = spec_and_reference();
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("restart.db");
    let token = user_add(&db, "alice", false);
    let mut server = Server::start(&db, 0);
    let bind = server.base.trim_start_matches("http://").to_owned();
    let id = server.submit(&spec, &token);

    let mut workers: Vec<Worker> = (0..3)
        .map(|i| {
            Worker::start(
                dir.path(),
                &server,
                &token,
                &format!("w{i}"),
                &["--batch", "4", "--lease-seconds", "6"],
            )
        })
        .collect();
    wait_for(Duration::from_secs(60), "the chains under way", || {
        (server.job(&id, &token)["progress"]["done"].as_u64() >= Some(40)).then_some(())
    });
    server.kill9();
    let before = table(&db, &id);
    let mid_way = chains_mid_way(&before);
    assert!(
        !mid_way.is_empty(),
        "no chain stored part way: {:?}",
        done_per_chain(&before)
    );
    // Each chain's stored points are a prefix of it.
    for r in before.values().filter(|r| r.state == "done") {
        assert!(
            before
                .values()
                .filter(|o| o.chain == r.chain && o.pos < r.pos)
                .all(|o| o.state == "done"),
            "chain {} has a gap before position {}",
            r.chain,
            r.pos
        );
    }
    wait_for(Duration::from_secs(30), "every worker retrying", || {
        workers
            .iter()
            .all(|w| w.log_text().contains("server unavailable; retrying"))
            .then_some(())
    });
    let server = Server::start_at(&db, 0, &bind, &[]);

    assert_chains_done(&server, &db, dir.path(), &id, &token, &spec, &reference);
    for w in &mut workers {
        w.stop();
        let log = w.log_text();
        assert!(log.contains("server reachable again"), "{log}");
    }
    // The points stored before the crash were kept, and the chains stored part way went on
    // from them (their later points bitwise the reference's, above).
    let after = table(&db, &id);
    for (i, r) in &before {
        if r.state == "done" {
            assert_eq!(after[i].result_seq, r.result_seq, "point {i} stored again");
        }
    }
}
