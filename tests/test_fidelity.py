"""Tests of fpulib.studies.fidelity: the solver-fidelity runs, their energy error and their E_k error, the
definitions it shares with ``benchmarks/run_benchmarks.py`` (its package ``benchmarks/suite/``) and the benchmark's ``results.json``."""

from __future__ import annotations

import importlib
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import fpulib as F
import fpulib.studies.fidelity as FI
from fpulib.studies.fidelity import (
    BENCHMARK_ROW_KEYS,
    BENCHMARK_SCHEMA,
    REFERENCE,
    SCIPY_DEFAULT_ATOL,
    FidelityRun,
    benchmark_errors,
    ek_error,
    energy_error,
    read_benchmark_results,
    run_solver,
    scipy_atol,
    write_benchmark_results,
)

ROOT = Path(__file__).resolve().parents[1]

N, ALPHA = 16, 0.25


def _hand_hamiltonian(x, v, alpha):
    """H of Eq. 1 with fixed ends, written out independently: Σ v²/2 + Σ_bonds (r²/2 + α r³/3)."""
    x = np.atleast_2d(x)
    v = np.atleast_2d(v)
    padded = np.concatenate([np.zeros((len(x), 1)), x, np.zeros((len(x), 1))], axis=1)
    r = padded[:, 1:] - padded[:, :-1]
    return 0.5 * (v * v).sum(axis=1) + (0.5 * r * r + alpha * r**3 / 3.0).sum(axis=1)


@pytest.fixture(scope="module")
def chain():
    return F.eq1_homogeneous(N, ALPHA)


@pytest.fixture(scope="module")
def short(chain):
    """A short window: 20 T_1 of the N = 16 chain, sampled every T_1/4."""
    t1 = F.fundamental_period(N)
    return 20 * t1, t1 / 4


@pytest.mark.slow
def test_run_matches_simulate(chain, short):
    t_end, every = short
    for method, options in (("bm6", {"dt": 0.5}), ("RK45", {"rtol": 1e-6})):
        out = run_solver(chain, t_end, every, method, repeats=1, **options)
        direct = F.simulate(
            chain, t_end, every, method=method, **options, **({"atol": 1e-8} if "rtol" in options else {})
        )
        np.testing.assert_array_equal(out["t"], direct.t)
        e = F.mode_energies(direct.x, direct.v)
        np.testing.assert_allclose(out["energies"], e[:, :4], rtol=1e-13, atol=1e-16)
        np.testing.assert_allclose(out["total"], e.sum(axis=1), rtol=1e-13)
        assert int(out["status"]) == 0
        assert int(out["nfev"]) == direct.nfev
        assert float(out["seconds"]) > 0.0


def test_scipy_default_pairs_default_atol(chain, short):
    t_end, every = short
    assert scipy_atol(1e-3) == SCIPY_DEFAULT_ATOL
    assert scipy_atol(1e-8) == pytest.approx(1e-10)
    out = run_solver(chain, t_end, every, "RK45", repeats=1)  # SciPy's defaults: rtol 1e-3, atol 1e-6
    direct = F.simulate(chain, t_end, every, method="RK45", rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose(out["energies"][:, 0], F.mode_energies(direct.x, direct.v)[:, 0], rtol=1e-13)


def test_energy_error_against_hand_hamiltonian(chain, short):
    t_end, every = short
    res = F.simulate(chain, t_end, every, method="RK45", rtol=1e-4, atol=1e-6)  # loose on purpose: H drifts
    h = _hand_hamiltonian(res.x, res.v, ALPHA)
    h0 = _hand_hamiltonian(chain.x0, chain.v0, ALPHA)[0]
    expected = np.abs(h - h0) / h0
    got = energy_error(chain, res.x, res.v)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-15)
    assert got[0] == 0.0 and got[-1] > 1e-8  # the loose run does drift
    out = run_solver(chain, t_end, every, "RK45", rtol=1e-4, atol=1e-6, repeats=1)
    np.testing.assert_allclose(out["h_error"], expected, rtol=1e-9, atol=1e-15)


def test_energy_error_refuses_non_conservative():
    lin = np.linspace(0.99, 1.01, N)
    with pytest.raises(ValueError, match="not conservative"):
        ch = F.eq2_symmetric(N, ALPHA, linear=lin)
        energy_error(ch, ch.x0[None], ch.v0[None])


def _as_run(out, chain, t_rec, t1, method, **options):
    if not options:
        options = {"dt": 0.5} if method in ("bm6", "yoshida4") else {"rtol": 1e-3, "atol": 1e-6}
    return FidelityRun.from_arrays(out, chain, method=method, t_recurrence=t_rec, t1=t1, **options)


