import numpy as np
import pytest

import fpulib as F
from fpulib.engine.integrators.splitting import LANES
from fpulib.engine.modes import fundamental_period
from fpulib.ensembles.ensemble import Setting, draw_seed, ensemble, simulate_draw


@pytest.fixture(scope="module")
def small():
    return Setting(n=16, percent=5.0, terms="both", coupling="asymmetric")


def test_same_seed_is_bit_identical_for_one_and_two_workers(small):
    a = ensemble(small, draws=6, seed=3, workers=1, progress=False)
    b = ensemble(small, draws=6, seed=3, workers=2, progress=False)
    assert np.array_equal(a.energies, b.energies, equal_nan=True)
    assert np.array_equal(a.R, b.R, equal_nan=True)
    assert np.array_equal(a.linear, b.linear) and np.array_equal(a.bonds, b.bonds)
    assert list(a.labels) == list(b.labels)


@pytest.mark.slow
def test_same_seed_is_bit_identical_in_a_fresh_process(small, tmp_path):
    import subprocess
    import sys

    a = ensemble(small, draws=3, seed=5, progress=False)
    code = (
        "import numpy as np, sys; from fpulib.ensembles.ensemble import Setting, ensemble;"
        "e = ensemble(Setting(n=16, percent=5.0, terms='both', coupling='asymmetric'), draws=3, seed=5, progress=False);"
        f"np.save(r'{tmp_path / 'e.npy'}', e.energies)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    assert np.array_equal(np.load(tmp_path / "e.npy"), a.energies, equal_nan=True)


def test_each_draw_is_the_standalone_simulation_of_its_seed(small):
    ens = ensemble(small, draws=4, seed=9, progress=False)
    d = 2
    chain = small.chain(np.random.default_rng(draw_seed(9, 4, d)))
    assert np.array_equal(chain.linear, ens.linear[d]) and np.array_equal(chain.bonds, ens.bonds[d])
    res = F.simulate(chain, ens.t[-1], ens.t[1] - ens.t[0])
    e = F.mode_energies(res.x, res.v)[:, :4]
    np.testing.assert_allclose(ens.energies[d], e, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(ens.total[d], F.harmonic_energy(res.x, res.v), rtol=1e-12)
    t, f = ens.share_series(d)
    assert np.all(np.isfinite(f)) and len(t) == len(f)
    np.testing.assert_allclose(f, F.mode_share(F.mode_energies(res.x, res.v)), rtol=1e-9)


def test_different_seeds_differ_and_defaults_cover_the_window(small):
    a = ensemble(small, draws=2, seed=1, progress=False)
    b = ensemble(small, draws=2, seed=2, progress=False)
    assert not np.array_equal(a.linear, b.linear)
    assert a.t[-1] >= 1.25 * a.t_recurrence
    assert a.t[1] - a.t[0] == pytest.approx(fundamental_period(16) / 8)


def test_pick_returns_the_class_median_draw():
    ens = ensemble(Setting(n=32, percent=1.0), draws=12, seed=0, progress=False)
    for label in ("recurrence", "weak", "broken"):
        d = ens.pick(label)
        if d is None:
            assert label not in ens.labels
            continue
        members = ens.R[ens.labels == label]
        assert ens.labels[d] == label
        assert abs(ens.R[d] - np.median(members)) == np.min(np.abs(members - np.median(members)))


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"draws": 0}, "draws"),
        ({"seed": -1}, "seed"),
        ({"workers": 0}, "workers"),
        ({"keep_modes": 17}, "keep_modes"),
        ({"t_end": 10.0}, "t_end"),
        ({"method": "euler"}, "method"),
        ({"window": 1.5}, "window"),
    ],
)
def test_bad_ensemble_input_is_refused(small, kwargs, word):
    with pytest.raises(ValueError, match=word):
        ensemble(small, progress=False, **kwargs)


def test_bad_setting_is_refused():
    with pytest.raises(ValueError, match="percent"):
        Setting(percent=-1)
    with pytest.raises(ValueError, match="coupling"):
        Setting(coupling="x")


def test_remeasure_with_the_defaults_reproduces_the_stored_metrics(small):
    ens = ensemble(small, draws=5, seed=4, progress=False)
    R, t_peak, depth, labels = ens.remeasure()
    np.testing.assert_array_equal(t_peak, ens.t_peak)
    np.testing.assert_array_equal(R, ens.R)
    np.testing.assert_array_equal(depth, ens.depth)
    assert list(labels) == list(ens.labels)
    strict = ens.remeasure(recurrence=0.99)[3]
    assert "recurrence" not in strict


