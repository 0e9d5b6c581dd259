"""One table of bad inputs for the surfaces: the command line, the zarr stores, the datasets, the parts tool.

Like ``tests/test_bad_inputs.py`` for the engine: every case gives a bad input to a surface
(``python -m fpulib sweep | export | recovery``, :func:`fpulib.scale.sweep.sweep`, :func:`fpulib.scale.exports.open_sweep`,
:func:`fpulib.scale.exports.open_export`, :func:`fpulib.studies.recovery.load_dataset`, :func:`fpulib.studies.parts.read_parts`) and
asserts the error (exit code 2 with one ``error:`` line, or the exception type), that its message names
the parameter or path and what to do, that no work started (the runner is replaced by one that fails)
and that nothing was written.  Scheduler cases use 127.0.0.1 only, with a connect timeout of 2 s.
A few cases are good inputs a user would expect to work (a YAML ``1e-3``, a spreadsheet's BOM),
checked against the values they hold.
"""

from __future__ import annotations

import http.server
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
import xarray as xr

import fpulib.scale.cluster as SC
import fpulib.scale.exports as SX
import fpulib.scale.stores as SS
import fpulib.scale.sweep as S
import fpulib.studies.recovery as REC
from fpulib.cli import main
from fpulib.studies.parts import read_parts

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
GOOD = "grid:\n  n: 8\n  percent: 2.0\ndraws: 4\nseed: 0\nbatch: 2\n"
TIMEOUT = 2  # --connect-timeout of the scheduler cases (s)
READ_ONLY = "/sys/fpulib-surfaces.zarr"  # not writable even by root


# --- helpers -----------------------------------------------------------------------------------


def _tree(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.stat().st_size for p in sorted(folder.rglob("*"))}


@pytest.fixture
def no_work(monkeypatch):
    """Replace the runners: any case that reaches one fails ("work started")."""

    def started(*a, **k):
        raise AssertionError("work started")

    monkeypatch.setattr(S, "_run_pending", started)
    monkeypatch.setattr(REC, "_cell_arrays", started)
    monkeypatch.setattr(SC, "CONNECT_SECONDS", TIMEOUT)
    return started


