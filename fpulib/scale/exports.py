"""A finished sweep as datasets: its store read back (:func:`open_sweep`), its netCDF export, the export's
reading and recheck, and the sweep benchmark's JSON."""

from __future__ import annotations

import itertools
import json
import math
import os
from pathlib import Path

import numpy as np

from .._validate import ParameterTypeError, check_bool, check_int, check_seed
from ..ensembles.ensemble import MAX_DRAWS, MAX_N, Setting
from ..ensembles.numerics import ATTRIBUTE as NUMERICS_ATTR
from ..ensembles.recurrence import CLASSES
from .datasets import (
    NOT_COMPUTED,
    REPOSITORY,
    Comparison,
    DatasetError,
    RecheckError,
    check_dataset,
    check_output,
    class_labels,
    describe,
    open_netcdf,
    write_netcdf,
)
from .datasets import git_hash as _git_hash
from .grid import SERIES_MODES, SweepGrid, Task
from .stores import (
    STORE_KEY_ATTR,
    StoreMismatchError,
    check_store_path,
    check_store_type,
    clear_command,
    enclosing_store,
    find_holes,
    is_path,
    stored_sweep,
)

__all__ = [
    "BOUNDED_VARS",
    "EXPORT_DRAW_VARS",
    "EXPORT_KEY_ATTR",
    "RECHECK_VARS",
    "RecheckError",
    "export",
    "export_settings",
    "open_export",
    "open_sweep",
    "read_benchmark",
    "recheck",
]

# --- the store read back as a dataset ----------------------------------------------------------------


def _tasks_of(ds_or_root, draws: int, done=None) -> list[Task]:
    """The tasks of a store (from its ``batch`` per setting), marked done or all."""
    batch = np.asarray(ds_or_root["batch"][...])
    done = np.asarray(ds_or_root["done"][...]) if done is None else done
    tasks = []
    for index in itertools.product(*(range(k) for k in batch.shape)):
        b = int(batch[index])
        for j in range(math.ceil(draws / b)):
            tasks.append(Task((*index, j), -1, j * b, min((j + 1) * b, draws)))
    return [t for t in tasks if done[t.slot]]


def _describe(holes, dims, coords) -> str:
    parts = []
    for t, name, why in holes[:5]:
        where = ", ".join(f"{d}={coords[d][i]}" for d, i in zip(dims, t.slot[:-1], strict=True)) or "the setting"
        parts.append(f"task {t.slot[-1]} of {where} (draws {t.start}..{t.stop - 1}): {name} {why}")
    more = f" and {len(holes) - 5} more" if len(holes) > 5 else ""
    return "; ".join(parts) + more


def present_draws(ds) -> np.ndarray:
    """Grid x draw bool: the draw's task is marked done in the manifest (task j of batch b: draws j b .. (j+1) b - 1)."""
    done, batch = ds["done"].values, ds["batch"].values
    draw = np.arange(ds.sizes["draw"])
    task = draw[None, :] // batch.reshape(-1, 1)  # (settings, draws)
    flat = done.reshape(-1, done.shape[-1])
    present = np.take_along_axis(flat, task, axis=1)
    return present.reshape((*batch.shape, draw.size))


