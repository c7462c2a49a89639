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
//! computation. Nor are a continuation job's points: each starts from the state its chain
//! handed it, which a recomputation of the point alone does not have.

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
            // A chain point's result depends on the state its chain handed it, which this
            // recomputation (from the point's initial conditions) does not have; a diverged
            // chain point arrives as `Computed` (no end state), so the spec decides.
            matches!(o, PointOutcome::Computed(..))
                && lease.spec.chain_of(*i).is_none()
                && chosen(lease.job_id, *i, fraction)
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

    /// A lease of `spec`'s first `n` points as the server finds it by its token (no segments).
    fn lease_of(spec: &str, n: u64) -> Lease {
        Lease {
            token: "t".into(),
            job_id: 1,
            spec: std::sync::Arc::new(rotorsweep_spec::JobSpec::parse(spec).unwrap()),
            indices: (0..n).collect(),
            segments: Vec::new(),
            worker: "remote:w".into(),
            seconds: 60,
        }
    }

    /// Each point reported with its neighbour's result from rest: wrong for every point.
    fn shifted(lease: &Lease) -> Vec<(u64, PointOutcome)> {
        lease
            .indices
            .iter()
            .map(|&i| {
                let r = rotorsweep_kernel::compute_point(&lease.spec.point(i as usize + 1));
                (i, PointOutcome::Computed(r, std::time::Duration::ZERO))
            })
            .collect()
    }

    #[test]
    fn chain_points_are_never_recomputed_from_rest() {
        let numerics = r#""numerics": {"discard": 2, "keep": 4, "steps_per_period": 32}"#;
        let grid = lease_of(
            &format!(
                r#"{{{numerics}, "sweep": [{{"param": "s", "start": 1, "stop": 2, "step": 0.25}}]}}"#
            ),
            4,
        );
        // The same wrong report is caught on a grid job ...
        let (bad, compared) = first_mismatch(&grid, &shifted(&grid), 1.0, &Limits::default());
        assert_eq!((bad, compared), (Some(0), 1));
        // ... and not looked at on a continuation job (a diverged chain point comes as
        // `Computed`, without an end state, as these do).
        let chained = lease_of(
            &format!(
                r#"{{{numerics}, "sweep": [{{"param": "s", "start": 1, "stop": 2, "step": 0.25,
                    "continuation": "up"}}]}}"#
            ),
            4,
        );
        assert_eq!(
            first_mismatch(&chained, &shifted(&chained), 1.0, &Limits::default()),
            (None, 0)
        );
    }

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
