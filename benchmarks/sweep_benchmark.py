"""The sweep (fpulib.scale.sweep) on LocalCluster with 1 and 2 workers against ensemble() on the same grid.

Run from the repository root::

    .venv/bin/python benchmarks/sweep_benchmark.py > benchmarks/sweep_results.md   # ~6 min on 2 cores
    .venv/bin/python benchmarks/sweep_benchmark.py --n512 > ...   # also one N = 512 draw (+ ~2 min and T_R(512))
    .venv/bin/python benchmarks/sweep_benchmark.py --sections 1   # only the per-draw times
    .venv/bin/python benchmarks/sweep_benchmark.py --quick        # < 1 min, writes no JSON

It measures, side by side in one run (markdown on stdout, and every number in
``benchmarks/sweep_results.json``, which chapter 09 reads through
:func:`fpulib.scale.exports.read_benchmark`; a run of some sections keeps the others' entries):

1. one draw of N = 32 … 256 (and 512 with ``--n512``) through the public per-draw runner
   :func:`fpulib.ensembles.ensemble.simulate_draw`, span :data:`fpulib.studies.design.SPAN_128` (the chart's 1.3 T_R),
   bm6: seconds per draw (best of 3 below N = 256, one call from there on), the cost model's
   constant ``c = t / (N**3.5 span)`` (:data:`fpulib.scale.grid.COST_C`), and the time of the first T_R of
   that N in this process (the sweep's driver computes it once per N before it submits a task);
2. the N = 64 grid (symmetric and asymmetric, ``draws`` each, span 1.5) through
   ``ensemble(workers=1|2)`` and through ``sweep`` on a LocalCluster of 1 and 2 workers (started before
   the clock; start-up reported apart), with the default batch;
3. the task overhead: a sweep of N = 8 with one draw per task (a draw of N = 8 costs ~0.2 ms), so
   the wall time per task is the overhead; divided by the default batch at N = 64 it is the
   overhead per draw there, compared with 5 % of one N = 64 draw of section 1;
4. a MODEL, not a measurement: the wall time of the N = 512 chart, the grid of
   ``data/design_512.yaml`` (or, until that config exists, ``data/design_256.yaml``'s grid at N = 512,
   said in the output) on 1, 8 and 64 workers: the driver's T_R(512), then greedy list scheduling of
   the tasks (default batch) with the per-draw cost of section 1 (measured at 512, else scaled from the
   largest N measured by N**3.5) plus the overhead per task of section 3.
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
import os
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from distributed import Client, LocalCluster

import fpulib.scale.grid as SG
import fpulib.scale.sweep as S
from fpulib.ensembles.ensemble import Setting, ensemble, simulate_draw
from fpulib.ensembles.recurrence import recurrence_time
from fpulib.scale.config import load_config, sweep_arguments
from fpulib.studies.design import SPAN_128, committed_paths

ROOT = Path(__file__).resolve().parents[1]
JSON_PATH = ROOT / "benchmarks" / "sweep_results.json"
SECTIONS = "1234"


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _cluster(workers):
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, timeout=60)


def draw_time(n: int, repeats: int, span: float) -> tuple[float, float]:
    """``(seconds of one draw, seconds of the first T_R of n in this process)``: simulate_draw, best of ``repeats``."""
    t_tr, _ = _timed(lambda: recurrence_time(n))
    s = Setting(n=n, percent=0.1)
    if n <= 64:
        simulate_draw(Setting(n=8), 0, draws=1, span=span)  # compile / load the kernel outside the clock
    best = min(_timed(lambda: simulate_draw(s, 0, seed=0, draws=1, span=span))[0] for _ in range(repeats))
    return best, t_tr


def makespan(costs, workers: int) -> float:
    """Greedy list scheduling (each task to the first free worker, in submission order)."""
    free = [0.0] * workers
    for c in costs:
        heapq.heapreplace(free, free[0] + c)
    return max(free)


def chart_grid_512() -> tuple[dict, str]:
    """The sweep config of the N = 512 chart: data/design_512.yaml, else design_256.yaml's grid at N = 512."""
    config, _ = committed_paths(512)
    if config.is_file():
        return sweep_arguments(load_config(config)), str(config.relative_to(ROOT))
    config, _ = committed_paths(256)
    args = sweep_arguments(load_config(config))
    grid = args["grid"].as_dict()
    grid["n"] = [512]
    return {**args, "grid": SG.SweepGrid(grid)}, f"{config.relative_to(ROOT)} with n = 512 (no design_512.yaml yet)"


