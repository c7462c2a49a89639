"""The dashboard in a real headless Chromium against a real `rotorsweep serve` with real
in-process workers (started by .ci/browser.sh, which passes the URL and two users' tokens).

It signs in with a /#token= link, watches a job's progress change in the list, counts the
diagram's drawn pixels twice while the job runs (the count must grow) and once finished (both panels),
zooms (the axis range must change), clicks a drawn sample (the inspector's four panels must
be drawn), checks that another user sees no owner actions, draws a two-axis job's maps, a
continuation's two branches (two-pixel dots, both colours) and a chain point's inspector, and
checks the 401 message and sign-out. Then issue 18's cases: markup in the address, in a job's
name, in a remote worker's name and in a failed point's error (a private `serve --workers 0`
and a real `rotorsweep worker --name '<img ...>'`) is shown as text and runs nothing; no
request after a #token= or ?token= sign-in carries a Referer or the token; a link with another
user's token asks before it switches users. Last, the API reference page (/api/docs) lists
every operation of the served openapi.json with its access class. Any console error, page error, failed request,
HTTP error answer, CSP violation or dialog fails the run. Screenshots go to $OUT
(target/browser).

Env: BASE_URL, TOKEN_ALICE, TOKEN_BOB, OUT; SLOW_SECONDS (default 15), how long the diagram
job should run; ROTORSWEEP_BIN (default target/debug/rotorsweep), for the private server.
"""

import json
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request

from playwright.sync_api import sync_playwright

BASE = os.environ["BASE_URL"].rstrip("/")
ALICE = os.environ["TOKEN_ALICE"]
BOB = os.environ["TOKEN_BOB"]
OUT = os.environ.get("OUT", "target/browser")
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
# The binary, for a private server of the hostile-worker checks (.ci/browser.sh's build).
BIN = os.environ.get("ROTORSWEEP_BIN", "target/debug/rotorsweep")
ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]

# Counts the pixels of a canvas's plot area (data-plot, CSS pixels; one pixel inset so the
# frame is not counted) that are none of the `ignore` colours (white background by default).
COUNT_JS = """([sel, ignore]) => {
  const c = document.querySelector(sel);
  if (!c || !c.dataset.plot) return -1;
  const [l, t, w, h] = c.dataset.plot.split(',').map(Number);
  const dpr = c.width / c.clientWidth;
  const x = Math.round(l * dpr) + 1, y = Math.round(t * dpr) + 1;
  const d = c.getContext('2d').getImageData(x, y, Math.floor(w * dpr) - 2, Math.floor(h * dpr) - 2).data;
  const skip = new Set(ignore);
  let n = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (!skip.has((d[i] << 16) | (d[i + 1] << 8) | d[i + 2])) n++;
  }
  return n;
}"""

# The CSS position (page coordinates) of a drawn pixel near the middle of a canvas's plot area.
FIND_JS = """(sel) => {
  const c = document.querySelector(sel);
  const [l, t, w, h] = c.dataset.plot.split(',').map(Number);
  const dpr = c.width / c.clientWidth;
  const W = Math.floor(w * dpr), H = Math.floor(h * dpr);
  const x0 = Math.round(l * dpr), y0 = Math.round(t * dpr);
  const d = c.getContext('2d').getImageData(x0, y0, W, H).data;
  const r = c.getBoundingClientRect();
  let best = null, bestD = Infinity;
  for (let y = 2; y < H - 2; y++) for (let x = 2; x < W - 2; x++) {
    const i = 4 * (y * W + x);
    if (d[i] === 255 && d[i + 1] === 255 && d[i + 2] === 255) continue;
    const dd = (x - W / 2) ** 2 + (y - H / 2) ** 2;
    if (dd < bestD) { bestD = dd; best = [x, y]; }
  }
  if (!best) return null;
  return [r.left + window.scrollX + (x0 + best[0]) / dpr, r.top + window.scrollY + (y0 + best[1]) / dpr];
}"""

# FIND_JS for a pixel of a colour (not a grey: the frame, the LLE panel's zero line), in
# viewport coordinates (what the mouse takes once the canvas is scrolled into view).
FIND_COLOURED_JS = FIND_JS.replace(
    "if (d[i] === 255 && d[i + 1] === 255 && d[i + 2] === 255) continue;",
    "if (d[i] === d[i + 1] && d[i + 1] === d[i + 2]) continue;").replace(
    "r.left + window.scrollX + ", "r.left + ").replace("r.top + window.scrollY + ", "r.top + ")
assert FIND_COLOURED_JS.count("scroll") == 0

WHITE = 0xFFFFFF
UNFINISHED = 0xEEEEEE


# Counts the pixels of a canvas's plot area that are exactly the colour `rgb` (0xRRGGBB).
COLOUR_JS = """([sel, rgb]) => {
  const c = document.querySelector(sel);
  if (!c || !c.dataset.plot) return -1;
  const [l, t, w, h] = c.dataset.plot.split(',').map(Number);
  const dpr = c.width / c.clientWidth;
  const d = c.getContext('2d').getImageData(Math.round(l * dpr), Math.round(t * dpr), Math.floor(w * dpr), Math.floor(h * dpr)).data;
  let n = 0;
  for (let i = 0; i < d.length; i += 4) if (((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]) === rgb) n++;
  return n;
}"""
UP, DOWN = 0x1F5FBF, 0xE08214

# Counts the pixels of a canvas's plot area of the colour `rgb` whose left and right
# neighbours are both of another colour.
LONE_JS = """([sel, rgb]) => {
  const c = document.querySelector(sel);
  const [l, t, w, h] = c.dataset.plot.split(',').map(Number);
  const dpr = c.width / c.clientWidth;
  const W = Math.floor(w * dpr), H = Math.floor(h * dpr);
  const d = c.getContext('2d').getImageData(Math.round(l * dpr), Math.round(t * dpr), W, H).data;
  const is = (x, y) => x >= 0 && x < W && ((d[4 * (y * W + x)] << 16) | (d[4 * (y * W + x) + 1] << 8) | d[4 * (y * W + x) + 2]) === rgb;
  let n = 0;
  for (let y = 0; y < H; y++) for (let x = 0; x < W; x++) if (is(x, y) && !is(x - 1, y) && !is(x + 1, y)) n++;
  return n;
}"""


# Issue 20: the colour of every pixel of a figure route's PNG (0xRRGGBB -> count), decoded by
# the browser without colour management.
PNG_COLOURS_JS = """async ([url, token]) => {
  const r = await fetch(url, { headers: { Authorization: 'Bearer ' + token } });
  if (!r.ok) return { error: r.status };
  const bmp = await createImageBitmap(await r.blob(), { colorSpaceConversion: 'none', premultiplyAlpha: 'none' });
  const c = new OffscreenCanvas(bmp.width, bmp.height);
  const x = c.getContext('2d');
  x.drawImage(bmp, 0, 0);
  const d = x.getImageData(0, 0, bmp.width, bmp.height).data;
  const m = {};
  for (let i = 0; i < d.length; i += 4) {
    const k = (d[i] << 16) | (d[i + 1] << 8) | d[i + 2];
    m[k] = (m[k] || 0) + 1;
  }
  return m;
}"""


