// live_core.mjs -- run the live panels' numbers (kernel/web/fpulive_core.js + the wasm kernel) in Node.
//
//   node tests/live_core.mjs ASSETS_DIR CASES.json
//
// ASSETS_DIR: what tools/live_assets.py and `make live-assets` write (scheme.json, geometry/, deviates/,
// fput_kernel.wasm).  CASES.json: a list of {n, alpha, percent, terms, coupling, draw} (draw of the book's
// seed) {n, alpha, tr_only: true} or {..., values_only: true} (the chain arrays alone).  Prints a JSON list: per case {tR, status, nfev, written, tStop, e,
// total, R, tPeak, depth, label, values: the chain arrays}.  NaN is written as null.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { join } from "node:path";

const require = createRequire(import.meta.url);
const [assets, casesPath] = process.argv.slice(2);
const core = require(join(assets, "fpulive_core.js"));
const { instance } = await WebAssembly.instantiate(readFileSync(join(assets, "fput_kernel.wasm")));
const k = instance.exports;
const scheme = JSON.parse(readFileSync(join(assets, "scheme.json"), "utf8"));
const json = (p) => JSON.parse(readFileSync(join(assets, p), "utf8"));
const out = [];
const trCache = new Map();
for (const c of JSON.parse(readFileSync(casesPath, "utf8"))) {
  if (c.values_only) {
    const v = core.chainArrays(c.n, c.percent, c.terms, c.coupling, json(`deviates/${c.draw}.json`).z);
    out.push(Object.fromEntries(Object.entries(v).map(([name, a]) => [name, Array.from(a)])));
    continue;
  }
  const geom = json(`geometry/${c.n}.json`);
  const key = `${c.n}|${c.alpha}`;
  if (!trCache.has(key)) trCache.set(key, core.recurrenceTime(k, scheme, geom, c.alpha));
  const tr = trCache.get(key);
  if (c.tr_only) { out.push({ tR: tr.tR, peak: tr.peak }); continue; }
  const z = json(`deviates/${c.draw}.json`).z;
  const { run, metrics, chain } = core.simulateDraw(k, scheme, geom, z, c, tr.tR);
  out.push({
    tR: tr.tR, status: run.status, nfev: run.nfev, written: run.t.length, tStop: run.tStop,
    e: Array.from(run.e), total: Array.from(run.total), R: metrics.R, tPeak: metrics.tPeak, depth: metrics.depth,
    label: metrics.label,
    values: { linear: Array.from(chain.linear), nonlinear: Array.from(chain.nonlinear), bonds: Array.from(chain.bonds), springs: Array.from(chain.springs) },
  });
}
process.stdout.write(JSON.stringify(out, (key, v) => (typeof v === "number" && !Number.isFinite(v) ? null : v)));
