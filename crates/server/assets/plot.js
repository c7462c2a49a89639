// Plotting on a 2D canvas: nice ticks, a framed plot area with labelled axes, and the simple
// line and scatter plots of the inspector. The diagram and the maps draw their data
// themselves (by pixel) and use this for the frame around it.

export const MARGIN = { left: 62, right: 14, top: 12, bottom: 40 };
export const BACKGROUND = '#ffffff';
const AXIS = '#333333';
const FONT = '12px system-ui, sans-serif';

/** Sizes a canvas's bitmap to its CSS box; returns the 2D context, scaled to CSS pixels. */
export function fitCanvas(canvas) {
  const dpr = Math.min(window.devicePixelRatio || 1, 2);
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
  }
  const ctx = canvas.getContext('2d', { willReadFrequently: true });
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { ctx, dpr, width: canvas.clientWidth, height: canvas.clientHeight };
}

/** The plot area of a canvas of CSS size (width, height), in CSS pixels. */
export function plotArea(width, height, margin = MARGIN) {
  return {
    left: margin.left,
    top: margin.top,
    width: Math.max(1, width - margin.left - margin.right),
    height: Math.max(1, height - margin.top - margin.bottom),
  };
}

/** About `n` round tick values covering [a, b]. */
export function ticks(a, b, n = 6) {
  if (!(b > a) || !isFinite(a) || !isFinite(b)) return [a];
  const raw = (b - a) / n;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
  const out = [];
  for (let v = Math.ceil(a / step) * step; v <= b + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return out;
}

export function fmt(v, span) {
  if (!isFinite(v)) return String(v);
  const digits = Math.max(0, Math.min(8, 2 - Math.floor(Math.log10(Math.abs(span) || 1))));
  const a = Math.abs(v);
  if (a !== 0 && (a >= 1e5 || a < 1e-4)) return v.toExponential(2);
  return v.toFixed(digits);
}

/** The least span of an axis about values near `mag` in magnitude: a thousandth of it. A
 * near-constant set (a period-1 point's Poincare samples agree to rounding noise, 1e-10 apart)
 * is drawn as the one value it is, in a range with readable ticks, not scaled up to its noise
 * (a cloud under ticks that all read "0.00668045"). */
export function leastSpan(mag) {
  return Math.max(1e-3 * mag, 1e-9);
}

/** A range with a little air around [min, max], at least leastSpan wide about its middle (a
 * unit one around zero). */
export function padded(min, max, frac = 0.04) {
  if (!isFinite(min) || !isFinite(max)) return [0, 1];
  if (max < min) [min, max] = [max, min];
  const least = leastSpan(Math.max(Math.abs(min), Math.abs(max)));
  if (max - min < least) {
    const mid = (min + max) / 2;
    const half = mid === 0 && max === min ? 1 : least / 2;
    return [mid - half, mid + half];
  }
  const d = (max - min) * frac;
  return [min - d, max + d];
}

/** The paper's symbols of the sweep parameters (the API names them in ASCII). */
const SYMBOLS = { alpha: '\u03b1', beta: '\u03b2', zeta: '\u03b6' };

/** A parameter's or variable's name as the paper writes it on an axis. */
export function symbol(name) {
  return SYMBOLS[name] ?? name;
}

/** The y ticks [value, label] that drawAxes writes for the range yr on a plot area `height`
 * tall. */
function yTicks(yr, height) {
  return ticks(yr[0], yr[1], Math.max(2, Math.floor(height / 50))).map((t) => [
    t,
    fmt(t, yr[1] - yr[0]),
  ]);
}

/** MARGIN, with the left side widened to hold the y tick labels of the range yr on a canvas
 * `height` tall (a narrow range far from zero, like a Poincare set, needs many digits: cut
 * off at the fixed margin they read as other numbers). */
export function marginFor(ctx, height, yr, base = MARGIN) {
  ctx.save();
  ctx.font = FONT;
  const labels = yTicks(yr, Math.max(1, height - base.top - base.bottom));
  const widest = Math.max(0, ...labels.map(([, label]) => ctx.measureText(label).width));
  ctx.restore();
  // The labels end 7 px before the frame; the rotated axis name takes the 22 px at the edge
  // (AXIS_NAME_X, a 13 px font, plus air).
  return { ...base, left: Math.max(base.left, Math.ceil(widest) + 7 + 24) };
}

/** Where the rotated y axis name is centred, CSS px from the canvas's left edge. */
const AXIS_NAME_X = 12;

/** The frame, ticks and labels around `area` for ranges xr = [x0, x1], yr = [y0, y1]; a label
 * that names a sweep parameter is written as the paper's symbol. */
export function drawAxes(ctx, area, xr, yr, xlabel, ylabel) {
  xlabel = symbol(xlabel);
  ylabel = symbol(ylabel);
  ctx.save();
  ctx.strokeStyle = AXIS;
  ctx.fillStyle = AXIS;
  ctx.lineWidth = 1;
  ctx.font = FONT;
  ctx.strokeRect(area.left - 0.5, area.top - 0.5, area.width + 1, area.height + 1);
  // Every label's box (CSS px: text, left, top, right, bottom, kind), measured as drawn, for
  // the canvas's data-labels: a test checks that none is clipped or overlaps another.
  const boxes = [];
  const canvasWidth = ctx.canvas.clientWidth || area.left + area.width;
  ctx.textAlign = 'left';
  ctx.textBaseline = 'top';
  const sx = area.width / (xr[1] - xr[0]);
  for (const t of ticks(xr[0], xr[1], Math.max(2, Math.floor(area.width / 90)))) {
    const x = area.left + (t - xr[0]) * sx;
    ctx.beginPath();
    ctx.moveTo(x, area.top + area.height);
    ctx.lineTo(x, area.top + area.height + 5);
    ctx.stroke();
    // Centred under its tick, but moved inside the canvas at either end.
    const label = fmt(t, xr[1] - xr[0]);
    const w = ctx.measureText(label).width;
    const left = Math.max(1, Math.min(canvasWidth - 1 - w, x - w / 2));
    ctx.fillText(label, left, area.top + area.height + 7);
    boxes.push([label, left, area.top + area.height + 7, left + w, area.top + area.height + 20, 'x']);
  }
  ctx.textAlign = 'right';
  ctx.textBaseline = 'middle';
  const sy = area.height / (yr[1] - yr[0]);
  for (const [t, label] of yTicks(yr, area.height)) {
    const y = area.top + area.height - (t - yr[0]) * sy;
    ctx.beginPath();
    ctx.moveTo(area.left - 5, y);
    ctx.lineTo(area.left, y);
    ctx.stroke();
    ctx.fillText(label, area.left - 7, y);
    const w = ctx.measureText(label).width;
    boxes.push([label, area.left - 7 - w, y - 7, area.left - 7, y + 7, 'y']);
  }
  ctx.textAlign = 'center';
  ctx.textBaseline = 'bottom';
  ctx.font = 'italic 13px serif';
  const xw = ctx.measureText(xlabel).width;
  ctx.fillText(xlabel, area.left + area.width / 2, area.top + area.height + 38);
  boxes.push([xlabel, area.left + area.width / 2 - xw / 2, area.top + area.height + 25,
    area.left + area.width / 2 + xw / 2, area.top + area.height + 38, 'xname']);
  const yw = ctx.measureText(ylabel).width;
  ctx.save();
  ctx.translate(AXIS_NAME_X, area.top + area.height / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = 'middle';
  ctx.fillText(ylabel, 0, 0);
  ctx.restore();
  boxes.push([ylabel, AXIS_NAME_X - 7, area.top + area.height / 2 - yw / 2,
    AXIS_NAME_X + 7, area.top + area.height / 2 + yw / 2, 'yname']);
  ctx.canvas.dataset.labels = JSON.stringify(boxes.map((b) => b.map((v) => (typeof v === 'number' ? Math.round(v * 10) / 10 : v))));
  ctx.restore();
}

function extent(v) {
  let min = Infinity, max = -Infinity;
  for (const x of v) {
    if (x < min) min = x;
    if (x > max) max = x;
  }
  return [min, max];
}

/**
 * A line or scatter plot of (xs, ys) on `canvas`. opts: mode 'line' | 'points', xlabel,
 * ylabel, colour, xrange, yrange, labels [{x, y, text}] (drawn at data coordinates).
 */
export function plotXY(canvas, xs, ys, opts = {}) {
  const { ctx, width, height } = fitCanvas(canvas);
  ctx.fillStyle = BACKGROUND;
  ctx.fillRect(0, 0, width, height);
  const xr = opts.xrange || padded(...extent(xs));
  const yr = opts.yrange || padded(...extent(ys));
  const area = plotArea(width, height, marginFor(ctx, height, yr));
  const sx = area.width / (xr[1] - xr[0]);
  const sy = area.height / (yr[1] - yr[0]);
  const X = (v) => area.left + (v - xr[0]) * sx;
  const Y = (v) => area.top + area.height - (v - yr[0]) * sy;
  ctx.save();
  ctx.beginPath();
  ctx.rect(area.left, area.top, area.width, area.height);
  ctx.clip();
  ctx.strokeStyle = ctx.fillStyle = opts.colour || '#1f5fbf';
  if (opts.mode === 'points') {
    const r = opts.radius || 1.6;
    for (let i = 0; i < xs.length; i++) {
      ctx.fillRect(X(xs[i]) - r, Y(ys[i]) - r, 2 * r, 2 * r);
    }
  } else {
    ctx.lineWidth = 0.8;
    ctx.beginPath();
    for (let i = 0; i < xs.length; i++) {
      if (i === 0) ctx.moveTo(X(xs[i]), Y(ys[i]));
      else ctx.lineTo(X(xs[i]), Y(ys[i]));
    }
    ctx.stroke();
  }
  ctx.restore();
  if (opts.labels) {
    ctx.save();
    ctx.font = FONT;
    ctx.fillStyle = '#b2182b';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    for (const l of opts.labels) {
      const x = X(l.x);
      const y = Math.max(area.top + 12, Y(l.y) - 3);
      ctx.fillText(l.text, x, y);
    }
    ctx.restore();
  }
  drawAxes(ctx, area, xr, yr, opts.xlabel || '', opts.ylabel || '');
  canvas.dataset.plot = [area.left, area.top, area.width, area.height].join(',');
}
