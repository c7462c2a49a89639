//! What every handler shares: the store, the limits, the compute-time counters of the in-process
//! worker pool, and the permits that bound on-demand recomputation.

use std::sync::Arc;
use std::time::Duration;

use rotorsweep_spec::Limits;
use rotorsweep_store::{Quota, Store};

use crate::analysis_cache::AnalysisCache;
use crate::auth_cache::{AuthCache, RateLimit};
use crate::job_reads::JobReads;
use crate::verify::VerifyCounters;
use tokio::sync::{watch, Semaphore};

/// Counters of the in-process worker pool, as /metrics reports them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ComputeStats {
    /// In-process workers.
    pub workers: usize,
    /// Points they computed with a result (ok or diverged) since the server started.
    pub points: u64,
    /// Compute time of those points, summed.
    pub compute_time: Duration,
    /// Batches they computed.
    pub batches: u64,
}

/// A source of [`ComputeStats`] (the worker pool's handle, or nothing when there is no pool).
pub type StatsFn = Arc<dyn Fn() -> ComputeStats + Send + Sync>;

/// The state of the service: cheap to clone (one `Arc`).
#[derive(Clone)]
pub struct AppState {
    inner: Arc<Inner>,
}

#[derive(Clone)]
struct Inner {
    /// The database.
    store: Store,
    /// The limits of a job, a point and an on-demand computation (`--max-points` and the
    /// other `--max-*` flags of `serve`).
    limits: Limits,
    /// The default lease length for remote workers (`--lease-seconds`).
    lease_seconds: u64,
    /// The longest wait of a long-polling lease request, seconds (`--max-lease-wait`).
    max_lease_wait: u64,
    /// The pool's counters for /metrics.
    stats: StatsFn,
    /// Bounds trajectories and spectra computed at once, so that a burst of detail requests
    /// queues instead of taking every blocking thread (and all memory) at once.
    detail_permits: Arc<Semaphore>,
    /// `serve --public-read`: read routes answer without a token.
    public_read: bool,
    /// Per-user limits on submissions.
    quota: Quota,
    /// The per-token request rate limit (None: unlimited).
    rate_limit: Option<RateLimit>,
    /// The per-user request rate limit, over all of a user's tokens (None: unlimited).
    user_rate_limit: Option<RateLimit>,
    /// The per-address request rate limit of anonymous readers (None: unlimited).
    anon_rate_limit: Option<RateLimit>,
    /// The most active tokens a member may hold when creating one over HTTP (None: no cap).
    max_tokens_per_user: Option<u64>,
    /// Verified tokens, rate buckets, last-use writes (shared by the clones of the state).
    auth: Arc<AuthCache>,
    /// Bounds the report bodies read at once, in MiB of their lease's bound, so that memory
    /// stays flat under many concurrent large reports (they queue instead).
    report_budget: Arc<Semaphore>,
    /// `serve --verify-fraction`: the share of a pool worker's results for another user's job
    /// that is recomputed and compared (0: none).
    verify_fraction: f64,
    /// `serve --verify-own-fraction`: the same for a user's own workers on their own jobs.
    verify_own_fraction: f64,
    /// What the spot checks found since start (shared by the clones of the state).
    verify: Arc<VerifyCounters>,
    /// The kept answers of the polling route (none kept unless the state was given the
    /// database's file, `with_job_reads`).
    job_reads: Arc<JobReads>,
    /// The kept answers of the analysis routes, per job state (crate::analysis_cache).
    analysis_cache: Arc<AnalysisCache>,
    /// Turns true when the server stops (`with_shutdown`); a long-polling lease request ends
    /// then, so that it does not hold the graceful shutdown up. None: never.
    shutdown: Option<watch::Receiver<bool>>,
}

/// A share in 0..=1: values outside are clamped, NaN is 0.
fn clamp_fraction(fraction: f64) -> f64 {
    if fraction.is_nan() {
        0.0
    } else {
        fraction.clamp(0.0, 1.0)
    }
}

/// The report bodies the server holds at once, MiB (see `report_budget`).
pub(crate) const REPORT_BUDGET_MIB: u32 = 512;

