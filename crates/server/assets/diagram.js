// The one-axis bifurcation diagram: Poincare samples of X and of Y against the swept
// parameter, one panel each, drawn by pixel into ImageData (no DOM node or path per sample),
// so that 250,000 points x 100 samples stay interactive.
//
// Data arrive in completion order (results.bin pages) and are appended to flat typed arrays;
// while the view does not change, a new page is drawn into the existing image alone (the
// diagram draws itself as points arrive at the cost of the new points only). A change of view
// (zoom, pan, reset, a colour toggle, a range that grew) redraws everything.
//
// A wheel zoom or a pan on a huge job first draws a preview: every k-th point, so that at
// most PREVIEW_SAMPLES samples are drawn, and no more than the last drawings' cost per
// sample lets fit in PREVIEW_BUDGET_MS, so that the frame keeps up with the wheel on a slow
// or busy machine too; the full drawing follows once the interaction pauses (FULL_AFTER_MS).
// At 250,000 points a pixel column holds hundreds of points, so the preview looks almost
// the same.

import { BACKGROUND, drawAxes, fitCanvas, fmt, marginFor, padded, plotArea } from './plot.js';
import { h, NBSP } from './dom.js';
import { BRANCHES } from './palette.js'; // refs: not a file (the server generates it)
import { regimeColour, regimeKey, regimeLabel, regimeMarker, regimeOrder, rgbaWord, REGIME } from './regimes.js';

const BG_WORD = rgbaWord(BACKGROUND);
const BLACK = rgbaWord('#000000');
const PREVIEW_SAMPLES = 3_000_000;
// What a preview may spend drawing samples: about half a 60 Hz frame (16.7 ms), the rest left
// to the canvas's own work (the image's allocation and copy, the axes, the compositor).
const PREVIEW_BUDGET_MS = 8;
// The fewest samples of a drawing whose time is taken as a measure of the cost per sample
// (below, the fixed costs dominate it).
const COST_SAMPLES = 200_000;
const FULL_AFTER_MS = 150;
const PANELS = [
  { key: 'x', label: 'X' },
  { key: 'y', label: 'Y' },
];

// A continuation "both" job's two branches, drawn in a colour each instead of by regime, as
// dots BRANCH_DOT pixels square (one pixel is too thin to tell blue from orange), the up
// branch's just left of its parameter and the down branch's just right of it, so that where
// the branches coincide (most of a sweep) both show side by side. The legend says so. Colours
// and words are the server's palette's (rotorsweep_plot::palette::BRANCH_COLOURS): its
// diagram.png/svg draws the branches the same way.
const LOOK = Object.fromEntries(BRANCHES.map((b) => [b.key, b]));
const BRANCH = {
  up: { colour: LOOK.up.colour, label: LOOK.up.label, order: -2, side: -1 },
  down: { colour: LOOK.down.colour, label: LOOK.down.label, order: -1, side: 1 },
};
const BRANCH_DOT = 2;
// Below this many samples in view, a regime's samples are squares of SPARSE_DOT CSS pixels, not
// single pixels (crates/plot's DOT_SAMPLES: the figures draw discs below it too).
const DOT_SAMPLES = 20000;
const SPARSE_DOT = 3;
const keyColour = (k) => (BRANCH[k] ? BRANCH[k].colour : regimeColour(k));
const keyLabel = (k) => (BRANCH[k] ? BRANCH[k].label : regimeLabel(k));
const keyOrder = (k) => (BRANCH[k] ? BRANCH[k].order : regimeOrder(k));

/**
 * Flat, growable storage of the points and their samples. `branchGrid`: for a continuation
 * "both" job its grid's point count G (indices below G are the up branch, the others the down
 * branch: the spec's numbering), so that a point's key is its branch; else its regime.
 */
class Store {
  constructor(branchGrid = 0) {
    this.branchGrid = branchGrid;
    this.n = 0;
    this.m = 0;
    this.param = new Float64Array(1024);
    this.index = new Uint32Array(1024);
    this.key = new Uint8Array(1024);
    this.start = new Uint32Array(1024);
    this.rows = new Uint32Array(1024);
    this.diverged = new Uint8Array(1024);
    // The side of its place a branch point's dot is drawn on (BRANCH's `side`: -1 left,
    // 1 right); 0 for a point drawn by regime (one pixel at its place).
    this.dodge = new Int8Array(1024);
    // Per point: its largest Lyapunov exponent (NaN when not computed) and max R, for the LLE
    // panel and the readout.
    this.lle = new Float32Array(1024);
    this.maxR = new Float32Array(1024);
    this.xs = new Float32Array(65536);
    this.ys = new Float32Array(65536);
    this.keys = [];
    this.keyId = new Map();
    this.counts = [];
    this.min = { x: Infinity, y: Infinity, lle: Infinity };
    this.max = { x: -Infinity, y: -Infinity, lle: -Infinity };
    this.pmin = Infinity;
    this.pmax = -Infinity;
  }

