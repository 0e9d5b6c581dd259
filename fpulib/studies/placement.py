r"""Placing a given bag of parts: random, sorted, centrosymmetric pairing, matched pairs, and a search.

A builder holds a bag of measured parts and chooses where each goes.  This module builds the
placements and scores them; :mod:`fpulib.studies.parts` turns them into a tool for measured values.

.. rubric:: The bags of a setting

A :class:`fpulib.ensembles.ensemble.Setting` has one or two bags (:func:`bag_sizes`):

=====================================  ============================  ===========================
variant                                ``sites`` (N values)          ``bonds`` (N+1 values)
=====================================  ============================  ===========================
Eq. 2 both terms                       ``t_i`` (linear = nonlinear)  —
Eq. 2 linear / nonlinear terms only    ``t_i`` of that term          —
Eq. 5 both terms                       ``t_i`` (linear)              ``t^a_j`` (``j = 0..N``)
Eq. 5 linear terms only                ``t_i`` (linear)              —
Eq. 5 nonlinear term only              —                             ``t^a_j``
=====================================  ============================  ===========================

:func:`draw_bag` takes them from :meth:`~fpulib.ensembles.ensemble.Setting.draw`, so bag ``d`` *is* draw
``d`` of the ensemble (its order is the paper's random placement); :func:`chain_from_parts` builds
the chain of a placement, with the setting's initial state.

.. rubric:: Modelling choices

Mirror positions
    An array of ``m`` values has mirror positions ``p`` and ``m-1-p`` (0-based): sites ``i`` and
    ``N+1-i`` (``m = N``), bonds ``j`` and ``N-j`` (``m = N+1``, the wall bonds mirror each other).
    Centrosymmetric means ``v[p] == v[m-1-p]`` for all ``p``.
Nearest pairing (:func:`nearest_pairing`)
    Sort the values; for even ``m`` pair sorted neighbours ``(0,1), (2,3), …``.  This minimises
    ``Σ |a-b|`` and ``Σ (a-b)²`` (indeed any convex function of the gaps) over all perfect
    pairings: an exchange argument (two crossing or nested pairs never beat the two
    neighbour pairs), checked by brute force over all pairings of up to 8 values in
    ``tests/test_placement.py``.  For odd ``m`` one value stays unpaired: the one (at an even
    sorted index; an odd one is never better) whose removal gives the smallest
    ``(Σ |a-b|, Σ (a-b)²)`` in that order, ties broken towards the median.  This is optimal for
    ``Σ |a-b|`` over all choices of leftover and pairing (tested by brute force).
Centrosymmetric pairing (:func:`centrosymmetric_pairing`)
    Each pair goes to one pair of mirror positions, the unpaired value to the middle.  Which pair
    goes to which mirror slot is not fixed by the pairing: ``order="ascending"`` (the default,
    deterministic) puts the pairs in increasing order of their mean from the walls inwards, the
    smaller value of a pair on the left; ``order="random"`` shuffles slots and sides from an
    explicit seed, so that a comparison with random placement isolates the symmetry.
Exact centrosymmetry (:func:`matched_pairs`)
    A manufacturer that bins parts into matched pairs delivers pairs of (nearly) equal parts.  We
    model the limit of narrow bins: the nearest pairing with each pair replaced by its mean
    (the unpaired value unchanged), placed as above.  This changes the values (it is another bag
    with the same mean and slightly smaller spread), not only their order.
Search (:func:`search_placement`)
    Hill climbing from a starting placement (``initial``: the centrosymmetric pairing, default, or
    the sorted order).  Each step proposes, from an explicit seed and with probability 1/3 each,
    an exchange of two neighbouring mirror slots (both positions at once: a centrosymmetric array
    stays centrosymmetric), an exchange of two neighbouring positions, or an exchange of two
    arbitrary positions (both of which can break the symmetry), and keeps it if the objective
    strictly improves.  Objectives: ``"R"``, the simulated R (span 1) — exact but one run per
    step; ``"proxy"``, the linear leak (below) — O(N) per step.
The R objective (:func:`placement_score`)
    R alone rewards a placement whose mode never gives its energy away (class "no exchange",
    depth > :data:`fpulib.ensembles.recurrence.EXCHANGE_THRESHOLD`): R is high because nothing happened, not
    because the energy came back.  Smooth placements (sorted, or pairs in ascending order) do
    this in a fraction of the bags at N = 64.  So the objective is R for a run whose mode
    exchanged energy, ``R - 1`` (below every exchanging run, still ordered) for one that did not,
    and ``-inf`` for a diverged run.
The proxy (:func:`linear_leak`)
    The share of the paper's initial state (sine mode ``k``) that lies *outside* the chain's own
    mode ``k``: ``1 - E_k^own(x0) / Σ_j E_j^own(x0)`` (:mod:`fpulib.studies.own_modes`).  An energy that
    starts outside the own mode beats against it in the linear dynamics alone, so a larger
    leak should mean a smaller R.  It sees only the linear values: for tolerance in the nonlinear
    term only it is 0 for every placement, and the search refuses it there.  How well it ranks
    placements is measured, not assumed (:func:`proxy_rank_check`; ``benchmarks/placement_results.md``).
Monte Carlo (:func:`compare_placements`)
    Bag ``d`` of a setting is draw ``d`` of its ensemble, so ``"random"`` is the paper's draw and
    every other placement is paired with it (the same parts).  Each placement is run to 1.3 T_R and
    measured as the paper does (sine start, sine measurement, span 1); its random choices come
    from children of the bag's seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._limits import BAGS, SEED, WORKERS, check_setting_type
from .._validate import check_array, check_choice, check_int, check_real_array
from ..engine.models import FPUTChain, eq2_symmetric, eq5_asymmetric, mode_initial_state, mode_state
from ..engine.tolerances import as_generator
from ..ensembles.ensemble import Setting, draw_seed
from ..ensembles.recurrence import EXCHANGE_THRESHOLD
from .own_modes import (
    MEASURES,
    STARTS,
    measure_chain,
    measure_sine,
    measure_sine_one,
    own_mode_of,
    quadratic_energy_of,
    sine_run,
)

__all__ = [
    "BAGS_PER_JOB",
    "INITIALS",
    "OBJECTIVES",
    "ORDERS",
    "PLACEMENTS",
    "PlacementComparison",
    "SearchResult",
    "bag_sizes",
    "centrosymmetric_pairing",
    "chain_from_parts",
    "compare_placements",
    "draw_bag",
    "evaluate_placement",
    "linear_leak",
    "matched_pairs",
    "nearest_pairing",
    "placed_chain",
    "placement_bag",
    "placement_score",
    "proxy_rank_check",
    "random_placement",
    "search_placement",
    "sorted_placement",
]

#: How the pairs of a centrosymmetric placement are assigned to mirror slots.
ORDERS = ("ascending", "random")
#: What :func:`search_placement` maximises.
OBJECTIVES = ("proxy", "R")
#: Where :func:`search_placement` starts.
INITIALS = ("pairing", "sorted")
#: Largest number of steps of one search.
MAX_ITERATIONS = 100_000


# ----------------------------------------------------------------------------- bags and chains
def _check_setting(setting) -> Setting:
    return check_setting_type(setting, Setting)


def bag_sizes(setting: Setting) -> dict[str, int]:
    """The bags of a setting and their sizes: ``{"sites": N}``, ``{"bonds": N+1}`` or both (module docstring)."""
    return _sizes(_check_setting(setting))


def _sizes(s: Setting) -> dict[str, int]:
    if s.coupling == "symmetric":
        return {"sites": s.n}
    return {"linear": {"sites": s.n}, "nonlinear": {"bonds": s.n + 1}, "both": {"sites": s.n, "bonds": s.n + 1}}[
        s.terms
    ]


def _values(name: str, values, length: int | None = None) -> np.ndarray:
    arr = check_real_array(name, values, ndim=1, min_last=1)
    return check_array(name, arr, length=arr.shape[0] if length is None else length, positive=True)


def _check_parts(setting: Setting, sites, bonds) -> tuple[np.ndarray | None, np.ndarray | None]:
    sizes = bag_sizes(setting)
    out = {}
    for name, value in (("sites", sites), ("bonds", bonds)):
        if name in sizes:
            if value is None:
                raise ValueError(
                    f"{name} must be given for this setting ({setting.coupling}, {setting.terms}): {sizes}"
                )
            out[name] = _values(name, value, sizes[name])
        elif value is not None:
            raise ValueError(
                f"{name} must be None for this setting ({setting.coupling}, {setting.terms}): it has {sizes}"
            )
    return out.get("sites"), out.get("bonds")


def chain_from_parts(setting: Setting, sites=None, bonds=None):
    """The chain of ``setting`` with these placed parts and the setting's initial state (sine mode)."""
    s = _check_setting(setting)
    sites, bonds = _check_parts(s, sites, bonds)
    x0, v0 = mode_initial_state(s.n, s.mode, s.amplitude)
    if s.coupling == "symmetric":
        lin = sites if s.terms in ("both", "linear") else None
        nl = sites if s.terms in ("both", "nonlinear") else None
        return eq2_symmetric(s.n, s.alpha, linear=lin, nonlinear=nl, x0=x0, v0=v0)
    return eq5_asymmetric(s.n, s.alpha, linear=sites, bonds=bonds, x0=x0, v0=v0)


