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

import importlib.util
import inspect
import math
import os
import uuid
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np

from .._interrupt import StopToken
from .._validate import ParameterTypeError, check_bool, check_choice, check_int, check_real, check_seed
from ..engine.simulate import DEFAULT_METHOD, METHODS
from ..ensembles.ensemble import (
    DEFAULT_SPAN,
    MAX_DRAWS,
    Setting,
    check_ensemble_arguments,
    check_memory_on_estimate,
    draw_batches,
    plan_ensemble,
    run_batch,
)
from ..ensembles.numerics import ATTRIBUTE as NUMERICS_ATTR
from ..ensembles.numerics import Numerics
from ..ensembles.recurrence import CLASSES, WINDOW
from .cluster import check_scheduler, check_timeout, connect, parse_address, workers_numerics
from .datasets import MAX_SEED as _MAX_SEED
from .datasets import DatasetError, writable_folder
from .exports import open_sweep
from .grid import SERIES_MODES, SERIES_POINTS, SweepGrid, default_batch, draw_seconds, plan_seconds, plan_tasks
from .stores import (
    StoreMismatchError,
    check_store_path,
    check_store_type,
    create_store,
    is_path,
    pending_tasks,
    store_key,
    store_lock,
    store_template,
    write_region,
)

__all__ = ["MAX_SEED", "check_arguments", "check_sweep", "estimate", "sweep"]

#: Largest master seed (the export keeps it as a netCDF 3 integer attribute, 32 bits — :data:`fpulib.scale.datasets.MAX_SEED`).
MAX_SEED = _MAX_SEED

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


def _checked(grid, draws, seed, batch, span, t_end, sample_every, window, method, dt, keep_series, series_points):
    if not isinstance(grid, SweepGrid):
        grid = SweepGrid(grid)
    args = {
        "grid": grid.as_dict(),
        "draws": check_int("draws", draws, minimum=1, maximum=MAX_DRAWS),
        "seed": check_seed(seed),
        "batch": None if batch is None else check_int("batch", batch, minimum=1, maximum=MAX_DRAWS),
        "span": None if span is None else check_real("span", span, minimum=1.0, maximum=1e3, min_inclusive=False),
        "t_end": None if t_end is None else check_real("t_end", t_end, minimum=0.0, maximum=1e9, min_inclusive=False),
        "sample_every": None
        if sample_every is None
        else check_real("sample_every", sample_every, minimum=0.0, min_inclusive=False),
        "window": check_real("window", window, minimum=0.0, maximum=1.0, min_inclusive=False, max_inclusive=False),
        "method": str(check_choice("method", method, METHODS)),
        "dt": None if dt is None else check_real("dt", dt, minimum=0.0, min_inclusive=False),
        "keep_series": check_bool("keep_series", keep_series),
        "series_points": check_int("series_points", series_points, minimum=2, maximum=100_000),
    }
    if args["span"] is not None and args["t_end"] is not None:
        raise ValueError("give span (t_end as a multiple of T_R) or t_end, not both")
    if args["span"] is None and args["t_end"] is None:
        args["span"] = DEFAULT_SPAN
    if args["span"] is not None and min(grid.values["n"]) < 3:
        raise ValueError(
            "grid['n']: n = 2 has no T_R for span to refer to (fpulib.ensembles.recurrence.recurrence_time samples at "
            "T_1/16 = 0.39, below the step dt = 0.5); use n >= 3, or give t_end"
        )
    return grid, args


def _bound_arguments(grid, draws, seed, options: dict) -> dict:
    """:func:`sweep`'s arguments by name, defaults filled in; an unknown option raises ``TypeError`` naming it."""
    allowed = [p for p in inspect.signature(sweep).parameters if p not in ("grid", "draws", "seed")]
    unknown = [k for k in options if k not in allowed]
    if unknown:
        raise ParameterTypeError(f"{unknown[0]!r} is not an option of sweep; allowed: {', '.join(allowed)}")
    bound = inspect.signature(sweep).bind(grid, draws, seed, **options)
    bound.apply_defaults()
    return bound.arguments


