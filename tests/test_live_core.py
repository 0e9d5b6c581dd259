"""The live panels' numbers (kernel/web/fpulive_core.js + the wasm kernel) are the engine's.

``tools/live_assets.py`` ships, from fpulib, the standard-normal deviates of the book's draws 0..99 (seed
``BOOK_SEED``), the per-N values that need a ``sin`` (x0, the mode projection, T_1) and the scheme; the
JavaScript does the rest with ``+ - * /`` and comparisons.  Node runs it (``tests/live_core.mjs``):

* the tolerance values of every coupling and terms, N = 8..128, up to ±20 % (where values clip at 1 ± τ/100),
  equal :meth:`fpulib.ensembles.ensemble.Setting.draw`'s bit for bit;
* for a table of (setting, draw) pairs, T_R equals :func:`fpulib.ensembles.recurrence.recurrence_time`, and
  E_k(t) at every sample s >= 1, the harmonic total, the status, the samples, the force evaluations and
  ``t_stop`` equal :func:`fpulib.ensembles.ensemble.simulate_draw`'s bit for bit; sample 0 within 8 N eps
  (NumPy projects it); R and the depth within :data:`SMOOTHING_BOUND` (the running mean is ``np.convolve`` in
  fpulib, whose sums NumPy may order otherwise), the class the same.

Skipped without clang/wasm-ld/node, failed under ``CI=true``.
"""

import json
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from test_kernel_bits import C_PAIRS
from test_wasm_kernel import TOOLS, _need_tools, build_wasm

from fpulib.ensembles.ensemble import Setting, draw_seed, simulate_draw
from fpulib.ensembles.paper import BOOK_DRAWS, BOOK_SEED
from fpulib.ensembles.recurrence import recurrence_time

ROOT = Path(__file__).resolve().parent.parent
DRIVER = Path(__file__).resolve().parent / "live_core.mjs"
sys.path.insert(0, str(ROOT / "tools"))
import live_assets  # noqa: E402

#: |R_js - R_fpulib| and the same for the depth: the running mean over w = 8 samples of values in [0, 1],
#: summed in another order, differs by at most about w eps.
SMOOTHING_BOUND = 1e-14

#: The pairs of tests/test_kernel_bits.py with the paper's initial state (amplitude 1): Eq. 1, 2, 5 and the
#: control, every terms, N = 8..64, 0..±20 %, α = ±, one that diverges.
LIVE_PAIRS = [(label, s, d) for label, s, d in C_PAIRS if s.amplitude == 1.0]


@pytest.fixture(scope="module")
def assets(tmp_path_factory):
    _need_tools()
    out = live_assets.write(tmp_path_factory.mktemp("fpulive"))
    build_wasm(out)
    return out


