// fpulive_core.js -- the numbers of a live panel: fpulib's steps in JavaScript around the wasm kernel
// (kernel/fput_kernel.c).  Loaded by the worker (importScripts) and by Node (require) in the tests.
//
// Same bits as fpulib where only + - * / and comparisons enter: tolerance values from the shipped deviates
// (fpulib.engine.tolerances.draw_tolerances), the chain (fpulib.engine.models.tolerant_chain), the sample
// times and step (fpulib.engine.simulate), the interval program (splitting.interval_program) and the run
// (the kernel).  The running mean of fpulib.ensembles.recurrence.smoothed_fraction is np.convolve there,
// whose sums NumPy may hand to BLAS in another order: f, and so R and depth, agree within a stated bound
// (kernel/README.md), and T_R, a sample time, is the same number.
(function (root) {
  "use strict";

  const CLASSES = ["recurrence", "weak", "broken", "no exchange", "diverged"];
  const OK = 0, BARRIER = 1, NONFINITE = 2;

  // ---------------------------------------------------------------- tolerances and the chain
  function drawValues(n, percent, z, offset) {
    const out = new Float64Array(n);
    const sigma = percent / 300.0;
    if (sigma === 0.0) return out.fill(1.0);
    const half = percent / 100.0, lo = 1.0 - half, hi = 1.0 + half;
    if (z.length < offset + n) throw new RangeError(`draw has ${z.length} deviates, needs ${offset + n}`);
    for (let i = 0; i < n; i++) {
      const v = 1.0 + sigma * z[offset + i];
      out[i] = Math.min(Math.max(v, lo), hi); // np.clip
    }
    return out;
  }

  function ones(n) { return new Float64Array(n).fill(1.0); }

  // {linear, nonlinear, bonds, springs} of tolerant_chain(n, alpha, percent, terms, coupling) from deviates z
  function chainArrays(n, percent, terms, coupling, z) {
    const lin = terms === "both" || terms === "linear";
    const nl = terms === "both" || terms === "nonlinear";
    let linear = ones(n), nonlinear = ones(n), bonds = ones(n + 1), springs = ones(n + 1);
    if (coupling === "symmetric") {
      const t = drawValues(n, percent, z, 0);
      if (lin) linear = t;
      if (nl) nonlinear = t;
    } else if (coupling === "asymmetric") {
      let off = 0;
      if (lin) { linear = drawValues(n, percent, z, off); if (percent / 300.0 !== 0.0) off += n; }
      if (nl) bonds = drawValues(n + 1, percent, z, off);
    } else if (coupling === "bond") {
      const t = drawValues(n + 1, percent, z, 0);
      if (terms === "both") { bonds = t; springs = t; }
      else if (terms === "linear") springs = t;
      else bonds = t;
    } else throw new RangeError(`coupling must be symmetric, asymmetric or bond, got ${coupling}`);
    return { linear, nonlinear, bonds, springs };
  }

  // ---------------------------------------------------------------- the run's program
  function sampleCount(tEnd, every) { return Math.floor((tEnd / every) * (1.0 + 1e-12)) + 1; }

  function intervalProgram(scheme, steps) {
    const ops = [];
    for (let s = 0; s < steps; s++) {
      for (let i = 0; i < scheme.drifts.length; i++) {
        for (const [kind, c] of [["d", scheme.drifts[i]], ["k", scheme.kicks[i]]]) {
          if (c === 0.0) continue;
          if (ops.length && ops[ops.length - 1][0] === kind) ops[ops.length - 1][1] += c;
          else ops.push([kind, c, false]);
        }
      }
      ops[ops.length - 1][2] = true;
    }
    let lead = 0.0;
    if (ops[0][0] === "d") lead = ops.shift()[1];
    const kicks = [], drifts = [], check = [];
    for (const [kind, c, ends] of ops) {
      if (kind === "k") { kicks.push(c); drifts.push(0.0); check.push(ends ? 1 : 0); }
      else { drifts[drifts.length - 1] = c; check[check.length - 1] = check[check.length - 1] || (ends ? 1 : 0); }
    }
    return { lead, kicks, drifts, check };
  }

  // ---------------------------------------------------------------- the kernel
  function doubles(k, values) {
    const ptr = k.fput_alloc(8 * Math.max(values.length, 1));
    if (!ptr) throw new Error("fput_alloc: out of memory");
    new Float64Array(k.memory.buffer, ptr, values.length).set(values);
    return ptr;
  }
  function ints(k, values) {
    const ptr = k.fput_alloc(4 * Math.max(values.length, 1));
    if (!ptr) throw new Error("fput_alloc: out of memory");
    new Int32Array(k.memory.buffer, ptr, values.length).set(values);
    return ptr;
  }

  // Run chain arrays c from x0 (v0 = 0) over tEnd, sampled every `every`: the RawRun of the engine's
  // simulate_mode_energies (t, e: samples x M, total, status, nfev, tStop).
  function run(k, scheme, geom, alpha, c, tEnd, every) {
    const n = geom.n, m = scheme.modes;
    const count = sampleCount(tEnd, every);
    const steps = Math.ceil(every / scheme.dt - 1e-9);
    const h = every / steps;
    const prog = intervalProgram(scheme, steps);
    let conservative = 1, hasSprings = false;
    for (let i = 0; i < n; i++) if (c.linear[i] !== c.nonlinear[i]) conservative = 0;
    for (let j = 0; j <= n; j++) if (c.springs[j] !== 1.0) hasSprings = true;
    const ratio = new Float64Array(n), y0 = new Float64Array(n), w0 = new Float64Array(n), v0 = new Float64Array(n);
    for (let i = 0; i < n; i++) { ratio[i] = c.linear[i] / c.nonlinear[i]; y0[i] = c.nonlinear[i] * geom.x0[i]; w0[i] = c.nonlinear[i] * 0.0; }
    k.fput_reset();
    const pairs = prog.kicks.length;
    const a = {
      kicks: doubles(k, prog.kicks), drifts: doubles(k, prog.drifts), check: ints(k, prog.check),
      mass: doubles(k, c.nonlinear), ratio: doubles(k, ratio), bonds: doubles(k, c.bonds),
      springs: hasSprings ? doubles(k, c.springs) : 0, y0: doubles(k, y0), w0: doubles(k, w0),
      x0: doubles(k, geom.x0), v0: doubles(k, v0), proj: doubles(k, geom.proj),
    };
    const outE = k.fput_alloc(8 * count * m), outTotal = k.fput_alloc(8 * count);
    const work = k.fput_alloc(8 * k.fput_work_doubles(n, pairs)), info = k.fput_alloc(8);
    if (!outE || !outTotal || !work || !info) throw new Error(`fput_alloc: out of memory (N = ${n}, ${count} samples)`);
    let status = k.fput_run(n, m, alpha, h, count, prog.lead, pairs, a.kicks, a.drifts, a.check, a.mass, a.ratio,
      a.bonds, a.springs, conservative, 0, a.y0, a.w0, a.proj, outE, outTotal, work, info);
    k.fput_sample(n, m, a.x0, a.v0, a.proj, outE, outTotal); // sample 0 (the engine: NumPy, within 8 N eps)
    const inf = new Int32Array(k.memory.buffer, info, 2);
    let written = inf[0];
    const nfev = inf[1];
    const e = new Float64Array(k.memory.buffer, outE, written * m).slice();
    const total = new Float64Array(k.memory.buffer, outTotal, written).slice();
    const t = new Float64Array(written);
    for (let s = 0; s < written; s++) t[s] = s * every;
    let tStop;
    let finite0 = written > 0 && Number.isFinite(total[0]);
    for (let j = 0; j < m && finite0; j++) finite0 = Number.isFinite(e[j]);
    if (written > 0 && !finite0) { // the energies of the initial state overflow already: no sample is valid
      if (status === OK) status = NONFINITE;
      return { t: t.slice(0, 0), e: e.slice(0, 0), total: total.slice(0, 0), status, nfev, tStop: 0.0, m, count };
    }
    if (status === OK) tStop = (count - 1) * every;
    else if (nfev === 0) tStop = 0.0;
    else tStop = (written - 1) * every + (every - 0.0); // times[written-1] + (times[1] - times[0])
    return { t, e, total, status, nfev, tStop, m, count };
  }

  // ---------------------------------------------------------------- fpulib.ensembles.recurrence
  function roundHalfEven(x) {
    const r = Math.round(x);
    return Math.abs(x % 1) === 0.5 && r % 2 !== 0 ? r - 1 : r;
  }

  function smoothed(t, f, period) {
    if (t.length < 2) return Float64Array.from(f);
    const width = roundHalfEven(period / (t[1] - t[0]));
    if (width <= 1 || f.length < width) return Float64Array.from(f);
    const w = 1.0 / width, left = Math.floor(width / 2), len = f.length, out = new Float64Array(len);
    for (let i = 0; i < len; i++) {
      let s = 0.0;
      for (let j = 0; j < width; j++) {
        const p = i + j - left;
        s += f[p < 0 ? 0 : p >= len ? len - 1 : p] * w;
      }
      out[i] = s;
    }
    return out;
  }

  function share(r, mode) {
    const f = new Float64Array(r.t.length);
    for (let s = 0; s < f.length; s++) f[s] = r.e[s * r.m + mode - 1] / r.total[s];
    return f;
  }

  function firstReturnPeak(t, f) {
    let mn = Infinity;
    for (const x of f) mn = Math.min(mn, x);
    const level = 0.5 * (1.0 + mn);
    let i = 0;
    while (i < f.length && !(f[i] < level)) i++;
    if (i === f.length) return null;
    while (i < f.length && !(f[i] >= level)) i++;
    if (i === f.length) return null;
    const up = i;
    while (i < f.length && !(f[i] < level)) i++;
    if (i === f.length) return null;
    let best = up;
    for (let j = up; j < i; j++) if (f[j] > f[best]) best = j;
    return [t[best], f[best]];
  }

  // T_R of the homogeneous chain (Eq. 1) from mode 1, amplitude 1: recurrence._search, its windows and sampling
  // from scheme.json (fpulib.viz.live_panel.LIVE_RUN)
  function recurrenceTime(k, scheme, geom, alpha) {
    const t1 = geom.t1, n = geom.n;
    const c = { linear: ones(n), nonlinear: ones(n), bonds: ones(n + 1), springs: ones(n + 1) };
    let tEnd = scheme.search_start_t1 * t1;
    while (tEnd <= scheme.search_limit_t1 * t1) {
      const r = run(k, scheme, geom, alpha, c, tEnd, t1 / scheme.search_samples_per_t1);
      if (r.status !== OK) throw new Error(`the homogeneous chain (n=${n}, alpha=${alpha}) diverged`);
      const peak = firstReturnPeak(r.t, smoothed(r.t, share(r, 1), t1));
      if (peak !== null) return { tR: peak[0], peak: peak[1] };
      tEnd *= 2.0;
    }
    throw new Error(`no recurrence of mode 1 found within ${scheme.search_limit_t1} T_1 for n=${n}, alpha=${alpha}`);
  }

  function classify(R, depth, diverged, th) {
    if (diverged || Number.isNaN(R)) return "diverged";
    if (depth > th.exchange) return "no exchange";
    if (R >= th.recurrence) return "recurrence";
    if (R >= Math.min(th.weak, th.recurrence)) return "weak";
    return "broken";
  }

  // recurrence.recurrence_metrics of one run (mode 1)
  function metrics(r, tR, period, th) {
    const diverged = r.status === BARRIER || r.status === NONFINITE;
    const lo = (1.0 - th.window) * tR, hi = (1.0 + th.window) * tR;
    const stoppedEarly = diverged && r.tStop < hi;
    if (r.t.length === 0) return { R: NaN, tPeak: NaN, depth: NaN, diverged: true, tStop: r.tStop, label: "diverged", f: new Float64Array(0) };
    const f = smoothed(r.t, share(r, 1), period);
    let depth = Infinity, any = false;
    for (let s = 0; s < f.length; s++) if (r.t[s] <= tR) { depth = Math.min(depth, f[s]); any = true; }
    if (!any) depth = NaN;
    let best = -1;
    for (let s = 0; s < f.length; s++) if (r.t[s] >= lo && r.t[s] <= hi && (best < 0 || f[s] > f[best])) best = s;
    if (stoppedEarly || best < 0) return { R: NaN, tPeak: NaN, depth, diverged: true, tStop: r.tStop, label: "diverged", f };
    const R = f[best];
    return { R, tPeak: r.t[best], depth, diverged: false, tStop: r.tStop, label: classify(R, depth, false, th), f };
  }

  // One draw of a setting as fpulib.ensembles.ensemble.simulate_draw computes it (scheme.span T_R, sampled every
  // T_1 / scheme.draw_samples_per_t1: fpulib.viz.live_panel.LIVE_RUN).
  function simulateDraw(k, scheme, geom, z, s, tR) {
    const c = chainArrays(geom.n, s.percent, s.terms, s.coupling, z);
    const r = run(k, scheme, geom, s.alpha, c, scheme.span * tR, geom.t1 / scheme.draw_samples_per_t1);
    return { run: r, metrics: metrics(r, tR, geom.t1, scheme), chain: c };
  }

  const api = { CLASSES, OK, BARRIER, NONFINITE, drawValues, chainArrays, sampleCount, intervalProgram, run,
    smoothed, share, firstReturnPeak, recurrenceTime, classify, metrics, simulateDraw, roundHalfEven };
  root.FpuLive = api;
  if (typeof module !== "undefined" && module.exports) module.exports = api;
})(typeof self !== "undefined" ? self : globalThis);
