// fpulive_parts.js -- chapter 10's parts tool: every <div class="fpu-parts"> (fpulib.viz.live_parts.live_parts)
// becomes two boxes for measured values (paste or upload), the model and terms, alpha, and a comparison of the
// placements "as given", "sorted" and "pairing": R at 1 and 2 T_R, the class, the best, and E_1/E against t/T_R.
// The values are read and checked by ../fpulive/fpulive_parts.js (fpulib.studies.parts' rules and messages); the
// runs go to a Web Worker (fpulive_core.js + fpulive_parts_worker.js) with the wasm kernel.  No library, no
// network: every file comes from ../fpulive/ beside this script's _static/ folder, by _static/fpulive_common.js
// (loaded before this script).
(function () {
  "use strict";
  const C = window.FpuLiveCommon; // _static/fpulive_common.js: el, timeAxes and the loader of ../fpulive/
  if (!C) throw new Error("fpulive_parts.js: _static/fpulive_common.js must be loaded before it");
  const { el, json, kernelModule } = C;
  const MODELS = { symmetric: "Eq. 2 (symmetric)", asymmetric: "Eq. 5 (asymmetric)" };
  const TERMS = ["both", "linear", "nonlinear"];

  const workerURL = () => C.workerURL("fpulive_parts_worker.js");
  // The reader (fpulib's rules and messages), as a script tag: it works under file:// too.
  let reader = null;
  function loadReader() {
    if (!reader) {
      reader = new Promise((resolve, reject) => {
        if (window.FpuParts) return resolve(window.FpuParts);
        const s = el("script", { src: C.base + "fpulive_parts.js" });
        s.onload = () => resolve(window.FpuParts);
        s.onerror = () => { reader = null; reject(new Error("fpulive_parts.js could not be loaded")); };
        document.head.append(s);
      });
    }
    return reader;
  }

  // One run at a time; a new one terminates the worker of a stale one (the kernel call is synchronous).
  class Runner {
    constructor(onProgress) { this.worker = null; this.pending = null; this.seq = 0; this.onProgress = onProgress; }
    start(url) {
      this.worker = new Worker(url);
      this.worker.onmessage = (ev) => {
        const p = this.pending;
        if (!p || ev.data.id !== p.id) return;
        if ("progress" in ev.data) { this.onProgress(ev.data.progress); return; }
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
      if (this.worker && this.pending.posted) { this.worker.terminate(); this.worker = null; }
      this.pending.reject(Object.assign(new Error("cancelled"), { cancelled: true }));
      this.pending = null;
    }
    async run(message) {
      this.cancel();
      const id = ++this.seq;
      this.pending = { id };
      const answer = new Promise((resolve, reject) => Object.assign(this.pending, { resolve, reject }));
      try {
        const [url, module, scheme, geom] = await Promise.all([
          workerURL(), kernelModule(), json("scheme.json"), json(`geometry/${message.setting.n}.json`),
        ]);
        if (!this.pending || this.pending.id !== id) return answer;
        if (!this.worker) this.start(url);
        this.worker.postMessage({ id, module, scheme, geom, ...message });
        this.pending.posted = true;
      } catch (err) {
        if (this.pending && this.pending.id === id) { const p = this.pending; this.pending = null; p.reject(err); }
      }
      return answer;
    }
  }

  function setupPanel(div) {
    if (div.dataset.ready) return;
    div.dataset.ready = "1";
    const d = div.dataset;
    const limits = { maxParts: Number(d.maxParts), maxFileBytes: Number(d.maxFileBytes), maxPercent: Number(d.maxPercent) };
    const nMin = Number(d.nMin), nMax = Number(d.nMax), alphaMin = Number(d.alphaMin);
    const alphaRange = JSON.parse(d.alphaRange), spans = JSON.parse(d.spans), names = JSON.parse(d.placements);
    const colours = JSON.parse(d.colours), classColours = JSON.parse(d.classColours);
    const runner = new Runner((k) => { progress.value = k; });
    const uploaded = { values: null, bonds: null };
    div.replaceChildren();

    function bagBox(bag, label) {
      const area = el("textarea", { name: bag, rows: "6", cols: "28", spellcheck: "false", "aria-label": label });
      const upload = el("input", { type: "file", name: `${bag}-file`, accept: ".csv,.tsv,.txt,text/csv,text/plain", "aria-label": `${label}: upload a file` });
      const using = el("div", { class: "fpu-parts-using" });
      area.addEventListener("input", () => { uploaded[bag] = null; using.textContent = ""; });
      upload.addEventListener("change", async () => {
        const f = upload.files && upload.files[0];
        if (!f) return;
        if (f.size > limits.maxFileBytes) { // read_parts' check, before reading it
          uploaded[bag] = { bytes: null, size: f.size, path: f.name };
        } else uploaded[bag] = { bytes: new Uint8Array(await f.arrayBuffer()), path: f.name };
        using.textContent = `using the file ${f.name} (${f.size} bytes); type in the box to use pasted values instead`;
        upload.value = "";
        plan();
      });
      const wrap = el("label", { class: "fpu-parts-bag" }, el("span", { text: label }), area, upload, using);
      return { area, wrap };
    }
    const values = bagBox("values", "values (N sites)");
    const bonds = bagBox("bonds", "bonds (N+1, Eq. 5)");
    values.area.value = d.example || "";
    const model = el("select", { name: "coupling", "aria-label": "model" });
    for (const [k, text] of Object.entries(MODELS)) model.append(el("option", { value: k, text }));
    const terms = el("select", { name: "terms", "aria-label": "terms" });
    for (const t of TERMS) terms.append(el("option", { value: t, text: t }));
    const alpha = el("input", { type: "number", name: "alpha", step: "0.01", min: alphaRange[0], max: alphaRange[1], value: d.alpha, "aria-label": "α" });
    const button = el("button", { type: "button", name: "plan", text: "Plan" });
    const progress = el("progress", { max: String(names.length), value: "0" });
    const controls = el("div", { class: "fpu-parts-controls" },
      el("label", {}, el("span", { text: "model " }), model), el("label", {}, el("span", { text: "terms " }), terms),
      el("label", {}, el("span", { text: "α " }), alpha), button, progress);
    const boxes = el("div", { class: "fpu-parts-boxes" }, values.wrap, bonds.wrap);
    const error = el("div", { class: "fpu-parts-error", role: "alert" });
    const note = el("div", { class: "fpu-parts-note" });
    const table = el("table", { class: "fpu-parts-table" });
    const canvas = el("canvas", { class: "fpu-parts-canvas", width: "720", height: "260", role: "img", "aria-label": "E_1 / E against t / T_R for each placement" });
    const python = el("p", { class: "fpu-parts-python" });
    python.innerHTML = "The page compares the three placements above. The <em>search</em> candidate (a hill climb on R) and " +
      "P(recurrence) of a random build of these parts need the Python tool: a JavaScript generator would not draw the " +
      "engine's random placements. Save the values as <code>parts.csv</code> and run " +
      "<code>python -c \"from fpulib.studies.parts import plan_parts; p = plan_parts('parts.csv', draws=100, seed=0); " +
      "print(p.best, p.R, p.p_recurrence)\"</code> (add <code>bonds='bonds.csv', coupling='asymmetric'</code> for Eq. 5), " +
      "or use the notebook's widget with a kernel.";
    div.append(boxes, controls, note, error, table, canvas, python);
    d.state = "idle";
    d.runs = "0";

    function bytesOf(bag, box) {
      if (uploaded[bag]) return uploaded[bag];
      if (!box.area.value.trim()) return null; // an empty box: not given
      return { bytes: new TextEncoder().encode(box.area.value), path: "pasted text" };
    }

    function alphaValue(notes) {
      let v = Number(alpha.value);
      if (!Number.isFinite(v)) { notes.push(`α "${alpha.value}" is not a number, set to ${d.alpha}`); v = Number(d.alpha); }
      if (v < alphaRange[0] || v > alphaRange[1]) {
        const c = Math.min(Math.max(v, alphaRange[0]), alphaRange[1]);
        notes.push(`α ${v} is outside ${alphaRange[0]}..${alphaRange[1]}: clamped to ${c}`);
        v = c;
      }
      if (Math.abs(v) < alphaMin) {
        const c = v < 0 ? -alphaMin : alphaMin;
        notes.push(`α ${v} is below ${alphaMin} in size (no recurrence without the nonlinearity): set to ${c}`);
        v = c;
      }
      alpha.value = String(v);
      return v;
    }

    function fail(message) {
      error.textContent = message;
      table.replaceChildren();
      canvas.getContext("2d").clearRect(0, 0, canvas.width, canvas.height);
      d.state = "error";
    }

    async function plan() {
      const notes = [];
      const a = alphaValue(notes);
      note.textContent = notes.join("; ");
      error.textContent = "";
      d.state = "running";
      let P;
      try { P = await loadReader(); } catch (err) { fail(err.message); return; }
      const s = bytesOf("values", values), b = bytesOf("bonds", bonds);
      let inp;
      try {
        for (const [name, x] of [["values", s], ["bonds", b]]) {
          if (x && x.bytes === null) throw new P.PartsError(`${name}: file ${P.repr(x.path)} has ${x.size} bytes, more than MAX_FILE_BYTES = ${limits.maxFileBytes}`);
        }
        inp = P.planInputs({ values: s && s.bytes, valuesPath: s && s.path, bonds: b && b.bytes, bondsPath: b && b.path,
          coupling: model.value, terms: terms.value, n: null, normalize: true }, limits);
      } catch (err) {
        fail(err instanceof P.PartsError ? err.message : `The parts tool failed: ${err.message}`);
        return;
      }
      if (inp.n < nMin || inp.n > nMax) {
        fail(`N = ${inp.n}: the page simulates N = ${nMin}..${nMax} (the sizes whose mode shapes it ships); ` +
          "plan this array with the Python tool (below)");
        return;
      }
      const placements = names.map((name) => {
        const f = { "as given": (v) => v, sorted: P.sortedPlacement, pairing: P.centrosymmetricPairing }[name];
        return { name, sites: inp.sites && Array.from(f(inp.sites)), bonds: inp.bonds && Array.from(f(inp.bonds)) };
      });
      const setting = { n: inp.n, alpha: a, coupling: model.value, terms: terms.value };
      progress.value = 0;
      table.replaceChildren(el("caption", { text: `simulating ${names.length} placements of N = ${inp.n} in your browser…` }));
      try {
        const result = await runner.run({ setting, spans, spanMargin: Number(d.spanMargin), placements, crash: d.crash });
        const scores = {};
        for (const r of result.placements) {
          scores[r.name] = P.placementScore({ R: r.R[0], depth: r.depth[0], diverged: r.diverged[0] }, Number(d.exchange));
        }
        const bestName = P.best(names, scores);
        show(result, inp, setting, bestName);
        div.fpuLast = { inputs: inp, setting, placements, result, best: bestName };
        d.runs = String(Number(d.runs) + 1);
        d.state = "done";
      } catch (err) {
        if (err.cancelled) return;
        const hint = location.protocol === "file:"
          ? " (this page was opened as a file: browsers refuse a Web Worker and its fetches under file://; serve the book's folder over http, e.g. python -m http.server in _build/html)"
          : "";
        fail(`The computation failed: ${err.message}${hint}`);
      }
    }

    const fmt = (x) => (Number.isNaN(x) ? "—" : x.toFixed(3));

    function show(result, inp, setting, bestName) {
      const head = el("tr", {}, el("th", { text: "placement" }), ...spans.map((k) => el("th", { text: `R at ${k} T_R` })),
        el("th", { text: "class (1 T_R)" }), el("th", { text: "" }));
      const rows = result.placements.map((r, i) => {
        const cls = el("td", { class: "fpu-parts-class", text: r.labels[0] });
        cls.style.color = classColours[r.labels[0]] || "inherit";
        const name = el("td", { text: r.name });
        name.style.color = colours[i % colours.length];
        return el("tr", { "data-placement": r.name }, name, ...r.R.map((x) => el("td", { class: "fpu-parts-R", text: fmt(x) })),
          cls, el("td", { text: r.name === bestName ? "best" : "" }));
      });
      const cap = `${MODELS[setting.coupling]}, ${setting.terms} terms, N = ${inp.n}, α = ${setting.alpha}: ` +
        `implied tolerance ±${inp.percent.toFixed(2)} %, T_R = ${(result.tR / result.t1).toFixed(1)} T_1; ` +
        `${result.seconds.toFixed(2)} s in your browser`;
      table.replaceChildren(el("caption", { text: cap }), head, ...rows);
      draw(result);
    }

    function draw(result) {
      const span = Math.max(...spans) + Number(d.window) + Number(d.spanMargin);
      const { ctx, W, R, T, X, Y } = C.timeAxes(canvas, { span, step: 0.5, digits: 1, ylabel: "E_1 / E", marks: spans });
      result.placements.forEach((r, i) => {
        ctx.strokeStyle = colours[i % colours.length]; ctx.lineWidth = 1.2; ctx.beginPath();
        r.t.forEach((t, j) => {
          const px = X(t / result.tR), py = Y(Math.min(Math.max(r.f[j], -0.02), 1.02));
          j ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
        });
        ctx.stroke();
        ctx.fillStyle = colours[i % colours.length]; ctx.textAlign = "left";
        ctx.fillText(r.name + (r.labels[0] === "diverged" ? " (diverged)" : ""), W - R - 260 + 88 * i, T + 14);
      });
    }

    button.addEventListener("click", plan);
    model.addEventListener("change", plan);
    terms.addEventListener("change", plan);
    alpha.addEventListener("change", plan);
    plan();
  }

  const STYLE = `.fpu-parts{border:1px solid #ddd;border-radius:4px;padding:.6em;margin:1em 0;font-size:.9em}
.fpu-parts-boxes{display:flex;flex-wrap:wrap;gap:1em}.fpu-parts-bag{display:flex;flex-direction:column;gap:.2em}
.fpu-parts-bag textarea{font-family:monospace;font-size:.9em}.fpu-parts-using{font-size:.85em;color:#555}
.fpu-parts-controls{display:flex;flex-wrap:wrap;align-items:center;gap:.4em 1.2em;margin:.5em 0}
.fpu-parts-controls input[type=number]{width:5em}.fpu-parts-note{color:#8a5a00}
.fpu-parts-error{color:#b00020;font-weight:bold;white-space:pre-wrap}
.fpu-parts-table td,.fpu-parts-table th{padding:.1em .6em}.fpu-parts-table caption{caption-side:top;text-align:left}
.fpu-parts-canvas{width:100%;max-width:720px;height:auto;display:block;margin:.5em 0}
.fpu-parts-print{display:none}
@media print{.fpu-parts{display:none}.fpu-parts-print{display:block}}`; // the PDF says the HTML has the tool

  function all() {
    if (document.querySelector(".fpu-parts") && !document.getElementById("fpu-parts-style")) {
      document.head.append(el("style", { id: "fpu-parts-style", text: STYLE }));
    }
    document.querySelectorAll(".fpu-parts").forEach((div) => {
      try { setupPanel(div); } catch (err) {
        div.append(el("div", { class: "fpu-parts-error", role: "alert", text: `The parts tool could not start: ${err.message}` }));
      }
    });
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", all); else all();
})();
