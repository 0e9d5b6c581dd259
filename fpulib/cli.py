"""Command line of fpulib: ``python -m fpulib sweep CONFIG.yaml --out results.zarr``,
``python -m fpulib export results.zarr results.nc`` (the per-draw scalars of a finished sweep, as one
small netCDF file: :func:`fpulib.scale.exports.export`), ``python -m fpulib recovery --out data/recovery.nc``
(chapter 10's dataset, :mod:`fpulib.studies.recovery`) and ``python -m fpulib fidelity --out data/fidelity.nc``
(chapter 08's runs, :func:`fpulib.studies.fidelity.runs_dataset`).

The sweep config is described in :mod:`fpulib.scale.config`.

``--dry-run`` runs every check of the real run (:func:`fpulib.scale.sweep.check_sweep`: the config, T_R of
each N, the store, a ``--scheduler`` and its workers) and prints the task count and the estimated
core-hours of the cost model :func:`fpulib.scale.grid.draw_seconds`, without starting a cluster or
writing anything.  Where T_R would take long to simulate (a large N) it plans on T_R's estimate and prints
it as such.

A user error (a bad config or option, a path that cannot be read or written, a refused scheduler,
a store of another sweep, a full disk) is one ``error: ...`` line on stderr and exit status 2;
``--debug`` adds the traceback.  ``--version`` prints the version.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from contextlib import contextmanager
from pathlib import Path

from .scale.config import CONFIG_KEYS, ConfigError, load_config, sweep_arguments

__all__ = ["CONFIG_KEYS", "ConfigError", "load_config", "main", "parser"]


def _sweep_options(ns) -> dict:
    from ._limits import MAX_WORKERS

    if ns.workers is not None and not 1 <= ns.workers <= MAX_WORKERS:
        raise ConfigError(f"--workers must be 1..{MAX_WORKERS}, got {ns.workers}")
    if ns.connect_timeout is not None and not 0 < ns.connect_timeout <= 3600:
        raise ConfigError(f"--connect-timeout must be > 0 and <= 3600 s, got {ns.connect_timeout}")
    if ns.scheduler is not None and ns.workers is not None:
        raise ConfigError("--workers sizes the embedded cluster: give --workers or --scheduler, not both")
    return {
        "scheduler": ns.scheduler,
        "workers": ns.workers,
        "connect_timeout": ns.connect_timeout,
        "dashboard": ns.dashboard,
    }


def _cmd_sweep(ns) -> int:
    from .scale.sweep import check_arguments, check_sweep, sweep

    args = sweep_arguments(load_config(ns.config))
    where = _sweep_options(ns)
    if not ns.dry_run and ns.out is None:
        raise ConfigError("--out is required unless --dry-run")
    opts = {k: v for k, v in args.items() if k not in ("grid", "draws", "seed")}
    try:  # the config's values
        check_arguments(args["grid"], args["draws"], args.get("seed", 0), **opts)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"config {ns.config}: {exc}") from exc
    # every other check of the real run, before any work: plans, the store, the scheduler
    est = check_sweep(
        args["grid"], args["draws"], args.get("seed", 0), store=ns.out, progress=not ns.no_progress, **where, **opts
    )
    print(
        f"{est['settings']} settings x {args['draws']} draws = {est['draws']} draws in {est['tasks']} tasks "
        f"({est['pending']} to run); estimated {est['core_hours']:.3g} core-hours (cost model fpulib.scale.grid.draw_seconds)",
        flush=True,
    )
    for s, t_r, estimated in est["t_recurrence"]:
        if estimated:
            print(
                f"T_R of n={s.n}, mode={s.mode}, alpha={s.alpha:g}, amplitude={s.amplitude:g}: {t_r:.4g}, an estimate "
                "(fpulib.ensembles.recurrence.estimated_recurrence_time), not computed: the run computes it",
                flush=True,
            )
    if ns.dry_run:
        return 0
    ds = sweep(
        args["grid"],
        args["draws"],
        args.get("seed", 0),
        store=ns.out,
        progress=not ns.no_progress,
        **where,
        **opts,
    )
    done = int(ds["done"].sum())
    print(f"wrote {ns.out}: {done} tasks done; classes: {_class_counts(ds)}")
    return 0


def _cmd_export(ns) -> int:
    from .scale.exports import export

    ds = export(ns.store, ns.out, allow_incomplete=ns.allow_incomplete, ideal=not ns.no_ideal)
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


def _cmd_fidelity(ns) -> int:
    from .scale.datasets import check_output, write_netcdf
    from .studies.fidelity import chapter_runs, load_runs, recheck_runs, runs_dataset

    path = check_output(ns.out, suffix=".nc", name="--out")  # before any work
    print(f"{len(chapter_runs())} runs, one after another (a few minutes)", flush=True)
    try:
        ds = runs_dataset(progress=lambda msg: print(msg, flush=True))
    except KeyboardInterrupt:  # the file is written only when every run is done
        print(f"interrupted: nothing written ({path} is as it was); run the same command again", file=sys.stderr)
        return 130
    write_netcdf(ds, path, name="--out", check=load_runs)  # read back before it replaces the old file
    for line in recheck_runs(path=path):
        print(f"recheck: {line}", flush=True)
    print(f"wrote {path}")
    return 0


def _cmd_numerics(ns) -> int:
    from .ensembles.numerics import fingerprint
    from .scale.datasets import committed_comparisons

    print(f"this machine's numerics fingerprint: {fingerprint()}")
    comparisons = committed_comparisons(ns.data)
    width = max((len(name) for name in comparisons), default=0)
    for name, comparison in comparisons.items():
        print(f"{name:<{width}}  rechecked: {comparison.kind}")
    return 0


def _cmd_recovery(ns) -> int:
    from .scale.datasets import check_output
    from .studies.recovery import CONFIG, SCAN_CONFIG, check_config, recheck, recovery_dataset, write_dataset

    base = SCAN_CONFIG if ns.scan else CONFIG
    config = dict(base)
    if ns.sizes:
        config["sizes"] = tuple(ns.sizes)
        config["search_sizes"] = tuple(n for n in base["search_sizes"] if n in ns.sizes)
        config["own_sizes"] = tuple(n for n in base["own_sizes"] if n in ns.sizes)
    if ns.bags is not None:
        config["bags"] = ns.bags
    from ._limits import MAX_WORKERS

    if ns.workers is not None and not 1 <= ns.workers <= MAX_WORKERS:
        raise ConfigError(f"--workers must be 1..{MAX_WORKERS}, got {ns.workers}")
    try:  # every check before any work: the config, and that --out can be written
        check_config(config)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"--sizes/--bags: {exc}") from exc
    check_output(ns.out, suffix=".nc", name="--out")
    try:
        from .studies.recovery import estimate_core_hours

        print(
            f"estimated {estimate_core_hours(config):.2g} core-hours (cost model fpulib.scale.grid.draw_seconds)",
            flush=True,
        )
        ds = recovery_dataset(config, workers=ns.workers, progress=lambda msg: print(msg, flush=True))
    except (ValueError, TypeError) as exc:
        raise ConfigError(str(exc)) from exc
    path = write_dataset(ds, ns.out)
    for line in recheck(ds, sample=2):
        print("recheck:", line)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB) in {ds.attrs['seconds']:.0f} s")
    return 0


def _cmd_recovery_combine(ns) -> int:
    from .scale.datasets import check_output
    from .studies.recovery import combine_datasets, load_dataset, write_dataset

    check_output(ns.out, suffix=".nc", name="--out")
    if any(Path(p).resolve() == Path(ns.out).resolve() for p in ns.parts):
        raise ConfigError(f"--out {ns.out} is one of the parts: write the combined dataset to a new file")
    try:
        parts = [load_dataset(p) for p in ns.parts]
        ds = combine_datasets(parts)
    except (ValueError, TypeError) as exc:
        raise ConfigError(str(exc)) from exc
    path = write_dataset(ds, ns.out)
    sizes = ", ".join(str(int(n)) for n in ds["n"].values)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB): N = {sizes} from {len(parts)} parts")
    return 0


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one ``error:`` line (exit 2), pointing at ``--help``."""

    def error(self, message):
        self.exit(2, f"error: {message} (see: {self.prog} --help)\n")


