"""One entry point, :func:`simulate`, for every integrator, and one result type.

>>> from fpulib import eq1_homogeneous, simulate
>>> res = simulate(eq1_homogeneous(32), t_end=1000.0, sample_every=10.0)
>>> res.success, res.t[-1], res.x.shape
(True, 1000.0, (101, 32))
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from .. import _limits
from .._interrupt import StopToken, check_stop, run_interruptible
from .._limits import DT, T_END
from .._validate import ParameterTypeError, check_bool, check_choice, check_int, check_real
from .integrators.raw import RawRun
from .integrators.scipy_ivp import DEFAULT_MAX_NFEV, SCIPY_METHODS, integrate_scipy
from .integrators.splitting import (
    DEFAULT_DT,
    DEFAULT_SCHEME,
    LANES,
    SCHEMES,
    integrate_splitting,
    integrate_splitting_batch,
)
from .models import FPUTChain
from .modes import harmonic_energy, mode_energies, mode_energies_of
from .status import MESSAGES, Status, diverged

__all__ = [
    "DEFAULT_MAX_NFEV",
    "DEFAULT_METHOD",
    "MAX_SAMPLE_BYTES",
    "MAX_STEPS",
    "MAX_STEPS_PER_SAMPLE",
    "MAX_T_END",
    "METHODS",
    "ModeEnergyRun",
    "RunSpec",
    "SimulationResult",
    "Status",
    "StopToken",
    "check_run_arguments",
    "resolve_run",
    "run_mode_energies",
    "run_mode_energy",
    "sample_times",
    "simulate",
    "simulate_mode_energies",
    "simulate_mode_energies_batch",
]

#: Every method :func:`simulate` accepts — the compiled splitting schemes and SciPy's solvers.
METHODS = (*SCHEMES, *SCIPY_METHODS)
#: The method used when none is named.
DEFAULT_METHOD = DEFAULT_SCHEME
#: Largest ``t_end`` accepted (defined once, in ``fpulib._limits``).
MAX_T_END = _limits.MAX_T_END
#: Largest number of steps ``(t_end / sample_every) · ceil(sample_every / dt)`` of a splitting run —
#: a thousand times the book's longest runs (some 1e6 steps).  Refused before any work, naming ``dt``
#: and ``t_end``.
MAX_STEPS = 10**9
#: Largest number of splitting steps in one sample interval, ``ceil(sample_every / dt)`` — the
#: interval is compiled into one program of that many steps (:func:`!fpulib.engine.integrators.splitting.interval_program`,
#: some 200 bytes a step while it is built).  The book's runs take at most a few hundred.
MAX_STEPS_PER_SAMPLE = 10_000
#: Largest memory for the stored samples (times and states, or times and mode energies) — 2 GiB.
#: Refused before any allocation, naming ``sample_every``.
MAX_SAMPLE_BYTES = 2 * 1024**3


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """What :func:`simulate` returns, whatever the method.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Sample times (only those reached before a stop).
    x, v : ndarray, shape (K, N)
        Positions and velocities at ``t``; always finite.
    status : Status
        Why the run stopped (:class:`fpulib.engine.status.Status`, an ``IntEnum``): ``OK`` (0) reached
        ``t_end``; ``BARRIER`` (1) diverged, a bond passed the cubic barrier (checked at
        ``t = 0`` too); ``NONFINITE`` (2) diverged, the state became non-finite;
        ``SOLVER_FAILED`` (3) the SciPy solver gave up; ``WORK_LIMIT`` (4) a SciPy method
        reached ``max_nfev`` force evaluations; ``INTERRUPTED`` (5) stopped by a
        :class:`~fpulib._interrupt.StopToken` (``stop=``).
    message : str
        Why the run stopped, in words (:data:`fpulib.engine.status.MESSAGES` and the time).
    t_stop : float
        Time at which the run stopped: ``t_end`` (the last sample) on success; 0 for a chain
        started past the barrier; for a divergence the time it was detected (the barrier
        event of a SciPy method; the end of the sample interval of a splitting scheme, so
        to within one sample); for ``WORK_LIMIT`` the time reached; for ``INTERRUPTED``
        the last stored sample (splitting) or the time reached (SciPy).
    method : str
        The method that ran.
    nfev : int
        Force evaluations.
    chain : FPUTChain
        The model that was integrated.
    options : dict
        Method options used (``dt`` or ``rtol``/``atol``/``max_nfev``).
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    status: Status
    message: str
    t_stop: float
    method: str
    nfev: int
    chain: FPUTChain
    options: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """True when the run reached ``t_end``."""
        return self.status == Status.OK

    @property
    def diverged(self) -> bool:
        """True when the chain escaped over the barrier or blew up (``BARRIER`` or ``NONFINITE``)."""
        return diverged(self.status)

    def mode_energies(self) -> np.ndarray:
        """Harmonic mode energies ``E_k(t)``, shape (K, N)."""
        return mode_energies(self.x, self.v)

    def hamiltonian(self) -> np.ndarray:
        """The conserved energy along the run (conservative variants only)."""
        return self.chain.hamiltonian(self.x, self.v)


