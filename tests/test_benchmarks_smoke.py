"""The benchmark scripts still run against the engine (their --quick smoke mode), so a renamed engine name or
an ISA assumption fails here and not in the next full benchmark run.

``run_benchmarks.py --quick`` runs once per session (the module's ``quick_run`` fixture), every check
reading its report and JSON.  On x86-64 that run is on the AVX2 side: this CPU's own where it has no
AVX-512, else with AVX-512 masked off (:data:`suite.common.AVX2_TARGET`: numba for Haswell's features, gcc
with ``-mno-avx512f``), the instruction set the rest of the suite does not run the benchmark on."""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from suite.common import AVX2_TARGET, C_PEAK_SOURCE, attach_report, parse_peaks  # noqa: E402

GCC = shutil.which("gcc")
X86 = os.uname().machine in ("x86_64", "AMD64")
CPU_FLAGS = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").is_file() else ""
#: The quick run masks AVX-512 off where the CPU has it, so that it runs on the AVX2 side on every x86-64.
MASKED = X86 and "avx512f" in CPU_FLAGS


def _run_quick(script, env_extra, tmp_path, *args, timeout=540):
    env = {**os.environ, "PYTHONPATH": str(ROOT), **env_extra}
    if env_extra.get("NUMBA_CPU_NAME"):  # numba caches per target; keep this one's apart from the shared cache
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
    return subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), "--quick", *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """The one ``run_benchmarks.py --quick`` of the session, written to a report and its JSON:
    ``(completed process, report path)``."""
    tmp = tmp_path_factory.mktemp("quick")
    env = AVX2_TARGET if MASKED else {}
    out = _run_quick("run_benchmarks.py", env, tmp, "--output", str(tmp / "quick.md"), timeout=840)
    assert out.returncode == 0, out.stderr[-3000:]
    return out, tmp / "quick.md"


def _summary(report: str) -> dict[str, str]:
    """``{requirement: measured}`` of the report's Summary table."""
    rows = {}
    for line in report.split("## Summary", 1)[-1].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0] not in ("requirement", "---"):
            rows[cells[0]] = cells[2]
    return rows


def _number(text: str) -> float:
    return float(re.match(r"[-+0-9.e]+", text.replace(",", "")).group(0).rstrip("."))


def _check_report(report: str) -> None:
    """What a quick run measures that can be wrong whatever the load: bits, and ratios in sane ranges."""
    summary = _summary(report)
    assert _number(summary["C and numba agree on E_1, relative (b)"]) <= 1e-10
    assert 0.2 <= _number(summary["numba kernel ÷ fastest plain C of the same scheme and rounding (b)"]) <= 5
    assert 0.2 <= _number(summary["batch kernel ÷ its plain C twin (e)"]) <= 5
    # (a)'s SciPy ratio is not checked: a quick run's SciPy rows are short extrapolated pieces, and with a
    # cold numba cache (the masked run) the ratio can read 0×; the full benchmark reports it
    assert 0.5 <= _number(summary["batch kernel, ns per oscillator-step per draw, N = 64, bm6 dt 0.5 (e)"]) <= 100
    # every lane of the batch kernel and of its C twin is the scalar kernel's E_1, bit for bit
    kernels = ("| numba scalar kernel |", "| numba batch kernel, ", "| plain C twin, ")
    lanes = [line for line in report.splitlines() if line.startswith(kernels)]
    assert len(lanes) >= 4 and all(line.rstrip().endswith("| yes |") for line in lanes), lanes
    assert "R and every E_k series identical before and after: yes" in report
    assert "Results identical for workers=1 and 2: yes" in report
    assert ", **0 FMA**" in report  # no contraction: the rounding of the scalar kernel


@pytest.mark.long
@pytest.mark.timeout(900)
def test_benchmark_quick_mode_measures_what_can_be_wrong(quick_run):
    out, path = quick_run
    _check_report(out.stdout)
    assert path.read_text(encoding="utf-8") == out.stdout.removesuffix("\n")  # the file is the printed report


def _engine_e1() -> str:
    """E_1 at the last sample of the engine's own run of section (b)'s quick work, as the report prints it:
    1,000 samples of 16 bm6 steps of 0.5 on the homogeneous N = 64 chain."""
    import fpulib as F
    from fpulib.engine.simulate import simulate_mode_energies

    run = simulate_mode_energies(F.eq1_homogeneous(64, 0.25), 1000 * 16 * 0.5, 16 * 0.5, 4, method="bm6", dt=0.5)
    return f"{run.energies[-1, 0]:.15e}"


def _check_digest(report: str, e1: str) -> None:
    """Section (b)'s numba row ends where the engine's own run does (``e1``), to the 16 digits printed."""
    row = next(line for line in report.splitlines() if line.startswith("| fpulib numba kernel"))
    assert row.split(" | ")[6] == e1, row


