// Bundles the viewer (web/src/main.js with three.js and uPlot, CSS inlined) into one script.
// Usage: node build.mjs OUT.js
import * as esbuild from 'esbuild';
import { fileURLToPath } from 'node:url';
import path from 'node:path';

const out = process.argv[2];
if (!out) {
  console.error('usage: node build.mjs OUT.js');
  process.exit(2);
}
const here = path.dirname(fileURLToPath(import.meta.url));
await esbuild.build({
  entryPoints: [path.join(here, 'src', 'main.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: ['chrome100', 'firefox100', 'safari15'],
  loader: { '.css': 'text' },
  legalComments: 'eof',
  outfile: out,
  logLevel: 'warning',
});
