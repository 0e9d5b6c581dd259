"""Chapter 10's parts tool in the HTML book: measured parts read, placed and simulated in the reader's browser.

:func:`live_parts` returns a ``<div class="fpu-parts">`` that the book's script ``_static/fpulive_parts.js`` (on
every page) turns into the tool: paste values or upload a CSV/TSV file, choose Eq. 2 or Eq. 5 and the terms, and
the page reads them with the rules and messages of :func:`fpulib.studies.parts.read_parts`
(``kernel/web/fpulive_parts.js``), checks the counts and normalises as :func:`fpulib.studies.parts.plan_parts`
does, and compares the placements "as given", "sorted" and "pairing", each simulated by the C kernel's
WebAssembly build in a Web Worker and measured as :func:`fpulib.studies.placement.evaluate_placement` measures
(sine start and measurement, R at 1 and 2 T_R), with the best by :func:`fpulib.studies.placement.placement_score`.
The "search" candidate and P(recurrence) of a random build are not computed in the page (a JavaScript generator
would not draw the engine's placements): the page says how to get them from Python.

The limits the page applies are fpulib's, written into the div's data attributes here.  In a notebook with a
kernel the div shows its note only; there :func:`fpulib.viz.recovery.parts_widget` is the tool.
"""

from __future__ import annotations

import json

from .._validate import ParameterTypeError
from ..engine.tolerances import MAX_PERCENT
from ..ensembles.recurrence import EXCHANGE_THRESHOLD, WINDOW
from ..studies.own_modes import SPAN_MARGIN
from ..studies.parts import MAX_FILE_BYTES, MAX_PARTS
from .live_panel import LIVE_ALPHA_MIN, LIVE_LIMITS, data_attributes
from .plot import CLASS_COLOURS, MODE_COLOURS

__all__ = ["PARTS_ALPHA", "PARTS_PLACEMENTS", "PARTS_SPANS", "live_parts"]

#: The placements the page compares (the first three of :data:`fpulib.studies.parts.CANDIDATES`), in order.
PARTS_PLACEMENTS = ("as given", "sorted", "pairing")
#: The recurrences the page measures (in units of T_R), the default ``spans`` of ``plan_parts`` (tested).
PARTS_SPANS = (1, 2)
#: The α the page starts with, the default ``alpha`` of ``plan_parts`` (tested).
PARTS_ALPHA = 0.25

_NOTE = (
    "Parts tool: paste measured values or upload a CSV/TSV file, and the page compares the placements as given, "
    "sorted and paired, each simulated in your browser by the C kernel compiled to WebAssembly. It needs "
    "JavaScript and a page served over http(s) (any static file server, e.g. <code>python -m http.server</code> "
    "in <code>_build/html</code>). The printed book cannot run it: the HTML version of this page has the tool, "
    "and <code>fpulib.studies.parts.plan_parts</code> is the same computation in Python."
)
#: What the printed page shows in place of the tool.
_PRINT = (
    "The HTML version of this page has the parts tool here: paste or upload measured values and it compares "
    "their placements, simulated in the browser. In Python: fpulib.studies.parts.plan_parts."
)


def live_parts(example: str = "") -> str:
    """The HTML of the parts tool, its values box prefilled with ``example`` (the text of a parts file, or empty).

    Display it with ``IPython.display.HTML``.  ``example`` must be a ``str`` (at most
    :data:`!fpulib.studies.parts.MAX_FILE_BYTES` bytes in UTF-8).
    """
    if not isinstance(example, str):
        raise ParameterTypeError(f"example must be a str (the text of a parts file), got {type(example).__name__}")
    size = len(example.encode("utf-8", "surrogatepass"))
    if size > MAX_FILE_BYTES:
        raise ValueError(f"example must be at most MAX_FILE_BYTES = {MAX_FILE_BYTES} bytes in UTF-8, got {size}")
    attrs = {
        "max-parts": MAX_PARTS,
        "max-file-bytes": MAX_FILE_BYTES,
        "max-percent": repr(MAX_PERCENT),
        "n-min": LIVE_LIMITS["n"][0],
        "n-max": LIVE_LIMITS["n"][1],
        "alpha": repr(PARTS_ALPHA),
        "alpha-min": repr(LIVE_ALPHA_MIN),
        "alpha-range": json.dumps(list(LIVE_LIMITS["alpha"])),
        "window": repr(WINDOW),
        "span-margin": repr(SPAN_MARGIN),
        "exchange": repr(EXCHANGE_THRESHOLD),
        "spans": json.dumps(list(PARTS_SPANS)),
        "placements": json.dumps(list(PARTS_PLACEMENTS)),
        "colours": json.dumps([MODE_COLOURS[0], MODE_COLOURS[5], MODE_COLOURS[2]]),
        "class-colours": json.dumps(CLASS_COLOURS),
        "example": example,
    }
    return (
        f'<div class="fpu-parts" {data_attributes(attrs)}><p class="fpu-parts-fallback"><em>{_NOTE}</em></p></div>'
        f'<p class="fpu-parts-print"><em>{_PRINT}</em></p>'
    )