  static grow(a, need) {
    if (need <= a.length) return a;
    let len = a.length;
    while (len < need) len *= 2;
    const b = new a.constructor(len);
    b.set(a);
    return b;
  }

  idOf(key) {
    let id = this.keyId.get(key);
    if (id === undefined) {
      id = this.keys.length;
      this.keys.push(key);
      this.counts.push(0);
      this.keyId.set(key, id);
    }
    return id;
  }

  /** Appends parsed results.bin points; returns the range [from, to) of the new ones. */
  add(points) {
    const from = this.n;
    const n = this.n + points.length;
    for (const f of ['param', 'index', 'key', 'start', 'rows', 'diverged', 'dodge', 'lle', 'maxR']) {
      this[f] = Store.grow(this[f], n);
    }
    let m = this.m;
    for (const p of points) m += p.rows;
    this.xs = Store.grow(this.xs, m);
    this.ys = Store.grow(this.ys, m);
    let i = this.n;
    for (const p of points) {
      this.param[i] = p.p1;
      this.index[i] = p.index;
      const key = this.branchGrid ? (p.index < this.branchGrid ? 'up' : 'down') : regimeKey(p.regime, p.period);
      const id = this.idOf(key);
      this.dodge[i] = BRANCH[key] ? BRANCH[key].side : 0;
      this.key[i] = id;
      this.counts[id]++;
      this.diverged[i] = p.regime === REGIME.DIVERGED ? 1 : 0;
      this.lle[i] = p.lle;
      this.maxR[i] = p.maxR;
      if (isFinite(p.lle)) {
        if (p.lle < this.min.lle) this.min.lle = p.lle;
        if (p.lle > this.max.lle) this.max.lle = p.lle;
      }
      this.start[i] = this.m;
      this.rows[i] = p.rows;
      this.xs.set(p.x, this.m);
      this.ys.set(p.y, this.m);
      // The ranges parseResults found while decoding (no second pass over the samples).
      if (p.xmin < this.min.x) this.min.x = p.xmin;
      if (p.xmax > this.max.x) this.max.x = p.xmax;
      if (p.ymin < this.min.y) this.min.y = p.ymin;
      if (p.ymax > this.max.y) this.max.y = p.ymax;
      if (p.p1 < this.pmin) this.pmin = p.p1;
      if (p.p1 > this.pmax) this.pmax = p.p1;
      this.m += p.rows;
      i++;
    }
    this.n = n;
    return [from, n];
  }
}

/**
 * The hot loop, on its own so that the JIT sees one shape of arguments: for points from,
 * from + step, ..., each sample is one multiply-add, one compare and one store into `words`
 * (the image as little-endian RGBA words), in pixel column (param - x0) * sx.
 */
function drawSamples(words, ranks, W, H, d, vals, lut, rk, plus, x0, sx, y1, sy, from, step, dot, sz) {
  const param = d.param, start = d.start, rows = d.rows, keyOf = d.key, dodge = d.dodge, n = d.n;
  for (let i = from; i < n; i += step) {
    const fx = (param[i] - x0) * sx;
    if (!(fx >= 0 && fx < W)) continue;
    const c = lut[keyOf[i]];
    const e = start[i] + rows[i];
    if (dodge[i] === 0) {
      // A regime's sample: its pixel unless a higher class holds it (the figures' rule:
      // the picture does not depend on the order the points finished); a long period's is a
      // plus of five pixels.
      const px = fx | 0;
      const r = rk[keyOf[i]];
      if (plus[keyOf[i]]) {
        for (let k = start[i]; k < e; k++) {
          const fy = (y1 - vals[k]) * sy;
          if (!(fy >= 0 && fy < H)) continue;
          const py = fy | 0;
          for (let m = 0; m < 5; m++) {
            const qx = px + (m === 1 ? -1 : m === 2 ? 1 : 0);
            const qy = py + (m === 3 ? -1 : m === 4 ? 1 : 0);
            if (qx < 0 || qx >= W || qy < 0 || qy >= H) continue;
            const j = qy * W + qx;
            if (r >= ranks[j]) { ranks[j] = r; words[j] = c; }
          }
        }
        continue;
      }
      if (sz > 1) {
        // Sparse: a square of sz x sz pixels, so that a sample is seen (the figures' discs).
        const half = sz >> 1;
        const c0 = Math.max(0, px - half), c1 = Math.min(W, px - half + sz);
        for (let k = start[i]; k < e; k++) {
          const fy = (y1 - vals[k]) * sy;
          if (!(fy >= 0 && fy < H)) continue;
          const r0 = Math.max(0, (fy | 0) - half), r1 = Math.min(H, (fy | 0) - half + sz);
          for (let yy = r0; yy < r1; yy++) {
            for (let xx = c0; xx < c1; xx++) {
              const j = yy * W + xx;
              if (r >= ranks[j]) { ranks[j] = r; words[j] = c; }
            }
          }
        }
        continue;
      }
      for (let k = start[i]; k < e; k++) {
        const fy = (y1 - vals[k]) * sy;
        if (fy >= 0 && fy < H) {
          const j = (fy | 0) * W + px;
          if (r >= ranks[j]) { ranks[j] = r; words[j] = c; }
        }
      }
      continue;
    }
    // A branch point: a dot x dot square on its side of the column (left: ending at it;
    // right: starting just after it), clipped to the plot.
    const left = (fx | 0) + (dodge[i] > 0 ? 1 : 1 - dot);
    const c0 = Math.max(0, left), c1 = Math.min(W, left + dot);
    for (let k = start[i]; k < e; k++) {
      const fy = (y1 - vals[k]) * sy;
      if (!(fy >= 0 && fy < H)) continue;
      const r1 = Math.min(H, (fy | 0) + dot);
      for (let r = fy | 0; r < r1; r++) words.fill(c, r * W + c0, r * W + c1);
    }
  }
}

