// live_parts_run.mjs -- chapter 10's parts tool end to end in Node: the reader, the placements and the worker
// (kernel/web/fpulive_parts_worker.js) with the wasm kernel, as the page runs them.
//
//   node tests/live_parts_run.mjs CASES.json
//
// CASES.json: {assets (what tools/live_assets.py and `make wasm` write), limits, spanMargin, spans, exchange,
// cases: [{values, bonds (files or null), coupling, terms, alpha}]}.  Prints a JSON list: per case {n, best,
// placements: [{name, R, labels, depth, status}]} or {error}; NaN is written as null.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { join } from "node:path";

const require = createRequire(import.meta.url);
const cfg = JSON.parse(readFileSync(process.argv[2], "utf8"));
const A = cfg.assets;
globalThis.self = globalThis;
require(join(A, "fpulive_core.js"));
const P = require(join(A, "fpulive_parts.js"));
let answer = null;
globalThis.postMessage = (m) => { if (!("progress" in m)) answer = m; };
(0, eval)(readFileSync(join(A, "fpulive_parts_worker.js"), "utf8")); // sets self.onmessage
const module = await WebAssembly.compile(readFileSync(join(A, "fput_kernel.wasm")));
const scheme = JSON.parse(readFileSync(join(A, "scheme.json"), "utf8"));
const bytes = (f) => (f == null ? null : new Uint8Array(readFileSync(f)));
const NAMES = [["as given", (v) => v], ["sorted", P.sortedPlacement], ["pairing", P.centrosymmetricPairing]];
const out = [];
for (const c of cfg.cases) {
  let inp;
  try {
    inp = P.planInputs({ values: bytes(c.values), valuesPath: c.values, bonds: bytes(c.bonds), bondsPath: c.bonds,
      coupling: c.coupling, terms: c.terms, n: null }, cfg.limits);
  } catch (err) { out.push({ error: err.message }); continue; }
  const geom = JSON.parse(readFileSync(join(A, "geometry", `${inp.n}.json`), "utf8"));
  const placements = NAMES.map(([name, f]) => ({ name, sites: inp.sites && Array.from(f(inp.sites)), bonds: inp.bonds && Array.from(f(inp.bonds)) }));
  answer = null;
  await self.onmessage({ data: { id: 1, module, scheme, geom, setting: { n: inp.n, alpha: c.alpha, coupling: c.coupling, terms: c.terms },
    spans: cfg.spans, spanMargin: cfg.spanMargin, placements } });
  if (!answer.ok) { out.push({ error: answer.message }); continue; }
  const scores = {};
  for (const r of answer.result.placements) scores[r.name] = P.placementScore({ R: r.R[0], depth: r.depth[0], diverged: r.diverged[0] }, cfg.exchange);
  out.push({ n: inp.n, best: P.best(NAMES.map(([n]) => n), scores),
    placements: answer.result.placements.map((r) => ({ name: r.name, R: r.R, labels: r.labels, depth: r.depth, status: r.status })) });
}
process.stdout.write(JSON.stringify(out, (key, v) => (typeof v === "number" && !Number.isFinite(v) ? null : v)));
