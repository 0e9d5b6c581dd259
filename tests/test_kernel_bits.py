"""The scalar kernel's numbers are pinned: speed work on it (vector width, alignment, loop
structure) must not change a single bit.

``PINNED`` holds the SHA-256 of the states ``x, v`` (float64 bytes) of a few runs, recorded with
the kernel of git a3bb36b (before the 512-bit vectors and the vectorised barrier test), with
the status and the number of force evaluations.  The chains and initial states are built from
exact arithmetic on small integers (no draws, no sines), and the kernel uses only ``+ - * /``
without contraction, so the bits do not depend on the machine's libm.

The C kernel (``kernel/fput_kernel.c``, the product's one C source) is held to the engine's bits here too,
natively, on a table of (setting, draw) pairs that ``tests/test_wasm_kernel.py`` runs through its
WebAssembly build.
"""

import ctypes
import hashlib
import math
import shutil
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

import fpulib as F
from fpulib.engine.forces import barrier_indicator, past_barrier
from fpulib.engine.models import mode_initial_state
from fpulib.engine.modes import fundamental_period, harmonic_energy
from fpulib.engine.simulate import simulate_mode_energies
from fpulib.ensembles.ensemble import Setting
from fpulib.viz.live_panel import LIVE_PAIRS

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
from wasm_benchmark import c_kernel_input  # the one builder of the C kernel's inputs


def _state(n, k, scale=1.0):
    i = np.arange(n, dtype=float)
    return scale * 0.01 * ((i * k) % 7 - 3.0), scale * 0.003 * ((i * (k + 2)) % 5 - 2.0)


def _tolerance(n, shift):
    i = np.arange(n, dtype=float)
    return 1.0 + 0.1 * (((i * 7 + shift) % 11) - 5.0) / 5.0  # ±10 %


def _chain(kind, n, scale=1.0):
    x0, v0 = _state(n, 3, scale)
    t = _tolerance(n, 1)
    if kind == "eq2_both":  # mass-disordered, conservative fast path
        return F.eq2_symmetric(n, 0.25, linear=t, nonlinear=t, x0=x0, v0=v0)
    if kind == "eq2_linear":  # not conservative: the general path
        return F.eq2_symmetric(n, 0.25, linear=t, x0=x0, v0=v0)
    if kind == "eq5_both":
        return F.eq5_asymmetric(n, 0.25, linear=t, bonds=_tolerance(n + 1, 4), x0=x0, v0=v0)
    raise ValueError(kind)


CASES = {
    # name: (chain kind, n, amplitude scale, t_end, sample_every, method, dt)
    "eq2_both_17_bm6": ("eq2_both", 17, 1.0, 3000.0, 32.5, "bm6", 0.5),
    "eq2_both_64_bm6": ("eq2_both", 64, 1.0, 3000.0, 32.5, "bm6", 0.5),
    "eq2_both_100_bm6": ("eq2_both", 100, 1.0, 3000.0, 32.5, "bm6", 0.5),
    "eq2_linear_31_bm6": ("eq2_linear", 31, 1.0, 2000.0, 32.5, "bm6", 0.5),
    "eq5_both_64_bm6": ("eq5_both", 64, 1.0, 2000.0, 32.5, "bm6", 0.5),
    "eq2_both_31_aba864": ("eq2_both", 31, 1.0, 500.0, 10.0, "aba864", 0.5),  # a leading drift
    "eq2_linear_17_leapfrog": ("eq2_linear", 17, 1.0, 500.0, 10.0, "leapfrog", 0.1),
    "eq2_both_64_barrier": ("eq2_both", 64, 40.0, 2000.0, 10.0, "bm6", 0.5),  # crosses in the first interval
    "eq2_linear_64_barrier": ("eq2_linear", 64, 40.0, 2000.0, 10.0, "bm6", 0.5),
}

