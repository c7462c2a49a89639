//! The dashboard's routes and the data routes it draws from, over a real SQLite file and real
//! HTTP: the pages and assets, /api/v1/me, results.bin's completion-order cursor, and the JSON
//! and long-CSV downloads parsed back into the stored numbers, bitwise.

mod support;

use std::collections::BTreeSet;
use std::time::Instant;

use reqwest::{Client, StatusCode};
use rotorsweep_kernel::{compute_point, PointResult, RegimeKind, Status};
use rotorsweep_server::{router, AppState};
use rotorsweep_store::{PointOutcome, Store, StoredOutcome};
use serde_json::{json, Value};

struct Service {
    base: String,
    store: Store,
    http: Client,
    alice: String,
    root: String,
    _dir: tempfile::TempDir,
}

impl Service {
    async fn start() -> Service {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("dash.db")).await.unwrap();
        let (_, alice) = store.add_user("alice", false).await.unwrap();
        let (_, root) = store.add_user("root", true).await.unwrap();
        let app = router(AppState::new(store.clone(), 100_000));
        let base = support::serve(app).await;
        Service {
            base,
            store,
            http: Client::new(),
            alice,
            root,
            _dir: dir,
        }
    }

    async fn get(&self, path: &str, token: Option<&str>) -> reqwest::Response {
        let r = self.http.get(format!("{}{path}", self.base));
        let r = match token {
            Some(t) => r.bearer_auth(t),
            None => r,
        };
        r.send().await.unwrap()
    }

    async fn json(&self, path: &str, token: &str) -> Value {
        let r = self.get(path, Some(token)).await;
        assert_eq!(r.status(), StatusCode::OK, "{path}");
        r.json().await.unwrap()
    }

    async fn submit(&self, spec: &Value) -> String {
        let r = self
            .http
            .post(format!("{}/api/v1/jobs", self.base))
            .bearer_auth(&self.alice)
            .json(spec)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::CREATED);
        r.json::<Value>().await.unwrap()["id"]
            .as_str()
            .unwrap()
            .to_owned()
    }

    /// Leases and computes up to `batches` batches of `size` points (all, if None), as a
    /// worker would; returns the indices computed in completion order.
    async fn compute(&self, size: usize, batches: Option<usize>) -> Vec<u64> {
        let mut order = Vec::new();
        let mut left = batches.unwrap_or(usize::MAX);
        while left > 0 {
            let Some(lease) = self.store.lease("test-worker", size, 60).await.unwrap() else {
                break;
            };
            // Reversed within the batch: the completion order is the order of storing.
            let outcomes: Vec<_> = lease
                .indices
                .iter()
                .rev()
                .map(|&i| {
                    let t = Instant::now();
                    let r = compute_point(&lease.spec.point(i as usize));
                    (i, PointOutcome::Computed(r, t.elapsed()))
                })
                .collect();
            self.store.complete(&lease, &outcomes).await.unwrap();
            order.extend(outcomes.iter().map(|(i, _)| *i));
            left -= 1;
        }
        order
    }

    /// The stored results of job `id` by index.
    async fn stored(&self, id: &str) -> Vec<(u64, PointResult)> {
        let (points, _) = self
            .store
            .points(id.parse().unwrap(), 0, 10_000)
            .await
            .unwrap();
        points
            .into_iter()
            .map(|p| match p.outcome {
                StoredOutcome::Result(r, _) => (p.index, r),
                StoredOutcome::Failed(m) => panic!("point {} failed: {m}", p.index),
            })
            .collect()
    }
}

/// Cheap numerics and a divergence radius low enough that the larger s values diverge, so
/// that the downloads hold both kinds of point.
fn spec(n: usize) -> Value {
    let values: Vec<f64> = (0..n).map(|i| 0.3 + 0.37 * i as f64).collect();
    json!({
        "name": "dash",
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 48, "discard": 4, "keep": 12, "divergence_radius": 1.6},
        "sweep": [{"param": "s", "values": values}]
    })
}

/// One parsed results.bin record.
#[derive(Debug)]
struct Record {
    // The 40-byte head as sent; the drawing form's X and Y steps (None in "RSR1").
    head: Vec<u8>,
    steps: Option<(f32, f32)>,
    index: u64,
    status: u8,
    regime: u8,
    period: u16,
    param: f64,
    second: f64,
    x: Vec<f32>,
    y: Vec<f32>,
}

