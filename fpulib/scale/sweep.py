"""Sweeps: ensembles over a grid of settings on Dask distributed, as a labelled, resumable dataset.

:func:`sweep` splits a grid of settings (:class:`fpulib.scale.grid.SweepGrid`: N × τ × terms × coupling,
and α, amplitude, mode where they vary) times ``draws`` into *tasks*, each one setting and a contiguous
range of draws, runs them on a :class:`distributed.Client` and returns an :class:`xarray.Dataset`
with the grid's varying coordinates and ``draw`` as dims.  The parts, one module each: the grid and
its cost model (:mod:`fpulib.scale.grid`), where it runs (:mod:`fpulib.scale.cluster`), the zarr store
and its lock (:mod:`fpulib.scale.stores`), the netCDF export and its recheck (:mod:`fpulib.scale.exports`).

Bit-identity: a task runs its draws with the same runner as :func:`fpulib.ensembles.ensemble.ensemble`
(``fpulib.ensembles.ensemble.run_batch`` on the same resolved plan, in batches of
:data:`!fpulib.engine.integrators.splitting.LANES` draws of the batch kernel, each lane bit-identical to the
scalar kernel's run of its draw), so draw ``d`` of setting ``s`` with master
seed ``S`` is :meth:`fpulib.ensembles.ensemble.Setting.draw` ``(S, draws, d)`` whatever the split into tasks
and the number of workers: ``sweep(...)["R"].sel(<s>)[d] == ensemble(s, draws, S).R[d]`` bit for bit.

Seeds: ``0 <= seed <= MAX_SEED`` (:data:`MAX_SEED` = 2**31 - 1, what a netCDF 3 export can hold
as an integer attribute); larger seeds are refused before any work.
"""

from __future__ import annotations

import math
import os
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .._interrupt import StopToken
from ..engine.simulate import DEFAULT_METHOD
from ..ensembles.ensemble import (
    DEFAULT_SPAN,
    RunOptions,
    Setting,
    check_memory_on_estimate,
    draw_batches,
    plan_ensemble,
    run_batch,
)
from ..ensembles.numerics import ATTRIBUTE as NUMERICS_ATTR
from ..ensembles.numerics import Numerics
from ..ensembles.recurrence import CLASSES, WINDOW, searchable_estimate
from .cluster import check_scheduler, connect, workers_numerics
from .datasets import MAX_SEED as _MAX_SEED
from .datasets import DatasetError, writable_folder
from .exports import open_sweep
from .grid import SERIES_MODES, SERIES_POINTS, default_batch, draw_seconds_of, plan_seconds, plan_tasks
from .spec import SweepSpec
from .stores import (
    StoreMismatchError,
    create_store,
    is_path,
    pending_tasks,
    store_key,
    store_lock,
    store_template,
    write_region,
)

__all__ = ["MAX_SEED", "SweepSpec", "check_arguments", "check_sweep", "estimate", "sweep"]

#: Largest master seed (the export keeps it as a netCDF 3 integer attribute, 32 bits — :data:`fpulib.scale.datasets.MAX_SEED`).
MAX_SEED = _MAX_SEED

#: A dry run (:func:`check_sweep`) plans a setting on T_R's estimate where simulating T_R would cost more than
#: this many seconds of one core by the cost model (:func:`fpulib.scale.grid.draw_seconds`): a refusal or a plan
#: arrives at once, and the run itself computes T_R.
DRY_RUN_T_R_SECONDS = 2.0

_LABEL_CODES = {label: i for i, label in enumerate(CLASSES)}


