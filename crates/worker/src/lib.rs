//! The rotorsweep worker loop (docs/architecture.md): lease a batch of points, compute it with the
//! kernel on a blocking thread, renew the lease while computing, report the outcomes in one
//! call, repeat. The same loop serves the server's in-process workers and remote workers.
//! It is a pipeline: while a batch computes, the loop leases the next one (at most one
//! prefetched) and reports the previous one (at most one report in flight), so the compute
//! threads never wait on the source; with [`PoolConfig::lease_target`] each lease is sized to
//! hold about that much work, measured per job ([`LeaseSizer`]).
//!
//! - The loop takes its points from a [`rotorsweep_lease::WorkSource`] (the lease protocol:
//!   lease, renew, complete, release), object safe. The store implements it in process
//!   (`rotorsweep_store::StoreSource`), the remote crate over HTTP. The loop knows nothing of
//!   SQLite.
//! - [`spawn_pool`] starts [`PoolConfig::workers`] loops and returns a [`PoolHandle`]:
//!   [`PoolHandle::shutdown`] (stop leasing, finish and report the batch in hand),
//!   [`PoolHandle::wait`] (for loops that exit when idle), [`PoolHandle::stats`]
//!   ([`PoolStats`], for /metrics).
//! - [`compute_lease`]: computes one lease's points with `rotorsweep_kernel::compute_batch`,
//!   turning a panic into that point's [`rotorsweep_lease::PointOutcome::Error`].
//!
//! ```no_run
//! # async fn demo(store: rotorsweep_store::Store) {
//! use std::sync::Arc;
//! use rotorsweep_store::StoreSource;
//! use rotorsweep_worker::{spawn_pool, PoolConfig};
//!
//! let source = Arc::new(StoreSource::new(store, 60));
//! let pool = spawn_pool(source, PoolConfig { workers: 4, name: "local".into(), ..Default::default() });
//! // ... on SIGTERM:
//! pool.shutdown().await;
//! # }
//! ```
//!
//! Compute never runs on the async runtime's threads: each batch goes to
//! `tokio::task::spawn_blocking`, while the loop's task renews, prefetches and reports.
#![deny(missing_docs)]

mod compute;
mod config;
mod pipeline;
mod pool;
mod sizer;
mod stats;

pub use compute::{compute_lease, compute_lease_on, compute_lease_within};
pub use config::{PoolConfig, LEASE_TARGET};
pub use pool::{spawn_pool, PoolHandle, Stopper};
pub use sizer::{LeaseSizer, JOB_SHARE};
pub use stats::{PoolStats, StatsHandle};
