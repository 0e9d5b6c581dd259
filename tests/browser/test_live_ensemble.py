"""Chapter 09's live ensemble (one cell of the design chart) in Chromium, over the built book.

* The page's ensemble (``FpuLivePanels.ensemble``: the panel's own pool of workers) equals
  :func:`fpulib.ensembles.ensemble.ensemble` draw by draw on three settings at N = 16 and 32 with 20+ draws
  that reach every class: the class, the status, the samples, the force evaluations and ``t_stop`` bit for
  bit, R and the depth within ``LIVE_R_BOUND`` (:mod:`fpulib.viz.live_panel`, the bound of the pairs table).
* Its Clopper–Pearson interval equals :func:`fpulib.ensembles.stats.binomial_interval` (SciPy's beta quantiles)
  within ``INTERVAL_BOUND`` on a table of (k, n).
* Every control moved changes the figure (the canvas's pixels) and the numbers; a move cancels the stale run;
  the starting cell's classes are the chart's; a diverged draw is counted and labelled; out-of-range values
  are clamped with a note; a failing worker shows its message; the print view keeps the static figure.
* With every request that is not to the local server aborted the page still computes, and weighs at most
  ``PAGE_LIMIT`` (``browser_support.py``) as ``test_live_panels.py`` counts it.
"""

from __future__ import annotations

import numpy as np
import pytest
from browser_support import (
    HTML,
    PANEL_SCRIPTS,
    WORKER_ROUTE,
    check_every_control,
    finished_runs,
    load_offline,
    move,
    open_live,
    page_weight,
    require_built,
    serve_worker,
    settle,
)

from fpulib.ensembles.ensemble import Setting, ensemble, simulate_draw
from fpulib.ensembles.paper import BOOK_DRAWS, BOOK_SEED
from fpulib.ensembles.stats import binomial_interval
from fpulib.viz.live_panel import LIVE_INTERVAL_BOUND as INTERVAL_BOUND
from fpulib.viz.live_panel import LIVE_R_BOUND

pytestmark = pytest.mark.browser

CHAPTER = "book/09_design_chart"
PANEL = ".fpu-live-ens"
DONE = f"{PANEL}[data-state=done]"
#: |interval_js - interval_scipy| at each end: the page sums binomial terms in logs and bisects to the double.

#: (setting, draws): the chart's starting cell, and two at ±20 % of Eq. 5 that diverge, break, stay weak, recur and
#: stop exchanging (every class of the engine between them).
ENSEMBLE_CASES = [
    (Setting(n=32, percent=1.0), 20),
    (Setting(n=32, percent=20.0, coupling="asymmetric"), 24),
    (Setting(n=16, percent=20.0, coupling="asymmetric", terms="linear"), 24),
]


DEVIATES = HTML / "fpulive" / "ensemble_deviates.f64"
WHAT = "the live panels' files"


def _open(page, book_url):
    open_live(page, f"{book_url}/{CHAPTER}.html", DONE, DEVIATES, WHAT, timeout=180_000)


def _runs(page) -> int:
    return finished_runs(page, PANEL)


def _settle(page, runs_before: int):
    settle(page, PANEL, runs_before, timeout=180_000)


ENSEMBLE = """async ([s, count]) => {
  const out = await FpuLivePanels.ensemble(s, count);
  return {workers: out.workers, tR: out.tR, draws: out.results.map((r) => ({
    R: Number.isNaN(r.R) ? null : r.R, depth: Number.isNaN(r.depth) ? null : r.depth, label: r.label,
    status: r.status, samples: r.samples, nfev: r.nfev, tStop: r.tStop}))};
}"""


def _case(s: Setting) -> dict:
    return {"n": s.n, "alpha": s.alpha, "percent": s.percent, "terms": s.terms, "coupling": s.coupling}


def test_the_pages_ensemble_equals_the_engines_draw_by_draw(page, book_url):
    _open(page, book_url)
    bad, labels = [], set()
    for s, count in ENSEMBLE_CASES:
        got = page.evaluate(ENSEMBLE, [_case(s), count])
        assert got["workers"] == min(page.evaluate("FpuLivePanels.poolSize()"), count)
        ens = ensemble(s, draws=count, seed=BOOK_SEED, progress=False)
        assert got["tR"] == ens.t_recurrence
        for d, g in enumerate(got["draws"]):
            run, _ = simulate_draw(s, d, seed=BOOK_SEED, draws=BOOK_DRAWS)
            where = f"N = {s.n}, ±{s.percent} %, {s.coupling}/{s.terms}, draw {d}"
            labels.add(g["label"])
            if g["label"] != ens.labels[d]:
                bad.append(f"{where}: class {g['label']} != {ens.labels[d]}")
            if (g["status"], g["samples"], g["nfev"], g["tStop"]) != (
                int(run.status),
                int(ens.n_valid[d]),
                run.nfev,
                float(ens.t_stop[d]),
            ):
                bad.append(f"{where}: status/samples/nfev/t_stop {g} != {int(run.status)}/{ens.n_valid[d]}/{run.nfev}")
            R = np.nan if g["R"] is None else g["R"]
            if np.isnan(R) != np.isnan(ens.R[d]) or (not np.isnan(R) and abs(R - ens.R[d]) > LIVE_R_BOUND):
                bad.append(f"{where}: R {R!r} != {ens.R[d]!r}")
            depth = np.nan if g["depth"] is None else g["depth"]
            if not np.isnan(ens.depth[d]) and abs(depth - ens.depth[d]) > LIVE_R_BOUND:
                bad.append(f"{where}: depth {depth!r} != {ens.depth[d]!r}")
    assert not bad, "\n".join(bad)
    assert labels == {"recurrence", "weak", "broken", "no exchange", "diverged"}, labels


