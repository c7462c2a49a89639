#!/usr/bin/env python3
"""Dashboard benchmark (not a test). Starts a real `rotorsweep serve` on a temporary database,
computes the jobs with its in-process workers, then measures in headless Chromium (Debian's,
driven by playwright; never `playwright install`) and prints medians:

  1. fig. 1 cold (preset fig1: 1,467 points x 100 samples, results already computed): a fresh
     browser context each run (empty cache; the token put in its localStorage, so nothing is
     loaded before), navigation to the diagram drawn (every result drawn: the page's
     data-drawn-ms) and to the page complete (the boundary table too), goal < 300 ms; the bytes
     on the wire (Resource Timing's transferSize: compressed bodies and headers) of results.bin
     and of everything, goal <= 800 KB;
  2. fig. 1 reloaded in the same context: the same times, goal < 150 ms, the statuses the
     server answered results.bin with (304 expected) and the bytes on the wire;
  3. the frame time of a wheel zoom on a 250,000-point job (x 100 samples, tiny numerics),
     goal < 16.7 ms (one frame at 60 Hz), over ZOOMS zoom steps: the frame drawn at once (a
     preview of every k-th point, both panels; the diagram's own timer), dispatch to the next
     frame (requestAnimationFrame after it), and the full redraw that follows when the wheel
     pauses.

Usage: python3 bench/dashboard.py     (from the workspace root)
Env:   BIN     the rotorsweep binary (default target/release/rotorsweep, else target/debug)
       RUNS    cold loads and reloads of fig. 1 (default 5); ZOOMS  zoom steps (default 15)
       BIG     points of the big job (default 250000; 0 skips it); WORKERS  in-process workers
               (default 2)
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


# Resource Timing of the navigation and everything it loaded: bytes on the wire (transferSize:
# headers and the body as sent, compressed or not; about 300 B for a 304) and decoded.
TIMING_JS = """() => performance.getEntriesByType('navigation').concat(performance.getEntriesByType('resource'))
  .map((e) => [e.name, e.transferSize, e.encodedBodySize, e.decodedBodySize])"""


def load(page, go):
    """Loads fig. 1's job page with `go` (a goto or a reload); its times and bytes."""
    go(page)
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    page.wait_for_selector("main[data-drawn-ms]", timeout=60_000)
    complete = page.evaluate("performance.now()")
    drawn = float(page.get_attribute("main", "data-drawn-ms"))
    entries = page.evaluate(TIMING_JS)
    res = [e for e in entries if "results.bin" in e[0]]
    # The browser hands a revalidated answer to the page as its cached 200; what the server
    # sent shows in the bytes: headers alone (a 304) against a whole body (a 200).
    status = [304 if t < min(1000, enc) else 200 for _, t, enc, _ in res]
    return {
        "drawn": drawn, "complete": complete, "status": status, "requests": len(entries),
        "all": sum(e[1] for e in entries), "results": sum(e[1] for e in res),
        "results_body": sum(e[3] for e in res),
    }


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
        big = None
        if BIG:
            step = 4.4 / BIG
            big = have.get("big") or api(base, "/api/v1/jobs", token, {
                "name": "big", "model": {"alpha": 0.5},
                "numerics": {"steps_per_period": 8, "discard": 1, "keep": 100},
                "sweep": [{"param": "s", "start": 0.1, "stop": 0.1 + step * (BIG - 0.5), "step": step}],
            })["id"]
            wait_done(base, token, big, f"{BIG}-point job")

        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", headless=True, args=ARGS)
            state = {"cookies": [], "origins": [
                {"origin": base, "localStorage": [{"name": "rotorsweep.token", "value": token}]}]}
            print(f"load before: {os.getloadavg()[0]:.2f}")
            cold, reload = [], []
            page = None
            for _ in range(RUNS):
                if page is not None:
                    page.context.close()
                ctx = browser.new_context(viewport={"width": 1280, "height": 900}, storage_state=state)
                page = ctx.new_page()
                cold.append(load(page, lambda pg: pg.goto(f"{base}/jobs/{fig1}")))
                reload.append(load(page, lambda pg: pg.reload()))
            pts = page.get_attribute('canvas.diagram[data-var="x"]', "data-points")
            rows = len(api(base, f"/api/v1/jobs/{fig1}/boundaries", token)["boundaries"])
            for what, runs, goal in (("cold", cold, 300), ("reload", reload, 150)):
                med = {k: statistics.median(r[k] for r in runs) for k in runs[0] if k != "status"}
                each = ", ".join(f"{r['drawn']:.0f}" for r in runs)
                print(f"fig. 1 ({pts} points, {rows} boundaries) {what}, median of {RUNS}: drawn "
                      f"{med['drawn']:.0f} ms (goal < {goal}; runs {each}), "
                      f"complete {med['complete']:.0f} ms; on the wire: results.bin {med['results'] / 1e3:.1f} KB "
                      f"({med['results_body'] / 1e3:.1f} KB decoded), everything {med['all'] / 1e3:.1f} KB "
                      f"in {med['requests']:.0f} requests; results.bin answered "
                      f"{sorted({s for r in runs for s in r['status']})} (from its bytes on the wire)")
            print(f"load: {os.getloadavg()[0]:.2f}")
            page.context.close()
            if not BIG:
                browser.close()
                return
            ctx = browser.new_context(viewport={"width": 1280, "height": 900}, storage_state=state)
            page = ctx.new_page()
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
                  // The diagram's frame callback was asked for before this one: by the first
                  // callback the preview is drawn (read it then: on a slow machine the full
                  // drawing's timer may fire before the next frame); the next frame is when it
                  // shows.
                  requestAnimationFrame(() => {
                    const preview = [Number(c.dataset.renderMs), Number(c.dataset.stride)];
                    requestAnimationFrame(() => done([...preview, performance.now() - t0]));
                  });
                })""", dy)
                renders.append(r[0])
                strides.append(int(r[1]))
                frames.append(r[2])
                # The full drawing that follows once the wheel pauses.
                # (Polled from here: wait_for_function would evaluate a string, which the page's
                # Content-Security-Policy forbids.)
                t1 = time.time()
                while page.get_attribute('canvas.diagram[data-var="x"]', "data-stride") != "1":
                    if time.time() - t1 > 60:
                        sys.exit("the full drawing did not follow the preview within 60 s")
                    time.sleep(0.02)
                fulls.append(float(page.get_attribute('canvas.diagram[data-var="x"]', "data-full-render-ms")))
            print(f"{BIG}-point zoom, median of {ZOOMS}: frame (preview of every "
                  f"{int(statistics.median(strides))}th point) {statistics.median(renders):.1f} ms, "
                  f"dispatch to next frame {statistics.median(frames):.1f} ms; "
                  f"full redraw once the wheel pauses {statistics.median(fulls):.1f} ms "
                  f"(min {min(fulls):.1f}, max {max(fulls):.1f}); goal < 16.7 ms a frame")
            print(f"load after: {os.getloadavg()[0]:.2f}")
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=60)


if __name__ == "__main__":
    main()