def same_palette(page, canvas, legend, job, token):
    """Every regime of the page's legend: its swatch is the palette's colour of the class, the
    canvas has pixels of exactly that colour, and the job's diagram.png (the figure a reader
    downloads) has pixels of it too; the page's palette is the one /assets/palette.js serves."""
    palette = dict(page.evaluate(
        "async () => (await import('/assets/regimes.js')).REGIME_CLASSES.map((c) => [c.key, c.colour])"))
    assert len(palette) == 19 and len(set(palette.values())) == 11, palette
    entries = page.eval_on_selector_all(
        f"{legend} .entry", "es => es.map((e) => [e.dataset.key, e.dataset.colour])")
    assert entries, f"no legend entries in {legend}"
    png = page.evaluate(PNG_COLOURS_JS, [f"/api/v1/jobs/{job}/diagram.png", token])
    assert "error" not in png, png
    png = {int(k): v for k, v in png.items()}
    for key, colour in entries:
        assert palette[key] == colour, (key, colour, palette[key])
        rgb = int(colour[1:], 16)
        on_page = page.evaluate(COLOUR_JS, [canvas, rgb])
        print(f"palette {key} {colour}: page {on_page} px, PNG {png.get(rgb, 0)} px")
        # Diverged points have no sample in the plot: the page ticks them under the axis,
        # the PNG crosses them along the bottom, both in the diverged colour.
        assert (on_page > 0 or key == "diverged") and png.get(rgb, 0) > 0, (key, colour, on_page, png.get(rgb, 0))
    return len(entries)


LABELS_JS = """(sel) => [...document.querySelectorAll(sel)].filter((c) => c.dataset.labels)
  .map((c) => [c.id || c.dataset.var || c.dataset.panel, c.clientWidth, c.clientHeight, JSON.parse(c.dataset.labels)])"""


def labels_fit(page, sel, what):
    """Every axis label of the canvases `sel` (their data-labels: text and box as drawn) lies
    inside its canvas; the y axis name is clear of the y tick labels and the x axis name below
    the x tick labels; tick labels read as numbers in order (a cut sign or digit, or labels
    that all read the same, would break the order) and the x ones do not overlap."""
    found = page.evaluate(LABELS_JS, sel)
    assert found, f"no labelled canvas for {sel}"
    for name, w, h, boxes in found:
        for b in boxes:
            assert b[1] >= 0 and b[3] <= w and b[2] >= 0 and b[4] <= h, f"{what} {name}: {b} outside {w}x{h}"
        ys = [b for b in boxes if b[5] == "y"]
        xs = [b for b in boxes if b[5] == "x"]
        yname = next(b for b in boxes if b[5] == "yname")
        xname = next(b for b in boxes if b[5] == "xname")
        assert all(yname[3] <= b[1] for b in ys), f"{what} {name}: the y name {yname} overlaps {ys}"
        assert all(xname[2] >= b[4] for b in xs), f"{what} {name}: the x name {xname} overlaps {xs}"
        for group in (ys, xs):
            vals = [float(b[0]) for b in group]
            assert all(a < b for a, b in zip(vals, vals[1:])), f"{what} {name}: tick labels {[b[0] for b in group]}"
        assert all(a[3] <= b[1] for a, b in zip(xs, xs[1:])), f"{what} {name}: x labels overlap {xs}"
    return [[b[0] for b in boxes if b[5] == "y"] for _, _, _, boxes in found]


# [pixels of a colour (not grey) whose left and right neighbours are both of another colour,
# all pixels of a colour] in a canvas's plot area.
LONE_ANY_JS = """(sel) => {
  const c = document.querySelector(sel);
  const [l, t, w, h] = c.dataset.plot.split(',').map(Number);
  const dpr = c.width / c.clientWidth;
  const W = Math.floor(w * dpr), H = Math.floor(h * dpr);
  const d = c.getContext('2d').getImageData(Math.round(l * dpr), Math.round(t * dpr), W, H).data;
  const at = (x, y) => (x < 0 || x >= W) ? -1 : ((d[4 * (y * W + x)] << 16) | (d[4 * (y * W + x) + 1] << 8) | d[4 * (y * W + x) + 2]);
  let lone = 0, all = 0;
  for (let y = 1; y < H - 1; y++) for (let x = 1; x < W - 1; x++) {
    const i = 4 * (y * W + x);
    if (d[i] === d[i + 1] && d[i + 1] === d[i + 2]) continue;
    all++;
    const v = at(x, y);
    if (at(x - 1, y) !== v && at(x + 1, y) !== v) lone++;
  }
  return [lone, all];
}"""


def api(path, token, body=None, method=None, base=None):
    req = urllib.request.Request((base or BASE) + path, method=method or ("POST" if body else "GET"))
    req.add_header("Authorization", "Bearer " + token)
    data = None
    if body is not None:
        req.add_header("Content-Type", "application/json")
        data = json.dumps(body).encode()
    with urllib.request.urlopen(req, data, timeout=30) as r:
        return json.loads(r.read() or b"null")


# Reports every Content-Security-Policy violation of every document the page loads to the
# test (window.__cspViolation is a binding to Python), and a script a hostile string would
# run sets window.__xss (the payloads below say so): both must stay silent.
CSP_JS = """document.addEventListener('securitypolicyviolation', (e) =>
  window.__cspViolation(`${e.violatedDirective} blocked ${e.blockedURI || 'inline'} at ${e.sourceFile}:${e.lineNumber}`));"""
XSS = '<img src=x onerror="window.__xss=1;alert(1)">'


class Watch:
    """Collects console errors, page errors, failed requests, HTTP error answers, CSP
    violations and dialogs (alert, confirm: none is expected unless a test says so)."""

    def request_failed(self, r):
        # A request the page itself cancelled when the test navigated on (the hostile links
        # follow each other quickly) is no failure of the server's; any other is.
        if "ERR_ABORTED" in (r.failure or ""):
            return
        self.problems.append(f"request failed: {r.url} {r.failure}")

    def __init__(self, page, name, allow_401=False, allow_dialogs=False, allow_400=False):
        self.problems = []
        self.name = name
        self.page = page
        self.allow_401 = allow_401
        # The new-job form's test posts a bad spec on purpose: its 400 is the answer it wants.
        self.allow_400 = allow_400
        page.on("console", self.console)
        page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        page.on("requestfailed", self.request_failed)
        page.on("response", self.response)
        page.expose_function("__cspViolation", lambda v: self.problems.append(f"CSP violation: {v}"))
        page.add_init_script(CSP_JS)
        if not allow_dialogs:
            page.on("dialog", self.dialog)

    def dialog(self, d):
        self.problems.append(f"dialog: {d.type} {d.message!r}")
        d.dismiss()

    def console(self, msg):
        if msg.type != "error":
            return
        if self.allow_401 and "401" in msg.text:
            return
        if self.allow_400 and "400" in msg.text:
            return
        self.problems.append(f"console error: {msg.text}")

    def response(self, r):
        if r.status >= 400 and not (self.allow_401 and r.status == 401) and not (self.allow_400 and r.status == 400):
            self.problems.append(f"HTTP {r.status}: {r.url}")

    def check(self):
        assert self.page.evaluate("window.__xss") is None, f"{self.name}: a hostile string ran script"
        assert not self.problems, f"{self.name}: " + "; ".join(self.problems)


def wait_until(f, timeout, what):
    end = time.time() + timeout
    while time.time() < end:
        v = f()
        if v:
            return v
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def count(page, sel, ignore=(WHITE,)):
    return page.evaluate(COUNT_JS, [sel, list(ignore)])


def shot(page, name):
    os.makedirs(OUT, exist_ok=True)
    page.screenshot(path=os.path.join(OUT, name), full_page=True)


# The headers every answer carries (crates/server/src/http/security.rs).
SECURITY_HEADERS = {
    "content-security-policy": "default-src 'self'; script-src 'self'; style-src 'self'; "
    "img-src 'self' data: blob:; connect-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'",
    "referrer-policy": "no-referrer",
    "x-content-type-options": "nosniff",
    "x-frame-options": "DENY",
}
TINY = {"steps_per_period": 64, "discard": 5, "keep": 16}


def check_headers(response, what):
    for name, value in SECURITY_HEADERS.items():
        got = response.headers.get(name)
        assert got == value, f"{what}: {name} is {got!r}"


def no_markup(page, what):
    """The hostile markup was not parsed: the dashboard draws no <img> at all."""
    n = page.evaluate("document.querySelectorAll('img').length")
    assert n == 0, f"{what}: {n} <img> element(s) in the page"


