//! The faults a cluster has, with real processes on loopback: the real `rotorsweep serve
//! --workers 0` over a real SQLite file, real `rotorsweep worker` processes, real signals.
//! Every test ends with the job done, each point stored once, bitwise equal to `rotorsweep
//! sweep` of the same spec.
//!
//! The numerics are small and the leases short (5 or 6 s, the shortest a worker may ask for),
//! so that the whole file runs in well under a minute of wall time; nothing asserts a duration.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::{Duration, Instant};

use common::worker::{wait_for, Worker};
use common::{block_on, local_sweep, user_add, Server};
use rotorsweep_store::Store;
use serde_json::{json, Value};

/// Many cheap points: a few milliseconds a batch.
fn quick_spec(points: u64) -> Value {
    json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 200, "discard": 20, "keep": 30},
        "sweep": [{"param": "s", "start": 0.5, "step": 0.02, "stop": 0.5 + 0.02 * (points - 1) as f64}]
    })
}

/// 25 points whose single batch is a second or two of one core (steps of 1/2000 period, 2,100
/// periods with the Lyapunov exponent): long enough to be caught in the middle by a signal.
fn slow_spec() -> Value {
    json!({
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 2000, "discard": 2000, "keep": 100},
        "outputs": {"lyapunov": true},
        "sweep": [{"param": "s", "start": 0.5, "stop": 3.5, "step": 0.125}]
    })
}
const SLOW_POINTS: u64 = 25;

fn progress(server: &Server, id: &str, token: &str, key: &str) -> u64 {
    server.job(id, token)["progress"][key].as_u64().unwrap()
}

/// The stored `worker` (the last lease's holder, `remote:{user}:{name}`) and lease count of
/// each point, from the database itself.
fn points_table(db: &Path, id: &str) -> BTreeMap<u64, (String, String, i64)> {
    let url = format!("sqlite://{}?mode=ro", db.display());
    block_on(async {
        use sqlx::{Connection, Row};
        let mut conn = sqlx::SqliteConnection::connect(&url).await.unwrap();
        // With the points a lease holds as a range, which have no row yet (migration 0014):
        // running, with the lease's worker and their one attempt.
        let rows = sqlx::query(
            "WITH RECURSIVE r(idx, worker, stop) AS ( \
               SELECT chunk_start, worker, chunk_stop FROM leases \
               WHERE job_id = ?1 AND chunk_start IS NOT NULL \
               UNION ALL SELECT idx + 1, worker, stop FROM r WHERE idx + 1 < stop) \
             SELECT idx, state, COALESCE(worker, '') AS worker, attempts FROM points \
             WHERE job_id = ?1 \
             UNION ALL SELECT idx, 'running', worker, 1 FROM r WHERE NOT EXISTS \
               (SELECT 1 FROM points p WHERE p.job_id = ?1 AND p.idx = r.idx) \
             ORDER BY idx",
        )
        .bind(id.parse::<i64>().unwrap())
        .fetch_all(&mut conn)
        .await
        .unwrap();
        conn.close().await.unwrap();
        rows.iter()
            .map(|r| {
                (
                    r.get::<i64, _>("idx") as u64,
                    (r.get("state"), r.get("worker"), r.get("attempts")),
                )
            })
            .collect()
    })
}

/// The indices of the points under a lease of the worker named `name`.
fn leased_by(db: &Path, id: &str, name: &str) -> BTreeSet<u64> {
    points_table(db, id)
        .into_iter()
        .filter(|(_, (state, worker, _))| state == "running" && by(worker, name))
        .map(|(i, _)| i)
        .collect()
}

/// Whether a stored worker name is one of `name`'s loops.
fn by(worker: &str, name: &str) -> bool {
    worker
        .rsplit_once(':')
        .and_then(|(_, loop_name)| loop_name.rsplit_once('-'))
        .is_some_and(|(n, _)| n == name)
}