PINNED = {  # recorded with git a3bb36b: (status, force evaluations, samples, SHA-256 of x and v, first 24 hex)
    "eq2_both_100_bm6": ("OK", 65872, 93, "8c7c09fee6a009136e95245d"),
    "eq2_both_17_bm6": ("OK", 65872, 93, "e3a4d847c9fdbb2bbd6c6a63"),
    "eq2_both_31_aba864": ("OK", 7000, 51, "a386d2f1d35fac05ee989b58"),
    "eq2_both_64_barrier": ("BARRIER", 155, 1, "dc98040b13ca6291763eb829"),
    "eq2_both_64_bm6": ("OK", 65872, 93, "87a416747d424be04ca30d69"),
    "eq2_linear_17_leapfrog": ("OK", 5050, 51, "fcfa8744dbe518f7c2039ca5"),
    "eq2_linear_31_bm6": ("OK", 43676, 62, "439d9e14c10414ba4b699922"),
    "eq2_linear_64_barrier": ("BARRIER", 144, 1, "dc98040b13ca6291763eb829"),
    "eq5_both_64_bm6": ("OK", 43676, 62, "410e8d9f4e26b6e23087b396"),
}


def digest(case):
    kind, n, scale, t_end, every, method, dt = CASES[case]
    res = F.simulate(_chain(kind, n, scale), t_end, every, method=method, dt=dt)
    h = hashlib.sha256()
    for a in (res.x, res.v):
        h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
    return res.status.name, int(res.nfev), len(res.x), h.hexdigest()[:24]


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_kernel_gives_the_recorded_bits(case):
    assert digest(case) == PINNED[case]


@pytest.mark.slow
def test_past_barrier_decides_as_barrier_indicator():
    """Brute force over random states with NaNs and infinities in every position (first, inner, last bond)."""
    rng = np.random.default_rng(12)
    specials = [np.nan, np.inf, -np.inf, -1.0, -1.0 - 2**-52, -1.0 + 2**-53, 0.0, -0.0]
    agree = crossed = 0
    for trial in range(4000):
        n = int(rng.integers(2, 40))
        y = rng.standard_normal(n) * rng.choice([0.1, 1.0, 4.0])
        alpha_bonds = np.abs(rng.standard_normal(n + 1)) * 0.5
        for _ in range(int(rng.integers(0, 3))):
            y[int(rng.integers(n))] = rng.choice(specials)
        if trial % 7 == 0:  # a term of exactly -1 or just past it
            j = int(rng.integers(1, n))
            alpha_bonds[j] = 1.0
            y[j] = y[j - 1] + rng.choice([-1.0, -1.0 - 2**-40, -1.0 + 2**-40])
        expected = barrier_indicator(y, alpha_bonds) < -1.0
        agree += past_barrier(y, alpha_bonds) == expected
        crossed += expected
    assert agree == 4000
    assert 500 < crossed < 3500  # both outcomes well represented


# ----------------------------------------------------------------------------- the C kernel (kernel/fput_kernel.c)
# The product's one C source, a twin of the numba kernel, must give the engine's bits for every variant the
# book runs.  A table of (setting, draw) pairs: the tolerance values of each draw are the engine's (drawn by
# fpulib in Python: no RNG in C), the inputs built from public fpulib functions, and each pair's E_k(t) at
# every sample s >= 1, its harmonic total, its status, its samples and its force evaluations must equal
# those of ``simulate_mode_energies``.  Here natively (gcc -O2 -ffp-contract=off, a shared library through
# ctypes); tests/test_wasm_kernel.py runs the same table through the WebAssembly build in Node.

ROOT = Path(__file__).resolve().parent.parent
KERNEL_C = ROOT / "kernel" / "fput_kernel.c"
GCC = shutil.which("gcc")
C_MODES = 4  # E_1..E_4, as the ensembles keep
C_SEED, C_DRAWS = 0, 100  # the ensembles' default (seed, draws): draw d is Setting.draw(0, 100, d)
C_T_END = 3000.0  # about 0.3 T_R at N = 64 (0.1 at N = 32): E_k(t) at 8 samples per T_1