def _parts_chain(s: Setting, sites, bonds):
    """:func:`chain_from_parts` of parts placed from a checked setting's draw: the same chain, built without checks."""
    x0, v0 = mode_state(s.n, s.mode, s.amplitude)
    ones = np.ones(s.n)
    given = {(True, True): "both terms", (True, False): "linear terms", (False, True): "nonlinear terms"}
    if s.coupling == "symmetric":
        lin = sites if s.terms in ("both", "linear") else None
        nl = sites if s.terms in ("both", "nonlinear") else None
        label = f"Eq. 2, tolerance in {given.get((lin is not None, nl is not None), 'no tolerance')}"
        return FPUTChain.trusted(
            s.n, s.alpha, ones if lin is None else lin, ones if nl is None else nl, np.ones(s.n + 1), x0, v0, label
        )
    label = f"Eq. 5, tolerance in {given.get((sites is not None, bonds is not None), 'no tolerance')}"
    lin = ones if sites is None else sites
    return FPUTChain.trusted(s.n, s.alpha, lin, ones, np.ones(s.n + 1) if bonds is None else bonds, x0, v0, label)


def draw_bag(setting: Setting, seed: int, draws: int, d: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(sites, bonds)`` of draw ``d`` of the ensemble ``(setting, draws, seed)``, in the drawn (random) order."""
    s = _check_setting(setting)
    draw_seed(seed, draws, d)  # the checks of the seed, the draw count and the draw
    return _drawn_bag(s, seed, draws, d)


def _drawn_bag(s: Setting, seed: int, draws: int, d: int) -> tuple[np.ndarray | None, np.ndarray | None]:
    """:func:`draw_bag` of checked arguments."""
    chain = s.drawn(seed, draws, d)
    sizes = _sizes(s)
    sites = None
    if "sites" in sizes:
        sites = np.array(chain.nonlinear if s.terms == "nonlinear" else chain.linear)
    bonds = np.array(chain.bonds) if "bonds" in sizes else None
    return sites, bonds


# ----------------------------------------------------------------------------- placements
def random_placement(values, seed) -> np.ndarray:
    """A uniformly random order of ``values`` from an explicit seed (int, SeedSequence or Generator)."""
    v = _values("values", values)
    return as_generator(seed).permutation(v)


def sorted_placement(values, *, descending: bool = False) -> np.ndarray:
    """``values`` in increasing (or decreasing) order along the chain."""
    v = np.sort(_values("values", values), kind="stable")
    return v[::-1].copy() if descending else v


def nearest_pairing(values) -> tuple[list[tuple[int, int]], int | None]:
    """The nearest pairing of ``values`` (module docstring): ``(pairs, leftover)``, as indices into ``values``.

    Pairs are ``(i, j)`` with ``values[i] <= values[j]``, listed in increasing order of value;
    ``leftover`` is the unpaired index (odd count) or None.
    """
    return _nearest(_values("values", values))


def _nearest(v: np.ndarray) -> tuple[list[tuple[int, int]], int | None]:
    """:func:`nearest_pairing` of float64 values checked already."""
    order = np.argsort(v, kind="stable")
    s = v[order]
    m = s.size
    if m % 2 == 0:
        return [(int(order[p]), int(order[p + 1])) for p in range(0, m, 2)], None
    gaps_even = s[1::2] - s[0:-1:2]  # pairs (0,1), (2,3), ... of the first m-1
    gaps_odd = s[2::2] - s[1::2]  # pairs (1,2), (3,4), ... of the last m-1
    best = None
    for j in range(0, m, 2):  # remove sorted index j: pairs left of it from gaps_even, right of it from gaps_odd
        left, right = gaps_even[: j // 2], gaps_odd[j // 2 :]
        key = (
            float(left.sum() + right.sum()),
            float((left * left).sum() + (right * right).sum()),
            abs(j - m // 2),
        )
        if best is None or key < best[0]:
            best = (key, j)
    j = best[1]
    rest = np.delete(np.arange(m), j)
    pairs = [(int(order[rest[p]]), int(order[rest[p + 1]])) for p in range(0, m - 1, 2)]
    return pairs, int(order[j])


def _place_pairs(pair_values: list[tuple[float, float]], middle, m: int, order: str, seed) -> np.ndarray:
    out = np.empty(m)
    slots = list(range(len(pair_values)))
    flips = [False] * len(pair_values)
    if order == "random":
        rng = as_generator(seed)
        slots = list(rng.permutation(len(pair_values)))
        flips = list(rng.random(len(pair_values)) < 0.5)
    for (a, b), slot, flip in zip(pair_values, slots, flips, strict=True):
        lo, hi = (b, a) if flip else (a, b)
        out[slot], out[m - 1 - slot] = lo, hi
    if middle is not None:
        out[m // 2] = middle
    return out


def _check_order(order, seed):
    order = check_choice("order", order, ORDERS)
    if order == "random" and seed is None:
        raise ValueError("seed must be given for order='random' (an int >= 0, a SeedSequence or a Generator)")
    if order == "ascending" and seed is not None:
        raise ValueError("seed is only used with order='random'; pass order='random' or drop seed")
    return order


def centrosymmetric_pairing(values, *, order: str = "ascending", seed=None) -> np.ndarray:
    """Nearest pairs at mirror positions, the unpaired value (odd count) in the middle (module docstring)."""
    return _pairing(_values("values", values), _check_order(order, seed), seed)


def _pairing(v: np.ndarray, order: str, seed) -> np.ndarray:
    """:func:`centrosymmetric_pairing` of arguments checked already."""
    pairs, left = _nearest(v)
    return _place_pairs([(v[a], v[b]) for a, b in pairs], None if left is None else v[left], v.size, order, seed)


def matched_pairs(values, *, order: str = "ascending", seed=None) -> np.ndarray:
    """Exact centrosymmetry: the nearest pairs, each replaced by its mean, at mirror positions (module docstring)."""
    return _matched(_values("values", values), _check_order(order, seed), seed)


def _matched(v: np.ndarray, order: str, seed) -> np.ndarray:
    """:func:`matched_pairs` of arguments checked already."""
    pairs, left = _nearest(v)
    means = [0.5 * (v[a] + v[b]) for a, b in pairs]
    return _place_pairs([(c, c) for c in means], None if left is None else v[left], v.size, order, seed)


# ----------------------------------------------------------------------------- scoring
def linear_leak(sites, mode: int = 1) -> float:
    """The proxy: share of the sine-mode-``mode`` state outside own mode ``mode`` of a chain with linear values ``sites``.

    ``1 - ω_k² Q_k² / (2 E)`` with ``Q_k = φ_kᵀ T x0`` (one eigenpair,
    :func:`fpulib.studies.own_modes.own_mode`) and ``E`` the quadratic energy of ``x0``
    (:func:`fpulib.studies.own_modes.quadratic_energy`); equal to the share from all own-mode energies (tested).
    """
    t = _values("sites", sites)
    if t.size < 2:
        raise ValueError(f"sites must have at least 2 values, got {t.size}")
    return _leak(t, check_int("mode", mode, minimum=1, maximum=t.size))


def _leak(t: np.ndarray, mode: int) -> float:
    """:func:`linear_leak` of float64 values and a mode checked already."""
    x0, v0 = mode_state(t.size, mode, 1.0)
    w, phi = own_mode_of(t, mode)
    q = float(np.sum(phi * t * x0))
    return float(1.0 - 0.5 * (w * q) ** 2 / float(quadratic_energy_of(t, x0, v0)))


def _proxy_sites(setting: Setting) -> None:
    """Refuse the proxy where it cannot see the placement."""
    if setting.terms == "nonlinear":
        raise ValueError(
            "objective='proxy' sees only the linear values, and this setting has tolerance in the nonlinear "
            "term only (its own modes are the sine modes for every placement): use objective='R'"
        )


def placement_score(metrics) -> float:
    """The R objective of one run (module docstring): R; R − 1 if the mode never exchanged energy; −inf if diverged."""
    if metrics.diverged or np.isnan(metrics.R):
        return -np.inf
    return float(metrics.R) - (1.0 if metrics.depth > EXCHANGE_THRESHOLD else 0.0)


def evaluate_placement(
    setting: Setting, sites=None, bonds=None, *, start="sine", spans=(1,), measures=MEASURES, stop=None
):
    """Simulate the placement and measure it: a :class:`fpulib.studies.own_modes.DrawMeasurement` (sine and/or own modes).

    :func:`fpulib.studies.own_modes.measure_chain` of :func:`chain_from_parts`; ask only for the
    ``measures`` you read (an own measurement keeps the run's states).
    """
    chain = chain_from_parts(setting, sites, bonds)
    return measure_chain(setting, chain, start=start, spans=spans, measures=measures, stop=stop)


@dataclass(frozen=True, eq=False)
class SearchResult:
    """What :func:`search_placement` returns.

    ``score`` is the objective of the best placement (:func:`placement_score`, or ``-leak`` for
    the proxy: larger is better); ``history`` the best score after each step; ``evaluations`` how many placements
    were scored; ``accepted`` how many steps improved.
    """

    sites: np.ndarray | None
    bonds: np.ndarray | None
    score: float
    start_score: float
    history: np.ndarray
    evaluations: int
    accepted: int
    objective: str


def search_placement(
    setting: Setting,
    sites=None,
    bonds=None,
    *,
    objective: str = "proxy",
    iterations: int = 200,
    seed,
    start: str = "sine",
    measure: str = "sine",
    initial: str = "pairing",
) -> SearchResult:
    """Hill-climb over placements of the given parts to maximise ``objective`` (module docstring).

    Starts from ``initial``: ``"pairing"`` (:func:`centrosymmetric_pairing`, ascending) or
    ``"sorted"`` (:func:`sorted_placement`) of each bag.  ``objective="proxy"``
    moves only the sites (the proxy sees nothing else; refused for nonlinear-only tolerance and
    for ``start="own"``, where the leak is 0 by construction); ``"R"`` moves every bag and scores
    each placement by a run (:func:`evaluate_placement`, span 1, started in ``start`` and measured
    in ``measure`` modes).  ``iterations`` steps (1..:data:`MAX_ITERATIONS`), from an explicit ``seed``.
    """
    s = _check_setting(setting)
    sites, bonds = _check_parts(s, sites, bonds)
    objective = check_choice("objective", objective, OBJECTIVES)
    iterations = check_int("iterations", iterations, minimum=1, maximum=MAX_ITERATIONS)
    start = check_choice("start", start, STARTS)
    measure = check_choice("measure", measure, MEASURES)
    rng = as_generator(seed)
    if objective == "proxy":
        _proxy_sites(s)
        if start != "sine":
            raise ValueError(
                "objective='proxy' measures the leak of the sine-mode start: use start='sine' or objective='R'"
            )
    initial = check_choice("initial", initial, INITIALS)
    return _climb(s, sites, bonds, objective, iterations, rng, start, measure, initial)


def _climb(s: Setting, sites, bonds, objective, iterations, rng, start, measure, initial, run=None) -> SearchResult:
    """:func:`search_placement` of arguments checked already; ``run`` (:func:`fpulib.studies.own_modes.sine_run`'s,
    made once for a Monte Carlo) for the sine-mode run of ``objective="R"``.

    The proxy is :func:`_leak` of the sites; R of a sine-mode start measured in sine modes is the one-chain kernel
    on the placed chain (:func:`fpulib.studies.own_modes.measure_sine_one`), the same bits as
    :func:`evaluate_placement`'s, with no check; another start or measure goes through :func:`evaluate_placement`."""
    begin = (
        (lambda v: _pairing(v, "ascending", None)) if initial == "pairing" else (lambda v: np.sort(v, kind="stable"))
    )
    bags = {k: begin(v) for k, v in (("sites", sites), ("bonds", bonds)) if v is not None}
    movable = ["sites"] if objective == "proxy" else sorted(bags)
    sine = objective == "R" and start == "sine" and measure == "sine"
    if sine and run is None:
        run = sine_run(s)

    def score(b):
        if objective == "proxy":
            return -_leak(b["sites"], s.mode)
        if sine:
            m = measure_sine_one(s, _parts_chain(s, b.get("sites"), b.get("bonds")), *run)
        else:
            m = evaluate_placement(s, b.get("sites"), b.get("bonds"), start=start, measures=(measure,))
        return placement_score(m.metrics[measure][0])

    best = score(bags)
    start_score = best
    history = np.empty(iterations)
    accepted = 0
    for it in range(iterations):
        name = movable[int(rng.integers(len(movable)))]
        arr = bags[name]
        m = arr.size
        trial = arr.copy()
        move = int(rng.integers(3))
        if move == 0 and m >= 4:  # neighbouring mirror slots a, a+1 (and their mirrors)
            a = int(rng.integers(m // 2 - 1))
            b = a + 1
            trial[[a, b]] = trial[[b, a]]
            trial[[m - 1 - a, m - 1 - b]] = trial[[m - 1 - b, m - 1 - a]]
        elif move == 1:  # neighbouring positions
            a = int(rng.integers(m - 1))
            trial[[a, a + 1]] = trial[[a + 1, a]]
        else:
            a, b = rng.choice(m, size=2, replace=False)
            trial[[a, b]] = trial[[b, a]]
        candidate = {**bags, name: trial}
        value = score(candidate)
        if value > best:
            bags, best = candidate, value
            accepted += 1
        history[it] = best
    return SearchResult(
        bags.get("sites"),
        bags.get("bonds"),
        float(best),
        float(start_score),
        history,
        iterations + 1,
        accepted,
        objective,
    )


def proxy_rank_check(setting: Setting, bags: int = 4, seed: int = 0, *, placements=("random", "sorted", "pairing")):
    """Spearman's rank correlation between the proxy and the simulated R over placements of a few bags.

    For each of ``bags`` bags (draws of the ensemble ``(setting, bags, seed)``) each placement in
    ``placements`` (``"random"``: the drawn order; ``"sorted"``; ``"pairing"``: the
    centrosymmetric pairing with a random slot order from :func:`fpulib.ensembles.ensemble.draw_seed` ``(seed, bags, d)``) is scored by
    ``-linear_leak`` and by the simulated R (span 1, sine start and measure).  Returns
    ``(rho, p_value, proxy, R)`` (``proxy`` and ``R`` of shape ``(bags, len(placements))``);
    ``rho`` is over all of them pooled.
    """
    from scipy.stats import spearmanr

    s = _check_setting(setting)
    _proxy_sites(s)
    bags = check_int("bags", bags, minimum=1, maximum=10_000)
    allowed = ("random", "sorted", "pairing")
    placements = tuple(check_choice("placements", p, allowed) for p in placements)
    proxy = np.empty((bags, len(placements)))
    R = np.empty_like(proxy)
    for d in range(bags):
        sites, bonds = draw_bag(s, seed, bags, d)
        for j, p in enumerate(placements):
            place = {
                "random": lambda v: v,
                "sorted": sorted_placement,
                "pairing": lambda v, d=d: centrosymmetric_pairing(
                    v, order="random", seed=np.random.default_rng(draw_seed(seed, bags, d))
                ),
            }[p]
            si, bo = place(sites), None if bonds is None else place(bonds)
            proxy[d, j] = -linear_leak(si, s.mode)
            R[d, j] = evaluate_placement(s, si, bo, measures=("sine",)).R()
    ok = np.isfinite(R)
    rho, p_value = spearmanr(proxy[ok], R[ok])
    return float(rho), float(p_value), proxy, R


# ----------------------------------------------------------------------------- Monte Carlo over bags
def _search_best(setting, sites, bonds, rng, objective, steps, run=None):
    """The better start by the objective, then ``steps`` hill-climb steps: ``(sites, bonds)`` (checked already)."""
    found = [_climb(setting, sites, bonds, objective, steps, rng, "sine", "sine", initial, run) for initial in INITIALS]
    best = max(found, key=lambda r: r.score)
    return best.sites if sites is not None else None, best.bonds


#: The placements :func:`compare_placements` knows, in display order (module docstring).
PLACEMENTS = ("random", "sorted", "pairing", "pairing, random slots", "matched", "search (proxy)", "search (R)")


def _placed(name, setting, sites, bonds, rng, steps, run=None):
    """``(sites, bonds)`` of placement ``name`` of one bag; ``rng`` feeds the random choices."""

    def each(f):
        return (None if sites is None else f(sites), None if bonds is None else f(bonds))

    if name == "random":
        return sites, bonds  # the drawn order: the ensemble's draw itself
    # the bag's values are float64 arrays of a checked setting's draw: placed without checking them again
    if name == "sorted":
        return each(lambda v: np.sort(v, kind="stable"))
    if name == "pairing":
        return each(lambda v: _pairing(v, "ascending", None))
    if name == "pairing, random slots":
        return each(lambda v: _pairing(v, "random", rng))
    if name == "matched":
        return each(lambda v: _matched(v, "ascending", None))
    if name == "search (proxy)":
        si, _ = _search_best(setting, sites, bonds, rng, "proxy", steps["proxy"], run)
        return si, None if bonds is None else centrosymmetric_pairing(bonds)
    return _search_best(setting, sites, bonds, rng, "R", steps["R"], run)


@dataclass(frozen=True, eq=False)
class PlacementComparison:
    """R (span 1) and class of each placement of each bag: ``R[name]``, ``labels[name]`` arrays over the bags.

    Bag ``d`` is draw ``d`` of the ensemble ``(setting, bags, seed)`` (:func:`draw_bag`), so
    ``R["random"]`` is that ensemble's R.  ``leak[name]`` is the proxy of each placement (NaN
    where the setting has no linear tolerance); ``depth[name]`` and ``diverged[name]`` the depth and
    the divergence flag of :class:`fpulib.ensembles.recurrence.RecurrenceMetrics`.
    """

    setting: Setting
    seed: int
    placements: tuple[str, ...]
    R: dict
    labels: dict
    leak: dict
    depth: dict
    diverged: dict

    @property
    def bags(self) -> int:
        return int(self.R[self.placements[0]].shape[0])

    def fractions(self, name: str, confidence: float = 0.95) -> dict:
        """Class fractions of one placement with Clopper–Pearson intervals (:func:`fpulib.ensembles.recurrence.class_fractions`)."""
        from ..ensembles.recurrence import class_fractions

        name = check_choice("name", name, self.placements)
        return class_fractions(self.labels[name], confidence)


def compare_placements(
    setting: Setting,
    bags: int = 100,
    seed: int = 0,
    *,
    placements=PLACEMENTS[:5],
    proxy_steps: int = 200,
    R_steps: int = 10,
    workers: int | None = None,
) -> PlacementComparison:
    """Monte Carlo over ``bags`` bags of ``setting``: every placement in ``placements`` simulated and measured.

    Placements (:data:`PLACEMENTS`): ``"random"`` (the drawn order), ``"sorted"``, ``"pairing"``
    (ascending), ``"pairing, random slots"``, ``"matched"``, ``"search (proxy)"`` (the better of
    pairing and sorted by the proxy, then ``proxy_steps`` steps; bonds get the pairing) and
    ``"search (R)"`` (the same on the simulated R with ``R_steps`` steps: ``2 (R_steps + 1)``
    runs per bag).  The random choices of placement ``p`` of bag ``d`` come from
    ``default_rng(draw_seed(seed, bags, d).spawn(7)[PLACEMENTS.index(p)])``: children of the
    bag's seed, independent of the bag's own draw and of the other placements.  The placed
    chains of :data:`BAGS_PER_JOB` bags run together in the batch kernel
    (:func:`fpulib.studies.own_modes.measure_chains`), jobs on threads as in
    :func:`fpulib.ensembles.ensemble.ensemble` (:func:`!fpulib._interrupt.run_jobs`): results do not depend
    on ``workers`` or on the grouping; Ctrl-C stops it.
    """
    import os

    from .._interrupt import StopToken, run_jobs

    s = _check_setting(setting)
    bags = BAGS.check(bags)
    seed = SEED.check(seed)
    if isinstance(placements, str):
        placements = (placements,)
    placements = tuple(check_choice("placements", p, PLACEMENTS) for p in placements)
    if not placements:
        raise ValueError(f"placements must name at least one of {PLACEMENTS}")
    if "search (proxy)" in placements:
        _proxy_sites(s)
    steps = {
        "proxy": check_int("proxy_steps", proxy_steps, minimum=1, maximum=MAX_ITERATIONS),
        "R": check_int("R_steps", R_steps, minimum=1, maximum=MAX_ITERATIONS),
    }
    workers = WORKERS.check((os.cpu_count() or 1) if workers is None else workers)
    run = sine_run(s)  # T_R and the run, resolved once for every bag
    stop = StopToken()
    R = {p: np.full(bags, np.nan) for p in placements}
    labels = {p: np.empty(bags, dtype=object) for p in placements}
    leak = {p: np.full(bags, np.nan) for p in placements}

    depth = {p: np.full(bags, np.nan) for p in placements}
    diverged = {p: np.zeros(bags, dtype=bool) for p in placements}

    groups = [range(a, min(a + BAGS_PER_JOB, bags)) for a in range(0, bags, BAGS_PER_JOB)]

    def job(j):
        return _placement_bags(s, bags, seed, groups[j], placements, steps, stop, run)

    def on_result(j, outs):
        for d, out in zip(groups[j], outs, strict=True):
            for p, (m, lk) in out.items():
                R[p][d], labels[p][d], leak[p][d], depth[p][d], diverged[p][d] = m.R, m.label, lk, m.depth, m.diverged

    run_jobs(job, len(groups), workers, stop, on_result)
    return PlacementComparison(
        s, seed, placements, R, {p: v.astype(str) for p, v in labels.items()}, leak, depth, diverged
    )


def placement_bag(
    setting: Setting, bags: int, seed: int, d: int, placements, proxy_steps: int = 200, R_steps: int = 10, *, stop=None
) -> dict:
    """Bag ``d`` of :func:`compare_placements` ``(setting, bags, seed)``: ``{name: (metrics, leak)}``.

    ``metrics`` is the :class:`fpulib.ensembles.recurrence.RecurrenceMetrics` of the placement (sine start and
    measure, span 1), ``leak`` its :func:`linear_leak` (NaN without linear tolerance).  One bag alone,
    exactly as the Monte Carlo computes it (the same seeds, the same bits): what a recheck of a stored
    bag reruns.  Arguments are not re-checked here beyond the placement names; :func:`compare_placements`
    checks them.
    """
    s = _check_setting(setting)
    steps = {"proxy": proxy_steps, "R": R_steps}
    return _placement_bags(s, bags, seed, [d], placements, steps, stop, sine_run(s))[0]


def placed_chain(setting: Setting, bags: int, seed: int, d: int, placement: str, steps=None):
    """``(chain, leak)``: placement ``placement`` of bag ``d`` of :func:`compare_placements` ``(setting, bags, seed)``.

    The same seeds as the Monte Carlo (children of the bag's seed, module docstring), so the chain is
    the one it ran; ``steps`` (``{"proxy": .., "R": ..}``, default 200 and 10) only matters for the
    searches.  ``leak`` is :func:`linear_leak` (NaN without linear tolerance).
    """
    s = _check_setting(setting)
    steps = {"proxy": 200, "R": 10} if steps is None else steps
    draw_seed(seed, bags, d)  # the checks of the seed, the bag count and the bag
    return _placed_chain(s, bags, seed, d, check_choice("placements", placement, PLACEMENTS), steps)


def _placed_chain(s: Setting, bags: int, seed: int, d: int, placement: str, steps, run=None):
    """:func:`placed_chain` of checked arguments: the same seeds and chain, without checking them again (``run``:
    the Monte Carlo's :func:`fpulib.studies.own_modes.sine_run`, which the searches' runs share)."""
    sites, bonds = _drawn_bag(s, seed, bags, d)
    children = np.random.SeedSequence(seed, spawn_key=(d,)).spawn(len(PLACEMENTS))  # draw_seed(seed, bags, d)'s
    rng = np.random.default_rng(children[PLACEMENTS.index(placement)])
    si, bo = _placed(placement, s, sites, bonds, rng, steps, run)
    lk = _leak(si, s.mode) if (si is not None and s.terms != "nonlinear") else np.nan
    return _parts_chain(s, si, bo), lk


#: Bags whose placed chains one job of :func:`compare_placements` runs together in the batch kernel
#: (5–7 placements a bag: 4 bags are 20–28 chains, in batches of :data:`!fpulib.engine.integrators.splitting.LANES`).
BAGS_PER_JOB = 4


def _placement_bags(s: Setting, bags: int, seed: int, which, placements, steps, stop, run) -> list[dict]:
    """``[{name: (metrics, leak)}]`` for bags ``which``: every placement placed, then all run in the batch kernel
    (``run``: :func:`fpulib.studies.own_modes.sine_run`'s spans and run); the arguments are checked already."""
    chains, leaks, names = [], [], []
    for d in which:
        for p in placements:
            chain, lk = _placed_chain(s, bags, seed, d, p, steps, run)
            chains.append(chain)
            leaks.append(lk)
            names.append((d, p))
    runs = measure_sine(s, chains, *run, stop=stop)
    out = {d: {} for d in which}
    for (d, p), run, lk in zip(names, runs, leaks, strict=True):
        out[d][p] = (run.metrics["sine"][0], lk)
    return [out[d] for d in which]
