"""Command line of fpulib: ``python -m fpulib sweep CONFIG.yaml --out results.zarr``,
``python -m fpulib export results.zarr results.nc`` (the per-draw scalars of a finished sweep, as one
small netCDF file: :func:`fpulib.sweep.export`), and ``python -m fpulib recovery --out data/recovery.nc``
(chapter 10's dataset, :mod:`fpulib.recovery`).

The config is a YAML mapping with the keys of :data:`CONFIG_KEYS`::

    grid:                 # fpulib.sweep.GRID_KEYS -> a value or a list of values
      n: [64, 128]
      percent: [0.5, 1.0, 2.0]
      coupling: [symmetric, asymmetric]
    draws: 100
    seed: 0
    span: 1.5             # t_end / T_R (or t_end: absolute)
    method: bm6
    # batch, t_end, sample_every, window, dt, keep_series, series_points: as fpulib.sweep.sweep

``--dry-run`` checks the config and prints the task count and the estimated core-hours of the cost
model :func:`fpulib.sweep.draw_seconds`, without starting a cluster.
"""

from __future__ import annotations

import argparse
import sys

#: Keys a sweep config may hold (``grid`` and ``draws`` are required).
CONFIG_KEYS = (
    "grid",
    "draws",
    "seed",
    "batch",
    "span",
    "t_end",
    "sample_every",
    "window",
    "method",
    "dt",
    "keep_series",
    "series_points",
)
REQUIRED_KEYS = ("grid", "draws")


class ConfigError(ValueError):
    """A sweep config that cannot run; the message names the key and the allowed values."""


def load_config(path) -> dict:
    """Read and check a sweep config (YAML); :class:`ConfigError` names the bad key."""
    import yaml

    try:
        with open(path, encoding="utf-8") as f:
            config = yaml.safe_load(f)
    except OSError as exc:
        raise ConfigError(f"cannot read config {path}: {exc.strerror}") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"config {path} is not valid YAML: {exc}") from exc
    if not isinstance(config, dict):
        raise ConfigError(f"config {path} must be a mapping with keys {', '.join(CONFIG_KEYS)}")
    unknown = [k for k in config if k not in CONFIG_KEYS]
    if unknown:
        raise ConfigError(f"config key {unknown[0]!r} is not allowed; allowed keys: {', '.join(CONFIG_KEYS)}")
    missing = [k for k in REQUIRED_KEYS if k not in config]
    if missing:
        raise ConfigError(f"config key {missing[0]!r} is required (required keys: {', '.join(REQUIRED_KEYS)})")
    if not isinstance(config["grid"], dict):
        from .sweep import GRID_KEYS

        raise ConfigError(f"config key 'grid' must be a mapping of {', '.join(GRID_KEYS)} -> value or list")
    return config


def _sweep_args(config: dict) -> dict:
    from .sweep import SweepGrid

    try:
        grid = SweepGrid(config["grid"])
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"config key 'grid': {exc}") from exc
    return {**{k: v for k, v in config.items() if k != "grid"}, "grid": grid}


def _cmd_sweep(ns) -> int:
    from .sweep import StoreMismatchError, check_arguments, estimate, sweep

    config = load_config(ns.config)
    args = _sweep_args(config)
    opts = {k: v for k, v in args.items() if k not in ("grid", "draws", "seed")}
    try:  # every option checked before any work (the same checks as sweep())
        check_arguments(args["grid"], args["draws"], args.get("seed", 0), **opts)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"config: {exc}") from exc
    span = opts.get("span")
    est = estimate(args["grid"], args["draws"], batch=opts.get("batch"), **({"span": span} if span else {}))
    print(
        f"{est['settings']} settings x {args['draws']} draws = {est['draws']} draws in {est['tasks']} tasks; "
        f"estimated {est['core_hours']:.3g} core-hours (cost model fpulib.sweep.draw_seconds)"
    )
    if ns.dry_run:
        return 0
    if ns.out is None:
        raise ConfigError("--out is required unless --dry-run")
    if ns.workers is not None and not 1 <= ns.workers <= 256:
        raise ConfigError(f"--workers must be 1..256, got {ns.workers}")
    try:
        ds = sweep(
            args["grid"],
            args["draws"],
            args.get("seed", 0),
            store=ns.out,
            scheduler=ns.scheduler,
            workers=ns.workers,
            progress=not ns.no_progress,
            **opts,
        )
    except StoreMismatchError as exc:
        raise ConfigError(str(exc)) from exc
    done = int(ds["done"].sum())
    print(f"wrote {ns.out}: {done} tasks done; classes: {_class_counts(ds)}")
    return 0


