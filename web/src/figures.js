// A figures page (control-bench): sections of text, tables and plots.
import { el } from './data.js';
import { chart, joined, palette } from './plots.js';

function table(t) {
  const head = el('tr', {}, ...t.columns.map((c) => el('th', { text: c })));
  const body = t.rows.map((r) => el('tr', {}, ...r.map((c) => el('td', { text: String(c) }))));
  const parts = [];
  if (t.title) parts.push(el('h3', { text: t.title }));
  parts.push(el('table', {}, head, ...body));
  return parts;
}

export function renderFigures(data) {
  document.body.append(el('header', {}, el('h1', { text: data.title })));
  if (data.text) document.body.append(el('p', { class: 'note', text: data.text }));
  for (const s of data.sections) {
    const sec = el('div', { class: 'section' }, el('h2', { text: s.title }));
    if (s.text) sec.append(el('p', { text: s.text }));
    document.body.append(sec);
    for (const t of s.tables || []) sec.append(...table(t));
    if (s.plots && s.plots.length) {
      const grid = el('div', { class: 'plots' });
      sec.append(grid);
      for (const p of s.plots) {
        const j = joined(p.series);
        chart(grid, {
          title: p.title, xLabel: p.x_label, yLabel: p.y_label, x: j.x,
          series: p.series.map((ser, i) => ({ label: ser.label, y: j.ys[i], dash: ser.dash, color: ser.color || (ser.group != null ? palette[ser.group % palette.length] : undefined), points: ser.points })),
          hlines: (p.hlines || []).map((h) => ({ y: h.y, color: h.color || '#999' })),
          marks: (p.marks || []).map((m) => ({ x: m.x, label: m.label, color: m.color || '#d62728' })),
        });
      }
    }
  }
  window.armkitFigures = { ready: true, plots: document.querySelectorAll('.plot').length };
}
