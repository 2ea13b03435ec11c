// Opens an armkit page in headless chromium (playwright-core from web/node_modules, pointed at the
// system's chromium) and checks it: no network request, no console error, the 3D view not blank,
// the robot's pixels where its pose says at the start and at the end, scrubbing changes the
// picture, the plots drawn. Measures first frame and scrub redraw times; keeps screenshots.
// Usage: node view_test.mjs --page P.html --out DIR --name NAME --max-mb N --chromium PATH --web DIR
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const page_file = path.resolve(arg('page'));
const out = path.resolve(arg('out', '.'));
const name = arg('name', path.basename(page_file, '.html'));
const maxMb = Number(arg('max-mb', '5'));
const kind = arg('kind', 'view');
const require = createRequire(path.join(path.resolve(arg('web')), 'package.json'));
const { chromium } = require('playwright-core');

const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); return ok; };

const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'armkit-chromium-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: arg('chromium', '/usr/bin/chromium'),
  headless: true,
  viewport: { width: 1280, height: 800 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--use-gl=swiftshader', '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
});
const result = { name, page: page_file, bytes: fs.statSync(page_file).size, load: os.loadavg()[0] };
try {
  const page = context.pages()[0] || (await context.newPage());
  const url = pathToFileURL(page_file).href;
  const requests = [];
  const errors = [];
  page.on('request', (r) => { if (r.url() !== url) requests.push(r.url()); });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  if (kind === 'figures') {
    await page.waitForFunction(() => window.armkitFigures && window.armkitFigures.ready, null, { timeout: 30000 });
    result.plots = await page.evaluate(() => window.armkitFigures.plots);
  } else {
    await page.waitForFunction(() => window.armkitView && window.armkitView.ready, null, { timeout: 30000 });
    Object.assign(result, await viewChecks(page));
  }
  result.plots_drawn = await page.evaluate(() => {
    let drawn = 0;
    for (const c of document.querySelectorAll('.plot canvas')) {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let ink = 0;
      for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0 && (d[i] < 200 || d[i + 1] < 200 || d[i + 2] < 200)) ink++;
      if (ink > 500) drawn++;
    }
    return drawn;
  });
  result.plots_in_page = await page.evaluate(() => document.querySelectorAll('.plot').length);
  check(result.plots_drawn >= 3 && result.plots_drawn === result.plots_in_page,
    `plots drawn: ${result.plots_drawn} of ${result.plots_in_page}`);
  await page.screenshot({ path: path.join(out, `${name}.png`), fullPage: true });
  result.requests = requests;
  result.console_errors = errors;
  check(requests.length === 0, `network requests: ${requests.join(', ')}`);
  check(errors.length === 0, `console errors: ${errors.join(' | ')}`);
} finally {
  await context.close();
  fs.rmSync(profile, { recursive: true, force: true });
}
check(result.bytes <= maxMb * 1024 * 1024, `page ${(result.bytes / 1048576).toFixed(2)} MB > ${maxMb} MB`);
result.failures = failures;
fs.writeFileSync(path.join(out, `${name}.json`), JSON.stringify(result, null, 2) + '\n');
const summary = kind === 'figures'
  ? `${name}: ${(result.bytes / 1024).toFixed(0)} kB, ${result.plots_drawn} plots drawn`
  : `${name}: ${(result.bytes / 1024).toFixed(0)} kB, first frame ${result.first_frame_ms.toFixed(0)} ms, ` +
    `scrub redraw median ${result.scrub_ms_median.toFixed(1)} ms (max ${result.scrub_ms_max.toFixed(1)}), ` +
    `robot at probe ${result.probe_start.toFixed(2)}/${result.probe_end.toFixed(2)}, ` +
    `scrub changed ${result.scrub_changed_px} px, ${result.plots_drawn} plots drawn`;
console.log(summary);
if (failures.length) {
  for (const f of failures) console.log(`FAIL ${name}: ${f}`);
  process.exit(1);
}

