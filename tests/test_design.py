"""fpulib.studies.design against synthetic data with known answers and direct counting on a real ensemble."""

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.special import expit

from fpulib.ensembles.ensemble import Setting, ensemble
from fpulib.ensembles.stats import binomial_interval, crossing_tolerance, fit_logistic, fit_power_law, level_tolerance
from fpulib.studies.design import (
    SPAN_128,
    DesignGrid,
    bootstrap_counts,
    build_grid,
    fit_coverage,
    grid_plan,
    law_departure,
    local_exponents,
    recurrence_probability,
    scaling_law,
    tolerance_levels,
)
from fpulib.viz.design import probability_table

PERCENTS = np.array([0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0])


def latent_grid(mu, s, sizes=(16,), draws=100, seed=0):
    """A grid whose draw d keeps recurrence exactly while ln τ < ln τ_d, with ln τ_d = mu + s·Logistic noise.

    Then P(τ) = expit(-(ln τ - mu)/s) exactly, so τ_q = exp(mu - s·logit(q)).  Each size has its own
    (mu, s) if sequences are given.
    """
    rng = np.random.default_rng(seed)
    mu, s = np.broadcast_to(mu, len(sizes)), np.broadcast_to(s, len(sizes))
    shape = (len(sizes), PERCENTS.size, draws)
    R = np.empty(shape)
    for i in range(len(sizes)):
        ln_tau_d = mu[i] + s[i] * rng.logistic(size=draws)
        R[i] = np.where(np.log(PERCENTS)[:, None] < ln_tau_d[None, :], 0.95, 0.3)
    return DesignGrid(
        "symmetric",
        np.array(sizes),
        PERCENTS.copy(),
        R,
        np.zeros(shape),
        np.zeros(shape, dtype=bool),
        np.full(shape[:2], draws),
    )


def test_logistic_fit_recovers_known_curve_and_tau90():
    a_true, b_true = 1.3, -1.7
    x = np.log(PERCENTS)
    n = np.full(x.size, 1e6)
    k = n * expit(a_true + b_true * x)  # expected counts: the MLE is the truth
    a, b = fit_logistic(x, k, n)
    assert a == pytest.approx(a_true, abs=1e-4) and b == pytest.approx(b_true, abs=1e-4)
    tau90 = np.exp((np.log(9) - a_true) / b_true)
    assert level_tolerance(a, b, 0.9) == pytest.approx(tau90, rel=1e-4)
    assert expit(a_true + b_true * np.log(level_tolerance(a, b, 0.9))) == pytest.approx(0.9, abs=1e-6)


def test_plain_mle_matches_scipy_minimiser_and_firth_stays_finite_under_separation():
    x = np.log(PERCENTS)
    k, n = np.array([50, 48, 45, 30, 12, 2, 0]), np.full(7, 50)

    def nll(theta):
        p = np.clip(expit(theta[0] + theta[1] * x), 1e-300, 1 - 1e-16)
        return -(k * np.log(p) + (n - k) * np.log1p(-p)).sum()

    ref = minimize(nll, [0.0, -1.0], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 5000})
    a, b = fit_logistic(x, k, n, firth=False)
    assert a == pytest.approx(ref.x[0], abs=1e-5) and b == pytest.approx(ref.x[1], abs=1e-5)
    # perfectly separated counts: ML diverges, Firth gives a finite, steep, decreasing curve between the cells
    k_sep = np.array([50, 50, 50, 0, 0, 0, 0])
    a, b = fit_logistic(x, k_sep, n)
    assert np.isfinite(a) and np.isfinite(b) and b < -3
    assert 0.5 < level_tolerance(a, b, 0.5) < 1.0


def test_firth_fit_solves_the_modified_score_equation():
    x = np.log(PERCENTS)
    k, n = np.array([20, 20, 19, 15, 6, 1, 0]), np.array([20, 20, 20, 20, 20, 20, 10])
    a, b = fit_logistic(x, k, n)
    pi = expit(a + b * x)
    w = n * pi * (1 - pi)
    X = np.column_stack([np.ones_like(x), x])
    info = X.T @ (w[:, None] * X)
    h = w * np.einsum("ij,jk,ik->i", X, np.linalg.inv(info), X)
    score = X.T @ (k - n * pi + h * (0.5 - pi))
    assert np.abs(score).max() < 1e-8