def test_cache_returns_the_same_result_and_survives_corruption(small, tmp_path, monkeypatch):
    from fpulib.ensembles import cache

    monkeypatch.setenv("FPULIB_CACHE_DIR", str(tmp_path))
    first = cache.cached_ensemble(small, draws=3, seed=2, progress=False)
    (entry,) = tmp_path.glob("ensemble-*.npz")
    again = cache.cached_ensemble(small, draws=3, seed=2, progress=False)
    np.testing.assert_array_equal(again.energies, first.energies)
    assert list(again.labels) == list(first.labels) and again.setting == first.setting
    entry.write_bytes(b"not a zip file")  # a truncated or corrupt entry is recomputed, not trusted
    fixed = cache.cached_ensemble(small, draws=3, seed=2, progress=False)
    np.testing.assert_array_equal(fixed.R, first.R)
    other = cache.cached_ensemble(small, draws=3, seed=3, progress=False)  # another key, another entry
    assert len(list(tmp_path.glob("ensemble-*.npz"))) == 2 and not np.array_equal(other.R, first.R)
    with pytest.raises(ValueError, match="another key"):
        cache.load_ensemble(entry, key="0" * 64)


def test_remeasure_with_a_wider_window_sees_a_divergence_after_the_stored_window(small):
    """A run that stopped between the end of the stored window (1.25 T_R) and the end of a wider one
    (1.35 T_R) is not labelled diverged in the ensemble, but must be diverged when remeasured with the
    wider window (it used to make recurrence_metrics raise)."""
    from dataclasses import replace

    ens = ensemble(small, draws=3, seed=4, progress=False)
    t_stop = 1.3 * ens.t_recurrence
    k = int(np.searchsorted(ens.t, t_stop))
    energies, total = ens.energies.copy(), ens.total.copy()
    energies[0, k:], total[0, k:] = np.nan, np.nan
    cut = replace(
        ens,
        energies=energies,
        total=total,
        n_valid=np.array([k, *ens.n_valid[1:]]),
        t_stop=np.array([t_stop, *ens.t_stop[1:]]),
    )
    assert cut.labels[0] != "diverged"
    R, _, _, labels = cut.remeasure(window=0.35)
    assert labels[0] == "diverged" and np.isnan(R[0])
    assert list(labels[1:]) == list(ens.remeasure(window=0.35)[3][1:])
    R25, _, _, labels25 = cut.remeasure()  # at the stored window the stop is after its end: same R as stored
    assert R25[0] == ens.R[0] and labels25[0] == ens.labels[0]


@pytest.mark.parametrize("seed", [0, 7, 2**31 - 1])
def test_draw_seed_is_the_spawned_child_bit_for_bit(seed):
    draws = 50
    children = np.random.SeedSequence(seed).spawn(draws)
    for d in (0, 1, 17, draws - 1):
        mine = draw_seed(seed, draws, d)
        assert np.array_equal(mine.generate_state(8), children[d].generate_state(8))
        assert np.array_equal(mine.generate_state(4, np.uint64), children[d].generate_state(4, np.uint64))
        a = np.random.default_rng(mine).standard_normal(5)
        b = np.random.default_rng(children[d]).standard_normal(5)
        assert np.array_equal(a, b)


@pytest.mark.timeout(10)
def test_draw_seed_does_not_spawn_every_draw():
    """explorer(draws=10**9) used to spawn 10**9 children (226 s, 5.5 GB)."""
    import time

    start = time.perf_counter()
    far = draw_seed(3, 10**9, 10**9 - 1)
    assert time.perf_counter() - start < 0.5
    assert far.spawn_key == (10**9 - 1,) and far.entropy == 3


def test_setting_draw_is_the_chain_of_each_ensemble_draw(small):
    ens = ensemble(small, draws=3, seed=11, progress=False)
    for d in range(3):
        chain = small.draw(11, 3, d)
        spawned = small.chain(np.random.default_rng(np.random.SeedSequence(11).spawn(3)[d]))
        assert np.array_equal(chain.linear, spawned.linear) and np.array_equal(chain.bonds, spawned.bonds)
        assert np.array_equal(chain.linear, ens.linear[d]) and np.array_equal(chain.bonds, ens.bonds[d])
        assert np.array_equal(chain.nonlinear, ens.nonlinear[d])