/**
 * The LLE panel's points: one dot x dot square per point at (parameter, LLE) in its key's
 * colour, the higher rank winning a shared pixel (as the samples).
 */
function drawLle(words, ranks, W, H, d, lut, rk, x0, sx, y1, sy, from, step, dot) {
  const param = d.param, lle = d.lle, keyOf = d.key, n = d.n;
  for (let i = from; i < n; i += step) {
    const v = lle[i];
    if (!isFinite(v)) continue;
    const fx = (param[i] - x0) * sx, fy = (y1 - v) * sy;
    if (!(fx >= 0 && fx < W && fy >= 0 && fy < H)) continue;
    const c = lut[keyOf[i]], r = rk[keyOf[i]];
    const cx = Math.min(W - dot, Math.max(0, (fx | 0) - (dot >> 1)));
    const cy = Math.min(H - dot, Math.max(0, (fy | 0) - (dot >> 1)));
    for (let yy = cy; yy < cy + dot; yy++) {
      for (let xx = cx; xx < cx + dot; xx++) {
        const j = yy * W + xx;
        if (r >= ranks[j]) { ranks[j] = r; words[j] = c; }
      }
    }
  }
}

export class Diagram {
  /**
   * `root`: the element to build in; `axis`: {param, range: [min, max]}; `onPick(index)`:
   * called with a point's index when the user clicks it.
   */
  constructor(root, axis, onPick) {
    this.axis = axis;
    this.onPick = onPick;
    this.data = new Store(axis.branchGrid || 0);
    this.black = false;
    this.view = { x: null, x_y: null, y_y: null };
    this.frame = 0;
    this.previewing = false;
    this.fullTimer = 0;
    this.lastRenderMs = 0;
    // The last sizeable drawing's milliseconds per sample (0: none measured yet).
    this.msPerSample = 0;
    this.viewSamples = 0;
    this.pending = undefined;
    this.legend = h('div', { class: 'legend', id: 'd-legend' });
    this.readout = h('div', { class: 'readout', id: 'd-readout' }, NBSP);
    root.replaceChildren(
      h(
        'div',
        { class: 'diagram-tools' },
        h('label', {}, h('input', { type: 'checkbox', id: 'd-black' }), ' black (as printed)'),
        h('button', { type: 'button', id: 'd-reset' }, 'Reset zoom'),
        h(
          'span',
          { class: 'muted' },
          'wheel: zoom s (shift: the value) · drag: zoom to box · shift-drag: pan · ' +
            'double-click: reset · click a sample: inspect its point · touch: pinch to zoom, one finger pans',
        ),
      ),
      // The legend under the panels and their readout: it grows as regimes arrive during a
      // run, and above them it pushed the plot down under the reader's pointer.
      h('div', { class: 'panels' }),
      this.readout,
      this.legend,
    );
    root.querySelector('#d-black').addEventListener('change', (e) => {
      this.black = e.target.checked;
      this.invalidate();
    });
    root.querySelector('#d-reset').addEventListener('click', () => this.reset());
    const box = root.querySelector('.panels');
    // A job with Lyapunov exponents: the LLE against the parameter under the two panels (the
    // paper's figures 13-21).
    const panels = axis.lle ? [...PANELS, { key: 'lle', label: 'LLE (1/T)' }] : PANELS;
    this.panels = panels.map((p) => {
      const wrap = document.createElement('div');
      wrap.className = 'panel';
      const canvas = document.createElement('canvas');
      canvas.className = p.key === 'lle' ? 'diagram lle' : 'diagram';
      canvas.dataset.var = p.key;
      // An image to assistive technology, with a text alternative kept current (render), and
      // a keyboard stop: arrows pan, + and - zoom, Enter inspects the point nearest the middle.
      canvas.setAttribute('role', 'img');
      canvas.setAttribute('aria-label', `bifurcation diagram of ${p.label}: loading`);
      canvas.tabIndex = 0;
      const sel = document.createElement('div');
      sel.className = 'selection';
      sel.hidden = true;
      wrap.append(canvas, sel);
      box.append(wrap);
      const panel = { ...p, canvas, sel, image: null };
      this.attach(panel);
      return panel;
    });
    this.onResize = () => this.invalidate();
    window.addEventListener('resize', this.onResize);
  }

