// The station page (/stations/{id}, docs/spec/model.md §16) in a real browser: Debian's
// chromium, headless, driven by playwright-core (api/web/node_modules), against the real
// magcal-server (K = 8) with simulated calibrations of the reduced protocol:
//   - station line-a: two check standards, CS-1 with K baseline runs, 2 quiet runs and a run
//     with a steel object near the table (the reference it names is 0.3° west and 300 nT weaker
//     than the field its sensor saw, model.md §16.5), CS-2 with K + 1 quiet runs;
//   - station line-b: 3 runs of CS-1 (its check standard too) after a first production run of
//     it: `baseline (3 of 8)`.
// It fails unless
//   - every page loads with no console error and no request outside 127.0.0.1;
//   - each check standard with its baseline has one drawn chart per monitored quantity whose
//     value, centre and ±1/2/3σ lines equal GET /v1/stations/{id}, with every point that fired
//     a rule (and only those) marked; the status shown is the resource's, out_of_control with
//     the rule on declination_offset_deg;
//   - a chart still in its baseline, and every chart of line-b, shows `baseline (n of K)` and
//     no canvas;
//   - the En numbers of CS-1 between line-a and line-b are shown as served by
//     GET /v1/stations/line-a/comparison;
//   - the index lists both stations with their status.
// Usage: node station_browser_test.mjs (paths from the environment, set by CTest):
//   MAGCAL_SERVER, MAGCAL_CLI, MAGCAL_WEB_DIR, OUT_DIR, CHROMIUM (default /usr/bin/chromium).
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';
import { env, harness } from './harness.mjs';

const SERVER = env('MAGCAL_SERVER'), CLI = env('MAGCAL_CLI'), WEB = env('MAGCAL_WEB_DIR');
const OUT = env('OUT_DIR'), CHROMIUM = env('CHROMIUM', '/usr/bin/chromium');
const { chromium } = await import(path.join(WEB, 'node_modules/playwright-core/index.mjs'));

const K = 8;
const run = harness('station-browser');
const { tmp, log, check } = run;
fs.mkdirSync(OUT, { recursive: true });