def _cli(argv, capsys):
    """``main(argv)`` in this process: (exit code, stdout, stderr); SystemExit counts as an exit."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _assert_cli_error(code, err, names):
    assert code == 2, f"exit {code}, stderr {err!r}"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for name in names:
        assert name.lower() in lines[0].lower(), f"{name!r} not in {lines[0]!r}"


# --- 1. sweep configs: each case through --dry-run and through a real run (--out) ----------------

# a "billion laughs": 9**5 values from five lines of aliases
_LAUGHS = (
    "a: &a [x, x, x, x, x, x, x, x, x]\n"
    + "".join(f"{b}: &{b} [{', '.join([f'*{a}'] * 9)}]\n" for a, b in zip("abcd", "bcde", strict=True))
    + "grid: {n: 8}\ndraws: 4\n"
)

CONFIGS = [
    # (id, config text or bytes, substrings of the message)
    ("draws-string", "grid: {n: 8}\ndraws: five\n", ["draws", "integer"]),
    ("draws-zero", "grid: {n: 8}\ndraws: 0\n", ["draws", ">= 1"]),
    ("draws-negative", "grid: {n: 8}\ndraws: -3\n", ["draws", ">= 1"]),
    ("draws-float", "grid: {n: 8}\ndraws: 1.5\n", ["draws", "integer"]),
    ("draws-huge", "grid: {n: 8}\ndraws: 10000000\n", ["draws", "100000"]),
    ("draws-bool", "grid: {n: 8}\ndraws: true\n", ["draws", "integer"]),
    ("draws-yaml-exp", "grid: {n: 8}\ndraws: 1e2\n", ["draws", "integer"]),
    ("draws-list", "grid: {n: 8}\ndraws: [1, 2]\n", ["draws"]),
    ("seed-negative", "grid: {n: 8}\ndraws: 4\nseed: -1\n", ["seed", "in 0 .. 2147483647"]),
    ("seed-string", "grid: {n: 8}\ndraws: 4\nseed: x\n", ["seed", "integer"]),
    ("seed-2^31", "grid: {n: 8}\ndraws: 4\nseed: 2147483648\n", ["seed", "2147483647"]),
    ("seed-2^40", "grid: {n: 8}\ndraws: 4\nseed: 1099511627776\n", ["seed", "2147483647"]),
    ("seed-float", "grid: {n: 8}\ndraws: 4\nseed: 1.5\n", ["seed", "integer"]),
    ("grid-list", "grid: [8, 16]\ndraws: 4\n", ["grid", "mapping"]),
    ("grid-string", "grid: n\ndraws: 4\n", ["grid", "mapping"]),
    ("grid-n-1", "grid: {n: 1}\ndraws: 4\n", ["grid['n']", ">= 2"]),
    ("grid-n-string", "grid: {n: big}\ndraws: 4\n", ["grid['n']", "integer"]),
    ("grid-n-empty", "grid: {n: []}\ndraws: 4\n", ["grid['n']", "at least one"]),
    ("grid-n-repeat", "grid: {n: [8, 8]}\ndraws: 4\n", ["grid['n']", "repeat"]),
    ("grid-n-huge", "grid: {n: 100000}\ndraws: 4\n", ["grid['n']", "4096"]),
    ("grid-percent-neg", "grid: {n: 8, percent: -1}\ndraws: 4\n", ["percent"]),
    ("grid-percent-100", "grid: {n: 8, percent: 100}\ndraws: 4\n", ["percent", "100"]),
    ("grid-terms", "grid: {n: 8, terms: quadratic}\ndraws: 4\n", ["terms", "both"]),
    ("grid-coupling", "grid: {n: 8, coupling: 3}\ndraws: 4\n", ["coupling"]),
    ("grid-unknown", "grid: {n: 8, m: 1}\ndraws: 4\n", ["'m'", "allowed"]),
    ("grid-mode-above-n", "grid: {n: 8, mode: 20}\ndraws: 4\n", ["mode"]),
    ("grid-n-2", "grid: {n: 2}\ndraws: 4\n", ["n = 2", "n >= 3"]),
    ("span-short", "grid: {n: 8}\ndraws: 4\nspan: 0.5\n", ["span", "> 1"]),
    ("span-string", "grid: {n: 8}\ndraws: 4\nspan: long\n", ["span", "number"]),
    ("span-and-t_end", "grid: {n: 8}\ndraws: 4\nspan: 1.5\nt_end: 100.0\n", ["span", "t_end"]),
    ("t_end-negative", "grid: {n: 8}\ndraws: 4\nt_end: -1.0\n", ["t_end", "> 0"]),
    ("sample_every-zero", "grid: {n: 8}\ndraws: 4\nsample_every: 0\n", ["sample_every", "> 0"]),
    ("sample_every-1e-9", "grid: {n: 8}\ndraws: 4\nsample_every: 1e-9\n", ["sample_every", "dt"]),
    ("window-1.5", "grid: {n: 8}\ndraws: 4\nwindow: 1.5\n", ["window", "< 1"]),
    ("window-zero", "grid: {n: 8}\ndraws: 4\nwindow: 0\n", ["window", "> 0"]),
    ("method-euler", "grid: {n: 8}\ndraws: 4\nmethod: euler\n", ["method", "bm6"]),
    ("method-int", "grid: {n: 8}\ndraws: 4\nmethod: 5\n", ["method", "bm6"]),
    ("dt-zero", "grid: {n: 8}\ndraws: 4\ndt: 0\n", ["dt", "> 0"]),
    ("dt-string", "grid: {n: 8}\ndraws: 4\ndt: small\n", ["dt", "number"]),
    ("keep_series-maybe", "grid: {n: 8}\ndraws: 4\nkeep_series: maybe\n", ["keep_series", "True or False"]),
    ("keep_series-2", "grid: {n: 8}\ndraws: 4\nkeep_series: 2\n", ["keep_series", "True or False"]),
    ("series_points-1", "grid: {n: 8}\ndraws: 4\nkeep_series: true\nseries_points: 1\n", ["series_points", ">= 2"]),
    ("batch-zero", "grid: {n: 8}\ndraws: 4\nbatch: 0\n", ["batch", ">= 1"]),
    ("key-unknown", "grid: {n: 8}\ndrws: 4\n", ["'drws'", "allowed"]),
    ("key-missing-draws", "grid: {n: 8}\n", ["'draws'", "required"]),
    ("key-missing-grid", "draws: 4\n", ["'grid'", "required"]),
    ("yaml-syntax", "grid: [\ndraws: 4\n", ["not valid YAML", "line"]),
    ("yaml-empty", "", ["mapping"]),
    ("yaml-list", "- grid\n- draws\n", ["mapping"]),
    ("yaml-duplicate-key", "grid: {n: 8}\ndraws: 4\ndraws: 6\n", ["'draws'", "twice"]),
    ("yaml-duplicate-grid-key", "grid: {n: 8, n: 16}\ndraws: 4\n", ["'n'", "twice"]),
    ("yaml-tabs", "grid:\n\tn: 8\ndraws: 4\n", ["not valid YAML"]),
    ("yaml-tag", "grid: {n: 8}\ndraws: !!python/object:os.system echo\n", ["not valid YAML"]),
    ("bytes-latin1", b"grid: {n: 8}\ndraws: 4\n# \xb5F capacitors\n", ["UTF-8", "byte"]),
    ("bytes-utf16", "grid: {n: 8}\ndraws: 4\n".encode("utf-16"), ["UTF-8"]),
    ("bytes-nul", b"grid: {n: 8}\ndraws: 4\x00\n", ["NUL"]),
    # round 2 (issue 32): YAML 1.1's number forms that 1.2 reads otherwise, numbers a float64 cannot hold,
    # aliases that expand without bound, a key with a look-alike letter
    ("yaml11-octal", "grid: {n: 010}\ndraws: 4\n", ["'010'", "decimal"]),
    ("yaml11-octal-draws", "grid: {n: 8}\ndraws: 0100\n", ["'0100'", "decimal"]),
    ("yaml11-base60", "grid: {n: 8}\ndraws: 1:30\n", ["'1:30'", "base 60"]),
    ("yaml11-base60-float", "grid: {n: 8, percent: 1:30.5}\ndraws: 4\n", ["'1:30.5'", "base 60"]),
    ("yaml11-binary", "grid: {n: 0b1000}\ndraws: 4\n", ["'0b1000'", "decimal"]),
    ("yaml11-underscore", "grid: {n: 8}\ndraws: 1_000\n", ["'1_000'", "decimal"]),
    ("underflow", "grid: {n: 8, percent: 1e-400}\ndraws: 4\n", ["'1e-400'", "underflows"]),
    ("underflow-dt", "grid: {n: 8}\ndraws: 4\ndt: 2.5e-330\n", ["'2.5e-330'", "underflows"]),
    ("overflow", "grid: {n: 8, percent: 1e400}\ndraws: 4\n", ["'1e400'", "overflows"]),
    ("billion-laughs", _LAUGHS, ["aliases", "10000"]),
    ("lookalike-key", "grid: {n: 8}\ndr\u0430ws: 4\n", ["did you mean 'draws'", "CYRILLIC SMALL LETTER A"]),
    ("lookalike-grid", "gr\u0456d: {n: 8}\ndraws: 4\n", ["did you mean 'grid'", "CYRILLIC"]),
    ("typo-key", "grid: {n: 8}\ndraw: 4\n", ["did you mean 'draws'"]),
]


@pytest.mark.parametrize("mode", ["dry-run", "run"])
@pytest.mark.parametrize(("text", "names"), [pytest.param(t, n, id=i) for i, t, n in CONFIGS])
def test_sweep_config_refused(tmp_path, capsys, no_work, mode, text, names):
    cfg = tmp_path / "c.yaml"
    cfg.write_bytes(text if isinstance(text, bytes) else text.encode())
    before = _tree(tmp_path)
    extra = ["--dry-run"] if mode == "dry-run" else ["--out", tmp_path / "out.zarr"]
    code, _out, err = _cli(["sweep", cfg, *extra], capsys)
    _assert_cli_error(code, err, names)
    assert _tree(tmp_path) == before


GOOD_CONFIGS = [
    # YAML 1.1 reads these as strings; a user means numbers (checked: the estimate they print)
    ("exp-float", "grid: {n: 8}\ndraws: 4\nsample_every: 5e-1\n", "1 settings x 4 draws"),
    ("exp-span", "grid: {n: 8}\ndraws: 4\nspan: 15e-1\n", "1 settings x 4 draws"),
    ("bom", "\ufeffgrid: {n: 8}\ndraws: 4\n", "1 settings x 4 draws"),
    ("crlf", "grid:\r\n  n: [8, 16]\r\ndraws: 4\r\n", "2 settings x 4 draws"),
    # round 2: a merge key is YAML, not a duplicate; hex is the same number in YAML 1.1 and 1.2
    ("merge-key", "grid:\n  <<: {n: [8, 16]}\n  percent: 2.0\ndraws: 4\n", "2 settings x 4 draws"),
    ("hex", "grid: {n: 0x10}\ndraws: 4\n", "1 settings x 4 draws"),
]


@pytest.mark.slow
@pytest.mark.parametrize(("text", "expect"), [pytest.param(t, e, id=i) for i, t, e in GOOD_CONFIGS])
def test_sweep_config_accepted_as_meant(tmp_path, capsys, no_work, text, expect):
    cfg = tmp_path / "c.yaml"
    cfg.write_bytes(text.encode())
    code, out, err = _cli(["sweep", cfg, "--dry-run"], capsys)
    assert code == 0, err
    assert expect in out


def test_yaml_exponent_is_the_number(tmp_path):
    from fpulib.scale.config import load_config

    cfg = tmp_path / "c.yaml"
    cfg.write_text("grid: {n: 8, percent: 1e-1}\ndraws: 4\nsample_every: 5e-1\n")
    c = load_config(cfg)
    assert c["sample_every"] == 0.5 and c["grid"]["percent"] == 0.1


# --- 2. sweep command line: options and output paths ----------------------------------------------

OPTIONS = [
    ("workers-zero", ["--workers", "0"], ["--workers", "1..256"]),
    ("workers-huge", ["--workers", "1000"], ["--workers", "1..256"]),
    ("workers-string", ["--workers", "two"], ["--workers"]),
    ("timeout-zero", ["--connect-timeout", "0"], ["--connect-timeout", "> 0"]),
    ("timeout-negative", ["--connect-timeout", "-1"], ["--connect-timeout", "> 0"]),
    ("timeout-huge", ["--connect-timeout", "100000"], ["--connect-timeout", "3600"]),
    ("timeout-nan", ["--connect-timeout", "nan"], ["--connect-timeout"]),
    ("no-out", [], ["--out", "--dry-run"]),
    ("scheduler-and-workers", ["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], ["--workers", "--scheduler"]),
    ("config-missing", ["--config-is-missing"], ["missing.yaml"]),
]


@pytest.mark.parametrize(("args", "names"), [pytest.param(a, n, id=i) for i, a, n in OPTIONS])
def test_sweep_options_refused(tmp_path, capsys, no_work, args, names):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)
    before = _tree(tmp_path)
    if args == ["--config-is-missing"]:
        argv = ["sweep", tmp_path / "missing.yaml", "--out", tmp_path / "o.zarr"]
    elif not args:
        argv = ["sweep", cfg]  # no --out
    else:
        argv = ["sweep", cfg, "--out", tmp_path / "o.zarr", *args]
    code, _out, err = _cli(argv, capsys)
    _assert_cli_error(code, err, names)
    assert _tree(tmp_path) == before


def _out_paths(tmp_path: Path) -> dict:
    (tmp_path / "afile").write_text("x")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("mine")
    return {
        "under-a-file": (tmp_path / "afile" / "o.zarr", ["afile", "not a folder"]),
        "is-a-file": (tmp_path / "afile", ["afile", "not a sweep store"]),
        "foreign-folder": (tmp_path / "full", ["full", "not a sweep store"]),
        "read-only": (Path(READ_ONLY), [READ_ONLY, "writ"]),
        "missing-parent": (tmp_path / "no" / "such" / "o.zarr", ["no/such", "does not exist"]),
    }


@pytest.mark.parametrize("mode", ["dry-run", "run"])
@pytest.mark.parametrize("which", ["under-a-file", "is-a-file", "foreign-folder", "read-only", "missing-parent"])
def test_sweep_out_path_refused(tmp_path, capsys, no_work, mode, which):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)
    out, names = _out_paths(tmp_path)[which]
    before = _tree(tmp_path)
    extra = ["--dry-run"] if mode == "dry-run" else []
    code, _o, err = _cli(["sweep", cfg, "--out", out, *extra], capsys)
    _assert_cli_error(code, err, names)
    assert _tree(tmp_path) == before


@pytest.mark.slow
def test_sweep_full_disk_at_creation(tmp_path, capsys, no_work, monkeypatch):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(xr.Dataset, "to_zarr", full)
    code, _o, err = _cli(["sweep", cfg, "--out", tmp_path / "o.zarr", "--workers", "1"], capsys)
    _assert_cli_error(code, err, ["o.zarr", "No space left"])
    assert not (tmp_path / "o.zarr").exists()


# --- 3. scheduler addresses -----------------------------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def silent_port():
    """A socket that accepts connections (the kernel's backlog) and never answers."""
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(8)
    yield s.getsockname()[1]
    s.close()


@pytest.fixture
def http_port():
    """A tiny HTTP server: the wrong protocol on the scheduler's port."""
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server.server_address[1]
    server.shutdown()
    server.server_close()


def _address(kind, request) -> tuple[str, list[str]]:
    if kind == "refused":
        a = f"tcp://127.0.0.1:{_free_port()}"
        return a, [a, "refused"]
    if kind == "silent":
        a = f"tcp://127.0.0.1:{request.getfixturevalue('silent_port')}"
        return a, [a, f"{TIMEOUT:g} s"]
    if kind == "http":
        a = f"tcp://127.0.0.1:{request.getfixturevalue('http_port')}"
        return a, [a, "not a dask scheduler"]
    if kind == "no-workers":
        a = request.getfixturevalue("idle_scheduler")
        return a, [a, "no workers"]
    malformed = {
        "words": "not an address",
        "bad-port": "tcp://127.0.0.1:99999",
        "no-port": "tcp://127.0.0.1",
        "scheme": "ftp://127.0.0.1:8786",
        "empty-host": "tcp://:8786",
    }[kind]
    return malformed, ["--scheduler", "tcp://host:port"]


KINDS = ["refused", "silent", "http", "no-workers", "words", "bad-port", "no-port", "scheme", "empty-host"]


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["dry-run", "run"])
@pytest.mark.parametrize("kind", KINDS)
def test_scheduler_refused_within_the_timeout(tmp_path, capsys, no_work, request, mode, kind):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)
    address, names = _address(kind, request)
    before = _tree(tmp_path)
    extra = ["--dry-run"] if mode == "dry-run" else ["--out", tmp_path / "o.zarr"]
    t0 = time.monotonic()
    code, _o, err = _cli(
        ["sweep", cfg, "--scheduler", address, "--connect-timeout", str(TIMEOUT), *extra],
        capsys,
    )
    elapsed = time.monotonic() - t0
    _assert_cli_error(code, err, [n.replace("--scheduler", "scheduler") for n in names])
    assert elapsed < TIMEOUT + 6, f"took {elapsed:.1f} s"
    assert _tree(tmp_path) == before


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["refused", "silent", "http", "no-workers", "words"])
def test_sweep_api_scheduler_refused(tmp_path, no_work, request, kind):
    address, names = _address(kind, request)
    t0 = time.monotonic()
    with pytest.raises(ValueError) as info:
        S.sweep({"n": 8}, 2, 0, scheduler=address, store=tmp_path / "o.zarr", progress=False)
    assert time.monotonic() - t0 < TIMEOUT + 6
    for name in names:
        assert name.replace("--scheduler", "scheduler").lower() in str(info.value).lower()
    assert not (tmp_path / "o.zarr").exists()


