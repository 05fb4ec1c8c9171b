// Shared by the pages: API access with the session's key, DOM and number helpers.
// The key: none in open mode; else "#key=<token>" in the address (taken once, then
// removed from it) or the key field, kept in sessionStorage and sent as a Bearer token.
'use strict';

const Magcal = (() => {
  const KEY = 'magcal.key';
  const m = location.hash.match(/(?:^#|&)key=([^&]+)/);
  if (m) {
    sessionStorage.setItem(KEY, decodeURIComponent(m[1]));
    history.replaceState(null, '', location.pathname + location.search);
  }

  class ApiError extends Error {
    constructor(status, detail) {
      super(detail);
      this.status = status;
    }
  }

  /** GET `path` as JSON; `cache` is fetch's (e.g. 'no-store' where a 304 would keep a stale body). */
  async function api(path, cache) {
    const headers = { Accept: 'application/json' };
    const key = sessionStorage.getItem(KEY);
    if (key) headers.Authorization = 'Bearer ' + key;
    const res = await fetch(path, { headers, cache: cache || 'default' });
    const text = await res.text();
    let body = null;
    try { body = text ? JSON.parse(text) : null; } catch (e) { body = null; }
    if (!res.ok) {
      const detail = body && (body.detail || body.title) ? (body.detail || body.title) : res.statusText;
      throw new ApiError(res.status, detail);
    }
    return body;
  }

  /** Element builder: el('td', {class: 'num'}, 'text', child...). */
  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === undefined || v === null || v === false) continue;
      if (k === 'class') e.className = v; else if (k === 'text') e.textContent = v; else e.setAttribute(k, v);
    }
    for (const c of children.flat()) {
      if (c === null || c === undefined) continue;
      e.append(c instanceof Node ? c : document.createTextNode(String(c)));
    }
    return e;
  }

  function table(headers, rows, attrs) {
    return el('table', attrs || {},
      el('thead', {}, el('tr', {}, headers.map((h) => el('th', {}, h)))),
      el('tbody', {}, rows.map((r) => el('tr', {}, r.map((c) => (c instanceof Node && c.tagName === 'TD') ? c : el('td', {}, c))))));
  }
  const num = (x, digits) => el('td', { class: 'num' }, fmt(x, digits));

  function fmt(x, digits) {
    if (x === null || x === undefined || Number.isNaN(x)) return '—';
    if (typeof x !== 'number') return String(x);
    const d = digits === undefined ? 4 : digits;
    if (x !== 0 && (Math.abs(x) < 1e-3 || Math.abs(x) >= 1e6)) return x.toExponential(d - 1);
    return x.toPrecision(d).replace(/(\.\d*?)0+$/, '$1').replace(/\.$/, '');
  }

  function badge(status) { return el('span', { class: 'badge ' + status }, status); }

  /** Shows an API failure in place of the page's content; 401 brings the key field. */
  function fail(main, err) {
    main.replaceChildren(el('div', { class: 'error', id: 'error' },
      el('strong', {}, err.status ? `HTTP ${err.status}: ` : 'Error: '), err.message));
    if (err.status === 401) {
      const form = document.getElementById('keyform');
      form.hidden = false;
      form.addEventListener('submit', (ev) => {
        ev.preventDefault();
        sessionStorage.setItem(KEY, document.getElementById('key').value.trim());
        location.reload();
      });
    }
    main.setAttribute('aria-busy', 'false');
    document.body.dataset.ready = 'error';
  }

  /** Marks the page interactive once what it drew has been painted (next frame). */
  function ready(main) {
    main.setAttribute('aria-busy', 'false');
    requestAnimationFrame(() => setTimeout(() => {
      window.magcalReadyAt = performance.now();  // since navigation start
      document.body.dataset.ready = 'true';
    }, 0));
  }

  // --- small linear algebra for 3×3 matrices (arrays of rows) ---
  const det3 = (a) => a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
    a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  /** Inverse by the adjugate, written out (the report calls it thousands of times). */
  function inv3(a) {
    const [[a00, a01, a02], [a10, a11, a12], [a20, a21, a22]] = a;
    const d = det3(a);
    return [[(a11 * a22 - a12 * a21) / d, (a02 * a21 - a01 * a22) / d, (a01 * a12 - a02 * a11) / d],
      [(a12 * a20 - a10 * a22) / d, (a00 * a22 - a02 * a20) / d, (a02 * a10 - a00 * a12) / d],
      [(a10 * a21 - a11 * a20) / d, (a01 * a20 - a00 * a21) / d, (a00 * a11 - a01 * a10) / d]];
  }
  const mulv = (a, v) => a.map((r) => r[0] * v[0] + r[1] * v[1] + r[2] * v[2]);
  const mulm = (a, b) => a.map((r) => [0, 1, 2].map((j) => r[0] * b[0][j] + r[1] * b[1][j] + r[2] * b[2][j]));
  const tr = (a) => [0, 1, 2].map((i) => [0, 1, 2].map((j) => a[j][i]));
  const norm = (v) => Math.hypot(v[0], v[1], v[2]);

  // Passive rotations of docs/spec/model.md §2.1 (radians): NSE navigation -> body.
  const rotY = (b) => [[Math.cos(b), 0, -Math.sin(b)], [0, 1, 0], [Math.sin(b), 0, Math.cos(b)]];
  const rotZ = (a) => [[Math.cos(a), Math.sin(a), 0], [-Math.sin(a), Math.cos(a), 0], [0, 0, 1]];
  const rotX = (g) => [[1, 0, 0], [0, Math.cos(g), Math.sin(g)], [0, -Math.sin(g), Math.cos(g)]];
  const deg = Math.PI / 180;
  /** Reference field NSE (nT) from F, I, D (degrees). */
  function fieldNse(F, I, D) {
    const n = F * Math.cos(I * deg) * Math.cos(D * deg), e = F * Math.cos(I * deg) * Math.sin(D * deg);
    return [n, -F * Math.sin(I * deg), e];
  }

  return { api, el, table, num, fmt, badge, fail, ready, inv3, mulv, mulm, tr, norm, rotX, rotY, rotZ, deg, fieldNse, ApiError };
})();

