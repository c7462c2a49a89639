// The new-job form (/jobs/new): a preset or a sweep of one or two axes, the model's alpha,
// the numerics, the outputs, continuation. It posts the same JSON a curl user would
// (POST /api/v1/jobs); a 400 names the field at fault (`error.field`, such as
// `sweep[0].step`), and its message is shown at that field; a created job opens at once.
// The presets and the axis parameters are read from the served openapi.json, the contract
// the server checks specs against, so that the form offers what the server accepts.

import { api, ApiError } from './api.js';
import { h, link, setTitle } from './dom.js';

const PARAMS = ['s', 'alpha', 'beta', 'zeta', 'f', 'x0', 'xdot0', 'y0', 'ydot0'];

/** The JobSpec schema's enums of the served contract: presets and axis parameters. */
async function contract() {
  try {
    const r = await fetch('/api/openapi.json');
    const doc = await r.json();
    const schemas = doc.components.schemas;
    const presets = schemas.JobSpec.properties.preset.enum.filter((p) => p !== null);
    const axis = Object.values(schemas).find((s) => s.properties && s.properties.param && s.properties.step);
    const params = axis && axis.properties.param.enum ? axis.properties.param.enum.filter((p) => p !== null) : PARAMS;
    return { presets, params };
  } catch {
    return { presets: [], params: PARAMS };
  }
}

/** A labelled field: its input (named by the spec field it fills, `data-field`) and the
 * place its error goes. */
function field(label, input, hint) {
  const id = input.id;
  const err = h('span', { class: 'field-error', id: `${id}-error`, role: 'alert' });
  input.setAttribute('aria-describedby', `${id}-error`);
  return h('div', { class: 'field' }, h('label', { for: id }, label), input, hint ? h('span', { class: 'muted' }, hint) : null, err);
}

const num = (id, specField, placeholder = '') =>
  h('input', { id, type: 'text', inputMode: 'decimal', placeholder, dataset: { field: specField }, autocomplete: 'off' });

function axisFields(k, params) {
  const sel = h('select', { id: `n-param${k}`, dataset: { field: `sweep[${k}].param` } }, params.map((p) => h('option', { value: p }, p)));
  if (k === 1) sel.value = 'alpha';
  return h(
    'fieldset',
    { id: `n-axis${k}` },
    h('legend', {}, k === 0 ? 'Sweep: first axis' : 'Second axis (a map)'),
    field('parameter', sel),
    field('start', num(`n-start${k}`, `sweep[${k}].start`)),
    field('stop', num(`n-stop${k}`, `sweep[${k}].stop`)),
    field('step', num(`n-step${k}`, `sweep[${k}].step`)),
  );
}

export function showNewJob(main, ctx) {
  setTitle('New job');
  const form = h('form', { class: 'newjob', id: 'newjob', novalidate: true });
  main.replaceChildren(h('p', {}, link('/', '← all jobs')), h('h1', {}, 'New job'), form);
  let stopped = false;
  contract().then(({ presets, params }) => {
    if (stopped) return;
    const preset = h('select', { id: 'n-preset', dataset: { field: 'preset' } }, h('option', { value: '' }, 'none'),
      presets.map((p) => h('option', { value: p }, p)));
    const two = h('input', { type: 'checkbox', id: 'n-two' });
    const cont = h('select', { id: 'n-continuation', dataset: { field: 'sweep[0].continuation' } },
      ['', 'up', 'down', 'both'].map((c) => h('option', { value: c }, c || 'none')));
    const lle = h('input', { type: 'checkbox', id: 'n-lle' });
    const axis2 = axisFields(1, params);
    axis2.hidden = true;
    form.replaceChildren(
      h('p', { class: 'error', id: 'n-error', role: 'alert' }),
      field('name', h('input', { id: 'n-name', type: 'text', dataset: { field: 'name' }, autocomplete: 'off' })),
      field('preset', preset, 'a paper figure; the fields below override it'),
      axisFields(0, params),
      field('continuation', cont, 'each point starts from the last one’s end state'),
      h('div', { class: 'field' }, h('label', { for: 'n-two' }, 'second axis'), two),
      axis2,
      h(
        'fieldset',
        {},
        h('legend', {}, 'Model and numerics (empty: the defaults)'),
        field('alpha', num('n-alpha', 'model.alpha', '0.5')),
        field('steps per period', num('n-steps', 'numerics.steps_per_period', '500')),
        field('discard (periods)', num('n-discard', 'numerics.discard', '50')),
        field('keep (periods)', num('n-keep', 'numerics.keep', '100')),
      ),
      h('div', { class: 'field' }, h('label', { for: 'n-lle' }, 'largest Lyapunov exponent'), lle),
      h('button', { type: 'submit', id: 'n-submit' }, 'Create the job'),
    );
    two.addEventListener('change', () => (axis2.hidden = !two.checked));
  });

  const value = (id) => main.querySelector('#' + id)?.value.trim() ?? '';
  const number = (id) => (value(id) === '' ? undefined : Number(value(id)));

  function spec() {
    const out = {};
    if (value('n-name')) out.name = value('n-name');
    if (value('n-preset')) out.preset = value('n-preset');
    const axes = main.querySelector('#n-two').checked ? [0, 1] : [0];
    const sweep = [];
    for (const k of axes) {
      const a = { param: value(`n-param${k}`), start: number(`n-start${k}`), stop: number(`n-stop${k}`), step: number(`n-step${k}`) };
      if (k === 0 && value('n-continuation')) a.continuation = value('n-continuation');
      if (a.start !== undefined || a.stop !== undefined || a.step !== undefined || k > 0) sweep.push(a);
    }
    if (sweep.length) out.sweep = sweep;
    if (number('n-alpha') !== undefined) out.model = { alpha: number('n-alpha') };
    const numerics = {};
    for (const [id, key] of [['n-steps', 'steps_per_period'], ['n-discard', 'discard'], ['n-keep', 'keep']]) {
      if (number(id) !== undefined) numerics[key] = number(id);
    }
    if (Object.keys(numerics).length) out.numerics = numerics;
    if (main.querySelector('#n-lle').checked) out.outputs = { lyapunov: true };
    return out;
  }

  function clearErrors() {
    main.querySelector('#n-error').textContent = '';
    for (const e of main.querySelectorAll('.field-error')) e.textContent = '';
    for (const i of main.querySelectorAll('[aria-invalid]')) i.removeAttribute('aria-invalid');
  }

  /** The 400's message at the input of its field (or its nearest parent field), else on top. */
  function showError(e) {
    const f = e instanceof ApiError ? e.field : null;
    let input = null;
    for (let name = f; name && !input; name = name.replace(/(\.[^.[\]]*|\[[0-9]+\])$/, '')) {
      input = main.querySelector(`[data-field="${CSS.escape(name)}"]`);
      if (name === name.replace(/(\.[^.[\]]*|\[[0-9]+\])$/, '')) break;
    }
    if (input) {
      input.setAttribute('aria-invalid', 'true');
      main.querySelector(`#${input.id}-error`).textContent = e.message;
      input.focus();
    } else {
      main.querySelector('#n-error').textContent = e.message;
    }
  }

  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    clearErrors();
    const button = main.querySelector('#n-submit');
    button.disabled = true;
    try {
      const job = await api('/api/v1/jobs', { method: 'POST', body: spec() });
      if (!stopped) ctx.navigate(`/jobs/${job.id}`);
    } catch (e) {
      if (!stopped) showError(e);
    } finally {
      button.disabled = false;
    }
  });
  return {
    destroy() {
      stopped = true;
    },
  };
}
