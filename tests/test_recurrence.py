import numpy as np
import pytest
from scipy.stats import binomtest

from fpulib.engine.modes import fundamental_period
from fpulib.ensembles.recurrence import (
    class_fractions,
    classify,
    homogeneous_return,
    recurrence_metrics,
    recurrence_time,
    smoothed_fraction,
)
from fpulib.ensembles.stats import binomial_interval


@pytest.mark.parametrize(("n", "periods", "time"), [(32, 154, 1.01e4), (64, 428, 5.56e4)])
def test_homogeneous_recurrence_time_is_the_known_one(n, periods, time):
    tr = recurrence_time(n, 0.25)
    assert tr / fundamental_period(n) == pytest.approx(periods, abs=2)
    assert tr == pytest.approx(time, rel=0.01)


def test_homogeneous_n64_returns_96_percent():
    assert homogeneous_return(64) == pytest.approx(0.96, abs=0.01)


def test_recurrence_time_refuses_the_linear_chain():
    with pytest.raises(ValueError, match="alpha"):
        recurrence_time(16, 0.0)


def _synthetic(peak, t_peak, tr=1000.0):
    """A fraction that dips to 0.1 and comes back to ``peak`` at ``t_peak`` (Gaussian bump)."""
    t = np.arange(0, 1.6 * tr, 2.0)
    f = 0.1 + 0.9 * np.exp(-((t / (0.2 * tr)) ** 2)) + (peak - 0.1) * np.exp(-(((t - t_peak) / (0.1 * tr)) ** 2))
    return t, f


@pytest.mark.parametrize(("peak", "label"), [(0.95, "recurrence"), (0.65, "weak"), (0.3, "broken")])
def test_metrics_find_the_peak_in_the_window_and_classify_it(peak, label):
    t, f = _synthetic(peak, 1050.0)
    m = recurrence_metrics(t, f, 1000.0, period=10.0)
    assert m.R == pytest.approx(peak, abs=0.01)
    assert m.t_peak == pytest.approx(1050.0, abs=4)
    assert m.depth == pytest.approx(0.1, abs=0.01)
    assert m.label == label


def test_a_peak_outside_the_window_does_not_count():
    t, f = _synthetic(0.95, 1400.0)  # 40 % late: outside the ±25 % window
    assert recurrence_metrics(t, f, 1000.0, period=10.0).R < 0.5
    assert recurrence_metrics(t, f, 1000.0, period=10.0, window=0.45).R == pytest.approx(0.95, abs=0.01)


def test_diverged_runs_are_a_class_of_their_own():
    t, f = _synthetic(0.95, 1000.0)
    m = recurrence_metrics(t[:300], f[:300], 1000.0, period=10.0, t_stop=600.0, diverged=True)
    assert m.label == "diverged" and np.isnan(m.R)
    with pytest.raises(ValueError, match="window"):
        recurrence_metrics(t[:300], f[:300], 1000.0, period=10.0)


def test_smoothing_removes_a_fast_wiggle_but_keeps_the_slow_signal():
    t = np.arange(0, 2000, 1.0)
    slow = 0.5 + 0.4 * np.cos(2 * np.pi * t / 1000)
    f = slow + 0.05 * np.sin(2 * np.pi * t / 20 * 2)  # two wiggles per period of 20
    s = smoothed_fraction(t, f, period=20.0)
    assert np.abs(s - slow)[50:-50].max() < 2e-3


def test_classify_thresholds():
    assert classify(0.8) == "recurrence" and classify(0.7999) == "weak"
    assert classify(0.5) == "weak" and classify(0.4999) == "broken"
    assert classify(0.99, diverged=True) == "diverged"


@pytest.mark.parametrize(("k", "n"), [(0, 100), (3, 100), (85, 100), (100, 100), (7, 13)])
def test_clopper_pearson_interval_matches_scipy(k, n):
    lo, hi = binomial_interval(k, n)
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
    assert lo == pytest.approx(ci.low, abs=1e-9) and hi == pytest.approx(ci.high, abs=1e-9)


