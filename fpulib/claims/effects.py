"""The effect-size statistics and rules (issue 31): "comparable", "no more than", "smaller tolerance than" and
"differs considerably" judged by an interval of the size of a difference against a margin fixed in advance.

* :func:`~fpulib.claims.recurrence_difference` — the paired bootstrap interval of a difference of recurrence fractions
  (draw ``d`` has the same deviates in every setting of a size), judged by :func:`~fpulib.claims.equivalence` against
  :data:`~fpulib.claims.thresholds.EQUIVALENCE_MARGIN` (two one-sided tests at 0.05: a 90 % interval inside the
  margin) or, for "no more than", by its lower end (non-inferiority): C5, C5b, C8;
* :func:`~fpulib.claims.tau_ratio` — the paired bootstrap interval of τ_90(Eq. 5) / τ_90(Eq. 2), τ_90 from a logistic fit in
  ln τ (:func:`~fpulib.claims.tau_fit`): C8a here, C8b in :mod:`fpulib.claims.design`;
* ``verdict_differs`` — the fraction of draws that do not recur against
  :data:`~fpulib.claims.thresholds.CONSIDERABLE`: C2b.

The resampling is :func:`fpulib.ensembles.stats.paired_bootstrap`; the margins, confidences and resamples are
those of :mod:`fpulib.claims.thresholds`.  The shared conventions are those of :mod:`fpulib.claims.rules`.
"""

from __future__ import annotations

import numpy as np

from ..ensembles.analysis import median_R
from ..ensembles.ensemble import EnsembleResult
from ..ensembles.stats import fit_logistic, fraction_difference, level_tolerance, paired_bootstrap
from .rules import FIG3_LEVELS, TERMS, TOLERANCE_LEVELS, all_some_none
from .thresholds import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    CONSIDERABLE,
    EQUIVALENCE_CONFIDENCE,
    EQUIVALENCE_MARGIN,
    INTERVAL_CONFIDENCE,
)

__all__ = [
    "TAU_LEVEL",
    "TAU_LEVELS",
    "equivalence",
    "recurrence_difference",
    "stat_asym_comparable",
    "stat_asym_tolerance",
    "stat_comparable",
    "stat_nonlinear_not_worse",
    "tau_fit",
    "tau_ratio",
    "verdict_asym_comparable",
    "verdict_comparable",
    "verdict_differs",
    "verdict_nonlinear_not_worse",
    "verdict_tau_ratio",
]


def _pct(x: float) -> str:
    return f"{x:.0%}"


def _recurs(ens: EnsembleResult) -> np.ndarray:
    """Per draw: whether it is in the class "recurrence" (a no-exchange or diverged draw is not)."""
    return ens.labels == "recurrence"


def recurrence_difference(a: EnsembleResult, b: EnsembleResult):
    """Recurrence fraction of ``a`` minus that of ``b``, draws paired (draw ``d`` has the same deviates in both),
    with its paired bootstrap interval at EQUIVALENCE_CONFIDENCE (:func:`fpulib.ensembles.stats.fraction_difference`)."""
    return fraction_difference(
        _recurs(a),
        _recurs(b),
        n_resamples=BOOTSTRAP_RESAMPLES,
        confidence=EQUIVALENCE_CONFIDENCE,
        seed=BOOTSTRAP_SEED,
    )


def equivalence(diff) -> str:
    """A difference's interval against ±EQUIVALENCE_MARGIN: ``"equivalent"`` if it lies inside, ``"different"``
    if it lies wholly outside, ``"undecided"`` otherwise."""
    if -EQUIVALENCE_MARGIN < diff.low and diff.high < EQUIVALENCE_MARGIN:
        return "equivalent"
    if diff.low > EQUIVALENCE_MARGIN or diff.high < -EQUIVALENCE_MARGIN:
        return "different"
    return "undecided"


def _diff_text(d) -> str:
    return f"{d.estimate * 100:+.0f} pp [{d.low * 100:+.0f}, {d.high * 100:+.0f}]"


