"""The book build's rechecks of the committed datasets, here and across the instruction-set line.

* The four kinds of recheck the build runs (chapter 08's runs, chapter 09's design chart, a sweep export,
  chapter 10's two recovery datasets) pass in the unit tier, so ``make unit`` fails before the book does.
* They pass again in a child on the other side of the line (``tests/crossing.py``: AVX-512 masked off on
  an AVX-512 CPU, AVX2 masked off on an AVX2 one), where the files' fingerprints are not the child's and
  the comparison is the rounding bound: every CI run crosses at least one boundary.
* A change of 1e-9 injected into a committed value is refused by both kinds of comparison.
* One chapter computation (a run of chapter 08, an ensemble of chapter 02) agrees across the line to
  the stated bound, and a results cache shared across it holds one entry per side.
"""

import dataclasses
import json

import numpy as np
import pytest
import xarray as xr
from crossing import build_rechecks, other_side, run_child

import fpulib.scale.cluster as SC
import fpulib.scale.exports as SX
from fpulib.ensembles import numerics
from fpulib.scale.datasets import Comparison, RecheckError
from fpulib.studies import design, fidelity, recovery

#: A fingerprint that is not this process's: what a file made on an AVX-512 CPU records here (or an AVX2 one).
_SIMD = numerics.fingerprint().numpy_simd
OTHER = dataclasses.replace(
    numerics.fingerprint(), numpy_simd="X86_V3" if "X86_V4" in _SIMD else f"{_SIMD} X86_V4 AVX512_ICL".strip()
)


def _stamped(ds, made):
    """A copy of ``ds`` recording the numerics fingerprint ``made``."""
    out = ds.copy(deep=True)
    out.attrs.update(made.attrs())
    return out


# --------------------------------------------------------------------------- the comparison itself


def test_numerics_fingerprint_round_trips_and_names_what_differs():
    here = numerics.fingerprint()
    assert numerics.Numerics.from_attrs(here.attrs()) == here
    assert numerics.Numerics.from_attrs({}) is None
    assert numerics.Numerics.from_attrs({numerics.ATTRIBUTE: "{not json"}) is None
    assert here.differences(OTHER) == {"numpy_simd": (here.numpy_simd, OTHER.numpy_simd)}
    assert "blas_kernels=" not in " ".join(here.parts(blas=False)) and "blas_kernels=" in " ".join(here.parts())
    # NumPy's dispatch as NumPy reports it (np.show_runtime's "found")
    from numpy._core import _multiarray_umath as umath

    assert here.numpy_simd.split() == [t for t in umath.__cpu_dispatch__ if umath.__cpu_features__[t]]


def test_the_bound_is_eight_ulps_per_site_of_the_scale():
    eps = np.finfo(float).eps
    assert numerics.rounding_bound(64) == 8 * 64 * eps
    assert numerics.rounding_bound(64, scale=-3.0) == 3 * 8 * 64 * eps


def test_exact_and_bounded_comparisons_refuse_what_they_must():
    x = 0.7234
    ulp = np.nextafter(x, 1) - x
    exact = Comparison(numerics.fingerprint())
    bounded = Comparison(OTHER)
    assert exact.exact and not bounded.exact and exact.kind == "equal bit for bit"
    exact.value("cell", "R", x, x)
    with pytest.raises(RecheckError, match="not bit for bit"):
        exact.value("cell", "R", x, x + ulp, n=64)
    bounded.value("cell", "R", x, x + 3 * ulp, n=64)  # a few ulp: within 8·64·ε
    assert bounded.differing == 1 and "0 of 1 values bit for bit" in bounded.kind
    for bad in (x + 1e-9, float("nan")):
        with pytest.raises(RecheckError, match="rounding bound"):
            bounded.value("cell", "R", x, bad, n=64)
    with pytest.raises(RecheckError):  # discrete values must be equal in both kinds
        bounded.value("cell", "class_code", 2, 1)
    with pytest.raises(RecheckError):
        bounded.value("cell", "t_peak", 100.0, 100.0 + 1e-12)  # n=None: a time on the sample grid
    assert "made with other numerics: numpy_simd" in bounded.kind
    assert "records no numerics fingerprint" in Comparison(None).kind


# --------------------------------------------------------------------------- the build's rechecks, here


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_the_build_rechecks_pass_here():
    lines = build_rechecks()
    assert len(lines["fidelity"]) == len(fidelity.BUILD_RECHECK)
    assert all(" samples equal " in line for line in lines["fidelity"])
    kinds = {name: Comparison.of(ds.attrs) for name, ds in _committed().items()}
    for name in ("fidelity", "recovery", "scan"):  # each line says which kind of comparison held
        expected = "equal bit for bit" if kinds[name].exact else "equal within"
        assert all(expected in line for line in lines[name]), lines[name]
    assert lines["design"] and lines["recovery"] and lines["scan"]


