// Starts the real daemon for the node end-to-end tests (openapi.js, webview.js): a config file in
// TMP with the API on a free loopback port, a bearer token file (mode 0600) and the event store in
// TMP; resolves when GET /api/v1/health answers. stop() sends SIGTERM and waits for the exit.
'use strict';
const { spawn } = require('child_process');
const crypto = require('crypto');
const fs = require('fs');
const http = require('http');
const path = require('path');

function freePort() {
  return new Promise((resolve) => {
    const s = http.createServer();
    s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
  });
}

// GET with optional bearer token: {status, headers, body (Buffer), json (or null)}.
function get(port, target, token, extraHeaders = {}) {
  return new Promise((resolve) => {
    const headers = { ...extraHeaders };
    if (token) headers.Authorization = 'Bearer ' + token;
    const req = http.get({ host: '127.0.0.1', port, path: target, headers, agent: false }, (res) => {
      const chunks = [];
      res.on('data', (d) => chunks.push(d));
      res.on('end', () => {
        const body = Buffer.concat(chunks);
        let json = null;
        try { json = JSON.parse(body.toString('utf8')); } catch (e) { /* not JSON */ }
        resolve({ status: res.statusCode, headers: res.headers, body, json });
      });
    });
    req.on('error', (e) => resolve({ status: 0, headers: {}, body: Buffer.alloc(0), json: null, error: e.message }));
  });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function startDaemon(actiond, input, tmp, { fast = false, extraArgs = [] } = {}) {
  const port = await freePort();
  const token = crypto.randomBytes(16).toString('hex');
  const tokenFile = path.join(tmp, 'token');
  fs.writeFileSync(tokenFile, token + '\n', { mode: 0o600 });
  const config = path.join(tmp, 'actiond.toml');
  fs.writeFileSync(config, [
    `input = "${input}"`,
    '[service]',
    `listen = "127.0.0.1:${port}"`,
    `token_file = "${tokenFile}"`,
    '[service.store]',
    `path = "${path.join(tmp, 'events.db')}"`,
    '',
  ].join('\n'));
  const args = ['--config', config, ...(fast ? ['--fast'] : []), ...extraArgs];
  const proc = spawn(actiond, args, { stdio: ['ignore', 'ignore', 'pipe'] });
  let stderr = '';
  proc.stderr.on('data', (d) => { stderr += d; });
  let exited = null;
  proc.on('exit', (code, signal) => { exited = { code, signal }; });
  for (let i = 0; i < 600; i++) {
    if (exited) throw new Error(`actiond exited (${JSON.stringify(exited)}) before serving:\n${stderr}`);
    const r = await get(port, '/api/v1/health', token);
    if (r.status === 200 || r.status === 503) break;
    await sleep(100);
  }
  return {
    port, token, proc,
    stderr: () => stderr,
    get: (target, withToken = true, headers = {}) => get(port, target, withToken ? token : '', headers),
    async stop() {
      if (exited) return exited;
      proc.kill('SIGTERM');
      for (let i = 0; i < 300 && !exited; i++) await sleep(50);
      if (!exited) proc.kill('SIGKILL');
      return exited;
    },
  };
}

// Polls /health until the recording has ended (all its events are in the store).
async function waitForEnd(daemon, seconds) {
  for (let i = 0; i < seconds * 10; i++) {
    const h = await daemon.get('/api/v1/health');
    if (h.json && (h.json.camera === 'ended' || h.json.camera === 'failed')) return h.json;
    await sleep(100);
  }
  throw new Error('the recording did not end within ' + seconds + ' s');
}

module.exports = { startDaemon, waitForEnd, get, sleep };
