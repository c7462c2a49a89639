//! Spot checks of remote results (`serve --verify-fraction F`).
//!
//! Results are bitwise deterministic, so a result a remote worker reports can be checked by
//! computing it again: for a report over `POST /api/v1/leases/{token}/complete`, the server
//! recomputes the points [`chosen`] picks (about a fraction F of them, the same ones on every
//! run: the choice is a hash of the job id and the point index, not a random draw) with the
//! kernel on tokio's blocking threads, before the store's writer is taken, and compares them
//! with [`rotorsweep_store::results_bitwise_eq`]. One mismatch rejects the whole report: the
//! reporting token is disabled, every result it reported in that job is queued again, its
//! leases end (`Store::reject_holder`), the failure is counted in /metrics and written to the
//! audit log. The in-process workers' results are not checked: they are the server's own
//! computation.

use std::sync::atomic::{AtomicU64, Ordering};

use rotorsweep_lease::{Lease, PointOutcome};
use rotorsweep_spec::Limits;

/// The spot-check counters since the server started, as /metrics reports them.
#[derive(Debug, Default)]
pub struct VerifyCounters {
    /// Reported results recomputed and compared.
    checks: AtomicU64,
    /// Comparisons that differed (each rejected its report).
    failures: AtomicU64,
}

impl VerifyCounters {
    /// Results recomputed and compared since start.
    pub fn checks(&self) -> u64 {
        self.checks.load(Ordering::Relaxed)
    }

    /// Comparisons that differed since start.
    pub fn failures(&self) -> u64 {
        self.failures.load(Ordering::Relaxed)
    }

    pub(crate) fn add(&self, checks: u64, failures: u64) {
        self.checks.fetch_add(checks, Ordering::Relaxed);
        self.failures.fetch_add(failures, Ordering::Relaxed);
    }
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash of `x`.
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// Whether point `index` of job `job_id` is checked at `fraction`: a uniform value in [0, 1)
/// drawn from the (job, index) pair, below `fraction`. Seeded by the pair alone, so the same
/// points are checked in every run of the same database (a failure can be reproduced), and
/// 1 checks every point, 0 none.
pub fn chosen(job_id: i64, index: u64, fraction: f64) -> bool {
    let u = (mix(mix(job_id as u64) ^ index) >> 11) as f64 / (1u64 << 53) as f64;
    u < fraction
}

/// The first reported result that differs from the server's own computation of it, among the
/// points [`chosen`] at `fraction`, as (index, how many were compared up to and including it);
/// None and the number compared when all agree. Reported errors are not checked (they store
/// no result), nor points the server itself cannot compute within `limits` (its error is no
/// evidence against the worker). Blocks: call it on a blocking thread.
pub fn first_mismatch(
    lease: &Lease,
    outcomes: &[(u64, PointOutcome)],
    fraction: f64,
    limits: &Limits,
) -> (Option<u64>, u64) {
    let picked: Vec<u64> = outcomes
        .iter()
        .filter(|(i, o)| {
            matches!(o, PointOutcome::Computed(..)) && chosen(lease.job_id, *i, fraction)
        })
        .map(|(i, _)| *i)
        .collect();
    if picked.is_empty() {
        return (None, 0);
    }
    let again = Lease {
        indices: picked,
        ..lease.clone()
    };
    let ours = rotorsweep_worker::compute_lease_within(&again, None, limits);
    let mut compared = 0;
    for (index, mine) in ours {
        let PointOutcome::Computed(mine, _) = mine else {
            continue;
        };
        let Some((_, PointOutcome::Computed(theirs, _))) =
            outcomes.iter().find(|(i, _)| *i == index)
        else {
            continue;
        };
        compared += 1;
        if !rotorsweep_store::results_bitwise_eq(&mine, theirs) {
            return (Some(index), compared);
        }
    }
    (None, compared)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fraction_one_checks_every_point_and_zero_none() {
        for i in 0..10_000 {
            assert!(chosen(3, i, 1.0));
            assert!(!chosen(3, i, 0.0));
        }
    }

    #[test]
    fn a_fraction_checks_about_that_share_the_same_points_each_time() {
        let n = (0..100_000).filter(|&i| chosen(7, i, 0.1)).count();
        assert!((9_000..11_000).contains(&n), "{n} of 100000 at 0.1");
        let a: Vec<u64> = (0..1000).filter(|&i| chosen(7, i, 0.3)).collect();
        let b: Vec<u64> = (0..1000).filter(|&i| chosen(7, i, 0.3)).collect();
        assert_eq!(a, b);
        let other: Vec<u64> = (0..1000).filter(|&i| chosen(8, i, 0.3)).collect();
        assert_ne!(a, other, "another job checks other points");
    }
}
