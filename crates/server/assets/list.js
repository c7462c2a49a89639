// The jobs list: name, owner, state, progress, points per second, ETA, created; filters by
// owner and state (kept in the address, so a filtered list can be linked); polls for changes.
//
// Points per second are measured here, from the change of `progress.done` between polls
// (smoothed), because the rate that matters is the one now, not the average since creation.

import { api } from './api.js';
import { h, setTitle } from './dom.js';

const POLL_MS = 1500;
const STATES = ['', 'queued', 'running', 'paused', 'done', 'cancelled'];

export function progressBar(p) {
  const bar = document.createElement('div');
  bar.className = 'progress';
  bar.title = `${p.done} done, ${p.failed} failed, ${p.running} running, ${p.queued} queued of ${p.total}`;
  for (const k of ['done', 'failed', 'running', 'queued']) {
    const seg = document.createElement('span');
    seg.className = k;
    seg.style.width = p.total ? (100 * p[k]) / p.total + '%' : '0';
    bar.append(seg);
  }
  return bar;
}

export function duration(s) {
  if (!isFinite(s) || s < 0) return '–';
  if (s < 60) return Math.ceil(s) + ' s';
  if (s < 3600) return Math.floor(s / 60) + ' min ' + Math.round(s % 60) + ' s';
  return Math.floor(s / 3600) + ' h ' + Math.round((s % 3600) / 60) + ' min';
}

/** Rates per job id from successive observations of `done`. */
export class Rates {
  constructor() {
    this.seen = new Map();
  }
  observe(job) {
    const now = performance.now();
    const old = this.seen.get(job.id);
    let rate = old ? old.rate : null;
    if (old && now > old.t) {
      const r = ((job.progress.done - old.done) * 1000) / (now - old.t);
      rate = rate === null ? r : 0.5 * rate + 0.5 * r;
    }
    const active = job.state === 'running' || job.state === 'queued';
    if (!active) rate = null;
    this.seen.set(job.id, { t: now, done: job.progress.done, rate });
    return rate;
  }
}

export function showList(main, ctx) {
  setTitle('Jobs');
  const q = new URLSearchParams(location.search);
  const owner = h('input', { name: 'owner', id: 'f-owner', placeholder: 'anyone', value: '', autocomplete: 'off' });
  const state = h(
    'select',
    { name: 'state', id: 'f-state' },
    STATES.map((s) => h('option', { value: s }, s || 'any')),
  );
  main.replaceChildren(
    h('h1', {}, 'Jobs'),
    h('p', {}, h('a', { href: '/jobs/new', id: 'new-job', dataset: { link: '' } }, '+ New job')),
    h(
      'form',
      { class: 'filters', id: 'filters' },
      h('label', {}, 'Owner ', owner),
      h('label', {}, 'State ', state),
      h('button', { type: 'button', id: 'f-mine' }, 'Mine'),
    ),
    h(
      'table',
      { class: 'jobs', id: 'jobs' },
      h(
        'thead',
        {},
        h(
          'tr',
          {},
          ['Job', 'Owner', 'State'].map((t) => h('th', {}, t)),
          h('th', { class: 'wide' }, 'Progress'),
          ['Points/s', 'ETA', 'Created'].map((t) => h('th', {}, t)),
        ),
      ),
      h('tbody'),
    ),
    h('p', { class: 'muted', id: 'jobs-status', role: 'status' }),
    h('div', { id: 'jobs-empty', hidden: true }),
  );
  owner.value = q.get('owner') || '';
  state.value = q.get('state') || '';
  const tbody = main.querySelector('tbody');
  const status = main.querySelector('#jobs-status');
  // With no job at all: how to submit one, with this page's own address and the reader's
  // name in the example (the token stays out of the page's text).
  const empty = main.querySelector('#jobs-empty');
  empty.append(
    h('p', {}, 'Create one with ', h('a', { href: '/jobs/new', dataset: { link: '' } }, 'the new-job form'), ', or submit it to the API, for example the paper\'s fig. 1 (a one-axis sweep of s):'),
    h(
      'pre',
      { class: 'example', id: 'submit-example', tabindex: 0 },
      `curl -s -H "Authorization: Bearer $TOKEN" -H "Content-Type: application/json" \\\n` +
        `  -d '{"name": "fig. 1", "preset": "fig1"}' ${location.origin}/api/v1/jobs`,
    ),
    h('p', { class: 'muted' }, 'It appears here as it runs. ', h('a', { href: '/api/docs' }, 'The API reference'), ' lists every field of a job.'),
  );
  const rates = new Rates();
  let timer = null;
  let stopped = false;
  // Answers of superseded polls are dropped by generation, not aborted: an aborted fetch is a
  // failed request in the browser's log, and nothing here is worth one.
  let generation = 0;

  function filterQuery() {
    const f = new URLSearchParams();
    if (owner.value.trim()) f.set('owner', owner.value.trim());
    if (state.value) f.set('state', state.value);
    return f.toString();
  }

  function changed() {
    const f = filterQuery();
    history.replaceState(null, '', '/' + (f ? '?' + f : ''));
    clearTimeout(timer);
    poll();
  }
  owner.addEventListener('change', changed);
  state.addEventListener('change', changed);
  main.querySelector('#f-mine').addEventListener('click', () => {
    owner.value = ctx.me.name;
    changed();
  });

  function row(job) {
    const tr = document.createElement('tr');
    tr.dataset.job = job.id;
    const rate = rates.observe(job);
    const left = job.progress.queued + job.progress.running;
    const cells = [
      Object.assign(document.createElement('a'), {
        href: `/jobs/${job.id}`,
        textContent: job.name || `job ${job.id}`,
      }),
      job.owner,
      job.state,
      progressBar(job.progress),
      rate === null ? '–' : rate.toFixed(1),
      rate > 0 ? duration(left / rate) : '–',
      new Date(job.created_at).toLocaleString(),
    ];
    cells[0].dataset.link = '';
    for (const [k, c] of cells.entries()) {
      const td = document.createElement('td');
      if (k === 2) td.className = 'state ' + job.state;
      if (k === 3) {
        td.append(c, ` ${job.progress.done + job.progress.failed} / ${job.progress.total}`);
        td.className = 'wide';
      } else td.append(c);
      tr.append(td);
    }
    return tr;
  }

  async function poll() {
    const mine = ++generation;
    const f = filterQuery();
    try {
      const body = await api('/api/v1/jobs?limit=200' + (f ? '&' + f : ''));
      if (stopped || mine !== generation) return;
      tbody.replaceChildren(...body.jobs.map(row));
      status.textContent = body.jobs.length ? '' : f ? 'No jobs match these filters.' : 'No jobs yet.';
      empty.hidden = body.jobs.length > 0 || !!f;
    } catch (e) {
      if (stopped || mine !== generation) return;
      status.textContent = 'Could not load the jobs: ' + e.message;
    }
    if (!stopped) timer = setTimeout(poll, POLL_MS);
  }
  poll();
  return {
    destroy() {
      stopped = true;
      clearTimeout(timer);
    },
  };
}