/// Parses a results.bin body: (more, axes, cursor, records). Checks the layout's lengths.
/// "RSR2" (samples=2) is decoded as the page does: low + code x step, rounded to f32.
fn parse_results(b: &[u8]) -> (bool, u32, u64, Vec<Record>) {
    let u32_at = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    let f64_at = |o: usize| f64::from_le_bytes(b[o..o + 8].try_into().unwrap());
    let f32_at = |o: usize| f32::from_le_bytes(b[o..o + 4].try_into().unwrap());
    let u16_at = |o: usize| u16::from_le_bytes(b[o..o + 2].try_into().unwrap());
    let drawn = &b[0..4] == b"RSR2";
    assert!(drawn || &b[0..4] == b"RSR1", "bad magic");
    let n = u32_at(4) as usize;
    let more = u32_at(8) == 1;
    let axes = u32_at(12);
    let cursor = f64_at(16);
    let mut off = 24;
    let mut out = Vec::new();
    for _ in 0..n {
        let m = u32_at(off + 4) as usize;
        let decode = |at: usize, low: f32, step: f32| -> Vec<f32> {
            (0..m)
                .map(|k| match u16_at(at + 2 * k) {
                    u16::MAX => f32::NAN,
                    c => (f64::from(low) + f64::from(c) * f64::from(step)) as f32,
                })
                .collect()
        };
        let (x, y, steps, len) = if !drawn || m == 0 {
            let x = (0..m).map(|k| f32_at(off + 40 + 4 * k)).collect();
            let y = (0..m).map(|k| f32_at(off + 40 + 4 * (m + k))).collect();
            (x, y, None, 40 + 8 * m)
        } else {
            let (xs, ys) = (f32_at(off + 44), f32_at(off + 52));
            let x = decode(off + 56, f32_at(off + 40), xs);
            let y = decode(off + 56 + 2 * m, f32_at(off + 48), ys);
            (x, y, Some((xs, ys)), 56 + 4 * m)
        };
        out.push(Record {
            head: b[off..off + 40].to_vec(),
            steps,
            index: u64::from(u32_at(off)),
            status: b[off + 8],
            regime: b[off + 9],
            period: u16::from_le_bytes([b[off + 10], b[off + 11]]),
            param: f64_at(off + 16),
            second: f64_at(off + 24),
            x,
            y,
        });
        off += len;
    }
    assert_eq!(off, b.len(), "the records fill the body exactly");
    (more, axes, cursor as u64, out)
}

async fn results(s: &Service, id: &str, query: &str) -> (bool, u32, u64, Vec<Record>) {
    let r = s
        .get(
            &format!("/api/v1/jobs/{id}/results.bin?{query}"),
            Some(&s.alice),
        )
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()["content-type"], "application/octet-stream");
    parse_results(&r.bytes().await.unwrap())
}

