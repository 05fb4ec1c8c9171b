// What the browser tests share: their environment, a temporary directory, the real
// magcal-server on a free loopback port with a fresh database, Debian's chromium (headless,
// fresh profile, every request leaving 127.0.0.1 recorded), a page opened until it says it is
// ready, named checks, a 240 s watchdog, and the end (browser closed, server stopped,
// directory removed, "N passed, M failed", exit code).
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import assert from 'node:assert/strict';

export const env = (name, fallback) => {
  const v = process.env[name] ?? fallback;
  if (v === undefined) throw new Error(`environment variable ${name} is not set`);
  return v;
};
export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** One test run; `tag` names its temporary directory and its watchdog's message. */
export function harness(tag) {
  const started = Date.now();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), `magcal-${tag}-`));
  const run = { tmp, server: null, browser: null, failures: 0, passes: 0, outside: [] };
  run.log = (...a) => console.log(`[${((Date.now() - started) / 1000).toFixed(1)} s]`, ...a);
  run.check = async (name, fn) => {
    try { await fn(); run.passes++; run.log('ok  ', name); } catch (e) { run.failures++; run.log('FAIL', name, '\n', e && e.stack || e); }
  };
  const cleanup = () => {
    if (run.server && run.server.exitCode === null) run.server.kill('SIGKILL');
    fs.rmSync(tmp, { recursive: true, force: true });
  };
  const watchdog = setTimeout(() => { console.error(`${tag} test: over 240 s, giving up`); cleanup(); process.exit(1); }, 240000);

  /** The server with `args` added, on a free loopback port; its database file and base URL. */
  run.startServer = async (binary, args = []) => {
    const db = path.join(tmp, 'magcal.db'), portFile = path.join(tmp, 'port');
    run.server = spawn(binary, ['--listen', '127.0.0.1:0', '--db', db, '--port-file', portFile, '--threads', '4', ...args],
      { stdio: ['ignore', 'ignore', fs.openSync(path.join(tmp, 'server.log'), 'w')] });
    for (let i = 0; i < 300 && !fs.existsSync(portFile); i++) await sleep(100);
    const base = `http://127.0.0.1:${Number(fs.readFileSync(portFile, 'utf8').trim())}`;
    run.log('server on', base);
    return { db, base };
  };
  /** Debian's chromium with a fresh profile in `profile`; nothing may leave the machine. */
  run.launch = async (chromium, executablePath, profile) => {
    const ctx = await chromium.launchPersistentContext(profile, {
      executablePath, headless: true, viewport: { width: 1280, height: 900 },
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
        '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    });
    ctx.on('request', (req) => {
      const u = new URL(req.url());
      if (!['data:', 'about:', 'blob:', 'file:'].includes(u.protocol) && u.hostname !== '127.0.0.1') run.outside.push(req.url());
    });
    run.browser = ctx;
    return ctx;
  };
  /** Opens `url` (of `base`) and waits until the page's body says `ready`; no console error
   *  unless `expectErrors`. */
  run.open = async (base, url, { expectErrors = false, ready = 'true' } = {}) => {
    const page = await run.browser.newPage();
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(base + url);
    try {
      await page.waitForFunction((r) => document.body.dataset.ready === r, ready, { timeout: 30000 });
    } catch (e) {
      throw new Error(`${url} never became ready (${e.message}); console: ${JSON.stringify(errors)}`);
    }
    if (!expectErrors) assert.deepEqual(errors, [], `console errors on ${url}`);
    return page;
  };
  /** Every canvas's Chart.js datasets by canvas id (label and data). */
  run.chartData = (page) => page.evaluate(() => Object.fromEntries([...document.querySelectorAll('canvas')].map((c) => {
    const ch = Chart.getChart(c);
    return [c.id, ch ? ch.data.datasets.map((d) => ({ label: d.label, data: d.data })) : null];
  })));
  /** JSON calls on the service at `base`: `call` answers {status, body, text}; `json` expects
   *  200 and `post` (a JSON body) 201, each naming the path and the answer when not. */
  run.api = (base) => {
    const call = async (p, method = 'GET', body) => {
      const r = await fetch(base + p, body === undefined ? { method } : { method, body, headers: { 'Content-Type': 'application/json' } });
      const text = await r.text();
      return { status: r.status, body: text ? JSON.parse(text) : null, text };
    };
    const json = async (p) => { const r = await call(p); assert.equal(r.status, 200, `${p}: ${r.status} ${r.text}`); return r.body; };
    const post = async (p, b) => { const r = await call(p, 'POST', JSON.stringify(b)); assert.equal(r.status, 201, `${p}: ${r.text}`); return r.body; };
    return { call, json, post };
  };
  /** The whole test: `body`, then the check that no request left 127.0.0.1; a throw outside a
   *  check fails the run as setup; `after` runs either way; then finish. */
  run.main = async (body, after = () => {}) => {
    try {
      await body();
      await run.check('no request left 127.0.0.1', async () => assert.deepEqual(run.outside, []));
    } catch (e) {
      run.failures++;
      run.log('FAIL setup', e && e.stack || e);
    }
    after();
    await run.finish();
  };
  /** Closes and stops everything, prints the count and exits (1 if a check failed). */
  run.finish = async () => {
    clearTimeout(watchdog);
    if (run.browser) await run.browser.close().catch(() => {});
    if (run.server && run.server.exitCode === null) {
      run.server.kill('SIGTERM');
      for (let i = 0; i < 50 && run.server.exitCode === null; i++) await sleep(100);
    }
    cleanup();
    console.log(`${run.passes} passed, ${run.failures} failed`);
    process.exit(run.failures ? 1 : 0);
  };
  return run;
}