impl std::fmt::Debug for AppState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AppState")
            .field("store", &self.inner.store)
            .field("limits", &self.inner.limits)
            .finish_non_exhaustive()
    }
}

impl AppState {
    /// A state over `store` with a limit of `max_points` per job, 60 s leases for remote
    /// workers, and no worker pool (its counters read zero until [`AppState::with_stats`]).
    pub fn new(store: Store, max_points: usize) -> AppState {
        let permits = std::thread::available_parallelism().map_or(2, |n| n.get());
        AppState {
            inner: Arc::new(Inner {
                store,
                limits: Limits::with_max_points(max_points),
                lease_seconds: 60,
                max_lease_wait: rotorsweep_lease::wire::MAX_LEASE_WAIT_SECONDS,
                stats: Arc::new(ComputeStats::default),
                detail_permits: Arc::new(Semaphore::new(permits)),
                public_read: false,
                quota: Quota::default(),
                rate_limit: None,
                user_rate_limit: None,
                anon_rate_limit: None,
                max_tokens_per_user: None,
                auth: Arc::new(AuthCache::default()),
                report_budget: Arc::new(Semaphore::new(REPORT_BUDGET_MIB as usize)),
                verify_fraction: 0.0,
                verify_own_fraction: 0.0,
                verify: Arc::new(VerifyCounters::default()),
                job_reads: Arc::new(JobReads::default()),
                analysis_cache: Arc::new(AnalysisCache::default()),
                shutdown: None,
            }),
        }
    }

    /// The state with `f` applied (a copy if it is already shared).
    fn map(mut self, f: impl FnOnce(&mut Inner)) -> AppState {
        f(Arc::make_mut(&mut self.inner));
        self
    }

    /// The same state, holding a long-polling lease request at most `seconds` (a request
    /// asking for longer is clamped).
    pub fn with_max_lease_wait(self, seconds: u64) -> AppState {
        self.map(|i| i.max_lease_wait = seconds)
    }

    /// The longest wait of a long-polling lease request, seconds.
    pub fn max_lease_wait(&self) -> u64 {
        self.inner.max_lease_wait
    }

    /// The same state, ending its long polls when `stop` turns true (the server's shutdown).
    pub fn with_shutdown(self, stop: watch::Receiver<bool>) -> AppState {
        self.map(|i| i.shutdown = Some(stop))
    }

    /// Resolves once the server is stopping; never without [`AppState::with_shutdown`].
    pub(crate) async fn stopping(&self) {
        match self.inner.shutdown.clone() {
            Some(mut stop) => {
                if stop.wait_for(|s| *s).await.is_err() {
                    std::future::pending::<()>().await;
                }
            }
            None => std::future::pending::<()>().await,
        }
    }

    /// The same state with every limit of `limits` (its `max_points` included).
    pub fn with_limits(self, limits: Limits) -> AppState {
        self.map(|i| i.limits = limits)
    }

    /// The same state, its /metrics reading the pool counters from `stats`.
    pub fn with_stats(self, stats: StatsFn) -> AppState {
        self.map(|i| i.stats = stats)
    }

    /// The same state, granting remote workers leases of `lease_seconds` unless they ask for
    /// another length.
    pub fn with_lease_seconds(self, lease_seconds: u64) -> AppState {
        self.map(|i| i.lease_seconds = lease_seconds)
    }

    /// The same state, letting anyone read (GET routes of class `read`) without a token.
    pub fn with_public_read(self, public_read: bool) -> AppState {
        self.map(|i| i.public_read = public_read)
    }

    /// The same state, with per-user limits on what a submission may add.
    pub fn with_quota(self, quota: Quota) -> AppState {
        self.map(|i| i.quota = quota)
    }

    /// The same state, with a per-token request rate limit (None: unlimited).
    pub fn with_rate_limit(self, limit: Option<RateLimit>) -> AppState {
        self.map(|i| i.rate_limit = limit)
    }