@pytest.mark.slow
def test_tight_rk45_and_default_agree_with_dop853(chain, short):
    t_end, every = short
    t1 = F.fundamental_period(N)
    ref = _as_run(run_solver(chain, t_end, every, **REFERENCE, repeats=1), chain, t_end, t1, "DOP853")
    tight = _as_run(run_solver(chain, t_end, every, "RK45", rtol=1e-9, repeats=1), chain, t_end, t1, "RK45")
    default = _as_run(run_solver(chain, t_end, every, "bm6", repeats=1), chain, t_end, t1, "bm6")
    loose = _as_run(run_solver(chain, t_end, every, "RK45", repeats=1), chain, t_end, t1, "RK45")
    # ek_error over the whole short run (window 1 "T_R" = t_end here), relative to ΣE(0)
    e_tight, e_default, e_loose = (ek_error(r, ref, until=1.0) for r in (tight, default, loose))
    assert e_tight < 1e-6
    assert e_default < 1e-7
    assert e_loose > 10 * e_tight  # the metric does see a loose solver
    # the same number by hand, on E_1
    hand = np.max(np.abs(tight.energies[:, 0] - ref.energies[:, 0])) / ref.e0
    assert hand <= e_tight and hand > 0.0
    # the symplectic default keeps H to far better than a loose RK45
    assert default.max_h_error < 1e-8 < loose.max_h_error


def test_ek_error_needs_common_samples(chain, short):
    t_end, every = short
    t1 = F.fundamental_period(N)
    a = _as_run(run_solver(chain, t_end, every, "bm6", repeats=1), chain, t_end, t1, "bm6")
    b = _as_run(run_solver(chain, t_end, every / 2, "bm6", repeats=1), chain, t_end, t1, "bm6")
    assert ek_error(a, a, until=1.0) == 0.0
    with pytest.raises(ValueError, match="sample times"):
        ek_error(b, a, until=1.0)
    stopped = FidelityRun(**{**a.__dict__, "status": 1})
    assert math.isnan(ek_error(stopped, a, until=1.0))
    for bad in (0.0, -1.0, math.inf):  # a time in T_R, named as such (not the recurrence window's half-width)
        with pytest.raises(ValueError, match=r"^until must be"):
            ek_error(a, a, until=bad)


def test_bad_options_raise(chain, short):
    t_end, every = short
    with pytest.raises(ValueError, match="method"):
        run_solver(chain, t_end, every, "rk45")
    with pytest.raises(ValueError, match="rtol and atol"):
        run_solver(chain, t_end, every, "bm6", rtol=1e-6)
    with pytest.raises(ValueError, match="dt applies"):
        run_solver(chain, t_end, every, "RK45", dt=0.5)
    with pytest.raises(ValueError, match="rtol"):
        run_solver(chain, t_end, every, "LSODA", rtol=0.0)


# --------------------------------------------------------------------------- structured settings


@pytest.mark.slow
def test_run_settings_are_fields(chain, short):
    t_end, every = short
    t1 = F.fundamental_period(N)
    scheme = _as_run(run_solver(chain, t_end, every, "bm6", dt=0.25, repeats=1), chain, t_end, t1, "bm6", dt=0.25)
    assert (scheme.parameter, scheme.value, scheme.dt, scheme.rtol, scheme.atol) == ("dt", 0.25, 0.25, None, None)
    assert 0.24 < scheme.used_dt <= 0.25 and scheme.setting_label == "dt 0.25"
    assert scheme.label == f"bm6, dt {scheme.used_dt:.3g}"
    out = run_solver(chain, t_end, every, "RK45", rtol=1e-6, repeats=1)
    scipy = _as_run(out, chain, t_end, t1, "RK45", rtol=1e-6, atol=1e-8)
    assert (scipy.parameter, scipy.value, scipy.dt, scipy.atol) == ("rtol", 1e-6, None, 1e-8)
    assert math.isnan(scipy.used_dt) and scipy.label == "RK45, rtol 1e-06"
    default = _as_run(run_solver(chain, t_end, every, "RK45", repeats=1), chain, t_end, t1, "RK45")
    assert default.label == "RK45, rtol 0.001 (SciPy default)"
    with pytest.raises(ValueError, match="needs dt"):
        _as_run(out, chain, t_end, t1, "bm6", rtol=1e-6, atol=1e-8)
    with pytest.raises(ValueError, match="needs rtol and atol"):
        _as_run(out, chain, t_end, t1, "RK45", rtol=1e-6)


# --------------------------------------------------------------------------- one definition, shared


SUITE = ROOT / "benchmarks" / "suite"