def _sample_count(t_end: float, sample_every: float) -> int:
    return math.floor(t_end / sample_every * (1.0 + 1e-12)) + 1


def sample_times(t_end: float, sample_every: float) -> np.ndarray:
    """Sample times ``0, Δ, 2Δ, …`` up to the last multiple of ``Δ`` not after ``t_end``."""
    return np.arange(_sample_count(t_end, sample_every)) * sample_every


@dataclass(frozen=True, eq=False)
class RunSpec:
    """A run's resolved sampling and integrator, checked once: what the kernels take (:func:`run_mode_energies`)."""

    times: np.ndarray
    method: str
    options: dict
    steps: int | None
    modes: int = 0


def check_run_arguments(chain, t_end, sample_every, method, dt, rtol, atol, max_nfev, stop, width):
    """Check everything and return ``(times, method, options, steps_per_sample)``.

    Every option is checked for type and range on every path, also the ones the method does not
    use (``dt`` for SciPy, ``rtol``/``atol``/``max_nfev`` for the splitting schemes), so a typo
    is never silently ignored.  ``width`` is the number of stored values per sample besides the
    time (memory check).  Nothing is allocated before all checks passed.
    """
    if not isinstance(chain, FPUTChain):
        raise ParameterTypeError(f"chain must be an FPUTChain (see fpulib.engine.models), got {type(chain).__name__}")
    t_end = T_END.check(t_end)
    sample_every = check_real("sample_every", sample_every, minimum=0.0, maximum=t_end, min_inclusive=False)
    if not isinstance(method, str):
        raise ParameterTypeError(f"method must be a string, one of {', '.join(map(repr, METHODS))}; got {method!r}")
    method = check_choice("method", method, METHODS)
    dt = DT.check_optional(dt)
    rtol = check_real("rtol", rtol, minimum=0.0, maximum=1.0, min_inclusive=False)
    atol = check_real("atol", atol, minimum=0.0, maximum=1.0, min_inclusive=False)
    if isinstance(max_nfev, bool) or not isinstance(max_nfev, numbers.Integral):
        raise ParameterTypeError(f"max_nfev must be an integer, got {type(max_nfev).__name__} {max_nfev!r}")
    max_nfev = check_int("max_nfev", max_nfev, minimum=1)
    check_stop(stop)
    spec = resolve_run(t_end, sample_every, method, dt, width=width, rtol=rtol, atol=atol, max_nfev=max_nfev)
    return spec.times, spec.method, spec.options, spec.steps


def resolve_run(
    t_end: float,
    sample_every: float,
    method: str,
    dt: float | None,
    *,
    width: int,
    modes: int = 0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_nfev: int = DEFAULT_MAX_NFEV,
) -> RunSpec:
    """The :class:`RunSpec` of a run whose values are each in range already (checked by :mod:`!fpulib._limits`):
    only the checks that tie them together (the memory of ``width`` values a sample, ``dt`` against
    ``sample_every``, the step counts)."""
    count = _sample_count(t_end, sample_every)
    size = count * (width + 1) * 8
    if size > MAX_SAMPLE_BYTES:
        raise ValueError(
            f"the run would store {count} samples of {width + 1} values ({size / 1024**3:.3g} GiB), more than "
            f"MAX_SAMPLE_BYTES = {MAX_SAMPLE_BYTES / 1024**3:g} GiB: pass a larger sample_every "
            f"(>= {sample_every * size / MAX_SAMPLE_BYTES:.3g}) or a smaller t_end"
            + (", or keep only a few mode energies (simulate_mode_energies)" if width > 1 else "")
        )
    steps = None
    if method in SCHEMES:
        if dt is None:
            dt = DEFAULT_DT
            if dt > sample_every:
                raise ValueError(
                    f"the default step dt = {DEFAULT_DT} exceeds sample_every = {sample_every:g}: "
                    f"pass a smaller dt (0 < dt <= {sample_every:g}) or a larger sample_every"
                )
        elif dt > sample_every:
            raise ValueError(f"dt must be <= sample_every = {sample_every:g} (and <= 2), got {dt:g}")
        per_sample = sample_every / dt
        if per_sample > MAX_STEPS_PER_SAMPLE + 1e-9:
            raise ValueError(
                f"sample_every / dt = {sample_every:g} / {dt:g} = {per_sample:.3g} steps per sample, more than "
                f"MAX_STEPS_PER_SAMPLE = {MAX_STEPS_PER_SAMPLE} (each sample interval is compiled into one "
                "program): pass a larger dt or a smaller sample_every"
            )
        intervals = count - 1
        if max(intervals, 1) * (sample_every / dt) > MAX_STEPS:
            raise ValueError(
                f"dt = {dt:g} with t_end = {t_end:g} needs about {t_end / dt:.3g} steps, more than "
                f"MAX_STEPS = {MAX_STEPS:.0e}: pass a larger dt or a smaller t_end"
            )
        steps = math.ceil(sample_every / dt - 1e-9)
        options = {"dt": sample_every / steps}
    else:
        options = {"rtol": rtol, "atol": atol, "max_nfev": max_nfev}
    return RunSpec(sample_times(t_end, sample_every), method, options, steps, modes)