    /// The same state, with a per-user request rate limit over all of a user's tokens, and one
    /// per address for anonymous readers (None: unlimited).
    pub fn with_caller_rate_limits(
        self,
        user: Option<RateLimit>,
        anonymous: Option<RateLimit>,
    ) -> AppState {
        self.map(|i| {
            i.user_rate_limit = user;
            i.anon_rate_limit = anonymous;
        })
    }

    /// The same state, capping the active tokens a member may hold (None: no cap).
    pub fn with_max_tokens_per_user(self, max: Option<u64>) -> AppState {
        self.map(|i| i.max_tokens_per_user = max)
    }

    /// The per-user rate limit.
    pub fn user_rate_limit(&self) -> Option<RateLimit> {
        self.inner.user_rate_limit
    }

    /// The per-address rate limit of anonymous readers.
    pub fn anon_rate_limit(&self) -> Option<RateLimit> {
        self.inner.anon_rate_limit
    }

    /// The cap on a member's active tokens.
    pub fn max_tokens_per_user(&self) -> Option<u64> {
        self.inner.max_tokens_per_user
    }

    /// The same state, recomputing about `fraction` (0..=1; values outside are clamped, NaN is
    /// 0) of the results pool workers report for other users' jobs, chosen by a keyed hash of
    /// job and index (`crate::verify::chosen`).
    pub fn with_verify_fraction(self, fraction: f64) -> AppState {
        let fraction = clamp_fraction(fraction);
        self.map(|i| i.verify_fraction = fraction)
    }

    /// The same state, recomputing about `fraction` of the results a user's own remote workers
    /// report for that user's jobs.
    pub fn with_verify_own_fraction(self, fraction: f64) -> AppState {
        let fraction = clamp_fraction(fraction);
        self.map(|i| i.verify_own_fraction = fraction)
    }

    /// The share of pool workers' results for others' jobs that is recomputed.
    pub fn verify_fraction(&self) -> f64 {
        self.inner.verify_fraction
    }

    /// The share of the owner's own remote workers' results that is recomputed.
    pub fn verify_own_fraction(&self) -> f64 {
        self.inner.verify_own_fraction
    }

    /// The spot-check counters.
    pub fn verify_counters(&self) -> &VerifyCounters {
        &self.inner.verify
    }

    /// Whether read routes answer without a token.
    pub fn public_read(&self) -> bool {
        self.inner.public_read
    }

    /// The per-user limits.
    pub fn quota(&self) -> Quota {
        self.inner.quota
    }

    /// The per-token rate limit.
    pub fn rate_limit(&self) -> Option<RateLimit> {
        self.inner.rate_limit
    }

    pub(crate) fn auth_cache(&self) -> &AuthCache {
        &self.inner.auth
    }

    /// The polling route's cache (crate::job_reads).
    pub(crate) fn job_reads(&self) -> &Arc<JobReads> {
        &self.inner.job_reads
    }

    /// The analysis routes' cache (crate::analysis_cache).
    pub(crate) fn analysis_cache(&self) -> &AnalysisCache {
        &self.inner.analysis_cache
    }

    /// The same state with `reads` as the polling route's cache.
    pub(crate) fn with_job_reads(self, reads: JobReads) -> AppState {
        let reads = Arc::new(reads);
        self.map(|i| i.job_reads = reads)
    }

    /// The store.
    pub fn store(&self) -> &Store {
        &self.inner.store
    }

    /// The point limit per job.
    pub fn max_points(&self) -> usize {
        self.inner.limits.max_points
    }

    /// Every limit.
    pub fn limits(&self) -> &Limits {
        &self.inner.limits
    }

    /// The default lease length of remote workers, seconds.
    pub fn lease_seconds(&self) -> u64 {
        self.inner.lease_seconds
    }

    /// The pool's counters now.
    pub fn compute_stats(&self) -> ComputeStats {
        (self.inner.stats)()
    }

    /// The MiB permits of report bodies in memory.
    pub(crate) fn report_budget(&self) -> &Semaphore {
        &self.inner.report_budget
    }

    /// The permits for on-demand recomputation (owned, so that a computation carries its
    /// permit to the thread that runs it and frees it only when it ends).
    pub(crate) fn detail_permits(&self) -> Arc<Semaphore> {
        self.inner.detail_permits.clone()
    }
}
