"""(b) Kernel speed: fpulib's compiled kernel against its plain C twin ``kernel/fput_kernel.c``, built with
numba's rounding and with GCC's default (FMA), each in the fused and in the two-pass loop structure."""

from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
from functools import partial
from pathlib import Path

import numba

from fpulib.engine.integrators.splitting import DEFAULT_SCHEME
from fpulib.ensembles.recurrence import recurrence_time
from fpulib.studies.fidelity import ALPHA, MODES, N

from .common import C_DRIVER, C_EXTRA_FLAGS, C_SOURCE, KERNEL_DIR, fmt_s, log, table
from .config import Config
from .kernel import C_RUN_TIMEOUT, KernelInput, kernel_input, run_c, run_scalar, write_c_input

SAME_ROUNDING, FMA = "same rounding as numba", "GCC default (FMA contraction)"
C_FLAGS = {  # build label -> gcc flags
    SAME_ROUNDING: ["-O3", "-march=native", "-ffp-contract=off", *C_EXTRA_FLAGS],
    FMA: ["-O3", "-march=native", *C_EXTRA_FLAGS],
}
#: The C rows: (loop structure passed to the program, build label).  The first row is the
#: operation-for-operation twin of the numba kernel; the requirement compares numba with the
#: fastest row that rounds like numba.
C_RUNS = [("fused", SAME_ROUNDING), ("two-pass", SAME_ROUNDING), ("fused", FMA), ("two-pass", FMA)]
C_LOOPS = {
    "fused": "fused loop, as numba",
    "two-pass": "two-pass loop",
}


def compile_c(tmp: Path, input_file: Path) -> dict[tuple[str, str], object]:
    """Every C run of ``C_RUNS`` on ``input_file`` as a callable without arguments, compiled into ``tmp``
    (empty without gcc)."""
    gcc = shutil.which("gcc")
    if gcc is None:
        return {}
    exes = {}
    for k, (label, flags) in enumerate(C_FLAGS.items()):
        exes[label] = tmp / f"fput_bm6_{k}"
        cmd = [gcc, *flags, "-I", str(KERNEL_DIR), "-o", str(exes[label]), str(C_DRIVER), str(C_SOURCE), "-lm"]
        subprocess.run(cmd, check=True, timeout=C_RUN_TIMEOUT)
    return {(loop, label): partial(run_c, exes[label], input_file, loop) for loop, label in C_RUNS}


def kernel_row(label: str, build: str, seconds: float, e1: float, inp: KernelInput, pairs: int, t_nb: float) -> list:
    """The first seven columns of a row of the kernel table (the caller adds the difference to numba)."""
    osc_steps = inp.steps * inp.n
    return [
        label,
        build,
        fmt_s(seconds),
        f"{seconds / osc_steps * 1e9:.2f}",
        f"{seconds / (pairs * inp.n) * 1e9:.3f}",
        f"{t_nb / seconds:.2f}×",
        f"{e1:.15e}",
    ]


