// Views of the analysis routes (the same JSON a curl user gets): a two-axis sweep over
// initial conditions as a basin map coloured by attractor (/attractors), and a basins job's
// shares per value as a stacked chart (/basins). Each refreshes when the job page has new
// results, one request at a time.

import { api } from './api.js';
import { h, NBSP } from './dom.js';
import { BACKGROUND, drawAxes, fitCanvas, fmt, marginFor, plotArea } from './plot.js';
import { ATTRACTOR_COLOURS, ATTRACTOR_PATTERNS } from './palette.js'; // refs: not a file (the server generates it)
import { MAP_MARGIN, cellRange } from './map.js';

/**
 * Attractor `id`'s look, from the server's palette (rotorsweep_plot::palette, as the figures):
 * colour `id % 8` and, past the eighth, a pattern of white stripes over it, so that 40 ids
 * look different before one repeats (the old ten hues repeated at id 10).
 */
export function attractorStyle(id) {
  const n = ATTRACTOR_COLOURS.length;
  return { colour: ATTRACTOR_COLOURS[id % n], pattern: ATTRACTOR_PATTERNS[Math.floor(id / n) % ATTRACTOR_PATTERNS.length] };
}
export const attractorColour = (id) => attractorStyle(id).colour;

// Which pixels of an 8 x 8 tile a pattern paints white (the stripes), and the same as CSS.
const STRIPE = {
  diagonal: (x, y) => (x + y) % 8 < 2,
  antidiagonal: (x, y) => (x - y + 8) % 8 < 2,
  horizontal: (x, y) => y % 8 < 2,
  vertical: (x) => x % 8 < 2,
};
const STRIPE_CSS = { diagonal: '-45deg', antidiagonal: '45deg', horizontal: '0deg', vertical: '90deg' };
const patterns = new Map();

/** The canvas fill of attractor `id`: its colour, or its colour under its stripes. */
function attractorFill(ctx, id) {
  const { colour, pattern } = attractorStyle(id);
  if (!STRIPE[pattern]) return colour;
  const key = `${colour} ${pattern}`;
  if (!patterns.has(key)) {
    const tile = document.createElement('canvas');
    tile.width = tile.height = 8;
    const t = tile.getContext('2d');
    t.fillStyle = colour;
    t.fillRect(0, 0, 8, 8);
    t.fillStyle = '#ffffff';
    for (let y = 0; y < 8; y++) for (let x = 0; x < 8; x++) if (STRIPE[pattern](x, y)) t.fillRect(x, y, 1, 1);
    patterns.set(key, tile);
  }
  return ctx.createPattern(patterns.get(key), 'repeat');
}

/** A legend swatch of attractor `id` (its pattern as a CSS gradient: set from script, which
 * the style policy allows). */
function attractorSwatch(id) {
  const { colour, pattern } = attractorStyle(id);
  const sw = document.createElement('i');
  sw.style.background = colour;
  if (STRIPE_CSS[pattern]) {
    sw.style.backgroundImage = `repeating-linear-gradient(${STRIPE_CSS[pattern]}, #ffffff 0 1.5px, ${colour} 1.5px 4px)`;
  }
  sw.dataset.colour = colour;
  sw.dataset.pattern = pattern;
  return sw;
}

const INITIAL = ['x0', 'xdot0', 'y0', 'ydot0'];
// The rows a long analysis table shows before its "show all" button is pressed.
const FIRST_ROWS = 10;

/** Whether a spec's two axes are both initial conditions (a basin map). */
export function isBasinMap(spec) {
  return spec.sweep.length === 2 && spec.sweep.every((a) => INITIAL.includes(a.param));
}

/** The legend of attractors: [id, text] each. */
function legend(el, entries) {
  el.replaceChildren(
    ...entries.map(([id, text]) => {
      const s = document.createElement('span');
      s.className = 'entry';
      s.dataset.attractor = id;
      s.append(attractorSwatch(id), text);
      return s;
    }),
  );
}

/**
 * A table of `head` and `rows` (each built by `row(r)`, a tr). A long one (fig. 1 has 188
 * boundaries: a page 6,000 px tall) shows its first FIRST_ROWS rows and a button that shows
 * the rest (and hides them again); `what` names the rows in it. Its other rows are built when
 * first shown: a 250,000-point job has tens of thousands of boundaries, and as many hidden
 * rows would still weigh on the page.
 */