/// The end of every test: the job is done, every point stored once, and the served results are
/// bitwise those of `rotorsweep sweep`; the database's own counts agree with the API's.
fn assert_done_bitwise(
    server: &Server,
    db: &Path,
    dir: &Path,
    id: &str,
    token: &str,
    spec: &Value,
    total: u64,
) {
    let job = server.wait_done(id, token, Duration::from_secs(120));
    assert_eq!(job["progress"]["done"], total, "{job}");
    assert_eq!(job["progress"]["failed"], 0, "{job}");
    let served = server.all_points(id, token, 40);
    let indices: Vec<u64> = served
        .iter()
        .map(|p| p["index"].as_u64().unwrap())
        .collect();
    assert_eq!(
        indices,
        (0..total).collect::<Vec<_>>(),
        "each point once, in order"
    );
    let local = local_sweep(dir, spec, "local");
    assert_eq!(served.len(), local.len());
    for (s, l) in served.iter().zip(&local) {
        // serde_json's float_roundtrip: equal JSON numbers are equal bits.
        assert_eq!(s, l, "point {} differs from `rotorsweep sweep`", l["index"]);
    }
    block_on(async {
        let store = Store::open(db).await.unwrap();
        let recount = store.recount(id.parse().unwrap()).await.unwrap();
        assert_eq!(
            (recount.done, recount.running, recount.queued),
            (total, 0, 0)
        );
        assert!(store.integrity_check().await.unwrap());
        store.close().await;
    });
}

#[test]
fn kill_9_of_a_worker_mid_lease_its_points_are_leased_again_after_expiry() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("kill9.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    let spec = quick_spec(120);
    let id = server.submit(&spec, &token);

    let mut doomed = Worker::start(
        dir.path(),
        &server,
        &token,
        "doomed",
        &["--batch", "4", "--lease-seconds", "5"],
    );
    // Catch it holding a lease: stop it (so that nothing moves), look, then kill it.
    let held = wait_for(
        Duration::from_secs(60),
        "a lease held by the doomed worker",
        || {
            if progress(&server, &id, &token, "done") == 0 {
                return None;
            }
            doomed.signal("STOP");
            // A request sent just before the stop may still be granted: let it land.
            std::thread::sleep(Duration::from_millis(300));
            let held = leased_by(&db, &id, "doomed");
            if held.is_empty() {
                doomed.signal("CONT");
                return None;
            }
            Some(held)
        },
    );
    doomed.kill9();
    assert!(
        progress(&server, &id, &token, "done") < 120,
        "too short to be interrupted"
    );
    // Nobody gave them back: they are still leased by a dead process.
    assert_eq!(leased_by(&db, &id, "doomed"), held);

    // No idle exit: the heir may run out of queued points before the dead one's lease expires.
    let mut heir = Worker::start(
        dir.path(),
        &server,
        &token,
        "heir",
        &["--batch", "4", "--lease-seconds", "5"],
    );
    assert_done_bitwise(&server, &db, dir.path(), &id, &token, &spec, 120);
    heir.stop();

    // The dead worker's points were computed by the heir, after a second lease each (their
    // first one expired).
    let table = points_table(&db, &id);
    for i in &held {
        let (_, worker, attempts) = &table[i];
        assert!(by(worker, "heir"), "point {i} stored by {worker}");
        assert!(*attempts >= 2, "point {i} leased {attempts} times");
    }
    for (i, (_, worker, _)) in &table {
        assert!(
            by(worker, "heir") || by(worker, "doomed"),
            "point {i} stored by {worker}"
        );
    }
}

#[test]
fn server_killed_and_restarted_on_its_port_while_three_workers_run_they_reconnect_and_finish() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("restart.db");
    let token = user_add(&db, "alice", false);
    let mut server = Server::start(&db, 0);
    let bind = server.base.trim_start_matches("http://").to_owned();
    let spec = quick_spec(240);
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
    wait_for(Duration::from_secs(60), "the workers under way", || {
        (progress(&server, &id, &token, "done") >= 12).then_some(())
    });
    server.kill9();
    // Long enough for every worker to find the server gone (each polls or reports every few
    // milliseconds) and back off.
    wait_for(Duration::from_secs(30), "every worker retrying", || {
        workers
            .iter()
            .all(|w| w.log_text().contains("server unavailable; retrying"))
            .then_some(())
    });
    let server = Server::start_at(&db, 0, &bind, &[]);

    assert_done_bitwise(&server, &db, dir.path(), &id, &token, &spec, 240);
    let mut computed = 0;
    for w in &mut workers {
        w.stop();
        let log = w.log_text();
        assert!(log.contains("server reachable again"), "{log}");
        computed += w.points_computed();
    }
    // Every point was computed by the three (a point computed twice is one whose report the
    // dead server took without answering, or whose lease expired in the gap).
    assert!(computed >= 240, "{computed}");
    let table = points_table(&db, &id);
    assert!(table
        .values()
        .all(|(_, w, _)| ["w0", "w1", "w2"].iter().any(|n| by(w, n))));
}