#[tokio::test]
async fn results_bin_sends_only_new_results_in_completion_order() {
    let s = Service::start().await;
    let id = s.submit(&spec(12)).await;
    let (more, axes, cursor, recs) = results(&s, &id, "after=0").await;
    assert!(!more && recs.is_empty() && cursor == 0 && axes == 1);

    let first = s.compute(3, Some(2)).await;
    let (more, _, cursor, recs) = results(&s, &id, "after=0").await;
    assert!(!more);
    assert_eq!(recs.iter().map(|r| r.index).collect::<Vec<_>>(), first);
    assert_eq!(cursor, first.len() as u64);
    let job = s.json(&format!("/api/v1/jobs/{id}"), &s.alice).await;
    assert_eq!(job["result_seq"], cursor);

    // Only what is new after the cursor, and paged by limit.
    let rest = s.compute(4, None).await;
    let mut seen = Vec::new();
    let mut at = cursor;
    loop {
        let (more, _, next, recs) = results(&s, &id, &format!("after={at}&limit=2")).await;
        assert!(recs.len() <= 2);
        seen.extend(recs.iter().map(|r| r.index));
        at = next;
        if !more {
            break;
        }
    }
    assert_eq!(seen, rest);
    assert_eq!(at, 12);
    let all: BTreeSet<u64> = first.iter().chain(&rest).copied().collect();
    assert_eq!(all.len(), 12);

    // Every record holds its stored point, the samples rounded to f32.
    let stored = s.stored(&id).await;
    let (_, _, _, recs) = results(&s, &id, "after=0&limit=20000").await;
    let spec = rotorsweep_spec::JobSpec::parse(&spec(12).to_string()).unwrap();
    let mut kinds = BTreeSet::new();
    for rec in &recs {
        let r = &stored.iter().find(|(i, _)| *i == rec.index).unwrap().1;
        assert_eq!(
            rec.param.to_bits(),
            spec.point(rec.index as usize).model.s.to_bits()
        );
        assert!(rec.second.is_nan());
        let as32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<_>>();
        assert_eq!(rec.x, as32(&r.poincare.x));
        assert_eq!(rec.y, as32(&r.poincare.y));
        let (regime, period) = match r.regime.kind {
            RegimeKind::Periodic(p) => (0, p as u16),
            RegimeKind::QuasiPeriodic => (1, 0),
            RegimeKind::Chaotic => (2, 0),
            RegimeKind::Diverged => (3, 0),
        };
        assert_eq!((rec.regime, rec.period), (regime, period));
        assert_eq!(
            rec.status,
            u8::from(matches!(r.status, Status::Diverged { .. }))
        );
        kinds.insert(rec.status);
    }
    assert_eq!(
        kinds.len(),
        2,
        "the spec should give ok and diverged points"
    );

    // samples=0 for maps: the heads alone.
    let (_, _, _, recs) = results(&s, &id, "samples=0&limit=20000").await;
    assert_eq!(recs.len(), 12);
    assert!(recs.iter().all(|r| r.x.is_empty()));

    // samples=2, the page's drawing form ("RSR2": steps in every record with samples): the
    // same heads byte for byte, every sample within half a step of its point's range (a
    // 65,534th of it) plus f32 rounding.
    let single = results(&s, &id, "after=0&limit=20000").await.3;
    let drawn = results(&s, &id, "after=0&limit=20000&samples=2").await.3;
    assert_eq!(drawn.len(), single.len());
    for (d, one) in drawn.iter().zip(&single) {
        assert_eq!(d.head, one.head, "point {}: the head differs", d.index);
        assert_eq!(d.steps.is_some(), !d.x.is_empty(), "point {}", d.index);
        let r = &stored.iter().find(|(i, _)| *i == d.index).unwrap().1;
        let (sx, sy) = d.steps.unwrap_or((0.0, 0.0));
        for (got, exact, step) in [(&d.x, &r.poincare.x, sx), (&d.y, &r.poincare.y, sy)] {
            assert_eq!(got.len(), exact.len());
            let lo = exact.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = exact.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            // The step is the spread's 65,534th (from the low end rounded to f32), rounded up.
            let bound = ((hi - lo) + f64::from(f32::EPSILON) * lo.abs()) / 65534.0 * (1.0 + 1e-6);
            assert!(
                exact.is_empty() || f64::from(step) <= bound + 1e-45,
                "step {step}"
            );
            for (&g, &v) in got.iter().zip(exact.iter()) {
                let tol = 0.5 * f64::from(step) + 2.0 * f64::from(f32::EPSILON) * v.abs().max(1.0);
                assert!(
                    (f64::from(g) - v).abs() <= tol,
                    "point {}: {g} for {v}",
                    d.index
                );
            }
        }
    }

    for q in ["after=-1", "limit=0", "limit=20001", "samples=3"] {
        let r = s
            .get(
                &format!("/api/v1/jobs/{id}/results.bin?{q}"),
                Some(&s.alice),
            )
            .await;
        assert_eq!(r.status(), StatusCode::BAD_REQUEST, "{q}");
    }
    let r = s.get("/api/v1/jobs/999/results.bin", Some(&s.alice)).await;
    assert_eq!(r.status(), StatusCode::NOT_FOUND);
    let r = s.get(&format!("/api/v1/jobs/{id}/results.bin"), None).await;
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
}