def _integrate(chain, times, method, options, steps, modes, stop, keep_states=False) -> RawRun:
    """Dispatch to the integrator; ``options`` is not modified.

    ``modes == 0``: the :class:`RawRun` holds the states; ``modes > 0``: the first ``modes``
    mode energies and the harmonic total (SciPy: computed from its states, cut at the first
    sample whose energies are not finite, which then ends the run as ``NONFINITE``), and the
    states as well with ``keep_states`` (cut at the same sample).
    """
    if method in SCHEMES:
        return integrate_splitting(chain, times, steps, options["dt"], method, modes, stop, keep_states)
    run = integrate_scipy(chain, times, method, options["rtol"], options["atol"], options["max_nfev"], stop)
    if not modes:
        return run
    with np.errstate(over="ignore", invalid="ignore"):
        e = mode_energies(run.x, run.v, modes=modes)
        total = harmonic_energy(run.x, run.v)
    finite = np.isfinite(e).all(axis=1) & np.isfinite(total)
    status, t_stop, k = run.status, run.t_stop, run.samples
    if not finite.all():
        k = int(np.argmin(finite))
        if not diverged(status):
            status = Status.NONFINITE
            t_stop = float(times[k])
    kept = {"x": run.x[:k], "v": run.v[:k]} if keep_states else {}
    return RawRun(status, k, t_stop, run.nfev, energies=e[:k], total=total[:k], detail=run.detail, **kept)


def _stop_message(run: RawRun) -> str:
    if run.status == Status.OK:
        return MESSAGES[Status.OK]
    base = MESSAGES[run.status]
    if run.detail:
        base = f"{base} ({run.detail})"
    return f"{base} at t ≈ {run.t_stop:.6g}"


def _run(chain, times, method, options, steps, modes, stop, keep_states=False) -> RawRun:
    return run_interruptible(
        lambda token: _integrate(chain, times, method, options, steps, modes, token, keep_states), stop
    )


