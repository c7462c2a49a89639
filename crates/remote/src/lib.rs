//! The remote worker's side of the lease protocol (openapi.yaml, `/api/v1/leases`).
//!
//! [`HttpSource`] implements [`rotorsweep_lease::WorkSource`] over HTTP, so a worker started
//! by Slurm or Kubernetes runs exactly the loop that the server's in-process pool runs:
//!
//! ```no_run
//! use std::sync::Arc;
//! use rotorsweep_remote::HttpSource;
//! use rotorsweep_worker::{spawn_pool, PoolConfig};
//!
//! # async fn run() -> Result<(), Box<dyn std::error::Error>> {
//! let source = HttpSource::new("http://lab-server:8080", "rs_token", 60)?;
//! let pool = spawn_pool(Arc::new(source), PoolConfig { workers: 4, ..PoolConfig::default() });
//! pool.wait().await;
//! # Ok(()) }
//! ```
//!
//! # The wire format
//!
//! - `POST /api/v1/leases` with [`LeaseRequest`] answers 200 with a [`LeaseResponse`] (the job's
//!   spec, so the worker can expand its points, and the fencing token), or 204 when no point is
//!   queued.
//! - `POST /api/v1/leases/{token}/renew` with [`LeaseRef`] answers [`RenewResponse`].
//! - `POST /api/v1/leases/{token}/complete` with [`CompleteRequest`]: each point's result is
//!   the API's point object (floats round-trip bitwise), or an error message; answers
//!   [`CompleteResponse`].
//! - `POST /api/v1/leases/{token}/release` with [`LeaseRef`] answers 204.
#![deny(missing_docs)]

use std::sync::Arc;
use std::time::Duration;

use reqwest::StatusCode;
use rotorsweep_lease::wire::{
    CompleteRequest, CompleteResponse, LeaseRef, LeaseRequest, LeaseResponse, RenewResponse,
    ReportedPoint,
};
use rotorsweep_lease::{BoxFuture, Lease, PointOutcome, SourceError, WorkSource};
use rotorsweep_spec::JobSpec;

/// A [`WorkSource`] that leases from a rotorsweep server over HTTP.
#[derive(Clone, Debug)]
pub struct HttpSource {
    client: reqwest::Client,
    base: String,
    token: String,
    lease_seconds: u64,
}

impl HttpSource {
    /// A source for the server at `base` (e.g. `http://lab:8080`), authenticating with `token`,
    /// asking for leases of `lease_seconds`.
    pub fn new(base: &str, token: &str, lease_seconds: u64) -> Result<HttpSource, SourceError> {
        let client = reqwest::Client::builder()
            .timeout(Duration::from_secs(60))
            .build()
            .map_err(|e| SourceError::other(format!("cannot build the HTTP client: {e}")))?;
        Ok(HttpSource {
            client,
            base: base.trim_end_matches('/').to_owned(),
            token: token.to_owned(),
            lease_seconds,
        })
    }

    fn url(&self, path: &str) -> String {
        format!("{}/api/v1/leases{path}", self.base)
    }

    async fn post<B: serde::Serialize>(
        &self,
        path: &str,
        body: &B,
    ) -> Result<reqwest::Response, SourceError> {
        let resp = self
            .client
            .post(self.url(path))
            .bearer_auth(&self.token)
            .json(body)
            .send()
            .await
            .map_err(|e| SourceError::other(format!("{}: {e}", self.base)))?;
        let status = resp.status();
        if status.is_success() {
            return Ok(resp);
        }
        let text = resp.text().await.unwrap_or_default();
        Err(SourceError::other(format!(
            "server answered {status}: {text}"
        )))
    }
}

fn job_ref(lease: &Lease) -> LeaseRef {
    LeaseRef {
        job_id: lease.job_id.to_string(),
    }
}

fn decode_err(e: impl std::fmt::Display) -> SourceError {
    SourceError::other(format!("unexpected answer from the server: {e}"))
}

impl WorkSource for HttpSource {
    fn lease<'a>(
        &'a self,
        worker: &'a str,
        max: usize,
    ) -> BoxFuture<'a, Result<Option<Lease>, SourceError>> {
        Box::pin(async move {
            let req = LeaseRequest {
                worker: worker.to_owned(),
                max_points: max as u64,
                lease_seconds: Some(self.lease_seconds),
            };
            let resp = self.post("", &req).await?;
            if resp.status() == StatusCode::NO_CONTENT {
                return Ok(None);
            }
            let text = resp.text().await.map_err(decode_err)?;
            let body: LeaseResponse = serde_json::from_str(&text).map_err(decode_err)?;
            let spec = JobSpec::validate(
                serde_json::from_value(body.spec).map_err(decode_err)?,
                usize::MAX,
            )
            .map_err(decode_err)?;
            Ok(Some(Lease {
                token: body.token.parse().map_err(decode_err)?,
                job_id: body.job_id.parse().map_err(decode_err)?,
                spec: Arc::new(spec),
                indices: body.indices,
                worker: worker.to_owned(),
            }))
        })
    }

    fn renew<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<bool, SourceError>> {
        Box::pin(async move {
            let resp = self
                .post(&format!("/{}/renew", lease.token), &job_ref(lease))
                .await?;
            let body: RenewResponse = resp.json().await.map_err(decode_err)?;
            Ok(body.renewed)
        })
    }

    fn complete<'a>(
        &'a self,
        lease: &'a Lease,
        outcomes: &'a [(u64, PointOutcome)],
    ) -> BoxFuture<'a, Result<usize, SourceError>> {
        Box::pin(async move {
            let points = outcomes
                .iter()
                .map(|(index, outcome)| ReportedPoint::new(&lease.spec, *index, outcome))
                .collect();
            let req = CompleteRequest {
                job_id: lease.job_id.to_string(),
                points,
            };
            // serde_json with float_roundtrip writes and reads every float bitwise.
            let body = serde_json::to_vec(&req).map_err(decode_err)?;
            let resp = self
                .client
                .post(self.url(&format!("/{}/complete", lease.token)))
                .bearer_auth(&self.token)
                .header(reqwest::header::CONTENT_TYPE, "application/json")
                .body(body)
                .send()
                .await
                .map_err(|e| SourceError::other(format!("{}: {e}", self.base)))?;
            if !resp.status().is_success() {
                let status = resp.status();
                let text = resp.text().await.unwrap_or_default();
                return Err(SourceError::other(format!(
                    "server answered {status}: {text}"
                )));
            }
            let body: CompleteResponse = resp.json().await.map_err(decode_err)?;
            Ok(body.stored as usize)
        })
    }

    fn release<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<(), SourceError>> {
        Box::pin(async move {
            self.post(&format!("/{}/release", lease.token), &job_ref(lease))
                .await?;
            Ok(())
        })
    }
}
