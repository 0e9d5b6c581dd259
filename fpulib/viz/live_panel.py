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

__all__ = ["LIVE_ALPHA_MIN", "LIVE_LIMITS", "live_panel"]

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