#[test]
fn a_worker_paused_past_its_lease_posts_late_and_is_refused_the_newer_result_stays() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("stop.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    let spec = slow_spec();
    let id = server.submit(&spec, &token);

    // One lease of every point, paused in the middle of computing it.
    let mut sleeper = Worker::start(
        dir.path(),
        &server,
        &token,
        "sleeper",
        &[
            "--batch",
            "25",
            "--lease-seconds",
            "5",
            "--exit-when-idle",
            "2",
        ],
    );
    wait_for(Duration::from_secs(60), "the sleeper's lease", || {
        (progress(&server, &id, &token, "running") == SLOW_POINTS).then_some(())
    });
    sleeper.signal("STOP");
    std::thread::sleep(Duration::from_millis(300));
    let job = server.job(&id, &token);
    assert_eq!(
        job["progress"]["running"], SLOW_POINTS,
        "the batch ended before the pause: {job}"
    );

    // Its lease expires; another worker takes the points and finishes the job.
    let mut fresh = Worker::start(
        dir.path(),
        &server,
        &token,
        "fresh",
        &["--batch", "5", "--lease-seconds", "5"],
    );
    server.wait_done(&id, &token, Duration::from_secs(120));
    fresh.stop();
    let before = points_table(&db, &id);
    assert!(
        before.values().all(|(_, w, _)| by(w, "fresh")),
        "{before:?}"
    );

    // Woken, the sleeper finds its lease gone and its report refused.
    sleeper.signal("CONT");
    wait_for(Duration::from_secs(60), "the sleeper's late report", || {
        sleeper
            .log_text()
            .contains("part of the report was not accepted")
            .then_some(())
    });
    assert!(
        sleeper.wait(Duration::from_secs(60)).success(),
        "{}",
        sleeper.log_text()
    );
    assert_eq!(
        sleeper.points_computed(),
        SLOW_POINTS,
        "{}",
        sleeper.log_text()
    );
    assert_eq!(
        points_table(&db, &id),
        before,
        "the late report changed stored points"
    );
    assert_done_bitwise(&server, &db, dir.path(), &id, &token, &spec, SLOW_POINTS);
}

#[test]
fn sigterm_to_a_worker_returns_its_points_to_the_queue_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("term.db");
    let token = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    let spec = slow_spec();
    let id = server.submit(&spec, &token);

    // A long lease (60 s), so that points back in the queue soon after the signal were
    // released, not expired.
    let mut leaving = Worker::start(
        dir.path(),
        &server,
        &token,
        "leaving",
        &["--batch", "25", "--lease-seconds", "60"],
    );
    wait_for(
        Duration::from_secs(60),
        "the leaving worker's lease",
        || (progress(&server, &id, &token, "running") == SLOW_POINTS).then_some(()),
    );
    leaving.signal("TERM");
    let signalled = Instant::now();
    wait_for(Duration::from_secs(20), "the points queued again", || {
        (progress(&server, &id, &token, "queued") == SLOW_POINTS).then_some(())
    });
    // Printed, not asserted (the machine is shared): the design bound is a second.
    eprintln!(
        "points queued again {:?} after SIGTERM",
        signalled.elapsed()
    );
    let status = leaving.wait(Duration::from_secs(20));
    let log = leaving.log_text();
    assert!(status.success(), "{log}");
    assert!(log.contains("SIGTERM: released 1 leases"), "{log}");
    // It left without finishing its batch.
    assert_eq!(leaving.points_computed(), 0, "{log}");
    assert!(points_table(&db, &id)
        .values()
        .all(|(s, _, _)| s == "queued"));

    let mut next = Worker::start(
        dir.path(),
        &server,
        &token,
        "next",
        &["--batch", "5", "--exit-when-idle", "2"],
    );
    assert_done_bitwise(&server, &db, dir.path(), &id, &token, &spec, SLOW_POINTS);
    assert!(
        next.wait(Duration::from_secs(60)).success(),
        "{}",
        next.log_text()
    );
}

#[test]
fn a_worker_whose_server_is_gone_for_good_retries_within_its_budget_then_leaves() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("gone.db");
    let token = user_add(&db, "alice", false);
    let mut server = Server::start(&db, 0);
    // The server's address, with nothing listening on it any more.
    server.kill9();
    let mut orphan = Worker::start(
        dir.path(),
        &server,
        &token,
        "orphan",
        &["--retry-seconds", "2", "--exit-when-idle", "1"],
    );
    let status = orphan.wait(Duration::from_secs(60));
    let log = orphan.log_text();
    assert!(status.success(), "{log}");
    // It backed off several times before it gave up (a lease call fails after its budget,
    // then counts as no work).
    let retries = log.matches("server unavailable; retrying").count();
    assert!(retries >= 3, "{retries} retries: {log}");
    assert!(log.contains("lease failed"), "{log}");
    assert!(!log.contains("server reachable again"), "{log}");
}