function longTable(id, head, rows, row, what) {
  const long = rows.length > FIRST_ROWS + 2;
  const body = h('tbody', {}, (long ? rows.slice(0, FIRST_ROWS) : rows).map(row));
  const table = h('table', { class: 'analysis', id }, h('thead', {}, h('tr', {}, head)), body);
  if (!long) return table;
  let rest = null;
  const toggle = h('button', { type: 'button', class: 'more', id: `${id}-toggle`, 'aria-controls': id });
  const show = (all) => {
    if (all && !rest) {
      rest = rows.slice(FIRST_ROWS).map(row);
      body.append(...rest);
    }
    for (const r of rest || []) r.hidden = !all;
    toggle.setAttribute('aria-expanded', String(all));
    toggle.textContent = all ? `Show the first ${FIRST_ROWS} only` : `Show all ${rows.length} ${what}`;
    table.dataset.collapsed = all ? '0' : '1';
  };
  toggle.addEventListener('click', () => show(toggle.getAttribute('aria-expanded') !== 'true'));
  show(false);
  return h('div', { class: 'collapsible' }, table, h('p', { class: 'table-more' }, toggle));
}

/** Fetches `path` into `show`, never two at a time, once more if asked while in flight. */
class Refresher {
  constructor(path, show) {
    this.path = path;
    this.show = show;
    this.busy = false;
    this.again = false;
  }

  async refresh() {
    if (this.busy) {
      this.again = true;
      return;
    }
    this.busy = true;
    try {
      do {
        this.again = false;
        this.show(await api(this.path));
      } while (this.again);
    } catch (e) {
      this.show(null, e);
    } finally {
      this.busy = false;
    }
  }
}

/**
 * What the basin map and the basin chart share: a section with a heading, a legend, a canvas,
 * a readout of what is under the pointer and an error line (ids `${prefix}-legend`,
 * `${prefix}-${canvasId}`, `${prefix}-readout`, `${prefix}-error`, and the element `extra`,
 * if any), fed by one route through a Refresher. A subclass turns the route's JSON into its
 * legend entries (`entries`), its plot area (`area`), its picture (`paint`) and what the
 * pointer is over (`describeAt`).
 */
class AnalysisView {
  constructor(root, { prefix, title, canvasId, extra = null, path, what }) {
    this.legend = h('div', { class: 'legend', id: `${prefix}-legend` });
    this.canvas = h('canvas', { class: 'map', id: `${prefix}-${canvasId}`, role: 'img', 'aria-label': `${title}: loading` });
    this.readout = h('div', { class: 'readout', id: `${prefix}-readout` }, NBSP);
    this.title = title;
    this.error = h('p', { class: 'error', id: `${prefix}-error` });
    // The legend under the canvas (it grows as attractors appear during a run).
    const section = h('section', {}, h('h2', {}, title), this.canvas, this.readout, this.legend, extra, this.error);
    root.append(section);
    this.section = section;
    this.what = what;
    this.data = null;
    this.source = new Refresher(path, (d, e) => this.show(d, e));
    this.canvas.addEventListener('mousemove', (e) => this.hover(e));
    this.canvas.addEventListener('mouseleave', () => this.hover(null));
    // The keyboard's pointer: arrows move it (a subclass's `step` says where), the readout
    // says what it is on, as for the mouse's.
    this.canvas.tabIndex = 0;
    this.canvas.addEventListener('keydown', (e) => {
      if (!this.data || !this.plotArea || e.ctrlKey || e.metaKey || e.altKey) return;
      const f = this.step(e.key);
      if (!f) return;
      e.preventDefault();
      this.showAt(f[0], f[1]);
    });
    this.onResize = () => this.draw();
    window.addEventListener('resize', this.onResize);
  }

  destroy() {
    window.removeEventListener('resize', this.onResize);
  }

  refresh() {
    return this.source.refresh();
  }