@pytest.mark.long
@pytest.mark.timeout(900)
def test_the_quick_runs_kernel_ends_where_the_engine_does(quick_run):
    _check_digest(quick_run[0].stdout, _engine_e1())


@pytest.mark.long
@pytest.mark.timeout(900)
@pytest.mark.skipif(not X86 or "avx2" not in CPU_FLAGS, reason="the AVX2 side of an x86-64 CPU")
def test_benchmark_quick_mode_runs_on_the_avx2_side(quick_run):
    """Where the CPU has AVX-512 the run is masked (numba for Haswell, gcc -mno-avx512f); either way it
    names AVX2 for numba and for the peak, and no zmm register."""
    _check_avx2_side(quick_run[0].stdout)


def _check_avx2_side(out: str) -> None:
    assert re.search(r"numba compiles for \S+ \(avx2\)", out), out[:2000]
    assert ("numba compiles for haswell (avx2)" in out) == MASKED
    assert "widest registers here: ymm, 4 doubles" in out
    assert "with zmm" not in out


@pytest.mark.long
@pytest.mark.timeout(900)
def test_the_quick_runs_json_is_what_the_book_renders(quick_run):
    """The JSON beside the report: read back by fpulib's reader (schema, row keys and types), every table of
    the report in it cell for cell, and the appendix's tables rendered from it."""
    from fpulib.studies.fidelity import read_benchmark_results
    from fpulib.viz.book import markdown_table, report_tables, work_precision_table

    out, path = quick_run
    doc = read_benchmark_results(path.with_suffix(".json"))
    raw = json.loads(path.with_suffix(".json").read_text())
    assert doc["quick"] is True and doc["report"] == "quick.md" and doc["sections"] == "abcde"
    assert {"wp_ratio", "default_error", "default_seconds", "numba_over_c", "agree", "batch_ns"} <= set(doc["summary"])
    assert raw["report_tables"] == report_tables(out.stdout) and len(raw["report_tables"]) >= 8
    assert [t["caption"][:3] for t in raw["report_tables"]][:1] == ["(a)"]
    assert raw["report_runs"][0].startswith("date: ")
    methods = {r["method"] for r in doc["rows"]}
    assert {"bm6", "bm4", "aba864", "yoshida4", "leapfrog", "RK45", "LSODA", "DOP853"} <= methods
    assert work_precision_table(raw).count("\n") == len(raw["rows"]) + 1
    for t in raw["report_tables"]:
        assert markdown_table(t).count("\n") == len(t["rows"]) + 1


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_placement_benchmark_quick_mode_runs(tmp_path):
    out = _run_quick("placement_benchmark.py", {}, tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in out.stdout.splitlines() if line[:2] == "| "]
    times = [r for r in rows if r[0] in ("16", "32") and len(r) == 8]
    assert [r[0] for r in times] == ["16", "32"]  # one row of times per N of the quick run
    assert all(_number(c) > 0 for r in times for c in r[1:]), times
    ranks = [r for r in rows if r[0].startswith("Eq. 2 both")]
    assert len(ranks) == 4 and all(-1 <= float(r[3]) <= 1 and 0 <= float(r[4]) <= 1 for r in ranks), ranks
    monte = [r for r in rows if r[0] in ("16", "32") and len(r) == 3]
    assert len(monte) == 2 and all(abs(_number(h) - 900 * _number(b) / 3600) <= 0.01 for _, b, h in monte), monte


def test_the_report_check_refuses_a_wrong_report():
    """The checks above can fail: a report with a lane that lost its bits, or C and numba apart, is refused."""
    good = (ROOT / "benchmarks" / "results_avx2.md").read_text(encoding="utf-8")
    if "## Summary" not in good or "| plain C twin" not in good:
        pytest.skip("the committed report has no summary to alter")
    for bad in (
        re.sub(r"(\| plain C twin, 4 lanes \|.*)\| yes \|", r"\g<1>| no |", good),
        re.sub(r"(\| C and numba agree on E_1, relative \(b\) \| [^|]+\| )[^|]+", r"\g<1>3.0e-07 ", good),
    ):
        with pytest.raises(AssertionError):
            _check_report(bad)


def _compile_peak(tmp_path, *flags):
    exe = tmp_path / "peak"
    cmd = [GCC, "-O2", "-ffp-contract=off", *flags, "-o", str(exe), str(C_PEAK_SOURCE)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=120)
    asm = subprocess.run([*cmd[:-3], "-S", "-o", "-", str(C_PEAK_SOURCE)], check=True, capture_output=True, text=True)
    return exe, asm.stdout