def test_class_fractions():
    out = class_fractions(["recurrence"] * 3 + ["broken"])
    assert out["recurrence"][0] == 0.75 and out["weak"][0] == 0.0 and out["broken"][0] == 0.25
    with pytest.raises(ValueError, match="labels"):
        class_fractions(["great"])


def test_a_mode_that_never_gives_its_energy_away_is_no_exchange_not_recurrence():
    t = np.arange(0, 1600.0, 2.0)
    f = 0.9 + 0.05 * np.cos(2 * np.pi * t / 500)  # stays above 0.85: no cycle at all
    m = recurrence_metrics(t, f, 1000.0, period=10.0)
    assert m.R > 0.9 and m.depth > 0.8
    assert m.label == "no exchange"
    assert classify(0.95, depth=0.3) == "recurrence" and classify(0.95, depth=0.6) == "no exchange"


def test_recurrence_time_is_read_back_from_the_results_cache(tmp_path, monkeypatch):
    """A second process (here: a cleared per-process cache) reads T_R instead of integrating again,
    gets the very bits of the search, and another alpha is not served from that entry."""
    import fpulib.ensembles.recurrence as R

    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path))
    R._recurrence_time.cache_clear()
    direct = R._search(16, 0.25, 1, 1.0)
    assert recurrence_time(16, 0.25) == direct[0]
    assert homogeneous_return(16, 0.25) == direct[1]
    R._recurrence_time.cache_clear()

    def no_search(*args):
        raise AssertionError("T_R was integrated again although the results cache holds it")

    monkeypatch.setattr(R, "_search", no_search)
    assert recurrence_time(16, 0.25) == direct[0]
    with pytest.raises(AssertionError, match="integrated again"):
        recurrence_time(16, 0.3)
    R._recurrence_time.cache_clear()


@pytest.mark.parametrize(
    ("n", "alpha", "amplitude"), [(16, 0.25, 1.0), (32, 0.25, 1.0), (64, 0.25, 1.0), (32, 1.0, 1.0), (32, -0.25, 0.2)]
)
def test_the_estimated_recurrence_time_is_within_its_margin(n, alpha, amplitude):
    """The estimate that orders the cheap refusals first is within ESTIMATE_MARGIN of the simulated T_R."""
    from fpulib.ensembles.recurrence import ESTIMATE_MARGIN, estimated_recurrence_time

    est = estimated_recurrence_time(n, alpha, amplitude=amplitude)
    true = recurrence_time(n, alpha, amplitude=amplitude)
    assert 1 / ESTIMATE_MARGIN < est / true < ESTIMATE_MARGIN
    # a short wave (mode past n // MODE_ESTIMATE_SHARE) has no estimate
    assert estimated_recurrence_time(n, alpha, mode=n // 8 + 1, amplitude=amplitude) is None


@pytest.mark.parametrize(("n", "mode"), [(16, 2), (32, 2), (32, 4), (64, 2), (64, 3), (64, 8)])
def test_the_estimate_of_a_higher_mode_is_within_its_margin(n, mode):
    """The long waves' estimate (mode k as mode 1 of a chain k times shorter) against the simulated T_R."""
    from fpulib.ensembles.recurrence import ESTIMATE_MARGIN, estimated_recurrence_time

    est = estimated_recurrence_time(n, 0.25, mode=mode)
    true = recurrence_time(n, 0.25, mode=mode)
    assert 1 / ESTIMATE_MARGIN < est / true < ESTIMATE_MARGIN


def test_a_chain_whose_estimate_is_past_the_search_is_refused_at_once():
    import time

    t = time.monotonic()
    with pytest.raises(ValueError, match=r"1e\+05 T_1.*n=4096.*estimated at 2\.2\de\+05 T_1"):
        recurrence_time(4096)
    assert time.monotonic() - t < 1.0