def parser() -> argparse.ArgumentParser:
    from . import __version__

    top = _Parser(prog="python -m fpulib", description="fpulib command line")
    top.add_argument("--version", action="version", version=f"fpulib {__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = top.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "sweep",
        parents=[common],
        help="run a grid of ensembles on Dask into a zarr store",
        description="Run a sweep (fpulib.scale.sweep.sweep) described by a YAML config into a zarr store; "
        "run it again with the same config and store to resume.",
    )
    p.add_argument("config", help="YAML config: keys " + ", ".join(CONFIG_KEYS))
    p.add_argument("--out", help="zarr store to write (and resume from)")
    p.add_argument("--scheduler", help="address of a running dask scheduler (default $FPULIB_SCHEDULER, else local)")
    p.add_argument("--workers", type=int, help="workers of the embedded LocalCluster (default: all cores)")
    p.add_argument(
        "--connect-timeout",
        type=float,
        help="seconds to wait for the scheduler's answer and for a worker (default fpulib.scale.cluster.CONNECT_SECONDS = 10)",
    )
    p.add_argument("--dashboard", action="store_true", help="start the embedded cluster's dashboard (link on stderr)")
    p.add_argument(
        "--dry-run", action="store_true", help="run every check (config, store, scheduler), print tasks and core-hours"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)
    e = sub.add_parser(
        "export",
        parents=[common],
        help="write the per-draw scalars of a finished sweep store to one small netCDF file",
        description="Keep R, t_peak, depth, class, t_stop, diverged per draw, T_R and the ideal chain's return "
        "per setting, the coordinates and the sweep's attributes (fpulib.scale.exports.export); refuses an "
        "incomplete store unless --allow-incomplete.",
    )
    e.add_argument("store", help="zarr store written by `python -m fpulib sweep --out`")
    e.add_argument("out", help="netCDF file to write (.nc)")
    e.add_argument("--allow-incomplete", action="store_true", help="export a store with tasks not done (preview)")
    e.add_argument("--no-ideal", action="store_true", help="skip recomputing T_R and the ideal return (NaN)")
    e.set_defaults(func=_cmd_export)
    r = sub.add_parser(
        "recovery",
        parents=[common],
        help="chapter 10's dataset: placements and own modes over bags (fpulib.studies.recovery.CONFIG)",
        description="Run the Monte Carlo of fpulib.studies.recovery.CONFIG and write it as netCDF; --sizes/--bags "
        "override the config (for a quick look: the chapter reads the committed full run).  Resumable: each "
        "finished cell lands in the results cache ($FPULIB_CACHE_DIR), so after a kill the same command "
        "computes only the missing cells.",
    )
    r.add_argument("--out", required=True, help="netCDF file to write (e.g. data/recovery.nc)")
    r.add_argument("--workers", type=int, help="threads (default: all cores)")
    r.add_argument(
        "--scan",
        action="store_true",
        help="the tolerance scan (fpulib.studies.recovery.SCAN_CONFIG: data/recovery_scan.nc)",
    )
    r.add_argument("--sizes", type=int, nargs="+", help="override CONFIG['sizes']")
    r.add_argument("--bags", type=int, help="override CONFIG['bags']")
    r.set_defaults(func=_cmd_recovery)
    rc = sub.add_parser(
        "recovery-combine",
        parents=[common],
        help="join recovery datasets of disjoint sizes (e.g. from several machines) into one",
        description="Join runs of `python -m fpulib recovery --sizes ...` over disjoint sizes into one dataset "
        "(fpulib.studies.recovery.combine_datasets): the parts must share the config's bags, seed, steps and "
        "coordinates; costs add up and each part's provenance stays on record.",
    )
    rc.add_argument("parts", nargs="+", help="recovery datasets (.nc) to join, of disjoint sizes")
    rc.add_argument("--out", required=True, help="netCDF file to write (.nc), not one of the parts")
    rc.set_defaults(func=_cmd_recovery_combine)
    f = sub.add_parser(
        "fidelity",
        parents=[common],
        help="chapter 08's runs of the ideal chain with every solver, as netCDF (data/fidelity.nc)",
        description="Run every solver of chapter 08 (fpulib.studies.fidelity.chapter_runs) on the ideal chain, "
        "one after another and timed, write them as one netCDF file, and recheck the build's sample of "
        "them (fpulib.studies.fidelity.recheck_runs: bit for bit on this machine's numerics fingerprint).",
    )
    f.add_argument("--out", required=True, help="netCDF file to write (e.g. data/fidelity.nc)")
    f.set_defaults(func=_cmd_fidelity)
    m = sub.add_parser(
        "numerics",
        parents=[common],
        help="this machine's numerics fingerprint, and how each committed dataset is rechecked here",
        description="Print what rounding depends on here (fpulib.ensembles.numerics: NumPy's SIMD dispatch, "
        "numba's target, OpenBLAS's kernels, the versions) and, for each committed dataset, whether its recheck "
        "compares bit for bit (same fingerprint) or within the stated rounding bound (another CPU).",
    )
    m.add_argument("--data", default=None, help="folder of the datasets (default: the repository's data/)")
    m.set_defaults(func=_cmd_numerics)
    return top