// The checks of a plan page, in the page: pixels read back from the WebGL canvas.
async function viewChecks(page) {
  const r = await page.evaluate(async () => {
    const v = window.armkitView;
    const gl = v.canvas.getContext('webgl2') || v.canvas.getContext('webgl');
    const w = v.canvas.width;
    const h = v.canvas.height;
    const grab = () => {
      const px = new Uint8Array(w * h * 4);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      return px;  // rows bottom-up
    };
    const differ = (a, b, i) => Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 24;
    const count = (a, b) => { let n = 0; for (let i = 0; i < a.length; i += 4) if (differ(a, b, i)) n++; return n; };
    const rect = v.canvas.getBoundingClientRect();
    // The fraction of the pixels within 5 px of the probe point that the robot covers: the picture
    // with the robot against the same picture without it.
    const robotAtProbe = (t) => {
      v.setTime(t);
      const p = v.probe();
      const withRobot = grab();
      v.setRobotVisible(false);
      const without = grab();
      v.setRobotVisible(true);
      const sx = (p.x - rect.left) * (w / rect.width);
      const sy = h - 1 - (p.y - rect.top) * (h / rect.height);
      let hit = 0;
      let all = 0;
      const R = 5 * (w / rect.width);
      for (let y = Math.floor(sy - R); y <= sy + R; y++)
        for (let x = Math.floor(sx - R); x <= sx + R; x++) {
          if ((x - sx) ** 2 + (y - sy) ** 2 > R * R || x < 0 || y < 0 || x >= w || y >= h) continue;
          all++;
          if (differ(withRobot, without, (y * w + x) * 4)) hit++;
        }
      return { fraction: all ? hit / all : 0, robot_px: count(withRobot, without), x: sx, y: sy };
    };
    const start = robotAtProbe(0);
    const end = robotAtProbe(v.duration);
    v.setTime(0);
    const a = grab();
    let ink = 0;  // pixels other than the background (0xeef1f4)
    for (let i = 0; i < a.length; i += 4)
      if (Math.abs(a[i] - 0xee) + Math.abs(a[i + 1] - 0xf1) + Math.abs(a[i + 2] - 0xf4) > 24) ink++;
    v.setTime(v.duration / 2);
    const b = grab();
    const changed = count(a, b);
    const times = [];
    for (let k = 0; k < 30; k++) {
      const t0 = performance.now();
      v.setTime(((k * 7919) % 1000) / 1000 * v.duration);
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
      times.push(performance.now() - t0);
    }
    times.sort((x, y) => x - y);
    v.setSpheres(true);
    const withSpheres = grab();
    v.setSpheres(false);
    const spheresChanged = count(withSpheres, grab());
    v.setTime(0);
    return {
      first_frame_ms: v.firstFrameMs, setup_ms: v.setupMs, canvas_ink_fraction: ink / (w * h),
      probe_start: start.fraction, probe_end: end.fraction, robot_px_start: start.robot_px,
      robot_px_end: end.robot_px, scrub_changed_px: changed, spheres_changed_px: spheresChanged,
      scrub_ms_median: times[times.length >> 1], scrub_ms_max: times[times.length - 1],
    };
  });
  check(r.canvas_ink_fraction > 0.05, `3D view nearly blank (${(100 * r.canvas_ink_fraction).toFixed(1)} % drawn)`);
  check(r.robot_px_start > 500 && r.robot_px_end > 500, `robot pixels ${r.robot_px_start}/${r.robot_px_end}`);
  check(r.probe_start >= 0.3, `t = 0: the robot covers ${(100 * r.probe_start).toFixed(0)} % around its tool point`);
  check(r.probe_end >= 0.3, `end: the robot covers ${(100 * r.probe_end).toFixed(0)} % around its tool point`);
  check(r.scrub_changed_px > 500, `scrubbing to the middle changed ${r.scrub_changed_px} px`);
  check(r.spheres_changed_px > 500, `the collision spheres changed ${r.spheres_changed_px} px`);
  // The targets (first frame < 2 s, scrub < 50 ms) are reported; the test fails beyond
  // ARMKIT_TIMING_FACTOR times them (default 4: a shared machine's load swings the software
  // renderer's times several-fold; 1 checks the targets themselves).
  const factor = Number(process.env.ARMKIT_TIMING_FACTOR || 4);
  for (const [value, target, what] of [[r.first_frame_ms, 2000, 'first frame'], [r.scrub_ms_median, 50, 'scrub redraw median']]) {
    if (value >= target) console.log(`over target ${name}: ${what} ${value.toFixed(1)} ms (target < ${target} ms; load ${os.loadavg()[0].toFixed(1)})`);
    check(value < factor * target, `${what} ${value.toFixed(1)} ms (≥ ${factor} × ${target} ms)`);
  }
  await page.evaluate(() => window.armkitView.setTime(window.armkitView.duration));
  await page.screenshot({ path: path.join(out, `${name}.end.png`) });
  await page.evaluate(() => window.armkitView.setTime(0));
  return r;
}
