"""No input runs unbounded, every stop has one status, Ctrl-C stops a run, and big runs are refused up front."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import fpulib as F
from fpulib._interrupt import StopToken
from fpulib.engine import status as S
from fpulib.engine.simulate import MAX_SAMPLE_BYTES, MAX_STEPS, simulate_mode_energies

ROOT = Path(__file__).resolve().parents[1]
N = 8
METHODS = ["bm6", "leapfrog", "yoshida4", "RK45", "DOP853", "LSODA"]


def _big(value, length=N):
    a = np.ones(length)
    a[0] = value
    return a


# inputs that hung (LSODA > 60 s on most, RK45 on two) or crashed (AttributeError) before
EXTREME = {
    "alpha 5": lambda: F.eq1_homogeneous(N, 5.0),
    "alpha -5": lambda: F.eq1_homogeneous(N, -5.0),
    "alpha 1e308": lambda: F.eq1_homogeneous(N, 1e308),
    "mode 1 amplitude 1e6": lambda: F.eq1_homogeneous(N, 0.25, x0=F.mode_initial_state(N, 1, 1e6)[0]),
    "x0 1e300": lambda: F.eq1_homogeneous(N, 0.25, x0=np.full(N, 1e300)),
    "v0 1e154": lambda: F.eq1_homogeneous(N, 0.25, v0=np.full(N, 1e154)),
    "linear 1e300": lambda: F.eq2_symmetric(N, 0.25, linear=_big(1e300)),
    "nonlinear 1e300": lambda: F.eq2_symmetric(N, 0.25, nonlinear=_big(1e300)),
    "bonds 1e300": lambda: F.eq5_asymmetric(N, 0.25, bonds=_big(1e300, N + 1)),
    "alpha 0, amplitude 1e150": lambda: F.eq1_homogeneous(N, 0.0, x0=F.mode_initial_state(N, 1, 1e150)[0]),
    "x0 1e-300": lambda: F.eq1_homogeneous(N, 0.25, x0=np.full(N, 1e-300)),
}


@pytest.mark.slow
@pytest.mark.timeout(20)  # the first call of a method compiles its kernel (a few s); each run then takes < 3 s
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", list(EXTREME))
def test_extreme_input_ends_quickly_with_a_clear_status(name, method):
    chain = EXTREME[name]()
    F.simulate(F.eq1_homogeneous(4), 1.0, 1.0, method=method)  # compile outside the clock
    start = time.perf_counter()
    res = F.simulate(chain, 10.0, 1.0, method=method)
    assert time.perf_counter() - start < 5.0
    assert isinstance(res.status, S.Status)
    assert res.message.startswith(S.MESSAGES[res.status])
    assert len(res.t) == res.x.shape[0] >= 1 and np.isfinite(res.x).all() and np.isfinite(res.v).all()
    assert 0.0 <= res.t_stop <= 10.0
    if res.status == S.Status.WORK_LIMIT:
        assert "max_nfev" in res.message
    if res.success:
        assert res.t_stop == 10.0 and len(res.t) == 11


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", ["alpha 5", "x0 1e300", "alpha 1e308", "nonlinear 1e300"])
def test_a_chain_started_past_the_barrier_stops_at_zero_for_every_method(name, method):
    res = F.simulate(EXTREME[name](), 10.0, 1.0, method=method)
    assert res.status == S.Status.BARRIER and res.diverged
    assert res.t_stop == 0.0 and res.nfev == 0 and len(res.t) == 1


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
def test_a_run_that_diverges_later_reports_barrier_with_its_time(method):
    x0 = F.mode_initial_state(N, 1, 1.0)[0]
    chain = F.eq1_homogeneous(N, 1.9, x0=x0)  # below the barrier at t = 0 (checked), escapes later
    assert chain.bond_stretches(chain.x0).min() > -1 / 1.9
    res = F.simulate(chain, 200.0, 1.0, method=method)
    assert res.status == S.Status.BARRIER, res.message
    assert 0.0 < res.t_stop < 200.0 and res.t[-1] <= res.t_stop <= res.t[-1] + 1.0


def test_one_status_table():
    assert [int(s) for s in S.Status] == [0, 1, 2, 3, 4, 5]  # 0-3 are stored in cached results
    assert set(S.MESSAGES) == set(S.Status)
    assert [s for s in S.Status if S.diverged(s)] == [S.Status.BARRIER, S.Status.NONFINITE]
    import fpulib.engine.integrators.scipy_ivp as scipy_ivp
    import fpulib.engine.integrators.splitting as splitting
    import fpulib.engine.simulate as simulate

    for module in (simulate, splitting, scipy_ivp):
        assert not [k for k in vars(module) if k.startswith("STATUS")], module.__name__


@pytest.mark.parametrize("method", ["bm6", "DOP853"])
def test_mode_energies_that_overflow_are_a_nonfinite_stop_not_data(method):
    # alpha = 0: no barrier; amplitude 1e155: finite states whose energies (~1e310) overflow
    chain = F.eq1_homogeneous(N, 0.0, x0=F.mode_initial_state(N, 1, 1e150)[0])
    run = simulate_mode_energies(chain.with_initial_state(chain.x0 * 1e5, chain.v0), 10.0, 1.0, 2, method=method)
    assert run.status == S.Status.NONFINITE and run.diverged
    assert np.isfinite(run.energies).all() and np.isfinite(run.total).all()
    assert run.energies.shape[0] == run.total.shape[0] == len(run.t)


@pytest.mark.slow
def test_scipy_work_cap_stops_with_work_limit_and_names_the_option():
    chain = F.eq1_homogeneous(16)
    res = F.simulate(chain, 500.0, 10.0, method="DOP853", max_nfev=2000)
    assert res.status == S.Status.WORK_LIMIT and not res.success and not res.diverged
    assert "max_nfev" in res.message
    assert 0.0 < res.t_stop < 500.0 and res.t[-1] <= res.t_stop
    full = F.simulate(chain, 500.0, 10.0, method="DOP853")
    assert full.success and full.nfev > 2000
    np.testing.assert_array_equal(res.x, full.x[: len(res.t)])  # the capped run is the same run, cut


def test_default_work_cap_is_far_above_the_books_largest_scipy_run():
    from fpulib.engine.integrators.scipy_ivp import DEFAULT_MAX_NFEV

    # the largest measured: DOP853 at rtol 1e-13 over 1.26 T_R, N = 64: 2.6e6 evaluations
    assert DEFAULT_MAX_NFEV >= 10 * 2.6e6


@pytest.mark.parametrize("method", ["bm6", "DOP853"])
def test_a_set_stop_token_interrupts_at_once(method):
    token = StopToken()
    token.set()
    res = F.simulate(F.eq1_homogeneous(8), 1e4, 10.0, method=method, stop=token)
    assert res.status == S.Status.INTERRUPTED and not res.success and not res.diverged
    assert len(res.t) <= 2 and res.t_stop <= 10.0
    assert res.message.startswith("interrupted")


@pytest.mark.slow
def test_stop_token_from_another_thread_stops_a_long_kernel_run():
    import threading

    token = StopToken()
    chain = F.eq1_homogeneous(64)
    F.simulate(chain, 1.0, 1.0)
    threading.Timer(0.3, token.set).start()
    start = time.perf_counter()
    res = F.simulate(chain, 1e6, 5e3, stop=token)  # about 10 s if not stopped
    assert time.perf_counter() - start < 5.0  # 0.3 s and one sample interval, on a loaded machine
    assert res.status == S.Status.INTERRUPTED and 1 <= len(res.t) < 200 and res.t_stop == res.t[-1]


def test_the_kernel_releases_the_gil():
    from fpulib.engine.integrators.splitting import integrate_kernel

    assert integrate_kernel.targetoptions.get("nogil") is True


_SIGINT_CHILD = textwrap.dedent(
    """
    import os, sys, time
    import fpulib as F
    chain = F.eq1_homogeneous(64)
    F.simulate(chain, {t_end_warm}, {t_end_warm}, method="{method}")   # compile first
    print("ready", flush=True)
    start = time.perf_counter()
    try:
        F.simulate(chain, {t_end}, {every}, method="{method}")
    except KeyboardInterrupt:
        print("KeyboardInterrupt after", time.perf_counter() - start, flush=True)
        sys.stdout.flush()
        os._exit(3)
    print("finished", flush=True)
    """
)


@pytest.mark.slow
@pytest.mark.timeout(120)
@pytest.mark.parametrize(
    ("method", "t_end", "every"),
    [("bm6", 1e7, 1e3), ("DOP853", 1e6, 1e3)],
)
def test_ctrl_c_stops_a_long_run_within_two_seconds(method, t_end, every):
    code = _SIGINT_CHILD.format(method=method, t_end=t_end, every=every, t_end_warm=1.0)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT)
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=10)
        waited = time.perf_counter() - sent
    finally:
        child.kill()
        child.wait()
    assert child.returncode == 3, out
    assert "KeyboardInterrupt" in out
    assert waited < 2.0, out


_RLIMIT_CHILD = textwrap.dedent(
    """
    import resource
    import fpulib as F
    chain = F.eq1_homogeneous(8)
    F.simulate(chain, 1.0, 1.0)  # everything imported and compiled
    with open("/proc/self/statm") as f:
        used = int(f.read().split()[0]) * resource.getpagesize()
    resource.setrlimit(resource.RLIMIT_AS, (used + 256 * 2**20, resource.RLIM_INFINITY))
    for kwargs in ({kwargs}):
        try:
            F.simulate(chain, **kwargs)
        except MemoryError:
            print("MemoryError", kwargs)
        except ValueError as exc:
            print("ValueError", exc)
        else:
            print("ran", kwargs)
    """
)


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_huge_runs_are_refused_before_allocating_under_a_low_memory_limit():
    cases = [
        {"t_end": 1e9, "sample_every": 1.0},
        {"t_end": 1e9, "sample_every": 1.0, "method": "DOP853"},
        {"t_end": 1e3, "sample_every": 5e-4, "dt": 1e-7},  # 1e10 steps
    ]
    code = _RLIMIT_CHILD.format(kwargs=repr(cases))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT, timeout=50
    ).stdout.splitlines()
    assert len(out) == 3, out
    assert out[0].startswith("ValueError") and "sample_every" in out[0] and "MAX_SAMPLE_BYTES" in out[0]
    assert out[1].startswith("ValueError") and "sample_every" in out[1]
    assert out[2].startswith("ValueError") and "dt" in out[2] and "t_end" in out[2] and "MAX_STEPS" in out[2]


@pytest.mark.slow
def test_the_limits_are_documented_numbers():
    assert MAX_SAMPLE_BYTES == 2 * 1024**3
    assert MAX_STEPS == 10**9
    with pytest.raises(ValueError, match="MAX_STEPS"):
        F.simulate(F.eq1_homogeneous(8), 100.0, 2.0, dt=1e-7)  # 1e9 steps: minutes before
    F.simulate(F.eq1_homogeneous(4), 2.0, 2.0, dt=1e-3)  # small: fine


def test_default_step_larger_than_sample_every_says_so():
    with pytest.raises(ValueError) as info:
        F.simulate(F.eq1_homogeneous(8), 10.0, 0.3)
    msg = str(info.value)
    assert "default" in msg and "0.5" in msg and "sample_every" in msg and "smaller dt" in msg
    assert "got 0.5" not in msg


def test_a_long_sample_interval_is_refused_before_building_its_program():
    with pytest.raises(ValueError, match="MAX_STEPS_PER_SAMPLE") as info:
        F.simulate(F.eq1_homogeneous(64), 1e7, 1e6)  # 2e6 steps in one program: gigabytes, minutes before
    assert "sample_every" in str(info.value) and "dt" in str(info.value)


def test_a_tiny_dt_gets_a_readable_message():
    with pytest.raises(ValueError, match="dt") as info:
        F.simulate(F.eq1_homogeneous(8), 10.0, 1.0, dt=1e-300)
    assert len(str(info.value)) < 300 and "0000000000" not in str(info.value)


@pytest.mark.parametrize(
    ("method", "kwargs", "word"),
    [
        ("DOP853", {"dt": "x"}, "dt"),
        ("LSODA", {"dt": -1.0}, "dt"),
        ("bm6", {"rtol": "x"}, "rtol"),
        ("bm6", {"atol": 2.0}, "atol"),
        ("bm6", {"max_nfev": 0}, "max_nfev"),
        ("RK45", {"max_nfev": 1.5}, "max_nfev"),
        ("bm6", {"stop": True}, "stop"),
        ("bm6", {"method": 3}, "method"),
    ],
)
def test_every_option_is_checked_on_every_path(method, kwargs, word):
    kwargs = {"method": method, **kwargs}
    with pytest.raises((TypeError, ValueError), match=word):
        F.simulate(F.eq1_homogeneous(8), 10.0, 1.0, **kwargs)
    with pytest.raises((TypeError, ValueError), match=word):
        simulate_mode_energies(F.eq1_homogeneous(8), 10.0, 1.0, 2, **kwargs)


@pytest.mark.parametrize(("kwargs", "error"), [({"dt": "x"}, TypeError), ({"rtol": "x"}, TypeError)])
def test_wrong_types_are_type_errors(kwargs, error):
    with pytest.raises(error, match=next(iter(kwargs))):
        F.simulate(F.eq1_homogeneous(8), 10.0, 1.0, **kwargs)


def test_simulate_does_not_change_its_options():
    res = F.simulate(F.eq1_homogeneous(8), 10.0, 1.0)
    assert res.options == {"dt": 0.5}
    res = F.simulate(F.eq1_homogeneous(8), 10.0, 1.0, method="RK45")
    assert res.options["rtol"] == 1e-10 and res.options["max_nfev"] > 0


def test_mode_energies_on_the_scipy_path_match_the_states():
    chain = F.tolerant_chain(12, 0.25, 5.0, terms="both", coupling="asymmetric", seed=4)
    full = F.simulate(chain, 100.0, 5.0, method="DOP853")
    fly = simulate_mode_energies(chain, 100.0, 5.0, 3, method="DOP853")
    assert fly.status == full.status == S.Status.OK
    # the SciPy path projects its stored states with mode_energies(..., modes=3): the same bits
    np.testing.assert_array_equal(fly.energies, F.mode_energies(full.x, full.v, modes=3))
    # all N modes is another matrix product, which BLAS may sum in another order (1 ulp seen on an AMD EPYC)
    np.testing.assert_allclose(fly.energies, F.mode_energies(full.x, full.v)[:, :3], rtol=1e-14, atol=1e-16)
    np.testing.assert_array_equal(fly.total, F.harmonic_energy(full.x, full.v))
