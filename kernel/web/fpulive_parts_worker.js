// fpulive_parts_worker.js -- the Web Worker of chapter 10's parts tool: simulates placements with the wasm kernel.
//
// The page (_static/fpulive_parts.js) starts it from a Blob of fpulive_core.js + this file (a restarted worker
// needs no network).  Message in: {id, module (the compiled fput_kernel.wasm), scheme, geom, setting: {n, alpha,
// coupling, terms}, spans, spanMargin, placements: [{name, sites, bonds}] (relative values, null for a bag the
// setting does not have), crash?}.  Each placement is the chain of fpulib.studies.placement.chain_from_parts, run
// from the sine mode to (max(spans) + WINDOW + SPAN_MARGIN) T_R sampled every T_1/8 and measured as
// fpulib.studies.own_modes.measure_spans does (R in [k - WINDOW, k + WINDOW] T_R at each span k).
// Out: {id, progress: k} after each placement, then {id, ok: true, result} or {id, ok: false, message}.
"use strict";
if (typeof FpuLive === "undefined") importScripts("fpulive_core.js");

let partsKernel = null;
const partsTR = new Map();

function ones(n) { return new Float64Array(n).fill(1.0); }

// The chain arrays of chain_from_parts(setting, sites, bonds) (eq2_symmetric / eq5_asymmetric).
function partsChain(s, sites, bonds) {
  const n = s.n, c = { linear: ones(n), nonlinear: ones(n), bonds: ones(n + 1), springs: ones(n + 1) };
  if (s.coupling === "symmetric") {
    if (s.terms === "both" || s.terms === "linear") c.linear = Float64Array.from(sites);
    if (s.terms === "both" || s.terms === "nonlinear") c.nonlinear = Float64Array.from(sites);
  } else {
    if (sites) c.linear = Float64Array.from(sites);
    if (bonds) c.bonds = Float64Array.from(bonds);
  }
  return c;
}

// Every stride-th sample of E_1 / E (and the last) that is finite: at most `limit` points for the plot.
function thinShare(r, limit) {
  const count = r.t.length, stride = Math.max(1, Math.ceil(count / limit)), idx = [], t = [], f = [];
  for (let s = 0; s < count; s += stride) idx.push(s);
  if (count && idx[idx.length - 1] !== count - 1) idx.push(count - 1);
  for (const s of idx) {
    const y = r.e[s * r.m] / r.total[s];
    if (Number.isFinite(y)) { t.push(r.t[s]); f.push(y); } // never a NaN curve
  }
  return { t, f };
}

self.onmessage = async (ev) => {
  const { id, module, scheme, geom, setting: s, spans, spanMargin, placements } = ev.data;
  try {
    if (ev.data.crash) throw new Error(String(ev.data.crash)); // the tool's fault test
    const t0 = performance.now();
    if (!partsKernel) partsKernel = (await WebAssembly.instantiate(module, {})).exports;
    const key = `${s.n}|${s.alpha}`;
    if (!partsTR.has(key)) partsTR.set(key, FpuLive.recurrenceTime(partsKernel, scheme, geom, s.alpha).tR);
    const tR = partsTR.get(key);
    const tEnd = (Math.max(...spans) + scheme.window + spanMargin) * tR; // own_modes.run_length
    const out = [];
    placements.forEach((p, i) => {
      const r = FpuLive.run(partsKernel, scheme, geom, s.alpha, partsChain(s, p.sites, p.bonds), tEnd, geom.t1 / 8);
      const m = spans.map((k) => FpuLive.metrics(r, k * tR, geom.t1, { ...scheme, window: scheme.window / k }));
      const plot = thinShare(r, 1500);
      out.push({
        name: p.name, R: m.map((x) => x.R), tPeak: m.map((x) => x.tPeak), depth: m.map((x) => x.depth),
        labels: m.map((x) => x.label), diverged: m.map((x) => x.diverged), status: r.status, tStop: r.tStop,
        samples: r.t.length, t: plot.t, f: plot.f,
      });
      self.postMessage({ id, progress: i + 1 });
    });
    self.postMessage({ id, ok: true, result: { tR, t1: geom.t1, placements: out, seconds: (performance.now() - t0) / 1000 } });
  } catch (err) {
    self.postMessage({ id, ok: false, message: err && err.message ? err.message : String(err) });
  }
};
