"""Crossing the instruction-set line in a child process, whatever CPU the tests run on.

:func:`other_side` gives the environment of a child whose numerics fingerprint
(:mod:`fpulib.ensembles.numerics`) differs from this process's the way another CPU's would:

* on a CPU where NumPy dispatches to AVX-512 code (``X86_V4``, ``AVX512_ICL``, ``AVX512_SPR``): those
  groups disabled (``NPY_DISABLE_CPU_FEATURES``) and numba compiled for Haswell (``NUMBA_CPU_NAME`` with
  Haswell's ``NUMBA_CPU_FEATURES``): an AVX2 CPU;
* on an AVX2 CPU: NumPy's ``X86_V3`` group disabled: a CPU of the x86-64-v2 baseline;
* elsewhere (aarch64): every dispatch target NumPy uses disabled, or ``None`` if it uses none.

:func:`build_rechecks` runs the book build's rechecks of every committed dataset, as the chapters run them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

sys.path.insert(0, str(ROOT / "benchmarks"))
from suite.common import AVX2_TARGET  # noqa: E402

#: NumPy's dispatch groups of AVX-512 (x86-64-v4 and later).
AVX512_GROUPS = ("X86_V4", "AVX512_ICL", "AVX512_SPR", "AVX512F", "AVX512_SKX", "AVX512_CLX", "AVX512_CNL")


def other_side(tmp_path: Path) -> tuple[dict, str] | None:
    """``(environment, what it emulates)`` of a child on the other side of the line, or ``None``."""
    from fpulib.ensembles.numerics import numpy_simd

    active = numpy_simd().split()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join((str(ROOT), str(ROOT / "tests")))}
    above = [t for t in active if t in AVX512_GROUPS]
    if above:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(above)
        env.update(AVX2_TARGET)  # NUMBA_CPU_NAME=haswell and Haswell's features
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-haswell")  # numba caches per target
        what = f"an AVX2 CPU (NumPy without {' '.join(above)}, numba for Haswell)"
    elif "X86_V3" in active:
        env["NPY_DISABLE_CPU_FEATURES"] = "X86_V3"
        what = "an x86-64-v2 CPU (NumPy without X86_V3, its AVX2 group)"
    elif active:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(active)
        what = f"a CPU without {' '.join(active)} (NumPy's dispatch targets here)"
    else:
        return None
    return env, what


def run_child(code: str, env: dict, timeout: float = 900):
    """Run ``code`` in a child with ``env``; the JSON of its last line of output."""
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-4000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def build_rechecks() -> dict[str, list[str]]:
    """The book build's rechecks of the committed datasets, as chapters 08, 09 and 10 run them: their lines.

    Chapter 08: :func:`fpulib.studies.fidelity.recheck_runs`; chapter 09 (a sweep export):
    :func:`fpulib.studies.design.recheck_committed`; chapter 10: :func:`fpulib.studies.recovery.recheck_committed`
    of both datasets.  Each raises :class:`fpulib.scale.datasets.RecheckError` at a difference.
    """
    from fpulib.ensembles.numerics import fingerprint
    from fpulib.scale.datasets import Comparison
    from fpulib.studies import design, fidelity, recovery

    design_check = Comparison.of(design.load_committed(128).attrs)
    pairs = design.recheck_committed(comparison=design_check)
    return {
        "numerics": [fingerprint().attrs()["numerics"]],
        "fidelity": fidelity.recheck_runs(),
        "design": [f"{s}, draw {d}: {design_check.kind}" for s, d in pairs],
        "recovery": recovery.recheck_committed(recovery.load_dataset()),
        "scan": recovery.recheck_committed(recovery.load_dataset(scan=True), scan=True),
    }
