"""The live panel in headless Chromium against the numba engine, on the same settings, side by side in one run.

    .venv/bin/python benchmarks/browser_benchmark.py             # N = 64 draw, a move at N = 32, ensembles, 3 rounds
    .venv/bin/python benchmarks/browser_benchmark.py --rounds 5
    .venv/bin/python benchmarks/browser_benchmark.py --report benchmarks/browser_results.md   # the report

Serves the panel's files (``make live-assets``: ``_build/live/fpulive/``; ``_static/fpulive_common.js`` and
``_static/fpulive_panel.js``) and a page holding one :func:`fpulib.viz.live_panel.live_panel` and one :func:`fpulib.viz.live_panel.ensemble_panel`
from a temporary folder on 127.0.0.1, opens it in
Debian's Chromium through Playwright, and times, in turns with the engine (``--rounds``, best of each):

* **one N = 64 draw** (Eq. 2, ±1 %, draw 0, 1.5 T_R) computed by ``FpuLivePanels.compute`` with T_R known (a
  fresh worker: fetch, wasm instantiation and the run), against :func:`fpulib.ensembles.ensemble.simulate_draw`
  (T_R from the results cache, the engine's whole call);
* the same with the **T_R search** (a fresh worker, nothing cached), against the engine's own search
  (:func:`engine_search`: the uncached search of :func:`fpulib.ensembles.recurrence.recurrence_time`, the ideal
  chain over windows doubled up to the first that holds the return, bounded by the search's limit);
* **a slider move at N = 32** in the panel: from the input event to the redrawn figure (the page's own
  scheduling included), against ``simulate_draw`` of the moved setting;
* **the 100-draw ensemble at N = 32** (chapter 09's panel: ±1 %, Eq. 2, draws 0..99) by
  ``FpuLivePanels.ensemble``, a fresh pool of ``navigator.hardwareConcurrency`` workers (capped), with T_R
  known and with its search, against :func:`fpulib.ensembles.ensemble.ensemble` with ``workers=2`` (T_R
  from the results cache); every draw's class is checked against the engine's.

Prints one markdown table with the times, the ratios, the CPU, ``uptime`` and the load average before and after.
Every wait on the page ends: a panel in state ``error`` raises with the page's message, and a wait longer than
:data:`PAGE_DEADLINE` seconds raises too.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from fpulib.engine.models import eq1_homogeneous, mode_initial_state
from fpulib.engine.modes import fundamental_period, mode_energies, mode_share
from fpulib.engine.simulate import simulate
from fpulib.ensembles.ensemble import Setting, ensemble, simulate_draw
from fpulib.ensembles.recurrence import recurrence_time, smoothed_fraction
from fpulib.studies.fidelity import machine
from fpulib.viz.live_panel import LIVE_R_BOUND, LIVE_RUN, ensemble_panel, live_panel

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from live import CHROMIUM, CHROMIUM_ARGS  # noqa: E402

ASSETS = ROOT / "_build" / "live" / "fpulive"
#: Seconds any wait on the page may last before the benchmark gives up with an error.
PAGE_DEADLINE = 120
#: The issue's targets for the page (seconds), by row: one N = 64 draw, a move at N = 32, the 100-draw ensemble.
TARGETS = {"draw64": 0.5, "move32": 0.3, "ens32": 10.0, "ens32tr": 10.0}
#: What the report says of its rows, below the table (``--report``).
REPORT_NOTES = """Each browser time starts a fresh worker (fetches, wasm instantiation, V8's baseline compiler first) except
the slider move, which runs in the panel's own worker and includes the page's 30 ms debounce and the
canvas drawing.  The ensembles (chapter 09's panel) start a fresh pool of workers, one per core that
`navigator.hardwareConcurrency` reports (at most 4), each taking the next draw when it answers; in the row
with the T_R search one worker finds T_R with draw 0 before the others start.  numba's `ensemble` runs on 2
threads with T_R from the results cache.  Every browser R and class was checked against the engine's in the
same run (for the ensembles, the class of each of the 100 draws).  The load average before and after is the
script's own record: on a loaded machine the times are upper bounds, and the ratios are the comparable numbers.
"""


#: The panel's page scripts, in the order the book loads them (the shared loader first, ``_config.yml``).
PAGE_SCRIPTS = ("fpulive_common.js", "fpulive_panel.js")


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def _site(tmp: Path, start: Setting) -> Path:
    if not (ASSETS / "fput_kernel.wasm").exists():
        raise SystemExit(f"{ASSETS} has no fput_kernel.wasm: run `make live-assets` first")
    shutil.copytree(ASSETS, tmp / "fpulive")
    (tmp / "_static").mkdir()
    for script in PAGE_SCRIPTS:
        shutil.copy2(ROOT / "_static" / script, tmp / "_static")
    (tmp / "book").mkdir()
    scripts = "".join(f'<script src="../_static/{script}"></script>' for script in PAGE_SCRIPTS)
    (tmp / "book" / "bench.html").write_text(
        f'<!doctype html><html><head><meta charset="utf-8">{scripts}'
        f"</head><body>{live_panel(start)}{ensemble_panel()}</body></html>"
    )
    return tmp


COMPUTE = """async (s) => { const t0 = performance.now(); const r = await FpuLivePanels.compute(s);
  return {seconds: (performance.now() - t0) / 1000, R: r.R, label: r.label, tR: r.tR}; }"""

#: [value, deadline in ms]: the draw slider moved, the seconds to the redrawn figure; a panel in state 'error'
#: rejects with its message, a wait past the deadline rejects too.
MOVE = """async ([v, deadline]) => {
  const d = document.querySelector('.fpu-live'), runs = Number(d.dataset.runs), box = d.querySelector('input[name=draw]');
  const t0 = performance.now();
  box.value = v; box.dispatchEvent(new Event('input', {bubbles: true}));
  while (!(Number(d.dataset.runs) > runs && d.dataset.state === 'done')) {
    if (d.dataset.state === 'error') {
      const e = d.querySelector('.fpu-live-error');
      throw new Error('the panel failed: ' + (e ? e.textContent : 'no message'));
    }
    if (performance.now() - t0 > deadline) throw new Error('no figure within ' + deadline / 1000 + ' s');
    await new Promise(r => setTimeout(r, 2));
  }
  return (performance.now() - t0) / 1000; }"""

#: A panel (selector) done or failed: {error: null} when it is done, {error: the page's message} when it failed.
FIRST_FIGURE = """(sel) => { const d = document.querySelector(sel);
  if (!d || (d.dataset.state !== 'done' && d.dataset.state !== 'error')) return false;
  const e = d.querySelector('.fpu-live-error');
  return {error: d.dataset.state === 'done' ? null : (e && e.textContent) || 'no message'}; }"""


ENSEMBLE = """async ([s, count]) => { const t0 = performance.now(); const out = await FpuLivePanels.ensemble(s, count);
  return {seconds: (performance.now() - t0) / 1000, workers: out.workers, labels: out.results.map((r) => r.label)}; }"""
ENSEMBLE_DRAWS = 100


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=10, check=False).stdout.strip()
    except OSError:
        return "uptime not available"


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer (1 or more), got {value}")
    return value


def first_return_peak(t: np.ndarray, f: np.ndarray) -> float | None:
    """The time of the max of f's first excursion back above half its depth, None while it is unfinished."""
    level = 0.5 * (1.0 + f.min())
    below = np.flatnonzero(f < level)
    if below.size == 0:
        return None
    up = below[0] + np.flatnonzero(f[below[0] :] >= level)
    if up.size == 0:
        return None
    down = up[0] + np.flatnonzero(f[up[0] :] < level)
    if down.size == 0:
        return None
    return float(t[up[0] + int(np.argmax(f[up[0] : down[0]]))])


def engine_search(n: int, alpha: float = 0.25) -> float:
    """The engine's work of the T_R search, uncached: the ideal chain (mode 1, A = 1) over the page's windows
    (:data:`fpulib.viz.live_panel.LIVE_RUN`: doubled from ``search_start_t1`` T_1), projected and smoothed as
    :func:`fpulib.ensembles.recurrence.recurrence_time` does, stopping at the first window that holds the first
    return peak and refused past ``search_limit_t1`` T_1.  Returns T_R (the run checks it is the engine's)."""
    t1 = fundamental_period(n)
    x0, v0 = mode_initial_state(n, 1, 1.0)
    chain = eq1_homogeneous(n, alpha, x0=x0, v0=v0)
    t_end = LIVE_RUN["search_start_t1"] * t1
    while t_end <= LIVE_RUN["search_limit_t1"] * t1:
        res = simulate(chain, t_end, t1 / LIVE_RUN["search_samples_per_t1"])
        if not res.success:
            raise RuntimeError(f"the ideal chain (n={n}, alpha={alpha}) diverged: {res.message}")
        peak = first_return_peak(res.t, smoothed_fraction(res.t, mode_share(mode_energies(res.x, res.v), 1), t1))
        if peak is not None:
            return peak
        t_end *= 2.0
    raise RuntimeError(f"no recurrence of mode 1 within {LIVE_RUN['search_limit_t1']:g} T_1 (n={n}, alpha={alpha})")


def wait_for_figure(page, selector: str, deadline: float = PAGE_DEADLINE) -> None:
    """Wait until the panel ``selector`` is done; a panel in state 'error' raises with the page's message."""
    message = page.wait_for_function(FIRST_FIGURE, arg=selector, timeout=deadline * 1000).json_value()["error"]
    if message:
        raise RuntimeError(f"{selector}: the panel failed: {message}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=_positive_int, default=3, help="rounds in turns, best of each (>= 1)")
    ap.add_argument("--report", type=Path, help="also write the whole report (e.g. benchmarks/browser_results.md)")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    load_start, uptime_start = os.getloadavg(), _uptime()
    big, small = Setting(n=64, percent=1.0), Setting(n=32, percent=1.0)
    t_r64 = recurrence_time(64)
    simulate_draw(big, 0)  # numba: compiled or loaded from its cache before any timing
    ensemble(small, draws=4, workers=2, progress=False)  # the ensemble's kernel and T_R(32), before any timing
    keys = ("draw64", "tr64", "move32", "ens32", "ens32tr")
    times = {f"{k}_{w}": [] for k in keys for w in ("web", "numba")}
    workers = None
    with tempfile.TemporaryDirectory(prefix="fpulive_bench_") as tmp:
        site = _site(Path(tmp), small)
        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(_Quiet, directory=str(site)))
        threading.Thread(target=server.serve_forever, daemon=True).start()
        url = f"http://127.0.0.1:{server.server_address[1]}/book/bench.html"
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page()
            page.goto(url)
            wait_for_figure(page, ".fpu-live")
            version = browser.version
            s64 = {"n": 64, "alpha": 0.25, "percent": 1.0, "terms": "both", "coupling": "symmetric", "draw": 0}
            for i in range(args.rounds):  # in turns, so that a change of load hits both alike
                r = page.evaluate(COMPUTE, {**s64, "tR": t_r64})
                times["draw64_web"].append(r["seconds"])
                start = time.perf_counter()
                _, m = simulate_draw(big, 0)
                times["draw64_numba"].append(time.perf_counter() - start)
                assert r["label"] == m.label and abs(r["R"] - m.R) <= LIVE_R_BOUND, (r, m)
                r = page.evaluate(COMPUTE, s64)
                times["tr64_web"].append(r["seconds"])
                start = time.perf_counter()
                searched = engine_search(64)
                times["tr64_numba"].append(time.perf_counter() - start)
                assert searched == t_r64, (searched, t_r64)
                assert r["tR"] == t_r64
                d = 1 + i % 50
                times["move32_web"].append(page.evaluate(MOVE, [str(d), PAGE_DEADLINE * 1000]))
                start = time.perf_counter()
                simulate_draw(small, d)
                times["move32_numba"].append(time.perf_counter() - start)
                s32 = {"n": 32, "alpha": 0.25, "percent": 1.0, "terms": "both", "coupling": "symmetric"}
                start = time.perf_counter()
                want = ensemble(small, draws=ENSEMBLE_DRAWS, workers=2, progress=False)
                times["ens32_numba"].append(time.perf_counter() - start)
                times["ens32tr_numba"].append(times["ens32_numba"][-1])
                for key, s in (("ens32", {**s32, "tR": recurrence_time(32)}), ("ens32tr", s32)):
                    r = page.evaluate(ENSEMBLE, [s, ENSEMBLE_DRAWS])
                    times[f"{key}_web"].append(r["seconds"])
                    workers = r["workers"]
                    assert r["labels"] == want.labels.tolist(), (key, r["labels"])
            browser.close()
        server.shutdown()
    load_end, uptime_end = os.getloadavg(), _uptime()
    best = {k: min(v) for k, v in times.items()}
    lines = [
        f"Chromium {version} (headless, Playwright) vs numba, best of {args.rounds} rounds in turns | {machine()} | "
        f"load {load_start[0]:.2f} → {load_end[0]:.2f}",
        "",
        f"`uptime` before: `{uptime_start}`; after: `{uptime_end}`",
        "",
        *report_table(best, workers),
    ]
    print("\n".join(lines))
    if args.report is not None:
        command = " ".join(["benchmarks/browser_benchmark.py", *(argv if argv is not None else sys.argv[1:])])
        args.report.write_text(
            "# The live panels in Chromium against the numba engine\n\n"
            f"Command: `.venv/bin/python {command}` (after `make live-assets`), one run, the browser and the engine "
            "in turns on the same settings.\n\n" + "\n".join(lines) + "\n\n" + REPORT_NOTES
        )
    return 0


def report_table(best: dict, workers) -> list[str]:
    """The table of best times (``best``: ``{row_web, row_numba}`` seconds), their ratio and the target."""
    out = [
        "| run | browser (wasm in a Web Worker) | numba engine | browser ÷ numba | target (browser) |",
        "|---|---|---|---|---|",
    ]
    for key, what in (
        ("draw64", "one N = 64 draw, ±1 %, 1.5 T_R (T_R known; a fresh worker)"),
        ("tr64", "T_R search at N = 64 (a fresh worker, nothing cached)"),
        ("move32", "a draw-slider move at N = 32, input to redrawn figure"),
        ("ens32", f"{ENSEMBLE_DRAWS}-draw ensemble, N = 32, ±1 %, T_R known ({workers} workers; numba: workers=2)"),
        ("ens32tr", "the same with the T_R search in the page (numba: T_R cached)"),
    ):
        web, nb = best[f"{key}_web"], best[f"{key}_numba"]
        target = TARGETS.get(key)
        met = "—" if target is None else f"≤ {target:g} s: {'yes' if web <= target else '**no**'}"
        out.append(f"| {what} | {web:.3f} s | {nb:.3f} s | {web / nb:.2f}× | {met} |")
    return out


if __name__ == "__main__":
    sys.exit(main())
