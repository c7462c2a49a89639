//! Spot checks of remote results (`serve --verify-fraction F`, `--verify-own-fraction F`).
//!
//! Results are bitwise deterministic, so a result a remote worker reports can be checked by
//! computing it again: for a report over `POST /api/v1/leases/{token}/complete`, the server
//! recomputes the points [`chosen`] picks (about a fraction F of them) with the kernel on
//! tokio's blocking threads, before the store's writer is taken, and compares them with
//! [`rotorsweep_store::results_bitwise_eq`]. F is `--verify-fraction` (default
//! [`crate::serve::DEFAULT_VERIFY_FRACTION`]) for a pool worker's results for another user's
//! job, and `--verify-own-fraction` (default 0) for the owner's own workers.
//!
//! The choice is keyed by a secret the server keeps in its database
//! ([`rotorsweep_store::Store::verify_secret`]): without it, no client can tell which of its
//! points will be checked, so a cheater who knows this code still cannot forge only the
//! unchecked ones. It is the same on every run of the same database (a failure can be
//! reproduced by whoever holds the database).
//!
//! A continuation job's point is checked by recomputing it from the state its chain handed
//! it: the end state its predecessor reported in the same report, or the stored one the
//! lease's segment started from; its end state is compared too. One mismatch rejects the
//! whole report: the reporting user's worker tokens are disabled, every unverified result of
//! theirs in every job (cached copies included) is queued again, their leases end
//! (`Store::reject_reporter`), the failure is counted in /metrics and written to the audit log.
//! The in-process workers' results are not checked: they are the server's own computation.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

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

/// Whether point `index` of job `job_id` is checked at `fraction`: a uniform value in [0, 1)
/// drawn from SHA-256 of the server's secret and the (job, index) pair, below `fraction`. A
/// fixed-length input under a secret prefix is a PRF here (no length extension applies to an
/// input whose length is fixed), so without the secret the draw is unpredictable. 1 checks
/// every point, 0 none.
pub fn chosen(secret: &[u8], job_id: i64, index: u64, fraction: f64) -> bool {
    use sha2::{Digest, Sha256};
    if fraction >= 1.0 {
        return true;
    }
    if fraction <= 0.0 {
        return false;
    }
    let mut h = Sha256::new();
    h.update(b"rotorsweep spot check 1\0");
    h.update((secret.len() as u64).to_le_bytes());
    h.update(secret);
    h.update(job_id.to_le_bytes());
    h.update(index.to_le_bytes());
    let digest = h.finalize();
    let mut first = [0u8; 8];
    first.copy_from_slice(&digest[..8]);
    let u = (u64::from_le_bytes(first) >> 11) as f64 / (1u64 << 53) as f64;
    u < fraction
}

/// What a spot check of one report found.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CheckOutcome {
    /// The first reported result that differs from the server's computation of it.
    pub mismatch: Option<u64>,
    /// The indices compared and found bitwise equal (up to the mismatch, if any).
    pub verified: Vec<u64>,
}

/// The predecessor of chain point `index` (None for a chain's first point or a point of no
/// chain).
pub fn chain_predecessor(lease: &Lease, index: u64) -> Option<u64> {
    let (chain, pos) = lease.spec.chain_of(index)?;
    lease.spec.chain_index(chain, pos.checked_sub(1)?)
}

/// The state chain point `index` starts from in this report: None (its own initial
/// conditions) for a chain's first point or after a diverged predecessor, its predecessor's
/// reported end state when the predecessor is in the report, else its predecessor's stored end
/// state (`stored`, read by the caller). The outer None: unknown (no check).
fn chain_start(
    lease: &Lease,
    outcomes: &[(u64, PointOutcome)],
    stored: &HashMap<u64, Option<Arc<[u8]>>>,
    index: u64,
) -> Option<Option<Arc<[u8]>>> {
    let Some(before) = chain_predecessor(lease, index) else {
        return Some(None);
    };
    match outcomes.iter().find(|(i, _)| *i == before).map(|(_, o)| o) {
        Some(PointOutcome::Continued(_, _, end)) => Some(end.as_deref().map(Arc::from)),
        Some(PointOutcome::Computed(..)) => Some(None),
        // A failed predecessor: its successor is not stored in this report anyway.
        Some(PointOutcome::Error(_)) => None,
        None => stored.get(&index).cloned(),
    }
}