def open_sweep(store):
    """The dataset of a sweep store, loaded, with ``class`` decoded to label strings.

    ``ValueError`` naming the store if it is missing, not a sweep store, half made, or if a task
    marked done lacks a chunk or has an unreadable one (naming the tasks: the same sweep command
    recomputes them).
    """
    import xarray as xr
    import zarr

    check_store_type(store)
    if store is None:
        raise ParameterTypeError("store must be a path (str or PathLike, a zarr folder) or a zarr store, got None")
    if is_path(store) and Path(store).is_symlink() and not Path(store).exists():
        check_store_path(store)
    if is_path(store) and not Path(store).exists():
        raise StoreMismatchError(f"store {store} does not exist (give the folder a sweep wrote with --out)")
    if stored_sweep(store) is None:
        raise StoreMismatchError(f"store {store} is not a sweep store of fpulib (it is empty)")
    root = zarr.open_group(store, mode="r")
    draws = int(root["R"].shape[-1])
    holes = find_holes(root, _tasks_of(root, draws))
    if holes:
        ds0 = xr.open_zarr(store, consolidated=False)
        dims = tuple(d for d in ds0["done"].dims if d != "task")
        coords = {d: ds0[d].values.tolist() for d in dims}
        raise StoreMismatchError(
            f"store {store}: {len(holes)} task(s) marked done lack data: {_describe(holes, dims, coords)}; "
            "run the same sweep command again to recompute them"
        )
    try:
        ds = xr.open_zarr(store, consolidated=False).load()
    except Exception as exc:
        raise StoreMismatchError(
            f"store {store} cannot be read ({type(exc).__name__}: {exc}); clear it with: rm -r {store}"
        ) from None
    # a draw of a task not done reads as zarr's fill value (NOT_COMPUTED where the chunk was never written, and
    # the same for a deleted chunk): the manifest, not the value, says which draws exist
    present = present_draws(ds)
    bad = np.flatnonzero(present & ~np.isin(ds["class_code"].values, np.arange(len(CLASSES))))
    if bad.size:
        at = np.unravel_index(bad[0], present.shape)
        raise StoreMismatchError(
            f"store {store}: class_code holds {int(ds['class_code'].values[at])} at {tuple(map(int, at))}, not a "
            f"class code (0 to {len(CLASSES) - 1}): the store is damaged; "
            f"{f'clear it with: {clear_command(Path(store))}' if is_path(store) else 'use a new store'}, then run the sweep again"
        )
    codes = np.where(present, ds["class_code"].values, NOT_COMPUTED)
    ds["class"] = (ds["class_code"].dims, class_labels(codes))
    ds["class"].attrs["long_name"] = "class of the draw, decoded from class_code ('' for a draw not computed)"
    return ds


# --- the netCDF export and its recheck --------------------------------------------------------------

#: Per-draw variables :func:`export` keeps (no manifest, no series).
EXPORT_DRAW_VARS = ("R", "t_peak", "depth", "class_code", "t_stop", "diverged")
#: Per-setting variables of an export — the store's T_R and the ideal chain's own return f(T_R).
EXPORT_SETTING_VARS = ("t_recurrence", "ideal_return")
#: The export's attribute holding the sweep's key and arguments (as the store's :data:`fpulib.scale.stores.STORE_KEY_ATTR`).
EXPORT_KEY_ATTR = "fpulib_sweep"
#: Attributes of the store an export keeps; it adds ``complete`` and ``exported_git_hash``.
EXPORT_ATTRS = (
    "fpulib_version",
    "git_hash",
    "engine_fingerprint",
    "method",
    "dt",
    "master_seed",
    "draws",
    "window",
    "span",
    "t_end",
    "classes",
)
#: Per-draw variables :func:`recheck` compares (bit for bit, or the shares of :data:`BOUNDED_VARS` within the rounding bound).
RECHECK_VARS = ("R", "t_peak", "depth", "t_stop", "class_code", "diverged")
#: The shares among :data:`RECHECK_VARS` that may differ by the rounding bound of 1 across numerics fingerprints;
#: the times are sample or step times and the class and flag discrete: equal always.
BOUNDED_VARS = ("R", "depth")


def _read_store(store):
    """:func:`open_sweep` of a store, with a clear error if it is not a sweep store of fpulib."""
    if not is_path(store):
        raise ParameterTypeError(f"store must be a path (str or PathLike) of a sweep store, got {store!r}")
    return open_sweep(str(store))


