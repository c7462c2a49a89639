//! Deleting a job through the real binary: the DELETE answers 204 and the job is gone at once,
//! the server then removes its rows between its other writes, also after a kill -9 right after
//! the DELETE; and a database held busy by another process past the server's wait answers 503
//! with `Retry-After`, never a 500, while reads go on.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{block_on, user_add, Server};
use reqwest::Method;
use serde_json::{json, Value};
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
use sqlx::SqlitePool;

/// `n` cheap points along s.
fn spec(n: usize, alpha: f64) -> Value {
    let values: Vec<f64> = (0..n).map(|i| 0.5 + 0.001 * i as f64).collect();
    json!({
        "model": {"alpha": alpha},
        "numerics": {"steps_per_period": 32, "discard": 2, "keep": 4},
        "outputs": {"lyapunov": false},
        "sweep": [{"param": "s", "values": values}]
    })
}

/// A connection of another process's kind on the server's file.
fn raw(db: &Path) -> SqlitePool {
    block_on(
        SqlitePoolOptions::new().max_connections(1).connect_with(
            SqliteConnectOptions::new()
                .filename(db)
                .busy_timeout(Duration::from_secs(10)),
        ),
    )
    .unwrap()
}

fn count(pool: &SqlitePool, sql: &str) -> i64 {
    block_on(sqlx::query_scalar(sql).fetch_one(pool)).unwrap()
}

/// Waits until the job's rows, its row and its deletion mark are all gone.
fn wait_purged(pool: &SqlitePool, id: &str, server: &Server) {
    let start = Instant::now();
    loop {
        let left = count(
            pool,
            &format!(
                "SELECT (SELECT COUNT(*) FROM points WHERE job_id = {id}) \
                 + (SELECT COUNT(*) FROM jobs WHERE id = {id}) \
                 + (SELECT COUNT(*) FROM deletions)"
            ),
        );
        if left == 0 {
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "{left} rows of job {id} left; log:\n{}",
            server.log_text()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_deleted_job_is_gone_at_once_and_purged_after_a_kill_9() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("d.db");
    let alice = user_add(&db, "alice", false);
    let mut server = Server::start(&db, 2);
    let big = server.submit(&spec(6_000, 0.5), &alice);
    let kept = server.submit(&spec(50, 0.7), &alice);
    server.wait_done(&big, &alice, Duration::from_secs(300));
    server.wait_done(&kept, &alice, Duration::from_secs(300));
    let kept_before = server.all_points(&kept, &alice, 1000);
    assert_eq!(kept_before.len(), 50);
    let pool = raw(&db);
    assert_eq!(
        count(
            &pool,
            &format!("SELECT COUNT(*) FROM points WHERE job_id = {big}")
        ),
        6_000
    );

    let (status, _) = server.call(Method::DELETE, &format!("/api/v1/jobs/{big}"), &alice);
    assert_eq!(status, 204);
    // Killed at once: the purge may be anywhere in its slices, or not started.
    server.kill9();
    let server = Server::start(&db, 2);
    let (status, body) = server.get(&format!("/api/v1/jobs/{big}"), &alice);
    assert_eq!(status, 404, "{body}");
    let (status, _) = server.call(Method::DELETE, &format!("/api/v1/jobs/{big}"), &alice);
    assert_eq!(status, 404);
    let listed = server.get("/api/v1/jobs", &alice).1;
    let ids: Vec<String> = listed["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["id"].as_str().unwrap().to_owned())
        .collect();
    assert!(!ids.contains(&big), "{ids:?}");
    wait_purged(&pool, &big, &server);
    // The other job is untouched, bitwise.
    assert_eq!(server.all_points(&kept, &alice, 1000), kept_before);
    assert_eq!(
        count(
            &pool,
            "SELECT COUNT(*) FROM records r WHERE NOT EXISTS \
                      (SELECT 1 FROM points p WHERE p.record_id = r.id)"
        ),
        0,
        "no record outlives the points that named it"
    );
}

#[test]
fn a_database_held_busy_past_the_wait_answers_503_with_retry_after() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("b.db");
    let alice = user_add(&db, "alice", false);
    let server = Server::start(&db, 0);
    let id = server.submit(&spec(3, 0.5), &alice);

    // Another process takes SQLite's write lock and keeps it past the server's busy wait.
    let pool = raw(&db);
    let mut conn = block_on(pool.acquire()).unwrap();
    block_on(sqlx::query("BEGIN IMMEDIATE").execute(&mut *conn)).unwrap();
    let r = server
        .req(Method::POST, "/api/v1/jobs", Some(&alice))
        .json(&spec(3, 0.6))
        .send()
        .unwrap();
    assert_eq!(r.status().as_u16(), 503);
    assert_eq!(
        r.headers().get("retry-after").and_then(|v| v.to_str().ok()),
        Some("1")
    );
    let body: Value = r.json().unwrap();
    assert_eq!(body["error"]["code"], "unavailable", "{body}");
    // Reads do not wait for the writer.
    let (status, _) = server.get(&format!("/api/v1/jobs/{id}"), &alice);
    assert_eq!(status, 200);

    block_on(async move {
        sqlx::query("ROLLBACK").execute(&mut *conn).await.unwrap();
        // Back to its pool inside a runtime (a pooled connection returns by a task).
        drop(conn);
    });
    let (status, body) = server.post("/api/v1/jobs", &alice, &spec(3, 0.6));
    assert_eq!(status, 201, "{body}");
}