/// A computed outcome as (result, end state); None for an error.
fn settled(o: &PointOutcome) -> Option<(&rotorsweep_kernel::PointResult, Option<&[u8]>)> {
    match o {
        PointOutcome::Computed(r, _) => Some((r, None)),
        PointOutcome::Continued(r, _, end) => Some((r, end.as_deref())),
        PointOutcome::Error(_) => None,
    }
}

/// Recomputes the points [`chosen`] at `fraction` (keyed by `secret`) among a report's
/// results and compares them bitwise, a chain point from the state its chain handed it (and
/// its end state with it: `stored_starts` holds, for a chain point whose predecessor is not in
/// the report, the state the predecessor stored). A reported error is checked only when it is in `final_errors` (it
/// would fail the point for good, its attempts used up): the server computes the point, and
/// a result where the worker claimed an error is a mismatch, so that no worker can fail a
/// colleague's point with an error of its choosing. Points the server itself cannot compute
/// within `limits` are no evidence against the worker. Blocks: call it on a blocking thread.
pub fn check_report(
    secret: &[u8],
    lease: &Lease,
    outcomes: &[(u64, PointOutcome)],
    fraction: f64,
    final_errors: &std::collections::HashSet<u64>,
    stored_starts: &HashMap<u64, Option<Arc<[u8]>>>,
    limits: &Limits,
) -> CheckOutcome {
    let mut out = CheckOutcome::default();
    for (index, theirs) in outcomes {
        let wanted = match theirs {
            PointOutcome::Error(_) => final_errors.contains(index),
            _ => chosen(secret, lease.job_id, *index, fraction),
        };
        if !wanted {
            continue;
        }
        let again = match lease.spec.chain_of(*index) {
            None => Lease {
                indices: vec![*index],
                segments: Vec::new(),
                ..lease.clone()
            },
            Some(_) => {
                let Some(start) = chain_start(lease, outcomes, stored_starts, *index) else {
                    continue;
                };
                Lease {
                    indices: vec![*index],
                    segments: vec![rotorsweep_lease::Segment {
                        indices: vec![*index],
                        start,
                    }],
                    ..lease.clone()
                }
            }
        };
        let Some((_, mine)) = rotorsweep_worker::compute_lease_within(&again, None, limits)
            .into_iter()
            .next()
        else {
            continue;
        };
        // A chain point that diverged comes as `Computed` (no end state); either form is
        // compared as (result, end state).
        let same = match (settled(&mine), settled(theirs)) {
            (Some((a, ea)), Some((b, eb))) => {
                rotorsweep_store::results_bitwise_eq(a, b) && ea == eb
            }
            // The server could not compute it either: the error is honest, or no evidence.
            (None, _) => continue,
            // The worker said it could not compute what the server just did.
            (Some(_), None) => false,
        };
        if !same {
            out.mismatch = Some(*index);
            return out;
        }
        out.verified.push(*index);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SECRET: &[u8] = b"0123456789abcdef0123456789abcdef";

    fn none() -> std::collections::HashSet<u64> {
        Default::default()
    }

    /// A lease of `spec`'s first `n` points as the server finds it by its token.
    fn lease_of(spec: &str, n: u64) -> Lease {
        let spec = std::sync::Arc::new(rotorsweep_spec::JobSpec::parse(spec).unwrap());
        // A continuation job's lease holds its chain from the start, as the store leases it.
        let segments = if spec.continuation().is_some() {
            vec![rotorsweep_lease::Segment {
                indices: (0..n).collect(),
                start: None,
            }]
        } else {
            Vec::new()
        };
        Lease {
            token: "t".into(),
            job_id: 1,
            spec,
            indices: (0..n).collect(),
            segments,
            worker: "remote:w".into(),
            seconds: 60,
        }
    }

    const NUMERICS: &str = r#""numerics": {"discard": 2, "keep": 4, "steps_per_period": 32}"#;

    #[test]
    fn an_honest_chain_is_verified_and_a_forged_chain_point_is_caught() {
        let chained = lease_of(
            &format!(
                r#"{{{NUMERICS}, "sweep": [{{"param": "s", "start": 1, "stop": 2, "step": 0.25,
                    "continuation": "up"}}]}}"#
            ),
            4,
        );
        let honest = rotorsweep_worker::compute_lease_within(&chained, None, &Limits::default());
        let ok = check_report(
            SECRET,
            &chained,
            &honest,
            1.0,
            &none(),
            &HashMap::new(),
            &Limits::default(),
        );
        assert_eq!(ok.mismatch, None);
        assert_eq!(ok.verified, vec![0, 1, 2, 3]);
        // The third point's end state altered in its last byte: the point itself is caught.
        let mut forged = honest.clone();
        if let PointOutcome::Continued(_, _, Some(end)) = &mut forged[2].1 {
            let last = end.len() - 1;
            end[last] ^= 1;
        } else {
            panic!("an ok chain point has an end state: {:?}", forged[2].1);
        }
        let caught = check_report(
            SECRET,
            &chained,
            &forged,
            1.0,
            &none(),
            &HashMap::new(),
            &Limits::default(),
        );
        assert_eq!(caught.mismatch, Some(2));
        // A chain point computed from rest instead of its predecessor's state is caught too.
        let mut from_rest = honest;
        let r = rotorsweep_kernel::compute_point(&chained.spec.point(3));
        from_rest[3].1 = match &from_rest[3].1 {
            PointOutcome::Continued(_, t, end) => PointOutcome::Continued(r, *t, end.clone()),
            other => panic!("{other:?}"),
        };
        let caught = check_report(
            SECRET,
            &chained,
            &from_rest,
            1.0,
            &none(),
            &HashMap::new(),
            &Limits::default(),
        );
        assert_eq!(caught.mismatch, Some(3));
    }

    #[test]
    fn a_grid_report_with_shifted_results_is_caught_at_its_first_point() {
        let grid = lease_of(
            &format!(
                r#"{{{NUMERICS}, "sweep": [{{"param": "s", "start": 1, "stop": 2, "step": 0.25}}]}}"#
            ),
            4,
        );
        let shifted: Vec<(u64, PointOutcome)> = grid
            .indices
            .iter()
            .map(|&i| {
                let r = rotorsweep_kernel::compute_point(&grid.spec.point(i as usize + 1));
                (i, PointOutcome::Computed(r, std::time::Duration::ZERO))
            })
            .collect();
        let out = check_report(
            SECRET,
            &grid,
            &shifted,
            1.0,
            &none(),
            &HashMap::new(),
            &Limits::default(),
        );
        assert_eq!((out.mismatch, out.verified), (Some(0), vec![]));
        assert_eq!(
            check_report(
                SECRET,
                &grid,
                &shifted,
                0.0,
                &none(),
                &HashMap::new(),
                &Limits::default()
            ),
            CheckOutcome::default()
        );
        // An error where the server computes a result is caught when it would fail the point,
        // and left alone otherwise (the store bounds errors a lease).
        let errors: Vec<(u64, PointOutcome)> = grid
            .indices
            .iter()
            .map(|&i| (i, PointOutcome::Error("boom".into())))
            .collect();
        let last: std::collections::HashSet<u64> = [2].into();
        let out = check_report(
            SECRET,
            &grid,
            &errors,
            0.0,
            &last,
            &HashMap::new(),
            &Limits::default(),
        );
        assert_eq!(out.mismatch, Some(2));
        let out = check_report(
            SECRET,
            &grid,
            &errors,
            1.0,
            &none(),
            &HashMap::new(),
            &Limits::default(),
        );
        assert_eq!(out, CheckOutcome::default());
    }

    #[test]
    fn fraction_one_checks_every_point_and_zero_none() {
        for i in 0..10_000 {
            assert!(chosen(SECRET, 3, i, 1.0));
            assert!(!chosen(SECRET, 3, i, 0.0));
        }
    }

    #[test]
    fn a_fraction_checks_about_that_share_and_the_choice_depends_on_the_secret() {
        let n = (0..100_000).filter(|&i| chosen(SECRET, 7, i, 0.1)).count();
        assert!((9_000..11_000).contains(&n), "{n} of 100000 at 0.1");
        let pick = |secret: &[u8], job| -> Vec<u64> {
            (0..1000).filter(|&i| chosen(secret, job, i, 0.3)).collect()
        };
        assert_eq!(
            pick(SECRET, 7),
            pick(SECRET, 7),
            "the same secret, the same choice"
        );
        assert_ne!(
            pick(SECRET, 7),
            pick(SECRET, 8),
            "another job checks other points"
        );
        let other = b"another secret of thirty-two byt";
        let (a, b) = (pick(SECRET, 7), pick(other, 7));
        assert_ne!(a, b, "another secret checks other points");
        // Without the secret the choices are about independent: the overlap is near 0.3 * 0.3.
        let both = a.iter().filter(|i| b.contains(i)).count();
        assert!(
            (40..140).contains(&both),
            "{both} of 1000 chosen under both secrets"
        );
    }
}
