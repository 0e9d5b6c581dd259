"""fpulib.scale.sweep on dask.distributed: bit-identity with ensemble(), resume, a killed worker, refusals, the CLI.

Clusters are LocalClusters of at most 2 single-threaded worker processes; chains are N = 8..64 with a
few draws, so the file runs in about a minute on 2 cores.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import time

import numpy as np
import pytest

pytest.importorskip("distributed")
import xarray as xr
from distributed import Client, LocalCluster, get_task_stream

import fpulib.scale.grid as SG
import fpulib.scale.stores as SS
import fpulib.scale.sweep as S
from fpulib.cli import main
from fpulib.ensembles.ensemble import Setting, ensemble

GRID = {"n": [8, 16], "terms": ["both", "linear"], "coupling": ["symmetric", "asymmetric"], "percent": 2.0}
DRAWS, SEED = 5, 7


def _cluster(workers: int):
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, timeout=60)


@pytest.fixture(scope="module")
def client():
    with _cluster(2) as cluster, Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def serial():
    """The reference: ensemble() of every setting of GRID, one thread."""
    out = {}
    for _, s in SG.SweepGrid(GRID).settings():
        out[(s.n, s.terms, s.coupling)] = ensemble(s, DRAWS, SEED, workers=1, progress=False)
    return out


def _sweep_tasks(ts) -> int:
    return sum(1 for rec in ts.data if str(rec["key"]).startswith("fpulib-sweep-"))


def _assert_matches_ensemble(ds, serial):
    assert ds.sizes["draw"] == DRAWS
    assert bool(ds["done"].all())
    for (n, terms, coupling), ens in serial.items():
        sub = ds.sel(n=n, terms=terms, coupling=coupling)
        for name, ref in (("R", ens.R), ("t_peak", ens.t_peak), ("depth", ens.depth), ("t_stop", ens.t_stop)):
            got = sub[name].values
            assert got.tobytes() == np.asarray(ref, dtype=float).tobytes(), (name, n, terms, coupling)
        assert list(sub["class"].values) == list(ens.labels)
        assert list(sub["diverged"].values) == list(ens.labels == "diverged")
        assert float(sub["t_recurrence"]) == ens.t_recurrence
        if "E" in ds:
            idx = np.round(np.linspace(0, ens.t.size - 1, ds.sizes["sample"])).astype(int)
            assert sub["t_series"].values.tobytes() == ens.t[idx].tobytes()
            m = ds.sizes["energy_mode"]
            ref = np.transpose(ens.energies[:, idx, :m], (0, 2, 1))
            assert np.array_equal(sub["E"].values, ref, equal_nan=True)


@pytest.mark.slow
@pytest.mark.timeout(240)
@pytest.mark.parametrize("batch", [2, 3])
def test_sweep_equals_serial_ensemble_bit_for_bit(client, serial, batch):
    """Mixed N, terms and coupling; two batch sizes; 2 workers: every draw equals ensemble()'s."""
    with get_task_stream(client) as ts:
        ds = S.sweep(GRID, DRAWS, SEED, batch=batch, client=client, keep_series=True, series_points=24, progress=False)
    assert ds["R"].dims == ("n", "terms", "coupling", "draw")
    assert float(ds["percent"]) == 2.0 and "percent" not in ds.dims
    assert _sweep_tasks(ts) == 8 * math.ceil(DRAWS / batch)
    assert len({rec["worker"] for rec in ts.data}) == 2  # both workers took part
    _assert_matches_ensemble(ds, serial)
    assert (ds["task_writes"].values[ds["done"].values] == 1).all()
    for key in ("fpulib_version", "git_hash", "method", "dt", "master_seed", "window", "span", "engine_fingerprint"):
        assert key in ds.attrs
    assert ds.attrs["master_seed"] == SEED and ds.attrs["span"] == 1.5


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_sweep_on_one_worker_equals_two(serial, monkeypatch, one_worker_cluster):
    """One worker, the default batch, reached through $FPULIB_SCHEDULER: the same numbers."""
    with Client(one_worker_cluster) as watcher:  # the session's one-worker cluster (tests/conftest.py)
        monkeypatch.setenv("FPULIB_SCHEDULER", one_worker_cluster.scheduler_address)
        with get_task_stream(watcher) as ts:
            ds = S.sweep(GRID, DRAWS, SEED, progress=False)
    assert _sweep_tasks(ts) == 8  # the default batch at N = 8, 16 covers the 5 draws: one task per setting
    assert len({rec["worker"] for rec in ts.data}) == 1
    _assert_matches_ensemble(ds, serial)


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_resume_after_failure_runs_only_missing_tasks(client, tmp_path, monkeypatch):
    """The driver fails after k region writes; the restart runs exactly the other tasks and ends identical."""
    store = tmp_path / "r.zarr"
    k, real = 3, S.write_region
    calls = {"n": 0}

    def failing(*a, **kw):
        if calls["n"] == k:
            raise RuntimeError("injected failure after k writes")
        calls["n"] += 1
        return real(*a, **kw)

    monkeypatch.setattr(S, "write_region", failing)
    with pytest.raises(RuntimeError, match="injected"):
        S.sweep(GRID, DRAWS, SEED, batch=2, client=client, store=store, progress=False)
    monkeypatch.setattr(S, "write_region", real)
    total = 8 * math.ceil(DRAWS / 2)
    assert int(xr.open_zarr(store, consolidated=False)["done"].sum()) == k
    with get_task_stream(client) as ts:
        resumed = S.sweep(GRID, DRAWS, SEED, batch=2, client=client, store=store, progress=False)
    assert _sweep_tasks(ts) == total - k
    assert (resumed["task_writes"].values == 1).all()
    fresh = S.sweep(GRID, DRAWS, SEED, batch=2, client=client, progress=False)
    xr.testing.assert_identical(resumed, fresh)
    with get_task_stream(client) as ts:  # complete: a third run computes nothing
        again = S.sweep(GRID, DRAWS, SEED, batch=2, client=client, store=store, progress=False)
    assert _sweep_tasks(ts) == 0
    xr.testing.assert_identical(again, fresh)


