"""The committed design-chart datasets: export of a sweep store, the build-time recheck, loading into the grid.

Everything runs on a tiny real sweep (N = 8, 2 tolerances x 2 couplings x 4 draws) on an in-process
LocalCluster; the checks compare with ensemble() and with a store read back, bit for bit.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import xarray as xr

pytest.importorskip("distributed")
from distributed import Client, LocalCluster

import fpulib.scale.cluster as SC
import fpulib.scale.exports as SX
import fpulib.scale.grid as SG
import fpulib.scale.sweep as S
import fpulib.studies.design as D
from fpulib.cli import main
from fpulib.ensembles.ensemble import ensemble
from fpulib.ensembles.recurrence import homogeneous_return, recurrence_time

CONFIG = "grid:\n  n: 8\n  percent: [1.0, 20.0]\n  terms: both\n  coupling: [symmetric, asymmetric]\ndraws: 4\nseed: 3\nspan: 1.3\n"
DRAWS, SEED, SPAN = 4, 3, 1.3


@pytest.fixture(scope="module")
def client():
    with (
        LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl,
        Client(cl) as c,
    ):
        yield c


@pytest.fixture(scope="module")
def made(tmp_path_factory, client):
    """A config, its finished store and its export in one folder (named as a committed size: design_8.*)."""
    folder = tmp_path_factory.mktemp("data")
    (folder / "design_8.yaml").write_text(CONFIG)
    grid = {"n": 8, "percent": [1.0, 20.0], "terms": "both", "coupling": ["symmetric", "asymmetric"]}
    store = folder / "design_8.zarr"
    S.sweep(grid, DRAWS, SEED, span=SPAN, client=client, store=store, progress=False)
    out = folder / "design_8.nc"
    assert main(["export", str(store), str(out)]) == 0
    return folder, store, out


@pytest.mark.slow
def test_export_keeps_every_per_draw_scalar_bit_for_bit(made):
    _, store, out = made
    ds, full = SX.open_export(out), SX.open_sweep(store)
    assert set(ds.data_vars) == {*SX.EXPORT_DRAW_VARS, "t_recurrence", "ideal_return", "class"}  # class: decoded
    on_disk = xr.load_dataset(out, engine="scipy")  # the file holds codes only (one label encoding)
    assert set(on_disk.data_vars) == {*SX.EXPORT_DRAW_VARS, "t_recurrence", "ideal_return"}
    assert on_disk["class_code"].dtype == np.int8 and on_disk.attrs["Conventions"].startswith("CF-")
    assert ds["R"].dims == ("percent", "coupling", "draw") and ds.sizes["draw"] == DRAWS
    for name in ("R", "t_peak", "depth", "t_stop", "t_recurrence"):
        assert ds[name].values.tobytes() == full[name].values.tobytes(), name
    assert (ds["class"].values == full["class"].values).all()
    assert (ds["diverged"].values == full["diverged"].values).all()
    for _, s in SG.SweepGrid(json.loads(ds.attrs["fpulib_sweep"])["args"]["grid"]).settings():
        cell = ds.sel(percent=s.percent, coupling=s.coupling)
        ref = ensemble(s, DRAWS, SEED, t_end=SPAN * s.recurrence_time(), workers=1, progress=False)
        assert cell["R"].values.tobytes() == ref.R.tobytes()
        assert list(cell["class"].values) == list(ref.labels)
        assert float(cell["ideal_return"]) == homogeneous_return(8)
        assert float(cell["t_recurrence"]) == recurrence_time(8)
    for key in ("fpulib_version", "git_hash", "engine_fingerprint", "master_seed", "span", "method", "dt", "window"):
        assert key in ds.attrs
    assert ds.attrs["complete"] == 1 and ds.attrs["span"] == SPAN and ds.attrs["master_seed"] == SEED
    assert os.path.getsize(out) < 100_000


@pytest.mark.slow
def test_recheck_passes_and_a_corrupted_value_raises_naming_cell_and_draw(made, tmp_path):
    _, _, out = made
    ds = SX.open_export(out)
    checked = SX.recheck(ds, sample=3, seed=0)
    assert len(checked) == 3 and len(set(checked)) == 3
    everything = SX.recheck(ds, sample=16, seed=1)
    assert {(s.percent, s.coupling, d) for s, d in everything} == {
        (p, c, d) for p in (1.0, 20.0) for c in ("symmetric", "asymmetric") for d in range(DRAWS)
    }
    for var, change in (
        ("R", lambda v: np.nextafter(v, np.inf)),  # one ulp
        ("t_stop", lambda v: v * (1 + 1e-15)),
        ("class_code", lambda v: 2 if v != 2 else 1),  # another class ("broken" or "weak")
    ):
        bad = ds.copy(deep=True)
        arr = bad[var].values.copy()
        arr[1, 0, 2] = change(arr[1, 0, 2])
        bad[var] = (bad[var].dims, arr)
        path = tmp_path / f"bad_{var}.nc"
        bad.to_netcdf(path, engine="scipy")
        with pytest.raises(SX.RecheckError, match=rf"percent=20\.0.*coupling='symmetric'.*draw 2: {var} recomputed"):
            SX.recheck(SX.open_export(path), sample=16, seed=0)


@pytest.mark.slow
def test_recheck_picks_only_the_sizes_asked_and_refuses_bad_input(made):
    ds = SX.open_export(made[2])
    assert SX.recheck(ds, sample=0, sizes=[8]) == []
    with pytest.raises(ValueError, match=r"sample must be <= 0"):
        SX.recheck(ds, sample=1, sizes=[256])
    with pytest.raises(ValueError, match="sample must be >= 0"):
        SX.recheck(ds, sample=-1)


@pytest.mark.slow
def test_incomplete_store_refused_unless_asked_and_missing_draws_are_not_recurrences(client, tmp_path, monkeypatch):
    """A sweep stopped after 1 of 4 tasks: unwritten draws read as class '' (not zarr's fill 0 = 'recurrence')."""
    real, calls = S.write_region, {"n": 0}

    def failing(*a, **kw):
        if calls["n"] == 1:
            raise RuntimeError("injected")
        calls["n"] += 1
        return real(*a, **kw)

    monkeypatch.setattr(S, "write_region", failing)
    store = tmp_path / "p.zarr"
    with pytest.raises(RuntimeError, match="injected"):
        S.sweep({"n": 8, "percent": [1.0, 2.0]}, 4, 0, batch=2, client=client, store=store, progress=False)
    part = SX.open_sweep(store)
    present = SX.present_draws(part)
    assert present.sum() == 2
    assert (part["class"].values[~present] == "").all() and (part["class"].values[present] != "").all()
    with pytest.raises(ValueError, match="incomplete: 3 of 4 tasks not done"):
        SX.export(store, tmp_path / "p.nc")
    ds = SX.export(store, tmp_path / "p.nc", allow_incomplete=True, ideal=False)
    assert ds.attrs["complete"] == 0 and np.isnan(ds["ideal_return"].values).all()
    assert (ds["class"].values == part["class"].values).all()


@pytest.mark.slow
def test_cli_export_help_and_errors(made, tmp_path, capsys, run_cli):
    out = run_cli("export", "--help").stdout
    for word in ("store", "out", "--allow-incomplete", "--no-ideal"):
        assert word in out
    _, store, _ = made
    for argv, message in (
        (["export", str(tmp_path / "none.zarr"), str(tmp_path / "x.nc")], "does not exist"),
        (["export", str(tmp_path), str(tmp_path / "x.nc")], "not a sweep store of fpulib"),
        (["export", str(store), str(tmp_path / "x.zarr")], "must be a netCDF file name ending in .nc"),
        (["export", str(store), str(tmp_path / "no" / "x.nc")], "does not exist"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err, err
    assert main(["export", str(store), str(tmp_path / "ok.nc")]) == 0
    assert "complete True" in capsys.readouterr().out


def test_committed_cells_load_and_check_their_config(made, monkeypatch, tmp_path):
    folder, _, out = made
    monkeypatch.setattr(D, "LARGE_SIZES", (8,))
    monkeypatch.setattr(D, "RECHECK_SIZES", (8,))
    assert D.committed_sizes(folder) == (8,)
    cells, ideal = D.committed_cells("asymmetric", folder)
    ds = SX.open_export(out)
    assert set(cells) == {(8, 1.0), (8, 20.0)} and ideal == {8: homogeneous_return(8)}
    r, depth, diverged = cells[8, 20.0]
    assert r.tobytes() == ds["R"].sel(percent=20.0, coupling="asymmetric").values.tobytes()
    assert depth.tobytes() == ds["depth"].sel(percent=20.0, coupling="asymmetric").values.tobytes()
    assert (diverged == (ds["class"].sel(percent=20.0, coupling="asymmetric").values == "diverged")).all()
    assert len(D.recheck_committed(data_dir=folder, sample=2)) == 2
    other = tmp_path / "other"
    other.mkdir()
    (other / "design_8.yaml").write_text(CONFIG.replace("draws: 4", "draws: 5"))
    (other / "design_8.nc").write_bytes(out.read_bytes())
    with pytest.raises(ValueError, match=r"was not made from .*design_8\.yaml: draws differ"):
        D.load_committed(8, other)
    assert D.committed_sizes(tmp_path / "empty") == ()
    with pytest.raises(ValueError, match="is not committed"):
        D.load_committed(8, tmp_path)


@pytest.mark.parametrize(
    ("n", "percents", "couplings", "draws"),
    [
        (128, (0.1, 0.25, 0.5), ("symmetric", "asymmetric"), 50),
        (256, (0.01, 0.025, 0.05, 0.1), ("symmetric", "asymmetric"), 16),
        (512, (0.01, 0.05), ("symmetric",), 6),
    ],
)
def test_committed_configs_are_the_grid_the_design_docstring_states(n, percents, couplings, draws):
    """data/design_<N>.yaml: the chart's setting (tolerance in both terms, α 0.25, mode 1) at the grid that
    fpulib.studies.design's docstring gives and explains; run to SPAN_128 like the N = 128 cells."""
    from fpulib.scale.config import load_config, sweep_arguments

    config, _ = D.committed_paths(n)
    args = sweep_arguments(load_config(config))
    v = args["grid"].values
    assert v["n"] == (n,) and v["percent"] == percents and v["coupling"] == couplings and args["draws"] == draws
    assert v["terms"] == ("both",) and v["alpha"] == (0.25,) and v["mode"] == (1,) and v["amplitude"] == (1.0,)
    assert args["span"] == D.SPAN_128 and args.get("seed", 0) == 0  # R, depth, class: t <= 1.25 T_R (test_design)
    for p in percents:
        assert f"{p:g}" in D.__doc__


@pytest.mark.slow
def test_the_committed_n128_cells_are_the_grid_plans_and_design_grid_reads_them(monkeypatch):
    """data/design_128.nc holds exactly grid_plan's 50-draw N = 128 cells; design_grid takes them from there
    (computing none), bit for bit the committed values; T_R and f(T_R) still come from the engine."""
    plan = {c: [(s, d) for s, d in D.grid_plan(c) if s.n == 128 and d == D.DRAWS_128] for c in D.COUPLINGS}
    assert [s.percent for s, _ in plan["symmetric"]] == list(D.PERCENTS_128)
    ds = D.load_committed(128)

    def no_ensemble(*args, **kwargs):
        raise AssertionError("design_grid computed a committed N = 128 cell")

    monkeypatch.setattr(D, "cached_ensemble", no_ensemble)
    monkeypatch.setattr(D, "grid_plan", lambda coupling, alpha=0.25: plan[coupling])
    for coupling in D.COUPLINGS:
        grid = D.design_grid(coupling)
        assert grid.sizes.tolist() == [128] and grid.percents.tolist() == list(D.PERCENTS_128)
        assert (grid.draws == D.DRAWS_128).all()
        for j, p in enumerate(D.PERCENTS_128):
            cell = ds.sel(percent=p, coupling=coupling)
            assert grid.R[0, j].tobytes() == cell["R"].values.astype(float).tobytes()
            assert grid.depth[0, j].tobytes() == cell["depth"].values.astype(float).tobytes()
            assert (grid.diverged[0, j] == (cell["class"].values == "diverged")).all()
        assert grid.ideal_return[0] == homogeneous_return(128)


def test_a_committed_grid_file_that_is_not_the_plan_is_refused(made, monkeypatch):
    """The tiny N = 8 dataset standing in for the N = 128 file: its cells are not grid_plan's, so design_grid
    must refuse it rather than mix another grid into the chart."""
    folder, _, _ = made
    monkeypatch.setattr(D, "GRID_DATA_SIZES", (8,))
    with pytest.raises(ValueError, match="not the design grid's"):
        D._grid_data("symmetric", D.grid_plan("symmetric"), folder)


@pytest.mark.long
def test_a_committed_n256_draw_recomputes_bit_for_bit():
    """The book rechecks only N = 128 at build time (fpulib.studies.design.RECHECK_SIZES); the committed N = 256 file is
    rechecked here on every test run: one draw and T_R(256) through simulate_draw, every value bit for bit."""
    assert 256 not in D.RECHECK_SIZES
    checked = SX.recheck(D.load_committed(256), sample=1, seed=0, sizes=(256,))
    assert len(checked) == 1 and checked[0][0].n == 256


def test_the_store_and_its_export_record_the_workers_numerics_and_a_resume_on_other_workers_is_refused(
    made, client, monkeypatch
):
    """The sweep asks its workers for their numerics fingerprint (fpulib.ensembles.numerics): the store and
    the export record it, and a store resumed by workers of another fingerprint is refused before any task."""
    import dataclasses

    import zarr

    from fpulib.ensembles import numerics
    from fpulib.scale.datasets import Comparison

    _folder, store, out = made
    here = numerics.fingerprint().attrs()[numerics.ATTRIBUTE]
    assert zarr.open_group(str(store), mode="r").attrs[numerics.ATTRIBUTE] == here
    exported = xr.load_dataset(out, engine="scipy")
    assert exported.attrs[numerics.ATTRIBUTE] == here and Comparison.of(exported.attrs).exact
    # the same sweep into the finished store, with one task marked not done, on "other" workers
    root = zarr.open_group(str(store), mode="r+")
    done = root["done"][...]
    slot = tuple(int(i[0]) for i in np.nonzero(done))
    root["done"][slot] = False
    other = dataclasses.replace(numerics.fingerprint(), numpy_simd="X86_V3 X86_V4 AVX512_ICL")
    monkeypatch.setattr(SC, "_worker_numerics", lambda: other.attrs()[numerics.ATTRIBUTE])
    grid = {"n": 8, "percent": [1.0, 20.0], "terms": "both", "coupling": ["symmetric", "asymmetric"]}
    try:
        with pytest.raises(ValueError, match="computed by workers with the numerics"):
            S.sweep(grid, DRAWS, SEED, span=SPAN, client=client, store=store, progress=False)
    finally:
        root["done"][slot] = True
