// Views of the analysis routes (the same JSON a curl user gets): a two-axis sweep over
// initial conditions as a basin map coloured by attractor (/attractors), and a basins job's
// shares per value as a stacked chart (/basins). Each refreshes when the job page has new
// results, one request at a time.

import { api } from './api.js';
import { h } from './dom.js';
import { BACKGROUND, fitCanvas, fmt, plotArea } from './plot.js';

/** Attractor k's colour: distinct hues for the first ten, then a repeat (ids are small). */
const ATTRACTOR_COLOURS = [
  '#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f',
  '#bcbd22', '#17becf',
];
export const attractorColour = (id) => ATTRACTOR_COLOURS[id % ATTRACTOR_COLOURS.length];

const INITIAL = ['x0', 'xdot0', 'y0', 'ydot0'];
// The rows a long analysis table shows before its "show all" button is pressed.
const FIRST_ROWS = 10;

/** Whether a spec's two axes are both initial conditions (a basin map). */
export function isBasinMap(spec) {
  return spec.sweep.length === 2 && spec.sweep.every((a) => INITIAL.includes(a.param));
}

function legend(el, entries) {
  el.replaceChildren(
    ...entries.map(([colour, text]) => {
      const s = document.createElement('span');
      s.className = 'entry';
      const sw = document.createElement('i');
      sw.style.background = colour;
      s.append(sw, text);
      return s;
    }),
  );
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
 * What the basin map and the basin chart share: a section with a heading, a legend, a canvas
 * and an error line (ids `${prefix}-legend`, `${prefix}-${canvasId}`, `${prefix}-error`, and
 * the element `extra`, if any), fed by one route through a Refresher. A subclass turns the
 * route's JSON into its legend entries (`entries`) and its picture (`paint`).
 */
class AnalysisView {
  constructor(root, { prefix, title, canvasId, extra = null, path, what }) {
    this.legend = h('div', { class: 'legend', id: `${prefix}-legend` });
    this.canvas = h('canvas', { class: 'map', id: `${prefix}-${canvasId}`, role: 'img', 'aria-label': `${title}: loading` });
    this.title = title;
    this.error = h('p', { class: 'error', id: `${prefix}-error` });
    const section = h('section', {}, h('h2', {}, title), this.legend, this.canvas, extra, this.error);
    root.append(section);
    this.section = section;
    this.what = what;
    this.data = null;
    this.source = new Refresher(path, (d, e) => this.show(d, e));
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
    this.canvas.setAttribute('aria-label', `${this.title}: ${entries.map((e) => e[1]).join(', ') || 'nothing yet'}`);
    this.draw();
  }

  /** Draws the last data: the background, the subclass's `paint`, the plot area's bounds. */
  draw() {
    const d = this.data;
    if (!d) return;
    const { ctx, width, height } = fitCanvas(this.canvas);
    const area = plotArea(width, height);
    ctx.fillStyle = BACKGROUND;
    ctx.fillRect(0, 0, width, height);
    this.paint(ctx, area, d);
    this.canvas.dataset.plot = [area.left, area.top, area.width, area.height].join(',');
  }
}

/** The basin map: one cell per start (first axis along x), coloured by attractor id. */
export class AttractorMap extends AnalysisView {
  constructor(root, id, axes) {
    super(root, {
      prefix: 'a',
      title: 'Basin map: attractor of each start',
      canvasId: 'map',
      path: `/api/v1/jobs/${id}/attractors`,
      what: 'attractors',
    });
    this.axes = axes;
  }

  entries(d) {
    return d.attractors.map((a) => [attractorColour(a.id), `attractor ${a.id}: ${a.regime} (${a.count})`]);
  }

  paint(ctx, area, d) {
    const [a1, a2] = this.axes;
    const n1 = a1.values.length, n2 = a2.values.length;
    const cw = area.width / n1, ch = area.height / n2;
    let drawn = 0;
    for (let i = 0; i < n1; i++) {
      for (let j = 0; j < n2; j++) {
        const id = d.points[i * n2 + j];
        if (id === null || id === undefined) continue;
        ctx.fillStyle = attractorColour(id);
        // The second axis upwards, as the regime map draws it.
        ctx.fillRect(area.left + i * cw, area.top + (n2 - 1 - j) * ch, Math.ceil(cw), Math.ceil(ch));
        drawn++;
      }
    }
    ctx.fillStyle = '#333';
    ctx.font = '12px system-ui, sans-serif';
    ctx.fillText(`${a1.param} ${fmt(a1.values[0])} … ${fmt(a1.values[n1 - 1])}`, area.left, area.top + area.height + 16);
    ctx.save();
    ctx.translate(area.left - 8, area.top + area.height);
    ctx.rotate(-Math.PI / 2);
    ctx.fillText(`${a2.param} ${fmt(a2.values[0])} … ${fmt(a2.values[n2 - 1])}`, 0, 0);
    ctx.restore();
    this.canvas.dataset.cells = drawn;
    this.canvas.dataset.attractors = d.attractors.length;
  }
}

/** A basins job's shares: one stacked bar per value, a colour per attractor id. */
export class BasinChart extends AnalysisView {
  constructor(root, id, param) {
    super(root, {
      prefix: 'b',
      title: 'Basin fractions',
      canvasId: 'chart',
      extra: h('ul', { class: 'muted', id: 'b-events' }),
      path: `/api/v1/jobs/${id}/basins`,
      what: 'basins',
    });
    this.param = param;
    this.events = this.section.querySelector('#b-events');
  }

  entries(d) {
    this.events.replaceChildren(
      ...d.events.map((ev) =>
        Object.assign(document.createElement('li'), {
          textContent:
            `${this.param} = ${fmt(ev.value)}: attractor ${ev.attractor} ${ev.kind}` +
            (ev.into === null ? '' : ` into ${ev.into}`),
        }),
      ),
    );
    const seen = new Map();
    for (const v of d.values) for (const a of v.attractors) if (!seen.has(a.id)) seen.set(a.id, a.regime);
    return [...seen].sort((x, y) => x[0] - y[0]).map(([k, regime]) => [attractorColour(k), `attractor ${k}: ${regime}`]);
  }

  paint(ctx, area, d) {
    const n = d.values.length;
    const bw = area.width / Math.max(n, 1);
    let bars = 0;
    d.values.forEach((v, i) => {
      let y = area.top + area.height;
      for (const a of v.attractors) {
        const h = a.share * area.height;
        ctx.fillStyle = attractorColour(a.id);
        ctx.fillRect(area.left + i * bw, y - h, Math.max(1, bw - 1), h);
        y -= h;
      }
      if (v.attractors.length) bars++;
    });
    ctx.strokeStyle = '#333';
    ctx.strokeRect(area.left, area.top, area.width, area.height);
    ctx.fillStyle = '#333';
    ctx.font = '12px system-ui, sans-serif';
    if (n) {
      ctx.fillText(`${this.param} ${fmt(d.values[0].value)} … ${fmt(d.values[n - 1].value)}`, area.left, area.top + area.height + 16);
    }
    ctx.fillText('share 0 … 1', 4, area.top + 10);
    this.canvas.dataset.bars = bars;
  }
}

/**
 * A one-axis job's analysis as tables under its diagram: the regime boundaries
 * (/boundaries: between which two parameter values the regime changes) and, for a
 * continuation "both" job, the hysteresis intervals (/branches: runs of values where the up
 * and down branches differ). Each row's button zooms the diagram there (`zoom(lo, hi)`).
 */
/** A parameter value as a table shows it: six significant digits, no trailing zeros. */
const value = (v) => (Number.isFinite(v) ? String(Number(v.toPrecision(6))) : String(v));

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

  /**
   * A table of `head` and `rows` ([cells, lo, hi] each), a zoom button per row. A long one
   * (fig. 1 has 188 boundaries: a page 6,000 px tall) shows its first FIRST_ROWS rows
   * and a button that shows the rest (and hides them again); `what` names the rows in it.
   */
  table(id, head, rows, empty, what) {
    if (!rows.length) return h('p', { class: 'muted', id: `${id}-empty` }, empty);
    const row = ([cells, lo, hi]) =>
      h(
        'tr',
        { dataset: { lo: String(lo), hi: String(hi) } },
        cells.map((c) => h('td', {}, c)),
        h('td', {}, h('button', { type: 'button', class: 'link', on: { click: () => this.zoom(lo, hi) } }, 'zoom')),
      );
    const long = rows.length > FIRST_ROWS + 2;
    // A long table's other rows are built when first shown: a 250,000-point job has tens of
    // thousands of boundaries, and as many hidden rows would still weigh on the page.
    const body = h('tbody', {}, (long ? rows.slice(0, FIRST_ROWS) : rows).map(row));
    const table = h(
      'table',
      { class: 'analysis', id },
      h('thead', {}, h('tr', {}, head.map((t) => h('th', { scope: 'col' }, t)), h('th', {}, h('span', { class: 'sr-only' }, 'zoom')))),
      body,
    );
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
