"""The claim catalogue: every claim of the paper the book checks (:data:`CLAIMS`), and the evidence loaders.

Each entry pairs the paper's words with the settings and/or cached evidence it rests on and with
a statistic and rule from :mod:`fpulib.claims.rules`.  The evidence loaders (``*_evidence``) are
cached fpulib computations (loop work, solver runs, the design chart) that a claim reads by name.
"""

from __future__ import annotations

from ..ensembles.ensemble import Setting
from ..ensembles.paper import BOOK_DRAWS, BOOK_SEED
from ..ensembles.recurrence import RECURRENCE_THRESHOLD, homogeneous_return
from . import design, effects, energy, fidelity, recovery, rules
from .claim import (
    Claim,
)
from .design import (
    DESIGN_LEVEL,
    SEGMENTS,
)
from .effects import (
    TAU_LEVELS,
)
from .energy import (
    CONTROL,
    CONTROL_LEVELS,
    DIVERGENCE_LEVELS,
    NONCONSERVATIVE,
    VARIANTS,
)
from .recovery import (
    HEADLINE,
    recovery_evidence,
)
from .rules import (
    DECLINE_LEVELS,
    FIG3_LEVELS,
    SCAN_LEVELS,
    SCAN_SIZES,
    SIZES,
    TERMS,
    TOLERANCE_LEVELS,
)
from .thresholds import BOOTSTRAP_RESAMPLES

__all__ = [
    "CLAIMS",
    "MAIN_CLAIMS",
    "RECOVERY_CLAIMS",
    "REPLICATED_CLAIMS",
    "design_evidence",
    "ideal_evidence",
    "loop_work_evidence",
    "solver_evidence",
]


def ideal_evidence() -> dict[str, float]:
    """The ideal chain (N = 64, α = 0.25): its return ``f(T_R)`` and ``T_R`` in periods ``T_1``."""
    from ..engine.modes import fundamental_period
    from ..ensembles.recurrence import recurrence_time

    return {"R": homogeneous_return(64, 0.25), "periods": recurrence_time(64, 0.25) / fundamental_period(64)}


def loop_work_evidence() -> dict[tuple[str, str], float]:
    """Relative loop work (:func:`fpulib.studies.energy.loop_work`) of draw 0 at ±10 % of every variant and of the
    control (:data:`fpulib.claims.energy.CONTROL`)."""
    from ..studies.energy import loop_work

    return {
        v: float(loop_work(Setting(percent=10.0, terms=v[0], coupling=v[1]).draw(BOOK_SEED, BOOK_DRAWS, 0)).relative)
        for v in (*VARIANTS, CONTROL)
    }


def solver_evidence() -> dict[str, object]:
    """The ideal chain through SciPy's RK45 and LSODA at their default ``rtol`` and the DOP853 reference
    (:func:`fpulib.studies.fidelity.cached_run`)."""
    from ..studies.fidelity import REFERENCE, cached_run

    return {
        "RK45": cached_run("RK45", rtol=1e-3),
        "LSODA": cached_run("LSODA", rtol=1e-3),
        "reference": cached_run(**REFERENCE),
    }


def design_evidence() -> dict[str, object]:
    """Chapter 09's design grids, τ_90 per size with bootstrap intervals and the τ_90 ∝ N^-q law, per coupling
    (:func:`fpulib.studies.design.design_grid`, :func:`~fpulib.studies.design.tolerance_levels`, :func:`~fpulib.studies.design.scaling_law`)."""
    from ..studies.design import COUPLINGS, design_grid, scaling_law, tolerance_levels

    grids = {c: design_grid(c) for c in COUPLINGS}
    levels = {c: tolerance_levels(grids[c], DESIGN_LEVEL, RECURRENCE_THRESHOLD, n_boot=1000, seed=0) for c in COUPLINGS}
    return {"grids": grids, "levels": levels, "laws": {c: scaling_law(levels[c]) for c in COUPLINGS}}


def _mode_settings():
    from ..studies.design import sensitivity_settings

    return tuple(
        (f"mode {s.mode}", s) for family, _, s in sensitivity_settings() if family == "mode" and s.percent == 5.0
    )


