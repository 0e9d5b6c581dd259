"""The report: its header (what identifies the run), the summary table of the requirements, the splice of a
partial run into an existing report, and the writing of the report and of its JSON."""

from __future__ import annotations

import datetime
import math
import os
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np
import scipy

import fpulib as F
from fpulib.engine.integrators.splitting import target_features
from fpulib.studies.fidelity import machine, write_benchmark_results

from .book_build import BOOK_TARGET
from .common import C_EXTRA_FLAGS, ROOT, START, attach_report, command_output, fmt_min, fmt_s, log, table
from .config import Config

#: Every section's letter, in the report's order.
LETTERS = "abcdef"


def run_info(argv: list[str], sections: str, script: Path) -> dict:
    """What identifies this run: date, command, machine, load at the start, versions, git revision."""
    python = os.path.relpath(sys.executable, ROOT) if sys.executable.startswith(str(ROOT)) else sys.executable
    command = os.path.relpath(script.resolve(), ROOT)
    dirty = command_output(["git", "status", "--porcelain", "--", "fpulib"])
    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "command": " ".join([python, command, *argv]),
        "sections": sections,
        "machine": machine(),
        "load_start": list(os.getloadavg()),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "fpulib": F.__version__,
        "git": command_output(["git", "rev-parse", "--short", "HEAD"]),
        "git_dirty": bool(dirty),
        "gcc": command_output(["gcc", "--version"]).splitlines()[0],
        "isa": vector_isa(),
    }


def vector_isa() -> dict:
    """The vector instruction sets of this run: the CPU's widest, and the one numba compiles for.

    ``cpu``: LLVM's name of the host CPU; ``host``: ``"avx512f"``, ``"avx2"``, ``"neon"`` (aarch64) or
    ``"baseline"``; ``numba``: the same for the features numba compiles with (``NUMBA_CPU_FEATURES``,
    else the host's, whatever ``NUMBA_CPU_NAME`` says: :data:`AVX2_TARGET` sets both); ``cflags``: the
    extra gcc flags (:data:`C_EXTRA_FLAGS`).
    """
    import llvmlite.binding as ll
    from numba.core import config

    host = {k for k, v in ll.get_host_cpu_features().items() if v}

    def widest(features: set[str], cpu: str) -> str:
        if "avx512f" in features:
            return "avx512f"
        if "avx2" in features:
            return "avx2"
        if "neon" in features or platform.machine() in ("aarch64", "arm64"):
            return "neon"
        return "baseline" if features or cpu else "unknown"

    numba_isa = widest(target_features(), config.CPU_NAME or ll.get_host_cpu_name())
    return {
        "cpu": ll.get_host_cpu_name(),
        "host": widest(host, ll.get_host_cpu_name()),
        "numba_cpu": config.CPU_NAME or "host",
        "numba": numba_isa,
        "cflags": " ".join(C_EXTRA_FLAGS),
    }


def revision(info: dict) -> str:
    return info["git"] + (" + uncommitted fpulib changes" if info["git_dirty"] else "")


def header(cfg: Config, info: dict) -> str:
    load = ", ".join(f"{x:.2f}" for x in info["load_start"])
    lines = [
        "# fpulib benchmarks",
        "",
        f"- date: {info['date']}",
        f"- command: `{info['command']}` (from the repository root)",
        f"- CPU: {info['machine']}; load average (1, 5, 15 min) at start: {load}",
        f"- Python {info['python']}, numpy {info['numpy']}, numba {info['numba']}, "
        f"scipy {info['scipy']}, fpulib {info['fpulib']} (git {revision(info)})",
        f"- C compiler: {info['gcc']}",
        f"- vector ISA: CPU {info['isa']['cpu']} ({info['isa']['host']}); numba compiles for "
        f"{info['isa']['numba_cpu']} ({info['isa']['numba']}); extra gcc flags: `{info['isa']['cflags'] or 'none'}`",
    ]
    if cfg.quick:
        lines += [
            "",
            "**Quick smoke run**: short windows, few draws and repeats; the numbers only show that the script works.",
        ]
    return "\n".join(lines)


