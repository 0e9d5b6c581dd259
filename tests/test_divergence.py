"""Non-conservative variants can escape over the cubic barrier: reported as diverged, never as NaN data."""

import numpy as np
import pytest

import fpulib as F
from fpulib.ensembles.recurrence import recurrence_time


def _escaping_chain():
    # a ±10 % linear-only draw (Eq. 2) whose energy grows until a bond escapes, found by a scan of seeds
    return F.tolerant_chain(64, 0.25, 10.0, terms="linear", coupling="symmetric", seed=1)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["bm6", "yoshida4", pytest.param("DOP853", marks=pytest.mark.long)])
def test_an_escaping_draw_is_reported_as_diverged(method):
    chain = _escaping_chain()
    t_end = 1.5 * recurrence_time(64)
    if method == "DOP853":
        t_end = 5e4  # the escape is near t ≈ 4e4 (chaotic: each method escapes at a slightly different time)
    res = F.simulate(chain, t_end, 50.0, method=method, rtol=1e-9, atol=1e-11)
    assert res.diverged and not res.success
    assert res.status == 1 and "barrier" in res.message
    assert np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.v))
    assert 3e4 < res.t_stop < 5e4
    assert res.t[-1] <= res.t_stop
    # its harmonic energy grew before the escape (not conservative)
    e = F.harmonic_energy(res.x, res.v)
    assert e[-1] > 5 * e[0]


def test_a_chain_started_past_the_barrier_stops_at_once():
    x0 = np.zeros(8)
    x0[3] = 6.0  # bond 4-5 stretched by -6 < -1/alpha = -4
    res = F.simulate(F.eq1_homogeneous(8, 0.25, x0=x0), 100.0, 1.0)
    assert res.status == 1
    assert res.t_stop == 0.0 and res.nfev == 0 and len(res.t) == 1  # checked before the first step


def test_conservative_chain_with_energy_below_the_barrier_never_diverges():
    res = F.simulate(F.eq1_homogeneous(16, 0.25), 2e4, 100.0)
    assert res.success and res.t_stop == res.t[-1] == 2e4


@pytest.mark.slow  # several seconds: make unit runs it, make unit-fast does not
def test_the_fixed_step_dop853_of_the_solver_check_matches_scipys_adaptive_dop853():
    from fpulib.studies.energy import CHECK_STEP, rk8_run

    chain = F.tolerant_chain(16, 0.25, 10.0, terms="linear", coupling="symmetric", seed=3)
    ref = F.simulate(chain, 1000.0, 50.0, method="DOP853", rtol=1e-12, atol=1e-14)
    run = rk8_run(chain, 1000.0, 50.0, h=CHECK_STEP)
    assert run["status"] == F.engine.status.Status.OK and run["t_stop"] == 1000.0
    assert np.array_equal(run["t"], ref.t)
    assert np.abs(run["x"] - ref.x).max() <= 1e-10 and np.abs(run["v"] - ref.v).max() <= 1e-10
    # order 8: halving the step cuts the error against a much finer run by about 2^8
    fine = rk8_run(chain, 200.0, 50.0, h=0.05)
    errs = [np.abs(rk8_run(chain, 200.0, 50.0, h=h)["x"][-1] - fine["x"][-1]).max() for h in (0.8, 0.4)]
    assert np.log2(errs[0] / errs[1]) == pytest.approx(8, abs=1.0)


@pytest.mark.slow
def test_the_fixed_step_dop853_reports_a_chain_past_the_barrier():
    from fpulib.studies.energy import rk8_run

    chain = F.eq2_symmetric(4, 0.25, linear=np.full(4, 1.05), x0=np.array([-4.4, 0.0, 0.0, 0.0]), v0=np.zeros(4))
    run = rk8_run(chain, 10.0, 1.0)
    assert run["status"] == F.engine.status.Status.BARRIER and len(run["t"]) == 1 and run["t_stop"] == 1.0


def _engine_draws(setting, draws):
    from fpulib.ensembles.ensemble import simulate_draw

    return [simulate_draw(setting, d)[1] for d in range(draws)]


def test_the_solver_check_measures_like_the_ensemble_on_a_small_chain():
    from fpulib.ensembles.ensemble import Setting
    from fpulib.studies.energy import solver_check

    s = Setting(n=16, percent=10.0, terms="linear", coupling="symmetric")
    chk = solver_check(s, 3)
    assert set(chk) == {"draw", "R", "label", "t_stop", "diverged", "seconds"}
    for d, m in enumerate(_engine_draws(s, 3)):
        assert chk["label"][d] == m.label
        assert chk["R"][d] == pytest.approx(m.R, abs=1e-3)


@pytest.mark.long
@pytest.mark.parametrize("terms", ["linear", "nonlinear"])
def test_the_engine_and_an_independent_dop853_agree_on_20_draws_at_10_percent(terms):
    # the check of chapter 07 (tbl-07-solver-check): each draw's class, stop and R, over the whole 1.5 T_R
    from fpulib.ensembles.ensemble import Setting
    from fpulib.studies.energy import solver_check

    s = Setting(percent=10.0, terms=terms, coupling="symmetric")
    chk = solver_check(s, 20)
    engine = _engine_draws(s, 20)
    assert [m.label for m in engine] == list(chk["label"])
    assert chk["diverged"].sum() >= 3  # the check covers divergences
    t_rec, every = s.recurrence_time(), F.fundamental_period(64) / 8
    for d, m in enumerate(engine):
        assert abs(m.t_stop / t_rec - chk["t_stop"][d]) <= every / t_rec
        if np.isfinite(m.R):
            assert abs(m.R - chk["R"][d]) <= 1e-3
