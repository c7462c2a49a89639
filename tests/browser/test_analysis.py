"""Issue 20's analysis views and touch in a real headless Chromium against the real server of
.ci/browser.sh (the helpers are test_dashboard.py's):

- a basins job: the shares chart has ticks on both axes (labels inside the canvas, in order),
  every attractor's colour from the served palette with pixels of it, 40 ids of distinct
  looks (colour and pattern; the old ten hues repeated at id 10), the pointer over a bar
  names the attractor and share /basins gives there, the events are a table of one row per
  value equal to /basins' events;
- a basin map: aligned under the regime map (the same plot area, same page x), ticks, every
  pixel of its plot area an attractor's colour (no seam between cells), the pointer names the
  start's attractor as /attractors does;
- a continuation "both" job: its diagram.png has pixels of exactly the page's two branch
  colours (and `color=regime` has none: the test can tell);
- a running job: the inspector of a point not finished yet says so, then draws the point by
  itself once it has finished; the diagram does not move down while its legend grows;
- touch (a 390 px phone context): a two-finger pinch zooms the parameter axis, one finger pans
  it (CDP touch events, which Chromium turns into pointer events of type touch); no sideways
  scroll, and axe-core finds no serious violation on the analysis pages.

Env: as test_dashboard.py (BASE_URL, TOKEN_ALICE, TOKEN_BOB, OUT, AXE_JS).
"""

import os
import re
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from playwright.sync_api import sync_playwright  # noqa: E402

from test_dashboard import (  # noqa: E402
    ALICE, ARGS, BASE, BOB, CHROMIUM, COLOUR_JS, PNG_COLOURS_JS, WHITE, Watch, api, audit, count,
    labels_fit, no_horizontal_scroll, shot, wait_until,
)

SMALL = {"steps_per_period": 200, "discard": 20, "keep": 30}

# The served palette's attractor looks for ids 0..n-1, and its branch colours.
STYLES_JS = """async (n) => {
  const a = await import('/assets/analysis.js');
  const p = await import('/assets/palette.js');
  return { styles: Array.from({ length: n }, (_, i) => a.attractorStyle(i)), branches: p.BRANCHES };
}"""


def hex_rgb(c):
    return int(c[1:], 16)


