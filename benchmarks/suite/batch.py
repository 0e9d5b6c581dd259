"""(e) Batch kernel: L draws in the vector lanes of ``integrate_batch_kernel`` against the scalar kernel and
against its plain C twin ``kernel/fput_batch.c``, its instruction mix and this CPU's add/mul peak; then the
100-draw ensemble before (one draw per thread, scalar kernel) and after (batches of L draws)."""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
import time
from functools import partial
from pathlib import Path

import numba
import numpy as np

from fpulib._interrupt import run_jobs
from fpulib.engine.integrators.splitting import DEFAULT_SCHEME, LANES, LANES_BY_ISA, integrate_batch_kernel
from fpulib.ensembles.ensemble import Setting, ensemble
from fpulib.ensembles.recurrence import WINDOW
from fpulib.studies.fidelity import ALPHA, MODES, N

from .common import (
    C_BATCH_SOURCE,
    C_EXTRA_FLAGS,
    C_PEAK_SOURCE,
    X86,
    fmt_s,
    fmt_x,
    fresh_probes,
    log,
    parse_peaks,
    table,
)
from .config import ENSEMBLE_REPEATS, Config
from .kernel import C_RUN_TIMEOUT, kernel_call, kernel_input, run_batch, run_c, run_scalar, write_c_input

#: gcc flags of the C twin of the batch kernel: numba's rounding, and 512-bit vectors as numba's
#: batch kernel asks LLVM for (``_wide_vectors``).
C_BATCH_FLAGS = [
    "-O3",
    "-march=native",
    "-ffp-contract=off",
    *(["-mprefer-vector-width=512"] if X86 else []),
    *C_EXTRA_FLAGS,
]
#: Lanes timed in (e); the engine's LANES (one register of doubles: LANES_BY_ISA) is one of them.
BATCH_LANES = (4, 8, 16)
BATCH_REPEATS = 5

BATCH_COMPILE_PROBE = """
import json, time
import fpulib
from fpulib.engine.simulate import simulate_mode_energies, simulate_mode_energies_batch
chains = [fpulib.eq1_homogeneous(8)] * 3
def call(f):
    start = time.perf_counter()
    f()
    return time.perf_counter() - start
scalar = [call(lambda: simulate_mode_energies(chains[0], 10.0, 1.0, 2)) for _ in range(2)]
batch = [call(lambda: simulate_mode_energies_batch(chains, 10.0, 1.0, 2)) for _ in range(2)]
print(json.dumps({"scalar": scalar, "batch": batch}))
"""


def vector_mix() -> dict:
    """The instruction mix of a fresh (uncached) compile of the batch kernel at LANES lanes: zmm arithmetic,
    scalar arithmetic and FMA instructions in its assembly (numba shows no assembly of cached code)."""
    fresh = numba.njit(nogil=True, boundscheck=False)(integrate_batch_kernel.py_func)
    kernel_call(kernel_input(2), LANES, kernel=fresh)
    asm = "\n".join(fresh.inspect_asm().values())
    count = lambda pattern: len(re.findall(pattern, asm))  # noqa: E731
    return {
        "zmm_arith": count(r"\bv(add|sub|mul|div|min)pd\s[^\n]*zmm"),
        "ymm_arith": count(r"\bv(add|sub|mul|div|min)pd\s[^\n]*ymm"),
        "scalar_arith": count(r"\bv(add|sub|mul|div|min)sd\b"),
        "fma": count(r"\bvfn?m(add|sub)\d*[ps]d\b"),
    }


def fused_loop(mix: dict) -> str:
    """The fused kick-drift-force loop in words: its register width and arithmetic instructions per LANES lanes."""
    width, doubles = ("zmm", 8) if mix["zmm_arith"] else ("ymm", 4)
    registers = max(LANES // doubles, 1)
    if registers == 1:
        return f"{width} loop of 9 arithmetic instructions per {LANES} lanes (one register)"
    return f"{width} loop of {registers} × 9 arithmetic instructions per {LANES} lanes ({registers} registers of {doubles})"


def peak_addmul(tmp: Path) -> dict | None:
    """This CPU's peak of independent multiplies and adds (no FMA), from ``benchmarks/c/peak_addmul.c``.

    Returns the Gflop/s of every vector width the compiler targets (``zmm`` only with AVX-512,
    ``ymm`` with AVX, ``xmm`` or ``neon``, ``scalar``), ``"isa"`` (the widest) and ``"lanes"`` (its
    doubles per register); ``None`` without gcc.
    """
    gcc = shutil.which("gcc")
    if gcc is None:
        return None
    exe = tmp / "peak_addmul"
    flags = ["-O2", "-march=native", "-ffp-contract=off", *C_EXTRA_FLAGS]
    subprocess.run([gcc, *flags, "-o", str(exe), str(C_PEAK_SOURCE)], check=True, timeout=C_RUN_TIMEOUT)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True, timeout=C_RUN_TIMEOUT).stdout
    return parse_peaks(out)


