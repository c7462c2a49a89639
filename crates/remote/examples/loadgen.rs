//! Coordinator capacity: many simulated remote workers against one server (bench/capacity.sh
//! runs it). Not a test.
//!
//! Each simulated worker is a task that does what a real remote worker does, over the same
//! `HttpSource` (real HTTP, the real report bodies, the server's real checks): lease a batch,
//! compute it with the kernel, report it, again, until the time is up. The job's numerics should be tiny
//! (a few RK4 steps a point), so that the server, not the kernel, is what is measured; the
//! results are the kernel's own, so the server stores what it would store from a real worker.
//!
//! ```sh
//! cargo run --release -p rotorsweep-remote --example loadgen -- \
//!     --server http://127.0.0.1:8080 --token rs_... --workers 256 --seconds 10 --batch 16
//! ```
//!
//! Reports go as chunk records, as a remote worker sends them; `--report json` sends the JSON
//! form instead (the bench compares the two).
//!
//! Prints one line of `key=value` figures: leases/s, points stored/s, p50/p99 of the lease and
//! the complete calls (milliseconds), errors, and the CPU seconds this process used (it shares
//! the machine with the server on loopback, so the script reports both).

mod common;
use common::{arg, quantile};

use std::sync::Arc;
use std::time::{Duration, Instant};

use rotorsweep_lease::WorkSource;
use rotorsweep_remote::{HttpSource, RetryPolicy};
use rotorsweep_worker::compute_lease;

/// What one simulated worker saw.
#[derive(Default)]
struct Seen {
    lease_ms: Vec<f64>,
    complete_ms: Vec<f64>,
    leases: u64,
    stored: u64,
    empty: u64,
    errors: u64,
}

/// This process's user + system CPU seconds (Linux).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name (which may hold spaces) close with ')'.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // utime and stime are fields 14 and 15; here 0-based after the name: 11, 12. Linux's
    // USER_HZ is 100 on every architecture the bench runs on.
    (ticks(11) + ticks(12)) / 100.0
}

async fn simulate(source: Arc<HttpSource>, name: String, batch: usize, until: Instant) -> Seen {
    let mut seen = Seen::default();
    while Instant::now() < until {
        let t = Instant::now();
        let lease = match source.lease(&name, batch).await {
            Ok(Some(lease)) => lease,
            Ok(None) => {
                seen.empty += 1;
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
            Err(e) => {
                seen.errors += 1;
                eprintln!("{name}: lease: {e}");
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        seen.lease_ms.push(t.elapsed().as_secs_f64() * 1e3);
        seen.leases += 1;
        // Tiny numerics: microseconds a point, computed here like a worker would.
        let outcomes = compute_lease(&lease);
        let t = Instant::now();
        match source.complete(&lease, &outcomes).await {
            Ok(n) => {
                seen.complete_ms.push(t.elapsed().as_secs_f64() * 1e3);
                seen.stored += n as u64;
            }
            Err(e) => {
                seen.errors += 1;
                eprintln!("{name}: complete: {e}");
            }
        }
    }
    seen
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let server = arg(&args, "--server").expect("--server URL");
    let token = arg(&args, "--token")
        .or_else(|| std::env::var("ROTORSWEEP_TOKEN").ok())
        .expect("--token or ROTORSWEEP_TOKEN");
    let workers: usize = arg(&args, "--workers").map_or(256, |v| v.parse().expect("--workers"));
    let seconds: f64 = arg(&args, "--seconds").map_or(10.0, |v| v.parse().expect("--seconds"));
    let batch: usize = arg(&args, "--batch").map_or(16, |v| v.parse().expect("--batch"));
    let json = match arg(&args, "--report").as_deref() {
        None | Some("chunk") => false,
        Some("json") => true,
        Some(other) => panic!("--report chunk | json, not {other}"),
    };

    // No retries: a call that fails counts as an error, not as a slow call.
    let mut source = HttpSource::new(&server, &token, 60)
        .expect("an HTTP client")
        .with_retry(RetryPolicy::default().with_budget(Duration::ZERO));
    if json {
        source = source.with_json_reports();
    }
    let source = Arc::new(source);
    let cpu0 = cpu_seconds();
    let start = Instant::now();
    let until = start + Duration::from_secs_f64(seconds);
    let tasks: Vec<_> = (0..workers)
        .map(|i| tokio::spawn(simulate(source.clone(), format!("sim-{i}"), batch, until)))
        .collect();
    let mut all = Seen::default();
    for t in tasks {
        let s = t.await.expect("a simulated worker");
        all.lease_ms.extend(s.lease_ms);
        all.complete_ms.extend(s.complete_ms);
        all.leases += s.leases;
        all.stored += s.stored;
        all.empty += s.empty;
        all.errors += s.errors;
    }
    let wall = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu0;
    all.lease_ms.sort_by(f64::total_cmp);
    all.complete_ms.sort_by(f64::total_cmp);
    println!(
        "workers={workers} batch={batch} seconds={wall:.2} leases_per_s={:.1} \
         points_stored_per_s={:.1} lease_p50_ms={:.2} lease_p99_ms={:.2} complete_p50_ms={:.2} \
         complete_p99_ms={:.2} empty={} errors={} loadgen_cpu_s={cpu:.2}",
        all.leases as f64 / wall,
        all.stored as f64 / wall,
        quantile(&all.lease_ms, 0.5),
        quantile(&all.lease_ms, 0.99),
        quantile(&all.complete_ms, 0.5),
        quantile(&all.complete_ms, 0.99),
        all.empty,
        all.errors,
    );
}