def basins(browser, bid, mid):
    ctx = browser.new_context(viewport={"width": 1280, "height": 1000}, bypass_csp=True)
    page = ctx.new_page()
    watch = Watch(page, "analysis")
    page.goto(f"{BASE}/jobs/{bid}#token={BOB}")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    data = api(f"/api/v1/jobs/{bid}/basins", BOB)
    page.wait_for_selector(f"#b-chart[data-bars='{len(data['values'])}']", timeout=30_000)
    looks = page.evaluate(STYLES_JS, 40)
    styles = looks["styles"]
    assert len({(s["colour"], s["pattern"]) for s in styles}) == 40, styles
    assert styles[10]["colour"] != styles[0]["colour"] or styles[10]["pattern"] != styles[0]["pattern"]
    # Ticks: both axes labelled, inside the canvas, in order (labels_fit), share 0 .. 1.
    ylabels = labels_fit(page, "#b-chart", "the basin chart")[0]
    print(f"basin chart: share ticks {ylabels}")
    assert float(ylabels[0]) == 0 and float(ylabels[-1]) == 1, ylabels
    # Every attractor of the legend: its swatch is its served colour, the chart has its pixels.
    ids = sorted({a["id"] for v in data["values"] for a in v["attractors"]})
    legend = page.eval_on_selector_all("#b-legend .entry", "es => es.map((e) => [Number(e.dataset.attractor), e.firstChild.dataset.colour])")
    assert [i for i, _ in legend] == ids, (legend, ids)
    for i, colour in legend:
        assert colour == styles[i]["colour"], (i, colour)
        n = page.evaluate(COLOUR_JS, ["#b-chart", hex_rgb(colour)])
        print(f"basin chart: attractor {i} {colour}: {n} px")
        assert n > 100, (i, colour, n)
    # Hover: the middle of each value's bottom segment names its first attractor and share.
    page.query_selector("#b-chart").scroll_into_view_if_needed()
    box = page.query_selector("#b-chart").bounding_box()
    left, top, w, h = (float(v) for v in page.get_attribute("#b-chart", "data-plot").split(","))
    vs = [v["value"] for v in data["values"]]
    gap = min((b - a for a, b in zip(sorted(vs), sorted(vs)[1:])), default=1)
    x0, x1 = min(vs) - gap / 2, max(vs) + gap / 2
    stacked = 0
    for v in data["values"]:
        below = 0
        for a in v["attractors"]:
            # The middle of the attractor's segment of the stacked bar.
            px = box["x"] + left + (v["value"] - x0) / (x1 - x0) * w
            py = box["y"] + top + h * (1 - below - a["share"] / 2)
            below += a["share"]
            if a["share"] * h < 4:
                continue
            page.mouse.move(px, py)
            wait_until(lambda: page.get_attribute("#b-readout", "data-attractor") == str(a["id"]), 5,
                       f"the readout of attractor {a['id']} at {v['value']}")
            text = page.inner_text("#b-readout")
            m = re.search(r"attractor (\d+) \((.+?)\): share ([0-9.]+) \((\d+) of (\d+)\)", text)
            assert m and (int(m[1]), m[2], int(m[4]), int(m[5])) == (a["id"], a["regime"], a["count"], data["samples"]), text
            assert abs(float(m[3]) - a["share"]) < 1e-3, text
            stacked += below < 0.999
            if len(v["attractors"]) > 1:
                print(f"basin chart hover: {text}")
    assert stacked > 0, "no value with two attractors to hover over"
    # The keyboard: Tab stop on the chart, right to the first value with two attractors, up
    # to its second.
    two = next(k for k, v in enumerate(data["values"]) if len(v["attractors"]) > 1)
    page.focus("#b-chart")
    page.keyboard.press("ArrowRight")
    for _ in range(two):
        page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowUp")
    second = data["values"][two]["attractors"][1]
    wait_until(lambda: page.get_attribute("#b-readout", "data-attractor") == str(second["id"]), 5,
               "the keyboard's readout of the second attractor")
    print(f"basin chart by keyboard: {page.inner_text('#b-readout')}")
    # The events: one row per value with any, the same as /basins lists.
    want = {}
    for ev in data["events"]:
        row = want.setdefault(ev["value"], {"born": [], "vanished": [], "merged": []})
        row[ev["kind"]].append(str(ev["attractor"]) if ev["into"] is None else f"{ev['attractor']} into {ev['into']}")
    if want:
        if page.query_selector("#b-events-table-toggle"):
            page.click("#b-events-table-toggle")
        rows = page.eval_on_selector_all("#b-events-table tbody tr", "rs => rs.map((r) => [Number(r.dataset.value), ...[...r.cells].slice(1).map((c) => c.textContent)])")
        got = [[v, ", ".join(r["born"]) or "–", ", ".join(r["vanished"]) or "–", ", ".join(r["merged"]) or "–"] for v, r in sorted(want.items())]
        assert rows == got, (rows, got)
        print(f"basin events: {len(data['events'])} events in {len(rows)} rows: {rows}")
    else:
        page.wait_for_selector("#b-events-empty")
        print("basin events: none")
    audit(page, f"basins job {bid}")
    shot(page, "analysis-basins.png")

    # The basin map under the regime map: the same plot area at the same page x, ticks, no
    # seam, and the pointer names each start's attractor.
    page.goto(f"{BASE}/jobs/{mid}")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    amap = api(f"/api/v1/jobs/{mid}/attractors", BOB)
    page.wait_for_selector(f"#a-map[data-cells='{len(amap['points'])}']", timeout=30_000)
    plot_a, plot_r = page.get_attribute("#a-map", "data-plot"), page.get_attribute("#m-regime", "data-plot")
    ba, br = page.query_selector("#a-map").bounding_box(), page.query_selector("#m-regime").bounding_box()
    print(f"basin map plot {plot_a} at x {ba['x']}, regime map {plot_r} at x {br['x']}")
    assert plot_a == plot_r and abs(ba["x"] - br["x"]) < 0.5 and abs(ba["width"] - br["width"]) < 0.5, (plot_a, plot_r, ba, br)
    assert ba["y"] > br["y"] + br["height"]
    labels_fit(page, "#a-map", "the basin map")
    xt = [b for b in page.evaluate("JSON.parse(document.querySelector('#a-map').dataset.labels)") if b[5] == "x"]
    assert len(xt) >= 3, xt
    colours = [hex_rgb(styles[a["id"]]["colour"]) for a in amap["attractors"]]
    others = count(page, "#a-map", colours)
    print(f"basin map: {count(page, '#a-map', [WHITE])} pixels, {others} of no attractor's colour (seams)")
    assert others == 0, others
    n2 = 7
    page.query_selector("#a-map").scroll_into_view_if_needed()
    ba = page.query_selector("#a-map").bounding_box()
    left, top, w, h = (float(v) for v in plot_a.split(","))
    for i, j in ((0, 0), (3, 5), (6, 2)):
        page.mouse.move(ba["x"] + left + (i + 0.5) * w / 7, ba["y"] + top + (n2 - 1 - j + 0.5) * h / n2)
        want_id = amap["points"][i * n2 + j]
        wait_until(lambda: page.get_attribute("#a-readout", "data-attractor") == str(want_id), 5, f"the readout of start {i * n2 + j}")
    print(f"basin map hover: {page.inner_text('#a-readout')}")
    shot(page, "analysis-basin-map.png")
    # A click on the last start pointed at opens its inspector.
    page.mouse.click(ba["x"] + left + 6.5 * w / 7, ba["y"] + top + (n2 - 1 - 2 + 0.5) * h / n2)
    page.wait_for_url(f"**/jobs/{mid}/points/{6 * n2 + 2}")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    page.go_back()
    page.wait_for_selector(f"#a-map[data-cells='{len(amap['points'])}']", timeout=30_000)
    # The keyboard: from the lower left, six right and two up is start 44; Enter inspects it.
    page.focus("#a-map")
    for key in ["ArrowRight"] * 7 + ["ArrowUp"] * 2:
        page.keyboard.press(key)
    wait_until(lambda: page.get_attribute("#a-readout", "data-attractor") == str(amap["points"][6 * n2 + 2]), 5,
               "the keyboard's readout of start 44")
    page.keyboard.press("Enter")
    page.wait_for_url(f"**/jobs/{mid}/points/{6 * n2 + 2}")
    page.go_back()
    page.wait_for_selector(f"#a-map[data-cells='{len(amap['points'])}']", timeout=30_000)
    audit(page, f"basin map job {mid}")
    watch.check()
    ctx.close()
    return looks["branches"]


