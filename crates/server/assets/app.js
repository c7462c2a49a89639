// The dashboard's entry: sign-in, the router between the three views, sign-out.
//
// Views are functions (main, ctx, ...params) that draw into `main` and return an object with
// destroy(), called when the view is left (it stops timers and in-flight fetches). Links with
// data-link move with history.pushState, so every view has its own address and back works.
//
// Sign-in links carry the token in the fragment, `/#token=TOKEN`: a browser sends a fragment
// neither to the server nor in any Referer. The page takes it out of the address bar before
// anything else runs, and a link never replaces a signed-in user without asking (a link from
// someone else would otherwise sign the reader in as its sender, and the reader's jobs would
// be submitted under that account).

import { api, ApiError, clearToken, onUnauthorized, setToken, token } from './api.js';
import { h, link, setTitle } from './dom.js';
import { showList } from './list.js';
import { showJob } from './job.js';
import { showNewJob } from './newjob.js';
import { showInspector } from './inspector.js';

const main = document.getElementById('main');
const who = document.getElementById('who');
const signout = document.getElementById('signout');
const notice = document.getElementById('notice');

/**
 * An id the API issues: the canonical decimal of a non-negative integer (job ids, point
 * indices). Anything else in the address names nothing and is shown, as text, as not found.
 */
const ID = /^(0|[1-9][0-9]{0,18})$/;

/** A path segment decoded, or null if it is not valid percent-encoding. */
function segment(s) {
  try {
    return decodeURIComponent(s);
  } catch {
    return null;
  }
}

const ROUTES = [
  [/^\/$/, () => showList(main, ctx)],
  [/^\/jobs\/new$/, () => showNewJob(main, ctx)],
  [/^\/jobs\/([^/]+)$/, (job) => (ID.test(job) ? showJob(main, ctx, job) : notFound(`No such job: ${job}`))],
  [
    /^\/jobs\/([^/]+)\/points\/([^/]+)$/,
    (job, index) => {
      if (!ID.test(job)) return notFound(`No such job: ${job}`);
      if (!ID.test(index)) return notFound(`No such point: ${index} of job ${job}`);
      return showInspector(main, ctx, job, index);
    },
  ],
];

const ctx = { me: null, navigate };
let view = null;

function navigate(url, { replace = false } = {}) {
  if (replace) history.replaceState(null, '', url);
  else history.pushState(null, '', url);
  render();
}

/** The not-found view: `text` (which may hold what the address said) as text. */
function notFound(text) {
  setTitle('Not found');
  main.replaceChildren(h('p', { class: 'error', id: 'not-found' }, text, ' ', link('/', 'All jobs')));
  return null;
}

function render() {
  if (view) view.destroy();
  view = null;
  main.replaceChildren();
  setTitle('');
  if (!ctx.me) return;
  const path = location.pathname;
  for (const [re, show] of ROUTES) {
    const m = path.match(re);
    if (m) {
      const params = m.slice(1).map(segment);
      if (params.includes(null)) break;
      view = show(...params);
      return;
    }
  }
  notFound('No such page.');
}

function say(text) {
  notice.textContent = text || '';
  notice.hidden = !text;
}

function signInForm(message) {
  if (view) view.destroy();
  view = null;
  ctx.me = null;
  who.textContent = '';
  signout.hidden = true;
  const input = h('input', {
    id: 'token',
    name: 'token',
    type: 'password',
    autocomplete: 'off',
    placeholder: 'rs_…',
    required: true,
  });
  const form = h(
    'form',
    { class: 'signin', id: 'signin' },
    h('h1', {}, 'Sign in'),
    h('p', {}, 'Paste your API token (', h('code', {}, 'rotorsweep user add NAME'), ' prints one).'),
    h('label', { for: 'token' }, 'API token'),
    input,
    h('button', { type: 'submit' }, 'Sign in'),
    h('p', { class: 'error', id: 'signin-error', role: 'alert' }, message || ''),
  );
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    setToken(input.value.trim());
    say('');
    start(null);
  });
  setTitle('Sign in');
  main.replaceChildren(form);
}

/** Who `t` belongs to (GET /api/v1/me with it), or null if the server says 401. */
async function whoIs(t) {
  try {
    return await api('/api/v1/me', { auth: t });
  } catch (e) {
    if (e instanceof ApiError && e.status === 401) return null;
    throw e;
  }
}

