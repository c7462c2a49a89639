// The job page: the spec in short, live progress, the owner's actions, the downloads, and the
// diagram (one axis) or the maps (two axes), fed incrementally from results.bin.

import { api, download, parseResults } from './api.js';
import { facts, h, link, setTitle } from './dom.js';
import { AnalysisTables, AttractorMap, BasinChart, isBasinMap } from './analysis.js';
import { Diagram } from './diagram.js';
import { duration, progressBar, Rates } from './list.js';
import { RegimeMaps } from './map.js';

const POLL_MS = 1000;
// Results per results.bin request: the server's largest page, so that a 250,000-point job
// arrives in 13 requests.
const PAGE = 20000;
// The least time between two refreshes of an analysis view of a running job.
const EXTRA_MS = 5000;

/** The values of a spec axis, as the server computes them (start + i * step). */
export function axisValues(axis) {
  if (axis.values) return axis.values;
  const n = Math.floor((axis.stop - axis.start) / axis.step + 1e-9) + 1;
  return Array.from({ length: n }, (_, i) => axis.start + i * axis.step);
}

/**
 * `v` as a reader wants it, within `tol` of it: as the spec holds it when that is its
 * shortest decimal (0.003), else the fewest significant digits within `tol`, marked "≈" (a
 * step a script computed, 0.010225921521997621, reads ≈0.01022592).
 */
export function specNumber(v, tol) {
  if (!isFinite(v)) return String(v);
  for (let p = 1; p <= 17; p++) {
    const r = Number(v.toPrecision(p));
    if (r === v) return String(v);
    if (Math.abs(r - v) <= tol) return '≈' + String(r);
  }
  return String(v);
}

/** A grid axis's start, stop and step, rounded so that its every value start + i × step is
 * what the spec's exact numbers give to a thousandth of a step (ranges, steps and counts as
 * the reader needs them; the exact numbers are in the element's title). */
export function gridText(a) {
  const n = axisValues(a).length;
  const tol = Math.abs(a.step) * 1e-3;
  return `${specNumber(a.start, tol)} … ${specNumber(a.stop, tol)} step ${specNumber(a.step, tol / Math.max(1, n - 1))} (${n})`;
}

function axisText(a) {
  if (a.values) return `${a.param}: ${a.values.length} values`;
  return `${a.param} = ${gridText(a)}`;
}

/** The spec's exact axis numbers, for the title of the rounded ones. */
function axisExact(a) {
  return a.values ? `${a.param}: ${a.values.join(', ')}` : `${a.param} = ${a.start} … ${a.stop} step ${a.step}`;
}

function objText(o) {
  if (!o) return 'defaults';
  const parts = Object.entries(o)
    .filter(([, v]) => v !== null && v !== undefined && typeof v !== 'object')
    .map(([k, v]) => `${k} ${v}`);
  return parts.length ? parts.join(', ') : 'defaults';
}

/** results.bin from `cursor`, one page of PAGE; `samples`: with the samples in the drawing
 * form (samples=2: 16-bit codes over each point's range, half the bytes of f32 and far
 * fewer once gzipped; the downloads keep the exact values), else without. early.js starts
 * the first poll's (cursor 0, with samples) before the modules load: the same path. */
function resultsPath(id, cursor, samples) {
  return `/api/v1/jobs/${id}/results.bin?after=${cursor}&limit=${PAGE}&samples=${samples ? 2 : 0}`;
}

export function mayChange(me, job) {
  return me.admin || me.name === job.owner;
}

