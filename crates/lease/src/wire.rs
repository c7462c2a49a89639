//! The JSON bodies of the lease protocol (openapi.yaml, `/api/v1/leases`), shared by the server
//! and the remote worker.

use std::sync::Arc;
use std::time::Duration;

use rotorsweep_spec::{output, JobSpec, SpecError};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::{Lease, PointOutcome, Segment};
use rotorsweep_record::chunk::{
    ChunkView, ChunkWriter, Outcome, CONVERGENCE_COLUMN_BYTES, HEADER_BYTES, POINT_COLUMN_BYTES,
};
use rotorsweep_record::poincare::{
    bytes_from_hex, hex_of, poincare_bytes, poincare_from_bytes, ROW_BYTES,
};

/// `POST /api/v1/leases`: ask for a batch of points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LeaseRequest {
    /// The worker's name (kept with the points it leases, for diagnosis).
    pub worker: String,
    /// At most this many points (1..=[`MAX_LEASE_POINTS`]).
    pub max_points: u64,
    /// Lease length asked for, seconds (the server clamps it to 5..=3600; default: its own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lease_seconds: Option<u64>,
    /// When nothing is queued, wait up to this many seconds for work before answering 204
    /// (clamped to the server's `--max-lease-wait`, at most [`MAX_LEASE_WAIT_SECONDS`];
    /// default 0, answer at once).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wait_seconds: Option<u64>,
}

/// The most points a lease may hold: what the lease route grants at most (openapi.yaml,
/// `max_points`), and so the bound of an adaptive lease for every worker, in process or remote.
pub const MAX_LEASE_POINTS: usize = 1024;

/// The longest wait a lease request may ask for, seconds: long enough that an idle worker
/// asks a few times a minute, short enough for proxies' idle timeouts.
pub const MAX_LEASE_WAIT_SECONDS: u64 = 30;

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
    /// For a continuation job: the chain segments the indices make up, each in computation
    /// order with its start state. Absent for other jobs.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<WireSegment>,
}

/// One chain segment of a lease on the wire ([`Segment`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireSegment {
    /// The points in computation order.
    pub indices: Vec<u64>,
    /// The start state (the kernel's `ContinuationState` bytes, hex); absent: the first
    /// point's own initial conditions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

impl WireSegment {
    /// The wire form of a lease's segments.
    pub fn of(segments: &[Segment]) -> Vec<WireSegment> {
        segments
            .iter()
            .map(|s| WireSegment {
                indices: s.indices.clone(),
                start: s.start.as_deref().map(hex_of),
            })
            .collect()
    }

    /// Back to a segment (the remote worker's side); a start that is not hex is an error.
    pub fn segment(&self) -> Result<Segment, String> {
        let start = match &self.start {
            None => None,
            Some(h) => {
                Some(Arc::from(bytes_from_hex(h).map_err(|e| {
                    format!("segment start state is not hex: {e}")
                })?))
            }
        };
        Ok(Segment {
            indices: self.indices.clone(),
            start,
        })
    }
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
    /// The state a continuation point ended in (hex of the kernel's `ContinuationState`
    /// bytes): required for an ok point of a continuation job, absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_state: Option<String>,
    /// The Poincare rows of a computed point as bytes (hex of x, xdot, y and ydot one after
    /// the other, each little-endian f64: `rotorsweep_record::poincare`), when `result` leaves its
    /// `poincare` out. Parsing 400 decimal floats a point was a fifth of the server's time
    /// (issue 11's profile); the bytes are also bitwise by construction. A report may give
    /// the rows either way.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poincare_bytes: Option<String>,
}

