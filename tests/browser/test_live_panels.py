"""The live panels of the built book (chapters 01-05) in Chromium: the engine's numbers, every control, offline, light.

* The table of (setting, draw) pairs of ``tests/test_live_core.py`` computed in the page's Web Worker
  (``FpuLivePanels.compute``, the panel's own worker and kernel) equals the engine: T_R, E_k(t) at every
  sample s >= 1, the harmonic total, status, samples, force evaluations and ``t_stop`` bit for bit, sample 0
  within 8 N eps, R and the depth within ``LIVE_R_BOUND`` (fpulib.viz.live_panel), the class the same.
* Every control moved changes the figure (the canvas's pixels) and the numbers (the readout).
* Out-of-range input is clamped with a note; a failing worker shows its message; a diverged run is
  labelled and drawn up to its stop.
* With every request that is not to the local server aborted the page still computes, and none is tried.
* Each chapter page with a panel weighs at most 1.9 MB: its HTML (the static slider's frames inside) and the
  panel's worker, kernel and data (the theme, MathJax, the search index and the figure files are not counted).
* A soak of 200 random moves over every control: every figure finishes, no stuck worker, bounded memory.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest
from browser_support import (
    HTML,
    PANEL_SCRIPTS,
    check_every_control,
    file_url_error,
    finished_runs,
    load_offline,
    open_live,
    page_weight,
    require_built,
    serve_worker,
    unroute_worker,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_live_core import LIVE_PAIRS, case, compare_table

pytestmark = pytest.mark.browser

CHAPTER = "book/01_ideal_chain"
#: The chapters with a live panel (beside their static slider).
PANEL_CHAPTERS = [
    CHAPTER,
    "book/02_tolerance_levels",
    "book/03_linear_vs_nonlinear",
    "book/04_array_size",
    "book/05_asymmetric_coupling",
]
PANEL = ".fpu-live"
DONE = f"{PANEL}[data-state=done]"


def _open(page, book_url, chapter=CHAPTER):
    open_live(page, f"{book_url}/{chapter}.html", DONE, HTML / "fpulive" / "fput_kernel.wasm", "the live panels' files")


def _runs(page) -> int:
    return finished_runs(page, PANEL)


COMPUTE = """async (cases) => {
  const out = [];
  for (const c of cases) {
    const r = await FpuLivePanels.compute(c);
    out.push({tR: r.tR, status: r.status, nfev: r.nfev, written: r.samples, tStop: r.tStop,
              e: Array.from(r.e), total: Array.from(r.total), R: Number.isNaN(r.R) ? null : r.R,
              tPeak: Number.isNaN(r.tPeak) ? null : r.tPeak, depth: r.depth, label: r.label});
  }
  return out;
}"""


def test_the_table_of_pairs_in_chromium_equals_the_engine(page, book_url):
    _open(page, book_url)
    got = page.evaluate(COMPUTE, [case(s, d) for _, s, d in LIVE_PAIRS])
    bad = compare_table(got)
    assert not bad, "\n".join(bad)
    assert len(got) >= 20 and "diverged" in {g["label"] for g in got}


CONTROLS = [  # (control, how to move it)
    ("percent", ("fill", "input[name=percent-value]", "7.3")),
    ("percent slider", ("range", "input[name=percent]", "12.5")),
    ("draw", ("fill", "input[name=draw-value]", "57")),
    ("model", ("select", "select[name=model]", "eq5")),
    ("terms", ("select", "select[name=terms]", "nonlinear")),
    ("n", ("fill", "input[name=n-value]", "24")),
    ("alpha", ("fill", "input[name=alpha-value]", "0.4")),
]


def test_every_control_changes_the_figure_and_the_numbers(page, book_url):
    _open(page, book_url)
    check_every_control(page, PANEL, CONTROLS)


def test_out_of_range_values_are_clamped_with_a_note(page, book_url):
    _open(page, book_url)
    for selector, value, shown, note in (
        ("input[name=percent-value]", "35", "20", "clamped to 20"),
        ("input[name=n-value]", "500", "128", "clamped to 128"),
        ("input[name=alpha-value]", "0", "0.05", "below 0.05"),
        ("input[name=draw-value]", "-3", "0", "clamped to 0"),
        ("input[name=n-value]", "3", "8", "clamped to 8"),
    ):
        page.fill(selector, value)
        page.press(selector, "Enter")
        assert page.input_value(selector) == shown
        assert note in page.inner_text(".fpu-live-note")
    page.wait_for_selector(DONE, timeout=120_000)


def test_a_diverged_run_is_labelled_and_a_failing_worker_shows_its_message(page, book_url):
    _open(page, book_url)
    runs_before = _runs(page)
    page.select_option("select[name=model]", "eq5")
    page.select_option("select[name=terms]", "linear")
    for selector, value in (
        ("input[name=percent-value]", "20"),
        ("input[name=draw-value]", "2"),
        ("input[name=n-value]", "64"),
    ):
        page.fill(selector, value)
        page.press(selector, "Enter")
    page.wait_for_function(
        "() => { const d = document.querySelector('.fpu-live');"
        " return d.dataset.state === 'done' && d.fpuLast.setting.draw === 2 && d.fpuLast.setting.percent === 20"
        " && d.fpuLast.setting.terms === 'linear' && d.fpuLast.setting.n === 64; }",
        timeout=120_000,
    )
    assert _runs(page) > runs_before
    last = page.evaluate(
        "() => { const r = document.querySelector('.fpu-live').fpuLast.result;"
        " return {label: r.label, tStop: r.tStop, tR: r.tR, finite: Array.from(r.e).every(Number.isFinite)}; }"
    )
    assert last["label"] == "diverged" and last["tStop"] < 1.25 * last["tR"] and last["finite"]
    assert "diverged" in page.inner_text(".fpu-live-readout")
    page.eval_on_selector(".fpu-live", "d => { d.dataset.crash = 'injected fault'; }")
    page.fill("input[name=draw-value]", "3")
    page.press("input[name=draw-value]", "Enter")
    page.wait_for_selector(".fpu-live[data-state=error]", timeout=60_000)
    assert "injected fault" in page.inner_text(".fpu-live-error")


@pytest.mark.parametrize("chapter", PANEL_CHAPTERS)
def test_the_page_computes_with_every_other_host_blocked_and_weighs_at_most_the_limit(page, book_url, chapter):
    blocked, sizes = load_offline(page, lambda: _open(page, book_url, chapter))
    assert not blocked, blocked
    assert any(u.endswith("fput_kernel.wasm") for u in sizes), sorted(sizes)  # the panel's fetches are counted
    # the page's weight as the issue counts it (1.6-1.9 MB before the panels): its HTML, with the static slider's
    # frames inside, and what the live panel loads (browser_support.PAGE_LIMIT)
    own = page_weight(sizes, chapter, PANEL_SCRIPTS)
    assert sum(n for u, n in own.items() if "/fpulive" in u) < 100e3  # the panel's files: worker, kernel, data


SOAK = """async ({moves, seed}) => {
  let x = seed;
  const rnd = () => ((x = (x * 1103515245 + 12345) % 2147483648) / 2147483648);
  const d = document.querySelector('.fpu-live');
  const q = (s) => d.querySelector(s);
  const set = (el, v, ev) => { el.value = v; el.dispatchEvent(new Event(ev, {bubbles: true})); };
  const alphas = ['0.1', '0.25', '0.4', '-0.25'], models = ['eq1', 'eq2', 'eq5', 'bond'];
  const terms = ['both', 'linear', 'nonlinear'];
  const idle = () => new Promise((res, rej) => {
    const t0 = performance.now();
    const tick = () => d.dataset.state === 'running' || d.dataset.state === 'idle'
      ? (performance.now() - t0 > 120000 ? rej(new Error('stuck: no figure within 120 s')) : setTimeout(tick, 20))
      : res(d.dataset.state);
    tick();
  });
  const heap = () => (performance.memory ? performance.memory.usedJSHeapSize : 0);
  const heap0 = heap(), states = [];
  for (let i = 0; i < moves; i++) {
    const c = Math.floor(rnd() * 6);
    if (c === 0) set(q('input[name=percent]'), (rnd() * 20).toFixed(2), 'input');
    else if (c === 1) set(q('input[name=draw]'), String(Math.floor(rnd() * 100)), 'input');
    else if (c === 2) set(q('select[name=model]'), models[Math.floor(rnd() * 4)], 'change');
    else if (c === 3) set(q('select[name=terms]'), terms[Math.floor(rnd() * 3)], 'change');
    else if (c === 4) set(q('input[name=n]'), String(8 + Math.floor(rnd() * 41)), 'input');
    else set(q('input[name=alpha-value]'), alphas[Math.floor(rnd() * 4)], 'change');
    await new Promise((r) => setTimeout(r, rnd() * 120));
    if (i % 20 === 19) states.push(await idle());
  }
  states.push(await idle());
  return {states, runs: Number(d.dataset.runs), heap0, heap1: heap(), error: q('.fpu-live-error').textContent};
}"""


def test_soak_200_random_moves_leave_no_stuck_worker(page, book_url):
    """200 random moves over every control, some inside a run (which they cancel): every figure finishes."""
    _open(page, book_url)
    out = page.evaluate(SOAK, {"moves": 200, "seed": 12345})
    assert out["states"] == ["done"] * len(out["states"]), out
    assert not out["error"], out["error"]
    assert out["runs"] >= 11
    assert out["heap1"] <= 2 * out["heap0"] + 32e6, out  # the page's memory stays bounded


#: The live scripts of _static/, each on every page, the shared loader first.
LIVE_SCRIPTS = ("fpulive_common.js", "fpulive_panel.js", "fpulive_parts.js")
LIVE_SCRIPT = re.compile(r'<script src="[./]*_static/(fpulive_\w+\.js)\?v=\w+"></script>')


def test_every_page_loads_the_shared_loader_once_before_the_live_scripts():
    """jupyter-book adds _static/*.js in the folder's order: _config.yml's priority puts fpulive_common.js first."""
    pages = sorted(p for p in HTML.rglob("*.html") if "_static" not in p.parts and "_sources" not in p.parts)
    require_built(HTML / f"{CHAPTER}.html", "the built book")
    bad = []
    for path in pages:
        text = path.read_text(encoding="utf-8")
        if text.startswith('<meta http-equiv="Refresh"'):  # index.html: a redirect to the first page
            continue
        scripts = LIVE_SCRIPT.findall(text)
        if scripts[:1] != ["fpulive_common.js"] or sorted(scripts) != sorted(LIVE_SCRIPTS):
            bad.append(f"{path.relative_to(HTML)}: {scripts}")
    assert len(pages) >= 10 and not bad, "\n".join(bad)


def test_under_file_urls_the_panel_says_why_it_cannot_run(page):
    """Opened as a file, browsers refuse the panel's fetches and worker: the panel says so (and names a server)."""
    text = file_url_error(page, CHAPTER, PANEL, ".fpu-live-error")
    assert "file://" in text and "http.server" in text, text


BROKEN_WORKER = "this is not JavaScript ("  # the worker's script fails to load
SILENT_WORKER = "self.onmessage = () => {};"  # a worker that never answers


def test_a_worker_whose_script_fails_is_dropped_and_the_next_run_gets_a_new_one(page, book_url):
    """The failed worker is not kept: a later move does not sit in 'running' with it, and computes again."""
    require_built(HTML / "fpulive" / "fput_kernel.wasm", "the live panels' files (make live-assets)")
    serve_worker(page, BROKEN_WORKER)
    page.goto(f"{book_url}/{CHAPTER}.html")
    page.wait_for_selector(".fpu-live[data-state=error]", timeout=60_000)
    assert "SyntaxError" in page.inner_text(".fpu-live-error")  # the worker's own message
    unroute_worker(page)
    runs_before = _runs(page)
    page.fill("input[name=draw-value]", "5")
    page.press("input[name=draw-value]", "Enter")
    page.wait_for_function(
        "() => { const d = document.querySelector('.fpu-live'); return d.dataset.state === 'done'; }", timeout=60_000
    )
    assert _runs(page) == runs_before + 1 and page.inner_text(".fpu-live-error") == ""
    assert page.evaluate("() => document.querySelector('.fpu-live').fpuLast.setting.draw") == 5


def test_a_run_with_no_answer_times_out_with_a_message_and_the_next_run_computes(page, book_url):
    require_built(HTML / "fpulive" / "fput_kernel.wasm", "the live panels' files (make live-assets)")
    serve_worker(page, SILENT_WORKER)
    page.goto(f"{book_url}/{CHAPTER}.html")
    page.wait_for_selector(".fpu-live[data-state=running]", timeout=60_000)
    page.eval_on_selector(".fpu-live", "d => { d.dataset.timeout = '2'; }")  # seconds, for this test
    page.fill("input[name=draw-value]", "4")
    page.press("input[name=draw-value]", "Enter")
    page.wait_for_selector(".fpu-live[data-state=error]", timeout=30_000)
    assert "no answer from the worker within 2 s" in page.inner_text(".fpu-live-error")
    unroute_worker(page)
    page.eval_on_selector(".fpu-live", "d => { delete d.dataset.timeout; }")
    page.fill("input[name=draw-value]", "6")
    page.press("input[name=draw-value]", "Enter")
    page.wait_for_selector(DONE, timeout=60_000)
    assert page.evaluate("() => document.querySelector('.fpu-live').fpuLast.setting.draw") == 6


def test_a_blank_box_keeps_the_value_and_says_so(page, book_url):
    """Number('') is 0: an emptied box must not run percent 0 (an Eq. 1 chain under the Eq. 2 label) or draw 0."""
    _open(page, book_url)
    for selector, name in (("input[name=percent-value]", "percent"), ("input[name=draw-value]", "draw")):
        before = page.input_value(selector)
        page.fill(selector, "")
        page.press(selector, "Enter")
        assert float(page.input_value(selector)) == float(before), name
        assert f'{name}: "" is not a number, kept {float(before):g}' in page.inner_text(".fpu-live-note")
    page.wait_for_selector(DONE, timeout=120_000)
    last = page.evaluate("() => document.querySelector('.fpu-live').fpuLast.setting")
    assert last["percent"] == 1.0 and last["draw"] == 0


def test_the_controls_ranges_are_the_shipped_schemes(page, book_url):
    """The sliders' ends are scheme.json's (fpulib.viz.live_panel), not numbers of the script's own."""
    import json

    from fpulib.viz.live_panel import LIVE_LIMITS

    _open(page, book_url)
    scheme = json.loads((HTML / "fpulive" / "scheme.json").read_text())
    for name, (lo, hi) in LIVE_LIMITS.items():
        assert scheme["limits"][name] == [lo, hi]
        got = page.eval_on_selector(f"input[name={name}]", "e => [Number(e.min), Number(e.max)]")
        assert got == [lo, hi], name