@pytest.mark.long
@pytest.mark.timeout(300)
def test_cli_killed_with_sigkill_resumes(client, tmp_path, run_cli):
    """`python -m fpulib sweep` SIGKILLed (with its cluster) after some tasks; run again: complete and identical.

    N = 128 draws (about 10x an N = 64 one), so that the kill lands mid-run even with warm caches on a loaded
    machine; a run that ends before the kill is a failure of the test's setup, said as such."""
    config = tmp_path / "c.yaml"
    config.write_text("grid:\n  n: 128\ndraws: 12\nseed: 3\nbatch: 1\n")
    store = tmp_path / "k.zarr"
    cmd = run_cli.argv("sweep", config, "--out", store, "--workers", "1", "--no-progress")
    proc = subprocess.Popen(cmd, env=run_cli.env(), cwd=tmp_path, start_new_session=True, stderr=subprocess.DEVNULL)
    done = 0
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if (store / "done").exists():
                try:
                    done = int(xr.open_zarr(store, consolidated=False)["done"].sum())
                except Exception:  # a chunk being written
                    done = 0
                if done >= 2:
                    break
            time.sleep(0.02)
    finally:
        finished = proc.poll() is not None
        if not finished:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert not finished, f"the sweep ended (exit {proc.returncode}) before the kill, after {done} tasks seen"
    partial = xr.open_zarr(store, consolidated=False)
    got = int(partial["done"].sum())
    assert 2 <= got < 12, f"kill landed at {got} of 12 tasks"
    with get_task_stream(client) as ts:
        resumed = S.sweep({"n": 128}, 12, 3, batch=1, client=client, store=store, progress=False)
    assert _sweep_tasks(ts) == 12 - got
    assert bool(resumed["done"].all())
    # a kill between a task's write count and its done mark leaves that one task counted twice, no other
    assert int(resumed["task_writes"].sum()) in (12, 13) and int(resumed["task_writes"].max()) <= 2
    ref = ensemble(Setting(n=128), 12, 3, workers=1, progress=False)
    assert resumed["R"].values.tobytes() == ref.R.tobytes()
    assert list(resumed["class"].values) == list(ref.labels)


