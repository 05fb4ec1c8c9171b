// GET /products/{serial}: a product's effective set with its lineage (the installation and the
// factory set it was built on, and whether that factory set has moved on), its installations
// (accepted and rejected, with their gates' sentences) and its acceptance checks
// (docs/spec/api.md §11).
'use strict';

(async () => {
  const { api, el, table, num, badge, fail, ready } = Magcal;
  const main = document.getElementById('main');
  const serial = decodeURIComponent(location.pathname.split('/')[2] || '');
  document.title = 'magcal — product ' + serial;
  const base = '/v1/products/' + encodeURIComponent(serial);
  try {
    const installs = (await api(base + '/installations?limit=1000')).items;
    const checks = (await api(base + '/checks?limit=1000')).items;
    const accepted = installs.filter((i) => i.status === 'accepted');
    // no-store: the set's ETag outlives its lineage (a new factory version changes only the
    // lineage), so a revalidated copy would hide that the factory set moved on.
    const set = accepted.length ? await api(base + '/parameters', 'no-store') : null;
    const lineage = set ? set.lineage : null;
    const rows = installs.map((i) => [i.created_at, badge(i.status), i.version === null ? '—' : 'v' + i.version,
      el('a', { href: '/sensors/' + encodeURIComponent(i.factory.sensor_serial) }, i.factory.sensor_serial),
      'v' + i.factory.version, i.attitudes_known ? 'known' : 'attitude-free',
      num(i.host ? Math.hypot(...i.host.hard_iron_nT) : null), num(i.quality.residual_rms),
      i.quality.passed ? '' : (i.quality.reasons || []).join(' ')]);
    main.replaceChildren(
      el('h1', {}, 'Product ', el('span', { class: 'mono' }, serial)),
      set
        ? el('p', { id: 'lineage' }, `Effective set version ${set.version} (${set.digest}), installation ${lineage.installation_id} ` +
          `of sensor ${lineage.sensor_serial} on its factory version ${lineage.factory_version}.`)
        : el('p', { id: 'lineage' }, 'No accepted installation: no effective set.'),
      lineage && lineage.factory_moved_on ? el('p', { class: 'error', id: 'moved-on' }, lineage.note) : null,
      el('h2', {}, 'Installations'),
      table(['Installed', 'Verdict', 'Version', 'Sensor', 'Factory', 'Attitudes', '|h| nT', 'Residual rms',
        'Why rejected'], rows, { id: 'installations' }),
      ...MagcalChecks(checks, 'checks'));
    ready(main);
  } catch (e) { fail(main, e); }
})();
