// Regime colours, shared by the diagram, the maps and their legends. One home for them: a
// regime looks the same on every view.

export const REGIME = { PERIODIC: 0, QUASI: 1, CHAOTIC: 2, DIVERGED: 3 };

// Periods 1..16: distinct hues for the common low periods, a neutral for the rest.
const PERIOD_COLOURS = [
  null, '#1f5fbf', '#1a9850', '#8c6d1f', '#e08214', '#35978f', '#c51b7d', '#7570b3', '#e7298a',
];

/** The regime's key: 'p1'..'p16', 'quasi', 'chaotic', 'diverged'. */
export function regimeKey(regime, period) {
  if (regime === REGIME.PERIODIC) return 'p' + period;
  return ['p', 'quasi', 'chaotic', 'diverged'][regime];
}

export function regimeLabel(key) {
  if (key[0] === 'p' && key !== 'p') return 'period-' + key.slice(1);
  return { quasi: 'quasi-periodic', chaotic: 'chaotic', diverged: 'diverged' }[key] || key;
}

export function regimeColour(key) {
  if (key === 'quasi') return '#6a3d9a';
  if (key === 'chaotic') return '#d7191c';
  if (key === 'diverged') return '#808080';
  const p = Number(key.slice(1));
  return PERIOD_COLOURS[p] || '#4d4d4d';
}

/** A CSS colour as a little-endian RGBA word for a Uint32Array view of ImageData. */
export function rgbaWord(css) {
  const v = parseInt(css.slice(1), 16);
  const r = (v >> 16) & 255, g = (v >> 8) & 255, b = v & 255;
  return ((255 << 24) | (b << 16) | (g << 8) | r) >>> 0;
}

/** Sorting legend entries: periods in order, then quasi-periodic, chaotic, diverged. */
export function regimeOrder(key) {
  if (key[0] === 'p') return Number(key.slice(1));
  return { quasi: 100, chaotic: 101, diverged: 102 }[key];
}
