//! Computing a lease: the kernel's batch entry point (or, for a continuation job, its chain
//! segments one by one in order), with panics turned into per-point errors.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use rotorsweep_kernel::{
    compute_batch, compute_chain, compute_points_parallel, ContinuationState, PointParams,
    PointResult,
};
use rotorsweep_lease::{Lease, PointOutcome, Segment};
use rotorsweep_spec::Limits;

/// The text of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_owned()
    }
}

/// One point alone, its panic caught.
fn compute_one(p: &PointParams) -> Result<(PointResult, Duration), String> {
    let t = Instant::now();
    match catch_unwind(AssertUnwindSafe(|| compute_batch(std::slice::from_ref(p)))) {
        Ok(mut r) if r.len() == 1 => Ok((r.remove(0), t.elapsed())),
        Ok(r) => Err(format!("kernel returned {} results for 1 point", r.len())),
        Err(payload) => Err(format!("panicked: {}", panic_message(&*payload))),
    }
}

/// The parameters of point `i` of the lease's job, checked against `limits`; an index the
/// spec does not have, a panic expanding it or a point past a limit is the point's error.
fn point_params(lease: &Lease, i: u64, limits: &Limits) -> Result<PointParams, String> {
    let spec = &lease.spec;
    // A stored spec was validated, but a lease can come from elsewhere: expansion panics are
    // the points' errors too.
    // max_index: a refine job's rounds add lattice points beyond the grid's count.
    let count = catch_unwind(AssertUnwindSafe(|| spec.max_index()))
        .map_err(|p| format!("panicked expanding the spec: {}", panic_message(&*p)))?;
    let count = usize::try_from(count).unwrap_or(usize::MAX);
    let index = usize::try_from(i)
        .ok()
        .filter(|&i| i < count)
        .ok_or_else(|| format!("point index {i} out of range: the job has {count} points"))?;
    let p = catch_unwind(AssertUnwindSafe(|| spec.point(index)))
        .map_err(|p| format!("panicked expanding the spec: {}", panic_message(&*p)))?;
    limits
        .check_point(&p)
        .map_err(|e| format!("refused by the worker's limits: {e}"))?;
    Ok(p)
}

/// One chain segment in order (`compute_chain` from its start state): one outcome per point,
/// each with the state it ended in. Anything that stops the chain (a point's parameters, a
/// start state that does not decode or is of other numerics, a panic) fails every point of
/// the segment with the message: a later point cannot be computed without its predecessor.
fn compute_segment(lease: &Lease, segment: &Segment, limits: &Limits) -> Vec<(u64, PointOutcome)> {
    let run = || -> Result<Vec<(PointResult, Option<ContinuationState>)>, String> {
        let params = segment
            .indices
            .iter()
            .map(|&i| point_params(lease, i, limits))
            .collect::<Result<Vec<_>, _>>()?;
        let start = match &segment.start {
            Some(bytes) => Some(
                ContinuationState::from_bytes(bytes)
                    .map_err(|e| format!("segment start state refused: {e}"))?,
            ),
            None => None,
        };
        let chain = catch_unwind(AssertUnwindSafe(|| compute_chain(&params, start.as_ref())))
            .map_err(|p| format!("panicked: {}", panic_message(&*p)))?
            .map_err(|e| format!("segment start state refused: {e}"))?;
        if chain.len() != params.len() {
            return Err(format!(
                "kernel returned {} results for a segment of {} points",
                chain.len(),
                params.len()
            ));
        }
        Ok(chain)
    };
    let t = Instant::now();
    match run() {
        Ok(chain) => {
            let share = t.elapsed() / u32::try_from(chain.len().max(1)).unwrap_or(u32::MAX);
            segment
                .indices
                .iter()
                .zip(chain)
                .map(|(&i, (r, end))| {
                    (
                        i,
                        PointOutcome::Continued(r, share, end.map(|s| s.to_bytes())),
                    )
                })
                .collect()
        }
        Err(message) => segment
            .indices
            .iter()
            .map(|&i| (i, PointOutcome::Error(message.clone())))
            .collect(),
    }
}

