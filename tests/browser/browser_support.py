"""Shared pieces of the browser tests: Debian's Chromium driven by Playwright, pages served on localhost.

Playwright cannot download its own browser here, so the tests launch the system Chromium
(``/usr/bin/chromium``, installed by ``.ci/run`` with apt) through ``executable_path``.

Then what the tests of the live pages share (``test_live_panels.py``,
``test_live_ensemble.py``, ``test_live_parts_page.py``): opening a page once its panel has run, moving a
control and waiting for the run it starts, a replaced worker script, loading a page with every other host
blocked, and its weight.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from urllib.parse import urlparse

import pytest

ROOT = Path(__file__).resolve().parents[2]
HTML = ROOT / "_build" / "html"
SCREENSHOTS = ROOT / "_build" / "screenshots"
sys.path.insert(0, str(ROOT / "tools"))
from live import CHROMIUM, CHROMIUM_ARGS  # noqa: E402, F401  (one launch configuration: tests, soak)


def require_built(path: Path, what: str):
    if path.exists():
        return
    message = f"{what} not found at {path}"
    if os.environ.get("CI"):
        pytest.fail(message + " (CI must build it before the browser tests)")
    pytest.skip(message)


# ---------------------------------------------------------------- the live pages (chapters 01-05, 09, 10)
#: The most a chapter page with a live panel or the parts tool may weigh, in bytes: its HTML (the static slider's
#: frames inside) and what the live scripts load (the theme, MathJax, the search index and the figure files are not
#: counted: every page shares them, and tests/browser/test_book_html.py counts the figures).
PAGE_LIMIT = 1.9e6
#: The panels' scripts of _static/ (the shared loader and the panels' own), counted in a page's weight.
PANEL_SCRIPTS = ("/_static/fpulive_common.js", "/_static/fpulive_panel.js")
#: Where the panels' worker script is served (tests replace it to make the worker fail).
WORKER_ROUTE = "**/fpulive/fpulive_worker.js"


def open_live(page, url: str, ready: str, needs: Path, what: str, timeout: int = 120_000):
    """Open ``url`` (once ``needs``, a built live file, exists) and wait until a panel matches ``ready``."""
    require_built(needs, f"{what} (make live-assets)")
    page.goto(url)
    page.wait_for_selector(ready, timeout=timeout)


def finished_runs(page, panel: str) -> int:
    """The runs the first ``panel`` (a selector) has finished."""
    return int(page.get_attribute(panel, "data-runs"))


def _snapshot(page, panel: str, texts) -> tuple[str, str]:
    """The panel's figure (its canvas's pixels, as a data URL) and its numbers (the text of ``texts`` in it)."""
    return (
        page.eval_on_selector(f"{panel} .fpu-live-canvas", "c => c.toDataURL()"),
        "".join(page.inner_text(f"{panel} {t}") for t in texts),
    )


def settle(page, panel: str, runs_before: int, timeout: int = 120_000):
    """Wait until the panel has finished a run after its ``runs_before``-th and is no longer running."""
    page.wait_for_function(
        f"() => {{ const d = document.querySelector('{panel}');"
        f" return Number(d.dataset.runs) > {runs_before} && d.dataset.state !== 'running'; }}",
        timeout=timeout,
    )


def move(page, panel: str, how):
    """Move one of the panel's controls: ``how`` = (kind, selector within the panel, value), kind one of
    "fill" (typed, then Enter), "select" and "range" (a slider's value, with its input event)."""
    kind, selector, value = how
    selector = f"{panel} {selector}"
    if kind == "fill":
        page.fill(selector, value)
        page.press(selector, "Enter")
    elif kind == "select":
        page.select_option(selector, value)
    elif kind == "range":
        page.eval_on_selector(
            selector, "(e, v) => { e.value = v; e.dispatchEvent(new Event('input', {bubbles: true})); }", value
        )
    else:
        raise ValueError(f"how[0] must be 'fill', 'select' or 'range', got {kind!r}")


def check_every_control(page, panel: str, controls, texts=(".fpu-live-readout",), timeout: int = 120_000):
    """Move each of ``controls`` ((name, how) for :func:`move`) in turn: each run finishes ("done"), and the
    figure (the canvas's pixels) and the numbers (the text of ``texts`` in the panel) change, with no NaN."""
    for name, how in controls:
        before, runs_before = _snapshot(page, panel, texts), finished_runs(page, panel)
        move(page, panel, how)
        settle(page, panel, runs_before, timeout)
        after = _snapshot(page, panel, texts)
        assert page.get_attribute(panel, "data-state") == "done", name
        assert after[0] != before[0], f"{name}: the figure did not change"
        assert after[1] != before[1], f"{name}: the numbers did not change"
        assert "NaN" not in after[1], after[1]


def file_url_error(page, chapter: str, panel: str, error: str) -> str:
    """The built chapter opened as a file (file://): the text of ``error`` once the panel is in state "error"."""
    require_built(HTML / f"{chapter}.html", "the built book")
    page.goto((HTML / f"{chapter}.html").as_uri())
    page.wait_for_selector(f"{panel}[data-state=error]", timeout=60_000)
    return page.inner_text(error)


def serve_worker(page, body: str):
    """Serve ``body`` as the panels' worker script (fpulive/fpulive_worker.js) until :func:`unroute_worker`."""
    page.route(WORKER_ROUTE, lambda r: r.fulfill(status=200, content_type="text/javascript", body=body))


def unroute_worker(page):
    page.unroute(WORKER_ROUTE)


def load_offline(page, open_page) -> tuple[list, dict]:
    """Open the page by ``open_page()`` with every request to another host than the local server aborted.

    Returns the aborted requests' URLs and the size of each finished request's body, by URL, once the page's
    network is idle.
    """
    blocked, sizes = [], {}

    def route(r):
        if urlparse(r.request.url).hostname in ("127.0.0.1", "localhost"):
            r.continue_()
        else:
            blocked.append(r.request.url)
            r.abort()

    page.context.route("**/*", route)

    def finished(request):
        try:
            sizes[request.url] = request.sizes()["responseBodySize"]
        except Exception:  # a request without sizes (data:, aborted)
            pass

    page.context.on("requestfinished", finished)
    open_page()
    page.wait_for_load_state("networkidle")
    return blocked, sizes


def page_weight(sizes: dict, chapter: str, scripts, limit: float = PAGE_LIMIT) -> dict:
    """The sizes of the page's own requests (its HTML, fpulive/ and the ``scripts`` of _static/, path prefixes),
    checked to sum to at most ``limit`` bytes."""
    own = {
        u: n
        for u, n in sizes.items()
        if (p := urlparse(u).path) == f"/{chapter}.html" or p.startswith(("/fpulive/", *scripts))
    }
    total = sum(own.values())
    assert total <= limit, f"{chapter} weighs {total / 1e6:.2f} MB: {sorted(own.items(), key=lambda x: -x[1])[:5]}"
    return own
