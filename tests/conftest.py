"""Shared fixtures."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


class _CLI:
    """``python -m fpulib ARGS`` in a child process, with this checkout as PYTHONPATH."""

    def argv(self, *args) -> list[str]:
        return [sys.executable, "-m", "fpulib", *map(str, args)]

    def env(self) -> dict[str, str]:
        return {**os.environ, "PYTHONPATH": str(ROOT)}

    def __call__(self, *args, timeout: float = 120) -> subprocess.CompletedProcess:
        """Run to the end; text stdout/stderr captured; CalledProcessError on a non-zero exit, TimeoutExpired after ``timeout`` s."""
        return subprocess.run(
            self.argv(*args), env=self.env(), capture_output=True, text=True, timeout=timeout, check=True
        )


@pytest.fixture
def run_cli():
    """``run_cli(*args, timeout=120)`` runs the command line bounded; ``run_cli.argv`` / ``run_cli.env()`` for a Popen."""
    return _CLI()