  show(d, e) {
    if (!d) {
      this.error.textContent = `${this.what}: ${e.message}`;
      return;
    }
    this.error.textContent = '';
    this.data = d;
    const entries = this.entries(d);
    legend(this.legend, entries);
    // The text alternative: the title and what the legend lists.
    this.canvas.setAttribute('aria-label', `${this.title}: ${entries.map((e) => e[1]).join(', ') || 'nothing yet'}. ` +
      this.keys);
    this.draw();
  }

  /** Draws the last data: the background, the subclass's `paint` in its `area`. */
  draw() {
    const d = this.data;
    if (!d) return;
    const { ctx, dpr, width, height } = fitCanvas(this.canvas);
    const area = this.area(ctx, width, height);
    ctx.fillStyle = BACKGROUND;
    ctx.fillRect(0, 0, width, height);
    this.paint(ctx, area, d, dpr);
    this.plotArea = area;
    this.canvas.dataset.plot = [area.left, area.top, area.width, area.height].join(',');
  }

  /** The pointer over the canvas (null: it left): the readout says what is under it. */
  hover(e) {
    const a = this.plotArea;
    if (e && a && this.data) {
      const r = this.canvas.getBoundingClientRect();
      const cx = e.clientX - r.left - a.left, cy = e.clientY - r.top - a.top;
      if (cx >= 0 && cy >= 0 && cx < a.width && cy < a.height) return this.showAt(cx / a.width, cy / a.height);
    }
    this.showAt(null);
  }

  /** The readout of the place at fractions (fx, fy) of the plot area (null: nowhere). */
  showAt(fx, fy) {
    const text = fx === null ? null : this.describeAt(fx, fy);
    if (!text) {
      this.readout.textContent = NBSP;
      delete this.readout.dataset.attractor;
      return;
    }
    this.readout.textContent = text.text;
    if (text.attractor === null) delete this.readout.dataset.attractor;
    else this.readout.dataset.attractor = text.attractor;
  }
}

/**
 * The basin map: one cell per start (first axis along x, second upwards), coloured by
 * attractor id. Its plot area is the regime map's above it (`regimeArea()`, or the same
 * computation before that is drawn), so the two line up cell for cell, with the same ticks;
 * cell edges are rounded to device pixels, so neighbouring cells meet without a seam.
 */
export class AttractorMap extends AnalysisView {
  constructor(root, id, axes, regimeArea = () => null, onPick = null) {
    super(root, {
      prefix: 'a',
      title: 'Basin map: attractor of each start',
      canvasId: 'map',
      path: `/api/v1/jobs/${id}/attractors`,
      what: 'attractors',
    });
    this.axes = axes;
    this.regimeArea = regimeArea;
    this.onPick = onPick;
    // A click on a finished start opens its inspector, as on the regime map.
    this.canvas.addEventListener('click', (e) => {
      const a = this.plotArea;
      if (!onPick || !a || !this.data) return;
      const r = this.canvas.getBoundingClientRect();
      const fx = (e.clientX - r.left - a.left) / a.width, fy = (e.clientY - r.top - a.top) / a.height;
      if (!(fx >= 0 && fx < 1 && fy >= 0 && fy < 1)) return;
      const { index, id } = this.cellAt(fx, fy);
      if (id !== null && id !== undefined) onPick(index);
    });
  }

  /** The start under the fractions (fx, fy) of the plot area: its index and attractor id. */
  cellAt(fx, fy) {
    const [a1, a2] = this.axes;
    const n1 = a1.values.length, n2 = a2.values.length;
    const i = Math.min(n1 - 1, Math.floor(fx * n1)), j = n2 - 1 - Math.min(n2 - 1, Math.floor(fy * n2));
    return { i, j, index: i * n2 + j, id: this.data.points[i * n2 + j] };
  }

  get keys() {
    return 'Keys: arrows move between the starts, Enter inspects the start.';
  }