const userText = (me) => me.name + (me.admin ? ' (admin)' : '');

/**
 * A sign-in link's token while another one is stored: whether to take it. Asks in the page
 * when the two name different users; takes it without asking when the stored one no longer
 * signs anyone in or both name the same user; refuses a link token the server does not know.
 */
async function mayTake(current, linked) {
  const now = await whoIs(current);
  if (!now) return true;
  let other;
  try {
    other = await whoIs(linked);
  } catch (e) {
    other = e;
  }
  if (!other || other instanceof Error) {
    const why = other ? other.message : '401';
    say(`The sign-in link's token was not taken (${why}); you are still signed in as ${userText(now)}.`);
    return false;
  }
  if (other.name === now.name) return true;
  if (view) view.destroy();
  view = null;
  who.textContent = userText(now);
  return new Promise((resolve) => {
    const answer = (take) => () => {
      main.replaceChildren();
      resolve(take);
    };
    main.replaceChildren(
      h(
        'section',
        { class: 'switch', id: 'switch', role: 'alertdialog' },
        h('h1', {}, 'Switch user?'),
        h(
          'p',
          {},
          'This link signs in as ',
          h('strong', { id: 'switch-to' }, userText(other)),
          '. You are signed in as ',
          h('strong', { id: 'switch-from' }, userText(now)),
          '.',
        ),
        h('p', { class: 'muted' }, 'Only switch if you asked for this link: whatever you do next is done as that user.'),
        h('button', { type: 'button', id: 'switch-yes', on: { click: answer(true) } }, `Sign in as ${other.name}`),
        ' ',
        h('button', { type: 'button', id: 'switch-no', on: { click: answer(false) } }, `Stay signed in as ${now.name}`),
      ),
    );
  });
}

/** Signs in (with `linked`, a sign-in link's token, if given and allowed) and draws the view. */
async function start(linked) {
  const current = token();
  try {
    if (linked && linked !== current && (!current || (await mayTake(current, linked)))) {
      setToken(linked);
    }
  } catch (e) {
    signInForm(`The server did not answer: ${e.message}`);
    return;
  }
  if (!token()) {
    signInForm();
    return;
  }
  try {
    ctx.me = await api('/api/v1/me');
  } catch (e) {
    clearToken();
    if (e instanceof ApiError && e.status === 401) {
      signInForm(`401: ${e.message}`);
    } else {
      signInForm(`The server did not answer: ${e.message}`);
    }
    return;
  }
  who.textContent = userText(ctx.me);
  signout.hidden = false;
  render();
}

/**
 * The token of a sign-in link, taken out of the address bar at once (so that it is neither
 * bookmarked, nor left in the history, nor seen by a later script): `#token=` as links are
 * written now, or the old `?token=`, which still signs in but went to the server in the
 * request line (the server does not log queries; a proxy in front may).
 */
function takeLinkToken() {
  const query = new URLSearchParams(location.search);
  const fragment = new URLSearchParams(location.hash.slice(1));
  let linked = null;
  if (query.has('token')) {
    linked = query.get('token');
    query.delete('token');
    say('Sign-in links now carry the token after "#" (/#token=…), which the browser never sends to the server; this one had it after "?".');
  }
  if (fragment.has('token')) {
    linked = fragment.get('token');
    fragment.delete('token');
  }
  if (linked !== null) {
    const q = query.toString();
    const f = fragment.toString();
    history.replaceState(null, '', location.pathname + (q ? '?' + q : '') + (f ? '#' + f : ''));
  }
  return linked ? linked.trim() : null;
}

const linked = takeLinkToken();

signout.addEventListener('click', () => {
  clearToken();
  say('');
  signInForm('Signed out.');
});

onUnauthorized((e) => {
  clearToken();
  signInForm(`401: ${e.message}`);
});

document.addEventListener('click', (e) => {
  const a = e.target.closest('a[data-link]');
  if (!a || e.button !== 0 || e.metaKey || e.ctrlKey || e.shiftKey || e.altKey) return;
  e.preventDefault();
  navigate(a.getAttribute('href'));
});

// A sign-in link followed while the page is open only changes the fragment: the same rules.
window.addEventListener('hashchange', () => {
  const t = takeLinkToken();
  if (t) start(t);
});

window.addEventListener('popstate', render);

start(linked);