#: The amplitude of mode 1 at which the harmonic energy of N = 8 reaches the largest double: near it the energies
#: overflow during a run (NONFINITE) with the barrier far away (alpha = 1e-156).
_OVERFLOW = math.sqrt(np.finfo(float).max) / math.sqrt(float(harmonic_energy(*mode_initial_state(8, 1, 1.0))))

#: (label, setting, draw): the live panels' table (:data:`fpulib.viz.live_panel.LIVE_PAIRS`: Eq. 1, Eq. 2 and
#: Eq. 5 with tolerance in each of the terms, the bond-disordered control, N from 8 to 64, tolerances from 0 to
#: ±20 %) and runs from other amplitudes; the ±10 % and ±20 % draws marked "diverges" leave the barrier (BARRIER)
#: or overflow (NONFINITE) inside the window.
C_PAIRS = [
    *LIVE_PAIRS,
    ("eq5 both 10% N=64 A=3 diverges", Setting(n=64, percent=10.0, coupling="asymmetric", amplitude=3.0), 10),
    (
        "eq5 linear 10% N=64 A=3 diverges",
        Setting(n=64, percent=10.0, terms="linear", coupling="asymmetric", amplitude=3.0),
        10,
    ),
    ("eq5 both 20% N=32 A=2 diverges", Setting(n=32, percent=20.0, coupling="asymmetric", amplitude=2.0), 3),
    ("eq2 both 1% N=16 A=400 past the barrier at t=0", Setting(n=16, percent=1.0, amplitude=400.0), 0),
    (
        "eq2 linear 10% N=8 overflows",
        Setting(n=8, alpha=1e-156, amplitude=0.7 * _OVERFLOW, percent=10.0, terms="linear"),
        3,
    ),
    (
        "eq2 linear 20% N=8 overflows late",
        Setting(n=8, alpha=1e-156, amplitude=0.705 * _OVERFLOW, percent=20.0, terms="linear"),
        1,
    ),
]


def c_problem(setting: Setting, draw: int, t_end: float = C_T_END, modes: int = C_MODES) -> dict:
    """The C kernel's inputs (``benchmarks/wasm_benchmark.py``: ``c_kernel_input``) for draw ``draw`` of ``setting``
    over ``t_end``, sampled every T_1/8, and the engine's run of the same chain (``simulate_mode_energies``):
    ``{"input": ..., "engine": ...}``."""
    chain = setting.draw(C_SEED, C_DRAWS, draw)
    every = fundamental_period(setting.n) / 8
    inp = c_kernel_input(chain, t_end, every, modes)
    run = simulate_mode_energies(chain, t_end, every, modes)
    return {"input": inp, "engine": run}


@cache
def c_problems() -> tuple:
    return tuple(c_problem(setting, draw) for _, setting, draw in C_PAIRS)


def check_c_result(label: str, engine, got: dict) -> list[str]:
    """What differs between the engine's run and the C kernel's ``got`` (``status``, ``written``, ``done``,
    ``e``: (written, M) with sample 0 from ``fput_sample``, ``total``): [] when every bit agrees."""
    bad = []
    written = len(engine.energies)
    if (int(got["status"]), int(got["written"]), int(got["done"])) != (int(engine.status), written, engine.nfev):
        bad.append(
            f"{label}: status/samples/nfev {got['status']}/{got['written']}/{got['done']} != "
            f"{int(engine.status)}/{written}/{engine.nfev}"
        )
        return bad
    e = np.asarray(got["e"], dtype=float).reshape(written, -1)
    total = np.asarray(got["total"], dtype=float)
    if e[1:].tobytes() != engine.energies[1:].tobytes():
        bad.append(f"{label}: E_k differ at {int(np.sum(e[1:] != engine.energies[1:]))} of {e[1:].size} values")
    if total[1:written].tobytes() != engine.total[1:].tobytes():
        bad.append(f"{label}: the harmonic total differs")
    # sample 0 is not the kernel's in the engine: NumPy projects it (a BLAS dot, (omega q)^2), which rounds
    # otherwise than the kernel's loop; fput_sample's must agree within 8 N eps of the harmonic energy
    bound = 8 * int(got["n"]) * np.finfo(float).eps * engine.total[0] if written else 0.0
    if written and not np.all(np.abs(e[0] - engine.energies[0]) <= bound):
        bad.append(f"{label}: sample 0 apart by more than 8 N eps of the total: {e[0]} vs {engine.energies[0]}")
    return bad


