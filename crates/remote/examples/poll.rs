//! Open-loop polling: GET one URL at a fixed rate and report the latency (bench/polling.sh runs
//! it while the server computes). Not a test.
//!
//! Open loop: request i is due at `start + i / rate`, whether or not the earlier ones have been
//! answered, and its latency is counted from that due time, so a server that stalls is charged
//! for every request that waited behind the stall (no coordinated omission). Each request runs
//! in a task of its own; connections come from one client's pool, as from a proxy or a
//! dashboard behind one.
//!
//! ```sh
//! cargo run --release -p rotorsweep-remote --example poll -- \
//!     --url http://127.0.0.1:8080/api/v1/jobs/1 --token rs_... --rate 1000 --seconds 10
//! ```
//!
//! Prints one line of `key=value` figures: requests sent, answered, non-2xx, errors, the rate
//! achieved, and the p50, p90, p99, p99.9 and max latency in milliseconds.

mod common;
use common::{arg, quantile};

use std::time::{Duration, Instant};

/// Latency of one request from its due time, ms; Err(true) for a non-2xx, Err(false) for a
/// transport error.
async fn one(
    client: reqwest::Client,
    url: String,
    token: String,
    due: Instant,
) -> Result<f64, bool> {
    let resp = client
        .get(&url)
        .bearer_auth(&token)
        .send()
        .await
        .map_err(|_| false)?;
    let ok = resp.status().is_success();
    resp.bytes().await.map_err(|_| false)?;
    if !ok {
        return Err(true);
    }
    Ok(due.elapsed().as_secs_f64() * 1e3)
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let url = arg(&args, "--url").expect("--url URL");
    let token = arg(&args, "--token")
        .or_else(|| std::env::var("ROTORSWEEP_TOKEN").ok())
        .expect("--token or ROTORSWEEP_TOKEN");
    let rate: f64 = arg(&args, "--rate").map_or(1000.0, |v| v.parse().expect("--rate"));
    let seconds: f64 = arg(&args, "--seconds").map_or(10.0, |v| v.parse().expect("--seconds"));

    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(30))
        .build()
        .expect("an HTTP client");
    // A few requests first, so that connection set-up is not in the figures.
    for _ in 0..20 {
        let _ = one(client.clone(), url.clone(), token.clone(), Instant::now()).await;
    }
    let n = (rate * seconds).round() as u64;
    let start = Instant::now() + Duration::from_millis(10);
    let mut tasks = Vec::with_capacity(n as usize);
    for i in 0..n {
        let due = start + Duration::from_secs_f64(i as f64 / rate);
        tokio::time::sleep_until(due.into()).await;
        tasks.push(tokio::spawn(one(
            client.clone(),
            url.clone(),
            token.clone(),
            due,
        )));
    }
    let sent_over = start.elapsed().as_secs_f64();
    let (mut ms, mut non_2xx, mut errors) = (Vec::with_capacity(n as usize), 0u64, 0u64);
    for t in tasks {
        match t.await.expect("a request task") {
            Ok(v) => ms.push(v),
            Err(true) => non_2xx += 1,
            Err(false) => errors += 1,
        }
    }
    ms.sort_by(f64::total_cmp);
    println!(
        "sent={n} answered={} non_2xx={non_2xx} errors={errors} rate={:.0} p50_ms={:.2} \
         p90_ms={:.2} p99_ms={:.2} p999_ms={:.2} max_ms={:.2}",
        ms.len(),
        n as f64 / sent_over,
        quantile(&ms, 0.5),
        quantile(&ms, 0.9),
        quantile(&ms, 0.99),
        quantile(&ms, 0.999),
        ms.last().copied().unwrap_or(f64::NAN),
    );
}
