//! Helpers of the service tests: the real `rotorsweep serve` on 127.0.0.1:0 over a database in
//! a temporary directory, users made with the real `rotorsweep user add`, real HTTP.
#![allow(dead_code)]

pub mod chain;
pub mod worker;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use reqwest::blocking::{Client, RequestBuilder};
use reqwest::Method;
use serde_json::Value;

pub const BIN: &str = env!("CARGO_BIN_EXE_rotorsweep");

/// `rotorsweep user add NAME --db DB [--admin]`; returns the token (the last stdout line).
pub fn user_add(db: &Path, name: &str, admin: bool) -> String {
    let mut cmd = Command::new(BIN);
    cmd.args(["user", "add", name, "--db"]).arg(db);
    if admin {
        cmd.arg("--admin");
    }
    let out = cmd.output().expect("rotorsweep user add runs");
    assert!(
        out.status.success(),
        "user add failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    stdout
        .lines()
        .last()
        .expect("a token line")
        .trim()
        .to_owned()
}

/// A pool worker token (it leases every user's jobs) of a new user `name`, made with the real
/// `rotorsweep user add` and `rotorsweep token create --pool`.
pub fn pool_token(db: &Path, name: &str) -> String {
    user_add(db, name, false);
    let out = Command::new(BIN)
        .args([
            "token", "create", "--user", name, "--pool", "--name", "pool", "--db",
        ])
        .arg(db)
        .output()
        .expect("rotorsweep token create runs");
    assert!(
        out.status.success(),
        "token create failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .last()
        .expect("a token line")
        .trim()
        .to_owned()
}

/// A response's status and JSON body (a string if the body is not JSON).
fn answer(r: reqwest::blocking::Response) -> (u16, Value) {
    let status = r.status().as_u16();
    let text = r.text().unwrap();
    (
        status,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

/// A running `rotorsweep serve`. Dropping it kills the process.
pub struct Server {
    pub child: Child,
    pub base: String,
    pub log: PathBuf,
    http: Client,
}

impl Server {
    /// Starts `rotorsweep serve --db DB --bind 127.0.0.1:0 --workers N` and waits for its
    /// `listening on http://ADDR` line. Its log (stderr) goes to `DB.N.log`, so that a full
    /// pipe can never block it.
    pub fn start(db: &Path, workers: usize) -> Server {
        Server::start_with(db, workers, &[])
    }

    pub fn start_with(db: &Path, workers: usize, extra: &[&str]) -> Server {
        Server::start_at(db, workers, "127.0.0.1:0", extra)
    }

    /// [`Server::start_with`] on the address `bind` (to restart a server on the port it had).
    pub fn start_at(db: &Path, workers: usize, bind: &str, extra: &[&str]) -> Server {
        let mut n = 0;
        let log = loop {
            let p = db.with_extension(format!("{n}.log"));
            if !p.exists() {
                break p;
            }
            n += 1;
        };
        let mut child = Command::new(BIN)
            .args(["serve", "--bind", bind, "--workers"])
            .arg(workers.to_string())
            .arg("--db")
            .arg(db)
            // Tests poll as fast as they like; the request budgets (per token, per user, per
            // anonymous address) are tested where they are asked for (a test that passes its
            // own --rate-limit, --user-rate-limit or --anon-rate-limit).
            .args(
                ["--rate-limit", "--user-rate-limit", "--anon-rate-limit"]
                    .into_iter()
                    .filter(|flag| !extra.contains(flag))
                    .flat_map(|flag| [flag, "0"]),
            )
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .expect("rotorsweep serve starts");
        let mut line = String::new();
        let mut stdout = BufReader::new(child.stdout.take().unwrap());
        stdout.read_line(&mut line).unwrap();
        let base = match line.trim().strip_prefix("listening on ") {
            Some(url) => url.to_owned(),
            None => {
                let _ = child.kill();
                panic!(
                    "no `listening on` line but {line:?}; log:\n{}",
                    std::fs::read_to_string(&log).unwrap_or_default()
                );
            }
        };
        // Keep reading stdout so that the server never blocks on a full pipe.
        std::thread::spawn(move || {
            let mut sink = String::new();
            while stdout.read_line(&mut sink).map(|n| n > 0).unwrap_or(false) {
                sink.clear();
            }
        });
        Server {
            child,
            base,
            log,
            http: Client::builder()
                .timeout(Duration::from_secs(60))
                .build()
                .unwrap(),
        }
    }

    pub fn req(&self, method: Method, path: &str, token: Option<&str>) -> RequestBuilder {
        let r = self.http.request(method, format!("{}{path}", self.base));
        match token {
            Some(t) => r.bearer_auth(t),
            None => r,
        }
    }

    /// A call's status and JSON body (a string if the body is not JSON).
    pub fn call(&self, method: Method, path: &str, token: &str) -> (u16, Value) {
        answer(self.req(method, path, Some(token)).send().unwrap())
    }

    /// A call with a JSON body: its status and JSON body (a string if the body is not JSON).
    pub fn send_json(&self, method: Method, path: &str, token: &str, body: &Value) -> (u16, Value) {
        answer(
            self.req(method, path, Some(token))
                .json(body)
                .send()
                .unwrap(),
        )
    }

    /// [`Server::send_json`] with POST.
    pub fn post(&self, path: &str, token: &str, body: &Value) -> (u16, Value) {
        self.send_json(Method::POST, path, token, body)
    }

    pub fn get(&self, path: &str, token: &str) -> (u16, Value) {
        self.call(Method::GET, path, token)
    }

    /// POST /api/v1/jobs with a JSON body; the job id.
    pub fn submit(&self, spec: &Value, token: &str) -> String {
        let r = self
            .req(Method::POST, "/api/v1/jobs", Some(token))
            .json(spec)
            .send()
            .unwrap();
        assert_eq!(r.status().as_u16(), 201);
        let job: Value = r.json().unwrap();
        // Queued, unless the shared result cache already served some points.
        assert!(
            job["state"] == "queued" || job["progress"]["cached"].as_u64() > Some(0),
            "{job}"
        );
        job["id"].as_str().expect("a string id").to_owned()
    }

    pub fn job(&self, id: &str, token: &str) -> Value {
        let (status, job) = self.get(&format!("/api/v1/jobs/{id}"), token);
        assert_eq!(status, 200, "{job}");
        job
    }

    /// Polls the job until it is done (panics after `timeout`).
    pub fn wait_done(&self, id: &str, token: &str, timeout: Duration) -> Value {
        let start = Instant::now();
        loop {
            let job = self.job(id, token);
            if job["state"] == "done" {
                return job;
            }
            assert!(
                start.elapsed() < timeout,
                "job {id} not done after {timeout:?}: {job}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Every finished point, paging with `limit`; asserts pages are in index order.
    /// Every finished point of job `id`, paged `limit` at a time, each without its
    /// `computed_by` (who computed a point is not part of its result: `rotorsweep sweep` does
    /// not write it, and the tests compare these with its output). [`Server::all_points_as_served`]
    /// keeps it.
    pub fn all_points(&self, id: &str, token: &str, limit: u64) -> Vec<Value> {
        let mut points = self.all_points_as_served(id, token, limit);
        for p in &mut points {
            if let Some(map) = p.as_object_mut() {
                map.remove("computed_by");
            }
        }
        points
    }

    /// Every finished point of job `id` as the API serves it.
    pub fn all_points_as_served(&self, id: &str, token: &str, limit: u64) -> Vec<Value> {
        let mut out: Vec<Value> = Vec::new();
        let mut offset = Some(0u64);
        while let Some(o) = offset {
            let (status, page) = self.get(
                &format!("/api/v1/jobs/{id}/points?offset={o}&limit={limit}"),
                token,
            );
            assert_eq!(status, 200, "{page}");
            let points = page["points"].as_array().unwrap();
            assert!(points.len() as u64 <= limit);
            out.extend(points.iter().cloned());
            offset = page["next_offset"].as_u64();
        }
        out
    }

    /// Sends SIGTERM and waits for the exit (panics after `timeout`).
    pub fn terminate(&mut self, timeout: Duration) -> ExitStatus {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let log = self.log.clone();
        wait_exit(&mut self.child, timeout, || {
            let text = std::fs::read_to_string(&log).unwrap_or_default();
            format!("still running {timeout:?} after SIGTERM; log:\n{text}")
        })
    }

    /// SIGKILL, no chance to clean up.
    pub fn kill9(&mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
    }

    /// A metric's value in the server's /metrics text (panics if it has none).
    pub fn metric(&self, name: &str) -> f64 {
        self.metric_as(name, None)
    }

    /// [`Server::metric`] as the caller with `token` sees it (the spot-check counters are
    /// shown to admins only).
    pub fn metric_as(&self, name: &str, token: Option<&str>) -> f64 {
        let text = self
            .req(Method::GET, "/metrics", token)
            .send()
            .unwrap()
            .text()
            .unwrap();
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{name} ")))
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or_else(|| panic!("no {name} in /metrics:\n{text}"))
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Runs `rotorsweep sweep --spec SPEC --out DIR/NAME.json` and returns its points by index.
pub fn local_sweep(dir: &Path, spec: &Value, name: &str) -> Vec<Value> {
    run_sweep(dir, spec, name, false).0
}

/// [`local_sweep`] with `--summary DIR/NAME.summary.json` (the analysis routes' JSON): the points
/// and the summary.
pub fn local_sweep_with_summary(dir: &Path, spec: &Value, name: &str) -> (Vec<Value>, Value) {
    let (points, summary) = run_sweep(dir, spec, name, true);
    (points, summary.expect("a summary was asked for"))
}

fn run_sweep(dir: &Path, spec: &Value, name: &str, summary: bool) -> (Vec<Value>, Option<Value>) {
    let spec_path = dir.join(format!("{name}.spec.json"));
    std::fs::write(&spec_path, spec.to_string()).unwrap();
    let out = dir.join(format!("{name}.json"));
    let summary_path = dir.join(format!("{name}.summary.json"));
    let mut cmd = Command::new(BIN);
    cmd.args(["sweep", "--threads", "2", "--spec"])
        .arg(&spec_path)
        .arg("--out")
        .arg(&out);
    if summary {
        cmd.arg("--summary").arg(&summary_path);
    }
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "sweep failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let read =
        |p: &Path| -> Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    let points = read(&out)["points"].as_array().unwrap().clone();
    (points, summary.then(|| read(&summary_path)))
}

/// Runs `f` on a fresh current-thread runtime (for reading the database with the store).
pub fn block_on<F: std::future::Future>(f: F) -> F::Output {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
        .block_on(f)
}

/// Asserts the API's error shape with `code` (and `field`, if given).
pub fn assert_error(body: &Value, code: &str, field: Option<&str>) {
    let e = &body["error"];
    assert_eq!(e["code"], code, "{body}");
    assert!(
        e["message"].as_str().is_some_and(|m| !m.is_empty()),
        "{body}"
    );
    assert!(
        e.as_object().is_some_and(|o| o.contains_key("field")),
        "{body}"
    );
    if let Some(f) = field {
        assert_eq!(e["field"], f, "{body}");
    }
}

/// Waits for `child` to exit; panics with `why()` once `timeout` has passed.
pub fn wait_exit(child: &mut Child, timeout: Duration, why: impl Fn() -> String) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        assert!(start.elapsed() < timeout, "{}", why());
        std::thread::sleep(Duration::from_millis(20));
    }
}