@pytest.mark.parametrize(
    ("kwargs", "names"),
    [
        pytest.param({"client": "tcp://127.0.0.1:8786"}, ["client", "distributed.Client"], id="client-string"),
        pytest.param({"client": 3}, ["client", "distributed.Client"], id="client-int"),
        pytest.param({"scheduler": 8786}, ["scheduler", "tcp://"], id="scheduler-int"),
        pytest.param({"connect_timeout": 0}, ["connect_timeout", "> 0"], id="timeout-zero"),
        pytest.param({"connect_timeout": "10"}, ["connect_timeout"], id="timeout-string"),
        pytest.param({"dashboard": "yes"}, ["dashboard", "True or False"], id="dashboard-string"),
        pytest.param({"seed": 2**31}, ["seed", "2147483647"], id="seed-2^31"),
        pytest.param({"seed": 2**70}, ["seed", "2147483647"], id="seed-2^70"),
        pytest.param({"store": 3}, ["store", "path"], id="store-int"),
    ],
)
def test_sweep_api_arguments_refused(tmp_path, no_work, kwargs, names):
    with pytest.raises((ValueError, TypeError)) as info:
        S.sweep({"n": 8}, 2, **{"progress": False, **kwargs})
    for name in names:
        assert name.lower() in str(info.value).lower()


def test_largest_seed_is_accepted():
    assert S.check_arguments({"n": 8}, 2, S.MAX_SEED)["seed"] == 2**31 - 1


# --- 4. stores ------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def client(one_worker_cluster):
    from distributed import Client

    with Client(one_worker_cluster) as cl:  # the session's one-worker cluster (tests/conftest.py)
        yield cl


@pytest.fixture(scope="module")
def finished(tmp_path_factory, client):
    """A finished store (N = 8, 4 draws in 2 tasks) and its export."""
    base = tmp_path_factory.mktemp("store")
    store = base / "s.zarr"
    S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=store, progress=False)
    SX.export(store, base / "s.nc")
    return store


def _chunk_files(store: Path, var: str) -> list[Path]:
    return sorted(p for p in (store / var).rglob("*") if p.is_file() and p.name != "zarr.json")


def _store_case(kind, tmp_path, finished) -> tuple[Path, list[str]]:
    p = tmp_path / "s.zarr"
    if kind == "missing":
        return p, [str(p), "does not exist"]
    if kind == "a-file":
        p.write_text("x")
        return p, [str(p), "not a sweep store"]
    if kind == "empty-folder":
        p.mkdir()
        return p, [str(p), "not a sweep store"]
    if kind == "foreign":
        import zarr

        zarr.open_group(str(p), mode="w").create_array("x", shape=(3,), dtype="f8")
        return p, [str(p), "not a sweep store"]
    shutil.copytree(finished, p)
    if kind == "partial":  # killed after the metadata, before the manifest
        shutil.rmtree(p / "done")
        return p, [str(p), "rm -r"]
    if kind == "no-attrs":  # killed before the attributes were written
        meta = json.loads((p / "zarr.json").read_text())
        meta["attributes"] = {}
        (p / "zarr.json").write_text(json.dumps(meta))
        return p, [str(p), "rm -r"]
    if kind == "missing-chunk":
        _chunk_files(p, "R")[1].unlink()
        return p, [str(p), "task"]
    if kind == "missing-class-code-chunk":  # its fill value read as a class (0, "recurrence") in 3a57fbf's stores
        _chunk_files(p, "class_code")[1].unlink()
        return p, [str(p), "task 1", "class_code", "chunk missing"]
    if kind == "missing-diverged-chunk":  # a bool array: its fill value False read as "not diverged"
        _chunk_files(p, "diverged")[0].unlink()
        return p, [str(p), "task 0", "diverged", "chunk missing"]
    if kind == "corrupt-chunk":
        f = _chunk_files(p, "R")[0]
        f.write_bytes(b"\x00garbage" * 4)
        return p, [str(p), "R"]
    if kind == "corrupt-meta":
        (p / "R" / "zarr.json").write_text("{not json")
        return p, [str(p), "R"]
    raise AssertionError(kind)


STORE_KINDS = [
    "missing",
    "a-file",
    "empty-folder",
    "foreign",
    "partial",
    "no-attrs",
    "missing-chunk",
    "missing-class-code-chunk",
    "missing-diverged-chunk",
    "corrupt-chunk",
    "corrupt-meta",
]


@pytest.mark.slow
@pytest.mark.parametrize("kind", STORE_KINDS)
def test_open_sweep_refuses_a_bad_store(tmp_path, finished, kind):
    p, names = _store_case(kind, tmp_path, finished)
    with pytest.raises(ValueError) as info:
        SX.open_sweep(p)
    for name in names:
        assert name in str(info.value)


@pytest.mark.slow
@pytest.mark.parametrize("kind", STORE_KINDS)
def test_cli_export_refuses_a_bad_store(tmp_path, capsys, finished, kind):
    p, names = _store_case(kind, tmp_path, finished)
    out = tmp_path / "o.nc"
    code, _o, err = _cli(["export", p, out], capsys)
    _assert_cli_error(code, err, names)
    assert not out.exists() and not list(tmp_path.glob("o.nc*"))


@pytest.mark.slow
@pytest.mark.parametrize(
    "which",
    ["not-nc", "under-a-file", "a-folder", "read-only", "missing-parent", "full-disk"],
)
def test_cli_export_out_refused(tmp_path, capsys, finished, monkeypatch, which):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "folder.nc").mkdir()
    out, names = {
        "not-nc": (tmp_path / "o.csv", ["o.csv", ".nc"]),
        "under-a-file": (tmp_path / "afile" / "o.nc", ["afile", "not a folder"]),
        "a-folder": (tmp_path / "folder.nc", ["folder.nc", "is a folder"]),
        "read-only": (Path("/sys/fpulib-surfaces.nc"), ["/sys", "writ"]),
        "missing-parent": (tmp_path / "no" / "o.nc", ["no", "does not exist"]),
        "full-disk": (tmp_path / "o.nc", ["o.nc", "No space left"]),
    }[which]
    if which == "full-disk":

        def full(*a, **k):
            raise OSError(28, "No space left on device")

        monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    before = _tree(tmp_path)
    code, _o, err = _cli(["export", finished, out], capsys)
    _assert_cli_error(code, err, names)
    assert _tree(tmp_path) == before


@pytest.mark.slow
def test_export_refuses_store_with_a_hole_naming_the_task(tmp_path, finished):
    p, _ = _store_case("missing-chunk", tmp_path, finished)
    with pytest.raises(ValueError, match=r"task.*draws 2\.\.3") as info:
        SX.export(p, tmp_path / "o.nc")
    assert "run the same sweep" in str(info.value)
    assert not (tmp_path / "o.nc").exists()


