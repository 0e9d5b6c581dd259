"""The live panel of the HTML book: any tolerance, draw, model, N and α computed in the reader's browser.

:func:`live_panel` returns a ``<div class="fpu-live">`` that the book's script ``_static/fpulive_panel.js``
(on every page) turns into controls and a canvas: a Web Worker runs
the C kernel's WebAssembly build on the tolerance values of the book's draws (the same chains as the
chapters' ensembles, seed ``BOOK_SEED``), and the page draws ``E_1..E_4 / E(0)`` against ``t/T_R`` with
R, the class and the T_R marker in the book's colours.  ``kernel/README.md`` says which numbers equal the
engine's bit for bit and which within a bound.  In a notebook with a kernel the div shows its note only:
there the ipywidgets explorer (:mod:`fpulib.viz.widgets`) is the live control.
"""

from __future__ import annotations

import html
import json

from .._validate import ParameterTypeError, check_int
from ..ensembles import recurrence
from ..ensembles.ensemble import DEFAULT_SPAN, Setting
from ..ensembles.paper import BOOK_DRAWS
from .plot import CLASS_COLOURS, MODE_COLOURS

__all__ = [
    "CLASS_LETTERS",
    "ENSEMBLE_LIMITS",
    "LIVE_ALPHA_MIN",
    "LIVE_INTERVAL_BOUND",
    "LIVE_LIMITS",
    "LIVE_PAIRS",
    "LIVE_RUN",
    "LIVE_R_BOUND",
    "chart_classes",
    "ensemble_panel",
    "live_numbers",
    "live_panel",
]

