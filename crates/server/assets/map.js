// The two-axis maps: one cell per point, coloured by regime, and (when the job computed
// Lyapunov exponents) a heat map of the LLE with its colour scale. Cells are pixels of a small
// offscreen canvas (one pixel per point) scaled up without smoothing, so a 500 x 500 map is
// one drawImage.

import { BACKGROUND, drawAxes, fitCanvas, fmt, marginFor, plotArea } from './plot.js';
import { h, NBSP } from './dom.js';
import { regimeColour, regimeKey, regimeLabel, regimeOrder, rgbaWord } from './regimes.js';

// The right side holds the LLE map's colour bar; the basin map under them (analysis.js) takes
// the same margins, so that its cells line up with these.
export const MAP_MARGIN = { left: 62, right: 90, top: 12, bottom: 40 };

/** An axis's range over its cells: half a step beyond the first and last values. */
export function cellRange(v) {
  const n = v.length;
  const d = n > 1 ? (v[n - 1] - v[0]) / (n - 1) : Math.abs(v[0]) * 0.1 || 1;
  return [v[0] - d / 2, v[n - 1] + d / 2];
}

/**
 * The heat map's colour of an exponent v on a scale of +-scale: diverging (blue below zero,
 * red above) on a signed square root, so that a weakly chaotic cell (+0.05 of a scale of 1)
 * is a clear pink (a fifth of the way to full red), not near white as on a linear scale.
 */
export function lleColour(v, scale) {
  const u = Math.max(-1, Math.min(1, v / (scale || 1)));
  return diverging(Math.sign(u) * Math.sqrt(Math.abs(u)));
}

function diverging(t) {
  const u = Math.max(-1, Math.min(1, t));
  const a = Math.abs(u);
  const [r, g, b] = u < 0 ? [33, 102, 172] : [178, 24, 43];
  const mix = (c) => Math.round(255 + (c - 255) * a);
  return [mix(r), mix(g), mix(b)];
}

export class RegimeMaps {
  /**
   * axes: [{param, values}, {param, values}] (first axis outermost: index = i1 * n2 + i2);
   * lle: whether the job computes exponents; onPick(index) on a click on a cell.
   */
  constructor(root, axes, lle, onPick) {
    this.axes = axes;
    this.n1 = axes[0].values.length;
    this.n2 = axes[1].values.length;
    this.onPick = onPick;
    this.withLle = lle;
    this.regime = new Uint8Array(this.n1 * this.n2).fill(255);
    this.lle = new Float32Array(this.n1 * this.n2).fill(NaN);
    this.keys = [];
    this.keyId = new Map();
    this.counts = [];
    this.lleMax = 0;
    this.legend = h('div', { class: 'legend', id: 'm-legend' });
    this.readout = h('div', { class: 'readout', id: 'm-readout' }, NBSP);
    const img = (what) => ({ role: 'img', 'aria-label': `${what}: loading` });
    this.canvases = [h('canvas', { class: 'map', id: 'm-regime', dataset: { var: 'regime' }, ...img('regime map') })];
    if (lle) this.canvases.push(h('canvas', { class: 'map', id: 'm-lle', dataset: { var: 'lle' }, ...img('LLE heat map') }));
    // The legend under the maps and their readout: it grows as regimes arrive during a run,
    // and above them it pushed the maps down.
    root.replaceChildren(
      h('h2', {}, 'Regime map'),
      this.canvases[0],
      ...(lle ? [h('h2', {}, 'Largest Lyapunov exponent'), this.canvases[1]] : []),
      this.readout,
      this.legend,
    );
    for (const c of this.canvases) this.attach(c);
    this.onResize = () => this.schedule();
    window.addEventListener('resize', this.onResize);
  }

  destroy() {
    window.removeEventListener('resize', this.onResize);
    cancelAnimationFrame(this.frame);
  }

  add(points) {
    for (const p of points) {
      let id = this.keyId.get(regimeKey(p.regime, p.period));
      if (id === undefined) {
        id = this.keys.length;
        this.keys.push(regimeKey(p.regime, p.period));
        this.counts.push(0);
        this.keyId.set(this.keys[id], id);
      }
      this.counts[id]++;
      this.regime[p.index] = id;
      this.lle[p.index] = p.lle;
      if (isFinite(p.lle)) this.lleMax = Math.max(this.lleMax, Math.abs(p.lle));
    }
    if (points.length) this.schedule();
  }

  schedule() {
    cancelAnimationFrame(this.frame);
    this.frame = requestAnimationFrame(() => this.render());
  }

  range(k) {
    return cellRange(this.axes[k].values);
  }

  /** The cells as an offscreen canvas, one pixel each, second axis upwards. */
  cells(colourOf) {
    const off = document.createElement('canvas');
    off.width = this.n1;
    off.height = this.n2;
    const octx = off.getContext('2d');
    const img = octx.createImageData(this.n1, this.n2);
    const w = new Uint32Array(img.data.buffer);
    w.fill(rgbaWord('#eeeeee'));
    for (let i1 = 0; i1 < this.n1; i1++) {
      for (let i2 = 0; i2 < this.n2; i2++) {
        const c = colourOf(i1 * this.n2 + i2);
        if (c !== null) w[(this.n2 - 1 - i2) * this.n1 + i1] = c;
      }
    }
    octx.putImageData(img, 0, 0);
    return off;
  }