def check_arguments(grid, draws, seed=0, **options) -> dict:
    """The arguments of :func:`sweep` checked and normalised (as ``sweep`` checks them before any work).

    An unknown option raises ``TypeError`` naming it; a bad value the error of :func:`sweep`.
    """
    a = _bound_arguments(grid, draws, seed, options)
    return _checked(
        a["grid"],
        a["draws"],
        a["seed"],
        a["batch"],
        a["span"],
        a["t_end"],
        a["sample_every"],
        a["window"],
        a["method"],
        a["dt"],
        a["keep_series"],
        a["series_points"],
    )[1]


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
    :func:`fpulib.scale.grid.draw_seconds`' approximation; :func:`check_sweep` uses each setting's own)."""
    grid, args = _checked(
        grid, draws, 0, batch, span, t_end, sample_every, WINDOW, method, dt, False, SERIES_POINTS
    )  # fmt: skip
    settings = [s for _, s in grid.settings()]
    the_span = DEFAULT_SPAN if args["span"] is None else args["span"]
    batches = [args["batch"] or default_batch(s.n, the_span, args["draws"]) for s in settings]
    run = {k: args[k] for k in ("t_end", "sample_every", "method", "dt")}
    return _summary(batches, args["draws"], [draw_seconds(s.n, the_span, **run) for s in settings])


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
    draws: int,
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
    grid : SweepGrid or dict
        ``{"n": [64, 128], "percent": [0.5, 1, 2], ...}`` (keys :data:`fpulib.scale.grid.GRID_KEYS`).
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
    p = _prepare(
        grid, draws, seed, batch, client, scheduler, workers, connect_timeout, dashboard, store,
        span, t_end, sample_every, window, method, dt, keep_series, series_points, progress,
    )  # fmt: skip
    if p["store"] is None:
        import zarr

        p["store"] = zarr.storage.MemoryStore()
    store = p["store"]
    with store_lock(store) if is_path(store) else _nothing():
        root, pending = pending_tasks(store, p["key"], p["args"], p["tasks"], repair=True)
        if pending:
            with connect(client, p["scheduler"], p["workers"], dashboard=p["dashboard"], timeout=p["timeout"]) as c:
                made = workers_numerics(c)
                if root is None:
                    root = create_store(store, p["template"])
                    root.attrs[NUMERICS_ATTR] = made
                elif root.attrs.get(NUMERICS_ATTR, made) != made:
                    raise ValueError(
                        f"store {store} was computed by workers with the numerics "
                        f"{Numerics.from_attrs(root.attrs)}, these workers have {Numerics.from_attrs({NUMERICS_ATTR: made})}: "
                        "their draws would not be bit for bit the same (fpulib.ensembles.numerics); resume it on "
                        "workers of the same kind, or start a new store"
                    )
                _run_pending(root, p["grid"].dims, pending, p["plans"], p["series"], c, p["progress"], p["total"])
    return open_sweep(store)


@contextmanager
def _nothing():
    yield


def _recurrence_time_of(s: Setting) -> float:
    """``s.recurrence_time()``, or a ``ValueError`` naming the grid setting (its mode and amplitude) if it has none."""
    try:
        return s.recurrence_time()
    except ValueError as exc:
        raise ValueError(
            f"grid setting n={s.n}, alpha={s.alpha}, mode={s.mode}, amplitude={s.amplitude}: T_R cannot be computed "
            f"({exc}); span needs the T_R of the ideal chain: change the setting as said (a lower mode "
            "or a smaller amplitude where the ideal chain diverges: mode near n strains every bond the most), or give t_end"
        ) from None


def _prepare(
    grid, draws, seed, batch, client, scheduler, workers, connect_timeout, dashboard, store,
    span, t_end, sample_every, window, method, dt, keep_series, series_points, progress,
) -> dict:  # fmt: skip
    """Every check of :func:`sweep` that needs no cluster and writes nothing; the plans, tasks and template."""
    grid, args = _checked(
        grid, draws, seed, batch, span, t_end, sample_every, window, method, dt, keep_series, series_points
    )
    progress = check_bool("progress", progress)
    dashboard = check_bool("dashboard", dashboard)
    if dashboard and importlib.util.find_spec("bokeh") is None:
        raise ValueError("dashboard=True needs bokeh, which Dask's dashboard draws with: pip install bokeh")
    timeout = check_timeout(connect_timeout)
    if workers is not None:
        workers = check_int("workers", workers, minimum=1, maximum=256)
    if client is not None:
        from distributed import Client

        if not isinstance(client, Client):
            raise ParameterTypeError(
                f"client must be a distributed.Client (or None; an address goes to scheduler=), got {client!r}"
            )
    if scheduler is not None:
        scheduler = parse_address(scheduler)[0]
    store = check_store_type(store)
    check_store_path(store)
    if is_path(store):
        path = Path(store)
        if not path.exists() or (path.is_dir() and not any(path.iterdir())):
            try:
                writable_folder(path.parent, f"store {path}")
            except DatasetError as exc:
                raise StoreMismatchError(str(exc)) from None
    draws = args["draws"]
    index_list, settings = zip(*grid.settings(), strict=True)
    the_span = DEFAULT_SPAN if args["span"] is None else args["span"]
    batches = [args["batch"] or default_batch(s.n, the_span, draws) for s in settings]
    batches = [min(b, draws) for b in batches]
    plans = []
    for s, b in zip(settings, batches, strict=True):
        t_run = args["t_end"]
        if t_run is None:
            # a task too large for memory is refused on T_R's estimate, before T_R's simulation (hours at a large N)
            check_memory_on_estimate(
                check_ensemble_arguments(
                    s, b, args["seed"], t_end=None, sample_every=args["sample_every"], keep_modes=min(SERIES_MODES, s.n),
                    window=args["window"], method=args["method"], dt=args["dt"], workers=1, progress=False,
                ),
                args["span"],
            )  # fmt: skip
            t_run = args["span"] * _recurrence_time_of(s)
        ens_args = check_ensemble_arguments(
            s,
            b,  # the memory check of one task's arrays; the plan then gets the sweep's draws (the seeds)
            args["seed"],
            t_end=t_run,
            sample_every=args["sample_every"],
            keep_modes=min(SERIES_MODES, s.n),
            window=args["window"],
            method=args["method"],
            dt=args["dt"],
            workers=1,
            progress=False,
        )
        plans.append(replace(plan_ensemble(ens_args), draws=draws))
    if args["keep_series"]:
        smallest = min(p.times.size for p in plans)
        if args["series_points"] > smallest:
            raise ValueError(
                f"series_points must be <= {smallest} (the fewest samples of any setting's run), got {args['series_points']}"
            )
    tasks, ntask = plan_tasks(batches, draws, list(index_list))
    from ..ensembles.store import source_fingerprint

    engine = source_fingerprint()
    key = store_key(args)
    series_modes = min(SERIES_MODES, *(s.n for s in settings))
    series = (
        [
            (np.round(np.linspace(0, p.times.size - 1, args["series_points"])).astype(np.int64), series_modes)
            for p in plans
        ]
        if args["keep_series"]
        else [None] * len(plans)
    )
    template = store_template(grid, args, plans, batches, ntask, series, key, engine)
    return {
        "grid": grid,
        "args": args,
        "plans": plans,
        "series": series,
        "tasks": tasks,
        "ntask": ntask,
        "key": key,
        "template": template,
        "store": store,
        "scheduler": scheduler,
        "workers": workers,
        "timeout": timeout,
        "dashboard": dashboard,
        "progress": progress,
        "total": draws * len(plans),
        "settings": settings,
        "batches": batches,
    }


def check_sweep(grid, draws: int, seed: int = 0, **options) -> dict:
    """Every check :func:`sweep` makes, without running: arguments, plans (T_R of each N, cached), the store, the scheduler.

    Takes :func:`sweep`'s arguments.  The store is only read: a store of another sweep, a foreign,
    half-made or busy one, or an unwritable path is refused as ``sweep`` refuses it.  A
    ``scheduler`` (or ``$FPULIB_SCHEDULER`` unless ``client`` or ``workers`` is given) is contacted
    and must have a worker within ``connect_timeout``.  Returns ``{"settings", "tasks", "draws",
    "core_hours", "pending"}`` (``pending``: tasks a run would compute now).
    """
    a = _bound_arguments(grid, draws, seed, options)
    p = _prepare(
        a["grid"], a["draws"], a["seed"], a["batch"], a["client"], a["scheduler"], a["workers"],
        a["connect_timeout"], a["dashboard"], a["store"], a["span"], a["t_end"], a["sample_every"],
        a["window"], a["method"], a["dt"], a["keep_series"], a["series_points"], a["progress"],
    )  # fmt: skip
    pending = len(p["tasks"])
    store = p["store"]
    if store is not None:
        with store_lock(store) if is_path(store) else _nothing():
            pending = len(pending_tasks(store, p["key"], p["args"], p["tasks"], repair=False)[1])
    address = p["scheduler"] or (None if a["client"] is not None else os.environ.get("FPULIB_SCHEDULER") or None)
    if address and pending:
        check_scheduler(address, p["timeout"])
    seconds = [plan_seconds(plan) for plan in p["plans"]]  # with each setting's own T_R
    return {**_summary(p["batches"], p["args"]["draws"], seconds), "pending": pending}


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
