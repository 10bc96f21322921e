// Every route of docs/openapi.json called on a running daemon (run by openapi.sh):
//   node openapi.js ACTIOND SCENE.rgbd TMP_DIR SOURCE_DIR
// The daemon plays a short recording (--fast, auth on) to its end; then every path of the document
// is called with the token (and the /api/v1 ones without it: 401), and each answer must have a
// documented status and a body that validates against that status's schema (JSON: the schema,
// PNG: the signature, text: not empty). The WebSocket stream (subprotocol bearer auth) must switch
// protocols and deliver events that validate against Event. The document served at
// /api/v1/openapi.json must be docs/openapi.json. The validator handles the subset of JSON Schema
// the document uses ($ref, type with null, enum, required, properties, additionalProperties,
// items, minItems, maxItems, minimum, maximum); it is checked to refuse bad values first.
'use strict';
const fs = require('fs');
const path = require('path');
const WebSocket = require('ws');
const { startDaemon, waitForEnd, sleep } = require('./daemon_process');

const [actiond, scene, tmp, sourceDir] = process.argv.slice(2);
const docText = fs.readFileSync(path.join(sourceDir, 'docs/openapi.json'), 'utf8');
const doc = JSON.parse(docText);
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); return ok; };

function resolveRef(ref) {
  if (!ref.startsWith('#/')) throw new Error('only local $ref: ' + ref);
  return ref.slice(2).split('/').reduce((o, k) => o[k], doc);
}

function isType(t, v) {
  switch (t) {
    case 'null': return v === null;
    case 'boolean': return typeof v === 'boolean';
    case 'integer': return Number.isInteger(v);
    case 'number': return typeof v === 'number' && Number.isFinite(v);
    case 'string': return typeof v === 'string';
    case 'array': return Array.isArray(v);
    case 'object': return v !== null && typeof v === 'object' && !Array.isArray(v);
    default: throw new Error('unknown type ' + t);
  }
}

function validate(schema, v, where, errs) {
  if (schema.$ref) return validate(resolveRef(schema.$ref), v, where, errs);
  if (schema.type !== undefined) {
    const types = [].concat(schema.type);
    if (!types.some((t) => isType(t, v))) {
      errs.push(`${where}: expected ${types.join(' | ')}, got ${JSON.stringify(v)}`.slice(0, 200));
      return errs;
    }
  }
  if (schema.enum && !schema.enum.includes(v)) errs.push(`${where}: ${JSON.stringify(v)} is not one of ${schema.enum.join(', ')}`);
  if (typeof v === 'number') {
    if (schema.minimum !== undefined && v < schema.minimum) errs.push(`${where}: ${v} < minimum ${schema.minimum}`);
    if (schema.maximum !== undefined && v > schema.maximum) errs.push(`${where}: ${v} > maximum ${schema.maximum}`);
  }
  if (Array.isArray(v)) {
    if (schema.minItems !== undefined && v.length < schema.minItems) errs.push(`${where}: fewer than ${schema.minItems} items`);
    if (schema.maxItems !== undefined && v.length > schema.maxItems) errs.push(`${where}: more than ${schema.maxItems} items`);
    if (schema.items) v.forEach((x, i) => validate(schema.items, x, `${where}[${i}]`, errs));
  } else if (isType('object', v)) {
    for (const k of schema.required || []) if (!(k in v)) errs.push(`${where}: missing required '${k}'`);
    const props = schema.properties || {};
    for (const [k, x] of Object.entries(v)) {
      if (props[k]) validate(props[k], x, `${where}.${k}`, errs);
      else if (schema.additionalProperties === false) errs.push(`${where}: unexpected property '${k}'`);
      else if (typeof schema.additionalProperties === 'object') validate(schema.additionalProperties, x, `${where}.${k}`, errs);
    }
  }
  return errs;
}

// The validator must be able to fail: known-bad values are refused.
function selfTest() {
  const ev = { $ref: '#/components/schemas/Event' };
  const good = { id: 1, type: 'track_new', track: 2, action: null, confidence: 1, start_time: 1, end_time: null, position: [0, 1, 2] };
  check(validate(ev, good, 'good', []).length === 0, 'validator: refuses a good event: ' + validate(ev, good, 'good', []).join('; '));
  for (const bad of [{ ...good, id: 'x' }, { ...good, type: 'sneeze' }, { ...good, position: [0, 1] },
    { ...good, confidence: 2 }, (({ track, ...rest }) => rest)(good), { ...good, end_time: 'soon' }]) {
    check(validate(ev, bad, 'bad', []).length > 0, 'validator: accepts a bad event ' + JSON.stringify(bad));
  }
}