@pytest.mark.slow
def test_rerun_recomputes_a_deleted_chunk(tmp_path, finished, client, monkeypatch):
    """Fault injection: a finished store loses a chunk; the rerun recomputes that task only, bit for bit."""
    p, _ = _store_case("missing-chunk", tmp_path, finished)
    ran = []
    real = S._run_task
    monkeypatch.setattr(S, "_run_task", lambda plan, a, b, series: ran.append((a, b)) or real(plan, a, b, series))
    ds = S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=p, progress=False)
    ref = SX.open_sweep(finished)
    assert np.array_equal(ds["R"].values, ref["R"].values)
    assert bool(ds["done"].all())
    # the task ran in the worker process: the store's write counter says it was written twice
    assert ds["task_writes"].values.tolist() == [1, 2]


@pytest.mark.slow
def test_killed_store_creation_leaves_no_store(tmp_path, client, monkeypatch):
    """Fault injection: creation dies half way; the path holds nothing and the rerun makes the store."""
    p = tmp_path / "s.zarr"
    real = xr.Dataset.to_zarr

    def dies(self, store, *a, **k):
        real(self[["R"]], store, *a, **k)  # part of the metadata written
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_zarr", dies)
    with pytest.raises(KeyboardInterrupt):
        S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=p, progress=False)
    assert not p.exists()
    monkeypatch.setattr(xr.Dataset, "to_zarr", real)
    ds = S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=p, progress=False)
    assert bool(ds["done"].all())


_KILLED = """
import sys, time
import xarray as xr
import fpulib.scale.sweep as S
real = xr.Dataset.to_zarr

def slow(self, store, *a, **k):
    real(self[["R"]], store, *a, **k)
    print("creating", flush=True)
    time.sleep(60)

xr.Dataset.to_zarr = slow
S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, scheduler=sys.argv[2], store=sys.argv[1], progress=False)
"""


@pytest.mark.slow
def test_store_creation_killed_with_sigkill_leaves_no_store(tmp_path, client):
    """Fault injection: SIGKILL during creation; no store at the path, and the rerun clears the leftover and makes it."""
    p = tmp_path / "s.zarr"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen(
        [sys.executable, "-c", _KILLED, str(p), client.scheduler.address], stdout=subprocess.PIPE, text=True, env=env
    )
    try:
        assert child.stdout.readline().strip() == "creating"
    finally:
        child.kill()
        child.wait(timeout=30)
    assert not p.exists()
    assert list(tmp_path.glob(".s.zarr.creating-*"))  # the half-made metadata, under its temporary name
    with pytest.raises(ValueError, match="does not exist"):
        SX.open_sweep(p)
    ds = S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=p, progress=False)
    assert bool(ds["done"].all())
    assert not list(tmp_path.glob(".s.zarr.creating-*"))


@pytest.mark.slow
def test_half_made_store_of_old_code_is_refused_naming_the_command(tmp_path, finished, client):
    p, _ = _store_case("partial", tmp_path, finished)
    with pytest.raises(ValueError, match=rf"rm -r {p}"):
        S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=p, progress=False)


_HOLDER = """
import sys, time
import fpulib.scale.stores as SS
with SS.store_lock(sys.argv[1]):
    print("locked", flush=True)
    time.sleep(60)
"""


@pytest.mark.slow
def test_second_sweep_into_a_store_refused_naming_the_first(tmp_path, client):
    """Fault injection: another process holds the store; the second sweep refuses, naming its pid."""
    p = tmp_path / "s.zarr"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    holder = subprocess.Popen([sys.executable, "-c", _HOLDER, str(p)], stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(ValueError, match=rf"process {holder.pid}"):
            S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=p, progress=False)
    finally:
        holder.kill()
        holder.wait(timeout=30)
    ds = S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=p, progress=False)
    assert bool(ds["done"].all())


# --- 5. datasets ------------------------------------------------------------------------------------


def _flip_first_R(path: Path) -> None:
    """Flip the sign/exponent byte of the first finite R value in a netCDF 3 file (big-endian)."""
    with xr.open_dataset(path, engine="scipy") as ds:
        r = ds["R"].values.ravel()
    first = r[np.isfinite(r) & (r > 0.1)][0]
    raw = path.read_bytes()
    at = raw.find(np.array([first], dtype=">f8").tobytes())
    assert at > 0
    path.write_bytes(raw[:at] + bytes([raw[at] ^ 0x40]) + raw[at + 1 :])


