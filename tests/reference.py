"""Independent reference computations the tests compare fpulib against (no fpulib code used)."""

import numpy as np
from scipy.integrate import solve_ivp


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


def reference_run(chain, times, rtol=1e-12, atol=1e-14):
    """DOP853 at tight tolerance on the term-by-term right-hand side; returns (x, v) at ``times``."""
    n = chain.n
    lin, nl, b, a = np.array(chain.linear), np.array(chain.nonlinear), np.array(chain.bonds), chain.alpha

    def rhs(_t, y):
        return np.concatenate((y[n:], paper_rhs(y[:n], a, lin, nl, b)))

    sol = solve_ivp(
        rhs,
        (times[0], times[-1]),
        np.concatenate((chain.x0, chain.v0)),
        method="DOP853",
        t_eval=times,
        rtol=rtol,
        atol=atol,
    )
    assert sol.success
    return sol.y[:n].T, sol.y[n:].T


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