#[tokio::test]
async fn json_and_tidy_csv_downloads_parse_into_the_stored_numbers_bitwise() {
    let s = Service::start().await;
    let id = s.submit(&spec(9)).await;
    s.compute(4, None).await;
    let stored = s.stored(&id).await;
    assert_eq!(stored.len(), 9);
    let spec = rotorsweep_spec::JobSpec::parse(&spec(9).to_string()).unwrap();

    let r = s
        .get(&format!("/api/v1/jobs/{id}/points.json"), Some(&s.alice))
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()["content-type"], "application/json");
    let body: Value = serde_json::from_str(&r.text().await.unwrap()).unwrap();
    let points = body["points"].as_array().unwrap();
    assert_eq!(points.len(), 9);
    for (p, (index, r)) in points.iter().zip(&stored) {
        assert_eq!(p["index"], *index);
        let back = rotorsweep_spec::output::point_result_from_json(p).unwrap();
        assert!(
            rotorsweep_store::results_bitwise_eq(&back, r),
            "point {index}"
        );
    }

    let r = s
        .get(&format!("/api/v1/jobs/{id}/samples.csv"), Some(&s.alice))
        .await;
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/csv"));
    let text = r.text().await.unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "index,s,alpha,beta,zeta,f,regime,sample,x,xdot,y,ydot"
    );
    let mut rows = 0;
    let expected: usize = stored.iter().map(|(_, r)| r.poincare.len()).sum();
    for line in lines {
        let c: Vec<&str> = line.split(',').collect();
        assert_eq!(c.len(), 12, "{line}");
        let index: u64 = c[0].parse().unwrap();
        let k: usize = c[7].parse().unwrap();
        let r = &stored.iter().find(|(i, _)| *i == index).unwrap().1;
        let m = spec.point(index as usize).model;
        let bits = |s: &str| s.parse::<f64>().unwrap().to_bits();
        assert_eq!(bits(c[1]), m.s.to_bits());
        assert_eq!(bits(c[2]), m.alpha.to_bits());
        assert_eq!(bits(c[4]), m.zeta.to_bits());
        assert_eq!(c[6], r.regime.kind.label());
        let q = &r.poincare;
        assert_eq!(bits(c[8]), q.x[k].to_bits(), "{line}");
        assert_eq!(bits(c[9]), q.xdot[k].to_bits(), "{line}");
        assert_eq!(bits(c[10]), q.y[k].to_bits(), "{line}");
        assert_eq!(bits(c[11]), q.ydot[k].to_bits(), "{line}");
        rows += 1;
    }
    assert_eq!(rows, expected);
    assert!(stored
        .iter()
        .any(|(_, r)| r.regime.kind == RegimeKind::Diverged));

    // An empty job downloads as an empty list and a header alone.
    let empty = s
        .submit(&json!({"sweep": [{"param": "s", "values": [1.0]}]}))
        .await;
    let v = s
        .json(&format!("/api/v1/jobs/{empty}/points.json"), &s.alice)
        .await;
    assert_eq!(v, json!({"points": []}));
}

#[tokio::test]
async fn me_names_the_caller_and_whether_admin() {
    let s = Service::start().await;
    assert_eq!(
        s.json("/api/v1/me", &s.alice).await,
        json!({"name": "alice", "admin": false})
    );
    assert_eq!(
        s.json("/api/v1/me", &s.root).await,
        json!({"name": "root", "admin": true})
    );
    assert_eq!(
        s.get("/api/v1/me", None).await.status(),
        StatusCode::UNAUTHORIZED
    );
    assert_eq!(
        s.get("/api/v1/me", Some("rs_wrong")).await.status(),
        StatusCode::UNAUTHORIZED
    );
}

#[tokio::test]
async fn every_view_serves_the_page_and_assets_revalidate_by_etag() {
    let s = Service::start().await;
    let mut pages = Vec::new();
    for path in ["/", "/jobs/1", "/jobs/abc/points/3", "/?token=x"] {
        let r = s.get(path, None).await;
        assert_eq!(r.status(), StatusCode::OK, "{path}");
        assert!(r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/html"));
        pages.push(r.text().await.unwrap());
    }
    assert!(pages.windows(2).all(|w| w[0] == w[1]));
    assert!(pages[0].contains("/assets/app.js"));

    for (file, kind) in [
        ("app.js", "text/javascript"),
        ("diagram.js", "text/javascript"),
        ("style.css", "text/css"),
    ] {
        let r = s.get(&format!("/assets/{file}"), None).await;
        assert_eq!(r.status(), StatusCode::OK);
        assert!(r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with(kind));
        assert_eq!(r.headers()["cache-control"], "no-cache");
        let etag = r.headers()["etag"].clone();
        let again = s
            .http
            .get(format!("{}/assets/{file}", s.base))
            .header("If-None-Match", etag)
            .send()
            .await
            .unwrap();
        assert_eq!(again.status(), StatusCode::NOT_MODIFIED);
        assert!(again.bytes().await.unwrap().is_empty());
    }
    // Every module the page imports is served (a missing one would break the page).
    let app = s.get("/assets/app.js", None).await.text().await.unwrap();
    for line in app.lines().filter(|l| l.starts_with("import ")) {
        let name = line.rsplit("'./").next().unwrap().trim_end_matches("';");
        let r = s.get(&format!("/assets/{name}"), None).await;
        assert_eq!(r.status(), StatusCode::OK, "{name}");
    }
    let r = s.get("/assets/nothing.js", None).await;
    assert_eq!(r.status(), StatusCode::NOT_FOUND);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["error"]["code"], "not_found");
}

