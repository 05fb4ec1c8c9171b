// The acceptance checks of a sensor or a product (docs/spec/api.md §11.4), newest first, as a
// table: verdict, set version, and for a failed one which figure failed and by how much.
'use strict';

window.MagcalChecks = (() => {
  const { el, table, num, badge } = Magcal;
  /** The section for `items` (GET …/checks); `id` names the table. */
  return function section(items, id) {
    const rows = items.map((c) => {
      const by = (n) => (c.figures || []).find((f) => f.name === n) || {};
      return [c.created_at, badge(c.passed ? 'passed' : 'failed'), 'v' + c.set.version, c.station_id || '—',
        num(by('field_error').rms), num(by('dip_error').rms), num(by('heading_error').rms),
        num(by('roll_error').rms), (c.reasons || []).join(' ')];
    });
    return [el('h2', {}, 'Acceptance checks (as found)'),
      items.length
        ? table(['Checked', 'Verdict', 'Set', 'Station', '|B|−F rms nT', 'Dip rms °', 'Heading rms °', 'Roll rms °',
          'Which figure failed, by how much'], rows, { id })
        : el('p', { class: 'muted', id }, 'No acceptance check stored.')];
  };
})();
