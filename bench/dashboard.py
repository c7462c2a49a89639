#!/usr/bin/env python3
"""Dashboard benchmark (not a test). Starts a real `rotorsweep serve` on a temporary database,
computes the jobs with its in-process workers, then measures in headless Chromium (Debian's,
driven by playwright; never `playwright install`) and prints medians:

  1. navigation to the finished fig. 1 diagram (preset fig1: 1,467 points x 100 samples, both
     panels drawn, results already computed), goal < 1 s, over RUNS fresh page loads;
  2. the bytes transferred for it (the results.bin pages; and everything the page loads);
  3. the frame time of a wheel zoom on a 250,000-point job (x 100 samples, tiny numerics),
     goal < 50 ms, over ZOOMS zoom steps: the frame drawn at once (a preview of every k-th
     point, both panels; the diagram's own timer), dispatch to the next frame
     (requestAnimationFrame after it), and the full redraw that follows when the wheel pauses.

Usage: python3 bench/dashboard.py     (from the workspace root)
Env:   BIN     the rotorsweep binary (default target/release/rotorsweep, else target/debug)
       RUNS    page loads of fig. 1 (default 5); ZOOMS  zoom steps (default 15)
       BIG     points of the big job (default 250000); WORKERS  in-process workers (default 2)
       DB      a database file to keep between runs (its finished jobs named "fig1" and "big"
               are reused; computing the big job takes minutes here)
"""

import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

from playwright.sync_api import sync_playwright

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]
RUNS = int(os.environ.get("RUNS", "5"))
ZOOMS = int(os.environ.get("ZOOMS", "15"))
BIG = int(os.environ.get("BIG", "250000"))


def binary():
    if os.environ.get("BIN"):
        return os.environ["BIN"]
    for p in ["target/release/rotorsweep", "target/debug/rotorsweep"]:
        if os.path.exists(os.path.join(ROOT, p)):
            return os.path.join(ROOT, p)
    sys.exit("build the binary first: cargo build --release -p rotorsweep")


def api(base, path, token, body=None):
    req = urllib.request.Request(base + path, method="POST" if body else "GET")
    req.add_header("Authorization", "Bearer " + token)
    data = None
    if body is not None:
        req.add_header("Content-Type", "application/json")
        data = json.dumps(body).encode()
    with urllib.request.urlopen(req, data, timeout=60) as r:
        return json.loads(r.read())


def wait_done(base, token, jid, what):
    t0 = time.time()
    while True:
        j = api(base, f"/api/v1/jobs/{jid}", token)
        if j["state"] == "done":
            print(f"{what}: computed in {time.time() - t0:.1f} s ({j['progress']['total']} points)")
            return
        time.sleep(1)


def main():
    bin_ = binary()
    tmp = tempfile.mkdtemp()
    db = os.environ.get("DB") or os.path.join(tmp, "bench.db")
    name = f"bench{os.getpid()}"
    token = subprocess.check_output([bin_, "user", "add", name, "--db", db], text=True).split()[-1]
    server = subprocess.Popen(
        [bin_, "serve", "--db", db, "--bind", "127.0.0.1:0", "--workers", os.environ.get("WORKERS", "2")],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        line = server.stdout.readline()
        base = re.search(r"listening on (http://\S+)", line).group(1)
        print(f"binary: {bin_}; server {base}")
        have = {j["name"]: j["id"] for j in api(base, "/api/v1/jobs?state=done", token)["jobs"]}
        fig1 = have.get("fig1") or api(base, "/api/v1/jobs", token, {"preset": "fig1", "name": "fig1"})["id"]
        wait_done(base, token, fig1, "fig. 1")
        step = 4.4 / BIG
        big = have.get("big") or api(base, "/api/v1/jobs", token, {
            "name": "big", "model": {"alpha": 0.5},
            "numerics": {"steps_per_period": 8, "discard": 1, "keep": 100},
            "sweep": [{"param": "s", "start": 0.1, "stop": 0.1 + step * (BIG - 0.5), "step": step}],
        })["id"]
        wait_done(base, token, big, f"{BIG}-point job")

        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", headless=True, args=ARGS)
            ctx = browser.new_context(viewport={"width": 1280, "height": 900})
            page = ctx.new_page()
            page.goto(f"{base}/#token={token}")
            page.wait_for_selector("table.jobs")
            loads, results_bytes, all_bytes = [], [], []
            for _ in range(RUNS):
                sizes = {"results": 0, "all": 0}

                def on_response(r, sizes=sizes):
                    try:
                        n = len(r.body())
                    except Exception:
                        n = 0
                    sizes["all"] += n
                    if "results.bin" in r.url:
                        sizes["results"] += n

                page.on("response", on_response)
                page.goto(f"{base}/jobs/{fig1}")
                page.wait_for_selector("main[data-complete='1']", timeout=60_000)
                loads.append(page.evaluate("performance.now()"))
                page.remove_listener("response", on_response)
                results_bytes.append(sizes["results"])
                all_bytes.append(sizes["all"])
            pts = page.get_attribute('canvas.diagram[data-var="x"]', "data-points")
            print(f"fig. 1 ({pts} points): navigation to finished diagram, median of {RUNS}: "
                  f"{statistics.median(loads):.0f} ms (runs: {', '.join(f'{v:.0f}' for v in loads)})")
            print(f"fig. 1 bytes: results.bin {statistics.median(results_bytes) / 1e6:.2f} MB, "
                  f"all responses {statistics.median(all_bytes) / 1e6:.2f} MB "
                  f"(page and assets revalidate: 304s)")

            t0 = time.time()
            page.goto(f"{base}/jobs/{big}")
            page.wait_for_selector("main[data-complete='1']", timeout=600_000)
            print(f"{BIG}-point job: loaded and drawn in {page.evaluate('performance.now()') / 1e3:.1f} s "
                  f"(wall {time.time() - t0:.1f} s)")
            renders, frames, fulls, strides = [], [], [], []
            for k in range(ZOOMS):
                # Alternate in and out so that every step redraws most of the points.
                dy = -240 if k % 2 == 0 else 240
                r = page.evaluate("""(dy) => new Promise((done) => {
                  const c = document.querySelector('canvas.diagram[data-var="x"]');
                  const b = c.getBoundingClientRect();
                  const t0 = performance.now();
                  c.dispatchEvent(new WheelEvent('wheel', {deltaY: dy, clientX: b.left + b.width / 2,
                    clientY: b.top + b.height / 2, bubbles: true, cancelable: true}));
                  requestAnimationFrame(() => requestAnimationFrame(() =>
                    done([Number(c.dataset.renderMs), performance.now() - t0])));
                })""", dy)
                renders.append(r[0])
                frames.append(r[1])
                strides.append(int(page.get_attribute('canvas.diagram[data-var="x"]', "data-stride") or 1))
                # The full drawing that follows once the wheel pauses.
                page.wait_for_function(
                    "document.querySelector('canvas.diagram[data-var=\"x\"]').dataset.stride === '1'")
                fulls.append(float(page.get_attribute('canvas.diagram[data-var="x"]', "data-full-render-ms")))
            print(f"{BIG}-point zoom, median of {ZOOMS}: frame (preview of every "
                  f"{int(statistics.median(strides))}th point) {statistics.median(renders):.1f} ms, "
                  f"dispatch to next frame {statistics.median(frames):.1f} ms; "
                  f"full redraw once the wheel pauses {statistics.median(fulls):.1f} ms "
                  f"(min {min(fulls):.1f}, max {max(fulls):.1f})")
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=60)


if __name__ == "__main__":
    main()
