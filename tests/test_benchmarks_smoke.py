"""The benchmark scripts still run against the engine (their --quick smoke mode), so a renamed engine name
fails here and not in the next full benchmark run (run_benchmarks.py once used a helper that had moved)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.timeout(600)
@pytest.mark.parametrize("script", ["run_benchmarks.py", "placement_benchmark.py"])
def test_benchmark_quick_mode_runs(script, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), "--quick"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=540,
        check=False,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "|" in out.stdout or "|" in out.stderr  # it printed its table