def summary(res: dict, quick: bool) -> str:
    def row(requirement: str, target: str, value: float, shown: str, ok) -> list[str]:
        if not math.isfinite(value):
            return [requirement, target, "not measured", "—"]
        return [requirement, target, shown, "—" if ok is None else ("yes" if ok(value) else "**no**")]

    scaled = " (scaled from the quick run's draws)" if res.get("scaled") else ""
    wp, nc, agree = (res.get(k, math.nan) for k in ("wp_ratio", "numba_over_c", "agree"))
    ens, slider, comp = (res.get(k, math.nan) for k in ("ensemble_100", "slider", "compile"))
    rows = [
        row(
            "SciPy wall time ÷ default's at equal E_k error (a)",
            "≥ 100× (target 300×)",
            wp,
            f"{wp:.0f}×",
            lambda x: x >= 100,
        ),
        row(
            "the same, issue 12's target (a)",
            "≥ 300×",
            wp,
            f"{wp:.1f}× (what limits it: section a)",
            lambda x: x >= 300,
        ),
        row(
            "numba kernel ÷ fastest plain C of the same scheme and rounding (b)",
            "≤ 1.0×",
            nc,
            f"{nc:.2f}×",
            lambda x: x <= 1.0,
        ),
        row("C and numba agree on E_1, relative (b)", "≤ 1e-10", agree, f"{agree:.1e}", lambda x: x <= 1e-10),
        row(
            "ensemble of 100 draws, N = 64, 1.5 T_R, workers=2 (c)",
            "≤ 5 s",
            ens,
            fmt_s(ens) + scaled,
            lambda x: x <= 5.0,
        ),
        row("slider-sized run_draw (d)", "≤ 0.3 s", slider, fmt_s(slider), lambda x: x <= 0.3),
        row("numba compile time, fresh process, empty cache (c)", "reported", comp, fmt_s(comp), None),
    ]
    bns, bratio, bc = (res.get(k, math.nan) for k in ("batch_ns", "batch_ratio", "batch_over_c"))
    before, after, bcomp = (res.get(k, math.nan) for k in ("ensemble_before", "ensemble_after", "batch_compile"))
    rows += [
        row(
            "batch kernel, ns per oscillator-step per draw, N = 64, bm6 dt 0.5 (e)",
            "≤ 2.5 (aim ≤ 1.9)",
            bns,
            f"{bns:.2f} ({bratio:.2f}× the scalar kernel, CPU time)",
            lambda x: x <= 2.5,
        ),
        row("batch kernel ÷ its plain C twin (e)", "≤ 1.0×", bc, f"{bc:.2f}×", lambda x: x <= 1.0),
        row(
            "100-draw ensemble, N = 64, ±1 %, 1.5 T_R, 2 workers, batch kernel (e)",
            "≤ 1.5 s",
            after,
            f"{fmt_s(after)} (scalar runner beside it: {fmt_s(before)})" + scaled,
            lambda x: x <= 1.5,
        ),
        row(
            "whole book from empty caches, clean clone, `make book` (f)",
            f"≤ {BOOK_TARGET / 60:g} min",
            res.get("book_seconds", math.nan),
            fmt_min(res.get("book_seconds", math.nan)),
            lambda x: x <= BOOK_TARGET,
        ),
        row(
            "numba compile time of the batch kernel, fresh process, empty cache (e)",
            "< 10 s",
            bcomp,
            fmt_s(bcomp),
            lambda x: x < 10.0,
        ),
    ]
    note = "Quick smoke run: not a measurement." if quick else ""
    return "\n".join(["## Summary", "", table(["requirement", "target", "measured", "met"], rows), "", note]).rstrip()


