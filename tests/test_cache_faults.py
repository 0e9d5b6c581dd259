"""fpulib.ensembles.cache under injected faults: umask, a read-only folder, things in the way, failing or interrupted work.

The cache must never return a wrong result and never discard a right one.
"""

import contextlib
import os
import stat
import warnings
from pathlib import Path

import numpy as np
import pytest

from fpulib.engine.integrators.splitting import LANES
from fpulib.ensembles import cache, store
from fpulib.ensembles.ensemble import Setting

pytestmark = pytest.mark.timeout(120)


@pytest.fixture
def isolated(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(folder))
    monkeypatch.setattr(store, "_warned_folders", set(), raising=False)
    return folder


def _files(folder):
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_entries_are_written_with_the_permissions_the_umask_allows(isolated, umask):
    old = os.umask(umask)
    try:
        store.cached_arrays("demo", {"u": umask}, lambda: {"x": np.ones(2)})
    finally:
        os.umask(old)
    (entry,) = isolated.glob("demo-*.npz")
    assert stat.S_IMODE(entry.stat().st_mode) == 0o666 & ~umask


def _refuse_writes_in(folder, monkeypatch):
    """Inject a read-only folder (chmod does not stop root): creating a file inside it raises EACCES."""
    real_open = os.open

    def guarded(path, flags, *args, **kwargs):
        if flags & os.O_CREAT and os.path.dirname(os.path.abspath(path)) == str(folder):
            raise PermissionError(13, "Permission denied (injected)", str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", guarded)


def test_a_read_only_folder_returns_the_result_and_warns_once(isolated, monkeypatch):
    isolated.mkdir()
    _refuse_writes_in(isolated, monkeypatch)
    calls = []

    def compute():
        calls.append(1)
        return {"x": np.arange(3.0)}

    with pytest.warns(UserWarning, match="cannot be written") as record:
        out = store.cached_arrays("demo", {"n": 1}, compute)
        again = store.cached_arrays("demo", {"n": 2}, compute)
    assert len(record) == 1, "warn once per folder and process"
    np.testing.assert_array_equal(out["x"], np.arange(3.0))
    np.testing.assert_array_equal(again["x"], np.arange(3.0))
    assert len(calls) == 2 and _files(isolated) == []


def test_a_read_only_folder_returns_the_ensemble(isolated, monkeypatch):
    isolated.mkdir()
    _refuse_writes_in(isolated, monkeypatch)
    with pytest.warns(UserWarning, match="cannot be written"):
        ens = cache.cached_ensemble(Setting(n=16, percent=5.0), draws=2, seed=0, progress=False)
    assert ens.draws == 2 and _files(isolated) == []


def _read_only_folder(tmp_path):
    """A folder this process cannot write: chmod 555 for a user; for root, who writes into any folder
    whatever its mode, a folder of the proc file system (its own file descriptors' info), which nobody can."""
    if os.geteuid() != 0:
        folder = tmp_path / "cache"
        folder.mkdir()
        folder.chmod(0o555)
        return folder
    folder = Path("/proc/self/fdinfo")
    if not folder.is_dir():
        pytest.skip("no proc file system")
    return folder


@pytest.mark.skipif(not hasattr(os, "geteuid"), reason="POSIX permissions")
def test_a_read_only_folder_returns_the_result(tmp_path, monkeypatch):
    folder = _read_only_folder(tmp_path)
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(folder))
    monkeypatch.setattr(store, "_warned_folders", set(), raising=False)
    before = sorted(p.name for p in folder.iterdir())
    try:
        with pytest.warns(UserWarning, match="cannot be written"):
            out = store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.ones(2)})
    finally:
        if folder.is_relative_to(tmp_path):
            folder.chmod(0o755)
    np.testing.assert_array_equal(out["x"], np.ones(2))
    assert not [p for p in folder.iterdir() if p.name not in before and "demo" in p.name]  # no entry, lock or tmp


def _must_not_run():
    pytest.fail("compute ran although the cache folder is unusable")