def test_the_interval_equals_scipys_clopper_pearson(page, book_url):
    _open(page, book_url)
    table = [(k, n, c) for n in (1, 2, 7, 20, 37, 64, 100) for k in range(n + 1) for c in (0.95, 0.9)]
    got = page.evaluate("(t) => t.map(([k, n, c]) => FpuLivePanels.interval(k, n, c))", table)
    worst = max(
        max(abs(g[0] - w[0]), abs(g[1] - w[1]))
        for (k, n, c), g in zip(table, got, strict=True)
        for w in [binomial_interval(k, n, c)]
    )
    assert worst <= INTERVAL_BOUND, worst
    # the comparison can fail: a neighbouring count's interval is far outside the bound
    assert abs(got[table.index((5, 20, 0.95))][0] - binomial_interval(6, 20)[0]) > 1e3 * INTERVAL_BOUND


def test_the_pool_uses_the_reported_cores(page, book_url):
    _open(page, book_url)
    cores = page.evaluate("navigator.hardwareConcurrency")
    size = page.evaluate("FpuLivePanels.poolSize()")
    assert size == max(1, min(cores, 4))
    if cores >= 2:
        assert size >= 2
        assert page.evaluate(f"document.querySelector('{PANEL}').fpuLast.workers") >= 2


CONTROLS = [  # (control, how to move it)
    ("percent", ("fill", "input[name=percent-value]", "5")),
    ("percent slider", ("range", "input[name=percent]", "2.5")),
    ("n", ("fill", "input[name=n-value]", "16")),
    ("n slider", ("range", "input[name=n]", "24")),
    ("model", ("select", "select[name=model]", "eq5")),
    ("terms", ("select", "select[name=terms]", "nonlinear")),
    ("draws", ("fill", "input[name=draws-value]", "30")),
    ("draws slider", ("range", "input[name=draws]", "22")),
]


def _move(page, how):
    move(page, PANEL, how)


def test_every_control_changes_the_figure_and_the_numbers(page, book_url):
    _open(page, book_url)
    check_every_control(page, PANEL, CONTROLS, (".fpu-live-readout", ".fpu-ens-classes"), timeout=180_000)


def test_the_starting_cell_is_the_charts_and_a_move_cancels_the_stale_run(page, book_url):
    _open(page, book_url)
    chart = page.inner_text(f"{PANEL} .fpu-ens-chart")
    assert "The chart's cell" in chart and page.get_attribute(f"{PANEL} .fpu-ens-chart", "data-same") == "1", chart
    runs = _runs(page)
    _move(page, ("fill", "input[name=draws-value]", "100"))
    page.wait_for_function(f"() => Number(document.querySelector('{PANEL} .fpu-ens-progress').value) >= 2")
    _move(page, ("fill", "input[name=percent-value]", "2"))  # inside the 100-draw run: cancels it
    _settle(page, runs)
    last = page.evaluate(f"() => {{ const l = document.querySelector('{PANEL}').fpuLast;"
                         " return {percent: l.setting.percent, count: l.count, n: l.results.length}; }")  # fmt: skip
    assert last == {"percent": 2, "count": 100, "n": 100}
    assert _runs(page) == runs + 1  # the stale run never finished
    # all 100 draws of a chart cell: the live count is the chart's
    text = page.inner_text(f"{PANEL} .fpu-ens-chart")
    assert "every draw's class the same as here" in text, text
    k = page.evaluate(f"() => document.querySelector('{PANEL}').fpuLast.summary.k")
    assert f"recurrence {k} of 100" in text, text


def test_a_diverged_draw_is_counted_and_labelled(page, book_url):
    _open(page, book_url)
    runs = _runs(page)
    _move(page, ("select", "select[name=model]", "eq5"))
    _move(page, ("fill", "input[name=percent-value]", "20"))
    _move(page, ("fill", "input[name=draws-value]", "24"))
    page.wait_for_function(
        f"() => {{ const d = document.querySelector('{PANEL}'); return d.dataset.state === 'done'"
        " && d.fpuLast.setting.percent === 20 && d.fpuLast.setting.coupling === 'asymmetric' && d.fpuLast.count === 24; }",
        timeout=180_000,
    )
    assert _runs(page) > runs
    counts = page.evaluate(f"() => document.querySelector('{PANEL}').fpuLast.summary.counts")
    want = ensemble(Setting(n=32, percent=20.0, coupling="asymmetric"), draws=24, progress=False).labels
    assert counts["diverged"] == int(np.sum(want == "diverged")) > 0
    classes = page.inner_text(f"{PANEL} .fpu-ens-classes")
    assert f"diverged: {counts['diverged']}" in classes, classes
    assert "NaN" not in page.inner_text(PANEL)