  destroy() {
    window.removeEventListener('resize', this.onResize);
    cancelAnimationFrame(this.frame);
    clearTimeout(this.fullTimer);
  }

  add(points) {
    if (!points.length) return;
    const range = this.data.add(points);
    this.schedule(range);
  }

  /** Shows the parameter range [lo, hi] with a little air (a single value: a tenth of the
   * sweep around it). */
  zoomTo(lo, hi) {
    const [a, b] = this.axis.range;
    const air = hi > lo ? (hi - lo) * 0.25 : Math.abs(b - a) * 0.05 || 1;
    this.view.x = [lo - air, hi + air];
    this.invalidate();
  }

  reset() {
    this.view = { x: null, x_y: null, y_y: null };
    this.invalidate();
  }

  invalidate() {
    this.schedule(null);
  }

  /** A redraw while the user zooms or pans: a preview now, the full drawing when they pause. */
  interact() {
    this.previewing = true;
    clearTimeout(this.fullTimer);
    this.fullTimer = setTimeout(() => {
      this.previewing = false;
      this.invalidate();
    }, FULL_AFTER_MS);
    this.invalidate();
  }

  /** Draws at the next frame: the new points in `range` if nothing else changed, else all. */
  schedule(range) {
    // pending: undefined (nothing to draw), null (everything), [from, to) (new points only).
    if (range === null || this.pending === null) this.pending = null;
    else if (this.pending === undefined) this.pending = range;
    else this.pending = [Math.min(this.pending[0], range[0]), Math.max(this.pending[1], range[1])];
    cancelAnimationFrame(this.frame);
    this.frame = requestAnimationFrame(() => {
      const r = this.pending;
      this.pending = undefined;
      this.render(r);
    });
  }

  xRange() {
    if (this.view.x) return this.view.x;
    const [a, b] = this.axis.range;
    return padded(Math.min(a, this.data.pmin), Math.max(b, this.data.pmax), 0.01);
  }

  yRange(k) {
    return this.view[k + '_y'] || padded(this.data.min[k], this.data.max[k]);
  }

  /** A key describing everything an image depends on but the points themselves. */
  viewKey(panel, area) {
    return JSON.stringify([this.xRange(), this.yRange(panel.key), this.black, area, this.dpr]);
  }

  /** The point stride of a preview: 1 (every point) unless the view holds too many samples. */
  stride(xr) {
    const d = this.data;
    let n = 0;
    for (let i = 0; i < d.n; i++) {
      if (d.param[i] >= xr[0] && d.param[i] <= xr[1]) n += d.rows[i];
    }
    // Both sample panels draw them (the LLE panel one per point, not counted).
    this.viewSamples = 2 * n;
    if (!this.previewing) return 1;
    const fit = this.msPerSample > 0 ? PREVIEW_BUDGET_MS / this.msPerSample : PREVIEW_SAMPLES;
    return Math.max(1, Math.ceil(this.viewSamples / Math.min(PREVIEW_SAMPLES, fit)));
  }