#: Ranges of the panel's controls (the page clamps a typed value into them, with a note); the draws are the
#: book's, ``0..BOOK_DRAWS - 1``.
LIVE_LIMITS = {"percent": (0.0, 20.0), "draw": (0, BOOK_DRAWS - 1), "n": (8, 128), "alpha": (-1.0, 1.0)}
#: Smallest ``|α|`` of the panel: T_R grows as α falls (the chain at α = 0 has no recurrence), and so does its search.
LIVE_ALPHA_MIN = 0.05
#: How the page runs a draw and searches T_R, as :mod:`fpulib.ensembles` does: a draw runs ``span`` T_R sampled
#: every T_1 / ``draw_samples_per_t1`` (``fpulib.ensembles.ensemble.DEFAULT_SPAN``, the ensembles' default
#: sampling); the T_R search runs the ideal chain over windows doubled from ``search_start_t1`` T_1 while
#: they are at most ``search_limit_t1`` T_1, sampled every T_1 / ``search_samples_per_t1`` (the search of
#: :func:`fpulib.ensembles.recurrence.recurrence_time`, its constants; ``tests/test_live_core.py`` checks that the
#: page's search is the engine's).  A run with no answer from its worker for ``run_timeout_s`` seconds is
#: abandoned with a message (the worker stopped; the next move starts a new one).
LIVE_RUN = {
    "span": DEFAULT_SPAN,
    "draw_samples_per_t1": 8,
    "search_start_t1": recurrence.SEARCH_START_T1,
    "search_limit_t1": recurrence.SEARCH_LIMIT_T1,
    "search_samples_per_t1": recurrence.SEARCH_SAMPLES_PER_T1,
    "run_timeout_s": 60.0,
}
#: The table of ``(label, setting, draw)`` on which the page's numbers are checked against the engine's, in Node
#: (``tests/test_live_core.py``) and in Chromium (``tests/browser/test_live_panels.py``); the C kernel's own
#: table (``tests/test_kernel_bits.py``) adds runs from other amplitudes.  Eq. 1, 2 and 5 with tolerance in
#: each of the terms, the bond-disordered control, N from 8 to 64, tolerances from 0 to ±20 %, α of both
#: signs, and a draw that leaves the barrier inside the window ("diverges").
LIVE_PAIRS = (
    ("eq1 N=32", Setting(n=32, percent=0.0), 0),
    ("eq1 N=8", Setting(n=8, percent=0.0), 0),
    ("eq2 both 1% N=64", Setting(n=64, percent=1.0), 0),
    ("eq2 both 1% N=64 d7", Setting(n=64, percent=1.0), 7),
    ("eq2 linear 1% N=64", Setting(n=64, percent=1.0, terms="linear"), 3),
    ("eq2 nonlinear 1% N=64", Setting(n=64, percent=1.0, terms="nonlinear"), 3),
    ("eq2 both 5% N=16", Setting(n=16, percent=5.0), 11),
    ("eq2 linear 5% N=48", Setting(n=48, percent=5.0, terms="linear"), 2),
    ("eq2 nonlinear 10% N=8", Setting(n=8, percent=10.0, terms="nonlinear"), 5),
    ("eq2 both 10% N=32", Setting(n=32, percent=10.0), 1),
    ("eq2 linear 10% N=64", Setting(n=64, percent=10.0, terms="linear"), 4),
    ("eq5 both 1% N=64", Setting(n=64, percent=1.0, coupling="asymmetric"), 0),
    ("eq5 linear 1% N=32", Setting(n=32, percent=1.0, terms="linear", coupling="asymmetric"), 9),
    ("eq5 nonlinear 5% N=64", Setting(n=64, percent=5.0, terms="nonlinear", coupling="asymmetric"), 6),
    ("eq5 both 10% N=16", Setting(n=16, percent=10.0, coupling="asymmetric"), 8),
    ("eq5 nonlinear 10% N=48", Setting(n=48, percent=10.0, terms="nonlinear", coupling="asymmetric"), 2),
    ("control both 1% N=64", Setting(n=64, percent=1.0, coupling="bond"), 0),
    ("control linear 5% N=32", Setting(n=32, percent=5.0, terms="linear", coupling="bond"), 1),
    ("control nonlinear 10% N=16", Setting(n=16, percent=10.0, terms="nonlinear", coupling="bond"), 3),
    ("control both 10% N=8", Setting(n=8, percent=10.0, coupling="bond"), 12),
    ("eq2 both 1% N=64 alpha=-0.5", Setting(n=64, alpha=-0.5, percent=1.0), 0),
    ("eq5 linear 20% N=64 diverges", Setting(n=64, percent=20.0, terms="linear", coupling="asymmetric"), 2),
)
#: Bound on the gap between the page's Clopper–Pearson interval (chapter 9's live ensemble, computed in the page from
#: binomial tails) and SciPy's (:func:`fpulib.ensembles.stats.binomial_interval`), on a table of (k, n)
#: (``tests/browser/test_live_ensemble.py``).
LIVE_INTERVAL_BOUND = 1e-10
#: Bound on ``|R_page - R_engine|`` and the same for the depth: the running mean over w = 8 samples of values in [0, 1],
#: summed in another order (NumPy's ``convolve`` in fpulib), differs by at most about w eps.
LIVE_R_BOUND = 1e-14


def _span(lo, hi) -> str:
    return f"{lo:g}-{hi:g}"


def live_numbers() -> dict:
    """What the page reads from ``scheme.json`` (``tools/live_assets.py``): the controls' ranges of both panels,
    :data:`LIVE_ALPHA_MIN`, the window of R and :data:`LIVE_RUN`, from the constants here."""
    return {
        "limits": {k: list(v) for k, v in LIVE_LIMITS.items()},
        "alpha_min": LIVE_ALPHA_MIN,
        "ensemble_limits": {k: list(v) for k, v in ENSEMBLE_LIMITS.items()},
        "window": recurrence.WINDOW,
        **LIVE_RUN,
    }


def _note() -> str:
    lim = LIVE_LIMITS
    return (
        f"Live panel: tolerance ({_span(*lim['percent'])} %), draw ({_span(*lim['draw'])}), model and terms, "
        f"N ({_span(*lim['n'])}) and α, computed in your browser "
        "by the C kernel compiled to WebAssembly, with the engine's numbers. It needs JavaScript and a page served "
        "over http(s): any static file server will do (e.g. <code>python -m http.server</code> in "
        "<code>_build/html</code>). Opened as a file (<code>file://</code>), browsers refuse to start its Web Worker "
        "and to fetch its files, and the panel says so; the static slider above works everywhere."
    )


