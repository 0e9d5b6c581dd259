"""The committed runs of chapter 08 (``data/fidelity.nc``, :func:`fpulib.studies.fidelity.runs_dataset`).

They are what the engine computes now, bit for bit: the book's build recomputes the splitting schemes
and DOP853 (:data:`~fpulib.studies.fidelity.BUILD_RECHECK`), and this file recomputes RK45 and LSODA.
:func:`~fpulib.studies.fidelity.cached_run` reads a committed run only where this process would compute
the same one (its libraries and BLAS kernels), and computes it otherwise; a damaged file is refused
naming the path, and a flipped bit is found by the recheck, naming the run and the sample.  The
command line refuses a bad ``--out`` before any work and writes nothing when interrupted.
"""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
import xarray as xr

import fpulib.studies.fidelity as FI
from fpulib.cli import main
from fpulib.scale.datasets import DatasetError, RecheckError

SMALL = {"n": 8, "length": 0.3}
SMALL_RUNS = ({"method": "bm6", "dt": 0.5}, {"method": "RK45", "rtol": 1e-3}, {"method": "LSODA", "rtol": 1e-6})


@pytest.fixture(scope="module")
def small_file(tmp_path_factory):
    """A dataset of three short runs of an 8-oscillator chain, written as the command writes one."""
    from fpulib.scale.datasets import write_netcdf

    path = tmp_path_factory.mktemp("fidelity") / "small.nc"
    return write_netcdf(FI.runs_dataset(SMALL_RUNS, **SMALL), path)


def _resolved(run: dict) -> tuple:
    method = run["method"]
    options = FI._options(method, run.get("dt", 0.5 if method in ("bm6", "yoshida4") else None), run.get("rtol"), None)
    return method, options.get("dt", math.nan), options.get("rtol", math.nan), options.get("atol", math.nan)


def test_committed_file_holds_every_run_of_the_chapter():
    ds = FI.load_runs()
    stored = {
        (str(m), *(float(ds[v].values[i]) for v in ("dt", "rtol", "atol"))) for i, m in enumerate(ds["method"].values)
    }
    wanted = {_resolved(r) for r in FI.chapter_runs()}
    as_text = lambda keys: {tuple(str(x) for x in k) for k in keys}  # noqa: E731 (NaN != NaN in tuples)
    assert as_text(stored) == as_text(wanted)
    assert (int(ds.attrs["n"]), float(ds.attrs["alpha"]), float(ds.attrs["length"])) == (FI.N, FI.ALPHA, FI.RUN_LENGTH)
    assert (ds["status"].values == 0).all() and (ds["n_valid"].values == ds.sizes["t"]).all()
    assert ds.attrs["machine"] and ds.attrs["git_hash"]


def test_the_chapter_reads_the_committed_runs_here():
    # the test suite pins the BLAS kernels as make does, so the committed runs are this process's runs
    for run in FI.chapter_runs():
        method, dt, rtol, atol = _resolved(run)
        options = {"dt": dt} if not math.isnan(dt) else {"rtol": rtol, "atol": atol}
        assert FI.committed_run(method, **options) is not None, run


@pytest.mark.long
def test_committed_rk45_and_lsoda_recomputed_bit_for_bit():
    # the two SciPy methods the build does not recheck (about 40 s): every sample of every array
    lines = FI.recheck_runs(({"method": "RK45", "rtol": 1e-3}, {"method": "LSODA", "rtol": 1e-6}))
    assert len(lines) == 2 and all("equal bit for bit" in line for line in lines), lines


def test_recheck_of_the_build_sample_passes_on_a_small_file(small_file):
    lines = FI.recheck_runs(SMALL_RUNS, path=small_file)
    with xr.open_dataset(small_file, engine="scipy") as ds:
        assert [line.split(":")[0] for line in lines] == [str(x) for x in ds["run"].values]


@pytest.mark.parametrize(("var", "index"), [("energies", (1, 7, 2)), ("h_error", (2, 5)), ("total", (0, 25))])
def test_recheck_names_a_flipped_bit(tmp_path, small_file, var, index):
    with xr.open_dataset(small_file, engine="scipy") as ds:
        ds = ds.load()
    a = ds[var].values.copy()
    a[index] = np.nextafter(a[index], np.inf)
    ds[var] = (ds[var].dims, a, ds[var].attrs)
    bad = tmp_path / "flipped.nc"
    ds.to_netcdf(bad, engine="scipy")
    run = SMALL_RUNS[index[0]]
    with pytest.raises(RecheckError) as info:
        FI.recheck_runs(SMALL_RUNS, path=bad)
    msg = str(info.value)
    assert str(bad) in msg and run["method"] in msg and var in msg and str(tuple(index[1:])) in msg, msg


