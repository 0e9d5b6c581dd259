"""One limit per quantity, checked once (issue 29), and refusals that do not wait for T_R (issue 32).

* The same bad value, fed to every public entry point that takes it, gives the same error type and the same
  message: the one of its :class:`fpulib._limits.Limit` (computed here from the limit, not typed), and it is
  raised before any work (the kernels, the simulations and T_R's search are tripwires).
* Along ``ensemble`` and ``compare_placements`` down to the kernel each parameter enters the checks of
  :mod:`fpulib._validate` once (counted by name).
* The draws built from checked objects (``Setting.drawn``, ``FPUTChain.trusted``, ``run_mode_energies``,
  ``measured_metrics``) are bit for bit the public, checked path's (``tolerant_chain``,
  ``simulate_mode_energies``, ``recurrence_metrics``).
"""

from __future__ import annotations

import collections
import math
import sys
import time

import numpy as np
import pytest

import fpulib._validate as V
from fpulib import _limits as L
from fpulib.cli import main
from fpulib.engine import simulate as SIM
from fpulib.engine.models import mode_initial_state, tolerant_chain
from fpulib.engine.simulate import simulate, simulate_mode_energies
from fpulib.ensembles import ensemble as ENS_MOD
from fpulib.ensembles import recurrence as R
from fpulib.ensembles.cache import cached_ensemble, ensemble_key
from fpulib.ensembles.ensemble import RunOptions, Setting, draw_seed, ensemble, simulate_draw
from fpulib.ensembles.recurrence import recurrence_metrics
from fpulib.scale import sweep as S
from fpulib.scale.grid import SweepGrid
from fpulib.studies import energy as EN
from fpulib.studies import fidelity as FI
from fpulib.studies import own_modes as OM
from fpulib.studies import placement as PL
from fpulib.studies.recovery import check_config

SMALL = Setting(n=8, percent=5.0)


class WorkStarted(AssertionError):
    pass


@pytest.fixture
def tripwire(monkeypatch):
    """Every way to start work raises: the kernels' runners, the simulations and T_R's search."""

    def trip(*args, **kwargs):
        raise WorkStarted("work started before the bad value was refused")

    for mod, name in [
        (R, "_recurrence_time"),
        (R, "_search"),
        (R, "simulate"),
        (SIM, "_integrate"),
        (SIM, "simulate"),
        (SIM, "run_mode_energies"),
        (SIM, "simulate_mode_energies_batch"),
        (ENS_MOD, "run_mode_energies"),
        (ENS_MOD, "run_mode_energy"),
        (OM, "run_mode_energies"),
        (FI, "simulate"),
    ]:
        monkeypatch.setattr(mod, name, trip)


def _error(fn):
    """``(type, message)`` of what ``fn()`` raises."""
    try:
        fn()
    except (TypeError, ValueError) as exc:
        return type(exc), str(exc)
    raise AssertionError(f"{fn} raised nothing")


def _plain(message: str, name: str) -> str:
    """A grid value's message names ``grid['n']`` (or prefixes ``grid['percent']: ``): the same message otherwise."""
    return message.replace(f"grid[{name!r}]: ", "").replace(f"grid[{name!r}]", name)


def _chain():
    x0, v0 = mode_initial_state(8, 1, 1.0)
    return tolerant_chain(8, 0.25, 0.0, x0=x0, v0=v0, seed=0)


