// live_panel.mjs -- the pure logic of the page script (_static/fpulive_panel.js) in Node, without a page.
//
//   node tests/live_panel.mjs PANEL_JS CASES.json
//
// Loads the script, after the fpulive_common.js beside it (as the book does), with stand-ins for the few
// globals they read at load (document, location, window: no panel on the "page"), and runs its clamping of typed values.  CASES.json: a list of {scheme (scheme.json),
// panel: "live" | "ensemble", name, raw, previous}.  Prints a JSON list: per case {value, notes}.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import { dirname, join, resolve } from "node:path";

const require = createRequire(import.meta.url);
const [panelPath, casesPath] = process.argv.slice(2);
globalThis.window = globalThis;
globalThis.location = { href: "http://127.0.0.1/book/page.html", protocol: "http:" };
globalThis.document = {
  currentScript: null, readyState: "complete", head: { append() {} },
  querySelector: () => null, querySelectorAll: () => [], getElementById: () => null,
};
require(join(dirname(resolve(panelPath)), "fpulive_common.js")); // the shared loader, loaded first as on the page
require(resolve(panelPath));
const P = globalThis.FpuLivePanels;
const out = [];
for (const c of JSON.parse(readFileSync(casesPath, "utf8"))) {
  const notes = [];
  const value = c.panel === "ensemble"
    ? P.clampIn(c.scheme.ensemble_limits, c.name, c.raw, c.previous, notes, { integer: c.name !== "percent" })
    : P.clampNumber(c.scheme, c.name, c.raw, c.previous, notes);
  out.push({ value, notes });
}
process.stdout.write(JSON.stringify(out));
