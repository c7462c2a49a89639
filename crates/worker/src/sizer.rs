//! How many points to ask for: a lease that holds a few seconds of work.
//!
//! A lease's fixed costs (the lease and report calls, the store's write transactions, a round
//! trip for a remote worker) are paid once per lease, so a lease should be long next to them;
//! but the points of a lease are finished only when the whole lease is, so a lease of a slow
//! job (long Poincare windows, the LLE) must stay short, or the last lease of a job keeps its
//! owner waiting and a lost worker costs minutes of work. Jobs differ by orders of magnitude
//! (8 steps a period against 500, LLE or not), so the rate is measured per job: points per
//! second of wall time over the whole batch, as the pool computes it (every compute thread).
//!
//! A lease is asked for before the source says which job it will be of; the size is that of
//! the job of the latest lease granted (the queue gives the same job again until it runs out,
//! or another user's turn comes). A job never measured gets the smallest size, one point per
//! compute thread, so the first lease of an unknown job is short whatever it costs.
//!
//! A lease also holds at most a sixteenth of its job ([`JOB_SHARE`]), so that a job is spread
//! over the workers that ask for it, and that a worker stopped mid-job hands back little.
//!
//! Batch size never changes a result: the kernel computes each point bitwise the same in any
//! batch (crates/kernel's determinism tests), so sizing is free to follow the clock.

use std::collections::{HashMap, VecDeque};
use std::time::Duration;

/// The measured jobs remembered (the oldest is forgotten first): a worker of a busy lab sees
/// a handful of jobs at a time.
const JOBS_REMEMBERED: usize = 64;

/// A lease holds at most `1 / JOB_SHARE` of its job's points (never fewer than the minimum).
pub const JOB_SHARE: usize = 16;

/// A lease grows at most this many times larger than the previous one of its job: the first
/// batches are small and their rate is the noisiest (a few points, the threads' start-up in
/// their time).
const MAX_GROWTH: usize = 8;

/// What is known of one job.
#[derive(Clone, Copy, Debug)]
struct Measure {
    /// Points per second, smoothed; None until a batch of it has been computed.
    rate: Option<f64>,
    /// The size of its latest lease.
    last: usize,
    /// Its share cap, points ([`JOB_SHARE`]).
    cap: usize,
}

/// Sizes leases to hold about `target` of work; see the module docs.
#[derive(Clone, Debug)]
pub struct LeaseSizer {
    target: Duration,
    min: usize,
    max: usize,
    /// Job id -> its measure.
    jobs: HashMap<i64, Measure>,
    /// Job ids, oldest first, for forgetting.
    order: VecDeque<i64>,
    /// The job of the latest lease granted: the next lease is probably of it.
    latest: Option<i64>,
}

impl LeaseSizer {
    /// A sizer for leases of `target` work, at least `min` and at most `max` points (`min` is
    /// raised to 1 and `max` to `min`).
    pub fn new(target: Duration, min: usize, max: usize) -> LeaseSizer {
        let min = min.max(1);
        LeaseSizer {
            target,
            min,
            max: max.max(min),
            jobs: HashMap::new(),
            order: VecDeque::new(),
            latest: None,
        }
    }

    /// Points to ask for in the next lease.
    pub fn next_size(&self) -> usize {
        let Some(m) = self.latest.and_then(|j| self.jobs.get(&j)) else {
            return self.min;
        };
        let Some(rate) = m.rate else {
            return self.min;
        };
        let wanted = (rate * self.target.as_secs_f64()).round();
        // `as` saturates a huge or non-finite rate into range; the clamp does the rest.
        (wanted as usize)
            .min(m.last.saturating_mul(MAX_GROWTH))
            .min(m.cap)
            .clamp(self.min, self.max)
    }

