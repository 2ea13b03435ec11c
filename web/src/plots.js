// Every plot of armkit's pages: uPlot charts with limit lines, event marks and a time cursor.
import uPlot from 'uplot';
import { el } from './data.js';

export const palette = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b',
  '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];

// Horizontal lines (limits) and vertical marks (events) drawn over the series.
function overlay(hlines, marks) {
  return (u) => {
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    ctx.save();
    ctx.lineWidth = devicePixelRatio;
    for (const h of hlines) {
      if (h.series != null && !u.series[h.series].show) continue;
      const y = u.valToPos(h.y, h.scale || 'y', true);
      if (y < top || y > top + height) continue;
      ctx.strokeStyle = h.color;
      ctx.setLineDash([6 * devicePixelRatio, 4 * devicePixelRatio]);
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + width, y);
      ctx.stroke();
    }
    ctx.setLineDash([]);
    ctx.font = `${11 * devicePixelRatio}px system-ui, sans-serif`;
    for (const m of marks) {
      const x = u.valToPos(m.x, 'x', true);
      ctx.strokeStyle = m.color || '#444';
      ctx.beginPath();
      ctx.moveTo(x, top);
      ctx.lineTo(x, top + height);
      ctx.stroke();
      if (m.label) {
        ctx.fillStyle = m.color || '#444';
        ctx.fillText(m.label, x + 3 * devicePixelRatio, top + 12 * devicePixelRatio);
      }
    }
    ctx.restore();
  };
}

// A chart in `parent`. spec: {title, x, xLabel, yLabel, series: [{label, y, color, dash, scale}],
// hlines: [{y, color, series, scale}], marks: [{x, label, color}], y2Label, onPick(x)}.
// Returns {chart, setCursor(x)}.
export function chart(parent, spec) {
  const box = el('div', { class: 'plot' }, el('h3', { text: spec.title }));
  parent.append(box);
  const width = Math.max(320, (box.clientWidth || 560) - 12);
  const series = [{ label: spec.xLabel || 'x' }];
  const scales = { x: { time: false } };
  const axes = [{ label: spec.xLabel, size: 40 }, { label: spec.yLabel, size: 60 }];
  let hasY2 = false;
  spec.series.forEach((s, i) => {
    const color = s.color || palette[i % palette.length];
    series.push({
      label: s.label, stroke: color, width: s.width || 1.5, scale: s.scale || 'y',
      dash: s.dash ? [6, 4] : undefined, spanGaps: !s.points,
      ...(s.points ? { paths: () => null, points: { show: true, size: 6, fill: color } } : { points: { show: false } }),
      value: (u, v) => (v == null ? '–' : Number(v).toPrecision(4)),
    });
    if (s.scale === 'y2') hasY2 = true;
  });
  if (hasY2) {
    scales.y2 = { auto: true };
    axes.push({ scale: 'y2', side: 1, label: spec.y2Label, size: 60, grid: { show: false } });
  }
  const data = [spec.x, ...spec.series.map((s) => s.y)];
  const opts = {
    width, height: spec.height || 240, series, scales, axes,
    legend: { live: false },
    cursor: { drag: { x: true, y: false } },
    hooks: { draw: [overlay(spec.hlines || [], spec.marks || [])] },
  };
  const u = new uPlot(opts, data, box);
  const cursor = el('div', { class: 'cursor' });
  cursor.style.display = 'none';
  u.over.append(cursor);
  cursor.style.height = `${u.over.clientHeight}px`;
  if (spec.onPick) u.over.addEventListener('click', (e) => spec.onPick(u.posToVal(e.offsetX, 'x')));
  return {
    chart: u,
    setCursor(x) {
      const px = u.valToPos(x, 'x');
      cursor.style.display = '';
      cursor.style.left = `${px}px`;
    },
  };
}

// Series with their own x joined on one x axis (uPlot needs one).
export function joined(seriesList) {
  const tables = seriesList.map((s) => [Array.from(s.x), Array.from(s.y)]);
  const data = uPlot.join(tables);
  return { x: data[0], ys: data.slice(1) };
}
