// The web view in a real browser (run by webview.sh):
//   node webview.js PLAYWRIGHT_DIR ACTIOND SCENE.rgbd TMP_DIR SCREENSHOT.png
// Headless Debian chromium, driven by playwright-core, against the daemon playing a recorded
// 3-person scene paced, with auth on. What must hold:
// - the page asks for the token (the API answered 401), keeps it in sessionStorage, never in the URL;
// - the map shows the people: at least 2 tracks at once, each with its id, a trail and a label;
// - the event log grows while the scene plays (the WebSocket stream, subprotocol auth), and the
//   person and action filters hide the other rows;
// - the depth view updates: at least 3 loads of /api/v1/frame.png showing different frames;
// - status (health fields) and the model with its classes are shown; no script error.
// It saves a screenshot of the page (docs/webview.png is one).
'use strict';
const path = require('path');
const { startDaemon, waitForEnd, sleep } = require('./daemon_process');

const [playwrightDir, actiond, scene, tmp, screenshot] = process.argv.slice(2);
const { chromium } = require(path.join(playwrightDir, 'node_modules', 'playwright-core'));
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); return ok; };

async function main() {
  const daemon = await startDaemon(actiond, scene, tmp);
  const browser = await chromium.launch({
    executablePath: '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
  });
  const figures = {};
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(`http://127.0.0.1:${daemon.port}/`);
    await page.waitForSelector('#login:not([hidden])', { timeout: 20000 });
    await page.fill('#token', daemon.token);
    await page.click('#login button');
    await page.waitForSelector('#login', { state: 'hidden' });
    check(await page.evaluate(() => sessionStorage.getItem('actiond-token')) === daemon.token, 'the token is not in sessionStorage');
    check(!page.url().includes(daemon.token), 'the token is in the URL');

    const rowsAtStart = await page.locator('#events tbody tr').count();
    // While the scene plays: the people on the map, the log, the frames.
    let maxTracks = 0, maxTrail = 0, labelled = true;
    const frames = new Set();
    for (let i = 0; i < 100; i++) {
      const state = await page.evaluate(() => ({
        tracks: [...document.querySelectorAll('#tracks g.track')].map((g) => ({
          id: g.dataset.track, label: g.querySelector('text').textContent,
          trail: g.querySelector('polyline').getAttribute('points').split(' ').filter(Boolean).length,
        })),
        frame: document.getElementById('frame').dataset.frame,
        camera: document.getElementById('summary').textContent,
      }));
      maxTracks = Math.max(maxTracks, state.tracks.length);
      for (const t of state.tracks) {
        maxTrail = Math.max(maxTrail, t.trail);
        labelled = labelled && t.label.startsWith('#' + t.id);
      }
      if (state.frame) frames.add(state.frame);
      if (maxTracks >= 2 && frames.size >= 3 && maxTrail >= 10) break;
      await sleep(100);
    }
    await page.screenshot({ path: screenshot });
    figures.max_tracks = maxTracks;
    figures.frames_seen = frames.size;
    figures.longest_trail = maxTrail;
    check(maxTracks >= 2, `the map showed at most ${maxTracks} tracks at once (3 people in the scene)`);
    check(labelled, 'a track on the map is not labelled with its id');
    check(maxTrail >= 10, `no track left a trail (longest ${maxTrail} points)`);
    check(frames.size >= 3, `the depth view showed ${frames.size} distinct frames`);
    check(Number(await page.getAttribute('#frame', 'data-loads')) >= 3, 'the depth view did not reload');

    await waitForEnd(daemon, 120);
    await sleep(1500);
    const rows = await page.locator('#events tbody tr').count();
    figures.rows = rows;
    figures.rows_at_login = rowsAtStart;
    check(rows > rowsAtStart, `the event log did not grow (${rowsAtStart} -> ${rows} rows)`);
    check((await page.textContent('#stream-state')).includes('live'), 'the stream is not live');
    const stored = (await daemon.get('/api/v1/events?limit=1000')).json.count;
    check(rows === Math.min(stored, 500), `the log shows ${rows} rows, the store holds ${stored} events`);

    // Filters: one action, then one person.
    const action = await page.evaluate(() => {
      const o = [...document.querySelectorAll('#filter-action option')].find((x) => x.value);
      return o ? o.value : '';
    });
    if (check(action, 'no action in the action filter')) {
      await page.selectOption('#filter-action', action);
      const shown = await page.$$eval('#events tbody tr:not([hidden])', (trs) => trs.map((tr) => tr.dataset.action));
      check(shown.length > 0 && shown.every((a) => a === action), `the action filter '${action}' shows ${JSON.stringify(shown.slice(0, 5))}`);
      await page.selectOption('#filter-action', '');
    }
    const track = await page.evaluate(() => document.querySelectorAll('#filter-track option')[1]?.value || '');
    if (check(track, 'no person in the person filter')) {
      await page.selectOption('#filter-track', track);
      const shown = await page.$$eval('#events tbody tr:not([hidden])', (trs) => trs.map((tr) => tr.dataset.track));
      check(shown.length > 0 && shown.every((t) => t === track), `the person filter #${track} shows ${JSON.stringify(shown.slice(0, 5))}`);
      await page.selectOption('#filter-track', '');
    }
    const health = await page.$$eval('#health dt', (dts) => dts.map((d) => d.textContent));
    check(['camera', 'fps', 'people', 'model'].every((k) => health.includes(k)), `status lacks fields: ${health.join(', ')}`);
    const classes = await page.locator('#classes li').count();
    check(classes >= 2, `the model shows ${classes} classes`);
    figures.classes = classes;
    figures.snapshots = await page.locator('#events img').count();
    check(figures.snapshots > 0, 'no event snapshot in the log');
    check(errors.length === 0, 'script errors: ' + errors.join('; '));
  } finally {
    await browser.close();
    const exit = await daemon.stop();
    check(exit && exit.code === 0, `actiond did not exit 0: ${JSON.stringify(exit)}\n${daemon.stderr().slice(-2000)}`);
  }
  console.log('webview:', JSON.stringify(figures));
  if (failures.length) {
    console.log('webview: FAILED\n- ' + failures.join('\n- '));
    process.exit(1);
  }
  console.log('webview: ok');
}

main().catch((e) => { console.log('webview: error', e.stack); process.exit(1); });