def clean_requests(requests, secret, what):
    """No request carries `secret` in its address or a Referer, and none has a Referer at all
    (Referrer-Policy: no-referrer). Returns how many were looked at."""
    for r in requests:
        assert secret not in r.url, f"{what}: the token is in the address of {r.url}"
        headers = r.all_headers()
        assert "referer" not in headers, f"{what}: {r.url} was sent with Referer {headers['referer']!r}"
    return len(requests)


def hostile_links(browser, jid):
    """Markup in the address and in a job's name is shown as text and runs nothing."""
    ctx = browser.new_context(viewport={"width": 1280, "height": 900})
    page = ctx.new_page()
    watch = Watch(page, "hostile links")
    page.goto(f"{BASE}/#token={ALICE}")
    page.wait_for_selector("table.jobs")
    enc = urllib.parse.quote(XSS, safe="")
    for path, shown in [
        (f"/jobs/{enc}", f"No such job: {XSS}"),
        (f"/jobs/{enc}/points/3", f"No such job: {XSS}"),
        (f"/jobs/{jid}/points/{enc}", f"No such point: {XSS} of job {jid}"),
        ("/jobs/007", "No such job: 007"),
        ("/jobs/1e3/points/0x1", "No such job: 1e3"),
        ("/jobs/%E0%A4%A", "No such page."),
    ]:
        r = page.goto(BASE + path)
        check_headers(r, path)
        page.wait_for_selector("#not-found")
        text = page.inner_text("#not-found")
        assert shown in text, f"{path}: {text!r}"
        no_markup(page, path)
    print(f"hostile addresses: shown as text ({len(XSS)}-character payload)")
    # A job named with markup, made through the API: the list, the job page and its
    # inspector show the name as text.
    hid = api("/api/v1/jobs", ALICE, {"name": XSS, "model": {"alpha": 0.5}, "numerics": TINY,
                                       "sweep": [{"param": "s", "values": [0.5, 0.6]}]})["id"]
    wait_until(lambda: api(f"/api/v1/jobs/{hid}", ALICE)["state"] == "done", 120, "the named job")
    page.goto(BASE + "/")
    page.wait_for_selector(f'tr[data-job="{hid}"]')
    assert page.inner_text(f'tr[data-job="{hid}"] a') == XSS
    page.click(f'tr[data-job="{hid}"] a')
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    assert page.inner_text("#j-title") == XSS
    no_markup(page, "the job page")
    shot(page, "hostile-name.png")
    watch.check()
    ctx.close()


def sign_in_links(browser, jid):
    """A sign-in link's token reaches no Referer and leaves the address bar; a link never
    replaces a signed-in user without the user's yes."""
    ctx = browser.new_context(viewport={"width": 1280, "height": 900})
    page = ctx.new_page()
    watch = Watch(page, "sign-in links", allow_401=True)
    requests = []
    page.on("request", requests.append)
    r = page.goto(f"{BASE}/#token={ALICE}")
    check_headers(r, "the page")
    page.wait_for_selector(f'tr[data-job="{jid}"]')
    assert "token" not in page.url, page.url
    page.click(f'tr[data-job="{jid}"] a')
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    page.wait_for_load_state("networkidle")
    n = clean_requests(requests, ALICE, "#token= link")
    print(f"sign-in by #token=: {n} requests, none with a Referer or the token in its address")

    # The old ?token= still signs in (asking the same way), leaves the address bar, and the
    # page's own requests carry it nowhere (the first one, the page itself, had it).
    lctx = browser.new_context()
    old = lctx.new_page()
    lwatch = Watch(old, "?token= link")
    old_requests = []
    old.on("request", old_requests.append)
    old.goto(f"{BASE}/jobs/{jid}?token={ALICE}")
    old.wait_for_selector("main[data-complete='1']", timeout=60_000)
    old.wait_for_load_state("networkidle")
    assert "token" not in old.url, old.url
    assert old.is_visible("#notice"), "the notice about ?token= links"
    assert ALICE in old_requests[0].url
    n = clean_requests(old_requests[1:], ALICE, "?token= link")
    print(f"sign-in by ?token=: {n} later requests, none with a Referer or the token")
    lwatch.check()
    lctx.close()

    # Signed in as alice, a link with bob's token: a question, alice until answered.
    page.goto(f"{BASE}/#token={BOB}")
    page.wait_for_selector("#switch")
    assert "token" not in page.url, page.url
    assert page.inner_text("#switch-to").startswith("bob")
    assert page.inner_text("#switch-from").startswith("alice")
    assert page.evaluate("localStorage.getItem('rotorsweep.token')") == ALICE
    assert page.inner_text("#who").startswith("alice")
    shot(page, "switch-user.png")
    page.click("#switch-no")
    page.wait_for_selector(f'tr[data-job="{jid}"]')
    assert page.evaluate("localStorage.getItem('rotorsweep.token')") == ALICE
    assert page.inner_text("#who").startswith("alice")
    # A link followed in the open page (only the fragment changes): asked the same way; yes.
    page.evaluate(f"location.hash = 'token={BOB}'")
    page.wait_for_selector("#switch")
    assert "token" not in page.url, page.url
    assert page.evaluate("localStorage.getItem('rotorsweep.token')") == ALICE
    page.click("#switch-yes")
    wait_until(lambda: page.inner_text("#who").startswith("bob"), 10, "bob to be signed in")
    assert page.evaluate("localStorage.getItem('rotorsweep.token')") == BOB
    page.wait_for_selector(f'tr[data-job="{jid}"]')
    # The same user's link asks nothing; a token the server does not know is refused.
    page.goto(f"{BASE}/#token={BOB}")
    page.wait_for_selector(f'tr[data-job="{jid}"]')
    assert page.query_selector("#switch") is None
    page.goto(f"{BASE}/#token=rs_not_a_token")
    page.wait_for_selector("#notice:has-text('not taken')")
    assert page.evaluate("localStorage.getItem('rotorsweep.token')") == BOB
    assert page.inner_text("#who").startswith("bob")
    assert "token" not in page.url, page.url
    watch.check()
    ctx.close()


