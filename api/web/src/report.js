// GET /calibrations/{id}: the report of one calibration, and its certificate when
// printed. Everything comes from GET /v1/calibrations/{id} (the stored document) and
// GET /v1/calibrations/{id}/figures (computed by the server from the stored samples).
'use strict';

(async () => {
  const { api, el, table, num, fmt, badge, fail, ready, inv3, mulv, mulm, norm, rotX, rotY, rotZ, deg, fieldNse } = Magcal;
  const main = document.getElementById('main');
  const id = decodeURIComponent(location.pathname.split('/')[2] || '');
  const t0 = performance.now();
  let cal, fig;
  // `magcal report ID -o file.html` embeds the two API answers it fetched (a file
  // opened from disk has no server to ask).
  const embedded = document.getElementById('magcal-data');
  try {
    if (embedded) {
      ({ calibration: cal, figures: fig } = JSON.parse(embedded.textContent));
    } else {
      [cal, fig] = await Promise.all([api('/v1/calibrations/' + encodeURIComponent(id)),
        api('/v1/calibrations/' + encodeURIComponent(id) + '/figures')]);
    }
  } catch (e) { fail(main, e); return; }
  performance.mark('magcal-data');
  document.title = `magcal — ${cal.serial} — calibration ${cal.id}`;
  const unit = cal.parameters.unit;
  const q = cal.quality;
  const sp = fig.static_points.items;
  const digest = fig.parameter_digest || 'none (rejected: no parameter set was issued)';

  // Identity on every printed page, and page numbers (CSS page-margin boxes).
  const sheet = [...document.styleSheets].find((s) => (s.href && s.href.endsWith('/assets/magcal.css')) ||
    (s.ownerNode && s.ownerNode.id === 'magcal-css'));
  const quote = (s) => '"' + String(s).replace(/["\\]/g, '') + '"';
  if (sheet) {
    sheet.insertRule(`@page { @top-left { content: ${quote(`magcal calibration certificate · ${cal.serial} · id ${cal.id}`)}; font-size: 8pt; color: #444; }
      @top-right { content: ${quote(cal.status.toUpperCase())}; font-size: 8pt; }
      @bottom-left { content: ${quote('parameter digest ' + digest)}; font-size: 7pt; color: #444; }
      @bottom-right { content: "page " counter(page) " of " counter(pages); font-size: 8pt; } }`, sheet.cssRules.length);
  }

  const sections = [];
  // ---- first screen: verdict, and for a rejected calibration which gate failed and why
  const failed = q.gates.filter((g) => !g.passed);
  sections.push(el('h1', {}, 'Calibration report — ', el('span', { class: 'mono' }, cal.serial)));
  sections.push(el('p', { class: 'identity-line' }, 'Calibration id ', el('code', { id: 'cal-id' }, cal.id),
    ' · parameter digest ', el('code', { id: 'cal-digest' }, digest)));
  sections.push(el('div', { class: 'verdict ' + cal.status, id: 'verdict' },
    el('h2', {}, cal.status === 'accepted' ? `Accepted — parameter set version ${cal.version}` : 'Rejected — no parameter set was issued'),
    failed.length ? el('div', { id: 'failed-gates' }, el('p', {}, `${failed.length} quality gate(s) failed:`),
      el('ul', {}, failed.map((g) => el('li', { class: 'failed-gate' }, el('strong', {}, g.name), ` = ${fmt(g.value)} against the limit ${fmt(g.limit)}: `, g.reason))))
      : el('p', {}, `Every judged quality gate passed. Held-out field error |B̂|−F: rms ${fmt(q.field_error_nT.after.rms)} nT after compensation ` +
        `(${fmt(q.field_error_nT.before.rms)} nT before)` + (q.roll_error_deg ? `; roll error rms ${fmt(q.roll_error_deg.after.rms)}° (${fmt(q.roll_error_deg.before.rms)}° before).` : '.'))));

  // ---- identity
  const site = fig.site, ref = cal.reference_field;
  sections.push(el('h2', {}, '1. Identity'));
  sections.push(table(['Item', 'Value'], [
    ['Calibration id', el('code', {}, cal.id)],
    ['Parameter digest', el('code', {}, digest)],
    ['Serial number', cal.serial],
    ['Status', badge(cal.status)],
    ['Parameter-set version', cal.version === null ? '— (rejected)' : String(cal.version)],
    ['Station', cal.station_id || '—'],
    // The station's control status when this calibration was judged (docs/spec/model.md §16.3).
    ...(cal.station_status ? [['Station status at the time', el('span', { id: 'station-status' },
      `${cal.station_status.summary} (policy ${cal.station_status.policy}, ${cal.station_status.run_kind.replace('_', ' ')} run)`)]] : []),
    ['Created (UTC)', cal.created_at],
    ['Site', `${fmt(site.latitude_deg, 6)}° N, ${fmt(site.longitude_deg, 7)}° E, ${fmt(site.altitude_m, 5)} m above WGS-84; date ${site.date}`],
    ['Reference field model', modelName(ref.source)],
    ['Reference field used', `F = ${fmt(fig.reference_used.total_nT, 7)} nT, I = ${fmt(fig.reference_used.inclination_deg, 6)}°, D = ${fmt(fig.reference_used.declination_deg, 6)}°` +
      (cal.parameters.estimated_field ? ' (I, D estimated by the solver; F from the reference)' : '')],
    ['Method and solver', solverName(cal.method)],
    ['Evaluated on', q.evaluated_on === 'validate' ? 'held-out (validate) segments' : 'fit segments (no held-out data)'],
    ['Samples', `${fig.sample_count} in the request; ${q.samples_used} entered the fit; ${q.outliers_rejected} rejected or down-weighted as outliers`],
    ['Software', `${fig.software.name} ${fig.software.version} (the version that rendered these figures; the record does not store the computing version)`],
  ], { id: 'identity' }));

  // ---- parameters
  const M = cal.parameters.matrix, c = cal.parameters.offset, Minv = inv3(M);
  const std = q.parameter_std || null;
  const axes = ['x', 'y', 'z'];
  const matrixTable = (A, s, digits, idAttr) => table(['', 'x', 'y', 'z'], A.map((row, i) =>
    [axes[i], ...row.map((v, j) => el('td', { class: 'num' }, fmt(v, digits), s ? el('span', { class: 'muted' }, ` ± ${fmt(s[i][j], 2)}`) : ''))]), { id: idAttr });
  sections.push(el('h2', {}, '2. Parameters'));
  sections.push(el('p', { class: 'eq' }, 'Forward model: V = M · B + c'),
    el('p', { class: 'eq' }, 'Compensation: B̂ = M⁻¹ · (V − c)'),
    el('p', {}, `V: raw output in ${unit}; B: field in the sensor body frame in nT; M in ${unit}/nT; c in ${unit}; M⁻¹ (compensation_matrix) in nT/${unit}. ` +
      'Axis order x, y, z: x along the nose (the roll axis), y up and z to the right at zero turntable attitude (docs/spec/model.md §1). ' +
      'Values ± one standard deviation where the method gives one.'));
  sections.push(el('h3', {}, `matrix M (${unit}/nT)`), matrixTable(M, std && std.matrix, 7, 'matrix'));
  sections.push(el('h3', {}, `offset c (${unit})`), table(['', 'x', 'y', 'z'], [['c', ...c.map((v, i) => el('td', { class: 'num' }, fmt(v, 7), std ? el('span', { class: 'muted' }, ` ± ${fmt(std.offset[i], 2)}`) : ''))]], { id: 'offset' }));
  sections.push(el('h3', {}, `compensation_matrix M⁻¹ (nT/${unit})`), matrixTable(Minv, null, 7, 'compensation-matrix'));
  performance.mark('magcal-derive-start');
  const derived = Magcal.derive(M, c, std, unit);
  performance.mark('magcal-derive-end');
  sections.push(el('h3', {}, 'Derived physical parameters'),
    table(['Quantity', 'Value', 'Unit', 'Standard uncertainty u', 'Expanded uncertainty U (k = 2)'],
      derived.map((d) => [d.label, num(d.value, 6), d.unit, num(d.u, 2), num(d.U, 2)]), { id: 'derived' }),
    el('p', { class: 'muted' }, std ? 'u is propagated to first order from the standard deviations of the entries of M and c, taken as uncorrelated ' +
      '(the covariances are not stored); U = 2u covers about 95 % for a normal distribution.' : 'This method gives no parameter uncertainty: u and U are not available.'));

  // ---- uncertainty budget
  sections.push(el('h2', {}, '3. Uncertainty budget of the field and roll figures'));
  performance.mark('magcal-budget-start');
  sections.push(budget());
  performance.mark('magcal-budget-end');

  // ---- gates
  sections.push(el('h2', {}, '4. Quality gates'));
  sections.push(table(['Gate', 'Value', 'Limit', 'Decision rule', 'Verdict', 'Sentence'], q.gates.map((g) => [
    g.name, num(g.value), num(g.limit), rule(g.name),
    g.judged === false ? badge('info') : badge(g.passed ? 'pass' : 'fail'), g.reason || '']), { id: 'gates' }));
  sections.push(el('p', { class: 'muted' }, 'Verdict "info": the value is reported, not judged (nothing to judge it by). The calibration is accepted only when every judged gate passes.'));

  // ---- figures
  sections.push(el('h2', {}, '5. Figures'));
  const charts = el('div', { class: 'charts' });
  sections.push(charts);
  performance.mark('magcal-dom-start');
  main.replaceChildren(...sections);
  performance.mark('magcal-tables');
  // report.html loads Chart.js after this script, so that the two API requests above run
  // while the browser compiles it; the charts wait for it here (it has run by
  // DOMContentLoaded).
  if (typeof Chart === 'undefined') {
    await new Promise((resolve) => document.addEventListener('DOMContentLoaded', resolve, { once: true }));
  }

  const chartDefs = [];
  const add = (key, caption, config, wide) => {
    const canvas = el('canvas', { id: 'fig-' + key });
    charts.append(el('figure', { class: wide ? 'chart-fig wide' : 'chart-fig' }, el('div', { class: 'chart' + (wide ? ' wide' : '') }, canvas), el('figcaption', {}, caption)));
    chartDefs.push([canvas, config]);
  };
  const common = { animation: false, maintainAspectRatio: false, parsing: false, normalized: true,
    devicePixelRatio: window.devicePixelRatio || 1, plugins: { legend: { labels: { boxWidth: 12 } } } };
  // Points are filled, never stroked (a stroke per point doubles the drawing cost in
  // Chromium's software rasteriser), and the dense series are small squares, cheaper
  // to fill than circles and alike at 1 px.
  const scatter = (label, color, data, radius) => ({ label, data, borderColor: color, backgroundColor: color,
    pointRadius: radius || 2.5, pointBorderWidth: 0, pointHoverBorderWidth: 0, pointStyle: radius && radius < 2 ? 'rect' : 'circle', showLine: false });
  const axisTitle = (x, y) => ({ x: { type: 'linear', title: { display: true, text: x } }, y: { type: 'linear', title: { display: true, text: y } } });
  const pointLabel = `held-out ${fig.static_points.kind || ''} point (row index)`;
  add('a', `(a) Field error |B̂|−F per ${fig.evaluated_on === 'validate' ? 'held-out' : 'fit'} point, before (per-axis scale and offset) and after (full model), nT. rms ${fmt(fig.static_points.summary.field_error_nT.before.rms)} → ${fmt(fig.static_points.summary.field_error_nT.after.rms)} nT.`,
    { type: 'scatter', data: { datasets: [scatter('before', '#cf222e', sp.map((p, i) => ({ x: i, y: p.field_error_before_nT }))),
      scatter('after', '#0969da', sp.map((p, i) => ({ x: i, y: p.field_error_after_nT })))] }, options: { ...common, scales: axisTitle(pointLabel.replace('(row index)', 'number'), '|B̂|−F (nT)') } });
  if (fig.static_points.summary.roll_error_deg) {
    add('b', `(b) Roll error per point, before and after, degrees. rms ${fmt(fig.static_points.summary.roll_error_deg.before.rms)}° → ${fmt(fig.static_points.summary.roll_error_deg.after.rms)}°.`,
      { type: 'scatter', data: { datasets: [scatter('before', '#cf222e', sp.map((p, i) => ({ x: i, y: p.roll_error_before_deg }))),
        scatter('after', '#0969da', sp.map((p, i) => ({ x: i, y: p.roll_error_after_deg })))] }, options: { ...common, scales: axisTitle('point number', 'roll error (°)') } });
  }
  fig.residuals.axes.forEach((ax) => {
    const centers = ax.counts.map((_, i) => (ax.bin_edges_nT[i] + ax.bin_edges_nT[i + 1]) / 2);
    add('c-' + ax.axis, `(c) Residual histogram, axis ${ax.axis} (nT): noise level σ = ${fmt(ax.noise_level_nT)} nT (1.4826·MAD, dashed at ±σ), rms ${fmt(ax.rms_nT)} nT` +
      (ax.below + ax.above ? `; ${ax.below + ax.above} value(s) beyond the plotted ±6σ` : '') + '.',
      { type: 'bar', data: { datasets: [{ label: 'samples', data: centers.map((x, i) => ({ x, y: ax.counts[i] })), backgroundColor: '#8250df', barPercentage: 1, categoryPercentage: 1 },
        { type: 'line', label: '±σ noise level', data: [{ x: -ax.noise_level_nT, y: 0 }, { x: -ax.noise_level_nT, y: Math.max(...ax.counts) }, { x: NaN, y: NaN },
          { x: ax.noise_level_nT, y: Math.max(...ax.counts) }, { x: ax.noise_level_nT, y: 0 }], borderColor: '#1f2328', borderDash: [4, 3], pointRadius: 0, spanGaps: false }] },
      options: { ...common, scales: axisTitle(`residual ${ax.axis} (nT)`, 'count') } });
  });
  const dir = fig.direction.points;
  const kinds = [...new Set(fig.residual_series.points.map((p) => p.kind))];
  const kindColor = { roll_sweep: '#0969da', yaw_sweep: '#1a7f37', pitch_sweep: '#bf8700', static: '#cf222e', unknown: '#57606a' };
  add('d-direction', '(d) Coverage: direction of the compensated field in the sensor frame, azimuth atan2(B̂y, B̂x) and elevation asin(B̂z/|B̂|), degrees, by segment kind' +
    (fig.direction.stride > 1 ? ` (decimated: at most one in ${fig.direction.stride} samples of a kind)` : '') + '.',
    { type: 'scatter', data: { datasets: kinds.map((k) => scatter(k, kindColor[k] || '#57606a', dir.filter((p) => p.kind === k).map((p) => ({ x: p.azimuth_deg, y: p.elevation_deg })), 1.2)) },
      options: { ...common, elements: { point: { radius: 1.5 } }, scales: { x: { type: 'linear', min: -180, max: 180, title: { display: true, text: 'azimuth (°)' } }, y: { type: 'linear', min: -90, max: 90, title: { display: true, text: 'elevation (°)' } } } } }, true);
  [['xy', 0, 1], ['xz', 0, 2], ['yz', 1, 2]].forEach(([name, i, j]) => {
    add('d-' + name, `(d) Projection on the ${name.toUpperCase()} plane of the field, before (per-axis conversion) and after compensation, nT.`,
      { type: 'scatter', data: { datasets: [scatter('before', '#cf222e', fig.projections.before.map((p) => ({ x: p[i], y: p[j] })), 1),
        scatter('after', '#0969da', fig.projections.after.map((p) => ({ x: p[i], y: p[j] })), 1)] },
      options: { ...common, elements: { point: { radius: 1 } }, aspectRatio: 1, scales: axisTitle(`B${name[0]} (nT)`, `B${name[1]} (nT)`) } });
  });
  const series = fig.residual_series.points;
  const comps = series.length && series[0].residual_nT ? [0, 1, 2] : [null];
  comps.forEach((a) => {
    const label = a === null ? 'magnitude' : axes[a];
    add('e-' + label, `(e) Residual ${a === null ? '|B̂|−F' : 'on axis ' + label} against sample index, by segment kind, nT` +
      (fig.residual_series.stride > 1 ? ` (decimated: at most one in ${fig.residual_series.stride} samples of a kind)` : '') + '.',
      { type: 'scatter', data: { datasets: kinds.map((k) => scatter(k, kindColor[k] || '#57606a', series.filter((p) => p.kind === k)
        .map((p) => ({ x: p.index, y: a === null ? p.magnitude_residual_nT : p.residual_nT[a] })), 1)) },
      options: { ...common, elements: { point: { radius: 1 } }, scales: axisTitle('sample index', `residual ${label} (nT)`) } }, true);
  });
  // (The first chart lays the page out; time that apart from the drawing.)
  const tLayout = performance.now();
  void charts.offsetWidth;
  const layoutMs = performance.now() - tLayout;
  const chartMs = [];
  const instances = chartDefs.map(([canvas, config]) => {
    const t = performance.now();
    const ch = new Chart(canvas, config);
    chartMs.push(Math.round(performance.now() - t));
    return ch;
  });
  // Charts at print resolution when printed (3 device pixels per CSS pixel), at the
  // screen's own on screen (drawing 4× the pixels would slow every view down).
  const resolution = (print) => {
    for (const ch of instances) {
      ch.options.devicePixelRatio = print ? 3 : (window.devicePixelRatio || 1);
      ch.resize();
    }
  };
  window.matchMedia('print').addEventListener('change', (e) => resolution(e.matches));
  window.addEventListener('beforeprint', () => resolution(true));
  window.addEventListener('afterprint', () => resolution(false));
  performance.mark('magcal-charts');
  window.magcalReport = { calibration: cal, figures: fig, loadedMs: performance.now() - t0, layoutMs, chartMs };
  // A plateau of the thermal model that issued the sensor's current set (docs/spec/api.md §10):
  // its parameters against temperature, this plateau among the others. Not in a saved file.
  if (!embedded && cal.temperature && cal.status === 'accepted') {
    try { await thermalSection(); } catch (e) { main.append(el('p', { class: 'muted' }, 'Thermal model not shown: ' + e.message)); }
  }
  ready(main);

  // ---------------------------------------------------------------- helpers
  async function thermalSection() {
    const set = await api('/v1/sensors/' + encodeURIComponent(cal.serial) + '/parameters');
    if (!set.temperature) return;
    const model = await api('/v1/thermal-models/' + encodeURIComponent(set.calibration_id));
    const k = model.calibrations.indexOf(cal.id);
    if (k < 0) return;
    const plateaus = await Promise.all(model.calibrations.map((p) => (p === cal.id ? cal : api('/v1/calibrations/' + encodeURIComponent(p)))));
    const box = el('div', { class: 'charts', id: 'thermal' });
    main.append(el('h2', {}, 'Parameters against temperature'),
      el('p', { class: 'muted', id: 'thermal-note' }, `This calibration (mean ${fmt(cal.temperature.mean_C, 4)} °C) is plateau ${k + 1} of ` +
        `${plateaus.length} of the thermal model that issued version ${set.version}, the sensor's current parameter set: ` +
        'each point is a plateau with its expanded uncertainty U (k = 2); the line is the fitted model over its range.'), box);
    Magcal.thermalCharts(box, set, plateaus.filter((c) => c.temperature));
  }

  function modelName(source) {
    const names = { igrf14: 'IGRF-14 (International Geomagnetic Reference Field, 14th generation, IAGA 2024)',
      igrf13: 'IGRF-13 (13th generation, IAGA 2019)', wmm2025: 'WMM2025 (World Magnetic Model 2025, NOAA NCEI / BGS)',
      measured: 'none: field measured at the site' };
    if (names[source]) return names[source] + ', evaluated with GeographicLib';
    const m = /^(.*)\+total_nT$/.exec(source);
    return m ? `${names[m[1]] || m[1]} for the direction; F measured at the site by a scalar magnetometer` : source;
  }
  function solverName(method) {
    return { paper: 'paper: the published staged method (sweep extremes, then per-axis terms)',
      linear: 'linear: linear least squares on the attitude-known field',
      robust: 'robust: iteratively reweighted nonlinear least squares (Ceres Solver), also estimating the field direction (I, D)',
      ellipsoid: 'ellipsoid: attitude-free ellipsoid fit to |B| = F' }[method] || method;
  }
  function rule(name) {
    return { residual_rms: 'pass if value ≤ limit (fit rms / noise estimate)', conditioning: 'pass if value ≥ limit (σmin/σmax of M)',
      parameter_std: 'pass if value ≤ limit (largest relative std)', coverage: 'pass if value ≥ limit (fraction of 100 equal-area cells)',
      outlier_fraction: 'pass if value ≤ limit', gain_bounds: 'pass if value ≤ limit (relative gain deviation)',
      offset_bounds: 'pass if value ≤ limit (offset as field, nT)', field_magnitude: 'pass if value ≤ limit (nT)',
      field_direction: 'pass if value ≤ limit (degrees)' }[name] || 'pass if the value is within the limit';
  }

  // The uncertainty budget: what limits the field and roll figures.
  function budget() {
    const noise = fig.residuals.axes.map((a) => a.noise_level_nT);
    const sigmaN = Math.sqrt(noise.reduce((s, x) => s + x * x, 0) / noise.length);
    const F = fig.reference_used.total_nT;
    const b = fieldNse(F, fig.reference_used.inclination_deg, fig.reference_used.declination_deg);
    const angleU = Number(new URLSearchParams(location.search).get('turntable_u_deg') || 0.01);
    // Roll sensitivity to a field error: 1/B⊥, B⊥ the field across the nose at each point.
    const perp = sp.filter((p) => p.yaw_deg !== undefined).map((p) => {
      const body = mulv(mulm(rotX(p.roll_deg * deg), mulm(rotZ(p.pitch_deg * deg), rotY(p.yaw_deg * deg))), b);
      return Math.hypot(body[1], body[2]);
    });
    const rms = (xs) => xs.length ? Math.sqrt(xs.reduce((s, x) => s + x * x, 0) / xs.length) : null;
    const invPerp = perp.length ? rms(perp.map((x) => 1 / x)) : null;
    // Parameter uncertainty carried to |B̂| at each held-out point (first order, uncorrelated).
    let uFparam = null;
    if (std) {
      // The perturbed pairs (M⁻¹, c), ± 0.01 σ of one parameter each, shared by every point.
      const pairs = [];
      for (let r = 0; r < 3; r++) {
        for (let k = 0; k < 3; k++) {
          const s = std.matrix[r][k]; if (!(s > 0)) continue;
          const mp = M.map((row) => row.slice()); mp[r][k] += 0.01 * s;
          const mm = M.map((row) => row.slice()); mm[r][k] -= 0.01 * s;
          pairs.push([[inv3(mp), c], [inv3(mm), c]]);
        }
        const s = std.offset[r]; if (!(s > 0)) continue;
        const cp = c.slice(); cp[r] += 0.01 * s; const cm = c.slice(); cm[r] -= 0.01 * s;
        pairs.push([[Minv, cp], [Minv, cm]]);
      }
      const per = sp.map((p) => {
        const f = ([Mi, cc]) => norm(mulv(Mi, p.v.map((x, i) => x - cc[i])));
        let s2 = 0;
        for (const [plus, minus] of pairs) {
          const d = (f(plus) - f(minus)) / 0.02; s2 += d * d;
        }
        return Math.sqrt(s2);
      });
      uFparam = rms(per);
    }
    const src = cal.reference_field.source;
    const measuredF = src === 'measured' || src.endsWith('+total_nT');
    const robust = !!cal.parameters.estimated_field;
    const H = F * Math.cos(fig.reference_used.inclination_deg * deg);
    const uD = Math.sqrt(0.26 ** 2 + (5417 / H) ** 2);
    const rows = [
      ['Sensor noise', `σ = ${fmt(sigmaN)} nT per axis (residual histograms, 1.4826·MAD)`, num(sigmaN, 3),
        num(invPerp === null ? null : sigmaN * invPerp / deg, 3), 'Random; averages down over repeated samples of one attitude.'],
      ['Turntable angle', `u(θ) = ${fmt(angleU)}° (the station's declared encoder uncertainty; not stored with the calibration, set with ?turntable_u_deg=)`,
        num(0, 1), num(angleU, 3), '|B̂| does not depend on the angles; the roll error takes the roll angle error one for one.'],
      ['Parameter uncertainty', std ? 'the standard deviations of M and c carried to each held-out point' : 'not available for this method',
        num(uFparam, 3), '—', 'rms over the held-out points; roll: second order for small errors.'],
      ['Reference model', measuredF ? 'F measured at the site by a scalar magnetometer (its uncertainty is the station\'s, not stored)'
        : `${src}: 1σ global error F 138 nT, I 0.20°, D √(0.26² + (5417 nT/H)²)° = ${fmt(uD, 3)}° here (WMM2025 error model)`,
        measuredF ? '—' : num(138, 3), robust ? num(0, 1) : num(Math.hypot(0.20, uD), 3),
        (robust ? 'The solver estimated I and D, so the model direction does not enter the roll figures; ' : 'Upper bound: a direction error of the reference turns into a roll error of up to its size; ') +
        'a model F error scales every gain (it is absorbed by M, not seen by |B̂|−F).'],
    ];
    return el('div', { id: 'budget' },
      table(['Source', 'Value and origin', 'u(ΔF) nT', 'u(Δγ) °', 'Note'], rows),
      el('p', {}, 'Reference model uncertainty: IGRF-14 publishes no global uncertainty; the figures above are the global average 1σ error model of ' +
        'the WMM2025 Technical Report (NOAA NCEI and British Geological Survey, "The US/UK World Magnetic Model for 2025–2030", December 2024), ' +
        'dominated by the crustal field that neither model contains, so they stand for both.'),
      el('p', { id: 'traceability' }, el('strong', {}, 'Traceability. '), 'These figures are traceable to the reference field model ' +
        `(${src}) and to the turntable's angles, not to SI: no calibrated magnetic-field standard was used. ` +
        'A total intensity measured at the site with a calibrated scalar magnetometer would tie the gain scale to SI.'));
  }
})();