def _stat_difference(ensembles, pairs, names: str):
    """Recurrence fractions of each pair ``(level, key a, key b)`` and their paired difference a − b."""
    rows = {}
    for level, ka, kb in pairs:
        a, b = ensembles[ka], ensembles[kb]
        rows[level] = (float(_recurs(a).mean()), float(_recurs(b).mean()), recurrence_difference(a, b))
    text = (
        f"recurring {names}, difference (90 % paired bootstrap, {BOOTSTRAP_RESAMPLES} resamples; margin "
        f"±{EQUIVALENCE_MARGIN * 100:.0f} pp): "
        + "; ".join(
            f"±{level} %: {_pct(fa)} / {_pct(fb)}, {_diff_text(d)} ({equivalence(d)})"
            for level, (fa, fb, d) in rows.items()
        )
    )
    return {"rows": rows, "text": text}


def stat_comparable(ensembles):
    """Nonlinear-only vs linear-only at ±1/5/10 %: recurrence fractions and their paired difference."""
    return _stat_difference(
        ensembles, [(p, f"nonlinear {p}", f"linear {p}") for p in FIG3_LEVELS], "nonlinear / linear"
    )


def verdict_comparable(v) -> str:
    """ "Comparable" holds at a tolerance if the two recurrence fractions are equivalent: the 90 % paired
    bootstrap interval of their difference lies inside ±EQUIVALENCE_MARGIN (two one-sided tests at 0.05);
    all / some / none of the tolerances."""
    return all_some_none(equivalence(d) == "equivalent" for *_, d in v["rows"].values())


def verdict_differs(v) -> str:
    """ "Starts to differ considerably from the ideal": the ideal chain always recurs, so the effect is the fraction
    of draws that do not recur (one minus the recurrence fraction).  "agrees" if it is considerably above zero
    (the lower end of its 95 % CI above CONSIDERABLE); "partly" if only its estimate is; "disagrees" otherwise."""
    f, _lo, hi = v["recurrence"]
    if 1 - hi > CONSIDERABLE:
        return "agrees"
    return "partly" if 1 - f > CONSIDERABLE else "disagrees"


def stat_nonlinear_not_worse(inputs):
    """At ±1/5/10 %: nonlinear-only vs linear-only recurrence fractions, their paired difference, and the median R."""
    out = stat_comparable(inputs)
    meds = {p: {t: median_R(inputs[f"{t} {p}"]) for t in TERMS} for p in FIG3_LEVELS}
    out["median_R"] = meds
    out["text"] += "; median R nonlinear / linear: " + ", ".join(
        f"{m['nonlinear']:.2f} / {m['linear']:.2f}" for m in meds.values()
    )
    return out


def verdict_nonlinear_not_worse(v) -> str:
    """ "Tolerance in the nonlinear coupling does not break recurrence more severely than in the linear terms"
    (no more than) holds at a tolerance if the nonlinear-only chain is non-inferior: the lower end of the 90 %
    paired bootstrap interval of its recurrence fraction minus the linear-only one's lies above
    −EQUIVALENCE_MARGIN; all / some / none of ±1/5/10 %."""
    return all_some_none(d.low > -EQUIVALENCE_MARGIN for *_, d in v["rows"].values())


def stat_asym_comparable(inputs):
    """Eq. 5 vs Eq. 2 (both terms, N = 64) at ±0.5/1/2/5/10 %: recurrence fractions and their paired difference."""
    return _stat_difference(
        inputs, [(f"{x:g}", f"asym {x:g}", f"sym {x:g}") for x in TOLERANCE_LEVELS], "Eq. 5 / Eq. 2"
    )


def verdict_asym_comparable(v) -> str:
    """ "Comparable impact of tolerance in the two systems" holds at a tolerance if the two recurrence fractions are
    equivalent (the 90 % paired bootstrap interval of Eq. 5's minus Eq. 2's lies inside ±EQUIVALENCE_MARGIN);
    all / some / none of ±0.5/1/2/5/10 %."""
    return all_some_none(equivalence(d) == "equivalent" for *_, d in v["rows"].values())