def export(store, out, *, allow_incomplete: bool = False, ideal: bool = True):
    """Write the per-draw scalars of a sweep store to one small netCDF file ``out``; return the dataset.

    Keeps :data:`EXPORT_DRAW_VARS` over the grid's dims and ``draw``, the coordinates,
    ``t_recurrence`` per setting and the store's attributes (:data:`!EXPORT_ATTRS`, the sweep's
    arguments in ``fpulib_sweep``); drops the manifest and any series.  With ``ideal`` (default) it
    also recomputes T_R of every setting with :func:`fpulib.ensembles.recurrence.recurrence_time`, refuses the
    export if it differs from the store's by a single bit (the engine changed), and keeps the ideal
    chain's own return :func:`fpulib.ensembles.recurrence.homogeneous_return` as ``ideal_return`` (NaN without
    ``ideal``); at N = 512 this costs a few minutes, once.

    netCDF 3 (xarray's ``scipy`` engine): one file, readable with SciPy alone, a format that no longer
    changes; strings are stored as characters, booleans as bytes (xarray restores both).  The file is
    self-described by the CF conventions (:func:`fpulib.scale.datasets.describe`: units and long names,
    the class codes' ``flag_values`` and ``flag_meanings``); a class is stored as its code
    (``class_code``, the one label encoding of every dataset).  A store with tasks not done is refused
    unless ``allow_incomplete`` (then missing draws are NaN, class code
    :data:`~fpulib.scale.datasets.NOT_COMPUTED`, and the attribute ``complete`` is 0).
    """
    from ..ensembles.recurrence import homogeneous_return, recurrence_time

    allow_incomplete = check_bool("allow_incomplete", allow_incomplete)
    ideal = check_bool("ideal", ideal)
    out = check_output(out, suffix=".nc", name="out")
    ds = _read_store(store)  # refuses what is not a sweep store first
    outer = enclosing_store(out)
    if outer is not None or out.resolve().is_relative_to(Path(store).resolve()):
        raise ValueError(
            f"out {out} lies inside the sweep store {outer or store}: writing there would put a foreign file in "
            "the store; give a path outside it"
        )
    missing = int((~ds["done"].values).sum())
    if missing and not allow_incomplete:
        raise ValueError(
            f"store {store} is incomplete: {missing} of {ds['done'].size} tasks not done; run the same sweep "
            "command again to finish it (it resumes), or pass allow_incomplete (--allow-incomplete) for a preview"
        )
    stored = json.loads(ds.attrs[STORE_KEY_ATTR])
    grid = SweepGrid(stored["args"]["grid"])
    t_rec = ds["t_recurrence"].values
    ret = np.full(t_rec.shape, np.nan)
    if ideal:
        for index, s in grid.settings():
            tr = recurrence_time(s.n, s.alpha, mode=s.mode, amplitude=s.amplitude)
            fr = homogeneous_return(s.n, s.alpha, mode=s.mode, amplitude=s.amplitude)
            if tr != t_rec[index]:
                raise ValueError(
                    f"T_R of {s} recomputed now is {tr!r}, the store holds {t_rec[index]!r}: the engine changed "
                    "since the sweep ran; rerun the sweep with this engine"
                )
            ret[index] = fr
    keep = {name: ds[name] for name in EXPORT_DRAW_VARS if name != "class_code"}
    # a draw of a task not done holds zarr's fill value, not a class: NOT_COMPUTED (the one label encoding)
    keep["class_code"] = (ds["class_code"].dims, np.where(present_draws(ds), ds["class_code"].values, NOT_COMPUTED))
    keep["t_recurrence"] = ds["t_recurrence"]
    keep["ideal_return"] = (grid.dims, ret)
    import xarray as xr

    out_ds = xr.Dataset(keep, coords={k: v for k, v in ds.coords.items()})
    out_ds["class_code"] = out_ds["class_code"].astype(np.int8)
    for key in grid.values:  # netCDF 3 has no 64-bit integers
        if out_ds[key].dtype.kind == "i":
            out_ds[key] = out_ds[key].astype(np.int32)
    out_ds["draw"] = out_ds["draw"].astype(np.int32)
    out_ds.attrs = {k: ds.attrs[k] for k in EXPORT_ATTRS}
    if NUMERICS_ATTR in ds.attrs:  # the workers' numerics fingerprint (stores made before it record none)
        out_ds.attrs[NUMERICS_ATTR] = ds.attrs[NUMERICS_ATTR]
    out_ds.attrs[EXPORT_KEY_ATTR] = ds.attrs[STORE_KEY_ATTR]
    out_ds.attrs["complete"] = int(missing == 0)
    out_ds.attrs["exported_git_hash"] = _git_hash() or "unknown"
    describe(
        out_ds,
        title=f"Sweep of toleranced FPUT-alpha chains over {', '.join(grid.dims)}: the recurrence of every draw",
        source="python -m fpulib sweep CONFIG --out STORE, then python -m fpulib export STORE OUT.nc",
    )
    write_netcdf(out_ds, out, check=open_export)  # a damaged store's export never replaces a good file
    return open_export(out)


