r"""The tolerant chain's *own* linear normal modes: excite and measure the array that was built.

The paper (and :mod:`fpulib.engine.modes`) projects every chain onto the sine modes of the *ideal* chain.
An experimenter holding a real array would rather excite and measure that array's own modes.  This
module computes them and measures a run in them.

.. rubric:: The linear part of every variant

In every model of :mod:`fpulib.engine.models` the linear force is ``ẍ = L T x = -K T x`` with ``K`` the
fixed-end discrete Laplacian (``2`` on the diagonal, ``-1`` beside it) and ``T = diag(ℓ_i)`` the
tolerances of the *linear* terms (``chain.linear``).  ``K T`` is not symmetric, but it is similar to
the symmetric positive-definite ``T^{1/2} K T^{1/2}`` (``ℓ_i > 0`` always: the chain refuses
anything else), so its eigenvalues ``ω_k²`` are real and positive and its eigenvectors are real.
Equivalently, ``T K T φ = ω² T φ``: stiffness ``T K T`` and mass matrix ``T`` in ``x``, or, with
``y = T x``, stiffness ``K`` and masses ``1/ℓ_i`` (the issue's formulation).

.. rubric:: Modelling choices

Normalisation
    Mode shapes ``φ_k`` (columns of :attr:`OwnModes.shapes`) are ``T``-orthonormal,
    ``Φᵀ T Φ = I``, so ``x = Φ Q`` and ``Q = Φᵀ T x``.  For ``T = I`` this is the orthonormal sine
    basis of :func:`fpulib.engine.modes.mode_matrix`.  Sign: each ``φ_k`` has a positive overlap
    ``sᵀ_k T φ_k`` with the sine mode of the same number (ties, which need an exact zero, fall back
    to "largest component positive").  Order: increasing ``ω_k``, ``k = 1..N``.
Energies
    ``E_k = (Q̇_k² + ω_k² Q_k²)/2`` in own-mode coordinates.  Their sum is the chain's quadratic
    energy ``ẋᵀ T ẋ/2 + (T x)ᵀ K (T x)/2``, which the *linear* dynamics conserve for every variant.
The homogeneous chain
    When every ``ℓ_i`` is exactly 1 the analytic sine modes are returned
    (:func:`fpulib.engine.modes.mode_matrix`, :func:`fpulib.engine.modes.mode_frequencies`), bit-identical to the
    paper's projection; :func:`solve_own_modes` always runs the eigen-solver (the tests compare both).
Initial state ("the paper's amplitude convention")
    The paper puts ``x_i = A sin(π i k/(N+1))``, i.e. own-mode amplitude ``Q_k = A sqrt((N+1)/2)``
    in the ideal chain.  :func:`own_mode_state` gives the tolerant chain the same own-mode amplitude,
    ``x = A sqrt((N+1)/2) φ_k``, ``ẋ = 0``.  It is not the same energy: the energy is
    ``ω_k'² Q_k²/2``, and ``ω_k'`` differs from ``ω_k`` by about the tolerance.  For the
    homogeneous chain it is exactly :func:`fpulib.engine.models.mode_initial_state`.
Recurrence in own modes
    :func:`measure_chain` measures ``f(t) = E_k^own(t)/Σ_j E_j^own(t)`` with the same smoothing,
    window and thresholds as the paper's measurement (:func:`fpulib.ensembles.recurrence.recurrence_metrics`),
    around the *homogeneous* ``T_R`` (:meth:`fpulib.ensembles.ensemble.Setting.recurrence_time`), so both
    measurements of one draw are read in the same window.

.. rubric:: What the own modes mean for each variant

* **Conservative variants** (Eq. 1; Eq. 2 both terms, the mass-disordered chain; Eq. 5 nonlinear
  term only, the bond-disordered chain): the own modes are the normal modes of the harmonic part of
  the Hamiltonian, and ``Σ_k E_k`` is that harmonic part: the nonlinear term moves energy between
  them, as in the ideal FPUT problem.
* **Tolerance in the nonlinear term only** (Eq. 2 nonlinear, Eq. 5 nonlinear): ``ℓ = 1``, so the own
  modes *are* the sine modes; the disorder is invisible to any linear measurement.
* **Non-conservative variants** (Eq. 2 linear only, Eq. 5 both or linear only): the own modes are
  still exact normal modes of the *linearised* motion (small amplitude), and ``Σ_k E_k`` is
  conserved by it.  The nonlinear force, however, is not the gradient of a potential in the
  metric ``T`` (``ℓ != m``), so at finite amplitude no energy is conserved: ``E_k`` say where the
  motion is, not how a conserved energy is shared, and ``Σ_k E_k`` can grow until the chain
  crosses the barrier (``Status.BARRIER``).  The share ``f`` (divided by the current total) is
  still a valid "how much of the motion is in mode k", as in the paper's measurement.
* There is no fallback for a non-real spectrum: with ``ℓ_i > 0`` it cannot occur
  (``T^{1/2} K T^{1/2}`` is symmetric positive definite), and a non-positive ``ℓ_i`` is refused by
  :class:`fpulib.engine.models.FPUTChain` and by :func:`own_modes`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._limits import DRAWS, SEED, WORKERS
from .._validate import (
    ParameterTypeError,
    check_array,
    check_choice,
    check_int,
    check_real,
    check_real_array,
)
from ..engine.models import FPUTChain, mode_initial_state
from ..engine.modes import check_mode_count, fundamental_period, mode_frequencies, mode_matrix
from ..engine.simulate import (
    DEFAULT_METHOD,
    METHODS,
    RunSpec,
    resolve_run,
    run_mode_energies,
    run_mode_energy,
    simulate_mode_energies,
    simulate_mode_energies_batch,
)
from ..ensembles.recurrence import WINDOW, measured_metrics, recurrence_metrics

__all__ = [
    "MAX_SPAN",
    "MEASURES",
    "SPAN_MARGIN",
    "STARTS",
    "DrawMeasurement",
    "OwnModeComparison",
    "OwnModes",
    "compare_own_modes",
    "measure_chain",
    "measure_chains",
    "measure_spans",
    "own_mode",
    "own_mode_draw",
    "own_mode_energies",
    "own_mode_state",
    "own_modes",
    "quadratic_energy",
    "recurrence_spans",
    "run_length",
    "solve_own_modes",
]

#: Where a run starts — the paper's sine mode, or the chain's own mode.
STARTS = ("sine", "own")
#: What a run is measured in — the ideal chain's sine modes, or the chain's own modes.
MEASURES = ("sine", "own")
#: Largest recurrence number k measured (runs of k · T_R).
MAX_SPAN = 10
#: Run past the last window by this many T_R (the T_1 smoothing needs a few T_1 of margin; 0.05 T_R is ~20 T_1).
SPAN_MARGIN = 0.05


@dataclass(frozen=True, eq=False)
class OwnModes:
    """The own linear modes of a chain with linear tolerances ``linear`` (module docstring).

    ``frequencies[k-1] = ω_k`` (increasing), ``shapes[:, k-1] = φ_k`` with ``Φᵀ T Φ = I``.
    """

    linear: np.ndarray  # (N,) ℓ_i, the diagonal of T
    frequencies: np.ndarray  # (N,)
    shapes: np.ndarray  # (N, N)

    @property
    def n(self) -> int:
        return int(self.linear.shape[0])

    @property
    def projector(self) -> np.ndarray:
        """``T Φ`` (N, N) — ``Q = x @ projector``."""
        return self.linear[:, None] * self.shapes


def _linear_values(source) -> np.ndarray:
    if isinstance(source, FPUTChain):
        return np.asarray(source.linear, dtype=float)
    arr = check_real_array("linear", source, ndim=1, min_last=2)
    return check_array("linear", arr, length=arr.shape[0], positive=True)


def _symmetric_tridiagonal(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal and off-diagonal of ``T^{1/2} K T^{1/2}``: ``2 ℓ_i`` and ``-sqrt(ℓ_i ℓ_{i+1})``."""
    root = np.sqrt(t)
    return 2.0 * t, -root[1:] * root[:-1]