#: For each quantity: the entry points that take it, each a function of the bad value.
ENTRY_POINTS = {
    "window": {
        "ensemble": lambda v: ensemble(SMALL, 4, window=v),
        "cached_ensemble": lambda v: cached_ensemble(SMALL, 4, window=v),
        "RunOptions": lambda v: RunOptions(SMALL, 4, window=v),
        "simulate_draw": lambda v: simulate_draw(SMALL, window=v),
        "sweep": lambda v: S.sweep({"n": 8}, 4, window=v, progress=False),
        "check_sweep": lambda v: S.check_sweep({"n": 8}, 4, window=v),
        "check_arguments": lambda v: S.check_arguments({"n": 8}, 4, window=v),
        "recurrence_metrics": lambda v: recurrence_metrics(np.arange(10.0), np.ones(10), 5.0, 1.0, window=v),
    },
    "dt": {
        "ensemble": lambda v: ensemble(SMALL, 4, dt=v),
        "cached_ensemble": lambda v: cached_ensemble(SMALL, 4, dt=v),
        "simulate_draw": lambda v: simulate_draw(SMALL, dt=v),
        "sweep": lambda v: S.sweep({"n": 8}, 4, dt=v, progress=False),
        "check_sweep": lambda v: S.check_sweep({"n": 8}, 4, dt=v),
        "estimate": lambda v: S.estimate({"n": 8}, 4, dt=v),
        "simulate": lambda v: simulate(_chain(), 10.0, 1.0, dt=v),
        "run_solver": lambda v: FI.run_solver(_chain(), 10.0, 1.0, "bm6", dt=v),
    },
    "t_end": {
        "ensemble": lambda v: ensemble(SMALL, 4, t_end=v),
        "cached_ensemble": lambda v: cached_ensemble(SMALL, 4, t_end=v),
        "sweep": lambda v: S.sweep({"n": 8}, 4, t_end=v, progress=False),
        "check_sweep": lambda v: S.check_sweep({"n": 8}, 4, t_end=v),
        "estimate": lambda v: S.estimate({"n": 8}, 4, t_end=v),
        "simulate": lambda v: simulate(_chain(), v, 1.0),
        "run_solver": lambda v: FI.run_solver(_chain(), v, 1.0, "bm6"),
    },
    "seed": {
        "ensemble": lambda v: ensemble(SMALL, 4, v),
        "cached_ensemble": lambda v: cached_ensemble(SMALL, 4, v),
        "ensemble_key": lambda v: ensemble_key(SMALL, 4, v),
        "simulate_draw": lambda v: simulate_draw(SMALL, seed=v),
        "sweep": lambda v: S.sweep({"n": 8}, 4, v, progress=False),
        "check_sweep": lambda v: S.check_sweep({"n": 8}, 4, v),
        "compare_placements": lambda v: PL.compare_placements(SMALL, 2, v),
        "compare_own_modes": lambda v: OM.compare_own_modes(SMALL, 2, v),
        "draw_seed": lambda v: draw_seed(v, 4, 0),
        "recovery config": lambda v: check_config({"seed": v}),
        "solver_check": lambda v: EN.solver_check(SMALL, 2, seed=v),
    },
    "draws": {
        "ensemble": lambda v: ensemble(SMALL, v),
        "cached_ensemble": lambda v: cached_ensemble(SMALL, v),
        "simulate_draw": lambda v: simulate_draw(SMALL, draws=v),
        "sweep": lambda v: S.sweep({"n": 8}, v, progress=False),
        "check_sweep": lambda v: S.check_sweep({"n": 8}, v),
        "estimate": lambda v: S.estimate({"n": 8}, v),
        "compare_own_modes": lambda v: OM.compare_own_modes(SMALL, v),
    },
    "workers": {
        "ensemble": lambda v: ensemble(SMALL, 4, workers=v),
        "cached_ensemble": lambda v: cached_ensemble(SMALL, 4, workers=v),
        "sweep": lambda v: S.sweep({"n": 8}, 4, workers=v, progress=False),
        "check_sweep": lambda v: S.check_sweep({"n": 8}, 4, workers=v),
        "compare_placements": lambda v: PL.compare_placements(SMALL, 2, workers=v),
        "compare_own_modes": lambda v: OM.compare_own_modes(SMALL, 2, workers=v),
        "solver_check": lambda v: EN.solver_check(SMALL, 2, workers=v),
    },
    "percent": {
        "Setting": lambda v: Setting(n=8, percent=v),
        "tolerant_chain": lambda v: tolerant_chain(8, 0.25, v, seed=0),
        "sweep grid": lambda v: S.check_arguments({"n": 8, "percent": v}, 4),
        "check_sweep": lambda v: S.check_sweep({"n": 8, "percent": v}, 4),
    },
    "n": {
        "Setting": lambda v: Setting(n=v),
        "SweepGrid": lambda v: SweepGrid({"n": v}),
        "check_sweep": lambda v: S.check_sweep({"n": v}, 4),
    },
}

