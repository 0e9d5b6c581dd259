"""Live ipywidgets controls shared by the chapters (they need a running kernel).

:func:`explorer` shows one tolerance draw of a setting and re-runs the
simulation when a control moves.  Draw ``d`` is the same chain as draw ``d`` of
the chapter's 100-draw ensemble (same master seed), so the reader can step
through the draws behind a histogram.  One update at N = 64 over 1.5 T_R takes
about 0.1 s (benchmarks/results.md, section (d)).
"""

from __future__ import annotations

import time

import numpy as np

from .._limits import DRAWS
from .._validate import ParameterTypeError, check_choice, check_int, check_real, check_seed
from ..engine.models import COUPLINGS, TERMS
from ..ensembles.ensemble import Setting, simulate_draw
from ..ensembles.paper import SIZES
from .plot import plot_mode_energies

__all__ = ["ALPHA_RANGE", "CONTROLS", "MAX_DRAWS", "SIZES", "TOLERANCE_STEPS", "explorer", "run_draw"]

#: Tolerance values (percent) offered by the sliders.
TOLERANCE_STEPS = (0.0, 0.1, 0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0)
# The explorer's N slider offers the paper's sizes, fpulib.ensembles.paper.SIZES.
#: (min, max, step) of the explorer's α slider.
ALPHA_RANGE = (0.05, 0.5, 0.05)
#: Largest ensemble size ``draws`` the explorer accepts (its draw slider runs 0 .. draws - 1).
MAX_DRAWS = 1000
#: The explorer's controls, in display order.
CONTROLS = ("percent", "draw", "terms", "coupling", "n", "alpha")


def _check_member(name: str, value, allowed) -> object:
    """``value`` if it equals one of ``allowed`` (numbers), else an error listing them."""
    listing = ", ".join(f"{a:g}" for a in allowed)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterTypeError(f"{name} must be one of the slider's values {listing}; got {value!r}")
    if value not in allowed:
        raise ValueError(f"{name} must be one of the slider's values {listing}; got {value!r}")
    return next(a for a in allowed if a == value)


def run_draw(setting: Setting, draw: int = 0, *, seed: int = 0, draws: int = 100, modes: int = 4, span: float = 1.5):
    """:func:`fpulib.ensembles.ensemble.simulate_draw` timed, for the sliders: returns ``(run, metrics, seconds)``.

    The arguments are :func:`~fpulib.ensembles.ensemble.simulate_draw`'s, checked there once: ``modes`` mode
    energies kept (1..N), ``span`` the run length in T_R (``1 + window < span <= MAX_SPAN``: the R window
    must be covered).
    """
    start = time.perf_counter()
    run, metrics = simulate_draw(setting, draw, seed=seed, draws=draws, modes=modes, span=span)
    seconds = time.perf_counter() - start
    return run, metrics, seconds


def verdict_text(metrics) -> str:
    """``"R = 0.85 (recurrence)"`` or ``"diverged"`` for a draw's metrics."""
    return "diverged" if metrics.label == "diverged" else f"R = {metrics.R:.2f} ({metrics.label})"