#[tokio::test]
async fn the_page_palette_is_the_figures_palette() {
    // /assets/palette.js, which regimes.js imports, is generated from the figures' table:
    // every class's key, label, colour and marker, at its rank (the branches' have none).
    let s = Service::start().await;
    let r = s.get("/assets/palette.js", None).await;
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.headers()["content-type"]
        .to_str()
        .unwrap()
        .starts_with("text/javascript"));
    let etag = r.headers()["etag"].clone();
    let js = r.text().await.unwrap();
    let entries: Vec<&str> = js
        .lines()
        .filter(|l| l.trim_start().starts_with("{ key:") && l.contains("rank:"))
        .collect();
    let classes: Vec<rotorsweep_plot::RegimeClass> = rotorsweep_plot::RegimeClass::all().collect();
    assert_eq!(entries.len(), classes.len());
    for (line, c) in entries.iter().zip(&classes) {
        let want = format!(
            "{{ key: '{}', label: '{}', colour: '{}', marker: '{}', rank: {} }},",
            c.key(),
            c.label(),
            c.css(),
            c.marker().name(),
            c.code()
        );
        assert_eq!(line.trim(), want);
    }
    let again = s
        .http
        .get(format!("{}/assets/palette.js", s.base))
        .header("If-None-Match", etag)
        .send()
        .await
        .unwrap();
    assert_eq!(again.status(), StatusCode::NOT_MODIFIED);
    let regimes = s
        .get("/assets/regimes.js", None)
        .await
        .text()
        .await
        .unwrap();
    assert!(regimes.contains("from './palette.js'"));
    // No colour of its own but black, for a key no class has.
    let own: Vec<&str> = regimes
        .split("'#")
        .skip(1)
        .map(|t| t.split('\'').next().unwrap_or(""))
        .filter(|c| *c != "000000")
        .collect();
    assert!(
        own.is_empty(),
        "regimes.js holds colours of its own: {own:?}"
    );
}

