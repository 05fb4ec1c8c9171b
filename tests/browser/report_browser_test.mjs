// The report pages in a real browser: Debian's chromium, headless, driven by
// playwright-core (api/web/node_modules), against the real magcal-server with simulated
// calibrations: a full two-repetition one (magcal simulate defaults), a second reduced
// one (a second version, for the drift) and a rejected one.
//   - every page loads with no console error and no request outside 127.0.0.1;
//   - every chart exists and its plotted data equal GET /v1/calibrations/{id}/figures;
//   - a rejected report names the failed gate and why in the first screen;
//   - screenshots of each page and the printed report (PDF -> PNG with pdftoppm) are
//     written to OUT_DIR; each printed page carries the calibration id and digest;
//   - printed on A4 and US Letter, portrait, a small and a full-size run: no element of the
//     report crosses the printable width (report-{small,full}-{A4,Letter}.pdf in OUT_DIR);
//   - time to interactive of the full report (navigation start -> every chart drawn);
//   - keys: no key sees nothing, a reader key sees reports but cannot submit, a
//     station key reads too, only an admin lists keys;
//   - `magcal report ID -o file.html` writes a report that opens from disk, no server.
// Usage: node report_browser_test.mjs (paths from the environment, set by CTest):
//   MAGCAL_SERVER, MAGCAL_CLI, MAGCAL_GEOMAG_DIR, MAGCAL_WEB_DIR, OUT_DIR,
//   CHROMIUM (default /usr/bin/chromium), MAGCAL_REPORT_BUDGET_MS (fail above it; unset: report only).
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';
import { env, harness } from './harness.mjs';

const SERVER = env('MAGCAL_SERVER'), CLI = env('MAGCAL_CLI'), WEB = env('MAGCAL_WEB_DIR');
const OUT = env('OUT_DIR'), CHROMIUM = env('CHROMIUM', '/usr/bin/chromium');
const BUDGET = process.env.MAGCAL_REPORT_BUDGET_MS ? Number(process.env.MAGCAL_REPORT_BUDGET_MS) : null;
const { chromium } = await import(path.join(WEB, 'node_modules/playwright-core/index.mjs'));

const run = harness('browser');
const { tmp, log, check } = run;
fs.mkdirSync(OUT, { recursive: true });

