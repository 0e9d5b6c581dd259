"""The sweep (fpulib.sweep) on LocalCluster with 1 and 2 workers against ensemble() on the same grid.

Run from the repository root::

    .venv/bin/python benchmarks/sweep_benchmark.py            # ~2 min on 2 cores
    .venv/bin/python benchmarks/sweep_benchmark.py --quick    # < 1 min

It measures, side by side in one run (markdown on stdout):

1. one draw of N = 32, 64, 128 (span 1.5, bm6), serial: the cost model's constant
   ``c = t_draw / (N**3.5 * span)`` (:data:`fpulib.sweep.COST_C`);
2. the N = 64 grid (symmetric and asymmetric, ``draws`` each) through ``ensemble(workers=1|2)`` and
   through ``sweep`` on a LocalCluster of 1 and 2 workers (started before the clock; start-up
   reported apart), with the default batch;
3. the task overhead: a sweep of N = 8 with one draw per task (a draw of N = 8 costs ~0.2 ms), so
   the wall time per task is the overhead; divided by the default batch at N = 64 it is the
   overhead per draw there, to compare with 5 % of a draw;
4. a MODEL, not a measurement: the wall time of the N = 512 design chart (the grid of chapter 09 at
   N = 512: 13 tolerances x 2 couplings x 1000 draws) on 1, 8 and 64 workers, by list-scheduling its
   tasks (cost from the measured c, plus the measured overhead per task) greedily on the workers.
"""

from __future__ import annotations

import argparse
import heapq
import math
import os
import time

from distributed import Client, LocalCluster

import fpulib.sweep as S
from fpulib.ensemble import Setting, ensemble


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _cluster(workers):
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, timeout=60)


def draw_time(n: int, repeats: int) -> float:
    s = Setting(n=n)
    s.recurrence_time()  # T_R is computed once per process: not part of a draw
    ensemble(s, 1, 0, workers=1, progress=False)  # compile / load the kernel
    return min(_timed(lambda: ensemble(s, 1, 0, workers=1, progress=False))[0] for _ in range(repeats))


def makespan(costs, workers: int) -> float:
    """Greedy list scheduling (each task to the first free worker, in submission order)."""
    free = [0.0] * workers
    for c in costs:
        heapq.heapreplace(free, free[0] + c)
    return max(free)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ns = ap.parse_args(argv)
    draws = 16 if ns.quick else 64
    repeats = 2 if ns.quick else 3
    load = os.getloadavg()
    print(f"# Sweep benchmark\n\nload average at start {load[0]:.1f} on {os.cpu_count()} cores\n")

    print("## 1. one draw, serial (span 1.5, bm6 dt 0.5)\n\n| N | s per draw | c = t / (N^3.5 x 1.5) |\n|---|---|---|")
    t64 = None
    for n in (32, 64) if ns.quick else (32, 64, 128):
        t = draw_time(n, repeats)
        t64 = t if n == 64 else t64
        print(f"| {n} | {t:.4g} | {t / (n**3.5 * 1.5):.3g} |")
    print(f"\nfpulib.sweep.COST_C = {S.COST_C:.3g}\n")

    grid = {"n": 64, "coupling": ["symmetric", "asymmetric"]}
    settings = [s for _, s in S.SweepGrid(grid).settings()]
    rows = []
    for w in (1, 2):
        wall, _ = _timed(lambda w=w: [ensemble(s, draws, 0, workers=w, progress=False) for s in settings])
        rows.append((f"ensemble(), {w} thread(s)", wall, None))
    overhead = {}
    for w in (1, 2):
        start, cluster = _timed(lambda w=w: _cluster(w))
        with cluster, Client(cluster) as c:
            S.sweep({"n": 8}, 2, 0, batch=1, client=c, progress=False)  # warm the workers (kernel, T_R of N = 8)
            S.sweep(grid, 2, 0, batch=1, client=c, progress=False)  # and T_R of N = 64 in the driver
            wall, _ = _timed(lambda c=c: S.sweep(grid, draws, 0, client=c, progress=False))
            rows.append((f"sweep, LocalCluster {w} worker(s), batch {S._default_batch(64, 1.5, draws)}", wall, start))
            tasks = 200 if not ns.quick else 60
            t8, _ = _timed(lambda c=c, tasks=tasks: S.sweep({"n": 8}, tasks, 1, batch=1, client=c, progress=False))
            overhead[w] = t8 * w / tasks  # wall per task x workers = worker-seconds per task
    print(f"## 2. N = 64, symmetric + asymmetric, {draws} draws each\n")
    print("| run | wall s | s per draw | cluster start s |\n|---|---|---|---|")
    for name, wall, start in rows:
        print(
            f"| {name} | {wall:.3g} | {wall / (len(settings) * draws):.4g} | {'' if start is None else f'{start:.3g}'} |"
        )
    batch64 = S._default_batch(64, 1.5, 1000)
    print("\n## 3. task overhead (N = 8, one draw per task; includes that draw, ~0.2 ms)\n")
    print("| workers | s per task (worker-seconds) | per draw at N = 64, batch", batch64, "| share of a draw |")
    print("|---|---|---|---|")
    for w, o in overhead.items():
        print(f"| {w} | {o:.4g} | {o / batch64:.4g} | {o / batch64 / t64:.2%} |")

    print("\n## 4. MODEL (not a measurement): the N = 512 chart, 13 tolerances x 2 couplings x 1000 draws\n")
    c_meas = t64 / (64**3.5 * 1.5)
    per_draw = c_meas * 512**3.5 * 1.5
    batch = S._default_batch(512, 1.5, 1000)
    over = max(overhead.values())
    costs = [per_draw * batch + over] * (26 * math.ceil(1000 / batch))
    print(
        f"per draw {per_draw:.3g} s (measured c {c_meas:.3g}), batch {batch}, {len(costs)} tasks, "
        f"overhead {over:.3g} s per task\n"
    )
    print("| workers | wall (model) | core-hours |\n|---|---|---|")
    for w in (1, 8, 64):
        span = makespan(costs, w)
        print(f"| {w} | {span / 3600:.3g} h | {sum(costs) / 3600:.3g} |")
    print(f"\nload average at end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