def solve_own_modes(linear) -> OwnModes:
    """The own modes from the symmetric eigenproblem ``T^{1/2} K T^{1/2} ψ = ω² ψ``, ``φ = T^{-1/2} ψ``.

    ``T^{1/2} K T^{1/2}`` is tridiagonal: solved by LAPACK's tridiagonal solver
    (``scipy.linalg.eigh_tridiagonal``, O(N²)).  ``linear`` is an FPUTChain (its ``linear``
    values) or N >= 2 positive finite values.  Always runs the solver, also for ``T = I``
    (see :func:`own_modes`).
    """
    from scipy.linalg import eigh_tridiagonal

    t = _linear_values(linear)
    check_mode_count("linear", t.shape[0])
    w2, psi = eigh_tridiagonal(*_symmetric_tridiagonal(t))
    if np.any(w2 <= 0):  # cannot happen for t > 0 (positive definite); kept as a guard
        raise ValueError(f"linear gives a non-positive eigenvalue {w2.min():.3g} of K T: not a stable chain")
    shapes = psi / np.sqrt(t)[:, None]
    shapes = shapes * _signs(t, shapes)[None, :]
    t = t.copy()
    freqs = np.sqrt(w2)
    for arr in (t, freqs, shapes):
        arr.setflags(write=False)
    return OwnModes(t, freqs, shapes)


