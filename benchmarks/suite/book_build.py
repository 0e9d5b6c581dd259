"""(f) Book build: ``make book`` in a clean clone of the last commit from empty caches, as CI runs it (only
when asked: ``--sections f``)."""

from __future__ import annotations

import os
import re
import resource
import subprocess
import tempfile
import time
from pathlib import Path

from .common import ROOT, fmt_min, log, table
from .config import Config

BOOK_TIMEOUT = 3600.0  # (f): seconds `make book` may take before the benchmark gives up (CI has 90 min in all)
BOOK_TARGET = 300.0  # (f): issue 12's target for the whole book from empty caches, in seconds


def section(cfg: Config) -> tuple[str, dict]:
    """(f) ``make book`` in a clean clone of the last commit, with empty results and numba caches (as ``.ci/run``).

    The set-up (``make setup vendor``: a fresh ``.venv`` and MathJax) is not timed; the build is, in wall
    time and in the CPU time of all its processes.  The per-notebook times are the build's own log lines.
    """
    if cfg.quick:
        return "## (f) Book build from a clean clone\n\nNot run in a quick run.", {}
    with tempfile.TemporaryDirectory(prefix="fpulib_book_") as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True, timeout=600)
        rev = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=clone, capture_output=True, text=True, check=True
        ).stdout.strip()
        build = clone / "_build"
        env = {
            **os.environ,
            "FPULIB_CACHE_DIR": str(build / "fpulib-cache"),
            "NUMBA_CACHE_DIR": str(build / "numba-cache"),
        }
        env.pop("VIRTUAL_ENV", None)
        log(f"(f) clean clone of git {rev}: make setup vendor (not timed)")
        subprocess.run(["make", "setup", "vendor"], cwd=clone, env=env, check=True, capture_output=True, timeout=1800)
        log("(f) make book, empty caches")
        load_start = os.getloadavg()
        used = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        res = subprocess.run(["make", "book"], cwd=clone, env=env, capture_output=True, text=True, timeout=BOOK_TIMEOUT)
        seconds = time.perf_counter() - start
        done = resource.getrusage(resource.RUSAGE_CHILDREN)
        load_end = os.getloadavg()
    out = res.stdout + res.stderr
    if res.returncode != 0:
        raise RuntimeError(f"make book failed in the clean clone ({res.returncode}):\n{out[-3000:]}")
    cpu = (done.ru_utime - used.ru_utime) + (done.ru_stime - used.ru_stime)
    per = re.findall(r"nbexec: book/(\S+)\.ipynb executed in ([\d.]+) s", out)
    pre = re.search(r"(\d+) notebooks executed in ([\d.]+) s, (\d+) at a time", out)
    rows = [[name, f"{float(t):.1f}"] for name, t in sorted(per, key=lambda x: -float(x[1]))]
    loads = ", ".join(f"{x:.2f}" for x in load_start) + " at the start, " + ", ".join(f"{x:.2f}" for x in load_end)
    text = "\n".join(
        [
            "## (f) Book build from a clean clone",
            "",
            f"`git clone` of the last commit (git {rev}; uncommitted changes are not in it), `make setup vendor` "
            f"(not timed), then `make book` with `FPULIB_CACHE_DIR` and `NUMBA_CACHE_DIR` empty in the clone's "
            f"`_build/`, as `.ci/run` sets them.  Load average (1, 5, 15 min): {loads} at the end.",
            "",
            f"**`make book`: {fmt_min(seconds)}** (target ≤ {BOOK_TARGET / 60:g} min); CPU time of all its processes "
            f"{cpu:.0f} s ({cpu / seconds:.2f} cores on average)"
            + (
                f"; pre-execution {float(pre[2]):.0f} s, {pre[3]} notebooks at a time, then the render." if pre else "."
            ),
            "",
            table(["notebook", "s (two running at once)"], rows) if rows else "No per-notebook lines in the log.",
        ]
    )
    return text, {"book_seconds": seconds, "book_cpu": cpu}
