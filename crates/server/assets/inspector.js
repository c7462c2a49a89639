// The point inspector: the paper's figs. 4-11 for any point. Orbit X-Y and phase plane X-X'
// from the on-demand trajectory, the Poincare map from the stored samples, the power spectrum
// of X with its peaks labelled as multiples of the rotation frequency, and the regime with
// the evidence it was decided on.

import { api, download } from './api.js';
import { facts as factList, h, link, setTitle } from './dom.js';
import { plotXY } from './plot.js';

/** Rows of trajectory to ask for: enough for a smooth orbit, little to send. */
const TRAJECTORY_ROWS = 20000;

function num(v, digits = 6) {
  return v === null || v === undefined ? '–' : Number(v).toPrecision(digits);
}

// The kernel's period test (crates/kernel/src/regime.rs): PERIOD_TOLERANCE and MAX_PERIOD.
const PERIOD_TOLERANCE = 1e-5;
const MAX_PERIOD = 16;

/**
 * The period test's evidence in words. `best_period` is only the p of the smallest residual
 * over 1..16, so it is not the point's period: a period-1 orbit repeats at every p and its
 * smallest residual may fall at p = 5, and a chaotic orbit has a "best" p too. The text names
 * the regime's period for a periodic point, and says "closest" for the others.
 */
export function periodEvidence(r) {
  const res = r.period_residual;
  if (r.kind === 'diverged') return 'period test: not applied (the run diverged)';
  if (res === null || res === undefined || r.best_period === null || r.best_period === undefined) {
    return 'period test: too few samples';
  }
  if (r.kind === 'periodic') {
    return res <= PERIOD_TOLERANCE
      ? `repeats with period ${r.period}: period residual ${num(res, 3)} (tolerance 1e-5)`
      : `converging onto period ${r.period}, not yet repeating: period residual ${num(res, 3)} (above 1e-5)`;
  }
  return `no period up to ${MAX_PERIOD}: closest period ${r.best_period}, residual ${num(res, 3)}`;
}

/** "1x", "0.5x", "1/3x": a peak's order as a readable multiple of the rotation frequency. */
export function orderLabel(o) {
  for (const q of [1, 2, 3, 4, 5, 6, 8]) {
    const p = Math.round(o * q);
    if (p > 0 && Math.abs(o * q - p) < 0.02 * q) {
      return q === 1 ? `${p}x` : `${p}/${q}x`;
    }
  }
  return `${o.toFixed(3)}x`;
}

/**
 * Who computed a point, from its `computed_by` ({worker, user, trust}, any of them possibly
 * missing): "remote:alice:w1 (user alice, trust verified)", or "local-0 (the server's own
 * worker)". Every part is the server's or a worker's own string, shown as text.
 */
export function computedByText(c) {
  if (!c) return 'not yet';
  const worker = c.worker === null || c.worker === undefined ? 'unknown worker' : String(c.worker);
  const parts = [];
  if (c.user === null || c.user === undefined) {
    if (!c.trust || c.trust === 'local') parts.push("the server's own worker");
  } else parts.push(`user ${c.user}`);
  if (c.trust) parts.push(`trust ${c.trust}`);
  return parts.length ? `${worker} (${parts.join(', ')})` : worker;
}