BAD = [
    ("window", 1.5),
    ("window", 0),
    ("window", "x"),
    ("dt", -1),
    ("dt", math.nan),
    ("t_end", 2e9),
    ("t_end", 0),
    ("seed", -1),
    ("seed", 1.5),
    ("seed", 2**31),
    ("draws", 0),
    ("draws", True),
    ("draws", 10**6),
    ("workers", 0),
    ("workers", 1.0),
    ("percent", -1),
    ("percent", 100),
    ("n", 1),
    ("n", 10**6),
]


@pytest.mark.parametrize(("quantity", "value"), BAD, ids=[f"{q}={v!r}" for q, v in BAD])
def test_a_bad_value_gets_the_same_error_everywhere_before_any_work(quantity, value, tripwire):
    want = _error(lambda: L.LIMITS[quantity].check(value))  # the one error of the quantity's limit
    assert want[1].startswith(f"{quantity} must be"), want
    got = {}
    for where, call in ENTRY_POINTS[quantity].items():
        kind, message = _error(lambda call=call: call(value))
        got[where] = (kind, _plain(message, quantity))
    assert {where: e for where, e in got.items() if e != want} == {}, f"expected {want} everywhere"


@pytest.mark.parametrize("value", ["x", {"n": 8}, None])
def test_a_setting_of_the_wrong_type_is_the_same_type_error_everywhere(value, tripwire):
    calls = {
        "ensemble": lambda: ensemble(value, 4),
        "cached_ensemble": lambda: cached_ensemble(value, 4),
        "RunOptions": lambda: RunOptions(value, 4),
        "simulate_draw": lambda: simulate_draw(value),
        "compare_placements": lambda: PL.compare_placements(value, 2),
        "compare_own_modes": lambda: OM.compare_own_modes(value, 2),
        "placed_chain": lambda: PL.placed_chain(value, 2, 0, 0, "random"),
    }
    want = (V.ParameterTypeError, f"setting must be an fpulib.ensembles.ensemble.Setting, got {type(value).__name__}")
    got = {where: _error(call) for where, call in calls.items()}
    assert {where: e for where, e in got.items() if e != want} == {}
    assert issubclass(want[0], TypeError)


@pytest.mark.parametrize(
    ("key", "value", "quantity"), [("draws", 0, "draws"), ("window", 1.5, "window"), ("dt", -1, "dt")]
)
def test_the_command_line_gives_the_same_message(tmp_path, capsys, key, value, quantity):
    cfg = tmp_path / "c.yaml"
    values = {"draws": 4, key: value}
    cfg.write_text("grid:\n  n: 8\n" + "".join(f"{k}: {v}\n" for k, v in values.items()))
    code = main(["sweep", str(cfg), "--dry-run"])
    err = capsys.readouterr().err
    want = _error(lambda: L.LIMITS[quantity].check(value))[1]
    assert code == 2 and want in err, err


def test_ensembles_given_options_or_keywords_are_the_same_and_conflicts_are_refused():
    opts = RunOptions(SMALL, 4, 1, t_end=600.0, workers=1, progress=False)
    assert ensemble_key(opts) == ensemble_key(SMALL, 4, 1, t_end=600.0)
    a, b = ensemble(opts), ensemble(SMALL, 4, 1, t_end=600.0, workers=1, progress=False)
    np.testing.assert_array_equal(a.energies, b.energies)
    with pytest.raises(ValueError, match="draws is given twice"):
        ensemble(opts, draws=8)
    with pytest.raises(ValueError, match="SweepSpec alone"):
        S.check_sweep(S.SweepSpec({"n": 8}, 4), 8)