// Physical parameters derived from V = M·B + c (docs/spec/model.md §4.5), with standard
// uncertainties propagated to first order from the per-entry standard deviations of
// M and c (quality.parameter_std; their correlations are not stored, so they are
// treated as independent). Expanded uncertainty U = k·u with k = 2.
Magcal.derive = (() => {
  const { inv3, mulv, norm } = Magcal;
  const arcmin = 180 / Math.PI * 60;
  /** Polar decomposition U = R·P (R orthogonal), by the iteration R ← (R + R⁻ᵀ)/2
   *  (quadratic convergence: a handful of steps from a near-orthogonal start). */
  function polar(a) {
    let r = a.map((row) => row.slice());
    for (let k = 0; k < 30; k++) {
      const it = Magcal.tr(inv3(r));
      let change = 0;
      r = r.map((row, i) => row.map((x, j) => {
        const y = (x + it[i][j]) / 2;
        change = Math.max(change, Math.abs(y - x));
        return y;
      }));
      if (change <= 1e-15) break;
    }
    return r;
  }
  const axes = ['x', 'y', 'z'];
  const pairs = [[0, 1], [0, 2], [1, 2]];
  // Each quantity: [key, label, unit, f(M, c)].
  const quantities = [
    ...axes.map((a, i) => [`gain_${a}`, `Axis gain L${a} = |row ${a} of M|`, 'unit/nT', (M) => norm(M[i])]),
    ...pairs.map(([i, j]) => [`nonorth_${axes[i]}${axes[j]}`,
      `Non-orthogonality of sensing axes ${axes[i]},${axes[j]} (90° − angle between them)`, 'arcmin',
      (M) => {
        const u = M[i].map((x) => x / norm(M[i])), v = M[j].map((x) => x / norm(M[j]));
        return (Math.PI / 2 - Math.acos(u[0] * v[0] + u[1] * v[1] + u[2] * v[2])) * arcmin;
      }]),
    ...axes.map((a, i) => [`misalign_${a}`,
      `Misalignment about body ${a} (rotation of the orthogonalised sensor triad)`, 'arcmin',
      (M) => {
        const R = polar(M.map((row) => row.map((x) => x / norm(row))));
        const j = (i + 1) % 3, k = (i + 2) % 3;
        return (R[j][k] - R[k][j]) / 2 * arcmin;
      }]),
    ...axes.map((a, i) => [`hard_iron_${a}`, `Hard-iron offset ${a}, field equivalent (M⁻¹·c)`, 'nT',
      (M, c) => mulv(inv3(M), c)[i]]),
  ];

  return function derive(matrix, offset, std, unit) {
    const out = [];
    for (const [key, label, u, f] of quantities) {
      const value = f(matrix, offset);
      let sigma = null;
      if (std) {
        let s2 = 0;
        const step = 0.01;  // of one standard deviation: the function is smooth at this scale
        for (let r = 0; r < 3; r++) {
          for (let col = 0; col < 3; col++) {
            const s = std.matrix[r][col];
            if (!(s > 0)) continue;
            const mp = matrix.map((row) => row.slice()), mm = matrix.map((row) => row.slice());
            mp[r][col] += step * s; mm[r][col] -= step * s;
            const d = (f(mp, offset) - f(mm, offset)) / (2 * step);
            s2 += d * d;
          }
          const s = std.offset[r];
          if (s > 0) {
            const cp = offset.slice(), cm = offset.slice();
            cp[r] += step * s; cm[r] -= step * s;
            const d = (f(matrix, cp) - f(matrix, cm)) / (2 * step);
            s2 += d * d;
          }
        }
        sigma = Math.sqrt(s2);
      }
      // A zero row or a singular M (a dead output, docs/spec/model.md §9.4) leaves a
      // quantity without a value: null, shown as "—", never NaN.
      const finite = Number.isFinite(value);
      if (!finite || !Number.isFinite(sigma)) sigma = null;
      out.push({ key, label, unit: u.replace('unit', unit), value: finite ? value : null, u: sigma, U: sigma === null ? null : 2 * sigma });
    }
    return out;
  };
})();