def hostile_workers(browser):
    """Strings a remote worker chooses (its name, a failed point's error) are shown as text.
    A private server without workers of its own, so that the hostile worker computes
    everything: the shared one's in-process worker would take the points first."""
    tmp = tempfile.mkdtemp()
    db = os.path.join(tmp, "hostile.db")
    tok = subprocess.run([BIN, "user", "add", "mallory", "--db", db], capture_output=True,
                         text=True, check=True).stdout.strip().splitlines()[-1]
    log = open(os.path.join(tmp, "server.log"), "w")
    server = subprocess.Popen([BIN, "serve", "--db", db, "--bind", "127.0.0.1:0", "--workers", "0"],
                              stdout=subprocess.PIPE, stderr=log, text=True)
    try:
        url = None
        for line in server.stdout:
            if line.startswith("listening on http"):
                url = line.split()[-1]
                break
        assert url, "the private server did not start"
        # Issue 20, on this server without jobs nor workers: the empty list says how to submit
        # one; a queued job says it waits, with its figure downloads disabled (not a 409).
        actx = browser.new_context(viewport={"width": 1280, "height": 900}, bypass_csp=True)
        apage = actx.new_page()
        awatch = Watch(apage, "empty and queued")
        apage.goto(f"{url}/#token={tok}")
        apage.wait_for_selector("#jobs-empty:not([hidden]) pre")
        guide = apage.inner_text("#jobs-empty")
        assert "curl" in guide and f"{url}/api/v1/jobs" in guide and "fig1" in guide, guide
        assert apage.inner_text("#jobs-status") == "No jobs yet."
        audit(apage, "the empty list")
        shot(apage, "empty-list.png")
        aid = api("/api/v1/jobs", tok, {"name": "computed by a hostile worker", "model": {"alpha": 0.5},
                                         "numerics": TINY, "sweep": [{"param": "s", "values": [0.5, 0.6]}]},
                  base=url)["id"]
        apage.goto(f"{url}/jobs/{aid}")
        apage.wait_for_selector("#j-waiting:not([hidden])")
        assert "Queued" in apage.inner_text("#j-waiting"), apage.inner_text("#j-waiting")
        figs = apage.query_selector_all('#j-downloads button[data-download^="diagram"]')
        assert len(figs) == 2 and all(b.is_disabled() for b in figs), "figure downloads enabled while nothing is drawn"
        audit(apage, "a queued job")
        shot(apage, "queued-job.png")
        awatch.check()
        actx.close()
        subprocess.run([BIN, "worker", "--server", url, "--token", tok, "--name", XSS, "--threads", "1",
                        "--exit-when-idle", "1"], check=True, timeout=120, capture_output=True)
        assert api(f"/api/v1/jobs/{aid}", tok, base=url)["state"] == "done"
        # A value of its own: one computed before would be copied from the result cache.
        fid = api("/api/v1/jobs", tok, {"name": "failed by a hostile worker", "model": {"alpha": 0.5},
                                         "numerics": TINY, "sweep": [{"param": "s", "values": [0.55]}]},
                  base=url)["id"]

        def fail_once():
            lease = api("/api/v1/leases", tok, {"worker": XSS, "max_points": 1}, base=url)
            if lease:
                api(f"/api/v1/leases/{lease['token']}/complete", tok,
                    {"job_id": lease["job_id"], "points": [{"index": i, "error": XSS} for i in lease["indices"]]},
                    base=url)
            return api(f"/api/v1/jobs/{fid}", tok, base=url)["progress"]["failed"] == 1

        wait_until(fail_once, 60, "the hostile worker's point to fail")
        failed = api(f"/api/v1/jobs/{fid}/points/0", tok, base=url)
        assert failed["status"] == "failed" and "<img" in failed["error"], failed
        computed = api(f"/api/v1/jobs/{aid}/points/0", tok, base=url)

        ctx = browser.new_context(viewport={"width": 1280, "height": 900})
        page = ctx.new_page()
        watch = Watch(page, "hostile worker")
        page.goto(f"{url}/jobs/{fid}/points/0#token={tok}")
        page.wait_for_selector('dd[data-fact="error"]')
        assert page.inner_text('dd[data-fact="error"]') == failed["error"]
        page.wait_for_selector("main[data-complete='1']", timeout=60_000)
        no_markup(page, "a failed point's error")
        shot(page, "hostile-error.png")
        page.goto(f"{url}/jobs/{aid}/points/0")
        page.wait_for_selector("main[data-complete='1']", timeout=60_000)
        if "computed_by" in computed:
            # The point's provenance (issue 18): the worker's own name, as text.
            shown = page.inner_text('dd[data-fact="computed by"]')
            assert computed["computed_by"]["worker"] in shown, shown
            assert XSS in shown, shown
            print(f"computed by: {shown!r}")
        else:
            print("computed by: this server's points do not say (no computed_by field)")
        no_markup(page, "a hostile worker's point")
        watch.check()
        ctx.close()
    finally:
        server.terminate()
        server.wait(timeout=30)
        log.close()
    errors = [line for line in open(os.path.join(tmp, "server.log")) if "internal error" in line]
    assert not errors, "the private server logged internal errors: " + "".join(errors[:5])
    print("hostile worker strings: shown as text")


def api_reference(browser):
    """The API reference page (GET /api/docs, no token) lists every operation of the served
    openapi.json with its access class, and runs with no console error or CSP violation."""
    with urllib.request.urlopen(f"{BASE}/api/openapi.json", timeout=30) as r:
        doc = json.loads(r.read())
    methods = ("get", "put", "post", "delete", "patch", "head", "options", "trace")
    expected = {
        f"{m.upper()} {path}": op.get("x-access")
        for path, item in doc["paths"].items()
        for m, op in item.items()
        if m in methods
    }
    ctx = browser.new_context(viewport={"width": 1280, "height": 900})
    page = ctx.new_page()
    watch = Watch(page, "API reference")
    response = page.goto(f"{BASE}/api/docs")
    check_headers(response, "/api/docs")
    page.wait_for_selector("main[data-operations]", timeout=30_000)
    shown = page.evaluate("""() => Object.fromEntries([...document.querySelectorAll('section.op[data-operation]')]
        .map((s) => [s.dataset.operation, s.dataset.access]))""")
    assert shown == expected, (
        f"API reference: missing {sorted(set(expected) - set(shown))}, "
        f"extra {sorted(set(shown) - set(expected))}, "
        f"access differs {sorted(k for k in expected if k in shown and shown[k] != expected[k])}")
    # Each operation's block names its responses; createJob's request body links its schema.
    n = page.evaluate("document.querySelectorAll('section.op[data-operation] table.responses tr[data-status]').length")
    assert n >= len(expected), f"API reference: {n} response rows for {len(expected)} operations"
    page.click("#op-createJob a[href='#schema-JobSpec']")
    page.wait_for_function("location.hash === '#schema-JobSpec'")
    assert page.evaluate("!!document.getElementById('schema-JobSpec')"), "no JobSpec schema section"
    shot(page, "api-reference.png")
    watch.check()
    ctx.close()
    print(f"API reference: {len(expected)} operations shown")


AXE = os.environ.get("AXE_JS", "target/axe/node_modules/axe-core/axe.min.js")
AXE_RUN = """async () => {
  const r = await axe.run(document, { resultTypes: ['violations'] });
  return r.violations.map((v) => [v.id, v.impact, v.help, v.nodes.length,
    v.nodes.slice(0, 3).map((n) => n.target.join(' '))]);
}"""


def audit(page, what):
    """axe-core (from the npm registry, injected: the page's context bypasses its CSP for it)
    on the page as it is: no serious or critical violation."""
    page.add_script_tag(path=AXE)
    found = page.evaluate(AXE_RUN)
    bad = [v for v in found if v[1] in ("serious", "critical")]
    print(f"axe {what}: {len(found)} violation(s), {len(bad)} serious or critical"
          + "".join(f"\n    {v[1]} {v[0]}: {v[2]} ({v[3]} nodes: {v[4]})" for v in found))
    assert not bad, f"axe on {what}: {bad}"


def no_horizontal_scroll(page, what, width=390):
    """The document is no wider than the phone's screen (a mobile browser would otherwise widen
    its layout viewport to the content, and the reader scrolls sideways)."""
    w = page.evaluate("[document.documentElement.scrollWidth, window.innerWidth, screen.width]")
    print(f"{what}: {w[0]} px wide, window {w[1]} px, screen {w[2]} px")
    assert w[0] <= width and w[1] <= width, f"{what} scrolls sideways: {w}"


