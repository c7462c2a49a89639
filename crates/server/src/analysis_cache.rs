//! The analysis routes' cache: an answer of `/attractors`, `/basins`, `/boundaries` or
//! `/branches`, kept per job state.
//!
//! An analysis reads every finished point of its job and may compare each with hundreds of
//! attractors (seconds of a core, within its cost model), while a dashboard asks for it again
//! at every visit of a finished job. The answer depends only on the job's finished points, and
//! every change of those changes one of the job's counters: a stored result takes the next
//! `result_seq` (which never goes back), a failure counts in `failed`, a result sent back to
//! the queue (a spot check) leaves `done`, a retry empties `failed`, a refinement round grows
//! `total`; job ids are never reused. So an answer is kept under the job, the route and those
//! four counters, and served again while they are the same.
//!
//! Bounded: at most [`CAPACITY`] answers and [`BUDGET_BYTES`] of them, the oldest dropped
//! first; an answer above [`MAX_ANSWER_BYTES`] is not kept.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use axum::body::Bytes;
use rotorsweep_explore::cost::Analysis;
use rotorsweep_store::JobInfo;

/// The most answers kept.
pub(crate) const CAPACITY: usize = 64;
/// The most bytes of answers kept.
pub(crate) const BUDGET_BYTES: usize = 64 << 20;
/// The largest answer kept.
pub(crate) const MAX_ANSWER_BYTES: usize = 16 << 20;

/// What an answer depends on: the job, the route, and the job's counters of finished points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct AnalysisKey {
    job: i64,
    analysis: Analysis,
    result_seq: u64,
    done: u64,
    failed: u64,
    total: u64,
}

impl AnalysisKey {
    /// The key of `analysis` of `job` as it stands.
    pub(crate) fn of(job: &JobInfo, analysis: Analysis) -> AnalysisKey {
        AnalysisKey {
            job: job.id,
            analysis,
            result_seq: job.result_seq,
            done: job.progress.done,
            failed: job.progress.failed,
            total: job.progress.total,
        }
    }
}

#[derive(Debug, Default)]
struct Kept {
    answers: HashMap<AnalysisKey, Bytes>,
    /// Keys in the order they were kept (oldest first).
    order: VecDeque<AnalysisKey>,
    bytes: usize,
}

/// Answers by job state (module docs), with hit and miss counters for /metrics.
#[derive(Debug, Default)]
pub(crate) struct AnalysisCache {
    kept: Mutex<Kept>,
    hits: AtomicU64,
    misses: AtomicU64,
}

impl AnalysisCache {
    /// The kept answer for `key`, counted as a hit; else a miss.
    pub(crate) fn get(&self, key: &AnalysisKey) -> Option<Bytes> {
        let found = self
            .kept
            .lock()
            .expect("analysis cache lock")
            .answers
            .get(key)
            .cloned();
        let counter = if found.is_some() {
            &self.hits
        } else {
            &self.misses
        };
        counter.fetch_add(1, Ordering::Relaxed);
        found
    }

    /// Keeps `answer` under `key`, dropping the oldest answers to stay within the bounds.
    pub(crate) fn keep(&self, key: AnalysisKey, answer: Bytes) {
        if answer.len() > MAX_ANSWER_BYTES {
            return;
        }
        let mut kept = self.kept.lock().expect("analysis cache lock");
        if kept.answers.contains_key(&key) {
            return;
        }
        while kept.order.len() >= CAPACITY || kept.bytes + answer.len() > BUDGET_BYTES {
            let Some(old) = kept.order.pop_front() else {
                break;
            };
            if let Some(b) = kept.answers.remove(&old) {
                kept.bytes -= b.len();
            }
        }
        kept.bytes += answer.len();
        kept.order.push_back(key);
        kept.answers.insert(key, answer);
    }

    /// Answers served from the cache since start.
    pub(crate) fn hits(&self) -> u64 {
        self.hits.load(Ordering::Relaxed)
    }

    /// Answers computed since start (not found in the cache).
    pub(crate) fn misses(&self) -> u64 {
        self.misses.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(job: i64, seq: u64) -> AnalysisKey {
        AnalysisKey {
            job,
            analysis: Analysis::Attractors,
            result_seq: seq,
            done: seq,
            failed: 0,
            total: 10,
        }
    }

    #[test]
    fn answers_are_kept_by_job_state_within_the_bounds() {
        let cache = AnalysisCache::default();
        cache.keep(key(1, 3), Bytes::from_static(b"three"));
        assert_eq!(cache.get(&key(1, 3)).as_deref(), Some(&b"three"[..]));
        assert_eq!(
            cache.get(&key(1, 4)),
            None,
            "another state is another answer"
        );
        assert_eq!((cache.hits(), cache.misses()), (1, 1));
        for j in 0..CAPACITY as i64 {
            cache.keep(key(100 + j, 0), Bytes::from_static(b"x"));
        }
        assert_eq!(cache.get(&key(1, 3)), None, "the oldest went first");
        let kept = cache.kept.lock().unwrap();
        assert_eq!(kept.answers.len(), CAPACITY);
        assert_eq!(kept.bytes, CAPACITY);
        drop(kept);
        cache.keep(key(2, 0), Bytes::from(vec![0u8; MAX_ANSWER_BYTES + 1]));
        assert_eq!(cache.get(&key(2, 0)), None, "too large to keep");
        for j in 0..5 {
            cache.keep(key(200 + j, 0), Bytes::from(vec![0u8; MAX_ANSWER_BYTES]));
        }
        assert!(cache.kept.lock().unwrap().bytes <= BUDGET_BYTES);
    }
}
