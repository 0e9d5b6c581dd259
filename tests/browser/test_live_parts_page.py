"""Chapter 10's parts tool in the built book, in Chromium: the engine's R for each placement, its messages, offline.

* Three Eq. 2 parts lists (N = 8, 16, 32) and one Eq. 5 list with both terms, pasted into the page: the R of each
  placement ("as given", "sorted", "pairing") at 1 and 2 T_R equals
  :func:`fpulib.studies.parts.plan_parts` ``(..., draws=0, search_steps=0)``'s within ``SMOOTHING_BOUND`` (the
  bound of the live panels' table: the running mean is ``np.convolve`` in fpulib), the classes and the best the same.
* Bad input, pasted or uploaded, shows the message :func:`fpulib.studies.parts.read_parts` (or ``plan_parts``'
  count rules) raises for the same bytes under the same file name.
* With every request that is not to the local server aborted, the tool computes and none is tried; chapter 10
  weighs at most ``PAGE_LIMIT`` of ``browser_support.py`` (its HTML and the tool's files).
* A failing worker shows its message; the printed page hides the tool and shows the note that the HTML has it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from browser_support import HTML, file_url_error, load_offline, open_live, page_weight

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_live_core import SMOOTHING_BOUND

from fpulib.studies.parts import plan_parts, read_parts
from fpulib.studies.placement import evaluate_placement

pytestmark = pytest.mark.browser

CHAPTER = "book/10_recovering_recurrence"
DONE = ".fpu-parts[data-state=done]"
NAMES = ("as given", "sorted", "pairing")
#: The tool's scripts of _static/ counted in the page's weight: every live script the page loads.
SCRIPTS = ("/_static/fpulive_",)


def _open(page, book_url):
    worker = HTML / "fpulive" / "fpulive_parts_worker.js"
    open_live(page, f"{book_url}/{CHAPTER}.html", DONE, worker, "the parts tool's files")


def _values(m: int, seed: int, spread: float = 0.03) -> str:
    v = 100.0 * (1 + spread * np.random.default_rng(seed).standard_normal(m))
    return "value_nF\n" + "".join(f"{x:.3f}\n" for x in v)


#: (label, values text, bonds text or None, coupling, terms)
CASES = [
    ("eq2-8", _values(8, 1), None, "symmetric", "both"),
    ("eq2-16", _values(16, 2, 0.05), None, "symmetric", "both"),
    ("eq2-32", _values(32, 3), None, "symmetric", "both"),
    ("eq5-both-16", _values(16, 4), _values(17, 5), "asymmetric", "both"),
]


def _plan_in_page(page, values: str, bonds: str | None, coupling: str, terms: str):
    """Fill the boxes, choose the model and terms, press Plan: the tool's last result once it is for these inputs."""
    page.fill("textarea[name=values]", values)
    page.fill("textarea[name=bonds]", bonds or "")
    page.select_option("select[name=coupling]", coupling)
    page.select_option("select[name=terms]", terms)
    page.eval_on_selector(".fpu-parts", "d => { d.dataset.want = String(Number(d.dataset.runs || 0)); }")
    page.click("button[name=plan]")
    page.wait_for_function(
        """([coupling, terms]) => { const d = document.querySelector('.fpu-parts');
          const last = d.fpuLast; return d.dataset.state !== 'running' && (d.dataset.state === 'error' ||
            (last && last.setting.coupling === coupling && last.setting.terms === terms
             && Number(d.dataset.runs) > Number(d.dataset.want))); }""",
        arg=[coupling, terms],
        timeout=120_000,
    )


def test_the_pages_R_of_each_placement_equals_plan_parts(page, book_url, tmp_path):
    _open(page, book_url)
    bad, exact = [], 0
    for label, values, bonds, coupling, terms in CASES:
        _plan_in_page(page, values, bonds, coupling, terms)
        assert page.get_attribute(".fpu-parts", "data-state") == "done", page.inner_text(".fpu-parts-error")
        got = page.evaluate(
            """() => { const L = document.querySelector('.fpu-parts').fpuLast;
              return {n: L.inputs.n, best: L.best, placements: L.result.placements.map(p => ({name: p.name,
                R: p.R.map(x => Number.isNaN(x) ? null : x), labels: p.labels}))}; }"""
        )
        vp = tmp_path / f"{label}-values.csv"
        vp.write_text(values)
        bp = None
        if bonds is not None:
            bp = tmp_path / f"{label}-bonds.csv"
            bp.write_text(bonds)
        plan = plan_parts(vp, bonds=bp, coupling=coupling, terms=terms, draws=0, search_steps=0)
        if got["n"] != plan.setting.n or got["best"] != plan.best:
            bad.append(f"{label}: N/best {got['n']}/{got['best']} != {plan.setting.n}/{plan.best}")
        assert [p["name"] for p in got["placements"]] == list(NAMES)
        for p in got["placements"]:
            want = plan.R[p["name"]]
            for k, (r, w) in enumerate(zip(p["R"], want, strict=True)):
                r = np.nan if r is None else r
                if np.isnan(r) != np.isnan(w) or (not np.isnan(w) and abs(r - w) > SMOOTHING_BOUND):
                    bad.append(f"{label} {p['name']} span {plan.spans[k]}: R {r!r} != {w!r}")
                exact += r == w
        labels = {name: None for name in NAMES}
        for p in got["placements"]:
            labels[p["name"]] = p["labels"][0]
        for name in NAMES:  # the class at 1 T_R, from the engine's own run
            m = evaluate_placement(plan.setting, *plan.placements[name], spans=plan.spans, measures=("sine",))
            if labels[name] != m.metrics["sine"][0].label:
                bad.append(f"{label} {name}: class {labels[name]} != {m.metrics['sine'][0].label}")
    assert not bad, "\n".join(bad)
    print(f"{exact} of {len(CASES) * len(NAMES) * 2} R values bit for bit")