@pytest.mark.long
@pytest.mark.timeout(300)
def test_cli_ctrl_c_exits_130_without_a_traceback_and_resumes(tmp_path, run_cli):
    """Ctrl-C (SIGINT to the command's process group, as a terminal sends it) mid-sweep: one line, exit 130."""
    config = tmp_path / "c.yaml"
    config.write_text("grid:\n  n: 64\ndraws: 24\nseed: 3\nbatch: 1\n")
    store = tmp_path / "i.zarr"
    cmd = run_cli.argv("sweep", config, "--out", store, "--workers", "1", "--no-progress")
    proc = subprocess.Popen(
        cmd, env=run_cli.env(), cwd=tmp_path, start_new_session=True, stderr=subprocess.PIPE, text=True
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None and not (store / "done").exists():
            time.sleep(0.05)
        time.sleep(1.0)  # some tasks under way
        sent = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    if proc.returncode == 0:
        pytest.skip("the sweep finished before the interrupt landed")
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "interrupted: every finished task is kept" in err
    assert took < 30
    rerun = run_cli("sweep", config, "--out", store, "--workers", "1", "--no-progress", timeout=240)
    assert rerun.returncode == 0
    assert bool(xr.open_zarr(store, consolidated=False)["done"].all())


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_killed_worker_result_complete_and_written_once(monkeypatch):
    """SIGKILL a worker process while it runs a task: dask reruns it; every region is written exactly once."""
    setting = Setting(n=64)  # tasks of ~0.15 s on a quiet machine: the first write finds a busy worker
    draws, batch = 8, 2
    with _cluster(2) as cluster, Client(cluster) as c:
        pids = c.run(os.getpid)
        killed = {}
        real = S.write_region

        def write_and_kill(*a, **kw):
            real(*a, **kw)
            if killed:
                return
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline:  # a worker busy with a sweep task
                busy = [
                    w for w, keys in c.processing().items() if any(str(k).startswith("fpulib-sweep-") for k in keys)
                ]
                if busy:
                    killed[busy[0]] = pids[busy[0]]
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    return
                time.sleep(0.005)

        monkeypatch.setattr(S, "write_region", write_and_kill)
        ds = S.sweep({"n": 64}, draws, 1, batch=batch, client=c, progress=False)
        c.wait_for_workers(2, timeout=60)
        assert killed, "no worker was busy with a task to kill"
        assert set(c.run(os.getpid).values()) != set(pids.values())  # the nanny started a new worker
    ref = ensemble(setting, draws, 1, workers=1, progress=False)
    assert bool(ds["done"].all())
    assert (ds["task_writes"].values == 1).all()
    assert ds["R"].values.tobytes() == ref.R.tobytes()
    assert ds["t_stop"].values.tobytes() == ref.t_stop.tobytes()
    assert list(ds["class"].values) == list(ref.labels)


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_other_arguments_or_engine_into_a_store_are_refused(client, tmp_path, monkeypatch):
    store = tmp_path / "m.zarr"
    S.sweep({"n": 8}, 3, 0, client=client, store=store, progress=False)
    before = xr.open_zarr(store, consolidated=False).load()
    for kwargs, what in (
        ({"draws": 4}, "draws"),
        ({"seed": 1}, "seed"),
        ({"grid": {"n": [8, 16]}}, "grid"),
        ({"method": "bm4"}, "method"),
        ({"span": 1.6}, "span"),
        ({"batch": 1}, "batch"),
    ):
        args = {"grid": {"n": 8}, "draws": 3, "seed": 0, **kwargs}
        with pytest.raises(ValueError, match=f"arguments differ: {what}"):
            S.sweep(client=client, store=store, progress=False, **args)
    monkeypatch.setattr("fpulib.ensembles.store.source_fingerprint", lambda: "another engine")
    with pytest.raises(ValueError, match="engine"):
        S.sweep({"n": 8}, 3, 0, client=client, store=store, progress=False)
    xr.testing.assert_identical(xr.open_zarr(store, consolidated=False).load(), before)
    other = tmp_path / "not-a-sweep"
    other.mkdir()
    (other / "x").write_text("x")
    with pytest.raises(ValueError, match="not a sweep store"):
        S.sweep({"n": 8}, 3, 0, client=client, store=other, progress=False)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"grid": {"n": [8, 1]}}, r"grid\['n'\] must be >= 2"),
        ({"grid": {"size": 8}}, "grid key 'size' is not allowed; allowed keys: n, percent"),
        ({"grid": {"coupling": "diagonal"}}, r"grid\['coupling'\] must be one of 'symmetric', 'asymmetric'"),
        ({"grid": {"percent": [1.0, 1.0]}}, "must not repeat"),
        ({"grid": {"n": 4, "mode": 5}}, "mode must be <= 4"),
        ({"grid": {"n": []}}, "at least one value"),
        ({"draws": 0}, "draws must be >= 1"),
        ({"batch": 0}, "batch must be >= 1"),
        ({"span": 1.0}, "span must be > 1.0"),
        ({"span": 2.0, "t_end": 100.0}, "not both"),
        ({"method": "euler"}, "method must be one of"),
        ({"keep_series": 1}, "keep_series must be True or False"),
        ({"workers": 0}, "workers must be >= 1"),
        ({"scheduler": 8786}, r"scheduler \(--scheduler, \$FPULIB_SCHEDULER\) must be an address string"),
    ],
)
def test_bad_arguments_refused_before_any_work(kwargs, message, monkeypatch):
    """Refused with the key and the allowed values, before a cluster is started or a T_R computed."""

    def no_work(*a, **kw):
        raise AssertionError("work started before the arguments were checked")

    monkeypatch.setattr(S, "connect", no_work)
    monkeypatch.setattr(Setting, "recurrence_time", no_work)
    args = {"grid": {"n": 8}, "draws": 3, **kwargs}
    with pytest.raises((ValueError, TypeError), match=message):
        S.sweep(progress=False, **args)


