// The API reference (GET /api/docs): every operation of openapi.yaml, read from the server's
// own /api/openapi.json, so that the page describes the binary that serves it and needs
// nothing from outside. Like the dashboard it builds every element with h() (dom.js): the
// document's text goes in as text nodes, never as markup, under the same strict policy.
//
// For each operation: method, path, access class (`x-access`, who may call it), summary and
// description, parameters (the path's and the operation's), the request body's schema, and
// every response with its schema and, for errors, the codes its description names. Schemas
// are drawn as a tree of their properties; a `$ref` is a link to the schema's own section at
// the end of the page, so that a recursive or shared schema is drawn once.

import { h } from './dom.js';

const METHODS = ['get', 'put', 'post', 'delete', 'patch', 'head', 'options', 'trace'];
const main = document.getElementById('reference');

/** The name a `$ref` points at (`#/components/schemas/Job` -> Job), and the node itself. */
function deref(doc, node) {
  let name = null;
  for (let i = 0; node && node.$ref && i < 16; i++) {
    name = node.$ref.split('/').pop();
    let target = doc;
    for (const part of node.$ref.replace(/^#\//, '').split('/')) target = target ? target[part] : undefined;
    node = target;
  }
  return { node: node || {}, name };
}

const schemaId = (name) => `schema-${name}`;
const opId = (method, path, op) => `op-${op.operationId || `${method}-${path}`.replace(/[^A-Za-z0-9_-]/g, '_')}`;

/** A one-line summary of a schema's type: `Job`, `array of Point`, `string (one of a, b)`. */
function typeOf(doc, schema) {
  if (!schema) return ['any'];
  if (schema.$ref) {
    const name = schema.$ref.split('/').pop();
    return [h('a', { href: `#${schemaId(name)}` }, name)];
  }
  const out = [];
  for (const key of ['oneOf', 'anyOf', 'allOf']) {
    if (Array.isArray(schema[key])) {
      const parts = schema[key].map((s) => typeOf(doc, s));
      out.push(key === 'allOf' ? 'all of ' : 'one of ');
      parts.forEach((p, i) => out.push(i ? ', ' : '', ...p));
    }
  }
  if (schema.type === 'array') out.push('array of ', ...typeOf(doc, schema.items));
  else if (schema.type) out.push(schema.type);
  if (schema.format) out.push(` (${schema.format})`);
  if (Array.isArray(schema.enum)) out.push(` (one of ${schema.enum.map((v) => JSON.stringify(v)).join(', ')})`);
  const bounds = [];
  if (schema.minimum !== undefined) bounds.push(`>= ${schema.minimum}`);
  if (schema.exclusiveMinimum !== undefined && typeof schema.exclusiveMinimum !== 'boolean') bounds.push(`> ${schema.exclusiveMinimum}`);
  if (schema.maximum !== undefined) bounds.push(`<= ${schema.maximum}`);
  if (schema.minLength !== undefined) bounds.push(`length >= ${schema.minLength}`);
  if (schema.maxLength !== undefined) bounds.push(`length <= ${schema.maxLength}`);
  if (schema.maxItems !== undefined) bounds.push(`at most ${schema.maxItems} items`);
  if (bounds.length) out.push(` [${bounds.join(', ')}]`);
  if (schema.nullable) out.push(' or null');
  if (schema.default !== undefined) out.push(`, default ${JSON.stringify(schema.default)}`);
  return out.length ? out : ['any'];
}

/** A schema as a tree: its type line, its description, and each property below it. */
function schemaTree(doc, schema, depth = 0) {
  const li = [];
  const s = schema || {};
  if (!s.$ref && s.properties && depth < 4) {
    const required = new Set(s.required || []);
    for (const [name, prop] of Object.entries(s.properties)) {
      li.push(h('li', {},
        h('code', {}, name), required.has(name) ? ' (required)' : '', ': ', ...typeOf(doc, prop),
        prop.description ? h('div', { class: 'muted prose' }, prop.description.trim()) : null,
        prop.$ref ? null : schemaTree(doc, prop.type === 'array' ? prop.items : prop, depth + 1)));
    }
  }
  if (!s.$ref && s.additionalProperties && typeof s.additionalProperties === 'object') {
    li.push(h('li', {}, h('code', {}, '*'), ': ', ...typeOf(doc, s.additionalProperties)));
  }
  for (const key of ['oneOf', 'anyOf', 'allOf']) {
    if (!s.$ref && Array.isArray(s[key]) && depth < 4) {
      s[key].forEach((alt, i) => {
        if (alt.$ref || !alt.properties) return;
        li.push(h('li', {}, `${key} ${i + 1}:`, schemaTree(doc, alt, depth + 1)));
      });
    }
  }
  return li.length ? h('ul', { class: 'schema' }, li) : null;
}

/** A block for a content map (`{"application/json": {schema}}`): each type with its schema. */
function content(doc, map) {
  if (!map) return null;
  return Object.entries(map).map(([type, media]) =>
    h('div', { class: 'content' },
      h('code', {}, type), ': ', ...typeOf(doc, media.schema),
      media.schema && !media.schema.$ref ? schemaTree(doc, media.schema.type === 'array' ? media.schema.items : media.schema) : null));
}

/** The error codes a response's description names (`not_a_basins_job`, `out_of_range`). */
function codesIn(text) {
  const codes = new Set();
  for (const m of (text || '').matchAll(/`([a-z][a-z0-9]*(?:_[a-z0-9]+)+|[a-z]+_[a-z]+)`/g)) codes.add(m[1]);
  return [...codes];
}

function parametersTable(doc, params) {
  if (!params.length) return null;
  return h('table', { class: 'ref params' },
    h('thead', {}, h('tr', {}, ['name', 'in', 'required', 'type', 'description'].map((c) => h('th', {}, c)))),
    h('tbody', {}, params.map((p) =>
      h('tr', { dataset: { param: p.name || '' } },
        h('td', {}, h('code', {}, p.name || '')),
        h('td', {}, p.in || ''),
        h('td', {}, p.required ? 'yes' : 'no'),
        h('td', {}, ...typeOf(doc, p.schema)),
        h('td', { class: 'prose' }, (p.description || '').trim())))));
}

function responsesTable(doc, responses) {
  const rows = Object.entries(responses || {}).sort(([a], [b]) => String(a).localeCompare(String(b)));
  return h('table', { class: 'ref responses' },
    h('thead', {}, h('tr', {}, ['status', 'description', 'body'].map((c) => h('th', {}, c)))),
    h('tbody', {}, rows.map(([status, raw]) => {
      const { node, name } = deref(doc, raw);
      const codes = Number(status) >= 400 ? codesIn(node.description) : [];
      return h('tr', { dataset: { status } },
        h('td', {}, h('code', {}, status)),
        h('td', {},
          h('div', { class: 'prose' }, (node.description || '').trim()),
          codes.length ? h('div', { class: 'codes' }, 'codes: ', codes.map((c, i) => [i ? ', ' : '', h('code', {}, c)])) : null,
          name ? h('div', { class: 'muted' }, `(${name})`) : null),
        h('td', {}, content(doc, node.content)));
    })));
}

function operation(doc, path, method, op, pathParams) {
  const params = [...pathParams, ...(op.parameters || [])].map((p) => deref(doc, p).node);
  const body = op.requestBody ? deref(doc, op.requestBody).node : null;
  return h('section', { class: 'op', id: opId(method, path, op), dataset: { operation: `${method.toUpperCase()} ${path}`, access: op['x-access'] || '' } },
    h('h2', {}, h('span', { class: 'method' }, method.toUpperCase()), ' ', path,
      h('span', { class: 'access', title: 'x-access: who may call it' }, op['x-access'] || 'admin (none given)')),
    op.summary ? h('p', {}, op.summary) : null,
    op.description ? h('div', { class: 'prose' }, op.description.trim()) : null,
    params.length ? [h('h3', {}, 'Parameters'), parametersTable(doc, params)] : null,
    body ? [h('h3', {}, 'Request body', body.required ? ' (required)' : ''),
      body.description ? h('div', { class: 'prose' }, body.description.trim()) : null,
      content(doc, body.content)] : null,
    h('h3', {}, 'Responses'), responsesTable(doc, op.responses));
}

function render(doc) {
  const ops = [];
  for (const [path, item] of Object.entries(doc.paths || {})) {
    for (const method of METHODS) if (item[method]) ops.push([path, method, item[method], item.parameters || []]);
  }
  const info = doc.info || {};
  const schemas = Object.entries((doc.components || {}).schemas || {});
  // h() flattens the arrays of operations and schemas (replaceChildren would not).
  main.replaceChildren(h('div', { class: 'reference' },
    h('h1', {}, `${info.title || 'API'} ${info.version || ''}`.trim(), ' ', h('span', { class: 'muted' }, `OpenAPI ${doc.openapi || ''}`)),
    info.description ? h('div', { class: 'prose' }, info.description.trim()) : null,
    h('h2', {}, `Operations (${ops.length})`),
    h('ul', { class: 'ref-toc' }, ops.map(([path, method, op]) =>
      h('li', {}, h('a', { href: `#${opId(method, path, op)}` }, h('span', { class: 'method' }, method.toUpperCase()), ' ', path),
        op.summary ? h('span', { class: 'muted' }, ` ${op.summary}`) : null))),
    ops.map(([path, method, op, pathParams]) => operation(doc, path, method, op, pathParams)),
    h('h2', {}, `Schemas (${schemas.length})`),
    schemas.map(([name, s]) => h('section', { class: 'op schema-def', id: schemaId(name) },
      h('h2', {}, name, ' ', h('span', { class: 'muted' }, ...typeOf(doc, s))),
      s.description ? h('div', { class: 'prose' }, s.description.trim()) : null,
      schemaTree(doc, s)))));
  main.dataset.operations = String(ops.length);
  // A link to an operation (`/api/docs#op-createJob`) scrolls to it once it exists.
  if (location.hash) document.getElementById(decodeURIComponent(location.hash.slice(1)))?.scrollIntoView();
}

load();

async function load() {
  try {
    const r = await fetch('/api/openapi.json');
    if (!r.ok) throw new Error(`GET /api/openapi.json answered ${r.status}`);
    render(await r.json());
  } catch (e) {
    main.replaceChildren(h('p', { class: 'error', id: 'reference-error' }, String(e.message || e)));
  }
}
