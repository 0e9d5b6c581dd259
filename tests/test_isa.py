"""The engine on the other instruction set: its pinned bits hold for an AVX2 target, and its AVX-512 code
compiles where the CPU cannot run it.

numba compiles for the host CPU (``NUMBA_CPU_NAME`` overrides it).  The kernels use only ``+ - * /``
without contraction, so their bits must not depend on the vector width: ``tests/test_kernel_bits.py``
(pinned digests of the scalar kernel) and ``tests/test_batch.py`` (each lane of the batch kernel equals
its own scalar run, bit for bit) run again in a child process compiled for Haswell (AVX2, no
AVX-512; ``NUMBA_CPU_NAME`` with Haswell's ``NUMBA_CPU_FEATURES``, since numba keeps the host's
features otherwise), whatever this CPU has.  The batch kernel is also compiled (not run) for
Skylake-AVX512, and its assembly must use 512-bit registers: the AVX-512 path builds on any x86-64,
and runs (the rest of the suite) where the CPU has AVX-512.
"""

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
X86 = platform.machine() in ("x86_64", "AMD64")

pytestmark = pytest.mark.skipif(not X86, reason="the x86-64 vector targets (AVX2, AVX-512)")


sys.path.insert(0, str(ROOT / "benchmarks"))
from suite.common import AVX2_TARGET, HASWELL_FEATURES  # noqa: E402

#: Skylake-AVX512's features: Haswell's and AVX-512's (numba takes the host's unless they are listed).
AVX512_FEATURES = HASWELL_FEATURES.replace(",-avx512f", ",+avx512f,+avx512dq,+avx512cd,+avx512bw,+avx512vl")


def _env(tmp_path, cpu, features):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NUMBA_CPU_NAME": cpu, "NUMBA_CPU_FEATURES": features}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / f"numba-{cpu}")  # numba caches per target; keep this one apart
    return env


@pytest.mark.long
@pytest.mark.timeout(900)
def test_the_kernel_bits_hold_when_compiled_for_avx2(tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "tests/test_kernel_bits.py",
            "tests/test_batch.py",
        ],
        cwd=ROOT,
        env=_env(tmp_path, AVX2_TARGET["NUMBA_CPU_NAME"], AVX2_TARGET["NUMBA_CPU_FEATURES"]),
        capture_output=True,
        text=True,
        timeout=840,
        check=False,
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert " passed" in out.stdout and "failed" not in out.stdout


def _probe(tmp_path, script, cpu, features, timeout):
    """Run ``script`` in a child compiled for ``cpu`` with ``features``; the JSON of its last line."""
    out = subprocess.run(
        [sys.executable, "-c", script],
        cwd=ROOT,
        env=_env(tmp_path, cpu, features),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


COMPILE_ONLY = """
import json, re, sys
import numba
sys.path.insert(0, "benchmarks")
from suite.kernel import kernel_call, kernel_input
from fpulib.engine.integrators.splitting import LANES, integrate_batch_kernel

captured = {}
def capture(*args):
    captured["args"] = args
    return 0, 0, 0
kernel_call(kernel_input(2), LANES, kernel=capture)  # the benchmark's arguments, the kernel not called
sig = tuple(numba.typeof(a) for a in captured["args"])  # the records' types: L and springs=None are in them
fresh = numba.njit(nogil=True, boundscheck=False)(integrate_batch_kernel.py_func)
fresh.compile(sig)
asm = fresh.inspect_asm(sig)
print(json.dumps({"zmm": len(re.findall(r"\\bv(add|sub|mul)pd\\s[^\\n]*zmm", asm)), "cpu": numba.config.CPU_NAME}))
"""


@pytest.mark.long
@pytest.mark.timeout(600)
def test_the_batch_kernel_compiles_to_avx512_for_an_avx512_target(tmp_path):
    """Compiled for Skylake-AVX512 and never run, so it holds on any x86-64: the 512-bit path builds."""
    found = _probe(tmp_path, COMPILE_ONLY, "skylake-avx512", AVX512_FEATURES, timeout=540)
    assert found["cpu"] == "skylake-avx512" and found["zmm"] > 0, found


LANES_PROBE = """
import json
from fpulib.engine.integrators.splitting import LANES, target_features
print(json.dumps({"lanes": LANES, "avx512f": "avx512f" in target_features(), "avx2": "avx2" in target_features()}))
"""


@pytest.mark.slow
@pytest.mark.parametrize(
    ("cpu", "features", "lanes"),
    [("haswell", AVX2_TARGET["NUMBA_CPU_FEATURES"], 4), ("skylake-avx512", AVX512_FEATURES, 8)],
)
def test_the_lane_count_follows_the_target_numba_compiles_for(tmp_path, cpu, features, lanes):
    """One register of doubles per site: 4 lanes for an AVX2 target, 8 for an AVX-512 one, whatever this CPU has."""
    found = _probe(tmp_path, LANES_PROBE, cpu, features, timeout=120)
    assert found == {"lanes": lanes, "avx512f": lanes == 8, "avx2": True}, found