def issue20_pages(browser, jid, gid, cid, mid, bid):
    """Issue 20's page checks over the finished jobs: an axe-core audit of every page, light and
    dark; a title per page; the canvases are images with text alternatives; keyboard alone
    reaches the inspector from the job page; the 390 px phone layout does not scroll sideways
    (the inspector in one column); an unknown address is the page's 404, not JSON."""
    pages = [
        ("/", f'tr[data-job="{jid}"]', "Jobs"),
        (f"/jobs/{jid}", "main[data-complete='1']", "job"),
        (f"/jobs/{jid}/points/5", "main[data-complete='1']", "Point 5"),
        (f"/jobs/{gid}", "main[data-complete='1']", "job"),
        (f"/jobs/{cid}", "main[data-complete='1']", "job"),
        (f"/jobs/{mid}", "#a-map[data-cells='49']", "job"),
        (f"/jobs/{bid}", "#b-chart[data-bars='3']", "job"),
        ("/api/docs", "main[data-operations]", "API reference"),
    ]
    for scheme in ("light", "dark"):
        ctx = browser.new_context(viewport={"width": 1280, "height": 900}, bypass_csp=True, color_scheme=scheme)
        page = ctx.new_page()
        if scheme == "light":
            # The audit can fail: an unlabelled field on a blank page is a critical violation.
            page.set_content("<!doctype html><html lang=en><title>t</title><main><input></main></html>")
            try:
                audit(page, "a page with an unlabelled field (must fail)")
            except AssertionError as e:
                assert "label" in str(e), e
            else:
                raise AssertionError("axe found nothing wrong with an unlabelled field")
        watch = Watch(page, f"audit {scheme}")
        page.goto(f"{BASE}/#token={ALICE}")
        page.wait_for_selector(pages[0][1])
        for path, ready, title in pages:
            page.goto(BASE + path)
            page.wait_for_selector(ready, timeout=60_000)
            t = page.title()
            assert title in t and t != "rotorsweep", (path, t)
            for c in page.query_selector_all("canvas"):
                if c.is_visible():
                    assert c.get_attribute("role") == "img" and len(c.get_attribute("aria-label") or "") > 10, (path, c.get_attribute("id"))
            audit(page, f"{path} ({scheme}, title {t!r})")
            if scheme == "light" and page.query_selector("canvas[data-labels]"):
                ylabels = labels_fit(page, "canvas[data-labels]", path)
                if path.endswith("/points/5"):
                    print(f"a period-1 point's panels: y labels {ylabels}")
        if scheme == "dark":
            bg = page.evaluate("getComputedStyle(document.body).backgroundColor")
            assert bg != "rgb(250, 250, 250)", bg
            page.goto(f"{BASE}/jobs/{jid}")
            page.wait_for_selector("main[data-complete='1']", timeout=60_000)
            shot(page, "dark-job.png")
        # The sign-in form: its field labelled.
        page.evaluate("localStorage.removeItem('rotorsweep.token')")
        page.goto(f"{BASE}/")
        page.wait_for_selector("#signin")
        assert page.query_selector("label[for='token']"), "the token field has no label"
        audit(page, f"sign-in ({scheme})")
        watch.check()
        ctx.close()

    # Keyboard only: from the top of the job page, Tab to a diagram and Enter: the inspector.
    ctx = browser.new_context(viewport={"width": 1280, "height": 900})
    page = ctx.new_page()
    watch = Watch(page, "keyboard")
    page.goto(f"{BASE}/jobs/{jid}#token={ALICE}")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    for k in range(60):
        page.keyboard.press("Tab")
        if page.evaluate("document.activeElement.matches('canvas.diagram')"):
            break
    else:
        raise AssertionError("Tab never reached a diagram")
    label = page.evaluate("document.activeElement.getAttribute('aria-label')")
    print(f"keyboard: the diagram after {k + 1} Tabs: {label[:120]}...")
    x0 = float(page.evaluate("document.activeElement.dataset.x1 - document.activeElement.dataset.x0"))
    page.keyboard.press("+")
    wait_until(lambda: float(page.evaluate("document.activeElement.dataset.x1 - document.activeElement.dataset.x0")) < x0 * 0.9,
               10, "+ to zoom in")
    page.keyboard.press("0")
    page.keyboard.press("Enter")
    page.wait_for_url(f"**/jobs/{jid}/points/*")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    print(f"keyboard: Enter opened {page.url.split(BASE)[-1]}")
    watch.check()
    # An unknown address: the page, with its 404 text (a 404 answer is expected here).
    r = page.goto(f"{BASE}/no/such/page")
    assert r.status == 404 and "text/html" in r.headers["content-type"], (r.status, r.headers)
    page.wait_for_selector("#not-found")
    assert "No such page" in page.inner_text("#not-found")
    ctx.close()

    # The phone: 390 px, no sideways scroll on the list, a job and the inspector (one column).
    ctx = browser.new_context(viewport={"width": 390, "height": 844}, device_scale_factor=2, is_mobile=True, has_touch=True)
    page = ctx.new_page()
    watch = Watch(page, "phone")
    page.goto(f"{BASE}/#token={ALICE}")
    page.wait_for_selector(f'tr[data-job="{jid}"]')
    no_horizontal_scroll(page, "phone list")
    shot(page, "phone-list.png")
    page.goto(f"{BASE}/jobs/{jid}")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    no_horizontal_scroll(page, "phone job")
    shot(page, "phone-job.png")
    page.goto(f"{BASE}/jobs/{jid}/points/5")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    no_horizontal_scroll(page, "phone inspector")
    boxes = [page.query_selector(f'canvas[data-panel="{p}"]').bounding_box() for p in ("orbit", "phase")]
    assert boxes[1]["y"] >= boxes[0]["y"] + boxes[0]["height"] - 1, f"the inspector is not one column: {boxes}"
    shot(page, "phone-inspector.png")
    watch.check()
    ctx.close()


def new_job_form(browser):
    """The new-job form: a bad step answers the API's 400, shown at the step field (the form
    stays); fixed, the job is created with what was typed and opens; an axe audit of the form."""
    ctx = browser.new_context(viewport={"width": 1280, "height": 900}, bypass_csp=True)
    page = ctx.new_page()
    watch = Watch(page, "new-job form", allow_400=True)
    page.goto(f"{BASE}/#token={ALICE}")
    page.click("#new-job")
    page.wait_for_url("**/jobs/new")
    page.wait_for_selector("#n-submit")
    assert "New job" in page.title()
    presets = page.eval_on_selector_all("#n-preset option", "os => os.map((o) => o.value)")
    assert "fig1" in presets, presets
    audit(page, "the new-job form")
    page.fill("#n-name", "made by the form")
    page.fill("#n-start0", "0.5")
    page.fill("#n-stop0", "0.8")
    page.fill("#n-step0", "0")
    page.fill("#n-steps", "64")
    page.fill("#n-discard", "5")
    page.fill("#n-keep", "16")
    page.check("#n-lle")
    page.click("#n-submit")
    page.wait_for_selector("#n-step0-error:not(:empty)")
    message = page.inner_text("#n-step0-error")
    print(f"new-job form, step 0: at the step field: {message!r}")
    assert page.get_attribute("#n-step0", "aria-invalid") == "true"
    assert page.url.endswith("/jobs/new")
    audit(page, "the new-job form with a field error")
    page.fill("#n-step0", "0.1")
    page.click("#n-submit")
    page.wait_for_url(re.compile(r".*/jobs/[0-9]+$"))
    jid = page.url.rsplit("/", 1)[1]
    job = api(f"/api/v1/jobs/{jid}", ALICE)
    assert job["name"] == "made by the form", job
    sweep = job["spec"]["sweep"][0]
    assert sweep["param"] == "s" and sweep["step"] == 0.1 and job["spec"]["numerics"]["keep"] == 16, job["spec"]
    assert job["spec"]["outputs"]["lyapunov"] is True, job["spec"]
    page.wait_for_selector("main[data-complete='1']", timeout=120_000)
    n = count(page, 'canvas.diagram[data-var="lle"]')
    print(f"new-job form: created job {jid} and opened it; its LLE panel has {n} pixels (4 points)")
    assert n >= 8, n
    shot(page, "new-job.png")
    watch.check()
    ctx.close()