def scalar_ensemble(setting: Setting, draws: int, workers: int):
    """The ensemble as it ran before the batch kernel: one draw per job and thread, the scalar kernel
    (``fpulib.ensembles.ensemble.measure_draw``, what :func:`fpulib.ensembles.ensemble.simulate_draw` runs), on ``workers`` threads."""
    from fpulib.ensembles import ensemble as E

    plan = E.plan_ensemble(
        E.check_ensemble_arguments(
            setting,
            draws,
            0,
            t_end=None,
            sample_every=None,
            keep_modes=4,
            window=WINDOW,
            method=DEFAULT_SCHEME,
            dt=None,
            workers=workers,
            progress=False,
        )
    )
    stop = E.StopToken()
    collected = E.DrawCollector(plan)

    def job(d):
        chain = setting.draw(plan.seed, plan.draws, d)
        res, metrics = E.measure_draw(
            setting, chain, plan.t_end, plan.sample_every, 4, plan.t_recurrence, plan.window, plan.method, plan.dt, stop
        )
        return chain, res.energies[:, :4], res, metrics

    run_jobs(job, draws, workers, stop, collected.store)
    return collected.result(plan)


def batch_speed(cfg: Config) -> tuple[str, dict]:
    inp = kernel_input(max(cfg.kernel_intervals // 10, 100))  # a tenth of (b): the 16-lane runs do 16 draws' work
    osc_steps = inp.steps * inp.n
    with tempfile.TemporaryDirectory(prefix="fput_batch_") as tmp:
        tmp = Path(tmp)
        input_file = tmp / "input.txt"
        write_c_input(input_file, inp)
        runners = {"numba scalar kernel": (partial(run_scalar, inp, time.thread_time), 1)}
        for lanes in BATCH_LANES:
            runners[f"numba batch kernel, {lanes} lanes"] = (partial(run_batch, inp, lanes), lanes)
        gcc = shutil.which("gcc")
        if gcc is not None:
            for lanes in BATCH_LANES:
                exe = tmp / f"fput_bm6_batch_{lanes}"
                subprocess.run(
                    [gcc, *C_BATCH_FLAGS, f"-DLANES={lanes}", "-o", str(exe), str(C_BATCH_SOURCE), "-lm"],
                    check=True,
                    timeout=C_RUN_TIMEOUT,
                )
                runners[f"plain C twin, {lanes} lanes"] = (partial(run_c, exe, input_file), lanes)
        for run, _ in runners.values():
            run()  # compile / load from the cache
        log(f"(e) scalar and batch kernels, {inp.steps:,} steps, best of {BATCH_REPEATS}")
        best: dict = {}
        for _ in range(BATCH_REPEATS):
            for name, (run, _) in runners.items():
                best[name] = min(best.get(name, (math.inf,)), run())
        peaks = peak_addmul(tmp)
    log("(e) instruction mix of a fresh compile of the batch kernel")
    mix = vector_mix()
    per_draw = {name: best[name][0] / (osc_steps * lanes) * 1e9 for name, (_, lanes) in runners.items()}
    scalar = per_draw["numba scalar kernel"]
    e1 = best["numba scalar kernel"][4]
    engine = f"numba batch kernel, {LANES} lanes"
    rows = []
    for name, (_, lanes) in runners.items():
        c_twin = f"plain C twin, {lanes} lanes"
        over_c = (
            per_draw[name] / per_draw[c_twin] if name.startswith("numba batch") and c_twin in per_draw else math.nan
        )
        rows.append(
            [
                name + (" (the engine's)" if name == engine else ""),
                f"{best[name][0]:.3f} s",
                f"{per_draw[name]:.2f}",
                f"{scalar / per_draw[name]:.2f}×",
                fmt_x(over_c),
                "yes" if best[name][4] == e1 else f"**no** ({best[name][4]:.17g})",
            ]
        )
    # roofline: operations counted from the kernel's loops (conservative path, bm6, as timed here)
    pairs_per_step = len(inp.program[1]) / inp.steps_per_sample
    flops_pair = 9  # per site: g diff, × kick, + w; × a, + y; y − left, × αb, × r, + r
    flops_barrier = 4  # per site and step: y − left, × αb, min (compare + select counted as 1) ... and the store
    flops_sample = 2 + 4 * MODES + 5  # per site and sample: 2 divisions, the projection, the harmonic total
    flops = flops_pair * pairs_per_step + flops_barrier + flops_sample / inp.steps_per_sample
    bytes_pair = 8 * (6 + 3)  # loads g[j+L], g[j], kick, w, y, αb; stores w, y, g (the left y stays in a register)
    bytes_step = bytes_pair * pairs_per_step + 8 * 3
    engine_ns = per_draw[engine]
    gflops = flops / engine_ns
    roof = ""
    if peaks:
        isa = peaks["isa"]
        widths = ", ".join(f"{peaks[w]:.1f} with {w}" for w in ("zmm", "ymm", "xmm", "neon") if w in peaks and w != isa)
        roof = (
            f"This CPU's peak of independent multiplies and adds (`benchmarks/c/peak_addmul.c`, 8 chains of "
            f"multiply-then-add, CPU time, best of 7; widest registers here: {isa}, {peaks['lanes']} doubles): "
            f"**{peaks[isa]:.1f} Gflop/s with {isa}**, {widths + ', ' if widths else ''}"
            f"{peaks['scalar']:.1f} scalar (one core; FMA would double the flops but changes the rounding).  "
            f"The batch kernel does about {flops:.0f} flops per oscillator-step ({flops_pair} per site and force "
            f"evaluation × {pairs_per_step:.2f} evaluations per step, {flops_barrier} for the barrier test, "
            f"{flops_sample / inp.steps_per_sample:.1f} for the samples) and moves about {bytes_step:.0f} bytes between "
            f"registers and the L1 cache ({bytes_pair} per site and evaluation; the state of {LANES} lanes, "
            f"{(inp.n + 1) * LANES * 8 * 4 / 1024:.0f} KiB plus the kick table, stays in L1/L2): "
            f"{gflops:.1f} Gflop/s at {engine_ns:.2f} ns per oscillator-step, **{gflops / peaks[isa]:.0%} of the {isa} "
            f"peak**; at that peak it would take {flops / peaks[isa]:.2f} ns.  The scalar kernel "
            f"({scalar:.2f} ns, {flops / scalar:.1f} Gflop/s) is already vectorised by LLVM across sites "
            f"({peaks['lanes']} doubles a register, the carried left neighbour as a first-order recurrence), at "
            f"{flops / scalar / peaks[isa]:.0%} of the {isa} peak.  So {LANES} lanes do not buy {LANES}×: the gain is the "
            f"batch kernel's higher share of the same peak (no recurrence shuffles, one loop set-up per pair for "
            f"{LANES} draws)."
        )
    text = "\n".join(
        [
            f"## (e) Batch kernel: {DEFAULT_SCHEME}, dt {inp.h:g}, N = {inp.n}, homogeneous chain, draws in vector lanes",
            "",
            f"{inp.steps:,} steps (sampled as in (b)), for 1 draw (the scalar kernel `integrate_kernel`) and for "
            f"L identical draws in the lanes of the batch kernel (`integrate_batch_kernel`) and of its plain C twin "
            f"(`kernel/fput_batch.c`, gcc {' '.join(C_BATCH_FLAGS)}).  Timed in **CPU time of the running thread** "
            f"(`time.thread_time`, `CLOCK_THREAD_CPUTIME_ID`), best of {BATCH_REPEATS} runs taken in turns, because the "
            "machine is shared: CPU time does not count the other jobs' time slices (it still counts their cache "
            "pollution).  Per draw: the time ÷ L.",
            "",
            table(
                [
                    "kernel",
                    "CPU time (all lanes)",
                    "ns / oscillator-step / draw",
                    "scalar ÷ this",
                    "numba ÷ C twin",
                    "E_1 of lane 0 = scalar's, bit for bit",
                ],
                rows,
            ),
            "",
            f"Instruction mix of the batch kernel ({LANES} lanes, fresh compile, whole function): {mix['zmm_arith']} "
            f"zmm arithmetic instructions, {mix['ymm_arith']} ymm, {mix['scalar_arith']} scalar, **{mix['fma']} FMA** "
            "(no contraction: numba's default `fastmath=False`).  The fused kick-drift-force loop is one "
            f"{fused_loop(mix)} and site (`vsubpd`, `vmulpd`, `vaddpd`; the left neighbour carried in a register).  "
            f"The engine's lane count here is {LANES}: one register of doubles of the widest vectors numba compiles "
            f"for (`LANES_BY_ISA`: {', '.join(f'{isa} {n}' for isa, n in LANES_BY_ISA.items())}).",
            "",
            roof,
        ]
    )
    return text, {
        "batch_ns": engine_ns,
        "batch_ratio": scalar / engine_ns,
        "batch_over_c": per_draw[engine] / per_draw.get(f"plain C twin, {LANES} lanes", math.nan),
        "mix": mix,
        "peaks": peaks,
        "share_of_peak": gflops / peaks[peaks["isa"]] if peaks else math.nan,
        "flops": flops,
    }


def batch_ensemble(cfg: Config) -> tuple[str, dict]:
    setting = Setting(n=N, alpha=ALPHA, percent=1.0)
    setting.recurrence_time()
    ensemble(setting, draws=2, seed=0, progress=False)
    scalar_ensemble(setting, 2, 2)
    log(f"(e) ensemble of {cfg.draws} draws, 2 workers: scalar (before) and batch (after), {ENSEMBLE_REPEATS} rounds")
    times = {"before: one draw per thread, scalar kernel": [], f"after: batches of {LANES} draws, batch kernel": []}
    cpu = {k: [] for k in times}
    results = {}
    for _ in range(ENSEMBLE_REPEATS):
        for name in times:
            c0, t0 = time.process_time(), time.perf_counter()
            if name.startswith("before"):
                results[name] = scalar_ensemble(setting, cfg.draws, 2)
            else:
                results[name] = ensemble(setting, draws=cfg.draws, seed=0, progress=False, workers=2)
            times[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
    a, b = results.values()
    same = np.array_equal(a.R, b.R, equal_nan=True) and np.array_equal(a.energies, b.energies, equal_nan=True)
    comp = fresh_probes(BATCH_COMPILE_PROBE, "e")
    rows = []
    for name, ts in times.items():
        k = int(np.argmin(ts))
        rows.append([name, fmt_s(ts[k]) + f" (best of {len(ts)})", fmt_s(max(ts)), f"{cpu[name][k] / ts[k]:.2f}"])
    before, after = (min(ts) for ts in times.values())
    compile_rows = [
        [f"{kind} kernel, {label}", fmt_s(comp[label][kind][0] - comp[label][kind][1])]
        for label in comp
        for kind in ("scalar", "batch")
    ]
    text = "\n".join(
        [
            f"### Ensemble, `ensemble(Setting(n={N}, alpha={ALPHA}, percent=1.0), draws={cfg.draws}, seed=0, workers=2)`",
            "",
            "Before: the ensemble's old runner (one draw per job, the scalar kernel), rebuilt in the benchmark "
            "from `fpulib.ensembles.ensemble.measure_draw` and `fpulib._interrupt.run_jobs`; after: `ensemble` itself.  Wall time, the two "
            f"taken in turns, {ENSEMBLE_REPEATS} rounds.",
            "",
            table(["run", "wall time", "slowest", "CPU ÷ wall"], rows),
            "",
            f"After ÷ before: **{after / before:.2f}** (speed-up {before / after:.2f}×).  R and every E_k series "
            f"identical before and after: {'yes' if same else '**no**'}.",
            "",
            "numba compile time, fresh process (first call − second call of `simulate_mode_energies` for the "
            "scalar kernel, then `simulate_mode_energies_batch` for the batch kernel; the scalar one includes the "
            "shared helpers):",
            "",
            table(["kernel, cache", "time"], compile_rows),
        ]
    )
    cold = comp["empty cache"]
    return text, {
        "ensemble_before": before,
        "ensemble_after": after,
        "batch_compile": cold["batch"][0] - cold["batch"][1],
    }


def section(cfg: Config) -> tuple[str, dict]:
    start = os.getloadavg()
    text1, n1 = batch_speed(cfg)
    text2, n2 = batch_ensemble(cfg)
    load = "Load average (1, 5, 15 min) at the start of section (e): {}; at its end: {}.".format(
        *(", ".join(f"{x:.2f}" for x in avg) for avg in (start, os.getloadavg()))
    )
    heading, rest = text1.split("\n", 1)
    return heading + "\n\n" + load + "\n" + rest + "\n\n" + text2, {**n1, **n2}
