"""The batch kernel (draws in vector lanes) against the scalar kernel, bit for bit, on every variant."""

import numpy as np
import pytest

import fpulib as F
from fpulib._interrupt import StopToken
from fpulib.engine import simulate
from fpulib.engine.integrators.splitting import (
    LANES,
    LANES_BY_ISA,
    OTHER_LANES,
    Control,
    integrate_splitting,
    integrate_splitting_batch,
    lanes_for,
)
from fpulib.engine.models import COUPLINGS, TERMS
from fpulib.engine.simulate import check_run_arguments, simulate_mode_energies, simulate_mode_energies_batch
from fpulib.engine.status import Status
from fpulib.ensembles.ensemble import Setting, ensemble

#: More chains than lanes and not a multiple of them: a full batch and a padded one.
COUNT = LANES + 3


def _same(a, b) -> bool:
    """Two runs (RawRun or ModeEnergyRun) with the same status, stop, work and bits."""
    return (
        (a.status, len(a.total), a.nfev, a.t_stop) == (b.status, len(b.total), b.nfev, b.t_stop)
        and np.array_equal(a.energies, b.energies)
        and np.array_equal(a.total, b.total)
    )


def _chains(setting, count=COUNT):
    return [setting.draw(0, count, d) for d in range(count)]


# A strong setting: the non-conservative variants cross the barrier at different times, some
# lanes stop early and the others go on; the Hamiltonian ones mostly run to the end.
VARIANTS = [(c, t) for c in COUPLINGS for t in TERMS]


@pytest.mark.parametrize(("coupling", "terms"), VARIANTS)
def test_every_variant_is_bit_identical_to_the_scalar_kernel(coupling, terms):
    setting = Setting(n=12, percent=30.0, terms=terms, coupling=coupling, alpha=0.6, amplitude=1.9)
    chains = _chains(setting)
    batch = simulate_mode_energies_batch(chains, 3000.0, 6.0, 3)
    for chain, got in zip(chains, batch, strict=True):
        assert _same(got, simulate_mode_energies(chain, 3000.0, 6.0, 3))
    if (coupling, terms) != ("asymmetric", "nonlinear"):  # the others lose some draws over the barrier
        assert any(run.status == Status.BARRIER and len(run.total) > 2 for run in batch)


def test_lanes_that_diverge_mid_batch_stop_where_the_scalar_kernel_stops():
    """Lanes stop at different samples (barrier mid-run) while others reach t_end: each as the scalar run."""
    setting = Setting(n=12, percent=20.0, terms="both", coupling="symmetric", alpha=0.6, amplitude=2.2)
    chains = _chains(setting, 3 * LANES)
    times, _, options, steps = check_run_arguments(chains[0], 2000.0, 8.0, "bm6", None, 1e-10, 1e-12, 10**6, None, 4)
    stops = []
    for start in range(0, len(chains), LANES):
        part = chains[start : start + LANES]
        for chain, got in zip(
            part, integrate_splitting_batch(part, times, steps, options["dt"], "bm6", 3), strict=True
        ):
            ref = integrate_splitting(chain, times, steps, options["dt"], "bm6", 3)
            assert _same(got, ref)
            stops.append((ref.status, ref.samples))
    mid = [s for st, s in stops if st == Status.BARRIER and 1 < s < len(times)]
    assert mid, "no lane crossed the barrier mid-run: the case does not test freezing"
    assert any(st == Status.OK for st, _ in stops), "no lane ran to the end beside the stopped ones"
    assert len({s for _, s in stops}) > 3, "the lanes should stop at several different samples"


def test_barrier_at_t0_and_homogeneous_chains_in_one_batch():
    """A chain started past the barrier (stops at t = 0) beside Eq. 1 chains that run on."""
    n = 10
    x0, v0 = F.mode_initial_state(n, 1, 1.0)
    good = F.eq1_homogeneous(n, 0.25, x0=x0, v0=v0)
    bad_x = np.zeros(n)
    bad_x[3] = 5.0  # bond 4 stretched by -5: α b r = -1.25 < -1
    bad = F.eq1_homogeneous(n, 0.25, x0=bad_x, v0=v0)
    chains = [good, bad, good, bad, good]
    batch = simulate_mode_energies_batch(chains, 400.0, 5.0, 2)
    for chain, got in zip(chains, batch, strict=True):
        assert _same(got, simulate_mode_energies(chain, 400.0, 5.0, 2))
    assert batch[1].status == Status.BARRIER and batch[1].t_stop == 0.0 and batch[0].status == Status.OK


@pytest.mark.parametrize("scheme", ["aba864", "leapfrog", "yoshida4", "bm4"])
def test_other_schemes_including_a_leading_drift(scheme):
    """aba864 starts its interval with a drift (the two-pass force path); the others are BAB."""
    setting = Setting(n=9, percent=10.0, terms="linear", coupling="asymmetric", alpha=0.4, amplitude=1.2)
    chains = _chains(setting, 5)
    batch = simulate_mode_energies_batch(chains, 300.0, 3.0, 2, method=scheme, dt=0.25)
    for chain, got in zip(chains, batch, strict=True):
        assert _same(got, simulate_mode_energies(chain, 300.0, 3.0, 2, method=scheme, dt=0.25))


def test_a_set_stop_flag_interrupts_every_lane_as_the_scalar_kernel():
    stop = StopToken()
    stop.set()
    chains = _chains(Setting(n=8, percent=1.0), 3)
    batch = simulate_mode_energies_batch(chains, 100.0, 2.0, 2, stop=stop)
    for chain, got in zip(chains, batch, strict=True):
        ref = simulate_mode_energies(chain, 100.0, 2.0, 2, stop=stop)
        assert got.status == Status.INTERRUPTED and _same(got, ref)


