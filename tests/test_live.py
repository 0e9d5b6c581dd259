"""tools/live.py (``make live``) and tools/kernelwait.py: the Voilà server waits on its kernels in slices,
serves on localhost only, and refuses bad arguments before starting anything."""

import subprocess
import sys
from pathlib import Path

import pytest
from jupyter_client.channels import AsyncZMQSocketChannel

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import kernelwait  # noqa: E402

import live  # noqa: E402


@pytest.mark.slow
def test_serve_installs_the_kernel_wait_fix_before_voila_starts(monkeypatch):
    original = AsyncZMQSocketChannel.get_msg
    seen = {}

    async def unpatched(self, timeout=None):  # jupyter_client's own wait, whatever an earlier test installed
        raise AssertionError("never awaited here")

    def fake_launch(argv):
        seen["installed"] = kernelwait.installed()
        seen["argv"] = argv

    import voila.app

    monkeypatch.setattr(voila.app.Voila, "launch_instance", staticmethod(fake_launch))
    try:
        AsyncZMQSocketChannel.get_msg = unpatched
        assert not kernelwait.installed()
        live.serve(live.NOTEBOOK, 8123)
    finally:
        AsyncZMQSocketChannel.get_msg = original
    assert seen["installed"] is True
    assert "--Voila.ip=127.0.0.1" in seen["argv"] and "--port=8123" in seen["argv"]
    assert "--no-browser" in seen["argv"] and str(live.NOTEBOOK) in seen["argv"]


def test_the_dashboard_notebook_holds_only_the_explorer():
    """The live page runs one short cell, not a chapter: what makes its first slider appear in seconds."""
    import nbformat

    nb = nbformat.read(live.NOTEBOOK, as_version=4)
    code = [c.source for c in nb.cells if c.cell_type == "code"]
    assert len(code) == 1 and "explorer(" in code[0] and len(code[0].splitlines()) <= 4


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--port", "0"], "--port must be in 1..65535, got 0"),
        (["--port", "70000"], "--port must be in 1..65535, got 70000"),
        (["--port", "x"], "argument --port: invalid int value: 'x'"),
        (["--notebook", "no/such.ipynb"], "--notebook: no notebook at no/such.ipynb"),
    ],
)
def test_make_live_refuses_bad_arguments_with_exit_2(args, message):
    out = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "live.py"), *args], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 2 and message in out.stderr
    assert "Live explorer:" not in out.stdout  # nothing started
