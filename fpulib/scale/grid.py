"""The grid of a sweep and its cost model: :class:`SweepGrid`, the cost of one draw, the tasks.

Batch size (draws per task): by default the smallest power of two whose cost (the cost model
:func:`draw_seconds`) reaches :data:`TASK_SECONDS`, at most ``draws``.  Each task carries a fixed
overhead (scheduling, pickling the plan and the result, the driver's zarr region write; on 2 cores
the driver and the scheduler also take CPU from the workers), measured by
``benchmarks/sweep_benchmark.py`` (``benchmarks/sweep_results.md``, section 3): a task of
:data:`TASK_SECONDS` of work (batch 32 at N = 64) keeps it to a few per cent of a draw.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .._limits import DT, SAMPLE_EVERY, T_END, N
from .._validate import ParameterTypeError, check_choice, check_int, check_real
from ..engine.modes import period_of
from ..engine.simulate import DEFAULT_METHOD
from ..ensembles.ensemble import DEFAULT_SPAN, MAX_N, Setting
from ..ensembles.recurrence import estimated_recurrence_time

__all__ = [
    "COST_C",
    "GRID_KEYS",
    "SCIPY_SECONDS",
    "SERIES_MODES",
    "TASK_SECONDS",
    "WORK_MODEL",
    "SweepGrid",
    "default_batch",
    "draw_seconds",
    "draw_seconds_of",
    "plan_seconds",
]

#: The grid's coordinates, in the order they become dims (those with more than one value).
GRID_KEYS = ("n", "percent", "terms", "coupling", "alpha", "amplitude", "mode")
#: Mode energies kept in the decimated series (``keep_series=True``) — E_1..E_4 (fewer if N < 4).
SERIES_MODES = 4
#: Default number of samples of the decimated series, spread evenly over the run.
SERIES_POINTS = 256
#: Target cost of one task (s of one core), used to choose the default batch (module docstring).
TASK_SECONDS = 2.0
#: Cost model of one draw — ``COST_C * N**3.5 * span`` s of one core (span = t_end / T_R; T_R grows like
#: N**2.5 and a step costs O(N)).  The constant is the benchmark's time of one draw of N = 64 over 1.5 T_R
#: with bm6 dt 0.5 on one core (0.075 s: ``benchmarks/results.md``, History), so COST_C = 0.075 / (64**3.5 * 1.5)
#: = 2.4e-8.  The exponent
#: was checked by ``benchmarks/sweep_benchmark.py`` (``sweep_results.md``): c at N = 64 and N = 128
#: agree within 2 % (at N = 32 it is 1.6x higher: fixed per-draw costs matter there).
COST_C = 0.075 / (64**3.5 * 1.5)


@dataclass(frozen=True)
class SweepGrid:
    """A grid of settings: each key of :data:`GRID_KEYS` takes one value or a list of values.

    Keys left out take :class:`fpulib.ensembles.ensemble.Setting`'s default.  Keys with more than one value
    are the dims of the sweep's dataset, in the order of :data:`GRID_KEYS`; the others are scalar
    coordinates.  Checked up front: an unknown key, an empty or repeated list, or a value that
    :class:`~fpulib.ensembles.ensemble.Setting` refuses raises naming the key and the allowed values.
    """

    values: dict

    def __init__(self, values=None, **kwargs):
        if values is not None and not isinstance(values, dict):
            raise ParameterTypeError(f"grid must be a dict of {', '.join(GRID_KEYS)} -> value or list of values")
        given = {**(values or {}), **kwargs}
        unknown = [k for k in given if k not in GRID_KEYS]
        if unknown:
            raise ValueError(f"grid key {unknown[0]!r} is not allowed; allowed keys: {', '.join(GRID_KEYS)}")
        defaults = Setting().as_dict()
        checked = {}
        for key in GRID_KEYS:
            raw = given.get(key, defaults[key])
            vals = list(raw) if isinstance(raw, list | tuple | np.ndarray) else [raw]
            if not vals:
                raise ValueError(f"grid[{key!r}] must hold at least one value, got an empty list")
            vals = [_check_value(key, v) for v in vals]
            if len(set(vals)) != len(vals):
                raise ValueError(f"grid[{key!r}] must not repeat a value, got {vals}")
            checked[key] = tuple(vals)
        object.__setattr__(self, "values", checked)
        for combo in self._combos():  # every setting must be valid (mode <= n, ...), before any work
            try:
                Setting(**combo)
            except (ValueError, TypeError) as exc:
                raise ValueError(f"grid setting {combo} is invalid: {exc}") from exc

    def _combos(self):
        for vals in itertools.product(*(self.values[k] for k in GRID_KEYS)):
            yield dict(zip(GRID_KEYS, vals, strict=True))

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(k for k in GRID_KEYS if len(self.values[k]) > 1)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(self.values[k]) for k in self.dims)

    def settings(self):
        """``(index, Setting)`` for every point of the grid; ``index`` is a tuple over :attr:`dims`."""
        ranges = [range(len(self.values[k])) for k in self.dims]
        for index in itertools.product(*ranges):
            combo = {k: self.values[k][0] for k in GRID_KEYS}
            combo.update({k: self.values[k][i] for k, i in zip(self.dims, index, strict=True)})
            yield index, Setting(**combo)

    def as_dict(self) -> dict:
        return {k: list(v) for k, v in self.values.items()}


def _check_value(key: str, value):
    """One grid value, checked for ``key`` (the ranges are :class:`~fpulib.ensembles.ensemble.Setting`'s); errors name ``grid[key]``."""
    from ..engine.models import COUPLINGS, TERMS

    name = f"grid[{key!r}]"
    if key == "n":
        return N.check(value, name=name)
    if key == "mode":
        return check_int(name, value, minimum=1, maximum=MAX_N)
    if key in ("terms", "coupling"):
        return check_choice(name, value, TERMS if key == "terms" else COUPLINGS)
    out = check_real(name, value)
    try:
        Setting(**{key: out})
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from exc
    return out


#: The work model of one draw that scales :data:`COST_C`'s default run to another run (:func:`draw_seconds`):
#: seconds of one core = a fixed cost per draw + per sample ``(a + b N)`` + per step ``c + e (f + g N)`` (``e``
#: force evaluations per step of the scheme), fitted (non-negative least squares, within 0.91-1.06x) to the
#: CPU time of 16 runs of the sweep's task runner (32 draws each), N = 8..64, leapfrog / yoshida4 / bm4 / bm6,
#: dt 0.05..0.5, 250..40,000 samples (on the 2-core machine of ``benchmarks/results_avx2.md``).
WORK_MODEL = {
    "draw": 6.2e-4,
    "sample": 1.2e-7,
    "sample_site": 5.1e-9,
    "step": 1.1e-8,
    "eval": 1.6e-9,
    "eval_site": 3.4e-10,
}
#: Seconds of one core per model time unit of SciPy's adaptive methods, which have no fixed step, at N = 16
#: (default tolerances; measured as :data:`WORK_MODEL`), times ``(1 + N/64) / 1.25`` — rough, the step adapts.
SCIPY_SECONDS = {"RK45": 3.0e-3, "LSODA": 1.1e-3, "DOP853": 7.1e-4}


def _work(n: int, t_run: float, sample_every: float, method: str, dt: float | None) -> float:
    """:data:`WORK_MODEL` (or :data:`SCIPY_SECONDS`) of one draw: seconds of one core, this machine's kind."""
    from ..engine.integrators.splitting import DEFAULT_DT, SCHEMES

    w = WORK_MODEL
    seconds = w["draw"] + (t_run / sample_every + 1) * (w["sample"] + w["sample_site"] * n)
    if method in SCHEMES:
        evals = SCHEMES[method].force_evaluations
        steps = t_run / (DEFAULT_DT if dt is None else dt)
        return seconds + steps * (w["step"] + evals * (w["eval"] + w["eval_site"] * n))
    return seconds + SCIPY_SECONDS[method] * t_run * (1 + n / 64) / 1.25


def draw_seconds(
    n: int,
    span: float = DEFAULT_SPAN,
    *,
    t_end: float | None = None,
    sample_every: float | None = None,
    method: str = DEFAULT_METHOD,
    dt: float | None = None,
    t_recurrence: float | None = None,
) -> float:
    """Cost model of one draw, in seconds of one core.

    The paper's run (bm6 at its default dt, samples every T_1/8, ``span`` T_R) costs ``COST_C * n**3.5 *
    span`` (see :data:`COST_C`).  Another run — ``t_end`` instead of ``span``, another ``sample_every``,
    ``method`` or ``dt`` — costs that times the ratio of :data:`WORK_MODEL` of the two runs, so that a
    ``dt`` ten times smaller, a higher-order scheme or a longer run cost what they do.  ``t_recurrence``
    (T_R of the setting) places a ``t_end`` against the default run; without it T_R is taken as
    :func:`fpulib.ensembles.recurrence.estimated_recurrence_time` of mode 1, ``T_R(64) (n/64)**2.5``.
    Each argument is checked here (``span`` and ``t_recurrence`` positive and finite, ``t_end``,
    ``sample_every``, ``method`` and ``dt`` as :func:`fpulib.engine.simulate.simulate` checks them);
    :func:`draw_seconds_of` is the same model of values checked already.
    """
    from ..engine.simulate import METHODS

    return draw_seconds_of(
        N.check(n),
        check_real("span", span, minimum=0.0, min_inclusive=False),
        t_end=T_END.check_optional(t_end),
        sample_every=SAMPLE_EVERY.check_optional(sample_every),
        method=check_choice("method", method, METHODS),
        dt=DT.check_optional(dt),
        t_recurrence=None
        if t_recurrence is None
        else check_real("t_recurrence", t_recurrence, minimum=0.0, min_inclusive=False),
    )


def draw_seconds_of(n, span, *, t_end=None, sample_every=None, method=DEFAULT_METHOD, dt=None, t_recurrence=None):
    """:func:`draw_seconds` of arguments checked already (a plan's, a checked setting's, a checked config's)."""
    t_rec = estimated_recurrence_time(n) if t_recurrence is None else float(t_recurrence)
    t_run = span * t_rec if t_end is None else float(t_end)
    t_1 = period_of(n) / 8
    base = COST_C * float(n) ** 3.5 * (t_run / t_rec)
    if t_end is None and sample_every is None and method == DEFAULT_METHOD and dt is None:
        return base  # the paper's run: the calibrated model itself
    every = t_1 if sample_every is None else float(sample_every)
    return base * _work(n, t_run, every, method, dt) / _work(n, t_run, t_1, DEFAULT_METHOD, None)


def plan_seconds(plan) -> float:
    """:func:`draw_seconds` of one draw of a resolved plan (its T_R, run length, sampling, method and step)."""
    return draw_seconds_of(
        plan.setting.n,
        plan.t_end / plan.t_recurrence,
        t_end=plan.t_end,
        sample_every=plan.sample_every,
        method=plan.method,
        dt=plan.dt,
        t_recurrence=plan.t_recurrence,
    )


def default_batch(n: int, span: float, draws: int) -> int:
    """Draws per task (of a checked ``n``, ``span`` and ``draws``) when the config gives no ``batch``: the smallest power of two whose estimated
    run time (:func:`draw_seconds`) reaches :data:`TASK_SECONDS`, at most ``draws``.

    Tasks that long keep the scheduler's per-task overhead small; tasks no longer keep a kill's loss small
    (a killed sweep resumes from its finished tasks).
    """
    batch, seconds = 1, draw_seconds_of(n, span)
    while batch < draws and batch * seconds < TASK_SECONDS:
        batch *= 2
    return min(batch, draws)


@dataclass(frozen=True)
class Task:
    """One task: a setting (its grid index and task number in ``slot``) and a contiguous range of draws."""

    slot: tuple  # grid index + (task number,)
    setting_index: int
    start: int
    stop: int


def plan_tasks(batches: list[int], draws: int, index_list: list[tuple]) -> tuple[list[Task], int]:
    """The tasks of every setting (``batches[s]`` draws each) and the most tasks of one setting."""
    ntask = max(math.ceil(draws / b) for b in batches)
    tasks = []
    for s, (index, b) in enumerate(zip(index_list, batches, strict=True)):
        for j in range(math.ceil(draws / b)):
            tasks.append(Task((*index, j), s, j * b, min((j + 1) * b, draws)))
    return tasks, ntask
