// fpulive_panel.js -- the book's live panels: every <div class="fpu-live"> (fpulib.viz.live_panel.live_panel)
// becomes controls, a <canvas> of E_1..E_4 / E(0) against t/T_R, R, the class and the T_R marker, computed in a
// Web Worker (fpulive_worker.js) by the wasm kernel.  No library, no network: every file is fetched from
// ../fpulive/ beside this script's _static/ folder (relative URLs; kernel/web/ and tools/live_assets.py).
(function () {
  "use strict";
  const script = document.currentScript;
  const BASE = new URL("../fpulive/", script && script.src ? script.src : location.href).href;
  const MODELS = {
    eq1: { label: "Eq. 1 (no tolerance)", coupling: "symmetric" },
    eq2: { label: "Eq. 2 (symmetric)", coupling: "symmetric" },
    eq5: { label: "Eq. 5 (asymmetric)", coupling: "asymmetric" },
    bond: { label: "control (bond-disordered)", coupling: "bond" },
  };
  const LIMITS = { percent: [0, 20], draw: [0, 99], n: [8, 128], alpha: [-1, 1] };
  const ALPHA_MIN = 0.05; // |alpha| below it: T_R grows without bound (no recurrence at alpha = 0)
  const SPAN = 1.5, WINDOW = 0.25;

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
    }
    for (const c of children) e.append(c);
    return e;
  }

  // The panel's files, each fetched once per page (a failed fetch is tried again on the next run).
  const files = new Map();
  function fetched(path, how) {
    if (!files.has(path)) {
      const p = fetch(BASE + path).then((r) => {
        if (!r.ok) throw new Error(`${path}: HTTP ${r.status}`);
        return how(r);
      });
      p.catch(() => files.delete(path));
      files.set(path, p);
    }
    return files.get(path);
  }
  const json = (path) => fetched(path, (r) => r.json());
  const kernelModule = () => fetched("fput_kernel.wasm", (r) => r.arrayBuffer().then((b) => WebAssembly.compile(b)));
  // The worker's code as a Blob (core + worker): a restarted worker needs no network.
  const workerURL = () => fetched("fpulive_worker.js", async (r) => {
    const core = await fetch(BASE + "fpulive_core.js").then((c) => {
      if (!c.ok) throw new Error(`fpulive_core.js: HTTP ${c.status}`);
      return c.text();
    });
    return URL.createObjectURL(new Blob([core, "\n", await r.text()], { type: "text/javascript" }));
  });

  // A worker that runs one setting at a time; a new run while one is in flight terminates it (the kernel call
  // is synchronous, so a stale run is cancelled by dropping its worker) and starts a fresh one.
  class Runner {
    constructor() { this.worker = null; this.pending = null; this.seq = 0; }
    start(url) {
      this.worker = new Worker(url);
      this.worker.onmessage = (ev) => {
        const p = this.pending;
        if (!p || ev.data.id !== p.id) return; // a stale answer
        this.pending = null;
        ev.data.ok ? p.resolve(ev.data.result) : p.reject(new Error(ev.data.message));
      };
      this.worker.onerror = (ev) => {
        ev.preventDefault();
        const p = this.pending;
        this.pending = null;
        if (p) p.reject(new Error(ev.message || "the worker failed"));
      };
    }
    cancel() {
      if (!this.pending) return;
      if (this.worker && this.pending.posted) { // the worker is computing the stale run: drop it
        this.worker.terminate();
        this.worker = null;
      }
      this.pending.reject(Object.assign(new Error("cancelled"), { cancelled: true }));
      this.pending = null;
    }
    async run(setting) {
      this.cancel();
      const id = ++this.seq;
      this.pending = { id, resolve: null, reject: null };
      const answer = new Promise((resolve, reject) => Object.assign(this.pending, { resolve, reject }));
      try {
        const [url, module, scheme, geom, draw] = await Promise.all([
          workerURL(), kernelModule(), json("scheme.json"), json(`geometry/${setting.n}.json`),
          json(`deviates/${setting.draw}.json`),
        ]);
        if (!this.pending || this.pending.id !== id) return answer; // superseded while fetching
        if (!this.worker) this.start(url);
        this.worker.postMessage({ id, module, scheme, geom, z: draw.z, setting });
        this.pending.posted = true;
      } catch (err) {
        if (this.pending && this.pending.id === id) {
          const p = this.pending;
          this.pending = null;
          p.reject(err);
        }
      }
      return answer;
    }
  }

  function clampNumber(name, raw, notes) {
    const [lo, hi] = LIMITS[name];
    let v = Number(raw);
    if (!Number.isFinite(v)) { notes.push(`${name}: "${raw}" is not a number, set to ${lo}`); return lo; }
    if (name === "draw" || name === "n") {
      const r = Math.round(v);
      if (r !== v) notes.push(`${name} ${v} rounded to ${r}`);
      v = r;
    }
    if (v < lo || v > hi) {
      const c = Math.min(Math.max(v, lo), hi);
      notes.push(`${name} ${v} is outside ${lo}..${hi}: clamped to ${c}`);
      v = c;
    }
    if (name === "alpha" && Math.abs(v) < ALPHA_MIN) {
      const c = v < 0 ? -ALPHA_MIN : ALPHA_MIN;
      notes.push(`alpha ${v} is below ${ALPHA_MIN} in size (no recurrence without the nonlinearity): set to ${c}`);
      v = c;
    }
    return v;
  }

  function setupPanel(div) {
    if (div.dataset.ready) return;
    div.dataset.ready = "1";
    const colours = JSON.parse(div.dataset.modeColours || '["#0072B2","#E69F00","#009E73","#CC79A7"]');
    const classColours = JSON.parse(div.dataset.classColours || "{}");
    const runner = new Runner();
    const trKnown = new Map();
    const controls = {};
    div.replaceChildren();
    const form = el("div", { class: "fpu-live-controls" });

    function numberControl(name, label, value, step) {
      const [lo, hi] = LIMITS[name];
      const range = el("input", { type: "range", min: lo, max: hi, step, value, name, "aria-label": label });
      const box = el("input", { type: "number", min: lo, max: hi, step: name === "percent" ? "any" : step, value, name: name + "-value", "aria-label": label + " (value)" });
      const wrap = el("label", { class: "fpu-live-control" }, el("span", { text: label }), range, box);
      controls[name] = { range, box, value: Number(value) };
      const set = (raw) => {
        const notes = [];
        const v = clampNumber(name, raw, notes);
        controls[name].value = v;
        range.value = v;
        box.value = v;
        note(notes);
        schedule();
      };
      range.addEventListener("input", () => set(range.value));
      box.addEventListener("change", () => set(box.value));
      form.append(wrap);
    }
    function selectControl(name, label, options, value) {
      const sel = el("select", { name, "aria-label": label });
      for (const [v, text] of options) sel.append(el("option", { value: v, text }));
      sel.value = value;
      controls[name] = { select: sel, get value() { return sel.value; } };
      sel.addEventListener("change", () => { note([]); schedule(); });
      form.append(el("label", { class: "fpu-live-control" }, el("span", { text: label }), sel));
    }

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
        const r = await runner.run(s);
        trKnown.set(key, r.tR);
        error.textContent = "";
        draw(r, s);
        div.fpuLast = { setting: s, result: r };
        div.dataset.runs = String(Number(div.dataset.runs) + 1);
        div.dataset.state = "done";
      } catch (err) {
        if (err.cancelled) return;
        const hint = location.protocol === "file:"
          ? " (this page was opened as a file: browsers refuse a Web Worker and its fetches under file://; serve the book's folder over http, e.g. python -m http.server in _build/html)"
          : "";
        error.textContent = `The live computation failed: ${err.message}${hint}`;
        readout.textContent = "";
        div.dataset.state = "error";
      }
    }

    function draw(r, s) {
      const ctx = canvas.getContext("2d");
      const W = canvas.width, H = canvas.height, L = 48, R = 12, T = 12, B = 34;
      const X = (x) => L + (x / SPAN) * (W - L - R), Y = (y) => T + (1.02 - y) / 1.04 * (H - T - B);
      ctx.clearRect(0, 0, W, H);
      ctx.fillStyle = "#f3f3f3";
      ctx.fillRect(X(1 - WINDOW), T, X(1 + WINDOW) - X(1 - WINDOW), H - T - B); // the window of R
      ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.fillStyle = "#333"; ctx.font = "12px sans-serif";
      ctx.strokeRect(L, T, W - L - R, H - T - B);
      ctx.textAlign = "center";
      for (let x = 0; x <= SPAN + 1e-9; x += 0.25) ctx.fillText(x.toFixed(2), X(x), H - B + 15);
      ctx.fillText("t / T_R", (L + W - R) / 2, H - 4);
      ctx.textAlign = "right";
      for (const y of [0, 0.5, 1]) ctx.fillText(String(y), L - 5, Y(y) + 4);
      ctx.save(); ctx.translate(12, (T + H - B) / 2); ctx.rotate(-Math.PI / 2); ctx.textAlign = "center";
      ctx.fillText("E_k / E(0)", 0, 0); ctx.restore();
      ctx.setLineDash([2, 3]); ctx.strokeStyle = "#666";
      ctx.beginPath(); ctx.moveTo(X(1), T); ctx.lineTo(X(1), H - B); ctx.stroke(); // T_R
      ctx.setLineDash([]);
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

  const STYLE = `.fpu-live{border:1px solid #ddd;border-radius:4px;padding:.6em;margin:1em 0}
.fpu-live-controls{display:flex;flex-wrap:wrap;gap:.4em 1.2em;font-size:.85em}
.fpu-live-control{display:flex;align-items:center;gap:.4em}
.fpu-live-control input[type=number]{width:5.5em}
.fpu-live-canvas{width:100%;max-width:720px;height:auto;display:block;margin:.5em 0}
.fpu-live-readout{font-size:.9em}.fpu-live-note{font-size:.85em;color:#8a5a00}
.fpu-live-error{color:#b00020;font-weight:bold}
@media print{.fpu-live{display:none}}`; // the PDF keeps the static slider, whose caption names the live panel

  function all() {
    if (document.querySelector(".fpu-live") && !document.getElementById("fpu-live-style")) {
      document.head.append(el("style", { id: "fpu-live-style", text: STYLE }));
    }
    document.querySelectorAll(".fpu-live").forEach((div) => {
      try { setupPanel(div); } catch (err) {
        div.append(el("div", { class: "fpu-live-error", role: "alert", text: `The live panel could not start: ${err.message}` }));
      }
    });
  }
  // For the browser tests: one setting through a fresh worker, every sample ({full: true}).
  window.FpuLivePanels = {
    base: BASE,
    compute: (s) => {
      const r = new Runner();
      const done = () => r.worker && r.worker.terminate();
      return r.run({ ...s, full: true }).finally(done);
    },
  };
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", all); else all();
})();
