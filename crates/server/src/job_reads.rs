//! The polling route's cache: the body of `GET /api/v1/jobs/{id}`, kept until a job changes.
//!
//! A poll is the server's most frequent request (a dashboard, a script waiting for `done`, a
//! thousand of them a second), and reading the job costs far more than answering: the SQL is
//! one row by its primary key, but a read through the store's pool is several hand-offs
//! between the async threads and the connection's own thread (perf, bench/polling.sh: the
//! wake-ups of those hand-offs are most of the route's time, SQLite itself a few percent).
//! So the answer is kept, and every change of a job made through this server marks the cache
//! stale: the job routes (pause, resume, cancel, retry, delete), the lease routes (lease,
//! complete, release) and the in-process pool's leases and reports (crates/server/src/pool.rs).
//! A change is one atomic increment, whatever job it touches; a read that raced a change is
//! not kept.
//!
//! What no hook sees (expired leases requeued inside another job's lease, a second process on
//! the same database) is caught by [`MAX_AGE`]: an answer is never older than that.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use axum::body::Bytes;

/// The oldest answer served from the cache.
pub(crate) const MAX_AGE: Duration = Duration::from_millis(250);

/// The most jobs kept; past it the cache is emptied (pollers watch a handful of jobs).
const CAPACITY: usize = 4096;

/// Job bodies by id, each with the generation it was read at; see the module docs.
#[derive(Debug, Default)]
pub(crate) struct JobReads {
    /// Bumped by every change of any job.
    generation: AtomicU64,
    /// Job id -> (generation read at, when, the JSON body).
    bodies: Mutex<HashMap<i64, (u64, Instant, Bytes)>>,
}

impl JobReads {
    /// Some job has changed (or is about to be): every kept answer is stale.
    pub(crate) fn changed(&self) {
        self.generation.fetch_add(1, Ordering::AcqRel);
    }

    /// The generation to hand to [`JobReads::keep`] for a read that starts now.
    pub(crate) fn generation(&self) -> u64 {
        self.generation.load(Ordering::Acquire)
    }

    /// The kept body of job `id`, if no job has changed since it was read and it is fresh.
    pub(crate) fn get(&self, id: i64) -> Option<Bytes> {
        let now = self.generation();
        let bodies = self.bodies.lock().expect("job reads lock");
        let (generation, at, body) = bodies.get(&id)?;
        (*generation == now && at.elapsed() < MAX_AGE).then(|| body.clone())
    }

    /// Keeps `body` of job `id`, read from the store after [`JobReads::generation`] returned
    /// `generation`; not if a change came since (the body may predate it).
    pub(crate) fn keep(&self, id: i64, generation: u64, body: Bytes) {
        let mut bodies = self.bodies.lock().expect("job reads lock");
        if self.generation() != generation {
            return;
        }
        if bodies.len() >= CAPACITY {
            bodies.clear();
        }
        bodies.insert(id, (generation, Instant::now(), body));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_change_makes_every_kept_body_stale() {
        let reads = JobReads::default();
        let g = reads.generation();
        reads.keep(1, g, Bytes::from_static(b"{}"));
        assert_eq!(reads.get(1).as_deref(), Some(&b"{}"[..]));
        assert_eq!(reads.get(2), None);
        reads.changed();
        assert_eq!(reads.get(1), None);
    }

    #[test]
    fn a_read_that_raced_a_change_is_not_kept() {
        let reads = JobReads::default();
        let g = reads.generation();
        // The job changed while its row was being read.
        reads.changed();
        reads.keep(1, g, Bytes::from_static(b"old"));
        assert_eq!(reads.get(1), None);
    }
}