def _cmd_export(ns) -> int:
    from .sweep import StoreMismatchError, export

    try:
        ds = export(ns.store, ns.out, allow_incomplete=ns.allow_incomplete, ideal=not ns.no_ideal)
    except (StoreMismatchError, ValueError) as exc:
        raise ConfigError(str(exc)) from exc
    import os

    size = os.path.getsize(ns.out)
    print(
        f"wrote {ns.out} ({size / 1e3:.1f} kB): dims {dict(ds.sizes)}, complete {bool(ds.attrs['complete'])}; "
        f"classes: {_class_counts(ds)}"
    )
    return 0


def _class_counts(ds) -> str:
    import numpy as np

    labels, counts = np.unique(ds["class"].values, return_counts=True)
    return ", ".join(f"{lab or 'missing'} {c}" for lab, c in zip(labels, counts, strict=True))


def _cmd_recovery(ns) -> int:
    from .recovery import CONFIG, SCAN_CONFIG, recheck, recovery_dataset, write_dataset

    base = SCAN_CONFIG if ns.scan else CONFIG
    config = dict(base)
    if ns.sizes:
        config["sizes"] = tuple(ns.sizes)
        config["search_sizes"] = tuple(n for n in base["search_sizes"] if n in ns.sizes)
        config["own_sizes"] = tuple(n for n in base["own_sizes"] if n in ns.sizes)
    if ns.bags is not None:
        config["bags"] = ns.bags
    if ns.workers is not None and not 1 <= ns.workers <= 256:
        raise ConfigError(f"--workers must be 1..256, got {ns.workers}")
    try:
        from .recovery import estimate_core_hours

        print(
            f"estimated {estimate_core_hours(config):.2g} core-hours (cost model fpulib.sweep.draw_seconds)", flush=True
        )
        ds = recovery_dataset(config, workers=ns.workers, progress=lambda msg: print(msg, flush=True))
    except (ValueError, TypeError) as exc:
        raise ConfigError(str(exc)) from exc
    path = write_dataset(ds, ns.out)
    for line in recheck(ds, samples=2):
        print("recheck:", line)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB) in {ds.attrs['seconds']:.0f} s")
    return 0


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="python -m fpulib", description="fpulib command line")
    sub = top.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "sweep",
        help="run a grid of ensembles on Dask into a zarr store",
        description="Run a sweep (fpulib.sweep.sweep) described by a YAML config into a zarr store; "
        "run it again with the same config and store to resume.",
    )
    p.add_argument("config", help="YAML config: keys " + ", ".join(CONFIG_KEYS))
    p.add_argument("--out", help="zarr store to write (and resume from)")
    p.add_argument("--scheduler", help="address of a running dask scheduler (default $FPULIB_SCHEDULER, else local)")
    p.add_argument("--workers", type=int, help="workers of the embedded LocalCluster (default: all cores)")
    p.add_argument("--dry-run", action="store_true", help="check the config, print task count and core-hours, exit")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)
    e = sub.add_parser(
        "export",
        help="write the per-draw scalars of a finished sweep store to one small netCDF file",
        description="Keep R, t_peak, depth, class, t_stop, diverged per draw, T_R and the ideal chain's return "
        "per setting, the coordinates and the sweep's attributes (fpulib.sweep.export); refuses an "
        "incomplete store unless --allow-incomplete.",
    )
    e.add_argument("store", help="zarr store written by `python -m fpulib sweep --out`")
    e.add_argument("out", help="netCDF file to write (.nc)")
    e.add_argument("--allow-incomplete", action="store_true", help="export a store with tasks not done (preview)")
    e.add_argument("--no-ideal", action="store_true", help="skip recomputing T_R and the ideal return (NaN)")
    e.set_defaults(func=_cmd_export)
    r = sub.add_parser(
        "recovery",
        help="chapter 10's dataset: placements and own modes over bags (fpulib.recovery.CONFIG)",
        description="Run the Monte Carlo of fpulib.recovery.CONFIG and write it as netCDF; --sizes/--bags "
        "override the config (for a quick look: the chapter reads the committed full run).  Resumable: each "
        "finished cell lands in the results cache ($FPULIB_CACHE_DIR), so after a kill the same command "
        "computes only the missing cells.",
    )
    r.add_argument("--out", required=True, help="netCDF file to write (e.g. data/recovery.nc)")
    r.add_argument("--workers", type=int, help="threads (default: all cores)")
    r.add_argument(
        "--scan", action="store_true", help="the tolerance scan (fpulib.recovery.SCAN_CONFIG: data/recovery_scan.nc)"
    )
    r.add_argument("--sizes", type=int, nargs="+", help="override CONFIG['sizes']")
    r.add_argument("--bags", type=int, help="override CONFIG['bags']")
    r.set_defaults(func=_cmd_recovery)
    return top


def main(argv=None) -> int:
    ns = parser().parse_args(argv)
    try:
        return ns.func(ns)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