def _git() -> str:
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=False)
    return out.stdout.strip() or "unknown"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few draws and sizes; prints only")
    ap.add_argument("--n512", action="store_true", help="section 1 also times one N = 512 draw and T_R(512)")
    ap.add_argument(
        "--sections", default=SECTIONS, help="any of 1234 (default all); 4 needs 1 and 3 now or in the JSON"
    )
    ap.add_argument(
        "--json", default=str(JSON_PATH), help="JSON file to update (default benchmarks/sweep_results.json)"
    )
    ns = ap.parse_args(argv)
    if not ns.sections or any(c not in SECTIONS for c in ns.sections):
        ap.error(f"--sections must be made of the digits {SECTIONS}, got {ns.sections!r}")
    draws = 16 if ns.quick else 64
    path = Path(ns.json)
    report = json.loads(path.read_text()) if path.is_file() and not ns.quick else {"schema": 1}
    load = os.getloadavg()
    run = {
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "git": _git(),
        "cores": os.cpu_count(),
        "load_start": round(load[0], 2),
        "sections": ns.sections,
    }
    print(
        f"# Sweep benchmark\n\n{run['date']}, git {run['git']}, load average at start {load[0]:.1f} on {os.cpu_count()} cores\n"
    )

    if "1" in ns.sections:
        sizes = (32, 64) if ns.quick else (32, 64, 128, 256, *((512,) if ns.n512 else ()))
        print(f"## 1. one draw, serial: simulate_draw, span {SPAN_128} T_R, bm6 dt 0.5\n")
        print("| N | s per draw | c = t / (N^3.5 x span) | first T_R of N, s |\n|---|---|---|---|")
        rows = []
        for n in sizes:
            repeats = 1 if (ns.quick or n >= 256) else 3
            t, t_tr = draw_time(n, repeats, SPAN_128)
            rows.append({"n": n, "span": SPAN_128, "seconds": t, "repeats": repeats, "t_recurrence_seconds": t_tr})
            print(f"| {n} | {t:.4g} | {t / (n**3.5 * SPAN_128):.3g} | {t_tr:.3g} |", flush=True)
        print(f"\nfpulib.scale.grid.COST_C = {SG.COST_C:.3g}\n")
        report["draw"] = {**run, "rows": rows}

    if "2" in ns.sections or "3" in ns.sections:
        grid = {"n": 64, "coupling": ["symmetric", "asymmetric"]}
        settings = [s for _, s in SG.SweepGrid(grid).settings()]
        rows = []
        if "2" in ns.sections:
            for w in (1, 2):
                wall, _ = _timed(lambda w=w: [ensemble(s, draws, 0, workers=w, progress=False) for s in settings])
                rows.append({"run": f"ensemble(), {w} thread(s)", "wall": wall, "start": None})
        overhead = {}
        for w in (1, 2):
            start, cluster = _timed(lambda w=w: _cluster(w))
            with cluster, Client(cluster) as c:
                S.sweep({"n": 8}, 2, 0, batch=1, client=c, progress=False)  # warm the workers (kernel, T_R of N = 8)
                if "2" in ns.sections:
                    S.sweep(grid, 2, 0, batch=1, client=c, progress=False)  # and T_R of N = 64 in the driver
                    wall, _ = _timed(lambda c=c: S.sweep(grid, draws, 0, client=c, progress=False))
                    batch = SG.default_batch(64, 1.5, draws)
                    rows.append(
                        {"run": f"sweep, LocalCluster {w} worker(s), batch {batch}", "wall": wall, "start": start}
                    )
                if "3" in ns.sections:
                    tasks = 60 if ns.quick else 200
                    t8, _ = _timed(
                        lambda c=c, tasks=tasks: S.sweep({"n": 8}, tasks, 1, batch=1, client=c, progress=False)
                    )
                    overhead[w] = t8 * w / tasks  # wall per task x workers = worker-seconds per task
        if "2" in ns.sections:
            print(f"## 2. N = 64, symmetric + asymmetric, {draws} draws each, span 1.5\n")
            print("| run | wall s | s per draw | cluster start s |\n|---|---|---|---|")
            for r in rows:
                start = "" if r["start"] is None else f"{r['start']:.3g}"
                print(f"| {r['run']} | {r['wall']:.3g} | {r['wall'] / (len(settings) * draws):.4g} | {start} |")
            report["ensemble_vs_sweep"] = {**run, "draws": draws, "settings": len(settings), "rows": rows}
        if "3" in ns.sections:
            batch64 = SG.default_batch(64, 1.5, 1000)
            t64 = next((r["seconds"] for r in report.get("draw", {}).get("rows", []) if r["n"] == 64), None)
            print("\n## 3. task overhead (N = 8, one draw per task; includes that draw, ~0.2 ms)\n")
            print(
                f"| workers | s per task (worker-seconds) | per draw at N = 64, batch {batch64} | share of one N = 64 draw (section 1) |"
            )
            print("|---|---|---|---|")
            for w, o in overhead.items():
                share = "" if t64 is None else f"{o / batch64 / t64:.2%}"
                print(f"| {w} | {o:.4g} | {o / batch64:.4g} | {share} |")
            report["overhead"] = {**run, "per_task": {str(w): o for w, o in overhead.items()}, "batch_64": batch64}

    if "4" in ns.sections:
        if "draw" not in report or "overhead" not in report:
            sys.exit("section 4 needs sections 1 and 3 (run them, or keep their entries in the JSON)")
        args, source = chart_grid_512()
        span = args.get("span", 1.5)
        draw_rows = {r["n"]: r for r in report["draw"]["rows"]}
        n_ref = max(draw_rows)
        scale = (512 / n_ref) ** 3.5
        per_draw = draw_rows[n_ref]["seconds"] / draw_rows[n_ref]["span"] * span * scale
        t_tr = draw_rows[n_ref]["t_recurrence_seconds"] * scale
        how = "measured at N = 512" if n_ref == 512 else f"N = {n_ref}'s measured time x (512/{n_ref})^3.5"
        over = max(report["overhead"]["per_task"].values())
        settings = [s for _, s in args["grid"].settings()]
        batch = args.get("batch") or SG.default_batch(512, span, args["draws"])
        costs = [
            per_draw * min(batch, args["draws"] - j * batch) + over
            for _ in settings
            for j in range(math.ceil(args["draws"] / batch))
        ]
        print(f"\n## 4. MODEL (not a measurement): the N = 512 chart, grid of {source}\n")
        print(
            f"{len(settings)} settings x {args['draws']} draws, span {span}: per draw {per_draw:.3g} s ({how}), "
            f"T_R(512) in the driver first {t_tr:.3g} s ({how}), batch {batch}, {len(costs)} tasks, "
            f"overhead {over:.3g} s per task (section 3)\n"
        )
        print("| workers | wall (model) | core-hours |\n|---|---|---|")
        model_rows = []
        for w in (1, 8, 64):
            wall = t_tr + makespan(costs, w)
            model_rows.append({"workers": w, "wall_seconds": wall, "core_hours": (sum(costs) + t_tr) / 3600})
            print(f"| {w} | {wall / 3600:.3g} h | {(sum(costs) + t_tr) / 3600:.3g} |")
        report["model_512"] = {
            **run,
            "grid": source,
            "per_draw_seconds": per_draw,
            "t_recurrence_seconds": t_tr,
            "from_n": n_ref,
            "tasks": len(costs),
            "batch": batch,
            "overhead_per_task": over,
            "rows": model_rows,
        }
    end = os.getloadavg()[0]
    print(f"\nload average at end {end:.1f}")
    for key in ("draw", "ensemble_vs_sweep", "overhead", "model_512"):
        if key in report and report[key].get("date") == run["date"]:
            report[key]["load_end"] = round(end, 2)
    if not ns.quick:
        path.write_text(json.dumps(report, indent=1) + "\n")
        print(f"\n<!-- wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path} -->")


if __name__ == "__main__":
    main()
