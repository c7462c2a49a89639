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
//! let source = Arc::new(HttpSource::new("http://lab-server:8080", "rs_token", 60)?);
//! let pool = spawn_pool(source.clone(), PoolConfig { workers: 4, ..PoolConfig::default() });
//! tokio::select! {
//!     _ = pool.wait() => {}
//!     _ = tokio::signal::ctrl_c() => {
//!         // Give the points in hand back at once rather than computing them to the end.
//!         source.release_held().await;
//!     }
//! }
//! # Ok(()) }
//! ```
//!
//! # Faults
//!
//! A call that fails for a reason that may pass (connection refused or reset, a timeout, a 5xx,
//! 429) is tried again with exponential backoff and jitter ([`RetryPolicy`]) until its time
//! budget is spent; each retry is logged through `tracing`. [`HttpSource::release_held`] gives
//! every lease in hand back to the server at once (a worker's SIGTERM): the points are queued
//! again for other workers instead of waiting for their leases to expire.
//!
//! # The wire format
//!
//! - `POST /api/v1/leases` with [`LeaseRequest`] answers 200 with a [`LeaseResponse`] (the job's
//!   spec, so the worker can expand its points, and the fencing token), or 204 when no point is
//!   queued.
//! - `POST /api/v1/leases/{token}/renew` with [`LeaseRef`] answers [`RenewResponse`].
//! - `POST /api/v1/leases/{token}/complete?job_id=` with the chunk record of the outcomes
//!   (`application/vnd.rotorsweep.chunk`, `rotorsweep_record::chunk`: every float as its bits,
//!   no text to parse), or, to a server that answers 415 to that, with [`CompleteRequest`]
//!   (each point's result the API's point object, the Poincare rows as hex); answers
//!   [`CompleteResponse`].
//! - `POST /api/v1/leases/{token}/release` with [`LeaseRef`] answers 204.
#![deny(missing_docs)]

mod retry;

pub use retry::{retryable_error, retryable_status, RetryPolicy};

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use reqwest::StatusCode;
use rotorsweep_lease::wire::{
    chunk_report, max_point_bytes, max_report_bytes, CompleteRequest, CompleteResponse, LeaseRef,
    LeaseRequest, LeaseResponse, RenewResponse, ReportedPoint, CHUNK_MEDIA_TYPE, MAX_REPORT_BYTES,
};
use rotorsweep_lease::{BoxFuture, Lease, PointOutcome, SourceError, WorkSource};
use rotorsweep_spec::JobSpec;
use tokio::sync::watch;

/// How long one release may take while the worker stops: the points must be back in the queue
/// within a second of SIGTERM, and a server that does not answer that fast gets them back when
/// the lease expires anyway.
const STOP_RELEASE_TIMEOUT: Duration = Duration::from_millis(800);

/// A [`WorkSource`] that leases from a rotorsweep server over HTTP.
#[derive(Clone, Debug)]
pub struct HttpSource {
    client: reqwest::Client,
    base: String,
    token: String,
    lease_seconds: u64,
    /// How long an idle lease call asks the server to wait for work, seconds (0: no wait).
    lease_wait: u64,
    retry: RetryPolicy,
    held: Arc<Mutex<Held>>,
    /// Set once by [`HttpSource::release_held`]; cuts every backoff wait short.
    stopping: Arc<watch::Sender<bool>>,
    /// Whether reports go as chunk records (cleared by a server that answers 415 to one).
    chunk_reports: Arc<AtomicBool>,
}

const JSON: &str = "application/json";

/// The leases in hand (token -> job id), so that a stopping worker can give them back.
#[derive(Debug, Default)]
struct Held {
    leases: HashMap<String, String>,
    /// After [`HttpSource::release_held`]: a lease granted now is given back at once.
    stopping: bool,
}

/// A failed call, and whether trying again may help.
struct Failure {
    error: SourceError,
    retryable: bool,
}

impl Failure {
    fn transport(base: &str, e: reqwest::Error) -> Failure {
        Failure {
            retryable: retryable_error(&e),
            error: SourceError::other(format!("{base}: {e}")),
        }
    }
}

