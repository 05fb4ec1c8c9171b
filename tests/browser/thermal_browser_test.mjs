// The sensor page (and a plateau's report page) of a sensor whose current parameter set is a thermal one (docs/spec/api.md
// §4.3, §10; model.md §18) in a real browser: Debian's chromium, headless, driven by
// playwright-core (api/web/node_modules), against the real magcal-server. Three chamber
// plateaus of `magcal simulate --chamber-C` are posted in one body to
// POST /v1/sensors/{serial}/thermal-calibrations. It fails unless
//   - the page loads with no console error and no request outside 127.0.0.1;
//   - it names the current set as thermal with its T₀ and range;
//   - each derived-parameter chart against temperature has, per component, the fitted curve
//     over the model's range, one point per plateau at its mean temperature whose value is the
//     plateau calibration's own, and its ±U bar; at T₀ the curve is the set's matrix.
// Usage: node thermal_browser_test.mjs (paths from the environment, set by CTest):
//   MAGCAL_SERVER, MAGCAL_CLI, MAGCAL_WEB_DIR, OUT_DIR, CHROMIUM (default /usr/bin/chromium).
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';
import { env, harness } from './harness.mjs';

const SERVER = env('MAGCAL_SERVER'), CLI = env('MAGCAL_CLI'), WEB = env('MAGCAL_WEB_DIR');
const OUT = env('OUT_DIR'), CHROMIUM = env('CHROMIUM', '/usr/bin/chromium');
const { chromium } = await import(path.join(WEB, 'node_modules/playwright-core/index.mjs'));

const run = harness('thermal-browser');
const { tmp, log, check } = run;
fs.mkdirSync(OUT, { recursive: true });

await run.main(async () => {
  const { base } = await run.startServer(SERVER);
  const { json } = run.api(base);
  const serial = 'SN-THERMAL-PAGE';
  const plateaus = [-10, 20, 50].map((chamber, k) => {
    const file = path.join(tmp, `plateau${k}.json`);
    execFileSync(CLI, ['--quiet', 'simulate', '-o', file, '--seed', String(70 + k), '--samples-per-turn', '36', '--turns', '1',
      '--method', 'robust', '--chamber-C', String(chamber), '--gain-tempco-ppm', '-800', '--offset-tempco-nT', '20'],
    { stdio: ['ignore', 'ignore', 'inherit'] });
    return JSON.parse(fs.readFileSync(file, 'utf8'));
  });
  const posted = await fetch(`${base}/v1/sensors/${serial}/thermal-calibrations`, {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify({ plateaus, t0_C: 20 }) });
  const answer = await posted.text();
  assert.equal(posted.status, 201, answer.slice(0, 2000));
  const model = JSON.parse(answer);
  const set = await json(`/v1/sensors/${serial}/parameters`);
  assert.ok(set.temperature, 'the current set is thermal');
  const cals = await Promise.all(model.calibrations.map((id) => json('/v1/calibrations/' + id)));
  log('thermal set', set.version, 'order', set.temperature.order, 'range', set.temperature.range_C.join(' … '));

  await run.launch(chromium, CHROMIUM, path.join(tmp, 'profile'));
  await check('sensor page: every derived parameter against temperature, plateaus with U bars and the fitted curve', async () => {
    const page = await run.open(base, '/sensors/' + serial);
    const current = await page.textContent('#current');
    assert.match(current, new RegExp(`version ${set.version} .*thermal: T₀ 20 °C`));
    const charts = await run.chartData(page);
    for (const id of ['thermal-gain', 'thermal-hard_iron', 'thermal-nonorth', 'thermal-misalign']) {
      assert.ok(charts[id], id);
      assert.equal(charts[id].length, 9, id);  // 3 components × (curve, plateaus, ±U)
      const [curve, points, bars] = charts[id];
      assert.equal(curve.data[0].x, set.temperature.range_C[0], id);
      assert.equal(curve.data[curve.data.length - 1].x, set.temperature.range_C[1], id);
      assert.deepEqual(points.data.map((p) => p.x), cals.map((c) => c.temperature.mean_C), id);
      bars.data.forEach((b, k) => assert.ok(b.y[0] < points.data[k].y && points.data[k].y < b.y[1], `${id} bar ${k}`));
    }
    const gain = charts['thermal-gain'];
    // The plateau points are the plateau calibrations' own gains.
    gain[1].data.forEach((p, k) => {
      const expected = Math.hypot(...cals[k].parameters.matrix[0]);
      assert.ok(Math.abs(p.y - expected) <= 1e-12 * expected, `plateau ${k} gain x`);
    });
    // The curve at T₀ (the grid holds 20 °C only by chance, so evaluate the nearest) runs through
    // the set's matrix: the model's value at T₀.
    const t0 = Math.hypot(...set.matrix[0]);
    const nearest = gain[0].data.reduce((a, b) => (Math.abs(b.x - 20) < Math.abs(a.x - 20) ? b : a));
    const slope = (gain[0].data[1].y - gain[0].data[0].y) / (gain[0].data[1].x - gain[0].data[0].x);
    assert.ok(Math.abs(nearest.y - slope * (nearest.x - 20) - t0) <= 1e-3 * t0, `curve at T0 ${nearest.y} vs ${t0}`);
    await page.screenshot({ path: path.join(OUT, 'sensor-thermal.png'), fullPage: true });
    await page.close();
  });
  await check('report page of a plateau: its parameters against temperature among the other plateaus', async () => {
    const page = await run.open(base, '/calibrations/' + model.calibrations[1]);
    assert.match(await page.textContent('#thermal-note'), new RegExp(`plateau 2 of 3 of the thermal model that issued version ${set.version}`));
    const charts = await run.chartData(page);
    for (const id of ['thermal-gain', 'thermal-hard_iron', 'thermal-nonorth', 'thermal-misalign']) {
      assert.ok(charts[id], id);
      assert.equal(charts[id].length, 9, id);
      assert.deepEqual(charts[id][1].data.map((p) => p.x), cals.map((c) => c.temperature.mean_C), id);
    }
    await page.screenshot({ path: path.join(OUT, 'report-thermal.png'), fullPage: true });
    await page.close();
  });
});