def _run_task(plan, start: int, stop: int, series):
    """Draws ``start..stop-1`` of one setting: per-draw scalars (and series); a pure function of its inputs."""
    stop_token = StopToken()
    count = stop - start
    out = {
        "R": np.empty(count),
        "t_peak": np.empty(count),
        "depth": np.empty(count),
        "class_code": np.empty(count, dtype=np.int8),
        "t_stop": np.empty(count),
        "diverged": np.empty(count, dtype=bool),
    }
    if series is not None:
        series_index, modes = series
        out["E"] = np.full((count, modes, series_index.size), np.nan)
    outs = [
        out for b in draw_batches(count) for out in run_batch(plan, range(start + b.start, start + b.stop), stop_token)
    ]
    for i, (_chain, e, res, m) in enumerate(outs):
        out["R"][i], out["t_peak"][i], out["depth"][i] = m.R, m.t_peak, m.depth
        out["class_code"][i] = _LABEL_CODES[m.label]
        out["t_stop"][i] = res.t_stop
        out["diverged"][i] = m.label == "diverged"
        if series is not None:
            valid = series_index < e.shape[0]  # a diverged draw has fewer samples: NaN after its stop
            out["E"][i][:, valid] = e[series_index[valid], :modes].T
    return out


def check_arguments(grid, draws=None, seed=0, **options) -> dict:
    """The arguments of :func:`sweep` checked and normalised (as ``sweep`` checks them before any work): the values
    its store is keyed on (:meth:`fpulib.scale.sweep.SweepSpec.key_args`).

    An unknown option raises ``TypeError`` naming it; a bad value the error of :func:`sweep`.
    """
    return SweepSpec.of(grid, draws, seed, **options).key_args()


def estimate(
    grid,
    draws: int,
    *,
    span: float | None = None,
    batch: int | None = None,
    t_end: float | None = None,
    sample_every: float | None = None,
    method: str = DEFAULT_METHOD,
    dt: float | None = None,
) -> dict:
    """Task count and cost (core-hours, from :func:`fpulib.scale.grid.draw_seconds`, with the run's ``t_end`` or ``span``,
    ``sample_every``, ``method`` and ``dt``) of a sweep, without running it (T_R is not computed:
    :func:`fpulib.scale.grid.draw_seconds`' approximation; :func:`check_sweep` uses each setting's own, or its
    estimate)."""
    spec = SweepSpec.of(
        grid, draws, span=span, batch=batch, t_end=t_end, sample_every=sample_every, method=method, dt=dt
    )
    return spec_estimate(spec)


def _batches(spec: SweepSpec, settings) -> list[int]:
    """Draws per task of each setting: the spec's ``batch``, or the cost model's (:func:`fpulib.scale.grid.default_batch`)."""
    return [min(spec.batch or default_batch(s.n, spec.span or DEFAULT_SPAN, spec.draws), spec.draws) for s in settings]


def spec_estimate(spec: SweepSpec, plans=None) -> dict:
    """:func:`_summary` of a checked spec: the cost model on each setting's plan (its T_R, computed or estimated)
    where ``plans`` are given, else on the model's own T_R approximation.  The one estimate of :func:`estimate`
    and :func:`check_sweep`."""
    settings = [s for _, s in spec.grid.settings()]
    if plans is not None:
        seconds = [plan_seconds(plan) for plan in plans]
    else:
        run = {"t_end": spec.t_end, "sample_every": spec.sample_every, "method": spec.method, "dt": spec.dt}
        seconds = [draw_seconds_of(s.n, spec.span or DEFAULT_SPAN, **run) for s in settings]
    return _summary(_batches(spec, settings), spec.draws, seconds)


def _summary(batches: list[int], draws: int, seconds: list[float]) -> dict:
    """The settings, tasks, draws and core-hours of a sweep whose settings take ``batches`` draws per task and
    ``seconds`` per draw: the one count of :func:`estimate` and :func:`check_sweep`."""
    return {
        "settings": len(batches),
        "tasks": sum(math.ceil(draws / min(b, draws)) for b in batches),
        "draws": len(batches) * draws,
        "core_hours": sum(s * draws for s in seconds) / 3600,
    }