def section(cfg: Config) -> tuple[str, dict]:
    inp = kernel_input(cfg.kernel_intervals)
    with tempfile.TemporaryDirectory(prefix="fput_bm6_") as tmp:
        input_file = Path(tmp) / "input.txt"
        write_c_input(input_file, inp)
        runners = {"numba": partial(run_scalar, inp), **compile_c(Path(tmp), input_file)}
        runners["numba"]()  # compile / load from the cache
        log(f"(b) numba kernel and {len(runners) - 1} C runs, {inp.steps:,} steps, best of {cfg.kernel_repeats}")
        best: dict = {}
        for _ in range(cfg.kernel_repeats):  # interleaved, so that a change of machine load hits all alike
            for name, runner in runners.items():
                best[name] = min(best.get(name, (math.inf,)), runner())
    t_nb, status, _, pairs, e1_nb = best.pop("numba")
    if status != 0:
        raise RuntimeError(f"the kernel benchmark run stopped with status {status}")
    for name, (_, status_c, _, pairs_c, _) in best.items():
        if (status_c, pairs_c) != (status, pairs):
            raise RuntimeError(f"C ({name}) and numba did different work: {pairs_c} vs {pairs} pairs")
    label = "fpulib numba kernel (`integrate_kernel`, fused loop)"
    rows = [[*kernel_row(label, f"numba {numba.__version__}", t_nb, e1_nb, inp, pairs, t_nb), "—"]]
    for (loop, build), (t_c, _, _, _, e1_c) in best.items():
        row = kernel_row(
            f"plain C, {C_LOOPS[loop]}, {build}", "gcc " + " ".join(C_FLAGS[build]), t_c, e1_c, inp, pairs, t_nb
        )
        rows.append([*row, f"{abs(e1_c - e1_nb) / abs(e1_nb):.1e}"])
    if not best:
        rows.append(["plain C", "gcc not found", *["—"] * 6])
    same_rounding = {key: val for key, val in best.items() if key[1] == SAME_ROUNDING}
    agree = max((abs(val[4] - e1_nb) / abs(e1_nb) for val in same_rounding.values()), default=math.nan)
    fastest = min(same_rounding, key=lambda key: same_rounding[key][0]) if same_rounding else None
    ratio = t_nb / same_rounding[fastest][0] if fastest else math.nan
    fastest_any = min(best, key=lambda key: best[key][0]) if best else None
    headers = [
        "implementation",
        "build",
        "wall time",
        "ns / oscillator-step",
        "ns / oscillator / force eval",
        "numba ÷ this",
        "E_1 at the last sample",
        "rel. diff. to numba",
    ]
    lines = [
        f"## (b) Kernel speed: {DEFAULT_SCHEME}, dt {inp.h:g}, N = {inp.n}, homogeneous chain",
        "",
        f"{inp.steps:,} steps ({inp.steps * inp.h / recurrence_time(N, ALPHA):.2f} T_R) of the same merged interval "
        f"program (`interval_program({DEFAULT_SCHEME}, {inp.steps_per_sample})`: {len(inp.program[1])} "
        f"force evaluations per {inp.steps_per_sample} steps), sampled every {inp.steps_per_sample} steps with "
        f"the on-the-fly projection onto {MODES} modes, in both implementations; only the integration loop is timed, "
        f"best of {cfg.kernel_repeats} runs taken in turns (`time.perf_counter` around the numba call, "
        "`CLOCK_MONOTONIC` in C).  "
        "The C twin is the product's C kernel `kernel/fput_kernel.c` (driven by `benchmarks/c/fput_bm6_main.c`), compiled in this run.  It is built in the kernel's own loop "
        "structure (*fused*: kick, drift and the new bond force in one loop over the sites, the new position of "
        "the left neighbour carried in a register) and in the *two-pass* structure (kick and drift, then a "
        "separate loop over the bonds), because GCC does not vectorise the fused loop (`-fopt-info-vec-missed`: "
        "“unsupported use in stmt” for the carried neighbour) while it does vectorise both loops of the "
        "two-pass form; both forms give the same bits.  The requirement compares numba with the fastest C run "
        "that rounds as numba does.",
        "",
        table(headers, rows),
        "",
    ]
    if fastest:
        lines.append(
            f"The C runs that round as numba does agree with it on E_1 to {agree:.1e} relative (required ≤ 1e-10)"
            + (": they compute the same thing." if agree <= 1e-10 else ": **they do not compute the same thing**.")
            + f"  Numba ÷ fastest C of the same rounding ({C_LOOPS[fastest[0]]}): **{ratio:.2f}×**; "
            f"numba ÷ fastest C of any build ({C_LOOPS[fastest_any[0]]}, {fastest_any[1]}): "
            f"{t_nb / best[fastest_any][0]:.2f}×."
        )
    else:
        lines.append("No C compiler: the C rows are missing.")
    return "\n".join(lines), {"numba_over_c": ratio, "agree": agree}
