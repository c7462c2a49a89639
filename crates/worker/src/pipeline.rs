//! The worker loop, a pipeline that never lets the compute threads wait on the source.
//!
//! While a batch computes (on a blocking thread, spread over the pool's compute threads), the
//! loop's task, which only waits, does everything else:
//!
//! 1. it renews the batch's lease every third of its length;
//! 2. it leases the next batch (at most one prefetched lease), sized by crate::sizer from the
//!    points per second measured so far, and renews that one too while it waits;
//! 3. the previous batch's report runs as a task of its own (at most one report in flight: a
//!    batch that ends while the previous report is still out waits for it, so a slow source
//!    slows the loop down rather than piling up reports).
//!
//! When a batch ends, the next starts at once with the prefetched lease. A loop so holds at
//! most three leases: the one it reports, the one it computes, the one it prefetched.
//!
//! Stopping: the prefetched lease is released the moment the stop is asked for (a lease call
//! still under way is awaited and its lease released as soon as it arrives); the batch in hand
//! is computed to the end and reported; the loop ends when its last report is in.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use rotorsweep_lease::{Lease, PointOutcome, WorkSource};
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tokio::time::Instant;

use crate::compute::compute_lease_within;
use crate::config::PoolConfig;
use crate::sizer::LeaseSizer;
use crate::stats::Counters;

/// What one loop works with.
struct Loop {
    source: Arc<dyn WorkSource>,
    name: String,
    cfg: Arc<PoolConfig>,
    threads: Option<Arc<rayon::ThreadPool>>,
    counters: Arc<Counters>,
    /// None: every lease asks for `cfg.batch_size`.
    sizer: Option<LeaseSizer>,
}

impl Loop {
    /// Points to ask for in the next lease.
    fn next_size(&self) -> usize {
        self.sizer
            .as_ref()
            .map_or(self.cfg.batch_size.max(1), LeaseSizer::next_size)
    }

    fn granted(&mut self, lease: &Lease) {
        if let Some(s) = self.sizer.as_mut() {
            // A stored spec expands; one from elsewhere that panics counts as one point (its
            // points fail in compute_lease_within anyway).
            let job_points =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| lease.spec.point_count()))
                    .unwrap_or(1);
            s.granted(lease.job_id, lease.indices.len(), job_points);
        }
    }

    async fn release(&self, lease: &Lease) {
        release(&*self.source, &self.name, lease).await;
    }
}

/// A lease's outcomes, one per leased index.
type Outcomes = Vec<(u64, PointOutcome)>;

/// A computed batch and the lease prefetched meanwhile.
struct Batch {
    /// The lease and its outcomes; None when the computation did not end (the lease was
    /// released).
    computed: Option<(Arc<Lease>, Outcomes)>,
    /// The next lease, if one was prefetched (and the loop is not stopping).
    next: Option<Lease>,
}

/// Renew a third of the way through a lease (never more often than every 50 ms).
fn renew_interval(lease_seconds: u64) -> Duration {
    Duration::from_millis(lease_seconds.saturating_mul(1000) / 3).max(Duration::from_millis(50))
}

