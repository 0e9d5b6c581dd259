// fpulive_worker.js -- the live panels' Web Worker: fetches the shipped files next to it, runs the wasm kernel.
//
// Messages in: {id, setting: {n, alpha, percent, terms, coupling, draw, tR?, full?}} (full: every sample and
// the harmonic total, for the tests; else at most ~1500 samples).  Out: {id, ok: true, result} or
// {id, ok: false, message}.  One run at a time; the page cancels a stale run by terminating this worker.
"use strict";
importScripts("fpulive_core.js");

const files = new Map();
let kernel = null, scheme = null;
const trCache = new Map();

function fetchJSON(path) {
  if (!files.has(path)) {
    files.set(path, fetch(path).then((r) => {
      if (!r.ok) throw new Error(`${path}: HTTP ${r.status}`);
      return r.json();
    }));
  }
  return files.get(path);
}

async function init() {
  if (kernel) return;
  const r = await fetch("fput_kernel.wasm");
  if (!r.ok) throw new Error(`fput_kernel.wasm: HTTP ${r.status}`);
  const { instance } = await WebAssembly.instantiate(await r.arrayBuffer());
  scheme = await fetchJSON("scheme.json");
  kernel = instance.exports;
}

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
  const { id, setting: s } = ev.data;
  try {
    if (s.crash) throw new Error(String(s.crash)); // the panel's fault test
    const t0 = performance.now();
    await init();
    const geom = await fetchJSON(`geometry/${s.n}.json`);
    const z = (await fetchJSON(`deviates/${s.draw}.json`)).z;
    const key = `${s.n}|${s.alpha}`;
    if (typeof s.tR === "number") trCache.set(key, { tR: s.tR }); // known to the page (a restarted worker)
    if (!trCache.has(key)) trCache.set(key, FpuLive.recurrenceTime(kernel, scheme, geom, s.alpha));
    const tR = trCache.get(key).tR;
    const { run, metrics } = FpuLive.simulateDraw(kernel, scheme, geom, z, s, tR);
    const m = run.m;
    const shown = s.full ? { t: run.t, e: run.e } : thin(run, m, 1500);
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
