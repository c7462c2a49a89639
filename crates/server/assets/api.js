// The API client: the token the browser holds, and fetch with it. Every call goes to the same
// /api/v1 a curl user calls; nothing here is a private route.

const KEY = 'rotorsweep.token';

export function token() {
  return localStorage.getItem(KEY);
}

export function setToken(t) {
  early.clear();
  localStorage.setItem(KEY, t);
}

export function clearToken() {
  early.clear();
  localStorage.removeItem(KEY);
}

/**
 * GETs started before the view that needs them exists: early.js's (a classic script in the
 * page's head starts a job page's first two while the modules load), path -> the fetch. The
 * view's `api` call of the same path, with the same token, within EARLY_MS, takes the answer
 * (once); any other call asks the server.
 */
const early = new Map();
const earlyFrom = globalThis.rotorsweepEarly;
if (earlyFrom && earlyFrom.answers) {
  for (const [path, answer] of earlyFrom.answers) early.set(path, { token: earlyFrom.token, at: earlyFrom.at, answer });
  delete globalThis.rotorsweepEarly;
}
// How long a started GET waits for its view: past it the view asks again (fresh data).
const EARLY_MS = 5000;

/** An API error answer: its HTTP status and the body's {error: {code, message}}. */
export class ApiError extends Error {
  /** `field`: the part of the request at fault, as the error names it (`sweep[0].step`), or
   * null. */
  constructor(status, code, message, field = null) {
    super(message);
    this.status = status;
    this.code = code;
    this.field = field;
  }
}

/** Listeners told when any call answers 401 (the token was revoked or is wrong). */
const unauthorized = new Set();
export function onUnauthorized(f) {
  unauthorized.add(f);
}

/**
 * Calls `path` with the token. `as`: 'json' (default), 'buffer' (ArrayBuffer), 'blob', or
 * 'none'. Throws ApiError on a 4xx/5xx, with the server's message. `auth`: another token than
 * the stored one (a sign-in link's, asked about before it replaces the stored one); a 401 of
 * such a call does not sign the page out.
 */
export async function api(path, { method = 'GET', body, as = 'json', signal, auth } = {}) {
  const headers = {};
  const t = auth === undefined ? token() : auth;
  if (t) headers.Authorization = `Bearer ${t}`;
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  const e = early.get(path);
  if (e) early.delete(path);
  const res = await (e && method === 'GET' && auth === undefined && e.token === t && performance.now() - e.at < EARLY_MS
    ? e.answer
    : fetch(path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
      signal,
    }));
  if (!res.ok) {
    let code = 'http_' + res.status;
    let message = `${res.status} ${res.statusText}`;
    let field = null;
    try {
      const e = (await res.json()).error;
      if (e) {
        code = e.code;
        message = e.message;
        field = e.field ?? null;
      }
    } catch {
      // Not the error shape (a proxy's page): keep the status line.
    }
    const err = new ApiError(res.status, code, message, field);
    if (res.status === 401 && auth === undefined) unauthorized.forEach((f) => f(err));
    throw err;
  }
  if (as === 'buffer') return res.arrayBuffer();
  if (as === 'blob') return res.blob();
  if (as === 'none') return null;
  return res.json();
}

/** Fetches `path` with the token and saves it as `filename` (a link cannot send the token). */
export async function download(path, filename) {
  const blob = await api(path, { as: 'blob' });
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/**
 * One variable's samples of a drawing-form record, low + code x step (65535: not finite), and
 * their least and greatest finite values, found in the same pass (the diagram's ranges need
 * them; a second pass over every sample cost as much as the decoding). `codes`: a Uint16Array
 * view of the record's codes (little-endian, as every browser that runs the page is).
 */
function drawn(codes, low, step) {
  const rows = codes.length;
  const out = new Float32Array(rows);
  let min = Infinity, max = -Infinity;
  for (let k = 0; k < rows; k++) {
    const c = codes[k];
    if (c === 65535) {
      out[k] = NaN;
      continue;
    }
    out[k] = low + c * step;
    const v = out[k];
    if (v < min) min = v;
    if (v > max) max = v;
  }
  return { values: out, min, max };
}

/** The least and greatest of `vs` (NaN skipped): an f32 record's ranges. */
function range(vs) {
  let min = Infinity, max = -Infinity;
  for (let k = 0; k < vs.length; k++) {
    if (vs[k] < min) min = vs[k];
    if (vs[k] > max) max = vs[k];
  }
  return { values: vs, min, max };
}

/**
 * Reads one page of results.bin (the layout is in openapi.yaml): "RSR1", the samples as f32
 * (viewed in place), or "RSR2", samples=2's drawing form (16-bit codes over each point's
 * range, decoded here into the same Float32Arrays).
 */
export function parseResults(buffer) {
  const dv = new DataView(buffer);
  const magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1), dv.getUint8(2), dv.getUint8(3));
  if (magic !== 'RSR1' && magic !== 'RSR2') throw new Error('results.bin: bad magic ' + magic);
  const coded = magic === 'RSR2';
  const n = dv.getUint32(4, true);
  const more = dv.getUint32(8, true) === 1;
  const axes = dv.getUint32(12, true);
  const cursor = dv.getFloat64(16, true);
  const points = [];
  let off = 24;
  const none = range(new Float32Array(0));
  for (let k = 0; k < n; k++) {
    const rows = dv.getUint32(off + 4, true);
    const codes = off + 56;
    // Every record's length is a multiple of 4, so the codes are 2-aligned and the f32s
    // 4-aligned: both are viewed in place.
    const x = !coded ? range(new Float32Array(buffer, off + 40, rows))
      : rows ? drawn(new Uint16Array(buffer, codes, rows), dv.getFloat32(off + 40, true), dv.getFloat32(off + 44, true)) : none;
    const y = !coded ? range(new Float32Array(buffer, off + 40 + 4 * rows, rows))
      : rows ? drawn(new Uint16Array(buffer, codes + 2 * rows, rows), dv.getFloat32(off + 48, true), dv.getFloat32(off + 52, true)) : none;
    points.push({
      index: dv.getUint32(off, true),
      rows,
      status: dv.getUint8(off + 8),
      regime: dv.getUint8(off + 9),
      period: dv.getUint16(off + 10, true),
      lle: dv.getFloat32(off + 12, true),
      p1: dv.getFloat64(off + 16, true),
      p2: dv.getFloat64(off + 24, true),
      maxR: dv.getFloat32(off + 32, true),
      divergedPeriod: dv.getUint32(off + 36, true),
      x: x.values,
      y: y.values,
      // The finite samples' ranges (Infinity, -Infinity when there is none).
      xmin: x.min,
      xmax: x.max,
      ymin: y.min,
      ymax: y.max,
    });
    off += coded ? 40 + (rows ? 16 + 4 * rows : 0) : 40 + 8 * rows;
  }
  return { more, axes, cursor, points };
}
