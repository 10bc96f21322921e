// A real WebSocket client (node's `ws`, Debian package node-ws) against `actiond-bench service
// serve`: handshake, event messages and their shape, the ?action= filter, ping/pong, and the
// server's 1009 close for an oversized client message. Exits 0 when every check passed.
'use strict';
const WebSocket = require('ws');
const port = process.argv[2];
const base = `ws://127.0.0.1:${port}/api/v1/stream`;
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); };
const timer = setTimeout(() => { console.error('timeout'); finish(); }, 15000);

function collect(url, n) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url);
    const msgs = [];
    ws.on('error', reject);
    ws.on('message', (data, isBinary) => {
      check(!isBinary, 'messages are text');
      msgs.push(JSON.parse(data.toString()));
      if (msgs.length === n) { ws.close(1000); resolve(msgs); }
    });
  });
}

function pingPong() {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(base);
    ws.on('error', reject);
    ws.on('open', () => ws.ping(Buffer.from('hello')));
    ws.on('pong', (data) => { check(data.toString() === 'hello', 'pong echoes the ping payload'); ws.close(); resolve(); });
  });
}

function oversized() {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(base);
    ws.on('error', () => {});
    ws.on('open', () => ws.send('x'.repeat(200000)));
    ws.on('close', (code) => resolve(code));
    setTimeout(() => reject(new Error('no close after an oversized message')), 5000);
  });
}

async function main() {
  const all = await collect(base, 20);
  const types = new Set(['track_new', 'track_lost', 'action_started', 'action_ended']);
  for (const m of all) {
    check(types.has(m.type), `type ${m.type}`);
    check(Number.isInteger(m.id) && m.id > 0, 'id is a positive integer');
    check(Number.isInteger(m.track), 'track is an integer');
    check(typeof m.confidence === 'number', 'confidence is a number');
    check(typeof m.start_time === 'number', 'start_time is a number');
    check(m.end_time === null || typeof m.end_time === 'number', 'end_time is a number or null');
    check(Array.isArray(m.position) && m.position.length === 3, 'position is [x, y, z]');
  }
  for (let i = 1; i < all.length; ++i) check(all[i].id > all[i - 1].id, 'ids increase');
  const walking = await collect(`${base}?action=walking,pointing`, 5);
  check(walking.every((m) => m.action === 'walking' || m.action === 'pointing'), 'the action filter holds');
  await pingPong();
  const code = await oversized();
  check(code === 1009, `oversized message closes with 1009 (got ${code})`);
}

function finish() {
  clearTimeout(timer);
  if (failures.length) { console.error('FAILED:\n  ' + failures.join('\n  ')); process.exit(1); }
  console.log('service_ws.js: all checks passed');
  process.exit(0);
}

main().then(finish, (e) => { failures.push(String(e)); finish(); });