/// A continuation lease: its segments in parallel on `threads` (each in order on one thread),
/// the outcomes in the lease's index order. A leased index no segment names is its error.
fn compute_segments(
    lease: &Lease,
    threads: Option<&rayon::ThreadPool>,
    limits: &Limits,
) -> Vec<(u64, PointOutcome)> {
    let all = |segments: &[Segment]| -> Vec<Vec<(u64, PointOutcome)>> {
        segments
            .par_iter()
            .map(|s| compute_segment(lease, s, limits))
            .collect()
    };
    let per_segment = match threads {
        Some(pool) => pool.install(|| all(&lease.segments)),
        None => lease
            .segments
            .iter()
            .map(|s| compute_segment(lease, s, limits))
            .collect(),
    };
    let mut by_index: std::collections::HashMap<u64, PointOutcome> =
        per_segment.into_iter().flatten().collect();
    lease
        .indices
        .iter()
        .map(|&i| {
            let outcome = by_index.remove(&i).unwrap_or_else(|| {
                PointOutcome::Error(format!("point {i} is in no segment of its lease"))
            });
            (i, outcome)
        })
        .collect()
}

/// Computes every point of a lease, blocking the calling thread (call it on a blocking thread
/// or a rayon pool, never on an async runtime's thread).
///
/// The whole batch goes to `rotorsweep_kernel::compute_batch` (so SIMD lanes are used); each
/// point's time is its share of the batch's time. If the batch panics, every point is
/// computed alone, so one bad point becomes one [`PointOutcome::Error`] ("panicked: ...")
/// and its neighbours still get their results. An index the spec does not have is an error
/// for that point too. The result is one outcome per leased index, in the lease's order.
pub fn compute_lease(lease: &Lease) -> Vec<(u64, PointOutcome)> {
    compute_lease_on(lease, None)
}

/// [`compute_lease`], with the batch spread over the threads of `threads` when given
/// (`rotorsweep_kernel::compute_points_parallel`, which keeps every thread's SIMD lanes full and
/// balances the batch's tail between them). The results are bitwise the same either way.
pub fn compute_lease_on(
    lease: &Lease,
    threads: Option<&rayon::ThreadPool>,
) -> Vec<(u64, PointOutcome)> {
    compute_lease_within(lease, threads, &Limits::default())
}

/// [`compute_lease_on`], each point first checked against `limits` (the kernel's cost model):
/// a point past one is that point's [`PointOutcome::Error`] ("refused: ..."), never computed,
/// so that a lease from a server with looser limits (or a spec stored before they existed)
/// cannot make this process allocate what it does not have.
pub fn compute_lease_within(
    lease: &Lease,
    threads: Option<&rayon::ThreadPool>,
    limits: &Limits,
) -> Vec<(u64, PointOutcome)> {
    if !lease.segments.is_empty() {
        return compute_segments(lease, threads, limits);
    }
    let params: Vec<Result<PointParams, String>> = lease
        .indices
        .iter()
        .map(|&i| point_params(lease, i, limits))
        .collect();
    let good: Vec<PointParams> = params
        .iter()
        .filter_map(|p| p.as_ref().ok().copied())
        .collect();

    let t = Instant::now();
    let batch = catch_unwind(AssertUnwindSafe(|| match threads {
        Some(pool) => pool.install(|| compute_points_parallel(&good)),
        None => compute_batch(&good),
    }));
    let mut computed: Vec<Result<(PointResult, Duration), String>> = match batch {
        Ok(results) if results.len() == good.len() => {
            let share = t.elapsed() / u32::try_from(good.len().max(1)).unwrap_or(u32::MAX);
            results.into_iter().map(|r| Ok((r, share))).collect()
        }
        // The batch panicked (or misbehaved): find the point at fault by computing each alone.
        _ => good.iter().map(compute_one).collect(),
    };
    // Taken from the back below.
    computed.reverse();

    lease
        .indices
        .iter()
        .zip(params)
        .map(|(&i, p)| {
            let outcome = match p {
                Err(message) => PointOutcome::Error(message),
                Ok(_) => match computed.pop().expect("one result per good point") {
                    Ok((r, t)) => PointOutcome::Computed(r, t),
                    Err(message) => PointOutcome::Error(message),
                },
            };
            (i, outcome)
        })
        .collect()
}
