// fpulive_common.js -- what the book's live scripts share (_static/fpulive_panel.js, _static/fpulive_parts.js):
// the element builder, and the loader of their files from ../fpulive/ beside this script's _static/ folder,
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

  window.FpuLiveCommon = { base: BASE, el, fetched, json, kernelModule, workerURL, forgetWorkerURL };
})();
