// fpulive_common.js -- what the book's live scripts share (_static/fpulive_panel.js, _static/fpulive_parts.js):
// the element builder, the axes of their figures against t / T_R, and the loader of their files from ../fpulive/ beside this script's _static/ folder,
// each file fetched once per page.  Every page loads it before them (_config.yml: html_js_files, by priority).
// No library, no network: relative URLs only (kernel/web/ and tools/live_assets.py write the files).
(function () {
  "use strict";
  const script = document.currentScript;
  const BASE = new URL("../fpulive/", script && script.src ? script.src : location.href).href;

  // An element: attrs "class" and "text" set its class name and text, every other one an attribute.
  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
    }
    for (const c of children) e.append(c);
    return e;
  }

  // Each file fetched once per page (a failed fetch is tried again on the next call).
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
  // A worker's code as a Blob (fpulive_core.js + the worker script `name`): a restarted worker needs no network.
  const workerURL = (name) => fetched(name, async (r) => {
    const core = await fetch(BASE + "fpulive_core.js").then((c) => {
      if (!c.ok) throw new Error(`fpulive_core.js: HTTP ${c.status}`);
      return c.text();
    });
    return URL.createObjectURL(new Blob([core, "\n", await r.text()], { type: "text/javascript" }));
  });
  // A worker that failed (its script did not load or threw) may come from a bad fetch: the next call of
  // workerURL(name) fetches its code again instead of starting a new worker from the same Blob.
  function forgetWorkerURL(name) {
    const p = files.get(name);
    files.delete(name);
    if (p) p.then((u) => URL.revokeObjectURL(u), () => {});
  }

  // The axes of a figure against t / T_R on `canvas`, cleared: x from 0 to `span` (a label every `step`, with
  // `digits` decimals), y from about 0 to 1 named `ylabel`, a grey band over t / T_R in `band` = [x0, x1] if
  // given, and a dashed line at each of `marks`.  Returns the context, the frame and its maps X and Y.
  function timeAxes(canvas, { span, step, digits, ylabel, marks, band }) {
    const ctx = canvas.getContext("2d");
    const W = canvas.width, H = canvas.height, L = 48, R = 12, T = 12, B = 34;
    const X = (x) => L + (x / span) * (W - L - R), Y = (y) => T + (1.02 - y) / 1.04 * (H - T - B);
    ctx.clearRect(0, 0, W, H);
    if (band) {
      ctx.fillStyle = "#f3f3f3";
      ctx.fillRect(X(band[0]), T, X(band[1]) - X(band[0]), H - T - B);
    }
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1; ctx.fillStyle = "#333"; ctx.font = "12px sans-serif";
    ctx.strokeRect(L, T, W - L - R, H - T - B);
    ctx.textAlign = "center";
    for (let x = 0; x <= span + 1e-9; x += step) ctx.fillText(x.toFixed(digits), X(x), H - B + 15);
    ctx.fillText("t / T_R", (L + W - R) / 2, H - 4);
    ctx.textAlign = "right";
    for (const y of [0, 0.5, 1]) ctx.fillText(String(y), L - 5, Y(y) + 4);
    ctx.save(); ctx.translate(12, (T + H - B) / 2); ctx.rotate(-Math.PI / 2); ctx.textAlign = "center";
    ctx.fillText(ylabel, 0, 0); ctx.restore();
    ctx.setLineDash([2, 3]); ctx.strokeStyle = "#666";
    for (const k of marks) { ctx.beginPath(); ctx.moveTo(X(k), T); ctx.lineTo(X(k), H - B); ctx.stroke(); }
    ctx.setLineDash([]);
    return { ctx, W, H, L, R, T, B, X, Y };
  }

  window.FpuLiveCommon = { base: BASE, el, fetched, json, kernelModule, workerURL, forgetWorkerURL, timeAxes };
})();