await run.main(async () => {
  const { base } = await run.startServer(SERVER, ['--station-baseline-runs', String(K), '--station-policy', 'flag']);
  const { call, json } = run.api(base);

  // A reduced robust run against a measured reference (N, E, D), the turntable's yaw zero at
  // geographic north (so that the declination is observed); `steel`: the reference the body names
  // is the field before a steel object moved it (D 0.3° less, F 300 nT less than what the
  // sensor saw), i.e. the estimated ΔD is +0.3° (model.md §16.5).
  const NED = [33968.3, -1348.9, 37938.9];
  const body = (seed, station, steel = false) => {
    execFileSync(CLI, ['--quiet', 'simulate', '-o', path.join(tmp, 'run.json'), '--seed', String(seed), '--samples-per-turn', '36',
      '--turns', '1', '--station-id', station, '--field-ned', NED.join(','), '--yaw-zero', 'geographic_north', '--method', 'robust'],
    { stdio: ['ignore', 'ignore', 'inherit'] });
    const b = JSON.parse(fs.readFileSync(path.join(tmp, 'run.json'), 'utf8'));
    if (steel) {
      b.reference.declination_deg -= 0.3;
      b.reference.total_nT -= 300;
    }
    return JSON.stringify(b);
  };
  const submit = async (serial, b) => {
    const r = await call(`/v1/sensors/${serial}/calibrations`, 'POST', b);
    assert.equal(r.status, 201, r.text);
    assert.equal(r.body.status, 'accepted', JSON.stringify(r.body.quality && r.body.quality.reasons));
    return r.body;
  };
  const register = async (station, serial) => {
    const r = await call(`/v1/stations/${station}/check-standards`, 'POST', JSON.stringify({ serial, interval_days: 7 }));
    assert.equal(r.status, 201, r.text);
  };

  // ---- the histories
  let seed = 100;
  await submit('CS-1', body(seed++, 'line-a'));  // the sensors exist, the stations too
  await submit('CS-2', body(seed++, 'line-a'));
  await submit('CS-1', body(seed++, 'line-b'));
  await register('line-a', 'CS-1');
  await register('line-a', 'CS-2');
  await register('line-b', 'CS-1');
  for (let i = 0; i < K + 2; i++) await submit('CS-1', body(seed++, 'line-a'));
  for (let i = 0; i < K + 1; i++) await submit('CS-2', body(seed++, 'line-a'));
  for (let i = 0; i < 3; i++) await submit('CS-1', body(seed++, 'line-b'));
  const steel = await submit('CS-1', body(seed++, 'line-a', true));
  log(`histories made (${seed - 100} calibrations); the steel run's answer: ${steel.station_status.summary}`);

  await run.launch(chromium, CHROMIUM, path.join(tmp, 'profile'));
  const open = (url) => run.open(base, url);
  const close = (a, b, what) => assert.ok(Math.abs(a - b) <= 1e-12 * Math.max(1, Math.abs(b)), `${what}: ${a} vs ${b}`);

  await check('line-a: one chart per quantity of each check standard, lines and rule marks as served', async () => {
    const st = await json('/v1/stations/line-a');
    assert.equal(st.status, 'out_of_control', st.summary);
    const page = await open('/stations/line-a');
    const status = await page.textContent('#station-status');
    assert.match(status, /out of control/);
    assert.ok(status.includes(st.summary), `${status} lacks ${st.summary}`);
    assert.match(await page.textContent('#causes'), /declination_offset_deg/);
    const charts = await run.chartData(page);
    let drawn = 0, marked = 0;
    for (const serial of ['CS-1', 'CS-2']) {
      const served = st.charts.filter((c) => c.kind === 'check_standard' && c.serial === serial);
      assert.ok(served.length >= 12, `${serial}: ${served.length} charts served`);
      for (const c of served) {
        const id = `chart-cs-${serial}-${c.quantity}`;
        assert.ok(c.baseline, `${serial} ${c.quantity} has no baseline`);
        const ds = charts[id];
        assert.ok(ds, `${id} not drawn`);
        drawn++;
        const by = (label) => { const d = ds.find((x) => x.label === label); assert.ok(d, `${id}: no ${label}`); return d.data; };
        assert.deepEqual(by('value').map((p) => p.y), c.points.map((p) => p.value), `${id} values`);
        assert.deepEqual(by('EWMA').map((p) => p.y), c.points.map((p) => p.ewma), `${id} EWMA`);
        for (const [label, k] of [['centre', 0], ['+1σ', 1], ['−1σ', -1], ['+2σ', 2], ['−2σ', -2], ['+3σ', 3], ['−3σ', -3]]) {
          const line = by(label);
          assert.equal(line.length, c.points.length, `${id} ${label}`);
          line.forEach((p) => close(p.y, c.baseline.centre + k * c.baseline.sigma, `${id} ${label}`));
        }
        const fired = c.points.filter((p) => p.rules.length).map((p) => p.value);
        assert.deepEqual(by('rule fired').map((p) => p.y), fired, `${id} marks`);
        marked += fired.length;
      }
      assert.equal(await page.locator(`#charts-cs-${serial} canvas`).count(), served.length, serial);
    }
    const decl = charts['chart-cs-CS-1-declination_offset_deg'];
    const marks = decl.find((d) => d.label === 'rule fired').data;
    assert.ok(marks.length >= 1, 'the steel run is not marked');
    assert.ok(Math.abs(marks[marks.length - 1].y - 0.3) < 0.1, `marked ΔD ${marks[marks.length - 1].y}`);
    // Station health has no K production groups: notes, no canvas.
    const health = st.charts.filter((c) => c.kind === 'station_health');
    assert.ok(health.length >= 1 && health.every((c) => c.baseline === null), 'station health has a baseline?');
    assert.equal(await page.locator('#charts-health canvas').count(), 0);
    assert.equal(await page.locator('#charts-health .baseline-note').count(), health.length);
    assert.match(await page.textContent('#charts-health'), new RegExp(`baseline \\(0 of ${K}\\)`));
    log(`line-a: ${drawn} charts drawn, ${marked} marked points`);
    await page.screenshot({ path: path.join(OUT, 'station.png'), fullPage: true });
    await page.close();
  });

  await check('line-a: the En numbers of CS-1 against line-b are shown as served', async () => {
    const c = await json('/v1/stations/line-a/comparison?with=line-b&serial=CS-1');
    assert.ok(c.items.length >= 10, `${c.items.length} En numbers`);
    const page = await open('/stations/line-a');
    const rows = await page.$$eval('#en-CS-1-line-b tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
    assert.equal(rows.length, c.items.length);
    for (let i = 0; i < rows.length; i++) {
      const e = c.items[i];
      assert.equal(rows[i][0], e.quantity);
      assert.equal(rows[i][7], await page.evaluate((x) => Magcal.fmt(x, 3), e.en), `${e.quantity} En`);
      assert.equal(rows[i][8], e.passed ? 'pass' : 'fail', `${e.quantity} verdict`);
      assert.equal(Number(rows[i][3]), e.runs1);
      assert.equal(Number(rows[i][6]), e.runs2);
    }
    // CS-2 was calibrated at line-a only: no comparison table for it.
    assert.equal(await page.locator('#en-CS-2-line-b').count(), 0);
    await page.close();
  });

  await check('line-b: status baseline (3 of 8) and no chart drawn', async () => {
    const st = await json('/v1/stations/line-b');
    assert.equal(st.status, 'baseline');
    assert.deepEqual(st.baseline, { have: 3, needed: K });
    const page = await open('/stations/line-b');
    assert.match(await page.textContent('#station-status'), new RegExp(`baseline \\(3 of ${K}\\)`));
    assert.equal(await page.locator('canvas').count(), 0);
    const notes = await page.locator('#charts-cs-CS-1 .baseline-note').allTextContents();
    assert.ok(notes.length >= 12, `${notes.length} notes`);
    notes.forEach((n) => assert.match(n, new RegExp(`baseline \\(3 of ${K}\\)`)));
    await page.close();
  });

  await check('index lists both stations with their status', async () => {
    const page = await open('/');
    const text = await page.textContent('#stations-table');
    assert.match(text, /line-a\s*out_of_control/);
    assert.match(text, /line-b\s*baseline/);
    await page.close();
  });
});
