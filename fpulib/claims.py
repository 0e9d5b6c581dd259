r"""The paper's claims as data: its words, the evidence they rest on, a statistic and a verdict rule.

This is the one place where a verdict of the book lives.  Each :class:`Claim` quotes the paper
(with its section or figure), names the chapter whose verdict table shows it (``chapter``; the
table is :meth:`Ledger.table`, shown by :func:`fpulib.book.chapter_verdicts`; chapter 06 shows
them all), and names what it rests on: :class:`~fpulib.ensemble.Setting`\ s (the book's 100-draw,
seed-0 ensembles of :func:`fpulib.book.paper_ensemble`, so the ledger reads the same cache as the
chapters) and/or named ``evidence`` loaders (cached fpulib computations: loop work, solver runs,
the design chart).  It carries two functions:

* ``statistic(inputs) -> dict``: numbers measured on those inputs (class fractions with 95 %
  Clopper–Pearson intervals, median R from :func:`fpulib.analysis.median_R`, test p-values, ...)
  plus a ``"text"`` entry for the table;
* ``verdict(values) -> "agrees" | "partly" | "disagrees"``: the rule, stated in its docstring.

Where one sentence of the paper can be read two ways, there are two named claims (C6 / C6b,
C7c / C16, C8a / C17), each with its own rule.

A :class:`Ledger` evaluates the claims at any :class:`Thresholds` (recurrence threshold on R,
weak threshold, window half-width around ``T_R``).  It re-derives R and the classes from the
stored mode-energy series with :meth:`EnsembleResult.remeasure` — no re-simulation — so the
verdicts' sensitivity to the book's measurement choices costs seconds.

Conventions of every rule (module constants, so a test can see them):

* a fraction is "strong" / "close to ideal" at :data:`STRONG` (≥ 0.9 of the draws), "little"
  at :data:`LITTLE` (≤ 0.1), a "majority" above :data:`MAJORITY` (0.5);
* two R distributions differ when the two-sided Mann–Whitney (or Fisher) p-value is below
  :data:`SIGNIFICANCE` (0.05);
* a median R is "close to the ideal chain" within :data:`R_CLOSE` (0.05) of the homogeneous
  chain's return :func:`fpulib.recurrence.homogeneous_return`;
* a claim made at several tolerances or sizes "agrees" if it holds at every one, is "partly"
  right if it holds at some, and "disagrees" if it holds at none (:func:`all_some_none`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from itertools import pairwise

import numpy as np

from ._validate import check_real
from .analysis import check_ensemble, compare_ensembles, mann_whitney, median_R, ranked_R
from .ensemble import EnsembleResult, Setting
from .recurrence import (
    RECURRENCE_THRESHOLD,
    WEAK_THRESHOLD,
    WINDOW,
    classify,
    homogeneous_return,
)

__all__ = [
    "CHAPTERS",
    "CLAIMS",
    "LITTLE",
    "MAIN_CLAIMS",
    "MAJORITY",
    "R_CLOSE",
    "SIGNIFICANCE",
    "SLIGHT_SHIFT",
    "STRONG",
    "VERDICTS",
    "VERDICT_COLOURS",
    "Claim",
    "Evaluation",
    "Ledger",
    "Thresholds",
    "all_some_none",
    "claims_figure",
    "claims_table",
    "plot_claim_R",
    "plot_sensitivity",
    "remeasured",
    "threshold_widget",
]

STRONG = 0.9
LITTLE = 0.1
MAJORITY = 0.5
SIGNIFICANCE = 0.05
R_CLOSE = 0.05
#: a shift of the return time is "slight" if 95 % of the draws return within this fraction of T_R.
SLIGHT_SHIFT = 0.05
VERDICTS = ("agrees", "partly", "disagrees")
#: Okabe–Ito colours of the verdicts (the class colours of recurrence / weak / broken).
VERDICT_COLOURS = {"agrees": "#009E73", "partly": "#E69F00", "disagrees": "#D55E00"}


# --------------------------------------------------------------------------- thresholds


@dataclass(frozen=True)
class Thresholds:
    """Measurement choices a verdict may hinge on (defaults: the book's, :mod:`fpulib.recurrence`).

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
        window = check_real("window", self.window, minimum=0.0, maximum=0.5, min_inclusive=False)
        object.__setattr__(self, "recurrence", rec)
        object.__setattr__(self, "weak", weak)
        object.__setattr__(self, "window", window)

    @property
    def is_default(self) -> bool:
        return (self.recurrence, self.weak, self.window) == (RECURRENCE_THRESHOLD, WEAK_THRESHOLD, WINDOW)

    def label(self) -> str:
        return f"R ≥ {self.recurrence:g}, window ±{self.window:.0%}"


def remeasured(ens: EnsembleResult, thresholds: Thresholds) -> EnsembleResult:
    """``ens`` with R, t_peak, depth and labels re-derived at ``thresholds`` (no re-simulation).

    :meth:`EnsembleResult.remeasure` does the work; a draw whose run stopped early counts as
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


# --------------------------------------------------------------------------- statistic helpers


def _pct(x: float) -> str:
    return f"{x:.0%}"


def _frac(ens: EnsembleResult, *classes: str) -> tuple[float, float, float]:
    """Fraction of draws in any of ``classes`` with its 95 % Clopper–Pearson interval."""
    from .recurrence import binomial_interval

    k = int(np.isin(ens.labels, classes).sum())
    lo, hi = binomial_interval(k, ens.draws)
    return k / ens.draws, lo, hi


def _ci_text(f: tuple[float, float, float]) -> str:
    return f"{_pct(f[0])} [{_pct(f[1])}, {_pct(f[2])}]"


def all_some_none(holds) -> str:
    """``"agrees"`` if every entry holds, ``"partly"`` if some do, ``"disagrees"`` if none (or none given)."""
    holds = [bool(h) for h in holds]
    if holds and all(holds):
        return "agrees"
    return "partly" if any(holds) else "disagrees"


def _levels(ensembles: Mapping[str, EnsembleResult], prefix: str) -> list[str]:
    return [k for k in ensembles if k.startswith(prefix)]


# --------------------------------------------------------------------------- chapter 01: the ideal chain


def ideal_evidence() -> dict[str, float]:
    """The ideal chain (N = 64, α = 0.25): its return ``f(T_R)`` and ``T_R`` in periods ``T_1``."""
    from .modes import fundamental_period
    from .recurrence import recurrence_time

    return {"R": homogeneous_return(64, 0.25), "periods": recurrence_time(64, 0.25) / fundamental_period(64)}


def stat_ideal_recurs(inputs):
    """The ideal chain's return to mode 1 at T_R."""
    v = inputs["ideal"]
    return {"R": v["R"], "text": f"$E_1$ returns to {v['R']:.1%} at {v['periods']:.1f} $T_1$"}


def verdict_ideal_recurs(v) -> str:
    """ "The ideal chain of Fig. 1B shows FPUT recurrence": "agrees" if its return is a recurrence (at least the
    recurrence threshold, 0.8), "partly" if it is weak (at least 0.5), "disagrees" otherwise."""
    if v["R"] >= RECURRENCE_THRESHOLD:
        return "agrees"
    return "partly" if v["R"] >= WEAK_THRESHOLD else "disagrees"


# --------------------------------------------------------------------------- claims 1-3: tolerance levels


def stat_ideal_like(ensembles):
    """Recurrence fraction and median R of the ±0.1 % ensemble, and the ideal chain's return."""
    ens = ensembles["0.1"]
    rec = _frac(ens, "recurrence")
    ideal = homogeneous_return(ens.setting.n, ens.setting.alpha)
    med = median_R(ens)
    return {
        "recurrence": rec,
        "median_R": med,
        "ideal_R": ideal,
        "text": f"recurrence {_ci_text(rec)}; median R {med:.2f} (ideal chain {ideal:.2f})",
    }


def verdict_ideal_like(v) -> str:
    """ "agrees" if recurrence is a significant majority (CI low > MAJORITY) and the median R is within
    R_CLOSE of the ideal chain's return; "disagrees" if the CI lies below MAJORITY; else "partly"."""
    _, lo, hi = v["recurrence"]
    if hi < MAJORITY:
        return "disagrees"
    if lo > MAJORITY and abs(v["median_R"] - v["ideal_R"]) <= R_CLOSE:
        return "agrees"
    return "partly"


def stat_representative(ensembles):
    """Recurrence fraction at ±1 % (Fig. 2A is a recurrence) and the fraction with R ≥ the weak threshold."""
    ens = ensembles["1"]
    rec = _frac(ens, "recurrence")
    rw = _frac(ens, "recurrence", "weak")
    return {"recurrence": rec, "text": f"recurrence {_ci_text(rec)}; recurrence or weak {_ci_text(rw)}"}


def verdict_representative(v) -> str:
    """The paper: "more than 85 %".  "agrees" if the recurrence fraction exceeds 0.85; "partly" if it
    does not but its 95 % CI reaches 0.85 (100 draws cannot exclude it); "disagrees" if the CI lies below."""
    f, _, hi = v["recurrence"]
    if f > 0.85:
        return "agrees"
    return "partly" if hi >= 0.85 else "disagrees"


def stat_little(ensembles):
    """Recurrence fractions at ±5 % and ±10 % (both terms) and their median R."""
    keys = ("5", "10")
    recs = {k: _frac(ensembles[k], "recurrence") for k in keys}
    text = "; ".join(f"±{k} %: recurrence {_ci_text(recs[k])}, median R {median_R(ensembles[k]):.2f}" for k in keys)
    return {"recurrence": recs, "text": text}


def verdict_little(v) -> str:
    """ "Little or no recurrence" holds at a tolerance if its recurrence fraction is ≤ LITTLE;
    all / some / none of ±5 % and ±10 % (:func:`all_some_none`)."""
    return all_some_none(f[0] <= LITTLE for f in v["recurrence"].values())


# --------------------------------------------------------------------------- claims 4-6: which terms


PERCENTS = ("1", "5", "10")


def stat_partial(ensembles):
    """Linear-only at ±1/5/10 %: the recurrence and the weak ("partial recurrence") fractions."""
    rows = {p: (_frac(ensembles[p], "recurrence"), _frac(ensembles[p], "weak")) for p in PERCENTS}
    text = "; ".join(f"±{p} %: recurrence {_ci_text(r)}, weak {_ci_text(w)}" for p, (r, w) in rows.items())
    return {"fractions": rows, "text": text}


def verdict_partial(v) -> str:
    """ "No full recurrence, though some partial recurrence" holds at a tolerance if full recurrence is a
    minority (recurrence fraction < MAJORITY) while recurrence-or-weak (R ≥ weak threshold) is at least
    MAJORITY; all / some / none of ±1/5/10 %."""
    return all_some_none(r[0] < MAJORITY and r[0] + w[0] >= MAJORITY for r, w in v["fractions"].values())


def stat_comparable(ensembles):
    """Nonlinear-only vs linear-only at ±1/5/10 %: median R of each and the Mann–Whitney p-value."""
    rows = {}
    for p in PERCENTS:
        a, b = ensembles[f"nonlinear {p}"], ensembles[f"linear {p}"]
        rows[p] = (median_R(a), median_R(b), mann_whitney(a, b), _frac(a, "recurrence"), _frac(b, "recurrence"))
    text = "median R nonlinear / linear: " + "; ".join(
        f"±{p} %: {m1:.2f} / {m2:.2f} (MW p = {pv:.1g}; recurrence {_pct(r1[0])} / {_pct(r2[0])})"
        for p, (m1, m2, pv, r1, r2) in rows.items()
    )
    return {"rows": rows, "text": text}


def verdict_comparable(v) -> str:
    """ "Comparable" holds at a tolerance if the Mann–Whitney test does not tell the two R distributions
    apart (p ≥ SIGNIFICANCE); all / some / none of ±1/5/10 %."""
    return all_some_none(row[2] >= SIGNIFICANCE for row in v["rows"].values())


def stat_both_worse(ensembles):
    """Both terms vs each term alone at ±1/5/10 %: median R of the three and Mann–Whitney p-values."""
    rows = {}
    for p in PERCENTS:
        b, lin, non = (ensembles[f"{t} {p}"] for t in ("both", "linear", "nonlinear"))
        rows[p] = (median_R(b), median_R(lin), median_R(non), mann_whitney(b, lin), mann_whitney(b, non))
    text = "median R both / linear / nonlinear: " + "; ".join(
        f"±{p} %: {mb:.2f} / {ml:.2f} / {mn:.2f} (MW p vs linear {pl:.1g}, vs nonlinear {pn:.1g})"
        for p, (mb, ml, mn, pl, pn) in rows.items()
    )
    return {"rows": rows, "text": text}


def verdict_both_worse(v) -> str:
    """ "Both terms worse than either alone" holds at a tolerance if the median R with both terms is below
    that of each single-term chain and both Mann–Whitney p-values are < SIGNIFICANCE; all / some / none."""
    return all_some_none(
        mb < ml and mb < mn and pl < SIGNIFICANCE and pn < SIGNIFICANCE for mb, ml, mn, pl, pn in v["rows"].values()
    )


# --------------------------------------------------------------------------- claim 7: size


def stat_size(ensembles):
    """At ±5 %: the recurrence fraction at N = 8 and the recurrence-or-weak fraction at N = 128."""
    r8 = _frac(ensembles["N 8"], "recurrence")
    rw128 = _frac(ensembles["N 128"], "recurrence", "weak")
    text = (
        f"N = 8: recurrence {_ci_text(r8)}, median R {median_R(ensembles['N 8']):.2f}; "
        f"N = 128: recurrence or weak {_ci_text(rw128)}, median R {median_R(ensembles['N 128']):.2f}"
    )
    return {"strong_8": r8, "survive_128": rw128, "text": text}


def verdict_size(v) -> str:
    """Two halves: N = 8 "strong" if its recurrence fraction is ≥ STRONG; N = 128 "broken down completely"
    if at most LITTLE of its draws reach the weak threshold (recurrence or weak).  all / some / none."""
    return all_some_none([v["strong_8"][0] >= STRONG, v["survive_128"][0] <= LITTLE])


# --------------------------------------------------------------------------- claim 8: asymmetric breakdown


def _breakdown(ensembles, prefix: str, values) -> float:
    """The smallest level whose recurrence fraction is below MAJORITY (inf if none)."""
    for x in values:
        if _frac(ensembles[f"{prefix} {x:g}"], "recurrence")[0] < MAJORITY:
            return float(x)
    return float("inf")


def _stat_breakdown(ensembles, values, unit: str, name: str):
    rows = {}
    for x in values:
        s, a = ensembles[f"sym {x:g}"], ensembles[f"asym {x:g}"]
        rows[x] = (_frac(s, "recurrence")[0], _frac(a, "recurrence")[0], compare_ensembles(a, s).fisher)
    b_sym, b_asym = _breakdown(ensembles, "sym", values), _breakdown(ensembles, "asym", values)

    def fmt(b):
        return "none" if not np.isfinite(b) else f"{b:g}{unit}"

    text = (
        f"{name} where recurrence drops below 50 %: sym {fmt(b_sym)}, asym {fmt(b_asym)}; recurring sym / asym: "
        + "; ".join(f"{x:g}{unit}: {_pct(fs)} / {_pct(fa)} (Fisher p = {pf:.2g})" for x, (fs, fa, pf) in rows.items())
    )
    return {"breakdown_sym": b_sym, "breakdown_asym": b_asym, "rows": rows, "text": text}


TOLERANCE_LEVELS = (0.5, 1.0, 2.0, 5.0, 10.0)
SIZES = (8, 16, 32, 64, 128)


def stat_asym_tolerance(ensembles):
    """Eq. 5 vs Eq. 2 (both terms, N = 64) at ±0.5/1/2/5/10 %: recurrence fractions, Fisher p, breakdown level."""
    return _stat_breakdown(ensembles, TOLERANCE_LEVELS, " %", "tolerance")


def stat_asym_size(ensembles):
    """Eq. 5 vs Eq. 2 (both terms, ±5 %) at N = 8…128: recurrence fractions, Fisher p, breakdown size."""
    return _stat_breakdown(ensembles, SIZES, "", "N")


def verdict_breakdown(v) -> str:
    """The breakdown level is the smallest tolerance (or N) at which the recurrence fraction drops below
    MAJORITY.  "agrees" if it is smaller for the asymmetric chain; otherwise "partly" if at some level the
    asymmetric chain recurs significantly less often (lower fraction, Fisher p < SIGNIFICANCE);
    otherwise "disagrees"."""
    if v["breakdown_asym"] < v["breakdown_sym"]:
        return "agrees"
    if any(fa < fs and pf < SIGNIFICANCE for fs, fa, pf in v["rows"].values()):
        return "partly"
    return "disagrees"


# --------------------------------------------------------------------------- claim 9: asymmetric nonlinear-only


def stat_asym_nonlinear(ensembles):
    """Eq. 5, nonlinear only, at ±1/5/10 %: recurrence fraction and median R against the ideal chain's return."""
    rows = {}
    for p in PERCENTS:
        e = ensembles[p]
        rows[p] = (_frac(e, "recurrence"), median_R(e), homogeneous_return(e.setting.n, e.setting.alpha))
    ideal = next(iter(rows.values()))[2]
    text = "; ".join(f"±{p} %: recurrence {_ci_text(r)}, median R {m:.3f}" for p, (r, m, _) in rows.items())
    return {"rows": rows, "text": text + f" (ideal chain {ideal:.3f})"}


def verdict_asym_nonlinear(v) -> str:
    """ "Close to the ideal chain" holds at a tolerance if the recurrence fraction is ≥ STRONG and the median R
    is within R_CLOSE of the ideal chain's return; all / some / none of ±1/5/10 %."""
    return all_some_none(r[0] >= STRONG and abs(m - ideal) <= R_CLOSE for r, m, ideal in v["rows"].values())


# --------------------------------------------------------------------------- chapter claims beyond the headline ones


def return_shift(ens: EnsembleResult) -> np.ndarray:
    """Time of each draw's return (``t_peak``) minus the ideal chain's ``T_R``, in periods ``T_1``."""
    from .modes import fundamental_period

    return (ens.t_peak - ens.t_recurrence) / fundamental_period(ens.setting.n)


def stat_timescale(inputs):
    """±0.1 %: the 5–95 % range of the return-time shift (in T_1) and the 95th percentile of its size (in T_R)."""
    ens = inputs["0.1"]
    shift = return_shift(ens)
    lo, hi = float(np.percentile(shift, 5)), float(np.percentile(shift, 95))
    from .modes import fundamental_period

    rel = float(np.percentile(np.abs(shift), 95) * fundamental_period(ens.setting.n) / ens.t_recurrence)
    text = f"return within [{lo:.1f}, {hi:+.1f}] $T_1$ of $T_R$ in 90 % of draws ({rel:.1%} of $T_R$ in 95 %)"
    return {"shift_lo": lo, "shift_hi": hi, "shift_rel": rel, "text": text}


def verdict_timescale(v) -> str:
    """ "A slight change in the recurrence timescale": "agrees" if the return moves (the 95th percentile of
    the size of the shift is above 0) by at most SLIGHT_SHIFT of T_R; "partly" if it does not move at all;
    "disagrees" if it moves by more (or the shift is undefined)."""
    rel = v["shift_rel"]
    if not np.isfinite(rel) or rel > SLIGHT_SHIFT:
        return "disagrees"
    return "agrees" if rel > 0 else "partly"


def stat_differs(inputs):
    """±1 %: the median R against the ideal chain's return, and the weak and broken fractions."""
    ens = inputs["1"]
    med, ideal = median_R(ens), homogeneous_return(ens.setting.n, ens.setting.alpha)
    rec, weak, broken = (_frac(ens, c) for c in ("recurrence", "weak", "broken"))
    text = f"median R {med:.2f} (ideal {ideal:.2f}); weak {_ci_text(weak)}, broken {_ci_text(broken)}"
    return {"recurrence": rec, "median_R": med, "ideal_R": ideal, "text": text}


def verdict_differs(v) -> str:
    """ "Differs considerably from the ideal": "agrees" if most draws do not recur (recurrence fraction below
    MAJORITY: the typical draw differs); "partly" if most do, but the draws that do not recur are more than
    LITTLE (the upper CI end of the recurrence fraction is below 1 − LITTLE: the ensemble differs, its
    typical draw does not); "disagrees" otherwise."""
    f, _, hi = v["recurrence"]
    if f < MAJORITY:
        return "agrees"
    return "partly" if hi < 1 - LITTLE else "disagrees"


DECLINE_LEVELS = ("0.1", "1", "5", "10")


def stat_decline(inputs):
    """Median R at ±0.1/1/5/10 % (both terms) and the broken fraction at ±10 %."""
    meds = [median_R(inputs[k]) for k in DECLINE_LEVELS]
    broken = _frac(inputs["10"], "broken")
    text = f"broken {_ci_text(broken)}; median R " + " → ".join(f"{m:.2f}" for m in meds) + " from ±0.1 % to ±10 %"
    return {"median_R": meds, "broken_10": broken, "text": text}


def verdict_decline(v) -> str:
    """ "A steady decline, even more prominent at ±10 %": two halves, the median R falls at every step from
    ±0.1 % to ±10 %, and at ±10 % most draws have broken down (broken fraction above MAJORITY);
    all / some / none."""
    meds = v["median_R"]
    return all_some_none([all(b < a for a, b in pairwise(meds)), v["broken_10"][0] > MAJORITY])


def low_mode_peak(ens: EnsembleResult) -> float:
    """Median over draws of the largest share of the energy that modes 2–4 hold together at any time."""
    return float(np.median(np.nanmax(ens.energies[:, :, 1:4].sum(-1) / ens.total, axis=1)))


def high_mode_mean(ens: EnsembleResult) -> float:
    """Median over draws of the mean share of the energy in the modes above 4."""
    return float(np.median(np.nanmean(1 - ens.energies.sum(-1) / ens.total, axis=1)))


def stat_higher_modes(inputs):
    """±1 % vs ±5 %: the peak share of modes 2–4 and the mean share of the modes above 4."""
    low = {k: low_mode_peak(inputs[k]) for k in ("1", "5")}
    high = {k: high_mode_mean(inputs[k]) for k in ("1", "5")}
    text = (
        f"peak share of modes 2–4: {low['1']:.0%} (±1 %), {low['5']:.0%} (±5 %); "
        f"mean share above mode 4: {high['1']:.0%}, {high['5']:.0%}"
    )
    return {"low_peak": low, "high_mean": high, "text": text}


def verdict_higher_modes(v) -> str:
    """ "Even less energy transfer to the higher modes" at ±5 % than at ±1 %, read two ways: less in the modes
    2–4 the figures show (their peak share) and less in the modes above 4 (their mean share); all / some / none."""
    low, high = v["low_peak"], v["high_mean"]
    return all_some_none([low["5"] < low["1"], high["5"] < high["1"]])


TERMS = ("both", "linear", "nonlinear")


def stat_nonlinear_not_worse(inputs):
    """At ±1/5/10 %: the median R of each term choice, and the one with the highest."""
    meds = {p: {t: median_R(inputs[f"{t} {p}"]) for t in TERMS} for p in PERCENTS}
    text = "term choice with the highest median R: " + ", ".join(
        f"{max((m[t], t) for t in TERMS)[1]} (±{p} %)" for p, m in meds.items()
    )
    return {"median_R": meds, "text": text}


def verdict_nonlinear_not_worse(v) -> str:
    """ "Tolerance in the nonlinear coupling does not break recurrence more severely than in the linear terms"
    holds at a tolerance if the median R of the nonlinear-only chain is at least that of the linear-only
    chain; all / some / none of ±1/5/10 %."""
    return all_some_none(m["nonlinear"] >= m["linear"] for m in v["median_R"].values())


def stat_lower_modes(inputs):
    """At ±1/5/10 %: the peak share of modes 2–4 (median over draws) of each term choice."""
    low = {p: {t: low_mode_peak(inputs[f"{t} {p}"]) for t in TERMS} for p in PERCENTS}
    text = "peak share of modes 2–4, both / linear / nonlinear: " + ", ".join(
        f"{m['both']:.0%} / {m['linear']:.0%} / {m['nonlinear']:.0%} (±{p} %)" for p, m in low.items()
    )
    return {"low_peak": low, "text": text}


def verdict_lower_modes(v) -> str:
    """ "More energy transfer into the lower modes (2–4) with both terms, particularly at larger tolerance":
    the margin at a tolerance is the both-terms peak share of modes 2–4 minus the larger one-term share.
    "agrees" if the margin is positive at the largest tolerance and largest there; "partly" if it is
    positive at some tolerance; "disagrees" if at none."""
    margins = [m["both"] - max(m["linear"], m["nonlinear"]) for m in v["low_peak"].values()]
    if margins[-1] > 0 and margins[-1] == max(margins):
        return "agrees"
    return "partly" if any(x > 0 for x in margins) else "disagrees"


def stat_size_trend(inputs):
    """At ±5 %, N = 8…128: Spearman ρ between N and R over all draws, the median R and median R_0 per size."""
    from scipy.stats import spearmanr

    from .analysis import initial_share_metrics

    ens = [inputs[f"N {n}"] for n in SIZES]
    n_all = np.concatenate([np.full(e.draws, e.setting.n) for e in ens])
    rho, p = spearmanr(n_all, np.concatenate([ranked_R(e) for e in ens]))
    meds = [median_R(e) for e in ens]
    med0 = [median_R(initial_share_metrics(e)[0]) for e in ens]
    text = (
        f"Spearman ρ(R, N) = {rho:.2f} over {n_all.size} draws (p = {p:.0e}); median R "
        + " → ".join(f"{m:.2f}" for m in meds)
        + f" for N = {SIZES[0]} … {SIZES[-1]} (median $R_0$ {' → '.join(f'{m:.2f}' for m in med0)})"
    )
    return {"rho": float(rho), "p": float(p), "median_R": meds, "median_R0": med0, "text": text}


def verdict_size_trend(v) -> str:
    """ "Larger arrays experience a larger impact": two halves, R falls with N (Spearman ρ < 0 with
    p < SIGNIFICANCE) and the median R falls at every step in N; all / some / none."""
    meds = v["median_R"]
    return all_some_none([v["rho"] < 0 and v["p"] < SIGNIFICANCE, all(b < a for a, b in pairwise(meds))])


SCAN_LEVELS = (0.5, 1.0, 2.0, 5.0)
SCAN_SIZES = (8, 16, 32, 64)


def stat_size_edges(inputs):
    """Eq. 2, both terms, N = 8…64 at ±0.5/1/2/5 %: per size, the smallest tolerance whose recurrence
    fraction is below MAJORITY (its breakdown level)."""
    rec = {(n, x): _frac(inputs[f"N {n} {x:g}"], "recurrence")[0] for n in SCAN_SIZES for x in SCAN_LEVELS}
    edges = {n: _breakdown(inputs, f"N {n}", SCAN_LEVELS) for n in SCAN_SIZES}

    def edge(n):
        ok = [x for x in SCAN_LEVELS if rec[n, x] >= MAJORITY]
        bad = [x for x in SCAN_LEVELS if rec[n, x] < MAJORITY]
        if not bad:
            return f"above ±{max(ok):g} %"
        return f"between ±{max(ok):g} % and ±{min(bad):g} %" if ok else f"at or below ±{min(bad):g} %"

    text = (
        "tolerance at which the recurrence fraction drops below 1/2: "
        + "; ".join(f"N = {n}: {edge(n)}" for n in SCAN_SIZES)
        + f" (scan ±{SCAN_LEVELS[0]:g}–{SCAN_LEVELS[-1]:g} %; N = 128 not scanned)"
    )
    return {"breakdown": edges, "recurrence": rec, "text": text}


def verdict_size_edges(v) -> str:
    """ "As the size increases, the recurrence stops occurring at even smaller tolerances": the breakdown
    level (smallest scanned tolerance with recurrence below MAJORITY) of each size.  "agrees" if it never
    rises with N and is lower at the largest size than at the smallest; "partly" if it is lower at the
    largest size but rises somewhere; "disagrees" otherwise."""
    b = list(v["breakdown"].values())
    if not b[-1] < b[0]:
        return "disagrees"
    return "agrees" if all(y <= x for x, y in pairwise(b)) else "partly"


def stat_asym_comparable(inputs):
    """Eq. 5 vs Eq. 2 (both terms, N = 64) at ±0.5/1/2/5/10 %: median R of each and the Mann–Whitney p-value."""
    rows = {}
    for x in TOLERANCE_LEVELS:
        s, a = inputs[f"sym {x:g}"], inputs[f"asym {x:g}"]
        rows[x] = (median_R(s), median_R(a), compare_ensembles(a, s).mann_whitney)
    text = "median R sym / asym: " + "; ".join(
        f"±{x:g} %: {ms:.2f} / {ma:.2f} (MW p = {pv:.1g})" for x, (ms, ma, pv) in rows.items()
    )
    return {"rows": rows, "text": text}


def verdict_asym_comparable(v) -> str:
    """ "Comparable impact of tolerance in the two systems" holds at a tolerance if the Mann–Whitney test does
    not tell the two R distributions apart (p ≥ SIGNIFICANCE); all / some / none of ±0.5/1/2/5/10 %."""
    return all_some_none(row[2] >= SIGNIFICANCE for row in v["rows"].values())


# --------------------------------------------------------------------------- chapter 07: energy bookkeeping

#: The paper's five model variants, ``(terms, coupling)``, with short names (Eq. 5 linear-only is Eq. 2 linear-only).
VARIANTS = {
    ("both", "symmetric"): "Eq. 2 both terms",
    ("nonlinear", "asymmetric"): "Eq. 5 nonlinear only",
    ("linear", "symmetric"): "Eq. 2 linear only",
    ("nonlinear", "symmetric"): "Eq. 2 nonlinear only",
    ("both", "asymmetric"): "Eq. 5 both terms",
}
#: The variants without a conserved energy, and the tolerances chapter 07 scans them at.
NONCONSERVATIVE = (("linear", "symmetric"), ("nonlinear", "symmetric"), ("both", "asymmetric"))
DIVERGENCE_LEVELS = (1.0, 2.0, 3.0, 5.0, 7.0, 10.0)
#: A relative loop work (work of the forces round a closed loop / the loop's absolute work) at or below this
#: is zero to rounding: the forces have a potential.
LOOP_WORK_ZERO = 1e-9


def loop_work_evidence() -> dict[tuple[str, str], float]:
    """Relative loop work (:func:`fpulib.energy.loop_work`) of draw 0 at ±10 % of every variant."""
    from .book import BOOK_DRAWS, BOOK_SEED
    from .energy import loop_work
    from .ensemble import draw_seed

    rng = draw_seed(BOOK_SEED, BOOK_DRAWS, 0)
    return {
        v: float(loop_work(Setting(percent=10.0, terms=v[0], coupling=v[1]).chain(np.random.default_rng(rng))).relative)
        for v in VARIANTS
    }


def stat_conservative(inputs):
    """Which variants have forces with a potential: the relative loop work of each."""
    work = {v: abs(w) for v, w in inputs["loop work"].items()}
    ham = [v for v, w in work.items() if w <= LOOP_WORK_ZERO]
    non = [v for v in work if v not in ham]
    text = f"Hamiltonian: {', '.join(VARIANTS[v] for v in ham) or 'none'}"
    if ham:
        text += f" (loop work ≤ {max(work[v] for v in ham):.0e})"
    text += f"; not: {', '.join(VARIANTS[v] for v in non) or 'none'}"
    if non:
        text += f" (loop work ≥ {min(work[v] for v in non):.0e})"
    return {"hamiltonian": ham, "not_hamiltonian": non, "text": text}


def verdict_conservative(v) -> str:
    """A statement about every variant: "agrees" if each one's relative loop work is at most LOOP_WORK_ZERO
    (its forces have a potential, so it conserves an energy); "disagrees" if any one's is larger."""
    return "disagrees" if v["not_hamiltonian"] else "agrees"


def stat_bounded(inputs):
    """Diverged fraction (95 % CI) of each non-conservative variant at ±1…10 %."""
    from .energy import divergence_fraction

    div = {
        (v, x): divergence_fraction(inputs[f"{v[0]} {v[1]} {x:g}"]) for v in NONCONSERVATIVE for x in DIVERGENCE_LEVELS
    }
    clean = [x for x in DIVERGENCE_LEVELS if all(div[v, x][3] == 0 for v in NONCONSERVATIVE)]
    top = DIVERGENCE_LEVELS[-1]
    text = f"diverged before 1.5 T_R at ±{top:g} %: " + ", ".join(
        f"{VARIANTS[v]} {div[v, top][0]:.0%} [{div[v, top][1]:.0%}, {div[v, top][2]:.0%}]" for v in NONCONSERVATIVE
    )
    text += f"; none up to ±{max(clean):g} %" if clean else "; some at every tolerance"
    return {"diverged": div, "clean_levels": clean, "text": text}


def verdict_bounded(v) -> str:
    """ "The simulated arrays stay bounded" holds at a tolerance if no draw of any non-conservative variant
    diverges there; all / some / none of ±1/2/3/5/7/10 %."""
    div = v["diverged"]
    return all_some_none(all(div[u, x][3] == 0 for u in NONCONSERVATIVE) for x in DIVERGENCE_LEVELS)


def stat_growth_effect(inputs):
    """At ±5 %: Spearman ρ between R and energy growth (:func:`fpulib.energy.growth_recurrence_correlation`)."""
    from .energy import growth_recurrence_correlation

    rho = {v: growth_recurrence_correlation(inputs[f"{v[0]} {v[1]} 5"]) for v in NONCONSERVATIVE}
    text = (
        "Spearman ρ(R, energy growth) at ±5 %: "
        + ", ".join(f"{VARIANTS[v]} {rho[v][0]:+.2f}" for v in NONCONSERVATIVE)
        + " (positive: more growth, better return)"
    )
    return {"rho": rho, "text": text}


def verdict_growth_effect(v) -> str:
    """ "The loss of recurrence is an effect of the tolerance", not of the energy the variant pumps in: holds
    for a variant if R does not fall significantly with the energy growth (not both ρ < 0 and
    p < SIGNIFICANCE); all / some / none of the three non-conservative variants."""
    return all_some_none(not (rho < 0 and p < SIGNIFICANCE) for rho, p, _ in v["rho"].values())


# --------------------------------------------------------------------------- chapter 08: solver fidelity


def solver_evidence() -> dict[str, object]:
    """The ideal chain through SciPy's RK45 and LSODA at their default ``rtol`` and the DOP853 reference
    (:func:`fpulib.fidelity.cached_run`)."""
    from .fidelity import REFERENCE, cached_run

    return {
        "RK45": cached_run("RK45", rtol=1e-3),
        "LSODA": cached_run("LSODA", rtol=1e-3),
        "reference": cached_run(**REFERENCE),
    }


def stat_software(inputs):
    """R of the ideal chain (N = 64) with RK45 (ode45's method) and LSODA at default tolerances, and the reference."""
    runs = inputs["runs"]
    r = {k: float(run.metrics.R) for k, run in runs.items()}
    text = (
        f"ideal chain, N = 64: at SciPy's defaults RK45 (ode45's method) gives R = {r['RK45']:.2f} and "
        f"×{runs['RK45'].growth:.1f} energy, LSODA R = {r['LSODA']:.2f}; reference R = {r['reference']:.2f}. "
        "Two solvers at default tolerances can disagree; the paper gives no tolerances"
    )
    return {"R": r, "text": text}


def verdict_software(v) -> str:
    """ "Two solvers ensure the results are not the product of the software": a solver at its default tolerance
    reproduces the result if its R is within R_CLOSE of the reference's; "agrees" if both do, "partly" if one
    does, "disagrees" if neither."""
    r = v["R"]
    return all_some_none(abs(r[k] - r["reference"]) <= R_CLOSE for k in ("RK45", "LSODA"))


# --------------------------------------------------------------------------- chapter 09: the design chart

#: A "reasonable amount of tolerance": ±1 %, the finest of the common component grades of chapter 02 (in %).
REASONABLE_TOLERANCE = 1.0
#: τ_90 is the largest tolerance at which 90 % of builds keep R ≥ 0.8 (chapter 09).
DESIGN_LEVEL = 0.9


def design_evidence() -> dict[str, object]:
    """Chapter 09's design grids, τ_90 per size with bootstrap intervals and the τ_90 ∝ N^-q law, per coupling
    (:func:`fpulib.design.design_grid`, :func:`~fpulib.design.tolerance_levels`, :func:`~fpulib.design.scaling_law`)."""
    from .design import COUPLINGS, design_grid, scaling_law, tolerance_levels

    grids = {c: design_grid(c) for c in COUPLINGS}
    levels = {c: tolerance_levels(grids[c], DESIGN_LEVEL, RECURRENCE_THRESHOLD, n_boot=1000, seed=0) for c in COUPLINGS}
    return {"grids": grids, "levels": levels, "laws": {c: scaling_law(levels[c]) for c in COUPLINGS}}


def _tau(lv, n) -> tuple[float, float, float]:
    s = int(np.flatnonzero(lv.sizes == n)[0])
    return float(lv.tau[s]), float(lv.low[s]), float(lv.high[s])


def _tau_text(t) -> str:
    return f"{t[0]:.2g} % [{t[1]:.2g}, {t[2]:.2g}]"


def stat_small_arrays(inputs):
    """τ_90 of Eq. 2 at N = 8 and 16 with its 90 % bootstrap interval."""
    lv = inputs["design"]["levels"]["symmetric"]
    tau = {n: _tau(lv, n) for n in (8, 16)}
    text = f"τ_90 (Eq. 2) = {_tau_text(tau[8])} at N = 8 and {_tau_text(tau[16])} at N = 16 (90 % bootstrap)"
    return {"tau": tau, "text": text}


def verdict_small_arrays(v) -> str:
    """ "Small arrays retain recurrence for some reasonable amount of tolerance": at the smallest size τ_90 is
    compared with REASONABLE_TOLERANCE (%).  "agrees" if its whole bootstrap interval lies at or above it;
    "partly" if only the estimate does; "disagrees" otherwise."""
    tau, low, _ = next(iter(v["tau"].values()))
    if low >= REASONABLE_TOLERANCE:
        return "agrees"
    return "partly" if tau >= REASONABLE_TOLERANCE else "disagrees"


def stat_large_arrays(inputs):
    """Eq. 2, N = 128: τ_90 and the recurrence fractions at the two smallest tolerances of the grid."""
    d = inputs["design"]
    grid, lv = d["grids"]["symmetric"], d["levels"]["symmetric"]
    k, n = grid.counts(RECURRENCE_THRESHOLD)
    rec = {}
    for x in (0.1, 0.25):
        s, j = grid.index(128, x)
        rec[x] = float(k[s, j] / n[s, j])
    tau = _tau(lv, 128)
    from .design import DRAWS_128

    text = (
        f"τ_90 (Eq. 2) = {_tau_text(tau)} at N = 128 ({DRAWS_128} draws per cell); recurrence at ±0.1 % in "
        f"{rec[0.1]:.0%}, at ±0.25 % in {rec[0.25]:.0%}: it takes small tolerances, but some chance remains"
        if rec[0.1] > LITTLE
        else f"τ_90 (Eq. 2) = {_tau_text(tau)} at N = 128; recurrence at ±0.1 % in {rec[0.1]:.0%}"
    )
    return {"tau": tau, "recurrence": rec, "text": text}


def verdict_large_arrays(v) -> str:
    """ "In large arrays even very small tolerances will surely eliminate any chance of recurrence" (N = 128):
    "agrees" if at most LITTLE of the draws recur at the smallest tolerance, ±0.1 %; "partly" if more do
    but τ_90 is below REASONABLE_TOLERANCE (recurrence needs components finer than common ones);
    "disagrees" otherwise."""
    if v["recurrence"][0.1] <= LITTLE:
        return "agrees"
    return "partly" if v["tau"][0] < REASONABLE_TOLERANCE else "disagrees"


def stat_scaling(inputs):
    """The exponent q of τ_90 ∝ N^-q with its bootstrap interval, Eq. 2 and Eq. 5."""
    law = inputs["design"]["laws"]
    text = (
        f"τ_90 ∝ N^-q with q = {law['symmetric']['q']:.2f} [{law['symmetric']['q_low']:.2f}, "
        f"{law['symmetric']['q_high']:.2f}] (Eq. 2), {law['asymmetric']['q']:.2f} "
        f"[{law['asymmetric']['q_low']:.2f}, {law['asymmetric']['q_high']:.2f}] (Eq. 5)"
    )
    return {"q": {c: (law[c]["q"], law[c]["q_low"], law[c]["q_high"]) for c in law}, "text": text}


def verdict_scaling(v) -> str:
    """ "Recurrence stops at even smaller tolerances as the size increases" holds for a coupling if the whole
    bootstrap interval of q in τ_90 ∝ N^-q lies above 0; all / some / none of Eq. 2 and Eq. 5."""
    return all_some_none(low > 0 for _, low, _ in v["q"].values())


def stat_asym_tau(inputs):
    """τ_90 of Eq. 5 and Eq. 2 per size, and the bootstrap share of replicates in which Eq. 5's is smaller."""
    lv = inputs["design"]["levels"]
    sym, asym = lv["symmetric"], lv["asymmetric"]
    share = np.nanmean(asym.boot_tau / sym.boot_tau < 1, axis=0)
    rows = {int(n): (_tau(asym, n), _tau(sym, n), float(share[s])) for s, n in enumerate(sym.sizes)}
    text = "τ_90 Eq. 5 / Eq. 2 by N: " + ", ".join(
        f"N = {n}: {_tau_text(a)} vs {_tau_text(b)}" for n, (a, b, _) in rows.items()
    )
    return {"rows": rows, "text": text}


def verdict_asym_tau(v) -> str:
    """ "The asymmetric system breaks down for a smaller tolerance" by τ_90: "agrees" if at every size Eq. 5's
    τ_90 is smaller in at least 1 − SIGNIFICANCE of the bootstrap replicates; "partly" if its estimate is
    smaller at some size; "disagrees" if at none."""
    rows = v["rows"].values()
    if all(share >= 1 - SIGNIFICANCE for _, _, share in rows):
        return "agrees"
    return "partly" if any(a[0] < b[0] for a, b, _ in rows) else "disagrees"


def _mode_settings():
    from .design import sensitivity_settings

    return tuple(
        (f"mode {s.mode}", s) for family, _, s in sensitivity_settings() if family == "mode" and s.percent == 5.0
    )


def stat_other_starts(inputs):
    """N = 32, ±5 %: the recurrence fraction from modes 1, 2 and 3 (:func:`fpulib.design.recurrence_summary`)."""
    from .design import recurrence_summary

    rec = {m: recurrence_summary(inputs[f"mode {m}"]) for m in (1, 2, 3)}
    p = {m: compare_ensembles(inputs[f"mode {m}"], inputs["mode 1"], paired=False).fisher for m in (2, 3)}
    text = (
        f"N = 32, ±5 %: recurrence {rec[1][0]:.0%} (mode 1), {rec[2][0]:.0%} (mode 2), {rec[3][0]:.0%} (mode 3); "
        "other starts are affected less here (one size, two tolerances)"
        if all(rec[m][0] > rec[1][0] for m in (2, 3))
        else f"N = 32, ±5 %: recurrence {rec[1][0]:.0%} (mode 1), {rec[2][0]:.0%} (mode 2), {rec[3][0]:.0%} (mode 3)"
    )
    return {"recurrence": {m: r[0] for m, r in rec.items()}, "fisher": p, "text": text}


def verdict_other_starts(v) -> str:
    """ "Other scenarios will not be affected only minimally": "disagrees" if every other start (mode 2, 3)
    recurs significantly more often than mode 1 (Fisher p < SIGNIFICANCE); "agrees" if none recurs more
    often; "partly" otherwise."""
    rec, p = v["recurrence"], v["fisher"]
    if all(rec[m] > rec[1] and p[m] < SIGNIFICANCE for m in (2, 3)):
        return "disagrees"
    return "agrees" if all(rec[m] <= rec[1] for m in (2, 3)) else "partly"


# --------------------------------------------------------------------------- the ledger


#: The chapters whose verdict tables are views of the ledger (:meth:`Ledger.table`).
CHAPTERS = ("01", "02", "03", "04", "05", "07", "08", "09")


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: its words, where they are, the evidence behind it, a statistic and a verdict rule.

    The statistic reads a mapping of named inputs: one :class:`~fpulib.ensemble.EnsembleResult` per
    ``settings`` key (measured at the ledger's :class:`Thresholds`) and one value per ``evidence`` name,
    ``loader()`` called once per ledger (a cached fpulib computation, not re-measured at other thresholds).
    ``chapter`` is the chapter whose verdict table shows the claim (:data:`CHAPTERS`).
    """

    id: str
    claim: str  # a short paraphrase for the table
    quote: str  # the paper's words, verbatim
    source: str  # section / figure
    settings: tuple[tuple[str, Setting], ...]  # (key, setting) pairs the statistic reads
    statistic: Callable[[Mapping[str, object]], dict]
    verdict: Callable[[dict], str]
    chapter: str = ""
    evidence: tuple[tuple[str, Callable[[], object]], ...] = ()

    def __post_init__(self):
        if self.chapter not in CHAPTERS:
            raise ValueError(f"chapter of claim {self.id!r} must be one of {CHAPTERS}, got {self.chapter!r}")
        if not self.settings and not self.evidence:
            raise ValueError(f"claim {self.id!r} needs settings or evidence to rest on")

    @property
    def inputs(self) -> list[str]:
        """The names the statistic reads: the settings' keys, then the evidence names."""
        return [k for k, _ in self.settings] + [k for k, _ in self.evidence]

    @property
    def rule(self) -> str:
        """The verdict rule in words (the verdict function's docstring)."""
        text = " ".join((self.verdict.__doc__ or "").split())
        text = text.replace(" (:func:`all_some_none`)", "")
        for name, value in (
            ("SLIGHT_SHIFT", SLIGHT_SHIFT),
            ("REASONABLE_TOLERANCE", REASONABLE_TOLERANCE),
            ("LOOP_WORK_ZERO", LOOP_WORK_ZERO),
            ("STRONG", STRONG),
            ("LITTLE", LITTLE),
            ("MAJORITY", MAJORITY),
            ("SIGNIFICANCE", SIGNIFICANCE),
            ("R_CLOSE", R_CLOSE),
        ):
            text = text.replace(name, f"{value:g}")
        return text

    def evaluate(self, inputs: Mapping[str, object]) -> Evaluation:
        """Statistic and verdict on given inputs (measured ensembles and evidence), keyed as in :attr:`inputs`."""
        missing = [k for k in self.inputs if k not in inputs]
        if missing:
            raise ValueError(f"inputs must contain the keys {self.inputs}; missing {missing}")
        values = self.statistic(inputs)
        verdict = self.verdict(values)
        if verdict not in VERDICTS:
            raise ValueError(f"verdict rule of claim {self.id!r} returned {verdict!r}, not one of {VERDICTS}")
        return Evaluation(self, values, values["text"], verdict)


@dataclass(frozen=True)
class Evaluation:
    claim: Claim
    values: dict
    text: str
    verdict: str


def _s(**fields) -> Setting:
    return Setting(**fields)


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "C0",
        "(Implicit) Fig. 1B: the 64-oscillator chain with α = 0.25 shows FPUT recurrence",
        "In Fig. 1B, we show the first four energy modes for a 1D array of $N = 64$ oscillators with a nonlinear "
        "coupling strength $\\alpha$ of 0.25, which is similar to the original report from FPUT.",
        "Introduction; Fig. 1B",
        (),
        stat_ideal_recurs,
        verdict_ideal_recurs,
        chapter="01",
        evidence=(("ideal", ideal_evidence),),
    ),
    Claim(
        "C1",
        "±0.1 %: hard to tell from the ideal chain",
        "With a tolerance of ±0.1%, we observe that the FPUT system in Eqn. 2 usually exhibits a similar "
        "recurrence to that of the ideal system in Eqn. 1",
        "Effect of tolerance on recurrence; Fig. S1",
        (("0.1", _s(percent=0.1)),),
        stat_ideal_like,
        verdict_ideal_like,
        chapter="02",
    ),
    Claim(
        "C1b",
        "±0.1 %: a slight change in the recurrence timescale",
        "the addition of tolerance does introduce a slight change in the recurrence timescale",
        "Effect of tolerance on recurrence; Fig. S1",
        (("0.1", _s(percent=0.1)),),
        stat_timescale,
        verdict_timescale,
        chapter="02",
    ),
    Claim(
        "C2",
        "±1 %: Fig. 2A (a recurrence) is representative of more than 85 % of the draws",
        "we note that Fig. 2A is representative of the response in more than 85% of the cases",
        "Method; Fig. 2",
        (("1", _s(percent=1.0)),),
        stat_representative,
        verdict_representative,
        chapter="02",
    ),
    Claim(
        "C2b",
        "±1 %: recurrence differs considerably from the ideal chain",
        "On increasing the tolerance to ±1%, the recurrence phenomenon starts to differ considerably from the "
        "ideal scenario of homogeneous system components",
        "Effect of tolerance on recurrence; Fig. 3A",
        (("1", _s(percent=1.0)),),
        stat_differs,
        verdict_differs,
        chapter="02",
    ),
    Claim(
        "C3",
        "±5 % and ±10 %: little or no recurrence",
        "Increasing the tolerance further to ±5% (see Fig. 3B), we see ... very little recurrence of energy "
        "appears to be taking place. At ±10% (see Fig. 3C), this steady decline in the quality of the "
        "recurrence is even more prominent.",
        "Effect of tolerance on recurrence; Fig. 3B, 3C",
        (("5", _s(percent=5.0)), ("10", _s(percent=10.0))),
        stat_little,
        verdict_little,
        chapter="02",
    ),
    Claim(
        "C3b",
        "±0.1 % to ±10 %: a steady decline of the recurrence, most prominent at ±10 %",
        "At ±10% (see Fig. 3C), this steady decline in the quality of the recurrence is even more prominent.",
        "Effect of tolerance on recurrence; Fig. 3C",
        tuple((k, _s(percent=float(k))) for k in DECLINE_LEVELS),
        stat_decline,
        verdict_decline,
        chapter="02",
    ),
    Claim(
        "C3c",
        "±5 %: even less energy transfer to the higher modes than at ±1 %",
        "Increasing the tolerance further to ±5% (see Fig. 3B), we see even less energy transfer to the higher modes",
        "Effect of tolerance on recurrence; Fig. 3B",
        (("1", _s(percent=1.0)), ("5", _s(percent=5.0))),
        stat_higher_modes,
        verdict_higher_modes,
        chapter="02",
    ),
    Claim(
        "C4",
        "Linear terms only: no full recurrence, but partial recurrence",
        "One can observe that the system is not exhibiting full recurrence, though some partial recurrence "
        "does seem to be occurring.",
        "Linear versus nonlinear terms; Fig. 3D–F",
        tuple((p, _s(percent=float(p), terms="linear")) for p in PERCENTS),
        stat_partial,
        verdict_partial,
        chapter="03",
    ),
    Claim(
        "C5",
        "Nonlinear terms only: comparable to linear terms only",
        "incorporating tolerance in only the nonlinear terms has, for a fixed amount of tolerance, a "
        "comparable effect to incorporating it in only linear terms",
        "Linear versus nonlinear terms; Fig. 3G–I",
        tuple((f"{t} {p}", _s(percent=float(p), terms=t)) for t in ("nonlinear", "linear") for p in PERCENTS),
        stat_comparable,
        verdict_comparable,
        chapter="03",
    ),
    Claim(
        "C5b",
        "Nonlinear terms only: recurrence breaks down no more than with linear terms only (median R)",
        "our initial expectation was that any tolerance in nonlinear coupling parameters should lead to a more "
        "severe breakdown of recurrence than incorporating tolerance in the linear parts. However, our "
        "observations suggest that this is not the case.",
        "Linear versus nonlinear terms",
        tuple((f"{t} {p}", _s(percent=float(p), terms=t)) for t in TERMS for p in PERCENTS),
        stat_nonlinear_not_worse,
        verdict_nonlinear_not_worse,
        chapter="03",
    ),
    Claim(
        "C6",
        "Both terms: lower R than either term alone (how much energy comes back)",
        "When we incorporate tolerance in both the linear and nonlinear terms ..., we observe more energy "
        "transfer into the lower modes than in the above two scenarios ... This is particularly evident at "
        "larger tolerance values.",
        "Linear versus nonlinear terms; Fig. 3A–C vs 3D–I",
        tuple((f"{t} {p}", _s(percent=float(p), terms=t)) for t in ("both", "linear", "nonlinear") for p in PERCENTS),
        stat_both_worse,
        verdict_both_worse,
        chapter="03",
    ),
    Claim(
        "C6b",
        "Both terms: more energy into modes 2–4 than either term alone, most at larger tolerance (where the energy goes)",
        "When we incorporate tolerance in both the linear and nonlinear terms ..., we observe more energy "
        "transfer into the lower modes than in the above two scenarios ... This is particularly evident at "
        "larger tolerance values.",
        "Linear versus nonlinear terms; Fig. 3A–C vs 3D–I",
        tuple((f"{t} {p}", _s(percent=float(p), terms=t)) for t in TERMS for p in PERCENTS),
        stat_lower_modes,
        verdict_lower_modes,
        chapter="03",
    ),
    Claim(
        "C7",
        "±5 %: strong recurrence at N = 8, broken down completely at N = 128",
        "One can see clearly that recurrence is strong with only 8 oscillators (see Fig. 4A), whereas "
        "recurrence has broken down completely when there are 128 oscillators (see Fig. 4E).",
        "Different numbers of oscillators; Fig. 4",
        (("N 8", _s(n=8, percent=5.0)), ("N 128", _s(n=128, percent=5.0))),
        stat_size,
        verdict_size,
        chapter="04",
    ),
    Claim(
        "C7b",
        "±5 %: the larger the array, the larger the impact of tolerance (R against N)",
        "1D arrays with a larger number of oscillators experience a larger impact from incorporating tolerances",
        "Different numbers of oscillators; Fig. 4",
        tuple((f"N {n}", _s(n=n, percent=5.0)) for n in SIZES),
        stat_size_trend,
        verdict_size_trend,
        chapter="04",
    ),
    Claim(
        "C7c",
        "Larger arrays lose recurrence at smaller tolerances",
        "As the size increasers, the recurrence stops occurring at even smaller tolerances",
        "Different numbers of oscillators",
        tuple((f"N {n} {x:g}", _s(n=n, percent=x)) for n in SCAN_SIZES for x in SCAN_LEVELS),
        stat_size_edges,
        verdict_size_edges,
        chapter="04",
    ),
    Claim(
        "C8",
        "Both terms: the impact of tolerance is comparable in Eq. 5 and Eq. 2 (R distributions)",
        "we observe that the impact of tolerance is comparable in the two systems when we incorporate "
        "tolerance in both the linear and nonlinear terms",
        "Asymmetric coupling; Fig. 5A–C",
        tuple(
            (f"{c} {p:g}", _s(percent=p, coupling=coupling))
            for p in TOLERANCE_LEVELS
            for c, coupling in (("sym", "symmetric"), ("asym", "asymmetric"))
        ),
        stat_asym_comparable,
        verdict_asym_comparable,
        chapter="05",
    ),
    Claim(
        "C8a",
        "Eq. 5 (both terms): breaks down at a smaller tolerance than Eq. 2",
        "recurrence in the asymmetric FPUT system breaks down for a smaller tolerance than it does in the "
        "symmetric FPUT system",
        "Asymmetric coupling; Fig. 5",
        tuple(
            (f"{c} {p:g}", _s(percent=p, coupling=coupling))
            for p in TOLERANCE_LEVELS
            for c, coupling in (("sym", "symmetric"), ("asym", "asymmetric"))
        ),
        stat_asym_tolerance,
        verdict_breakdown,
        chapter="05",
    ),
    Claim(
        "C8b",
        "Eq. 5 (both terms): breaks down at a smaller N than Eq. 2",
        "as we increase the number of oscillators in a system, we observe that recurrence breaks down for a "
        "smaller number of oscillators in the asymmetric FPUT system than in the symmetric system",
        "Asymmetric coupling; Fig. 6",
        tuple(
            (f"{c} {n}", _s(n=n, percent=5.0, coupling=coupling))
            for n in SIZES
            for c, coupling in (("sym", "symmetric"), ("asym", "asymmetric"))
        ),
        stat_asym_size,
        verdict_breakdown,
        chapter="05",
    ),
    Claim(
        "C9",
        "Eq. 5, nonlinear terms only: close to the ideal chain",
        "incorporating tolerance in only the nonlinear terms in the asymmetric FPUT system seems to have "
        "significantly less impact than we expected, as we observe recurrence that is close to that of an "
        "ideal asymmetric system",
        "Asymmetric coupling; Fig. 5G–I",
        tuple((p, _s(percent=float(p), terms="nonlinear", coupling="asymmetric")) for p in PERCENTS),
        stat_asym_nonlinear,
        verdict_asym_nonlinear,
        chapter="05",
    ),
    Claim(
        "C10",
        "(Implicit) every variant of the model is an FPUT array, i.e. conserves an energy",
        "We focus on a 1D FPUT-$\\alpha$ array with an initial condition in which all of the energy is in the first mode.",
        "Method; Eq. 2 and Eq. 5",
        (),
        stat_conservative,
        verdict_conservative,
        chapter="07",
        evidence=(("loop work", loop_work_evidence),),
    ),
    Claim(
        "C11",
        "(Implicit) the simulated one-term and Eq. 5 arrays stay bounded",
        "We show our results of incorporating tolerance only in the linear parts of an FPUT-$\\alpha$ array in "
        "Figs. 3D–F.",
        "Linear versus nonlinear terms; Figs. 3D–I, 5",
        tuple(
            (f"{v[0]} {v[1]} {x:g}", _s(percent=x, terms=v[0], coupling=v[1]))
            for v in NONCONSERVATIVE
            for x in DIVERGENCE_LEVELS
        ),
        stat_bounded,
        verdict_bounded,
        chapter="07",
    ),
    Claim(
        "C12",
        "(Implicit) the loss of recurrence in the one-term and Eq. 5 variants is an effect of the tolerance",
        "To identify whether tolerances in the linear or nonlinear terms contribute more to the breakdown of "
        "recurrence, we independently apply tolerances to the linear and nonlinear terms.",
        "Linear versus nonlinear terms; Fig. 3D–I",
        tuple((f"{v[0]} {v[1]} 5", _s(percent=5.0, terms=v[0], coupling=v[1])) for v in NONCONSERVATIVE),
        stat_growth_effect,
        verdict_growth_effect,
        chapter="07",
    ),
    Claim(
        "C13",
        "Two ODE solvers ensure that the results are not the product of the software",
        "To ensure that our results are not the product of the chosen software, we use both MATLAB (with a "
        "standard Runge–Kutta algorithm in its ODE45 solver) and Python (with the SCIPY ODE solver that implements "
        "a standard LSODA algorithm).",
        "Method",
        (),
        stat_software,
        verdict_software,
        chapter="08",
        evidence=(("runs", solver_evidence),),
    ),
    Claim(
        "C14",
        "By reducing the number of oscillators, one retains recurrence for a reasonable tolerance (τ_90)",
        "by reducing the number of oscillators in an FPUT system, one retains recurrence for some reasonable "
        "amount of tolerance before it breaks down",
        "Conclusions",
        (),
        stat_small_arrays,
        verdict_small_arrays,
        chapter="09",
        evidence=(("design", design_evidence),),
    ),
    Claim(
        "C15",
        "In large arrays even very small tolerances eliminate any chance of recurrence (N = 128)",
        "In large arrays of oscillators, even very small tolerances will surely eliminate any chance of seeing "
        "recurrence in practice.",
        "Conclusions",
        (),
        stat_large_arrays,
        verdict_large_arrays,
        chapter="09",
        evidence=(("design", design_evidence),),
    ),
    Claim(
        "C16",
        "Larger arrays lose recurrence at smaller tolerances (τ_90 scaling law; C7c: tolerance scan)",
        "As the size increasers, the recurrence stops occurring at even smaller tolerances",
        "Different numbers of oscillators; design chart",
        (),
        stat_scaling,
        verdict_scaling,
        chapter="09",
        evidence=(("design", design_evidence),),
    ),
    Claim(
        "C17",
        "Eq. 5 breaks down at a smaller tolerance than Eq. 2 (τ_90 per size; C8a: recurrence fraction at N = 64)",
        "recurrence in the asymmetric FPUT system breaks down for a smaller tolerance than it does in the "
        "symmetric FPUT system",
        "Asymmetric coupling; design chart",
        (),
        stat_asym_tau,
        verdict_asym_tau,
        chapter="09",
        evidence=(("design", design_evidence),),
    ),
    Claim(
        "C18",
        "Other initial conditions will not be affected only minimally (modes 2 and 3, N = 32)",
        "it would be unreasonable to assume that other scenarios will be affected only minimally",
        "Conclusions",
        _mode_settings(),
        stat_other_starts,
        verdict_other_starts,
        chapter="09",
    ),
)