def main():
    steps = 3000
    numerics = {"steps_per_period": steps, "discard": 10, "keep": 40}
    # Calibration: time a small job of the slow job's numerics, and size the slow job so that
    # it runs about SLOW_SECONDS on this machine whatever its speed (it must still be running
    # when the diagram's pixels are counted twice).
    t0 = time.time()
    calib = api("/api/v1/jobs", ALICE, {
        "name": "browser calibration", "model": {"alpha": 0.5}, "numerics": numerics,
        "sweep": [{"param": "s", "start": 0.5, "stop": 0.5 + 0.01 * 59, "step": 0.01}],
    })
    wait_until(lambda: api(f"/api/v1/jobs/{calib['id']}", ALICE)["state"] == "done", 120, "calibration")
    per_point = max(1e-4, (time.time() - t0) / 60)
    points = int(min(20_000, max(300, float(os.environ.get("SLOW_SECONDS", "15")) / per_point)))
    print(f"calibration: {per_point * 1e3:.1f} ms a point; the diagram job gets {points} points")
    # The two-axis job first: it is small and done by the time it is looked at.
    grid = api("/api/v1/jobs", ALICE, {
        "name": "browser map",
        "model": {"alpha": 0.5},
        "numerics": {"steps_per_period": 64, "discard": 5, "keep": 16},
        "outputs": {"lyapunov": True},
        "sweep": [{"param": "s", "start": 0.5, "stop": 3.0, "step": 0.1},
                  {"param": "alpha", "start": 0.3, "stop": 1.5, "step": 0.1}],
    })
    # The one-axis job: slow enough per point (many steps a period) to be seen running.
    slow = api("/api/v1/jobs", ALICE, {
        "name": "browser diagram",
        "model": {"alpha": 0.5},
        "numerics": numerics,
        "sweep": [{"param": "s", "start": 0.1, "stop": 4.4, "step": 4.3 / (points - 0.5)}],
    })
    jid, gid = slow["id"], grid["id"]

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        ctx = browser.new_context(viewport={"width": 1280, "height": 900})
        page = ctx.new_page()
        watch = Watch(page, "alice")

        # Sign in with a link, /#token=: stored, and gone from the address bar.
        page.goto(f"{BASE}/#token={ALICE}")
        page.wait_for_selector(f'tr[data-job="{jid}"]')
        assert "token" not in page.url, page.url
        assert page.evaluate("localStorage.getItem('rotorsweep.token')") == ALICE
        assert page.inner_text("#who").startswith("alice")

        # The list updates itself: the job's progress text changes.
        row = f'tr[data-job="{jid}"] td.wide'
        first = page.inner_text(row)
        wait_until(lambda: page.inner_text(row) != first, 60, "the list's progress to change")
        shot(page, "list.png")

        # The job page while it runs: the diagram's drawn pixels grow.
        page.click(f'tr[data-job="{jid}"] a')
        page.wait_for_url(f"**/jobs/{jid}")
        xs, ys = 'canvas.diagram[data-var="x"]', 'canvas.diagram[data-var="y"]'
        wait_until(lambda: count(page, xs) > 0, 60, "the first drawn samples")
        c1 = count(page, xs) + count(page, ys)
        state1 = api(f"/api/v1/jobs/{jid}", ALICE)
        wait_until(lambda: count(page, xs) + count(page, ys) > c1, 60, "the drawn pixels to grow")
        c2 = count(page, xs) + count(page, ys)
        state2 = api(f"/api/v1/jobs/{jid}", ALICE)
        print(f"diagram pixels while running: {c1} -> {c2} "
              f"(done {state1['progress']['done']} -> {state2['progress']['done']} of {state1['progress']['total']})")
        assert state1["state"] == "running", state1["state"]
        assert c2 > c1
        assert page.query_selector('button[data-action="pause"]'), "the owner sees the actions"

        # Finished: both panels drawn.
        page.wait_for_selector("main[data-complete='1']", timeout=180_000)
        nx, ny = count(page, xs), count(page, ys)
        print(f"finished diagram pixels: X {nx}, Y {ny}")
        assert nx > 1000 and ny > 1000
        assert page.query_selector('button[data-action="pause"]').is_disabled()
        shot(page, "job.png")
        n = same_palette(page, xs, "#d-legend", jid, ALICE)
        print(f"one palette: {n} regimes of the diagram as in its PNG")
        # The regime boundaries: a long table shows its first 10 rows and a button, reached
        # by Tab and pressed by key, that shows every row (and hides them again).
        bounds = api(f"/api/v1/jobs/{jid}/boundaries", ALICE)["boundaries"]
        assert len(bounds) > 12, f"the diagram job has {len(bounds)} boundaries: too few to collapse"
        rows = "#c-boundaries-table tbody tr"
        toggle = "#c-boundaries-table-toggle"
        shown = f"() => [...document.querySelectorAll('{rows}')].filter((r) => r.offsetParent !== null).length"
        page.wait_for_selector(toggle)
        # (The other rows are built when first shown.)
        assert page.eval_on_selector_all(rows, "rs => rs.length") == 10
        assert page.evaluate(shown) == 10, page.evaluate(shown)
        assert page.get_attribute(toggle, "aria-expanded") == "false"
        assert page.text_content(toggle) == f"Show all {len(bounds)} boundaries", page.text_content(toggle)
        tall = page.evaluate("document.documentElement.scrollHeight")
        page.focus("#d-reset")
        for _ in range(80):
            page.keyboard.press("Tab")
            if page.evaluate("document.activeElement.id") == toggle[1:]:
                break
        assert page.evaluate("document.activeElement.id") == toggle[1:], "Tab never reached the table's button"
        page.keyboard.press("Enter")
        assert page.evaluate(shown) == len(bounds) and page.get_attribute(toggle, "aria-expanded") == "true"
        got = page.eval_on_selector_all(rows, "rs => rs.map((r) => [Number(r.dataset.lo), Number(r.dataset.hi)])")
        assert got == [[b["lo"], b["hi"]] for b in bounds], "the table's rows are not what /boundaries lists"
        taller = page.evaluate("document.documentElement.scrollHeight")
        page.keyboard.press("Space")
        assert page.evaluate(shown) == 10 and page.get_attribute(toggle, "aria-expanded") == "false"
        print(f"boundaries table: {len(bounds)} rows, 10 shown; page {tall} px tall, {taller} px with every row")
        assert taller > tall + 100, (tall, taller)
        # Issue 20: results.bin arrives gzip-encoded, and a reload of the finished job
        # revalidates it: the browser's cache answers from a body-less 304 (the first reload
        # fetches the finished job's pages, the second finds them current).
        timing = """() => performance.getEntriesByType('resource').filter((e) => e.name.includes('results.bin'))
          .map((e) => [e.name, e.transferSize, e.encodedBodySize, e.decodedBodySize])"""
        for k in range(2):
            page.reload()
            page.wait_for_selector("main[data-complete='1']", timeout=60_000)
            got = page.evaluate(timing)
            print(f"reload {k + 1}: results.bin " + ", ".join(
                f"{urllib.parse.urlparse(u).query}: {t} B transferred of {e} B encoded, {d} B decoded" for u, t, e, d in got))
            if k == 0:
                big = max(got, key=lambda g: g[3])
                assert big[2] < big[3] * 0.9, f"results.bin not compressed: {big}"
        assert got and max(g[3] for g in got) > 10_000, got
        assert all(t < 1_000 for _, t, _, _ in got), f"a reload fetched results.bin again: {got}"
        # The first results page and the job are asked for by early.js, before the modules
        # run (so before app.js asks who is signed in), and the view takes those answers:
        # each asked for once.
        starts = page.evaluate("""() => performance.getEntriesByType('resource').map((e) => [
          new URL(e.name).pathname + new URL(e.name).search, e.startTime])""")
        first = [t for u, t in starts if u.endswith("results.bin?after=0&limit=20000&samples=2")]
        me = [t for u, t in starts if u == "/api/v1/me"]
        assert len(first) == 1 and len(me) == 1 and first[0] < me[0], f"early requests: {starts}"
        print(f"early requests: the first results page at {first[0]:.0f} ms, /me at {me[0]:.0f} ms")
        assert count(page, xs) > 1000

        # Wheel zoom narrows s; a drag box narrows the panel's value range.
        box = page.query_selector(xs).bounding_box()
        before = float(page.get_attribute(xs, "data-x1")) - float(page.get_attribute(xs, "data-x0"))
        page.mouse.move(box["x"] + box["width"] * 0.5, box["y"] + box["height"] * 0.5)
        page.mouse.wheel(0, -400)
        wait_until(lambda: float(page.get_attribute(xs, "data-x1")) - float(page.get_attribute(xs, "data-x0")) < before * 0.9,
                   10, "the s range to shrink after a wheel zoom")
        yb = page.query_selector(ys).bounding_box()
        y_before = float(page.get_attribute(ys, "data-y1")) - float(page.get_attribute(ys, "data-y0"))
        page.mouse.move(yb["x"] + 200, yb["y"] + 60)
        page.mouse.down()
        page.mouse.move(yb["x"] + 400, yb["y"] + 150, steps=5)
        page.mouse.up()
        wait_until(lambda: float(page.get_attribute(ys, "data-y1")) - float(page.get_attribute(ys, "data-y0")) < y_before * 0.9,
                   10, "the Y range to shrink after a box zoom")
        shot(page, "job-zoomed.png")
        labels_fit(page, "canvas.diagram", "the box-zoomed diagram")
        # A narrow box in the lower (negative) half of X: the labels keep their signs and
        # every digit (the margin is measured, not a fixed 62 px).
        xb = page.query_selector(xs).bounding_box()
        page.mouse.move(xb["x"] + 500, xb["y"] + 230)
        page.mouse.down()
        page.mouse.move(xb["x"] + 520, xb["y"] + 236, steps=4)
        page.mouse.up()
        wait_until(lambda: float(page.get_attribute(xs, "data-y1")) < 0, 10, "a zoom into negative X")
        narrow = labels_fit(page, xs, "the narrow negative zoom")
        print(f"narrow negative zoom: y labels {narrow[0]}")
        assert all(t.startswith("-") for t in narrow[0]), narrow
        page.click("#d-reset")
        wait_until(lambda: abs(float(page.get_attribute(xs, "data-x1")) - float(page.get_attribute(xs, "data-x0")) - before) < 1e-9,
                   10, "reset to restore the range")

        # Click a drawn sample: the inspector with its four panels drawn.
        page.mouse.move(0, 0)
        at = page.evaluate(FIND_JS, xs)
        assert at, "a drawn pixel to click"
        page.mouse.click(at[0], at[1])
        page.wait_for_url(f"**/jobs/{jid}/points/*")
        page.wait_for_selector("main[data-complete='1']", timeout=60_000)
        for panel in ["orbit", "phase", "poincare", "spectrum"]:
            n = count(page, f'canvas[data-panel="{panel}"]')
            print(f"inspector {panel}: {n} pixels")
            assert n > 50, panel
        labels_fit(page, "canvas[data-panel]", "the inspector")
        assert "x" in page.get_attribute('canvas[data-panel="spectrum"]', "data-peaks")
        shot(page, "inspector.png")
        # The period evidence names the regime's period for a periodic point and a "closest"
        # one for the others (best_period is only the p of the smallest residual: a period-1
        # orbit's may be 5).
        # Every page: the job's size follows the machine's speed (the calibration), and on a
        # quiet machine its first 1,000 points held no periodic one.
        kinds = {}
        offset = 0
        while offset is not None:
            page_of = api(f"/api/v1/jobs/{jid}/points?offset={offset}&limit=1000", ALICE)
            for q in page_of["points"]:
                if q["regime"] and q["regime"]["kind"] not in kinds:
                    kinds[q["regime"]["kind"]] = q
            offset = page_of["next_offset"]
        assert "periodic" in kinds and ({"chaotic", "quasi-periodic"} & set(kinds)), sorted(kinds)
        ev = ctx.new_page()
        for kind, q in sorted(kinds.items()):
            if kind == "diverged":
                continue
            ev.goto(f"{BASE}/jobs/{jid}/points/{q['index']}")
            ev.wait_for_selector("main[data-complete='1']", timeout=60_000)
            text = ev.text_content('dd[data-fact="evidence"]')
            print(f"inspector evidence of point {q['index']} ({q['regime']['label']}): {text}")
            assert "best period" not in text, text
            if kind == "periodic":
                assert re.search(rf"(repeats with|converging onto) period {q['regime']['period']}\b", text), text
            else:
                assert f"closest period {q['regime']['best_period']}," in text and "repeats" not in text, text
        ev.close()

        # Back returns to the job page, which draws again.
        page.go_back()
        page.wait_for_url(f"**/jobs/{jid}")
        page.wait_for_selector("main[data-complete='1']", timeout=60_000)
        assert count(page, xs) > 1000
        watch.check()

        # Another user: the same job, no owner actions; the two-axis job's maps.
        bctx = browser.new_context(viewport={"width": 1280, "height": 1100})
        bob = bctx.new_page()
        bwatch = Watch(bob, "bob")
        bob.goto(f"{BASE}/jobs/{jid}#token={BOB}")
        bob.wait_for_selector("main[data-complete='1']", timeout=60_000)
        assert bob.inner_text("#who").startswith("bob")
        assert bob.query_selector("[data-action]") is None, "bob must not see owner actions"
        bob.goto(f"{BASE}/jobs/{gid}")
        bob.wait_for_selector("main[data-complete='1']", timeout=120_000)
        labels_fit(bob, "canvas.map", "the maps")
        # The heat map's scale: a weakly chaotic cell (+0.05 of the scale) is a clear colour on
        # the signed square root (on the old linear scale it was within 12 of white), and the
        # bar names its unit.
        pink = bob.evaluate("async () => (await import('/assets/map.js')).lleColour(0.05, 1)")
        print(f"LLE +0.05 of the scale: rgb{tuple(pink)}")
        assert min(pink) < 215 and pink[0] > pink[2], pink
        assert bob.get_attribute("#m-lle", "data-unit") == "1/T"
        nr = count(bob, "#m-regime", (WHITE, UNFINISHED))
        nl = count(bob, "#m-lle", (WHITE, UNFINISHED))
        print(f"two-axis maps: regime {nr} pixels, LLE {nl} pixels")
        assert nr > 1000 and nl > 1000
        shot(bob, "map.png")
        same_palette(bob, "#m-regime", "#m-legend", gid, BOB)

        # Beyond the grid: a continuation "both" job draws its branches in two colours with a
        # legend entry each; a basin map over (X0, Y0) and a basins job draw from /attractors
        # and /basins.
        small = {"steps_per_period": 200, "discard": 20, "keep": 30}
        cid = api("/api/v1/jobs", ALICE, {
            "name": "both ways", "model": {"alpha": 0.5}, "numerics": small,
            "sweep": [{"param": "s", "start": 0.5, "stop": 1.5, "step": 0.05, "continuation": "both"}]})["id"]
        mid = api("/api/v1/jobs", ALICE, {
            "name": "basin map", "model": {"alpha": 0.5, "s": 0.5}, "numerics": small,
            "sweep": [{"param": "x0", "start": -0.6, "stop": 0.6, "step": 0.2},
                      {"param": "y0", "start": -0.6, "stop": 0.6, "step": 0.2}]})["id"]
        bid = api("/api/v1/jobs", ALICE, {
            "name": "basins", "model": {"alpha": 0.5}, "numerics": small,
            "basins": {"samples": 8, "seed": 3, "x0": [-0.6, 0.6], "y0": [-0.6, 0.6]},
            "sweep": [{"param": "s", "values": [0.4, 0.5, 0.6]}]})["id"]
        # A one-axis job with Lyapunov exponents: the LLE panel under the diagram.
        lid = api("/api/v1/jobs", ALICE, {
            "name": "lle diagram", "model": {"alpha": 0.5}, "numerics": small, "outputs": {"lyapunov": True},
            "sweep": [{"param": "s", "start": 0.5, "stop": 3.5, "step": 0.1}]})["id"]
        for j in (cid, mid, bid, lid):
            wait_until(lambda: api(f"/api/v1/jobs/{j}", ALICE)["state"] == "done", 120, f"job {j} to finish")
        bob.goto(f"{BASE}/jobs/{cid}")
        bob.wait_for_selector("main[data-complete='1']", timeout=60_000)
        nu, nd = (bob.evaluate(COLOUR_JS, [xs, c]) for c in (UP, DOWN))
        print(f"continuation: up {nu} pixels, down {nd} pixels")
        assert nu > 20 and nd > 20, (nu, nd)
        assert bob.query_selector('#d-legend [data-key="up"]') and bob.query_selector('#d-legend [data-key="down"]')
        # Each branch is drawn in dots two pixels wide: no pixel of either colour stands alone
        # in its row (a one-pixel column would be too thin to tell blue from orange).
        lone = [bob.evaluate(LONE_JS, [xs, c]) for c in (UP, DOWN)]
        print(f"continuation: lone pixels up {lone[0]}, down {lone[1]}")
        assert lone == [0, 0], lone
        shot(bob, "continuation.png")
        # Issue 20: the continuation's analysis in view: its hysteresis intervals and regime
        # boundaries as tables (what /branches and /boundaries return), a row's button zooms
        # the diagram there.
        branches = api(f"/api/v1/jobs/{cid}/branches", BOB)
        bounds = api(f"/api/v1/jobs/{cid}/boundaries", BOB)
        for name, want in (("intervals", branches["intervals"]), ("boundaries", bounds["boundaries"])):
            sel = f"#c-{name}-table tbody tr"
            if want:
                bob.wait_for_selector(sel)
                rows = bob.eval_on_selector_all(sel, "rs => rs.map((r) => [Number(r.dataset.lo), Number(r.dataset.hi)])")
                got = [[iv["first"], iv["last"]] if name == "intervals" else [iv["lo"], iv["hi"]] for iv in want]
                assert rows == got, (name, rows, got)
            else:
                bob.wait_for_selector(f"#c-{name}-table-empty")
            print(f"continuation {name}: {len(want)} row(s) as the route lists them")
        if bounds["boundaries"]:
            lo, hi = bounds["boundaries"][0]["lo"], bounds["boundaries"][0]["hi"]
            bob.click("#c-boundaries-table tbody tr:first-child button")
            wait_until(lambda: float(bob.get_attribute(xs, "data-x0")) <= lo and float(bob.get_attribute(xs, "data-x1")) >= hi
                       and float(bob.get_attribute(xs, "data-x1")) - float(bob.get_attribute(xs, "data-x0")) < 0.5,
                       10, "the zoom to the first boundary")
            shot(bob, "continuation-tables.png")
            full = float(bob.get_attribute(xs, "data-x1")) - float(bob.get_attribute(xs, "data-x0"))
            bob.click("#d-reset")
            wait_until(lambda: float(bob.get_attribute(xs, "data-x1")) - float(bob.get_attribute(xs, "data-x0")) > 2 * full,
                       10, "the reset after the table's zoom")
            # FIND_JS gives page coordinates; the mouse takes the viewport's: back to the top.
            bob.evaluate("window.scrollTo(0, 0)")
        # A chain point in the middle of a branch: the inspector draws its trajectory (recomputed
        # from its predecessor's end state), not an error.
        bob.mouse.move(0, 0)
        at = bob.evaluate(FIND_JS, xs)
        assert at, "a drawn continuation pixel to click"
        bob.mouse.click(at[0], at[1])
        bob.wait_for_url(f"**/jobs/{cid}/points/*")
        picked = int(bob.url.rsplit("/", 1)[1])
        grid = 21
        assert picked % grid not in (0, grid - 1), f"point {picked} is the end of a chain"
        bob.wait_for_selector("main[data-complete='1']", timeout=60_000)
        assert bob.inner_text("#i-error").strip() == "", bob.inner_text("#i-error")
        # The job converges (a new continuation job does by default) onto period-1 orbits, so
        # the chain point's Poincare section is one dot: a few pixels, not a cloud.
        for panel in ["orbit", "phase", "poincare", "spectrum"]:
            n = count(bob, f'canvas[data-panel="{panel}"]')
            print(f"chain point {picked} inspector {panel}: {n} pixels")
            assert n > (8 if panel == "poincare" else 50), panel
        shot(bob, "continuation-point.png")
        bob.goto(f"{BASE}/jobs/{mid}")
        bob.wait_for_selector("main[data-complete='1']", timeout=60_000)
        bob.wait_for_selector("#a-map[data-cells='49']", timeout=30_000)
        na = count(bob, "#a-map")
        print(f"basin map: {na} pixels, {bob.get_attribute('#a-map', 'data-attractors')} attractor(s)")
        assert na > 1000
        assert "attractor 0: period-1" in bob.inner_text("#a-legend")
        shot(bob, "basin-map.png")
        bob.goto(f"{BASE}/jobs/{bid}")
        bob.wait_for_selector("main[data-complete='1']", timeout=60_000)
        bob.wait_for_selector("#b-chart[data-bars='3']", timeout=30_000)
        assert count(bob, "#b-chart") > 1000
        shot(bob, "basins.png")
        # Issue 20: the LLE panel of a one-axis Lyapunov job has its points; the readout names
        # the point under the pointer (index, regime, LLE, max R) and a click inspects it.
        bob.goto(f"{BASE}/jobs/{lid}")
        bob.wait_for_selector("main[data-complete='1']", timeout=60_000)
        lle_sel = 'canvas.diagram[data-var="lle"]'
        nlle = count(bob, lle_sel)
        print(f"LLE panel: {nlle} pixels")
        assert nlle > 50, nlle
        labels_fit(bob, "canvas.diagram", "the LLE diagram")
        # Sparse (31 points x 30 samples): every sample a square, no lone pixel of a colour.
        assert bob.get_attribute(xs, "data-sparse") == "1"
        lone = bob.evaluate(LONE_ANY_JS, xs)
        print(f"sparse diagram: {lone[1]} coloured pixels, {lone[0]} alone in their row")
        assert lone[1] > 500 and lone[0] == 0, lone
        bob.mouse.move(0, 0)
        bob.query_selector(lle_sel).scroll_into_view_if_needed()
        at = bob.evaluate(FIND_COLOURED_JS, lle_sel)
        assert at, "a drawn LLE point to point at"
        bob.mouse.move(at[0], at[1])
        bob.wait_for_selector("#d-readout[data-point]")
        readout = bob.inner_text("#d-readout")
        print(f"readout: {readout}")
        assert "point " in readout and "LLE " in readout and "max R " in readout, readout
        shown = bob.get_attribute("#d-readout", "data-point")
        bob.mouse.click(at[0], at[1])
        bob.wait_for_url(f"**/jobs/{lid}/points/{shown}")
        shot(bob, "lle-point.png")
        bob.go_back()
        bob.wait_for_selector("main[data-complete='1']", timeout=60_000)
        shot(bob, "lle-diagram.png")
        bob.evaluate("window.scrollTo(0, 0)")
        # Sign-out forgets the token.
        bob.click("#signout")
        bob.wait_for_selector("#signin")
        assert bob.evaluate("localStorage.getItem('rotorsweep.token')") is None
        bwatch.check()

        # A wrong token: the 401 message, then the form signs in.
        wctx = browser.new_context()
        wrong = wctx.new_page()
        wwatch = Watch(wrong, "wrong token", allow_401=True)
        wrong.goto(f"{BASE}/#token=rs_not_a_token")
        wrong.wait_for_selector("#signin-error:has-text('401')")
        assert "token" not in wrong.url
        wrong.fill("#token", BOB)
        wrong.click("#signin button")
        wrong.wait_for_selector(f'tr[data-job="{jid}"]')
        wwatch.check()

        issue20_pages(browser, jid, gid, cid, mid, bid)
        new_job_form(browser)

        # Issue 18: hostile strings, sign-in links, the policy.
        hostile_links(browser, jid)
        sign_in_links(browser, jid)
        hostile_workers(browser)
        api_reference(browser)
        browser.close()
    print("browser test: ok")


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"browser test FAILED: {e}", file=sys.stderr)
        sys.exit(1)
