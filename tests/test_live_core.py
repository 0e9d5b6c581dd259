"""The live panels' numbers (kernel/web/fpulive_core.js + the wasm kernel) are the engine's.

``tools/live_assets.py`` ships, from fpulib, the standard-normal deviates of the book's draws 0..99 (seed
``BOOK_SEED``), the per-N values that need a ``sin`` (x0, the mode projection, T_1) and the scheme; the
JavaScript does the rest with ``+ - * /`` and comparisons.  Node runs it (``tests/live_core.mjs``):

* the tolerance values of every coupling and terms, N = 8..128, up to ±20 % (where values clip at 1 ± τ/100),
  equal :meth:`fpulib.ensembles.ensemble.Setting.draw`'s bit for bit;
* for a table of (setting, draw) pairs, T_R equals :func:`fpulib.ensembles.recurrence.recurrence_time`, and
  E_k(t) at every sample s >= 1, the harmonic total, the status, the samples, the force evaluations and
  ``t_stop`` equal :func:`fpulib.ensembles.ensemble.simulate_draw`'s bit for bit; sample 0 within 8 N eps
  (NumPy projects it); R and the depth within :data:`fpulib.viz.live_panel.LIVE_R_BOUND` (the running mean is
  ``np.convolve`` in fpulib, whose sums NumPy may order otherwise), the class the same;
* the page's numbers come from fpulib: ``scheme.json`` carries the controls' ranges and the run's lengths of
  :mod:`fpulib.viz.live_panel`, and they are the engine's own (the T_R search's windows and sampling, the
  draw's span and sampling); a range changed in Python is what the shipped scheme, the note and the page's
  clamping follow;
* the page's clamping of a typed value (``_static/fpulive_panel.js``, ``tests/live_panel.mjs``): a blank box
  keeps the previous value with a note, never 0.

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
from fpulib.viz import live_panel as LP
from fpulib.viz.live_panel import LIVE_PAIRS, LIVE_R_BOUND

ROOT = Path(__file__).resolve().parent.parent
DRIVER = Path(__file__).resolve().parent / "live_core.mjs"
PANEL_DRIVER = Path(__file__).resolve().parent / "live_panel.mjs"
PANEL_JS = ROOT / "_static" / "fpulive_panel.js"
#: The bound of R and the depth, as the other live tests import it (fpulib.viz.live_panel.LIVE_R_BOUND).
SMOOTHING_BOUND = LIVE_R_BOUND
sys.path.insert(0, str(ROOT / "tools"))
import live_assets  # noqa: E402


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
    if np.isnan(m.R) != np.isnan(R) or (not np.isnan(R) and abs(R - m.R) > LIVE_R_BOUND):
        bad.append(f"{label}: R {R!r} != {m.R!r}")
    if not np.isnan(m.R) and g["tPeak"] != m.t_peak:
        bad.append(f"{label}: t_peak {g['tPeak']} != {m.t_peak}")
    if not np.isnan(m.depth) and abs(g["depth"] - m.depth) > LIVE_R_BOUND:
        bad.append(f"{label}: depth {g['depth']!r} != {m.depth!r}")
    return bad


def compare_table(got) -> list[str]:
    """The mismatches of ``got`` (a page's answers, one a pair of ``LIVE_PAIRS``, in order) with the engine's runs:
    T_R, and every number :func:`compare` compares."""
    bad = []
    for (label, s, _), (run, m), g in zip(LIVE_PAIRS, engine_runs(), got, strict=True):
        if g["tR"] != recurrence_time(s.n, s.alpha):
            bad.append(f"{label}: T_R {g['tR']!r} != {recurrence_time(s.n, s.alpha)!r}")
        bad += compare(label, s, run, m, g)
    return bad


@pytest.mark.slow
def test_the_table_of_pairs_equals_the_engine(assets, tmp_path):
    assert len(LIVE_PAIRS) >= 20
    got = node(assets, [case(s, d) for _, s, d in LIVE_PAIRS], tmp_path)
    bad = compare_table(got)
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


def test_the_live_pairs_are_the_c_kernels_pairs_of_the_papers_state():
    """The live table is the C kernel's table at amplitude 1, and holds every variant the page offers."""
    assert [p for p in C_PAIRS if p[1].amplitude == 1.0] == list(LIVE_PAIRS)
    assert len(LIVE_PAIRS) >= 20
    assert {s.coupling for _, s, _ in LIVE_PAIRS} == {"symmetric", "asymmetric", "bond"}
    assert {s.terms for _, s, _ in LIVE_PAIRS} == {"both", "linear", "nonlinear"}
    assert all(
        lo <= getattr(s, k) <= hi for _, s, _ in LIVE_PAIRS for k, (lo, hi) in LP.LIVE_LIMITS.items() if k != "draw"
    )


def test_the_scheme_carries_the_engines_search_and_run(monkeypatch):
    """scheme.json's T_R search (first window, limit, sampling) and draw (span, sampling) are the engine's: the
    engine's own search and simulate_draw are spied on, and what they ask of ``simulate`` is compared."""
    from fpulib.engine.modes import fundamental_period
    from fpulib.ensembles import ensemble as E
    from fpulib.ensembles import recurrence as R

    sch = live_assets.scheme()
    n, t1 = 16, fundamental_period(16)
    calls = []

    class Stop(Exception):
        pass

    def spy(chain, t_end, every, *args, **kwargs):
        calls.append((t_end, every))
        raise Stop

    monkeypatch.setattr(R, "simulate", spy)
    with pytest.raises(Stop):
        R._search(n, 0.25, 1, 1.0)
    assert calls == [(sch["search_start_t1"] * t1, t1 / sch["search_samples_per_t1"])]
    assert sch["search_limit_t1"] == R.SEARCH_LIMIT_T1
    assert sch["span"] == E.DEFAULT_SPAN and sch["window"] == R.WINDOW
    monkeypatch.undo()  # the engine's own search again, for the draw's T_R
    seen = []

    def measure(setting, chain, t_end, sample_every, modes, t_rec, *args):
        seen.append((t_end, sample_every, t_rec))
        raise Stop

    monkeypatch.setattr(E, "measure_draw", measure)
    with pytest.raises(Stop):
        E.simulate_draw(Setting(n=n), 0)
    ((t_end, every, t_rec),) = seen
    assert (t_end, every) == (sch["span"] * t_rec, t1 / sch["draw_samples_per_t1"])


def test_a_range_changed_in_python_is_what_the_scheme_the_note_and_the_page_follow(monkeypatch, tmp_path):
    _need_tools()
    monkeypatch.setitem(LP.LIVE_LIMITS, "n", (8, 96))
    monkeypatch.setitem(LP.ENSEMBLE_LIMITS, "draws", (20, 60))
    monkeypatch.setattr(LP, "LIVE_ALPHA_MIN", 0.1)
    sch = live_assets.scheme()
    assert sch["limits"]["n"] == [8, 96] and sch["max_n"] == 96 and sch["alpha_min"] == 0.1
    assert sch["ensemble_limits"]["draws"] == [20, 60]
    assert "N (8-96)" in LP.live_panel() and "20-60 draws" in LP.ensemble_panel()
    with pytest.raises(ValueError, match=r"setting.n must be in \[8, 96\]"):
        LP.live_panel(Setting(n=100))
    got = clamp(tmp_path, [(sch, "live", "n", "500", 64), (sch, "live", "alpha", "0.07", 0.25),
                           (sch, "ensemble", "draws", "100", 40)])  # fmt: skip
    assert [g["value"] for g in got] == [96, 0.1, 60]
    assert "clamped to 96" in got[0]["notes"][0] and "clamped to 60" in got[2]["notes"][0]


def clamp(tmp: Path, cases) -> list[dict]:
    """The page's clamping (fpulive_panel.js) of each (scheme, panel, name, raw, previous), in Node."""
    path = tmp / "clamp.json"
    path.write_text(
        json.dumps([dict(zip(("scheme", "panel", "name", "raw", "previous"), c, strict=True)) for c in cases])
    )
    out = subprocess.run(
        [TOOLS["node"], str(PANEL_DRIVER), str(PANEL_JS), str(path)], capture_output=True, text=True, timeout=120,
        check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


def test_a_blank_or_bad_box_keeps_the_previous_value_with_a_note(tmp_path):
    """Number("") and Number(" ") are 0: a blank box must not become percent 0, draw 0 or the smallest N."""
    _need_tools()
    sch = live_assets.scheme()
    cases = [
        (sch, "live", "percent", "", 1.5),
        (sch, "live", "percent", " ", 1.5),
        (sch, "live", "draw", "", 57),
        (sch, "live", "n", "  ", 48),
        (sch, "live", "alpha", "", -0.25),
        (sch, "live", "percent", "abc", 3.0),
        (sch, "ensemble", "draws", " ", 40),
        (sch, "ensemble", "n", "", 16),
    ]
    got = clamp(tmp_path, cases)
    for (_, _, name, raw, previous), g in zip(cases, got, strict=True):
        assert g["value"] == previous, (name, raw, g)
        assert g["notes"] == [f'{name}: "{raw}" is not a number, kept {previous:g}'], (name, raw, g)


def test_typed_values_are_rounded_clamped_and_kept_off_zero_alpha_as_python_would(tmp_path):
    """The clamping the brief's panel promises, against the same rule written here with the Python limits."""
    _need_tools()
    sch = live_assets.scheme()
    lim, amin = LP.LIVE_LIMITS, LP.LIVE_ALPHA_MIN

    def want(name, raw):
        v = float(raw)
        if name in ("draw", "n"):
            v = float(np.round(v))  # half to even; the cases below avoid .5
        lo, hi = lim[name]
        v = min(max(v, lo), hi)
        if name == "alpha" and abs(v) < amin:
            v = np.copysign(amin, v)
        return v

    cases = [("n", "500"), ("n", "3"), ("draw", "3.6"), ("draw", "-3"), ("percent", "35"), ("percent", "7.3"),
             ("alpha", "0.01"), ("alpha", "-0.02"), ("alpha", "2"), ("n", "24")]  # fmt: skip
    got = clamp(tmp_path, [(sch, "live", name, raw, 0) for name, raw in cases])
    for (name, raw), g in zip(cases, got, strict=True):
        assert g["value"] == want(name, raw), (name, raw, g)
        assert bool(g["notes"]) == (float(raw) != want(name, raw)), (name, raw, g)


def test_the_page_takes_its_run_time_out_from_the_scheme_and_types_no_number_of_its_own():
    from fpulib.viz.live_panel import LIVE_RUN, live_numbers

    assert live_numbers()["run_timeout_s"] == LIVE_RUN["run_timeout_s"] > 0
    js = PANEL_JS.read_text(encoding="utf-8")
    assert "scheme.run_timeout_s" in js
    for typed in ("60000", "60_000", "60 * 1000", "RUN_TIMEOUT"):
        assert typed not in js, typed
