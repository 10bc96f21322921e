'use strict';
// actiond's web view: plain JavaScript, no library, no build step, served from the binary.
// It polls /api/v1/health, /api/v1/tracks and /api/v1/frame.png, and keeps the event log from
// /api/v1/events and the WebSocket /api/v1/stream. With auth on, it asks for the token once and
// keeps it in sessionStorage: REST sends it as "Authorization: Bearer", the WebSocket as the
// subprotocol "bearer.TOKEN" beside "actiond.v1" (browsers cannot set headers on a WebSocket,
// and a token in a URL ends up in logs).
const API = '/api/v1';
const TRAIL = 60;           // positions kept per track (at 4 polls a second: 15 s)
const MAX_ROWS = 500;       // event rows kept in the table
let token = sessionStorage.getItem('actiond-token') || '';
let stopped = false;        // waiting for a token
const trails = new Map();   // track id -> [[x, y], ...]
const $ = (id) => document.getElementById(id);

// The same colour per person as the server's pictures (frame_picture.cpp): hue = id * 137.5°.
function colour(id) { return `hsl(${(id * 137.508) % 360}, 75%, 45%)`; }

function headers() { return token ? { Authorization: 'Bearer ' + token } : {}; }

async function request(path) {
  const r = await fetch(API + path, { headers: headers(), cache: 'no-store' });
  if (r.status === 401) { askToken(token ? 'that token was refused' : ''); throw new Error('401'); }
  return r;
}

function askToken(message) {
  stopped = true;
  $('login').hidden = false;
  $('login-error').textContent = message;
  $('token').focus();
}

$('login').addEventListener('submit', (ev) => {
  ev.preventDefault();
  token = $('token').value.trim();
  sessionStorage.setItem('actiond-token', token);
  $('login').hidden = true;
  stopped = false;
  start();
});

// --- status -------------------------------------------------------------------------------
function flatten(obj, prefix, out) {
  for (const [k, v] of Object.entries(obj)) {
    const key = prefix ? prefix + '.' + k : k;
    if (v !== null && typeof v === 'object' && !Array.isArray(v)) flatten(v, key, out);
    else out.push([key, Array.isArray(v) ? v.join(', ') : v]);
  }
  return out;
}

function formatValue(v) {
  if (typeof v === 'number' && !Number.isInteger(v)) return v.toFixed(3).replace(/\.?0+$/, '');
  return String(v);
}

async function pollHealth() {
  const r = await request('/health');  // 503 still carries the JSON (camera down)
  const h = await r.json();
  const dl = $('health');
  dl.replaceChildren();
  for (const [k, v] of flatten(h, '', [])) {
    const dt = document.createElement('dt');
    dt.textContent = k;
    const dd = document.createElement('dd');
    dd.textContent = formatValue(v);
    if ((k === 'status' && v !== 'ok') || (k === 'camera_ok' && v === false)) dd.className = 'bad';
    dl.append(dt, dd);
  }
  const fps = typeof h.fps === 'number' ? h.fps.toFixed(1) : '?';
  $('summary').textContent = `camera ${h.camera} · ${fps} fps · ${h.people} people · ${h.status}`;
}

async function loadModel() {
  const r = await request('/model');
  const m = await r.json();
  $('model').textContent = m.model === 'none' ? 'none: only the global cues label actions' : m.model;
  $('classes').replaceChildren(...m.classes.map((c) => {
    const li = document.createElement('li');
    li.textContent = c;
    return li;
  }));
}

