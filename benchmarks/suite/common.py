"""What the benchmark's sections and the tests share: the paths of the C sources, the instruction-set
constants, the gcc flags, the markdown helpers and the two report helpers the tests call
(:func:`parse_peaks`, :func:`attach_report`).

Standard library only, so that a test that needs :data:`AVX2_TARGET` does not import numba or fpulib.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent  # benchmarks/
ROOT = HERE.parent
#: The product's C kernel (kernel/README.md) and the benchmark's driver of it (reads the input file, times the loop).
KERNEL_DIR = ROOT / "kernel"
C_SOURCE = KERNEL_DIR / "fput_kernel.c"
C_DRIVER = HERE / "c" / "fput_bm6_main.c"
C_BATCH_SOURCE = KERNEL_DIR / "fput_batch.c"
C_PEAK_SOURCE = HERE / "c" / "peak_addmul.c"

#: numba's LLVM features of an AVX2 CPU (Haswell).  ``NUMBA_CPU_NAME`` alone keeps the host's features
#: (numba's codegen takes ``NUMBA_CPU_FEATURES`` or the host's), so on an AVX-512 CPU it still emits AVX-512.
HASWELL_FEATURES = (
    "+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+cx8,+f16c,+fma,+fsgsbase,+fxsr,+invpcid,+lzcnt,+mmx,+movbe,+pclmul,"
    "+popcnt,+rdrnd,+sahf,+sse,+sse2,+sse3,+sse4.1,+sse4.2,+ssse3,+xsave,+xsaveopt,-avx512f"
)
#: The environment that builds everything as for an AVX2-only x86-64 CPU, on any x86-64 (the tests' other ISA).
AVX2_TARGET = {
    "NUMBA_CPU_NAME": "haswell",
    "NUMBA_CPU_FEATURES": HASWELL_FEATURES,
    "FPULIB_BENCH_CFLAGS": "-mno-avx512f",
}
#: Flags added to every gcc call of the benchmarks, from ``$FPULIB_BENCH_CFLAGS``: ``-mno-avx512f`` builds
#: the C code as for an AVX2 CPU on an AVX-512 one (with ``NUMBA_CPU_NAME=haswell`` for numba's side).
C_EXTRA_FLAGS = shlex.split(os.environ.get("FPULIB_BENCH_CFLAGS", ""))
#: ``-mprefer-vector-width`` is an x86 option: other targets have no wider registers to prefer.
X86 = platform.machine() in ("x86_64", "AMD64", "i686")


# ----------------------------------------------------------------------------- progress and markdown
START = time.perf_counter()


def log(message: str) -> None:
    """Progress on stderr (the report goes to stdout)."""
    print(f"[{time.perf_counter() - START:7.1f} s] {message}", file=sys.stderr, flush=True)


def table(headers: list[str], rows: list[list[str]]) -> str:
    """A markdown pipe table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def fmt_s(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "—"
    return f"{seconds * 1000:.1f} ms" if seconds < 1.0 else f"{seconds:.2f} s"


def fmt_min(seconds: float) -> str:
    """``"267 s (4 min 27 s)"``."""
    if not math.isfinite(seconds):
        return "—"
    return f"{seconds:.0f} s ({int(seconds // 60)} min {seconds % 60:.0f} s)"


def fmt_e(x: float) -> str:
    return "—" if not math.isfinite(x) else f"{x:.1e}"


def fmt_x(ratio: float) -> str:
    if not math.isfinite(ratio):
        return "—"
    return f"{ratio:.0f}×" if ratio >= 10 else f"{ratio:.2f}×"


def command_output(args: list[str]) -> str:
    try:
        return subprocess.run(args, capture_output=True, text=True, check=True, cwd=ROOT, timeout=60).stdout.strip()
    except (OSError, subprocess.CalledProcessError, subprocess.TimeoutExpired):
        return "unknown"


# ----------------------------------------------------------------------------- report helpers the tests call
def parse_peaks(out: str) -> dict:
    """The output of ``peak_addmul`` as ``{width: Gflop/s, ..., "isa": widest, "lanes": its doubles}``."""
    peaks: dict = {}
    for line in out.splitlines():
        name, rest = line.split(":", 1)
        if name == "isa":
            isa, lanes = rest.split()
            peaks["isa"], peaks["lanes"] = isa, int(lanes)
        else:
            peaks[name.strip()] = float(rest.split()[2])  # "0.182 ns/op 43.9 Gflop/s"
    if peaks.get("isa") not in peaks:
        raise ValueError(f"peak_addmul printed no measured widest width: {out!r}")
    return peaks


def attach_report(json_path: Path, report: str) -> None:
    """Store the report's runs and every table of it (:func:`fpulib.viz.book.report_tables`) in the JSON
    beside it, ``report_runs`` and ``report_tables``, so that the book renders the whole report from
    ``results.json``; written atomically.  Called after every run that writes a report."""
    from fpulib.viz.book import report_tables

    doc = json.loads(json_path.read_text())
    body = report.split("\n## History")[0]
    doc["report_runs"] = [line[2:] for line in body.splitlines() if line.startswith("- ")]
    doc["report_tables"] = report_tables(body)
    tmp = json_path.with_name(json_path.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False) + "\n")
    os.replace(tmp, json_path)


def fresh_probes(code: str, section: str, results_cache: bool = False) -> dict[str, dict]:
    """Run ``code`` (it prints one JSON line last) in two fresh processes sharing an empty numba cache, and
    an empty results cache if ``results_cache``: ``{"empty cache": ..., "filled cache": ...}``."""
    out = {}
    with (
        tempfile.TemporaryDirectory(prefix="numba_cache_") as cache,
        tempfile.TemporaryDirectory(prefix="fpulib_cache_") as results,
    ):
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, **({"FPULIB_CACHE_DIR": results} if results_cache else {})}
        for label in ("empty cache", "filled cache"):
            log(f"({section}) fresh process, {label}")
            res = subprocess.run(
                [sys.executable, "-c", code],
                capture_output=True,
                text=True,
                check=True,
                cwd=ROOT,
                env=env,
                timeout=1800,
            )
            out[label] = json.loads(res.stdout.strip().splitlines()[-1])
    return out