def _signs(t: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """±1 per column: positive overlap ``s_kᵀ T φ_k`` with the sine mode of the same number (module docstring)."""
    n = t.shape[0]
    i = np.arange(1, n + 1)
    sine = np.sin(np.pi * np.outer(i, i) / (n + 1))
    sign = np.sign(np.einsum("ik,i,ik->k", sine, t, shapes))
    zero = sign == 0
    if zero.any():  # exact zero overlap: largest component positive
        big = shapes[np.argmax(np.abs(shapes), axis=0), np.arange(shapes.shape[1])]
        sign[zero] = np.sign(big[zero])
    return sign


def own_mode(linear, mode: int = 1) -> tuple[float, np.ndarray]:
    """``(ω_k, φ_k)`` of one own mode only (O(N) work): what the placement proxy needs.

    Same normalisation and sign as :func:`solve_own_modes`.
    """

    t = _linear_values(linear)
    return own_mode_of(t, check_int("mode", mode, minimum=1, maximum=t.shape[0]))


def own_mode_of(t: np.ndarray, mode: int) -> tuple[float, np.ndarray]:
    """:func:`own_mode` of float64 linear values and a mode checked already (a placement's)."""
    from scipy.linalg import eigh_tridiagonal

    w2, psi = eigh_tridiagonal(*_symmetric_tridiagonal(t), select="i", select_range=(mode - 1, mode - 1))
    phi = psi[:, 0] / np.sqrt(t)
    sine = np.sin(np.pi * np.arange(1, t.shape[0] + 1) * mode / (t.shape[0] + 1))
    overlap = float(np.sum(sine * t * phi))
    if overlap == 0.0:
        overlap = float(phi[np.argmax(np.abs(phi))])
    return float(np.sqrt(w2[0])), phi * np.sign(overlap)


def own_modes(linear) -> OwnModes:
    """The own linear modes of a chain (or of its N linear values): frequencies and ``T``-orthonormal shapes.

    For a chain whose linear values are all exactly 1 these are the analytic sine modes of
    :mod:`fpulib.engine.modes` (bit-identical); otherwise :func:`solve_own_modes`.
    """
    t = _linear_values(linear)
    if np.all(t == 1.0):
        n = check_mode_count("linear", t.shape[0])
        t = np.ones(n)
        t.setflags(write=False)
        return OwnModes(t, mode_frequencies(n), mode_matrix(n))
    return solve_own_modes(t)


def _check_modes(modes) -> OwnModes:
    if not isinstance(modes, OwnModes):
        raise ParameterTypeError(
            f"modes must be an OwnModes (fpulib.studies.own_modes.own_modes), got {type(modes).__name__}"
        )
    return modes


def own_mode_energies(modes: OwnModes, x, v, keep: int | None = None) -> np.ndarray:
    """``E_k = (Q̇_k² + ω_k² Q_k²)/2`` with ``Q = Φᵀ T x`` for states of shape (N,) or (samples, N).

    Column ``k-1`` is ``E_k``; ``keep`` keeps only ``E_1..E_keep`` (default all N).
    """
    modes = _check_modes(modes)
    x = check_real_array("x", x, ndim=(1, 2))
    v = check_real_array("v", v, ndim=(1, 2))
    if x.shape != v.shape or x.shape[-1] != modes.n:
        raise ValueError(f"x and v must have the same shape (..., N) with N = {modes.n}, got {x.shape} and {v.shape}")
    keep = modes.n if keep is None else check_int("keep", keep, minimum=1, maximum=modes.n)
    proj = modes.projector[:, :keep]
    q, p = x @ proj, v @ proj
    return 0.5 * (p * p + (modes.frequencies[:keep] * q) ** 2)


def quadratic_energy(linear, x, v) -> np.ndarray:
    """``ẋᵀ T ẋ/2 + (T x)ᵀ K (T x)/2`` (walls at 0), computed bond by bond: what ``Σ_k E_k`` must equal."""
    t = _linear_values(linear)
    x = check_real_array("x", x, ndim=(1, 2))
    v = check_real_array("v", v, ndim=(1, 2))
    if x.shape != v.shape or x.shape[-1] != t.shape[0]:
        raise ValueError(f"x and v must have the same shape (..., N) with N = {t.shape[0]}, got {x.shape}")
    return quadratic_energy_of(t, x, v)


def quadratic_energy_of(t: np.ndarray, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """:func:`quadratic_energy` of float64 arrays of matching shapes (checked already)."""
    u = t * x
    pad = np.zeros((*u.shape[:-1], 1))
    r = np.diff(np.concatenate([pad, u, pad], axis=-1), axis=-1)
    return 0.5 * np.sum(t * v * v, axis=-1) + 0.5 * np.sum(r * r, axis=-1)


def own_mode_state(linear, mode: int = 1, amplitude: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """All energy in own mode ``mode``: ``x = A sqrt((N+1)/2) φ_mode``, ``ẋ = 0`` (module docstring).

    ``linear`` is an FPUTChain, its N linear values, or an :class:`OwnModes`.  For the homogeneous
    chain this is exactly :func:`fpulib.engine.models.mode_initial_state` ``(N, mode, A)``.
    """
    om = linear if isinstance(linear, OwnModes) else own_modes(linear)
    mode = check_int("mode", mode, minimum=1, maximum=om.n)
    amplitude = check_real("amplitude", amplitude)
    if amplitude == 0.0:
        raise ValueError("amplitude must be non-zero (a chain at rest stays at rest)")
    if np.all(om.linear == 1.0):
        return mode_initial_state(om.n, mode, amplitude)
    return amplitude * np.sqrt((om.n + 1) / 2.0) * om.shapes[:, mode - 1].copy(), np.zeros(om.n)


def recurrence_spans(spans) -> tuple[int, ...]:
    """``spans`` checked: distinct integers ``1 <= k <= MAX_SPAN``, sorted (which recurrences to measure)."""
    if isinstance(spans, (str, bytes)) or not hasattr(spans, "__iter__"):
        spans = (spans,)
    out = sorted({check_int("spans", k, minimum=1, maximum=MAX_SPAN) for k in spans})
    if not out:
        raise ValueError(f"spans must hold at least one integer 1..{MAX_SPAN}")
    return tuple(out)


def run_length(setting, spans) -> float:
    """How long a run must be to measure the recurrences ``spans``: ``(max(spans) + WINDOW + margin) T_R``."""
    return (max(recurrence_spans(spans)) + WINDOW + SPAN_MARGIN) * setting.recurrence_time()


def measure_spans(setting, t, share, t_stop, diverged, spans) -> tuple:
    """The :class:`fpulib.ensembles.recurrence.RecurrenceMetrics` of one share series at each ``k · T_R``.

    Recurrence ``k`` is read in ``[k - WINDOW, k + WINDOW] T_R`` (``window = WINDOW/k`` of
    :func:`fpulib.ensembles.recurrence.recurrence_metrics`, so the windows have one width and do not overlap);
    its depth is the minimum of ``f`` before ``k T_R``.  ``k = 1`` is the paper's R.
    """
    t_rec = setting.recurrence_time()
    t1 = fundamental_period(setting.n)
    return tuple(
        recurrence_metrics(t, share, k * t_rec, t1, window=WINDOW / k, t_stop=t_stop, diverged=bool(diverged))
        for k in recurrence_spans(spans)
    )


@dataclass(frozen=True)
class DrawMeasurement:
    """One run measured both ways: ``metrics["sine"]`` (the paper's) and ``metrics["own"]``.

    ``start`` is where it started (``"sine"`` or ``"own"``); ``metrics[m][j]`` is the
    :class:`fpulib.ensembles.recurrence.RecurrenceMetrics` at ``spans[j] · T_R`` for each measurement ``m``
    that was asked for (:func:`measure_chain` ``measures``).
    """

    start: str
    spans: tuple[int, ...]
    metrics: dict

    def R(self, measure: str = "sine", span: int = 1) -> float:
        """R measured in ``measure`` modes at ``span · T_R``."""
        measure = check_choice("measure", measure, tuple(self.metrics))
        if span not in self.spans:
            raise ValueError(f"span must be one of {self.spans}, got {span!r}")
        return self.metrics[measure][self.spans.index(span)].R


def _check_measures(measures) -> tuple[str, ...]:
    if isinstance(measures, str):
        measures = (measures,)
    out = tuple(check_choice("measures", m, MEASURES) for m in measures)
    if not out or len(set(out)) != len(out):
        raise ValueError(f"measures must name each of {MEASURES} at most once and at least one, got {measures!r}")
    return out


def _prepare(setting, chain, start, spans, sample_every, method):
    """Checked ``(chain, spans, sample_every, method)`` of a run of :func:`measure_chain` (own start applied)."""
    if not isinstance(chain, FPUTChain):
        raise ParameterTypeError(f"chain must be an FPUTChain, got {type(chain).__name__}")
    if chain.n != setting.n:
        raise ValueError(f"chain has N = {chain.n} but setting has n = {setting.n}")
    start = check_choice("start", start, STARTS)
    spans = recurrence_spans(spans)
    every = (
        fundamental_period(setting.n) / 8
        if sample_every is None
        else check_real("sample_every", sample_every, minimum=0.0, min_inclusive=False)
    )
    method = DEFAULT_METHOD if method is None else check_choice("method", method, METHODS)
    if start == "own":
        chain = chain.with_initial_state(*own_mode_state(chain, setting.mode, setting.amplitude))
    return chain, spans, every, method


def _measurement(setting, chain, res, start, spans, measures) -> DrawMeasurement:
    """Measure one :class:`fpulib.engine.simulate.ModeEnergyRun` of ``chain`` in ``measures``.

    Sine: the kernel's own sampled energies, ``E_k / Σ_j E_j`` (as :func:`fpulib.ensembles.ensemble.ensemble`
    measures a draw).  Own: the kept states projected on own mode ``k`` and divided by
    :func:`quadratic_energy` (one mode and the total, O(N) per sample).
    """
    k = setting.mode
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        shares = {"sine": res.energies[:, k - 1] / res.total}
        if "own" in measures:
            w, phi = own_mode(chain, k)
            q, p = res.x @ (chain.linear * phi), res.v @ (chain.linear * phi)
            shares["own"] = 0.5 * (p * p + (w * q) ** 2) / quadratic_energy(chain, res.x, res.v)
    metrics = {m: measure_spans(setting, res.t, shares[m], res.t_stop, res.diverged, spans) for m in measures}
    return DrawMeasurement(start, spans, metrics)


def measure_chain(
    setting,
    chain: FPUTChain,
    *,
    start: str = "sine",
    spans=(1,),
    measures=MEASURES,
    sample_every=None,
    method=None,
    stop=None,
):
    """Simulate ``chain`` (a chain of ``setting``) from ``start`` and measure it in ``measures`` (sine and/or own modes).

    ``start="sine"`` keeps the chain's initial state (the setting's sine mode, as
    :meth:`fpulib.ensembles.ensemble.Setting.chain` builds it); ``"own"`` replaces it by
    :func:`own_mode_state` of the setting's mode and amplitude.  ``spans``: the recurrences
    measured (:func:`measure_spans`).  Sampling every ``T_1/8`` unless ``sample_every`` is given;
    ``method`` defaults to :data:`fpulib.engine.simulate.DEFAULT_METHOD`.

    The run is :func:`fpulib.engine.simulate.simulate_mode_energies`: the sine measurement is the one
    of the ensembles (the kernel's sampled energies, bit for bit :func:`fpulib.ensembles.ensemble.simulate_draw`'s
    for a run of the same length; tested).  Only an own measurement keeps the states
    (``keep_states``), to project them on the chain's own mode.
    """
    measures = _check_measures(measures)
    chain, spans, every, method = _prepare(setting, chain, start, spans, sample_every, method)
    res = simulate_mode_energies(
        chain, run_length(setting, spans), every, setting.mode, method=method, stop=stop, keep_states="own" in measures
    )
    return _measurement(setting, chain, res, start, spans, measures)


def sine_run(setting, spans=(1,)) -> tuple[tuple[int, ...], RunSpec]:
    """``(spans, run)``: the checked spans and the resolved run (:func:`fpulib.engine.simulate.resolve_run`) of
    :func:`measure_chains` in sine modes, once for all the chains of a Monte Carlo."""
    spans = recurrence_spans(spans)
    every = setting.period() / 8
    length = (max(spans) + WINDOW + SPAN_MARGIN) * setting.recurrence_time()
    run = resolve_run(length, every, DEFAULT_METHOD, None, width=setting.mode + 1, modes=setting.mode)
    return spans, run


def measure_sine(setting, chains, spans, run: RunSpec, stop=None) -> list[DrawMeasurement]:
    """:func:`measure_chains` (sine start and measure) of chains built from ``setting`` (checked already) and
    :func:`sine_run`'s ``spans`` and ``run``: the batch kernel and the metrics, without checking again."""
    return [_sine_measurement(setting, res, spans) for res in run_mode_energies(chains, run, stop)]


def measure_sine_one(setting, chain, spans, run: RunSpec, stop=None) -> DrawMeasurement:
    """:func:`measure_sine` of one chain on the one-chain kernel (:func:`fpulib.engine.simulate.run_mode_energy`):
    the same bits as its lane of the batch kernel, without the batch's idle lanes."""
    return _sine_measurement(setting, run_mode_energy(chain, run, stop), spans)


def _sine_measurement(setting, res, spans) -> DrawMeasurement:
    t_rec = setting.recurrence_time()
    t1 = setting.period()
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        share = res.energies[:, setting.mode - 1] / res.total
    metrics = tuple(
        measured_metrics(res.t, share, j * t_rec, t1, WINDOW / j, float(res.t_stop), bool(res.diverged)) for j in spans
    )
    return DrawMeasurement("sine", spans, {"sine": metrics})


def measure_chains(setting, chains, *, start: str = "sine", spans=(1,), stop=None) -> list[DrawMeasurement]:
    """:func:`measure_chain` of several chains of ``setting`` in sine modes, run together in the batch kernel.

    Each result is bit for bit ``measure_chain(setting, chain, start=start, spans=spans,
    measures=("sine",))`` (:func:`fpulib.engine.simulate.simulate_mode_energies_batch`: one chain per
    vector lane), so it does not depend on how the chains are grouped.  What the placement
    Monte Carlo (:func:`fpulib.studies.placement.compare_placements`) runs.
    """
    chains = list(chains)
    if not chains:
        raise ValueError("chains must hold at least one FPUTChain, got none")
    prepared = [_prepare(setting, c, start, spans, None, None) for c in chains]
    spans, every, method = prepared[0][1:]
    runs = simulate_mode_energies_batch(
        [c for c, *_ in prepared], run_length(setting, spans), every, setting.mode, method=method, stop=stop
    )
    return [_measurement(setting, c, res, start, spans, ("sine",)) for (c, *_), res in zip(prepared, runs, strict=True)]


@dataclass(frozen=True, eq=False)
class OwnModeComparison:
    """R of the same draws started and measured in sine and in own modes (span 1).

    ``R[(start, measure)]`` is an array over the draws; ``labels`` likewise (class strings),
    ``depth`` and ``diverged`` the depth and divergence flag of each measurement.
    Draw ``d`` is :meth:`fpulib.ensembles.ensemble.Setting.draw` ``(seed, draws, d)``, the ensemble's draw.
    """

    setting: object
    seed: int
    R: dict
    labels: dict
    depth: dict
    diverged: dict

    @property
    def draws(self) -> int:
        return int(next(iter(self.R.values())).shape[0])


def compare_own_modes(setting, draws: int = 100, seed: int = 0, *, workers: int | None = None) -> OwnModeComparison:
    """For each draw of the ensemble ``(setting, draws, seed)``: start in sine / own mode, measure in sine / own modes.

    Two runs per draw (one per start), each measured both ways; span 1 (the paper's R).  The
    pair ``("sine", "sine")`` is the paper's measurement of the ensemble's draw.  Threads as in
    :func:`fpulib.ensembles.ensemble.ensemble` (results do not depend on ``workers``); Ctrl-C stops it.
    """
    import os

    from .._interrupt import StopToken, run_jobs
    from ..ensembles.ensemble import Setting

    if not isinstance(setting, Setting):
        raise ParameterTypeError(f"setting must be an fpulib.ensembles.ensemble.Setting, got {type(setting).__name__}")
    draws = DRAWS.check(draws)
    seed = SEED.check(seed)
    workers = WORKERS.check((os.cpu_count() or 1) if workers is None else workers)
    stop = StopToken()
    keys = [(s, m) for s in STARTS for m in MEASURES]
    R = {k: np.full(draws, np.nan) for k in keys}
    labels = {k: np.empty(draws, dtype=object) for k in keys}
    depth = {k: np.full(draws, np.nan) for k in keys}
    diverged = {k: np.zeros(draws, dtype=bool) for k in keys}

    def job(d):
        return own_mode_draw(setting, draws, seed, d, stop=stop)

    def on_result(d, out):
        for k, m in out.items():
            R[k][d], labels[k][d], depth[k][d], diverged[k][d] = m.R, m.label, m.depth, m.diverged

    run_jobs(job, draws, workers, stop, on_result)
    return OwnModeComparison(setting, seed, R, {k: v.astype(str) for k, v in labels.items()}, depth, diverged)


def own_mode_draw(setting, draws: int, seed: int, d: int, *, stop=None) -> dict:
    """Draw ``d`` of :func:`compare_own_modes` ``(setting, draws, seed)`` alone: ``{(start, measure): metrics}``.

    Exactly what the comparison computes for that draw (span 1): what a recheck of a stored draw reruns.
    """
    chain = setting.draw(seed, draws, d)
    out = {}
    for start in STARTS:
        run = measure_chain(setting, chain, start=start, stop=stop)
        for m in MEASURES:
            out[(start, m)] = run.metrics[m][0]
    return out