// Thermal parameter sets (docs/spec/api.md §4.3, §10; model.md §18.6a): each derived parameter
// against temperature, for the sensor and report pages.
/** θ(T) of a thermal block as M and c. */
Magcal.thermalModelAt = function (t, T) {
  const theta = t.coefficients.map((row) => row.reduce((sum, a, k) => sum + a * Math.pow(T - t.t0_C, k), 0));
  return { M: [theta.slice(0, 3), theta.slice(3, 6), theta.slice(6, 9)], c: theta.slice(9, 12) };
};

/** Into `box`: one chart per group of derived parameters against temperature, per component
 *  the model's curve over its range (`params`, a thermal parameter set), the plateau
 *  calibrations' estimates at their mean temperatures and their ±U bars (k = 2). */
Magcal.thermalCharts = function (box, params, plateaus) {
  const { el, derive, fmt } = Magcal;
  const groups = [['Axis gains', 'gain_'], ['Hard-iron offsets (nT)', 'hard_iron_'],
    ['Non-orthogonality (arcmin)', 'nonorth_'], ['Misalignment (arcmin)', 'misalign_']];
  const colors = ['#0969da', '#bf3989', '#1a7f37'];
  const t = params.temperature, unit = params.unit;
  const steps = 40, grid = [];
  for (let i = 0; i <= steps; i++) grid.push(t.range_C[0] + (t.range_C[1] - t.range_C[0]) * i / steps);
  const curve = grid.map((T) => { const m = Magcal.thermalModelAt(t, T); return derive(m.M, m.c, null, unit); });
  const points = plateaus.map((c) => ({ T: c.temperature.mean_C,
    d: derive(c.parameters.matrix, c.parameters.offset, c.quality.parameter_std, unit) }));
  for (const [title, prefix] of groups) {
    const canvas = el('canvas', { id: 'thermal-' + prefix.replace(/_$/, '') });
    box.append(el('figure', {}, el('div', { class: 'chart' }, canvas), el('figcaption', {}, title + ' against temperature')));
    const keys = curve[0].filter((d) => d.key.startsWith(prefix)).map((d) => d.key);
    const datasets = [];
    keys.forEach((key, i) => {
      const name = key.slice(prefix.length), at = (d) => d.find((q) => q.key === key);
      datasets.push({ type: 'line', label: name + ' fit', borderColor: colors[i], pointRadius: 0,
        data: grid.map((T, g) => ({ x: T, y: at(curve[g]).value })) });
      datasets.push({ type: 'line', label: name, showLine: false, borderColor: colors[i], backgroundColor: colors[i],
        data: points.map((p) => ({ x: p.T, y: at(p.d).value })) });
      datasets.push({ type: 'bar', label: name + ' ± U', backgroundColor: colors[i] + '66', barThickness: 4,
        data: points.map((p) => { const q = at(p.d); return { x: p.T, y: q.U === null ? [q.value, q.value] : [q.value - q.U, q.value + q.U] }; }) });
    });
    new Chart(canvas, { data: { datasets }, options: { animation: false, maintainAspectRatio: false,
      scales: { x: { type: 'linear', title: { display: true, text: 'temperature °C' } }, y: { title: { display: true, text: title } } },
      plugins: { tooltip: { callbacks: { label: (ctx) => ctx.dataset.label + ': ' + (Array.isArray(ctx.raw.y) ? ctx.raw.y.map((v) => fmt(v, 6)).join(' … ') : fmt(ctx.raw.y, 6)) } } } } });
  }
};