def continuation_png(browser, cid, branches):
    ctx = browser.new_context(viewport={"width": 1280, "height": 900})
    page = ctx.new_page()
    watch = Watch(page, "continuation figure")
    page.goto(f"{BASE}/jobs/{cid}#token={ALICE}")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    xs = 'canvas.diagram[data-var="x"]'
    png = {int(k): v for k, v in page.evaluate(PNG_COLOURS_JS, [f"/api/v1/jobs/{cid}/diagram.png", ALICE]).items()}
    regime = {int(k): v for k, v in page.evaluate(PNG_COLOURS_JS, [f"/api/v1/jobs/{cid}/diagram.png?color=regime", ALICE]).items()}
    for b in branches:
        rgb = hex_rgb(b["colour"])
        legend = page.get_attribute(f'#d-legend [data-key="{b["key"]}"]', "data-colour")
        on_page = page.evaluate(COLOUR_JS, [xs, rgb])
        print(f"branch {b['key']} {b['colour']}: page {on_page} px (legend {legend}), PNG {png.get(rgb, 0)} px, PNG by regime {regime.get(rgb, 0)} px")
        assert legend == b["colour"] and on_page > 20 and png.get(rgb, 0) > 100 and regime.get(rgb, 0) == 0
    watch.check()
    ctx.close()