  /** Arrows move the keyboard's cell (from the lower left), Enter inspects it. */
  step(key) {
    const n1 = this.axes[0].values.length, n2 = this.axes[1].values.length;
    const c = this.cursor || { i: 0, j: 0 };
    if (key === 'Enter') {
      const id = this.data.points[c.i * n2 + c.j];
      if (this.cursor && this.onPick && id !== null && id !== undefined) this.onPick(c.i * n2 + c.j);
      return null;
    }
    const move = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] }[key];
    if (!move) return null;
    if (this.cursor) {
      c.i = Math.max(0, Math.min(n1 - 1, c.i + move[0]));
      c.j = Math.max(0, Math.min(n2 - 1, c.j + move[1]));
    }
    this.cursor = c;
    return [(c.i + 0.5) / n1, (n2 - 1 - c.j + 0.5) / n2];
  }

  entries(d) {
    this.regimes = new Map(d.attractors.map((a) => [a.id, a.regime]));
    return d.attractors.map((a) => [a.id, `attractor ${a.id}: ${a.regime} (${a.count})`]);
  }

  area(ctx, width, height) {
    const r = this.regimeArea();
    if (r && r.width + r.left < width + 1) return { ...r };
    return plotArea(width, height, marginFor(ctx, height, cellRange(this.axes[1].values), MAP_MARGIN));
  }

  paint(ctx, area, d, dpr) {
    const [a1, a2] = this.axes;
    const n1 = a1.values.length, n2 = a2.values.length;
    // Cell edges on device pixels: cell i spans [edge(i), edge(i + 1)), its neighbour starts
    // where it ends.
    const ex = (i) => Math.round((area.left + (i * area.width) / n1) * dpr) / dpr;
    const ey = (j) => Math.round((area.top + (j * area.height) / n2) * dpr) / dpr;
    ctx.fillStyle = '#eeeeee';
    ctx.fillRect(area.left, area.top, area.width, area.height);
    let drawn = 0;
    for (let i = 0; i < n1; i++) {
      for (let j = 0; j < n2; j++) {
        const id = d.points[i * n2 + j];
        if (id === null || id === undefined) continue;
        ctx.fillStyle = attractorFill(ctx, id);
        // The second axis upwards, as the regime map draws it.
        const top = ey(n2 - 1 - j), bottom = ey(n2 - j);
        ctx.fillRect(ex(i), top, ex(i + 1) - ex(i), bottom - top);
        drawn++;
      }
    }
    drawAxes(ctx, area, cellRange(a1.values), cellRange(a2.values), a1.param, a2.param);
    this.canvas.dataset.cells = drawn;
    this.canvas.dataset.attractors = d.attractors.length;
  }

  describeAt(fx, fy) {
    const [a1, a2] = this.axes;
    const n1 = a1.values.length, n2 = a2.values.length;
    const { i, j, id } = this.cellAt(fx, fy);
    const where = `${a1.param} = ${fmt(a1.values[i], (a1.values[n1 - 1] - a1.values[0]) / 100)}   ` +
      `${a2.param} = ${fmt(a2.values[j], (a2.values[n2 - 1] - a2.values[0]) / 100)}   start ${i * n2 + j}: `;
    if (id === null || id === undefined) return { text: where + 'not finished', attractor: null };
    return { text: where + `attractor ${id} (${this.regimes.get(id) ?? '?'}), click to inspect`, attractor: id };
  }
}

/**
 * A basins job's shares: one stacked bar per value at that value (share 0 to 1 upwards, a
 * colour and pattern per attractor id), with ticks on both axes; the pointer names the
 * attractor and its share at the value under it. The births, vanishings and merges are a
 * table of one row per value with events.
 */
export class BasinChart extends AnalysisView {
  constructor(root, id, param) {
    super(root, {
      prefix: 'b',
      title: 'Basin fractions',
      canvasId: 'chart',
      extra: h('div', { id: 'b-events' }),
      path: `/api/v1/jobs/${id}/basins`,
      what: 'basins',
    });
    this.param = param;
    this.events = this.section.querySelector('#b-events');
  }

  get keys() {
    return 'Keys: left and right move between the values, up and down between their attractors.';
  }

