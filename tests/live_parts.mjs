// live_parts.mjs -- run the page's parts reader and input checks (kernel/web/fpulive_parts.js) in Node.
//
//   node tests/live_parts.mjs CASES.json
//
// CASES.json: {limits: {maxParts, maxFileBytes, maxPercent}, cases: [...]}, each case either
// {kind: "read", file, name, path} (read_parts of the file's bytes, named `path` in the messages) or
// {kind: "plan", values, bonds (files or null), valuesPath, bondsPath, coupling, terms, n, normalize} (plan_parts
// up to its first run, and the placements "sorted" and "pairing").  Prints a JSON list: per case {values} or
// {n, sites, bonds, scale, percent, placements}, or {error, type} (the message and ValueError/TypeError).
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { join } from "node:path";

const require = createRequire(import.meta.url);
const P = require(join(import.meta.dirname ?? new URL(".", import.meta.url).pathname, "..", "kernel", "web", "fpulive_parts.js"));
const { limits, cases } = JSON.parse(readFileSync(process.argv[2], "utf8"));
const bytes = (f) => (f == null ? null : new Uint8Array(readFileSync(f)));
const list = (a) => (a === null ? null : Array.from(a));
const out = [];
for (const c of cases) {
  try {
    if (c.kind === "read") {
      out.push({ values: Array.from(P.readParts(bytes(c.file), c.name, c.path, limits)) });
      continue;
    }
    const r = P.planInputs({ ...c, values: bytes(c.values), bonds: bytes(c.bonds) }, limits);
    const place = (f) => ({ sites: r.sites && list(f(r.sites)), bonds: r.bonds && list(f(r.bonds)) });
    out.push({
      n: r.n, sites: list(r.sites), bonds: list(r.bonds), scale: r.scale, percent: r.percent,
      placements: { sorted: place(P.sortedPlacement), pairing: place(P.centrosymmetricPairing) },
    });
  } catch (err) {
    if (!(err instanceof P.PartsError)) throw err;
    out.push({ error: err.message, type: err.name });
  }
}
process.stdout.write(JSON.stringify(out));
