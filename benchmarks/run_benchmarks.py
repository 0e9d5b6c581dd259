"""Side-by-side performance report of fpulib (what it measures: benchmarks/README.md).

Run from the repository root::

    .venv/bin/python benchmarks/run_benchmarks.py           # full run, ~5 min on 2 cores, writes results.md and .json
    .venv/bin/python benchmarks/run_benchmarks.py --sections a   # (a) only: results.json, section (a) of results.md
    .venv/bin/python benchmarks/run_benchmarks.py --quick   # smoke test, < 1 min, prints only

Sections: (a) work–precision of every integrator on the paper's N = 64 chain over 1.2 T_R
against a tight DOP853 reference; (b) the compiled kernel against a plain C twin of it
(``kernel/fput_kernel.c``); (c) a 100-draw ensemble, and the numba compile time measured
in a fresh process; (d) one slider-sized run of the widgets; (e) the batch kernel; (f), only when
asked (``--sections f``, ~6 min): ``make book`` in a clean clone of the last commit from empty
caches, as CI runs it.  Progress goes to stderr, the
report (markdown) to stdout and to ``--output``; the run's description and the rows of (a) also go
to the same path with the suffix ``.json`` (:func:`fpulib.studies.fidelity.write_benchmark_results`), which
the solver-fidelity chapter reads.  The chain, the reference, SciPy's defaults, the best-of-N timing
and the E_k error are :mod:`fpulib.studies.fidelity`'s, shared with that chapter.

This file is the entry point only: the sections, one module each, and the report are the package
``benchmarks/suite/``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from suite import batch, book_build, ensemble_speed, kernel_speed, report, slider, work_precision
from suite.common import HERE, START
from suite.config import FULL, QUICK

SECTIONS = {
    "a": work_precision.section,
    "b": kernel_speed.section,
    "c": ensemble_speed.section,
    "d": slider.section,
    "e": batch.section,
    "f": book_build.section,
}
DEFAULT_SECTIONS = "abcde"  # (f) takes ~6 min more and is run only when asked


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--quick", action="store_true", help="short smoke run (< 1 min) that only checks the script works"
    )
    parser.add_argument(
        "--output",
        type=Path,
        default=None,
        help="where to write the report (default: benchmarks/results.md for a full run, nothing for --quick); "
        "the JSON goes beside it, with the suffix .json",
    )
    parser.add_argument(
        "--sections",
        default=DEFAULT_SECTIONS,
        help="which sections to run, e.g. 'a' or 'f' (default: abcde; f, the clean-clone book build, only when asked).  A partial run replaces only those sections "
        "(and their summary rows) in an existing report; results.json is written when (a) runs",
    )
    args = parser.parse_args(argv)
    argv = sys.argv[1:] if argv is None else argv
    sections = "".join(s for s in SECTIONS if s in args.sections)
    if not sections or set(args.sections) - set(SECTIONS):
        parser.error(f"--sections must be letters of '{''.join(SECTIONS)}', got {args.sections!r}")
    cfg = QUICK if args.quick else FULL
    output = args.output if args.output is not None else (None if cfg.quick else HERE / "results.md")
    partial_run = sections != DEFAULT_SECTIONS
    if partial_run and output is not None and not output.is_file():
        parser.error(f"--sections {sections} replaces sections of an existing report, and {output} does not exist")

    info = report.run_info(argv, sections, Path(__file__))
    parts = [report.header(cfg, info)]
    results: dict = {}
    for s in sections:
        text, numbers = SECTIONS[s](cfg)
        parts.append(text)
        results.update(numbers)
    parts.append(report.summary(results, cfg.quick))
    load_end = os.getloadavg()
    load = ", ".join(f"{x:.2f}" for x in load_end)
    parts.append(f"Total benchmark time {time.perf_counter() - START:.0f} s; load average at the end: {load}.")
    text = "\n\n".join(parts) + "\n"
    print(text)
    if output is not None:
        report.write(output, text, sections, partial_run, info, results, {"quick": cfg.quick, "load_end": load_end})
    return 0


if __name__ == "__main__":
    sys.exit(main())