def _dataset_case(kind, src: Path, tmp_path: Path, var_code: str) -> Path:
    p = tmp_path / "d.nc"
    if kind == "missing":
        return p
    if kind == "folder":
        p.mkdir()
        return p
    if kind == "empty":
        p.write_bytes(b"")
        return p
    if kind == "text":
        p.write_text("R,class\n0.9,recurrence\n")
        return p
    if kind == "truncated":
        raw = src.read_bytes()
        p.write_bytes(raw[: len(raw) // 2])
        return p
    if kind == "foreign":
        xr.Dataset({"x": ("i", np.arange(3.0))}, attrs={"title": "other"}).to_netcdf(p, engine="scipy")
        return p
    if kind == "flipped":
        shutil.copy(src, p)
        _flip_first_R(p)
        return p
    with xr.open_dataset(src, engine="scipy") as ds:
        ds = ds.load()
    if kind == "no-R":
        ds = ds.drop_vars("R")
    elif kind == "no-attr":
        del ds.attrs[next(a for a in ("bags", "fpulib_sweep") if a in ds.attrs)]
    elif kind == "R-range":
        ds["R"][(0,) * ds["R"].ndim] = 1.5
    elif kind == "class-code":
        ds[var_code][(0,) * ds[var_code].ndim] = 9
    ds.to_netcdf(p, engine="scipy")
    return p


DATASET_KINDS = ["missing", "folder", "empty", "text", "truncated", "foreign", "flipped", "no-R", "no-attr"]
DATASET_KINDS += ["R-range", "class-code"]
_HINTS = {
    "missing": "does not exist",
    "folder": "not a file",
    "empty": "not a netCDF",
    "text": "not a netCDF",
    "truncated": "not a netCDF",
    "foreign": "variable",
    "flipped": "R",
    "no-R": "'R'",
    "no-attr": "attribute",
    "R-range": "[0, 1]",
    "class-code": "class",
}


@pytest.mark.slow
@pytest.mark.parametrize("kind", DATASET_KINDS)
def test_load_dataset_refuses(tmp_path, kind):
    p = _dataset_case(kind, DATA / "recovery.nc", tmp_path, "class_code")
    with pytest.raises((ValueError, FileNotFoundError)) as info:
        REC.load_dataset(p)
    assert str(p) in str(info.value) and _HINTS[kind] in str(info.value)


@pytest.mark.slow
@pytest.mark.parametrize("kind", DATASET_KINDS)
def test_open_export_refuses(tmp_path, kind):
    p = _dataset_case(kind, DATA / "design_256.nc", tmp_path, "class_code")
    with pytest.raises(ValueError) as info:
        SX.open_export(p)
    assert str(p) in str(info.value) and _HINTS[kind] in str(info.value)


def test_committed_datasets_pass_the_checks():
    ds = REC.load_dataset()
    assert ds.sizes["bag"] == 100
    assert SX.open_export(DATA / "design_256.nc").sizes["draw"] == 16


# --- 6. recovery command line -------------------------------------------------------------------------

RECOVERY = [
    ("sizes-1", ["--sizes", "1"], ["sizes", ">= 2"]),
    ("sizes-huge", ["--sizes", "100000"], ["sizes", "512"]),
    ("bags-zero", ["--bags", "0"], ["bags", ">= 1"]),
    ("bags-negative", ["--bags", "-5"], ["bags", ">= 1"]),
    ("workers-zero", ["--workers", "0"], ["--workers", "1..256"]),
    ("bags-string", ["--bags", "many"], ["--bags"]),
]


@pytest.mark.parametrize(("args", "names"), [pytest.param(a, n, id=i) for i, a, n in RECOVERY])
def test_recovery_options_refused(tmp_path, capsys, no_work, args, names):
    before = _tree(tmp_path)
    code, _o, err = _cli(["recovery", "--out", tmp_path / "r.nc", *args], capsys)
    _assert_cli_error(code, err, names)
    assert _tree(tmp_path) == before


@pytest.mark.parametrize("which", ["under-a-file", "a-folder", "read-only", "not-nc"])
def test_recovery_out_refused_before_any_work(tmp_path, capsys, no_work, which):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "folder.nc").mkdir()
    out, names = {
        "under-a-file": (tmp_path / "afile" / "r.nc", ["afile", "not a folder"]),
        "a-folder": (tmp_path / "folder.nc", ["folder.nc", "is a folder"]),
        "read-only": (Path("/sys/fpulib-r.nc"), ["/sys", "writ"]),
        "not-nc": (tmp_path / "r.txt", ["r.txt", ".nc"]),
    }[which]
    before = _tree(tmp_path)
    code, _o, err = _cli(["recovery", "--out", out, "--sizes", "8", "--bags", "1"], capsys)
    _assert_cli_error(code, err, names)
    assert _tree(tmp_path) == before


# --- 7. parts files -----------------------------------------------------------------------------------

PARTS_GOOD = [
    # (id, bytes, values)
    ("bom-column", "\ufeff1.01\n0.99\n1.00\n".encode(), [1.01, 0.99, 1.00]),
    ("bom-header", "\ufeffvalue\n1.01\n0.99\n".encode(), [1.01, 0.99]),
    ("bom-row", "\ufeff1.01,0.99,1.00\n".encode(), [1.01, 0.99, 1.00]),
    ("crlf", b"1.01\r\n0.99\r\n1.00\r\n", [1.01, 0.99, 1.00]),
    ("semicolon-row", b"1.01;0.99;1.00\n", [1.01, 0.99, 1.00]),
    ("tab-row", b"1.01\t0.99\t1.00\n", [1.01, 0.99, 1.00]),
    ("semicolon-decimal-comma", b"1,01;0,99;1,00\n", [1.01, 0.99, 1.00]),
    ("tab-decimal-comma", b"1,01\t0,99\n", [1.01, 0.99]),
    ("column-decimal-comma-semicolon", b"value;\n1,01;\n0,99;\n", [1.01, 0.99]),
    ("header-row", b"C1,C2,C3\n1.01,0.99,1.00\n", [1.01, 0.99, 1.00]),
    ("trailing-separator", b"1.01;0.99;\n", [1.01, 0.99]),
    ("quoted", b'"1.01","0.99"\n', [1.01, 0.99]),
    ("exponent", b"1.01e0\n9.9E-1\n", [1.01, 0.99]),
    ("bom-crlf-header-semicolon", "\ufeffnF;\r\n1,01;\r\n0,99;\r\n".encode(), [1.01, 0.99]),
]


@pytest.mark.parametrize(("raw", "values"), [pytest.param(b, v, id=i) for i, b, v in PARTS_GOOD])
def test_parts_file_read_as_written(tmp_path, raw, values):
    p = tmp_path / "parts.csv"
    p.write_bytes(raw)
    assert read_parts(p).tolist() == values


PARTS_BAD = [
    # (id, bytes, substrings: the line and the reason)
    ("nan", b"1.0\nnan\n1.0\n", ["line 2", "not a finite"]),
    ("inf", b"1.0\n1.0\ninf\n", ["line 3", "not a finite"]),
    ("neg-inf-row", b"1.0,-inf,1.0\n", ["line 1", "not a finite"]),
    ("huge", b"1.0\n1e309\n", ["line 2", "not a finite"]),
    ("nul", b"1.0\n0.9\x00\n", ["line 2", "NUL"]),
    ("latin1", b"\xb5F\n1.0\n", ["UTF-8", "byte 0"]),
    ("utf16", "1.0\n0.9\n".encode("utf-16"), ["UTF-16", "UTF-8"]),
    ("empty", b"", ["no values"]),
    ("header-only", b"value\n", ["no values"]),
    ("two-headers", b"value\nunit\n1.0\n", ["line 2", "not a number"]),
    ("table", b"1.0,2.0\n3.0,4.0\n", ["line 1", "2 fields"]),
    ("decimal-comma-column", b"1,01\n0,99\n", ["line 1", "decimal comma"]),
    ("mixed-separators", b"1.0;0.9,1.1\n", ["line 1", "separator"]),
    ("word", b"1.0\nabout 1\n", ["line 2", "not a number"]),
    ("empty-field", b"1.0;;0.9\n", ["line 1", "empty field"]),
    ("thousands", b"1,000.5\n2,000.1\n", ["line 1"]),
]


@pytest.mark.parametrize(("raw", "names"), [pytest.param(b, n, id=i) for i, b, n in PARTS_BAD])
def test_parts_file_refused_with_line_and_reason(tmp_path, raw, names):
    p = tmp_path / "parts.csv"
    p.write_bytes(raw)
    with pytest.raises(ValueError) as info:
        read_parts(p)
    assert str(p) in str(info.value)
    for name in names:
        assert name in str(info.value)


def test_parts_file_of_10_mb_refused_unread(tmp_path, monkeypatch):
    p = tmp_path / "parts.csv"
    p.write_bytes(b"1.0\n" * (10 * 1024**2 // 4 + 1))
    monkeypatch.setattr(Path, "read_bytes", lambda self: pytest.fail("read"))
    with pytest.raises(ValueError, match="MAX_FILE_BYTES"):
        read_parts(p)


@pytest.mark.parametrize(
    ("raw", "names"),
    [
        pytest.param(b"1e300\n1e300\n1e-300\n", ["values", "tolerance"], id="huge-spread"),
        pytest.param(b"1e-320\n1e-320\n1e-320\n", ["values", "normal"], id="subnormal"),
        pytest.param(b"1.0\n0.0\n1.0\n", ["values", "> 0"], id="zero"),
        pytest.param(b"1.0\n", ["values", "2..512"], id="one-part"),
    ],
)
def test_parts_values_refused_before_work(tmp_path, monkeypatch, raw, names):
    import fpulib.studies.parts as P

    p = tmp_path / "parts.csv"
    p.write_bytes(raw)
    monkeypatch.setattr(P, "measure_chain", lambda *a, **k: pytest.fail("work started"))
    monkeypatch.setattr(P, "evaluate_placement", lambda *a, **k: pytest.fail("work started"))
    with pytest.raises(ValueError) as info:
        P.plan_parts(p, draws=2)
    for name in names:
        assert name in str(info.value)


# --- 8. the command line as a whole (subprocesses) --------------------------------------------------


@pytest.mark.slow
def test_version(run_cli):
    import fpulib

    assert run_cli("--version").stdout.strip() == f"fpulib {fpulib.__version__}"


@pytest.mark.slow
def test_io_error_is_one_line_and_debug_shows_the_traceback(tmp_path, run_cli):
    (tmp_path / "afile").write_text("x")
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)
    argv = run_cli.argv("export", tmp_path / "afile", tmp_path / "o.nc")
    plain = subprocess.run(argv, env=run_cli.env(), capture_output=True, text=True, timeout=120)
    assert plain.returncode == 2 and plain.stderr.startswith("error: ") and len(plain.stderr.splitlines()) == 1
    debug = subprocess.run([*argv, "--debug"], env=run_cli.env(), capture_output=True, text=True, timeout=120)
    assert debug.returncode == 2 and "Traceback" in debug.stderr and "error: " in debug.stderr


def test_no_import_of_main_from_the_library():
    for path in (ROOT / "fpulib").rglob("*.py"):
        if path.relative_to(ROOT / "fpulib").as_posix() in ("__main__.py", "cli.py"):
            continue  # ``python -m fpulib`` runs the command line
        text = path.read_text(encoding="utf-8")
        assert not re.search(
            r"from \.+(__main__|cli)\b|import fpulib\.(__main__|cli)|from fpulib\.(__main__|cli) ", text
        ), path


_NO_GUARD = """
import fpulib.scale.sweep as S
S.sweep({"n": 8}, 2, 0, workers=1, progress=False)
print("finished")
"""


@pytest.mark.slow
def test_sweep_in_a_script_without_main_guard_fails_at_once(tmp_path, run_cli):
    script = tmp_path / "noguard.py"
    script.write_text(_NO_GUARD)
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, str(script)], env=run_cli.env(), capture_output=True, text=True, timeout=180, cwd=tmp_path
    )
    assert time.monotonic() - t0 < 120
    assert r.returncode != 0 and "finished" not in r.stdout
    assert 'if __name__ == "__main__":' in r.stderr


def test_embedded_cluster_has_no_dashboard_unless_asked(monkeypatch):
    seen = []
    import distributed

    class Fake:
        def __init__(self, **kwargs):
            seen.append(kwargs)
            raise KeyboardInterrupt

    monkeypatch.setattr(distributed, "LocalCluster", Fake)
    for dashboard in (False, True):
        with pytest.raises(KeyboardInterrupt), S.connect(None, None, 1, dashboard=dashboard):
            pass
    # the scheduler's HTTP server on an ephemeral port either way (no 8787), its dashboard pages only when asked
    assert [k["dashboard_address"] for k in seen] == [":0", ":0"]
    assert [k["scheduler_kwargs"]["dashboard"] for k in seen] == [False, True]


# --- round 2: nothing lost (issue 32) ----------------------------------------------------------


@pytest.mark.slow
def test_a_damaged_store_exported_onto_a_good_file_leaves_the_good_file(tmp_path, finished, capsys):
    """The export is read back *before* it replaces the file: a store whose R was damaged to 1.5 is refused,
    and the good export at the same path keeps every byte."""
    import zarr

    store = tmp_path / "s.zarr"
    shutil.copytree(finished, store)
    good = tmp_path / "o.nc"
    SX.export(store, good)
    before = good.read_bytes()
    root = zarr.open_group(str(store), mode="r+")
    r = root["R"][...]
    r.flat[0] = 1.5
    root["R"][...] = r
    code, _o, err = _cli(["export", store, good], capsys)
    _assert_cli_error(code, err, ["o.nc", "R", "nothing was written"])
    assert good.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.nc", "s.zarr"]  # no temporary file left