def _committed():
    return {
        "fidelity": fidelity.load_runs(),
        "design": design.load_committed(128),
        "recovery": recovery.load_dataset(),
        "scan": recovery.load_dataset(scan=True),
    }


def test_the_remade_fidelity_runs_record_the_fingerprint_they_were_made_with():
    made = numerics.Numerics.from_attrs(fidelity.load_runs().attrs)
    assert made is not None and made.machine and made.numba_isa in ("avx512f", "avx2", "other")


# --------------------------------------------------------------------------- injected differences


def _inject(ds, var, index, delta=1e-9):
    out = ds.copy(deep=True)
    values = out[var].values.copy()
    values[index] += delta
    out[var] = (out[var].dims, values)
    return out


@pytest.mark.parametrize("made", ["exact", "bounded"])
@pytest.mark.parametrize("var", ["h_error", "energies"])
def test_a_1e9_change_in_chapter_08s_runs_fails_both_kinds(tmp_path, made, var):
    ds = fidelity.load_runs()
    run = [{"method": "bm6", "dt": 1.0}]
    i = int(np.flatnonzero((ds["method"].values.astype(str) == "bm6") & (ds["dt"].values == 1.0))[0])
    fingerprint = numerics.fingerprint() if made == "exact" else OTHER
    clean = tmp_path / "clean.nc"
    _stamped(ds, fingerprint).to_netcdf(clean, engine="scipy")
    line = fidelity.recheck_runs(run, path=clean)[0]
    assert ("equal bit for bit" in line) == (made == "exact")
    bad = tmp_path / "bad.nc"
    _stamped(_inject(ds, var, (i, 100, 0) if var == "energies" else (i, 100)), fingerprint).to_netcdf(
        bad, engine="scipy"
    )
    with pytest.raises(RecheckError, match=var):
        fidelity.recheck_runs(run, path=bad)