    /// A lease of `points` points of `job`, a job of `job_points` points, was granted.
    pub fn granted(&mut self, job: i64, points: usize, job_points: usize) {
        self.latest = Some(job);
        match self.jobs.get_mut(&job) {
            Some(m) => m.last = points,
            None => {
                if self.order.len() >= JOBS_REMEMBERED {
                    if let Some(old) = self.order.pop_front() {
                        self.jobs.remove(&old);
                    }
                }
                self.order.push_back(job);
                let measure = Measure {
                    rate: None,
                    last: points,
                    cap: job_points.div_ceil(JOB_SHARE),
                };
                self.jobs.insert(job, measure);
            }
        }
    }

    /// A batch of `points` points of `job` took `elapsed` to compute.
    pub fn computed(&mut self, job: i64, points: usize, elapsed: Duration) {
        if points == 0 {
            return;
        }
        // A batch faster than the clock's grain counts as taking a microsecond.
        let rate = points as f64 / elapsed.as_secs_f64().max(1e-6);
        if let Some(m) = self.jobs.get_mut(&job) {
            // Half the old estimate, half the new: quick to follow a job whose points get
            // slower along its sweep (chaos costs what period-1 does, but the LLE and
            // divergence do not), without jumping on one odd batch.
            m.rate = Some(m.rate.map_or(rate, |old| 0.5 * old + 0.5 * rate));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_job_gets_the_smallest_lease() {
        let mut s = LeaseSizer::new(Duration::from_secs(2), 4, 1024);
        assert_eq!(s.next_size(), 4);
        s.granted(1, 4, 1 << 20);
        s.computed(1, 4, Duration::from_millis(1));
        assert!(s.next_size() > 4);
        // Another job's lease: unknown again until one of its batches is measured.
        s.granted(2, 16, 1 << 20);
        assert_eq!(s.next_size(), 4);
    }

    #[test]
    fn the_size_holds_the_target_and_stays_in_bounds() {
        let mut s = LeaseSizer::new(Duration::from_secs(2), 2, 1024);
        s.granted(7, 2, 1 << 20);
        // 100 points a second: 200 points in 2 s, but at most 8 times the last lease.
        s.computed(7, 100, Duration::from_secs(1));
        assert_eq!(s.next_size(), 16);
        s.granted(7, 16, 1 << 20);
        assert_eq!(s.next_size(), 128);
        s.granted(7, 128, 1 << 20);
        assert_eq!(s.next_size(), 200);
        // Slow points (one a minute): never below the minimum.
        let mut slow = LeaseSizer::new(Duration::from_secs(2), 2, 1024);
        slow.granted(1, 2, 1 << 20);
        slow.computed(1, 2, Duration::from_secs(120));
        assert_eq!(slow.next_size(), 2);
        // Very fast points: never above the maximum.
        let mut fast = LeaseSizer::new(Duration::from_secs(2), 2, 1024);
        fast.granted(1, 1000, 1 << 20);
        fast.computed(1, 1000, Duration::from_micros(10));
        assert_eq!(fast.next_size(), 1024);
    }

    #[test]
    fn a_lease_holds_at_most_a_share_of_its_job() {
        let mut s = LeaseSizer::new(Duration::from_secs(2), 2, 1024);
        s.granted(3, 2, 160);
        s.computed(3, 2, Duration::from_micros(1));
        assert_eq!(s.next_size(), 160 / JOB_SHARE);
        // A tiny job: the minimum, not a share of nothing.
        s.granted(4, 2, 3);
        s.computed(4, 2, Duration::from_micros(1));
        assert_eq!(s.next_size(), 2);
    }

    #[test]
    fn old_jobs_are_forgotten() {
        let mut s = LeaseSizer::new(Duration::from_secs(2), 1, 1024);
        for job in 0..(JOBS_REMEMBERED as i64 + 10) {
            s.granted(job, 1, 1 << 20);
            s.computed(job, 1, Duration::from_millis(1));
        }
        assert_eq!(s.jobs.len(), JOBS_REMEMBERED);
        assert!(!s.jobs.contains_key(&0));
    }
}
