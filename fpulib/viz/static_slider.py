"""Sliders that work in the rendered HTML book, with no kernel and no network.

A reader of the static book has no Python kernel, so ipywidgets callbacks never
fire there.  :func:`tolerance_slider` therefore precomputes the figure for a
grid of tolerances (:data:`STATIC_TOLERANCES`) and a few draws, renders each
as a PNG with the book's figure style, and returns one self-contained HTML
block: the frames as ``data:`` URIs, two ``<input type="range">`` controls and
about twenty lines of plain JavaScript that swap the image and update the
labels.  It loads nothing from anywhere, needs no library, and does not touch
MathJax.  Each frame is a real simulation (the same draws as the chapter's
ensemble: draw ``d`` uses ``draw_seed(BOOK_SEED, BOOK_DRAWS, d)``).

Page weight: a frame is ~30–50 kB, so 9 tolerances × 3 draws is ~1–1.5 MB.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import json
import uuid

import matplotlib.pyplot as plt

from .._limits import DRAWS, SEED
from .._validate import ParameterTypeError, check_int, check_real
from ..engine.tolerances import MAX_PERCENT
from ..ensembles.ensemble import Setting
from .widgets import draw_figure, run_draw, verdict_text

__all__ = ["STATIC_TOLERANCES", "render_frames", "tolerance_slider"]

#: Tolerances (percent) of the static slider's grid.
STATIC_TOLERANCES = (0.0, 0.1, 0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0)
#: Most frames along each slider — tolerances, and draws per tolerance (page weight ~40 kB a frame).
MAX_TOLERANCES, MAX_DRAWS = 20, 10


def _check_tolerances(tolerances) -> tuple[float, ...]:
    """``tolerances`` as a tuple of floats: a non-empty sequence of distinct percents in [0, MAX_PERCENT)."""
    if isinstance(tolerances, (str, bytes)) or not hasattr(tolerances, "__iter__"):
        raise ParameterTypeError(f"tolerances must be a sequence of percents (numbers), got {tolerances!r}")
    values = list(tolerances)
    if not 1 <= len(values) <= MAX_TOLERANCES:
        raise ValueError(f"tolerances must hold 1 to {MAX_TOLERANCES} percents, got {len(values)}")
    out = tuple(check_real("tolerances", p, minimum=0.0, maximum=MAX_PERCENT, max_inclusive=False) for p in values)
    if len(set(out)) != len(out):
        raise ValueError(f"tolerances must be distinct, got {out}")
    return out


def _check_common(setting, draws, seed) -> tuple[int, int]:
    if not isinstance(setting, Setting):
        raise ParameterTypeError(f"setting must be an fpulib.ensembles.ensemble.Setting, got {type(setting).__name__}")
    return DRAWS.check(draws, maximum=MAX_DRAWS), SEED.check(seed)  # the one limits; frames capped


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def render_frames(
    setting: Setting,
    tolerances=STATIC_TOLERANCES,
    draws: int = 3,
    *,
    seed: int = 0,
    ensemble_draws=100,
    reuse_layout: bool = True,
):
    """Simulate and draw every (tolerance, draw) frame; returns ``(frames, captions)`` keyed ``"i,d"``.

    The frames of a slider differ only in their curves and title: the axes, ticks, labels and
    legend are the same.  So with ``reuse_layout`` the constrained layout (most of a frame's
    drawing time) is computed for the first frame that did not diverge and its axes positions are
    reused for the others that did not; a diverged frame (its marker text can move the layout) is
    laid out on its own.  The PNGs are the same bytes either way (``tests/test_static_slider.py``).
    """
    draws, seed = _check_common(setting, draws, seed)
    tolerances = _check_tolerances(tolerances)
    ensemble_draws = check_int("ensemble_draws", ensemble_draws, minimum=draws)
    if not isinstance(reuse_layout, bool):
        raise ParameterTypeError(f"reuse_layout must be True or False, got {reuse_layout!r}")
    frames, captions = {}, {}
    layout = None  # axes positions of the first frame that did not diverge
    for i, p in enumerate(tolerances):
        s = dataclasses.replace(setting, percent=float(p))
        for d in range(draws):
            run, m, _ = run_draw(s, d, seed=seed, draws=ensemble_draws)
            key = f"{i},{d}"
            fig = draw_figure(s, run, m, f"±{p:g} %, draw {d}", size=(7.0, 3.0))
            same = reuse_layout and not run.diverged
            if same and layout is not None:
                fig.set_layout_engine("none")
                for ax, pos in zip(fig.axes, layout, strict=True):
                    ax.set_position(pos)
            frames[key] = _png(fig)
            if same and layout is None:
                layout = [ax.get_position() for ax in fig.axes]
            plt.close(fig)
            captions[key] = f"±{p:g} % tolerance, draw {d}: {verdict_text(m)}"
    return frames, captions


_SCRIPT = """
(function () {
  var root = document.getElementById(%(id)s);
  var frames = JSON.parse(root.querySelector("script.fss-frames").textContent);
  var tols = %(tols)s;
  var img = root.querySelector("img"), tol = root.querySelector("input.fss-tolerance");
  var draw = root.querySelector("input.fss-draw"), tolLabel = root.querySelector(".fss-tolerance-value");
  var drawLabel = root.querySelector(".fss-draw-value"), caption = root.querySelector(".fss-caption");
  function show() {
    var key = tol.value + "," + draw.value;
    img.src = frames[key].src;
    img.alt = frames[key].caption;
    caption.textContent = frames[key].caption;
    tolLabel.textContent = "\\u00b1" + tols[tol.value] + " %%";
    drawLabel.textContent = draw.value;
    root.setAttribute("data-tolerance", tols[tol.value]);
    root.setAttribute("data-draw", draw.value);
  }
  tol.addEventListener("input", show);
  draw.addEventListener("input", show);
  show();
})();
"""


def tolerance_slider(setting: Setting, tolerances=STATIC_TOLERANCES, draws: int = 3, *, seed: int = 0, title: str = ""):
    """A kernel-free slider over tolerance (and draw) for ``setting``; display it with ``IPython.display.HTML``.

    The starting frame is the tolerance closest to ``setting.percent``, draw 0.  Every argument
    is checked before the first frame is computed: ``tolerances`` 1 to :data:`!MAX_TOLERANCES`
    distinct percents in ``[0, 100)``, ``1 <= draws <= MAX_DRAWS``, ``seed >= 0``, ``title`` a str.
    """
    draws, seed = _check_common(setting, draws, seed)
    tolerances = _check_tolerances(tolerances)
    if not isinstance(title, str):
        raise ParameterTypeError(f"title must be a str, got {title!r}")
    frames, captions = render_frames(setting, tolerances, draws, seed=seed)
    start = min(range(len(tolerances)), key=lambda i: abs(tolerances[i] - setting.percent))
    uid = "fss-" + uuid.uuid5(uuid.NAMESPACE_URL, repr((setting, tolerances, draws, seed))).hex[:12]
    payload = {k: {"src": frames[k], "caption": captions[k]} for k in frames}
    first = f"{start},0"
    tol_text = json.dumps([f"{p:g}" for p in tolerances])
    return f"""<div class="fss" id="{uid}" data-tolerance="{tolerances[start]:g}" data-draw="0">
<p class="fss-title"><strong>{html.escape(title)}</strong> <em>(static slider: precomputed, works without a kernel)</em></p>
<img src="{frames[first]}" alt="{html.escape(captions[first])}" style="max-width:100%">
<p class="fss-caption">{html.escape(captions[first])}</p>
<label>tolerance <input class="fss-tolerance" type="range" min="0" max="{len(tolerances) - 1}" step="1" value="{start}">
<span class="fss-tolerance-value">±{tolerances[start]:g} %</span></label>
&nbsp; <label>draw <input class="fss-draw" type="range" min="0" max="{draws - 1}" step="1" value="0">
<span class="fss-draw-value">0</span></label>
<script type="application/json" class="fss-frames">{json.dumps(payload)}</script>
<script>{_SCRIPT % {"id": json.dumps(uid), "tols": tol_text}}</script>
</div>"""