def test_bad_input_shows_read_parts_message(page, book_url, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _open(page, book_url)
    # pasted: the page names the text 'pasted text'
    Path("pasted text").write_text("1.0\n1.1\nabc\n")
    with pytest.raises(ValueError) as info:
        read_parts("pasted text")
    _plan_in_page(page, "1.0\n1.1\nabc\n", None, "symmetric", "both")
    assert page.get_attribute(".fpu-parts", "data-state") == "error"
    assert page.inner_text(".fpu-parts-error") == str(info.value)
    # a count rule of plan_parts: Eq. 5 with both terms needs the bonds
    Path("pasted text").write_text("1.0\n1.1\n0.9\n")
    with pytest.raises(ValueError) as info:
        plan_parts("pasted text", coupling="asymmetric", terms="both")
    _plan_in_page(page, "1.0\n1.1\n0.9\n", None, "asymmetric", "both")
    assert page.inner_text(".fpu-parts-error") == str(info.value)
    # uploaded: a Latin-1 file, named as the browser names it
    Path("parts.csv").write_bytes(b"1.0\n2.0 \xb5F\n")
    with pytest.raises(ValueError) as info:
        read_parts("parts.csv")
    page.select_option("select[name=coupling]", "symmetric")
    page.eval_on_selector(".fpu-parts", "d => { d.dataset.want = String(Number(d.dataset.runs || 0)); }")
    page.set_input_files("input[name=values-file]", str(tmp_path / "parts.csv"))
    page.wait_for_function(
        "() => document.querySelector('.fpu-parts-error').textContent.includes('parts.csv')", timeout=60_000
    )
    assert page.inner_text(".fpu-parts-error") == str(info.value)
    assert "parts.csv" in page.inner_text(".fpu-parts-using")


def test_a_failing_worker_shows_its_message_and_the_print_shows_the_note(page, book_url):
    _open(page, book_url)
    page.eval_on_selector(".fpu-parts", "d => { d.dataset.crash = 'injected fault'; }")
    page.click("button[name=plan]")
    page.wait_for_selector(".fpu-parts[data-state=error]", timeout=60_000)
    assert "injected fault" in page.inner_text(".fpu-parts-error")
    assert not page.is_visible(".fpu-parts-print")
    page.emulate_media(media="print")
    assert page.is_visible(".fpu-parts-print") and not page.is_visible(".fpu-parts")
    assert "HTML version of this page has the parts tool" in page.inner_text(".fpu-parts-print")


def test_the_tool_computes_with_every_other_host_blocked_and_the_page_weighs_at_most_the_limit(page, book_url):
    blocked, sizes = load_offline(page, lambda: _open(page, book_url))
    assert not blocked, blocked
    assert any(u.endswith("fpulive_parts_worker.js") for u in sizes), sorted(sizes)
    own = page_weight(sizes, CHAPTER, SCRIPTS)
    print(f"{CHAPTER}: {sum(own.values()) / 1e6:.3f} MB counted")


def test_under_file_urls_the_tool_says_why_it_cannot_run(page):
    """Opened as a file, the reader still loads, but the browser refuses the worker's fetches: the tool says so."""
    text = file_url_error(page, CHAPTER, ".fpu-parts", ".fpu-parts-error")
    assert "file://" in text and "http.server" in text, text


def test_alpha_moves_the_tools_numbers_as_plan_parts_does(page, book_url, tmp_path):
    """The α box is a control too: another α gives other R, and the R of plan_parts at that α."""
    _open(page, book_url)
    values = _values(16, 2, 0.05)
    _plan_in_page(page, values, None, "symmetric", "both")
    before = page.evaluate("() => document.querySelector('.fpu-parts').fpuLast.result.placements.map(p => p.R[0])")
    page.fill("input[name=alpha]", "0.1")
    _plan_in_page(page, values, None, "symmetric", "both")
    last = page.evaluate(
        "() => { const L = document.querySelector('.fpu-parts').fpuLast;"
        " return {alpha: L.setting.alpha, R: L.result.placements.map(p => p.R[0])}; }"
    )
    assert last["alpha"] == 0.1 and last["R"] != before
    vp = tmp_path / "values.csv"
    vp.write_text(values)
    plan = plan_parts(vp, alpha=0.1, draws=0, search_steps=0)
    want = [plan.R[name][0] for name in NAMES]
    assert all(abs(r - w) <= SMOOTHING_BOUND for r, w in zip(last["R"], want, strict=True)), (last["R"], want)
