// Regime colours, shared by the diagram, the maps and their legends. One home for them: the
// server's figures' palette (rotorsweep_plot::palette), served at /assets/palette.js, so
// that a regime looks the same on every view and in every downloaded figure.

import { CLASSES } from './palette.js'; // refs: not a file (the server generates it)

export const REGIME = { PERIODIC: 0, QUASI: 1, CHAOTIC: 2, DIVERGED: 3 };

const BY_KEY = new Map(CLASSES.map((c) => [c.key, c]));
const LAST_PERIOD = CLASSES.filter((c) => c.key[0] === 'p').length;

/** The palette's classes, in legend (and draw rank) order. */
export const REGIME_CLASSES = CLASSES;

/** The regime's key: 'p1'..'p16', 'quasi', 'chaotic', 'diverged'. */
export function regimeKey(regime, period) {
  if (regime === REGIME.PERIODIC) return 'p' + Math.max(1, Math.min(LAST_PERIOD, period));
  return ['p', 'quasi', 'chaotic', 'diverged'][regime];
}

export function regimeLabel(key) {
  const c = BY_KEY.get(key);
  return c ? c.label : key;
}

export function regimeColour(key) {
  const c = BY_KEY.get(key);
  return c ? c.colour : '#000000';
}

/** 'dot' or 'plus' (the periods that share a colour with the period eight below). */
export function regimeMarker(key) {
  const c = BY_KEY.get(key);
  return c ? c.marker : 'dot';
}

/** A CSS colour as a little-endian RGBA word for a Uint32Array view of ImageData. */
export function rgbaWord(css) {
  const v = parseInt(css.slice(1), 16);
  const r = (v >> 16) & 255, g = (v >> 8) & 255, b = v & 255;
  return ((255 << 24) | (b << 16) | (g << 8) | r) >>> 0;
}

/**
 * Sorting legend entries, and the draw rank: where classes share a pixel the highest is
 * drawn (the figures' rule). Periods in order, then quasi-periodic, chaotic, diverged.
 */
export function regimeOrder(key) {
  const c = BY_KEY.get(key);
  return c ? c.rank : 0;
}
