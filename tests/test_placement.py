"""Placements of a bag of parts: the nearest pairing against brute force, symmetry, the search, the bags."""

import itertools

import numpy as np
import pytest

from fpulib.engine.models import mode_initial_state
from fpulib.engine.modes import mode_matrix
from fpulib.ensembles.ensemble import Setting
from fpulib.studies.own_modes import own_mode_energies, own_modes
from fpulib.studies.placement import (
    bag_sizes,
    centrosymmetric_pairing,
    chain_from_parts,
    draw_bag,
    evaluate_placement,
    linear_leak,
    matched_pairs,
    nearest_pairing,
    proxy_rank_check,
    random_placement,
    search_placement,
    sorted_placement,
)


# The brute-force oracles of the pairing tests (independent of the module's sorted-gap search).
def pairing_cost(values, pairs) -> tuple[float, float]:
    """``(Σ |a-b|, Σ (a-b)²)`` over ``pairs`` (index pairs into ``values``)."""
    v = np.asarray(values, dtype=float)
    d = np.array([v[a] - v[b] for a, b in pairs], dtype=float)
    return float(np.abs(d).sum()), float((d * d).sum())


def is_centrosymmetric(values, *, atol: float = 0.0) -> bool:
    """True when ``|v[p] - v[m-1-p]| <= atol`` for every position ``p``."""
    v = np.asarray(values, dtype=float)
    return bool(np.all(np.abs(v - v[::-1]) <= atol))


def all_pairings(indices):
    """Every perfect pairing of an even number of ``indices`` (a generator of lists of pairs)."""
    indices = list(indices)
    assert len(indices) % 2 == 0
    if not indices:
        yield []
        return
    first, rest = indices[0], indices[1:]
    for k in range(len(rest)):
        for tail in all_pairings(rest[:k] + rest[k + 1 :]):
            yield [(first, rest[k]), *tail]


VARIANTS = [(c, t) for c in ("symmetric", "asymmetric") for t in ("both", "linear", "nonlinear")]


def _bag(m, seed):
    return 1 + 0.05 * np.random.default_rng(seed).standard_normal(m)


def test_all_pairings_counts():
    # (m-1)!! perfect pairings, each a partition of the indices
    for m, count in ((2, 1), (4, 3), (6, 15), (8, 105)):
        pairings = list(all_pairings(range(m)))
        assert len(pairings) == count
        assert all(sorted(i for p in pr for i in p) == list(range(m)) for pr in pairings)


@pytest.mark.parametrize("m", [2, 4, 6, 8])
@pytest.mark.parametrize("seed", range(5))
def test_nearest_pairing_is_optimal_even(m, seed):
    """Brute force over every perfect pairing: sorted neighbours minimise Σ|a-b| and Σ(a-b)²."""
    v = _bag(m, seed)
    pairs, left = nearest_pairing(v)
    assert left is None
    ours = pairing_cost(v, pairs)
    costs = np.array([pairing_cost(v, p) for p in all_pairings(range(m))])
    assert ours[0] <= costs[:, 0].min() + 1e-14
    assert ours[1] <= costs[:, 1].min() + 1e-15


@pytest.mark.parametrize("m", [1, 3, 5, 7])
@pytest.mark.parametrize("seed", range(5))
def test_nearest_pairing_is_optimal_odd(m, seed):
    """Brute force over every leftover and every pairing of the rest: minimal Σ|a-b|."""
    v = _bag(m, 100 + seed)
    pairs, left = nearest_pairing(v)
    assert left is not None and sorted([left, *itertools.chain(*pairs)]) == list(range(m))
    best = min(pairing_cost(v, p)[0] for j in range(m) for p in all_pairings([i for i in range(m) if i != j]))
    assert pairing_cost(v, pairs)[0] <= best + 1e-14


def test_nearest_pairing_pairs_equal_values():
    pairs, left = nearest_pairing([3.0, 1.0, 2.0, 1.0, 3.0])
    assert left == 2 and pairs == [(1, 3), (0, 4)]