def live_panel(setting: Setting | None = None, draw: int = 0) -> str:
    """The HTML of one live panel starting at ``setting`` (default: Eq. 2, both terms, ±1 %, N = 64) and ``draw``.

    ``setting`` must be a :class:`~fpulib.ensembles.ensemble.Setting` within :data:`LIVE_LIMITS` with the
    paper's initial state (mode 1, amplitude 1), and ``draw`` within ``LIVE_LIMITS["draw"]``.  Display it with
    ``IPython.display.HTML``.
    """
    setting = Setting() if setting is None else setting
    if not isinstance(setting, Setting):
        raise ParameterTypeError(f"setting must be an fpulib.ensembles.ensemble.Setting, got {type(setting).__name__}")
    draw = check_int("draw", draw, minimum=LIVE_LIMITS["draw"][0], maximum=LIVE_LIMITS["draw"][1])
    for name in ("percent", "n", "alpha"):
        lo, hi = LIVE_LIMITS[name]
        value = getattr(setting, name)
        if not lo <= value <= hi:
            raise ValueError(f"setting.{name} must be in [{lo:g}, {hi:g}] for the live panel, got {value:g}")
    if abs(setting.alpha) < LIVE_ALPHA_MIN:
        raise ValueError(f"|setting.alpha| must be >= {LIVE_ALPHA_MIN:g} for the live panel, got {setting.alpha:g}")
    if (setting.mode, setting.amplitude) != (1, 1.0):
        raise ValueError(
            f"the live panel starts from the paper's state (mode 1, amplitude 1), got mode {setting.mode}, "
            f"amplitude {setting.amplitude:g}"
        )
    attrs = {
        **_setting_attrs(setting),
        "draw": draw,
        "mode-colours": json.dumps(list(MODE_COLOURS[:4])),
        "class-colours": json.dumps(CLASS_COLOURS),
    }
    return f'<div class="fpu-live" {data_attributes(attrs)}><p class="fpu-live-fallback"><em>{_note()}</em></p></div>'


#: Ranges of the controls of chapter 09's ensemble panel, tolerance in %, N and the number of draws 0..k-1.
ENSEMBLE_LIMITS = {"percent": (0.0, 20.0), "n": (8, 32), "draws": (20, BOOK_DRAWS)}
#: One letter per class (``fpulib.ensembles.recurrence.CLASSES``) in the chart's per-draw strings.
CLASS_LETTERS = {"recurrence": "r", "weak": "w", "broken": "b", "no exchange": "x", "diverged": "d"}


def _ensemble_note() -> str:
    lim = ENSEMBLE_LIMITS
    return (
        f"Live ensemble: one cell of the design chart (tolerance {_span(*lim['percent'])} %, N {_span(*lim['n'])}, "
        f"Eq. 2 or Eq. 5 and its terms, {_span(*lim['draws'])} draws) run in your browser by the C kernel compiled "
        "to WebAssembly, split over Web Workers. It needs JavaScript and a page served over http(s) (e.g. "
        "<code>python -m http.server</code> in <code>_build/html</code>); opened as a file (<code>file://</code>) "
        "browsers refuse its workers and fetches, and the panel says so."
    )


