"""Every figure the book renders must be readable: no two labels may overlap.

:func:`problems` draws a figure (Agg) and compares the window extents of every drawn, non-empty tick
label of every axes (x and y, major and minor) with every other one in the figure, so that labels of
neighbouring panels count too; then the axis labels, "×10ⁿ" offsets, titles and legends against the
tick labels and against each other.  Two boxes overlap when they share more than :data:`MARGIN` px in
both directions.

:func:`fpulib.viz.plot.use_book_style` installs :func:`checked_show` in front of ``plt.show``, so a
chapter cell whose figure has overlapping labels fails with :class:`UnreadableFigure`, which names the
figure (its titles) and the labels that collide, and the book build fails with it.  The environment
variable ``FPULIB_FIGURE_CHECK`` chooses what a failed check does: ``raise``, ``warn`` (a
:class:`UserWarning`) or ``off``; :data:`!DEFAULT_MODE` is ``raise``.
"""

from __future__ import annotations

import itertools
import os
import warnings

import numpy as np

__all__ = [
    "MARGIN",
    "UnreadableFigure",
    "check_readable",
    "checked_show",
    "figure_name",
    "label_overlaps",
    "problems",
    "tick_labels",
    "tick_overlaps",
]

#: Pixels two boxes may share before they count as overlapping.
MARGIN = 1.0
#: What a failed check can do (``FPULIB_FIGURE_CHECK``).
MODES = ("raise", "warn", "off")
#: Without ``FPULIB_FIGURE_CHECK`` — raise, so that the book build fails on an unreadable figure (every
#: chapter figure passes since chapter 09's and chapter 10's tolerance axes were fixed).
DEFAULT_MODE = "raise"


class UnreadableFigure(ValueError):
    """A figure whose tick labels, axis labels, titles or legends overlap."""


def _drawn(axis):
    """The tick labels ``axis`` drew: visible, non-empty, at a tick inside the axes."""
    ax = axis.axes
    box = ax.bbox
    horizontal = axis.axis_name == "x"
    out = []
    for locs, ticks in (
        (axis.get_majorticklocs(), axis.get_major_ticks),
        (axis.get_minorticklocs(), axis.get_minor_ticks),
    ):
        for loc, tick in zip(locs, ticks(len(locs)), strict=True):
            point = ax.transData.transform((loc, 1.0) if horizontal else (1.0, loc))
            pos = point[0] if horizontal else point[1]
            lo, hi = (box.x0, box.x1) if horizontal else (box.y0, box.y1)
            if not np.isfinite(pos) or not lo - MARGIN <= pos <= hi + MARGIN:
                continue
            out += [t for t in (tick.label1, tick.label2) if t.get_visible() and t.get_text().strip()]
    return out


def _tick_labels(fig):
    out = []
    for i, ax in enumerate(fig.axes):
        if ax.get_visible():
            for axis in (ax.xaxis, ax.yaxis):
                out += [(f"axes {i} {axis.axis_name}", t) for t in _drawn(axis)]
    return out


def _other_texts(fig):
    out = []
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        texts = {
            "xlabel": ax.xaxis.label,
            "ylabel": ax.yaxis.label,
            "x offset": ax.xaxis.get_offset_text(),
            "y offset": ax.yaxis.get_offset_text(),
            "title": ax.title,
            "left title": ax._left_title,
            "right title": ax._right_title,
        }
        out += [(f"axes {i} {k}", t) for k, t in texts.items() if t.get_visible() and t.get_text().strip()]
        legend = ax.get_legend()
        if legend is not None and legend.get_visible():
            out.append((f"axes {i} legend", legend))
    out += [("figure legend", legend) for legend in fig.legends]
    if fig._suptitle is not None:
        out.append(("suptitle", fig._suptitle))
    return out


def _boxes(fig, artists):
    renderer = fig.canvas.get_renderer()
    return [(name, getattr(a, "get_text", str)()[:24], a.get_window_extent(renderer)) for name, a in artists]


def _clashes(pairs):
    bad = []
    for (na, ta, a), (nb, tb, b) in pairs:
        dx = min(a.x1, b.x1) - max(a.x0, b.x0)
        dy = min(a.y1, b.y1) - max(a.y0, b.y0)
        if dx > MARGIN and dy > MARGIN:
            bad.append(f"{na} {ta!r} / {nb} {tb!r} ({dx:.0f} x {dy:.0f} px)")
    return bad


def tick_labels(fig):
    """``[(name, Text)]`` of every drawn tick label of ``fig``, after a draw that lays out and places every
    artist without rasterising it (``Figure.draw_without_rendering``: the same boxes as a full Agg draw)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not hasattr(fig.canvas, "get_renderer"):
        FigureCanvasAgg(fig)
    fig.draw_without_rendering()
    return _tick_labels(fig)


def tick_overlaps(fig, labels=None) -> list[str]:
    """Pairs of tick labels whose boxes share more than :data:`MARGIN` px in both directions."""
    labels = tick_labels(fig) if labels is None else labels
    return _clashes(itertools.combinations(_boxes(fig, labels), 2))


def label_overlaps(fig, labels=None) -> list[str]:
    """Axis labels, offsets, titles and legends that overlap a tick label or one another."""
    ticks = _boxes(fig, tick_labels(fig) if labels is None else labels)
    others = _boxes(fig, _other_texts(fig))
    return _clashes(itertools.chain(itertools.product(others, ticks), itertools.combinations(others, 2)))


def problems(fig) -> list[str]:
    """Every pair of overlapping labels of ``fig`` (after a full draw), as text; empty if it is readable."""
    labels = tick_labels(fig)
    return tick_overlaps(fig, labels) + label_overlaps(fig, labels)


def figure_name(fig) -> str:
    """The figure's titles (suptitle, then the axes' titles), to name it in a message."""
    titles = [fig._suptitle.get_text()] if fig._suptitle is not None else []
    titles += [ax.get_title() for ax in fig.axes if ax.get_title()]
    titles = [" ".join(t.split()) for t in titles if t.strip()]
    return "; ".join(titles[:3]) or f"figure {fig.number if hasattr(fig, 'number') else '?'} (no title)"


def check_readable(fig, mode: str | None = None) -> list[str]:
    """Check ``fig``; on overlaps raise :class:`UnreadableFigure` (or warn, or nothing: ``mode``)."""
    mode = os.environ.get("FPULIB_FIGURE_CHECK", DEFAULT_MODE) if mode is None else mode
    if mode not in MODES:
        raise ValueError(f"FPULIB_FIGURE_CHECK must be one of {MODES}, got {mode!r}")
    if mode == "off":
        return []
    bad = problems(fig)
    if bad:
        message = f"unreadable figure [{figure_name(fig)}]: labels overlap: " + "; ".join(bad)
        if mode == "raise":
            raise UnreadableFigure(message)
        warnings.warn(message, stacklevel=2)
    return bad


def checked_show(show):
    """``show`` that first checks every open figure with :func:`check_readable`."""
    if getattr(show, "__wrapped__", None) is not None:
        return show

    def show_checked(*args, **kwargs):
        import matplotlib.pyplot as plt

        for num in plt.get_fignums():
            check_readable(plt.figure(num))
        return show(*args, **kwargs)

    show_checked.__wrapped__ = show
    show_checked.__doc__ = show.__doc__
    return show_checked
