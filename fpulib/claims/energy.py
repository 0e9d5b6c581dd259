"""Chapter 7's claims: which variants conserve an energy, whether the others stay bounded, and whether their
loss of recurrence comes from the tolerance or from the energy they pump in.

The evidence is :func:`fpulib.claims.loop_work_evidence` (the work of each variant's forces round a
closed loop) and the book's ensembles of the non-conservative variants; the diverged fractions and the
correlation come from :mod:`fpulib.studies.energy`.  The shared conventions are those of
:mod:`fpulib.claims.rules`.
"""

from __future__ import annotations

import numpy as np

from .rules import SIGNIFICANCE, all_some_none

__all__ = [
    "CONTROL",
    "CONTROL_LEVELS",
    "DIVERGENCE_LEVELS",
    "LOOP_WORK_ZERO",
    "NONCONSERVATIVE",
    "VARIANTS",
    "stat_bounded",
    "stat_conservative",
    "stat_growth_effect",
    "verdict_bounded",
    "verdict_conservative",
    "verdict_growth_effect",
]


#: The paper's five model variants, ``(terms, coupling)``, with short names (Eq. 5 linear-only is Eq. 2 linear-only).
VARIANTS = {
    ("both", "symmetric"): "Eq. 2 both terms",
    ("nonlinear", "asymmetric"): "Eq. 5 nonlinear only",
    ("linear", "symmetric"): "Eq. 2 linear only",
    ("nonlinear", "symmetric"): "Eq. 2 nonlinear only",
    ("both", "asymmetric"): "Eq. 5 both terms",
}
#: The book's physical control, ``(terms, coupling)``: the bond-disordered Hamiltonian chain (tolerance in both springs
#: of each bond, chapter 07).  Not one of the paper's variants: C10 and C11 show it beside them as a reference, and
#: their verdicts are about the paper's variants alone.
CONTROL = ("both", "bond")
#: The tolerances (%) at which C11 shows the control's diverged fraction (chapter 07 runs it at these).
CONTROL_LEVELS = (1.0, 5.0, 10.0)
#: The variants without a conserved energy, and the tolerances chapter 07 scans them at.
NONCONSERVATIVE = (("linear", "symmetric"), ("nonlinear", "symmetric"), ("both", "asymmetric"))
#: The tolerances (%) chapter 07 scans the variants without a conserved energy at.
DIVERGENCE_LEVELS = (1.0, 2.0, 3.0, 5.0, 7.0, 10.0)
#: A relative loop work (work of the forces round a closed loop / the loop's absolute work) at or below this
#: is zero to rounding: the forces have a potential.
LOOP_WORK_ZERO = 1e-9


def stat_conservative(inputs):
    """Which of the paper's variants have forces with a potential: the relative loop work of each; the control's
    (:data:`fpulib.claims.energy.CONTROL`) beside them where the evidence has it."""
    work = {v: abs(w) for v, w in inputs["loop work"].items() if v in VARIANTS}
    ham = [v for v, w in work.items() if w <= LOOP_WORK_ZERO]
    non = [v for v in work if v not in ham]
    text = f"Hamiltonian: {', '.join(VARIANTS[v] for v in ham) or 'none'}"
    if ham:
        text += f" (loop work ≤ {max(work[v] for v in ham):.0e})"
    text += f"; not: {', '.join(VARIANTS[v] for v in non) or 'none'}"
    if non:
        text += f" (loop work ≥ {min(work[v] for v in non):.0e})"
    control = inputs["loop work"].get(CONTROL)
    if control is not None:
        kind = "Hamiltonian" if abs(control) <= LOOP_WORK_ZERO else "not Hamiltonian"
        text += f"; the book's bond-disordered control: {kind} (loop work {abs(control):.0e})"
    return {"hamiltonian": ham, "not_hamiltonian": non, "control": control, "text": text}


def verdict_conservative(v) -> str:
    """A statement about every variant: "agrees" if each one's relative loop work is at most LOOP_WORK_ZERO
    (its forces have a potential, so it conserves an energy); "disagrees" if any one's is larger."""
    return "disagrees" if v["not_hamiltonian"] else "agrees"


def stat_bounded(inputs):
    """Diverged fraction (95 % CI) of each non-conservative variant at ±1…10 %; beside them, where its ensembles are
    among the inputs, the number of draws of the control (:data:`fpulib.claims.energy.CONTROL`) that diverged at
    :data:`fpulib.claims.energy.CONTROL_LEVELS`, said to be Hamiltonian or not by its loop work where the evidence
    holds it (:func:`stat_conservative`'s rule)."""
    from ..studies.energy import divergence_fraction

    div = {
        (v, x): divergence_fraction(inputs[f"{v[0]} {v[1]} {x:g}"]) for v in NONCONSERVATIVE for x in DIVERGENCE_LEVELS
    }
    clean = [x for x in DIVERGENCE_LEVELS if all(div[v, x][3] == 0 for v in NONCONSERVATIVE)]
    top = DIVERGENCE_LEVELS[-1]
    text = f"diverged before 1.5 T_R at ±{top:g} %: " + ", ".join(
        f"{VARIANTS[v]} {div[v, top][0]:.0%} [{div[v, top][1]:.0%}, {div[v, top][2]:.0%}]" for v in NONCONSERVATIVE
    )
    text += f"; none up to ±{max(clean):g} %" if clean else "; some at every tolerance"
    keys = [f"{CONTROL[0]} {CONTROL[1]} {x:g}" for x in CONTROL_LEVELS]
    control = None
    if all(k in inputs for k in keys):
        control = sum(int(np.sum(inputs[k].labels == "diverged")) for k in keys)
        total = sum(inputs[k].draws for k in keys)
        levels = "/".join(f"{x:g}" for x in CONTROL_LEVELS)
        work = inputs.get("loop work", {}).get(CONTROL)  # what the control is, measured (C10's evidence), if given
        kind = "" if work is None else (" (Hamiltonian)" if abs(work) <= LOOP_WORK_ZERO else " (not Hamiltonian)")
        text += f"; the book's bond-disordered control{kind}: {control} of {total} draws at ±{levels} %"
    return {"diverged": div, "clean_levels": clean, "control_diverged": control, "text": text}


def verdict_bounded(v) -> str:
    """ "The simulated arrays stay bounded" holds at a tolerance if no draw of any non-conservative variant
    diverges there; all / some / none of ±1/2/3/5/7/10 %."""
    div = v["diverged"]
    return all_some_none(all(div[u, x][3] == 0 for u in NONCONSERVATIVE) for x in DIVERGENCE_LEVELS)


def stat_growth_effect(inputs):
    """At ±5 %: Spearman ρ between R and energy growth (:func:`fpulib.studies.energy.growth_recurrence_correlation`)."""
    from ..studies.energy import growth_recurrence_correlation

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