def running(browser, sid, last):
    """The running job: the legend grows below the diagram without moving it; the inspector of
    an unfinished point waits and then draws it by itself. Narrow (480 px), so that the
    legend's entries wrap onto more lines as regimes arrive: above the plot they pushed it
    down."""
    ctx = browser.new_context(viewport={"width": 480, "height": 900})
    # The job page from its first samples (few regimes yet), then the inspector of the last
    # point (it must find the point unfinished: the job runs about 20 s).
    page = ctx.new_page()
    watch = Watch(page, "running job")
    page.goto(f"{BASE}/jobs/{sid}#token={ALICE}")
    xs = 'canvas.diagram[data-var="x"]'
    wait_until(lambda: count(page, xs) > 0, 60, "the first drawn samples")
    y0 = page.query_selector(xs).bounding_box()["y"]
    n0 = len(page.query_selector_all("#d-legend .entry"))
    h0 = page.query_selector("#d-legend").bounding_box()["height"]
    insp = ctx.new_page()
    iwatch = Watch(insp, "unfinished point")
    insp.goto(f"{BASE}/jobs/{sid}/points/{last}")
    try:
        insp.wait_for_selector("main[data-status='waiting']", timeout=30_000)
    except Exception:
        raise AssertionError(f"the inspector of point {last} never waited: status "
                             f"{insp.get_attribute('main', 'data-status')!r}, error {insp.inner_text('#i-error')!r}, "
                             f"job {api(f'/api/v1/jobs/{sid}', ALICE)['progress']}")
    waiting = insp.inner_text("#i-waiting")
    print(f"inspector of point {last} while the job runs: {waiting!r}")
    assert "not finished" in waiting, waiting
    insp.wait_for_selector("main[data-complete='1']", timeout=180_000)
    status = insp.get_attribute("main", "data-status")
    print(f"inspector of point {last}: drawn by itself once finished ({status})")
    assert status in ("ok", "diverged") and insp.is_hidden("#i-waiting"), status
    for panel in ["orbit", "phase", "poincare", "spectrum"]:
        assert count(insp, f'canvas[data-panel="{panel}"]') > 50, panel
    page.wait_for_selector("main[data-complete='1']", timeout=180_000)
    y1 = page.query_selector(xs).bounding_box()["y"]
    n1 = len(page.query_selector_all("#d-legend .entry"))
    h1 = page.query_selector("#d-legend").bounding_box()["height"]
    panels = page.query_selector("#j-plot .panels").bounding_box()
    legend = page.query_selector("#d-legend").bounding_box()
    print(f"legend: {n0} -> {n1} entries, {h0} -> {h1} px tall during the run; the diagram's top at {y0} -> {y1}; "
          f"the legend's top {legend['y']}, the panels' bottom {panels['y'] + panels['height']}")
    assert n1 > n0, (n0, n1)
    # Where it grows, it grows below the plot: the diagram did not move (and would have,
    # with the legend above it, whenever its entries wrapped onto another line).
    assert legend["y"] >= panels["y"] + panels["height"], (legend, panels)
    assert abs(y1 - y0) < 0.5, (y0, y1)
    watch.check()
    iwatch.check()
    ctx.close()


def touch(browser, jid, bid):
    ctx = browser.new_context(viewport={"width": 390, "height": 844}, device_scale_factor=2, is_mobile=True,
                              has_touch=True, bypass_csp=True)
    page = ctx.new_page()
    watch = Watch(page, "touch")
    page.goto(f"{BASE}/jobs/{jid}#token={ALICE}")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    xs = 'canvas.diagram[data-var="x"]'
    page.query_selector(xs).scroll_into_view_if_needed()
    box = page.query_selector(xs).bounding_box()
    cdp = ctx.new_cdp_session(page)
    cx, cy = box["x"] + box["width"] * 0.55, box["y"] + box["height"] * 0.5

    def span():
        return float(page.get_attribute(xs, "data-x0")), float(page.get_attribute(xs, "data-x1"))

    def touches(kind, pts):
        cdp.send("Input.dispatchTouchEvent", {"type": kind, "touchPoints": [
            {"x": x, "y": y, "id": k, "radiusX": 2, "radiusY": 2, "force": 1} for k, (x, y) in enumerate(pts)]})

    a0, b0 = span()
    # Pinch out: the fingers from 40 px apart to 160 px apart about the same middle.
    touches("touchStart", [(cx - 20, cy), (cx + 20, cy)])
    for k in range(1, 9):
        d = 20 + 60 * k / 8
        touches("touchMove", [(cx - d, cy), (cx + d, cy)])
        time.sleep(0.03)
    cdp.send("Input.dispatchTouchEvent", {"type": "touchEnd", "touchPoints": []})
    wait_until(lambda: (span()[1] - span()[0]) < (b0 - a0) * 0.4, 10, "the pinch to zoom in")
    time.sleep(0.3)
    a1, b1 = span()
    print(f"pinch: s {a0:.4f} .. {b0:.4f} -> {a1:.4f} .. {b1:.4f} (x{(b0 - a0) / (b1 - a1):.2f})")
    assert 3.0 < (b0 - a0) / (b1 - a1) < 5.0, (a0, b0, a1, b1)
    # One finger drags right by 100 px: the same width, shown further left.
    touches("touchStart", [(cx, cy)])
    for k in range(1, 11):
        touches("touchMove", [(cx + 10 * k, cy)])
        time.sleep(0.03)
    cdp.send("Input.dispatchTouchEvent", {"type": "touchEnd", "touchPoints": []})
    wait_until(lambda: span()[0] < a1 - (b1 - a1) * 0.1, 10, "the one-finger pan")
    time.sleep(0.3)
    a2, b2 = span()
    print(f"pan: s {a1:.4f} .. {b1:.4f} -> {a2:.4f} .. {b2:.4f}")
    assert abs((b2 - a2) - (b1 - a1)) < 1e-9 * max(1, abs(b1)), (a1, b1, a2, b2)
    no_horizontal_scroll(page, "phone job after touch")
    shot(page, "phone-touch.png")
    page.goto(f"{BASE}/jobs/{bid}")
    page.wait_for_selector("main[data-complete='1']", timeout=60_000)
    page.wait_for_selector("#b-chart[data-bars]")
    no_horizontal_scroll(page, "phone basins")
    shot(page, "phone-basins.png")
    watch.check()
    ctx.close()


