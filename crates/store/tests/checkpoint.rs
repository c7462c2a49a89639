//! The WAL is copied into the database file by the store's checkpointer, not inside the
//! writer's commits: results stored well below the writer's own autocheckpoint threshold reach
//! the database file within a few checkpointer ticks, while the store stays open, and read
//! back bitwise from a fresh store after it.

mod support;

use std::time::{Duration, Instant};

use rotorsweep_kernel::compute_point;
use rotorsweep_store::{results_bitwise_eq, Store, StoredOutcome};
use support::{computed, db};

fn len(path: &std::path::Path) -> u64 {
    std::fs::metadata(path).map(|m| m.len()).unwrap_or(0)
}

#[tokio::test]
async fn the_checkpointer_moves_committed_results_into_the_database_file() {
    let db = db().await;
    let alice = db.store.add_user("alice", false).await.unwrap().0;
    // keep = 100: 3,200 bytes of Poincare rows a point, about 6.5 MB for 2,001 points, less
    // than SQLite's default autocheckpoint (16 MiB at 16 KiB pages) and far less than the
    // writer's backstop: a writer that checkpointed only in its commits would leave all of
    // it in the WAL.
    let spec = rotorsweep_spec::JobSpec::parse(
        r#"{"numerics": {"discard": 2, "keep": 100, "steps_per_period": 16},
            "sweep": [{"param": "s", "start": 0.5, "stop": 2.5, "step": 0.001}]}"#,
    )
    .unwrap();
    let n = spec.point_count();
    assert_eq!(n, 2001);
    let job = db.store.create_job(&alice, &spec).await.unwrap().id;
    let before = len(&db.path);
    let mut stored = 0;
    while stored < n {
        let lease = db.store.lease("w", 256, 60).await.unwrap().unwrap();
        stored += db.store.complete(&lease, &computed(&lease)).await.unwrap();
    }
    let wal = db.path.with_extension("db-wal");

    // The store stays open, and in WAL mode only a checkpoint writes the database file.
    let t0 = Instant::now();
    while len(&db.path) < before + 6_000_000 {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the database file is still {} bytes (was {before}), the WAL {} bytes",
            len(&db.path),
            len(&wal)
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    // Everything committed reads back, from this store and from a new one on the same file.
    db.store.close().await;
    let again = Store::open(&db.path).await.unwrap();
    let (page, _) = again.points(job, 0, n as u64).await.unwrap();
    assert_eq!(page.len(), n);
    for p in page.iter().step_by(97) {
        match &p.outcome {
            StoredOutcome::Result(r, _) => {
                assert!(results_bitwise_eq(
                    r,
                    &compute_point(&spec.point(p.index as usize))
                ))
            }
            o => panic!("{o:?}"),
        }
    }
}
