r"""Energy bookkeeping: which variants of the paper's models conserve energy, and what the others do.

The general tolerant chain of :mod:`!fpulib.engine.forces` is

.. math::

    \ddot x_i = a_i(x) = (u_{i+1} - u_i) - (u_i - u_{i-1}) \\
              + \alpha\left[b_i (y_{i+1} - y_i)^2 - b_{i-1}(y_i - y_{i-1})^2\right], \\
    u = \ell x,\ y = m x .

It has a conserved energy of the mechanical form ``Σ M_i ẋ_i²/2 + U(x)`` exactly when, for some
positive masses ``M_i``, the force ``M a(x)`` is a gradient, i.e. when the mass-weighted Jacobian
``M_i ∂a_i/∂x_j`` is symmetric.  The linear part gives ``M_i ℓ_{i+1} = M_{i+1} ℓ_i`` (so
``M ∝ ℓ``), the nonlinear part ``M_i m_{i+1} = M_{i+1} m_i`` (so ``M ∝ m``): both hold only when
``ℓ ∝ m``.  Hence (see :mod:`fpulib.engine.models` for the table of variants)

* Eq. 1, Eq. 2 with the same ``t_i`` in both terms (``ℓ = m = t``: a mass-disordered chain,
  ``M = t``) and Eq. 5 with tolerance only in the nonlinear term (``ℓ = m = 1``, any bonds ``b``:
  a bond-disordered chain, ``M = 1``) are Hamiltonian;
* Eq. 2 linear terms only (= Eq. 5 linear terms only), Eq. 2 nonlinear terms only and Eq. 5 both
  terms are not: no choice of masses makes their force a gradient.

What this module provides (all but three read a :class:`~fpulib.engine.simulate.SimulationResult`, a chain
or an :class:`~fpulib.ensembles.ensemble.EnsembleResult`; :func:`conserved_energy_run` runs
:func:`fpulib.engine.simulate.simulate` on one draw of a Hamiltonian variant, :func:`rk8_run` and
:func:`solver_check` run an integrator of their own):

* :func:`hamiltonian_series`, :func:`relative_drift`, :func:`harmonic_series` — the conserved
  ``H(t)`` of a run, its relative error, and the (not conserved) harmonic energy ``Σ_k E_k(t)`` of
  the homogeneous modes (Eq. ``eq-modes`` of the book).
* :func:`mass_weighted_force`, :func:`loop_work` — the work of ``M a`` around a closed loop in
  configuration space: zero (to rounding) for a gradient, nonzero otherwise.
* :func:`energy_ratio`, :func:`growth_quantiles`, :func:`growth_at_peak` —
  the growth of ``Σ_k E_k(t)/E(0)`` over an ensemble.
* :func:`divergence_fraction`, :func:`divergence_times` — how many draws crossed the cubic barrier
  ``r = -1/α`` (or became non-finite) before the end of the run, and when.
* :func:`growth_recurrence_correlation` — Spearman's rank correlation between ``R`` and the
  energy growth of each draw.
* :func:`rk8_run`, :func:`solver_check` — an independent check of the ensembles: DOP853's
  eighth-order Runge–Kutta method at the fixed step :data:`CHECK_STEP`, run on the draws of an
  ensemble and measured as the ensemble measures them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from .._limits import DRAWS, SEED, SPAN, WORKERS
from .._validate import ParameterTypeError, check_int, check_real, check_real_array
from ..engine.forces import acceleration, acceleration_into, barrier_indicator, springs_acceleration_into
from ..engine.models import FPUTChain
from ..engine.modes import mode_energies, mode_matrix, period_of
from ..engine.simulate import SimulationResult, sample_times
from ..engine.status import Status
from ..ensembles.analysis import check_ensemble
from ..ensembles.ensemble import EnsembleResult, Setting
from ..ensembles.recurrence import WINDOW, recurrence_metrics

__all__ = [
    "CHECK_STEP",
    "LoopWork",
    "barrier_energy",
    "conserved_energy_run",
    "divergence_fraction",
    "divergence_times",
    "energy_ratio",
    "growth_at_peak",
    "growth_quantiles",
    "growth_recurrence_correlation",
    "hamiltonian_series",
    "harmonic_series",
    "loop_work",
    "mass_weighted_force",
    "relative_drift",
    "rk8_run",
    "solver_check",
]

#: The step of :func:`solver_check`'s fixed-step DOP853 (:func:`rk8_run`), in time units.  On draw 0
#: of the ±10 % linear-only ensemble (N = 64) over 3000 time units the states differ from
#: SciPy's adaptive DOP853 at rtol 1e-12 by 1.4e-12 (2.5e-11 at step 0.05, where the reference's own
#: error dominates); ``tests/test_divergence.py`` checks it.
CHECK_STEP = 0.1


def _check_result(result) -> SimulationResult:
    if not isinstance(result, SimulationResult):
        raise ParameterTypeError(
            f"result must be an fpulib.engine.simulate.SimulationResult, got {type(result).__name__}"
        )
    return result


def _check_chain(chain) -> FPUTChain:
    if not isinstance(chain, FPUTChain):
        raise ParameterTypeError(f"chain must be an fpulib.engine.models.FPUTChain, got {type(chain).__name__}")
    return chain


# ---------------------------------------------------------------- single runs
def hamiltonian_series(result: SimulationResult) -> np.ndarray:
    r"""The conserved energy ``H(t)`` at every sample of a run of a Hamiltonian variant.

    ``H = Σ_i ℓ_i ẋ_i²/2 + Σ_j [k_j r_j²/2 + α b_j r_j³/3]`` with ``r_j = y_{j+1} - y_j``, ``y = m x``
    (walls at 0; :meth:`fpulib.engine.models.FPUTChain.hamiltonian`).  For Eq. 2 with tolerance in both
    terms this is the mass-disordered chain (masses ``1/t_i`` in ``y``), for Eq. 5 with tolerance
    in the nonlinear term a bond-disordered one, for the control (``k = b = t^b``) the chain
    disordered in both springs of each bond.  ``ValueError`` for a non-conservative variant.
    """
    result = _check_result(result)
    return np.asarray(result.chain.hamiltonian(result.x, result.v), dtype=float)


def relative_drift(h) -> np.ndarray:
    """``|H(t) - H(0)| / |H(0)|`` for a series ``h`` of one or more samples (``H(0) != 0``)."""
    h = check_real_array("h", h)
    if h.ndim != 1 or h.size == 0:
        raise ValueError(f"h must be a non-empty 1-D series, got shape {h.shape}")
    if h[0] == 0.0 or not np.isfinite(h[0]):
        raise ValueError(f"h[0] must be finite and non-zero, got {h[0]}")
    return np.abs(h - h[0]) / abs(h[0])


def harmonic_series(result: SimulationResult) -> np.ndarray:
    """``Σ_k E_k(t) / Σ_k E_k(0)``: the harmonic energy of the homogeneous modes (Eq. ``eq-modes``), normalised.

    It is the energy of the *homogeneous linear* chain, not a constant of any tolerant chain: the
    nonlinear springs hold energy too, and the tolerances change the quadratic form itself.
    """
    result = _check_result(result)
    total = mode_energies(result.x, result.v).sum(axis=-1)
    return total / total[0]


def barrier_energy(chain: FPUTChain) -> float:
    r"""``min_j V_j(-k_j/(α b_j)) = min_j k_j³/(6 α² b_j²)``: the energy of the lowest cubic barrier.

    In a Hamiltonian variant every ``V_j(r) = k_j r²/2 + α b_j r³/3`` is ``>= 0`` while the bonds
    stay on the well side of their barriers, and so is the kinetic energy; a bond can therefore only
    reach its barrier if ``H >= k_j³/(6 α² b_j²)`` (``1/(6 α² b_j²)`` with unit springs, ``t_j/(6 α²)``
    for the bond-disordered control).  With ``H(0)`` below this value the chain can never diverge.
    ``ValueError`` for ``α = 0`` (no barrier).
    """
    chain = _check_chain(chain)
    if chain.alpha == 0.0:
        raise ValueError("alpha must be non-zero for a cubic barrier to exist")
    k = chain.springs
    return float(np.min(k**3 / (6.0 * chain.alpha**2 * chain.bonds**2)))


def conserved_energy_run(setting, draw: int, *, seed: int = 0, draws: int = 100, periods: float = 1.2) -> dict:
    """Simulate draw ``draw`` of the ensemble ``(setting, draws, seed)`` for ``periods`` T_R with the
    default integrator and return its energy bookkeeping as named arrays (for
    :func:`fpulib.ensembles.store.cached_arrays`): ``t``, ``drift`` (:func:`relative_drift` of H), ``harmonic``
    (:func:`harmonic_series`), ``H0`` and ``E0`` (``Σ_k E_k(0)``), sampled every ``T_1/8``.

    ``setting`` must be a Hamiltonian variant (Eq. 2 both terms, Eq. 5 nonlinear terms only).
    """
    from ..engine.modes import fundamental_period
    from ..engine.simulate import simulate
    from ..ensembles.ensemble import Setting

    if not isinstance(setting, Setting):
        raise ParameterTypeError(f"setting must be an fpulib.ensembles.ensemble.Setting, got {type(setting).__name__}")
    periods = check_real("periods", periods, minimum=0.0, maximum=100.0, min_inclusive=False)
    chain = setting.draw(seed, draws, draw)
    if not chain.is_conservative:
        raise ValueError(
            f"setting must be a Hamiltonian variant; terms={setting.terms!r}, coupling={setting.coupling!r} is not"
        )
    res = simulate(chain, periods * setting.recurrence_time(), fundamental_period(setting.n) / 8)
    h = hamiltonian_series(res)
    return {
        "t": res.t,
        "drift": relative_drift(h),
        "harmonic": harmonic_series(res),
        "H0": np.array(h[0]),
        "E0": np.array(mode_energies(chain.x0, chain.v0).sum()),
        "status": np.array(res.status),
    }


# ---------------------------------------------------------------- loop work
def mass_weighted_force(chain: FPUTChain, x, masses=None) -> np.ndarray:
    """``M a(x)``: the acceleration of the general chain times the masses ``M`` (default ``M = ℓ``).

    ``M = ℓ`` (``chain.linear``) is the only diagonal choice, up to a constant factor, that makes
    the linear part a gradient (module docstring), and the kinetic-energy mass of the Hamiltonian
    variants.  ``x`` has shape (N,) or (..., N).
    """
    chain = _check_chain(chain)
    m = chain.linear if masses is None else check_real_array("masses", masses)
    if m.shape != (chain.n,) or not np.all(np.isfinite(m)) or np.any(m <= 0):
        raise ValueError(f"masses must be {chain.n} positive finite values, got shape {np.shape(masses)}")
    x = check_real_array("x", x)
    if x.ndim == 0 or x.shape[-1] != chain.n:
        raise ValueError(f"x must have last dimension N = {chain.n}, got shape {x.shape}")
    flat = x.reshape(-1, chain.n)
    a = np.array([_acceleration(chain, np.ascontiguousarray(s)) for s in flat])
    return (a * m).reshape(x.shape)


def _acceleration(chain: FPUTChain, x: np.ndarray) -> np.ndarray:
    """The acceleration of ``chain`` at one state ``x`` (with its spring constants, if it has any)."""
    if not chain.has_springs:
        return acceleration(x, chain.linear, chain.nonlinear, chain.bonds, chain.alpha)
    out = np.empty(chain.n)
    springs_acceleration_into(
        x, chain.linear, chain.nonlinear, chain.springs, chain.bonds, chain.alpha, out, np.empty(chain.n + 1)
    )
    return out


@dataclass(frozen=True)
class LoopWork:
    """What :func:`loop_work` returns.

    ``work`` is ``∮ M a · dx`` around the loop; ``scale`` is ``∮ |M a · dx|`` (the work done with
    the sign ignored), so ``relative = work / scale`` is ~1e-16 for a gradient force and of
    order 1e-3 … 1 for a force with a curl.
    """

    work: float
    scale: float

    @property
    def relative(self) -> float:
        return self.work / self.scale if self.scale > 0 else 0.0


def loop_work(
    chain: FPUTChain,
    *,
    center=None,
    plane=None,
    radius: float = 0.25,
    points: int = 64,
    masses=None,
) -> LoopWork:
    r"""Work of the force ``M a(x)`` around a circle in configuration space.

    The loop is ``x(θ) = c + ρ (cos θ u + sin θ w)``, ``θ ∈ [0, 2π)``, with ``c = center``
    (default: the chain's initial state ``x0``), ``u, w`` the two vectors of ``plane``
    (orthonormalised; default: the shapes of homogeneous modes 2 and 3) and ``ρ = radius``.
    A conservative force, ``M a = -∇U``, does no work around any closed loop.  The integrand
    ``M a(x(θ)) · x'(θ)`` is a trigonometric polynomial of degree 3 in θ (the force is quadratic
    in ``x``), so the trapezoidal rule on ``points >= 8`` equally spaced angles is exact up to
    rounding.  By Stokes' theorem the work equals ``π ρ²`` times the curl of ``M a`` in the
    plane, averaged over the disc.
    """
    chain = _check_chain(chain)
    radius = check_real("radius", radius, minimum=0.0, maximum=10.0, min_inclusive=False)
    points = check_int("points", points, minimum=8, maximum=100_000)
    c = chain.x0 if center is None else check_real_array("center", center)
    if c.shape != (chain.n,) or not np.all(np.isfinite(c)):
        raise ValueError(f"center must be {chain.n} finite values, got shape {c.shape}")
    if plane is None:
        s = mode_matrix(chain.n)
        u, w = s[:, 1], s[:, 2]
    else:
        p = check_real_array("plane", plane)
        if p.shape != (2, chain.n):
            raise ValueError(f"plane must be two vectors of length N = {chain.n}, got shape {p.shape}")
        u, w = p
        if u.shape != (chain.n,) or w.shape != (chain.n,):
            raise ValueError(f"plane must be two vectors of length N = {chain.n}")
    # orthonormalise (Gram–Schmidt)
    nu = np.linalg.norm(u)
    if nu == 0:
        raise ValueError("plane vectors must be linearly independent and non-zero")
    u = u / nu
    w = w - (w @ u) * u
    nw = np.linalg.norm(w)
    if nw < 1e-12:
        raise ValueError("plane vectors must be linearly independent and non-zero")
    w = w / nw
    theta = 2.0 * np.pi * np.arange(points) / points
    x = c + radius * (np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * w)
    dx = radius * (-np.sin(theta)[:, None] * u + np.cos(theta)[:, None] * w)  # dx/dθ
    integrand = np.sum(mass_weighted_force(chain, x, masses) * dx, axis=1)
    step = 2.0 * np.pi / points
    return LoopWork(float(integrand.sum() * step), float(np.abs(integrand).sum() * step))


# ---------------------------------------------------------------- ensembles
def energy_ratio(ens: EnsembleResult) -> np.ndarray:
    """``Σ_k E_k(t) / Σ_k E_k(0)`` of every draw, shape (D, K).

    After the stop of a diverged draw the value is ``+inf`` (its energy is past every bound), so
    that quantiles over draws count diverged draws at the top instead of dropping them.
    """
    ens = check_ensemble(ens)
    ratio = ens.total / ens.reference[:, None]
    k = np.arange(ens.t.size)[None, :]
    after = k >= ens.n_valid[:, None]
    return np.where(after, np.inf, ratio)


def growth_quantiles(ens: EnsembleResult, quantiles=(0.1, 0.5, 0.9)) -> np.ndarray:
    """Quantiles over draws of :func:`energy_ratio` at every sample, shape (len(quantiles), K).

    Uses the inverted-CDF definition (an observed value, no interpolation), so a quantile is
    ``inf`` exactly when more than that share of the draws has diverged by then.
    """
    ens = check_ensemble(ens)
    q = check_real_array("quantiles", quantiles)
    if q.ndim != 1 or q.size == 0 or np.any((q < 0) | (q > 1)):
        raise ValueError(f"quantiles must be a non-empty list of values in [0, 1], got {quantiles!r}")
    return np.quantile(energy_ratio(ens), q, axis=0, method="inverted_cdf")


def growth_at_peak(ens: EnsembleResult) -> np.ndarray:
    """``Σ_k E_k / E(0)`` of every draw at ``t_peak``, the time where its R is measured (NaN if diverged)."""
    ens = check_ensemble(ens)
    out = np.full(ens.draws, np.nan)
    ok = np.isfinite(ens.t_peak)
    idx = np.searchsorted(ens.t, ens.t_peak[ok])
    out[ok] = ens.total[np.flatnonzero(ok), idx] / ens.reference[ok]
    return out


def divergence_fraction(ens: EnsembleResult, confidence: float = 0.95) -> tuple[float, float, float, int, int]:
    """``(fraction, ci_low, ci_high, k, n)`` of draws labelled ``"diverged"`` (Clopper–Pearson interval).

    A draw diverges when a bond stretch passes the cubic barrier, ``α b_j r_j < -1``, or the state
    becomes non-finite, before the end of the run (by default ``1.5 T_R``): "diverged" means
    "diverged before ``t_end``", not "diverges ever".
    """
    f, lo, hi = check_ensemble(ens).fractions(confidence)["diverged"]
    return f, lo, hi, int(np.sum(ens.labels == "diverged")), ens.draws


def divergence_times(ens: EnsembleResult) -> np.ndarray:
    """``t_stop / T_R`` of the diverged draws, sorted (empty if none diverged).

    ``t_stop`` is the first sample after the barrier was crossed (within ``T_1/8`` by default).
    """
    ens = check_ensemble(ens)
    return np.sort(ens.t_stop[ens.labels == "diverged"] / ens.t_recurrence)


def growth_recurrence_correlation(ens: EnsembleResult, growth=None) -> tuple[float, float, int]:
    """Spearman's ``(rho, p, n)`` between ``R`` and the energy growth over the draws that did not diverge.

    ``growth`` defaults to :func:`growth_at_peak` (the harmonic energy when R is measured).
    ``rho`` is NaN when fewer than 3 draws are left or either variable is constant.
    """
    ens = check_ensemble(ens)
    g = growth_at_peak(ens) if growth is None else check_real_array("growth", growth)
    if g.shape != (ens.draws,):
        raise ValueError(f"growth must have one value per draw ({ens.draws}), got shape {g.shape}")
    ok = np.isfinite(ens.R) & np.isfinite(g)
    n = int(ok.sum())
    if n < 3 or np.ptp(ens.R[ok]) == 0 or np.ptp(g[ok]) == 0:
        return float("nan"), float("nan"), n
    from scipy.stats import spearmanr  # scipy.stats is slow to import

    res = spearmanr(ens.R[ok], g[ok])
    return float(res.statistic), float(res.pvalue), n


# ---------------------------------------------------------------- an independent solver
@nb.njit(cache=True, nogil=True)
def _rk8_kernel(x0, v0, lin, nl, bonds, alpha, alpha_bonds, h, steps, n_samples, a, b, out_x, out_v):
    """Fixed steps ``h`` of the explicit Runge–Kutta method of DOP853 (12 stages, order 8: ``a``, ``b``)
    on ``ẍ = F(x)``; samples every ``steps`` steps into ``out_x``/``out_v``.  Returns ``(status,
    samples)``: BARRIER when a step ends with a bond past the barrier or a non-finite state."""
    n = x0.shape[0]
    y = np.empty(2 * n)
    y[:n] = x0
    y[n:] = v0
    stages = b.shape[0]
    k = np.empty((stages, 2 * n))
    tmp = np.empty(2 * n)
    acc = np.empty(n)
    g = np.empty(n + 1)
    for s in range(1, n_samples):
        for _ in range(steps):
            for i in range(stages):
                for q in range(2 * n):
                    tmp[q] = y[q]
                for j in range(i):
                    c = h * a[i, j]
                    if c != 0.0:
                        for q in range(2 * n):
                            tmp[q] += c * k[j, q]
                acceleration_into(tmp[:n], lin, nl, bonds, alpha, acc, g)
                for q in range(n):
                    k[i, q] = tmp[n + q]
                    k[i, n + q] = acc[q]
            for i in range(stages):
                c = h * b[i]
                for q in range(2 * n):
                    y[q] += c * k[i, q]
            if not np.all(np.isfinite(y)) or barrier_indicator(y[:n] * nl, alpha_bonds) < -1.0:
                return 1, s
        out_x[s] = y[:n]
        out_v[s] = y[n:]
    return 0, n_samples


def rk8_run(chain: FPUTChain, t_end: float, sample_every: float, h: float = CHECK_STEP) -> dict:
    """``chain`` integrated with DOP853's Runge–Kutta method at a fixed step (about ``h``, a whole
    number of steps per sample): ``t``, ``x``, ``v`` at the samples reached and ``status``
    (:class:`~fpulib.engine.status.Status` ``OK`` or ``BARRIER``), ``t_stop``.

    An integrator that shares nothing with the splitting kernels but the force
    (``acceleration_into`` of :mod:`!fpulib.engine.forces`): not symplectic, no step control, order 8.
    Its tableau is SciPy's (``scipy.integrate._ivp.dop853_coefficients``).  Compiled, it runs the
    whole recurrence window of an N = 64 draw in seconds, where SciPy's ``solve_ivp`` at rtol 1e-12
    needs some 1e7 right-hand-side calls for draw 0 of the ±10 % linear-only ensemble.  For the
    paper's models only (no spring constants).
    """
    from scipy.integrate._ivp import dop853_coefficients as dop

    chain = _check_chain(chain)
    if chain.has_springs:
        raise ValueError("rk8_run runs the paper's models only (no spring constants)")
    t_end = check_real("t_end", t_end, minimum=0.0, min_inclusive=False)
    sample_every = check_real("sample_every", sample_every, minimum=0.0, maximum=t_end, min_inclusive=False)
    h = check_real("h", h, minimum=0.0, maximum=sample_every, min_inclusive=False)
    times = sample_times(t_end, sample_every)
    steps = int(np.ceil(sample_every / h - 1e-9))
    out_x = np.full((times.size, chain.n), np.nan)
    out_v = np.full((times.size, chain.n), np.nan)
    out_x[0], out_v[0] = chain.x0, chain.v0
    a = np.ascontiguousarray(dop.A[: dop.N_STAGES, : dop.N_STAGES])
    b = np.ascontiguousarray(dop.B)
    nl = np.ascontiguousarray(chain.nonlinear)
    status, written = _rk8_kernel(
        np.ascontiguousarray(chain.x0),
        np.ascontiguousarray(chain.v0),
        np.ascontiguousarray(chain.linear),
        nl,
        np.ascontiguousarray(chain.bonds),
        float(chain.alpha),
        chain.alpha * np.ascontiguousarray(chain.bonds),
        sample_every / steps,
        steps,
        times.size,
        a,
        b,
        out_x,
        out_v,
    )
    status = Status.BARRIER if status else Status.OK
    t_stop = float(times[-1]) if status == Status.OK else float(times[written - 1] + sample_every)
    return {"t": times[:written], "x": out_x[:written], "v": out_v[:written], "status": status, "t_stop": t_stop}


def solver_check(
    setting: Setting, draws: int = 20, *, seed: int = 0, ensemble_draws: int = 100, span: float = 1.5, workers: int = 2
) -> dict:
    """Draws ``0 .. draws-1`` of the ensemble ``(setting, ensemble_draws, seed)`` run again with
    :func:`rk8_run` (step :data:`CHECK_STEP`) over ``span`` T_R, measured as the ensemble
    measures its draws (the share of mode ``setting.mode`` in ``Σ_k E_k``, sampled every
    ``T_1/8``, window :data:`~fpulib.ensembles.recurrence.WINDOW`).

    The draws run in ``workers`` threads (the compiled kernel releases the GIL); the result does not
    depend on ``workers``.  Returns named arrays (for :func:`fpulib.ensembles.store.cached_arrays`;
    the mode energies pass through BLAS): ``draw``, ``R``, ``label``, ``t_stop`` (in T_R),
    ``diverged`` and ``seconds`` (the wall time of each run).
    """
    import time
    from concurrent.futures import ThreadPoolExecutor

    if not isinstance(setting, Setting):
        raise ParameterTypeError(f"setting must be an fpulib.ensembles.ensemble.Setting, got {type(setting).__name__}")
    seed = SEED.check(seed)
    ensemble_draws = DRAWS.check(ensemble_draws, name="ensemble_draws")
    draws = DRAWS.check(draws, maximum=ensemble_draws)
    span = SPAN.check(span)
    if span <= 1.0 + WINDOW:
        raise ValueError(f"span must be > {1.0 + WINDOW:g} (1 + window, the end of the recurrence window), got {span}")
    workers = WORKERS.check(workers)
    t_rec = setting.recurrence_time()
    t1 = period_of(setting.n)

    def one(d):
        chain = setting.drawn(seed, ensemble_draws, d)
        start = time.perf_counter()
        run = rk8_run(chain, span * t_rec, t1 / 8)
        seconds = time.perf_counter() - start
        e = mode_energies(run["x"], run["v"])
        m = recurrence_metrics(
            run["t"],
            e[:, setting.mode - 1] / e.sum(axis=-1),
            t_rec,
            t1,
            window=WINDOW,
            t_stop=run["t_stop"],
            diverged=run["status"] != Status.OK,
        )
        return d, m.R, m.label, run["t_stop"] / t_rec, m.label == "diverged", seconds

    with ThreadPoolExecutor(max_workers=workers) as pool:
        rows = list(pool.map(one, range(draws)))
    d, r, label, t_stop, div, seconds = zip(*rows, strict=True)
    return {
        "draw": np.array(d, dtype=np.int64),
        "R": np.array(r, dtype=float),
        "label": np.array(label, dtype="U16"),
        "t_stop": np.array(t_stop, dtype=float),
        "diverged": np.array(div, dtype=bool),
        "seconds": np.array(seconds, dtype=float),
    }