// The answer `r` to `method path` against the document's responses of that operation.
function checkResponse(label, op, r) {
  const spec = op.responses[String(r.status)];
  if (!check(spec, `${label}: status ${r.status} is not documented (${Object.keys(op.responses).join(', ')}): ${r.body.toString().slice(0, 200)}`)) return;
  const content = spec.content || {};
  const type = (r.headers['content-type'] || '').split(';')[0].trim();
  if (Object.keys(content).length === 0) return;
  if (!check(content[type], `${label}: content type '${type}' is not documented for ${r.status} (${Object.keys(content).join(', ')})`)) return;
  if (type === 'application/json') {
    if (!check(r.json !== null, `${label}: not JSON`)) return;
    const errs = validate(content[type].schema, r.json, label, []);
    check(errs.length === 0, errs.slice(0, 8).join('\n  '));
  } else if (type === 'image/png') {
    check(r.body.subarray(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a])), `${label}: not a PNG`);
  } else {
    check(r.body.length > 0, `${label}: empty body`);
  }
  return r;
}

function openStream(daemon, messages) {
  return new Promise((resolve) => {
    const ws = new WebSocket(`ws://127.0.0.1:${daemon.port}/api/v1/stream`, ['actiond.v1', 'bearer.' + daemon.token]);
    ws.on('open', () => resolve(ws));
    ws.on('message', (m) => messages.push(m.toString()));
    ws.on('error', (e) => { check(false, '/api/v1/stream: ' + e.message); resolve(null); });
  });
}

async function main() {
  selfTest();
  const daemon = await startDaemon(actiond, scene, tmp, { fast: false });
  let summary = '';
  try {
    const messages = [];
    const ws = await openStream(daemon, messages);
    check(ws && ws.protocol === 'actiond.v1', `/api/v1/stream: the server chose subprotocol '${ws && ws.protocol}', expected actiond.v1`);
    await waitForEnd(daemon, 240);
    await sleep(300);
    if (ws) ws.close();
    const eventSchema = { $ref: '#/components/schemas/Event' };
    check(messages.length > 0, '/api/v1/stream: no event arrived');
    messages.forEach((m, i) => {
      const errs = validate(eventSchema, JSON.parse(m), `stream[${i}]`, []);
      check(errs.length === 0, errs.join('\n  '));
    });

    const all = (await daemon.get('/api/v1/events?limit=1000')).json;
    const withSnapshot = all.events.find((e) => e.snapshot);
    check(withSnapshot, 'no event with a snapshot (action_started) in the recording');
    const snapshotId = withSnapshot ? withSnapshot.id : 1;
    const calls = [];
    for (const [route, item] of Object.entries(doc.paths)) {
      const op = item.get;
      check(op && Object.keys(item).length === 1, `${route}: only GET is documented (the API is read-only)`);
      const target = route.replace('{id}', String(snapshotId));
      const isPublic = Array.isArray(op.security) && op.security.length === 0;
      calls.push([route, op, target, true]);
      if (!isPublic) calls.push([route, op, target, false]);
    }
    const events = doc.paths['/api/v1/events'].get;
    calls.push(['/api/v1/events', events, '/api/v1/events?limit=3&order=asc&type=action_started,track_new', true]);
    calls.push(['/api/v1/events', events, '/api/v1/events?limit=0', true]);
    const snap = doc.paths['/api/v1/events/{id}/snapshot.png'].get;
    calls.push(['/api/v1/events/{id}/snapshot.png', snap, '/api/v1/events/999999/snapshot.png', true]);
    const statuses = {};
    for (const [route, op, target, withToken] of calls) {
      const r = await daemon.get(target, withToken);
      const label = `GET ${target}${withToken ? '' : ' (no token)'}`;
      statuses[label] = r.status;
      checkResponse(label, op, r);
      if (!withToken) check(r.status === 401, `${label}: ${r.status}, expected 401`);
      else if (route === '/api/v1/stream') check(r.status === 426, `${label}: ${r.status}, expected 426 without an upgrade`);
      else if (target.includes('999999') || target.endsWith('limit=0')) check(r.status >= 400, `${label}: ${r.status}, expected an error`);
      else check(r.status === 200, `${label}: ${r.status}, expected 200`);
      if (route === '/api/v1/openapi.json' && r.status === 200) check(r.body.toString() === docText, 'the served document is not docs/openapi.json');
    }
    summary = `${calls.length} calls on ${Object.keys(doc.paths).length} paths, ${messages.length} stream events, ${all.count} stored events`;
    console.log('openapi:', JSON.stringify(statuses));
  } finally {
    const exit = await daemon.stop();
    check(exit && exit.code === 0, `actiond did not exit 0 on SIGTERM: ${JSON.stringify(exit)}\n${daemon.stderr().slice(-2000)}`);
  }
  if (failures.length) {
    console.log('openapi: FAILED\n- ' + failures.join('\n- '));
    process.exit(1);
  }
  console.log('openapi: ok,', summary);
}

main().catch((e) => { console.log('openapi: error', e.stack); process.exit(1); });
