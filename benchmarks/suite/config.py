"""How much work each section does: the full run (:data:`FULL`) and the quick smoke run (:data:`QUICK`)."""

from __future__ import annotations

from dataclasses import dataclass

from fpulib.studies.fidelity import ERROR_WINDOW

ENSEMBLE_REPEATS = 3  # (c), (e): every ensemble is timed this many times (best and slowest reported)


@dataclass(frozen=True)
class Config:
    """How much work each section does (full run or quick smoke run)."""

    quick: bool
    window: float  # (a): run length in units of T_R
    scheme_steps: dict[str, tuple[float, ...]]  # (a): nominal steps of each splitting scheme, in table order
    scipy_rtols: dict[str, tuple[float, ...]]  # (a): rtol values of each SciPy method
    scipy_cap: float  # (a): SciPy runs projected above this many seconds are extrapolated
    kernel_intervals: int  # (b): sample intervals of 16 steps
    kernel_repeats: int  # (b): best of
    draws: int  # (c): ensemble size
    draw_repeats: int  # (d): best of


SCIPY_TOLERANCES = (1e-3, 1e-6, 1e-8, 1e-10)
FULL = Config(
    quick=False,
    window=ERROR_WINDOW,
    scheme_steps={
        "bm6": (0.25, 0.5, 0.75, 1.0),
        "bm4": (0.1, 0.25, 0.5),
        "aba864": (0.25, 0.5, 1.0),
        "yoshida4": (0.05, 0.1, 0.25),
        "leapfrog": (0.01, 0.05, 0.1),
    },
    # DOP853 is the most efficient SciPy method here; 1e-11 is added so that one of its rows
    # lands near the default's accuracy.
    scipy_rtols={"RK45": SCIPY_TOLERANCES, "LSODA": SCIPY_TOLERANCES, "DOP853": (*SCIPY_TOLERANCES, 1e-11)},
    scipy_cap=180.0,
    kernel_intervals=20_000,
    kernel_repeats=5,
    draws=100,
    draw_repeats=5,
)
QUICK = Config(
    quick=True,
    window=0.05,
    scheme_steps={"bm6": (0.5, 1.0), "bm4": (0.25,), "aba864": (0.5,), "yoshida4": (0.1,), "leapfrog": (0.05,)},
    scipy_rtols={"RK45": (1e-3,), "LSODA": (1e-3, 1e-8), "DOP853": (1e-3, 1e-10)},
    scipy_cap=0.2,  # small, so that the extrapolation path runs too
    kernel_intervals=1_000,
    kernel_repeats=2,
    draws=6,
    draw_repeats=2,
)