def test_a_scipy_method_runs_the_chains_one_by_one():
    chains = _chains(Setting(n=6, percent=1.0), 2)
    batch = simulate_mode_energies_batch(chains, 20.0, 2.0, 2, method="DOP853")
    for chain, got in zip(chains, batch, strict=True):
        assert _same(got, simulate_mode_energies(chain, 20.0, 2.0, 2, method="DOP853"))


def test_bad_batches_are_refused_naming_the_argument():
    a, b = F.eq1_homogeneous(8), F.eq1_homogeneous(9)
    with pytest.raises(ValueError, match="chains must share n and alpha"):
        simulate_mode_energies_batch([a, b], 10.0, 1.0, 2)
    with pytest.raises(ValueError, match="chains must hold at least one"):
        simulate_mode_energies_batch([], 10.0, 1.0, 2)
    with pytest.raises(TypeError, match="chains must be FPUTChain"):
        simulate_mode_energies_batch([a, "x"], 10.0, 1.0, 2)
    with pytest.raises(ValueError, match="modes must be <= 8"):
        simulate_mode_energies_batch([a], 10.0, 1.0, 9)


def test_the_batch_kernel_releases_the_gil():
    """Two workers each run a batch in threads of one process: the kernel must not hold the GIL."""
    from fpulib.engine.integrators.splitting import integrate_batch_kernel

    assert integrate_batch_kernel.targetoptions.get("nogil") is True


@pytest.mark.slow
def test_the_lane_count_travels_in_the_type_of_the_control_record():
    """L is a compile-time constant: Control.lanes is a tuple of L items, so numba types its length into
    the kernel (one compile per L), and a batch kernel call with a short lanes tuple runs that many lanes."""
    import numba

    stop = np.zeros(1, np.uint8)
    for lanes in (1, 4, 8):
        control = Control.for_lanes(lanes, stop)
        assert control.lanes == tuple(range(lanes)) and control.stop is stop
        assert numba.typeof(control.lanes) == numba.types.UniTuple(numba.types.int64, lanes)
    # the kernel reads L from the record: the same arrays of 2 lanes give 2 lanes of results, each its scalar run
    chains = _chains(Setting(n=8, percent=10.0, terms="both", coupling="asymmetric", alpha=0.6, amplitude=1.5), 2)
    times, _, options, steps = check_run_arguments(chains[0], 200.0, 4.0, "bm6", None, 1e-10, 1e-12, 10**6, None, 2)
    batch = integrate_splitting_batch(chains, times, steps, options["dt"], "bm6", 2, lanes=2)
    for chain, got in zip(chains, batch, strict=True):
        assert _same(got, integrate_splitting(chain, times, steps, options["dt"], "bm6", 2))


@pytest.mark.parametrize("lanes", [0, -1, 2.0, True, "4"])
def test_a_control_record_refuses_a_lane_count_that_is_not_an_int_from_1(lanes):
    with pytest.raises(ValueError, match="lanes must be an int >= 1"):
        Control.for_lanes(lanes, np.zeros(1, np.uint8))


def test_the_lane_count_is_one_register_of_doubles_of_the_widest_vectors():
    assert lanes_for({"sse2", "avx", "avx2", "avx512f"}) == 8
    assert lanes_for({"sse2", "avx", "avx2"}) == 4
    assert lanes_for({"sse2"}) == lanes_for(set()) == OTHER_LANES
    assert LANES in (*LANES_BY_ISA.values(), OTHER_LANES)


@pytest.mark.long
@pytest.mark.parametrize("lanes", sorted({*LANES_BY_ISA.values(), OTHER_LANES} - {LANES}))
def test_the_other_lane_counts_give_the_scalar_kernels_bits(lanes):
    """The lane count of another CPU, compiled and run here: every lane still equals its scalar run."""
    setting = Setting(n=12, percent=20.0, terms="both", coupling="asymmetric", alpha=0.6, amplitude=2.2)
    chains = _chains(setting, lanes + 3)
    times, _, options, steps = check_run_arguments(chains[0], 2000.0, 8.0, "bm6", None, 1e-10, 1e-12, 10**6, None, 4)
    stops = set()
    for start in range(0, len(chains), lanes):
        part = chains[start : start + lanes]
        batch = integrate_splitting_batch(part, times, steps, options["dt"], "bm6", 3, lanes=lanes)
        for chain, got in zip(part, batch, strict=True):
            ref = integrate_splitting(chain, times, steps, options["dt"], "bm6", 3)
            assert _same(got, ref)
            stops.add(ref.status)
    assert stops == {Status.OK, Status.BARRIER}, "the case should hold both lanes that stop and lanes that run on"


@pytest.mark.slow
def test_an_ensemble_does_not_depend_on_the_lane_count(monkeypatch):
    """An ensemble run with another CPU's lane count (here: batches padded to it) has the same bits."""
    setting = Setting(n=16, percent=10.0, terms="linear", coupling="symmetric")
    here = ensemble(setting, draws=11, seed=3, workers=2, progress=False)
    other = max({*LANES_BY_ISA.values()} - {LANES})
    monkeypatch.setattr(simulate, "LANES", other)
    there = ensemble(setting, draws=11, seed=3, workers=2, progress=False)
    for name in ("energies", "total", "R", "t_stop", "n_valid", "reference", "t_peak", "depth"):
        assert np.array_equal(getattr(here, name), getattr(there, name), equal_nan=True), name