def test_crossing_tolerance_is_exact_for_a_fraction_linear_in_log_tau_and_pools_violators():
    n = np.full(7, 100)
    f = np.clip(1.0 - 0.2 * np.log(PERCENTS / 0.1), 0, 1)  # 1 at 0.1 %, falls 0.2 per unit ln τ
    tau = crossing_tolerance(PERCENTS, f * n, n, 0.9)
    assert tau == pytest.approx(0.1 * np.exp(0.5), rel=1e-12)
    # a violation (0.8 then 0.9) is pooled to 0.85 each, so the 0.9 crossing lies between 0.1 and 0.25
    k = np.array([100, 80, 90, 50, 0, 0, 0])
    g = 0.85
    expect = np.exp(np.log(0.1) + (1.0 - 0.9) / (1.0 - g) * (np.log(0.25) - np.log(0.1)))
    assert crossing_tolerance(PERCENTS, k, n, 0.9) == pytest.approx(expect, rel=1e-12)
    assert np.isnan(crossing_tolerance(PERCENTS, np.full(7, 100), n, 0.9))  # never drops: beyond the grid


def test_power_law_fit_recovers_exponent_and_its_standard_error():
    sizes = np.array([8, 16, 32, 64, 128])
    c, q, se = fit_power_law(sizes, 3.0 * sizes**-1.5)
    assert c == pytest.approx(3.0, rel=1e-10) and q == pytest.approx(1.5, rel=1e-10) and se < 1e-8
    noise = np.array([0.05, -0.03, 0.02, -0.04, 0.01])
    c, q, se = fit_power_law(sizes, 3.0 * sizes**-1.5 * np.exp(noise))
    x, y = np.log(sizes), np.log(3.0) - 1.5 * np.log(sizes) + noise
    resid = y - np.polyval(np.polyfit(x, y, 1), x)
    assert se == pytest.approx(np.sqrt(resid @ resid / 3 / ((x - x.mean()) ** 2).sum()), rel=1e-6)


def test_bootstrap_keeps_common_random_numbers():
    """Each draw succeeds below its own τ_d, so every resample must give counts non-increasing in τ."""
    grid = latent_grid(np.log(1.0), 0.5)
    kb = bootstrap_counts(grid, n_boot=300, seed=1)
    assert kb.shape == (300, 1, 7)
    assert np.all(np.diff(kb[:, 0], axis=1) <= 0)
    k, _ = grid.counts()
    assert abs(kb[:, 0].mean(axis=0) - k[0]).max() < 3  # the bootstrap mean sits on the data


@pytest.mark.slow
def test_bootstrap_interval_covers_the_true_tau90():
    mu, s, level = np.log(1.0), 0.6, 0.9
    truth = np.exp(mu - s * np.log(level / (1 - level)))
    hits = [
        (lambda r: r.low[0] <= truth <= r.high[0])(tolerance_levels(latent_grid(mu, s, seed=i), level, n_boot=200))
        for i in range(120)
    ]
    assert 0.8 <= np.mean(hits) <= 0.98  # nominal 90 %


@pytest.mark.slow
def test_scaling_law_recovers_a_planted_exponent():
    sizes = (8, 16, 32, 64, 128)
    s, level = 0.3, 0.9
    tau_true = 6.0 * np.array(sizes, dtype=float) ** -0.8
    mu = np.log(tau_true) + s * np.log(level / (1 - level))
    lv = tolerance_levels(latent_grid(mu, s, sizes=sizes, draws=400, seed=3), level, n_boot=300)
    law = scaling_law(lv)
    assert law["q_low"] <= 0.8 <= law["q_high"]
    assert law["q"] == pytest.approx(0.8, abs=0.12)
    assert np.all(np.abs(np.log(lv.tau / tau_true)) < 0.25)


def _with_ideal(grid, ideal, scale):
    """The grid with its R multiplied by ``scale`` (per size) and ``ideal`` as the ideal returns."""
    return DesignGrid(
        grid.coupling,
        grid.sizes,
        grid.percents,
        grid.R * np.asarray(scale, dtype=float)[:, None, None],
        grid.depth,
        grid.diverged,
        grid.draws,
        np.asarray(ideal, dtype=float),
    )