#[tokio::test]
async fn results_bin_is_gzipped_when_accepted_and_a_reload_is_a_304_until_a_result_arrives() {
    let s = Service::start().await;
    let id = s.submit(&spec(12)).await;
    s.compute(3, Some(2)).await;
    let url = format!("{}/api/v1/jobs/{id}/results.bin?after=0", s.base);
    let get = |etag: Option<&str>, gzip: bool| {
        let mut r = s.http.get(&url).bearer_auth(&s.alice);
        if let Some(t) = etag {
            r = r.header("If-None-Match", t);
        }
        if gzip {
            r = r.header("Accept-Encoding", "gzip");
        }
        r.send()
    };
    // Without Accept-Encoding: the plain layout, a weak ETag, revalidated on every use.
    let plain = get(None, false).await.unwrap();
    assert_eq!(plain.status(), StatusCode::OK);
    assert!(plain.headers().get("content-encoding").is_none());
    assert_eq!(plain.headers()["cache-control"], "private, no-cache");
    let etag = plain.headers()["etag"].to_str().unwrap().to_owned();
    assert!(etag.starts_with("W/\""), "{etag}");
    let plain = plain.bytes().await.unwrap();
    assert_eq!(parse_results(&plain).3.len(), 6);

    // With it: gzip, which decodes to the same bytes, under the same ETag.
    let zipped = get(None, true).await.unwrap();
    assert_eq!(zipped.headers()["content-encoding"], "gzip");
    assert_eq!(zipped.headers()["etag"].to_str().unwrap(), etag);
    let zipped = zipped.bytes().await.unwrap();
    let mut unzipped = Vec::new();
    std::io::Read::read_to_end(
        &mut flate2::read::GzDecoder::new(&zipped[..]),
        &mut unzipped,
    )
    .unwrap();
    assert_eq!(unzipped, plain);
    assert!(
        zipped.len() < plain.len(),
        "{} >= {}",
        zipped.len(),
        plain.len()
    );
    println!("results.bin: {} bytes, gzip {}", plain.len(), zipped.len());

    // A reload: 304 with no body, for the tag as sent, bare, or in a list.
    for tag in [
        etag.clone(),
        etag.trim_start_matches("W/").to_owned(),
        format!("\"x\", {etag}"),
    ] {
        let again = get(Some(&tag), true).await.unwrap();
        assert_eq!(again.status(), StatusCode::NOT_MODIFIED, "{tag}");
        assert_eq!(again.headers()["etag"].to_str().unwrap(), etag);
        assert!(again.bytes().await.unwrap().is_empty());
    }
    // Another query is another answer; so is the same one once a result has arrived.
    let other = s
        .http
        .get(format!("{url}&samples=0"))
        .bearer_auth(&s.alice)
        .header("If-None-Match", &etag)
        .send()
        .await
        .unwrap();
    assert_eq!(other.status(), StatusCode::OK);
    s.compute(3, Some(1)).await;
    let after = get(Some(&etag), false).await.unwrap();
    assert_eq!(after.status(), StatusCode::OK);
    assert_ne!(after.headers()["etag"].to_str().unwrap(), etag);
    assert_eq!(parse_results(&after.bytes().await.unwrap()).3.len(), 9);

    // The other downloads are compressed too.
    let csv = s
        .http
        .get(format!("{}/api/v1/jobs/{id}/samples.csv", s.base))
        .bearer_auth(&s.alice)
        .header("Accept-Encoding", "gzip")
        .send()
        .await
        .unwrap();
    assert_eq!(csv.status(), StatusCode::OK);
    assert_eq!(csv.headers()["content-encoding"], "gzip");
}

#[tokio::test]
async fn an_unknown_address_is_the_page_with_404_for_a_browser_and_json_for_the_api() {
    let s = Service::start().await;
    let html = "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8";
    for path in ["/nothing", "/jobs/1/nothing/else", "/assets"] {
        let r = s
            .http
            .get(format!("{}{path}", s.base))
            .header("Accept", html)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::NOT_FOUND, "{path}");
        assert!(r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/html"));
        assert!(r.text().await.unwrap().contains("/assets/app.js"));
    }
    // Not a navigation: the API's error shape, whatever the path.
    for (path, accept) in [("/nothing", "*/*"), ("/api/v1/nothing", html)] {
        let r = s
            .http
            .get(format!("{}{path}", s.base))
            .header("Accept", accept)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::NOT_FOUND, "{path}");
        let body: Value = r.json().await.unwrap();
        assert_eq!(body["error"]["code"], "not_found", "{path}");
    }
}

#[tokio::test]
async fn every_streamed_download_arrives_whole_when_gzipped() {
    // The downloads are streams of pages; gzip-encoded, each must still end cleanly (an
    // unfused stream polled after its end panicked in the compression layer and cut them).
    let s = Service::start().await;
    let id = s.submit(&spec(12)).await;
    s.compute(4, None).await;
    for file in [
        "points.csv",
        "points.json",
        "samples.csv",
        "points.parquet",
        "samples.parquet",
    ] {
        let url = format!("{}/api/v1/jobs/{id}/{file}", s.base);
        let plain = s.http.get(&url).bearer_auth(&s.alice).send().await.unwrap();
        assert_eq!(plain.status(), StatusCode::OK, "{file}");
        let plain = plain.bytes().await.unwrap();
        let zipped = s
            .http
            .get(&url)
            .bearer_auth(&s.alice)
            .header("Accept-Encoding", "gzip")
            .send()
            .await
            .unwrap();
        assert_eq!(zipped.status(), StatusCode::OK, "{file}");
        let gzip = zipped
            .headers()
            .get("content-encoding")
            .is_some_and(|v| v == "gzip");
        let body = zipped.bytes().await.expect(file);
        let body = if gzip {
            let mut out = Vec::new();
            std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&body[..]), &mut out)
                .expect(file);
            out
        } else {
            body.to_vec()
        };
        assert_eq!(body, plain.to_vec(), "{file}");
        println!("{file}: {} bytes, gzip {gzip}", plain.len());
    }
}