@pytest.mark.slow
def test_cached_run_reads_the_file_and_computes_where_it_may_not(tmp_path, small_file, monkeypatch):
    with xr.open_dataset(small_file, engine="scipy") as ds:
        ds = ds.load()
    ds["seconds"] = ("run", np.full(ds.sizes["run"], 123.0), ds["seconds"].attrs)  # marks what was read
    marked = tmp_path / "marked.nc"
    ds.to_netcdf(marked, engine="scipy")
    monkeypatch.setattr(FI, "RUNS_FILE", marked)
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path / "cache"))
    read = FI.cached_run("RK45", rtol=1e-3, **SMALL)
    assert read.seconds == 123.0
    fresh = FI.cached_run("RK45", rtol=1e-3, committed=False, **SMALL)
    assert fresh.seconds != 123.0
    assert np.array_equal(read.energies.view(np.uint64), fresh.energies.view(np.uint64))
    # other BLAS kernels, another SciPy, another length, a run the file lacks: computed, not read
    real = FI._libraries()
    for key in ("blas_kernels", "scipy_version"):
        monkeypatch.setattr(FI, "_libraries", lambda key=key: {**real, key: "other"})
        assert FI.cached_run("RK45", rtol=1e-3, **SMALL).seconds != 123.0
        assert FI.recheck_runs(SMALL_RUNS, path=marked)[0].startswith("not rechecked: ")
    monkeypatch.setattr(FI, "_libraries", lambda: real)
    assert FI.cached_run("RK45", rtol=1e-3, n=8, length=0.31).seconds != 123.0
    assert FI.cached_run("RK45", rtol=1e-6, **SMALL).seconds != 123.0
    # no file at all: computed
    monkeypatch.setattr(FI, "RUNS_FILE", tmp_path / "none.nc")
    assert FI.cached_run("bm6", **SMALL).seconds != 123.0
    assert FI.recheck_runs(SMALL_RUNS)[0].startswith("not rechecked: there is no ")
    with pytest.raises(TypeError, match="committed"):
        FI.cached_run("bm6", committed="yes", **SMALL)


