// GET /: the sensors with a current parameter set (GET /v1/parameters), each with its
// current version and latest calibrations (GET /v1/sensors/{serial}/calibrations);
// a sensor with rejected calibrations only is found by the serial search.
'use strict';

(async () => {
  const { api, el, table, badge, fail, ready } = Magcal;
  const main = document.getElementById('main');
  const q = new URLSearchParams(location.search).get('serial');
  if (q) { location.replace('/sensors/' + encodeURIComponent(q)); return; }
  try {
    const sets = [];
    let token = '';
    for (let page = 0; page < 20; page++) {  // at most 20 000 sensors
      const r = await api('/v1/parameters?page_size=1000' + (token ? '&page_token=' + encodeURIComponent(token) : ''));
      sets.push(...r.items);
      token = r.next_page_token || '';
      if (!token) break;
    }
    sets.sort((a, b) => (a.created_at < b.created_at ? 1 : -1));
    const shown = sets.slice(0, 100);
    const latest = await Promise.all(shown.map((s) =>
      api('/v1/sensors/' + encodeURIComponent(s.serial) + '/calibrations?page_size=5')));
    const rows = shown.map((s, i) => [
      el('a', { href: '/sensors/' + encodeURIComponent(s.serial) }, s.serial),
      el('span', {}, 'v' + s.version, ' ', el('span', { class: 'muted' }, s.created_at)),
      el('span', {}, latest[i].items.map((c) => el('span', {},
        el('a', { href: '/calibrations/' + c.id, class: 'cal-link' }, badge(c.status), ' ', c.created_at), ' '))),
      el('a', { href: '/v1/sensors/' + encodeURIComponent(s.serial) + '/parameters' }, 'parameters JSON'),
    ]);
    main.replaceChildren(
      el('h1', {}, 'Sensors'),
      el('p', { class: 'muted' }, `${sets.length} sensor(s) with an accepted parameter set` +
        (sets.length > shown.length ? `, the ${shown.length} most recently updated shown` : '') +
        '. Search by serial above for any sensor, also one whose calibrations were all rejected.'),
      sets.length ? table(['Serial', 'Current version', 'Latest calibrations (newest first)', 'Download'], rows, { id: 'sensors' })
        : el('p', { id: 'sensors-empty' }, 'No sensor has an accepted parameter set yet.'));
    ready(main);
  } catch (e) { fail(main, e); }
})();