def sweep(
    grid,
    draws: int | None = None,
    seed: int = 0,
    *,
    batch: int | None = None,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    connect_timeout: float | None = None,
    dashboard: bool = False,
    store=None,
    span: float | None = None,
    t_end: float | None = None,
    sample_every: float | None = None,
    window: float = WINDOW,
    method: str = DEFAULT_METHOD,
    dt: float | None = None,
    keep_series: bool = False,
    series_points: int = SERIES_POINTS,
    progress: bool = True,
):
    """Run ``draws`` tolerance draws of every setting of ``grid`` on Dask; return an :class:`xarray.Dataset`.

    Parameters
    ----------
    grid : SweepGrid, dict or SweepSpec
        ``{"n": [64, 128], "percent": [0.5, 1, 2], ...}`` (keys :data:`fpulib.scale.grid.GRID_KEYS`); or a
        :class:`~fpulib.scale.sweep.SweepSpec` holding every argument (then give nothing else).
    draws, seed
        As in :func:`fpulib.ensembles.ensemble.ensemble`: draw ``d`` of every setting is ``Setting.draw(seed, draws, d)``.
    batch : int, optional
        Draws per task; default per setting from the cost model (module docstring).  Results do not depend on it.
    client, scheduler, workers
        Where to run (module docstring); ``workers`` sizes the embedded LocalCluster only.
    connect_timeout : float, optional
        Seconds to wait for a scheduler's answer and for it to have a worker (default :data:`fpulib.scale.cluster.CONNECT_SECONDS`).
    dashboard : bool
        Start the embedded LocalCluster's dashboard (on a free port; its link goes to stderr).
    store : path or zarr store, optional
        Write incrementally there and resume from it (module docstring); default an in-memory store.
    span, t_end
        Length of each run, as a multiple of T_R (default 1.5, as ensemble) or absolute (not both).
    sample_every, window, method, dt
        As in :func:`fpulib.ensembles.ensemble.ensemble`.
    keep_series, series_points
        Also keep E_1..E_4 at ``series_points`` samples evenly spread over each run (variable ``E``
        over ``energy_mode`` and ``sample``, times in ``t_series``).
    progress : bool
        A tqdm bar over draws.

    Everything is checked before a cluster starts or a store is touched (:func:`check_sweep` runs
    the same checks without running); a scheduler is checked before the store is created.
    """
    given = {
        "batch": batch, "client": client, "scheduler": scheduler, "workers": workers, "connect_timeout": connect_timeout,
        "dashboard": dashboard, "store": store, "span": span, "t_end": t_end, "sample_every": sample_every,
        "window": window, "method": method, "dt": dt, "keep_series": keep_series, "series_points": series_points,
        "progress": progress,
    }  # fmt: skip
    if isinstance(grid, SweepSpec):
        changed = [k for k, v in given.items() if v is not getattr(SweepSpec, k) and v != getattr(SweepSpec, k)]
        if draws is not None or seed != 0 or changed:
            raise ValueError("pass a SweepSpec alone, or a grid with keyword arguments")
        spec = grid
    else:
        spec = SweepSpec(grid, draws, seed, **given)
    p = _prepare(spec)
    store = spec.store
    if store is None:
        import zarr

        store = zarr.storage.MemoryStore()
    with store_lock(store) if is_path(store) else _nothing():
        root, pending = pending_tasks(store, p.key, p.args, p.tasks, repair=True)
        if pending:
            with connect(
                spec.client, spec.scheduler, spec.workers, dashboard=spec.dashboard, timeout=spec.connect_timeout
            ) as c:
                made = workers_numerics(c)
                if root is None:
                    root = create_store(store, p.template)
                    root.attrs[NUMERICS_ATTR] = made
                elif root.attrs.get(NUMERICS_ATTR, made) != made:
                    raise ValueError(
                        f"store {store} was computed by workers with the numerics "
                        f"{Numerics.from_attrs(root.attrs)}, these workers have {Numerics.from_attrs({NUMERICS_ATTR: made})}: "
                        "their draws would not be bit for bit the same (fpulib.ensembles.numerics); resume it on "
                        "workers of the same kind, or start a new store"
                    )
                _run_pending(root, spec.grid.dims, pending, p.plans, p.series, c, spec.progress, p.total)
    return open_sweep(store)