# --- each check entered once -----------------------------------------------------------------------------

_CHECKERS = ("check_int", "check_real", "check_seed", "check_n", "check_choice", "check_array", "check_bool")


def _count_checks(monkeypatch, fn) -> collections.Counter:
    """Calls of :mod:`fpulib._validate`'s checkers during ``fn()``, by the parameter they check."""
    counts = collections.Counter()
    original = {name: getattr(V, name) for name in (*_CHECKERS, "check_real_array")}

    def counting(name, check):
        def wrapper(*args, **kwargs):
            if name == "check_seed":
                counts[args[1] if len(args) > 1 else kwargs.get("name", "seed")] += 1
            else:
                counts[args[0] if args else kwargs["name"]] += 1
            return check(*args, **kwargs)

        return wrapper

    for module in [m for key, m in list(sys.modules.items()) if key.startswith("fpulib")]:
        for name, check in original.items():
            if getattr(module, name, None) is check:
                monkeypatch.setattr(module, name, counting(name, check))
    fn()
    return counts


def test_ensemble_enters_each_check_once_down_to_the_kernel(monkeypatch):
    """ensemble → RunOptions → plan_ensemble → run_batch → Setting.drawn → drawn_chain → run_mode_energies →
    the batch kernel → measured_metrics: every parameter checked once (Setting's own fields included)."""
    Setting(n=8, percent=5.0).recurrence_time()  # T_R's search is its own run of the ideal chain, cached
    counts = _count_checks(
        monkeypatch,
        lambda: ensemble(Setting(n=8, percent=5.0), 4, 0, t_end=600.0, dt=0.25, workers=1, progress=False),
    )
    assert counts and set(counts.values()) == {1}, counts
    for name in ("n", "percent", "draws", "seed", "t_end", "dt", "window", "keep_modes", "workers", "method"):
        assert counts[name] == 1, name


def test_simulate_draw_enters_each_check_once_down_to_the_kernel(monkeypatch):
    """simulate_draw → Setting.drawn → measure_draw → resolve_run → run_mode_energy → the one-chain kernel →
    measured_metrics: every parameter checked once."""
    Setting(n=8, percent=5.0).recurrence_time()
    counts = _count_checks(monkeypatch, lambda: simulate_draw(Setting(n=8, percent=5.0), 2, seed=3, draws=4, dt=0.25))
    assert counts and set(counts.values()) == {1}, counts
    for name in ("modes", "window", "span", "seed", "draws", "draw", "method", "dt"):
        assert counts[name] == 1, name


def test_compare_placements_enters_each_check_once_down_to_the_kernel(monkeypatch):
    """compare_placements → _placement_bags → _placed_chain (Setting.drawn, the placements — the searches' hill
    climbs by _climb: _leak, or _parts_chain → measure_sine_one → the one-chain kernel — _leak, _parts_chain)
    → measure_sine → run_mode_energies → the batch kernel → measured_metrics: every parameter checked once."""
    placements = ("random", "sorted", "pairing", "matched", "search (proxy)", "search (R)")  # the searches too
    Setting(n=8, percent=5.0).recurrence_time()
    counts = _count_checks(
        monkeypatch, lambda: PL.compare_placements(Setting(n=8, percent=5.0), 3, 0, placements=placements, workers=1)
    )
    assert counts.pop("placements") == len(placements)  # each name once
    assert counts and set(counts.values()) == {1}, counts
    for name in ("n", "percent", "bags", "seed", "workers", "spans"):
        assert counts[name] == 1, name


# --- the checked objects' path is the public path, bit for bit ------------------------------------------

