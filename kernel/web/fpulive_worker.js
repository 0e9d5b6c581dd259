// fpulive_worker.js -- the live panels' Web Worker: runs the wasm kernel on what the page sends it.
//
// The page (_static/fpulive_panel.js) fetches every file once and starts this worker from a Blob of
// fpulive_core.js + this file, so that a worker restarted to cancel a stale run needs no network.
// Message in: {id, module (a compiled WebAssembly.Module of fput_kernel.wasm), scheme, geom, z, setting:
// {n, alpha, percent, terms, coupling, draw, tR?, full?, brief?, crash?}} (full: every sample and the harmonic
// total, for the tests; brief: no samples, only the draw's numbers, for the ensemble panel; else at most ~1500
// samples).  Out: {id, ok: true, result} or {id, ok: false, message}.
"use strict";
if (typeof FpuLive === "undefined") importScripts("fpulive_core.js"); // started from its own URL (Node-free tests)

let kernel = null;
const trCache = new Map();

// Every 'stride'-th sample (and the last), so that a message stays small: the plot shows at most ~1500 points.
function thin(run, m, limit) {
  const count = run.t.length, stride = Math.max(1, Math.ceil(count / limit));
  const idx = [];
  for (let s = 0; s < count; s += stride) idx.push(s);
  if (count && idx[idx.length - 1] !== count - 1) idx.push(count - 1);
  const t = new Float64Array(idx.length), e = new Float64Array(idx.length * m);
  idx.forEach((s, j) => { t[j] = run.t[s]; for (let k = 0; k < m; k++) e[j * m + k] = run.e[s * m + k]; });
  return { t, e };
}

self.onmessage = async (ev) => {
  const { id, module, scheme, geom, z, setting: s } = ev.data;
  try {
    if (s.crash) throw new Error(String(s.crash)); // the panel's fault test
    const t0 = performance.now();
    if (!kernel) kernel = (await WebAssembly.instantiate(module, {})).exports;
    const key = `${s.n}|${s.alpha}`;
    if (typeof s.tR === "number") trCache.set(key, s.tR); // known to the page (a restarted worker)
    if (!trCache.has(key)) trCache.set(key, FpuLive.recurrenceTime(kernel, scheme, geom, s.alpha).tR);
    const tR = trCache.get(key);
    const { run, metrics } = FpuLive.simulateDraw(kernel, scheme, geom, z, s, tR);
    const m = run.m;
    const shown = s.brief ? { t: new Float64Array(0), e: new Float64Array(0) } : s.full ? { t: run.t, e: run.e } : thin(run, m, 1500);
    self.postMessage({
      id, ok: true,
      result: {
        t: shown.t, e: shown.e, m, reference: run.total.length ? run.total[0] : NaN, tR, t1: geom.t1,
        status: run.status, tStop: run.tStop, samples: run.t.length, nfev: run.nfev,
        R: metrics.R, depth: metrics.depth, tPeak: metrics.tPeak, label: metrics.label,
        total: s.full ? run.total : null, seconds: (performance.now() - t0) / 1000,
      },
    });
  } catch (err) {
    self.postMessage({ id, ok: false, message: err && err.message ? err.message : String(err) });
  }
};