@contextmanager
def _nothing():
    yield


def _recurrence_time_of(s: Setting, *, estimate: bool = False) -> float | None:
    """``s.recurrence_time()`` (with ``estimate``: its estimate, ``None`` where there is none), or a ``ValueError``
    naming the grid setting (its mode and amplitude) if it has none."""
    try:
        if estimate:
            return searchable_estimate(s.n, s.alpha, s.mode, s.amplitude)
        return s.recurrence_time()
    except ValueError as exc:
        raise ValueError(
            f"grid setting n={s.n}, alpha={s.alpha}, mode={s.mode}, amplitude={s.amplitude}: T_R cannot be computed "
            f"({exc}); span needs the T_R of the ideal chain: change the setting as said (a lower mode "
            "or a smaller amplitude where the ideal chain diverges: mode near n strains every bond the most), or give t_end"
        ) from None


@dataclass(frozen=True, eq=False)
class Prepared:
    """What :func:`_prepare` resolves from a checked :class:`~fpulib.scale.sweep.SweepSpec`: the plans and the store's layout."""

    args: dict  # the key's arguments (SweepSpec.key_args)
    key: str
    settings: tuple
    batches: list
    plans: list
    series: list
    tasks: list
    ntask: int
    template: object
    total: int
    estimated: tuple  # per setting: True where its T_R is the estimate, not computed


def _prepare(spec: SweepSpec, *, estimate_t_r: bool = False) -> Prepared:
    """Every check of :func:`sweep` that needs no cluster and writes nothing; the plans, tasks and template.

    ``estimate_t_r`` (the dry run's :func:`check_sweep`): a setting whose T_R would take more than
    ``DRY_RUN_T_R_SECONDS`` to simulate (the cost model) and has an estimate
    (:func:`fpulib.ensembles.recurrence.estimated_recurrence_time`) is planned on the estimate.
    """
    store = spec.store
    if is_path(store):
        path = Path(store)
        if not path.exists() or (path.is_dir() and not any(path.iterdir())):
            try:
                writable_folder(path.parent, f"store {path}")
            except DatasetError as exc:
                raise StoreMismatchError(str(exc)) from None
    draws = spec.draws
    index_list, settings = zip(*spec.grid.settings(), strict=True)
    batches = _batches(spec, settings)
    # first every setting's cheap refusals (the step, memory on T_R's estimate, a T_R past the search's limit), then
    # T_R's simulations: a grid's last setting is refused before its first one's T_R is searched (hours at a large N)
    options = []
    for s, b in zip(settings, batches, strict=True):
        # one task's arrays are checked against memory (draws = its batch); the plan then gets the sweep's draws
        opts = RunOptions.of_checked(
            s, b, spec.seed, spec.t_end, spec.sample_every, min(SERIES_MODES, s.n), spec.window, spec.method, spec.dt
        )  # the spec's values are checked: only the step against this setting's sample interval
        if spec.t_end is None:
            check_memory_on_estimate(opts, spec.span)
        _recurrence_time_of(s, estimate=True)  # refuses a chain whose estimated T_R is past the search's limit
        options.append(opts)
    plans, estimated = [], []
    for s, opts in zip(settings, options, strict=True):
        guess = None
        if estimate_t_r and 2 * draw_seconds_of(s.n, 1.0) > DRY_RUN_T_R_SECONDS:  # T_R's search: about two runs of T_R
            guess = _recurrence_time_of(s, estimate=True)
        t_rec = guess if guess is not None else _recurrence_time_of(s)
        estimated.append(guess is not None)
        plans.append(replace(plan_ensemble(opts, span=spec.span, t_recurrence=t_rec), draws=draws))
    if spec.keep_series:
        smallest = min(p.times.size for p in plans)
        if spec.series_points > smallest:
            raise ValueError(
                f"series_points must be <= {smallest} (the fewest samples of any setting's run), got {spec.series_points}"
            )
    tasks, ntask = plan_tasks(batches, draws, list(index_list))
    from ..ensembles.store import source_fingerprint

    engine = source_fingerprint()
    args = spec.key_args()
    key = store_key(args)
    series_modes = min(SERIES_MODES, *(s.n for s in settings))
    series = (
        [(np.round(np.linspace(0, p.times.size - 1, spec.series_points)).astype(np.int64), series_modes) for p in plans]
        if spec.keep_series
        else [None] * len(plans)
    )
    template = store_template(spec.grid, args, plans, batches, ntask, series, key, engine)
    return Prepared(
        args, key, settings, batches, plans, series, tasks, ntask, template, draws * len(plans), tuple(estimated)
    )


