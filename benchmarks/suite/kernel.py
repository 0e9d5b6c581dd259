"""The kernel runner of sections (b) and (e): the homogeneous chain as the compiled kernels' inputs, one
call of the scalar or of the batch kernel timed around the call only, the input file of the C twins and
one run of a C program."""

from __future__ import annotations

import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import fpulib as F
from fpulib.engine.integrators.splitting import (
    DEFAULT_DT,
    DEFAULT_SCHEME,
    LANES,
    SCHEMES,
    ChainParams,
    Control,
    LaneState,
    Outputs,
    StepProgram,
    integrate_batch_kernel,
    integrate_kernel,
    interval_program,
)
from fpulib.engine.modes import mode_frequencies, mode_matrix
from fpulib.studies.fidelity import ALPHA, MODES, N

#: ``(seconds, status, samples, pairs, E_1 at the last sample)`` of one run, numba or C.
Run = tuple[float, int, int, int, float]


@dataclass
class KernelInput:
    """Arguments of fpulib's kernel for the homogeneous chain, sampled every 16 steps with 4 modes."""

    n: int
    h: float
    steps_per_sample: int
    n_samples: int
    program: tuple
    mass: np.ndarray
    bonds: np.ndarray
    x0: np.ndarray
    v0: np.ndarray
    proj: np.ndarray

    @property
    def steps(self) -> int:
        return (self.n_samples - 1) * self.steps_per_sample


def kernel_input(intervals: int, steps_per_sample: int = 16) -> KernelInput:
    chain = F.eq1_homogeneous(N, ALPHA)
    proj = np.empty((N + 1, MODES))
    proj[:N] = mode_matrix(N)[:, :MODES]
    proj[N] = mode_frequencies(N)[:MODES] ** 2
    return KernelInput(
        n=N,
        h=DEFAULT_DT,
        steps_per_sample=steps_per_sample,
        n_samples=intervals + 1,
        program=interval_program(SCHEMES[DEFAULT_SCHEME], steps_per_sample),
        mass=np.ascontiguousarray(chain.nonlinear, dtype=float),
        bonds=np.ascontiguousarray(chain.bonds, dtype=float),
        x0=chain.x0.copy(),
        v0=chain.v0.copy(),
        proj=proj,
    )


def chain_arrays(inp: KernelInput, lanes: int | None = None) -> list[np.ndarray]:
    """``y0, w0, mass, ratio, bonds`` of the kernels: the chain of ``inp`` once (``lanes=None``, the scalar
    kernel) or ``lanes`` copies of it, flat and lanes-innermost (the batch kernel).  The ratio ℓ/m is
    unused on the conservative path."""
    arrays = [inp.mass * inp.x0, inp.mass * inp.v0, inp.mass, np.ones(inp.n), inp.bonds]
    return arrays if lanes is None else [np.repeat(a, lanes) for a in arrays]


def kernel_call(inp: KernelInput, lanes: int | None = None, kernel=None, clock=time.perf_counter):
    """One call of a compiled kernel on the chain of ``inp``: ``(seconds, status, written, pairs, out_e)``,
    timed by ``clock`` around the call only (like the C programs, which time their loop).

    Both kernels take the same records (``fpulib.engine.integrators.splitting.LaneState`` and the others).
    ``lanes=None`` calls the scalar kernel (``kernel`` defaults to ``integrate_kernel``), a number of
    lanes the batch kernel (``kernel`` defaults to ``integrate_batch_kernel``; a fresh compile of it, or
    a stand-in that records its arguments, may be passed).  The stop flag
    (:class:`fpulib._interrupt.StopToken`) is never set here.
    """
    y0, w0, mass, ratio, bonds = chain_arrays(inp, lanes)
    if lanes is None:
        kernel = integrate_kernel if kernel is None else kernel
        out_e, out_total = np.full((inp.n_samples, MODES), np.nan), np.full(inp.n_samples, np.nan)
        empty = np.empty((0, inp.n))
        outputs = Outputs(inp.proj, out_e, out_total, empty, empty)
    else:
        kernel = integrate_batch_kernel if kernel is None else kernel
        out_e = np.full((inp.n_samples, MODES, lanes), np.nan)
        out_total = np.full((inp.n_samples, lanes), np.nan)
        outputs = Outputs(inp.proj, out_e, out_total)
    args = (
        LaneState(y0, w0),
        ChainParams(mass, ratio, bonds, ALPHA, True),
        StepProgram(inp.h, inp.program, inp.n_samples),
        outputs,
        Control.for_lanes(1 if lanes is None else lanes, np.zeros(1, dtype=np.uint8)),
    )
    start = clock()
    status, written, pairs = kernel(*args)
    seconds = clock() - start
    return seconds, status, written, pairs, out_e


def run_scalar(inp: KernelInput, clock=time.perf_counter) -> Run:
    """One call of the scalar kernel ``integrate_kernel``, timed by ``clock``: (b) in wall time, (e) in the
    CPU time of this thread (``time.thread_time``)."""
    seconds, status, written, pairs, out_e = kernel_call(inp, clock=clock)
    return seconds, int(status), int(written), int(pairs), float(out_e[written - 1, 0])


def run_batch(inp: KernelInput, lanes: int = LANES) -> Run:
    """One call of the batch kernel on ``lanes`` copies of the chain, in the CPU time of this thread
    (``time.thread_time``); E_1 of lane 0 at the last sample."""
    seconds, status, written, pairs, out_e = kernel_call(inp, lanes, clock=time.thread_time)
    return seconds, int(status[0]), int(written[0]), int(pairs[0]), float(out_e[written[0] - 1, 0, 0])


#: Seconds a C program's run or compile may take before the benchmark stops it (a hung program, not a slow one).
C_RUN_TIMEOUT = 600


def write_c_input(path: Path, inp: KernelInput) -> None:
    """The input file of the C programs (``benchmarks/c/fput_bm6_main.c``: format in its header comment)."""
    lead, kicks, drifts, check = inp.program
    lines = [f"{inp.n} {MODES} {ALPHA:.17g} {inp.h:.17g} {inp.n_samples}", f"{lead:.17g} {len(kicks)}"]
    lines += [f"{k:.17g} {d:.17g} {int(c)}" for k, d, c in zip(kicks, drifts, check, strict=True)]
    for arr in (inp.mass, inp.bonds, inp.x0, inp.v0, inp.proj.ravel()):
        lines.append(" ".join(f"{float(v):.17g}" for v in arr))
    path.write_text("\n".join(lines) + "\n")


def run_c(exe: Path, input_file: Path, *args: str) -> Run:
    """One run of a C program on ``input_file`` (one repeat; ``args`` follow, e.g. the loop structure)."""
    out = subprocess.run(
        [str(exe), str(input_file), "1", *args], capture_output=True, text=True, check=True, timeout=C_RUN_TIMEOUT
    )
    fields = out.stdout.split()
    # the twin (fput_bm6_main.c) prints "seconds status written pairs E_1 total", the batch twin (fput_batch.c)
    # the first five: any other count is a broken program, not a run
    if len(fields) not in (5, 6):
        raise RuntimeError(f"{exe.name} printed {len(fields)} fields, not 5 or 6: {out.stdout[:200]!r}")
    sec, status, written, pairs, e1 = fields[:5]
    return float(sec), int(status), int(written), int(pairs), float(e1)
