// The dashboard's entry: sign-in, the router between the three views, sign-out.
//
// Views are functions (main, ctx, ...params) that draw into `main` and return an object with
// destroy(), called when the view is left (it stops timers and in-flight fetches). Links with
// data-link move with history.pushState, so every view has its own address and back works.

import { api, ApiError, clearToken, onUnauthorized, setToken, token } from './api.js';
import { showList } from './list.js';
import { showJob } from './job.js';
import { showInspector } from './inspector.js';

const main = document.getElementById('main');
const who = document.getElementById('who');
const signout = document.getElementById('signout');

const ROUTES = [
  [/^\/$/, showList],
  [/^\/jobs\/([^/]+)$/, showJob],
  [/^\/jobs\/([^/]+)\/points\/([^/]+)$/, showInspector],
];

const ctx = { me: null, navigate };
let view = null;

function navigate(url, { replace = false } = {}) {
  if (replace) history.replaceState(null, '', url);
  else history.pushState(null, '', url);
  render();
}

function render() {
  if (view) view.destroy();
  view = null;
  main.replaceChildren();
  if (!ctx.me) return;
  const path = location.pathname;
  for (const [re, show] of ROUTES) {
    const m = path.match(re);
    if (m) {
      view = show(main, ctx, ...m.slice(1).map(decodeURIComponent));
      return;
    }
  }
  main.innerHTML = '<p class="error">No such page. <a href="/" data-link>All jobs</a></p>';
}

function signInForm(message) {
  if (view) view.destroy();
  view = null;
  ctx.me = null;
  who.textContent = '';
  signout.hidden = true;
  main.innerHTML = `
    <form class="signin" id="signin">
      <h1>Sign in</h1>
      <p>Paste your API token (<code>rotorsweep user add NAME</code> prints one).</p>
      <input id="token" name="token" type="password" autocomplete="off" placeholder="rs_…" required>
      <button type="submit">Sign in</button>
      <p class="error" id="signin-error" role="alert"></p>
    </form>`;
  if (message) document.getElementById('signin-error').textContent = message;
  document.getElementById('signin').addEventListener('submit', (e) => {
    e.preventDefault();
    setToken(document.getElementById('token').value.trim());
    start();
  });
}

async function start() {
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
  who.textContent = ctx.me.name + (ctx.me.admin ? ' (admin)' : '');
  signout.hidden = false;
  render();
}

// A token in the address bar (/?token=...) is stored and removed at once, so that it is
// neither bookmarked nor left in the history.
const params = new URLSearchParams(location.search);
if (params.has('token')) {
  setToken(params.get('token'));
  params.delete('token');
  const rest = params.toString();
  history.replaceState(null, '', location.pathname + (rest ? '?' + rest : '') + location.hash);
}

signout.addEventListener('click', () => {
  clearToken();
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

window.addEventListener('popstate', render);

start();
