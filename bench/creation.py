#!/usr/bin/env python3
"""Job creation through the server (not a test): how long `POST /api/v1/jobs` of a large job
takes, and the longest a small job submitted meanwhile waits for the one writer, which every
report and lease of the lab waits for too. For BIN and, run for run, an earlier build BASE_BIN.

Each run: a fresh database, `rotorsweep serve` with no worker and `--max-points` raised, a job of
POINTS points (POINTS / 2,000 values of alpha times 2,000 of s) sent on one thread, and from then
on a job of one point every 0.25 s on another, until WATCH seconds after the large one was
answered (the server writes its point rows meanwhile). Prints each run and the medians; a small
job that is not created (a 5xx, or no answer within 60 s) is counted, not timed.

Usage: python3 bench/creation.py      (from the workspace root)
Env:   BIN       the binary (default target/release/rotorsweep)
       BASE_BIN  an earlier build to run beside it (optional)
       POINTS    points of the large job (default 1000000; an old build takes tens of seconds
                 a million), RUNS (3), WATCH (5)
"""

import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
POINTS = int(os.environ.get("POINTS", "1000000"))
RUNS = int(os.environ.get("RUNS", "3"))
WATCH = float(os.environ.get("WATCH", "5"))


def big_spec(points):
    rows = -(-points // 2000)
    return {
        "name": "creation",
        "numerics": {"steps_per_period": 8, "discard": 0, "keep": 1},
        "sweep": [
            {"param": "alpha", "start": 0.1, "step": 0.0001,
             "stop": round(0.1 + (rows - 1) * 0.0001 + 0.00001, 6)},
            {"param": "s", "start": 0.5, "step": 0.001, "stop": 2.49951},
        ],
    }


SMALL = {"name": "small", "sweep": [{"param": "s", "values": [1.0]}]}


def post(url, token, spec, timeout=600):
    """Seconds until the 201, or None (another status, or no answer in `timeout`)."""
    req = urllib.request.Request(
        f"{url}/api/v1/jobs", data=json.dumps(spec).encode(), method="POST",
        headers={"Authorization": f"Bearer {token}", "Content-Type": "application/json"})
    t = time.perf_counter()
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            r.read()
            return time.perf_counter() - t if r.status == 201 else None
    except (urllib.error.HTTPError, urllib.error.URLError, TimeoutError) as e:
        print(f"  POST failed after {time.perf_counter() - t:.3f} s: {e}", file=sys.stderr)
        return None


def one_run(binary, tmp):
    """(seconds of the large creation, the slowest small job, small jobs not created)."""
    db = os.path.join(tmp, f"creation-{time.monotonic_ns()}.db")
    token = subprocess.run([binary, "user", "add", "bench", "--db", db], check=True,
                           capture_output=True, text=True).stdout.strip().splitlines()[-1]
    log = open(os.path.join(tmp, "server.log"), "a")
    server = subprocess.Popen(
        [binary, "serve", "--db", db, "--bind", "127.0.0.1:0", "--workers", "0",
         "--rate-limit", "0", "--user-rate-limit", "0", "--max-queued-points", "0",
         "--max-running-jobs", "0", "--max-points", str(POINTS)],
        stdout=subprocess.PIPE, stderr=log, text=True, env={**os.environ, "RUST_LOG": "warn"})
    try:
        url = None
        for line in server.stdout:
            m = re.match(r"listening on (http://\S+)", line)
            if m:
                url = m.group(1)
                break
        assert url, "the server did not start"
        big = {}
        thread = threading.Thread(target=lambda: big.update(t=post(url, token, big_spec(POINTS))))
        thread.start()
        worst, failed, answered = 0.0, 0, None
        while True:
            s = post(url, token, SMALL, timeout=60)
            if s is None:
                failed += 1
            else:
                worst = max(worst, s)
            if answered is None and not thread.is_alive():
                answered = time.monotonic()
            if answered is not None and time.monotonic() - answered > WATCH:
                break
            time.sleep(0.25)
        thread.join()
        return big.get("t"), worst, failed
    finally:
        server.terminate()
        server.wait(timeout=60)


def main():
    new = os.environ.get("BIN", os.path.join(ROOT, "target/release/rotorsweep"))
    base = os.environ.get("BASE_BIN")
    builds = [("new", new)] + ([("base", base)] if base else [])
    print(f"binary: {new}" + (f" beside {base}" if base else "")
          + f"; jobs of {POINTS} points, {RUNS} runs")
    print(f"machine: {os.cpu_count()} cores; load {os.getloadavg()}")
    got = {name: [] for name, _ in builds}
    with tempfile.TemporaryDirectory() as tmp:
        for run in range(1, RUNS + 1):
            for name, binary in builds:
                big, worst, failed = one_run(binary, tmp)
                got[name].append((big, worst, failed))
                shown = "not created" if big is None else f"{big:.3f} s"
                print(f"run {run}: {binary}: create {POINTS} points {shown}; small jobs "
                      f"meanwhile: the slowest {worst:.3f} s, {failed} not created")
    for name, runs in got.items():
        bigs = [b for b, _, _ in runs if b is not None]
        print(f"median ({name}): create "
              + (f"{statistics.median(bigs):.3f} s" if bigs else "never")
              + f", the slowest small job {statistics.median(w for _, w, _ in runs):.3f} s, "
              f"{sum(f for _, _, f in runs)} small jobs not created in all")


if __name__ == "__main__":
    main()
