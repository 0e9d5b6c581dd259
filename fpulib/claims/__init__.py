r"""The paper's claims as data: its words, the evidence they rest on, a statistic and a verdict rule.

This is the one place where a verdict of the book lives.  Each :class:`Claim` quotes the paper
(with its section or figure), names the chapter whose verdict table shows it (``chapter``; the
table is :func:`fpulib.viz.claims.verdict_table`, shown by :func:`fpulib.viz.book.chapter_verdicts`;
chapter 06 shows them all), and names what it rests on: :class:`~fpulib.ensembles.ensemble.Setting`\ s (the book's 100-draw,
seed-0 ensembles of :func:`fpulib.ensembles.paper.paper_ensemble`, so the ledger reads the same cache as the
chapters) and/or named ``evidence`` loaders (cached fpulib computations: loop work, solver runs,
the design chart).  It carries two functions:

* ``statistic(inputs) -> dict``: numbers measured on those inputs (class fractions with 95 %
  Clopper–Pearson intervals, median R from :func:`fpulib.ensembles.analysis.median_R`, test p-values, ...)
  plus a ``"text"`` entry for the table;
* ``verdict(values) -> "agrees" | "partly" | "disagrees"``: the rule, stated in its docstring.

Where one sentence of the paper can be read two ways, or says two things, there are two named claims
(C6 / C6b, C7c / C16, C8a / C17), each with its own rule.  A claim whose ``paper`` is False is a hypothesis
the book adds (C0, C10–C12, RC1–RC8): :func:`headline` leaves it out of the count.

A :class:`Ledger` evaluates the claims at any :class:`Thresholds` (recurrence threshold on R,
weak threshold, window half-width around ``T_R``).  It re-derives R and the classes from the
stored mode-energy series with :meth:`~fpulib.ensembles.ensemble.EnsembleResult.remeasure` — no re-simulation — so the
verdicts' sensitivity to the book's measurement choices costs seconds.

Conventions of every rule (module constants, so a test can see them):

* a fraction is "strong" / "close to ideal" at :data:`~fpulib.claims.rules.STRONG` (≥ 0.9 of the draws), "little"
  at :data:`~fpulib.claims.rules.LITTLE` (≤ 0.1), a "majority" above :data:`~fpulib.claims.rules.MAJORITY` (0.5);
* a statement about the size of a difference ("comparable", "no more than", "smaller than") is judged by a
  paired bootstrap interval against a margin fixed in :mod:`~fpulib.claims.thresholds`
  (:mod:`~fpulib.claims.effects`); a few rules of the chapters still read a two-sided p-value against
  :data:`~fpulib.claims.rules.SIGNIFICANCE` (0.05);
* a median R is "close to the ideal chain" within :data:`~fpulib.claims.rules.R_CLOSE` (0.05) of the homogeneous
  chain's return :func:`fpulib.ensembles.recurrence.homogeneous_return`;
* a claim made at several tolerances or sizes "agrees" if it holds at every one, is "partly"
  right if it holds at some, and "disagrees" if it holds at none (:func:`all_some_none`).

One concept per module (the engine imports no plotting or notebook library):

* :mod:`~fpulib.claims.rules` — the conventions above, and one ``stat_*`` statistic and one
  ``verdict_*`` rule per claim of chapters 1–5 (they rest on the book's ensembles alone);
* :mod:`~fpulib.claims.effects` — the effect-size statistics and rules ("comparable", "no more than",
  "smaller tolerance than", "differs considerably"): paired bootstrap intervals against the margins of
  :mod:`~fpulib.claims.thresholds`;
* :mod:`~fpulib.claims.energy`, :mod:`~fpulib.claims.fidelity`, :mod:`~fpulib.claims.design` and
  :mod:`~fpulib.claims.recovery` — the statistics and rules of chapters 7, 8, 9 and 10, on the evidence of
  the study they check (:mod:`fpulib.studies`); the shared rules import no study;
* :mod:`~fpulib.claims.thresholds` — :class:`Thresholds` and :func:`remeasured`;
* :mod:`~fpulib.claims.claim` — :class:`Claim` and :class:`Evaluation` (one claim as data);
* :mod:`~fpulib.claims.catalogue` — :data:`~fpulib.claims.catalogue.CLAIMS`, :data:`~fpulib.claims.catalogue.MAIN_CLAIMS` and the evidence loaders;
* :mod:`~fpulib.claims.ledger` — :class:`Ledger`, which evaluates them.

Tables, figures and the threshold widget are in :mod:`fpulib.viz.claims`.  This package re-exports what a
user calls (``from fpulib import claims as C; C.Ledger``): the ledger, the claims, the thresholds, the
conventions and the statistics' helpers.  The per-claim ``stat_*`` and ``verdict_*`` functions are listed once,
in their module's ``__all__``, and reached through it (``C.rules.verdict_representative``); the catalogue
names them the same way.
"""