def simulate(
    chain: FPUTChain,
    t_end: float,
    sample_every: float,
    *,
    method: str = DEFAULT_METHOD,
    dt: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_nfev: int = DEFAULT_MAX_NFEV,
    stop: StopToken | None = None,
) -> SimulationResult:
    """Integrate a chain from its initial state to ``t_end``, sampling every ``sample_every``.

    Parameters
    ----------
    chain : FPUTChain
        The model (Eq. 1, 2 or 5; see :mod:`fpulib.engine.models`).
    t_end : float
        Final time, > 0 and at most :data:`MAX_T_END` (1e9).
    sample_every : float
        Interval between stored samples, ``0 < sample_every <= t_end``.
        Samples are at its multiples up to ``t_end``; their memory is capped by
        :data:`MAX_SAMPLE_BYTES` (2 GiB; a ``ValueError`` before anything is allocated).
    method : str
        A splitting scheme (``"bm6"`` default, ``"bm4"``, ``"aba864"``,
        ``"yoshida4"``, ``"leapfrog"``) or a SciPy method (``"RK45"``,
        ``"LSODA"``, ``"DOP853"``).
    dt : float, optional
        Step of a splitting scheme, ``0 < dt <= min(sample_every, 2)``.
        The step is shrunk so that a whole number of steps fits one sample
        interval.  Default :data:`!fpulib.engine.integrators.splitting.DEFAULT_DT`.  The
        number of steps is capped by :data:`MAX_STEPS`.  A SciPy method ignores it,
        but a given ``dt`` is still checked (type, ``0 < dt <= 2``).
    rtol, atol : float
        Tolerances of a SciPy method, in ``(0, 1]``.  The splitting schemes ignore them,
        but they are still checked.  The defaults are tight on purpose: SciPy's own
        defaults (rtol 1e-3) fake a loss of recurrence (see the book's solver-fidelity chapter).
    max_nfev : int
        Cap on the right-hand-side evaluations of a SciPy method, >= 1 (default
        :data:`DEFAULT_MAX_NFEV`, 5e7, about 20 times the book's largest run); the run then
        ends with ``Status.WORK_LIMIT``.  The splitting schemes are bounded by ``MAX_STEPS``.
    stop : fpulib._interrupt.StopToken, optional
        Set it (from any thread) to stop the run within one step; the result then has
        ``Status.INTERRUPTED``.  Without a token, a call from the main thread runs the
        integrator in a worker thread so that Ctrl-C stops it and raises ``KeyboardInterrupt``
        within a fraction of a second.

    Returns
    -------
    SimulationResult
        Finite samples up to the stop; ``status`` and ``message`` say why it stopped.

    Raises
    ------
    TypeError
        An argument of the wrong type (named in the message).
    ValueError
        An argument out of its range, or a run above :data:`MAX_SAMPLE_BYTES` or :data:`MAX_STEPS`.
    """
    times, method, options, steps = check_run_arguments(
        chain, t_end, sample_every, method, dt, rtol, atol, max_nfev, stop, width=2 * getattr(chain, "n", 0)
    )
    run = _run(chain, times, method, options, steps, 0, stop)
    return SimulationResult(
        t=times[: run.samples],
        x=run.x,
        v=run.v,
        status=run.status,
        message=_stop_message(run),
        t_stop=run.t_stop,
        method=method,
        nfev=run.nfev,
        chain=chain,
        options=dict(options),
    )


@dataclass(frozen=True, eq=False)
class ModeEnergyRun:
    """What :func:`simulate_mode_energies` returns.

    ``energies[s, k-1] = E_k(t[s])`` for the kept modes, ``total[s] = Σ_k E_k(t[s])``
    over all N modes, ``reference = total[0]``.  Every kept sample has finite energies and
    total: the first sample where they overflow ends the run as ``Status.NONFINITE``.
    ``status``, ``message`` and ``t_stop`` as in :class:`SimulationResult`.  ``x`` and ``v``
    (shape (samples, N)) are the states at the same samples when the run was asked to keep
    them (``keep_states``), else None.
    """

    t: np.ndarray
    energies: np.ndarray
    total: np.ndarray
    reference: float
    status: Status
    message: str
    t_stop: float
    nfev: int
    x: np.ndarray | None = None
    v: np.ndarray | None = None

    @property
    def diverged(self) -> bool:
        """True for ``Status.BARRIER`` or ``Status.NONFINITE``."""
        return diverged(self.status)


def simulate_mode_energies(
    chain: FPUTChain,
    t_end: float,
    sample_every: float,
    modes: int,
    *,
    method: str = DEFAULT_METHOD,
    dt: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_nfev: int = DEFAULT_MAX_NFEV,
    stop: StopToken | None = None,
    keep_states: bool = False,
) -> ModeEnergyRun:
    """Like :func:`simulate` but keeps only ``E_1..E_modes`` at each sample (no states).

    The splitting kernels project each sample on the fly, so a long run needs
    no memory for the states: this is what :func:`fpulib.ensembles.ensemble.ensemble` and
    the widgets use.  (A SciPy method stores the states and projects them afterwards.)
    ``keep_states=True`` keeps the states too (``x``, ``v``), for a projection onto
    another basis (:func:`fpulib.studies.own_modes.measure_chain`); the energies are the same bits.
    """
    keep_states = check_bool("keep_states", keep_states)
    if not isinstance(chain, FPUTChain):
        raise ParameterTypeError(f"chain must be an FPUTChain (see fpulib.engine.models), got {type(chain).__name__}")
    if isinstance(modes, bool) or not isinstance(modes, numbers.Integral):
        raise ParameterTypeError(f"modes must be an integer, got {type(modes).__name__} {modes!r}")
    modes = check_int("modes", modes, minimum=1, maximum=chain.n)
    width = 2 * chain.n if method in SCIPY_METHODS else modes + 1
    width += 2 * chain.n if keep_states and method not in SCIPY_METHODS else 0
    times, method, options, steps = check_run_arguments(
        chain, t_end, sample_every, method, dt, rtol, atol, max_nfev, stop, width=width
    )
    reference = _reference(chain)
    run = _run(chain, times, method, options, steps, modes, stop, keep_states)
    return _mode_energy_run(run, times, reference)