@pytest.mark.slow
@pytest.mark.parametrize("made", ["exact", "bounded"])
def test_a_1e9_change_in_the_design_chart_fails_both_kinds(tmp_path, made):
    """Chapter 09's recheck reads the committed file (config and export) from a folder."""
    import shutil

    config, path = design.committed_paths(128)
    shutil.copy(config, tmp_path / config.name)
    ds = xr.load_dataset(path, engine="scipy")
    fingerprint = numerics.fingerprint() if made == "exact" else OTHER
    bad = ds.copy(deep=True)  # every R that is a number moved by 1e-9 (inside [0, 1], so the file loads)
    bad["R"] = (ds["R"].dims, np.where(ds["R"].values > 1e-6, ds["R"].values - 1e-9, ds["R"].values))
    _stamped(bad, fingerprint).to_netcdf(tmp_path / path.name, engine="scipy")
    with pytest.raises(RecheckError, match="R recomputed"):
        design.recheck_committed(data_dir=tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("made", ["exact", "bounded"])
def test_a_1e9_change_in_a_sweep_export_fails_both_kinds(made):
    ds = design.load_committed(128)
    fingerprint = numerics.fingerprint() if made == "exact" else OTHER
    check = Comparison(fingerprint)
    SX.recheck(_stamped(ds, fingerprint), sample=1, seed=3, comparison=check)  # clean: passes
    assert check.exact == (made == "exact")
    finite = np.isfinite(ds["depth"].values)
    bad = ds.copy(deep=True)
    bad["depth"] = (ds["depth"].dims, np.where(finite, ds["depth"].values - 1e-9, ds["depth"].values))
    with pytest.raises(RecheckError, match="depth recomputed"):
        SX.recheck(_stamped(bad, fingerprint), sample=1, seed=3)


@pytest.mark.slow
@pytest.mark.parametrize("made", ["exact", "bounded"])
def test_a_1e9_change_in_a_recovery_dataset_fails_both_kinds(made):
    ds = recovery.load_dataset()
    fingerprint = numerics.fingerprint() if made == "exact" else OTHER
    picks = [(0, 0, 0)]  # Eq. 2 both, the first tolerance, bag 0, at N = 32
    lines = recovery.recheck(_stamped(ds, fingerprint), picks=picks)
    assert ("equal bit for bit" in lines[0]) == (made == "exact")
    computed = ds["class_code"].values >= 0
    bad = ds.copy(deep=True)
    bad["leak"] = (ds["leak"].dims, np.where(computed, ds["leak"].values + 1e-9, ds["leak"].values))
    with pytest.raises(RecheckError, match="leak recomputed"):
        recovery.recheck(_stamped(bad, fingerprint), picks=picks)


# --------------------------------------------------------------------------- across the line


@pytest.fixture(scope="module")
def other(tmp_path_factory):
    found = other_side(tmp_path_factory.mktemp("other"))
    if found is None:
        pytest.skip("NumPy dispatches to no SIMD target here: there is no other side to emulate")
    return found


@pytest.mark.long
@pytest.mark.timeout(1200)
def test_the_build_rechecks_pass_on_the_other_side_of_the_line(other):
    env, what = other
    lines = run_child("import json; from crossing import build_rechecks; print(json.dumps(build_rechecks()))", env)
    child = numerics.Numerics.from_attrs({numerics.ATTRIBUTE: lines["numerics"][0]})
    assert child is not None and child != numerics.fingerprint(), what
    for name, ds in _committed().items():
        if name == "design":
            continue
        # exact where the file was made on the child's fingerprint (an AVX2 file in an AVX-512 CPU's child)
        check = Comparison(numerics.Numerics.from_attrs(ds.attrs), child)
        expected = "equal bit for bit" if check.exact else "equal within"
        assert all(expected in line for line in lines[name]), (what, lines[name])
    assert all(" samples equal " in line for line in lines["fidelity"]), lines["fidelity"]
    assert len(lines["design"]) == design.RECHECK_DRAWS * len(design.RECHECK_SIZES)


_CHAPTER_RUNS = """
import json
import numpy as np
from fpulib.ensembles.cache import cached_ensemble
from fpulib.ensembles.ensemble import Setting
from fpulib.ensembles.numerics import fingerprint
from fpulib.studies.fidelity import cached_run
run = cached_run("bm6", dt=1.0, committed=False)
ens = cached_ensemble(Setting(n=16, percent=5.0), draws=8, seed=3, workers=1, progress=False)
np.savez({out!r}, energies=run.energies, h_error=run.h_error, R=ens.R)
print(json.dumps(fingerprint().attrs()))
"""


@pytest.mark.slow
@pytest.mark.timeout(1200)
def test_a_chapter_computation_agrees_across_the_line_and_the_cache_keeps_both(other, tmp_path, monkeypatch):
    from fpulib.ensembles.cache import cached_ensemble
    from fpulib.ensembles.ensemble import Setting

    env, what = other
    cache = tmp_path / "shared-cache"  # one results cache, as on a home folder shared by two machines
    monkeypatch.setenv("FPULIB_CACHE_DIR", str(cache))
    here_run = fidelity.cached_run("bm6", dt=1.0, committed=False)
    here_ens = cached_ensemble(Setting(n=16, percent=5.0), draws=8, seed=3, workers=1, progress=False)
    theirs = tmp_path / "there.npz"
    there = numerics.Numerics.from_attrs(
        run_child(_CHAPTER_RUNS.format(out=str(theirs)), {**env, "FPULIB_CACHE_DIR": str(cache)})
    )
    assert there is not None and there != numerics.fingerprint(), what
    # the cache holds one entry of each computation per side: the child computed its own
    assert len(list(cache.glob("solver_fidelity-*.npz"))) == 2
    assert len(list(cache.glob("ensemble-*.npz"))) == 2
    b = np.load(theirs)
    check = Comparison(there)
    e0 = float(here_run.total[0])
    check.array("bm6 dt 1", "energies", b["energies"], here_run.energies, n=fidelity.N, scale=e0)
    check.array("bm6 dt 1", "h_error", b["h_error"], here_run.h_error, n=fidelity.N)
    check.array("ensemble N = 16", "R", b["R"], here_ens.R, n=16)
    assert check.compared > 0


def test_sweep_workers_of_two_fingerprints_are_refused():
    class Client:
        def run(self, fn):
            return {"tcp://a": json.dumps({"numpy_simd": "X86_V3"}), "tcp://b": json.dumps({"numpy_simd": ""})}

    with pytest.raises(ValueError, match="2 different numerics fingerprints"):
        SC.workers_numerics(Client())


def test_the_appendix_and_readme_state_the_bound_the_code_uses():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    appendix = (root / "book" / "appendix_computing.md").read_text(encoding="utf-8")
    readme = (root / "README.md").read_text(encoding="utf-8")
    assert f"${numerics.ULPS_PER_SITE} N \\varepsilon$" in appendix
    assert f"{numerics.ULPS_PER_SITE}·N·ε" in readme and "python -m fpulib numerics" in readme


def test_the_command_line_names_the_fingerprint_and_each_files_recheck(capsys):
    from fpulib.cli import main
    from fpulib.scale.datasets import DATA_DIR

    assert main(["numerics"]) == 0
    out = capsys.readouterr().out
    assert str(numerics.fingerprint()) in out
    for path in DATA_DIR.glob("*.nc"):
        line = next(line for line in out.splitlines() if line.startswith(path.name))
        assert "rechecked: equal bit for bit" in line or "rechecked: equal within" in line
    exact = Comparison.of(fidelity.load_runs().attrs).exact  # on the fingerprint the file was made with
    assert ("fidelity.nc       rechecked: equal bit for bit" in out) == exact
