//! Riding out a server that is away: which failures are worth another try, and how long to wait
//! before it.
//!
//! A cluster's workers outlive their server's restarts (an upgrade, a crash, a moved VM). A
//! worker that gave up at the first refused connection would leave its Slurm array task idle
//! until the idle timeout ends it; one that retried at a fixed pace would have hundreds of
//! workers knock on the restarting server in lockstep. So a failed call is tried again after a
//! delay that doubles up to a ceiling, each delay drawn at random from its upper half (the
//! "equal jitter" of the AWS architecture blog's analysis), until a time budget is used up;
//! only then does the caller see the error.

use std::time::Duration;

use rand::Rng;
use reqwest::StatusCode;

/// How a failed call is retried.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RetryPolicy {
    /// The first delay's ceiling; each further one doubles it.
    pub initial: Duration,
    /// The largest delay ceiling.
    pub max_delay: Duration,
    /// No new attempt starts once this much time has passed since the first failure.
    pub budget: Duration,
}

impl Default for RetryPolicy {
    /// 100 ms doubling to 5 s, for at most 5 minutes: long enough for a server restart or an
    /// upgrade, short enough that a worker whose server is gone for good leaves its Slurm
    /// task (through `--exit-when-idle`) within minutes.
    fn default() -> RetryPolicy {
        RetryPolicy {
            initial: Duration::from_millis(100),
            max_delay: Duration::from_secs(5),
            budget: Duration::from_secs(300),
        }
    }
}

impl RetryPolicy {
    /// The same policy with at most `budget` of retrying.
    pub fn with_budget(self, budget: Duration) -> RetryPolicy {
        RetryPolicy { budget, ..self }
    }

    /// The ceiling of the delay after failed attempt `attempt` (1-based): `initial * 2^(n-1)`,
    /// at most `max_delay`.
    pub fn ceiling(&self, attempt: u32) -> Duration {
        let doubled = self
            .initial
            .saturating_mul(1u32 << attempt.saturating_sub(1).min(20));
        doubled.min(self.max_delay)
    }

    /// The delay after failed attempt `attempt`: uniform in the upper half of its ceiling, so
    /// that workers that failed together spread out, and none retries at once.
    pub fn delay(&self, attempt: u32) -> Duration {
        let ceiling = self.ceiling(attempt);
        let half = ceiling / 2;
        half + rand::thread_rng().gen_range(Duration::ZERO..=half)
    }
}

/// Whether an answer's status says "try again later" rather than "this request is wrong": the
/// server's own faults (5xx), and 408/429.
pub fn retryable_status(status: StatusCode) -> bool {
    status.is_server_error()
        || status == StatusCode::REQUEST_TIMEOUT
        || status == StatusCode::TOO_MANY_REQUESTS
}

/// Whether a transport error may go away by itself: a refused or reset connection, a timeout,
/// a body cut short. A request that could not even be built cannot.
pub fn retryable_error(e: &reqwest::Error) -> bool {
    !e.is_builder() && !e.is_redirect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_double_up_to_the_ceiling_and_stay_in_its_upper_half() {
        let p = RetryPolicy::default();
        assert_eq!(p.ceiling(1), Duration::from_millis(100));
        assert_eq!(p.ceiling(2), Duration::from_millis(200));
        assert_eq!(p.ceiling(6), Duration::from_millis(3200));
        assert_eq!(p.ceiling(7), Duration::from_secs(5));
        assert_eq!(p.ceiling(1000), Duration::from_secs(5));
        for attempt in 1..12 {
            let c = p.ceiling(attempt);
            for _ in 0..50 {
                let d = p.delay(attempt);
                assert!(
                    d >= c / 2 && d <= c,
                    "attempt {attempt}: {d:?} outside {c:?}"
                );
            }
        }
    }

    #[test]
    fn jitter_spreads_workers_that_failed_together() {
        let p = RetryPolicy::default();
        let delays: std::collections::BTreeSet<Duration> = (0..20).map(|_| p.delay(8)).collect();
        assert!(delays.len() > 10, "{delays:?}");
    }

    #[test]
    fn only_the_servers_own_faults_and_throttling_are_retried() {
        assert!(retryable_status(StatusCode::INTERNAL_SERVER_ERROR));
        assert!(retryable_status(StatusCode::BAD_GATEWAY));
        assert!(retryable_status(StatusCode::SERVICE_UNAVAILABLE));
        assert!(retryable_status(StatusCode::TOO_MANY_REQUESTS));
        assert!(!retryable_status(StatusCode::BAD_REQUEST));
        assert!(!retryable_status(StatusCode::UNAUTHORIZED));
        assert!(!retryable_status(StatusCode::NOT_FOUND));
    }
}