await run.main(async () => {
  // ---- the server on a free loopback port, fresh database
  const { db, base } = await run.startServer(SERVER);
  let authHeader = {};
  const api = async (p, init = {}) => fetch(base + p, { ...init, headers: { ...authHeader, ...(init.headers || {}) } });
  const json = async (p) => { const r = await api(p); const t = await r.text(); assert.equal(r.status, 200, `${p}: ${r.status} ${t}`); return JSON.parse(t); };

  // ---- simulated calibrations
  const simulate = (file, extra) => {
    execFileSync(CLI, ['simulate', '-o', file, ...extra], { stdio: ['ignore', 'ignore', 'inherit'] });
    return fs.readFileSync(file, 'utf8');
  };
  const submit = async (serial, body) => {
    const r = await api(`/v1/sensors/${serial}/calibrations`, { method: 'POST', body, headers: { 'Content-Type': 'application/json' } });
    const text = await r.text();
    assert.equal(r.status, 201, text);
    return JSON.parse(text);
  };
  const serial = 'SN-BROWSER-1';
  const full = simulate(path.join(tmp, 'full.json'), ['--seed', '11']);
  const fullCal = await submit(serial, full);
  log('full calibration', fullCal.id, fullCal.status, `${(full.length / 1e6).toFixed(1)} MB`);
  const reduced = simulate(path.join(tmp, 'reduced.json'), ['--seed', '12', '--samples-per-turn', '36', '--turns', '1']);
  const secondCal = await submit(serial, reduced);
  const rejectBody = JSON.parse(reduced);
  rejectBody.gates = { coverage: 0.999 };
  const rejectedCal = await submit(serial, JSON.stringify(rejectBody));
  const rejectedOnly = await submit('SN-BROWSER-R', JSON.stringify(rejectBody));  // never accepted
  assert.equal(fullCal.status, 'accepted', JSON.stringify(fullCal.quality.reasons));
  assert.equal(secondCal.status, 'accepted', JSON.stringify(secondCal.quality.reasons));
  assert.equal(rejectedCal.status, 'rejected');

  // ---- the browser: Debian's chromium, fresh profile, nothing leaves the machine
  const launch = (profile) => run.launch(chromium, CHROMIUM, profile);
  await launch(path.join(tmp, 'profile'));
  const open = (url, opts) => run.open(base, url, opts);
  const chartData = run.chartData;

  await check('home page lists every sensor (also a rejected-only one) with its current version and latest calibrations', async () => {
    const page = await open('/');
    const text = await page.textContent('#sensors');
    assert.match(text, /SN-BROWSER-1/);
    assert.match(text, /v2/);
    // A sensor whose calibrations were all rejected is listed too (GET /v1/sensors).
    assert.match(text, /SN-BROWSER-R\s*none accepted\s*0 accepted, 1 rejected/);
    assert.equal(await page.locator('#sensors a.cal-link').count(), 4);
    assert.equal(await page.locator(`#sensors a[href="/calibrations/${rejectedOnly.id}"]`).count(), 1);
    await page.screenshot({ path: path.join(OUT, 'home.png'), fullPage: true });
    await page.close();
  });

  await check('sensor page: history and drift charts with uncertainty bars', async () => {
    const page = await open('/sensors/' + serial);
    assert.equal(await page.locator('#history tbody tr').count(), 3);
    const charts = await chartData(page);
    for (const id of ['drift-gain', 'drift-hard_iron', 'drift-nonorth', 'drift-misalign']) {
      assert.ok(charts[id], id);
      assert.equal(charts[id].length, 6, id);  // 3 components × (value, ±U)
      assert.deepEqual(charts[id][0].data.map((p) => p.x), [1, 2], id);
    }
    const gainX = charts['drift-gain'][0].data.map((p) => p.y);
    const expected = [fullCal, secondCal].map((c) => Math.hypot(...c.parameters.matrix[0]));
    gainX.forEach((g, i) => assert.ok(Math.abs(g - expected[i]) <= 1e-12 * expected[i], `gain x v${i + 1}`));
    await page.screenshot({ path: path.join(OUT, 'sensor.png'), fullPage: true });
    await page.close();
  });

  const reportLoads = [];
  await check('full report: every chart plots the figures resource; print identity; PDF', async () => {
    const fig = await json(`/v1/calibrations/${fullCal.id}/figures`);
    // Time to interactive: navigation start -> data fetched, tables and every chart drawn.
    for (let i = 0; i < 3; i++) {
      const p = await open('/calibrations/' + fullCal.id);
      reportLoads.push(await p.evaluate(() => window.magcalReadyAt));
      // Where the time went (ms since navigation start), for docs/benchmarks.md.
      const phases = await p.evaluate(() => {
        const mark = (n) => Math.round((performance.getEntriesByName(n)[0] || {}).startTime);
        const nav = performance.getEntriesByType('navigation')[0];
        const res = performance.getEntriesByType('resource').map((e) =>
          `${e.name.replace(/^.*\//, '')} ${Math.round(e.startTime)}-${Math.round(e.responseEnd)} (${e.transferSize} B)`);
        return `html ${Math.round(nav.responseEnd)}, scripts run ${Math.round(nav.domContentLoadedEventStart)}, ` +
          `data ${mark('magcal-data')}, derive ${mark('magcal-derive-start')}-${mark('magcal-derive-end')}, ` +
          `budget ${mark('magcal-budget-start')}-${mark('magcal-budget-end')}, dom ${mark('magcal-dom-start')}, ` +
          `tables ${mark('magcal-tables')}, charts ${mark('magcal-charts')}, ` +
          `ready ${Math.round(window.magcalReadyAt)}; layout ${Math.round(window.magcalReport.layoutMs)} ms, ` +
          `each chart ${window.magcalReport.chartMs.join('/')} ms; ${res.join('; ')}`;
      });
      log(`report load ${i + 1}: ${phases}`);
      if (i < 2) await p.close(); else var page = p;  // eslint-disable-line no-var
    }
    const charts = await chartData(page);
    const sp = fig.static_points.items;
    const same = (id, label, expected) => {
      const ds = charts[id] && charts[id].find((d) => d.label === label);
      assert.ok(ds, `${id}/${label} missing`);
      assert.deepEqual(ds.data, expected, `${id}/${label}`);
    };
    same('fig-a', 'before', sp.map((p, i) => ({ x: i, y: p.field_error_before_nT })));
    same('fig-a', 'after', sp.map((p, i) => ({ x: i, y: p.field_error_after_nT })));
    same('fig-b', 'before', sp.map((p, i) => ({ x: i, y: p.roll_error_before_deg })));
    same('fig-b', 'after', sp.map((p, i) => ({ x: i, y: p.roll_error_after_deg })));
    for (const ax of fig.residuals.axes) {
      same('fig-c-' + ax.axis, 'samples', ax.counts.map((n, i) => ({ x: (ax.bin_edges_nT[i] + ax.bin_edges_nT[i + 1]) / 2, y: n })));
    }
    const kinds = [...new Set(fig.residual_series.points.map((p) => p.kind))];
    assert.ok(kinds.length >= 3, 'segment kinds ' + kinds);
    for (const k of kinds) {
      same('fig-d-direction', k, fig.direction.points.filter((p) => p.kind === k).map((p) => ({ x: p.azimuth_deg, y: p.elevation_deg })));
      ['x', 'y', 'z'].forEach((a, i) => same('fig-e-' + a, k, fig.residual_series.points.filter((p) => p.kind === k).map((p) => ({ x: p.index, y: p.residual_nT[i] }))));
    }
    [['xy', 0, 1], ['xz', 0, 2], ['yz', 1, 2]].forEach(([n, i, j]) => {
      same('fig-d-' + n, 'before', fig.projections.before.map((p) => ({ x: p[i], y: p[j] })));
      same('fig-d-' + n, 'after', fig.projections.after.map((p) => ({ x: p[i], y: p[j] })));
    });
    assert.equal(Object.keys(charts).length, 12);
    // The figures equal what the calibration reports.
    const s = fig.static_points.summary;
    for (const [k, v] of [['field_error_nT', s.field_error_nT], ['roll_error_deg', s.roll_error_deg]]) {
      for (const ba of ['before', 'after']) {
        for (const st of ['rms', 'max']) {
          const want = fullCal.quality[k][ba][st];
          assert.ok(Math.abs(v[ba][st] - want) <= 1e-9 * Math.abs(want) + 1e-12, `${k}.${ba}.${st}: ${v[ba][st]} vs ${want}`);
        }
      }
    }
    assert.match(await page.textContent('#verdict'), /Accepted/);
    assert.match(await page.textContent('#traceability'), /not to SI/);
    assert.ok((await page.locator('#derived tbody tr').count()) >= 12);
    await page.screenshot({ path: path.join(OUT, 'report.png'), fullPage: true });
    await page.screenshot({ path: path.join(OUT, 'report-first-screen.png') });
    await page.emulateMedia({ media: 'print' });
    const pdf = path.join(OUT, 'report.pdf');
    await page.pdf({ path: pdf, format: 'A4', printBackground: true, preferCSSPageSize: true });
    for (const f of fs.readdirSync(OUT).filter((f) => /^report-page-\d+\.png$/.test(f))) fs.rmSync(path.join(OUT, f));
    execFileSync('pdftoppm', ['-png', '-r', '70', pdf, path.join(OUT, 'report-page')]);
    const pages = execFileSync('pdftotext', ['-layout', pdf, '-'], { encoding: 'utf8' }).split('\f').filter((t) => t.trim());
    assert.ok(pages.length >= 2, `${pages.length} printed pages`);
    pages.forEach((t, i) => {
      assert.ok(t.includes(fullCal.id), `printed page ${i + 1} lacks the calibration id`);
      assert.ok(t.replace(/\s+/g, '').includes(fig.parameter_digest), `printed page ${i + 1} lacks the digest`);
      assert.match(t, new RegExp(`page ${i + 1} of ${pages.length}`));
      assert.ok(!t.includes('OpenAPI'), 'navigation/footer printed');
    });
    log(`report printed on ${pages.length} A4 pages`);
    await page.close();
  });

  // The printed report on A4 and US Letter, portrait: every element of the page inside the
  // printable width (the paper less the 12 mm side margins of the print stylesheet), for a
  // small run and a full-size one. The page is laid out for the screen first and then for
  // print, as when a person prints it; the layout is measured at the printable width with
  // the print stylesheet, then printed to PDF.
  await check('printed report: every chart, table and caption inside the printable width of A4 and Letter', async () => {
    const cssPx = (mm) => (mm / 25.4) * 96;
    // Two frames: the stylesheet of the new medium applied, the charts' resize observers run.
    const settle = (page) => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    for (const [cal, run] of [[secondCal, 'small'], [fullCal, 'full']]) {
      const page = await open('/calibrations/' + cal.id);
      for (const [format, widthMm, heightMm] of [['A4', 210, 297], ['Letter', 215.9, 279.4]]) {
        // Back to the screen's layout before each paper, as a person prints from the screen.
        await page.emulateMedia({ media: 'screen' });
        await page.setViewportSize({ width: 1280, height: 900 });
        await settle(page);
        const width = Math.floor(cssPx(widthMm - 24));
        await page.emulateMedia({ media: 'print' });
        await page.setViewportSize({ width, height: Math.floor(cssPx(heightMm - 32)) });
        await settle(page);
        const crossing = await page.evaluate((limit) => [...document.querySelectorAll('main, main *')]
          .map((e) => [e, e.getBoundingClientRect()])
          .filter(([, b]) => b.width > 0 && b.height > 0 && (b.right > limit + 0.5 || b.left < -0.5))
          .map(([e, b]) => `${e.tagName.toLowerCase()}${e.id ? '#' + e.id : ''}${typeof e.className === 'string' && e.className ? '.' + e.className.trim().split(/\s+/).join('.') : ''} ` +
            `[${b.left.toFixed(0)}, ${b.right.toFixed(0)}] px`), width);
        const scroll = await page.evaluate(() => document.documentElement.scrollWidth);
        assert.deepEqual(crossing.slice(0, 12), [], `${run} run on ${format}: ${crossing.length} element(s) cross the printable width of ${width} px`);
        assert.ok(scroll <= width, `${run} run on ${format}: the page is ${scroll} px wide, the printable width ${width} px`);
        const pdf = path.join(OUT, `report-${run}-${format}.pdf`);
        await page.pdf({ path: pdf, format, printBackground: true });
        const pages = execFileSync('pdftotext', ['-layout', pdf, '-'], { encoding: 'utf8' }).split('\f').filter((t) => t.trim());
        assert.ok(pages.length >= 2, `${run} run on ${format}: ${pages.length} printed pages`);
        log(`${run} run printed on ${pages.length} ${format} pages, nothing beyond ${width} px`);
      }
      await page.close();
    }
  });

  await check('rejected report shows the failed gate and why in the first screen', async () => {
    const page = await open('/calibrations/' + rejectedCal.id);
    const box = await page.locator('#failed-gates').boundingBox();
    assert.ok(box && box.y + box.height <= 900, 'failed gates not in the first screen');
    const text = await page.textContent('#failed-gates');
    assert.match(text, /coverage/);
    const gate = rejectedCal.quality.gates.find((g) => g.name === 'coverage');
    assert.ok(text.includes(gate.reason));
    await page.screenshot({ path: path.join(OUT, 'report-rejected.png') });
    await page.close();
  });


  // ---- keys and roles: open mode ends with the first key
  const key = (role) => execFileSync(SERVER, ['keys', 'create', '--db', db, '--role', role, '--label', 'browser test'],
    { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }).trim();
  const reader = key('reader'), station = key('station'), admin = key('admin');
  // A fresh profile: the first one's HTTP cache holds the (immutable) calibration answers.
  await run.browser.close();
  await launch(path.join(tmp, 'profile-keys'));
  await check('no key: the page shows the 401 and no data', async () => {
    const page = await open('/calibrations/' + fullCal.id, { expectErrors: true, ready: 'error' });
    assert.match(await page.textContent('#error'), /401/);
    assert.equal(await page.locator('canvas').count(), 0);
    assert.ok(await page.isVisible('#keyform'));
    await page.close();
  });
  await check('reader key: sees the report and the sensor, may not submit or list keys', async () => {
    const page = await open(`/calibrations/${fullCal.id}#key=${reader}`);
    assert.equal(await page.locator('canvas').count(), 12);
    await page.close();
    const s = await open(`/sensors/${serial}#key=${reader}`);
    await s.close();
    authHeader = { Authorization: 'Bearer ' + reader };
    const post = await api(`/v1/sensors/${serial}/calibrations`, { method: 'POST', body: reduced, headers: { 'Content-Type': 'application/json' } });
    assert.equal(post.status, 403);
    assert.equal((await api('/v1/keys')).status, 403);
  });
  await check('station key reads reports; only admin lists keys', async () => {
    const page = await open(`/calibrations/${rejectedCal.id}#key=${station}`);
    await page.close();
    authHeader = { Authorization: 'Bearer ' + station };
    assert.equal((await api('/v1/keys')).status, 403);
    authHeader = { Authorization: 'Bearer ' + admin };
    assert.equal((await api('/v1/keys')).status, 200);
  });

  await check('magcal report ID -o file.html: the report opens from disk with no server', async () => {
    const file = path.join(OUT, 'report-export.html');
    execFileSync(CLI, ['--server', base, '--key', reader, '--quiet', 'report', fullCal.id, '-o', file]);
    const page = await run.browser.newPage();
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto('file://' + file);
    await page.waitForFunction(() => document.body.dataset.ready === 'true', null, { timeout: 30000 });
    assert.deepEqual(errors, []);
    assert.equal(await page.locator('canvas').count(), 12);
    assert.ok((await page.textContent('#cal-id')).includes(fullCal.id));
    await page.close();
  });
  assert.equal(reportLoads.length, 3, 'the full report never loaded');
  const median = [...reportLoads].sort((a, b) => a - b)[1];
  log(`full report interactive (navigation start -> every chart drawn): ${reportLoads.map((x) => x.toFixed(0)).join(', ')} ms, median ${median.toFixed(0)} ms`);
  fs.writeFileSync(path.join(OUT, 'report-interactive-ms.txt'), `${median.toFixed(0)}\n`);
  if (BUDGET !== null) {
    await check(`full report interactive in <= ${BUDGET} ms`, async () => assert.ok(median <= BUDGET, `${median.toFixed(0)} ms`));
  }
}, () => log(`outputs in ${OUT}`));