  render() {
    const lut = this.keys.map((k) => rgbaWord(regimeColour(k)));
    const scale = this.lleMax || 1;
    const divergedWord = rgbaWord(regimeColour('diverged'));
    const layers = [
      (i) => (this.regime[i] === 255 ? null : lut[this.regime[i]]),
      (i) => {
        // A diverged point has no exponent: its cell is the diverged colour, not the grey
        // of an unfinished one.
        if (this.regime[i] !== 255 && this.keys[this.regime[i]] === 'diverged') return divergedWord;
        const v = this.lle[i];
        if (!isFinite(v)) return null;
        const [r, g, b] = lleColour(v, scale);
        return ((255 << 24) | (b << 16) | (g << 8) | r) >>> 0;
      },
    ];
    this.canvases.forEach((canvas, k) => {
      const { ctx, width, height } = fitCanvas(canvas);
      ctx.fillStyle = BACKGROUND;
      ctx.fillRect(0, 0, width, height);
      const area = plotArea(width, height, marginFor(ctx, height, this.range(1), MAP_MARGIN));
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(this.cells(layers[k]), area.left, area.top, area.width, area.height);
      drawAxes(ctx, area, this.range(0), this.range(1), this.axes[0].param, this.axes[1].param);
      if (k === 1) this.colourBar(ctx, area, scale, canvas);
      canvas.dataset.plot = [area.left, area.top, area.width, area.height].join(',');
      canvas.area = area;
    });
    const entries = this.keys
      .map((key, i) => [key, this.counts[i]])
      .sort((a, b) => regimeOrder(a[0]) - regimeOrder(b[0]));
    // The text alternatives: the axes and the regimes' counts; the LLE's range.
    const [p1, p2] = [this.axes[0].param, this.axes[1].param];
    const counts = entries.map(([key, n]) => `${regimeLabel(key)} ${n}`).join(', ');
    this.canvases[0].setAttribute('aria-label', `regime map over ${p1} and ${p2}: ${counts || 'no point yet'}`);
    if (this.canvases[1]) {
      this.canvases[1].setAttribute('aria-label', `largest Lyapunov exponent (1/T) over ${p1} and ${p2}, up to ${this.lleMax.toPrecision(3)} in magnitude, diverged cells in the diverged colour`);
    }
    this.legend.replaceChildren(
      ...entries.map(([key, n]) => {
        const s = document.createElement('span');
        s.className = 'entry';
        const sw = document.createElement('i');
        sw.style.background = regimeColour(key);
        s.dataset.key = key;
        s.dataset.colour = regimeColour(key);
        s.append(sw, `${regimeLabel(key)} (${n})`);
        return s;
      }),
    );
  }

  colourBar(ctx, area, scale, canvas) {
    const x = area.left + area.width + 16, w = 14;
    for (let j = 0; j < area.height; j++) {
      const t = 1 - (2 * j) / area.height;
      const [r, g, b] = diverging(t);
      ctx.fillStyle = `rgb(${r},${g},${b})`;
      ctx.fillRect(x, area.top + j, w, 1);
    }
    ctx.strokeStyle = '#333';
    ctx.strokeRect(x - 0.5, area.top - 0.5, w + 1, area.height + 1);
    ctx.fillStyle = '#333';
    ctx.font = '11px system-ui, sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    // Ticks where the signed square root puts them: +-scale, +-scale/4, 0.
    for (const [t, v] of [[0, scale], [0.25, scale / 4], [0.5, 0], [0.75, -scale / 4], [1, -scale]]) {
      ctx.fillText(fmt(v, scale), x + w + 4, area.top + t * area.height);
    }
    // The exponent is per unit of the dimensionless time T (a forcing period is 2 pi).
    ctx.fillText('LLE (1/T)', x - 8, area.top + area.height + 14);
    canvas.dataset.unit = '1/T';
  }

  cellAt(canvas, e) {
    const a = canvas.area;
    if (!a) return null;
    const r = canvas.getBoundingClientRect();
    const cx = e.clientX - r.left - a.left, cy = e.clientY - r.top - a.top;
    if (cx < 0 || cy < 0 || cx >= a.width || cy >= a.height) return null;
    const i1 = Math.floor((cx / a.width) * this.n1);
    const i2 = this.n2 - 1 - Math.floor((cy / a.height) * this.n2);
    return { i1, i2, index: i1 * this.n2 + i2 };
  }

  attach(canvas) {
    canvas.addEventListener('mousemove', (e) => {
      const c = this.cellAt(canvas, e);
      if (!c) {
        this.readout.textContent = NBSP;
        return;
      }
      const id = this.regime[c.index];
      const lle = this.lle[c.index];
      this.readout.textContent =
        `${this.axes[0].param} = ${this.axes[0].values[c.i1]}   ${this.axes[1].param} = ` +
        `${this.axes[1].values[c.i2]}   point ${c.index}: ` +
        (id === 255 ? 'not finished' : regimeLabel(this.keys[id])) +
        (isFinite(lle) ? `   LLE = ${lle.toFixed(4)}` : '');
    });
    canvas.addEventListener('click', (e) => {
      const c = this.cellAt(canvas, e);
      if (c && this.regime[c.index] !== 255) this.onPick(c.index);
    });
  }
}
