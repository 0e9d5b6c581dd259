"""Accuracy of every integrator against an independent tight DOP853 run of the paper's equations."""

import numpy as np
import pytest
from reference import energy_error as _energy_error
from reference import n64_chain, reference_run

import fpulib as F
from fpulib.engine.integrators import SCHEMES


@pytest.mark.slow
@pytest.mark.parametrize("scheme", sorted(SCHEMES))
def test_each_splitting_scheme_has_its_stated_order(scheme):
    chain = F.tolerant_chain(8, 0.25, 10.0, terms="both", coupling="asymmetric", seed=3)  # non-conservative too
    times = np.array([0.0, 20.0])
    rx, _rv = reference_run(chain, times, rtol=1e-13, atol=1e-15)
    order = SCHEMES[scheme].order
    h = 0.2 if order <= 4 else 0.4
    errs = []
    for dt in (h, h / 2):
        r = F.simulate(chain, 20.0, 20.0, method=scheme, dt=dt)
        errs.append(np.abs(r.x[-1] - rx[-1]).max())
    observed = np.log2(errs[0] / errs[1])
    assert observed == pytest.approx(order, abs=0.35), errs


@pytest.fixture(scope="module")
def n64():
    return n64_chain()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("percent", "terms", "coupling"),
    [(0.0, "both", "symmetric"), (1.0, "both", "symmetric"), (10.0, "nonlinear", "asymmetric")],
)
def test_default_integrator_matches_dop853_over_the_recurrence(n64, percent, terms, coupling):
    n, t1, tr = n64
    chain = F.tolerant_chain(n, 0.25, percent, terms=terms, coupling=coupling, seed=1)
    res = F.simulate(chain, 1.2 * tr, t1 / 2)
    assert res.success
    rx, rv = reference_run(chain, res.t)
    assert _energy_error(res.x, res.v, rx, rv) <= 1e-5
    h = res.hamiltonian()
    assert np.abs(h / h[0] - 1).max() <= 1e-7


@pytest.mark.slow
def test_hamiltonian_is_kept_for_the_strongest_mass_disorder(n64):
    n, t1, tr = n64
    from fpulib.studies.fidelity import H_DRIFT_CHAIN, H_DRIFT_LIMIT

    chain = F.tolerant_chain(n, 0.25, **H_DRIFT_CHAIN)
    h = F.simulate(chain, 1.2 * tr, t1).hamiltonian()
    assert np.abs(h / h[0] - 1).max() <= H_DRIFT_LIMIT


@pytest.mark.slow
@pytest.mark.parametrize("method", ["RK45", "LSODA", "DOP853"])
def test_scipy_methods_at_tight_tolerance_agree_with_the_reference(method):
    chain = F.tolerant_chain(16, 0.25, 5.0, terms="both", coupling="symmetric", seed=8)
    res = F.simulate(chain, 400.0, 20.0, method=method, rtol=1e-10, atol=1e-12)
    assert res.success
    rx, rv = reference_run(chain, res.t)
    assert _energy_error(res.x, res.v, rx, rv) <= 1e-6


def _program_in_numpy(chain, scheme, steps, h, intervals):
    """The interval program of ``scheme`` run step by step in plain NumPy, in ``x`` coordinates.

    An independent check of the compiled kernel's fused kick-drift-force loop:
    the acceleration is written out from the general chain of :mod:`fpulib.engine.forces`
    (Eq. 2 / Eq. 5) with NumPy slicing, and the kicks and drifts follow the
    program one after the other, with a fresh force evaluation before every kick.
    """
    from fpulib.engine.integrators.splitting import interval_program

    lead, kicks, drifts, _check = interval_program(SCHEMES[scheme], steps)
    lin, nl, bonds, alpha = chain.linear, chain.nonlinear, chain.bonds, chain.alpha

    def accel(x):
        u = np.concatenate(([0.0], lin * x, [0.0]))
        y = np.concatenate(([0.0], nl * x, [0.0]))
        g = np.diff(u) + alpha * bonds * np.diff(y) ** 2
        return np.diff(g)

    x, v = chain.x0.copy(), chain.v0.copy()
    out = [x.copy()]
    for _ in range(intervals):
        x = x + lead * h * v
        for b, a in zip(kicks, drifts, strict=True):
            v = v + b * h * accel(x)
            x = x + a * h * v
        out.append(x.copy())
    return np.array(out)


@pytest.mark.parametrize("scheme", ["bm6", "aba864"])  # BAB (no leading drift) and ABA (leading drift)
@pytest.mark.parametrize(
    ("terms", "coupling"),
    [("both", "symmetric"), ("linear", "symmetric"), ("nonlinear", "asymmetric"), ("both", "asymmetric")],
)
def test_fused_kernel_runs_the_interval_program_exactly(scheme, terms, coupling):
    """The kernel (one fused pass per kick-drift pair) against the same program done naively in NumPy.

    Both sides do the same arithmetic up to rounding order, so after 30 intervals of
    8 steps they agree to rounding; a kernel that used a stale neighbour or a stale
    force anywhere in the fused loop would differ at the size of a step's change, ~1e-2.
    """
    chain = F.tolerant_chain(17, 0.25, 10.0, terms=terms, coupling=coupling, seed=11)
    h, steps, intervals = 0.5, 8, 30
    res = F.simulate(chain, h * steps * intervals, h * steps, method=scheme, dt=h)
    ref = _program_in_numpy(chain, scheme, steps, h, intervals)
    assert res.x.shape == ref.shape
    assert np.abs(res.x - ref).max() <= 1e-12 * np.abs(ref).max()
