"""SciPy ``solve_ivp`` back end: RK45 (the analogue of MATLAB's ode45), LSODA (the paper's SciPy choice), DOP853.

The state is ``[x, v]``; the right-hand side calls the same compiled force
kernel as the splitting integrators (:func:`fpulib.forces.acceleration_into`).
A terminal event stops the run when a bond passes the cubic barrier, and a
non-finite state is reported instead of returned.
"""

from __future__ import annotations

import numpy as np

from ..forces import acceleration_into, barrier_indicator

__all__ = ["SCIPY_METHODS", "integrate_scipy"]

SCIPY_METHODS = ("RK45", "LSODA", "DOP853")

STATUS_OK, STATUS_BARRIER, STATUS_NONFINITE, STATUS_FAILED = 0, 1, 2, 3


def integrate_scipy(chain, times: np.ndarray, method: str, rtol: float, atol: float):
    """Integrate ``chain`` with ``solve_ivp``; returns ``(x, v, status, message, nfev, t_stop)``.

    ``t_stop`` is the time the barrier event fired, or the last good sample time.

    Arguments are assumed validated by :func:`fpulib.simulate`.
    """
    from scipy.integrate import solve_ivp  # imported here: only SciPy runs pay for it

    n = chain.n
    lin = np.ascontiguousarray(chain.linear)
    nl = np.ascontiguousarray(chain.nonlinear)
    bonds = np.ascontiguousarray(chain.bonds)
    alpha = float(chain.alpha)
    alpha_bonds = alpha * bonds  # α b_j, as the barrier test takes it
    acc = np.empty(n)
    scratch = np.empty(n + 1)

    def rhs(_t, y):
        x = np.ascontiguousarray(y[:n])
        acceleration_into(x, lin, nl, bonds, alpha, acc, scratch)
        return np.concatenate((y[n:], acc))

    def barrier(_t, y):
        # min_j α b_j Δy_j + 1 crosses zero when a bond reaches the barrier
        x = np.ascontiguousarray(y[:n])
        return barrier_indicator(x * nl, alpha_bonds) + 1.0

    barrier.terminal = True
    barrier.direction = -1

    y0 = np.concatenate((chain.x0, chain.v0))
    with np.errstate(all="ignore"):
        sol = solve_ivp(
            rhs,
            (float(times[0]), float(times[-1])),
            y0,
            method=method,
            t_eval=times,
            rtol=rtol,
            atol=atol,
            events=barrier,
        )
    y = sol.y.T
    finite = np.all(np.isfinite(y), axis=1)
    good = int(np.argmin(finite)) if not finite.all() else y.shape[0]
    y = y[:good]
    t_stop = float(sol.t[good - 1]) if good else float(times[0])
    if sol.status == 1:
        status, message = STATUS_BARRIER, "a bond passed the barrier of the cubic potential"
        t_stop = float(sol.t_events[0][0])
    elif good < len(sol.t):
        status, message = STATUS_NONFINITE, "the state became non-finite"
    elif sol.status == -1:
        status, message = STATUS_FAILED, f"solve_ivp failed: {sol.message}"
    else:
        status, message = STATUS_OK, "reached t_end"
    return y[:, :n], y[:, n:], status, message, int(sol.nfev), t_stop
