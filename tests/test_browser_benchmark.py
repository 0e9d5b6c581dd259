"""benchmarks/browser_benchmark.py ends every wait and times the engine's real work.

* ``--rounds`` must be a positive integer: refused by argparse before any setup (0 rounds would run the whole
  browser setup, then fail in ``min([])``);
* the page's wait for a moved slider (``MOVE``, run in Node on a stand-in panel): a panel that ends in
  ``error`` rejects with the page's message, one that never finishes rejects at the deadline, a finished one
  gives its time;
* :func:`engine_search` does the engine's T_R search (the same windows, stopping where it stops) and gives
  ``recurrence_time``'s T_R; it stops at its limit when no return is found.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fpulib.engine.modes import fundamental_period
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


@pytest.mark.parametrize("n", [8, 16])
def test_the_engine_search_is_the_engines_and_stops_at_the_first_peak(n, monkeypatch):
    """Its windows are the engine's search's (spied on), it stops where that stops, and gives its T_R."""

    def spy(into, real):
        def counted(chain, t_end, every, *args, **kwargs):
            into.append((t_end, every))
            return real(chain, t_end, every, *args, **kwargs)

        return counted

    engine, bench = [], []
    monkeypatch.setattr(recurrence, "simulate", spy(engine, recurrence.simulate))
    monkeypatch.setattr(BB, "simulate", spy(bench, BB.simulate))
    want = recurrence._search(n, 0.25, 1, 1.0)[0]
    assert BB.engine_search(n) == want == recurrence_time(n)
    assert bench == engine and len(bench) >= 1


def test_the_engine_search_is_bounded(monkeypatch):
    """A return never found: the search gives up at the limit instead of doubling for ever."""
    windows = []

    def spy(chain, t_end, every, *args, **kwargs):
        windows.append(t_end)
        assert len(windows) <= 20, "the search did not stop at its limit"
        return recurrence.simulate(chain, min(t_end, 50.0), every)  # a short run: no return in it

    monkeypatch.setattr(BB, "simulate", spy)
    with pytest.raises(RuntimeError, match=f"no recurrence of mode 1 within {BB.LIVE_RUN['search_limit_t1']:g} T_1"):
        BB.engine_search(8)
    assert windows[-1] <= BB.LIVE_RUN["search_limit_t1"] * fundamental_period(8) < 2 * windows[-1]


def test_the_report_marks_each_target_met_or_missed():
    """The table's last column compares each row's browser time with the issue's target (none for the search)."""
    best = {f"{k}_{w}": 1.0 for k in ("draw64", "tr64", "move32", "ens32", "ens32tr") for w in ("web", "numba")}
    best |= {"draw64_web": 0.49, "move32_web": 0.31, "ens32_web": 9.0, "ens32tr_web": 10.5}
    rows = {line.split(" | ")[0][2:]: line.rsplit(" | ", 1)[1] for line in BB.report_table(best, 2)[2:]}
    marks = list(rows.values())
    assert marks == ["≤ 0.5 s: yes |", "— |", "≤ 0.3 s: **no** |", "≤ 10 s: yes |", "≤ 10 s: **no** |"], marks