impl ReportedPoint {
    /// The wire form of a worker's outcome for point `index` of `spec`.
    pub fn new(spec: &JobSpec, index: u64, outcome: &PointOutcome) -> ReportedPoint {
        let computed = |r: &rotorsweep_kernel::PointResult, t: &Duration, end: Option<&Vec<u8>>| {
            // The rows go as bytes (the field's doc says why).
            let result =
                output::point_json_without_poincare(index as usize, &spec.point(index as usize), r);
            ReportedPoint {
                index,
                result: Some(result),
                error: None,
                compute_ns: t.as_nanos() as u64,
                end_state: end.map(|e| hex_of(e)),
                poincare_bytes: Some(hex_of(&poincare_bytes(&r.poincare))),
            }
        };
        match outcome {
            PointOutcome::Computed(r, t) => computed(r, t, None),
            PointOutcome::Continued(r, t, end) => computed(r, t, end.as_ref()),
            // A worker's own message past the server's bound (a panic's text, say) is cut to
            // it, so that an honest worker's report is never refused for its length.
            PointOutcome::Error(m) => ReportedPoint {
                index,
                result: None,
                error: Some(m.chars().take(MAX_ERROR_CHARS).collect()),
                compute_ns: 0,
                end_state: None,
                poincare_bytes: None,
            },
        }
    }

