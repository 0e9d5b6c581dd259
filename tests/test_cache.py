"""fpulib.ensembles.cache: hit, miss on other params, typed keys, corrupt entries, the engine fingerprint, bad input.

Faults injected into the folder and the write (umask, read-only, interrupts) are in test_cache_faults.py.
"""

import dataclasses
import platform
import shutil

import numpy as np
import pytest

from fpulib.ensembles import cache, numerics, store
from fpulib.ensembles.ensemble import Setting


@pytest.fixture
def isolated(tmp_path, monkeypatch):
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path))
    return tmp_path


def test_second_call_reads_the_entry_instead_of_computing(isolated):
    calls = []

    def compute():
        calls.append(1)
        return {"x": np.arange(5.0), "label": np.array(["a", "bb"])}

    first = store.cached_arrays("demo", {"n": 5}, compute)
    second = store.cached_arrays("demo", {"n": 5}, compute)
    assert len(calls) == 1
    np.testing.assert_array_equal(first["x"], second["x"])
    assert list(second["label"]) == ["a", "bb"]
    store.cached_arrays("demo", {"n": 6}, compute)  # other params: other entry
    assert len(calls) == 2
    store.cached_arrays("demo", {"n": 5}, compute, modules=("ensembles/analysis.py",))  # its code is part of the key
    assert len(calls) == 3


def test_a_corrupt_entry_is_recomputed_and_replaced(isolated):
    store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.ones(3)})
    (entry,) = isolated.glob("demo-*.npz")
    entry.write_bytes(b"not a zip file")
    fixed = store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.full(3, 2.0)})
    np.testing.assert_array_equal(fixed["x"], np.full(3, 2.0))
    again = store.cached_arrays("demo", {"n": 1}, lambda: {"x": np.zeros(3)})
    np.testing.assert_array_equal(again["x"], np.full(3, 2.0))  # the replacement is trusted


def test_a_stale_key_inside_the_file_is_not_trusted(isolated):
    store.cached_arrays("demo", {"n": 2}, lambda: {"x": np.ones(2)})
    (entry,) = isolated.glob("demo-*.npz")
    np.savez(entry, __key__=np.array("0" * 64), x=np.zeros(2))  # same file name, another key
    out = store.cached_arrays("demo", {"n": 2}, lambda: {"x": np.full(2, 7.0)})
    np.testing.assert_array_equal(out["x"], np.full(2, 7.0))


@pytest.mark.parametrize(
    ("name", "params", "result", "modules", "match"),
    [
        ("bad name", {}, {"x": np.ones(1)}, (), "name"),
        ("demo", {}, [1, 2], (), "dict"),
        ("demo", {}, {"x": np.array([object()])}, (), "object"),
        ("demo", {}, {"x": np.ones(1)}, ("../README.md",), "modules"),
    ],
)
def test_bad_input_is_refused(isolated, name, params, result, modules, match):
    with pytest.raises(ValueError, match=match):
        store.cached_arrays(name, params, lambda: result, modules=modules)


def _counted(calls, value):
    def compute():
        calls.append(1)
        return {"x": np.asarray(value)}

    return compute


@pytest.mark.parametrize(
    ("a", "b"),
    [
        ({1: "x"}, {"1": "x"}),  # key type
        ((1, 2), [1, 2]),  # tuple vs list
        ({"v": (1, 2)}, {"v": [1, 2]}),
        (1, 1.0),  # int vs float
        (1, True),  # int vs bool
        (0.0, -0.0),
        (None, "None"),
        (np.arange(3), np.arange(3.0)),  # array dtype
        (np.zeros((2, 3)), np.zeros((3, 2))),  # array shape
        (np.array([1.0, 2.0]), np.array([1.0, 2.5])),  # array bytes
    ],
)
def test_params_that_differ_in_type_or_value_are_different_entries(isolated, a, b):
    calls = []
    first = store.cached_arrays("demo", {"p": a}, _counted(calls, 1.0))
    second = store.cached_arrays("demo", {"p": b}, _counted(calls, 2.0))
    assert len(calls) == 2, "the second computation never ran: its params collided with the first's"
    assert first["x"] == 1.0 and second["x"] == 2.0
    assert store.canonical_params(a) != store.canonical_params(b)


@pytest.mark.parametrize(
    ("a", "b"),
    [
        ({"a": 1, "b": 2}, {"b": 2, "a": 1}),  # dict order does not matter
        ({"n": np.int64(4), "x": np.float64(0.5)}, {"n": 4, "x": 0.5}),  # NumPy scalars are their values
        ({2: "x", "2": "y"}, {"2": "y", 2: "x"}),
        (np.arange(6).reshape(2, 3)[:, ::2], np.array([[0, 2], [3, 5]])),  # a view encodes as its values
    ],
)
def test_equal_params_share_one_entry(isolated, a, b):
    calls = []
    store.cached_arrays("demo", {"p": a}, _counted(calls, 1.0))
    out = store.cached_arrays("demo", {"p": b}, _counted(calls, 2.0))
    assert len(calls) == 1 and out["x"] == 1.0