def open_export(path):
    """An exported dataset (:func:`export`), loaded and checked (:mod:`fpulib.scale.datasets`).

    ``ValueError`` naming the path if the file is missing, not netCDF 3, truncated, lacks a variable
    of :data:`EXPORT_DRAW_VARS` / :data:`!EXPORT_SETTING_VARS` or an attribute of
    :data:`!EXPORT_ATTRS`, has R outside [0, 1] or a class code outside those of
    :data:`fpulib.ensembles.recurrence.CLASSES` and :data:`~fpulib.scale.datasets.NOT_COMPUTED`.  The
    dataset returned also holds ``class``, the labels decoded from ``class_code``
    (:func:`~fpulib.scale.datasets.class_labels`; in memory, not in the file).
    """
    what = "exported sweep dataset"
    if isinstance(path, str | os.PathLike) and Path(path).is_symlink() and not Path(path).exists():
        raise DatasetError(
            f"the {what} {path} is a symbolic link that leads nowhere (a loop, or its target is missing); fix the "
            "link or give the file itself"
        )
    ds = open_netcdf(path, what=what, regenerate="python -m fpulib export STORE OUT.nc")
    check_dataset(
        ds,
        path,
        what=what,
        variables=(*EXPORT_DRAW_VARS, *EXPORT_SETTING_VARS),
        attributes=(*EXPORT_ATTRS, EXPORT_KEY_ATTR, "complete"),
    )
    stored = _export_args(ds, f"the {what} {path}")
    grid = SweepGrid(stored["grid"])
    draws = int(stored["draws"])
    check_dataset(
        ds,
        path,
        what=what,
        layout={
            **dict.fromkeys(EXPORT_DRAW_VARS, (*grid.dims, "draw")),
            **dict.fromkeys(EXPORT_SETTING_VARS, grid.dims),
        },
        sizes={"draw": draws, **dict(zip(grid.dims, grid.shape, strict=True))},
        floats=("R", "t_peak", "depth", "t_stop", "t_recurrence"),
        unit_interval=("R",),
        codes={"class_code": {NOT_COMPUTED, *range(len(CLASSES))}},
        flags=("diverged",),
    )
    for name in ("draws", "master_seed", "method"):  # the attributes of identity must be the sweep's key's
        key_value = {"draws": draws, "master_seed": stored.get("seed"), "method": stored.get("method")}[name]
        if str(ds.attrs[name]) != str(key_value):
            raise DatasetError(
                f"the {what} {path}: its attribute {name!r} is {ds.attrs[name]!r} but the sweep's key says "
                f"{key_value!r}: the file was edited; restore it or export it again"
            )
    ds["class"] = (ds["class_code"].dims, class_labels(ds["class_code"].values))  # decoded, in memory only
    return ds


#: The arguments a sweep's key records (:func:`fpulib.scale.sweep.check_arguments`), all of which an export's key must hold.
SWEEP_ARGS = (
    "grid", "draws", "seed", "batch", "span", "t_end", "sample_every", "window", "method", "dt", "keep_series",
    "series_points",
)  # fmt: skip


def _export_args(ds, what: str) -> dict:
    """The sweep's arguments of an export's key attribute; ``DatasetError`` naming ``what`` if it is damaged."""
    try:
        args = json.loads(ds.attrs[EXPORT_KEY_ATTR])["args"]
        missing = [k for k in SWEEP_ARGS if k not in args]
        SweepGrid(args["grid"])
        int(args["draws"])
    except Exception as exc:
        raise DatasetError(
            f"{what}: its {EXPORT_KEY_ATTR!r} attribute is damaged ({type(exc).__name__}); restore the "
            "file or export it again"
        ) from None
    if missing:
        raise DatasetError(
            f"{what}: its {EXPORT_KEY_ATTR!r} attribute lacks the sweep argument(s) {', '.join(map(repr, missing))}: "
            "the file was edited or is damaged; restore it or export it again"
        )
    return args


def export_settings(ds):
    """``(index, Setting)`` for every setting of an exported dataset (``index`` over its grid dims)."""
    return list(SweepGrid(json.loads(ds.attrs[EXPORT_KEY_ATTR])["args"]["grid"]).settings())