def splice(old: str, new: str, sections: str, info: dict) -> str:
    """``old`` (a full report) with the blocks of ``sections`` and their summary rows taken from ``new``.

    The other sections, and the header of the full run, are kept; a header line says which
    sections were rerun, when, at which revision and load.
    """

    def blocks(text: str) -> dict[str, str]:
        parts = text.split("\n## ")
        return {part.split("\n", 1)[0]: part for part in parts[1:]}

    old_blocks, new_blocks = blocks(old), blocks(new)
    out = old
    for s in sections:
        title_old = next((t for t in old_blocks if t.startswith(f"({s})")), None)
        title_new = next(t for t in new_blocks if t.startswith(f"({s})"))
        if title_old is None:  # a section the report does not have yet goes before the summary
            out = out.replace("\n## Summary", "\n## " + new_blocks[title_new].rstrip("\n") + "\n\n## Summary", 1)
            continue
        out = out.replace("\n## " + old_blocks[title_old], "\n## " + new_blocks[title_new].rstrip("\n") + "\n", 1)
    for line in new_blocks["Summary"].splitlines():  # summary rows of the rerun sections
        cells = line.split(" | ")
        if line.startswith("| ") and any(cells[0].endswith(f"({s})") for s in sections):
            old_line = next((o for o in out.splitlines() if o.split(" | ")[0] == cells[0]), None)
            if old_line is not None:
                out = out.replace(old_line, line, 1)
            else:  # a new row: after the last row of the summary table
                rows = [o for o in out.split("\n## Summary", 1)[1].splitlines() if o.startswith("| ")]
                out = out.replace(rows[-1], rows[-1] + "\n" + line, 1)

    def rerun_sections(line: str) -> set[str]:  # "- rerun of sections (a), (e) only: ..." -> {"a", "e"}
        head = line.split(" only:", 1)[0]
        return {c for c in LETTERS if f"({c})" in head}

    # a rerun line stays unless this rerun covers all of its sections (results.json names the (a) run)
    lines = [
        ln
        for ln in out.splitlines()
        if not (ln.startswith("- rerun of section") and rerun_sections(ln) <= set(sections))
    ]
    at = max(i for i, ln in enumerate(lines) if ln.startswith(("- C compiler", "- rerun of section"))) + 1
    load = ", ".join(f"{x:.2f}" for x in info["load_start"])
    lines.insert(
        at,
        f"- rerun of section{'s' if len(sections) > 1 else ''} {', '.join(f'({s})' for s in sections)} only: "
        f"{info['date']}, `{info['command']}`, git {revision(info)}, load average at start {load}",
    )
    return "\n".join(lines).rstrip("\n") + "\n"


def write(output: Path, report: str, sections: str, partial_run: bool, info: dict, results: dict, end: dict) -> None:
    """Write ``report`` to ``output`` (spliced into the report there for a partial run); when (a) ran, its
    description and rows to the JSON beside it; then the report's runs and tables into that JSON.

    ``end``: ``quick`` and ``load_end`` of the run, for the JSON."""
    if partial_run:
        report = splice(output.read_text(), report, sections, info)
    output.write_text(report)
    log(f"report written to {output}")
    json_path = output.with_suffix(".json")
    if "a" in sections:
        numbers = {k: v for k, v in results.items() if isinstance(v, int | float) and not isinstance(v, bool)}
        meta = {
            **info,
            "quick": end["quick"],
            "load_end": list(end["load_end"]),
            "seconds_total": time.perf_counter() - START,
            "report": output.name,
            "summary": {k: (float(v) if math.isfinite(v) else None) for k, v in numbers.items()},
            "work_precision": results["wp_problem"],
        }
        path = write_benchmark_results(json_path, meta, results["wp_rows"])
        log(f"work–precision rows written to {path}")
    if json_path.is_file():
        attach_report(json_path, report)
        log(f"the report's tables written to {json_path}")
