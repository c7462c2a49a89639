//! What the worker crate's test files share: a store on a fresh SQLite file and waiting for a
//! job to finish.

use std::time::{Duration, Instant};

use rotorsweep_store::{JobState, Store, User};

/// A store on a new SQLite file in a temporary folder (kept alive by the returned guard), with
/// one user, alice.
pub async fn store() -> (tempfile::TempDir, Store, User) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("w.db")).await.unwrap();
    let (user, _) = store.add_user("alice", false).await.unwrap();
    (dir, store, user)
}

/// Waits until job `job` is done; fails the test after `limit`.
pub async fn wait_done(store: &Store, job: i64, limit: Duration) {
    let t = Instant::now();
    loop {
        let info = store.job(job).await.unwrap();
        if info.state == JobState::Done {
            return;
        }
        assert!(
            t.elapsed() < limit,
            "job {job} not done after {limit:?}: {info:?}"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}