impl HttpSource {
    /// A source for the server at `base` (e.g. `http://lab:8080`), authenticating with `token`,
    /// asking for leases of `lease_seconds`, retrying as [`RetryPolicy::default`] says.
    pub fn new(base: &str, token: &str, lease_seconds: u64) -> Result<HttpSource, SourceError> {
        let client = reqwest::Client::builder()
            // A server that accepts no connection within seconds is away; one that takes a
            // minute to answer is overloaded or stopped. Both are retried.
            .connect_timeout(Duration::from_secs(5))
            .timeout(Duration::from_secs(60))
            .build()
            .map_err(|e| SourceError::other(format!("cannot build the HTTP client: {e}")))?;
        Ok(HttpSource {
            client,
            base: base.trim_end_matches('/').to_owned(),
            token: token.to_owned(),
            lease_seconds,
            lease_wait: 0,
            retry: RetryPolicy::default(),
            held: Arc::default(),
            stopping: Arc::new(watch::channel(false).0),
            chunk_reports: Arc::new(AtomicBool::new(true)),
        })
    }

    /// The same source with idle lease calls that ask the server to wait up to `seconds` for
    /// work (a long poll; at most `MAX_LEASE_WAIT_SECONDS`): an idle worker then starts on a
    /// new job the moment it is submitted, and asks a few times a minute instead of twice a
    /// second.
    pub fn with_lease_wait(mut self, seconds: u64) -> HttpSource {
        self.lease_wait = seconds.min(rotorsweep_lease::wire::MAX_LEASE_WAIT_SECONDS);
        self
    }

    /// The same source reporting in JSON only (as a worker of before the binary report did;
    /// the capacity bench compares the two forms).
    pub fn with_json_reports(mut self) -> HttpSource {
        self.chunk_reports = Arc::new(AtomicBool::new(false));
        self
    }

    /// The same source with another retry policy.
    pub fn with_retry(mut self, retry: RetryPolicy) -> HttpSource {
        self.retry = retry;
        self
    }

    fn url(&self, path: &str) -> String {
        format!("{}/api/v1/leases{path}", self.base)
    }

    /// One POST of a JSON body; the status and body of a 2xx answer.
    async fn post_once(
        &self,
        path: &str,
        body: &[u8],
        content_type: &str,
        timeout: Option<Duration>,
    ) -> Result<(StatusCode, Vec<u8>), Failure> {
        let mut req = self
            .client
            .post(self.url(path))
            .bearer_auth(&self.token)
            .header(reqwest::header::CONTENT_TYPE, content_type)
            .body(body.to_vec());
        if let Some(t) = timeout {
            req = req.timeout(t);
        }
        let resp = req
            .send()
            .await
            .map_err(|e| Failure::transport(&self.base, e))?;
        let status = resp.status();
        // The body is read inside the retried call: a server killed mid-answer is a fault
        // that passes, like one killed before it.
        let bytes = resp
            .bytes()
            .await
            .map_err(|e| Failure::transport(&self.base, e))?;
        // A 404 of a lease's route means the lease no longer exists (expired and requeued,
        // released, or its job deleted): an answer, not a fault to retry. So is a 415 to a
        // body that is not JSON: the server takes JSON only, and the caller sends that.
        let refused_form = status == StatusCode::UNSUPPORTED_MEDIA_TYPE && content_type != JSON;
        if status.is_success() || status == StatusCode::NOT_FOUND || refused_form {
            return Ok((status, bytes.to_vec()));
        }
        Err(Failure {
            retryable: retryable_status(status),
            error: SourceError::other(format!(
                "server answered {status}: {}",
                String::from_utf8_lossy(&bytes)
            )),
        })
    }

    /// POSTs `body` (serialized with serde_json, whose `float_roundtrip` writes every float
    /// bitwise), retrying faults that may pass for at most `budget`.
    async fn post<B: serde::Serialize>(
        &self,
        path: &str,
        body: &B,
        budget: Duration,
    ) -> Result<(StatusCode, Vec<u8>), SourceError> {
        let body = serde_json::to_vec(body).map_err(decode_err)?;
        self.post_bytes(path, &body, JSON, budget).await
    }

    /// [`HttpSource::post`] of a body already encoded, of type `content_type`.
    async fn post_bytes(
        &self,
        path: &str,
        body: &[u8],
        content_type: &str,
        budget: Duration,
    ) -> Result<(StatusCode, Vec<u8>), SourceError> {
        let policy = self.retry.with_budget(budget);
        let started = tokio::time::Instant::now();
        let mut stopping = self.stopping.subscribe();
        let mut attempt = 0u32;
        loop {
            attempt += 1;
            let failure = match self.post_once(path, body, content_type, None).await {
                Ok(answer) => {
                    if attempt > 1 {
                        tracing::info!(server = %self.base, attempt, "server reachable again");
                    }
                    return Ok(answer);
                }
                Err(f) => f,
            };
            let delay = policy.delay(attempt);
            if !failure.retryable || *stopping.borrow() || started.elapsed() + delay > policy.budget
            {
                return Err(failure.error);
            }
            tracing::warn!(server = %self.base, path, attempt, delay_ms = delay.as_millis() as u64,
                error = %failure.error, "server unavailable; retrying");
            tokio::select! {
                _ = tokio::time::sleep(delay) => {}
                _ = stopping.wait_for(|s| *s) => return Err(failure.error),
            }
        }
    }