def recheck(ds, *, sample: int = 2, seed: int = 0, sizes=None, comparison=None) -> list[tuple[Setting, int]]:
    """Recompute ``sample`` draws of an exported dataset and raise :class:`RecheckError` if one differs.

    The draws are picked uniformly without replacement among the draws of the settings whose N is in
    ``sizes`` (default: all), with ``numpy.random.default_rng(seed)``.  Each is recomputed through the
    public per-draw runner :func:`fpulib.ensembles.ensemble.simulate_draw` with the dataset's master seed,
    draws, span, window, method and dt, and every value of :data:`RECHECK_VARS` (and the setting's
    T_R) is compared as ``comparison`` (a :class:`~fpulib.scale.datasets.Comparison`; default
    ``Comparison.of(ds.attrs)``) compares: bit for bit where the export records this process's numerics
    fingerprint, else R and the depth within the rounding bound of 1 and T_R within that of T_R (N
    sites), the rest equal.  Pass a comparison to read what it found (its ``kind``) afterwards.
    Returns the ``(setting, draw)`` pairs checked.
    """
    from ..ensembles.ensemble import simulate_draw

    sample = check_int("sample", sample, minimum=0, maximum=MAX_DRAWS)
    seed = check_seed(seed)
    if comparison is None:
        comparison = Comparison.of(ds.attrs)
    elif not isinstance(comparison, Comparison):
        raise ParameterTypeError(f"comparison must be a fpulib.scale.datasets.Comparison, got {comparison!r}")
    if not hasattr(ds, "attrs") or EXPORT_KEY_ATTR not in ds.attrs:
        raise ParameterTypeError(
            f"ds must be an exported sweep dataset (fpulib.scale.exports.open_export), got {ds!r:.80}"
        )
    args = _export_args(ds, "the exported sweep dataset given to recheck")
    if args["span"] is None:
        raise ValueError("recheck needs a sweep run with span (t_end / T_R), this one gave t_end")
    settings = export_settings(ds)
    if sizes is not None:
        sizes = [check_int("sizes", n, minimum=2, maximum=MAX_N) for n in sizes]
        settings = [(i, s) for i, s in settings if s.n in sizes]
    draws = ds.sizes["draw"]
    pool = len(settings) * draws
    if sample > pool:
        raise ValueError(f"sample must be <= {pool} (the draws of the settings with N in {sizes}), got {sample}")
    picks = np.random.default_rng(seed).choice(pool, size=sample, replace=False)
    dims = SweepGrid(args["grid"]).dims
    checked = []
    for pick in sorted(int(p) for p in picks):
        index, setting = settings[pick // draws]
        d = pick % draws
        where = dict(zip(dims, index, strict=True))
        cell = ds.isel(where)
        name = f"{setting}, draw {d}"
        t_rec = float(cell["t_recurrence"])
        comparison.value(name, "T_R", t_rec, setting.recurrence_time(), n=setting.n, scale=t_rec)
        run, m = simulate_draw(
            setting,
            d,
            seed=args["seed"],
            draws=args["draws"],
            modes=min(SERIES_MODES, setting.n),
            span=args["span"],
            sample_every=args["sample_every"],
            window=args["window"],
            method=args["method"],
            dt=args["dt"],
        )
        now = {
            "R": m.R,
            "t_peak": m.t_peak,
            "depth": m.depth,
            "t_stop": run.t_stop,
            "class_code": CLASSES.index(m.label),
            "diverged": m.label == "diverged",
        }
        for var in RECHECK_VARS:
            sites = setting.n if var in BOUNDED_VARS else None  # shares: within the bound of 1
            comparison.value(name, var, cell[var].values[d].item(), now[var], n=sites)
        checked.append((setting, d))
    return checked


#: The sweep benchmark's output (``benchmarks/sweep_benchmark.py``), read by chapter 09.
BENCHMARK_JSON = REPOSITORY / "benchmarks" / "sweep_results.json"


def read_benchmark(path=None) -> dict:
    """The sweep benchmark's JSON (default :data:`!BENCHMARK_JSON`): sections ``draw`` (per-draw times by N),
    ``ensemble_vs_sweep``, ``overhead`` and ``model_512``, each with its date, git hash and machine load.

    ``ValueError`` naming the file if it is missing, of another schema, or has no ``draw`` section.
    """
    path = BENCHMARK_JSON if path is None else Path(path)
    try:
        report = json.loads(path.read_text(encoding="utf-8"))
    except OSError:
        raise ValueError(f"{path} is missing: run benchmarks/sweep_benchmark.py") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(report, dict) or report.get("schema") != 1 or "draw" not in report:
        raise ValueError(f"{path} is not the sweep benchmark's JSON (schema 1 with a 'draw' section)")
    return report