@pytest.mark.parametrize(
    ("params", "where"),
    [
        ({"f": object()}, "params['f']"),
        ({"a": [1, {"b": {1, 2}}]}, "params['a'][1]['b']"),
        ({(1, object()): 2}, "params key"),
        ({"arr": np.array([None])}, "params['arr']"),
        (Setting(), "params"),
    ],
)
def test_unencodable_params_are_refused_with_their_path(isolated, params, where):
    ran = []
    with pytest.raises(TypeError, match="params") as info:
        store.cached_arrays("demo", params, lambda: ran.append(1) or {"x": np.ones(1)})
    assert where in str(info.value)
    assert not ran and not list(isolated.iterdir())


def _copy_package(tmp_path):
    root = tmp_path / "fpulib"
    src = store.PACKAGE_ROOT
    shutil.copytree(src, root, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return root


def _kernels_in_fresh_process(coretype):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    if coretype is not None:
        env["OPENBLAS_CORETYPE"] = coretype
    code = "from fpulib.ensembles.store import blas_kernels; print(blas_kernels())"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120, check=True)
    return out.stdout.strip()


@pytest.mark.slow
def test_blas_kernels_names_openblas_own_choice():
    assert _kernels_in_fresh_process(None) not in ("", "auto")  # asked of OpenBLAS, not of the environment


@pytest.mark.slow
@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86-64 kernel names")
def test_blas_kernels_asks_openblas_which_kernels_it_runs():
    """The set OpenBLAS loaded with, named by OpenBLAS: a pin when NumPy loads is what counts."""
    assert _kernels_in_fresh_process("Haswell") == "Haswell"
    assert _kernels_in_fresh_process("Nehalem") == "Nehalem"  # SSE4.2 kernels, which any x86-64-v2 runs


def _fake_kernels(monkeypatch, name):
    """This process's numerics fingerprint as if OpenBLAS ran the kernel set ``name``."""
    fake = dataclasses.replace(numerics.fingerprint(), blas_kernels=name)
    monkeypatch.setattr(numerics, "fingerprint", lambda: fake)
    monkeypatch.setattr(store, "blas_kernels", lambda: name)


def test_only_entries_computed_through_blas_follow_the_blas_kernels(tmp_path, monkeypatch):
    """An entry made with other BLAS kernels is not read when it went through BLAS (SciPy's loose runs
    differ with them: blas_kernels); a numba-kernel entry (blas=False) and a splitting-scheme ensemble
    are read whatever the kernels."""
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path))
    calls = []

    def compute():
        calls.append(1)
        return {"x": np.arange(3.0)}

    _fake_kernels(monkeypatch, "Haswell")
    store.cached_arrays("through_blas", {"a": 1}, compute)
    store.cached_arrays("numba_only", {"a": 1}, compute, blas=False)
    assert len(calls) == 2
    haswell = cache.ensemble_key(Setting(n=8), 4, 0)
    scipy_haswell = cache.ensemble_key(Setting(n=8), 4, 0, method="DOP853", sample_every=1.0)
    _fake_kernels(monkeypatch, "SkylakeX")
    store.cached_arrays("numba_only", {"a": 1}, compute, blas=False)
    assert len(calls) == 2  # read
    store.cached_arrays("through_blas", {"a": 1}, compute)
    assert len(calls) == 3  # recomputed under the other kernels
    assert cache.ensemble_key(Setting(n=8), 4, 0) == haswell  # bm6: numba kernels
    assert cache.ensemble_key(Setting(n=8), 4, 0, method="DOP853", sample_every=1.0) != scipy_haswell
    with pytest.raises(TypeError, match="blas must be True or False"):
        store.cached_arrays("numba_only", {"a": 1}, compute, blas=1)


def test_the_fingerprint_does_not_follow_the_blas_kernels(tmp_path, monkeypatch):
    root = _copy_package(tmp_path)
    _fake_kernels(monkeypatch, "Haswell")
    haswell = store.package_fingerprint(root)
    _fake_kernels(monkeypatch, "SkylakeX")
    assert store.package_fingerprint(root) == haswell


