//! How a pool of worker loops runs ([`PoolConfig`]): read by the pool that starts the loops
//! (crate::pool) and by each loop (crate::pipeline).

use std::time::Duration;

use rotorsweep_spec::Limits;

/// The work an adaptively sized lease holds ([`PoolConfig::lease_target`]): long next to a
/// lease's fixed costs (two store transactions; two round trips for a remote worker, a few
/// milliseconds), short enough that the last lease of a job, or the work a lost worker takes
/// with it, is seconds.
pub const LEASE_TARGET: Duration = Duration::from_secs(2);

/// How a pool of worker loops runs.
#[derive(Clone, Debug, PartialEq)]
pub struct PoolConfig {
    /// Concurrent worker loops. Each computes one batch at a time, and meanwhile holds at most
    /// one more lease prefetched and reports its previous batch: at most three leases per
    /// loop. One loop keeps a pool of compute threads busy ([`PoolConfig::compute_threads`]).
    /// 0 starts none.
    pub workers: usize,
    /// Points per lease: every lease asks for this many, or with
    /// [`PoolConfig::lease_target`] at most this many.
    pub batch_size: usize,
    /// `Some(t)`: size each lease to about `t` of work, measured per job (crate::sizer):
    /// from one point per compute thread (the first lease of a job) up to `batch_size`.
    /// `None`: every lease asks for `batch_size`.
    pub lease_target: Option<Duration>,
    /// The lease length the source grants; the loop renews every third of it while computing.
    pub lease_seconds: u64,
    /// Sleep between lease attempts when there is no work (or the source failed).
    pub poll_interval: Duration,
    /// Stop a loop once it has found no work for this long (None: run until shut down).
    /// A source that keeps failing counts as no work.
    pub exit_when_idle: Option<Duration>,
    /// Loop i leases as `{name}-{i}`.
    pub name: String,
    /// `Some(n)`: the loops share a pool of n compute threads, and each batch is spread over
    /// all of them (the server and the remote worker run one loop this way: it leases the next
    /// batch and reports the last one while the threads compute). `None`: each loop computes
    /// its batch on one blocking thread.
    pub compute_threads: Option<usize>,
    /// The nice value the compute threads of [`PoolConfig::compute_threads`] give themselves
    /// (Linux, where it is a per-thread attribute; 0 leaves them as they are). The server sets
    /// it so that its HTTP and database threads, which wake for a fraction of a millisecond
    /// per request, run at once instead of queueing behind cores full of kernel work.
    pub compute_nice: i32,
    /// The limits each leased point is checked against before it is computed (a point past one
    /// is reported as failed with the reason, never run): a lease may come from a server whose
    /// limits are not this worker's, and a point that cannot be computed must fail alone.
    pub limits: Limits,
}

impl Default for PoolConfig {
    /// One loop per core, batches of 16 (not adaptive), 60 s leases, 200 ms poll, no idle
    /// exit, name "worker", the default limits.
    fn default() -> Self {
        PoolConfig {
            workers: std::thread::available_parallelism().map_or(1, |n| n.get()),
            batch_size: 16,
            lease_target: None,
            lease_seconds: 60,
            poll_interval: Duration::from_millis(200),
            exit_when_idle: None,
            name: "worker".to_owned(),
            compute_threads: None,
            compute_nice: 0,
            limits: Limits::default(),
        }
    }
}