def node(assets: Path, cases: list[dict], tmp: Path) -> list[dict]:
    path = tmp / "cases.json"
    path.write_text(json.dumps(cases))
    out = subprocess.run(
        [TOOLS["node"], str(DRIVER), str(assets), str(path)], capture_output=True, text=True, timeout=900, check=False
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


def case(s: Setting, d: int, **extra) -> dict:
    return {
        "n": s.n,
        "alpha": s.alpha,
        "percent": s.percent,
        "terms": s.terms,
        "coupling": s.coupling,
        "draw": d,
        **extra,
    }


def test_the_shipped_deviates_are_the_draws_stream(assets):
    """The file holds the generator's stream, and reading it in two calls (sites, then bonds) is that stream."""
    for d in (0, 57, BOOK_DRAWS - 1):
        z = np.array(json.loads((assets / "deviates" / f"{d}.json").read_text())["z"])
        rng = np.random.default_rng(draw_seed(BOOK_SEED, BOOK_DRAWS, d))
        sites, bonds = rng.standard_normal(128), rng.standard_normal(129)
        assert z.tobytes() == np.concatenate([sites, bonds]).tobytes()
    assert len(list((assets / "deviates").glob("*.json"))) == BOOK_DRAWS


VALUE_CASES = [
    Setting(n=n, percent=p, terms=t, coupling=c)
    for n, p in ((8, 20.0), (48, 1.5), (128, 20.0), (127, 0.0), (64, 7.25))
    for c in ("symmetric", "asymmetric", "bond")
    for t in ("both", "linear", "nonlinear")
]


def test_tolerance_values_equal_fpulibs_bit_for_bit(assets, tmp_path):
    def outlier(d):  # a deviate beyond 3 sigma among the first 128: the draw clips at 1 ± τ/100
        return np.max(np.abs(json.loads((assets / "deviates" / f"{d}.json").read_text())["z"][:128])) > 3.0

    clipping = next(d for d in range(BOOK_DRAWS) if outlier(d))
    draws = [0, 57, 99, clipping, 42]
    got = node(assets, [case(s, draws[i % 5], values_only=True) for i, s in enumerate(VALUE_CASES)], tmp_path)
    clipped = 0
    for i, (s, g) in enumerate(zip(VALUE_CASES, got, strict=True)):
        chain = s.draw(BOOK_SEED, BOOK_DRAWS, draws[i % 5])
        for name in ("linear", "nonlinear", "bonds", "springs"):
            want = np.asarray(getattr(chain, name), dtype=float)
            assert np.array(g[name], dtype=float).tobytes() == want.tobytes(), (s, name)
            if s.percent == 20.0:
                clipped += int(np.sum((want == 1.0 - 0.2) | (want == 1.0 + 0.2)))
    assert clipped > 0  # some values sit on the edge 1 ± τ/100: the clipping is exercised


def test_a_moved_deviate_is_seen(assets, tmp_path):
    """The comparison can fail: the same setting read from another draw's deviates differs."""
    s = Setting(n=32, percent=5.0)
    (g,) = node(assets, [case(s, 1, values_only=True)], tmp_path)
    assert np.array(g["linear"], dtype=float).tobytes() != np.asarray(s.draw(BOOK_SEED, BOOK_DRAWS, 0).linear).tobytes()


@cache
def engine_runs():
    return tuple(simulate_draw(s, d, seed=BOOK_SEED, draws=BOOK_DRAWS) for _, s, d in LIVE_PAIRS)


def compare(label, s, run, m, g) -> list[str]:
    bad = []
    written = len(run.t)
    if (g["status"], g["written"], g["nfev"], g["tStop"]) != (int(run.status), written, run.nfev, run.t_stop):
        return [f"{label}: status/samples/nfev/t_stop {g['status']}/{g['written']}/{g['nfev']}/{g['tStop']} != "
                f"{int(run.status)}/{written}/{run.nfev}/{run.t_stop}"]  # fmt: skip
    e = np.array(g["e"], dtype=float).reshape(written, -1)
    if e[1:].tobytes() != run.energies[1:].tobytes():
        bad.append(f"{label}: E_k differ at {int(np.sum(e[1:] != run.energies[1:]))} values")
    if np.array(g["total"], dtype=float)[1:].tobytes() != run.total[1:].tobytes():
        bad.append(f"{label}: the harmonic total differs")
    if written and not np.all(np.abs(e[0] - run.energies[0]) <= 8 * s.n * np.finfo(float).eps * run.total[0]):
        bad.append(f"{label}: sample 0 apart by more than 8 N eps")
    R = np.nan if g["R"] is None else g["R"]
    if g["label"] != m.label:
        bad.append(f"{label}: class {g['label']} != {m.label}")
    if np.isnan(m.R) != np.isnan(R) or (not np.isnan(R) and abs(R - m.R) > SMOOTHING_BOUND):
        bad.append(f"{label}: R {R!r} != {m.R!r}")
    if not np.isnan(m.R) and g["tPeak"] != m.t_peak:
        bad.append(f"{label}: t_peak {g['tPeak']} != {m.t_peak}")
    if not np.isnan(m.depth) and abs(g["depth"] - m.depth) > SMOOTHING_BOUND:
        bad.append(f"{label}: depth {g['depth']!r} != {m.depth!r}")
    return bad


@pytest.mark.slow
def test_the_table_of_pairs_equals_the_engine(assets, tmp_path):
    assert len(LIVE_PAIRS) >= 20
    got = node(assets, [case(s, d) for _, s, d in LIVE_PAIRS], tmp_path)
    bad = []
    for (label, s, _), (run, m), g in zip(LIVE_PAIRS, engine_runs(), got, strict=True):
        if g["tR"] != recurrence_time(s.n, s.alpha):
            bad.append(f"{label}: T_R {g['tR']!r} != {recurrence_time(s.n, s.alpha)!r}")
        bad += compare(label, s, run, m, g)
    assert not bad, "\n".join(bad)
    assert {g["status"] for g in got} >= {0, 1} and "diverged" in {g["label"] for g in got}
    assert len({g["label"] for g in got}) >= 3


def test_the_live_panel_div_carries_the_setting_and_the_books_colours():
    from fpulib.viz.live_panel import live_panel
    from fpulib.viz.plot import CLASS_COLOURS, MODE_COLOURS

    out = live_panel(Setting(n=48, alpha=-0.1, percent=1.5, terms="linear", coupling="asymmetric"), draw=57)
    for attr in ('data-n="48"', 'data-alpha="-0.1"', 'data-percent="1.5"', 'data-terms="linear"', 'data-draw="57"'):
        assert attr in out
    assert 'data-coupling="asymmetric"' in out and "file://" in out
    assert json.dumps(list(MODE_COLOURS[:4])).replace('"', "&quot;") in out
    assert json.dumps(CLASS_COLOURS).replace('"', "&quot;") in out


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"setting": Setting(n=200)}, ValueError, r"setting.n must be in \[8, 128\]"),
        ({"setting": Setting(percent=25.0)}, ValueError, r"setting.percent must be in \[0, 20\]"),
        ({"setting": Setting(alpha=2.0)}, ValueError, r"setting.alpha must be in \[-1, 1\]"),
        ({"setting": Setting(alpha=-0.01)}, ValueError, r"\|setting.alpha\| must be >= 0.05"),
        ({"setting": Setting(amplitude=2.0)}, ValueError, "mode 1, amplitude 1"),
        ({"draw": 100}, ValueError, "draw"),
        ({"setting": {"n": 64}}, TypeError, "setting must be"),
    ],
)
def test_the_live_panel_refuses_what_the_page_cannot_run(kwargs, error, match):
    from fpulib.viz.live_panel import live_panel

    with pytest.raises(error, match=match):
        live_panel(**kwargs)
