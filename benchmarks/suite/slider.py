"""(d) Slider-sized run: one call of ``fpulib.viz.widgets.run_draw``, the work of one update of the widgets."""

from __future__ import annotations

import math

from fpulib.ensembles.ensemble import Setting
from fpulib.studies.fidelity import N, best_of
from fpulib.viz.widgets import run_draw

from .common import fmt_s, log
from .config import Config


def section(cfg: Config) -> tuple[str, dict]:
    setting = Setting(n=N, percent=1.0)
    run_draw(setting, 0)  # warm
    log(f"(d) run_draw, best of {cfg.draw_repeats}")
    seconds, _, (run, metrics, inner) = best_of(lambda: run_draw(setting, 0), cfg.draw_repeats, math.inf)
    text = "\n".join(
        [
            f"## (d) Slider-sized run: `fpulib.viz.widgets.run_draw(Setting(n={N}, percent=1.0), 0)`",
            "",
            f"N = {N}, 1.5 T_R, {run.energies.shape[1]} modes, {len(run.t)} samples: **{fmt_s(seconds)}** per call "
            f"(best of {cfg.draw_repeats}, whole call including the recurrence metrics; the simulation alone: "
            f"{fmt_s(inner)} of it).  Draw 0: R = {metrics.R:.3f} ({metrics.label}).",
        ]
    )
    return text, {"slider": seconds}