@pytest.mark.slow
def test_tau_is_not_defined_where_the_ideal_chain_fails_the_threshold_and_the_relative_statistic_is():
    """Size 2's R is scaled by 0.78 / 0.95 (its ideal chain returns 0.78 < 0.8): the absolute τ_90 there is
    NaN (not fitted), the relative one (R / 0.78) equals the unscaled grid's τ_90 exactly."""
    sizes = (16, 32)
    base = latent_grid(np.log([2.0, 0.7]), 0.4, sizes=sizes, draws=200, seed=5)
    ref = tolerance_levels(base, 0.9, n_boot=50)
    scale = [1.0, 0.78 / 0.95]
    grid = _with_ideal(base, [0.95, 0.78], scale)
    absolute = tolerance_levels(grid, 0.9, n_boot=50)
    assert absolute.defined.tolist() == [True, False]
    assert np.isnan([absolute.tau[1], absolute.low[1], absolute.high[1], absolute.crossing[1]]).all()
    assert not absolute.inside[1] and absolute.tau[0] == pytest.approx(ref.tau[0], rel=1e-9)
    relative = tolerance_levels(_with_ideal(base, [0.95, 0.95], [1.0, 1.0]), 0.9, n_boot=50, relative=True)
    rel = tolerance_levels(grid, 0.9, n_boot=50, relative=True)
    assert rel.defined.all() and rel.tau[1] == pytest.approx(relative.tau[1], rel=1e-12)
    assert rel.tau[1] == pytest.approx(ref.tau[1], rel=1e-12)  # R / 0.78 >= 0.8 exactly where base R >= 0.8 · 0.95
    with pytest.raises(ValueError, match=r"threshold must be <= 0.780 for n = 32"):
        recurrence_probability(grid, 32, 1.0, 0.8)
    with pytest.raises(ValueError, match="needs the ideal chain's return"):
        base.success(relative=True)


@pytest.mark.slow
def test_law_departure_and_local_exponents_see_a_planted_bend():
    """τ_90 = 6 N^-0.8 up to N = 64, then falling as N^-1.6: the law of N <= 64 holds at 64 and misses at 256."""
    sizes = (8, 16, 32, 64, 128, 256)
    s, level = 0.3, 0.9
    n = np.array(sizes, dtype=float)
    tau_true = np.where(n <= 64, 6.0 * n**-0.8, 6.0 * 64**-0.8 * (n / 64) ** -1.6)
    mu = np.log(tau_true) + s * np.log(level / (1 - level))
    grid = latent_grid(mu, s, sizes=sizes, draws=400, seed=3)
    grid = DesignGrid(
        grid.coupling, grid.sizes, np.geomspace(0.005, 10, 12), *_spread(grid, np.geomspace(0.005, 10, 12), mu, s)
    )
    lv = tolerance_levels(grid, level, n_boot=300)
    law = scaling_law(lv, max_n=64)
    assert law["sizes"].tolist() == [8, 16, 32, 64] and law["q_low"] <= 0.8 <= law["q_high"]
    lo64 = law_departure(lv, law, 64)
    assert lo64[1] <= 1.0 <= lo64[2]
    r256 = law_departure(lv, law, 256)
    assert r256[2] < 1.0 and r256[0] == pytest.approx(4**-0.8, rel=0.3)
    local = {(a, b): (q, lo, hi) for a, b, q, lo, hi in local_exponents(lv)}
    assert local[8, 16][1] <= 0.8 <= local[8, 16][2]
    assert local[128, 256][1] <= 1.6 <= local[128, 256][2] and local[128, 256][1] > 0.8
    with pytest.raises(ValueError, match="n must be one of the sizes"):
        law_departure(lv, law, 100)
    with pytest.raises(ValueError, match="two sizes at least"):
        scaling_law(lv, max_n=8)


def _spread(grid, percents, mu, s, draws=400, seed=3):
    """R, depth, diverged, draws of a latent grid on other tolerances (as latent_grid, same seed)."""
    rng = np.random.default_rng(seed)
    shape = (grid.sizes.size, percents.size, draws)
    R = np.empty(shape)
    for i in range(grid.sizes.size):
        ln_tau_d = mu[i] + s * rng.logistic(size=draws)
        R[i] = np.where(np.log(percents)[:, None] < ln_tau_d[None, :], 0.95, 0.3)
    return R, np.zeros(shape), np.zeros(shape, dtype=bool), np.full(shape[:2], draws)


@pytest.fixture(scope="module")
def real_grid():
    ens = {
        (n, p): ensemble(Setting(n=n, percent=p), draws=12, seed=0, progress=False)
        for n in (8, 16)
        for p in (2.0, 10.0)
    }
    return ens, build_grid("symmetric", ens)