def test_a_killed_writers_temporary_file_is_removed_by_the_next_write(tmp_path):
    """write_netcdf's temporary name carries the writer's pid: one of a process that is gone is removed."""
    from fpulib.scale.datasets import write_netcdf

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".o.nc.tmp-{pid}-deadbeef"
    stale.write_bytes(b"half a file")
    live = tmp_path / f".o.nc.tmp-{os.getppid()}-cafecafe"  # a running process's: kept
    live.write_bytes(b"being written")
    write_netcdf(xr.Dataset({"x": ("i", np.arange(3.0))}), tmp_path / "o.nc")
    assert not stale.exists() and live.exists()
    assert xr.load_dataset(tmp_path / "o.nc", engine="scipy")["x"].size == 3


def test_a_write_whose_check_fails_keeps_the_old_file(tmp_path):
    from fpulib.scale.datasets import DatasetError, write_netcdf

    path = tmp_path / "o.nc"
    path.write_bytes(b"the old, good file")

    def refuse(p):
        raise DatasetError(f"the dataset {p}: R must lie in [0, 1]")

    with pytest.raises(DatasetError, match=r"o\.nc: R must lie .*nothing was written"):
        write_netcdf(xr.Dataset({"x": ("i", np.arange(3.0))}), path, check=refuse)
    assert path.read_bytes() == b"the old, good file" and [p.name for p in tmp_path.iterdir()] == ["o.nc"]


# --- round 2: nothing hangs (issue 32) -----------------------------------------------------------


def _special(kind, tmp_path) -> Path:
    if kind == "fifo":
        p = tmp_path / "pipe.yaml"
        os.mkfifo(p)
        return p
    return Path("/dev/zero")  # reports size 0 and never ends


@pytest.mark.timeout(20)
@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_pipe_or_device_given_as_the_config_is_refused_at_once(tmp_path, capsys, no_work, kind):
    p = _special(kind, tmp_path)
    start = time.monotonic()
    code, _o, err = _cli(["sweep", p, "--dry-run"], capsys)
    _assert_cli_error(code, err, [str(p), "not a regular file"])
    assert time.monotonic() - start < 2


@pytest.mark.timeout(20)
@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_a_pipe_or_device_given_as_the_parts_file_is_refused_at_once(tmp_path, kind):
    p = _special(kind, tmp_path)
    start = time.monotonic()
    with pytest.raises(ValueError, match="not a regular file"):
        read_parts(p)
    assert time.monotonic() - start < 2


# --- round 2: loaders check what they load (issue 32) --------------------------------------------


def _edit_export(ds, kind):
    if kind == "fewer-draws":
        return ds.isel(draw=slice(0, 3)), ["'draw'", "attributes say 4"]
    if kind == "R-int32":
        return ds.assign(R=ds["R"].fillna(0).astype(np.int32)), ["R", "int32", "floating point"]
    if kind == "renamed-dim":
        return ds.rename({"draw": "sample"}), ["dimensions", "renamed"]
    if kind == "edited-seed":
        out = ds.copy()
        out.attrs["master_seed"] = "7"
        return out, ["'master_seed'", "edited"]
    if kind == "edited-draws":
        out = ds.copy()
        out.attrs["draws"] = "40"
        return out, ["'draws'", "edited"]
    raise AssertionError(kind)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["fewer-draws", "R-int32", "renamed-dim", "edited-seed", "edited-draws"])
def test_an_export_that_is_not_what_its_attributes_say_is_refused(tmp_path, finished, kind):
    ds = xr.load_dataset(finished.parent / "s.nc", engine="scipy")
    bad, names = _edit_export(ds, kind)
    p = tmp_path / "bad.nc"
    bad.to_netcdf(p, engine="scipy")
    with pytest.raises(ValueError) as info:
        SX.open_export(p)
    for name in [str(p), *names]:
        assert name in str(info.value), str(info.value)


@pytest.mark.parametrize("kind", ["fewer-bags", "R-int32", "renamed-dim"])
def test_a_recovery_dataset_that_is_not_what_its_attributes_say_is_refused(tmp_path, kind):
    ds = xr.load_dataset(DATA / "recovery_scan.nc", engine="scipy")
    if kind == "fewer-bags":
        ds, names = ds.isel(bag=slice(0, 10)), ["'bag'", "attributes say 100"]
    elif kind == "R-int32":
        ds, names = ds.assign(R=ds["R"].fillna(0).astype(np.int32)), ["R", "floating point"]
    else:
        ds, names = ds.rename({"bag": "draw"}), ["dimensions"]
    p = tmp_path / "bad.nc"
    ds.to_netcdf(p, engine="scipy")
    with pytest.raises(ValueError) as info:
        REC.load_dataset(p)
    for name in [str(p), *names]:
        assert name in str(info.value), str(info.value)


# --- round 2: the Python API and the recovery command (issue 32) -----------------------------------


@pytest.mark.parametrize("value", ["no", 0, 1, None, "False"])
def test_progress_must_be_a_bool_in_ensemble_as_in_sweep(value):
    from fpulib.ensembles.ensemble import Setting, ensemble

    with pytest.raises(TypeError, match="progress must be True or False"):
        ensemble(Setting(n=8), draws=2, progress=value)
    with pytest.raises(TypeError, match="progress must be True or False"):
        S.sweep({"n": 8}, 2, 0, progress=value)


@pytest.mark.parametrize(
    "argv, names",
    [
        (["--sizes", "8", "8"], ["'sizes'", "8", "twice"]),
        (["--sizes", "8", "16", "8"], ["'sizes'", "8", "twice"]),
    ],
)
def test_recovery_with_a_value_twice_is_refused_before_any_work(tmp_path, capsys, no_work, argv, names):
    code, _o, err = _cli(["recovery", "--out", tmp_path / "r.nc", *argv], capsys)
    _assert_cli_error(code, err, names)
    assert list(tmp_path.iterdir()) == []


# --- round 2: damaged stores are one clear line, not a traceback (issue 32) -------------------------


def _damage_store(kind, store: Path) -> list[str]:
    """Damage a copy of the finished store (N = 8, 4 draws in 2 tasks of 2) in place; the words its refusal names."""
    import zarr

    root = zarr.open_group(str(store), mode="r+")
    if kind == "batch-zero":  # was ZeroDivisionError
        root["batch"][...] = 0
        return ["'batch'", "1 to 4", "rm -r"]
    if kind == "batch-too-big":
        root["batch"][...] = 99
        return ["'batch'", "1 to 4", "rm -r"]
    if kind == "class-code-9":  # was IndexError
        root["class_code"][0] = 9
        return ["class_code", "9", "rm -r"]
    if kind == "class-code-minus-1-in-a-done-task":
        root["class_code"][1] = -1
        return ["class_code", "-1", "rm -r"]
    if kind == "R-shorter":  # was IndexError
        root["R"].resize((3,))
        return ["'R'", "(3,)", "(4,)", "rm -r"]
    if kind == "done-longer":
        root["done"].resize((5,))
        return ["'done'", "(5,)", "(2,)", "rm -r"]
    if kind == "done-int":  # export said "-4 of 2 tasks not done", resume "0 to run"
        root.create_array("done", shape=(2,), dtype="i1", overwrite=True, dimension_names=["task"])
        root["done"][...] = 3
        return ["'done'", "int8", "booleans", "rm -r"]
    if kind == "edited-grid":  # was "the engine changed since the sweep ran"
        meta = json.loads((store / "zarr.json").read_text())
        key = json.loads(meta["attributes"][SS.STORE_KEY_ATTR])
        key["args"]["grid"]["n"] = [9]
        meta["attributes"][SS.STORE_KEY_ATTR] = json.dumps(key)
        (store / "zarr.json").write_text(json.dumps(meta))
        return ["arguments", "edited", "rm -r"]
    raise AssertionError(kind)


DAMAGE_KINDS = [
    "batch-zero",
    "batch-too-big",
    "class-code-9",
    "class-code-minus-1-in-a-done-task",
    "R-shorter",
    "done-longer",
    "done-int",
    "edited-grid",
]


@pytest.mark.slow
@pytest.mark.parametrize("kind", DAMAGE_KINDS)
def test_a_damaged_store_is_refused_naming_the_array(tmp_path, finished, kind):
    p = tmp_path / "s.zarr"
    shutil.copytree(finished, p)
    names = _damage_store(kind, p)
    with pytest.raises(ValueError) as info:
        SX.open_sweep(p)
    for name in [str(p), *names]:
        assert name in str(info.value), str(info.value)


@pytest.mark.slow
@pytest.mark.parametrize("kind", DAMAGE_KINDS)
def test_a_damaged_store_is_one_error_line_in_export_and_in_resume(tmp_path, finished, capsys, no_work, kind):
    p = tmp_path / "s.zarr"
    shutil.copytree(finished, p)
    names = _damage_store(kind, p)
    code, _o, err = _cli(["export", p, tmp_path / "o.nc"], capsys)
    _assert_cli_error(code, err, [str(p), *names])
    assert not list(tmp_path.glob("*.nc")) and not list(tmp_path.glob(".o.nc*"))
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)
    code, _o, err = _cli(["sweep", cfg, "--out", p], capsys)  # the resume: refused before any work
    _assert_cli_error(code, err, [str(p), *names])


