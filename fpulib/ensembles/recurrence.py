r"""Recurrence metrics: the homogeneous recurrence time, the return fraction R, and draw classes.

.. rubric:: Definitions (used everywhere in the book; thresholds can be changed per call)

``f(t)``
    The share of the initially excited mode ``k`` (mode 1 in the paper) in the
    current harmonic energy, ``f(t) = E_k(t) / Σ_j E_j(t)``, smoothed by a centred running mean
    over one fundamental period ``T_1 = 2π/ω_1``.  The smoothing removes the
    fast wiggle of ``E_k`` at ``2ω_k`` (amplitude ~1e-3 for the paper's chain)
    so that a peak does not depend on where the samples fall.  Dividing by the
    current total (not ``E(0)``) keeps energy that a non-conservative variant or a
    loose solver *creates* from reading as a return to mode 1: SciPy's RK45 at
    its default ``rtol=1e-3`` multiplies the ideal N = 64 chain's energy by ~4 over
    one recurrence and its ``f`` peaks at ≈ 0.3 instead of 0.96.
``T_R(N, α)``
    The first recurrence time of the *homogeneous* chain (Eq. 1) from the same
    initial state: the time of the maximum of ``f`` during its first return
    above the half-depth level ``(1 + min f)/2`` after it has fallen below it.
    Found numerically (and cached per process); for the paper's initial state it is
    ≈ 154 T_1 for N = 32 and ≈ 428 T_1 for N = 64.
``R``
    The recurrence quality of one run: the maximum of ``f`` in the window
    ``[(1 - w) T_R, (1 + w) T_R]`` with ``w = 0.25`` by default.  The ideal
    N = 64 chain has R ≈ 0.96.
``R_0``
    The same maximum, in the same window and with the same smoothing, of ``E_k(t) / E(0)``
    with ``E(0) = Σ_j E_j(0)``: the share of the *initial* harmonic energy, the quantity the
    paper's figures plot (:func:`fpulib.ensembles.analysis.initial_share_metrics`).  It is never
    called R: the book names ``R_0`` wherever it uses it.
``depth``
    The minimum of ``f`` before ``T_R``: how far the energy left the mode
    (0.04 for the ideal N = 64 chain).
classes
    ``"diverged"`` if the run diverged before the end of the window;
    ``"no exchange"`` if the energy never left the mode (``depth > 0.5``: the
    mode kept more than half of the energy all the time, so there is no
    cycle to recur, whatever R is); otherwise ``"recurrence"`` if
    ``R >= 0.8``, ``"weak"`` if ``0.5 <= R < 0.8`` and ``"broken"`` if
    ``R < 0.5``.  Why these numbers: the ideal chain returns 0.96 of its
    energy and a chain whose recurrence has broken down keeps ``f`` around its
    background of ≈ 0.2 (the time average of ``f`` over the window); 0.8 keeps
    what an experimenter would call the same recurrence (at least 5/6 of the
    ideal return), 0.5 is midway between the ideal return and that background.
    The book's claims-ledger chapter shows how each verdict moves with them.
    A depth threshold of 0.5 separates "the energy went elsewhere and (maybe)
    came back" from "it stayed": without it, a strongly disordered chain whose
    mode 1 barely gives energy away would count as a perfect recurrence.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .._limits import WINDOW as WINDOW_LIMIT
from .._validate import ParameterTypeError, check_bool, check_int, check_n, check_real, check_real_array
from ..engine.models import eq1_homogeneous, mode_initial_state
from ..engine.modes import fundamental_period, mode_energies, mode_share, period_of
from ..engine.simulate import simulate
from .stats import binomial_interval
from .store import cached_arrays

__all__ = [
    "CLASSES",
    "ESTIMATE_MARGIN",
    "EXCHANGE_THRESHOLD",
    "RECURRENCE_THRESHOLD",
    "SEARCH_LIMIT_T1",
    "SEARCH_SAMPLES_PER_T1",
    "SEARCH_START_T1",
    "WEAK_THRESHOLD",
    "WINDOW",
    "RecurrenceMetrics",
    "class_fractions",
    "classify",
    "estimated_recurrence_time",
    "recurrence_metrics",
    "recurrence_time",
    "smoothed_fraction",
]

#: R at or above this — "recurrence".
RECURRENCE_THRESHOLD = 0.8
#: R at or above this (and below RECURRENCE_THRESHOLD) — "weak"; below it, "broken".
WEAK_THRESHOLD = 0.5
#: depth above this (the mode never lost half its energy) — "no exchange".
EXCHANGE_THRESHOLD = 0.5
#: Half-width of the window around T_R, as a fraction of T_R.
WINDOW = 0.25
#: Class labels in display order.
CLASSES = ("recurrence", "weak", "broken", "no exchange", "diverged")
#: How far :func:`estimated_recurrence_time` may be off before a refusal leans on it: a run is refused on
#: the estimate alone only where ``estimate / ESTIMATE_MARGIN`` is already past the limit (the test
#: ``tests/test_recurrence.py`` checks the estimate against :func:`recurrence_time` within this factor).
ESTIMATE_MARGIN = 1.25
#: :func:`estimated_recurrence_time` covers the modes ``k <= n // MODE_ESTIMATE_SHARE`` (long waves).
MODE_ESTIMATE_SHARE = 8
#: T_R of the paper's chain (N = 64, alpha 0.25, mode 1, amplitude 1), the anchor of :func:`estimated_recurrence_time`.
_T_R_64 = 55580.41
#: The first window (in T_1) of the search of :func:`recurrence_time`, which runs the ideal chain over windows
#: doubled from this one while they are at most :data:`SEARCH_LIMIT_T1`.
SEARCH_START_T1 = 400.0
#: The search's limit (in T_1) of :func:`recurrence_time`: no window longer than this.
SEARCH_LIMIT_T1 = 1e5
#: The search's samples per T_1 (:func:`recurrence_time`).
SEARCH_SAMPLES_PER_T1 = 16


def smoothed_fraction(t: np.ndarray, fraction: np.ndarray, period: float) -> np.ndarray:
    """Centred running mean of ``fraction`` over one ``period`` (``T_1``): the ``f(t)`` of the module docstring.

    ``t`` must be evenly spaced (1-D, finite, increasing; not checked to rounding) and ``period``
    finite and > 0.  Near the ends the series is padded with its end values.
    """
    return _smoothed(*_check_series(t, fraction, period))


def _smoothed(t, f, period):
    if len(t) < 2:
        return f
    width = round(period / (t[1] - t[0]))
    if width <= 1 or len(f) < width:
        return f
    kernel = np.ones(width) / width
    padded = np.pad(f, (width // 2, width - 1 - width // 2), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def _check_series(t, fraction, period):
    """``(t, f, period)`` checked: ``t`` a non-empty finite increasing 1-D series, ``f`` of its shape."""
    t = check_real_array("t", t, ndim=1)
    if t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError(f"t must be a non-empty series of finite times, got shape {t.shape}")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("t must be strictly increasing")
    f = check_real_array("fraction", fraction)
    if f.shape != t.shape:
        raise ValueError(f"fraction must have the shape of t {t.shape}, got {f.shape}")
    period = check_real("period", period, minimum=0.0, min_inclusive=False)
    return t, f, period


def _check_thresholds(recurrence, weak, exchange) -> tuple[float, float, float]:
    """The class thresholds of :func:`classify`, checked (see there)."""
    recurrence = check_real("recurrence", recurrence, minimum=0.0, maximum=1.0)
    if weak is None:
        weak = min(WEAK_THRESHOLD, recurrence)
    else:
        weak = check_real("weak", weak, minimum=0.0, maximum=1.0)
        if weak >= recurrence:
            raise ValueError(f"weak must be < recurrence = {recurrence:g} (thresholds inverted), got {weak:g}")
    exchange = check_real("exchange", exchange, minimum=0.0, maximum=1.0)
    return recurrence, weak, exchange


def _first_return_peak(t, f):
    """Time and value of the max of the first excursion back above half depth, or None if unfinished."""
    level = 0.5 * (1.0 + f.min())
    below = np.flatnonzero(f < level)
    if below.size == 0:
        return None
    i_dip = below[0]
    above = np.flatnonzero(f[i_dip:] >= level)
    if above.size == 0:
        return None
    i_up = i_dip + above[0]
    after = np.flatnonzero(f[i_up:] < level)
    if after.size == 0:
        return None  # still rising or at the top at the end of the window: extend it
    i_down = i_up + after[0]
    i_peak = i_up + int(np.argmax(f[i_up:i_down]))
    return float(t[i_peak]), float(f[i_peak])


@lru_cache(maxsize=64)
def _recurrence_time(n: int, alpha: float, mode: int, amplitude: float) -> tuple[float, float]:
    """``(T_R, f(T_R))``, cached per process here and across processes in the results cache.

    T_R costs a simulation of the ideal chain (about N^3.5), and every notebook kernel, worker and
    command-line run asks for it; the
    results cache (:func:`fpulib.ensembles.store.cached_arrays`) keys it on the engine's sources, so an edit
    of the integrator computes it again.
    """
    params = {"n": n, "alpha": alpha, "mode": mode, "amplitude": amplitude}

    def search():
        t_r, peak = _search(n, alpha, mode, amplitude)
        return {"t_r": np.float64(t_r), "peak": np.float64(peak)}

    found = cached_arrays("recurrence_time", params, search)
    return float(found["t_r"]), float(found["peak"])


def _search(n: int, alpha: float, mode: int, amplitude: float) -> tuple[float, float]:
    """The first return peak ``(t, f)`` of the homogeneous chain, in windows doubled from :data:`SEARCH_START_T1` T_1."""
    t1 = fundamental_period(n)
    x0, v0 = mode_initial_state(n, mode, amplitude)
    chain = eq1_homogeneous(n, alpha, x0=x0, v0=v0)
    t_end = SEARCH_START_T1 * t1
    while t_end <= SEARCH_LIMIT_T1 * t1:
        res = simulate(chain, t_end, t1 / SEARCH_SAMPLES_PER_T1)
        if not res.success:
            raise ValueError(f"the homogeneous chain (n={n}, alpha={alpha}) diverged: {res.message}")
        f = smoothed_fraction(res.t, mode_share(mode_energies(res.x, res.v), mode), t1)
        peak = _first_return_peak(res.t, f)
        if peak is not None:
            return peak
        t_end *= 2.0
    raise ValueError(f"no recurrence of mode {mode} found within 1e5 T_1 for n={n}, alpha={alpha}")


def recurrence_time(n: int, alpha: float = 0.25, *, mode: int = 1, amplitude: float = 1.0) -> float:
    """First recurrence time ``T_R`` of the homogeneous chain (Eq. 1), in model time units.

    Computed with the default integrator from ``x_i = A sin(π i k/(N+1))``, ``ẋ = 0``
    (the paper's Eq. 3–4 for ``k = 1``, ``A = 1``) and cached, per process and in the results
    cache (:mod:`fpulib.ensembles.cache`, keyed on the engine's sources).  See
    the module docstring for the definition.  Divide by
    :func:`fpulib.engine.modes.fundamental_period` for units of ``T_1``.
    """
    n = check_n("n", n)
    alpha = check_real("alpha", alpha)
    if alpha == 0.0:
        raise ValueError("alpha must be non-zero: the linear chain has no recurrence of energy between modes")
    mode = check_int("mode", mode, minimum=1, maximum=n)
    amplitude = check_real("amplitude", amplitude)
    if amplitude == 0.0:
        raise ValueError("amplitude must be non-zero (a chain at rest stays at rest)")
    return checked_recurrence_time(n, alpha, mode, amplitude)


def checked_recurrence_time(n: int, alpha: float, mode: int, amplitude: float) -> float:
    """:func:`recurrence_time` of arguments checked already (a :class:`fpulib.ensembles.ensemble.Setting`'s)."""
    _check_searchable(n, alpha, mode, amplitude)
    return _recurrence_time(n, alpha, mode, amplitude)[0]


def estimated_recurrence_time(n: int, alpha: float = 0.25, *, mode: int = 1, amplitude: float = 1.0) -> float | None:
    """T_R of the homogeneous chain estimated without a simulation, or ``None`` where there is no estimate.

    ``T_R(64) (n / (64 mode))**2.5 sqrt(0.25 / |alpha amplitude|)``: the growth of T_R with N and the
    amplitude of the nonlinearity in the Zabusky-Kruskal picture, where a long wave of mode ``k`` behaves as
    mode 1 of a chain ``k`` times shorter.  Given for the long waves, ``mode <= max(1, n // MODE_ESTIMATE_SHARE)``
    (``tests/test_recurrence.py`` checks it against :func:`recurrence_time` within :data:`ESTIMATE_MARGIN`);
    ``None`` for a shorter wave.  It orders the cheap refusals before the simulation:
    :func:`recurrence_time` refuses at once a chain whose estimate is past its search limit by
    :data:`ESTIMATE_MARGIN`, and :func:`fpulib.ensembles.ensemble.plan_ensemble` (and a sweep's plan, and its
    dry run) a run whose memory is past the limit on the estimate.
    """
    mode = int(mode)
    if mode > max(1, int(n) // MODE_ESTIMATE_SHARE) or float(alpha) == 0.0 or float(amplitude) == 0.0:
        return None
    return _T_R_64 * (int(n) / (64 * mode)) ** 2.5 * (0.25 / abs(float(alpha) * float(amplitude))) ** 0.5


def searchable_estimate(n: int, alpha: float, mode: int, amplitude: float) -> float | None:
    """:func:`estimated_recurrence_time` of checked arguments, after the refusal :func:`recurrence_time` gives a chain
    whose estimate lies past the search's limit: what a dry run plans on instead of simulating T_R."""
    _check_searchable(n, alpha, mode, amplitude)
    return estimated_recurrence_time(n, alpha, mode=mode, amplitude=amplitude)


def _check_searchable(n: int, alpha: float, mode: int, amplitude: float) -> None:
    """Refuse at once a chain whose estimated T_R lies past the search's limit (it would search for days)."""
    estimate = estimated_recurrence_time(n, alpha, mode=mode, amplitude=amplitude)
    t1 = period_of(n)
    if estimate is not None and estimate / ESTIMATE_MARGIN > SEARCH_LIMIT_T1 * t1:
        raise ValueError(
            f"no recurrence of mode {mode} within {SEARCH_LIMIT_T1:.0e} T_1 (the search's limit) for n={n}, alpha={alpha}, "
            f"amplitude={amplitude}: T_R is estimated at {estimate / t1:.3g} T_1 "
            "(fpulib.ensembles.recurrence.estimated_recurrence_time); choose a smaller n or a larger |alpha * amplitude|"
        )


def homogeneous_return(n: int, alpha: float = 0.25, *, mode: int = 1, amplitude: float = 1.0) -> float:
    """The peak fraction ``f(T_R)`` of the homogeneous chain (≈ 0.96 for the paper's N = 64)."""
    recurrence_time(n, alpha, mode=mode, amplitude=amplitude)
    return _recurrence_time(int(n), float(alpha), int(mode), float(amplitude))[1]


@dataclass(frozen=True)
class RecurrenceMetrics:
    """Metrics of one run (see the module docstring)."""

    R: float  # peak of f in the window (nan if the run diverged before the window)
    t_peak: float  # time of that peak
    depth: float  # min of f before T_R: how far energy left the mode
    diverged: bool  # the run stopped (diverged) before the end of the window
    t_stop: float  # when the run stopped
    label: str  # the class


def classify(
    R: float,
    depth: float = 0.0,
    diverged: bool = False,
    *,
    recurrence: float = RECURRENCE_THRESHOLD,
    weak: float | None = None,
    exchange: float = EXCHANGE_THRESHOLD,
) -> str:
    """Class label of a draw from its R and depth (module docstring).

    Thresholds: ``0 <= recurrence <= 1``; ``weak`` (default ``min(WEAK_THRESHOLD, recurrence)``)
    ``0 <= weak < recurrence`` when given (inverted thresholds are refused);
    ``0 <= exchange <= 1``.  ``diverged`` must be a bool.

    ``R`` must be a real number, finite or NaN.  NaN is how :func:`recurrence_metrics` reports
    a run that never reached its window, so ``R = NaN`` classifies as ``"diverged"`` whatever
    ``diverged`` says (it used to fall through to ``"broken"``, a measured failure to recur
    that never happened); :func:`fpulib.studies.design.success` passes missing draws as NaN and counts
    them as no success, which this keeps.  ``depth`` must be a real number (NaN: unknown, no
    "no exchange").  Both are ignored when ``diverged`` is True.
    """
    recurrence, weak, exchange = _check_thresholds(recurrence, weak, exchange)
    diverged = check_bool("diverged", diverged)
    for name, value in (("R", R), ("depth", depth)):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise ParameterTypeError(f"{name} must be a real number (NaN for a diverged run), got {value!r}")
        if np.isinf(value):
            raise ValueError(f"{name} must be finite or NaN, got {value}")
    if diverged or np.isnan(R):
        return "diverged"
    if depth > exchange:
        return "no exchange"
    if R >= recurrence:
        return "recurrence"
    if R >= weak:
        return "weak"
    return "broken"


def recurrence_metrics(
    t: np.ndarray,
    fraction: np.ndarray,
    t_recurrence: float,
    period: float,
    *,
    window: float = WINDOW,
    t_stop: float | None = None,
    diverged: bool = False,
    recurrence: float = RECURRENCE_THRESHOLD,
    weak: float | None = None,
    exchange: float = EXCHANGE_THRESHOLD,
) -> RecurrenceMetrics:
    """R, its time, the depth and the class of one run from its share ``E_k(t)/Σ_j E_j(t)``.

    ``period`` is the smoothing period ``T_1`` (:func:`fpulib.engine.modes.fundamental_period`).
    ``diverged`` marks a run that stopped early; it counts as diverged only if
    it stopped before the end of the window.  ``recurrence``, ``weak`` and ``exchange`` are the
    thresholds of :func:`classify`; every argument is checked before any work.
    """
    t, fraction, period = _check_series(t, fraction, period)
    t_recurrence = check_real("t_recurrence", t_recurrence, minimum=0.0, min_inclusive=False)
    window = WINDOW_LIMIT.check(window)
    thresholds = dict(
        zip(("recurrence", "weak", "exchange"), _check_thresholds(recurrence, weak, exchange), strict=True)
    )
    diverged = check_bool("diverged", diverged)
    t_stop = float(t[-1]) if t_stop is None else check_real("t_stop", t_stop)
    return measured_metrics(t, fraction, t_recurrence, period, window, t_stop, diverged, **thresholds)


def measured_metrics(
    t, fraction, t_recurrence, period, window, t_stop, diverged, *, recurrence=RECURRENCE_THRESHOLD, weak=None,
    exchange=EXCHANGE_THRESHOLD,
) -> RecurrenceMetrics:  # fmt: skip
    """:func:`recurrence_metrics` of a run checked already (float64 series, a window of :data:`!fpulib._limits.WINDOW`,
    ``t_stop`` a float): what the ensembles' runners measure each draw with."""
    weak = min(WEAK_THRESHOLD, recurrence) if weak is None else weak
    lo, hi = (1.0 - window) * t_recurrence, (1.0 + window) * t_recurrence
    stopped_early = diverged and t_stop < hi
    if t[-1] < hi and not stopped_early:
        raise ValueError(f"the run ends at t={t[-1]:.6g}, before the end of the window (1+window)*T_R={hi:.6g}")
    f = _smoothed(t, fraction, period)
    before = t <= t_recurrence
    depth = float(f[before].min()) if before.any() else float("nan")
    inside = (t >= lo) & (t <= hi)
    if stopped_early or not inside.any():
        return RecurrenceMetrics(float("nan"), float("nan"), depth, True, t_stop, "diverged")
    i = np.flatnonzero(inside)[np.argmax(f[inside])]
    R = float(f[i])
    for name, value in (("R", R), ("depth", depth)):
        if np.isinf(value):
            raise ValueError(f"{name} must be finite or NaN, got {value}")
    if np.isnan(R):
        label = "diverged"
    elif depth > exchange:
        label = "no exchange"
    else:
        label = "recurrence" if R >= recurrence else "weak" if R >= weak else "broken"
    return RecurrenceMetrics(R, float(t[i]), depth, False, t_stop, label)


def class_fractions(labels, confidence: float = 0.95) -> dict[str, tuple[float, float, float]]:
    """For each class: ``(fraction, ci_low, ci_high)`` over the draws (Clopper–Pearson interval).

    ``labels`` is an iterable of class labels (not one string).
    """
    if isinstance(labels, (str, bytes)):
        raise ParameterTypeError(f"labels must be an iterable of class labels, not one string: {labels!r}")
    try:
        labels = list(labels)
        unknown = {x for x in labels if not isinstance(x, str)} or set(labels) - set(CLASSES)
    except TypeError as exc:
        raise ParameterTypeError(f"labels must be an iterable of class labels among {CLASSES} ({exc})") from exc
    if not labels:
        raise ValueError("labels must contain at least one draw")
    check_real("confidence", confidence, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False)
    if unknown:
        raise ValueError(f"labels must be among {CLASSES}; got {sorted(map(repr, unknown))}")
    n = len(labels)
    out = {}
    for c in CLASSES:
        k = sum(1 for x in labels if x == c)
        out[c] = (k / n, *binomial_interval(k, n, confidence))
    return out