def test_the_pairs_cover_every_variant_and_both_divergences():
    runs = [p["engine"] for p in c_problems()]
    statuses = {int(r.status) for r in runs}
    assert statuses == {0, 1, 2}, statuses  # OK, BARRIER and NONFINITE all met
    inputs = [p["input"] for p in c_problems()]
    assert {i["conservative"] for i in inputs} == {0, 1}
    assert any(i["springs"] is not None for i in inputs)
    assert {i["n"] for i in inputs} >= {8, 16, 32, 48, 64}
    assert len(C_PAIRS) >= 20


@cache
def native_kernel(tmp: str):
    """kernel/fput_kernel.c as a shared library (gcc -O2 -ffp-contract=off), through ctypes."""
    lib = Path(tmp) / "libfput_kernel.so"
    cmd = [GCC, "-O2", "-ffp-contract=off", "-shared", "-fPIC", "-o", str(lib), str(KERNEL_C)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=120)
    return ctypes.CDLL(str(lib))


def run_native(lib, inp: dict, two_pass: int = 0) -> dict:
    """One problem through the native library: the dict of :func:`check_c_result`."""
    n, m, samples, pairs = inp["n"], inp["m"], inp["n_samples"], len(inp["kicks"])

    def dbl(values):
        return None if values is None else np.ascontiguousarray(values, dtype=np.float64)

    arrays = {k: dbl(inp[k]) for k in ("kicks", "drifts", "mass", "ratio", "bonds", "springs", "y0", "w0", "proj")}
    check = np.ascontiguousarray(inp["check"], dtype=np.int32)
    out_e = np.full(samples * m, np.nan)
    out_total = np.full(samples, np.nan)
    work = np.zeros(lib.fput_work_doubles(n, pairs))
    info = np.zeros(2, dtype=np.int32)

    def ptr(a):
        return None if a is None else a.ctypes.data_as(ctypes.c_void_p)

    lib.fput_run.restype = ctypes.c_int
    status = lib.fput_run(
        n, m, ctypes.c_double(inp["alpha"]), ctypes.c_double(inp["h"]), samples, ctypes.c_double(inp["lead"]),
        pairs, ptr(arrays["kicks"]), ptr(arrays["drifts"]), ptr(check), ptr(arrays["mass"]), ptr(arrays["ratio"]),
        ptr(arrays["bonds"]), ptr(arrays["springs"]), inp["conservative"], two_pass, ptr(arrays["y0"]),
        ptr(arrays["w0"]), ptr(arrays["proj"]), ptr(out_e), ptr(out_total), ptr(work), ptr(info),
    )  # fmt: skip
    x0, v0 = dbl(inp["x0"]), dbl(inp["v0"])
    e0 = np.full(m, np.nan)
    t0 = np.full(1, np.nan)
    lib.fput_sample(n, m, ptr(x0), ptr(v0), ptr(arrays["proj"]), ptr(e0), ptr(t0))
    written = int(info[0])
    out_e[:m] = e0
    out_total[0] = t0[0]
    return {
        "n": n,
        "status": status,
        "written": written,
        "done": int(info[1]),
        "e": out_e[: written * m],
        "total": out_total,
    }


@pytest.mark.slow
@pytest.mark.skipif(GCC is None, reason="needs gcc")
@pytest.mark.parametrize("two_pass", [0, 1], ids=["fused", "two-pass"])
def test_the_c_kernel_compiled_natively_gives_the_engines_bits(tmp_path_factory, two_pass):
    lib = native_kernel(str(tmp_path_factory.mktemp("ckernel")))
    bad = []
    for (label, _, _), problem in zip(C_PAIRS, c_problems(), strict=True):
        bad += check_c_result(label, problem["engine"], run_native(lib, problem["input"], two_pass))
    assert not bad, "\n".join(bad)