@pytest.mark.parametrize("m", [6, 7, 16, 17])
def test_centrosymmetric_input_stays_centrosymmetric(m):
    half = _bag((m + 1) // 2, m)
    v = np.concatenate([half, half[: m // 2][::-1]])
    assert is_centrosymmetric(v)
    shuffled = random_placement(v, 5)
    for out in (
        centrosymmetric_pairing(shuffled),
        centrosymmetric_pairing(shuffled, order="random", seed=3),
        matched_pairs(shuffled),
    ):
        assert is_centrosymmetric(out)
        np.testing.assert_array_equal(np.sort(out), np.sort(v))


@pytest.mark.parametrize("m", [8, 9])
def test_pairing_places_the_nearest_pairs_at_mirror_positions(m):
    v = _bag(m, 42)
    out = centrosymmetric_pairing(v)
    np.testing.assert_array_equal(np.sort(out), np.sort(v))  # a placement: the same parts
    mirror = [(p, m - 1 - p) for p in range(m // 2)]
    assert pairing_cost(out, mirror) == pytest.approx(pairing_cost(v, nearest_pairing(v)[0]), rel=1e-14)
    # ascending: pair means increase from the walls inwards, the smaller value on the left
    means = [(out[a] + out[b]) / 2 for a, b in mirror]
    assert means == sorted(means) and all(out[a] <= out[b] for a, b in mirror)
    if m % 2:
        assert out[m // 2] == v[nearest_pairing(v)[1]]


def test_matched_pairs_are_exact_and_keep_the_mean():
    v = _bag(11, 3)
    out = matched_pairs(v)
    assert is_centrosymmetric(out)
    assert out.mean() == pytest.approx(v.mean(), rel=1e-14)
    assert np.std(out) <= np.std(v)


def test_random_and_sorted_placements():
    v = _bag(10, 1)
    a, b = random_placement(v, 7), random_placement(v, 7)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(np.sort(a), np.sort(v))
    assert np.all(np.diff(sorted_placement(v)) >= 0) and np.all(np.diff(sorted_placement(v, descending=True)) <= 0)


def test_leak_matches_full_own_mode_computation_and_vanishes_by_symmetry():
    t = _bag(16, 9)
    x0, v0 = mode_initial_state(16, 1, 1.0)
    e = own_mode_energies(own_modes(t), x0, v0)
    assert linear_leak(t) == pytest.approx(1 - e[0] / e.sum(), rel=1e-10)
    assert abs(linear_leak(np.ones(16))) < 1e-13
    # centrosymmetric chain: the (symmetric) sine mode 1 has no energy in the antisymmetric own modes
    sym = matched_pairs(t)
    e = own_mode_energies(own_modes(sym), x0, v0)
    assert e[1::2].sum() < 1e-28 * e.sum()
    # while a random placement of the same parts has some
    e = own_mode_energies(own_modes(t), x0, v0)
    assert e[1::2].sum() > 1e-8 * e.sum()


@pytest.mark.parametrize("coupling, terms", VARIANTS)
def test_bags_rebuild_the_ensemble_draw(coupling, terms):
    s = Setting(n=8, percent=5.0, coupling=coupling, terms=terms)
    sites, bonds = draw_bag(s, 4, 10, 3)
    assert {k: len(v) for k, v in (("sites", sites), ("bonds", bonds)) if v is not None} == bag_sizes(s)
    a, b = chain_from_parts(s, sites, bonds), s.draw(4, 10, 3)
    for name in ("linear", "nonlinear", "bonds", "x0", "v0"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_proxy_search_never_worsens_and_is_reproducible():
    s = Setting(n=16, percent=10.0)
    sites, _ = draw_bag(s, 0, 1, 0)
    r1 = search_placement(s, sites, objective="proxy", iterations=150, seed=3, initial="sorted")
    r2 = search_placement(s, sites, objective="proxy", iterations=150, seed=3, initial="sorted")
    np.testing.assert_array_equal(r1.sites, r2.sites)
    assert np.all(np.diff(r1.history) >= 0) and r1.score >= r1.start_score
    assert r1.score == pytest.approx(-linear_leak(r1.sites), rel=1e-12)
    assert -r1.start_score == pytest.approx(linear_leak(sorted_placement(sites)), rel=1e-12)
    np.testing.assert_array_equal(np.sort(r1.sites), np.sort(sites))


def test_R_search_scores_by_simulation():
    s = Setting(n=8, percent=10.0, coupling="asymmetric", terms="both")
    sites, bonds = draw_bag(s, 0, 1, 0)
    r = search_placement(s, sites, bonds, objective="R", iterations=3, seed=1)
    assert r.score == evaluate_placement(s, r.sites, r.bonds).R()
    assert r.score >= evaluate_placement(s, centrosymmetric_pairing(sites), centrosymmetric_pairing(bonds)).R()
    np.testing.assert_array_equal(np.sort(r.bonds), np.sort(bonds))


def test_proxy_rank_check_shapes_and_R():
    s = Setting(n=8, percent=10.0)
    rho, _p, proxy, R = proxy_rank_check(s, bags=2, seed=0)
    assert proxy.shape == R.shape == (2, 3) and -1 <= rho <= 1
    sites, _ = draw_bag(s, 0, 2, 1)
    assert R[1, 1] == evaluate_placement(s, sorted_placement(sites)).R()


def test_bad_inputs():
    s = Setting(n=8)
    with pytest.raises(ValueError, match="seed must be given"):
        centrosymmetric_pairing(_bag(8, 0), order="random")
    with pytest.raises(ValueError, match="order must be one of"):
        centrosymmetric_pairing(_bag(8, 0), order="outside-in")
    with pytest.raises(ValueError, match="only values > 0"):
        sorted_placement([1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="sites must have shape"):
        chain_from_parts(s, _bag(7, 0))
    with pytest.raises(ValueError, match="bonds must be None"):
        chain_from_parts(s, _bag(8, 0), _bag(9, 0))
    with pytest.raises(ValueError, match="bonds must be given"):
        chain_from_parts(Setting(n=8, coupling="asymmetric"), _bag(8, 0))
    with pytest.raises(ValueError, match="use objective='R'"):
        search_placement(Setting(n=8, terms="nonlinear"), _bag(8, 0), seed=0)
    with pytest.raises(TypeError, match="setting must be"):
        bag_sizes("symmetric")
    assert mode_matrix(8).shape == (8, 8)  # the sine basis the leak is measured from


def test_compare_placements_against_direct_runs():
    from fpulib.ensembles.ensemble import simulate_draw
    from fpulib.studies.placement import PLACEMENTS, compare_placements, placement_bag
    from fpulib.studies.recovery import RUN_LENGTH

    s = Setting(n=8, percent=10.0)
    a = compare_placements(s, bags=2, seed=5, placements=PLACEMENTS, proxy_steps=5, R_steps=1, workers=1)
    b = compare_placements(s, bags=2, seed=5, placements=PLACEMENTS, proxy_steps=5, R_steps=1, workers=2)
    for p in PLACEMENTS:
        np.testing.assert_array_equal(a.R[p], b.R[p])  # independent of the worker count
    for d in range(2):  # and of the grouping of bags into batch-kernel jobs
        alone = placement_bag(s, 2, 5, d, PLACEMENTS, 5, 1)
        assert {p: alone[p][0].R for p in PLACEMENTS} == {p: a.R[p][d] for p in PLACEMENTS}
    for d in range(2):
        _, metrics = simulate_draw(s, d, seed=5, draws=2, span=RUN_LENGTH)
        assert a.R["random"][d] == metrics.R  # the ensemble's own draw, bit for bit
        sites, _ = draw_bag(s, 5, 2, d)
        assert a.R["sorted"][d] == evaluate_placement(s, sorted_placement(sites)).R()
        assert a.R["matched"][d] == evaluate_placement(s, matched_pairs(sites)).R()
        assert a.leak["pairing"][d] == linear_leak(centrosymmetric_pairing(sites))

    def score(p):  # placement_score from the stored R and class
        return a.R[p] - (a.labels[p] == "no exchange")

    assert np.all(score("search (R)") >= np.maximum(score("sorted"), score("pairing")))  # climbs from the better
    assert sum(f[0] for f in a.fractions("random").values()) == pytest.approx(1.0)


def test_placement_score_ranks_no_exchange_below_exchange():
    from fpulib.ensembles.recurrence import RecurrenceMetrics
    from fpulib.studies.placement import placement_score

    ok = RecurrenceMetrics(0.6, 1.0, 0.1, False, 2.0, "weak")
    stayed = RecurrenceMetrics(0.99, 1.0, 0.9, False, 2.0, "no exchange")
    gone = RecurrenceMetrics(float("nan"), float("nan"), 0.1, True, 0.5, "diverged")
    assert placement_score(ok) == 0.6 and placement_score(stayed) == pytest.approx(-0.01)
    assert placement_score(gone) == -np.inf