#: The claims the ledger began with, one per headline statement of the paper's results sections: chapter 06
#: plots their R distributions and studies their sensitivity to the thresholds.  The other claims are the
#: chapters' further readings of the same paragraphs.
MAIN_CLAIMS = ("C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8a", "C8b", "C9")


class Ledger:
    """Evaluate claims on the book's ensembles at any :class:`Thresholds`.

    ``loader(setting) -> EnsembleResult`` defaults to :func:`fpulib.book.paper_ensemble` (the
    cache the chapters fill); tests pass their own.  With the default loader, R re-measured in
    another window goes through :func:`fpulib.cache.cached_arrays` (``cache=True``), so a rebuild
    costs no re-measurement; a threshold-only change just re-classifies the stored R.  Everything
    is also kept in memory, so a slider that revisits a threshold costs nothing.
    """

    def __init__(self, claims=CLAIMS, loader=None, *, cache: bool | None = None):
        self.claims = tuple(claims)
        if not self.claims or not all(isinstance(c, Claim) for c in self.claims):
            raise ValueError("claims must be a non-empty sequence of fpulib.claims.Claim")
        if cache is None:
            cache = loader is None
        if loader is None:
            from .book import paper_ensemble

            loader = paper_ensemble
        self._loader = loader
        self._cache = bool(cache)
        self._raw: dict[Setting, EnsembleResult] = {}
        self._windowed: dict[tuple[Setting, float], EnsembleResult] = {}
        self._measured: dict[tuple[Setting, Thresholds], EnsembleResult] = {}
        self._evidence: dict[tuple[str, Callable], object] = {}

    def subset(self, claim_ids) -> Ledger:
        """A ledger of the claims ``claim_ids`` (in that order) sharing this one's loader and memory."""
        sub = Ledger([self.claim(i) for i in claim_ids], self._loader, cache=self._cache)
        sub._raw, sub._windowed, sub._measured, sub._evidence = (
            self._raw,
            self._windowed,
            self._measured,
            self._evidence,
        )
        return sub

    def chapter(self, chapter: str) -> list[Claim]:
        """The claims whose verdicts chapter ``chapter`` ("02" … "09") shows, in ledger order."""
        if chapter not in CHAPTERS:
            raise ValueError(f"chapter must be one of {CHAPTERS}, got {chapter!r}")
        return [c for c in self.claims if c.chapter == chapter]

    def _at_window(self, setting: Setting, window: float) -> EnsembleResult:
        if setting not in self._raw:
            self._raw[setting] = self._loader(setting)
        raw = self._raw[setting]
        if window == raw.window:
            return raw
        key = (setting, window)
        if key not in self._windowed:
            if self._cache:
                from .cache import cached_arrays

                def compute():
                    e = remeasured(raw, Thresholds(window=window))
                    return {"R": e.R, "t_peak": e.t_peak, "depth": e.depth, "labels": e.labels.astype("U16")}

                params = {"setting": setting.as_dict(), "draws": raw.draws, "seed": raw.seed, "window": window}
                arr = cached_arrays("claims_window", params, compute, modules=("claims.py", "book.py"))
                ens = replace(
                    raw,
                    R=arr["R"],
                    t_peak=arr["t_peak"],
                    depth=arr["depth"],
                    labels=arr["labels"].astype(str),
                    window=window,
                )
            else:
                ens = remeasured(raw, Thresholds(window=window))
            self._windowed[key] = ens
        return self._windowed[key]

    def claim(self, claim_id: str) -> Claim:
        for c in self.claims:
            if c.id == claim_id:
                return c
        raise ValueError(f"claim_id must be one of {[c.id for c in self.claims]}, got {claim_id!r}")

    @property
    def settings(self) -> list[Setting]:
        """Every distinct setting the claims rest on, in order of first use."""
        return list(dict.fromkeys(s for c in self.claims for _, s in c.settings))

    def ensemble(self, setting: Setting, thresholds: Thresholds | None = None) -> EnsembleResult:
        """The ensemble of ``setting`` measured at ``thresholds`` (default: the book's)."""
        thresholds = Thresholds() if thresholds is None else thresholds
        key = (setting, thresholds)
        if key not in self._measured:
            self._measured[key] = remeasured(self._at_window(setting, thresholds.window), thresholds)
        return self._measured[key]

    def ensembles(self, claim: Claim, thresholds: Thresholds | None = None) -> dict[str, EnsembleResult]:
        return {k: self.ensemble(s, thresholds) for k, s in claim.settings}

    def evidence(self, claim: Claim) -> dict[str, object]:
        """The claim's evidence by name, each ``loader()`` called once per ledger (thresholds do not apply)."""
        out = {}
        for name, loader in claim.evidence:
            if (name, loader) not in self._evidence:
                self._evidence[name, loader] = loader()
            out[name] = self._evidence[name, loader]
        return out

    def evaluate(self, claim: Claim | str, thresholds: Thresholds | None = None, **fields) -> Evaluation:
        """One claim's statistic and verdict; ``fields`` (recurrence, weak, window) build the :class:`Thresholds`."""
        if fields:
            if thresholds is not None:
                raise ValueError("give either thresholds or its fields, not both")
            thresholds = Thresholds(**fields)
        claim = self.claim(claim) if isinstance(claim, str) else claim
        return claim.evaluate(self.ensembles(claim, thresholds) | self.evidence(claim))

    def evaluate_all(self, thresholds: Thresholds | None = None, **fields) -> list[Evaluation]:
        if fields:
            if thresholds is not None:
                raise ValueError("give either thresholds or its fields, not both")
            thresholds = Thresholds(**fields)
        return [self.evaluate(c, thresholds) for c in self.claims]

    def verdict(self, claim_id: str) -> str:
        """The verdict of one claim at the book's thresholds (for prose: ``glue(f"{id}_verdict", ...)``)."""
        return self.evaluate(claim_id).verdict

    def table(self, chapter: str | None = None, *, quotes: bool = True) -> str:
        """Markdown verdict table (:func:`claims_table`) of one chapter's claims, or of all (``chapter=None``)."""
        claims = self.claims if chapter is None else self.chapter(chapter)
        return claims_table([self.evaluate(c) for c in claims], quotes=quotes)

    def sensitivity(self, recurrences=(0.7, 0.8, 0.9), windows=(0.15, 0.25, 0.35), weak: float = WEAK_THRESHOLD):
        """Verdict of every claim on the grid ``recurrences × windows``.

        Returns ``(columns, verdicts)``: ``columns`` the :class:`Thresholds` (windows vary fastest),
        ``verdicts`` a ``(claims, columns)`` array of verdict strings.
        """
        columns = [Thresholds(recurrence=r, weak=weak, window=w) for r in recurrences for w in windows]
        if not columns:
            raise ValueError("recurrences and windows must each give at least one value")
        verdicts = np.array([[e.verdict for e in self.evaluate_all(t)] for t in columns], dtype="U9").T
        return columns, verdicts