def main():
    # Own jobs, with a model of their own (alpha) so that no result comes from the cache of
    # the other test's jobs.
    # The whirling rotor (alpha 1, f 0, G 0: tests/whirls of the explore crate): one whirl
    # below grazing (s 1.3635) and past the fold (3.3105), two stable ones between, so the
    # shares have two attractors, a birth and a vanishing, and the map two basins.
    whirl = {"alpha": 1.0, "f": 0.0, "G": 0.0}
    settle = {"discard": 400, "keep": 64}
    bid = api("/api/v1/jobs", ALICE, {
        "name": "whirl basins", "model": whirl, "numerics": settle,
        "basins": {"samples": 16, "seed": 5, "x0": [-2, 2], "y0": [-2, 2]},
        "sweep": [{"param": "s", "start": 1.2, "stop": 3.6, "step": 0.3}]})["id"]
    mid = api("/api/v1/jobs", ALICE, {
        "name": "whirl basin map", "model": {**whirl, "s": 2.5}, "numerics": settle,
        "sweep": [{"param": "x0", "start": -2.1, "stop": 2.1, "step": 0.7},
                  {"param": "y0", "start": -2.1, "stop": 2.1, "step": 0.7}]})["id"]
    cid = api("/api/v1/jobs", ALICE, {
        "name": "both ways (figure)", "model": {"alpha": 0.45}, "numerics": SMALL,
        "sweep": [{"param": "s", "start": 0.5, "stop": 1.5, "step": 0.05, "continuation": "both"}]})["id"]
    for j in (bid, mid, cid):
        wait_until(lambda: api(f"/api/v1/jobs/{j}", ALICE)["state"] == "done", 300, f"job {j} to finish")
    # The running job, sized from a calibration so that it runs about 12 s here.
    numerics = {"steps_per_period": 3000, "discard": 10, "keep": 40}
    t0 = time.time()
    calib = api("/api/v1/jobs", ALICE, {
        "name": "analysis calibration", "model": {"alpha": 0.41}, "numerics": numerics,
        "sweep": [{"param": "s", "start": 0.5, "stop": 0.5 + 0.01 * 19, "step": 0.01}]})["id"]
    wait_until(lambda: api(f"/api/v1/jobs/{calib}", ALICE)["state"] == "done", 120, "calibration")
    per_point = max(1e-4, (time.time() - t0) / 20)
    points = int(min(8000, max(300, 20 / per_point)))

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        # Created once the browser is up, so that the page sees it from its first regimes.
        sid = api("/api/v1/jobs", ALICE, {
            "name": "analysis running", "model": {"alpha": 0.43}, "numerics": numerics,
            "sweep": [{"param": "s", "start": 0.1, "stop": 4.4, "step": 4.3 / (points - 0.5)}]})["id"]
        print(f"calibration: {per_point * 1e3:.1f} ms a point; the running job gets {points} points")
        running(browser, sid, points - 1)
        branches = basins(browser, bid, mid)
        continuation_png(browser, cid, branches)
        touch(browser, sid, bid)
        browser.close()
    print("analysis browser test: ok")


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"analysis browser test FAILED: {e}", file=sys.stderr)
        sys.exit(1)
