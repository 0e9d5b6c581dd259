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


# --- order of the files: the longest first -----------------------------------------------------------------------

#: Test files whose tests take longest in all, longest first.  They run first, so that ``make unit``'s two
#: workers (``-n 2 --dist loadfile --no-loadscope-reorder``: each file on one worker, its module fixtures made
#: once) end near together instead of one worker starting a long file last; the other files follow in the
#: usual order.  Within a file the order stays as written.  test_nbexec*.py stay after test_live.py: they install
#: tools/kernelwait.py's fix in the process, which test_live.py checks is not there before it serves.
LONG_FIRST = (
    "test_integrators.py",  # the DOP853 references over the recurrence: minutes each
    "test_integrators_dop853.py",
    "test_surfaces.py",
    "test_fidelity_data.py",
    "test_design_data.py",
    "test_rechecks.py",
    "test_isa.py",
    "test_benchmarks_smoke.py",
    "test_sweep.py",
    "test_figures.py",
    "test_api_docs.py",
    "test_soak.py",
    "test_recovery.py",
)


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(LONG_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: each file's own order kept


# --- shared Dask clusters ------------------------------------------------------------------------------------------


@pytest.fixture(scope="session")
def one_worker_cluster():
    """A LocalCluster of one single-threaded worker process, started once per session (per xdist worker).

    Tests that run sweeps on "a cluster with one worker" share it; a test that kills or counts workers, or needs
    a cluster of its own, starts its own.  Each user makes its own Client (or reaches it by its address).
    """
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None, timeout=60) as c:
        yield c


@pytest.fixture(scope="session")
def idle_scheduler():
    """The address of a running scheduler with no workers (in this process), started once per session."""
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, protocol="tcp://", dashboard_address=None) as cluster:
        yield cluster.scheduler_address