    /// The answer to a report: how many points were stored.
    fn completed(
        &self,
        lease: &Lease,
        status: StatusCode,
        bytes: &[u8],
    ) -> Result<usize, SourceError> {
        self.forget(lease);
        if status == StatusCode::NOT_FOUND {
            // The lease has ended: nothing of the report can be stored.
            return Ok(0);
        }
        let body: CompleteResponse = serde_json::from_slice(bytes).map_err(decode_err)?;
        Ok(body.stored as usize)
    }

    /// Gives every lease in hand back to the server at once, and every lease granted from now
    /// on as soon as it arrives; cuts short every retry in progress. Returns how many leases
    /// were released. For a worker that stops: its points go back to the queue for other
    /// workers now, not when their leases expire. Each release gets one try of less than a
    /// second; a lease whose release fails expires as usual.
    pub async fn release_held(&self) -> usize {
        let leases: Vec<(String, String)> = {
            let mut held = self.held.lock().expect("held leases lock");
            held.stopping = true;
            held.leases.drain().collect()
        };
        self.stopping.send_replace(true);
        let releases = leases
            .iter()
            .map(|(token, job_id)| self.release_now(token, job_id));
        let results = futures_util::future::join_all(releases).await;
        results.into_iter().filter(|released| *released).count()
    }

    /// One quick release of lease `token` of job `job_id`; whether the server took it back.
    async fn release_now(&self, token: &str, job_id: &str) -> bool {
        let body = serde_json::to_vec(&LeaseRef {
            job_id: job_id.to_owned(),
        })
        .expect("a lease reference serializes");
        match self
            .post_once(
                &format!("/{token}/release"),
                &body,
                JSON,
                Some(STOP_RELEASE_TIMEOUT),
            )
            .await
        {
            Ok(_) => {
                tracing::info!(job = job_id, token, "lease released");
                true
            }
            Err(f) => {
                tracing::warn!(job = job_id, token, error = %f.error,
                    "release failed; the lease will expire");
                false
            }
        }
    }

    fn forget(&self, lease: &Lease) {
        self.held
            .lock()
            .expect("held leases lock")
            .leases
            .remove(&lease.token);
    }

    /// The budget of a renewal: it must not hold up the lease it renews for longer than the
    /// next renewal's turn.
    fn renew_budget(&self) -> Duration {
        self.retry
            .budget
            .min(Duration::from_secs(self.lease_seconds) / 3)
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
        end_state: None,
        poincare_bytes: None,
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

impl HttpSource {
    /// One lease call; `wait_seconds`: how long the server may hold it when nothing is queued.
    async fn lease_with(
        &self,
        worker: &str,
        max: usize,
        wait_seconds: Option<u64>,
    ) -> Result<Option<Lease>, SourceError> {
        let req = LeaseRequest {
            worker: worker.to_owned(),
            max_points: max as u64,
            lease_seconds: Some(self.lease_seconds),
            wait_seconds,
        };
        let (status, bytes) = self.post("", &req, self.retry.budget).await?;
        if status == StatusCode::NO_CONTENT {
            return Ok(None);
        }
        if status == StatusCode::NOT_FOUND {
            return Err(decode_err("404 for the lease route"));
        }
        let body: LeaseResponse = serde_json::from_slice(&bytes).map_err(decode_err)?;
        // The token goes into URL paths: anything but a plain token is not the server's.
        if body.token.is_empty() || !body.token.chars().all(|c| c.is_ascii_alphanumeric()) {
            return Err(decode_err("a lease token that is not alphanumeric"));
        }
        let stopping = {
            let mut held = self.held.lock().expect("held leases lock");
            if !held.stopping {
                held.leases.insert(body.token.clone(), body.job_id.clone());
            }
            held.stopping
        };
        if stopping {
            // Granted while the worker stops: nobody will compute it.
            self.release_now(&body.token, &body.job_id).await;
            return Ok(None);
        }
        // Validated by the server against its limits, which its admin may have raised
        // past the defaults: none apply here (the worker's own limits apply when it
        // computes, point by point).
        let spec = JobSpec::validate_with(
            serde_json::from_value(body.spec).map_err(decode_err)?,
            &rotorsweep_spec::Limits::unlimited(),
        )
        .map_err(decode_err)?;
        // A start state that is not hex fails at the worker, for its segment's points
        // (never here: the lease is held, and its report says what was wrong).
        let segments = body
            .segments
            .iter()
            .map(|s| {
                s.segment().unwrap_or_else(|_| rotorsweep_lease::Segment {
                    indices: s.indices.clone(),
                    start: Some(Arc::from(&b"not hex"[..])),
                })
            })
            .collect();
        Ok(Some(Lease {
            segments,
            token: body.token,
            job_id: body.job_id.parse().map_err(decode_err)?,
            spec: Arc::new(spec),
            indices: body.indices,
            worker: worker.to_owned(),
            seconds: body.lease_seconds,
        }))
    }
}

impl WorkSource for HttpSource {
    fn lease<'a>(
        &'a self,
        worker: &'a str,
        max: usize,
    ) -> BoxFuture<'a, Result<Option<Lease>, SourceError>> {
        Box::pin(self.lease_with(worker, max, None))
    }