def _damaged(kind: str, src, tmp_path):
    p = tmp_path / f"{kind}.nc"
    if kind == "missing":
        return p
    if kind == "folder":
        p.mkdir()
        return p
    if kind == "empty":
        p.write_bytes(b"")
        return p
    if kind == "text":
        p.write_text("method,seconds\nRK45,8.5\n")
        return p
    if kind == "truncated":
        raw = src.read_bytes()
        p.write_bytes(raw[: len(raw) // 2])
        return p
    if kind == "foreign":
        xr.Dataset({"x": ("i", np.arange(3.0))}, attrs={"title": "other"}).to_netcdf(p, engine="scipy")
        return p
    with xr.open_dataset(src, engine="scipy") as ds:
        ds = ds.load()
    if kind == "no-energies":
        ds = ds.drop_vars("energies")
    elif kind == "no-blas":
        del ds.attrs["blas_kernels"]
    elif kind == "negative-energy":
        ds["energies"][1, 3, 0] = -1.0
    elif kind == "nan-energy":
        ds["energies"][0, 2, 1] = np.nan
    elif kind == "n_valid":
        ds["n_valid"][0] = ds.sizes["t"] + 1
    ds.to_netcdf(p, engine="scipy")
    return p


DAMAGE = {
    "missing": "does not exist",
    "folder": "not a file",
    "empty": "not a netCDF",
    "text": "not a netCDF",
    "truncated": "not a netCDF",
    "foreign": "variable",
    "no-energies": "'energies'",
    "no-blas": "'blas_kernels'",
    "negative-energy": "negative or non-finite",
    "nan-energy": "negative or non-finite",
    "n_valid": "n_valid",
}


@pytest.mark.parametrize("kind", list(DAMAGE))
def test_a_damaged_file_is_refused_naming_it(tmp_path, small_file, kind):
    p = _damaged(kind, small_file, tmp_path)
    with pytest.raises((DatasetError, FileNotFoundError)) as info:
        FI.load_runs(p)
    msg = str(info.value)
    assert str(p) in msg and DAMAGE[kind] in msg, msg
    if kind != "missing":  # the chapter never reads around a damaged file
        with pytest.raises(DatasetError):
            FI.committed_run("RK45", rtol=1e-3, atol=1e-6, path=p, **SMALL)
    assert "fidelity-data" in msg or kind == "folder", msg


BAD_RUNS = [
    ("empty", [], TypeError, "runs"),
    ("not-dicts", ["RK45"], TypeError, "runs"),
    ("no-method", [{"rtol": 1e-3}], ValueError, "method"),
    ("extra-key", [{"method": "RK45", "rtol": 1e-3, "steps": 5}], ValueError, "steps"),
    ("bad-method", [{"method": "euler"}], ValueError, "method"),
    ("rtol-for-scheme", [{"method": "bm6", "rtol": 1e-3}], ValueError, "rtol"),
    ("rtol-zero", [{"method": "RK45", "rtol": 0.0}], ValueError, "rtol"),
]


@pytest.mark.parametrize(("runs", "exc", "name"), [pytest.param(r, e, n, id=i) for i, r, e, n in BAD_RUNS])
def test_runs_dataset_refuses_bad_runs_before_any_work(monkeypatch, runs, exc, name):
    monkeypatch.setattr(FI, "run_solver", lambda *a, **k: pytest.fail("work started"))
    with pytest.raises(exc, match=name):
        FI.runs_dataset(runs, **SMALL)


@pytest.mark.parametrize(("kw", "name"), [({"n": 2}, "n"), ({"length": 0.0}, "length"), ({"alpha": 2.0}, "alpha")])
def test_runs_dataset_refuses_a_bad_chain_before_any_work(monkeypatch, kw, name):
    monkeypatch.setattr(FI, "run_solver", lambda *a, **k: pytest.fail("work started"))
    with pytest.raises(ValueError, match=name):
        FI.runs_dataset(SMALL_RUNS, **{**SMALL, **kw})


@pytest.mark.parametrize("which", ["under-a-file", "a-folder", "not-nc", "read-only"])
def test_cli_refuses_a_bad_out_before_any_work(tmp_path, capsys, monkeypatch, which):
    monkeypatch.setattr(FI, "run_solver", lambda *a, **k: pytest.fail("work started"))
    (tmp_path / "afile").write_text("x")
    (tmp_path / "folder.nc").mkdir()
    out, names = {
        "under-a-file": (tmp_path / "afile" / "f.nc", ["afile", "not a folder"]),
        "a-folder": (tmp_path / "folder.nc", ["folder.nc", "is a folder"]),
        "not-nc": (tmp_path / "f.txt", ["f.txt", ".nc"]),
        "read-only": ("/sys/fpulib-f.nc", ["/sys", "writ"]),
    }[which]
    code = main(["fidelity", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: ") and len(err.strip().splitlines()) == 1, err
    assert all(n.lower() in err.lower() for n in names), err


def _small_command(monkeypatch):
    # the command on the small chain: its runs, its recheck
    made = FI.runs_dataset
    monkeypatch.setattr(FI, "chapter_runs", lambda: SMALL_RUNS)
    monkeypatch.setattr(FI, "BUILD_RECHECK", SMALL_RUNS)
    monkeypatch.setattr(FI, "runs_dataset", lambda progress=None: made(SMALL_RUNS, progress=progress, **SMALL))


def test_cli_interrupted_writes_nothing_and_keeps_the_old_file(tmp_path, capsys, monkeypatch, small_file):
    out = tmp_path / "fidelity.nc"
    shutil.copy(small_file, out)
    before = out.read_bytes()
    real = FI.run_solver
    calls = []

    def second_is_interrupted(*a, **k):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(FI, "run_solver", second_is_interrupted)
    _small_command(monkeypatch)
    code = main(["fidelity", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 130 and "interrupted: nothing written" in err and str(out) in err, err
    assert out.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["fidelity.nc"]


@pytest.mark.slow
def test_cli_writes_a_file_the_chapter_reads(tmp_path, capsys, monkeypatch):
    out = tmp_path / "fidelity.nc"
    _small_command(monkeypatch)
    assert main(["fidelity", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.count("equal bit for bit") == len(SMALL_RUNS) and f"wrote {out}" in text
    run = FI.committed_run("LSODA", rtol=1e-6, atol=1e-8, path=out, **SMALL)
    assert run is not None and int(run["status"]) == 0
