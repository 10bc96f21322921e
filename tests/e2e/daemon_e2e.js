// End to end through the real daemon (run by daemon_e2e.sh): node daemon_e2e.js ACTIOND DATA_DIR TMP_DIR
// DATA_DIR holds scene.rgbd and the manifest.json that actiond-synth wrote (per-person truth
// segments, in delivered frame indices). The daemon runs with --fast (no pacing) and
// --print frames (its frame lines give the stream time of each frame index, to put event times
// on the truth's frame axis).
//
// What must hold (a failure lists every broken check):
// - REST and WebSocket agree: every message of a real `ws` client equals the stored event of the
//   same id (GET /api/v1/events), ids increase, and from the client's first message on it misses
//   none; a second client filtered by ?type= gets exactly the matching events. The daemon's stdout
//   event lines are the same objects. Paging (cursor), order, ?track=, ?type=, ?since=/?until=
//   answer what filtering the full list gives.
// - Against the truth (the continuous recogniser is still weak, so these are loose and the
//   measured figures are printed): at every track_new, and in every GET /api/v1/tracks sample,
//   no more tracks are alive than true people present (no phantom person); at least one track;
//   >= 90 % of the reported positions are plausible (0.2..1.6 m above the floor, within 10 m);
//   every action_started is closed by an action_ended; >= 30 % of the action_ended events
//   overlap (within 0.5 s) a true segment of the same action of some person. The recording has
//   no truth positions beyond per-pixel instance ids, so track positions are only checked for
//   plausibility, and tracks are not matched to persons (the overlap counts any person).
// - Webhooks: the receiver is down when the first events are committed (>= 1 failed attempt is
//   counted), then comes up on the same port and gets a delivery for every stored event, each
//   with a Standard Webhooks signature that verifies with the secret from the config, a body
//   whose data is the stored event, in event order (repeats allowed: at-least-once, same id).
// - /health, /config (the secret redacted), /metrics (frames, no dropped frame), no tracks after
//   the end; SIGTERM: exit 0 with a summary line counting every frame and event.
'use strict';
const { spawn } = require('child_process');
const crypto = require('crypto');
const fs = require('fs');
const http = require('http');
const path = require('path');
const WebSocket = require('ws');

const [actiond, dataDir, tmp] = process.argv.slice(2);
const clip = JSON.parse(fs.readFileSync(path.join(dataDir, 'manifest.json'))).clips.find((c) => c.path === 'scene.rgbd');
const truth = clip.people;  // person id -> [{action, start_frame, end_frame}]
const nPeople = Object.keys(truth).length;
const secret = 'whsec_' + crypto.randomBytes(24).toString('base64');
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); return ok; };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const log = (...a) => console.log('daemon_e2e:', ...a);

function get(port, target) {
  return new Promise((resolve) => {
    const req = http.get({ host: '127.0.0.1', port, path: target, agent: false }, (res) => {
      let body = '';
      res.on('data', (d) => { body += d; });
      res.on('end', () => {
        let json = null;
        try { json = JSON.parse(body); } catch (e) { /* metrics are text */ }
        resolve({ status: res.statusCode, body, json });
      });
    });
    req.on('error', () => resolve({ status: 0, body: '', json: null }));
  });
}

function freePort() {
  return new Promise((resolve) => {
    const s = http.createServer();
    s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
  });
}

function metric(page, name) {
  page = page.replace(/\{name="[^"]*",?/g, '{').replace(/\{\}/g, '');  // the camera's label on every sample
  const m = page.match(new RegExp('^' + name.replace(/[{}"]/g, '\\$&') + ' ([0-9.e+-]+)$', 'm'));
  return m ? Number(m[1]) : NaN;
}

// The webhook receiver: verifies each delivery as a Standard Webhooks consumer would.
function startReceiver(port, deliveries) {
  const key = Buffer.from(secret.slice('whsec_'.length), 'base64');
  const server = http.createServer((req, res) => {
    let body = '';
    req.on('data', (d) => { body += d; });
    req.on('end', () => {
      const id = req.headers['webhook-id'], ts = req.headers['webhook-timestamp'];
      const sig = crypto.createHmac('sha256', key).update(`${id}.${ts}.${body}`).digest('base64');
      const offered = String(req.headers['webhook-signature'] || '').split(' ').map((s) => s.replace(/^v1,/, ''));
      deliveries.push({ id, ts: Number(ts), body, verified: offered.includes(sig), url: req.url, method: req.method });
      res.writeHead(200, { 'Content-Type': 'text/plain' });
      res.end('ok');
    });
  });
  return new Promise((resolve) => server.listen(port, '127.0.0.1', () => resolve(server)));
}

function openWs(url, msgs) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url);
    ws.on('message', (data, isBinary) => { check(!isBinary, 'messages are text'); msgs.push(JSON.parse(data.toString())); });
    ws.on('open', () => resolve(ws));
    ws.on('error', reject);
  });
}

async function allEvents(port, query, pageSize) {
  const out = [];
  for (let cursor = null; ;) {
    const r = await get(port, `/api/v1/events?order=asc&limit=${pageSize}${query}${cursor ? '&cursor=' + cursor : ''}`);
    if (!check(r.status === 200 && r.json, `GET /events${query}: ${r.status}`)) return out;
    out.push(...r.json.events);
    if (r.json.next_cursor === null) return out;
    cursor = r.json.next_cursor;
  }
}

let daemon = null;
process.on('exit', () => { if (daemon && daemon.exitCode === null) daemon.kill('SIGKILL'); });
const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);
const eventTime = (e) => (e.end_time === null ? e.start_time : e.end_time);