def draw_figure(setting: Setting, run, metrics, title: str, *, size=(7.0, 3.2)):
    """The figure of one simulated draw (the live explorer and the static slider share it)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=size, constrained_layout=True)
    plot_mode_energies(
        ax,
        run.t,
        run.energies,
        run.reference,
        t_recurrence=setting.recurrence_time(),
        t_stop=run.t_stop,
        diverged=run.diverged,
        title=f"{title}: {verdict_text(metrics)}",
    )
    return fig


def explorer(
    n: int = 64,
    alpha: float = 0.25,
    percent: float = 1.0,
    terms: str = "both",
    coupling: str = "symmetric",
    draw: int = 0,
    *,
    seed: int = 0,
    draws: int = 100,
    controls: tuple[str, ...] = ("percent", "draw", "terms", "coupling", "n", "alpha"),
):
    """An ipywidgets panel: controls plus the E_1..E_4 figure of the selected draw.

    The defaults reproduce the paper's setting (N = 64, α = 0.25, ±1 %, Eq. 2 with
    tolerance in both terms).  ``controls`` picks which controls are shown.  The
    returned box has a ``state`` dict with what is on screen (``setting``,
    ``draw``, ``run``, ``metrics``, ``seconds``).

    Every argument must be a value its control can show, checked before anything is built:
    ``n`` in :data:`~fpulib.ensembles.paper.SIZES`, ``percent`` in :data:`TOLERANCE_STEPS`, ``alpha`` within
    :data:`ALPHA_RANGE`, ``terms`` and ``coupling`` among the model's choices,
    ``1 <= draws <= MAX_DRAWS``, ``0 <= draw < draws``, ``seed >= 0`` and ``controls``
    a sequence of names from :data:`CONTROLS`.
    """
    n = _check_member("n", n, SIZES)
    percent = _check_member("percent", percent, TOLERANCE_STEPS)
    alpha = check_real("alpha", alpha, minimum=ALPHA_RANGE[0], maximum=ALPHA_RANGE[1])
    terms = check_choice("terms", terms, TERMS)
    coupling = check_choice("coupling", coupling, COUPLINGS)
    draws = DRAWS.check(draws, maximum=MAX_DRAWS)  # the one draws limit, capped for the slider
    draw = check_int("draw", draw, minimum=0, maximum=draws - 1)
    seed = check_seed(seed)
    if isinstance(controls, (str, bytes)) or not isinstance(controls, (tuple, list)):
        raise ParameterTypeError(f"controls must be a tuple of names from {CONTROLS}, got {controls!r}")
    for c in controls:
        check_choice("controls", c, CONTROLS)

    import ipywidgets as W
    import matplotlib.pyplot as plt
    from IPython.display import display

    style = {"description_width": "initial"}
    widgets = {
        "percent": W.SelectionSlider(
            options=[(f"±{p:g} %", p) for p in TOLERANCE_STEPS],
            value=percent,
            description="tolerance",
            style=style,
        ),
        "draw": W.IntSlider(value=draw, min=0, max=draws - 1, description="draw", style=style),
        "terms": W.Dropdown(options=list(TERMS), value=terms, description="terms", style=style),
        "coupling": W.Dropdown(
            options=[("symmetric (Eq. 2)", "symmetric"), ("asymmetric (Eq. 5)", "asymmetric")],
            value=coupling,
            description="coupling",
            style=style,
        ),
        "n": W.SelectionSlider(options=list(SIZES), value=n, description="N", style=style),
        "alpha": W.FloatSlider(
            value=alpha, min=ALPHA_RANGE[0], max=ALPHA_RANGE[1], step=ALPHA_RANGE[2], description="α", style=style
        ),
    }
    out = W.Output()
    status = W.HTML()
    state: dict = {}  # what is on screen: setting, draw, run, metrics, seconds

    def redraw(**values):
        s = Setting(
            n=values.get("n", n),
            alpha=values.get("alpha", alpha),
            percent=values.get("percent", percent),
            terms=values.get("terms", terms),
            coupling=values.get("coupling", coupling),
        )
        d = values.get("draw", draw)
        run, m, seconds = run_draw(s, d, seed=seed, draws=draws)
        with out:
            out.clear_output(wait=True)
            title = f"{s.coupling}, tolerance in {s.terms} term(s), ±{s.percent:g} %, N = {s.n}, draw {d}"
            fig = draw_figure(s, run, m, title)
            display(fig)
            plt.close(fig)
        status.value = f"<small>simulated in {seconds * 1000:.0f} ms</small>"
        state.update(setting=s, draw=d, run=run, metrics=m, seconds=seconds)

    shown = {k: widgets[k] for k in controls}
    interactive = W.interactive_output(redraw, shown)
    panel = W.VBox([W.HBox(list(shown.values())[:3]), W.HBox(list(shown.values())[3:]), status, out, interactive])
    panel.state = state
    return panel
