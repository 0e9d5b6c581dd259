"""benchmarks/browser_benchmark.py ends every wait and times the engine's real work.

* ``--rounds`` must be a positive integer: refused by argparse before any setup (0 rounds would run the whole
  browser setup, then fail in ``min([])``);
* the page's wait for a moved slider (``MOVE``, run in Node on a stand-in panel): a panel that ends in
  ``error`` rejects with the page's message, one that never finishes rejects at the deadline, a finished one
  gives its time;
* :func:`engine_search` is the engine's own T_R search: it gives ``recurrence_time``'s T_R.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fpulib.ensembles import recurrence
from fpulib.ensembles.recurrence import recurrence_time

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
import browser_benchmark as BB  # noqa: E402

NODE = shutil.which("node")


@pytest.mark.parametrize("rounds", ["0", "-2", "1.5", "x"])
def test_rounds_must_be_a_positive_integer_before_any_setup(rounds, monkeypatch, capsys):
    def setup(*args, **kwargs):
        raise AssertionError("the benchmark's setup started")

    monkeypatch.setattr(BB, "recurrence_time", setup)
    with pytest.raises(SystemExit) as e:
        BB.main(["--rounds", rounds])
    assert e.value.code == 2
    assert "--rounds" in capsys.readouterr().err


HARNESS = """
const MOVE = eval(process.argv[1]);
const cases = JSON.parse(process.argv[2]);
const run = async (c) => {
  const d = { dataset: { runs: "3", state: "done" } };
  const error = { textContent: c.message || "" };
  const box = { value: "", dispatchEvent() {
    d.dataset.state = "running";
    if (c.end) setTimeout(() => { d.dataset.state = c.end; if (c.end === "done") d.dataset.runs = "4"; }, 30);
  } };
  d.querySelector = (s) => (s === "input[name=draw]" ? box : s === ".fpu-live-error" ? error : null);
  globalThis.document = { querySelector: () => d };
  try { return { seconds: await MOVE([String(c.value), c.deadline]) }; } catch (err) { return { error: err.message }; }
};
(async () => { const out = []; for (const c of cases) out.push(await run(c)); process.stdout.write(JSON.stringify(out)); })();
"""


@pytest.mark.skipif(NODE is None, reason="needs node")
def test_the_moved_slider_wait_ends_on_an_error_and_at_its_deadline():
    cases = [
        {"value": 5, "deadline": 60_000, "end": "error", "message": "The live computation failed: injected fault"},
        {"value": 6, "deadline": 300, "end": None},  # never finishes
        {"value": 7, "deadline": 60_000, "end": "done"},
    ]
    out = subprocess.run(
        [NODE, "-e", HARNESS, BB.MOVE, json.dumps(cases)], capture_output=True, text=True, timeout=30, check=False
    )
    assert out.returncode == 0, out.stderr[-2000:]
    failed, stuck, done = json.loads(out.stdout)
    assert "injected fault" in failed["error"]
    assert stuck["error"] == "no figure within 0.3 s"
    assert 0.02 <= done["seconds"] < 30


def test_the_engine_search_is_the_engines_own(monkeypatch):
    windows = []
    real = recurrence.simulate

    def counted(chain, t_end, every, *args, **kwargs):
        windows.append(t_end)
        return real(chain, t_end, every, *args, **kwargs)

    monkeypatch.setattr(recurrence, "simulate", counted)
    assert BB.engine_search(16) == recurrence_time(16)
    # it stopped at the first window that holds the return: each window twice the last, the last past T_R
    assert windows == [windows[0] * 2**k for k in range(len(windows))] and windows[-1] > recurrence_time(16)