async function main() {
  const hookPort = await freePort();  // nobody listens there yet
  const cfg = path.join(tmp, 'actiond.toml');
  fs.writeFileSync(cfg, `[service]
listen = "127.0.0.1:0"

[[service.webhooks]]
name = "e2e"
url = "http://127.0.0.1:${hookPort}/hooks/actiond"
secret = "${secret}"
events = ["track_new", "track_lost", "action_started", "action_ended"]

[service.store]
path = "${path.join(tmp, 'events.db')}"

[service.webhook_delivery]
timeout_s = 2
max_attempts = 1000
backoff_initial_s = 0.2
backoff_max_s = 1.0
`);
  daemon = spawn(actiond, ['--config', cfg, '--input', path.join(dataDir, 'scene.rgbd'), '--fast', '--print', 'frames'],
                       { stdio: ['ignore', 'pipe', 'pipe'] });
  const frames = [], stdoutEvents = [];
  let summary = null, stderr = '', out = '';
  daemon.stdout.on('data', (d) => {
    out += d;
    let eol;
    while ((eol = out.indexOf('\n')) >= 0) {
      const j = JSON.parse(out.slice(0, eol));
      out = out.slice(eol + 1);
      if (j.type === 'frame') frames.push(j);
      else if (j.type === 'summary') summary = j;
      else stdoutEvents.push(j);
    }
  });
  daemon.stderr.on('data', (d) => { stderr += d; });
  const exited = new Promise((resolve) => daemon.on('exit', (code, signal) => resolve({ code, signal })));
  let port = 0;
  for (let i = 0; i < 600 && !port; ++i) {
    const m = stderr.match(/serving on \S+ \(port (\d+)\)/);
    if (m) port = Number(m[1]);
    else await sleep(50);
  }
  if (!port) throw new Error('the daemon did not start serving:\n' + stderr.slice(-3000));

  const wsMsgs = [], actionMsgs = [];
  const ws = await openWs(`ws://127.0.0.1:${port}/api/v1/stream`, wsMsgs);
  const wsActions = await openWs(`ws://127.0.0.1:${port}/api/v1/stream?type=action_started,action_ended`, actionMsgs);

  // While it plays: /tracks samples; the receiver comes up once a delivery has failed.
  const deliveries = [];
  let receiver = null, failedBeforeUp = 0, camera = '';
  const trackSamples = [];
  const t0 = Date.now();
  while (Date.now() - t0 < 180000) {
    const t = await get(port, '/api/v1/tracks');
    if (t.json) trackSamples.push(t.json.tracks);
    if (!receiver && wsMsgs.length >= 3) {
      failedBeforeUp = metric((await get(port, '/api/v1/metrics')).body, 'actiond_webhook_attempt_failures_total');
      if (failedBeforeUp >= 1) receiver = await startReceiver(hookPort, deliveries);
    }
    const h = await get(port, '/api/v1/health');
    camera = h.json ? h.json.camera : '';
    if (camera === 'ended' || camera === 'failed') break;
    await sleep(100);
  }
  if (!check(camera === 'ended', `the recording ended (camera: ${camera})`)) throw new Error('no end');
  if (!receiver) {
    failedBeforeUp = metric((await get(port, '/api/v1/metrics')).body, 'actiond_webhook_attempt_failures_total');
    receiver = await startReceiver(hookPort, deliveries);
  }
  await sleep(300);  // the last events (closed at the end of the input) reach the clients

  // REST: the stored events, paged, equal one big page; newest first by default.
  const events = await allEvents(port, '', 7);
  const big = await get(port, '/api/v1/events?order=asc&limit=1000');
  check(big.json && same(big.json.events, events), 'paging with cursors gives the same list as one page');
  const newest = await get(port, '/api/v1/events?limit=5');
  check(newest.json && same(newest.json.events, events.slice(-5).reverse()), 'newest first by default');
  const byId = new Map(events.map((e) => [e.id, e]));
  check(events.length > 0, 'events were stored');
  for (let i = 1; i < events.length; ++i) check(events[i].id > events[i - 1].id, 'stored ids increase');

  // WebSocket == REST.
  check(wsMsgs.length > 0, 'the WebSocket client got events');
  for (const m of wsMsgs) check(same(m, byId.get(m.id)), `WebSocket event ${m.id} equals the stored one`);
  for (let i = 1; i < wsMsgs.length; ++i) check(wsMsgs[i].id > wsMsgs[i - 1].id, 'WebSocket ids increase');
  const wsFirst = wsMsgs.length ? wsMsgs[0].id : Infinity;
  const wsIds = new Set(wsMsgs.map((m) => m.id));
  const missed = events.filter((e) => e.id >= wsFirst && !wsIds.has(e.id)).length;
  check(missed === 0, `the WebSocket client missed ${missed} events after its first`);
  const before = events.filter((e) => e.id < wsFirst).length;
  const wantActions = events.filter((e) => e.type.startsWith('action_') && e.id >= (actionMsgs[0] || { id: Infinity }).id);
  check(same(actionMsgs, wantActions), '?type=action_started,action_ended gets exactly those events');
  check(same(stdoutEvents, events), 'the stdout event lines are the stored events');
  ws.close(1000);
  wsActions.close(1000);

  // REST filters against filtering the full list.
  const tracks = [...new Set(events.filter((e) => e.type === 'track_new').map((e) => e.track))];
  if (tracks.length) {
    const tr = tracks[0];
    check(same(await allEvents(port, `&track=${tr}`, 1000), events.filter((e) => e.track === tr)), '?track= filter');
  }
  check(same(await allEvents(port, '&type=track_new', 1000), events.filter((e) => e.type === 'track_new')), '?type= filter');
  if (events.length >= 4) {
    const since = eventTime(events[1]), until = eventTime(events[events.length - 2]);
    const want = events.filter((e) => eventTime(e) >= since && eventTime(e) <= until);
    check(same(await allEvents(port, `&since=${since}&until=${until}`, 1000), want), '?since=&until= filter');
  }
  const health = await get(port, '/api/v1/health');
  check(health.status === 200 && health.json.camera === 'ended' && /scenes-dmm/.test(health.json.model), '/health after the end');
  const config = await get(port, '/api/v1/config');
  check(config.status === 200 && !config.body.includes(secret.slice(6)) && config.body.includes('<redacted>'),
        '/config redacts the webhook secret');
  const after = await get(port, '/api/v1/tracks');
  check(after.json && after.json.count === 0, 'no tracks once the input has ended');

  // Webhooks: every stored event delivered, signed, in order.
  for (let i = 0; i < 300 && new Set(deliveries.map((d) => d.id)).size < events.length; ++i) await sleep(100);
  const metrics = (await get(port, '/api/v1/metrics')).body;
  const firstSeen = [];
  for (const d of deliveries) if (!firstSeen.includes(d.id)) firstSeen.push(d.id);
  check(failedBeforeUp >= 1, 'a delivery failed while the receiver was down');
  check(same(firstSeen, events.map((e) => 'evt_' + e.id)), `a delivery for every stored event, in order (${firstSeen.length}/${events.length})`);
  let bad = 0;
  const now = Date.now() / 1000;
  for (const d of deliveries) {
    const body = JSON.parse(d.body);
    const ok = d.verified && d.method === 'POST' && d.url === '/hooks/actiond' && Math.abs(d.ts - now) < 300 &&
               same(body.data, byId.get(Number(d.id.slice(4)))) && body.type === body.data.type;
    bad += !ok;
  }
  check(bad === 0, `${bad} deliveries do not verify or do not carry the stored event`);
  check(metric(metrics, 'actiond_webhook_deliveries_total') >= events.length, 'delivered deliveries are counted');
  check(metric(metrics, 'actiond_frames_total') === clip.frames, `/metrics counts every frame (${metric(metrics, 'actiond_frames_total')})`);
  check(metric(metrics, 'actiond_dropped_frames_total') === 0, 'no frame dropped');

  // Truth. Event times are time_base + stream time; the end of the input closes the open tracks
  // at the last frame's stream time, which fixes time_base.
  const tLast = frames[frames.length - 1].t;
  const timeBase = Math.max(...events.map((e) => e.end_time || 0)) - tLast;
  const frameAt = (time) => {  // the delivered frame index at an event time
    const t = time - timeBase;
    let lo = 0, hi = frames.length - 1;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (frames[mid].t < t) lo = mid + 1; else hi = mid; }
    if (lo > 0 && Math.abs(frames[lo - 1].t - t) < Math.abs(frames[lo].t - t)) --lo;
    return frames[lo].frame;
  };
  const present = (f) => Object.values(truth).filter((segs) => segs.some((s) => s.start_frame <= f && f < s.end_frame)).length;
  const alive = new Map();  // track -> [first frame, last frame]
  for (const e of events) {
    if (e.type === 'track_new') alive.set(e.track, [frameAt(e.start_time), clip.frames]);
    if (e.type === 'track_lost' && alive.has(e.track)) alive.get(e.track)[1] = frameAt(e.end_time);
  }
  let phantom = 0;
  for (const [, [first]] of alive) {
    const n = [...alive.values()].filter(([a, b]) => a <= first && first <= b).length;
    phantom += n > present(first);
  }
  const maxSample = Math.max(0, ...trackSamples.map((s) => s.length));
  check(alive.size >= 1, 'at least one track');
  check(phantom === 0, `${phantom} track_new events while more tracks than true people were alive`);
  check(maxSample <= nPeople, `GET /tracks never lists more tracks than people (max ${maxSample})`);
  const positions = [...events.map((e) => e.position), ...trackSamples.flat().map((t) => t.position)];
  const plausible = positions.filter((p) => p[2] >= 0.2 && p[2] <= 1.6 && Math.hypot(p[0], p[1]) < 10).length;
  const plausibleShare = positions.length ? plausible / positions.length : 0;
  check(plausibleShare >= 0.9, `plausible positions ${plausibleShare.toFixed(2)} >= 0.9`);
  const started = events.filter((e) => e.type === 'action_started');
  const ended = events.filter((e) => e.type === 'action_ended');
  const unclosed = started.filter((s) => !ended.some((e) => e.track === s.track && e.action === s.action &&
                                                          e.start_time === s.start_time && e.id > s.id)).length;
  check(unclosed === 0, `${unclosed} action_started events never closed`);
  const tol = 15;  // frames (0.5 s at 30 fps)
  const overlaps = (e) => Object.values(truth).some((segs) => segs.some((s) => s.action === e.action &&
      s.start_frame - tol <= frameAt(e.end_time) && frameAt(e.start_time) <= s.end_frame + tol));
  const matched = ended.filter(overlaps).length;
  const precision = ended.length ? matched / ended.length : 0;
  check(ended.length > 0 && precision >= 0.3, `action_ended overlapping a true segment of the same action ${precision.toFixed(2)} >= 0.3`);
  const segs = Object.values(truth).flat().filter((s) => s.end_frame - s.start_frame >= 30);
  const found = segs.filter((s) => ended.some((e) => e.action === s.action &&
      s.start_frame - tol <= frameAt(e.end_time) && frameAt(e.start_time) <= s.end_frame + tol)).length;

  // SIGTERM: a clean stop with the summary.
  daemon.kill('SIGTERM');
  const exit = await Promise.race([exited, sleep(15000).then(() => ({ code: 'timeout' }))]);
  check(exit.code === 0, `exit status after SIGTERM: ${exit.code}`);
  check(summary && summary.frames === clip.frames && summary.dropped_frames === 0 && summary.events === events.length,
        'the summary line counts every frame and event');
  if (receiver) receiver.close();

  log(`${clip.frames} frames, ${nPeople} true people; ${alive.size} tracks (peak in /tracks ${maxSample}), ` +
      `${events.length} events (${before} before the WebSocket client connected)`);
  log(`action_ended overlapping a true segment of the same action: ${matched}/${ended.length} = ${precision.toFixed(2)}; ` +
      `true segments >= 1 s found: ${found}/${segs.length}; plausible positions ${plausibleShare.toFixed(2)}`);
  log(`webhooks: ${failedBeforeUp} failed attempts while down, then ${deliveries.length} deliveries ` +
      `(${firstSeen.length} distinct), all signatures verified: ${bad === 0}`);
}

main().then(() => {
  if (failures.length) { console.error('FAILED:\n  ' + failures.join('\n  ')); process.exit(1); }
  console.log('daemon_e2e.js: all checks passed');
  process.exit(0);
}, (e) => { console.error('FAILED: ' + (e.stack || e) + (failures.length ? '\n  ' + failures.join('\n  ') : '')); process.exit(1); });
