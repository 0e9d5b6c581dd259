"""The tests' own DOP853 reference (tests/reference.py) against SciPy's solve_ivp and its NumPy equations."""

import warnings

import numpy as np
import pytest
from reference import (
    _paper_y,
    control_acceleration,
    control_rhs,
    dop853,
    paper_acceleration,
    paper_rhs,
    reference_run,
)
from scipy.integrate import solve_ivp

import fpulib as F


@pytest.mark.slow
@pytest.mark.parametrize("n", [1, 2, 17])
def test_the_compiled_equations_are_the_numpy_ones_bit_for_bit(rng, n):
    for _ in range(20):
        x = rng.normal(size=n) * 0.5
        lin, nl = 1 + 0.1 * rng.normal(size=n), 1 + 0.1 * rng.normal(size=n)
        bonds = 1 + 0.1 * rng.normal(size=n + 1)
        got = np.empty(n)
        paper_acceleration(x, 0.3, lin, nl, bonds, got)
        assert np.array_equal(got, paper_rhs(x, 0.3, lin, nl, bonds))
        control_acceleration(x, 0.3, bonds, got)
        np.testing.assert_allclose(got, control_rhs(x, 0.3, bonds), rtol=0, atol=4e-16 * np.abs(x).max())


@pytest.mark.slow
def test_the_fortran_reference_agrees_with_solve_ivps_dop853():
    """Two implementations of one method: Hairer's Fortran and SciPy's Python DOP853, both at rtol 1e-12."""
    chain = F.tolerant_chain(16, 0.25, 10.0, terms="both", coupling="asymmetric", seed=2)  # non-conservative
    times = np.linspace(0.0, 400.0, 41)
    rx, rv = reference_run(chain, times)
    lin, nl, b = np.array(chain.linear), np.array(chain.nonlinear), np.array(chain.bonds)
    sol = solve_ivp(
        lambda _t, y: np.concatenate((y[16:], paper_rhs(y[:16], chain.alpha, lin, nl, b))),
        (0.0, 400.0),
        np.concatenate((chain.x0, chain.v0)),
        method="DOP853",
        t_eval=times,
        rtol=1e-12,
        atol=1e-14,
    )
    assert np.abs(sol.y[:16].T - rx).max() < 1e-9 and np.abs(sol.y[16:].T - rv).max() < 1e-9
    assert np.array_equal(rx[0], chain.x0) and np.abs(rx[-1] - chain.x0).max() > 0.01  # it moved


@pytest.mark.slow  # the first call compiles the equations
def test_a_reference_out_of_steps_raises():
    chain = F.tolerant_chain(8, 0.25, 1.0, seed=1)
    lin, nl, b = np.array(chain.linear), np.array(chain.nonlinear), np.array(chain.bonds)
    with warnings.catch_warnings(), pytest.raises(AssertionError, match="DOP853 failed before t = 100"):
        warnings.simplefilter("ignore")  # SciPy warns of the exhausted budget too
        dop853(
            lambda _t, y: _paper_y(y, 0.25, lin, nl, b), np.concatenate((chain.x0, chain.v0)), [0.0, 100.0], nsteps=5
        )
