// Building the page from data without markup. Every view builds its elements with h(), and
// every value that came from the address, a user or the server goes in as a text node or a
// property, never through innerHTML: a job named `<img src=x onerror=...>` is shown as those
// characters. (The Content-Security-Policy the server sends would also refuse to run such a
// handler; this is the first line, that one the second.)

/**
 * A new element: `tag`, then `props`, then its children.
 *
 * props: `class` (className), `dataset` (an object copied into data-*), `on` (an object of
 * event listeners), `style` is refused (set element.style from script instead: the policy
 * forbids style attributes); any other key that the element has as a property is set as
 * that property (id, href, type, hidden, disabled, value, textContent...), anything else as
 * an attribute. A null, undefined or false value is skipped.
 *
 * children: elements, or anything else, which becomes a text node (strings, numbers); null,
 * undefined and false are skipped, arrays are flattened.
 */
export function h(tag, props = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(props || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k === 'class') el.className = v;
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k === 'on') for (const [type, f] of Object.entries(v)) el.addEventListener(type, f);
    else if (k === 'style' || k === 'innerHTML' || k === 'outerHTML') throw new Error('h(): no ' + k);
    else if (k in el) el[k] = v;
    else el.setAttribute(k, v === true ? '' : String(v));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else if (c instanceof Node) el.append(c);
    else el.append(document.createTextNode(String(c)));
  }
}

/** An in-page link (moved to with the History API): `<a href data-link>`. */
export function link(href, text, props = {}) {
  return h('a', { ...props, href, dataset: { ...(props.dataset || {}), link: '' } }, text);
}

/** A definition list's children: a dt and a dd (as text, its key in data-fact) per [key, value]. */
export function facts(rows) {
  return rows.flatMap(([k, v]) => [h('dt', {}, k), h('dd', { dataset: { fact: k } }, v)]);
}

/** A non-breaking space: what an empty readout line holds, so that it keeps its height. */
export const NBSP = '\u00a0';

/** The tab's title: what the view shows, then the service (each view sets its own). */
export function setTitle(what) {
  document.title = what ? `${what} · rotorsweep` : 'rotorsweep';
}
