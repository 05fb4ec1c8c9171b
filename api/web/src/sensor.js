// GET /sensors/{serial}: every calibration of one sensor (newest first) with its
// verdict and figures, and the drift of its derived parameters across the accepted
// versions with expanded-uncertainty bars (k = 2), and its acceptance checks (checks.js).
// When the current parameter set is a thermal one (docs/spec/api.md §4.3, §10), each derived
// parameter against temperature: the plateau calibrations' estimates with their U bars and the
// fitted model's curve.
'use strict';

(async () => {
  const { api, el, table, num, badge, fail, ready, fmt } = Magcal;
  const main = document.getElementById('main');
  const serial = decodeURIComponent(location.pathname.split('/')[2] || '');
  document.title = 'magcal — ' + serial;
  try {
    const items = [];
    let token = '';
    for (let page = 0; page < 10; page++) {  // at most 10 000 calibrations
      const r = await api('/v1/sensors/' + encodeURIComponent(serial) + '/calibrations?page_size=1000' +
        (token ? '&page_token=' + encodeURIComponent(token) : ''));
      items.push(...r.items);
      token = r.next_page_token || '';
      if (!token) break;
    }
    const checks = (await api('/v1/sensors/' + encodeURIComponent(serial) + '/checks?limit=1000')).items;
    const accepted = items.filter((c) => c.status === 'accepted').sort((a, b) => a.version - b.version);
    const rows = items.map((c) => {
      const q = c.quality, roll = q.roll_error_deg;
      return [el('a', { href: '/calibrations/' + c.id }, c.created_at), badge(c.status),
        c.version === null ? '—' : 'v' + c.version, c.method,
        num(q.field_error_nT.before.rms), num(q.field_error_nT.after.rms),
        num(roll ? roll.before.rms : null), num(roll ? roll.after.rms : null),
        q.passed ? '' : (q.reasons || []).join(' ')];
    });
    // The current set may be a thermal one, newer than every accepted calibration.
    const current = accepted.length ? await api('/v1/sensors/' + encodeURIComponent(serial) + '/parameters') : null;
    const thermal = current && current.temperature ? current.temperature : null;
    main.replaceChildren(
      el('h1', {}, 'Sensor ', el('span', { class: 'mono' }, serial)),
      el('p', { id: 'current' }, current ? `Current parameter set: version ${current.version} (${current.created_at})` +
        (thermal ? `, thermal: T₀ ${fmt(thermal.t0_C, 4)} °C, valid over ${fmt(thermal.range_C[0], 4)} … ${fmt(thermal.range_C[1], 4)} °C, order ${thermal.order}; ` : ', ')
        : 'No accepted parameter set. ', `${items.length} calibration(s), ${accepted.length} accepted.`),
      el('h2', {}, 'History'),
      table(['Created', 'Verdict', 'Version', 'Method', '|B|−F rms before nT', 'after nT',
        'Roll rms before °', 'after °', 'Why rejected'], rows, { id: 'history' }),
      el('h2', {}, 'Parameter drift across versions'),
      el('p', { class: 'muted' }, 'Each point is one accepted version; the bar is its expanded uncertainty U (k = 2) ' +
        'propagated from the parameter standard deviations.'),
      el('div', { class: 'charts', id: 'drift' }),
      ...MagcalChecks(checks, 'checks'));
    const groups = [['Axis gains', 'gain_'], ['Hard-iron offsets (nT)', 'hard_iron_'],
      ['Non-orthogonality (arcmin)', 'nonorth_'], ['Misalignment (arcmin)', 'misalign_']];
    const derived = accepted.map((c) => Magcal.derive(c.parameters.matrix, c.parameters.offset,
      c.quality.parameter_std, c.parameters.unit));
    const colors = ['#0969da', '#bf3989', '#1a7f37'];
    for (const [title, prefix] of groups) {
      const canvas = el('canvas', { id: 'drift-' + prefix.replace(/_$/, '') });
      document.getElementById('drift').append(el('figure', {}, el('div', { class: 'chart' }, canvas), el('figcaption', {}, title)));
      if (!accepted.length) continue;
      const keys = derived[0].filter((d) => d.key.startsWith(prefix)).map((d) => d.key);
      const datasets = [];
      keys.forEach((key, i) => {
        const pts = derived.map((d, v) => ({ x: accepted[v].version, d: d.find((q) => q.key === key) }));
        datasets.push({ type: 'line', label: key.slice(prefix.length), showLine: true, borderColor: colors[i],
          backgroundColor: colors[i], data: pts.map((p) => ({ x: p.x, y: p.d.value })) });
        datasets.push({ type: 'bar', label: key.slice(prefix.length) + ' ± U', backgroundColor: colors[i] + '66',
          barThickness: 4, data: pts.map((p) => ({ x: p.x, y: p.d.U === null ? [p.d.value, p.d.value] : [p.d.value - p.d.U, p.d.value + p.d.U] })) });
      });
      new Chart(canvas, { data: { datasets }, options: { animation: false, maintainAspectRatio: false,
        scales: { x: { type: 'linear', title: { display: true, text: 'version' }, ticks: { stepSize: 1, precision: 0 } },
          y: { title: { display: true, text: title } } },
        plugins: { tooltip: { callbacks: { label: (ctx) => ctx.dataset.label + ': ' + (Array.isArray(ctx.raw.y) ? ctx.raw.y.map((v) => fmt(v, 6)).join(' … ') : fmt(ctx.raw.y, 6)) } } } } });
    }
    if (thermal) {
      const model = await api('/v1/thermal-models/' + encodeURIComponent(current.calibration_id));
      const byId = new Map(items.map((c) => [c.id, c]));
      const plateaus = model.calibrations.map((id) => byId.get(id)).filter((c) => c && c.temperature);
      const box = el('div', { class: 'charts', id: 'thermal' });
      main.append(el('h2', {}, 'Parameters against temperature'),
        el('p', { class: 'muted' }, `The thermal model of version ${current.version}: each point is one of its ${plateaus.length} plateau ` +
          'calibrations at its mean temperature, with its expanded uncertainty U (k = 2); the line is the fitted model over its range.'),
        box);
      Magcal.thermalCharts(box, current, plateaus);
    }
    ready(main);
  } catch (e) { fail(main, e); }
})();