  render(range) {
    const t0 = performance.now();
    const d = this.data;
    const step = this.stride(this.xRange());
    // How many samples the view will hold once the job is done (its share of the job's
    // expected samples): few, and each is drawn large enough to see. From the expected count,
    // not the arrived one, so that a running job does not switch from squares to pixels.
    const [a0, b0] = this.axis.range, [a, b] = this.xRange();
    const share = b0 > a0 ? Math.min(1, (b - a) / (b0 - a0)) : 1;
    const sparse = (this.axis.expectedSamples || Infinity) * share < DOT_SAMPLES;
    const lut = new Uint32Array(d.keys.length);
    d.keys.forEach((k, i) => (lut[i] = this.black ? BLACK : rgbaWord(keyColour(k))));
    // Draw rank (1 + the palette's; 0 is the background) and marker of every key.
    const rk = new Uint8Array(d.keys.length);
    const plus = new Uint8Array(d.keys.length);
    d.keys.forEach((k, i) => {
      rk[i] = this.black || BRANCH[k] ? 1 : 1 + regimeOrder(k);
      plus[i] = !this.black && !BRANCH[k] && regimeMarker(k) === 'plus' ? 1 : 0;
    });
    // One left margin for both panels, wide enough for either's y labels (measured), so that
    // their s axes line up.
    let left = 0;
    for (const panel of this.panels) {
      const { ctx, height } = fitCanvas(panel.canvas);
      left = Math.max(left, marginFor(ctx, height, this.yRange(panel.key)).left);
    }
    let whole = true;
    for (const panel of this.panels) {
      const { ctx, dpr, width, height } = fitCanvas(panel.canvas);
      this.dpr = dpr;
      const area = plotArea(width, height, { ...marginFor(ctx, height, this.yRange(panel.key)), left });
      const W = Math.round(area.width * dpr);
      const H = Math.round(area.height * dpr);
      const xr = this.xRange();
      const yr = this.yRange(panel.key);
      const key = this.viewKey(panel, area) + step + (sparse ? 's' : 'd');
      let from = 0;
      if (panel.image && panel.viewKey === key && range && panel.image.width === W && step === 1) {
        from = range[0];
      } else {
        if (panel.image && panel.image.width === W && panel.image.height === H) {
          // The same size: the image and its ranks cleared in place. A new pair each frame
          // (megabytes at every wheel step) made the garbage collector pause inside previews.
          panel.ranks.fill(0);
        } else {
          panel.image = new ImageData(W, H);
          panel.words = new Uint32Array(panel.image.data.buffer);
          panel.ranks = new Uint8Array(W * H);
        }
        panel.words.fill(BG_WORD);
        panel.viewKey = key;
        from = 0;
      }
      if (from !== 0) whole = false;
      const vals = panel.key === 'x' ? d.xs : d.ys;
      const dot = BRANCH_DOT * Math.max(1, Math.round(dpr));
if (panel.key === 'lle') {
        drawLle(panel.words, panel.ranks, W, H, d, lut, rk, xr[0], W / (xr[1] - xr[0]), yr[1], H / (yr[1] - yr[0]), from, step, 2 * Math.max(1, Math.round(dpr)));
      } else {
        const sz = sparse ? SPARSE_DOT * Math.max(1, Math.round(dpr)) : 1;
        drawSamples(panel.words, panel.ranks, W, H, d, vals, lut, rk, plus, xr[0], W / (xr[1] - xr[0]), yr[1], H / (yr[1] - yr[0]), from, step, dot, sz);
        panel.canvas.dataset.sparse = sparse ? '1' : '0';
      }
      ctx.fillStyle = BACKGROUND;
      ctx.fillRect(0, 0, width, height);
      ctx.putImageData(panel.image, Math.round(area.left * dpr), Math.round(area.top * dpr));
      this.markDiverged(ctx, area, xr);
      if (panel.key === 'lle') this.zeroLine(ctx, area, yr);
      drawAxes(ctx, area, xr, yr, this.axis.param, panel.label);
      panel.area = area;
      panel.xr = xr;
      panel.yr = yr;
      const c = panel.canvas.dataset;
      c.plot = [area.left, area.top, area.width, area.height].join(',');
      c.x0 = xr[0];
      c.x1 = xr[1];
      c.y0 = yr[0];
      c.y1 = yr[1];
      c.points = d.n;
      panel.canvas.setAttribute('aria-label', this.describe(panel, xr, yr));
    }
    this.drawLegend();
    this.lastRenderMs = performance.now() - t0;
    // Only a whole drawing (not new points added to the image) of enough samples measures
    // the cost per sample; it includes the fixed costs, so the preview errs on the short side.
    const drawnSamples = this.viewSamples / step;
    if (whole && drawnSamples >= COST_SAMPLES) this.msPerSample = this.lastRenderMs / drawnSamples;
    for (const p of this.panels) {
      // For measurements: how long the last drawing took, and whether it was a preview.
      p.canvas.dataset.renderMs = this.lastRenderMs.toFixed(2);
      p.canvas.dataset.stride = step;
      if (step === 1) p.canvas.dataset.fullRenderMs = this.lastRenderMs.toFixed(2);
    }
  }

  /** The LLE panel's zero: chaos above it, regular motion at or below. */
  zeroLine(ctx, area, yr) {
    if (!(yr[0] < 0 && yr[1] > 0)) return;
    const y = Math.round(area.top + area.height - (0 - yr[0]) * (area.height / (yr[1] - yr[0]))) + 0.5;
    ctx.save();
    ctx.strokeStyle = '#555555';
    ctx.setLineDash([4, 3]);
    ctx.beginPath();
    ctx.moveTo(area.left, y);
    ctx.lineTo(area.left + area.width, y);
    ctx.stroke();
    ctx.restore();
  }

