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
from ..ensembles.ensemble import Setting
from .plot import CLASS_COLOURS, MODE_COLOURS

__all__ = [
    "CLASS_LETTERS",
    "ENSEMBLE_LIMITS",
    "LIVE_ALPHA_MIN",
    "LIVE_LIMITS",
    "chart_classes",
    "ensemble_panel",
    "live_panel",
]

#: Ranges of the panel's controls (the page clamps a typed value into them, with a note).
LIVE_LIMITS = {"percent": (0.0, 20.0), "draw": (0, 99), "n": (8, 128), "alpha": (-1.0, 1.0)}
#: Smallest ``|α|`` of the panel: T_R grows as α falls (the chain at α = 0 has no recurrence), and so does its search.
LIVE_ALPHA_MIN = 0.05

_NOTE = (
    "Live panel: tolerance (0-20 %), draw (0-99), model and terms, N (8-128) and α, computed in your browser "
    "by the C kernel compiled to WebAssembly, with the engine's numbers. It needs JavaScript and a page served "
    "over http(s): any static file server will do (e.g. <code>python -m http.server</code> in "
    "<code>_build/html</code>). Opened as a file (<code>file://</code>), browsers refuse to start its Web Worker "
    "and to fetch its files, and the panel says so; the static slider above works everywhere."
)


def live_panel(setting: Setting | None = None, draw: int = 0) -> str:
    """The HTML of one live panel starting at ``setting`` (default: Eq. 2, both terms, ±1 %, N = 64) and ``draw``.

    ``setting`` must be a :class:`~fpulib.ensembles.ensemble.Setting` within :data:`LIVE_LIMITS` with the
    paper's initial state (mode 1, amplitude 1); ``0 <= draw <= 99``.  Display it with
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
        "n": setting.n,
        "alpha": f"{setting.alpha!r}",
        "percent": f"{setting.percent!r}",
        "terms": setting.terms,
        "coupling": setting.coupling,
        "draw": draw,
        "mode-colours": json.dumps(list(MODE_COLOURS[:4])),
        "class-colours": json.dumps(CLASS_COLOURS),
    }
    data = " ".join(f'data-{k}="{html.escape(str(v))}"' for k, v in attrs.items())
    return f'<div class="fpu-live" {data}><p class="fpu-live-fallback"><em>{_NOTE}</em></p></div>'


#: Ranges of the controls of chapter 09's ensemble panel, tolerance in %, N and the number of draws 0..k-1.
ENSEMBLE_LIMITS = {"percent": (0.0, 20.0), "n": (8, 32), "draws": (20, 100)}
#: One letter per class (``fpulib.ensembles.recurrence.CLASSES``) in the chart's per-draw strings.
CLASS_LETTERS = {"recurrence": "r", "weak": "w", "broken": "b", "no exchange": "x", "diverged": "d"}

_ENSEMBLE_NOTE = (
    "Live ensemble: one cell of the design chart (tolerance 0-20 %, N 8-32, Eq. 2 or Eq. 5 and its terms, "
    "20-100 draws) run in your browser by the C kernel compiled to WebAssembly, split over Web Workers. It needs "
    "JavaScript and a page served over http(s) (e.g. <code>python -m http.server</code> in <code>_build/html</code>); "
    "opened as a file (<code>file://</code>) browsers refuse its workers and fetches, and the panel says so."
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
    initial state); ``20 <= draws <= 100``.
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
        "n": setting.n,
        "alpha": f"{setting.alpha!r}",
        "percent": f"{setting.percent!r}",
        "terms": setting.terms,
        "coupling": setting.coupling,
        "draws": draws,
        "class-colours": json.dumps(CLASS_COLOURS),
        "class-letters": json.dumps(CLASS_LETTERS),
        "chart": json.dumps(chart or {}, separators=(",", ":")),
    }
    data = " ".join(f'data-{k}="{html.escape(str(v))}"' for k, v in attrs.items())
    return f'<div class="fpu-live-ens" {data}><p class="fpu-live-fallback"><em>{_ENSEMBLE_NOTE}</em></p></div>'