def test_numpy_scalars_give_the_same_ensemble_as_python_numbers():
    plain = ensemble(Setting(n=16, percent=5.0, alpha=0.25), draws=2, seed=1, keep_modes=2, progress=False)
    numpy = ensemble(
        Setting(
            n=np.int64(16), percent=np.float64(5.0), alpha=np.float64(0.25), mode=np.int32(1), terms=np.str_("both")
        ),
        draws=np.int64(2),
        seed=np.uint32(1),
        keep_modes=np.int16(2),
        window=np.float32(0.25),
        workers=np.int64(2),
        progress=False,
    )
    assert np.array_equal(plain.energies, numpy.energies, equal_nan=True) and np.array_equal(plain.R, numpy.R)
    assert type(numpy.setting.n) is int and type(numpy.setting.terms) is str


def test_an_oversized_ensemble_is_refused_before_allocating(small):
    import tracemalloc

    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=r"GB.*MAX_ENSEMBLE_BYTES.*raise sample_every") as info:
            ensemble(small, sample_every=1e-6, dt=1e-6, progress=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "100 draws" in str(info.value)
    assert peak < 50e6
    # without a dt, the default step 0.5 cannot fit a sample interval of 1e-6: said before T_R is computed
    with pytest.raises(ValueError, match=r"sample_every must be >= the default step dt = 0.5"):
        ensemble(small, sample_every=1e-6, progress=False)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"n": 10**7}, ("n must be <= 4096",)),
        ({"n": 1}, ("n must be >= 2",)),
        ({"alpha": 0.0}, ("alpha must be != 0", "T_R is undefined")),
        ({"amplitude": 0.0}, ("amplitude must be != 0", "T_R is undefined")),
        ({"mode": 17, "n": 16}, ("mode must be <= 16",)),
        ({"alpha": float("nan")}, ("alpha must be finite",)),
    ],
)
def test_a_setting_that_can_never_run_is_refused_at_construction(kwargs, words):
    with pytest.raises(ValueError) as info:
        Setting(**kwargs)
    for word in words:
        assert word in str(info.value)


def test_a_negative_alpha_is_the_mirrored_potential():
    """x -> -x maps alpha to -alpha, and x_i -> -x_{N+1-i} maps mode 1 with amplitude A to -A on the
    homogeneous chain: so T_R(-alpha) = T_R(alpha), and the negative-alpha ensemble runs."""
    t_plus = Setting(n=16, alpha=0.25).recurrence_time()
    t_minus = Setting(n=16, alpha=-0.25).recurrence_time()
    assert t_minus == pytest.approx(t_plus, rel=1e-9)
    ens = ensemble(Setting(n=16, alpha=-0.25, percent=1.0), draws=2, seed=0, progress=False)
    assert set(ens.labels) <= {"recurrence", "weak", "broken", "no exchange"} and np.all(ens.R > 0.5)


def test_a_failing_draw_stops_the_ensemble_and_raises(small, monkeypatch):
    from fpulib.ensembles import ensemble as ens_mod

    real = ens_mod.run_mode_energies
    calls = []

    def failing(*args, **kwargs):  # one call per batch of LANES draws
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("draw failed (injected)")
        return real(*args, **kwargs)

    monkeypatch.setattr(ens_mod, "run_mode_energies", failing)
    batches = 20
    with pytest.raises(RuntimeError, match="injected"):
        ensemble(small, draws=batches * LANES, seed=0, workers=2, progress=False)
    assert len(calls) < 6, "the other batches kept starting after one failed"


def test_simulate_draw_is_bit_for_bit_draw_d_of_the_ensemble():
    """The one per-draw runner: the sliders' draw d is the ensemble's draw d, every sample equal."""
    s = Setting(n=8, percent=5.0, terms="linear")
    ens = ensemble(s, draws=3, seed=2, keep_modes=2, workers=1, progress=False)
    for d in range(3):
        run, metrics = simulate_draw(s, d, seed=2, draws=3, modes=2)
        np.testing.assert_array_equal(run.t, ens.t)
        np.testing.assert_array_equal(run.energies[:, :2], ens.energies[d])
        np.testing.assert_array_equal(run.total, ens.total[d])
        assert metrics.label == ens.labels[d]
        assert np.array_equal(metrics.R, ens.R[d], equal_nan=True)
        assert np.array_equal(metrics.depth, ens.depth[d], equal_nan=True)
    with pytest.raises(ValueError, match=r"span must be > 1\.25"):
        simulate_draw(s, 0, span=1.25)
    with pytest.raises(ValueError, match="draw must be <= 2"):
        simulate_draw(s, 3, draws=3)
