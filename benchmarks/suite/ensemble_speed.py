"""(c) Ensemble: a 100-draw ensemble with 2 workers and with 1, and the one-off costs (numba compile, cache
load, import, the first T_R) measured in fresh processes."""

from __future__ import annotations

import time

import numpy as np

from fpulib.ensembles.ensemble import Setting, ensemble
from fpulib.studies.fidelity import ALPHA, N

from .common import fmt_s, fresh_probes, log, table
from .config import ENSEMBLE_REPEATS, Config

COMPILE_PROBE = """
import json, time
t0 = time.perf_counter()
import fpulib
from fpulib.ensembles.recurrence import recurrence_time
from fpulib.engine.simulate import simulate_mode_energies
t1 = time.perf_counter()
chain = fpulib.eq1_homogeneous(8)
def call():
    start = time.perf_counter()
    simulate_mode_energies(chain, 10.0, 1.0, 2)
    return time.perf_counter() - start
first = call()
second = call()
start = time.perf_counter()
recurrence_time(64)
print(json.dumps({"import": t1 - t0, "first": first, "second": second, "t_rec": time.perf_counter() - start}))
"""


def section(cfg: Config) -> tuple[str, dict]:
    setting = Setting(n=N, alpha=ALPHA, percent=1.0)
    setting.recurrence_time()
    ensemble(setting, draws=2, seed=0, progress=False)  # warm: kernel compiled, T_R cached

    def run(workers):  # (CPU seconds of this process, result)
        cpu = time.process_time()
        result = ensemble(setting, draws=cfg.draws, seed=0, progress=False, workers=workers)
        return time.process_time() - cpu, result

    runs = {}  # workers -> (best seconds, timing runs, (CPU seconds, result) of the best run)
    slowest = {}  # workers -> seconds of the slowest run
    for workers in (2, 1):
        log(f"(c) ensemble, {cfg.draws} draws, workers={workers}, {ENSEMBLE_REPEATS} runs")
        times, outs = [], []
        for _ in range(ENSEMBLE_REPEATS):
            start = time.perf_counter()
            outs.append(run(workers))
            times.append(time.perf_counter() - start)
        best = int(np.argmin(times))
        runs[workers] = (times[best], ENSEMBLE_REPEATS, outs[best])
        slowest[workers] = max(times)
    a, b = runs[2][2][1], runs[1][2][1]
    identical = np.array_equal(a.R, b.R, equal_nan=True) and np.array_equal(a.energies, b.energies, equal_nan=True)
    counts = {c: int(np.sum(a.labels == c)) for c in ("recurrence", "weak", "broken", "diverged")}
    comp = fresh_probes(COMPILE_PROBE, "c", results_cache=True)
    cold, warm = comp["empty cache"], comp["filled cache"]
    compile_s = cold["first"] - cold["second"]
    load_s = warm["first"] - warm["second"]
    rows = [
        [
            f"ensemble, {cfg.draws} draws, workers={w}",
            fmt_s(seconds) + ("" if n_runs == 1 else f" (best of {n_runs})"),
            fmt_s(slowest[w]),
            fmt_s(seconds * 100 / cfg.draws),
            fmt_s(seconds / cfg.draws),
            f"{cpu / seconds:.2f}",
        ]
        for w, (seconds, n_runs, (cpu, _)) in runs.items()
    ]
    once = [
        ["numba compile of the kernel (fresh process, empty cache: first call − second call)", fmt_s(compile_s)],
        ["loading the kernel from numba's on-disk cache (fresh process, filled cache)", fmt_s(load_s)],
        ["`import fpulib` (fresh process, filled cache)", fmt_s(warm["import"])],
        ["T_R of the homogeneous N = 64 chain, computed (fresh process, empty results cache)", fmt_s(cold["t_rec"])],
        ["T_R of the same, read from the results cache (fresh process)", fmt_s(warm["t_rec"])],
    ]
    text = "\n".join(
        [
            f"## (c) Ensemble: `ensemble(Setting(n={N}, alpha={ALPHA}, percent=1.0), draws={cfg.draws}, seed=0)`",
            "",
            "Default run length 1.5 T_R, sampling T_1/8, bm6 dt 0.5, 4 modes kept.  Timed with the kernel compiled "
            "and T_R cached (both are one-off costs per process, listed below).",
            "",
            table(["run", "wall time", "slowest run", "per 100 draws", "per draw", "CPU time ÷ wall time"], rows),
            "",
            f"Parallel speed-up with 2 workers: {runs[1][0] / runs[2][0]:.2f}× (best runs).  CPU ÷ wall below 2 "
            "means other processes of this machine took a core; on a virtual machine a busy host can slow the "
            "runs without showing there, which the slowest run shows.  Results identical for workers=1 "
            f"and 2: {'yes' if identical else '**no**'}.  Classes: {counts}.",
            "",
            table(["one-off cost", "time"], once),
        ]
    )
    return text, {"ensemble_100": runs[2][0] * 100 / cfg.draws, "compile": compile_s, "scaled": cfg.draws != 100}