def _message(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror}"
    return " ".join(str(exc).split()) or type(exc).__name__


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread as Ctrl-C is, so that the same cleanup runs (locks, clusters)."""


def _on_sigterm(signum, frame):
    raise Terminated()


@contextmanager
def _sigterm_as_interrupt():
    """SIGTERM handled like Ctrl-C while a command runs (from the main thread, where handlers live)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv=None) -> int:
    """Run the command line; a user error is one ``error:`` line on stderr and exit status 2.

    Ctrl-C is one line and exit status 130; SIGTERM is handled the same way (the stores' locks
    are released, the embedded cluster is closed) with exit status 143.
    """
    ns = parser().parse_args(argv)
    try:
        with _sigterm_as_interrupt():
            return ns.func(ns)
    except (ValueError, TypeError, OSError, RuntimeError) as exc:  # user errors: bad input, paths, I/O, a scheduler
        if ns.debug:
            import traceback

            traceback.print_exc()
        print(f"error: {_message(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: no traceback; what finished is kept (stores, the cache)
        if ns.debug:
            import traceback

            traceback.print_exc()
        term = isinstance(exc, Terminated)
        print(
            f"{'terminated (SIGTERM)' if term else 'interrupted'}: every finished task is kept; run the same "
            "command again to resume",
            file=sys.stderr,
        )
        return 143 if term else 130