    fn lease_waiting<'a>(
        &'a self,
        worker: &'a str,
        max: usize,
    ) -> BoxFuture<'a, Result<Option<Lease>, SourceError>> {
        Box::pin(async move {
            if self.lease_wait == 0 {
                return self.lease_with(worker, max, None).await;
            }
            // A stop cuts the wait short: the call is dropped (the worker holds nothing yet;
            // a lease the server grants in that very moment comes back when it expires).
            let mut stopping = self.stopping.subscribe();
            tokio::select! {
                r = self.lease_with(worker, max, Some(self.lease_wait)) => r,
                _ = stopping.wait_for(|s| *s) => Ok(None),
            }
        })
    }

    fn renew<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<bool, SourceError>> {
        Box::pin(async move {
            let (status, bytes) = self
                .post(
                    &format!("/{}/renew", lease.token),
                    &job_ref(lease),
                    self.renew_budget(),
                )
                .await?;
            if status == StatusCode::NOT_FOUND {
                return Ok(false);
            }
            let body: RenewResponse = serde_json::from_slice(&bytes).map_err(decode_err)?;
            Ok(body.renewed)
        })
    }

    fn complete<'a>(
        &'a self,
        lease: &'a Lease,
        outcomes: &'a [(u64, PointOutcome)],
    ) -> BoxFuture<'a, Result<usize, SourceError>> {
        Box::pin(async move {
            // The binary form (the chunk record) unless the server is known not to take it;
            // JSON for a server that answers 415, and for a record past the bound of a report.
            let chunk = self
                .chunk_reports
                .load(Ordering::Relaxed)
                .then(|| chunk_report(outcomes))
                .filter(|b| b.len() <= MAX_REPORT_BYTES);
            if let Some(body) = chunk {
                let path = format!("/{}/complete?job_id={}", lease.token, lease.job_id);
                let (status, bytes) = self
                    .post_bytes(&path, &body, CHUNK_MEDIA_TYPE, self.retry.budget)
                    .await?;
                if status != StatusCode::UNSUPPORTED_MEDIA_TYPE {
                    return self.completed(lease, status, &bytes);
                }
                tracing::info!(server = %self.base, "the server takes JSON reports only");
                self.chunk_reports.store(false, Ordering::Relaxed);
            }
            let points = reportable(&lease.spec, lease.indices.len(), outcomes)?;
            let req = CompleteRequest {
                job_id: lease.job_id.to_string(),
                points,
            };
            // Retried for the whole budget: the lease (renewed until the compute ended) may
            // outlast a server restart, and then the report is still accepted.
            let (status, bytes) = self
                .post(
                    &format!("/{}/complete", lease.token),
                    &req,
                    self.retry.budget,
                )
                .await?;
            self.completed(lease, status, &bytes)
        })
    }

    fn release<'a>(&'a self, lease: &'a Lease) -> BoxFuture<'a, Result<(), SourceError>> {
        Box::pin(async move {
            // The worker loop gives a lease back after its report failed for good; a short
            // budget, since the lease expires by itself anyway.
            let result = self
                .post(
                    &format!("/{}/release", lease.token),
                    &job_ref(lease),
                    self.renew_budget(),
                )
                .await;
            self.forget(lease);
            result.map(|_| ())
        })
    }
}