def test_an_empty_cache_variable_is_refused_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setenv("FPULIB_CACHE_DIR", "")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="FPULIB_CACHE_DIR"):
        store.cached_arrays("demo", {}, _must_not_run)
    with pytest.raises(ValueError, match="FPULIB_CACHE_DIR"):
        cache.cached_ensemble(Setting(n=16), draws=2, progress=False)
    assert list(tmp_path.iterdir()) == []  # nothing cached into the working folder


def test_a_cache_path_that_is_a_file_is_refused_before_any_work(tmp_path, monkeypatch):
    a_file = tmp_path / "cache"
    a_file.write_text("not a folder")
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(a_file))
    with pytest.raises(ValueError, match="is a file"):
        store.cached_arrays("demo", {}, _must_not_run)


def test_an_entry_path_that_is_a_folder_is_refused_before_any_work(isolated):
    store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.ones(2)})
    (entry,) = isolated.glob("demo-*.npz")
    entry.unlink()
    entry.mkdir()
    with pytest.raises(ValueError, match="is a folder"):
        store.cached_arrays("demo", {"n": 1}, _must_not_run)
    with pytest.raises(ValueError, match="is a folder"):
        store.cached_arrays("demo", {"n": 1}, _must_not_run, refresh=True)


@pytest.mark.parametrize("fault", [RuntimeError("compute failed"), KeyboardInterrupt()])
def test_a_failing_or_interrupted_compute_leaves_no_entry(isolated, fault):
    def compute():
        raise fault

    with pytest.raises(type(fault)):
        store.cached_arrays("demo", {"n": 1}, compute)
    assert _files(isolated) == []
    out = store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.full(2, 3.0)})  # and the next run is kept
    np.testing.assert_array_equal(out["x"], np.full(2, 3.0))
    assert len(list(isolated.glob("demo-*.npz"))) == 1


@pytest.mark.parametrize("fault", [OSError(28, "No space left on device (injected)"), KeyboardInterrupt()])
def test_a_write_that_fails_halfway_leaves_no_partial_entry_or_temp_file(isolated, monkeypatch, fault):
    real_savez = np.savez

    def half_then_fail(file, **arrays):
        opened = isinstance(file, str | os.PathLike)  # a path (the old code) or an open file
        with open(file, "wb") if opened else contextlib.nullcontext(file) as f:
            f.write(b"PK\x03\x04 half a zip")
            f.flush()
            raise fault

    monkeypatch.setattr(np, "savez", half_then_fail)
    if isinstance(fault, OSError):  # a disk error loses the entry, not the result
        with pytest.warns(UserWarning, match="cannot be written"):
            out = store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.ones(2)})
        np.testing.assert_array_equal(out["x"], np.ones(2))
    else:
        with pytest.raises(KeyboardInterrupt):
            store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.ones(2)})
    assert _files(isolated) == []
    monkeypatch.setattr(np, "savez", real_savez)
    out = store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.full(2, 5.0)})
    np.testing.assert_array_equal(out["x"], np.full(2, 5.0))


def test_an_interrupted_ensemble_leaves_no_entry(isolated, monkeypatch):
    from fpulib.ensembles import ensemble as ens_mod

    # Ensembles run their draws in batches of the batch kernel (LANES draws): 2 LANES draws are two batches,
    # and the second one is interrupted after the first has finished.
    real = ens_mod.run_mode_energies
    calls = []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(ens_mod, "run_mode_energies", interrupted)
    with pytest.raises(KeyboardInterrupt):
        cache.cached_ensemble(Setting(n=16, percent=5.0), draws=2 * LANES, seed=0, workers=2, progress=False)
    assert len(calls) == 2
    assert _files(isolated) == []


def test_an_unreadable_entry_is_recomputed_not_trusted(isolated, monkeypatch):
    """Another user's 0600 entry cannot be read: it is recomputed (and replaced), not an error."""
    store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.ones(2)})
    real_load = np.load

    def denied(path, *a, **k):
        if str(path).startswith(str(isolated)):
            raise PermissionError(13, "Permission denied (injected)", str(path))
        return real_load(path, *a, **k)

    monkeypatch.setattr(np, "load", denied)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.full(2, 4.0)})
    np.testing.assert_array_equal(out["x"], np.full(2, 4.0))