# --------------------------------------------------------------------------- presentation


def claims_table(evaluations, *, quotes: bool = True) -> str:
    """Markdown table (claim, the paper's words, our statistic, verdict) of :meth:`Ledger.evaluate_all`."""
    head = "| | Claim | Paper's words | Our statistic (ensembles: 100 draws, 95 % CI) | Verdict |"
    if not quotes:
        head = "| | Claim | Our statistic (ensembles: 100 draws, 95 % CI) | Verdict |"
    lines = [head, "|---" * head.count(" |") + "|"]
    for e in evaluations:
        c = e.claim
        words = f"“{c.quote}” ({c.source})"
        cells = [c.id, c.claim, *([words] if quotes else []), e.text, f"**{e.verdict}**"]
        lines.append("| " + " | ".join(x.replace("|", "/") for x in cells) + " |")
    return "\n".join(lines)


def plot_claim_R(ax, ensembles, labels, thresholds: Thresholds | None = None, *, title: str | None = None):
    """R of every draw of each ensemble (one column each), coloured by class; diverged draws as × below 0."""
    from .plot import CLASS_COLOURS

    thresholds = Thresholds() if thresholds is None else thresholds
    rng = np.random.default_rng(0)  # horizontal jitter only; fixed so the figure is reproducible
    ensembles = list(ensembles)
    for i, e in enumerate(ensembles):
        x = i + rng.uniform(-0.25, 0.25, e.draws)
        r = np.where(np.isfinite(e.R), e.R, -0.08)
        for c, colour in CLASS_COLOURS.items():
            m = e.labels == c
            if m.any():
                ax.scatter(
                    x[m],
                    r[m],
                    s=5,
                    color=colour,
                    marker="x" if c == "diverged" else "o",
                    lw=0.8 if c == "diverged" else 0,
                    alpha=0.75,
                )
        ax.hlines(median_R(e) if median_R(e) >= 0 else -0.08, i - 0.35, i + 0.35, color="black", lw=1.5)
    ax.axhline(thresholds.recurrence, color=CLASS_COLOURS["recurrence"], ls="--", lw=0.9)
    ax.axhline(thresholds.weak, color=CLASS_COLOURS["weak"], ls="--", lw=0.9)
    ax.set_xticks(np.arange(len(ensembles)), [str(x) for x in labels], fontsize=7 if len(ensembles) <= 8 else 6.3)
    ax.set_xlim(-0.6, len(ensembles) - 0.4)
    ax.set_ylim(-0.13, 1.03)
    ax.set_ylabel("$R$")
    if title:
        ax.set_title(title, fontsize=8.5, loc="left")
    return ax