def _s(**fields) -> Setting:
    return Setting(**fields)


#: What the design-chart claims rest on (chapter 09's grids, :func:`fpulib.studies.design.grid_plan`).
_DESIGN_BASIS = (
    "design grids: 100 draws per cell (50 at N = 128 below ±5 %), seed 0; 90 % bootstrap intervals (1000 resamples)"
)


#: Every claim of the ledger, those of the recovery study (:data:`RECOVERY_CLAIMS`) last.
CLAIMS: tuple[Claim, ...] = (
    Claim(
        "C0",
        "(Implicit) Fig. 1B: the 64-oscillator chain with α = 0.25 shows FPUT recurrence",
        "In Fig. 1B, we show the first four energy modes for a 1D array of $N = 64$ oscillators with a nonlinear "
        "coupling strength $\\alpha$ of 0.25, which is similar to the original report from FPUT.",
        "Introduction; Fig. 1B",
        (),
        rules.stat_ideal_recurs,
        rules.verdict_ideal_recurs,
        chapter="01",
        evidence=(("ideal", ideal_evidence),),
        paper=False,
        basis="one run of the ideal chain (no draws)",
    ),
    Claim(
        "C1",
        "±0.1 %: hard to tell from the ideal chain",
        "With a tolerance of ±0.1%, we observe that the FPUT system in Eqn. 2 usually exhibits a similar "
        "recurrence to that of the ideal system in Eqn. 1",
        "Effect of tolerance on recurrence; Fig. S1",
        (("0.1", _s(percent=0.1)),),
        rules.stat_ideal_like,
        rules.verdict_ideal_like,
        chapter="02",
    ),
    Claim(
        "C1b",
        "±0.1 %: a slight change in the recurrence timescale",
        "the addition of tolerance does introduce a slight change in the recurrence timescale",
        "Effect of tolerance on recurrence; Fig. S1",
        (("0.1", _s(percent=0.1)),),
        rules.stat_timescale,
        rules.verdict_timescale,
        chapter="02",
    ),
    Claim(
        "C2",
        "±1 %: Fig. 2A (a recurrence) is representative of more than 85 % of the draws",
        "we note that Fig. 2A is representative of the response in more than 85% of the cases",
        "Method; Fig. 2",
        (("1", _s(percent=1.0)),),
        rules.stat_representative,
        rules.verdict_representative,
        chapter="02",
        replicate=True,
    ),
    Claim(
        "C2b",
        "±1 %: recurrence differs considerably from the ideal chain",
        "On increasing the tolerance to ±1%, the recurrence phenomenon starts to differ considerably from the "
        "ideal scenario of homogeneous system components",
        "Effect of tolerance on recurrence; Fig. 3A",
        (("1", _s(percent=1.0)),),
        rules.stat_differs,
        effects.verdict_differs,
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
        rules.stat_little,
        rules.verdict_little,
        chapter="02",
    ),
    Claim(
        "C3b",
        "±0.1 % to ±10 %: a steady decline of the recurrence, most prominent at ±10 %",
        "At ±10% (see Fig. 3C), this steady decline in the quality of the recurrence is even more prominent.",
        "Effect of tolerance on recurrence; Fig. 3C",
        tuple((k, _s(percent=float(k))) for k in DECLINE_LEVELS),
        rules.stat_decline,
        rules.verdict_decline,
        chapter="02",
    ),
    Claim(
        "C3c",
        "±5 %: even less energy transfer to the higher modes than at ±1 %",
        "Increasing the tolerance further to ±5% (see Fig. 3B), we see even less energy transfer to the higher modes",
        "Effect of tolerance on recurrence; Fig. 3B",
        (("1", _s(percent=1.0)), ("5", _s(percent=5.0))),
        rules.stat_higher_modes,
        rules.verdict_higher_modes,
        chapter="02",
    ),
    Claim(
        "C4",
        "Linear terms only: no full recurrence, but partial recurrence",
        "One can observe that the system is not exhibiting full recurrence, though some partial recurrence "
        "does seem to be occurring.",
        "Linear versus nonlinear terms; Fig. 3D–F",
        tuple((p, _s(percent=float(p), terms="linear")) for p in FIG3_LEVELS),
        rules.stat_partial,
        rules.verdict_partial,
        chapter="03",
    ),
    Claim(
        "C5",
        "Nonlinear terms only: comparable to linear terms only",
        "incorporating tolerance in only the nonlinear terms has, for a fixed amount of tolerance, a "
        "comparable effect to incorporating it in only linear terms",
        "Linear versus nonlinear terms; Fig. 3G–I",
        tuple((f"{t} {p}", _s(percent=float(p), terms=t)) for t in ("nonlinear", "linear") for p in FIG3_LEVELS),
        effects.stat_comparable,
        effects.verdict_comparable,
        chapter="03",
        intervals="90 % paired bootstrap intervals",
    ),
    Claim(
        "C5b",
        "Nonlinear terms only: recurrence breaks down no more than with linear terms only (median R)",
        "our initial expectation was that any tolerance in nonlinear coupling parameters should lead to a more "
        "severe breakdown of recurrence than incorporating tolerance in the linear parts. However, our "
        "observations suggest that this is not the case.",
        "Linear versus nonlinear terms",
        tuple((f"{t} {p}", _s(percent=float(p), terms=t)) for t in TERMS for p in FIG3_LEVELS),
        effects.stat_nonlinear_not_worse,
        effects.verdict_nonlinear_not_worse,
        chapter="03",
        intervals="90 % paired bootstrap intervals",
    ),
    Claim(
        "C6",
        "Both terms: more energy into modes 2–4 than either term alone (peak share of modes 2–4)",
        "When we incorporate tolerance in both the linear and nonlinear terms ..., we observe more energy "
        "transfer into the lower modes than in the above two scenarios",
        "Linear versus nonlinear terms; Fig. 3A–C vs 3D–I",
        tuple((f"{t} {p}", _s(percent=float(p), terms=t)) for t in TERMS for p in FIG3_LEVELS),
        rules.stat_lower_modes,
        rules.verdict_more_lower_modes,
        chapter="03",
        intervals="medians over the draws, no interval",
    ),
    Claim(
        "C6b",
        "Both terms: the excess in modes 2–4 is most evident at larger tolerance",
        "This is particularly evident at larger tolerance values.",
        "Linear versus nonlinear terms; Fig. 3A–C vs 3D–I",
        tuple((f"{t} {p}", _s(percent=float(p), terms=t)) for t in TERMS for p in FIG3_LEVELS),
        rules.stat_lower_modes,
        rules.verdict_lower_modes,
        chapter="03",
        intervals="medians over the draws, no interval",
    ),
    Claim(
        "C7",
        "±5 %: strong recurrence at N = 8, broken down completely at N = 128",
        "One can see clearly that recurrence is strong with only 8 oscillators (see Fig. 4A), whereas "
        "recurrence has broken down completely when there are 128 oscillators (see Fig. 4E).",
        "Different numbers of oscillators; Fig. 4",
        (("N 8", _s(n=8, percent=5.0)), ("N 128", _s(n=128, percent=5.0))),
        rules.stat_size,
        rules.verdict_size,
        chapter="04",
        replicate=True,
    ),
    Claim(
        "C7b",
        "±5 %: the larger the array, the larger the impact of tolerance (R against N)",
        "1D arrays with a larger number of oscillators experience a larger impact from incorporating tolerances",
        "Different numbers of oscillators; Fig. 4",
        tuple((f"N {n}", _s(n=n, percent=5.0)) for n in SIZES),
        rules.stat_size_trend,
        rules.verdict_size_trend,
        chapter="04",
    ),
    Claim(
        "C7c",
        "Larger arrays lose recurrence at smaller tolerances",
        "As the size increasers, the recurrence stops occurring at even smaller tolerances",
        "Different numbers of oscillators",
        tuple((f"N {n} {x:g}", _s(n=n, percent=x)) for n in SCAN_SIZES for x in SCAN_LEVELS),
        rules.stat_size_edges,
        rules.verdict_size_edges,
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
        effects.stat_asym_comparable,
        effects.verdict_asym_comparable,
        chapter="05",
        intervals="90 % paired bootstrap intervals",
    ),
    Claim(
        "C8a",
        "Eq. 5 (both terms): breaks down at a smaller tolerance than Eq. 2 (τ_90 ratio at N = 64)",
        "recurrence in the asymmetric FPUT system breaks down for a smaller tolerance than it does in the "
        "symmetric FPUT system",
        "Asymmetric coupling; Fig. 5",
        tuple(
            (f"{c} {p:g}", _s(percent=p, coupling=coupling))
            for p in TAU_LEVELS
            for c, coupling in (("sym", "symmetric"), ("asym", "asymmetric"))
        ),
        effects.stat_asym_tolerance,
        effects.verdict_tau_ratio,
        chapter="05",
        replicate=True,
        intervals="90 % paired bootstrap intervals",
    ),
    Claim(
        "C8b",
        "Eq. 5 (both terms): breaks down at a smaller N than Eq. 2 (τ_90 ratio at N = 8 … 64)",
        "as we increase the number of oscillators in a system, we observe that recurrence breaks down for a "
        "smaller number of oscillators in the asymmetric FPUT system than in the symmetric system",
        "Asymmetric coupling; Fig. 6",
        tuple(
            (f"{c} {n}", _s(n=n, percent=5.0, coupling=coupling))
            for n in SIZES
            for c, coupling in (("sym", "symmetric"), ("asym", "asymmetric"))
        ),
        design.stat_asym_size_tau,
        design.verdict_asym_size_tau,
        chapter="05",
        intervals="the figure's ensembles; the statistic rests on the design grids",
        evidence=(("design", design_evidence),),
        basis=f"τ_90 from chapter 09's design grids (100 draws per cell, seed 0); 90 % paired bootstrap "
        f"({BOOTSTRAP_RESAMPLES} resamples)",
    ),
    Claim(
        "C9",
        "Eq. 5, nonlinear terms only: close to the ideal chain",
        "incorporating tolerance in only the nonlinear terms in the asymmetric FPUT system seems to have "
        "significantly less impact than we expected, as we observe recurrence that is close to that of an "
        "ideal asymmetric system",
        "Asymmetric coupling; Fig. 5G–I",
        tuple((p, _s(percent=float(p), terms="nonlinear", coupling="asymmetric")) for p in FIG3_LEVELS),
        rules.stat_asym_nonlinear,
        rules.verdict_asym_nonlinear,
        chapter="05",
    ),
    Claim(
        "C10",
        "(Implicit) every variant of the model is an FPUT array, i.e. conserves an energy",
        "We focus on a 1D FPUT-$\\alpha$ array with an initial condition in which all of the energy is in the first mode.",
        "Method; Eq. 2 and Eq. 5",
        (),
        energy.stat_conservative,
        energy.verdict_conservative,
        chapter="07",
        evidence=(("loop work", loop_work_evidence),),
        paper=False,
        basis="draw 0 of each variant at ±10 %, seed 0; no interval",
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
        )
        + tuple(
            (f"{CONTROL[0]} {CONTROL[1]} {x:g}", _s(percent=x, terms=CONTROL[0], coupling=CONTROL[1]))
            for x in CONTROL_LEVELS
        ),
        energy.stat_bounded,
        energy.verdict_bounded,
        evidence=(("loop work", loop_work_evidence),),
        chapter="07",
        paper=False,
    ),
    Claim(
        "C12",
        "(Implicit) the loss of recurrence in the one-term and Eq. 5 variants is an effect of the tolerance",
        "To identify whether tolerances in the linear or nonlinear terms contribute more to the breakdown of "
        "recurrence, we independently apply tolerances to the linear and nonlinear terms.",
        "Linear versus nonlinear terms; Fig. 3D–I",
        tuple((f"{v[0]} {v[1]} 5", _s(percent=5.0, terms=v[0], coupling=v[1])) for v in NONCONSERVATIVE),
        energy.stat_growth_effect,
        energy.verdict_growth_effect,
        chapter="07",
        paper=False,
    ),
    Claim(
        "C13",
        "Two ODE solvers ensure that the results are not the product of the software",
        "To ensure that our results are not the product of the chosen software, we use both MATLAB (with a "
        "standard Runge–Kutta algorithm in its ODE45 solver) and Python (with the SCIPY ODE solver that implements "
        "a standard LSODA algorithm).",
        "Method",
        (),
        fidelity.stat_software,
        fidelity.verdict_software,
        chapter="08",
        evidence=(("runs", solver_evidence),),
        basis="one run per solver of the ideal chain (no draws, no interval)",
    ),
    Claim(
        "C14",
        "By reducing the number of oscillators, one retains recurrence for a reasonable tolerance (τ_90)",
        "by reducing the number of oscillators in an FPUT system, one retains recurrence for some reasonable "
        "amount of tolerance before it breaks down",
        "Conclusions",
        (),
        design.stat_small_arrays,
        design.verdict_small_arrays,
        chapter="09",
        evidence=(("design", design_evidence),),
        basis=_DESIGN_BASIS,
    ),
    Claim(
        "C15",
        "In large arrays even very small tolerances eliminate any chance of recurrence (N = 128)",
        "In large arrays of oscillators, even very small tolerances will surely eliminate any chance of seeing "
        "recurrence in practice.",
        "Conclusions",
        (),
        design.stat_large_arrays,
        design.verdict_large_arrays,
        chapter="09",
        evidence=(("design", design_evidence),),
        basis=_DESIGN_BASIS,
    ),
    Claim(
        "C16",
        "Larger arrays lose recurrence at smaller tolerances (τ_90 scaling law; C7c: tolerance scan)",
        "As the size increasers, the recurrence stops occurring at even smaller tolerances",
        "Different numbers of oscillators; design chart",
        (),
        design.stat_scaling,
        design.verdict_scaling,
        chapter="09",
        evidence=(("design", design_evidence),),
        basis=_DESIGN_BASIS,
    ),
    Claim(
        "C17",
        "Eq. 5 breaks down at a smaller tolerance than Eq. 2 (τ_90 per size; C8a: recurrence fraction at N = 64)",
        "recurrence in the asymmetric FPUT system breaks down for a smaller tolerance than it does in the "
        "symmetric FPUT system",
        "Asymmetric coupling; design chart",
        (),
        design.stat_asym_tau,
        design.verdict_asym_tau,
        chapter="09",
        evidence=(("design", design_evidence),),
        basis=_DESIGN_BASIS,
    ),
    Claim(
        "C18",
        "Other starts (modes 2 and 3, N = 32, ±5 %) are affected by the tolerance more than minimally (a hedge)",
        "it would be unreasonable to assume that other scenarios will be affected only minimally",
        "Conclusions",
        (*_mode_settings(), *((f"segment {n}", _s(n=n, percent=5.0)) for n in SEGMENTS.values())),
        design.stat_other_starts,
        design.verdict_other_starts,
        chapter="09",
    ),
)
#: The claims the ledger began with, one per headline statement of the paper's results sections — chapter 06
#: plots their R distributions and studies their sensitivity to the thresholds.  The other claims are the
#: chapters' further readings of the same paragraphs.  Fig. 5's is C8 (the same Eq. 5 / Eq. 2 ensembles as C8a,
#: whose fit of τ_90 also reads ±0.1 and ±0.25 %, too many for one panel); C8a's threshold dependence is in its
#: row of the ledger.
MAIN_CLAIMS = ("C1", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C8b", "C9")
#: The claims rerun with a second master seed (the headline cells; :attr:`fpulib.claims.Claim.replicate`).
REPLICATED_CLAIMS = ("C2", "C7", "C8a")


# --------------------------------------------------------------------------- chapter 10: recovering recurrence
# Self-contained block: the recovery claims rest on the committed dataset of fpulib.studies.recovery (evidence
# "recovery", a file read); their rules are in fpulib.claims.recovery.  The quotes are the paper's sentences
# the findings bear on; the claim text says where a statement is arXiv 2303.16403's rather than the paper's.
_HETEROGENEITY = (
    "Our results illustrate that tolerances in real nonlinear oscillator arrays may limit the applicability of "
    "results from numerical experiments on them to physical systems, unless appropriate heterogeneities are "
    "taken into account."
)
_RECOVERY = (("recovery", recovery_evidence),)
_RECOVERY_BASIS = "chapter 10's committed dataset: 100 bags (the draws of seed 0); 95 % Clopper–Pearson, McNemar"


def _placement_claim(cid: str, placement: str, cell, text: str) -> Claim:
    """A chapter-10 claim that ``placement`` recovers recurrence against random placement in ``cell``."""
    return Claim(
        cid,
        text,
        _HETEROGENEITY,
        "Abstract; arXiv 2303.16403 (centrosymmetric arrays)",
        (),
        recovery.stat_placement(placement, cell),
        recovery.verdict_recovers,
        chapter="10",
        evidence=_RECOVERY,
        paper=False,
        basis=_RECOVERY_BASIS,
    )


_PLACEMENT_CLAIMS = tuple(
    _placement_claim(cid, placement, cell, text)
    for cid, placement, cell, text in (
        (
            "RC1",
            "pairing",
            HEADLINE,
            "Centrosymmetric pairing of the same parts recovers recurrence (Eq. 2 both, ±5 %, N = 64): "
            "arXiv 2303.16403's message",
        ),
        (
            "RC2",
            "pairing, random slots",
            HEADLINE,
            "Centrosymmetry as such (nearest pairs at mirror positions, slots in random order) recovers "
            "recurrence (Eq. 2 both, ±5 %, N = 64)",
        ),
        (
            "RC3",
            "sorted",
            HEADLINE,
            "Sorted placement of the same parts recovers recurrence (Eq. 2 both, ±5 %, N = 64)",
        ),
        (
            "RC4",
            "matched",
            HEADLINE,
            "Exact centrosymmetry (matched pairs, as binned parts give it) recovers recurrence "
            "(Eq. 2 both, ±5 %, N = 64)",
        ),
    )
)
_LARGE_PLACEMENT_CLAIMS = tuple(
    _placement_claim(cid, placement, cell, text)
    for cid, placement, cell, text in (
        (
            "RC7",
            "sorted",
            ("Eq. 2 both", 5.0, 128),
            "Sorted placement of the same parts still recovers recurrence in the larger array "
            "(Eq. 2 both, ±5 %, N = 128)",
        ),
        (
            "RC8",
            "pairing",
            ("Eq. 2 both", 5.0, 128),
            "Centrosymmetric pairing of the same parts recovers recurrence in the larger array "
            "(Eq. 2 both, ±5 %, N = 128)",
        ),
    )
)
#: The claims of the recovery study (chapter 10).
RECOVERY_CLAIMS: tuple[Claim, ...] = (
    *_PLACEMENT_CLAIMS,
    Claim(
        "RC5",
        "Centrosymmetric pairing recovers recurrence in every variant (Eq. 2 both, linear only, Eq. 5 both; "
        "±5 %, N = 64)",
        _HETEROGENEITY,
        "Abstract; arXiv 2303.16403 (centrosymmetric arrays)",
        (),
        recovery.stat_pairing_variants,
        recovery.verdict_recovers_everywhere,
        chapter="10",
        evidence=_RECOVERY,
        paper=False,
        basis=_RECOVERY_BASIS,
    ),
    Claim(
        "RC6",
        "(Implicit) the loss at ±5 % (N = 64) is in the dynamics, not in exciting and measuring the ideal "
        "chain's modes: started and measured in the array's own modes it still does not recur",
        "However, even at tolerances as small as ±5%, the recurrence phenomenon departs substantially from that "
        "in the ideal scenario.",
        "Effect of tolerance on recurrence; the array's own modes (chapter 10)",
        (),
        recovery.stat_own_modes,
        recovery.verdict_loss_is_dynamics,
        chapter="10",
        evidence=_RECOVERY,
        paper=False,
        basis=_RECOVERY_BASIS,
    ),
    *_LARGE_PLACEMENT_CLAIMS,
)
CLAIMS = (*CLAIMS, *RECOVERY_CLAIMS)
