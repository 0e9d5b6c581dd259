"""Chapter 09's live ensemble panel, the Python side: the div, the chart's classes it carries, the shipped deviates.

The page's numbers are checked in Chromium (``tests/browser/test_live_ensemble.py``); here:

* :func:`fpulib.viz.live_panel.chart_classes` gives each draw of a grid the class the engine's thresholds give
  its (R, depth, diverged), and drops the sizes the panel cannot run;
* :func:`fpulib.viz.live_panel.ensemble_panel` refuses what the page cannot run, naming the parameter;
* ``ensemble_deviates.f64`` (``tools/live_assets.py``) holds each draw's stream, and the tolerance values the
  page builds from it at N = 32 (Eq. 5, both terms: the longest read) are :meth:`Setting.draw`'s bit for bit.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from fpulib.ensembles.ensemble import Setting
from fpulib.ensembles.paper import BOOK_DRAWS, BOOK_SEED
from fpulib.studies.design import DesignGrid
from fpulib.viz.live_panel import CLASS_LETTERS, ENSEMBLE_LIMITS, chart_classes, ensemble_panel

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import live_assets  # noqa: E402


def _grid() -> DesignGrid:
    # sizes 8 and 64 (dropped), tolerances 1 and 2 %, 4 slots; N = 8 at 2 % has 3 draws
    R = np.array([[[0.9, 0.6, 0.2, 0.85], [0.95, np.nan, 0.81, 0.0]], [[0.9] * 4, [0.9] * 4]])
    depth = np.array([[[0.1, 0.1, 0.1, 0.7], [0.1, 0.1, 0.1, 0.0]], [[0.1] * 4, [0.1] * 4]])
    diverged = np.zeros_like(R, dtype=bool)
    diverged[0, 1, 1] = True
    draws = np.array([[4, 3], [4, 4]])
    return DesignGrid("symmetric", np.array([8, 64]), np.array([1.0, 2.0]), R, depth, diverged, draws)


def test_chart_classes_are_the_engines_classes_of_each_draw():
    out = chart_classes({"symmetric": _grid()})
    # R >= 0.8 and depth <= 0.5: recurrence; 0.5 <= R < 0.8: weak; below: broken; depth > 0.5: no exchange
    assert out == {"symmetric": {"8|1.0": "rwbx", "8|2.0": "rdr"}}
    assert set(CLASS_LETTERS) == {"recurrence", "weak", "broken", "no exchange", "diverged"}
    assert len(set(CLASS_LETTERS.values())) == len(CLASS_LETTERS)


def test_chart_classes_refuses_what_is_not_a_grid():
    with pytest.raises(TypeError, match="grids must be a dict"):
        chart_classes([_grid()])


def test_the_ensemble_panel_div_carries_the_setting_and_the_chart():
    chart = chart_classes({"symmetric": _grid()})
    out = ensemble_panel(Setting(n=16, percent=2.5, terms="linear", coupling="asymmetric"), draws=40, chart=chart)
    for attr in ('data-n="16"', 'data-percent="2.5"', 'data-terms="linear"', 'data-coupling="asymmetric"'):
        assert attr in out
    assert 'data-draws="40"' in out and 'class="fpu-live-ens"' in out and "file://" in out
    assert json.dumps(chart, separators=(",", ":")).replace('"', "&quot;") in out


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"setting": Setting(n=64)}, ValueError, r"setting.n must be in \[8, 32\]"),
        ({"setting": Setting(n=32, percent=25.0)}, ValueError, r"setting.percent must be in \[0, 20\]"),
        ({"setting": Setting(n=32, coupling="bond")}, ValueError, "setting.coupling must be"),
        ({"setting": Setting(n=32, alpha=0.5)}, ValueError, "α = 0.25"),
        ({"setting": Setting(n=32, amplitude=2.0)}, ValueError, "amplitude 2"),
        ({"draws": 19}, ValueError, "draws"),
        ({"draws": 101}, ValueError, "draws"),
        ({"setting": {"n": 32}}, TypeError, "setting must be"),
        ({"chart": [1]}, TypeError, "chart must be"),
    ],
)
def test_the_ensemble_panel_refuses_what_the_page_cannot_run(kwargs, error, match):
    with pytest.raises(error, match=match):
        ensemble_panel(**kwargs)


def test_the_shipped_ensemble_deviates_give_the_engines_tolerance_values(tmp_path):
    out = live_assets.write(tmp_path)
    per = json.loads((out / "scheme.json").read_text())["ensemble_deviates"]
    n_max = ENSEMBLE_LIMITS["n"][1]
    assert per == 2 * n_max + 1
    table = np.frombuffer((out / "ensemble_deviates.f64").read_bytes(), dtype="<f8").reshape(BOOK_DRAWS, per)
    s = Setting(n=n_max, percent=20.0, coupling="asymmetric")
    for d in (0, 57, BOOK_DRAWS - 1):
        z = np.array(json.loads((out / "deviates" / f"{d}.json").read_text())["z"])
        assert table[d].tobytes() == z[:per].tobytes()
        # the page's arithmetic (fpulive_core.js drawValues): 1 + (τ/300) z clipped to 1 ± τ/100, sites then bonds
        values = np.clip(1.0 + (s.percent / 300.0) * table[d], 1.0 - s.percent / 100.0, 1.0 + s.percent / 100.0)
        chain = s.draw(BOOK_SEED, BOOK_DRAWS, d)
        assert values[:n_max].tobytes() == np.asarray(chain.linear, dtype=float).tobytes()
        assert values[n_max:].tobytes() == np.asarray(chain.bonds, dtype=float).tobytes()
    assert table[1].tobytes() != table[0].tobytes()
