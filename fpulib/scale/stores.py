"""The sweep's zarr store: its creation, its lock, its key, its holes and done tasks, and reading it back.

The store (``store=``, a zarr folder) is written incrementally: after each task returns, the
driver writes its region (the task's draws of its setting; the ``draw`` chunks are aligned to the
task boundaries, so no two tasks share a chunk), then marks it in the manifest (``task_writes``
+1 before the region, ``done`` = True after it; both over the grid × ``task``).  A sweep started
again with the same arguments computes only the tasks not ``done`` and ends identical to an
uninterrupted run.  The store is keyed like the results cache (:mod:`fpulib.ensembles.cache`): on the
checked arguments and :func:`fpulib.ensembles.store.source_fingerprint` of the engine; a store made with
other arguments or another engine is refused, never mixed.  It is *not* a second cache of
ensembles: nothing looks a store up by its arguments, it is the output file of one sweep.

A store cannot be left broken.  It is created under a temporary name in the same folder and
renamed into place when its metadata is complete, so a kill during creation leaves no store (a
half-made store of an older version is refused with the ``rm -r`` command that clears it).  Every
chunk of a done task is written, and the class code's fill value is
:data:`~fpulib.scale.datasets.NOT_COMPUTED`: a missing chunk is a hole whatever its dtype, and an
unwritten draw never reads as a class.  A rerun checks that every task marked done has all its
chunks, readable, and recomputes those that do not; :func:`fpulib.scale.exports.open_sweep` and
:func:`fpulib.scale.exports.export` refuse such a store naming the tasks.  One sweep at a time writes
a store: it holds an exclusive lock (:func:`store_lock`, a ``flock`` on ``.<name>.lock`` beside the
store, as :mod:`fpulib.ensembles.cache` locks an entry); a second sweep into the same store refuses at
once, naming the first one's process.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from contextlib import contextmanager, suppress
from pathlib import Path

import numpy as np

from .._validate import ParameterTypeError
from ..ensembles.recurrence import CLASSES
from .datasets import NOT_COMPUTED, provenance, written_beside
from .grid import SweepGrid, Task

__all__ = ["CHUNKED_VARS", "STORE_KEY_ATTR", "StoreBusyError", "StoreMismatchError", "store_lock"]

#: The store's attribute holding the sweep's key and arguments.
STORE_KEY_ATTR = "fpulib_sweep"


class StoreMismatchError(ValueError):
    """The store holds another sweep (other arguments or another engine), or is not a sweep store."""


class StoreBusyError(ValueError):
    """Another process is writing the store (the message names its process id)."""


def store_key(args: dict) -> str:
    from ..ensembles.store import digest, source_fingerprint

    return digest("sweep", args, source_fingerprint())


def _coords(grid: SweepGrid, draws: int) -> dict:
    """The grid's coordinates (dims for the varying keys, scalars for the others) and ``draw``.

    Strings are stored as variable-length UTF-8 (object arrays), which zarr v3 specifies; fixed-width
    NumPy strings are not in its spec.
    """
    coords = {}
    for key, values in grid.values.items():
        dtype = object if isinstance(values[0], str) else None
        if key in grid.dims:
            coords[key] = ((key,), np.array(values, dtype=dtype))
        else:
            coords[key] = ((), np.array(values[0], dtype=dtype))
    coords["draw"] = ("draw", np.arange(draws))
    return coords


def store_template(grid, args, plans, batches, ntask, series, key, engine):
    """The empty dataset (lazy, dask-backed) whose metadata is written to the store first."""
    import dask.array as da
    import xarray as xr

    draws, dims, shape = args["draws"], grid.dims, grid.shape
    chunk = math.gcd(*batches)
    one = (1,) * len(dims)
    data = {}
    for name, dtype, fill in (
        ("R", float, np.nan),
        ("t_peak", float, np.nan),
        ("depth", float, np.nan),
        ("class_code", np.int8, NOT_COMPUTED),
        ("t_stop", float, np.nan),
        ("diverged", bool, False),
    ):
        arr = da.full((*shape, draws), fill, dtype=dtype, chunks=(*one, chunk))
        data[name] = ((*dims, "draw"), arr)
    t_rec = np.array([p.t_recurrence for p in plans]).reshape(shape)
    data["t_recurrence"] = (dims, t_rec)
    data["batch"] = (dims, np.array(batches).reshape(shape))
    data["done"] = ((*dims, "task"), da.zeros((*shape, ntask), dtype=bool, chunks=(*one, ntask)))
    data["task_writes"] = ((*dims, "task"), da.zeros((*shape, ntask), dtype=np.int32, chunks=(*one, ntask)))
    coords = _coords(grid, draws)
    if args["keep_series"]:
        m, points = series[0][1], args["series_points"]
        data["E"] = (
            (*dims, "draw", "energy_mode", "sample"),
            da.full((*shape, draws, m, points), np.nan, chunks=(*one, chunk, m, points)),
        )
        t_series = np.array([p.times[i] for p, (i, _) in zip(plans, series, strict=True)]).reshape((*shape, points))
        data["t_series"] = ((*dims, "sample"), t_series)
        coords["energy_mode"] = ("energy_mode", np.arange(1, m + 1))
    attrs = {
        **provenance(),  # fpulib_version, git_hash
        "engine_fingerprint": engine,
        "method": args["method"],
        "dt": "default" if args["dt"] is None else args["dt"],
        "master_seed": args["seed"],
        "draws": draws,
        "window": args["window"],
        "span": "none (t_end given)" if args["span"] is None else args["span"],
        "t_end": "span * t_recurrence" if args["t_end"] is None else args["t_end"],
        "classes": json.dumps(list(CLASSES)),
        STORE_KEY_ATTR: json.dumps({"key": key, "args": args}),
    }
    ds = xr.Dataset(data, coords={k: v for k, v in coords.items()}, attrs=attrs)
    # the class code's fill value is NOT_COMPUTED, not 0 (the code of "recurrence"): an unwritten draw never
    # reads as a class (zarr's fill value only, no CF _FillValue: the codes are not masked when read)
    ds["class_code"].encoding["fill_value"] = NOT_COMPUTED
    return ds


#: Per-draw arrays a done task must have written, every chunk present and readable (``E`` too when kept); a
#: missing chunk is a hole whatever the array's dtype (:func:`!find_holes`).
CHUNKED_VARS = ("R", "t_peak", "depth", "class_code", "t_stop", "diverged")
#: Arrays every sweep store holds.
STORE_ARRAYS = (*CHUNKED_VARS, "t_recurrence", "batch", "done", "task_writes")


def is_path(store) -> bool:
    return isinstance(store, str | os.PathLike)


def check_store_type(store):
    if store is None or is_path(store):
        return store
    import zarr

    if isinstance(store, zarr.abc.store.Store):
        return store
    raise ParameterTypeError(f"store must be a path (str or PathLike, a zarr folder) or a zarr store, got {store!r}")


def check_store_path(store, what: str = "store") -> None:
    """Refuse, before any work, a store path that is empty, a symbolic link that leads nowhere (a loop or
    a missing target), or a path inside another sweep store (a store nested in a store)."""
    if not is_path(store):
        return
    if not str(os.fspath(store)).strip():
        raise StoreMismatchError(f"{what} is empty; give the path of a zarr folder, e.g. --out results.zarr")
    path = Path(store)
    if path.is_symlink() and not path.exists():
        raise StoreMismatchError(
            f"{what} {path} is a symbolic link that leads nowhere (a loop, or its target is missing); "
            "give the store itself or fix the link"
        )
    outer = enclosing_store(path)
    if outer is not None:
        raise StoreMismatchError(
            f"{what} {path} lies inside the sweep store {outer}; a store holds only its own arrays: give a path "
            "outside it"
        )


def enclosing_store(path: Path) -> Path | None:
    """The sweep store (a folder whose ``zarr.json`` holds :data:`STORE_KEY_ATTR`) that ``path`` lies in, if any."""
    try:
        here = path.resolve()
    except (OSError, RuntimeError):
        return None
    for folder in here.parents:
        meta = folder / "zarr.json"
        with suppress(OSError, ValueError):
            if meta.is_file() and meta.stat().st_size < 10_000_000 and STORE_KEY_ATTR in meta.read_text():
                return folder
    return None


def clear_command(path: Path) -> str:
    """The command that clears a damaged store."""
    return f"rm -r {path}"


def stored_sweep(store) -> dict | None:
    """The ``{"key", "args"}`` of an existing store, ``None`` for a new one; refuses a foreign or half-made store."""
    import zarr

    if is_path(store):
        path = Path(store)
        if not path.exists():
            return None
        if not path.is_dir():
            raise StoreMismatchError(f"store {path} is a file, not a sweep store; give a new path or remove it")
        if not any(path.iterdir()):
            return None  # an empty folder is a new store
    try:
        root = zarr.open_group(store, mode="r")
        attrs = dict(root.attrs)
    except Exception:
        if not is_path(store):
            return None  # a zarr store object holding nothing: created
        raise StoreMismatchError(
            f"store {store} exists and is not a sweep store of fpulib (not a zarr group); give a new path, "
            f"or clear it with: {clear_command(Path(store))}"
        ) from None
    members = set()
    with suppress(Exception):
        members = {name for name, _ in root.members()}
    if STORE_KEY_ATTR not in attrs:
        if not is_path(store) and not members:
            return None
        if members & set(STORE_ARRAYS):
            raise StoreMismatchError(
                f"store {store} is half made (its creation was stopped before its attributes were written); "
                f"clear it with: {clear_command(Path(store))}, then run the sweep again"
            )
        raise StoreMismatchError(
            f"store {store} exists and is not a sweep store of fpulib (no {STORE_KEY_ATTR!r} attribute); give a new "
            f"path, or clear it with: {clear_command(Path(store))}"
        )
    try:
        stored = json.loads(attrs[STORE_KEY_ATTR])
        stored["key"], stored["args"]["grid"]
    except Exception:
        raise StoreMismatchError(
            f"store {store}: its {STORE_KEY_ATTR!r} attribute is damaged; clear it with: {clear_command(Path(store))}"
        ) from None
    for name in STORE_ARRAYS:
        try:
            root[name]
        except Exception as exc:
            raise StoreMismatchError(
                f"store {store} is half made or damaged: array {name!r} is missing or unreadable "
                f"({type(exc).__name__}); clear it with: {clear_command(Path(store))}, then run the sweep again"
            ) from None
    _check_layout(store, root, stored, attrs)
    return stored


def _check_layout(store, root, stored: dict, attrs: dict) -> None:
    """Refuse a store whose arguments are not those of its key, or whose arrays are not the shapes and types
    its key says (edited or damaged arrays).

    Cheap: reads the metadata and the small per-setting arrays (``batch``) only.
    """
    from ..ensembles.store import digest

    clear = f"clear it with: {clear_command(Path(store))}" if is_path(store) else "use a new store"
    redo = f"the store is damaged; {clear}, then run the sweep again"
    try:
        grid = SweepGrid(stored["args"]["grid"])
        draws = int(stored["args"]["draws"])
    except Exception as exc:
        raise StoreMismatchError(
            f"store {store}: its {STORE_KEY_ATTR!r} attribute is damaged ({type(exc).__name__}); {redo}"
        ) from None
    engine = attrs.get("engine_fingerprint")
    if isinstance(engine, str) and digest("sweep", stored["args"], engine) != stored["key"]:
        raise StoreMismatchError(
            f"store {store}: the sweep arguments in its {STORE_KEY_ATTR!r} attribute (the grid, draws, ...) differ "
            f"from those its key was made of: the attribute was edited; {redo}"
        )
    shape = grid.shape
    batch = np.asarray(root["batch"][...])
    if batch.shape != shape:
        raise StoreMismatchError(f"store {store}: array 'batch' has the shape {batch.shape}, not {shape}; {redo}")
    if batch.dtype.kind not in "iu" or batch.size == 0 or not ((batch >= 1) & (batch <= draws)).all():
        raise StoreMismatchError(
            f"store {store}: array 'batch' must hold integers from 1 to {draws} (draws per task), "
            f"got {batch.ravel().tolist()[:8]} ({batch.dtype}); {redo}"
        )
    ntask = max(math.ceil(draws / int(b)) for b in batch.ravel())
    want = {name: (*shape, draws) for name in CHUNKED_VARS}
    want |= {"t_recurrence": shape, "done": (*shape, ntask), "task_writes": (*shape, ntask)}
    for name, sh in want.items():
        got = tuple(root[name].shape)
        if got != sh:
            raise StoreMismatchError(f"store {store}: array {name!r} has the shape {got}, not {sh}; {redo}")
    kinds = {"done": "b", "class_code": "i", "diverged": "b", "R": "f", "t_peak": "f", "depth": "f", "t_stop": "f"}
    for name, kind in kinds.items():
        dtype = np.dtype(root[name].dtype)
        if dtype.kind != kind:
            words = {"b": "booleans", "i": "integers", "f": "floating point"}[kind]
            raise StoreMismatchError(f"store {store}: array {name!r} is stored as {dtype}, not as {words}; {redo}")


def compare_key(store, stored: dict, key: str, args: dict) -> None:
    if stored["key"] != key:
        diff = [k for k in args if stored["args"].get(k) != args[k]]
        why = (
            f"arguments differ: {', '.join(diff)}"
            if diff
            else "the engine (fpulib.ensembles.store.source_fingerprint) differs"
        )
        raise StoreMismatchError(
            f"store {store} holds another sweep ({why}); refusing to mix results: "
            "use a new store, or the same arguments and engine to resume"
        )


@contextmanager
def store_lock(store):
    """Hold the exclusive lock on writing ``store`` (a path), or raise :class:`StoreBusyError` naming the holder.

    The lock is a ``flock`` on ``.<name>.lock`` beside the store holding the writer's process id;
    the holder removes the file before releasing it, and a process that locked a removed file
    tries again (as :func:`!fpulib.ensembles.store._compute_lock`).  Without ``fcntl`` (Windows) no lock is taken.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    path = Path(store)
    lock = path.with_name(f".{path.name}.lock")
    fd = None
    try:
        for _ in range(100):  # bounded: each round loses only to a holder that just removed its file
            try:
                fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as exc:
                raise StoreMismatchError(
                    f"store {path}: cannot make its lock file {lock} ({exc.strerror}); give a writable path"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                fd = None
                raise StoreBusyError(
                    f"store {path} is being written by another sweep, process {holder} (lock {lock}); wait for it "
                    f"to finish, or stop it (kill {holder}), then run this again"
                ) from None
            try:
                if os.fstat(fd).st_ino == os.stat(lock).st_ino:
                    break
            except FileNotFoundError:
                pass
            os.close(fd)
            fd = None
        else:
            raise StoreBusyError(f"store {path}: could not take its lock {lock}; try again")
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        if fd is not None:
            with suppress(OSError):
                os.unlink(lock)
            os.close(fd)


def create_store(store, template):
    """Write ``template``'s metadata: a path store under a temporary name, renamed into place when complete."""
    import zarr

    if not is_path(store):
        template.to_zarr(store, mode="w-", compute=False, consolidated=False)
        return zarr.open_group(store, mode="r+")
    path = Path(store)
    # a creation killed with SIGKILL leaves its temporary: removed here when its process is gone
    with written_beside(path, "creating", shutil.rmtree, f"cannot create store {path}", "give another --out") as tmp:
        template.to_zarr(str(tmp), mode="w-", compute=False, consolidated=False)
        if path.is_dir():
            path.rmdir()  # the empty folder given as the store
        os.rename(tmp, path)
    return zarr.open_group(str(path), mode="r+")


def find_holes(root, tasks) -> list[tuple]:
    """``(task, variable, why)`` for every task of ``tasks`` with a chunk missing or unreadable."""
    from zarr.core.sync import sync

    names = [*CHUNKED_VARS, *(["E"] if "E" in {n for n, _ in root.members()} else [])]
    out = []
    for t in tasks:
        grid_index = t.slot[:-1]
        for name in names:
            arr = root[name]
            c = arr.chunks[len(grid_index)]
            first, last = t.start // c, (t.stop - 1) // c
            keys = [
                f"{name}/{arr.metadata.encode_chunk_key((*grid_index, k, *(0,) * (arr.ndim - len(grid_index) - 1)))}"
                for k in range(first, last + 1)
            ]
            # every chunk of a done task is written, also one equal to the fill value (write_empty_chunks):
            # a missing chunk is a hole, whatever the array's dtype and fill value
            if not all(sync(root.store.exists(k)) for k in keys):
                out.append((t, name, "chunk missing"))
                break
            try:
                arr[(*grid_index, slice(t.start, t.stop))]
            except Exception as exc:
                out.append((t, name, f"chunk unreadable: {type(exc).__name__}"))
                break
    return out


def write_region(root, task: Task, dims: tuple, out: dict) -> None:
    """Write one task's region, counting the write in the manifest first and marking it done after.

    Every chunk is written, also one equal to the fill value, so that a missing chunk is a hole.
    """
    import zarr

    grid_index = task.slot[:-1]
    root["task_writes"][task.slot] = int(root["task_writes"][task.slot]) + 1
    region = (*grid_index, slice(task.start, task.stop))
    with zarr.config.set({"array.write_empty_chunks": True}):
        for name, value in out.items():
            root[name][region] = value
    root["done"][task.slot] = True


def pending_tasks(store, key: str, args: dict, tasks: list[Task], *, repair: bool) -> tuple[object, list[Task]]:
    """``(root, pending)``: the store's zarr group (``None`` for a new store) and the tasks of ``tasks`` a run
    computes now — those not marked done, and those marked done that have a hole (:func:`find_holes`).

    The one bookkeeping of done tasks and holes, for the run (``repair``: the holes are marked not done in
    the store, under the caller's :func:`store_lock`) and for the dry run (read only).  A store of another
    sweep is refused (:func:`compare_key`).
    """
    import zarr

    stored = stored_sweep(store)
    if stored is None:
        return None, list(tasks)
    compare_key(store, stored, key, args)
    root = zarr.open_group(store, mode="r+" if repair else "r")
    done = np.asarray(root["done"][...])
    for t, _name, _why in find_holes(root, [t for t in tasks if done[t.slot]]):
        done[t.slot] = False  # marked done but a chunk is missing or unreadable: recompute it
        if repair:
            root["done"][t.slot] = False
    return root, [t for t in tasks if not done[t.slot]]