// --- map ----------------------------------------------------------------------------------
const SVG = 'http://www.w3.org/2000/svg';
function svg(tag, attrs, text) {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

// Ground frame: x to the camera's right, y forward, the origin the camera's foot. On screen y
// points up (away from the camera), so the screen's y is -y.
function drawMap(tracks) {
  const map = $('map');
  let minX = -2, maxX = 2, minY = 0, maxY = 4;
  for (const t of trails.values())
    for (const [x, y] of t) { minX = Math.min(minX, x); maxX = Math.max(maxX, x); minY = Math.min(minY, y); maxY = Math.max(maxY, y); }
  minX = Math.floor(minX - 0.5); maxX = Math.ceil(maxX + 0.5); minY = Math.floor(minY - 0.5); maxY = Math.ceil(maxY + 0.5);
  map.setAttribute('viewBox', `${minX} ${-maxY} ${maxX - minX} ${maxY - minY}`);
  const grid = svg('g', { class: 'grid' });
  for (let x = minX; x <= maxX; x++) grid.append(svg('line', { x1: x, y1: -maxY, x2: x, y2: -minY }));
  for (let y = minY; y <= maxY; y++) {
    grid.append(svg('line', { x1: minX, y1: -y, x2: maxX, y2: -y }));
    grid.append(svg('text', { x: minX + 0.05, y: -y - 0.05 }, y + ' m'));
  }
  const camera = svg('polygon', { points: '0,0 -0.18,0.3 0.18,0.3', fill: '#1d2330', class: 'camera' });
  const layer = svg('g', { id: 'tracks' });
  for (const t of tracks) {
    const trail = trails.get(t.id) || [];
    const g = svg('g', { class: 'track', 'data-track': t.id, 'data-action': t.action || '' });
    g.append(svg('polyline', {
      points: trail.map(([x, y]) => `${x},${-y}`).join(' '),
      fill: 'none', stroke: colour(t.id), 'stroke-width': 0.05, 'stroke-opacity': 0.5,
    }));
    const [x, y] = [t.position[0], t.position[1]];
    g.append(svg('circle', { cx: x, cy: -y, r: 0.18, fill: colour(t.id) }));
    g.append(svg('text', { x: x + 0.25, y: -y + 0.1, class: 'track-label', fill: colour(t.id) },
      `#${t.id} ${t.action || '…'}`));
    layer.append(g);
  }
  map.replaceChildren(grid, camera, layer);
}

async function pollTracks() {
  const r = await request('/tracks');
  const body = await r.json();
  const live = new Set();
  for (const t of body.tracks) {
    live.add(t.id);
    const trail = trails.get(t.id) || [];
    trail.push([t.position[0], t.position[1]]);
    if (trail.length > TRAIL) trail.shift();
    trails.set(t.id, trail);
  }
  for (const id of [...trails.keys()]) if (!live.has(id)) trails.delete(id);
  drawMap(body.tracks);
}

// --- depth view ---------------------------------------------------------------------------
let frameUrl = null;
async function pollFrame() {
  const r = await request('/frame.png');
  if (r.status !== 200) { $('frame-note').textContent = 'no frame yet (' + r.status + ')'; return; }
  const url = URL.createObjectURL(await r.blob());
  const img = $('frame');
  img.src = url;
  img.dataset.frame = r.headers.get('X-Actiond-Frame') || '';
  img.dataset.loads = String(Number(img.dataset.loads) + 1);
  if (frameUrl) URL.revokeObjectURL(frameUrl);
  frameUrl = url;
}

// --- events -------------------------------------------------------------------------------
const seenTracks = new Set(), seenActions = new Set();
function addOption(select, seen, value, label) {
  if (value === null || value === undefined || seen.has(value)) return;
  seen.add(value);
  const o = document.createElement('option');
  o.value = String(value);
  o.textContent = label;
  select.append(o);
}

function rowVisible(tr) {
  const t = $('filter-track').value, a = $('filter-action').value;
  return (!t || tr.dataset.track === t) && (!a || tr.dataset.action === a);
}

function applyFilters() {
  for (const tr of $('events').tBodies[0].rows) tr.hidden = !rowVisible(tr);
}
$('filter-track').addEventListener('change', applyFilters);
$('filter-action').addEventListener('change', applyFilters);

async function showSnapshot(cell, path) {
  const r = await request(path.replace(API, ''));
  if (r.status !== 200) return;
  const img = document.createElement('img');
  img.src = URL.createObjectURL(await r.blob());
  img.alt = 'the moment of the event';
  cell.append(img);
}

const shownIds = new Set();
function addEvent(e) {
  if (shownIds.has(e.id)) return;
  shownIds.add(e.id);
  const tr = document.createElement('tr');
  tr.className = 'event';
  tr.dataset.id = e.id;
  tr.dataset.track = String(e.track);
  tr.dataset.action = e.action || '';
  const time = new Date((e.end_time || e.start_time) * 1000).toLocaleTimeString();
  for (const v of [e.id, time, e.type, '#' + e.track, e.action || '', e.action ? e.confidence.toFixed(2) : '']) {
    const td = document.createElement('td');
    td.textContent = v;
    tr.append(td);
  }
  const pic = document.createElement('td');
  tr.append(pic);
  if (e.snapshot) showSnapshot(pic, e.snapshot).catch(() => {});
  tr.hidden = !rowVisible(tr);
  // Newest first, by id: an event may come from the stream before the history that holds the
  // ones before it (or after a reconnect), so its place is found, not assumed.
  const body = $('events').tBodies[0];
  let next = null;
  for (const row of body.rows) if (Number(row.dataset.id) < e.id) { next = row; break; }
  body.insertBefore(tr, next);
  while (body.rows.length > MAX_ROWS) body.deleteRow(-1);
  addOption($('filter-track'), seenTracks, e.track, '#' + e.track);
  addOption($('filter-action'), seenActions, e.action, e.action);
}

async function loadEvents() {
  const r = await request('/events?limit=200&order=desc');
  const body = await r.json();
  for (const e of body.events) addEvent(e);
}

let socket = null;
function openStream() {
  if (socket) socket.close();
  const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + API + '/stream';
  const protocols = token ? ['actiond.v1', 'bearer.' + token] : ['actiond.v1'];
  socket = new WebSocket(url, protocols);
  // The history is read once the stream is open: an event committed between the two is then in
  // one or the other (shownIds drops the copy), and a reconnect fills the gap it left.
  socket.onopen = () => {
    $('stream-state').textContent = 'stream: live';
    loadEvents().catch(() => {});
  };
  socket.onmessage = (m) => { try { addEvent(JSON.parse(m.data)); } catch (err) { /* not an event */ } };
  socket.onclose = () => {
    $('stream-state').textContent = 'stream: closed, reconnecting';
    if (!stopped) setTimeout(() => { if (!stopped) openStream(); }, 2000);
  };
}

// --- the loop -----------------------------------------------------------------------------
function every(ms, fn) {
  const tick = async () => {
    if (stopped) return;
    try { await fn(); } catch (err) { /* shown by the next successful poll */ }
    if (!stopped) setTimeout(tick, ms);
  };
  tick();
}

async function start() {
  try {
    await loadModel();
  } catch (err) {
    if (stopped) return;
  }
  openStream();
  every(2000, pollHealth);
  every(250, pollTracks);
  every(500, pollFrame);
}

start();