/// One worker loop (module docs), until it is stopped or idle for `cfg.exit_when_idle`.
pub(crate) async fn run(
    source: Arc<dyn WorkSource>,
    name: String,
    cfg: Arc<PoolConfig>,
    threads: Option<Arc<rayon::ThreadPool>>,
    mut stop: watch::Receiver<bool>,
    counters: Arc<Counters>,
) {
    tracing::debug!(worker = %name, "worker loop started");
    // One point per compute thread at least: a smaller lease leaves threads without work.
    let min = threads.as_ref().map_or(1, |t| t.current_num_threads());
    let sizer = cfg
        .lease_target
        .map(|target| LeaseSizer::new(target, min, cfg.batch_size));
    let mut lp = Loop {
        source,
        name,
        cfg,
        threads,
        counters,
        sizer,
    };
    let mut idle_since: Option<Instant> = None;
    let signal = lp.source.work_signal();
    let mut next: Option<Lease> = None;
    let mut reporting: Option<JoinHandle<()>> = None;
    loop {
        if *stop.borrow() {
            break;
        }
        let lease = match next.take() {
            Some(lease) => lease,
            None => {
                // Registered before the lease attempt, so that work arriving between an empty
                // lease and the wait below still wakes this loop.
                let woken = signal.as_ref().map(|n| n.notified());
                tokio::pin!(woken);
                if let Some(w) = woken.as_mut().as_pin_mut() {
                    w.enable();
                }
                // Idle: the source may hold this call until work arrives (a long poll).
                match lp.source.lease_waiting(&lp.name, lp.next_size()).await {
                    Ok(Some(lease)) => {
                        lp.granted(&lease);
                        lease
                    }
                    outcome => {
                        if let Err(e) = outcome {
                            tracing::warn!(worker = %lp.name, error = %e, "lease failed");
                        }
                        let since = *idle_since.get_or_insert_with(Instant::now);
                        if let Some(limit) = lp.cfg.exit_when_idle {
                            if since.elapsed() >= limit {
                                tracing::info!(worker = %lp.name, "no work for {limit:?}: exiting");
                                break;
                            }
                        }
                        tokio::select! {
                            _ = tokio::time::sleep(lp.cfg.poll_interval) => {}
                            Some(()) = async { match woken.as_mut().as_pin_mut() {
                                Some(w) => { w.await; Some(()) }
                                None => None,
                            } } => {}
                            changed = stop.changed() => {
                                // Err: the handle was dropped, which stops the pool too.
                                if changed.is_err() {
                                    break;
                                }
                            }
                        }
                        continue;
                    }
                }
            }
        };
        idle_since = None;
        let batch = compute(&mut lp, lease, &mut stop).await;
        next = batch.next;
        // One report in flight: the previous one lands before this one leaves.
        if let Some(previous) = reporting.take() {
            join_report(previous, &lp.name).await;
        }
        if let Some((lease, outcomes)) = batch.computed {
            reporting = Some(tokio::spawn(report(
                lp.source.clone(),
                lp.name.clone(),
                lease,
                outcomes,
                lp.cfg.poll_interval,
            )));
        }
    }
    // Stopped between two batches with a lease prefetched: nobody will compute it.
    if let Some(lease) = next.take() {
        lp.release(&lease).await;
    }
    if let Some(last) = reporting.take() {
        join_report(last, &lp.name).await;
    }
    tracing::debug!(worker = %lp.name, "worker loop ended");
}

async fn join_report(report: JoinHandle<()>, name: &str) {
    if let Err(e) = report.await {
        tracing::error!(worker = %name, error = %e, "a report task ended abnormally");
    }
}