def test_default_batch_follows_the_cost_model():
    """Smallest power of two reaching TASK_SECONDS, at most draws; the cost model is the documented formula."""
    assert SG.draw_seconds(64, 1.5) == pytest.approx(0.075)
    assert SG.draw_seconds(128, 1.5) / SG.draw_seconds(64, 1.5) == pytest.approx(2**3.5)
    for n, draws in ((8, 10_000), (64, 1000), (128, 1000), (512, 10)):
        b = SG.default_batch(n, 1.5, draws)
        assert b == min(draws, 2 ** math.ceil(max(0.0, math.log2(SG.TASK_SECONDS / SG.draw_seconds(n, 1.5)))))


@pytest.mark.slow
def test_cli_help(run_cli):
    out = run_cli("sweep", "--help").stdout
    for flag in ("--out", "--scheduler", "--workers", "--dry-run", "CONFIG".lower()):
        assert flag in out.lower()


def test_cli_dry_run_prints_tasks_and_core_hours(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(S, "connect", lambda *a: pytest.fail("dry run started a cluster"))
    config = tmp_path / "c.yaml"
    # the dry run makes every check of the run, the memory check too: it computes T_R of each N (cached)
    config.write_text("grid:\n  n: [16, 64]\n  coupling: [symmetric, asymmetric]\ndraws: 10\nbatch: 4\nspan: 2.0\n")
    assert main(["sweep", str(config), "--dry-run"]) == 0
    out = capsys.readouterr().out
    hours = 2 * 10 * SG.COST_C * (16**3.5 + 64**3.5) * 2.0 / 3600
    assert "4 settings x 10 draws = 40 draws in 12 tasks" in out
    assert f"{hours:.3g} core-hours" in out


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("grid:\n  n: 8\ndraws: 3\nmethdo: bm6\n", "config key 'methdo' is not allowed; allowed keys: grid, draws"),
        ("grid:\n  n: 8\n", "config key 'draws' is required"),
        ("grid:\n  n: [8, 1]\ndraws: 3\n", r"config key 'grid': grid\['n'\] must be >= 2"),
        ("grid:\n  terms: all\ndraws: 3\n", r"grid\['terms'\] must be one of 'both', 'linear', 'nonlinear'"),
        ("grid:\n  n: 8\ndraws: 3\nmethod: euler\n", "method must be one of 'leapfrog'"),
        ("grid: [8]\ndraws: 3\n", "'grid' must be a mapping of n, percent"),
        ("- 1\n", "must be a mapping"),
        ("grid: {n: 8\n", "not valid YAML"),
    ],
)
def test_cli_bad_config_names_the_key(tmp_path, capsys, text, message):
    config = tmp_path / "bad.yaml"
    config.write_text(text)
    assert main(["sweep", str(config), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    assert __import__("re").search(message, err), err


def test_store_key_covers_the_engine_fingerprint(monkeypatch):
    """The store's key is built like the results cache's: the arguments and fpulib.ensembles.store.source_fingerprint()."""
    args = S.check_arguments({"n": 8}, 3)
    key = SS.store_key(args)
    monkeypatch.setattr("fpulib.ensembles.store.source_fingerprint", lambda: "other")
    assert SS.store_key(args) != key
    assert json.loads(json.dumps(args)) == args  # stored as JSON in the store's attributes


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_embedded_cluster_closed_after_ctrl_c(monkeypatch):
    """Ctrl-C in the driver (here: raised from the first region write) closes the embedded LocalCluster."""
    psutil = pytest.importorskip("psutil")
    me = psutil.Process()
    before = {p.pid for p in me.children(recursive=True)}
    seen = {}

    def interrupt(*a, **kw):
        new = [p for p in me.children(recursive=True) if p.pid not in before]
        # multiprocessing's resource tracker lives as long as this process: not part of the cluster
        seen["workers"] = {p.pid for p in new if "resource_tracker" not in " ".join(p.cmdline())}
        raise KeyboardInterrupt

    monkeypatch.setattr(S, "write_region", interrupt)
    with pytest.raises(KeyboardInterrupt):
        S.sweep({"n": 8}, 4, 0, batch=1, workers=1, progress=False)
    assert len(seen["workers"]) == 1, "workers=1 must start exactly one worker process"
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and any(psutil.pid_exists(p) for p in seen["workers"]):
        time.sleep(0.1)
    alive = [p for p in seen["workers"] if psutil.pid_exists(p) and psutil.Process(p).status() != "zombie"]
    assert not alive, [psutil.Process(p).cmdline() for p in alive]


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_cli_refuses_another_sweeps_store(client, tmp_path, capsys, monkeypatch):
    store = tmp_path / "s.zarr"
    S.sweep({"n": 8}, 3, 0, client=client, store=store, progress=False)
    monkeypatch.setattr(S, "connect", lambda *a: pytest.fail("a refused store started a cluster"))
    config = tmp_path / "c.yaml"
    config.write_text("grid:\n  n: 8\ndraws: 4\n")
    assert main(["sweep", str(config), "--out", str(store), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "arguments differ: draws" in err


@pytest.mark.slow
def test_cli_needs_out_and_sane_workers(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(S, "connect", lambda *a: pytest.fail("started a cluster"))
    config = tmp_path / "c.yaml"
    config.write_text("grid:\n  n: 8\ndraws: 4\n")
    assert main(["sweep", str(config)]) == 2
    assert "--out is required" in capsys.readouterr().err
    assert main(["sweep", str(config), "--out", str(tmp_path / "o.zarr"), "--workers", "0"]) == 2
    assert "--workers must be 1..256, got 0" in capsys.readouterr().err
    assert not (tmp_path / "o.zarr").exists()


@pytest.mark.slow
def test_the_embedded_cluster_takes_no_fixed_port_and_starts_no_dashboard(capsys, caplog):
    """Port 8787 (Dask's default) held by someone else: no warning about it, no dashboard pages."""
    import socket
    import urllib.error
    import urllib.request

    from fpulib.scale import sweep as S

    holder = socket.socket()
    try:
        holder.bind(("127.0.0.1", 8787))
    except OSError:
        holder.close()
        holder = None  # taken already: the check below still holds
    try:
        with S.connect(None, None, 1) as client:
            port = client.scheduler_info()["services"]["dashboard"]
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/status", timeout=10)
            assert err.value.code == 404  # the HTTP server answers (health, metrics), without dashboard pages
    finally:
        if holder is not None:
            holder.close()
    assert port != 8787
    assert "8787" not in capsys.readouterr().err + caplog.text
    assert "dashboard:" not in capsys.readouterr().err


def test_a_dashboard_without_bokeh_is_refused_before_any_work():
    import importlib.util

    from fpulib.scale import sweep as S

    if importlib.util.find_spec("bokeh") is not None:
        pytest.skip("bokeh is installed here")
    with pytest.raises(ValueError, match="dashboard=True needs bokeh"):
        S.check_sweep({"n": 8}, 2, 0, dashboard=True)


def test_read_benchmark_returns_the_committed_report(tmp_path):
    """The committed sweep benchmark's JSON is read back as the file holds it (chapter 09 and Appendix A plot its
    per-draw times), and a file of another schema is refused, naming it."""
    from pathlib import Path

    from fpulib.scale.exports import BENCHMARK_JSON, read_benchmark

    report = read_benchmark()
    assert report == json.loads(Path(BENCHMARK_JSON).read_text(encoding="utf-8"))
    assert report["draw"]["rows"] and all("seconds" in r for r in report["draw"]["rows"])
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"schema": 2}))
    with pytest.raises(ValueError, match=r"other\.json is not the sweep benchmark's JSON"):
        read_benchmark(other)
