// The product page (/products/{serial}, docs/spec/api.md §11) and the acceptance checks on the
// sensor page in a real browser: Debian's chromium, headless, driven by playwright-core
// (api/web/node_modules), against the real magcal-server with simulated runs of the reduced
// protocol:
//   - sensor SN-B: a factory calibration; product PR-B: an installation of SN-B (the sensor's
//     own run, so its host is nothing) and a passing acceptance check of its effective set;
//   - SN-B: a passing check of its set and one with a 0.02 V offset step on x, which fails;
//   - then a second factory calibration of SN-B: the factory set has moved on.
// It fails unless
//   - every page loads with no console error and no request outside 127.0.0.1;
//   - the product page shows the effective set's version and digest as GET …/parameters serves
//     them, its installation with its verdict, its check; and after the new factory version,
//     the moved-on note as served, the same digest;
//   - the sensor page lists both checks newest first, the failed one with the sentences of
//     GET /v1/sensors/SN-B/checks that say which figure failed and by how much.
// Usage: node product_browser_test.mjs (paths from the environment, set by CTest):
//   MAGCAL_SERVER, MAGCAL_CLI, MAGCAL_WEB_DIR, OUT_DIR, CHROMIUM (default /usr/bin/chromium).
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';
import { env, harness } from './harness.mjs';

const SERVER = env('MAGCAL_SERVER'), CLI = env('MAGCAL_CLI'), WEB = env('MAGCAL_WEB_DIR');
const OUT = env('OUT_DIR'), CHROMIUM = env('CHROMIUM', '/usr/bin/chromium');
const { chromium } = await import(path.join(WEB, 'node_modules/playwright-core/index.mjs'));

const run = harness('product-browser');
const { tmp, log, check } = run;
fs.mkdirSync(OUT, { recursive: true });

await run.main(async () => {
  const { base } = await run.startServer(SERVER, []);
  const { json, post } = run.api(base);

  const NED = [33968.3, -1348.9, 37938.9];
  const simulate = (seed) => {
    execFileSync(CLI, ['--quiet', 'simulate', '-o', path.join(tmp, 'run.json'), '--seed', String(seed), '--samples-per-turn', '36',
      '--turns', '1', '--field-ned', NED.join(','), '--yaw-zero', 'geographic_north', '--method', 'robust'],
    { stdio: ['ignore', 'ignore', 'inherit'] });
    return JSON.parse(fs.readFileSync(path.join(tmp, 'run.json'), 'utf8'));
  };
  // 12 poses of a run: rows spread over the table, each its own static segment of 2 samples
  // (the row twice: a check needs 10 rows at least); `dx` added to every vx.
  const poses = (b, dx = 0) => {
    const rows = b.samples.rows, step = Math.floor(rows.length / 12), out = JSON.parse(JSON.stringify(b));
    out.segments = [];
    out.samples.rows = [];
    for (let k = 0; k < 12; k++) {
      const r = rows[k * step].slice();
      r[0] = k;
      r[4] += dx;
      out.segments.push({ id: k, kind: 'static', role: 'fit' });
      out.samples.rows.push(r, r.slice());
    }
    return out;
  };

  const factory = simulate(41);
  const f1 = await post('/v1/sensors/SN-B/calibrations', factory);
  assert.equal(f1.status, 'accepted', JSON.stringify(f1.quality.reasons));
  const own = simulate(42);
  const inst = await post('/v1/products/PR-B/installations?sensor_serial=SN-B', own);
  assert.equal(inst.status, 'accepted', JSON.stringify(inst.quality.reasons));
  const productCheck = await post('/v1/products/PR-B/checks', poses(own));
  assert.ok(productCheck.passed, JSON.stringify(productCheck.reasons));
  const good = await post('/v1/sensors/SN-B/checks', poses(own));
  assert.ok(good.passed, JSON.stringify(good.reasons));
  const bad = await post('/v1/sensors/SN-B/checks', poses(own, 0.02));
  assert.ok(!bad.passed, 'a 0.02 V offset step passed');
  log(`made: installation ${inst.id}, checks ${productCheck.id} ${good.id} ${bad.id}`);

  await run.launch(chromium, CHROMIUM, path.join(tmp, 'profile'));
  const open = (url) => run.open(base, url);

  await check('the product page shows its effective set, installation and check as served', async () => {
    const set = await json('/v1/products/PR-B/parameters');
    const page = await open('/products/PR-B');
    const lineage = await page.textContent('#lineage');
    assert.ok(lineage.includes(`Effective set version ${set.version} (${set.digest})`), lineage);
    assert.ok(lineage.includes(inst.id), lineage);
    assert.equal(await page.locator('#moved-on').count(), 0);
    const rows = await page.$$eval('#installations tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
    assert.equal(rows.length, 1);
    assert.equal(rows[0][1], 'accepted');
    assert.equal(rows[0][3], 'SN-B');
    const checks = await page.$$eval('#checks tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
    assert.equal(checks.length, 1);
    assert.equal(checks[0][1], 'passed');
    assert.equal(checks[0][2], 'v1');
    await page.close();
  });

  await check('the sensor page lists its checks newest first, the failed one saying which figure', async () => {
    const served = (await json('/v1/sensors/SN-B/checks')).items;
    assert.equal(served.length, 2);
    const page = await open('/sensors/SN-B');
    const rows = await page.$$eval('#checks tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
    assert.equal(rows.length, 2);
    assert.equal(rows[0][1], 'failed');
    assert.equal(rows[1][1], 'passed');
    assert.equal(rows[0][8], served[0].reasons.join(' '));
    assert.ok(served[0].reasons.length >= 1 && /error/.test(served[0].reasons[0]), served[0].reasons[0]);
    assert.equal(rows[1][8], '');
    await page.screenshot({ path: path.join(OUT, 'sensor-checks.png'), fullPage: true });
    await page.close();
  });

  await check('a new factory version: the product page says it moved on, the set unchanged', async () => {
    const before = await json('/v1/products/PR-B/parameters');
    const f2 = await post('/v1/sensors/SN-B/calibrations', simulate(43));
    assert.equal(f2.version, 2);
    const after = await json('/v1/products/PR-B/parameters');
    assert.equal(after.digest, before.digest);
    assert.ok(after.lineage.factory_moved_on);
    const page = await open('/products/PR-B');
    assert.equal(await page.textContent('#moved-on'), after.lineage.note);
    assert.ok((await page.textContent('#lineage')).includes(before.digest));
    await page.screenshot({ path: path.join(OUT, 'product.png'), fullPage: true });
    await page.close();
  });
});
