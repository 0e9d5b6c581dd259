"""The WebAssembly build of the C kernel gives the engine's bits.

``make wasm`` compiles ``kernel/fput_kernel.c`` (the numba kernel's C twin, the product's one C source) with
Debian's clang for wasm32 (``-O3 -nostdlib -ffp-contract=off``, linked by wasm-ld from lld); Node runs it
(``tests/wasm_kernel.mjs``) on the table of (setting, draw) pairs of ``tests/test_kernel_bits.py`` (Eq. 1, 2
and 5, tolerance in the linear, nonlinear or both terms, the bond-disordered control, N = 8..64, draws of
0..±20 % that diverge at the barrier or overflow), whose tolerance values fpulib draws in Python.  Each
pair's E_k(t) at every sample s >= 1, harmonic total, status, samples and force evaluations must equal the
engine's bit for bit; sample 0, which the engine projects with NumPy, within 8 N eps of the total.  The mode
projection (sines and omega_k^2) is passed in from fpulib, so no libm enters.

Skipped when clang, wasm-ld or node is missing, except under ``CI=true``, where it fails.
"""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest
from test_kernel_bits import C_PAIRS, c_problems, check_c_result

ROOT = Path(__file__).resolve().parent.parent
DRIVER = Path(__file__).resolve().parent / "wasm_kernel.mjs"
TOOLS = {name: shutil.which(name) for name in ("clang", "wasm-ld", "node", "make")}
MISSING = [name for name, path in TOOLS.items() if path is None]
CI = os.environ.get("CI", "").lower() == "true"


def _need_tools():
    if MISSING:
        message = f"the wasm build needs {', '.join(MISSING)} (apt-get install clang lld nodejs)"
        if CI:
            pytest.fail(message + ": required under CI=true")
        pytest.skip(message)


def build_wasm(out_dir: Path) -> Path:
    """``make wasm WASM_DIR=out_dir``: the path of the module."""
    subprocess.run(
        [TOOLS["make"], "--no-print-directory", "-s", "wasm", f"WASM_DIR={out_dir}"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        timeout=300,
    )
    return out_dir / "fput_kernel.wasm"


def run_node(wasm: Path, inputs: list[dict], tmp: Path, repeats: int = 1) -> list[dict]:
    problems = tmp / "problems.json"
    problems.write_text(json.dumps(inputs))
    out = subprocess.run(
        [TOOLS["node"], str(DRIVER), str(wasm), str(problems), str(repeats)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


@pytest.fixture(scope="module")
def wasm(tmp_path_factory):
    _need_tools()
    return build_wasm(tmp_path_factory.mktemp("wasm"))


def test_the_module_exports_the_kernel_and_imports_nothing(wasm):
    script = (
        "const m = new WebAssembly.Module(require('fs').readFileSync(process.argv[1]));"
        "console.log(JSON.stringify([WebAssembly.Module.exports(m).map(e => e.name), WebAssembly.Module.imports(m)]))"
    )
    out = subprocess.run([TOOLS["node"], "-e", script, str(wasm)], capture_output=True, text=True, check=True)
    exports, imports = json.loads(out.stdout)
    assert {"memory", "fput_run", "fput_sample", "fput_work_doubles", "fput_alloc", "fput_reset"} <= set(exports)
    assert imports == []  # no libc, no host functions: it runs in any WebAssembly engine


@pytest.mark.slow
def test_the_wasm_kernel_gives_the_engines_bits_for_every_pair(wasm, tmp_path):
    problems = c_problems()
    results = run_node(wasm, [p["input"] for p in problems], tmp_path)
    assert len(results) == len(C_PAIRS) >= 20
    bad = []
    for (label, _, _), problem, got in zip(C_PAIRS, problems, results, strict=True):
        bad += check_c_result(label, problem["engine"], got)
    assert not bad, "\n".join(bad)
    statuses = {r["status"] for r in results}
    assert statuses == {0, 1, 2}, statuses  # the table reaches OK, BARRIER and NONFINITE in wasm too


def test_a_changed_bit_is_seen(wasm, tmp_path):
    """The comparison can fail: one tolerance moved by one ulp changes the run's bits."""
    import numpy as np

    problem = c_problems()[2]
    inp = dict(problem["input"])
    mass = np.array(inp["mass"])
    mass[5] = np.nextafter(mass[5], 2.0)
    inp["mass"] = mass.tolist()
    (got,) = run_node(wasm, [inp], tmp_path)
    assert check_c_result("moved", problem["engine"], got)


def test_without_the_tools_ci_fails_instead_of_skipping(monkeypatch):
    import test_wasm_kernel as me

    monkeypatch.setattr(me, "MISSING", ["clang"])
    monkeypatch.setattr(me, "CI", True)
    with pytest.raises(pytest.fail.Exception, match="required under CI=true"):
        me._need_tools()
    monkeypatch.setattr(me, "CI", False)
    with pytest.raises(pytest.skip.Exception):
        me._need_tools()