export function showInspector(main, ctx, id, indexText) {
  const index = Number(indexText);
  setTitle(`Point ${index} of job ${id}`);
  const panel = (name, caption) =>
    h(
      'figure',
      {},
      h('canvas', { class: 'small', id: `i-${name}`, dataset: { panel: name }, role: 'img', 'aria-label': caption, 'aria-describedby': 'i-facts' }),
      h('figcaption', {}, caption),
    );
  main.replaceChildren(
    h(
      'p',
      {},
      link(`/jobs/${id}`, `← job ${id}`),
      ' ',
      link(`/jobs/${id}/points/${index - 1}`, `‹ point ${index - 1}`, { id: 'i-prev' }),
      ' ',
      link(`/jobs/${id}/points/${index + 1}`, `point ${index + 1} ›`, { id: 'i-next' }),
    ),
    h('h1', {}, `Point ${index} of job ${id}`),
    h('p', { class: 'error', id: 'i-error', role: 'alert' }),
    h('p', { class: 'waiting', id: 'i-waiting', role: 'status', hidden: true }),
    h(
      'div',
      { class: 'inspector-head' },
      h('dl', { class: 'spec', id: 'i-facts' }),
      h('div', { class: 'downloads', id: 'i-downloads' }),
    ),
    h(
      'div',
      { class: 'grid4' },
      panel('orbit', 'rotor orbit X–Y'),
      panel('phase', 'phase plane X–X′'),
      panel('poincare', 'Poincaré map X–X′'),
      panel('spectrum', 'power spectrum of X'),
    ),
  );
  const $ = (s) => main.querySelector(s);
  if (index <= 0) $('#i-prev').hidden = true;
  let stopped = false;
  const drawn = new Set();
  const done = (name) => {
    drawn.add(name);
    if (drawn.size === 4) main.dataset.complete = '1';
  };
  delete main.dataset.complete;
  const fail = (e) => {
    if (!stopped) $('#i-error').textContent += e.message + ' ';
  };

  const dl = $('#i-downloads');
  dl.append('Figure: ');
  for (const ext of ['png', 'svg']) {
    const b = document.createElement('button');
    b.type = 'button';
    b.className = 'link';
    b.textContent = `figure.${ext}`;
    b.addEventListener('click', () =>
      download(`/api/v1/jobs/${id}/points/${index}/figure.${ext}`, `job-${id}-point-${index}.${ext}`).catch(fail),
    );
    dl.append(b);
  }

  // An unfinished point: the page says so and asks again until it has finished (or its job
  // stopped), then draws it. The point is read as the page of one from its index (200 with no
  // point while it is not finished; the point route would answer 404 on every try).
  let timer = 0;
  const load = async () => {
    const job = await api(`/api/v1/jobs/${id}`);
    if (stopped) return;
    if (index + 1 >= job.progress.total) $('#i-next').hidden = true;
    const page = await api(`/api/v1/jobs/${id}/points?offset=${index}&limit=1`);
    if (stopped) return;
    const point = page.points.length && page.points[0].index === index ? page.points[0] : null;
    const waiting = $('#i-waiting');
    if (!point) {
      const active = ['queued', 'running', 'paused'].includes(job.state);
      main.dataset.status = 'waiting';
      waiting.hidden = false;
      waiting.textContent = index >= job.progress.total
        ? `Job ${id} has ${job.progress.total} points: there is no point ${index}.`
        : active
          ? `Point ${index} has not finished yet (the job is ${job.state}): this page shows it once it has.`
          : `Point ${index} has no result: the job is ${job.state}.`;
      if (active && index < job.progress.total) timer = setTimeout(() => load().catch(fail), job.state === 'paused' ? 4000 : 1000);
      return;
    }
    waiting.hidden = true;
    main.dataset.status = point.status;
    const r = point.regime || {};
    const pr = point.params;
    const rows = [
      ['parameters', `s ${pr.s}, alpha ${pr.alpha}, beta ${pr.beta}, zeta ${num(pr.zeta)}, f ${pr.f}`],
      ['status', point.status + (point.diverged_at_period !== null && point.diverged_at_period !== undefined ? ` at period ${point.diverged_at_period}` : '')],
      ['regime', r.label || '–'],
      ['evidence', `${periodEvidence(r)}, stretching ${num(r.stretching, 3)}, LLE used ${num(r.lle, 4)}`],
      ['LLE', num(point.lle, 5)],
      ['max R', num(point.max_r, 5)],
      ['rub fraction', num(point.rub_fraction, 4)],
    ];
    if (point.error) rows.splice(2, 0, ['error', point.error]);
    if (point.source && point.source.kind === 'cached') {
      rows.push(['source', `copied from point ${point.source.index} of job ${point.source.job} (result cache)`]);
    }
    // Absent from older servers' points; null while a point is not done.
    if (point.computed_by !== undefined) rows.push(['computed by', computedByText(point.computed_by)]);
    $('#i-facts').replaceChildren(...factList(rows));
    const q = point.poincare;
    plotXY($('#i-poincare'), q.x, q.xdot, { mode: 'points', xlabel: 'X', ylabel: "X'", colour: '#d7191c' });
    done('poincare');

    const n = pr.steps_per_period * pr.keep;
    const stride = Math.max(1, Math.ceil(n / TRAJECTORY_ROWS));
    const tr = api(`/api/v1/jobs/${id}/points/${index}/trajectory?stride=${stride}`).then((t) => {
      if (stopped) return;
      plotXY($('#i-orbit'), t.x, t.y, { xlabel: 'X', ylabel: 'Y' });
      done('orbit');
      plotXY($('#i-phase'), t.x, t.xdot, { xlabel: 'X', ylabel: "X'" });
      done('phase');
    });
    const sp = api(`/api/v1/jobs/${id}/points/${index}/spectrum?max_order=3`).then((s) => {
      if (stopped) return;
      // Power on a log scale (dB below the strongest bin), floored at -80 dB.
      const db = s.power.map((p) => Math.max(-80, 10 * Math.log10(p || 1e-12)));
      const labels = s.peaks.slice(0, 8).map((pk) => ({
        x: pk.order,
        y: Math.max(-80, 10 * Math.log10(pk.power)),
        text: orderLabel(pk.order),
      }));
      plotXY($('#i-spectrum'), s.order, db, {
        xlabel: 'frequency / rotation frequency',
        ylabel: 'power (dB)',
        yrange: [-85, 8],
        labels,
      });
      $('#i-spectrum').dataset.peaks = s.peaks.map((pk) => orderLabel(pk.order)).join(' ');
      done('spectrum');
    });
    await Promise.all([tr, sp]);
  };
  load().catch(fail);

  return {
    destroy() {
      stopped = true;
      clearTimeout(timer);
    },
  };
}
