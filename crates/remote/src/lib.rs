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
    max_point_bytes, max_report_bytes, CompleteRequest, CompleteResponse, LeaseRef, LeaseRequest,
    LeaseResponse, RenewResponse, ReportedPoint, MAX_REPORT_BYTES,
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

    /// POSTs `body`; None when the server answers 404, which for a lease's routes means the
    /// lease no longer exists (expired and requeued, released, or its job deleted).
    async fn post<B: serde::Serialize>(
        &self,
        path: &str,
        body: &B,
    ) -> Result<Option<reqwest::Response>, SourceError> {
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
            return Ok(Some(resp));
        }
        if status == StatusCode::NOT_FOUND {
            return Ok(None);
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

/// The wire form of a lease's outcomes, each point's result replaced by an error when it would
/// not fit the bound the server reads (`max_point_bytes`), and then the largest results until
/// the report fits `MAX_REPORT_BYTES`: a point too large to report is failed (after its
/// retries), not circulated forever while every report of its batch is refused.
fn reportable(
    spec: &rotorsweep_spec::JobSpec,
    leased: usize,
    outcomes: &[(u64, PointOutcome)],
) -> Result<Vec<ReportedPoint>, SourceError> {
    let per_point = max_point_bytes(spec);
    let limit = max_report_bytes(spec, leased).min(MAX_REPORT_BYTES);
    let mut sized = outcomes
        .iter()
        .map(|(index, outcome)| {
            let p = ReportedPoint::new(spec, *index, outcome);
            let len = serde_json::to_vec(&p).map_err(decode_err)?.len();
            Ok((p, len))
        })
        .collect::<Result<Vec<_>, SourceError>>()?;
    let too_large = |index: u64, len: usize| ReportedPoint {
        index,
        result: None,
        error: Some(format!(
            "result too large to report: {len} bytes of JSON (the server reads at most \
             {per_point} a point and {limit} a report)"
        )),
        compute_ns: 0,
    };
    for (p, len) in sized.iter_mut() {
        if *len > per_point {
            *p = too_large(p.index, *len);
            *len = 256;
        }
    }
    let mut total: usize = 1024 + sized.iter().map(|(_, l)| l + 1).sum::<usize>();
    while total > limit {
        let Some((p, len)) = sized
            .iter_mut()
            .filter(|(p, _)| p.result.is_some())
            .max_by_key(|(_, l)| *l)
        else {
            break;
        };
        total -= *len;
        *p = too_large(p.index, *len);
        *len = 256;
        total += 256;
    }
    Ok(sized.into_iter().map(|(p, _)| p).collect())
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
            let resp = self
                .post("", &req)
                .await?
                .ok_or_else(|| decode_err("404 for the lease route"))?;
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
            // The token goes into URL paths: anything but a plain token is not the server's.
            if body.token.is_empty() || !body.token.chars().all(|c| c.is_ascii_alphanumeric()) {
                return Err(decode_err("a lease token that is not alphanumeric"));
            }
            Ok(Some(Lease {
                token: body.token,
                job_id: body.job_id.parse().map_err(decode_err)?,
                spec: Arc::new(spec),
                indices: body.indices,
                worker: worker.to_owned(),
                seconds: body.lease_seconds,
            }))
        })
    }

    fn renew<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<bool, SourceError>> {
        Box::pin(async move {
            let Some(resp) = self
                .post(&format!("/{}/renew", lease.token), &job_ref(lease))
                .await?
            else {
                return Ok(false);
            };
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
            let points = reportable(&lease.spec, lease.indices.len(), outcomes)?;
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
            if resp.status() == StatusCode::NOT_FOUND {
                // The lease has ended: nothing of the report can be stored.
                return Ok(0);
            }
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