# --------------------------------------------------------------------------- τ_90 and its ratio Eq. 5 / Eq. 2


#: The tolerances (%) at N = 64 from which C8a fits τ_90 (the design chart's, fpulib.studies.design.PERCENTS).
TAU_LEVELS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0)
#: The level of τ_90 (the tolerance at which this fraction of the draws still recurs).
TAU_LEVEL = 0.9


def tau_fit(percents, *ok):
    """Vectorised τ_q (q = TAU_LEVEL) of the logistic fit in ln τ to the recurring draws ``ok`` ``(P, ..., D)``:
    one array ``(...)`` of τ per ``ok`` (:func:`fpulib.ensembles.stats.fit_logistic`, :func:`~fpulib.ensembles.stats.level_tolerance`)."""
    x = np.log(np.asarray(percents, dtype=float))
    out = []
    for o in ok:
        o = np.asarray(o)
        k = np.moveaxis(o.sum(-1), 0, -1).astype(float)  # (..., P)
        a, b = fit_logistic(x, k, np.full(k.shape, o.shape[-1], dtype=float))
        out.append(level_tolerance(a, b, TAU_LEVEL))
    return out


def tau_ratio(percents, ok_a, ok_b):
    """τ_90 of ``ok_a`` over τ_90 of ``ok_b`` (each ``(P, D)``: recurring draws per tolerance) and each τ_90, with
    paired bootstrap intervals at INTERVAL_CONFIDENCE: the draws are resampled jointly in every cell of both
    (draw ``d`` has the same deviates at every tolerance and in both models).  Returns ``(ratio, τ_a, τ_b)``."""
    options = {"n_resamples": BOOTSTRAP_RESAMPLES, "confidence": INTERVAL_CONFIDENCE, "seed": BOOTSTRAP_SEED}

    def ratio(a, b):
        ta, tb = tau_fit(percents, a, b)
        return ta / tb

    return (
        paired_bootstrap(ratio, ok_a, ok_b, **options),
        paired_bootstrap(lambda a: tau_fit(percents, a)[0], ok_a, **options),
        paired_bootstrap(lambda b: tau_fit(percents, b)[0], ok_b, **options),
    )


def stat_asym_tolerance(inputs):
    """Eq. 5 vs Eq. 2 (both terms, N = 64): τ_90 of each from the recurring draws at ±0.1 … 10 % and the paired
    bootstrap interval of the ratio τ_90(Eq. 5) / τ_90(Eq. 2); the recurrence fractions at ±1 %."""
    ok = {c: np.array([_recurs(inputs[f"{c} {x:g}"]) for x in TAU_LEVELS]) for c in ("asym", "sym")}
    r, ta, ts = tau_ratio(TAU_LEVELS, ok["asym"], ok["sym"])
    f1 = {c: float(_recurs(inputs[f"{c} 1"]).mean()) for c in ("asym", "sym")}
    short = f"τ_90 Eq. 5 / Eq. 2 = {r.text()}"
    text = (
        f"N = 64: τ_90 = {ta.text('.2g')} % (Eq. 5), {ts.text('.2g')} % (Eq. 2); ratio {r.text()} "
        f"(90 % paired bootstrap); at ±1 % recurring {_pct(f1['asym'])} / {_pct(f1['sym'])}"
    )
    return {"ratio": r, "tau_asym": ta, "tau_sym": ts, "recurrence_1": f1, "text": text, "short": short}


def verdict_tau_ratio(v) -> str:
    """ "Breaks down for a smaller tolerance": by the ratio τ_90(Eq. 5) / τ_90(Eq. 2) and its 90 % paired bootstrap
    interval.  "agrees" if the whole interval lies below 1; "partly" if only the estimate does; "disagrees"
    otherwise."""
    r = v["ratio"]
    if r.high < 1:
        return "agrees"
    return "partly" if r.estimate < 1 else "disagrees"