SETTINGS = [
    Setting(n=8, percent=5.0),  # Eq. 2
    Setting(n=8, percent=30.0, terms="linear", coupling="asymmetric", amplitude=3.0),  # Eq. 5, diverging draws
    Setting(n=9, percent=10.0, terms="nonlinear", coupling="asymmetric"),
    Setting(n=8, percent=10.0, terms="linear", coupling="bond"),
    Setting(n=8, percent=10.0, terms="nonlinear", coupling="bond", mode=2),
]


@pytest.mark.parametrize("setting", SETTINGS, ids=lambda s: f"{s.coupling}-{s.terms}")
def test_the_ensembles_draws_are_the_checked_paths_bit_for_bit(setting):
    ens = ensemble(setting, 4, 0, workers=1, progress=False)
    x0, v0 = mode_initial_state(setting.n, setting.mode, setting.amplitude)
    t1 = setting.period()
    for d in range(4):
        rng = np.random.default_rng(draw_seed(0, 4, d))
        chain = tolerant_chain(
            setting.n, setting.alpha, setting.percent, terms=setting.terms, coupling=setting.coupling, seed=rng,
            x0=x0, v0=v0,
        )  # fmt: skip
        for name in ("linear", "nonlinear", "bonds", "springs", "x0", "v0"):
            assert getattr(chain, name).tobytes() == getattr(setting.drawn(0, 4, d), name).tobytes(), name
        assert chain.label == setting.drawn(0, 4, d).label
        res = simulate_mode_energies(chain, float(ens.t[-1]) + 1e-9, float(ens.t[1]), max(4, setting.mode))
        k = res.energies.shape[0]
        assert ens.energies[d, :k].tobytes() == res.energies[:, :4].tobytes()
        m = recurrence_metrics(
            res.t, res.energies[:, setting.mode - 1] / res.total, ens.t_recurrence, t1, t_stop=res.t_stop,
            diverged=res.diverged,
        )  # fmt: skip
        assert m.label == ens.labels[d]
        assert np.array_equal([m.R, m.t_peak, m.depth], [ens.R[d], ens.t_peak[d], ens.depth[d]], equal_nan=True)
    if setting is SETTINGS[1]:
        assert "diverged" in set(ens.labels)  # the diverging draws are compared too


def test_the_placements_chains_are_the_checked_paths_bit_for_bit():
    from fpulib.studies.own_modes import measure_chain

    s = Setting(n=8, percent=5.0, terms="both", coupling="asymmetric")
    placements = ("random", "sorted", "pairing", "pairing, random slots", "matched")
    cmp = PL.compare_placements(s, 2, 1, placements=placements, workers=1)
    for d in range(2):
        sites, bonds = PL.draw_bag(s, 1, 2, d)
        children = draw_seed(1, 2, d).spawn(len(PL.PLACEMENTS))
        for p in placements:
            rng = np.random.default_rng(children[PL.PLACEMENTS.index(p)])
            public = {
                "random": lambda v: v,
                "sorted": PL.sorted_placement,
                "pairing": PL.centrosymmetric_pairing,
                "pairing, random slots": lambda v, rng=rng: PL.centrosymmetric_pairing(v, order="random", seed=rng),
                "matched": PL.matched_pairs,
            }[p]
            si, bo = public(sites), public(bonds)
            chain = PL.chain_from_parts(s, si, bo)
            m = measure_chain(s, chain, measures=("sine",)).metrics["sine"][0]
            assert (m.R, m.label) == (cmp.R[p][d], cmp.labels[p][d]), p
            assert PL.linear_leak(si, s.mode) == cmp.leak[p][d], p


# --- issue 32: refusals and dry runs that do not wait for T_R ----------------------------------------------


@pytest.fixture
def no_search(monkeypatch):
    def searched(*args, **kwargs):
        raise WorkStarted("T_R was simulated")

    monkeypatch.setattr(R, "_search", searched)
    R._recurrence_time.cache_clear()
    yield
    R._recurrence_time.cache_clear()