from .catalogue import (
    CLAIMS,
    MAIN_CLAIMS,
    RECOVERY_CLAIMS,
    REPLICATED_CLAIMS,
    design_evidence,
    ideal_evidence,
    loop_work_evidence,
    solver_evidence,
)
from .claim import (
    CHAPTERS,
    Claim,
    Evaluation,
)
from .design import (
    DESIGN_LEVEL,
    REASONABLE_TOLERANCE,
    SEGMENTS,
)
from .effects import (
    TAU_LEVEL,
    TAU_LEVELS,
    equivalence,
    recurrence_difference,
    tau_fit,
    tau_ratio,
)
from .energy import (
    DIVERGENCE_LEVELS,
    LOOP_WORK_ZERO,
    NONCONSERVATIVE,
    VARIANTS,
)
from .ledger import (
    Ledger,
    headline,
)
from .rules import (
    DECLINE_LEVELS,
    FIG3_LEVELS,
    LITTLE,
    MAJORITY,
    R_CLOSE,
    SCAN_LEVELS,
    SCAN_SIZES,
    SIGNIFICANCE,
    SIZES,
    SLIGHT_SHIFT,
    STRONG,
    TERMS,
    TOLERANCE_LEVELS,
    VERDICTS,
    all_some_none,
    high_mode_mean,
    interval_text,
    low_mode_peak,
    return_shift,
)
from .thresholds import (
    BOOTSTRAP_RESAMPLES,
    CONSIDERABLE,
    EQUIVALENCE_CONFIDENCE,
    EQUIVALENCE_MARGIN,
    INTERVAL_CONFIDENCE,
    SENSITIVITY_RECURRENCES,
    Thresholds,
    grid_thresholds,
    remeasured,
)

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "CHAPTERS",
    "CLAIMS",
    "CONSIDERABLE",
    "DECLINE_LEVELS",
    "DESIGN_LEVEL",
    "DIVERGENCE_LEVELS",
    "EQUIVALENCE_CONFIDENCE",
    "EQUIVALENCE_MARGIN",
    "FIG3_LEVELS",
    "INTERVAL_CONFIDENCE",
    "LITTLE",
    "LOOP_WORK_ZERO",
    "MAIN_CLAIMS",
    "MAJORITY",
    "NONCONSERVATIVE",
    "REASONABLE_TOLERANCE",
    "RECOVERY_CLAIMS",
    "REPLICATED_CLAIMS",
    "R_CLOSE",
    "SCAN_LEVELS",
    "SCAN_SIZES",
    "SEGMENTS",
    "SENSITIVITY_RECURRENCES",
    "SIGNIFICANCE",
    "SIZES",
    "SLIGHT_SHIFT",
    "STRONG",
    "TAU_LEVEL",
    "TAU_LEVELS",
    "TERMS",
    "TOLERANCE_LEVELS",
    "VARIANTS",
    "VERDICTS",
    "Claim",
    "Evaluation",
    "Ledger",
    "Thresholds",
    "all_some_none",
    "design_evidence",
    "equivalence",
    "grid_thresholds",
    "headline",
    "high_mode_mean",
    "ideal_evidence",
    "interval_text",
    "loop_work_evidence",
    "low_mode_peak",
    "recurrence_difference",
    "remeasured",
    "return_shift",
    "solver_evidence",
    "tau_fit",
    "tau_ratio",
]