  /** The text alternative of a panel: what it plots, over which ranges, and its regimes. */
  describe(panel, xr, yr) {
    const d = this.data;
    const regimes = d.keys
      .map((k, i) => [k, d.counts[i]])
      .sort((a, b) => keyOrder(a[0]) - keyOrder(b[0]))
      .map(([k, n]) => `${keyLabel(k)} ${n}`)
      .join(', ');
    const what = panel.key === 'lle' ? `largest Lyapunov exponent (1/period)` : `Poincaré samples of ${panel.label}`;
    return (
      `bifurcation diagram: ${what} against ${this.axis.param}, ` +
      `${this.axis.param} ${fmt(xr[0], (xr[1] - xr[0]) / 10)} to ${fmt(xr[1], (xr[1] - xr[0]) / 10)}, ` +
      `${panel.label} ${fmt(yr[0], (yr[1] - yr[0]) / 10)} to ${fmt(yr[1], (yr[1] - yr[0]) / 10)}; ` +
      `${d.n} points` + (regimes ? `: ${regimes}` : '') +
      '. Keys: arrows pan, + and - zoom, 0 resets, Enter inspects the point nearest the middle.'
    );
  }

  /** Diverged points: a tick under the axis at their parameter, in the diverged colour. */
  markDiverged(ctx, area, xr) {
    const d = this.data;
    const sx = area.width / (xr[1] - xr[0]);
    ctx.fillStyle = regimeColour('diverged');
    const y = area.top + area.height + 1;
    // One tick per pixel column that holds a diverged point, not one per point: a
    // 250,000-point job with many diverged points spent 2 s of a zoom's frames in fillRect.
    const cols = new Uint8Array(Math.ceil(area.width) + 1);
    for (let i = 0; i < d.n; i++) {
      if (!d.diverged[i]) continue;
      const x = (d.param[i] - xr[0]) * sx;
      if (x >= 0 && x <= area.width) cols[Math.round(x)] = 1;
    }
    for (let c = 0; c < cols.length; c++) if (cols[c]) ctx.fillRect(area.left + c - 1, y, 2, 4);
  }

  drawLegend() {
    const d = this.data;
    const entries = d.keys
      .map((k, i) => [k, d.counts[i]])
      .sort((a, b) => keyOrder(a[0]) - keyOrder(b[0]));
    const sig = JSON.stringify([entries, this.black]);
    if (sig === this.legendSig) return;
    this.legendSig = sig;
    this.legend.replaceChildren(
      ...entries.map(([k, n]) => {
        const s = document.createElement('span');
        s.className = 'entry';
        const sw = document.createElement('i');
        const colour = this.black ? '#000000' : keyColour(k);
        if (!this.black && !BRANCH[k] && regimeMarker(k) === 'plus') {
          // The marker as the figure draws it: a plus, not a square of one more hue.
          sw.className = 'plus';
          sw.style.color = colour;
          sw.textContent = '+';
        } else {
          sw.style.background = colour;
        }
        s.dataset.key = k;
        s.dataset.colour = colour;
        s.append(sw, `${keyLabel(k)} (${n})`);
        if (k === 'diverged') s.title = 'diverged points are also marked under the axis';
        return s;
      }),
    );
  }

  /** Data coordinates of a mouse event over a panel, and whether it is inside the plot. */
  at(panel, e) {
    const r = panel.canvas.getBoundingClientRect();
    const a = panel.area;
    const cx = e.clientX - r.left - a.left;
    const cy = e.clientY - r.top - a.top;
    const xr = panel.xr, yr = panel.yr;
    return {
      cx,
      cy,
      inside: cx >= 0 && cy >= 0 && cx <= a.width && cy <= a.height,
      x: xr[0] + (cx / a.width) * (xr[1] - xr[0]),
      y: yr[1] - (cy / a.height) * (yr[1] - yr[0]),
    };
  }

  /** The point whose sample is nearest (in pixels) to a click, within a few pixels. */
  pick(panel, p) {
    const i = this.nearest(panel, p, 36);
    return i < 0 ? null : this.data.index[i];
  }

  /** The position in the store of the point drawn nearest to `p` within sqrt(r2) pixels
   * (a sample, or on the LLE panel the point's exponent), or -1. */
  nearest(panel, p, r2) {
    const d = this.data;
    const a = panel.area, xr = panel.xr, yr = panel.yr;
    const sx = a.width / (xr[1] - xr[0]);
    const sy = a.height / (yr[1] - yr[0]);
    const vals = panel.key === 'x' ? d.xs : d.ys;
    let best = -1, bestD = r2;
    for (let i = 0; i < d.n; i++) {
      const dx = (d.param[i] - xr[0]) * sx - p.cx;
      if (dx * dx > bestD) continue;
      if (panel.key === 'lle') {
        if (!isFinite(d.lle[i])) continue;
        const dy = (yr[1] - d.lle[i]) * sy - p.cy;
        if (dx * dx + dy * dy < bestD) {
          bestD = dx * dx + dy * dy;
          best = i;
        }
        continue;
      }
      for (let k = d.start[i]; k < d.start[i] + d.rows[i]; k++) {
        const dy = (yr[1] - vals[k]) * sy - p.cy;
        const dd = dx * dx + dy * dy;
        if (dd < bestD) {
          bestD = dd;
          best = i;
        }
      }
    }
    return best;
  }