def test_out_of_range_values_are_clamped_with_a_note_and_a_failing_worker_shows_its_message(page, book_url):
    _open(page, book_url)
    for selector, value, shown, note in (
        ("input[name=draws-value]", "5", "20", "clamped to 20"),
        ("input[name=draws-value]", "150", "100", "clamped to 100"),
        ("input[name=n-value]", "64", "32", "clamped to 32"),
        ("input[name=percent-value]", "-1", "0", "clamped to 0"),
        ("input[name=draws-value]", "20.4", "20", "rounded to 20"),
    ):
        page.fill(f"{PANEL} {selector}", value)
        page.press(f"{PANEL} {selector}", "Enter")
        assert page.input_value(f"{PANEL} {selector}") == shown
        assert note in page.inner_text(f"{PANEL} .fpu-live-note")
    page.wait_for_selector(DONE, timeout=180_000)
    page.eval_on_selector(PANEL, "d => { d.dataset.crash = 'injected fault'; }")
    _move(page, ("fill", "input[name=percent-value]", "3"))
    page.wait_for_selector(f"{PANEL}[data-state=error]", timeout=60_000)
    assert "injected fault" in page.inner_text(f"{PANEL} .fpu-live-error")


def test_print_keeps_the_static_figure_whose_caption_names_the_live_panel(page, book_url):
    _open(page, book_url)
    page.emulate_media(media="print")
    assert not page.is_visible(PANEL)
    caption = page.inner_text("#fig-09-live-cell")
    assert "live panel" in caption and page.is_visible("#fig-09-live-cell img"), caption


def test_the_page_computes_with_every_other_host_blocked_and_weighs_at_most_the_limit(page, book_url):
    blocked, sizes = load_offline(page, lambda: _open(page, book_url))
    assert not blocked, blocked
    assert any(u.endswith("ensemble_deviates.f64") for u in sizes), sorted(sizes)
    own = page_weight(sizes, CHAPTER, PANEL_SCRIPTS)
    assert sum(n for u, n in own.items() if "/fpulive" in u) < 150e3  # worker, kernel, geometry, 100 draws' deviates


def _state(page, state: str, timeout: int):
    page.wait_for_function(f"() => document.querySelector('{PANEL}').dataset.state === '{state}'", timeout=timeout)


def test_a_pool_worker_whose_script_fails_is_dropped_and_the_next_run_computes(page, book_url):
    """Every worker of the pool whose script failed is terminated and dropped, not kept for the next run."""
    require_built(DEVIATES, f"{WHAT} (make live-assets)")
    serve_worker(page, "this is not JavaScript (")
    page.goto(f"{book_url}/{CHAPTER}.html")
    _state(page, "error", 60_000)
    assert "SyntaxError" in page.inner_text(f"{PANEL} .fpu-live-error")  # the worker's own message
    page.unroute(WORKER_ROUTE)
    runs = _runs(page)
    _move(page, ("fill", "input[name=percent-value]", "2"))
    _state(page, "done", 180_000)
    assert _runs(page) == runs + 1 and page.inner_text(f"{PANEL} .fpu-live-error") == ""


def test_a_run_with_no_answer_times_out_with_a_message_and_the_next_run_computes(page, book_url):
    require_built(DEVIATES, f"{WHAT} (make live-assets)")
    serve_worker(page, "self.onmessage = () => {};")  # workers that never answer
    page.goto(f"{book_url}/{CHAPTER}.html")
    _state(page, "running", 60_000)
    page.eval_on_selector(PANEL, "d => { d.dataset.timeout = '2'; }")  # seconds, for this test
    _move(page, ("fill", "input[name=percent-value]", "3"))
    _state(page, "error", 30_000)
    assert "no answer from the workers within 2 s" in page.inner_text(f"{PANEL} .fpu-live-error")
    page.unroute(WORKER_ROUTE)
    page.eval_on_selector(PANEL, "d => { delete d.dataset.timeout; }")
    _move(page, ("fill", "input[name=percent-value]", "2"))
    _state(page, "done", 180_000)
    assert page.evaluate(f"() => document.querySelector('{PANEL}').fpuLast.setting.percent") == 2


def test_a_blank_box_keeps_the_value_and_says_so(page, book_url):
    _open(page, book_url)
    _move(page, ("fill", "input[name=draws-value]", "30"))  # not the smallest: a blank must not fall back to it
    _move(page, ("fill", "input[name=draws-value]", ""))
    assert page.input_value(f"{PANEL} input[name=draws-value]") == "30"
    assert 'draws: "" is not a number, kept 30' in page.inner_text(f"{PANEL} .fpu-live-note")
    page.wait_for_function(  # the run of the kept value: 30 draws
        f"() => {{ const d = document.querySelector('{PANEL}'); return d.dataset.state === 'done' && d.fpuLast.count === 30; }}",
        timeout=180_000,
    )
    assert "is not a number" in page.inner_text(f"{PANEL} .fpu-live-note")
