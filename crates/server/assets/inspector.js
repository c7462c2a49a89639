// The point inspector: the paper's figs. 4-11 for any point. Orbit X-Y and phase plane X-X'
// from the on-demand trajectory, the Poincare map from the stored samples, the power spectrum
// of X with its peaks labelled as multiples of the rotation frequency, and the regime with
// the evidence it was decided on.

import { api, download } from './api.js';
import { plotXY } from './plot.js';

/** Rows of trajectory to ask for: enough for a smooth orbit, little to send. */
const TRAJECTORY_ROWS = 20000;

function num(v, digits = 6) {
  return v === null || v === undefined ? '–' : Number(v).toPrecision(digits);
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

export function showInspector(main, ctx, id, indexText) {
  const index = Number(indexText);
  main.innerHTML = `
    <p><a href="/jobs/${id}" data-link>← job ${id}</a>
      <a href="/jobs/${id}/points/${index - 1}" data-link id="i-prev">‹ point ${index - 1}</a>
      <a href="/jobs/${id}/points/${index + 1}" data-link id="i-next">point ${index + 1} ›</a></p>
    <h1>Point ${index} of job ${id}</h1>
    <p class="error" id="i-error" role="alert"></p>
    <div class="inspector-head"><dl class="spec" id="i-facts"></dl><div class="downloads" id="i-downloads"></div></div>
    <div class="grid4">
      <figure><canvas class="small" id="i-orbit" data-panel="orbit"></canvas><figcaption>rotor orbit X–Y</figcaption></figure>
      <figure><canvas class="small" id="i-phase" data-panel="phase"></canvas><figcaption>phase plane X–X′</figcaption></figure>
      <figure><canvas class="small" id="i-poincare" data-panel="poincare"></canvas><figcaption>Poincaré map X–X′</figcaption></figure>
      <figure><canvas class="small" id="i-spectrum" data-panel="spectrum"></canvas><figcaption>power spectrum of X</figcaption></figure>
    </div>`;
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

  (async () => {
    const point = await api(`/api/v1/jobs/${id}/points/${index}`);
    if (stopped) return;
    const job = await api(`/api/v1/jobs/${id}`);
    if (stopped) return;
    if (index + 1 >= job.progress.total) $('#i-next').hidden = true;
    const r = point.regime || {};
    const pr = point.params;
    const facts = [
      ['parameters', `s ${pr.s}, alpha ${pr.alpha}, beta ${pr.beta}, zeta ${num(pr.zeta)}, f ${pr.f}`],
      ['status', point.status + (point.diverged_at_period !== null && point.diverged_at_period !== undefined ? ` at period ${point.diverged_at_period}` : '')],
      ['regime', r.label || '–'],
      ['evidence', `best period ${r.best_period ?? '–'}, period residual ${num(r.period_residual, 3)}, ` +
        `stretching ${num(r.stretching, 3)}, LLE used ${num(r.lle, 4)}`],
      ['LLE', num(point.lle, 5)],
      ['max R', num(point.max_r, 5)],
      ['rub fraction', num(point.rub_fraction, 4)],
    ];
    $('#i-facts').replaceChildren(
      ...facts.flatMap(([k, v]) => [
        Object.assign(document.createElement('dt'), { textContent: k }),
        Object.assign(document.createElement('dd'), { textContent: v }),
      ]),
    );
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
  })().catch(fail);

  return {
    destroy() {
      stopped = true;
    },
  };
}
