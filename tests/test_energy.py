"""fpulib.studies.energy: the conserved H, the loop-work test of conservativeness, divergence statistics."""

import numpy as np
import pytest

import fpulib as F
from fpulib.engine.modes import fundamental_period
from fpulib.ensembles.ensemble import Setting, draw_seed, ensemble
from fpulib.studies import energy as E


def _hand_hamiltonian(t, b, alpha, x, v):
    """H = Σ t_i v_i²/2 + Σ_j [r_j²/2 + α b_j r_j³/3], r_j = t_{j+1} x_{j+1} - t_j x_j, walls x = 0 (loops, no numpy)."""
    n = len(x)
    y = [0.0] + [t[i] * x[i] for i in range(n)] + [0.0]
    kinetic = sum(t[i] * v[i] ** 2 / 2 for i in range(n))
    potential = 0.0
    for j in range(n + 1):
        r = y[j + 1] - y[j]
        potential += r**2 / 2 + alpha * b[j] * r**3 / 3
    return kinetic + potential


def _chains(n=8, percent=10.0, seed=7):
    return {
        "eq2 both": F.tolerant_chain(n, 0.25, percent, terms="both", coupling="symmetric", seed=seed),
        "eq5 nonlinear": F.tolerant_chain(n, 0.25, percent, terms="nonlinear", coupling="asymmetric", seed=seed),
        "eq2 linear": F.tolerant_chain(n, 0.25, percent, terms="linear", coupling="symmetric", seed=seed),
        "eq2 nonlinear": F.tolerant_chain(n, 0.25, percent, terms="nonlinear", coupling="symmetric", seed=seed),
        "eq5 both": F.tolerant_chain(n, 0.25, percent, terms="both", coupling="asymmetric", seed=seed),
    }


@pytest.mark.parametrize("name", ["eq2 both", "eq5 nonlinear"])
def test_hamiltonian_series_matches_the_hand_formula(name):
    chain = _chains()[name]
    res = F.simulate(chain, 200.0, 10.0)
    h = E.hamiltonian_series(res)
    # Eq. 2 both terms: t = linear = nonlinear, b = 1; Eq. 5 nonlinear only: t = 1, b = bonds
    t, b = list(chain.linear), list(chain.bonds)
    hand = [_hand_hamiltonian(t, b, chain.alpha, list(x), list(v)) for x, v in zip(res.x, res.v, strict=True)]
    np.testing.assert_allclose(h, hand, rtol=1e-13)
    assert E.relative_drift(h).max() < 1e-8


@pytest.mark.parametrize("name", ["eq2 both", "eq5 nonlinear"])
def test_hand_hamiltonian_generates_the_equations_of_motion(name):
    # M a(x) = -∇U(x) with M = t (the kinetic masses): finite differences of the hand formula
    chain = _chains()[name]
    x = np.random.default_rng(1).normal(scale=0.3, size=chain.n)
    t, b = list(chain.linear), list(chain.bonds)
    grad = np.empty(chain.n)
    h = 1e-6
    for i in range(chain.n):
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        zero = [0.0] * chain.n
        grad[i] = (_hand_hamiltonian(t, b, 0.25, list(xp), zero) - _hand_hamiltonian(t, b, 0.25, list(xm), zero)) / (
            2 * h
        )
    np.testing.assert_allclose(E.mass_weighted_force(chain, x), -grad, atol=1e-8)


def test_hamiltonian_refused_for_a_non_conservative_variant():
    res = F.simulate(_chains()["eq2 linear"], 10.0, 1.0)
    with pytest.raises(ValueError, match="not conservative"):
        E.hamiltonian_series(res)


def test_loop_work_vanishes_exactly_for_the_hamiltonian_chains_only():
    chains = _chains(n=16)
    chains["eq1"] = F.eq1_homogeneous(16, 0.25)
    for name, chain in chains.items():
        lw = E.loop_work(chain, radius=0.5)
        assert lw.scale > 1e-3
        if chain.is_conservative:
            assert abs(lw.relative) < 1e-12, name
        else:
            assert abs(lw.relative) > 1e-5, name


@pytest.mark.parametrize("name", ["eq2 linear", "eq2 nonlinear", "eq5 both", "eq2 both"])
def test_loop_work_equals_stokes_formula_in_a_two_site_plane(name):
    # loop in the (x_i, x_{i+1}) plane: W = π ρ² · 2α b r (ℓ_{i+1} m_i - ℓ_i m_{i+1}), r = m_{i+1}x_{i+1} - m_i x_i
    chain = _chains(n=8)[name]
    ell, m, b = chain.linear, chain.nonlinear, chain.bonds
    center = np.random.default_rng(3).normal(scale=0.5, size=8)
    rho, i = 0.3, 4
    e = np.eye(8)
    lw = E.loop_work(chain, center=center, plane=(e[i], e[i + 1]), radius=rho)
    r = m[i + 1] * center[i + 1] - m[i] * center[i]  # bond i+1 joins sites i and i+1
    expected = np.pi * rho**2 * 2 * chain.alpha * b[i + 1] * r * (ell[i + 1] * m[i] - ell[i] * m[i + 1])
    assert lw.work == pytest.approx(expected, rel=1e-9, abs=1e-16)