def _mode_energy_run(run: RawRun, times: np.ndarray, reference: float) -> ModeEnergyRun:
    return ModeEnergyRun(
        t=times[: run.samples],
        energies=run.energies,
        total=run.total,
        reference=reference,
        status=run.status,
        message=_stop_message(run),
        t_stop=run.t_stop,
        nfev=run.nfev,
        x=run.x,
        v=run.v,
    )


def _reference(chain: FPUTChain) -> float:
    """``Σ_k E_k(0)`` of ``chain``, the :attr:`ModeEnergyRun.reference`."""
    with np.errstate(over="ignore", invalid="ignore"):
        return float(mode_energies_of(chain.x0, chain.v0, chain.n).sum())


def run_mode_energy(chain: FPUTChain, spec: RunSpec, stop: StopToken | None = None) -> ModeEnergyRun:
    """:func:`simulate_mode_energies` of a chain and a :class:`RunSpec` checked already (:func:`resolve_run`): the
    one-chain kernel, without the checks; the same bits."""
    run = _run(chain, spec.times, spec.method, spec.options, spec.steps, spec.modes, stop)
    return _mode_energy_run(run, spec.times, _reference(chain))


def simulate_mode_energies_batch(
    chains,
    t_end: float,
    sample_every: float,
    modes: int,
    *,
    method: str = DEFAULT_METHOD,
    dt: float | None = None,
    stop: StopToken | None = None,
) -> list[ModeEnergyRun]:
    """:func:`simulate_mode_energies` of several chains with the same N and α: one result per chain, bit for bit.

    A splitting method runs the chains :data:`!fpulib.engine.integrators.splitting.LANES` at a time in
    the batch kernel (:func:`!fpulib.engine.integrators.splitting.integrate_splitting_batch`, one draw
    per vector lane); a SciPy method runs them one by one.  What :func:`fpulib.ensembles.ensemble.ensemble`
    and :func:`fpulib.scale.sweep.sweep` use.  Every chain is checked before any work.
    """
    chains = list(chains)
    if not chains:
        raise ValueError("chains must hold at least one FPUTChain, got none")
    if not all(isinstance(c, FPUTChain) for c in chains):
        raise ParameterTypeError("chains must be FPUTChain objects (see fpulib.engine.models)")
    if method not in SCHEMES:
        return [simulate_mode_energies(c, t_end, sample_every, modes, method=method, dt=dt, stop=stop) for c in chains]
    n, alpha = chains[0].n, chains[0].alpha
    if any(c.n != n or c.alpha != alpha for c in chains):
        raise ValueError("chains must share n and alpha (one setting's draws)")
    if isinstance(modes, bool) or not isinstance(modes, numbers.Integral):
        raise ParameterTypeError(f"modes must be an integer, got {type(modes).__name__} {modes!r}")
    modes = check_int("modes", modes, minimum=1, maximum=n)
    times, method, options, steps = check_run_arguments(
        chains[0], t_end, sample_every, method, dt, 1e-10, 1e-12, DEFAULT_MAX_NFEV, stop, width=modes + 1
    )
    return run_mode_energies(chains, RunSpec(times, method, options, steps, modes), stop)


def run_mode_energies(chains, spec: RunSpec, stop: StopToken | None) -> list[ModeEnergyRun]:
    """:func:`simulate_mode_energies_batch` of chains and a :class:`RunSpec` checked already (:func:`resolve_run`,
    chains of one setting's draws): the kernels, without the checks; one result per chain, the same bits.

    A splitting method runs :data:`!fpulib.engine.integrators.splitting.LANES` chains at a time in the batch
    kernel; a SciPy method runs them one by one.
    """
    times, method, options, steps, modes = spec.times, spec.method, spec.options, spec.steps, spec.modes
    if method not in SCHEMES:
        return [
            _mode_energy_run(_run(c, times, method, options, steps, modes, stop), times, _reference(c)) for c in chains
        ]
    out = []
    for start in range(0, len(chains), LANES):
        part = chains[start : start + LANES]
        runs = run_interruptible(
            lambda token, part=part: integrate_splitting_batch(
                part, times, steps, options["dt"], method, modes, token, lanes=LANES
            ),
            stop,
        )
        out += [_mode_energy_run(run, times, _reference(c)) for run, c in zip(runs, part, strict=True)]
    return out
