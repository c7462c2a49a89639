//! A real `rotorsweep worker` process driven by a test: started against a [`Server`], signalled
//! (STOP, CONT, TERM, KILL) as a cluster's faults would, its log read back.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use super::{Server, BIN};

/// A `rotorsweep worker` process; its stderr goes to a file (a full pipe cannot block it).
/// Dropping it kills the process.
pub struct Worker {
    pub child: Child,
    pub log: PathBuf,
}

impl Worker {
    pub fn start(dir: &Path, server: &Server, token: &str, name: &str, extra: &[&str]) -> Worker {
        let log = dir.join(format!("{name}.log"));
        let child = Command::new(BIN)
            .args(["worker", "--threads", "1", "--name", name])
            .args(extra)
            .env("ROTORSWEEP_SERVER", &server.base)
            .env("ROTORSWEEP_TOKEN", token)
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .expect("the worker starts");
        Worker { child, log }
    }

    pub fn signal(&self, sig: &str) {
        let status = Command::new("kill")
            .args([&format!("-{sig}"), &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success(), "kill -{sig}");
    }

    pub fn kill9(&mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
    }

    /// Waits for the exit (panics after `timeout`).
    pub fn wait(&mut self, timeout: Duration) -> ExitStatus {
        let log = self.log.clone();
        super::wait_exit(&mut self.child, timeout, || {
            format!(
                "worker still running after {timeout:?}; log:\n{}",
                std::fs::read_to_string(&log).unwrap_or_default()
            )
        })
    }

    /// SIGTERM, and an exit with status 0.
    pub fn stop(&mut self) {
        self.signal("TERM");
        let status = self.wait(Duration::from_secs(30));
        assert!(status.success(), "{status:?}; log:\n{}", self.log_text());
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// The count of its summary line, "rotorsweep worker: N points computed in ...".
    pub fn points_computed(&self) -> u64 {
        let log = self.log_text();
        log.lines()
            .filter(|l| l.contains("points computed"))
            .find_map(|l| l.strip_prefix("rotorsweep worker: "))
            .and_then(|l| l.split_whitespace().next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no summary line: {log}"))
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            // A stopped process cannot die until continued.
            let _ = Command::new("kill")
                .args(["-CONT", &self.child.id().to_string()])
                .status();
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Polls `f` every 10 ms until it gives Some (panics with `what` after `timeout`).
pub fn wait_for<T>(timeout: Duration, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(start.elapsed() < timeout, "{what}: not after {timeout:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// `n` quiet `rotorsweep worker` processes named `{prefix}{k}`: one thread each, leases of
/// `batch` points, each exiting once it has found no work for `idle_seconds`; their output is
/// dropped (wait on them to know they are done).
pub fn spawn_quiet(
    server: &Server,
    token: &str,
    n: usize,
    batch: u32,
    idle_seconds: u32,
    prefix: &str,
) -> Vec<Child> {
    (0..n)
        .map(|k| {
            Command::new(BIN)
                .args(["worker", "--threads", "1", "--batch", &batch.to_string()])
                .args(["--exit-when-idle", &idle_seconds.to_string()])
                .args(["--name", &format!("{prefix}{k}")])
                .env("ROTORSWEEP_SERVER", &server.base)
                .env("ROTORSWEEP_TOKEN", token)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("the worker starts")
        })
        .collect()
}