    /// Back to the worker's outcome (the server's side).
    pub fn outcome(&self) -> Result<PointOutcome, SpecError> {
        let syntax = |field, message: String| {
            SpecError::new(rotorsweep_spec::SpecErrorKind::Syntax, Some(field), message)
        };
        match (&self.result, &self.error) {
            (Some(v), None) => {
                let r = match &self.poincare_bytes {
                    None => output::point_result_from_json(v)?,
                    Some(h) => {
                        let rows = bytes_from_hex(h)
                            .and_then(|b| poincare_from_bytes(&b, None).map_err(|e| e.message))
                            .map_err(|m| {
                                syntax("poincare_bytes", format!("poincare_bytes: {m}"))
                            })?;
                        output::point_result_with_poincare(v, rows)?
                    }
                };
                let t = Duration::from_nanos(self.compute_ns);
                match &self.end_state {
                    None => Ok(PointOutcome::Computed(r, t)),
                    Some(h) => {
                        let end = bytes_from_hex(h).map_err(|e| {
                            syntax("end_state", format!("end_state is not hex: {e}"))
                        })?;
                        Ok(PointOutcome::Continued(r, t, Some(end)))
                    }
                }
            }
            (None, Some(_)) if self.poincare_bytes.is_some() => Err(syntax(
                "poincare_bytes",
                format!("point {}: a failed point has no poincare_bytes", self.index),
            )),
            (None, Some(_)) if self.end_state.is_some() => Err(syntax(
                "end_state",
                format!("point {}: a failed point has no end_state", self.index),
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

/// The largest report body a server accepts and a worker sends, bytes (compact JSON). A batch
/// of points with long Poincare windows is far larger than a job spec (1,024 paper-sized
/// points are about 8 MB).
pub const MAX_REPORT_BYTES: usize = 256 * 1024 * 1024;

/// The longest error message a report may carry for a point, characters.
pub const MAX_ERROR_CHARS: usize = 2000;

/// An upper bound of one reported point's compact JSON for `spec`, bytes: the Poincare arrays
/// (4 * keep floats of at most 24 characters and a comma), plus the parameters, regime and
/// scalars, or an error message of [`MAX_ERROR_CHARS`] with every character escaped.
pub fn max_point_bytes(spec: &JobSpec) -> usize {
    let numerics = spec.point(0).numerics;
    // A continuation point's end state, hex: two characters a byte.
    let end_state = match spec.continuation() {
        Some(_) => rotorsweep_kernel::state_bytes(&numerics).saturating_mul(2),
        None => 0,
    };
    (16 * 1024 + numerics.keep.saturating_mul(4 * 26)).saturating_add(end_state)
}

/// An upper bound of the compact JSON of a report of `points` points of `spec`: what the
/// server reads at most for such a lease (a larger body is refused before it is parsed).
pub fn max_report_bytes(spec: &JobSpec, points: usize) -> usize {
    1024usize.saturating_add(points.saturating_mul(max_point_bytes(spec)))
}

/// Why a report does not match its lease (a 400 at the server; nothing of it is stored).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ReportError {
    /// The field at fault, as the API's error names it (`points[3].result.max_r`).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

fn report_error(field: impl Into<String>, message: impl Into<String>) -> ReportError {
    ReportError {
        field: field.into(),
        message: message.into(),
    }
}

impl CompleteRequest {
    /// The report's outcomes if it matches `lease`: its job, and the checks of every form of
    /// report (`check_outcomes`: the lease's indices, results of the job's shape). A report
    /// from a hostile or broken worker is refused whole rather than stored in part.
    pub fn outcomes_for(&self, lease: &Lease) -> Result<Vec<(u64, PointOutcome)>, ReportError> {
        if self.job_id != lease.job_id.to_string() {
            return Err(report_error("job_id", "the lease is of another job"));
        }
        let outcomes = self
            .points
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let outcome = p.outcome().map_err(|e| {
                    let at = match e.field.as_deref() {
                        Some("end_state") => ".end_state",
                        _ => ".result",
                    };
                    report_error(format!("points[{k}]{at}"), e.message)
                })?;
                Ok((p.index, outcome))
            })
            .collect::<Result<Vec<_>, ReportError>>()?;
        check_outcomes(lease, outcomes)
    }
}

/// The media type of a binary report: the body is the chunk record of the outcomes
/// (`rotorsweep_record::chunk`), and the query names the job (`?job_id=`). It is read in place,
/// never through a JSON tree; a server that does not know it answers 415.
pub const CHUNK_MEDIA_TYPE: &str = "application/vnd.rotorsweep.chunk";

/// The binary report of a worker's outcomes (the body of [`CHUNK_MEDIA_TYPE`]); an error
/// message past [`MAX_ERROR_CHARS`] is cut to it, as in [`ReportedPoint::new`].
pub fn chunk_report(outcomes: &[(u64, PointOutcome)]) -> Vec<u8> {
    let mut w = ChunkWriter::new();
    for (index, outcome) in outcomes {
        match outcome {
            PointOutcome::Computed(r, t) => w.push_computed(*index, r, t.as_nanos() as u64, None),
            PointOutcome::Continued(r, t, end) => {
                w.push_computed(*index, r, t.as_nanos() as u64, end.as_deref())
            }
            PointOutcome::Error(m) => {
                let cut: String = m.chars().take(MAX_ERROR_CHARS).collect();
                w.push_error(*index, &cut)
            }
        }
    }
    w.finish()
}

/// An upper bound of the binary report of `points` points of `spec`: every point's columns
/// (the convergence columns too for a job of the mode),
/// `keep` Poincare rows, a continuation end state and an error message of [`MAX_ERROR_CHARS`]
/// four-byte characters. An honest worker's report never exceeds it.
pub fn max_chunk_report_bytes(spec: &JobSpec, points: usize) -> usize {
    let numerics = spec.point(0).numerics;
    let end_state = match spec.continuation() {
        Some(_) => rotorsweep_kernel::state_bytes(&numerics),
        None => 0,
    };
    // A point of the convergence mode also has its convergence columns.
    let converge = if numerics.converge.is_some() {
        CONVERGENCE_COLUMN_BYTES
    } else {
        0
    };
    let per_point = (POINT_COLUMN_BYTES + converge + 4 * MAX_ERROR_CHARS)
        .saturating_add(numerics.keep.saturating_mul(ROW_BYTES))
        .saturating_add(end_state);
    HEADER_BYTES.saturating_add(points.saturating_mul(per_point))
}

/// The outcomes of a binary report if it matches `lease` (as [`CompleteRequest::outcomes_for`]
/// checks a JSON one); `job_id` is the job the request names.
pub fn chunk_outcomes_for(
    bytes: &[u8],
    job_id: &str,
    lease: &Lease,
) -> Result<Vec<(u64, PointOutcome)>, ReportError> {
    if job_id != lease.job_id.to_string() {
        return Err(report_error("job_id", "the lease is of another job"));
    }
    let view = ChunkView::parse(bytes, lease.indices.len())
        .map_err(|e| report_error(e.field.unwrap_or_else(|| "body".to_owned()), e.message))?;
    let points = view
        .points()
        .map_err(|e| report_error(e.field.unwrap_or_else(|| "body".to_owned()), e.message))?;
    let outcomes = points
        .into_iter()
        .map(|p| {
            let outcome = match p.outcome {
                Outcome::Computed {
                    result,
                    compute_ns,
                    end_state,
                } => {
                    let t = Duration::from_nanos(compute_ns);
                    match end_state {
                        None => PointOutcome::Computed(result, t),
                        Some(end) => PointOutcome::Continued(result, t, Some(end)),
                    }
                }
                Outcome::Error(m) => PointOutcome::Error(m),
            };
            (p.index, outcome)
        })
        .collect();
    check_outcomes(lease, outcomes)
}

/// The checks every report passes whatever its form: exactly the indices the lease holds (each
/// once), and for each computed point a result of the job's shape (ok: `keep` Poincare rows;
/// diverged: at most `keep`; an LLE exactly when the job asks for one and the point did not
/// diverge) whose numbers are finite and in range (`max_r` within the divergence radius for an
/// ok point, `rub_fraction` in 0..=1), an end state exactly where the job's chains need one, an
/// error message of at most [`MAX_ERROR_CHARS`]. A report from a hostile or broken worker is
/// refused whole rather than stored in part.
fn check_outcomes(
    lease: &Lease,
    outcomes: Vec<(u64, PointOutcome)>,
) -> Result<Vec<(u64, PointOutcome)>, ReportError> {
    let mut reported: Vec<u64> = outcomes.iter().map(|(i, _)| *i).collect();
    reported.sort_unstable();
    if reported != lease.indices {
        return Err(report_error(
            "points",
            format!(
                "a report gives each leased point once: the lease holds {} points, the \
                 report gives {} that are not exactly those",
                lease.indices.len(),
                outcomes.len()
            ),
        ));
    }
    for (k, (index, outcome)) in outcomes.iter().enumerate() {
        let field = |f: &str| format!("points[{k}]{f}");
        match outcome {
            PointOutcome::Computed(r, _) | PointOutcome::Continued(r, _, _) => {
                check_result(lease, *index, r)
                    .map_err(|(f, m)| report_error(field(&format!(".result.{f}")), m))?;
                check_end_state(lease, *index, outcome)
                    .map_err(|m| report_error(field(".end_state"), m))?;
            }
            PointOutcome::Error(m) if m.chars().count() > MAX_ERROR_CHARS => {
                return Err(report_error(
                    field(".error"),
                    format!("an error message has at most {MAX_ERROR_CHARS} characters"),
                ))
            }
            PointOutcome::Error(_) => {}
        }
    }
    Ok(outcomes)
}

/// Whether a computed point's end state fits the lease's job: a continuation job's ok point
/// ends in a state of at most `state_bytes` of its numerics that decodes; a diverged one, and
/// every point of another job, in none.
fn check_end_state(lease: &Lease, index: u64, outcome: &PointOutcome) -> Result<(), String> {
    let (r, end) = match outcome {
        PointOutcome::Computed(r, _) => (r, None),
        PointOutcome::Continued(r, _, end) => (r, end.as_deref()),
        PointOutcome::Error(_) => return Ok(()),
    };
    let chained = lease.spec.continuation().is_some();
    let ok = matches!(r.status, rotorsweep_kernel::Status::Ok);
    match end {
        None if chained && ok => {
            Err("an ok point of a continuation job reports its end_state".to_owned())
        }
        None => Ok(()),
        Some(_) if !chained => Err("only a continuation job's points have an end_state".to_owned()),
        Some(_) if !ok => Err("a diverged point has no end_state".to_owned()),
        Some(bytes) => {
            let numerics = lease.spec.point(index as usize).numerics;
            let most = rotorsweep_kernel::state_bytes(&numerics);
            if bytes.len() > most {
                return Err(format!(
                    "an end_state of this job's numerics has at most {most} bytes, not {}",
                    bytes.len()
                ));
            }
            let state = rotorsweep_kernel::ContinuationState::from_bytes(bytes)
                .map_err(|e| e.to_string())?;
            // Of the job's shape: the operator and N of the point's numerics (the next point
            // of the chain starts from it), and finite (an ok point never ends in NaN or inf).
            if state.operator() != numerics.operator
                || state.steps_per_period() != numerics.steps_per_period
            {
                return Err(format!(
                    "the end_state is of operator {:?} and N = {}; the job's points have {:?} \
                     and N = {}",
                    state.operator(),
                    state.steps_per_period(),
                    numerics.operator,
                    numerics.steps_per_period
                ));
            }
            if !state.is_finite() {
                return Err("the end_state holds a number that is not finite".to_owned());
            }
            Ok(())
        }
    }
}

/// Whether `r` can be point `index` of the lease's job: (field, message) when not.
/// A point of the convergence mode reports its outcome, a plain point none; the periods are
/// whole blocks within the cap (fewer, for a point that diverged in the phase), the residual a
/// non-negative number (or NaN, a non-finite set), and converged only at or below the tolerance.
fn check_convergence(
    numerics: &rotorsweep_kernel::Numerics,
    r: &rotorsweep_kernel::PointResult,
    diverged: bool,
) -> Result<(), (&'static str, String)> {
    let bad = |m: &str| Err(("convergence", m.to_owned()));
    let (opts, c) = match (numerics.converge, r.convergence) {
        (None, None) => return Ok(()),
        (None, Some(_)) => return bad("a point without numerics.converge has no convergence"),
        (Some(_), None) => return bad("a point of numerics.converge reports its convergence"),
        (Some(o), Some(c)) => (o, c),
    };
    if c.periods > opts.max_periods()
        || (!diverged && !c.periods.is_multiple_of(opts.block_periods()))
    {
        return bad("the periods are whole blocks within the cap");
    }
    if c.residual.is_some_and(|v| v < 0.0 || v.is_infinite()) {
        return bad("the residual is a non-negative number");
    }
    if c.converged && !c.residual.is_some_and(|v| v <= opts.tolerance) {
        return bad("a converged point's residual is at most the tolerance");
    }
    if !diverged && c.residual.is_none() {
        return bad("a point that ran its phase has a residual");
    }
    Ok(())
}

fn check_result(
    lease: &Lease,
    index: u64,
    r: &rotorsweep_kernel::PointResult,
) -> Result<(), (&'static str, String)> {
    use rotorsweep_kernel::Status;
    let p = lease.spec.point(index as usize);
    let keep = p.numerics.keep;
    let rows = r.poincare.x.len();
    let diverged = match r.status {
        Status::Ok => {
            if rows != keep {
                return Err((
                    "poincare",
                    format!("an ok point has keep = {keep} Poincare rows, not {rows}"),
                ));
            }
            false
        }
        Status::Diverged { period } => {
            if rows > keep {
                return Err((
                    "poincare",
                    format!("a diverged point has at most keep = {keep} rows, not {rows}"),
                ));
            }
            if period >= p.numerics.max_periods() {
                return Err((
                    "diverged_at_period",
                    "past the last period of the job".to_owned(),
                ));
            }
            true
        }
    };
    let arrays = [
        &r.poincare.x,
        &r.poincare.xdot,
        &r.poincare.y,
        &r.poincare.ydot,
    ];
    if arrays.iter().any(|a| a.iter().any(|v| !v.is_finite())) {
        return Err((
            "poincare",
            "Poincare rows hold finite numbers only".to_owned(),
        ));
    }
    if r.regime
        .best_period
        .is_some_and(|(p, _)| !(1..=rotorsweep_kernel::regime::MAX_PERIOD).contains(&p))
    {
        return Err((
            "regime.best_period",
            format!(
                "a best period is in 1..={}",
                rotorsweep_kernel::regime::MAX_PERIOD
            ),
        ));
    }
    if !(0.0..=1.0).contains(&r.rub_fraction) {
        return Err(("rub_fraction", "rub_fraction is in 0..=1".to_owned()));
    }
    check_convergence(&p.numerics, r, diverged)?;
    if diverged {
        if r.max_r.is_nan() || r.max_r < 0.0 {
            return Err(("max_r", "max_r is a non-negative number".to_owned()));
        }
        if r.lle.is_some() {
            return Err(("lle", "a diverged point has no LLE".to_owned()));
        }
    } else {
        let radius = p.numerics.divergence_radius;
        if !(r.max_r.is_finite() && (0.0..=radius).contains(&r.max_r)) {
            return Err((
                "max_r",
                format!("an ok point's max_r is finite and in 0..={radius}"),
            ));
        }
        match (p.lyapunov.is_some(), r.lle) {
            (true, Some(l)) if l.is_finite() => {}
            (true, _) => return Err(("lle", "the job asks for a finite LLE".to_owned())),
            (false, Some(_)) => return Err(("lle", "the job asks for no LLE".to_owned())),
            (false, None) => {}
        }
    }
    Ok(())
}
