//! Helpers of the store's job and queue tests (store.rs, queue.rs): a store on a real SQLite
//! file in a temporary directory, specs, computed outcomes, counter checks.
#![allow(dead_code)]

use std::path::PathBuf;
use std::time::Duration;

use rotorsweep_kernel::{compute_point, PointResult};
use rotorsweep_spec::JobSpec;
use rotorsweep_store::{Lease, PointOutcome, Progress, Store, User};

pub struct Db {
    pub _dir: tempfile::TempDir,
    pub path: PathBuf,
    pub store: Store,
}

pub async fn db() -> Db {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rotorsweep.db");
    let store = Store::open(&path).await.unwrap();
    Db {
        _dir: dir,
        path,
        store,
    }
}

/// A spec of `n` points over s, with cheap numerics.
pub fn spec(n: usize) -> JobSpec {
    spec_with(n, "")
}

pub fn spec_with(n: usize, extra: &str) -> JobSpec {
    let values: Vec<String> = (0..n)
        .map(|i| format!("{}", 0.5 + 1.5 * i as f64 / n.max(1) as f64))
        .collect();
    let json = format!(
        r#"{{"name": "test {n}", "numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
            {extra}
            "sweep": [{{"param": "s", "values": [{}]}}]}}"#,
        values.join(", ")
    );
    let spec = JobSpec::parse(&json).unwrap();
    assert_eq!(spec.point_count(), n);
    spec
}

/// A grid spec of `n` points (no values list, so the JSON stays small for big jobs).
pub fn grid_spec(n: usize) -> JobSpec {
    let json = format!(
        r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
            "sweep": [{{"param": "s", "start": 0, "stop": {}, "step": 1}}]}}"#,
        n - 1
    );
    // s = 0 may be out of range; shift the grid instead.
    let spec = JobSpec::parse(&json).or_else(|_| {
        JobSpec::parse(&format!(
            r#"{{"numerics": {{"discard": 2, "keep": 5, "steps_per_period": 64}},
                "sweep": [{{"param": "s", "start": 1, "stop": {n}, "step": 1}}]}}"#
        ))
    });
    let spec = spec.unwrap();
    assert_eq!(spec.point_count(), n);
    spec
}

pub fn compute(lease: &Lease, index: u64) -> PointResult {
    compute_point(&lease.spec.point(index as usize))
}

pub fn computed(lease: &Lease) -> Vec<(u64, PointOutcome)> {
    lease
        .indices
        .iter()
        .map(|&i| {
            (
                i,
                PointOutcome::Computed(compute(lease, i), Duration::from_micros(1234 + i)),
            )
        })
        .collect()
}

pub async fn user(store: &Store, name: &str) -> User {
    store.add_user(name, false).await.unwrap().0
}

pub fn assert_progress(p: Progress, total: u64, done: u64, failed: u64, running: u64, queued: u64) {
    assert_eq!(
        p,
        Progress {
            total,
            done,
            failed,
            running,
            queued
        }
    );
}

/// The kept counters agree with the points themselves.
pub async fn counters_agree(store: &Store, job: i64) {
    let kept = store.job(job).await.unwrap().progress;
    let counted = store.recount(job).await.unwrap();
    assert_eq!(kept, counted);
}

/// The versions of migrations/NNNN_*.sql, ascending: every one of them is applied once.
pub fn migration_files() -> Vec<i64> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../migrations");
    let mut v: Vec<i64> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(".sql")
                .and_then(|n| n.split('_').next()?.parse().ok())
        })
        .collect();
    v.sort_unstable();
    v
}

/// The parameters of point `i` of job `job`, from its stored spec.
pub async fn job_point(store: &Store, job: i64, i: usize) -> rotorsweep_kernel::PointParams {
    store.job_spec(job).await.unwrap().point(i)
}
