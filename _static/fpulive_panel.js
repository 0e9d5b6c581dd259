// fpulive_panel.js -- the book's live panels: every <div class="fpu-live"> (fpulib.viz.live_panel.live_panel)
// becomes controls, a <canvas> of E_1..E_4 / E(0) against t/T_R, R, the class and the T_R marker, computed in a
// Web Worker (fpulive_worker.js) by the wasm kernel.  No library, no network: every file is fetched from
// ../fpulive/ beside this script's _static/ folder by _static/fpulive_common.js, loaded before this script.
(function () {
  "use strict";
  const C = window.FpuLiveCommon; // _static/fpulive_common.js: el, timeAxes and the loader of ../fpulive/
  if (!C) throw new Error("fpulive_panel.js: _static/fpulive_common.js must be loaded before it");
  const { el, fetched, json, kernelModule } = C;
  const MODELS = {
    eq1: { label: "Eq. 1 (no tolerance)", coupling: "symmetric" },
    eq2: { label: "Eq. 2 (symmetric)", coupling: "symmetric" },
    eq5: { label: "Eq. 5 (asymmetric)", coupling: "asymmetric" },
    bond: { label: "control (bond-disordered)", coupling: "bond" },
  };
  // The controls' ranges, the smallest |alpha|, the run's span, the window of R and the run's time-out come from
  // scheme.json (tools/live_assets.py, from fpulib.viz.live_panel): the page holds none of them itself.
  // A run without an answer for scheme.run_timeout_s is abandoned with a message (its worker dropped); a panel's
  // data-timeout (seconds), read at each run, overrides it, for the tests.
  const runTimeout = (div, scheme) =>
    1000 * (Number(div && div.dataset.timeout) > 0 ? Number(div.dataset.timeout) : scheme.run_timeout_s);
  const FILE_HINT = " (this page was opened as a file: browsers refuse a Web Worker and its fetches under file://; serve the book's folder over http, e.g. python -m http.server in _build/html)";
  const hint = () => (typeof location !== "undefined" && location.protocol === "file:" ? FILE_HINT : "");

  const WORKER = "fpulive_worker.js";
  const workerURL = () => C.workerURL(WORKER);
  const forgetWorkerURL = () => C.forgetWorkerURL(WORKER);

  // A worker that runs one setting at a time; a new run while one is in flight terminates it (the kernel call
  // is synchronous, so a stale run is cancelled by dropping its worker) and starts a fresh one.
  // A worker that fails (its script did not load, or it threw outside a run's try) is terminated and dropped,
  // and the run rejected: the next run starts a new one.  A run with no answer within `timeout` ms is
  // rejected with a message and its worker dropped the same way.
  class Runner {
    constructor(timeout) { this.worker = null; this.pending = null; this.seq = 0; this.timeout = timeout; }
    start(url) {
      const w = new Worker(url);
      this.worker = w;
      w.onmessage = (ev) => {
        const p = this.pending;
        if (!p || ev.data.id !== p.id) return; // a stale answer
        this.settle(p);
        ev.data.ok ? p.resolve(ev.data.result) : p.reject(new Error(ev.data.message));
      };
      w.onerror = (ev) => {
        ev.preventDefault();
        this.drop(w);
        forgetWorkerURL();
        const p = this.pending;
        if (p) { this.settle(p); p.reject(new Error(`the worker failed: ${ev.message || "its script did not load"}`)); }
      };
    }
    drop(w) { // terminate a worker and forget it, if it is the current one
      w.terminate();
      if (this.worker === w) this.worker = null;
    }
    settle(p) { clearTimeout(p.timer); if (this.pending === p) this.pending = null; }
    cancel() {
      const p = this.pending;
      if (!p) return;
      if (this.worker && p.posted) this.drop(this.worker); // the worker is computing the stale run: drop it
      this.settle(p);
      p.reject(Object.assign(new Error("cancelled"), { cancelled: true }));
    }
    async run(setting) {
      this.cancel();
      const id = ++this.seq;
      this.pending = { id, resolve: null, reject: null, timer: null };
      const answer = new Promise((resolve, reject) => Object.assign(this.pending, { resolve, reject }));
      try {
        const [url, module, scheme, geom, draw] = await Promise.all([
          workerURL(), kernelModule(), json("scheme.json"), json(`geometry/${setting.n}.json`),
          json(`deviates/${setting.draw}.json`),
        ]);
        if (!this.pending || this.pending.id !== id) return answer; // superseded while fetching
        if (!this.worker) this.start(url);
        const p = this.pending;
        p.timer = setTimeout(() => {
          if (this.pending !== p) return;
          if (this.worker) { this.drop(this.worker); forgetWorkerURL(); }
          this.settle(p);
          p.reject(new Error(`no answer from the worker within ${this.timeout / 1000} s: it was stopped, and the next move starts a new one`));
        }, this.timeout);
        this.worker.postMessage({ id, module, scheme, geom, z: draw.z, setting });
        p.posted = true;
      } catch (err) {
        if (this.pending && this.pending.id === id) {
          const p = this.pending;
          this.settle(p);
          p.reject(err);
        }
      }
      return answer;
    }
  }

  // A typed value of control `name` within limits[name] = [lo, hi]: a blank or non-number keeps `previous`,
  // an integer control (opts.integer) rounds, a value outside is clamped, and |alpha| is raised to
  // opts.alphaMin; each change is told in `notes`.  (Number("") and Number(" ") are 0, hence the blank test.)
  function clampIn(limits, name, raw, previous, notes, opts = {}) {
    const [lo, hi] = limits[name];
    const text = String(raw);
    let v = Number(text);
    if (text.trim() === "" || !Number.isFinite(v)) {
      notes.push(`${name}: "${text}" is not a number, kept ${previous}`);
      return previous;
    }
    if (opts.integer) {
      const r = Math.round(v);
      if (r !== v) notes.push(`${name} ${v} rounded to ${r}`);
      v = r;
    }
    if (v < lo || v > hi) {
      const c = Math.min(Math.max(v, lo), hi);
      notes.push(`${name} ${v} is outside ${lo}..${hi}: clamped to ${c}`);
      v = c;
    }
    const amin = opts.alphaMin;
    if (amin !== undefined && Math.abs(v) < amin) {
      const c = v < 0 ? -amin : amin;
      notes.push(`${name} ${v} is below ${amin} in size (no recurrence without the nonlinearity): set to ${c}`);
      v = c;
    }
    return v;
  }
  function clampNumber(scheme, name, raw, previous, notes) {
    return clampIn(scheme.limits, name, raw, previous, notes,
      { integer: name === "draw" || name === "n", alphaMin: name === "alpha" ? scheme.alpha_min : undefined });
  }

  // A panel's form of controls, as controls[name].value: a number (a range and a box, `name` and `name-value`)
  // within limits[name], each typed or slid value through clamp(name, raw, previous, notes); or a select of
  // [value, text] options.  A change tells its notes by note(list) and calls schedule().
  function controlForm(limits, clamp, note, schedule) {
    const form = el("div", { class: "fpu-live-controls" });
    const controls = {};
    function numberControl(name, label, value, step) {
      const [lo, hi] = limits[name];
      const range = el("input", { type: "range", min: lo, max: hi, step, value, name, "aria-label": label });
      const box = el("input", { type: "number", min: lo, max: hi, step: name === "percent" ? "any" : step, value, name: name + "-value", "aria-label": label + " (value)" });
      controls[name] = { value: Number(value) };
      const set = (raw) => {
        const notes = [];
        const v = clamp(name, raw, controls[name].value, notes);
        controls[name].value = v;
        range.value = v;
        box.value = v;
        note(notes);
        schedule();
      };
      range.addEventListener("input", () => set(range.value));
      box.addEventListener("change", () => set(box.value));
      form.append(el("label", { class: "fpu-live-control" }, el("span", { text: label }), range, box));
    }
    function selectControl(name, label, options, value) {
      const sel = el("select", { name, "aria-label": label });
      for (const [v, text] of options) sel.append(el("option", { value: v, text }));
      sel.value = value;
      controls[name] = { get value() { return sel.value; } };
      sel.addEventListener("change", () => { note([]); schedule(); });
      form.append(el("label", { class: "fpu-live-control" }, el("span", { text: label }), sel));
    }
    return { form, controls, numberControl, selectControl };
  }

  // The panel's error line (the file:// hint when the page is a file) and state "error".
  function showError(div, error, readout, err) {
    error.textContent = `The live computation failed: ${err.message}${hint()}`;
    if (readout) readout.textContent = "";
    div.dataset.state = "error";
  }
  // scheme.json before a panel is built (its controls' ranges); a failure is shown in the panel.
  async function withScheme(div, build) {
    let scheme;
    try {
      scheme = await json("scheme.json");
    } catch (err) {
      const error = el("div", { class: "fpu-live-error", role: "alert" });
      div.append(error);
      showError(div, error, null, err);
      delete div.dataset.ready; // a later call may try again
      return;
    }
    build(scheme);
  }

  function setupPanel(div) {
    if (div.dataset.ready) return Promise.resolve();
    div.dataset.ready = "1";
    return withScheme(div, (scheme) => buildPanel(div, scheme));
  }
  function buildPanel(div, scheme) {
    const LIMITS = scheme.limits, SPAN = scheme.span, WINDOW = scheme.window;
    const colours = JSON.parse(div.dataset.modeColours || '["#0072B2","#E69F00","#009E73","#CC79A7"]');
    const classColours = JSON.parse(div.dataset.classColours || "{}");
    const runner = new Runner(runTimeout(div, scheme));
    const trKnown = new Map();
    div.replaceChildren();
    const clamp = (name, raw, previous, notes) => clampNumber(scheme, name, raw, previous, notes);
    const { form, controls, numberControl, selectControl } = controlForm(LIMITS, clamp, note, schedule);

    const coupling = div.dataset.coupling || "symmetric";
    const model0 = Number(div.dataset.percent) === 0 ? "eq1" : { symmetric: "eq2", asymmetric: "eq5", bond: "bond" }[coupling];
    numberControl("percent", "tolerance ± %", div.dataset.percent || "1", "0.05");
    numberControl("draw", "draw", div.dataset.draw || "0", "1");
    selectControl("model", "model", Object.entries(MODELS).map(([k, m]) => [k, m.label]), model0);
    selectControl("terms", "terms", [["both", "both"], ["linear", "linear"], ["nonlinear", "nonlinear"]], div.dataset.terms || "both");
    numberControl("n", "N", div.dataset.n || "64", "1");
    numberControl("alpha", "α", div.dataset.alpha || "0.25", "0.01");

    const canvas = el("canvas", { class: "fpu-live-canvas", width: "720", height: "300", role: "img", "aria-label": "E_k / E(0) against t / T_R" });
    const readout = el("div", { class: "fpu-live-readout", "aria-live": "polite" });
    const notes = el("div", { class: "fpu-live-note" });
    const error = el("div", { class: "fpu-live-error", role: "alert" });
    div.append(form, canvas, readout, notes, error);
    div.dataset.state = "idle";
    div.dataset.runs = "0";

    function note(list) { notes.textContent = list.join("; "); }

    function setting() {
      const model = controls.model.value;
      return {
        n: controls.n.value, alpha: controls.alpha.value, draw: controls.draw.value, terms: controls.terms.value,
        coupling: MODELS[model].coupling, percent: model === "eq1" ? 0 : controls.percent.value,
      };
    }

    let timer = null;
    function schedule() { clearTimeout(timer); timer = setTimeout(go, 30); }

    async function go() {
      const s = setting();
      const key = `${s.n}|${s.alpha}`;
      if (trKnown.has(key)) s.tR = trKnown.get(key);
      if (div.dataset.crash) s.crash = div.dataset.crash;
      div.dataset.state = "running";
      readout.textContent = trKnown.has(key) ? "computing…" : `computing T_R of the ideal chain (N = ${s.n}) and the draw…`;
      try {
        runner.timeout = runTimeout(div, scheme);
        const r = await runner.run(s);
        trKnown.set(key, r.tR);
        error.textContent = "";
        draw(r, s);
        div.fpuLast = { setting: s, result: r };
        div.dataset.runs = String(Number(div.dataset.runs) + 1);
        div.dataset.state = "done";
      } catch (err) {
        if (err.cancelled) return;
        showError(div, error, readout, err);
      }
    }

    function draw(r, s) {
      const { ctx, W, H, R, T, B, X, Y } = C.timeAxes(canvas,
        { span: SPAN, step: 0.25, digits: 2, ylabel: "E_k / E(0)", marks: [1], band: [1 - WINDOW, 1 + WINDOW] });
      const n = r.t.length, m = r.m, ok = Number.isFinite(r.reference) && r.reference > 0;
      for (let k = 0; k < Math.min(4, m) && ok; k++) {
        ctx.strokeStyle = colours[k % colours.length]; ctx.lineWidth = 1.3; ctx.beginPath();
        let pen = false;
        for (let j = 0; j < n; j++) {
          const y = r.e[j * m + k] / r.reference;
          if (!Number.isFinite(y)) { pen = false; continue; } // never a NaN curve
          const px = X(r.t[j] / r.tR), py = Y(Math.min(Math.max(y, -0.02), 1.02));
          pen ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
          pen = true;
        }
        ctx.stroke();
        ctx.fillStyle = colours[k % colours.length]; ctx.textAlign = "left";
        ctx.fillText(`E${k + 1}`, W - R - 150 + 36 * k, T + 14);
      }
      const diverged = r.label === "diverged";
      if (diverged) {
        const xs = Math.min(r.tStop / r.tR, SPAN);
        ctx.strokeStyle = classColours.diverged || "#000"; ctx.setLineDash([5, 3]);
        ctx.beginPath(); ctx.moveTo(X(xs), T); ctx.lineTo(X(xs), H - B); ctx.stroke(); ctx.setLineDash([]);
        ctx.fillStyle = "#000"; ctx.textAlign = xs > 1.2 ? "right" : "left";
        ctx.fillText(` diverged at ${(r.tStop / r.tR).toFixed(2)} T_R `, X(xs), T + 30);
      }
      const cls = el("span", { class: "fpu-live-class", text: r.label });
      cls.style.color = classColours[r.label] || "inherit";
      const rText = diverged ? "R = — " : `R = ${r.R.toFixed(3)} `;
      const model = MODELS[controls.model.value].label;
      readout.replaceChildren(
        el("strong", { class: "fpu-live-R", text: rText }), "(", cls, ")",
        ` · T_R = ${(r.tR / r.t1).toFixed(1)} T_1 · ${model}, ±${s.percent} % in ${s.terms}, N = ${s.n}, α = ${s.alpha}, draw ${s.draw}` +
        ` · ${r.samples} samples, ${r.seconds.toFixed(2)} s`,
      );
    }

    go();
  }

  // ---------------------------------------------------------------- chapter 09: one cell of the design chart, live
  // Every <div class="fpu-live-ens"> (fpulib.viz.live_panel.ensemble_panel): draws 0..k-1 of one setting run in a
  // pool of Web Workers (the same worker and kernel as the panels above), one draw per message, each worker
  // taking the next draw when it answers; the class fractions and the recurrence fraction with its 95 %
  // Clopper-Pearson interval, beside the chart's own classes of that cell when it is one.
  const ENS_MODELS = { eq2: { label: "Eq. 2 (symmetric)", coupling: "symmetric" }, eq5: { label: "Eq. 5 (asymmetric)", coupling: "asymmetric" } };
  const CLASS_ORDER = ["recurrence", "weak", "broken", "no exchange", "diverged"]; // fpulib.ensembles.recurrence.CLASSES
  const POOL_CAP = 4; // workers at most: one per logical core the browser reports, from 1 to 4
  function poolSize() {
    const h = Math.floor(Number(navigator.hardwareConcurrency)) || 1;
    return Math.max(1, Math.min(h, POOL_CAP));
  }
  const ensembleDeviates = () => fetched("ensemble_deviates.f64", (r) => r.arrayBuffer().then((b) => new Float64Array(b)));

  // P(X >= k) for X ~ Binomial(n, x): the regularized incomplete beta I_x(k, n - k + 1), summed term by term in logs
  function upperTail(k, n, x) {
    if (k <= 0 || x >= 1) return 1.0;
    if (k > n || x <= 0) return 0.0;
    const lx = Math.log(x), l1 = Math.log1p(-x);
    let logC = 0.0, sum = 0.0;
    for (let j = 1; j <= n; j++) {
      logC += Math.log((n - j + 1) / j);
      if (j >= k) sum += Math.exp(logC + j * lx + (n - j) * l1);
    }
    return Math.min(sum, 1.0);
  }
  function bisect(f, target) { // f increasing on [0, 1]
    let lo = 0.0, hi = 1.0;
    for (let i = 0; i < 200; i++) {
      const mid = 0.5 * (lo + hi);
      if (mid === lo || mid === hi) break;
      if (f(mid) < target) lo = mid; else hi = mid;
    }
    return 0.5 * (lo + hi);
  }
  // The Clopper-Pearson interval of fpulib.ensembles.stats.binomial_interval: beta quantiles as binomial tails
  function clopperPearson(k, n, confidence = 0.95) {
    if (!Number.isInteger(n) || n < 1) throw new RangeError(`n must be an integer >= 1, got ${n}`);
    if (!Number.isInteger(k) || k < 0 || k > n) throw new RangeError(`k must be an integer in 0..${n}, got ${k}`);
    if (!(confidence > 0 && confidence < 1)) throw new RangeError(`confidence must be in (0, 1), got ${confidence}`);
    const a = 1.0 - confidence;
    const lo = k === 0 ? 0.0 : bisect((x) => upperTail(k, n, x), a / 2);
    const hi = k === n ? 1.0 : bisect((x) => upperTail(k + 1, n, x), 1 - a / 2);
    return [lo, hi];
  }

  // A worker of the pool that fails (its script did not load, or it threw outside a draw's try) is terminated
  // and dropped from the pool, and the run it serves rejected; a run with no answer from any worker within
  // `timeout` ms is rejected with a message, its workers dropped.
  class EnsembleRunner {
    constructor(timeout) { this.pool = []; this.job = null; this.seq = 0; this.trKnown = new Map(); this.timeout = timeout; }
    spawn(url) {
      const w = new Worker(url);
      w.onerror = (ev) => { // from its creation: a script that fails to load fires before any message
        ev.preventDefault();
        this.restart();
        const job = this.job;
        if (job) this.fail(job, new Error(`a worker failed: ${ev.message || "its script did not load"}`));
      };
      this.pool.push(w);
    }
    restart() { // every worker of the pool came from the same code: drop them all, and fetch the code again
      for (const w of this.pool) w.terminate();
      this.pool = [];
      forgetWorkerURL();
    }
    watch(job) { // (re)arm the run's timeout: at every answer
      clearTimeout(job.timer);
      job.timer = setTimeout(() => {
        this.restart();
        this.fail(job, new Error(`no answer from the workers within ${this.timeout / 1000} s: they were stopped, and the next move starts new ones`));
      }, this.timeout);
    }
    drop(job) { // terminate the workers computing a stale or failed run (the kernel call is synchronous)
      clearTimeout(job.timer);
      for (const w of job.busy) w.terminate();
      this.pool = this.pool.filter((w) => !job.busy.has(w));
      job.busy.clear();
    }
    cancel() {
      const job = this.job;
      if (!job) return;
      this.job = null;
      this.drop(job);
      job.reject(Object.assign(new Error("cancelled"), { cancelled: true }));
    }
    fail(job, err) {
      if (this.job !== job) return;
      this.job = null;
      this.drop(job);
      job.reject(err);
    }
    close() { this.cancel(); for (const w of this.pool) w.terminate(); this.pool = []; }
    async run(s, count, onDraw) {
      this.cancel();
      const job = { id: ++this.seq, busy: new Set(), results: new Array(count), done: 0, next: 0, timer: null };
      this.job = job;
      const answer = new Promise((resolve, reject) => Object.assign(job, { resolve, reject }));
      try {
        const [url, module, scheme, geom, z] = await Promise.all([
          workerURL(), kernelModule(), json("scheme.json"), json(`geometry/${s.n}.json`), ensembleDeviates(),
        ]);
        if (this.job !== job) return answer; // superseded while fetching
        const per = scheme.ensemble_deviates;
        if (!(per >= 2 * s.n + 1) || z.length < count * per) {
          throw new Error(`ensemble_deviates.f64 holds ${z.length} deviates, ${count} draws at N = ${s.n} need ${per} each`);
        }
        const size = Math.min(poolSize(), count);
        while (this.pool.length < size) this.spawn(url);
        const workers = this.pool.slice(0, size);
        const key = `${s.n}|${s.alpha}`, t0 = performance.now();
        if (typeof s.tR === "number") this.trKnown.set(key, s.tR); // known to the caller (the benchmark)
        const send = (w) => {
          const d = job.next++;
          job.busy.add(w);
          w.onmessage = (ev) => {
            if (this.job !== job || !ev.data.id || ev.data.id.job !== job.id) return; // a stale answer
            job.busy.delete(w);
            if (!ev.data.ok) { this.fail(job, new Error(ev.data.message)); return; }
            this.watch(job);
            const r = ev.data.result;
            job.results[ev.data.id.draw] = r;
            job.done++;
            this.trKnown.set(key, r.tR);
            if (onDraw) onDraw(job.done, count, ev.data.id.draw, r);
            if (job.done === count) {
              clearTimeout(job.timer);
              this.job = null;
              job.resolve({ results: job.results, tR: r.tR, t1: r.t1, workers: size, seconds: (performance.now() - t0) / 1000 });
              return;
            }
            for (const v of workers) if (!job.busy.has(v) && job.next < count) send(v); // T_R is known from now on
          };
          const tR = this.trKnown.get(key);
          w.postMessage({ id: { job: job.id, draw: d }, module, scheme, geom, z: z.slice(d * per, (d + 1) * per),
            setting: { ...s, draw: d, tR, brief: true } });
        };
        this.watch(job);
        if (this.trKnown.has(key)) workers.forEach((w) => job.next < count && send(w));
        else send(workers[0]); // T_R of the ideal chain first, in one worker with draw 0; then every worker
      } catch (err) {
        this.fail(job, err);
      }
      return answer;
    }
  }

  const pct = (x) => `${(100 * x).toFixed(0)} %`;

  function setupEnsemble(div) {
    if (div.dataset.ready) return Promise.resolve();
    div.dataset.ready = "1";
    return withScheme(div, (scheme) => buildEnsemble(div, scheme));
  }
  function buildEnsemble(div, scheme) {
    const ENS_LIMITS = scheme.ensemble_limits;
    const colours = JSON.parse(div.dataset.classColours || "{}");
    const letters = JSON.parse(div.dataset.classLetters || "{}");
    const chart = JSON.parse(div.dataset.chart || "{}");
    const alpha = Number(div.dataset.alpha || "0.25");
    const byLetter = Object.fromEntries(Object.entries(letters).map(([c, l]) => [l, c]));
    const cells = {}; // coupling -> [[n, percent, letters]]
    for (const [coupling, m] of Object.entries(chart)) {
      cells[coupling] = Object.entries(m).map(([k, v]) => { const [n, p] = k.split("|"); return [Number(n), Number(p), v]; });
    }
    const runner = new EnsembleRunner(runTimeout(div, scheme));
    div.replaceChildren();
    const clamp = (name, raw, previous, notes) => clampIn(ENS_LIMITS, name, raw, previous, notes, { integer: name !== "percent" });
    const { form, controls, numberControl, selectControl } = controlForm(ENS_LIMITS, clamp, note, schedule);
    numberControl("percent", "tolerance ± %", div.dataset.percent || "1", "0.05");
    numberControl("n", "N", div.dataset.n || "32", "1");
    selectControl("model", "model", Object.entries(ENS_MODELS).map(([k, m]) => [k, m.label]), div.dataset.coupling === "asymmetric" ? "eq5" : "eq2");
    selectControl("terms", "terms", [["both", "both"], ["linear", "linear"], ["nonlinear", "nonlinear"]], div.dataset.terms || "both");
    numberControl("draws", "draws", div.dataset.draws || "20", "1");

    const bar = el("progress", { class: "fpu-ens-progress", max: "1", value: "0" });
    const barText = el("span", { class: "fpu-ens-progress-text" });
    const canvas = el("canvas", { class: "fpu-live-canvas", width: "720", height: "280", role: "img", "aria-label": "R of every draw and the class fractions" });
    const readout = el("div", { class: "fpu-live-readout", "aria-live": "polite" });
    const classes = el("div", { class: "fpu-ens-classes" });
    const chartLine = el("div", { class: "fpu-ens-chart" });
    const notes = el("div", { class: "fpu-live-note" });
    const error = el("div", { class: "fpu-live-error", role: "alert" });
    div.append(form, el("div", { class: "fpu-ens-bar" }, bar, barText), canvas, readout, classes, chartLine, notes, error);
    div.dataset.state = "idle";
    div.dataset.runs = "0";
    function note(list) { notes.textContent = list.join("; "); }

    function setting() {
      const m = ENS_MODELS[controls.model.value];
      return { n: controls.n.value, alpha, percent: controls.percent.value, terms: controls.terms.value, coupling: m.coupling };
    }
    let timer = null;
    function schedule() { clearTimeout(timer); timer = setTimeout(go, 60); }

    async function go() {
      const s = setting(), count = controls.draws.value;
      if (div.dataset.crash) s.crash = div.dataset.crash;
      div.dataset.state = "running";
      bar.max = count;
      bar.value = 0;
      barText.textContent = ` 0 of ${count} draws`;
      readout.textContent = runner.trKnown.has(`${s.n}|${s.alpha}`) ? "computing…" : `computing T_R of the ideal chain (N = ${s.n}), then the draws…`;
      const partial = new Array(count);
      try {
        runner.timeout = runTimeout(div, scheme);
        const out = await runner.run(s, count, (done, total, d, r) => {
          partial[d] = r;
          bar.value = done;
          barText.textContent = ` ${done} of ${total} draws`;
          drawFigure(partial, count, null);
        });
        error.textContent = "";
        const summary = summarise(out.results);
        drawFigure(out.results, count, summary);
        show(summary, s, count, out);
        div.fpuLast = { setting: s, count, results: out.results, summary, workers: out.workers, seconds: out.seconds };
        div.dataset.runs = String(Number(div.dataset.runs) + 1);
        div.dataset.state = "done";
      } catch (err) {
        if (err.cancelled) return;
        showError(div, error, readout, err);
      }
    }

    function summarise(results) {
      const counts = Object.fromEntries(CLASS_ORDER.map((c) => [c, 0]));
      const rs = [];
      for (const r of results) {
        counts[r.label] += 1;
        if (r.label !== "diverged" && Number.isFinite(r.R)) rs.push(r.R);
      }
      rs.sort((a, b) => a - b);
      const m = rs.length;
      const median = m ? (m % 2 ? rs[(m - 1) / 2] : 0.5 * (rs[m / 2 - 1] + rs[m / 2])) : NaN;
      const k = counts.recurrence, n = results.length;
      return { counts, k, n, ci: clopperPearson(k, n), median };
    }

    function chartCell(s) {
      if (s.terms !== "both") return null;
      return (cells[s.coupling] || []).find(([n, p]) => n === s.n && p === s.percent) || null;
    }

    function show(sum, s, count, out) {
      const model = ENS_MODELS[controls.model.value].label;
      readout.replaceChildren(
        el("strong", { class: "fpu-ens-fraction", text: `recurrence ${sum.k} of ${sum.n} = ${pct(sum.k / sum.n)} [${pct(sum.ci[0])}, ${pct(sum.ci[1])}]` }),
        ` (95 % Clopper–Pearson) · median R ${Number.isFinite(sum.median) ? sum.median.toFixed(3) : "—"} (diverged draws left out)` +
        ` · T_R = ${(out.tR / out.t1).toFixed(1)} T_1 · ${model}, ±${s.percent} % in ${s.terms}, N = ${s.n}, draws 0–${count - 1}` +
        ` · ${out.workers} worker${out.workers > 1 ? "s" : ""}, ${out.seconds.toFixed(2)} s`,
      );
      classes.replaceChildren(...CLASS_ORDER.map((c) => {
        const sw = el("span", { class: "fpu-ens-swatch" });
        sw.style.background = colours[c] || "#888";
        return el("span", { class: "fpu-ens-class", "data-class": c }, sw, ` ${c}: ${sum.counts[c]} (${pct(sum.counts[c] / sum.n)})`);
      }));
      const cell = chartCell(s);
      if (!cell) {
        const sizes = [...new Set((cells[s.coupling] || []).map((c) => c[0]))].join(", ");
        const tols = [...new Set((cells[s.coupling] || []).map((c) => c[1]))].sort((a, b) => a - b).join(", ");
        chartLine.textContent = `Not a cell of the design chart (its cells here: N = ${sizes} at ±${tols} %, tolerance in both terms).`;
        return;
      }
      const all = [...cell[2]], first = all.slice(0, count);
      const kAll = all.filter((l) => byLetter[l] === "recurrence").length;
      const kFirst = first.filter((l) => byLetter[l] === "recurrence").length;
      const ciAll = clopperPearson(kAll, all.length);
      const same = first.length === count && first.every((l, d) => byLetter[l] === out.results[d].label);
      chartLine.textContent = `The chart's cell (${model}, ±${cell[1]} %, N = ${cell[0]}): recurrence ${kAll} of ${all.length} = ` +
        `${pct(kAll / all.length)} [${pct(ciAll[0])}, ${pct(ciAll[1])}]; its draws 0–${first.length - 1}: ${kFirst} of ${first.length}` +
        (first.length === count ? (same ? ", every draw's class the same as here." : ", classes NOT the same as here.") : ".");
      chartLine.dataset.same = same ? "1" : "0";
    }

    function drawFigure(results, count, sum) {
      const ctx = canvas.getContext("2d");
      const W = canvas.width, H = canvas.height, L = 44, Rt = 190, T = 12, B = 34;
      const pw = W - L - Rt, top = T, bot = H - B - 26; // R in [0, 1] from bot to top; diverged row below
      const X = (d) => L + (count > 1 ? (d / (count - 1)) : 0.5) * pw, Y = (y) => bot - y * (bot - top);
      ctx.clearRect(0, 0, W, H);
      ctx.font = "12px sans-serif"; ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.fillStyle = "#333";
      ctx.strokeRect(L - 6, top - 4, pw + 12, H - B - top + 4);
      ctx.textAlign = "right";
      for (const y of [0, 0.5, 0.8, 1]) ctx.fillText(String(y), L - 9, Y(y) + 4);
      ctx.fillText("div.", L - 9, H - B - 4);
      ctx.setLineDash([3, 3]);
      for (const [y, c] of [[0.8, colours.recurrence], [0.5, colours.weak]]) {
        ctx.strokeStyle = c || "#666"; ctx.beginPath(); ctx.moveTo(L - 6, Y(y)); ctx.lineTo(L + pw + 6, Y(y)); ctx.stroke();
      }
      ctx.setLineDash([]);
      ctx.textAlign = "center"; ctx.fillStyle = "#333";
      ctx.fillText(`draw (0–${count - 1})`, L + pw / 2, H - 8);
      ctx.save(); ctx.translate(11, (top + bot) / 2); ctx.rotate(-Math.PI / 2); ctx.fillText("R", 0, 0); ctx.restore();
      for (let d = 0; d < count; d++) {
        const r = results[d];
        if (!r) continue;
        ctx.fillStyle = colours[r.label] || "#888"; ctx.strokeStyle = ctx.fillStyle;
        if (r.label === "diverged" || !Number.isFinite(r.R)) { // counted and marked on its own row, never a NaN point
          const x = X(d), y = H - B - 8;
          ctx.beginPath(); ctx.moveTo(x - 3, y - 3); ctx.lineTo(x + 3, y + 3); ctx.moveTo(x - 3, y + 3); ctx.lineTo(x + 3, y - 3); ctx.stroke();
        } else {
          ctx.beginPath(); ctx.arc(X(d), Y(Math.min(Math.max(r.R, 0), 1)), 3, 0, 2 * Math.PI); ctx.fill();
        }
      }
      // the class fractions, one stacked bar (done draws only while running)
      const bx = W - Rt + 30, bw = 34, bh = H - B - top;
      const done = results.filter(Boolean);
      let y0 = top;
      ctx.strokeStyle = "#999"; ctx.strokeRect(bx, top, bw, bh);
      for (const c of CLASS_ORDER) {
        const k = done.filter((r) => r.label === c).length;
        if (!k) continue;
        const h = (k / count) * bh;
        ctx.fillStyle = colours[c] || "#888"; ctx.fillRect(bx, y0, bw, h);
        ctx.fillStyle = "#333"; ctx.textAlign = "left";
        if (h >= 11) ctx.fillText(`${c} ${pct(k / count)}`, bx + bw + 6, y0 + h / 2 + 4);
        y0 += h;
      }
      ctx.textAlign = "center"; ctx.fillStyle = "#333";
      ctx.fillText(sum ? `${sum.n} draws` : `${done.length} of ${count}`, bx + bw / 2, H - 8);
    }

    go();
  }

  const STYLE = `.fpu-live{border:1px solid #ddd;border-radius:4px;padding:.6em;margin:1em 0}
.fpu-live-controls{display:flex;flex-wrap:wrap;gap:.4em 1.2em;font-size:.85em}
.fpu-live-control{display:flex;align-items:center;gap:.4em}
.fpu-live-control input[type=number]{width:5.5em}
.fpu-live-canvas{width:100%;max-width:720px;height:auto;display:block;margin:.5em 0}
.fpu-live-readout{font-size:.9em}.fpu-live-note{font-size:.85em;color:#8a5a00}
.fpu-live-error{color:#b00020;font-weight:bold}
.fpu-live-ens{border:1px solid #ddd;border-radius:4px;padding:.6em;margin:1em 0}
.fpu-ens-bar{font-size:.85em;margin:.4em 0}.fpu-ens-bar progress{width:16em;vertical-align:middle}
.fpu-ens-classes{display:flex;flex-wrap:wrap;gap:.2em 1em;font-size:.85em}.fpu-ens-chart{font-size:.85em;margin-top:.3em}
.fpu-ens-swatch{display:inline-block;width:.8em;height:.8em;vertical-align:middle}
@media print{.fpu-live,.fpu-live-ens{display:none}}`; // the PDF keeps a static figure, whose caption names the live panel

  function all() {
    if (document.querySelector(".fpu-live, .fpu-live-ens") && !document.getElementById("fpu-live-style")) {
      document.head.append(el("style", { id: "fpu-live-style", text: STYLE }));
    }
    const start = (setup, what) => (div) => {
      const failed = (err) => div.append(el("div", { class: "fpu-live-error", role: "alert", text: `The live ${what} could not start: ${err.message}` }));
      try { setup(div).catch(failed); } catch (err) { failed(err); }
    };
    document.querySelectorAll(".fpu-live").forEach(start(setupPanel, "panel"));
    document.querySelectorAll(".fpu-live-ens").forEach(start(setupEnsemble, "ensemble"));
  }
  // For the browser tests: one setting through a fresh worker, every sample ({full: true}).
  window.FpuLivePanels = {
    base: C.base,
    compute: async (s) => {
      const r = new Runner(runTimeout(null, await json("scheme.json")));
      const done = () => r.worker && r.worker.terminate();
      return r.run({ ...s, full: true }).finally(done);
    },
    // draws 0..count-1 of a setting through a fresh pool of workers: {results (per draw), tR, workers, seconds}
    ensemble: async (s, count) => {
      const r = new EnsembleRunner(runTimeout(null, await json("scheme.json")));
      return r.run(s, count).finally(() => r.close());
    },
    interval: clopperPearson,
    poolSize,
    clampIn,
    clampNumber,
  };
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", all); else all();
})();