export function showJob(main, ctx, id) {
  delete main.dataset.complete;
  delete main.dataset.drawnMs;
  main.replaceChildren(
    h('p', {}, link('/', '← all jobs')),
    h('h1', { id: 'j-title' }, `Job ${id}`),
    h(
      'div',
      { class: 'job-head' },
      h('dl', { class: 'spec', id: 'j-spec' }),
      h('div', { class: 'job-progress' }, h('div', { id: 'j-progress' }), h('p', { id: 'j-counts', class: 'muted' })),
    ),
    h('div', { class: 'actions', id: 'j-actions' }),
    h('div', { class: 'downloads', id: 'j-downloads' }),
    h('p', { class: 'error', id: 'j-error', role: 'alert' }),
    h('p', { class: 'waiting', id: 'j-waiting', role: 'status', hidden: true }),
    h('section', { id: 'j-plot' }, h('p', { class: 'muted' }, 'Loading the job…')),
  );
  const $ = (s) => main.querySelector(s);
  const rates = new Rates();
  let stopped = false;
  let timer = null;
  let plot = null;
  // An analysis view beside the plot (basin map, basin fractions), refreshed with new results.
  let extra = null;
  // A one-axis job's boundary (and hysteresis) tables, computed once the job has settled.
  let tables = null;
  let extraAt = 0;
  let cursor = 0;
  let fetching = false;
  let job = null;
  let complete = false;

  const pick = (index) => ctx.navigate(`/jobs/${id}/points/${index}`);

  function setup(j) {
    const s = j.spec;
    $('#j-title').textContent = j.name || `Job ${j.id}`;
    setTitle(`${j.name || 'Job ' + j.id} (job ${j.id})`);
    const rows = [
      ['owner', j.owner],
      ['sweep', s.preset ? `preset ${s.preset}; ` + s.sweep.map(axisText).join(' × ') : s.sweep.map(axisText).join(' × ')],
      ['model', objText(s.model)],
      ['numerics', objText(s.numerics)],
      ['Lyapunov', s.outputs && s.outputs.lyapunov ? 'computed' : 'not computed'],
      ['created', new Date(j.created_at).toLocaleString()],
    ];
    $('#j-spec').replaceChildren(...facts(rows));
    $('#j-spec [data-fact="sweep"]').title = s.sweep.map(axisExact).join(' × ');
    const dl = $('#j-downloads');
    const links = [
      ['points.csv', `/api/v1/jobs/${id}/points.csv`, `job-${id}.csv`],
      ['points.json', `/api/v1/jobs/${id}/points.json`, `job-${id}.json`],
      ['samples.csv (one row per sample)', `/api/v1/jobs/${id}/samples.csv`, `job-${id}.samples.csv`],
      ['diagram.png', `/api/v1/jobs/${id}/diagram.png`, `job-${id}.png`],
      ['diagram.svg', `/api/v1/jobs/${id}/diagram.svg`, `job-${id}.svg`],
    ];
    dl.replaceChildren(
      'Download: ',
      ...links.map(([label, path, name]) => {
        const b = document.createElement('button');
        b.type = 'button';
        b.className = 'link';
        b.textContent = label;
        b.dataset.download = label.split(' ')[0];
        b.addEventListener('click', () =>
          download(path, name).catch((e) => ($('#j-error').textContent = `${label}: ${e.message}`)),
        );
        return b;
      }),
    );
    const root = $('#j-plot');
    if (s.sweep.length === 1) {
      // A loop, not Math.min(...values): spreading 250,000 arguments overflows the stack.
      let lo = Infinity, hi = -Infinity;
      for (const v of axisValues(s.sweep[0])) {
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
      // A continuation "both" numbers its grid twice: indices below G are the up branch.
      const both = s.sweep[0].continuation === 'both';
      const branchGrid = both ? axisValues(s.sweep[0]).length : 0;
      const lle = !!(s.outputs && s.outputs.lyapunov);
      // The samples the job will have: its points times the periods each keeps (100 when the
      // spec leaves it to the default, docs/model.md).
      const keep = (s.numerics && s.numerics.keep) || 100;
      const expectedSamples = j.progress.total * keep;
      plot = new Diagram(root, { param: s.sweep[0].param, range: [lo, hi], branchGrid, lle, expectedSamples }, pick);
      if (s.basins) extra = new BasinChart(root, id, s.sweep[0].param);
      else {
        const diagram = plot;
        tables = new AnalysisTables(root, id, s.sweep[0].param, {
          branches: both,
          zoom: (lo, hi) => {
            diagram.zoomTo(lo, hi);
            root.scrollIntoView({ block: 'start' });
          },
        });
      }
    } else {
      plot = new RegimeMaps(
        root,
        s.sweep.map((a) => ({ param: a.param, values: axisValues(a) })),
        !!(s.outputs && s.outputs.lyapunov),
        pick,
      );
      if (isBasinMap(s)) {
        // Under the regime map, on its plot area (the two line up cell for cell).
        const maps = plot;
        extra = new AttractorMap(root, id, s.sweep.map((a) => ({ param: a.param, values: axisValues(a) })),
          () => maps.canvases[0].area || null, pick);
      }
    }
  }

  // The numerics as the points run them (the defaults filled in): the parameters of the
  // first finished point, once there is one.
  let numericsShown = false;
  function showNumerics(j) {
    numericsShown = true;
    api(`/api/v1/jobs/${id}/points?limit=1`)
      .then((page) => {
        const q = page.points && page.points[0] && page.points[0].params;
        if (stopped || !q) {
          numericsShown = false;
          return;
        }
        const full = ['operator', 'steps_per_period', 'discard', 'keep', 'divergence_radius']
          .filter((k) => q[k] !== undefined && q[k] !== null)
          .map((k) => `${k} ${q[k]}`);
        const n = j.spec.numerics || {};
        if (n.memory) full.push(`memory ${n.memory}`);
        const dd = $('#j-spec [data-fact="numerics"]');
        if (dd) dd.textContent = full.join(', ');
      })
      .catch(() => (numericsShown = false));
  }

  function actions(j) {
    const box = $('#j-actions');
    if (!mayChange(ctx.me, j)) {
      box.replaceChildren();
      return;
    }
    const p = j.progress;
    const list = [
      ['pause', j.state === 'queued' || j.state === 'running'],
      ['resume', j.state === 'paused', j.state === 'paused' && p.queued + p.running === 0 ? 'resume (mark done)' : 'resume'],
      ['cancel', ['queued', 'running', 'paused'].includes(j.state)],
      ['retry', p.failed > 0],
      ['delete', true],
    ];
    const sig = JSON.stringify(list);
    if (box.dataset.sig === sig) return;
    box.dataset.sig = sig;
    box.replaceChildren(
      ...list.map(([name, enabled, label]) => {
        const b = document.createElement('button');
        b.type = 'button';
        b.dataset.action = name;
        b.textContent = label || (name === 'retry' ? 'retry failed' : name);
        b.disabled = !enabled;
        b.addEventListener('click', () => act(name));
        return b;
      }),
    );
  }

  async function act(name) {
    $('#j-error').textContent = '';
    try {
      if (name === 'delete') {
        if (!confirm(`Delete job ${id} and all its results? This cannot be undone.`)) return;
        await api(`/api/v1/jobs/${id}`, { method: 'DELETE', as: 'none' });
        ctx.navigate('/');
        return;
      }
      update(await api(`/api/v1/jobs/${id}/${name}`, { method: 'POST' }));
    } catch (e) {
      $('#j-error').textContent = `${name}: ${e.message}`;
    }
  }

  function update(j) {
    job = j;
    const p = j.progress;
    $('#j-progress').replaceChildren(progressBar(p));
    const rate = rates.observe(j);
    const left = p.queued + p.running;
    // A job paused after its last points were leased: they finished, nothing is left to
    // run, yet it stays paused until resumed (a resume makes it done). Say so, not "paused".
    const settledPaused = j.state === 'paused' && left === 0;
    $('#j-counts').textContent =
      (settledPaused ? 'paused with every point finished (resume to mark it done)' : j.state) +
      `: ${p.done} done, ${p.failed} failed, ${p.running} running, ${p.queued} queued of ${p.total}` +
      (rate !== null ? ` · ${rate.toFixed(1)} points/s` : '') +
      (rate > 0 && left ? ` · ETA ${duration(left / rate)}` : '');
    actions(j);
    // The figures need a finished point (the server answers 409 before): disabled until then.
    const none = p.done === 0;
    for (const b of main.querySelectorAll('#j-downloads button[data-download^="diagram"]')) {
      b.disabled = none;
      b.title = none ? 'available once a point has finished' : '';
    }
    // A job that has not started: say so where the plot will be.
    const waiting = $('#j-waiting');
    if (waiting) {
      waiting.hidden = !(p.done === 0 && p.failed === 0);
      waiting.textContent = j.state === 'queued' ? 'Queued: waiting for a worker to take its first points.'
        : j.state === 'paused' ? 'Paused before any point finished.' : 'Running: no point has finished yet.';
    }
  }

  const resultsPage = (samples) => api(resultsPath(id, cursor, samples), { as: 'buffer' });

  /** Fetches every result past the cursor, page by page (the first may be fetched already). */
  async function fetchNew(first) {
    if (fetching) return;
    fetching = true;
    try {
      for (;;) {
        const buf = first || (await resultsPage(job.spec.sweep.length === 1));
        first = null;
        if (stopped) return;
        const page = parseResults(buf);
        cursor = page.cursor;
        plot.add(page.points);
        if (!page.more) break;
      }
    } finally {
      fetching = false;
    }
    // The analysis reads the whole job on the server: at most every EXTRA_MS while it runs,
    // and once more when it has settled.
    const done = !['queued', 'running'].includes(job.state) && cursor >= job.result_seq;
    if (extra && (done || Date.now() - extraAt > EXTRA_MS)) {
      extraAt = Date.now();
      await extra.refresh();
    }
    const settled = !['queued', 'running'].includes(job.state) && cursor >= job.result_seq;
    if (settled && !complete) {
      complete = true;
      // When every result is drawn (the tables below may take longer): what bench/dashboard.py
      // reads as "drawn", in ms since the navigation began.
      requestAnimationFrame(() => requestAnimationFrame(() => (main.dataset.drawnMs = performance.now().toFixed(1))));
      if (tables) await tables.refresh();
      // A flag a test or a measurement can wait for: everything the job has is drawn.
      requestAnimationFrame(() => requestAnimationFrame(() => (main.dataset.complete = '1')));
    }
  }

  async function poll() {
    try {
      // The first time, the job and the first results page in parallel (one round trip
      // less before the first pixels); the samples are asked for before the axis count is
      // known, and a map ignores them.
      let first = null;
      let j;
      if (!job) {
        [j, first] = await Promise.all([api(`/api/v1/jobs/${id}`), resultsPage(true)]);
        if (stopped) return;
        setup(j);
      } else {
        j = await api(`/api/v1/jobs/${id}`);
        if (stopped) return;
      }
      update(j);
      if (first || j.result_seq > cursor || !complete) await fetchNew(first);
      // After the results (the first time, after the diagram is drawn): a request that
      // started beside them competed with their drawing for the one main thread.
      if (j.progress.done + j.progress.failed > 0 && !numericsShown) showNumerics(j);
    } catch (e) {
      if (stopped) return;
      $('#j-error').textContent = e.status === 404 ? `There is no job ${id}.` : e.message;
      if (e.status === 404) return;
    }
    if (stopped) return;
    const active = job && ['queued', 'running'].includes(job.state);
    timer = setTimeout(poll, active ? POLL_MS : 4 * POLL_MS);
  }
  poll();
  return {
    destroy() {
      stopped = true;
      clearTimeout(timer);
      plot?.destroy();
      extra?.destroy();
    },
  };
}
