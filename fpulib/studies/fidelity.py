r"""Solver fidelity: how the integrator and its tolerances change what the ideal chain (Eq. 1) does.

The paper integrated its chains with MATLAB's ``ode45`` and SciPy's LSODA.  This module runs
the homogeneous chain of Eq. 1 (``eq-fput-alpha`` in the book) from the paper's initial state
(Eq. 3–4) with one method and one set of options, records what the book's recurrence
measure and the work–precision comparison need, and scores the run against a tight reference.

.. rubric:: Definitions (``benchmarks/run_benchmarks.py``, section (a), imports them from here)

chain
    :data:`N` ``= 64`` oscillators, :data:`ALPHA` ``= 0.25``: the paper's chain, from Eq. 3–4.
samples
    Every ``T_1/4`` (``T_1 = 2π/ω_1``), from 0 to ``t_end``.
``E_k`` error (:func:`mode_energy_error`)
    ``max over samples with t <= until·T_R and k = 1..4 of |E_k - E_k,ref| / Σ_k E_k(0)``:
    the largest error of the four lowest mode energies, relative to the total (harmonic)
    energy at ``t = 0``, against the reference run :data:`REFERENCE` (DOP853, rtol 1e-12,
    atol 1e-14).
energy error
    ``|H(t) - H(0)| / H(0)`` with ``H`` the chain's Hamiltonian (:meth:`~fpulib.engine.models.FPUTChain.hamiltonian`),
    which Eq. 1 conserves exactly.
tolerances
    A SciPy run at SciPy's default ``rtol = 1e-3`` uses SciPy's default ``atol = 1e-6``; every
    other ``rtol`` uses ``atol = rtol·1e-2`` (:func:`scipy_atol`).
``R``
    The book's recurrence quality (:func:`fpulib.ensembles.recurrence.recurrence_metrics`): the peak of the
    smoothed share ``f = E_1/Σ_k E_k`` in ``[0.75 T_R, 1.25 T_R]``.  Runs therefore go to
    :data:`RUN_LENGTH` ``= 1.26 T_R`` (the last sample must not fall short of 1.25 T_R); the ``E_k`` error is measured on the benchmark's window
    ``t <= 1.2 T_R`` (:data:`ERROR_WINDOW`), whose samples are the same.

Wall times are measured inside :func:`run_solver` with :func:`best_of` (best of 3 for runs under
:data:`ONCE_ABOVE` ``= 2 s``, one run otherwise; the numba kernels are compiled before timing).  :func:`cached_run` stores them with
the run, so a wall time read from the cache is the one measured when the cache was filled.

The runs of chapter 08 (:func:`chapter_runs`) are made once, one after another, and committed as
:data:`RUNS_FILE` (:func:`runs_dataset`, ``make fidelity-data``): :func:`cached_run` reads a run from it
where this process's NumPy, SciPy, numba and BLAS kernels are the file's (:func:`committed_run`), and
the build reruns :data:`BUILD_RECHECK` and compares every sample (:func:`recheck_runs`): bit for bit
where the file records this process's numerics fingerprint (:mod:`fpulib.ensembles.numerics`), within
the stated rounding bound where it was made on another kind of CPU.

The benchmark's work–precision table is also written as JSON (:func:`write_benchmark_results`,
``benchmarks/results.json``, schema :data:`BENCHMARK_SCHEMA`); :func:`read_benchmark_results` and
:func:`benchmark_errors` read it back for the book.
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._limits import DT, SAMPLE_EVERY, T_END
from .._validate import ParameterTypeError, check_choice, check_int, check_real
from ..engine.integrators.scipy_ivp import SCIPY_METHODS
from ..engine.integrators.splitting import SCHEMES
from ..engine.models import FPUTChain, eq1_homogeneous
from ..engine.modes import fundamental_period, harmonic_energy, mode_energies
from ..engine.simulate import simulate
from ..engine.status import Status
from ..ensembles.numerics import fingerprint
from ..ensembles.recurrence import RecurrenceMetrics, recurrence_metrics, recurrence_time
from ..ensembles.store import blas_kernels, cached_arrays
from ..scale.datasets import (
    DATA_DIR,
    Comparison,
    DatasetError,
    RecheckError,
    check_dataset,
    describe,
    open_netcdf,
    provenance,
)

__all__ = [
    "ALPHA",
    "BENCHMARK_ROW_KEYS",
    "BENCHMARK_SCHEMA",
    "BUILD_RECHECK",
    "ERROR_WINDOW",
    "FINE_STEP",
    "H_DRIFT_CHAIN",
    "H_DRIFT_LIMIT",
    "MODES",
    "ONCE_ABOVE",
    "REFERENCE",
    "RUNS_COMMAND",
    "RUNS_FILE",
    "RUNS_LIBRARIES",
    "RUN_LENGTH",
    "SCHEME_STEPS",
    "SCIPY_DEFAULT_ATOL",
    "SCIPY_DEFAULT_RTOL",
    "SCIPY_TOLERANCES",
    "FidelityRun",
    "N",
    "benchmark_errors",
    "best_of",
    "cached_run",
    "chapter_runs",
    "committed_run",
    "ek_error",
    "energy_error",
    "load_runs",
    "machine",
    "mode_energy_error",
    "read_benchmark_results",
    "recheck_runs",
    "run_label",
    "run_solver",
    "runs_dataset",
    "scipy_atol",
    "write_benchmark_results",
]

#: The paper's chain of the comparison (chapter 08 and the benchmark) — N oscillators, coupling α.
N, ALPHA = 64, 0.25
#: Mode energies kept — E_1..E_4, as in the benchmarks, the ensembles and the widgets.
MODES = 4
#: SciPy's own defaults of ``solve_ivp`` (MATLAB's ``ode45`` has the same RelTol/AbsTol defaults).
SCIPY_DEFAULT_RTOL, SCIPY_DEFAULT_ATOL = 1e-3, 1e-6
#: The reference solution of chapter 08 and of the benchmark's section (a).
REFERENCE = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-14}
#: Run length in units of T_R — long enough for the book's R window (1 ± 0.25) T_R to end on a sample.
RUN_LENGTH = 1.26
#: The benchmark's work–precision window, in units of T_R — the E_k error is measured on t <= this.
ERROR_WINDOW = 1.2
#: The energy requirement that sets the default step (:data:`!fpulib.engine.integrators.splitting.DEFAULT_DT`) —
#: max ``|H/H0 - 1|`` over 1.2 T_R of the strongest mass disorder, Eq. 2 with ±10 % in both terms (the
#: chain of :data:`H_DRIFT_CHAIN`, N = 64).  Tested in tests/test_integrators.py; the benchmark's
#: section (a) measures it for every step of the default scheme.
H_DRIFT_LIMIT = 1e-7
#: ``fpulib.tolerant_chain`` arguments (besides N and α) of that chain.
H_DRIFT_CHAIN = {"percent": 10.0, "terms": "both", "coupling": "symmetric", "seed": 5}
#: Runs shorter than this many seconds are timed best of 3 (:func:`best_of`), longer ones once.
ONCE_ABOVE = 2.0
#: Version of the layout of ``benchmarks/results.json`` (:func:`write_benchmark_results`).
BENCHMARK_SCHEMA = 1


def best_of(fn: Callable[[], object], repeats: int = 3, once_above: float = ONCE_ABOVE) -> tuple[float, int, object]:
    """``(best seconds, runs, result of the best call)`` of calling ``fn()`` up to ``repeats`` times.

    The calls stop as soon as the best one took ``once_above`` seconds or more (``math.inf``:
    always ``repeats`` calls).  Wall time by :func:`time.perf_counter`.
    """
    repeats = check_int("repeats", repeats, minimum=1, maximum=1000)
    if once_above != math.inf:
        once_above = check_real("once_above", once_above, minimum=0.0)
    if not callable(fn):
        raise ParameterTypeError(f"fn must be callable, got {type(fn).__name__}")
    best, runs, out = math.inf, 0, None
    while runs < repeats and (runs == 0 or best < once_above):
        start = time.perf_counter()
        result = fn()
        seconds = time.perf_counter() - start
        if seconds < best:
            best, out = seconds, result
        runs += 1
    return best, runs, out


def mode_energy_error(energies: np.ndarray, reference: np.ndarray, e0: float) -> float:
    """The ``E_k`` error: ``max |energies - reference| / e0`` over samples and modes (same shapes).

    ``e0`` is the reference's total energy ``Σ_k E_k(0)``.
    """
    energies, reference = np.asarray(energies), np.asarray(reference)
    if energies.shape != reference.shape or energies.size == 0:
        raise ValueError(
            f"energies and reference must have the same non-empty shape, got {energies.shape} and {reference.shape}"
        )
    e0 = check_real("e0", e0, minimum=0.0, min_inclusive=False)
    return float(np.max(np.abs(energies - reference))) / e0


def scipy_atol(rtol: float) -> float:
    """The ``atol`` paired with ``rtol``: SciPy's default 1e-6 at its default rtol 1e-3, else ``rtol·1e-2``."""
    rtol = check_real("rtol", rtol, minimum=0.0, maximum=1.0, min_inclusive=False)
    return SCIPY_DEFAULT_ATOL if rtol == SCIPY_DEFAULT_RTOL else rtol * 1e-2