def test_loop_work_rejects_bad_input():
    chain = _chains()["eq2 both"]
    with pytest.raises(ValueError, match="radius"):
        E.loop_work(chain, radius=-1.0)
    with pytest.raises(ValueError, match="plane"):
        E.loop_work(chain, plane=(np.ones(8), 2 * np.ones(8)))


@pytest.fixture(scope="module")
def small_ensemble():
    # ±10 % linear terms only at N = 64: some draws escape over the barrier before 1.5 T_R
    setting = Setting(n=64, percent=10.0, terms="linear")
    return ensemble(setting, 12, 0, sample_every=fundamental_period(64), progress=False)


@pytest.mark.slow
def test_divergence_helpers_match_direct_counting(small_ensemble):
    ens = small_ensemble
    t_end = float(ens.t[-1])
    status, stops = [], []
    for d in range(ens.draws):
        chain = ens.setting.chain(np.random.default_rng(draw_seed(0, 12, d)))
        np.testing.assert_array_equal(chain.linear, ens.linear[d])
        res = F.simulate(chain, t_end, fundamental_period(64))
        status.append(res.diverged)
        stops.append(res.t_stop)
    k = sum(status)
    assert k >= 1  # the fixture must contain a divergence to test anything
    frac, lo, hi, k_e, n = E.divergence_fraction(ens)
    assert (k_e, n) == (k, 12) and frac == k / 12 and lo < frac < hi
    expected = np.sort(np.array(stops)[status]) / ens.t_recurrence
    np.testing.assert_allclose(E.divergence_times(ens), expected, rtol=1e-12)
    assert np.all(E.divergence_times(ens) < 1.5)
    # energy ratio: +inf after each stop, finite before; its maximum up to t_max is inf exactly for early divergers
    ratio = E.energy_ratio(ens)
    for d in range(12):
        assert np.all(np.isfinite(ratio[d, : ens.n_valid[d]]))
        assert np.all(np.isinf(ratio[d, ens.n_valid[d] :]))
    t_max = 1.25 * ens.t_recurrence
    early = np.array(status) & (np.array(stops) <= t_max)
    np.testing.assert_array_equal(np.isinf(ratio[:, ens.t <= t_max].max(axis=1)), early)


def test_growth_quantiles_count_diverged_draws_at_the_top(small_ensemble):
    ens = small_ensemble
    q = E.growth_quantiles(ens, (0.0, 0.5, 1.0))
    ratio = E.energy_ratio(ens)
    np.testing.assert_array_equal(q[0], ratio.min(axis=0))
    np.testing.assert_array_equal(q[2], ratio.max(axis=0))
    frac_inf_end = np.mean(np.isinf(ratio[:, -1]))
    assert np.isinf(q[1, -1]) == (frac_inf_end > 0.5)
    assert q[1, 0] == pytest.approx(1.0)


def test_growth_recurrence_correlation_is_spearman_over_finite_draws(small_ensemble):
    ens = small_ensemble
    g = E.growth_at_peak(ens)
    ok = np.isfinite(ens.R)
    assert np.all(np.isnan(g[~ok])) and np.all(np.isfinite(g[ok]))
    rho, _, n = E.growth_recurrence_correlation(ens)
    assert n == ok.sum()
    # Spearman = Pearson of the ranks (no ties)
    ranks = [np.argsort(np.argsort(a)) for a in (ens.R[ok], g[ok])]
    assert rho == pytest.approx(np.corrcoef(*ranks)[0, 1], rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("terms, coupling", [("both", "symmetric"), ("nonlinear", "asymmetric")])
def test_default_integrator_conserves_H_like_tight_dop853(terms, coupling):
    chain = F.tolerant_chain(16, 0.25, 10.0, terms=terms, coupling=coupling, seed=11)
    t_end = 2000.0
    bm6 = F.simulate(chain, t_end, 20.0)  # default: bm6, dt 0.5
    dop = F.simulate(chain, t_end, 20.0, method="DOP853", rtol=1e-12, atol=1e-14)
    assert bm6.method == "bm6" and bm6.options["dt"] == 0.5
    drift_bm6 = E.relative_drift(E.hamiltonian_series(bm6))
    drift_dop = E.relative_drift(E.hamiltonian_series(dop))
    assert drift_bm6.max() < 1e-7
    assert drift_dop.max() < 1e-9
    np.testing.assert_allclose(E.hamiltonian_series(bm6), E.hamiltonian_series(dop), rtol=1e-7)
    np.testing.assert_allclose(bm6.x, dop.x, atol=1e-5)
    # the harmonic energy of the homogeneous modes is not conserved by either
    assert np.ptp(E.harmonic_series(dop)) > 1e3 * drift_dop.max()