def check_sweep(grid, draws: int | None = None, seed: int = 0, **options) -> dict:
    """Every check :func:`sweep` makes, without running: arguments, plans, the store, the scheduler.

    Takes :func:`sweep`'s arguments (or a :class:`~fpulib.scale.sweep.SweepSpec`).  T_R is not simulated where
    that would take more than ``DRY_RUN_T_R_SECONDS`` and it has an estimate
    (:func:`fpulib.ensembles.recurrence.estimated_recurrence_time`; a large N takes hours): the plans and the cost
    then rest on the estimate, and ``t_recurrence`` says so.  The store is only read: a
    store of another sweep, a foreign, half-made or busy one, or an unwritable path is refused as ``sweep``
    refuses it.  A ``scheduler`` (or ``$FPULIB_SCHEDULER`` unless ``client`` or ``workers`` is given) is
    contacted and must have a worker within ``connect_timeout``.  Returns ``{"settings", "tasks", "draws",
    "core_hours", "pending", "t_recurrence"}`` (``pending``: tasks a run would compute now; ``t_recurrence``:
    ``[(setting, T_R, estimated)]``).
    """
    spec = SweepSpec.of(grid, draws, seed, **options)
    p = _prepare(spec, estimate_t_r=True)
    pending = len(p.tasks)
    store = spec.store
    if store is not None:
        with store_lock(store) if is_path(store) else _nothing():
            pending = len(pending_tasks(store, p.key, p.args, p.tasks, repair=False)[1])
    address = spec.scheduler or (None if spec.client is not None else os.environ.get("FPULIB_SCHEDULER") or None)
    if address and pending:
        check_scheduler(address, spec.connect_timeout)
    t_rs = [(s, plan.t_recurrence, est) for s, plan, est in zip(p.settings, p.plans, p.estimated, strict=True)]
    return {**spec_estimate(spec, p.plans), "pending": pending, "t_recurrence": t_rs}


def _run_pending(root, dims, pending, plans, series, c, progress, total):
    from distributed import as_completed

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, initial=total - sum(t.stop - t.start for t in pending), desc="sweep", leave=False)
    run = uuid.uuid4().hex[:8]
    futures = {}
    try:
        for i, t in enumerate(pending):
            fut = c.submit(
                _run_task,
                plans[t.setting_index],
                t.start,
                t.stop,
                series[t.setting_index],
                key=f"fpulib-sweep-{run}-{i}",
                pure=False,
            )
            futures[fut.key] = (fut, t)
        for fut in as_completed([f for f, _ in futures.values()]):
            out = fut.result()
            t = futures[fut.key][1]
            write_region(root, t, dims, out)
            fut.release()
            if bar is not None:
                bar.update(t.stop - t.start)
    finally:
        c.cancel([f for f, _ in futures.values()])
        if bar is not None:
            bar.close()
