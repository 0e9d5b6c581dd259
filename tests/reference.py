"""Independent reference computations the tests compare fpulib against (no fpulib code used).

The long references are Hairer and Wanner's DOP853 in its Fortran original (``scipy.integrate.ode``), not the
Python ``solve_ivp`` DOP853 that fpulib's own ``method="DOP853"`` runs, on a right-hand side written out
here from the paper as a loop and compiled with numba (:func:`paper_acceleration`, held equal to the
NumPy :func:`paper_rhs` by ``tests/test_reference.py``), so that the Python call per stage, not NumPy's
per-array overhead, is the cost of a step.
"""

import numba
import numpy as np
from scipy.integrate import ode


def paper_rhs(x, alpha, lin, nl, bonds):
    """Eq. 1/2/5 written out from the paper with padded fixed ends (independent of fpulib).

    ``lin`` and ``nl`` are the per-site t_i of the linear and nonlinear terms, ``bonds`` the
    N+1 values t^a_0..t^a_N of Eq. 5.  Vectorised with NumPy; no code shared with fpulib.
    """
    xp = np.concatenate(([0.0], x, [0.0]))
    tl = np.concatenate(([1.0], lin, [1.0]))  # t_0, t_{N+1} multiply x_0 = x_{N+1} = 0
    tn = np.concatenate(([1.0], nl, [1.0]))
    u = tl * xp
    y = tn * xp
    linear = u[2:] + u[:-2] - 2 * u[1:-1]
    right = y[2:] - y[1:-1]
    left = y[1:-1] - y[:-2]
    return linear + alpha * (bonds[1:] * right**2 - bonds[:-1] * left**2)


def control_rhs(x, alpha, t):
    """The bond-disordered control, ``ẍ_i = t_i F(r_i) - t_{i-1} F(r_{i-1})``, ``F(r) = r + α r²``,
    ``r_j = x_{j+1} - x_j``, with NumPy (no fpulib code)."""
    r = np.diff(np.concatenate(([0.0], x, [0.0])))
    f = t * (r + alpha * r**2)
    return f[1:] - f[:-1]


def control_hamiltonian(x, v, alpha, t):
    """``Σ v²/2 + Σ_j t_j (r_j²/2 + α r_j³/3)`` (no fpulib code)."""
    r = np.diff(np.concatenate(([0.0], x, [0.0])))
    return 0.5 * np.sum(v**2) + np.sum(t * (r**2 / 2 + alpha * r**3 / 3))


@numba.njit(cache=False)
def paper_acceleration(x, alpha, lin, nl, bonds, out):
    """:func:`paper_rhs` as a loop, into ``out``: the same sums in the same order, site by site."""
    n = x.shape[0]
    for i in range(n):
        xl = x[i - 1] if i > 0 else 0.0
        xr = x[i + 1] if i < n - 1 else 0.0
        tl = lin[i - 1] if i > 0 else 1.0
        tr = lin[i + 1] if i < n - 1 else 1.0
        nl_l = nl[i - 1] if i > 0 else 1.0
        nl_r = nl[i + 1] if i < n - 1 else 1.0
        linear = tr * xr + tl * xl - 2 * (lin[i] * x[i])
        right = nl_r * xr - nl[i] * x[i]
        left = nl[i] * x[i] - nl_l * xl
        out[i] = linear + alpha * (bonds[i + 1] * right**2 - bonds[i] * left**2)


@numba.njit(cache=False)
def control_acceleration(x, alpha, t, out):
    """:func:`control_rhs` as a loop, into ``out``."""
    n = x.shape[0]
    for i in range(n):
        xl = x[i - 1] if i > 0 else 0.0
        xr = x[i + 1] if i < n - 1 else 0.0
        r_right = xr - x[i]
        r_left = x[i] - xl
        out[i] = t[i + 1] * (r_right + alpha * r_right**2) - t[i] * (r_left + alpha * r_left**2)


@numba.njit(cache=False)
def _paper_y(y, alpha, lin, nl, bonds):
    n = lin.shape[0]
    dy = np.empty(2 * n)
    dy[:n] = y[n:]
    paper_acceleration(y[:n], alpha, lin, nl, bonds, dy[n:])
    return dy


@numba.njit(cache=False)
def _control_y(y, alpha, t):
    n = t.shape[0] - 1
    dy = np.empty(2 * n)
    dy[:n] = y[n:]
    control_acceleration(y[:n], alpha, t, dy[n:])
    return dy


def dop853(rhs, y0, times, rtol=1e-12, atol=1e-14, nsteps=10**8):
    """Fortran DOP853 (``scipy.integrate.ode``) on ``y' = rhs(t, y)`` from ``times[0]``; ``y`` at ``times``.

    Each sample is reached by the integrator's own last step (no interpolation); the step budget is
    bounded (``nsteps`` between two samples), and a failed integration raises."""
    solver = ode(rhs).set_integrator("dop853", rtol=rtol, atol=atol, nsteps=nsteps)
    solver.set_initial_value(np.asarray(y0, dtype=float), float(times[0]))
    out = np.empty((len(times), len(y0)))
    out[0] = y0
    for k, t in enumerate(times[1:], start=1):
        out[k] = solver.integrate(float(t))
        assert solver.successful(), f"DOP853 failed before t = {t}"
    return out


def reference_run(chain, times, rtol=1e-12, atol=1e-14):
    """DOP853 at tight tolerance on the term-by-term right-hand side; returns (x, v) at ``times``."""
    n = chain.n
    lin, nl, b, a = (np.array(chain.linear), np.array(chain.nonlinear), np.array(chain.bonds), float(chain.alpha))
    y = dop853(lambda _t, y: _paper_y(y, a, lin, nl, b), np.concatenate((chain.x0, chain.v0)), times, rtol, atol)
    return y[:, :n], y[:, n:]


def control_run(chain, times, rtol=1e-12, atol=1e-14):
    """DOP853 at tight tolerance on the bond-disordered control's equation (:func:`control_acceleration`)."""
    n, t, a = chain.n, np.array(chain.bonds), float(chain.alpha)
    y = dop853(lambda _t, y: _control_y(y, a, t), np.concatenate((chain.x0, chain.v0)), times, rtol, atol)
    return y[:, :n], y[:, n:]


def energy_error(run_x, run_v, ref_x, ref_v, modes=4):
    """Largest error of E_1..E_modes against the reference run, over the reference's total energy."""
    import fpulib as F

    e = F.mode_energies(run_x, run_v)[:, :modes]
    er = F.mode_energies(ref_x, ref_v)[:, :modes]
    total = F.mode_energies(ref_x[0], ref_v[0]).sum()
    return np.abs(e - er).max() / total


def n64_chain():
    """``(n, T_1, T_R)`` of the paper's N = 64 chain."""
    from fpulib.engine.modes import fundamental_period
    from fpulib.ensembles.recurrence import recurrence_time

    return 64, fundamental_period(64), recurrence_time(64)
