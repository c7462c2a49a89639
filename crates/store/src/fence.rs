//! The fence of a lease: its random token names a `seq`, the value its points' `lease_token`
//! holds, so every later write of its holder (renew, complete, release) names the `seq` and
//! matches no row once the points have been leased again.

use sqlx::SqliteConnection;

use crate::StoreError;

/// The fencing value (`seq`) of the lease named `token`, if it exists.
pub(crate) async fn lease_seq(
    conn: &mut SqliteConnection,
    token: &str,
) -> Result<Option<i64>, StoreError> {
    Ok(sqlx::query_scalar("SELECT seq FROM leases WHERE token = ?")
        .bind(token)
        .fetch_optional(&mut *conn)
        .await?)
}

/// The points a lease (`?2`, its `seq`) of job `?1` still holds, in index order: read on every
/// report and renew of a remote worker, so it must come from points_lease alone (0008 put
/// `idx` in it; the plan is checked in this module's tests). A report stores results only
/// for these.
pub(crate) const LEASE_POINTS: &str = "SELECT idx FROM points \
     WHERE job_id = ?1 AND lease_token = ?2 AND state = 'running' ORDER BY idx";

/// When a lease granted or renewed at `now` for `lease_seconds` ends (unix ms).
pub(crate) fn expiry(now: i64, lease_seconds: u64) -> i64 {
    now.saturating_add(i64::try_from(lease_seconds.saturating_mul(1000)).unwrap_or(i64::MAX))
}

#[cfg(test)]
mod plans {
    use super::*;
    use crate::{Store, LOCAL_HOLDER};

    /// SQLite's plan of `sql` with `job` and `seq` bound as `?1`, `?2`: one line per step.
    async fn plan(store: &Store, sql: &str, job: i64, seq: i64) -> Vec<String> {
        crate::db::query_plan(store, sql, &[Some(job), Some(seq)]).await
    }

    fn spec(n: usize) -> rotorsweep_spec::JobSpec {
        rotorsweep_spec::JobSpec::parse(&format!(
            r#"{{"numerics": {{"discard": 1, "keep": 2, "steps_per_period": 16}},
                "sweep": [{{"param": "s", "start": 0.5, "step": 0.001, "stop": {stop}}}]}}"#,
            stop = 0.5 + 0.001 * (n as f64 - 1.0)
        ))
        .unwrap()
    }

    /// The planner once read a lease's points by walking the whole job in primary-key order
    /// (0.3 s a report on a 250,000-point job): the plan must search points_lease on both
    /// terms and take the order from it (no sort step), without reading the rows.
    #[tokio::test]
    async fn a_lease_lists_its_points_from_its_index() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("db.sqlite")).await.unwrap();
        let (alice, _) = store.add_user("alice", false).await.unwrap();
        let job = store.create_job(&alice, &spec(5_000)).await.unwrap().id;
        let lease = store.lease("w", 16, 60).await.unwrap().unwrap();
        let seq: i64 = sqlx::query_scalar("SELECT seq FROM leases WHERE token = ?")
            .bind(&lease.token)
            .fetch_one(store.read_pool())
            .await
            .unwrap();
        let steps = plan(&store, LEASE_POINTS, job, seq).await;
        assert_eq!(
            steps,
            ["SEARCH points USING COVERING INDEX points_lease (job_id=? AND lease_token=?)"],
            "{steps:?}"
        );
        // And the statement finds what the lease holds.
        let found = store
            .lease_of(&lease.token, LOCAL_HOLDER)
            .await
            .unwrap()
            .unwrap();
        assert_eq!(found.indices, lease.indices);
    }
}