  attach(panel) {
    const c = panel.canvas;
    c.addEventListener(
      'wheel',
      (e) => {
        if (!panel.area) return;
        e.preventDefault();
        const p = this.at(panel, e);
        const f = Math.exp(Math.max(-1, Math.min(1, e.deltaY * 0.0015)));
        if (e.shiftKey) {
          const yr = panel.yr;
          this.view[panel.key + '_y'] = [p.y - (p.y - yr[0]) * f, p.y + (yr[1] - p.y) * f];
        } else {
          const xr = panel.xr;
          this.view.x = [p.x - (p.x - xr[0]) * f, p.x + (xr[1] - p.x) * f];
        }
        this.interact();
      },
      { passive: false },
    );
    let drag = null;
    c.addEventListener('mousedown', (e) => {
      if (e.button !== 0 || !panel.area) return;
      e.preventDefault();
      drag = { start: this.at(panel, e), pan: e.shiftKey, xr: panel.xr, yr: panel.yr, moved: false };
    });
    const move = (e) => {
      if (!panel.area) return;
      const p = this.at(panel, e);
      if (!drag) {
        this.showReadout(panel, p);
        return;
      }
      const s = drag.start;
      if (Math.abs(p.cx - s.cx) + Math.abs(p.cy - s.cy) > 4) drag.moved = true;
      if (!drag.moved) return;
      if (drag.pan) {
        const a = panel.area;
        const dx = ((p.cx - s.cx) / a.width) * (drag.xr[1] - drag.xr[0]);
        const dy = ((p.cy - s.cy) / a.height) * (drag.yr[1] - drag.yr[0]);
        this.view.x = [drag.xr[0] - dx, drag.xr[1] - dx];
        this.view[panel.key + '_y'] = [drag.yr[0] + dy, drag.yr[1] + dy];
        this.interact();
      } else {
        const a = panel.area;
        const l = Math.max(0, Math.min(s.cx, p.cx)), r = Math.min(a.width, Math.max(s.cx, p.cx));
        const t = Math.max(0, Math.min(s.cy, p.cy)), b = Math.min(a.height, Math.max(s.cy, p.cy));
        Object.assign(panel.sel.style, {
          left: a.left + l + 'px',
          top: a.top + t + 'px',
          width: r - l + 'px',
          height: b - t + 'px',
        });
        panel.sel.hidden = false;
      }
    };
    c.addEventListener('mousemove', move);
    window.addEventListener('mousemove', (e) => drag && move(e));
    window.addEventListener('mouseup', (e) => {
      if (!drag) return;
      const d = drag;
      drag = null;
      panel.sel.hidden = true;
      const p = this.at(panel, e);
      if (!d.moved) {
        if (p.inside) {
          const index = this.pick(panel, p);
          if (index !== null) this.onPick(index);
        }
        return;
      }
      if (d.pan) return;
      const x0 = Math.min(d.start.x, p.x), x1 = Math.max(d.start.x, p.x);
      const y0 = Math.min(d.start.y, p.y), y1 = Math.max(d.start.y, p.y);
      if (x1 > x0 && y1 > y0) {
        this.view.x = [x0, x1];
        this.view[panel.key + '_y'] = [y0, y1];
        this.invalidate();
      }
    });
    c.addEventListener('mouseleave', () => (this.readout.textContent = NBSP));
    c.addEventListener('keydown', (e) => {
      if (!panel.area || e.ctrlKey || e.metaKey || e.altKey) return;
      const xr = panel.xr, yr = panel.yr;
      const w = xr[1] - xr[0], hgt = yr[1] - yr[0];
      const mid = (xr[0] + xr[1]) / 2;
      const key = e.key;
      if (key === 'ArrowLeft' || key === 'ArrowRight') {
        const dx = (key === 'ArrowLeft' ? -0.1 : 0.1) * w;
        this.view.x = [xr[0] + dx, xr[1] + dx];
      } else if (key === 'ArrowUp' || key === 'ArrowDown') {
        const dy = (key === 'ArrowDown' ? -0.1 : 0.1) * hgt;
        this.view[panel.key + '_y'] = [yr[0] + dy, yr[1] + dy];
      } else if (key === '+' || key === '=' || key === '-') {
        const f = key === '-' ? 1.25 : 0.8;
        this.view.x = [mid - (w / 2) * f, mid + (w / 2) * f];
      } else if (key === '0') {
        this.reset();
        e.preventDefault();
        return;
      } else if (key === 'Enter') {
        // The point nearest the middle of the view, by parameter: the inspector of it.
        const d = this.data;
        let best = -1, bestD = Infinity;
        for (let i = 0; i < d.n; i++) {
          const dd = Math.abs(d.param[i] - mid);
          if (dd < bestD && d.param[i] >= xr[0] && d.param[i] <= xr[1]) {
            bestD = dd;
            best = i;
          }
        }
        if (best >= 0) this.onPick(d.index[best]);
        e.preventDefault();
        return;
      } else return;
      e.preventDefault();
      this.interact();
    });
    c.addEventListener('dblclick', () => this.reset());
    this.attachTouch(panel);
  }