@pytest.mark.long
@pytest.mark.timeout(900)
def test_the_report_check_refuses_an_altered_quick_report(quick_run):
    """The same on this session's own report: each alteration alone is refused, by the check it alters."""
    good, e1 = quick_run[0].stdout, _engine_e1()
    _check_report(good)
    _check_digest(good, e1)
    lane = re.sub(r"(\| numba batch kernel, 8 lanes[^\n]*)\| yes \|", r"\g<1>| **no** (1.0) |", good)
    ratio = re.sub(r"(\| batch kernel ÷ its plain C twin \(e\) \| [^|]+\| )[^|]+", r"\g<1>9.50× ", good)
    for bad in (lane, ratio, good.replace(", **0 FMA**", ", **12 FMA**"), good.replace(": yes.", ": **no**.")):
        assert bad != good
        with pytest.raises(AssertionError):
            _check_report(bad)
    last = e1[-5]  # a digit of the mantissa
    with pytest.raises(AssertionError):
        _check_digest(good.replace(e1, e1[:-5] + str((int(last) + 1) % 10) + e1[-4:]), e1)
    if X86 and "avx2" in CPU_FLAGS:
        with pytest.raises(AssertionError):
            _check_avx2_side(good.replace("widest registers here: ymm", "widest registers here: zmm"))


@pytest.mark.slow
@pytest.mark.skipif(GCC is None or not X86, reason="needs gcc on x86-64")
@pytest.mark.parametrize(
    ("flags", "widest", "zmm"),
    [
        (["-march=x86-64"], "xmm", False),  # SSE2 only
        (["-march=haswell"], "ymm", False),
        (["-march=native", "-mno-avx512f"], "ymm", False),  # AVX-512 masked off on any CPU with AVX2
        (["-march=x86-64-v4"], "zmm", True),  # compiles everywhere; runs only where the CPU has AVX-512
    ],
)
def test_the_peak_benchmark_guards_each_vector_width(tmp_path, flags, widest, zmm):
    """Each width is compiled only where the target has it; the widest one is measured and named."""
    exe, asm = _compile_peak(tmp_path, *flags)
    assert ("zmm" in asm) == zmm
    can_run = widest != "zmm" or "avx512f" in Path("/proc/cpuinfo").read_text()
    if "haswell" in flags[0] or "native" in flags[0]:
        can_run = can_run and "avx2" in Path("/proc/cpuinfo").read_text()
    if not can_run:
        pytest.skip(f"this CPU cannot run {widest} code (compiled and checked the assembly only)")
    peaks = parse_peaks(subprocess.run([str(exe)], capture_output=True, text=True, check=True, timeout=120).stdout)
    assert peaks["isa"] == widest and peaks["lanes"] == {"xmm": 2, "ymm": 4, "zmm": 8}[widest]
    # a wider register does more flops per op: each width's peak exceeds the scalar one
    assert peaks[widest] > 1.2 * peaks["scalar"]


def test_parse_peaks_refuses_output_without_the_widest_width():
    with pytest.raises(ValueError, match="no measured widest"):
        parse_peaks("scalar: 0.1 ns/op 7.0 Gflop/s\nisa: zmm 8\n")


def test_attach_report_stores_the_reports_runs_and_tables_beside_its_json(tmp_path):
    import json

    doc = {"schema": 1, "rows": [], "summary": {"x": 1.0}}
    path = tmp_path / "results.json"
    path.write_text(json.dumps(doc))
    report = "# Report\n\n- date: today\n\n## (b) Kernel speed\n\n| N | ns |\n|---|---|\n| 64 | 1.97 |\n\n## History\n\n- old\n"
    attach_report(path, report)
    got = json.loads(path.read_text())
    assert {k: got[k] for k in doc} == doc  # what was there stays
    assert got["report_runs"] == ["date: today"]  # the history is not the report's runs
    assert got["report_tables"] == [{"caption": "(b) Kernel speed", "headers": ["N", "ns"], "rows": [["64", "1.97"]]}]
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize(
    "printed, ok", [("0.5 0 10 20 0.25 1.0", True), ("0.5 0 10 20 0.25", True), ("0.5 0 10", False)]
)
def test_a_c_program_that_prints_the_wrong_fields_is_refused(tmp_path, printed, ok):
    """run_c reads the twin's six fields or the batch twin's five; another count is a broken program."""
    from suite.kernel import run_c

    exe = tmp_path / "fake"
    exe.write_text(f"#!/bin/sh\necho {printed}\n")
    exe.chmod(0o755)
    if ok:
        assert run_c(exe, tmp_path / "in.txt") == (0.5, 0, 10, 20, 0.25)
    else:
        with pytest.raises(RuntimeError, match="printed 3 fields"):
            run_c(exe, tmp_path / "in.txt")