@pytest.fixture(scope="module")
def bench():
    """The benchmark's modules (``benchmarks/suite/``; nothing runs at import), by name."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        return {p.stem: importlib.import_module(f"suite.{p.stem}") for p in sorted(SUITE.glob("*.py"))}
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))


def test_benchmark_and_chapter_share_the_definitions(bench):
    for name in (
        "N",
        "ALPHA",
        "MODES",
        "REFERENCE",
        "SCIPY_DEFAULT_RTOL",
        "SCIPY_DEFAULT_ATOL",
        "ONCE_ABOVE",
        "best_of",
        "mode_energy_error",
        "scipy_atol",
        "machine",
        "write_benchmark_results",
    ):
        users = [m for m in bench.values() if hasattr(m, name)]
        assert users and all(getattr(m, name) is getattr(FI, name) for m in users), name
    assert bench["config"].FULL.window == FI.ERROR_WINDOW
    for path in [ROOT / "benchmarks" / "run_benchmarks.py", *SUITE.glob("*.py")]:
        source = path.read_text()
        for own in ("def timed", "def scipy_atol", "REFERENCE = ", "MODES = ", "SCIPY_DEFAULT_RTOL, ", "ONCE_ABOVE = "):
            assert own not in source, (path.name, own)
    chapter = "".join(
        "".join(c["source"])
        for c in json.loads((ROOT / "book" / "08_solver_fidelity.ipynb").read_text())["cells"]
        if c["cell_type"] == "code"
    )
    assert 'benchmark_errors("../benchmarks/results.json")' in chapter
    assert ".setting" not in chapter.replace(".setting_label", "")  # the fields, not a parsed string


def test_best_of_and_the_error_metric():
    calls = []

    def fn():
        calls.append(1)
        return len(calls)

    seconds, runs, out = FI.best_of(fn, 3, math.inf)
    assert runs == 3 and len(calls) == 3 and out in (1, 2, 3) and seconds >= 0.0
    calls.clear()
    assert FI.best_of(fn, 3, 0.0)[1:] == (1, 1)  # one call when the first already took >= once_above
    with pytest.raises(ValueError, match="repeats must be >= 1"):
        FI.best_of(fn, 0)
    a = np.array([[1.0, 2.0], [3.0, 4.0]])
    b = a + np.array([[0.0, -0.5], [0.25, 0.0]])
    assert FI.mode_energy_error(a, b, 2.0) == 0.25
    with pytest.raises(ValueError, match="same non-empty shape"):
        FI.mode_energy_error(a, b[:1], 2.0)
    with pytest.raises(ValueError, match="e0 must be > 0"):
        FI.mode_energy_error(a, b, 0.0)


# --------------------------------------------------------------------------- benchmarks/results.json


def _rows(bench):
    Row = bench["work_precision"].Row
    nan = math.nan
    return [
        Row("bm6", "0.5 (0.4925)", 0.057, 3, 1491804, 3.4e-9, 2.1e-12, 0.961, 0.999, "scheme", "", 0.5, 0.4925),
        Row("bm6", "1", 0.01, 1, 10, nan, nan, nan, nan, "scheme", "barrier crossed", 1.0, 0.98),
        Row("RK45", "0.001 (atol 1e-06, SciPy default)", 7.8, 1, 856448, 2.6e-2, 3.2, 0.291, 4.167, "scipy", "", rtol=1e-3, atol=1e-6),
        Row("LSODA", "1e-10", 85.0, 1, 1.2e7, 8.4e-6, 3e-6, nan, nan, "scipy", "extrapolated from 5% (errors: lower bounds)", rtol=1e-10, atol=1e-12),
        Row("DOP853 (reference)", "1e-12 (atol 1e-14)", 14.2, 1, 1856489, 1.3e-10, 7e-11, 0.961, 0.999, "reference", "x", rtol=1e-12, atol=1e-14),
    ]  # fmt: skip


def test_results_json_round_trip_from_the_writer(tmp_path, bench):
    path = write_benchmark_results(
        tmp_path / "results.json", {"git": "abc", "schema": 99}, [r.as_json() for r in _rows(bench)]
    )
    doc = read_benchmark_results(path)
    assert doc["schema"] == BENCHMARK_SCHEMA and doc["git"] == "abc"  # meta cannot override the schema
    assert [r["method"] for r in doc["rows"]] == ["bm6", "bm6", "RK45", "LSODA", "DOP853"]
    assert doc["rows"][1]["ek_error"] is None and doc["rows"][3]["extrapolated"] is True
    assert doc["rows"][4]["kind"] == "reference" and doc["rows"][2]["atol"] == 1e-6 and doc["rows"][0]["rtol"] is None
    # measured, not extrapolated, not the reference: keyed on (method, nominal dt or rtol)
    assert benchmark_errors(path) == {("bm6", 0.5): 3.4e-9, ("RK45", 1e-3): 2.6e-2}
    json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))


def test_results_json_refuses_bad_files(tmp_path, bench):
    with pytest.raises(FileNotFoundError, match=r"missing\.json not found: run benchmarks/run_benchmarks\.py"):
        benchmark_errors(tmp_path / "missing.json")
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text('{"schema": 1, "rows": [')
    with pytest.raises(ValueError, match=r"corrupt\.json are not valid JSON"):
        benchmark_errors(corrupt)
    good = write_benchmark_results(tmp_path / "good.json", {}, [r.as_json() for r in _rows(bench)])
    doc = json.loads(good.read_text())
    for name, change, match in (
        ("old", {"schema": BENCHMARK_SCHEMA - 1}, "schema 0, this fpulib reads schema 1"),
        ("none", {"schema": None}, "schema None"),
        ("norows", {"rows": {}}, "'rows' must be a list"),
        ("key", {"rows": [{k: v for k, v in doc["rows"][0].items() if k != "ek_error"}]}, r"rows\[0\] must have"),
        ("type", {"rows": [{**doc["rows"][0], "dt": "0.5"}]}, r"rows\[0\]\['dt'\] = '0.5' has the wrong type"),
        ("bool", {"rows": [{**doc["rows"][0], "runs": True}]}, "wrong type"),
    ):
        bad = tmp_path / f"{name}.json"
        bad.write_text(json.dumps({**doc, **change}))
        with pytest.raises(ValueError, match=match):
            benchmark_errors(bad)
    (tmp_path / "list.json").write_text("[]")
    with pytest.raises(ValueError, match="expected a JSON object"):
        read_benchmark_results(tmp_path / "list.json")
    with pytest.raises(ValueError, match="must have exactly the keys"):
        write_benchmark_results(tmp_path / "w.json", {}, [{"method": "bm6"}])
    assert set(_rows(bench)[0].as_json()) == set(BENCHMARK_ROW_KEYS)


def test_committed_results_json_matches_the_report():
    """The committed results.json and results.md come from one run: every E_k error agrees to the digits shown."""
    doc = read_benchmark_results(ROOT / "benchmarks" / "results.json")
    assert doc["report"] == "results.md" and not doc["quick"] and "a" in doc["sections"]
    report = (ROOT / "benchmarks" / "results.md").read_text()
    assert doc["date"] in report and doc["git"] in report
    section = report.split("## (a)")[1].split("## (b)")[0]
    first = section[section.index("\n| ") + 1 :].split("\n\n")[0]  # the work–precision table (the step table follows)
    table = [line for line in first.splitlines() if line.startswith("| ")][1:]
    assert len(table) == len(doc["rows"]) > 20
    for line, row in zip(table, doc["rows"], strict=True):
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[0].removesuffix(" (reference)") == row["method"] and cells[1] == row["setting"]
        shown = "—" if row["ek_error"] is None else f"{row['ek_error']:.1e}"
        assert re.sub("^≥ ", "", cells[4]) == shown, (cells, row)
        assert cells[3] == f"{row['nfev']:,.0f}"


def test_a_partial_rerun_keeps_the_other_sections_rerun_lines(bench):
    """Rerunning (e) replaces (e)'s block and rerun line, and keeps the line of the (a) rerun that results.json names."""
    head = "# fpulib benchmarks\n\n- date: D0\n- C compiler: gcc\n"
    a_line = "- rerun of section (a) only: DA, `cmd --sections a`, git aaa, load average at start 1.00\n"
    old = (
        head
        + a_line
        + "- rerun of section (e) only: DE, `x`, git old\n\n## (a) A\nold a\n\n## (e) E\nold e\n\n## Summary\n"
    )
    new = "# x\n\n## (e) E\nnew e\n\n## Summary\n"
    info = {
        "date": "DE2",
        "command": "cmd --sections e",
        "load_start": (2.0, 2.0, 2.0),
        "git": "eee",
        "git_dirty": False,
    }
    out = bench["report"].splice(old, new, "e", info)
    assert a_line in out and "old a" in out and "new e" in out and "old e" not in out
    assert "git old" not in out and out.count("- rerun of section (e) only: DE2") == 1
    assert out.index(a_line) < out.index("- rerun of section (e)")
    both = bench["report"].splice(out, "# x\n\n## (a) A\nnew a\n\n## (e) E\nnewer e\n\n## Summary\n", "ae", info)
    assert a_line not in both and "- rerun of sections (a), (e) only: DE2" in both