@pytest.mark.timeout(60)
def test_a_huge_ensemble_of_a_higher_mode_is_refused_on_the_estimate(no_search):
    start = time.monotonic()
    with pytest.raises(ValueError, match=r"on T_R's estimate, not computed.*MAX_ENSEMBLE_BYTES"):
        ensemble(Setting(n=4096, mode=2), draws=100_000, progress=False)
    assert time.monotonic() - start < 2.0


@pytest.mark.timeout(120)
def test_a_large_dry_run_plans_on_the_estimate_and_says_so(tmp_path, capsys, no_search):
    cfg = tmp_path / "big.yaml"
    cfg.write_text("grid:\n  n: 2048\ndraws: 4\n")
    start = time.monotonic()
    code = main(["sweep", str(cfg), "--dry-run"])
    out, err = capsys.readouterr()
    assert code == 0, err
    took = time.monotonic() - start
    estimate = R.estimated_recurrence_time(2048)
    line = next(ln for ln in out.splitlines() if ln.startswith("T_R of n=2048"))
    assert "an estimate" in line and f"{estimate:.4g}" in line, out
    assert took < 20, took


def test_a_small_dry_run_still_computes_t_r(tmp_path, capsys):
    cfg = tmp_path / "small.yaml"
    cfg.write_text("grid:\n  n: 16\ndraws: 4\n")
    assert main(["sweep", str(cfg), "--dry-run"]) == 0
    assert "T_R of" not in capsys.readouterr().out  # computed, so not printed as an estimate


def test_a_sweep_checks_its_options_once_and_its_tasks_check_nothing(monkeypatch):
    """SweepSpec checks the sweep's options once; _prepare builds each grid setting's plan from them
    (RunOptions.of_checked: the options are not checked again per setting); a task (_run_task → run_batch →
    the batch kernel → measured_metrics) enters no check at all."""
    for p in (1.0, 5.0):
        Setting(n=8, percent=p).recurrence_time()
    spec = []
    counts = _count_checks(monkeypatch, lambda: spec.append(S.SweepSpec({"n": 8, "percent": [1.0, 5.0]}, 4, 0)))
    for name in ("draws", "seed", "window", "method", "series_points", "keep_series", "progress"):
        assert counts[name] == 1, (name, counts)
    prepared = []
    counts = _count_checks(monkeypatch, lambda: prepared.append(S._prepare(spec[0])))
    for name in ("n", "draws", "seed", "window", "method", "dt", "t_end", "sample_every", "keep_modes", "workers"):
        assert counts[name] == 0, (name, counts)  # n: the cost model of the plans takes their checked n
    assert _count_checks(monkeypatch, lambda: S._run_task(prepared[0].plans[1], 0, 4, None)) == {}


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n": 1}, "n"),
        ({"n": 8.5}, "n"),
        ({"span": 0.0}, "span"),
        ({"span": float("inf")}, "span"),
        ({"t_end": -1.0}, "t_end"),
        ({"t_end": 2e9}, "t_end"),
        ({"sample_every": 0.0}, "sample_every"),
        ({"method": "rk4"}, "method"),
        ({"dt": 3.0}, "dt"),
        ({"t_recurrence": 0.0}, "t_recurrence"),
    ],
)
def test_the_cost_model_refuses_a_bad_argument_naming_it(kwargs, name):
    from fpulib.scale.grid import draw_seconds

    args = {"n": 16, **kwargs}
    n = args.pop("n")
    with pytest.raises((ValueError, TypeError), match=rf"^{name} "):
        draw_seconds(n, **args)


def test_the_cost_model_of_checked_values_is_the_checked_models():
    from fpulib.scale.grid import draw_seconds, draw_seconds_of

    for n, span, kw in [(8, 1.5, {}), (64, 1.2, {"dt": 0.05}), (32, 1.0, {"method": "RK45", "t_end": 400.0})]:
        assert draw_seconds(n, span, **kw) == draw_seconds_of(n, span, **kw)
