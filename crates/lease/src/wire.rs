//! The JSON bodies of the lease protocol (openapi.yaml, `/api/v1/leases`), shared by the server
//! and the remote worker.

use std::time::Duration;

use rotorsweep_spec::{output, JobSpec, SpecError};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::PointOutcome;

/// `POST /api/v1/leases`: ask for a batch of points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeaseRequest {
    /// The worker's name (kept with the points it leases, for diagnosis).
    pub worker: String,
    /// At most this many points (1..=1024).
    pub max_points: u64,
    /// Lease length asked for, seconds (the server clamps it to 5..=3600; default: its own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lease_seconds: Option<u64>,
}

/// A granted lease.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeaseResponse {
    /// The fencing token (decimal string): renew, complete and release name it.
    pub token: String,
    /// The job the points belong to.
    pub job_id: String,
    /// The job's spec, validated: the worker computes `spec.point(index)`.
    pub spec: Value,
    /// The leased point indices, ascending.
    pub indices: Vec<u64>,
    /// How long the lease lasts unless renewed, seconds.
    pub lease_seconds: u64,
}

/// Names the job of a lease (renew, release).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeaseRef {
    /// The lease's job id.
    pub job_id: String,
}

/// The answer to a renewal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenewResponse {
    /// False when the lease no longer holds (expired and re-leased, job deleted).
    pub renewed: bool,
}

/// One reported point: a result (the API's point object) or an error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportedPoint {
    /// The point index.
    pub index: u64,
    /// The point object of a computed point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub result: Option<Value>,
    /// The message of a failed computation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Compute time, nanoseconds.
    #[serde(default)]
    pub compute_ns: u64,
}

impl ReportedPoint {
    /// The wire form of a worker's outcome for point `index` of `spec`.
    pub fn new(spec: &JobSpec, index: u64, outcome: &PointOutcome) -> ReportedPoint {
        match outcome {
            PointOutcome::Computed(r, t) => ReportedPoint {
                index,
                result: Some(output::point_json(
                    index as usize,
                    &spec.point(index as usize),
                    r,
                )),
                error: None,
                compute_ns: t.as_nanos() as u64,
            },
            PointOutcome::Error(m) => ReportedPoint {
                index,
                result: None,
                error: Some(m.clone()),
                compute_ns: 0,
            },
        }
    }

    /// Back to the worker's outcome (the server's side).
    pub fn outcome(&self) -> Result<PointOutcome, SpecError> {
        match (&self.result, &self.error) {
            (Some(v), None) => Ok(PointOutcome::Computed(
                output::point_result_from_json(v)?,
                Duration::from_nanos(self.compute_ns),
            )),
            (None, Some(m)) => Ok(PointOutcome::Error(m.clone())),
            _ => Err(SpecError::new(
                rotorsweep_spec::SpecErrorKind::Syntax,
                Some("points"),
                format!(
                    "point {}: give exactly one of `result` and `error`",
                    self.index
                ),
            )),
        }
    }
}

/// `POST /api/v1/leases/{token}/complete`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompleteRequest {
    /// The lease's job id.
    pub job_id: String,
    /// The outcomes.
    pub points: Vec<ReportedPoint>,
}

/// The answer to a report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompleteResponse {
    /// Points stored (those whose lease still held).
    pub stored: u64,
}