  /** Arrows move the keyboard's place: a value (left, right), an attractor in its bar (up,
   * down); the middle of that segment. */
  step(key) {
    const n = this.data.values.length;
    const c = this.cursor || { v: 0, a: 0 };
    const move = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, 1], ArrowDown: [0, -1] }[key];
    if (!move || !n) return null;
    if (this.cursor) {
      c.v = Math.max(0, Math.min(n - 1, c.v + move[0]));
      c.a = move[0] ? 0 : c.a + move[1];
    }
    const v = this.data.values[c.v];
    c.a = Math.max(0, Math.min(v.attractors.length - 1, c.a));
    this.cursor = c;
    let below = 0;
    for (let k = 0; k < c.a; k++) below += v.attractors[k].share;
    const share = v.attractors.length ? v.attractors[c.a].share : 0;
    return [(v.value - this.xr[0]) / (this.xr[1] - this.xr[0]), 1 - below - share / 2];
  }

  entries(d) {
    this.eventTable(d);
    const seen = new Map();
    for (const v of d.values) for (const a of v.attractors) if (!seen.has(a.id)) seen.set(a.id, a.regime);
    this.regimes = seen;
    return [...seen].sort((x, y) => x[0] - y[0]).map(([k, regime]) => [k, `attractor ${k}: ${regime}`]);
  }

  /** The events, one row per value that has any: who was born, vanished, merged into whom. */
  eventTable(d) {
    const byValue = new Map();
    for (const ev of d.events) {
      if (!byValue.has(ev.value)) byValue.set(ev.value, { born: [], vanished: [], merged: [] });
      const row = byValue.get(ev.value);
      const list = row[ev.kind] || row.merged;
      list.push(ev.into === null || ev.into === undefined ? String(ev.attractor) : `${ev.attractor} into ${ev.into}`);
    }
    const rows = [...byValue].sort((a, b) => a[0] - b[0]);
    if (!rows.length) {
      this.events.replaceChildren(h('p', { class: 'muted', id: 'b-events-empty' }, 'No event: the same attractors at every value.'));
      return;
    }
    const cell = (list) => h('td', {}, list.length ? list.join(', ') : '–');
    const head = [`${this.param}`, 'born', 'vanished', 'merged'].map((t) => h('th', { scope: 'col' }, t));
    this.events.replaceChildren(
      h('h3', {}, `Events (${d.events.length} at ${rows.length} values)`),
      longTable('b-events-table', head, rows,
        ([v, r]) => h('tr', { dataset: { value: String(v) } }, h('td', {}, value(v)), cell(r.born), cell(r.vanished), cell(r.merged)),
        'values'),
    );
  }

  /** The x range: every value's bar with half the closest spacing of two values each side. */
  xRange(d) {
    const vs = d.values.map((v) => v.value).sort((a, b) => a - b);
    let gap = Infinity;
    for (let i = 1; i < vs.length; i++) if (vs[i] > vs[i - 1]) gap = Math.min(gap, vs[i] - vs[i - 1]);
    if (!isFinite(gap)) gap = Math.abs(vs[0] || 0) * 0.1 || 1;
    this.gap = gap;
    return vs.length ? [vs[0] - gap / 2, vs[vs.length - 1] + gap / 2] : [0, 1];
  }

  area(ctx, width, height) {
    return plotArea(width, height, marginFor(ctx, height, [0, 1]));
  }

  paint(ctx, area, d, dpr) {
    const xr = this.xRange(d);
    this.xr = xr;
    const sx = area.width / (xr[1] - xr[0]);
    const bw = Math.max(1, this.gap * sx * 0.8);
    const snap = (v) => Math.round(v * dpr) / dpr;
    let bars = 0;
    for (const v of d.values) {
      const x = area.left + (v.value - xr[0]) * sx - bw / 2;
      let share = 0;
      for (const a of v.attractors) {
        const y0 = snap(area.top + area.height * (1 - share));
        share += a.share;
        const y1 = snap(area.top + area.height * (1 - share));
        ctx.fillStyle = attractorFill(ctx, a.id);
        ctx.fillRect(snap(x), y1, snap(x + bw) - snap(x), y0 - y1);
      }
      if (v.attractors.length) bars++;
    }
    drawAxes(ctx, area, xr, [0, 1], this.param, 'share');
    this.canvas.dataset.bars = bars;
  }

  describeAt(fx, fy) {
    const d = this.data;
    const xr = this.xr;
    const x = xr[0] + fx * (xr[1] - xr[0]);
    let v = null;
    for (const c of d.values) if (!v || Math.abs(c.value - x) < Math.abs(v.value - x)) v = c;
    if (!v || Math.abs(v.value - x) > this.gap / 2) return null;
    const share = 1 - fy;
    let acc = 0, at = null;
    for (const a of v.attractors) {
      if (share >= acc && share < acc + a.share) at = a;
      acc += a.share;
    }
    const all = v.attractors.map((a) => `${a.id} ${(100 * a.share).toFixed(1)}%`).join(', ');
    const head = `${this.param} = ${value(v.value)}: `;
    if (!at) return { text: head + (all ? `attractors ${all}` : 'no attractor yet') + (v.pending ? `, ${v.pending} pending` : ''), attractor: null };
    return {
      text: head + `attractor ${at.id} (${at.regime}): share ${at.share.toFixed(3)} (${at.count} of ${d.samples})` +
        `   · all: ${all}`,
      attractor: at.id,
    };
  }
}

