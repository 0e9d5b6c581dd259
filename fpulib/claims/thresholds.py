"""The measurement choices a verdict depends on (:class:`Thresholds`), the margins of the effect-size
verdicts (fixed here, before any verdict is read), and re-measuring an ensemble at them.

Margins and intervals, one place for all of them:

* :data:`EQUIVALENCE_MARGIN` — two recurrence fractions are "comparable" when the paired bootstrap
  interval of their difference lies inside ± this (two one-sided tests at :data:`EQUIVALENCE_CONFIDENCE`);
  "no more than" when its lower end lies above − this (non-inferiority);
* :data:`CONSIDERABLE` — an ensemble "differs considerably" from the ideal chain (which always recurs)
  when more than this fraction of its draws lose the recurrence;
* :data:`INTERVAL_CONFIDENCE`, :data:`BOOTSTRAP_RESAMPLES`, :data:`BOOTSTRAP_SEED` — every paired bootstrap
  of the ledger (:func:`fpulib.ensembles.stats.paired_bootstrap`);
* :data:`SENSITIVITY_RECURRENCES` — the recurrence thresholds of the sensitivity grid (from 0.5);
* :data:`SECOND_SEED` — the master seed of the headline claims' replication.

:func:`~fpulib.claims.remeasured` re-derives R and the classes from the stored mode-energy series with
:meth:`fpulib.ensembles.ensemble.EnsembleResult.remeasure`: no re-simulation.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._limits import WINDOW as WINDOW_LIMIT
from .._validate import check_real
from ..ensembles.analysis import check_ensemble
from ..ensembles.ensemble import DEFAULT_SPAN, EnsembleResult
from ..ensembles.recurrence import RECURRENCE_THRESHOLD, WEAK_THRESHOLD, WINDOW, classify

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "CONSIDERABLE",
    "EQUIVALENCE_CONFIDENCE",
    "EQUIVALENCE_MARGIN",
    "INTERVAL_CONFIDENCE",
    "SECOND_SEED",
    "SENSITIVITY_RECURRENCES",
    "Thresholds",
    "grid_thresholds",
    "remeasured",
]

#: Margin of equivalence of two recurrence fractions (a difference, in fractions of the draws).  With the
#: book's 100 paired draws the 90 % interval of a difference of fractions near 1/2 is about ±0.1 wide, so a
#: smaller margin could not be shown even for identical chains; 0.15 is the smallest margin they resolve.
EQUIVALENCE_MARGIN = 0.15
#: Confidence of the interval of an equivalence (a 90 % interval is TOST at level 0.05 on each side).
EQUIVALENCE_CONFIDENCE = 0.9
#: An ensemble "differs considerably" from the ideal chain when more than this fraction of its draws lose the recurrence.
CONSIDERABLE = 0.1
#: Confidence of the other bootstrap intervals of the ledger (τ_90 and its ratio Eq. 5 / Eq. 2).
INTERVAL_CONFIDENCE = 0.9
#: Resamples of every paired bootstrap of the ledger.
BOOTSTRAP_RESAMPLES = 2000
#: Generator seed of every paired bootstrap of the ledger (``numpy.random.default_rng``).
BOOTSTRAP_SEED = 0
#: The recurrence thresholds of the ledger's sensitivity grid.
SENSITIVITY_RECURRENCES = (0.5, 0.6, 0.7, 0.8, 0.9)
#: The master seed of the headline claims' replication (the book's own is 0).
SECOND_SEED = 1


@dataclass(frozen=True)
class Thresholds:
    """Measurement choices a verdict may hinge on (defaults: the book's, :mod:`fpulib.ensembles.recurrence`).

    ``recurrence``: R at or above it is "recurrence" (0 < weak < recurrence < 1);
    ``weak``: R at or above it (and below ``recurrence``) is "weak";
    ``window``: half-width of the window around ``T_R`` in which R is the peak share, as a
    fraction of ``T_R`` (0 < window ≤ 0.5: the book's runs end at 1.5 ``T_R``).
    """

    recurrence: float = RECURRENCE_THRESHOLD
    weak: float = WEAK_THRESHOLD
    window: float = WINDOW

    def __post_init__(self):
        rec = check_real("recurrence", self.recurrence, minimum=0.0, maximum=1.0, min_inclusive=False)
        weak = check_real("weak", self.weak, minimum=0.0, maximum=1.0, min_inclusive=False)
        if weak >= rec:
            raise ValueError(f"weak must be < recurrence ({rec}), got {weak}")
        window = WINDOW_LIMIT.check(self.window)
        if window > DEFAULT_SPAN - 1.0:
            raise ValueError(
                f"window must be <= {DEFAULT_SPAN - 1.0:g} (the book's runs end at {DEFAULT_SPAN:g} T_R), got {window}"
            )
        object.__setattr__(self, "recurrence", rec)
        object.__setattr__(self, "weak", weak)
        object.__setattr__(self, "window", window)

    @property
    def is_default(self) -> bool:
        return (self.recurrence, self.weak, self.window) == (RECURRENCE_THRESHOLD, WEAK_THRESHOLD, WINDOW)

    def label(self) -> str:
        return f"R ≥ {self.recurrence:g}, window ±{self.window:.0%}"


def grid_thresholds(recurrence: float, window: float = WINDOW, weak: float = WEAK_THRESHOLD) -> Thresholds:
    """:class:`Thresholds` of one column of a sensitivity grid: ``weak`` unless the recurrence threshold is at or
    below it, then 0.1 below the recurrence threshold (at R ≥ 0.5 the weak class is 0.4 ≤ R < 0.5)."""
    recurrence = check_real("recurrence", recurrence, minimum=0.0, maximum=1.0, min_inclusive=False)
    return Thresholds(
        recurrence=recurrence, weak=weak if weak < recurrence else round(recurrence - 0.1, 10), window=window
    )


def remeasured(ens: EnsembleResult, thresholds: Thresholds) -> EnsembleResult:
    """``ens`` with R, t_peak, depth and labels re-derived at ``thresholds`` (no re-simulation).

    :meth:`~fpulib.ensembles.ensemble.EnsembleResult.remeasure` does the work; a draw whose run stopped early counts as
    diverged at a wider window even if it was not labelled so at the stored one.  At the stored
    window R and depth do not change, so only the classes are re-derived from them; at the
    thresholds the ensemble was measured with, ``ens`` itself is returned.
    """
    check_ensemble(ens)
    if not isinstance(thresholds, Thresholds):
        raise ValueError(f"thresholds must be an fpulib.claims.Thresholds, got {type(thresholds).__name__}")
    th = thresholds
    if (th.recurrence, th.weak) == (RECURRENCE_THRESHOLD, WEAK_THRESHOLD) and th.window == ens.window:
        return ens
    if th.window == ens.window:  # same R and depth: only the classes move
        labels = [
            "diverged" if lab == "diverged" else classify(r, dp, recurrence=th.recurrence, weak=th.weak)
            for r, dp, lab in zip(ens.R, ens.depth, ens.labels, strict=True)
        ]
        return replace(ens, labels=np.array(labels, dtype=str))
    R, t_peak, depth, labels = ens.remeasure(recurrence=th.recurrence, weak=th.weak, window=th.window)
    return replace(ens, R=R, t_peak=t_peak, depth=depth, labels=labels.astype(str), window=th.window)