@pytest.mark.slow
@pytest.mark.parametrize("edit", ["no-span", "no-args", "not-json"])
def test_recheck_of_an_export_with_a_damaged_key_is_a_clear_error(tmp_path, finished, edit):
    ds = xr.load_dataset(finished.parent / "s.nc", engine="scipy")
    key = json.loads(ds.attrs[SX.EXPORT_KEY_ATTR])
    if edit == "no-span":  # was KeyError: 'span'
        del key["args"]["span"]
        names = ["'span'", "export it again"]
    elif edit == "no-args":
        del key["args"]
        names = ["damaged", "export it again"]
    ds.attrs[SX.EXPORT_KEY_ATTR] = "{not json" if edit == "not-json" else json.dumps(key)
    if edit == "not-json":
        names = ["damaged", "export it again"]
    p = tmp_path / "bad.nc"
    ds.to_netcdf(p, engine="scipy")
    with pytest.raises(ValueError) as info:
        SX.recheck(ds, sample=1)  # the dataset in memory, as a script would pass it
    for name in [SX.EXPORT_KEY_ATTR, *names]:
        assert name in str(info.value), str(info.value)
    with pytest.raises(ValueError) as info:
        SX.open_export(p)
    for name in [str(p), *names]:
        assert name in str(info.value), str(info.value)


# --- round 2: clear words for output paths and grids (issue 32) -------------------------------------