def energy_error(chain: FPUTChain, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``|H(x, v) - H(0)| / H(0)`` at each state (rows of ``x, v``), ``H(0)`` from the chain's initial state.

    Only for conservative chains (Eq. 1; Eq. 2 with equal tolerances in both terms; Eq. 5
    nonlinear-only): ``ValueError`` otherwise, as :meth:`~fpulib.engine.models.FPUTChain.hamiltonian`.
    """
    h0 = float(chain.hamiltonian(chain.x0, chain.v0))
    if not h0 > 0.0:
        raise ValueError(f"the chain's initial energy H(0) must be positive, got {h0!r}")
    return np.abs(chain.hamiltonian(x, v) - h0) / h0


def _options(method: str, dt, rtol, atol) -> dict:
    method = check_choice("method", method, (*SCHEMES, *SCIPY_METHODS))
    if method in SCHEMES:
        if rtol is not None or atol is not None:
            raise ValueError(f"rtol and atol apply to the SciPy methods only, not to {method!r}")
        return {"dt": DT.check_optional(dt)}
    if dt is not None:
        raise ValueError(f"dt applies to the splitting schemes only, not to {method!r}")
    rtol = (
        SCIPY_DEFAULT_RTOL if rtol is None else check_real("rtol", rtol, minimum=0.0, maximum=1.0, min_inclusive=False)
    )
    atol = scipy_atol(rtol) if atol is None else check_real("atol", atol, minimum=0.0, maximum=1.0, min_inclusive=False)
    return {"rtol": rtol, "atol": atol}


def run_solver(
    chain: FPUTChain,
    t_end: float,
    sample_every: float,
    method: str,
    *,
    dt: float | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    repeats: int = 3,
) -> dict[str, np.ndarray]:
    """One run of ``chain`` with one method and its options, through :func:`~fpulib.engine.simulate.simulate`.

    A splitting scheme takes ``dt`` (default: the scheme's default step); a SciPy method takes
    ``rtol`` (default SciPy's 1e-3) and ``atol`` (default :func:`scipy_atol`).  The run is timed
    best of ``repeats`` if it takes under 2 s, once otherwise.

    Returns a dict of arrays: ``t`` (K,), ``energies`` (K, 4) = E_1..E_4, ``total`` (K,) =
    Σ_k E_k over all N modes, ``h_error`` (K,) = :func:`energy_error`, and the scalars
    ``seconds`` (wall time), ``nfev``, ``status`` (0: reached ``t_end``) and ``used_dt`` (the
    step actually used by a splitting scheme, NaN for SciPy), ``machine`` (:func:`machine`) and
    ``load`` (:func:`os.getloadavg`'s 1-minute value at the end of the run: other processes sharing the CPU).

    Every argument is checked before the first run (the energy error needs a conservative chain).
    """
    if not isinstance(chain, FPUTChain):
        raise ParameterTypeError(f"chain must be an fpulib.engine.models.FPUTChain, got {type(chain).__name__}")
    chain.hamiltonian(chain.x0, chain.v0)  # ValueError now, not after the runs, for a non-conservative chain
    t_end = T_END.check(t_end)
    sample_every = SAMPLE_EVERY.check(sample_every, maximum=t_end)
    options = _options(method, dt, rtol, atol)
    repeats = check_int("repeats", repeats, minimum=1, maximum=10)
    if method in SCHEMES:  # compile the kernel before the clock starts
        simulate(chain, sample_every, sample_every, method=method, **options)
    best, _, res = best_of(lambda: simulate(chain, t_end, sample_every, method=method, **options), repeats)
    return {
        "t": res.t,
        "energies": mode_energies(res.x, res.v, modes=min(MODES, chain.n)),
        "total": harmonic_energy(res.x, res.v),
        "h_error": energy_error(chain, res.x, res.v),
        "seconds": np.float64(best),
        "nfev": np.int64(res.nfev),
        "status": np.int64(res.status),
        "used_dt": np.float64(res.options.get("dt", math.nan)),
        "machine": np.array(machine()),
        "load": np.float64(os.getloadavg()[0]),
    }


def machine() -> str:
    """The CPU model and logical core count, ``"<model name>, 2 logical cores"`` (labels wall times)."""
    name = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                name = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{name}, {os.cpu_count()} logical cores"


@dataclass(frozen=True)
class FidelityRun:
    """One cached run of the ideal chain (see :func:`cached_run`)."""

    method: str
    dt: float | None  # nominal step of a splitting scheme (None for SciPy)
    rtol: float | None  # SciPy's relative tolerance (None for a splitting scheme)
    atol: float | None  # SciPy's absolute tolerance (None for a splitting scheme)
    used_dt: float  # the step a splitting scheme actually used (NaN for SciPy)
    label: str  # legend text
    t: np.ndarray
    energies: np.ndarray  # (K, 4): E_1..E_4
    total: np.ndarray  # Σ_k E_k, all modes
    h_error: np.ndarray  # |H - H(0)| / H(0)
    seconds: float  # wall time measured when the cache entry was filled
    machine: str  # where it was measured
    load: float  # os.getloadavg()[0] then
    nfev: int
    status: int
    e0: float  # Σ_k E_k(0)
    t_recurrence: float
    t1: float

    @classmethod
    def from_arrays(
        cls,
        arrays,
        chain,
        *,
        method: str,
        t_recurrence: float,
        t1: float,
        dt: float | None = None,
        rtol: float | None = None,
        atol: float | None = None,
        label: str | None = None,
    ):
        """A run from the arrays :func:`run_solver` returns (directly or from the cache).

        ``dt`` (a splitting scheme) or ``rtol`` and ``atol`` (SciPy) are the options the run was
        made with; ``label`` defaults to :func:`run_label`.
        """
        method = check_choice("method", method, (*SCHEMES, *SCIPY_METHODS))
        used_dt = float(arrays["used_dt"])
        if method in SCHEMES:
            if dt is None or rtol is not None or atol is not None:
                raise ValueError(f"a {method!r} run needs dt and no rtol or atol, got {dt=}, {rtol=}, {atol=}")
        elif dt is not None or rtol is None or atol is None:
            raise ValueError(f"a {method!r} run needs rtol and atol and no dt, got {dt=}, {rtol=}, {atol=}")
        options = {"dt": dt} if method in SCHEMES else {"rtol": rtol, "atol": atol}
        return cls(
            method=method,
            dt=None if dt is None else float(dt),
            rtol=None if rtol is None else float(rtol),
            atol=None if atol is None else float(atol),
            used_dt=used_dt,
            label=run_label(method, options, used_dt) if label is None else label,
            t=arrays["t"],
            energies=arrays["energies"],
            total=arrays["total"],
            h_error=arrays["h_error"],
            seconds=float(arrays["seconds"]),
            machine=str(arrays["machine"]),
            load=float(arrays["load"]),
            nfev=int(arrays["nfev"]),
            status=int(arrays["status"]),
            e0=float(harmonic_energy(chain.x0, chain.v0)),
            t_recurrence=t_recurrence,
            t1=t1,
        )

    @property
    def parameter(self) -> str:
        """The option that sets this run's accuracy — ``"dt"`` (splitting scheme) or ``"rtol"`` (SciPy)."""
        return "dt" if self.method in SCHEMES else "rtol"

    @property
    def value(self) -> float:
        """The value of :attr:`parameter` — the nominal step or the relative tolerance."""
        return self.dt if self.method in SCHEMES else self.rtol

    @property
    def setting_label(self) -> str:
        """Short legend text, e.g. ``"dt 0.5"`` or ``"rtol 0.001"`` (for display only; use the fields)."""
        return f"{self.parameter} {self.value:g}"

    @property
    def share(self) -> np.ndarray:
        """``E_1 / Σ_k E_k`` — the unsmoothed share behind R."""
        return self.energies[:, 0] / self.total

    @property
    def metrics(self) -> RecurrenceMetrics:
        """The book's recurrence metrics of this run (R, its time, depth, class)."""
        return recurrence_metrics(self.t, self.share, self.t_recurrence, self.t1)

    @property
    def growth(self) -> float:
        """``Σ_k E_k(t_end) / Σ_k E_k(0)`` — energy a non-conservative method created."""
        return float(self.total[-1] / self.e0)

    @property
    def max_h_error(self) -> float:
        """Largest relative energy error over the run."""
        return float(np.max(self.h_error))


def run_label(method: str, options: dict, used_dt: float) -> str:
    """The legend text of a run: ``"bm6, dt 0.492"`` (the step used) or ``"RK45, rtol 0.001 (SciPy default)"``."""
    if method in SCHEMES:
        return f"{method}, dt {used_dt:.3g}"
    default = options["rtol"] == SCIPY_DEFAULT_RTOL and options["atol"] == SCIPY_DEFAULT_ATOL
    return f"{method}, rtol {options['rtol']:g}" + (" (SciPy default)" if default else "")


def cached_run(
    method: str,
    *,
    dt: float | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    n: int = N,
    alpha: float = ALPHA,
    length: float = RUN_LENGTH,
    committed: bool = True,
) -> FidelityRun:
    """:func:`run_solver` on the ideal chain (Eq. 1) from the paper's initial state: committed, or through the cache.

    The run goes to ``length·T_R`` (``T_R`` from :func:`fpulib.ensembles.recurrence.recurrence_time`),
    sampled every ``T_1/4``.  ``dt`` defaults to 0.5 for the splitting schemes (the book's bm6
    default).  With ``committed`` (the default) a run that the committed dataset :data:`RUNS_FILE`
    holds is read from it (:func:`committed_run`: only where its NumPy, SciPy, numba and BLAS kernels
    are this process's, so that it is the run this process would compute); any other run goes through
    the results cache.  ``seconds`` is the wall time measured when the run was made.
    """
    if not isinstance(committed, bool):
        raise ParameterTypeError(f"committed must be True or False, got {committed!r}")
    n = check_int("n", n, minimum=4, maximum=512)
    alpha = check_real("alpha", alpha, minimum=0.0, maximum=1.0, min_inclusive=False)
    length = check_real("length", length, minimum=0.0, maximum=4.0, min_inclusive=False)
    options = _options(method, 0.5 if (method in SCHEMES and dt is None) else dt, rtol, atol)
    t_rec = recurrence_time(n, alpha)
    t1 = fundamental_period(n)
    chain = eq1_homogeneous(n, alpha)
    arrays = committed_run(method, n=n, alpha=alpha, length=length, **options) if committed else None
    if arrays is None:
        params = {"method": method, **options, "n": n, "alpha": alpha, "length": length}
        arrays = cached_arrays(
            "solver_fidelity",
            params,
            lambda: run_solver(chain, length * t_rec, t1 / 4, method, **options),
            modules=("studies/fidelity.py",),
        )
    return FidelityRun.from_arrays(arrays, chain, method=method, t_recurrence=t_rec, t1=t1, **options)


# --------------------------------------------------------------------------- the committed runs

#: SciPy's methods and the relative tolerances chapter 08 runs them at (``atol``: :func:`scipy_atol`).
SCIPY_TOLERANCES = {"RK45": (1e-3, 1e-6, 1e-9), "LSODA": (1e-3, 1e-6, 1e-8), "DOP853": (1e-3,)}
#: The splitting schemes and the steps chapter 08 runs them at (bm6's default step 0.5 among them).
SCHEME_STEPS = {"bm6": (1.0, 0.5, 0.25), "yoshida4": (0.25, 0.1, 0.05)}
#: The step of bm6 that checks the reference itself, a quarter of its default step.
FINE_STEP = 0.125
#: The committed runs of chapter 08 and claim C13 (:func:`runs_dataset`; ``make fidelity-data``).
RUNS_FILE = DATA_DIR / "fidelity.nc"
#: The command that makes :data:`RUNS_FILE` again.
RUNS_COMMAND = "make fidelity-data  (python -m fpulib fidelity --out data/fidelity.nc)"
# the splitting-scheme runs of chapter 08 (chapter_runs) and of the build's recheck
_SCHEME_RUNS = (
    *({"method": m, "dt": dt} for m, steps in SCHEME_STEPS.items() for dt in steps),
    {"method": "bm6", "dt": FINE_STEP},
)
#: The committed runs the book's build recomputes and compares bit for bit with :func:`recheck_runs`, the
#: splitting schemes (well under a second each) and DOP853 at SciPy's default (a few seconds).  The test
#: suite rechecks RK45 and LSODA (``tests/test_fidelity_data.py``).
BUILD_RECHECK = (*_SCHEME_RUNS, {"method": "DOP853", "rtol": SCIPY_DEFAULT_RTOL})
#: The attributes of the committed runs that must equal this process's for a run to be read, else
#: it is computed; the libraries whose rounding a run goes through, and the kernel set OpenBLAS
#: runs (:func:`fpulib.ensembles.store.blas_kernels`).
RUNS_LIBRARIES = ("numpy_version", "scipy_version", "numba_version", "blas_kernels")
_RUN_ARRAYS = ("energies", "total", "h_error")
_RUN_SCALARS = ("used_dt", "seconds", "load", "nfev", "status", "n_valid")


def chapter_runs() -> tuple[dict, ...]:
    """Every run of chapter 08 as :func:`cached_run` keywords, the reference first.

    The reference (:data:`REFERENCE`), the splitting schemes at :data:`SCHEME_STEPS`, bm6 at
    :data:`FINE_STEP`, and SciPy's methods at :data:`SCIPY_TOLERANCES`.
    """
    return (
        dict(REFERENCE),
        *(dict(r) for r in _SCHEME_RUNS),
        *({"method": m, "rtol": r} for m, rtols in SCIPY_TOLERANCES.items() for r in rtols),
    )


def _resolve(run: dict) -> tuple[str, dict]:
    """``(method, options)`` of one :func:`cached_run` keyword dict, checked and resolved as it resolves them."""
    if not isinstance(run, dict):
        raise ParameterTypeError(f"runs: each run must be a dict of cached_run keywords, got {run!r}")
    extra = set(run) - {"method", "dt", "rtol", "atol"}
    if "method" not in run or extra:
        raise ValueError(f"runs: each needs 'method' and only dt, rtol or atol besides, got {run!r}")
    method = run["method"]
    dt = run.get("dt", 0.5 if method in SCHEMES else None)
    return method, _options(method, dt, run.get("rtol"), run.get("atol"))


def _libraries() -> dict[str, str]:
    from importlib.metadata import version

    import numba

    return {
        "numpy_version": np.__version__,
        "scipy_version": version("scipy"),
        "numba_version": numba.__version__,
        "blas_kernels": blas_kernels(),
    }


def _other_libraries(attrs) -> dict[str, tuple[str, str]]:
    """``{attribute: (the file's, this process's)}`` of the :data:`RUNS_LIBRARIES` that differ."""
    return {k: (str(attrs[k]), v) for k, v in _libraries().items() if str(attrs[k]) != v}


def runs_dataset(runs=None, *, n: int = N, alpha: float = ALPHA, length: float = RUN_LENGTH, progress=None):
    """Make every run of ``runs`` (default :func:`chapter_runs`) afresh, one after another, as one dataset.

    Each run is :func:`run_solver` (timed as it times) of the ideal chain of ``n`` oscillators at
    ``alpha`` to ``length·T_R``, sampled every ``T_1/4``: not read from the results cache, so the
    wall times are one session's on one machine.  ``progress`` (a callable) gets one line per run.
    Dims ``run`` (its label, :func:`run_label`), ``t`` and ``k`` (E_1..E_4); per run the method, its
    options (NaN where they do not apply), ``energies``, ``total``, ``h_error`` (NaN past ``n_valid``
    samples), the wall time, load, force evaluations and status.  Attributes: ``n``, ``alpha``,
    ``length``, ``t_recurrence``, ``t1``, ``machine``, :data:`RUNS_LIBRARIES`, the numerics fingerprint
    (:meth:`fpulib.ensembles.numerics.Numerics.attrs`), provenance and the CF
    attributes (:func:`fpulib.scale.datasets.describe`).  Ctrl-C stops it (no dataset).
    """
    import xarray as xr

    n = check_int("n", n, minimum=4, maximum=512)
    alpha = check_real("alpha", alpha, minimum=0.0, maximum=1.0, min_inclusive=False)
    length = check_real("length", length, minimum=0.0, maximum=4.0, min_inclusive=False)
    runs = chapter_runs() if runs is None else tuple(runs)
    if not runs:
        raise ParameterTypeError(f"runs must be a non-empty sequence of cached_run keyword dicts, got {runs!r}")
    resolved = [_resolve(r) for r in runs]  # every run checked before the first one starts
    chain = eq1_homogeneous(n, alpha)
    t_rec, t1 = recurrence_time(n, alpha), fundamental_period(n)
    made = []
    for method, options in resolved:
        arrays = run_solver(chain, length * t_rec, t1 / 4, method, **options)
        if int(arrays["status"]) == Status.INTERRUPTED:  # not a result
            raise KeyboardInterrupt
        made.append((method, options, arrays))
        if progress is not None:
            progress(f"{run_label(method, options, float(arrays['used_dt']))}: {float(arrays['seconds']):.2f} s")
    t = max((a["t"] for _m, _o, a in made), key=len)
    k = len(t)

    def padded(a, shape):
        out = np.full(shape, np.nan)
        out[: len(a)] = a
        return out

    labels = [run_label(m, o, float(a["used_dt"])) for m, o, a in made]
    ds = xr.Dataset(
        {
            "energies": (("run", "t", "k"), np.stack([padded(a["energies"], (k, MODES)) for *_x, a in made])),
            "total": (("run", "t"), np.stack([padded(a["total"], (k,)) for *_x, a in made])),
            "h_error": (("run", "t"), np.stack([padded(a["h_error"], (k,)) for *_x, a in made])),
            "dt": ("run", [o.get("dt", math.nan) for _m, o, _a in made]),
            "rtol": ("run", [o.get("rtol", math.nan) for _m, o, _a in made]),
            "atol": ("run", [o.get("atol", math.nan) for _m, o, _a in made]),
            "used_dt": ("run", [float(a["used_dt"]) for *_x, a in made]),
            "seconds": ("run", [float(a["seconds"]) for *_x, a in made]),
            "load": ("run", [float(a["load"]) for *_x, a in made]),
            "nfev": ("run", np.array([int(a["nfev"]) for *_x, a in made], dtype=np.int32)),
            "status": ("run", np.array([int(a["status"]) for *_x, a in made], dtype=np.int32)),
            "n_valid": ("run", np.array([len(a["t"]) for *_x, a in made], dtype=np.int32)),
        },
        coords={"run": labels, "method": ("run", [m for m, _o, _a in made]), "t": t, "k": np.arange(1, MODES + 1)},
    )
    ds.attrs.update(
        {
            "n": n,
            "alpha": alpha,
            "length": length,
            "t_recurrence": t_rec,
            "t1": t1,
            "machine": str(made[0][2]["machine"]),
            **_libraries(),
            **fingerprint().attrs(),
            **provenance(),
        }
    )
    return describe(
        ds,
        title="Chapter 08's runs of the ideal FPUT-alpha chain (Eq. 1) with every solver",
        source=f"fpulib.studies.fidelity.runs_dataset; {RUNS_COMMAND}",
    )


_LOADED: dict = {}


def load_runs(path=None):
    """The committed runs (:data:`RUNS_FILE` unless ``path``), checked; :class:`~fpulib.scale.datasets.DatasetError` if damaged.

    Read once per file version (its size and modification time) and kept in memory.  A missing file
    raises :class:`FileNotFoundError` naming the command that makes it.
    """
    path = Path(RUNS_FILE if path is None else path)
    try:
        st = path.stat()
        stamp = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    except OSError:
        stamp = None
    if stamp is not None and stamp in _LOADED:
        return _LOADED[stamp]
    what = "dataset of chapter 08's runs"
    ds = open_netcdf(path, what=what, regenerate=RUNS_COMMAND)
    try:
        check_dataset(
            ds,
            path,
            what=what,
            variables=("energies", "total", "h_error", "dt", "rtol", "atol", "method", *_RUN_SCALARS),
            attributes=("n", "alpha", "length", "machine", *RUNS_LIBRARIES),
        )
    except DatasetError as exc:
        raise DatasetError(f"{exc}: {RUNS_COMMAND}") from None
    n_valid = np.asarray(ds["n_valid"].values)
    energies = np.asarray(ds["energies"].values)
    if n_valid.min(initial=1) < 1 or n_valid.max(initial=0) > ds.sizes["t"]:
        raise DatasetError(
            f"the {what} {path}: n_valid must lie in 1..{ds.sizes['t']}: the file is damaged; {RUNS_COMMAND}"
        )
    for i, kv in enumerate(n_valid):
        e = energies[i, :kv]
        if not (np.isfinite(e).all() and (e >= 0).all()):
            raise DatasetError(
                f"the {what} {path}: run {str(ds['run'].values[i])!r} has a negative or non-finite mode energy "
                f"in its first {kv} samples: the file is damaged; regenerate it with: {RUNS_COMMAND}"
            )
    if stamp is not None:
        _LOADED.clear()
        _LOADED[stamp] = ds
    return ds


def _same(stored, wanted) -> bool:
    return (math.isnan(stored) and wanted is None) or (wanted is not None and stored == wanted)


def committed_run(
    method: str,
    *,
    dt: float | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    n: int = N,
    alpha: float = ALPHA,
    length: float = RUN_LENGTH,
    path=None,
) -> dict | None:
    """The arrays :func:`run_solver` returns, of the committed run with these options, or ``None``.

    ``None`` when the file (:data:`RUNS_FILE` unless ``path``) does not exist, was made for another
    ``n``, ``alpha`` or ``length``, does not hold the run, or was made with other libraries or BLAS
    kernels than this process runs (:data:`RUNS_LIBRARIES`): then the run is not the one this process
    would compute.  Options are matched as given (``atol`` resolved, as :func:`cached_run` does); a
    damaged file raises :class:`~fpulib.scale.datasets.DatasetError`.
    """
    path = Path(RUNS_FILE if path is None else path)
    if not path.exists():
        return None
    ds = load_runs(path)
    attrs = ds.attrs
    if (int(attrs["n"]), float(attrs["alpha"]), float(attrs["length"])) != (n, alpha, length):
        return None
    if _other_libraries(attrs):
        return None
    methods = ds["method"].values.astype(str)
    for i in range(ds.sizes["run"]):
        stored = [float(ds[v].values[i]) for v in ("dt", "rtol", "atol")]
        if methods[i] == method and all(_same(s, w) for s, w in zip(stored, (dt, rtol, atol), strict=True)):
            k = int(ds["n_valid"].values[i])
            out = {"t": np.asarray(ds["t"].values[:k])}
            out.update({v: np.asarray(ds[v].values[i, :k]) for v in _RUN_ARRAYS})
            out.update({v: ds[v].values[i][()] for v in _RUN_SCALARS if v != "n_valid"})
            out["machine"] = np.array(str(attrs["machine"]))
            return out
    return None


def recheck_runs(runs=None, *, path=None) -> list[str]:
    """Recompute each of ``runs`` (:func:`cached_run` keywords; default :data:`BUILD_RECHECK`) and compare it with the committed one.

    Every sample of E_1..E_4, the total energy and the energy error, the sample times, the force
    evaluations, the status and the step used are compared as a
    :class:`~fpulib.scale.datasets.Comparison` of the file compares them: bit for bit where the file
    records this process's numerics fingerprint; else the energies within the rounding bound of
    ``Σ E_k(0)`` and the energy error within that of 1 (:func:`fpulib.ensembles.numerics.rounding_bound`,
    N sites), the rest equal.  A difference raises :class:`~fpulib.scale.datasets.RecheckError` naming the
    run and the first value.  Returns one line per run, saying which kind of comparison held.  Where
    the committed runs cannot be read in this process (no file, or other library versions or BLAS
    kernels, :data:`RUNS_LIBRARIES`: SciPy's loose runs are chaotic in those) nothing is compared and
    the one line says why.
    """
    runs = BUILD_RECHECK if runs is None else tuple(runs)
    path = Path(RUNS_FILE if path is None else path)
    if not path.exists():
        return [f"not rechecked: there is no {path}; this process computes the runs ({RUNS_COMMAND})"]
    ds = load_runs(path)
    attrs = ds.attrs
    n, alpha, length = int(attrs["n"]), float(attrs["alpha"]), float(attrs["length"])
    other = _other_libraries(attrs)
    if other:
        why = ", ".join(f"{k} {a!r} there, {b!r} here" for k, (a, b) in other.items())
        return [
            f"not rechecked: the committed runs were made with other libraries ({why}); this process computes its own"
        ]
    chain = eq1_homogeneous(n, alpha)
    t_rec, t1 = recurrence_time(n, alpha), fundamental_period(n)
    lines = []
    for r in runs:
        method, options = _resolve(r)
        stored = committed_run(method, n=n, alpha=alpha, length=length, path=path, **options)
        if stored is None:
            raise RecheckError(f"{path}: holds no run {method} {options}; regenerate it with: {RUNS_COMMAND}")
        fresh = run_solver(chain, length * t_rec, t1 / 4, method, repeats=1, **options)
        where = f"{path}, run {method} {options}"
        check = Comparison.of(attrs)
        e0 = float(stored["total"][0])
        check.array(where, "t", stored["t"], fresh["t"])
        check.array(where, "energies", stored["energies"], fresh["energies"], n=n, scale=e0)
        check.array(where, "total", stored["total"], fresh["total"], n=n, scale=e0)
        check.array(where, "h_error", stored["h_error"], fresh["h_error"], n=n)
        for name in ("nfev", "status", "used_dt"):
            check.value(where, name, stored[name].item(), fresh[name].item())
        lines.append(f"{run_label(method, options, float(fresh['used_dt']))}: {len(fresh['t'])} samples {check.kind}")
    return lines


def ek_error(run: FidelityRun, reference: FidelityRun, *, until: float = ERROR_WINDOW) -> float:
    """The benchmark's ``E_k`` error of ``run`` against ``reference`` (module docstring), over ``t <= until·T_R``.

    ``until`` is a time in units of T_R (positive, finite), the end of the error's window from t = 0 — not
    the recurrence window's half-width ``window`` of the ensembles.  Both runs must have the same sample
    times up to it.  A run that stopped early (``status != 0``) scores NaN.
    """
    until = check_real("until", until, minimum=0.0, min_inclusive=False)
    if run.status != 0:
        return math.nan
    t_max = until * reference.t_recurrence * (1 + 1e-12)
    k = int(np.count_nonzero(reference.t <= t_max))
    if k > len(run.t) or k > len(reference.t) or not np.allclose(run.t[:k], reference.t[:k], rtol=1e-12, atol=0.0):
        raise ValueError("run and reference must share their sample times up to until·T_R")
    return mode_energy_error(run.energies[:k], reference.energies[:k], reference.e0)


# --------------------------------------------------------------------------- benchmarks/results.json

#: Keys of every row of the work–precision table in ``results.json``, with their JSON types.
BENCHMARK_ROW_KEYS = {
    "method": str,
    "kind": str,  # "scheme", "scipy" or "reference"
    "setting": str,  # the table's text, e.g. "0.5 (0.4925)" or "0.001 (atol 1e-06, SciPy default)"
    "dt": (float, type(None)),  # nominal step of a splitting scheme
    "used_dt": (float, type(None)),
    "rtol": (float, type(None)),
    "atol": (float, type(None)),
    "seconds": float,  # wall time (best of `runs`)
    "runs": int,
    "nfev": (int, float),  # force evaluations (extrapolated rows: a projection)
    "ek_error": (float, type(None)),  # mode_energy_error against the reference (None: not measured)
    "h_error": (float, type(None)),  # max |H/H0 - 1|
    "share": (float, type(None)),  # max of the smoothed E_1/ΣE_k near T_R
    "growth": (float, type(None)),  # ΣE(t_end)/ΣE(0)
    "extrapolated": bool,  # True: time and force evaluations extrapolated, errors lower bounds
    "note": str,
}


def _json_number(x):
    """``x`` as a JSON value: NaN and ±inf become ``None`` (strict JSON has no NaN)."""
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return x
    if isinstance(x, int | np.integer):
        return int(x)
    x = float(x)
    return x if math.isfinite(x) else None


def write_benchmark_results(path: str | Path, meta: dict, rows: list[dict]) -> Path:
    """Write the benchmark's run description ``meta`` and work–precision ``rows`` to ``path`` as JSON.

    ``meta`` holds what identifies the run (date, git, machine, load, versions, sections, ...): any
    JSON-able values.  Each row must have exactly the keys of :data:`BENCHMARK_ROW_KEYS`; NaN is
    written as ``null``.  The file is written atomically; it carries ``"schema":``
    :data:`BENCHMARK_SCHEMA`.  Returns the path.
    """
    path = Path(path)
    if not isinstance(meta, dict):
        raise ParameterTypeError(f"meta must be a dict, got {type(meta).__name__}")
    clean = []
    for i, row in enumerate(rows):
        if not isinstance(row, dict) or set(row) != set(BENCHMARK_ROW_KEYS):
            got = sorted(row) if isinstance(row, dict) else type(row).__name__
            raise ValueError(f"rows[{i}] must have exactly the keys {sorted(BENCHMARK_ROW_KEYS)}, got {got}")
        clean.append({k: _json_number(row[k]) for k in BENCHMARK_ROW_KEYS})
    doc = {"schema": BENCHMARK_SCHEMA, **{k: v for k, v in meta.items() if k != "schema"}, "rows": clean}
    _check_document(doc, path)
    text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def _check_document(doc, path: Path) -> dict:
    if not isinstance(doc, dict):
        raise ValueError(f"benchmark results {path}: expected a JSON object, got {type(doc).__name__}")
    if doc.get("schema") != BENCHMARK_SCHEMA:
        raise ValueError(
            f"benchmark results {path} have schema {doc.get('schema')!r}, this fpulib reads schema "
            f"{BENCHMARK_SCHEMA}: rerun benchmarks/run_benchmarks.py (--sections a is enough)"
        )
    rows = doc.get("rows")
    if not isinstance(rows, list):
        raise ValueError(f"benchmark results {path}: 'rows' must be a list")
    for i, row in enumerate(rows):
        if not isinstance(row, dict) or set(row) != set(BENCHMARK_ROW_KEYS):
            raise ValueError(
                f"benchmark results {path}: rows[{i}] must have exactly the keys {sorted(BENCHMARK_ROW_KEYS)}"
            )
        for k, kind in BENCHMARK_ROW_KEYS.items():
            v = row[k]
            if not isinstance(v, kind) or (kind is not bool and isinstance(v, bool)):
                raise ValueError(f"benchmark results {path}: rows[{i}][{k!r}] = {v!r} has the wrong type")
    return doc


def read_benchmark_results(path: str | Path) -> dict:
    """The document :func:`write_benchmark_results` wrote to ``path`` (``benchmarks/results.json``).

    ``FileNotFoundError`` if it is missing; ``ValueError`` naming the file if it is not JSON, has
    another ``schema`` than :data:`BENCHMARK_SCHEMA`, or a row with missing keys or wrong types.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"benchmark results {path} not found: run benchmarks/run_benchmarks.py (it writes results.json "
            "beside results.md)"
        )
    try:
        doc = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"benchmark results {path} are not valid JSON: {exc}") from exc
    return _check_document(doc, path)


def benchmark_errors(path: str | Path) -> dict[tuple[str, float], float]:
    """``{(method, nominal dt or rtol): E_k error}`` of the benchmark's work–precision table.

    Read from ``path`` (``benchmarks/results.json``) by :func:`read_benchmark_results`.  The
    reference's own row (its error is against bm6, not against itself) and rows whose error was
    extrapolated (a lower bound) or not measured are left out.
    """
    out = {}
    for row in read_benchmark_results(path)["rows"]:
        if row["kind"] == "reference" or row["extrapolated"] or row["ek_error"] is None:
            continue
        value = row["dt"] if row["kind"] == "scheme" else row["rtol"]
        out[(row["method"], value)] = row["ek_error"]
    return out