def test_the_fingerprint_follows_every_engine_module_and_ignores_presentation(tmp_path):
    """The fingerprint covers the modules the engine imports (tests/test_fingerprint.py: which edits keep it)."""
    root = _copy_package(tmp_path)
    base = store.package_fingerprint(root)
    assert store.package_fingerprint(root) == base  # deterministic
    files = store.engine_files(root)
    engine = {
        "ensembles/ensemble.py",
        "ensembles/recurrence.py",
        "ensembles/stats.py",
        "engine/models.py",
        "engine/forces.py",
        "engine/integrators/splitting.py",
    }
    assert files == sorted(files) and engine <= set(files)
    assert not [f for f in files if f.startswith("viz/")]
    assert {"plot.py", "widgets.py", "static_slider.py", "book.py"} <= {p.name for p in (root / "viz").glob("*.py")}

    (root / "viz" / "plot.py").write_text("# a figure tweak\n", encoding="utf-8")  # presentation: same key
    (root / "viz" / "figures.py").write_text("X = 1\n", encoding="utf-8")  # a new presentation module
    (root / "new_engine.py").write_text("X = 1\n", encoding="utf-8")  # a module the engine does not import
    assert store.package_fingerprint(root) == base

    with (root / "ensembles/stats.py").open("a", encoding="utf-8") as f:  # once the engine imports it: new key
        f.write("\nfrom .. import new_engine  # noqa\n")
    with_new = store.package_fingerprint(root)
    assert with_new != base
    (root / "engine" / "integrators" / "extra.py").write_text("X = 1\n", encoding="utf-8")  # also in a subpackage
    with (root / "engine" / "integrators" / "raw.py").open("a", encoding="utf-8") as f:
        f.write("\n\ndef _f():\n    from . import extra\n\n    return extra\n")
    assert store.package_fingerprint(root) != with_new


def test_the_installed_fingerprint_is_that_of_the_package_folder():
    assert store.source_fingerprint() == store.package_fingerprint(store.PACKAGE_ROOT)


def test_cached_ensemble_accepts_numpy_scalars_and_shares_the_entry(isolated, monkeypatch):
    small = Setting(n=np.int64(16), percent=np.float64(5.0))
    first = cache.cached_ensemble(small, draws=np.int64(2), seed=np.int64(1), keep_modes=np.int64(2), progress=False)
    calls = []
    real = cache.ensemble
    monkeypatch.setattr(cache, "ensemble", lambda *a, **k: calls.append(1) or real(*a, **k))
    again = cache.cached_ensemble(Setting(n=16, percent=5.0), draws=2, seed=1, keep_modes=2, workers=1, progress=False)
    assert not calls, "the same ensemble with plain ints missed the entry written with NumPy scalars"
    np.testing.assert_array_equal(again.energies, first.energies)
    explicit = cache.cached_ensemble(  # the defaults written out: the same key
        Setting(n=16, percent=5.0), draws=2, seed=1, keep_modes=2, window=0.25, method="bm6", progress=False
    )
    assert not calls and np.array_equal(explicit.R, first.R)


def test_cached_ensemble_never_returns_another_entrys_result(isolated):
    small = Setting(n=16, percent=5.0)
    mine = cache.cached_ensemble(small, draws=2, seed=1, progress=False)
    (mine_path,) = isolated.glob("ensemble-*.npz")
    other = cache.cached_ensemble(small, draws=2, seed=2, progress=False)
    (other_path,) = set(isolated.glob("ensemble-*.npz")) - {mine_path}
    shutil.copyfile(other_path, mine_path)  # a file swapped in under my name
    again = cache.cached_ensemble(small, draws=2, seed=1, progress=False)
    np.testing.assert_array_equal(again.linear, mine.linear)
    assert not np.array_equal(again.linear, other.linear)


def test_cached_ensemble_refuses_bad_options_before_any_work(isolated, monkeypatch):
    monkeypatch.setattr(cache, "ensemble", lambda *a, **k: pytest.fail("ensemble ran"))
    with pytest.raises(TypeError, match="colour"):
        cache.cached_ensemble(Setting(n=16), draws=2, colour="red")
    with pytest.raises(ValueError, match="draws"):
        cache.cached_ensemble(Setting(n=16), draws=0)
    assert not list(isolated.iterdir())


@pytest.mark.parametrize("field, value", [("numpy_simd", "X86_V3 X86_V4 AVX512_ICL"), ("numba_isa", "avx512f")])
def test_every_entry_follows_the_numerics_fingerprint(monkeypatch, field, value):
    """NumPy's SIMD dispatch and numba's target are in every key, through BLAS or not: a cache shared by two
    kinds of CPU never hands one's bits to the other (fpulib.ensembles.numerics)."""
    here = numerics.fingerprint()
    keys = (
        lambda: cache.ensemble_key(Setting(n=8), 4, 0),
        lambda: cache.ensemble_key(Setting(n=8), 4, 0, method="DOP853", sample_every=1.0),
        lambda: store.arrays_key("numba_only", {"a": 1}, blas=False),
        lambda: store.arrays_key("through_blas", {"a": 1}),
    )
    before = [k() for k in keys]
    other = dataclasses.replace(here, **{field: value if getattr(here, field) != value else "other"})
    monkeypatch.setattr(numerics, "fingerprint", lambda: other)
    after = [k() for k in keys]
    assert all(a != b for a, b in zip(before, after, strict=True))
