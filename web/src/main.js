// The page's entry: reads the embedded data and draws a plan (armkit view) or figures
// (armkit control-bench --html).
import uplotCss from 'uplot/dist/uPlot.min.css';
import css from './style.css';
import { startViewer } from './viewer.js';
import { renderFigures } from './figures.js';

const style = document.createElement('style');
style.textContent = uplotCss + css;
document.head.append(style);
const data = JSON.parse(document.getElementById('armkit-data').textContent);
if (data.format === 'armkit_view') startViewer(data);
else if (data.format === 'armkit_figures') renderFigures(data);
else throw new Error(`armkit: unknown page data format '${data.format}'`);