/// Computes `lease` on a blocking thread; meanwhile renews it, prefetches the next lease and
/// renews that, and on a stop releases the prefetched lease at once.
async fn compute(lp: &mut Loop, lease: Lease, stop: &mut watch::Receiver<bool>) -> Batch {
    let lease = Arc::new(lease);
    let for_compute = lease.clone();
    let limits = lp.cfg.limits;
    let threads = lp.threads.clone();
    let mut computing = tokio::task::spawn_blocking(move || {
        let t = std::time::Instant::now();
        let outcomes = compute_lease_within(&for_compute, threads.as_deref(), &limits);
        (outcomes, t.elapsed())
    });
    // Every third of the length the source granted (which may differ from what was asked).
    let every = renew_interval(lease.seconds);
    let mut ticker = tokio::time::interval_at(Instant::now() + every, every);
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut held = true;
    let mut stopping = *stop.borrow();
    // The prefetch: one lease call, started with the batch so that its answer is in long
    // before the batch ends; not retried within the batch when it finds no work.
    let want = !stopping;
    let mut prefetching = want;
    let size = lp.next_size();
    let source = lp.source.clone();
    let name = lp.name.clone();
    let prefetch = async move {
        if want {
            source.lease(&name, size).await
        } else {
            Ok(None)
        }
    };
    tokio::pin!(prefetch);
    let mut next: Option<Lease> = None;
    let computed = loop {
        tokio::select! {
            r = &mut computing => break r,
            r = &mut prefetch, if prefetching => {
                prefetching = false;
                next = prefetched(lp, r, stopping).await;
            }
            _ = ticker.tick() => {
                if held {
                    held = renew(lp, &lease, "computing").await;
                }
                if let Some(l) = &next {
                    if !renew(lp, l, "prefetched").await {
                        next = None;
                    }
                }
            }
            // Err (the handle was dropped) stops the loop too.
            _ = stop.changed(), if !stopping => {
                stopping = true;
                if let Some(l) = next.take() {
                    lp.release(&l).await;
                }
            }
        }
    };
    // A lease call is never dropped half way (the source may have granted the lease already,
    // and a store transaction cut off mid-way holds the writer): a batch shorter than the call
    // waits for its answer.
    if prefetching {
        let r = prefetch.await;
        stopping |= *stop.borrow();
        next = prefetched(lp, r, stopping).await;
    }
    match computed {
        Ok((outcomes, elapsed)) => {
            // A chain point's result counts as any other's: only errors are no work done.
            let ok = outcomes
                .iter()
                .filter(|(_, o)| !matches!(o, PointOutcome::Error(..)))
                .count() as u64;
            let c = &lp.counters;
            c.points.fetch_add(ok, Ordering::Relaxed);
            c.batches.fetch_add(1, Ordering::Relaxed);
            c.compute_ns.fetch_add(
                u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX),
                Ordering::Relaxed,
            );
            if let Some(s) = lp.sizer.as_mut() {
                s.computed(lease.job_id, lease.indices.len(), elapsed);
            }
            Batch {
                computed: Some((lease, outcomes)),
                next,
            }
        }
        Err(e) => {
            // compute_lease catches panics per point, so this is the runtime shutting down.
            tracing::error!(worker = %lp.name, error = %e, "compute task failed; releasing");
            lp.release(&lease).await;
            Batch {
                computed: None,
                next,
            }
        }
    }
}

/// The answer of a prefetching lease call: the next lease, or None (released at once when
/// the loop is stopping).
async fn prefetched(
    lp: &mut Loop,
    answer: Result<Option<Lease>, rotorsweep_lease::SourceError>,
    stopping: bool,
) -> Option<Lease> {
    match answer {
        Ok(Some(l)) if stopping => {
            lp.release(&l).await;
            None
        }
        Ok(Some(l)) => {
            lp.granted(&l);
            Some(l)
        }
        Ok(None) => None,
        Err(e) => {
            tracing::warn!(worker = %lp.name, error = %e, "prefetching a lease failed");
            None
        }
    }
}

/// Renews `lease`; false once it no longer holds (a failed call is not a lost lease: the next
/// tick tries again).
async fn renew(lp: &Loop, lease: &Lease, what: &str) -> bool {
    match lp.source.renew(lease).await {
        Ok(true) => true,
        Ok(false) => {
            tracing::warn!(worker = %lp.name, job = lease.job_id, token = lease.token, what,
                "lease lost; a report of it will be ignored");
            false
        }
        Err(e) => {
            tracing::warn!(worker = %lp.name, error = %e, what, "renew failed");
            true
        }
    }
}

/// Reports a computed lease: a few tries with growing pauses, then the points go back.
async fn report(
    source: Arc<dyn WorkSource>,
    name: String,
    lease: Arc<Lease>,
    outcomes: Outcomes,
    poll_interval: Duration,
) {
    let mut pause = poll_interval.max(Duration::from_millis(50));
    for attempt in 1..=3 {
        match source.complete(&lease, &outcomes).await {
            Ok(stored) => {
                if stored < outcomes.len() {
                    tracing::info!(worker = %name, job = lease.job_id, stored,
                        reported = outcomes.len(), "part of the report was not accepted (lease lost)");
                }
                return;
            }
            Err(e) => {
                tracing::warn!(worker = %name, attempt, error = %e, "report failed");
                tokio::time::sleep(pause).await;
                pause *= 2;
            }
        }
    }
    release(&*source, &name, &lease).await;
}

async fn release(source: &dyn WorkSource, name: &str, lease: &Lease) {
    if let Err(e) = source.release(lease).await {
        tracing::warn!(worker = %name, error = %e, "release failed; the lease will expire");
    }
}