/** A parameter value as a table shows it: six significant digits, no trailing zeros. */
const value = (v) => (Number.isFinite(v) ? String(Number(v.toPrecision(6))) : String(v));

/**
 * A one-axis job's analysis as tables under its diagram: the regime boundaries
 * (/boundaries: between which two parameter values the regime changes) and, for a
 * continuation "both" job, the hysteresis intervals (/branches: runs of values where the up
 * and down branches differ). Each row's button zooms the diagram there (`zoom(lo, hi)`).
 */
export class AnalysisTables {
  constructor(root, id, param, { branches, zoom }) {
    this.param = param;
    this.zoom = zoom;
    this.section = h('section', { class: 'tables', id: 'c-tables' });
    root.append(this.section);
    this.parts = [];
    if (branches) {
      this.parts.push(this.part('intervals', 'Hysteresis intervals (the up and down branches differ)',
        `/api/v1/jobs/${id}/branches`, (d) => this.intervals(d)));
    }
    this.parts.push(this.part('boundaries', 'Regime boundaries', `/api/v1/jobs/${id}/boundaries`, (d) => this.boundaries(d)));
  }

  part(name, title, path, rows) {
    const body = h('div', { id: `c-${name}` }, h('p', { class: 'muted' }, 'Computed once the job has settled.'));
    this.section.append(h('h2', {}, title), body);
    return new Refresher(path, (d, e) => {
      if (!d) {
        body.replaceChildren(h('p', { class: 'error' }, `${name}: ${e.message}`));
        return;
      }
      body.replaceChildren(rows(d));
    });
  }

  refresh() {
    return Promise.all(this.parts.map((p) => p.refresh()));
  }

  /** A table of `head` and `rows` ([cells, lo, hi] each), a zoom button per row (longTable). */
  table(id, head, rows, empty, what) {
    if (!rows.length) return h('p', { class: 'muted', id: `${id}-empty` }, empty);
    const row = ([cells, lo, hi]) =>
      h(
        'tr',
        { dataset: { lo: String(lo), hi: String(hi) } },
        cells.map((c) => h('td', {}, c)),
        h('td', {}, h('button', { type: 'button', class: 'link', on: { click: () => this.zoom(lo, hi) } }, 'zoom')),
      );
    const cols = [...head.map((t) => h('th', { scope: 'col' }, t)), h('th', {}, h('span', { class: 'sr-only' }, 'zoom'))];
    return longTable(id, cols, rows, row, what);
  }

  intervals(d) {
    const rows = d.intervals.map((iv) => {
      const first = iv.pairs[0];
      return [
        [value(iv.first), value(iv.last), String(iv.pairs.length), String(iv.same_regime),
          first ? `${first.up} / ${first.down}` : '–'],
        iv.first,
        iv.last,
      ];
    });
    return this.table('c-intervals-table', [`from ${this.param}`, `to ${this.param}`, 'values', 'same regime', 'first (up / down)'],
      rows, 'No interval: the two branches agree at every value.', 'intervals');
  }

  boundaries(d) {
    const rows = d.boundaries.map((b) => [
      [b.from, b.to, `${value(b.lo)} … ${value(b.hi)}`, b.branch || '–'],
      b.lo,
      b.hi,
    ]);
    return this.table('c-boundaries-table', ['from', 'to', `between (${this.param})`, 'branch'], rows,
      'No boundary: one regime over the whole sweep.', 'boundaries');
  }
}