def plot_sensitivity(ax, claim_ids, columns, verdicts):
    """Heat-map of :meth:`Ledger.sensitivity`: one row per claim, one column per threshold set."""
    from matplotlib.colors import ListedColormap

    verdicts = np.asarray(verdicts)
    if verdicts.shape != (len(claim_ids), len(columns)):
        raise ValueError(f"verdicts must have shape ({len(claim_ids)}, {len(columns)}), got {verdicts.shape}")
    code = np.vectorize(VERDICTS.index)(verdicts)
    ax.imshow(code, cmap=ListedColormap([VERDICT_COLOURS[v] for v in VERDICTS]), vmin=0, vmax=2, aspect="auto")
    for (i, j), v in np.ndenumerate(verdicts):
        default = columns[j].is_default
        ax.text(
            j,
            i,
            v,
            ha="center",
            va="center",
            fontsize=7,
            color="white" if v != "partly" else "black",
            fontweight="bold" if default else "normal",
        )
    ax.set_xticks(np.arange(len(columns)), [f"R ≥ {t.recurrence:g}\n±{t.window:.0%}" for t in columns], fontsize=7.5)
    ax.set_yticks(np.arange(len(claim_ids)), claim_ids)
    ax.set_xticks(np.arange(len(columns) + 1) - 0.5, minor=True)
    ax.set_yticks(np.arange(len(claim_ids) + 1) - 0.5, minor=True)
    ax.grid(which="minor", color="white", lw=1.5)
    ax.grid(which="major", visible=False)
    ax.tick_params(which="minor", length=0)
    ax.set_xlabel("recurrence threshold on R and window half-width around $T_R$ (bold: the book's choice)")
    return ax