def chart_classes(grids, max_n: int = ENSEMBLE_LIMITS["n"][1]) -> dict:
    """The class of every draw of every chart cell with N <= ``max_n``, for the ensemble panel.

    ``grids`` maps a coupling to its :class:`fpulib.studies.design.DesignGrid` (the chart's cells, tolerance in
    both terms).  Returns ``{coupling: {"<N>|<percent!r>": letters}}``, one :data:`CLASS_LETTERS` letter per draw
    in draw order, each class as :func:`fpulib.ensembles.recurrence.classify` gives it from the cell's R, depth
    and divergence (the classes the chart counts).
    """
    from ..ensembles.recurrence import classify
    from ..studies.design import DesignGrid

    if not isinstance(grids, dict) or not all(isinstance(g, DesignGrid) for g in grids.values()):
        raise ParameterTypeError("grids must be a dict of coupling -> fpulib.studies.design.DesignGrid")
    out = {}
    for coupling, g in grids.items():
        cells = {}
        for s, n in enumerate(g.sizes):
            if n > max_n:
                continue
            for j, p in enumerate(g.percents):
                d = int(g.draws[s, j])
                if d:
                    labels = (classify(g.R[s, j, i], g.depth[s, j, i], bool(g.diverged[s, j, i])) for i in range(d))
                    cells[f"{int(n)}|{float(p)!r}"] = "".join(CLASS_LETTERS[x] for x in labels)
        out[str(coupling)] = cells
    return out


def ensemble_panel(setting: Setting | None = None, draws: int = 20, chart: dict | None = None) -> str:
    """The HTML of the live ensemble panel starting at ``setting`` (default: Eq. 2, both terms, ±1 %, N = 32).

    The page runs draws ``0..draws-1`` of the book's ensembles (seed ``BOOK_SEED``) in Web Workers and shows
    the class fractions and the recurrence fraction with its 95 % Clopper–Pearson interval.  ``chart``
    (:func:`chart_classes`) gives the chart's classes of its cells, shown beside a live cell that is one of
    them.  ``setting`` must lie in :data:`ENSEMBLE_LIMITS` (Eq. 2 or Eq. 5, α = 0.25 as the chart, the paper's
    initial state); ``draws`` within ``ENSEMBLE_LIMITS["draws"]``.
    """
    setting = Setting(n=32) if setting is None else setting
    if not isinstance(setting, Setting):
        raise ParameterTypeError(f"setting must be an fpulib.ensembles.ensemble.Setting, got {type(setting).__name__}")
    lo, hi = ENSEMBLE_LIMITS["draws"]
    draws = check_int("draws", draws, minimum=lo, maximum=hi)
    for name in ("percent", "n"):
        lo, hi = ENSEMBLE_LIMITS[name]
        value = getattr(setting, name)
        if not lo <= value <= hi:
            raise ValueError(f"setting.{name} must be in [{lo:g}, {hi:g}] for the ensemble panel, got {value:g}")
    if setting.coupling not in ("symmetric", "asymmetric"):
        raise ValueError(f"setting.coupling must be 'symmetric' or 'asymmetric' (Eq. 2 or 5), got {setting.coupling!r}")
    if (setting.alpha, setting.mode, setting.amplitude) != (0.25, 1, 1.0):
        raise ValueError(
            "the ensemble panel runs the chart's α = 0.25 from the paper's state (mode 1, amplitude 1), got "
            f"α = {setting.alpha:g}, mode {setting.mode}, amplitude {setting.amplitude:g}"
        )
    if chart is not None and not isinstance(chart, dict):
        raise ParameterTypeError(f"chart must be a dict from chart_classes, got {type(chart).__name__}")
    attrs = {
        **_setting_attrs(setting),
        "draws": draws,
        "class-colours": json.dumps(CLASS_COLOURS),
        "class-letters": json.dumps(CLASS_LETTERS),
        "chart": json.dumps(chart or {}, separators=(",", ":")),
    }
    return f'<div class="fpu-live-ens" {data_attributes(attrs)}><p class="fpu-live-fallback"><em>{_ensemble_note()}</em></p></div>'


def _setting_attrs(setting) -> dict:
    """The setting's fields as the panels' ``data-`` attributes (floats by ``repr``, so the page reads the bits)."""
    return {
        "n": setting.n,
        "alpha": f"{setting.alpha!r}",
        "percent": f"{setting.percent!r}",
        "terms": setting.terms,
        "coupling": setting.coupling,
    }


def data_attributes(attrs: dict) -> str:
    """``data-key="value"`` for each item, HTML-escaped: the attributes of a live div (this module's and
    :func:`fpulib.viz.live_parts.live_parts`)."""
    return " ".join(f'data-{k}="{html.escape(str(v))}"' for k, v in attrs.items())