def test_an_empty_out_is_refused_naming_the_option(tmp_path, capsys, no_work, monkeypatch):
    monkeypatch.chdir(tmp_path)  # was "PosixPath('.') has an empty name"
    (tmp_path / "c.yaml").write_text(GOOD)
    code, _o, err = _cli(["sweep", "c.yaml", "--out", ""], capsys)
    _assert_cli_error(code, err, ["store", "empty", "results.zarr"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml"]


def test_a_symlink_loop_is_not_reported_as_missing(tmp_path, capsys, no_work):
    loop = tmp_path / "loop.zarr"
    loop.symlink_to(loop)
    (tmp_path / "c.yaml").write_text(GOOD)
    for argv in (["sweep", tmp_path / "c.yaml", "--out", loop], ["export", loop, tmp_path / "o.nc"]):
        code, _o, err = _cli(argv, capsys)
        _assert_cli_error(code, err, [str(loop), "symbolic link", "loop"])
        assert "does not exist" not in err
    nc = tmp_path / "loop.nc"
    nc.symlink_to(nc)
    with pytest.raises(ValueError, match="symbolic link that leads nowhere") as info:
        SX.open_export(nc)
    assert "does not exist" not in str(info.value)


@pytest.mark.slow
@pytest.mark.parametrize("where", ["store-in-store", "store-deeper-in-store", "export-into-store"])
def test_a_store_or_export_inside_a_store_is_refused_naming_the_store(tmp_path, finished, capsys, no_work, where):
    p = tmp_path / "A.zarr"
    shutil.copytree(finished, p)
    before = _tree(p)
    if where == "export-into-store":
        code, _o, err = _cli(["export", p, p / "x.nc"], capsys)
        _assert_cli_error(code, err, [str(p), "inside the sweep store", "outside"])
    else:
        (tmp_path / "c.yaml").write_text(GOOD)
        inner = p / "inner.zarr" if where == "store-in-store" else p / "R" / "inner.zarr"
        code, _o, err = _cli(["sweep", tmp_path / "c.yaml", "--out", inner], capsys)
        _assert_cli_error(code, err, [str(p), "inside the sweep store", "outside"])
    assert _tree(p) == before


@pytest.mark.slow
@pytest.mark.parametrize("mode", [8, 7])
def test_a_grid_whose_chain_has_no_recurrence_names_the_mode(tmp_path, capsys, no_work, mode):
    """mode = n (or n - 1) at amplitude 1 diverges in the ideal chain: the refusal names the grid's mode."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"grid:\n  n: 8\n  mode: {mode}\ndraws: 2\n")
    code, _o, err = _cli(["sweep", cfg, "--dry-run"], capsys)
    _assert_cli_error(code, err, ["grid setting", f"mode={mode}", "lower mode", "t_end"])


# --- round 2: SIGTERM is handled like Ctrl-C (issue 32) ----------------------------------------------


@pytest.mark.long
@pytest.mark.timeout(240)
@pytest.mark.skipif(os.name != "posix", reason="SIGTERM to a child process")
def test_sigterm_during_a_sweep_is_one_line_and_leaves_no_lock(tmp_path, run_cli):
    """``kill PID`` of a sweep (N = 8 on the embedded cluster, 127.0.0.1): one line, exit 143, the lock
    released, no "leaked semaphore" noise; the rerun resumes to the end."""
    config = tmp_path / "c.yaml"
    config.write_text("grid:\n  n: 8\ndraws: 24\nseed: 1\nbatch: 1\nt_end: 400000\n")
    store = tmp_path / "t.zarr"
    cmd = run_cli.argv("sweep", config, "--out", store, "--workers", "1", "--no-progress")
    proc = subprocess.Popen(cmd, env=run_cli.env(), cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None and not (store / "done").exists():
            time.sleep(0.05)
        time.sleep(1.0)  # some tasks under way
        sent = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
    if proc.returncode == 0:
        pytest.skip("the sweep finished before SIGTERM landed")
    assert proc.returncode == 143, err[-2000:]
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines == ["terminated (SIGTERM): every finished task is kept; run the same command again to resume"], err
    assert took < 30
    assert not list(tmp_path.glob(".t.zarr.lock"))  # no stale lock
    rerun = run_cli("sweep", config, "--out", store, "--workers", "1", "--no-progress", timeout=180)
    assert rerun.returncode == 0 and "leaked" not in rerun.stderr
    assert bool(xr.open_zarr(store, consolidated=False)["done"].all())


# --- round 2: estimates that mean something (issue 32) -----------------------------------------------


def _dry_run_hours(tmp_path, capsys, extra: str) -> float:
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"grid:\n  n: 32\ndraws: 10\n{extra}")
    code, out, err = _cli(["sweep", cfg, "--dry-run"], capsys)
    assert code == 0, err
    return float(re.search(r"estimated ([0-9.e+-]+) core-hours", out).group(1))


def test_the_dry_runs_estimate_follows_dt_method_and_run_length(tmp_path, capsys, no_work):
    """Was: ``dt: 1e-3`` printed the core-hours of the default run."""
    base = _dry_run_hours(tmp_path, capsys, "")
    assert _dry_run_hours(tmp_path, capsys, "dt: 0.05\n") > 5 * base  # 10x the steps of dt 0.5
    assert _dry_run_hours(tmp_path, capsys, "method: leapfrog\ndt: 0.05\n") < _dry_run_hours(
        tmp_path, capsys, "dt: 0.05\n"
    )  # one force evaluation a step, not bm6's 11
    assert _dry_run_hours(tmp_path, capsys, "t_end: 120000\nspan: null\n") > 4 * base  # 8x the run of 1.5 T_R
    assert _dry_run_hours(tmp_path, capsys, "sample_every: 0.5\n") > base  # 10x the samples


@pytest.mark.slow
@pytest.mark.timeout(300)
@pytest.mark.parametrize(
    "n, options",
    [
        (32, {}),
        (32, {"dt": 0.05}),
        (32, {"method": "leapfrog", "dt": 0.1}),
        (32, {"method": "yoshida4", "dt": 0.2}),
        (32, {"method": "bm4", "dt": 0.5, "t_end": 40000.0, "sample_every": 1.0}),
        (64, {"dt": 0.25, "t_end": 70000.0}),
    ],
)
def test_the_estimate_is_within_2x_of_the_measured_time(n, options):
    """check_sweep's estimate (what --dry-run prints) against the CPU time of the sweep's own task runner
    on the same plan, in this process (one core).

    The model's shape is what this test holds to 2x: the estimate of each run over the estimate of the
    paper's run at N = 32 (the run :data:`fpulib.scale.grid.COST_C` is calibrated on), against the same
    ratio of their measured times, each the best of three interleaved timings.  A ratio does not move
    with the CPU's speed or with a sibling hyperthread's load (the stop-34 CI measured this test's
    dt = 0.05 run at 2.0x this machine's CPU time, and its base run too).  The absolute calibration,
    which does move with the CPU, is held to an order of magnitude (8x either way)."""
    draws = 16

    def plan_and_estimate(n, options):
        est = S.check_sweep({"n": n}, draws, 0, progress=False, **options)["core_hours"] * 3600
        plan = S._prepare(S.SweepSpec({"n": n}, draws, 0, progress=False, **options)).plans[0]
        S._run_task(plan, 0, 1, None)  # compiled and warm
        return plan, est

    def best(plan):
        start = time.process_time()
        S._run_task(plan, 0, draws, None)
        return time.process_time() - start

    base_plan, base_est = plan_and_estimate(32, {})
    plan, est = plan_and_estimate(n, options)
    base_times, times = [], []
    for _ in range(3):
        base_times.append(best(base_plan))
        times.append(best(plan))
    base_measured, measured = min(base_times), min(times)
    shape = (est / base_est) / (measured / base_measured)
    assert 0.5 < shape < 2.0, (
        f"estimate {est:.3g} s over the paper's run's {base_est:.3g} s, against measured {measured:.3g} s "
        f"over {base_measured:.3g} s of CPU"
    )
    assert 1 / 8 < est / measured < 8, f"estimated {est:.3g} s, measured {measured:.3g} s of CPU"


# --- round 2: the parts reader reads RFC 4180 quoting, thousands separators, inline comments (issue 32) ----

PARTS_GOOD_2 = [
    ("quoted-decimal-commas", b'"1,01","0,99","1,02"\n', [1.01, 0.99, 1.02]),  # was six values
    ("quoted-thousands", b'"1,020.5"\n"980.25"\n', [1020.5, 980.25]),  # was two values
    ("quoted-thousands-row", b'"1,020.5","1,000.0",990\n', [1020.5, 1000.0, 990.0]),
    ("inline-comment-first-line", b"1.01 // C1\n0.99 // C2\n", [1.01, 0.99]),  # was taken for a header
    ("hash-comment-first-line", b"1.01 # C1\n0.99\n", [1.01, 0.99]),
    ("quoted-hash-is-no-comment", b'"part #1"\n1.01\n0.99\n', [1.01, 0.99]),
    ("escaped-quote-header", b'"the ""C"" column"\n1.01\n', [1.01]),
    ("quoted-header-with-comma", b'"value, nF"\n1.01\n0.99\n', [1.01, 0.99]),
    ("excel-sep-line", b"sep=;\n1,01\n0,99\n", [1.01, 0.99]),
    ("excel-sep-line-comma-row", b"sep=,\n1,01\n", [1.0, 1.0]),  # declared: two values
    ("semicolon-quoted-decimal", b'"1,01";"0,99"\n', [1.01, 0.99]),
    ("comma-row-of-integers", b"100,101,99\n", [100.0, 101.0, 99.0]),
]


@pytest.mark.parametrize(("raw", "values"), [pytest.param(b, v, id=i) for i, b, v in PARTS_GOOD_2])
def test_parts_file_quoting_thousands_and_comments_read_as_meant(tmp_path, raw, values):
    p = tmp_path / "parts.csv"
    p.write_bytes(raw)
    assert read_parts(p).tolist() == values


PARTS_BAD_2 = [
    ("one-line-decimal-comma", b"1,01\n", ["line 1", "'1,01'", "ambiguous", "sep="]),  # was 1 and 1
    ("comment-then-decimal-comma", b"# caps\n1,5\n", ["line 2", "ambiguous"]),
    ("leading-zero-row", b"1,01,02\n", ["line 1", "ambiguous"]),
    ("quoted-thousands-or-decimal", b'"1,020"\n"1,030"\n', ["line 1", "'1,020'", "ambiguous", "'.'"]),
    ("unclosed-quote", b'"1.01\n0.99\n', ["line 1", "not closed"]),
    ("text-after-quote", b'"1.01"x,0.99\n', ["line 1", "after a closing double quote"]),
    ("unquoted-thousands", b"1,020.5\n", ["line 1"]),
]


@pytest.mark.parametrize(("raw", "names"), [pytest.param(b, n, id=i) for i, b, n in PARTS_BAD_2])
def test_parts_file_ambiguous_lines_refused_naming_the_line(tmp_path, raw, names):
    p = tmp_path / "parts.csv"
    p.write_bytes(raw)
    with pytest.raises(ValueError) as info:
        read_parts(p)
    for name in [str(p), *names]:
        assert name in str(info.value), str(info.value)


# --- round 2: fill values never pass for data (issue 32) ---------------------------------------------


@pytest.mark.slow
def test_the_class_codes_fill_value_is_not_computed(finished):
    """An unwritten draw of the store reads as NOT_COMPUTED, never as a class (0 is "recurrence")."""
    import zarr

    from fpulib.ensembles.recurrence import CLASSES
    from fpulib.scale.datasets import NOT_COMPUTED

    root = zarr.open_group(str(finished), mode="r")
    assert int(root["class_code"].fill_value) == NOT_COMPUTED
    assert NOT_COMPUTED not in range(len(CLASSES))


@pytest.mark.slow
@pytest.mark.parametrize("var", ["class_code", "diverged"])
def test_a_deleted_chunk_of_a_complete_store_is_recomputed_on_resume(tmp_path, finished, client, var):
    """Fault injection: a complete store loses a chunk of an integer or bool array; the resume recomputes that
    task (the write counter says so) and ends bit for bit as the store before, class codes included."""
    p = tmp_path / "s.zarr"
    shutil.copytree(finished, p)
    _chunk_files(p, var)[1].unlink()
    ds = S.sweep({"n": 8, "percent": 2.0}, 4, 0, batch=2, client=client, store=p, progress=False)
    ref = SX.open_sweep(finished)
    assert ds["task_writes"].values.tolist() == [1, 2]
    for name in SS.CHUNKED_VARS:
        assert np.array_equal(ds[name].values, ref[name].values, equal_nan=ds[name].dtype.kind == "f"), name


# --- round 2: every refusal within 2 s, also for a huge N (issue 32) -------------------------------------

_TIMED = {
    "ensemble-4096": "ensemble(Setting(n=4096), draws=100000)",
    "ensemble-2048": "ensemble(Setting(n=2048), draws=100000)",
    "ensemble-t_end": "ensemble(Setting(n=1024), draws=100000, t_end=1e8)",
    "sweep-api-4096": "sweep({'n': 4096}, 4, 0, store=None, progress=False)",
    # the last setting's refusal before the first one's T_R (N = 512: minutes to search)
    "sweep-api-512-4096": "sweep({'n': [512, 4096]}, 4, 0, store=None, progress=False)",
    "dry-run-4096": "main(['sweep', CFG, '--dry-run'])",
    "run-4096": "main(['sweep', CFG, '--out', OUT])",
    "dry-run-3500": "main(['sweep', CFG3500, '--dry-run'])",
    "dry-run-2048-memory": "main(['sweep', CFG2048, '--dry-run'])",
}
_TIMED_NAMES = {
    "ensemble-4096": ["GB", "MAX_ENSEMBLE_BYTES", "estimate"],
    "ensemble-2048": ["GB", "MAX_ENSEMBLE_BYTES", "estimate"],
    "ensemble-t_end": ["GB", "MAX_ENSEMBLE_BYTES"],
    "sweep-api-4096": ["n=4096", "1e+05 T_1", "smaller n"],
    "sweep-api-512-4096": ["n=4096", "1e+05 T_1", "smaller n"],
    "dry-run-4096": ["error: ", "n=4096", "1e+05 T_1", "smaller n"],
    "run-4096": ["error: ", "n=4096", "1e+05 T_1", "smaller n"],
    "dry-run-3500": ["error: ", "n=3500", "1e+05 T_1", "smaller n"],
    "dry-run-2048-memory": ["error: ", "GB (on T_R's estimate, not computed)", "MAX_ENSEMBLE_BYTES"],
}
_CHILD = """
import sys, time
from fpulib.ensembles.ensemble import Setting, ensemble
from fpulib.scale.sweep import sweep
from fpulib.cli import main
CFG, CFG3500, OUT, CFG2048 = sys.argv[1:5]
t = time.monotonic()
try:
    code = {call}
except ValueError as exc:
    print("ValueError:", exc, file=sys.stderr)
    code = "raised"
print(f"took {{time.monotonic() - t:.3f}} code {{code}}")
"""


@pytest.mark.slow
@pytest.mark.parametrize("case", list(_TIMED))
def test_a_huge_n_is_refused_within_2_s(tmp_path, case):
    """The cheap refusals come before T_R's simulation (days at N = 4096): each refusal in <= 2 s (timed in a
    child process after its imports, killed after 60 s; the code of 3a57fbf simulated T_R first)."""
    cfg, cfg3500 = tmp_path / "c.yaml", tmp_path / "c3500.yaml"
    cfg.write_text("grid:\n  n: 4096\ndraws: 4\n")
    cfg3500.write_text("grid:\n  n: 3500\ndraws: 4\n")
    cfg2048 = tmp_path / "c2048.yaml"  # T_R is searchable (~8e4 T_1, hours to simulate); one task is too large
    cfg2048.write_text("grid:\n  n: 2048\ndraws: 100000\nbatch: 100000\n")
    env = {**os.environ, "FPULIB_CACHE_DIR": str(tmp_path / "cache")}
    try:
        res = subprocess.run(
            [sys.executable, "-c", _CHILD.format(call=_TIMED[case]), cfg, cfg3500, tmp_path / "o.zarr", cfg2048],
            capture_output=True, text=True, timeout=60, env=env, cwd=tmp_path,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        pytest.fail(f"{case}: no answer within 60 s (T_R simulated before the refusal)")
    took = re.search(r"took ([0-9.]+) code (\S+)", res.stdout)
    assert took, res.stdout + res.stderr
    assert float(took[1]) <= 2.0, (took[1], res.stderr[-500:])
    assert took[2] in ("2", "raised"), res.stdout + res.stderr
    for name in _TIMED_NAMES[case]:
        assert name in res.stderr, (name, res.stderr[-800:])
    assert not (tmp_path / "o.zarr").exists()