def threshold_widget(ledger: Ledger):
    """ipywidgets: sliders for the recurrence threshold and the window; the claims table re-evaluates (needs a kernel)."""
    import ipywidgets as w
    from IPython.display import Markdown, display

    rec = w.FloatSlider(
        value=RECURRENCE_THRESHOLD,
        min=0.55,
        max=0.95,
        step=0.05,
        description="R threshold",
        continuous_update=False,
        readout_format=".2f",
    )
    win = w.SelectionSlider(
        options=[0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4], value=WINDOW, description="window ±", continuous_update=False
    )
    out = w.Output()

    def redraw(*_):
        with out:
            out.clear_output(wait=True)
            evaluations = ledger.evaluate_all(Thresholds(recurrence=rec.value, window=win.value))
            display(Markdown(claims_table(evaluations, quotes=False)))

    rec.observe(redraw, names="value")
    win.observe(redraw, names="value")
    redraw()
    return w.VBox([w.HBox([rec, win]), out])


_TICK_WORDS = {"nonlinear": "nl", "linear": "lin", "both": "both", "asym": "A", "sym": "S", "N": "N ="}


def _tick(key: str) -> str:
    return " ".join(_TICK_WORDS.get(w, w) for w in key.split())


def claims_figure(ledger: Ledger, thresholds: Thresholds | None = None, *, ncols: int = 2):
    """One panel per claim: the R of every draw of every setting it rests on (:func:`plot_claim_R`).

    Tick labels: the tolerance in percent (``lin``/``nl``/``both``: terms; ``S``/``A``: Eq. 2 / Eq. 5),
    or the size N.
    """
    from .plot import CLASS_COLOURS, panel_grid

    claims = ledger.claims
    nrows = -(-len(claims) // ncols)
    fig, axes = panel_grid(nrows, ncols, sharey=True, row_height=2.25)
    for ax, c in zip(axes.flat, claims, strict=False):
        ens = ledger.ensembles(c, thresholds)
        plot_claim_R(
            ax, ens.values(), [_tick(k) for k in ens], thresholds, title=textwrap.fill(f"{c.id}: {c.claim}", 52)
        )
    for i, ax in enumerate(axes.flat):
        if i >= len(claims):
            ax.set_visible(False)
        elif i % ncols:
            ax.set_ylabel("")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], ls="", marker="x" if c == "diverged" else "o", color=col, label=c)
        for c, col in CLASS_COLOURS.items()
    ]
    handles.append(Line2D([], [], color="black", lw=1.5, label="median R"))
    fig.legend(handles=handles, loc="outside upper center", ncol=6, frameon=False)
    return fig, axes