  /**
   * Touch, by pointer events: one finger pans both axes, two pinch the parameter axis (the
   * value under the fingers' middle stays under it), a tap without a move inspects the point
   * under it as a click does. Each gesture is measured from where its fingers went down and
   * the view they found (a finger more or less starts a new one), so that a slow redraw loses
   * no movement. The canvas's touch-action is none (style.css): the page scrolls elsewhere.
   */
  attachTouch(panel) {
    const c = panel.canvas;
    const touches = new Map();
    let gesture = null;
    const begin = (moved) => {
      gesture = touches.size
        ? { start: new Map(touches), xr: this.xRange(), yr: this.yRange(panel.key), moved }
        : null;
    };
    c.addEventListener('pointerdown', (e) => {
      if (e.pointerType !== 'touch' || !panel.area) return;
      // No mouse events after it: the mouse handlers would take the finger for a drag box.
      e.preventDefault();
      touches.set(e.pointerId, this.at(panel, e));
      begin(touches.size > 1 || (gesture !== null && gesture.moved));
    });
    c.addEventListener('pointermove', (e) => {
      if (e.pointerType !== 'touch' || !gesture || !touches.has(e.pointerId)) return;
      e.preventDefault();
      touches.set(e.pointerId, this.at(panel, e));
      const a = panel.area;
      const ids = [...gesture.start.keys()].filter((k) => touches.has(k)).slice(0, 2);
      const { xr, yr } = gesture;
      if (ids.length === 2) {
        const [p0, p1] = ids.map((k) => gesture.start.get(k));
        const [q0, q1] = ids.map((k) => touches.get(k));
        const d0 = Math.abs(p1.cx - p0.cx), d1 = Math.abs(q1.cx - q0.cx);
        // Fingers one above the other say nothing about the parameter axis.
        if (d0 < 10 || d1 < 10) return;
        const w = ((xr[1] - xr[0]) * d0) / d1;
        const mid = xr[0] + ((p0.cx + p1.cx) / 2 / a.width) * (xr[1] - xr[0]);
        const left = mid - ((q0.cx + q1.cx) / 2 / a.width) * w;
        this.view.x = [left, left + w];
      } else if (ids.length === 1) {
        const p = gesture.start.get(ids[0]), q = touches.get(ids[0]);
        if (!gesture.moved && Math.abs(q.cx - p.cx) + Math.abs(q.cy - p.cy) <= 6) return;
        const dx = ((q.cx - p.cx) / a.width) * (xr[1] - xr[0]);
        const dy = ((q.cy - p.cy) / a.height) * (yr[1] - yr[0]);
        this.view.x = [xr[0] - dx, xr[1] - dx];
        this.view[panel.key + '_y'] = [yr[0] + dy, yr[1] + dy];
      } else return;
      gesture.moved = true;
      this.interact();
    });
    const end = (e) => {
      if (e.pointerType !== 'touch' || !touches.has(e.pointerId)) return;
      const p = touches.get(e.pointerId);
      const tap = gesture && !gesture.moved && touches.size === 1 && e.type === 'pointerup';
      touches.delete(e.pointerId);
      if (tap && p.inside) {
        const index = this.pick(panel, p);
        if (index !== null) this.onPick(index);
      }
      begin(true);
    };
    c.addEventListener('pointerup', end);
    c.addEventListener('pointercancel', end);
  }

  showReadout(panel, p) {
    if (!p.inside) {
      this.readout.textContent = NBSP;
      return;
    }
    const xr = panel.xr, yr = panel.yr;
    let text =
      `${this.axis.param} = ${fmt(p.x, (xr[1] - xr[0]) / 100)}   ` +
      `${panel.label} = ${fmt(p.y, (yr[1] - yr[0]) / 100)}`;
    // The point under the pointer (within 8 px): what the inspector would open.
    const i = this.nearest(panel, p, 64);
    if (i >= 0) {
      const d = this.data;
      const num = (v, k) => (isFinite(v) ? v.toPrecision(k) : '–');
      text +=
        `   · point ${d.index[i]}: ${this.axis.param} ${d.param[i]}, ${keyLabel(d.keys[d.key[i]])}, ` +
        `LLE ${num(d.lle[i], 4)}, max R ${num(d.maxR[i], 4)} (click to inspect)`;
      this.readout.dataset.point = d.index[i];
    } else delete this.readout.dataset.point;
    this.readout.textContent = text;
  }
}
