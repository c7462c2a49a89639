//! Parked long polls: thousands of lease requests waiting for work cost no CPU while nothing
//! can be leased, and the next lease goes to one of them.

use super::*;

#[test]
fn two_thousand_parked_long_polls_cost_no_cpu_while_nothing_can_be_leased() {
    raise_open_files(8192);
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lab.db");
    let alice = user_add(&db, "alice", false);
    // 2,000 connections from one address: past the default per-address cap of 256.
    let server = Server::start_with(
        &db,
        0,
        &[
            "--max-lease-wait",
            "30",
            "--max-connections-per-address",
            "4000",
        ],
    );
    let (v, spec) = chain_spec();
    let id = server.submit(&v, &alice);
    // One worker holds the whole chain: the job has queued points, none leasable.
    let held = lease(&server, &alice, 2).unwrap();
    assert_eq!(indices(&held), [0, 1]);
    assert!(lease(&server, &alice, 1).is_none());

    let base = server.base.clone();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(0)
        .timeout(Duration::from_secs(60))
        .build()
        .unwrap();
    let parked: Vec<_> = (0..2000)
        .map(|_| {
            let (client, base, alice) = (client.clone(), base.clone(), alice.clone());
            runtime.spawn(async move {
                let r = client
                    .post(format!("{base}/api/v1/leases"))
                    .bearer_auth(&alice)
                    .json(&json!({"worker": "parked", "max_points": 4, "wait_seconds": 30}))
                    .send()
                    .await
                    .unwrap();
                let status = r.status().as_u16();
                (status, r.text().await.unwrap_or_default())
            })
        })
        .collect();
    // Let them all arrive and park.
    std::thread::sleep(Duration::from_secs(4));
    let pid = server.child.id();
    let before = cpu_time(pid);
    let t = Instant::now();
    std::thread::sleep(Duration::from_secs(4));
    let used = cpu_time(pid) - before;
    let share = used.as_secs_f64() / t.elapsed().as_secs_f64();
    // Before: each retried a write transaction every second (2,000 a second, ~90% of a core).
    assert!(
        share < 0.05,
        "parked polls used {:.1}% of a core",
        share * 100.0
    );
    // The server answers everyone else at once meanwhile.
    let t = Instant::now();
    let (status, _) = server.get("/healthz", &alice);
    assert_eq!(status, 200);
    assert!(
        t.elapsed() < Duration::from_millis(500),
        "{:?}",
        t.elapsed()
    );

    // The holder reports its segment: the chain's next points are leasable, and a parked
    // request gets them at once.
    let honest = honest_chain(&spec, 2);
    let (status, body) = report_raw(&server, &alice, &held, wire(&spec, &honest));
    assert_eq!(status, 200, "{body}");
    let t = Instant::now();
    while server.job(&id, &alice)["progress"]["running"] == 0 {
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "no parked request woke"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let results: Vec<(u16, String)> = runtime.block_on(async {
        let mut out = Vec::new();
        for p in parked {
            out.push(p.await.unwrap());
        }
        out
    });
    let granted: Vec<&String> = results
        .iter()
        .filter(|(s, _)| *s == 200)
        .map(|(_, b)| b)
        .collect();
    assert_eq!(granted.len(), 1, "one lease of the chain's next segment");
    let l: Value = serde_json::from_str(granted[0]).unwrap();
    assert_eq!(l["job_id"], id);
    assert_eq!(indices(&l)[0], 2);
    // Everyone else waited out their 30 s and got no work.
    assert!(results.iter().all(|(s, _)| [200, 204].contains(s)));
}