def test_probability_lookup_counts_a_real_ensemble_directly(real_grid):
    ens, grid = real_grid
    for (n, p), e in ens.items():
        for thr in (0.8, 0.9):
            k = int(np.sum((e.labels != "diverged") & (e.depth <= 0.5) & (e.R >= thr)))
            if thr == 0.8:
                assert k == int(np.sum(e.labels == "recurrence"))
            res = recurrence_probability(grid, n, p, thr, n_boot=50)
            assert res["count"][:2] == (k, 12)
            assert res["count"][2:] == pytest.approx(binomial_interval(k, 12, 0.9))
            assert 0.0 <= res["fit"][1] <= res["fit"][0] <= res["fit"][2] <= 1.0
    assert recurrence_probability(grid, 11, 5.0, n_boot=20)["count"] is None
    k8 = int(np.sum(ens[8, 10.0].labels == "recurrence"))
    assert f"{k8 / 12:.0%}" in probability_table(grid).splitlines()[2].split("|")[-2]


def test_logit_interpolation_in_log_n_sits_between_the_neighbouring_sizes():
    grid = latent_grid([np.log(3.0), np.log(0.5)], 0.4, sizes=(8, 32))
    p8 = recurrence_probability(grid, 8, 1.0, n_boot=20)["fit"][0]
    p32 = recurrence_probability(grid, 32, 1.0, n_boot=20)["fit"][0]
    p16 = recurrence_probability(grid, 16, 1.0, n_boot=20)["fit"][0]
    logit = np.log([p / (1 - p) for p in (p8, p16, p32)])
    assert logit[1] == pytest.approx(0.5 * (logit[0] + logit[2]), rel=1e-9)  # ln 16 is midway between ln 8 and ln 32


def test_bad_input_names_the_parameter():
    grid = latent_grid(0.0, 0.5, sizes=(8, 32))
    with pytest.raises(ValueError, match="n must be"):
        recurrence_probability(grid, 4, 1.0)
    with pytest.raises(ValueError, match="percent must be"):
        recurrence_probability(grid, 16, 20.0)
    partial = DesignGrid(
        grid.coupling,
        grid.sizes,
        grid.percents,
        grid.R,
        grid.depth,
        grid.diverged,
        np.where(np.arange(7) < 5, grid.draws, 0) * np.array([[1], [0]]) + grid.draws * np.array([[0], [1]]),
    )
    with pytest.raises(ValueError, match="percent must lie in"):
        recurrence_probability(partial, 16, 7.0)  # N = 8 was computed only up to 2 %: no extrapolation
    with pytest.raises(ValueError, match="threshold must be"):
        recurrence_probability(grid, 16, 1.0, 0.99)
    with pytest.raises(ValueError, match="level must be"):
        tolerance_levels(grid, 1.0)
    with pytest.raises(ValueError, match="coupling must be"):
        grid_plan("diagonal")
    with pytest.raises(ValueError, match="k and n"):
        fit_logistic(np.log(PERCENTS), np.full(7, 5), np.full(7, 4))
    with pytest.raises(ValueError, match="power law"):
        fit_power_law([8, 16], [1.0, np.nan])


def test_grid_plan_reuses_the_book_ensembles():
    plan = grid_plan("symmetric")
    by = {(s.n, s.percent): d for s, d in plan}
    assert by[64, 1.0] == 100 and by[128, 5.0] == 100 and by[128, 0.25] == 50
    assert (128, 10.0) not in by and (32, 20.0) not in by and by[8, 20.0] == 100
    assert len(by) == 4 * 7 + 4 + 2
    assert all(s.terms == "both" and s.alpha == 0.25 and s.mode == 1 for s, _ in plan)


def test_fit_coverage_counts_cells_against_a_hand_check():
    grid = latent_grid(np.log(1.0), 0.5, draws=200, seed=5)
    lv = tolerance_levels(grid, n_boot=20)
    inside, cells = fit_coverage(grid, lv)
    k, _ = grid.counts()
    p = expit(lv.a[0] + lv.b[0] * np.log(PERCENTS))
    expect = sum(lo <= pi <= hi for pi, (lo, hi) in zip(p, (binomial_interval(int(a), 200) for a in k[0]), strict=True))
    assert (inside, cells) == (expect, 7) and inside >= 6  # the true curve is logistic: the fit passes nearly every bar


def test_shorter_run_of_the_n128_cells_leaves_every_metric_unchanged():
    """design_grid runs the new N = 128 cells to SPAN_128 T_R: R, depth and class must equal a 1.5 T_R run's."""
    s = Setting(n=16, percent=10.0)
    full = ensemble(s, 6, 0, progress=False)
    short = ensemble(s, 6, 0, t_end=SPAN_128 * s.recurrence_time(), progress=False)
    assert SPAN_128 > 1.25
    np.testing.assert_array_equal(full.R, short.R)
    np.testing.assert_array_equal(full.depth, short.depth)
    np.testing.assert_array_equal(full.labels, short.labels)
