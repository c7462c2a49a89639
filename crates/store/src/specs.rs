//! Job specs: stored as JSON text in `jobs.spec_json` when a job is created, parsed at most
//! once per job and store (a spec never changes once stored), and cached by job id for the
//! leases that hand it to workers.

use std::sync::Arc;

use rotorsweep_spec::{JobSpec, Limits};
use sqlx::SqliteConnection;

use crate::{Store, StoreError};

/// The stored JSON text of job `id`'s spec, read on `conn`; a deleted job has none (its rows
/// are still being purged, crate::purge).
async fn spec_json_on(conn: &mut SqliteConnection, id: i64) -> Result<String, StoreError> {
    let json: Option<String> = sqlx::query_scalar(
        "SELECT spec_json FROM jobs WHERE id = ?1 \
           AND NOT EXISTS (SELECT 1 FROM deletions WHERE job_id = ?1)",
    )
    .bind(id)
    .fetch_optional(conn)
    .await?;
    json.ok_or(StoreError::NotFound)
}

/// Parses a stored spec. It was validated against the limits in force when it was stored (an
/// admin may have raised them, as `serve --max-point-work` does), so no limit applies now.
fn parse_spec(json: &str) -> Result<JobSpec, StoreError> {
    JobSpec::parse_with_limits(json, &Limits::unlimited())
        .map_err(|e| StoreError::Corrupt(format!("stored spec: {e}")))
}

impl Store {
    /// The job's spec (parsed once, then cached).
    pub async fn job_spec(&self, id: i64) -> Result<Arc<JobSpec>, StoreError> {
        if let Some(spec) = self.cached_spec(id) {
            return Ok(spec);
        }
        let mut conn = self.read_pool().acquire().await?;
        self.spec_on(&mut conn, id).await
    }

    /// The stored JSON text of the job's spec.
    pub async fn job_spec_json(&self, id: i64) -> Result<String, StoreError> {
        let mut conn = self.read_pool().acquire().await?;
        spec_json_on(&mut conn, id).await
    }

    /// [`Store::job_spec`] read on `conn` when it is not cached (a reader, or the writer inside
    /// a transaction, so that a lease reads the spec of the job it picked in the same
    /// snapshot).
    pub(crate) async fn spec_on(
        &self,
        conn: &mut SqliteConnection,
        id: i64,
    ) -> Result<Arc<JobSpec>, StoreError> {
        if let Some(spec) = self.cached_spec(id) {
            return Ok(spec);
        }
        let spec = Arc::new(parse_spec(&spec_json_on(conn, id).await?)?);
        self.cache_spec(id, spec.clone());
        Ok(spec)
    }

    fn cached_spec(&self, job_id: i64) -> Option<Arc<JobSpec>> {
        self.inner
            .specs
            .lock()
            .expect("spec cache lock")
            .get(&job_id)
            .cloned()
    }

    /// Caches the spec of a job just created (it is the one stored).
    pub(crate) fn cache_spec(&self, job_id: i64, spec: Arc<JobSpec>) {
        self.inner
            .specs
            .lock()
            .expect("spec cache lock")
            .insert(job_id, spec);
    }

    /// Drops a deleted job's spec.
    pub(crate) fn forget_spec(&self, job_id: i64) {
        self.inner
            .specs
            .lock()
            .expect("spec cache lock")
            .remove(&job_id);
    }
}
