"""The bond-disordered control (tolerance on each bond, in both of its springs) against independent computations."""

import numpy as np
import pytest
from reference import control_hamiltonian, control_rhs
from reference import control_run as control_reference

import fpulib as F
from fpulib.engine.forces import springs_acceleration_into
from fpulib.engine.models import ALL_COUPLINGS, BOND_COUPLING, COUPLINGS, bond_disordered
from fpulib.engine.modes import fundamental_period
from fpulib.engine.simulate import simulate_mode_energies, simulate_mode_energies_batch
from fpulib.ensembles.recurrence import recurrence_time


def test_the_control_puts_one_draw_per_bond_in_both_springs():
    chain = F.tolerant_chain(10, 0.25, 5.0, coupling=BOND_COUPLING, seed=11)
    t = F.draw_tolerances(11, 5.0, np.random.default_rng(11))
    assert np.array_equal(chain.bonds, t) and np.array_equal(chain.springs, t)
    assert np.all(chain.linear == 1) and np.all(chain.nonlinear == 1)
    assert chain.is_conservative and chain.has_springs and not chain.is_homogeneous
    lin = F.tolerant_chain(10, 0.25, 5.0, terms="linear", coupling=BOND_COUPLING, seed=11)
    assert np.array_equal(lin.springs, t) and np.all(lin.bonds == 1)
    non = F.tolerant_chain(10, 0.25, 5.0, terms="nonlinear", coupling=BOND_COUPLING, seed=11)
    assert np.array_equal(non.bonds, t) and not non.has_springs  # the Eq. 5 nonlinear-only model
    assert BOND_COUPLING not in COUPLINGS and BOND_COUPLING in ALL_COUPLINGS
    # the paper's models have unit springs
    assert not F.tolerant_chain(10, 0.25, 5.0, coupling="asymmetric", seed=1).has_springs
    assert bond_disordered(10).is_homogeneous


def test_springs_are_refused_on_a_non_conservative_chain():
    chain = F.tolerant_chain(8, 0.25, 5.0, terms="linear", seed=1)
    with pytest.raises(ValueError, match="springs other than 1 need linear == nonlinear"):
        F.FPUTChain(8, 0.25, chain.linear, chain.nonlinear, chain.bonds, chain.x0, chain.v0, springs=np.full(9, 1.01))


def test_the_force_is_the_control_equation_and_minus_the_gradient_of_its_hamiltonian(rng):
    chain = F.tolerant_chain(17, 0.3, 10.0, coupling=BOND_COUPLING, seed=4)
    x = rng.normal(size=17) * 0.3
    v = rng.normal(size=17) * 0.3
    got = np.empty(17)
    springs_acceleration_into(
        x, chain.linear, chain.nonlinear, chain.springs, chain.bonds, chain.alpha, got, np.empty(18)
    )
    want = control_rhs(x, chain.alpha, chain.bonds)
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-14)
    assert chain.hamiltonian(x, v) == pytest.approx(control_hamiltonian(x, v, chain.alpha, chain.bonds), rel=1e-14)
    h = 1e-6
    grad = np.array([(chain.hamiltonian(x + h * e, v) - chain.hamiltonian(x - h * e, v)) / (2 * h) for e in np.eye(17)])
    np.testing.assert_allclose(got, -grad, rtol=1e-6, atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["bm6", "DOP853"])
def test_a_short_run_matches_an_independent_tight_dop853(method):
    chain = F.tolerant_chain(16, 0.25, 10.0, coupling=BOND_COUPLING, seed=1)
    opts = {"dt": 0.25} if method == "bm6" else {"rtol": 1e-11, "atol": 1e-13}
    res = F.simulate(chain, 400.0, 10.0, method=method, **opts)
    assert res.success
    rx, rv = control_reference(chain, res.t)
    # bm6 at step 0.25 and DOP853 at rtol 1e-11: both far inside 1e-7 over 400 time units (measured 3e-9, 2e-10)
    assert np.abs(res.x - rx).max() <= 1e-7 and np.abs(res.v - rv).max() <= 1e-7
    h = res.hamiltonian()
    assert np.abs(h / h[0] - 1).max() <= 1e-8


def test_the_barrier_of_a_bond_with_springs_sits_at_alpha_r_minus_one():
    # k_j = b_j = 2: the force t (r + α r²) vanishes at α r = -1, not at α b r = -1
    n, alpha = 4, 0.25
    t = np.full(n + 1, 2.0)
    inside = bond_disordered(n, alpha, bonds=t, x0=np.array([-3.6, 0, 0, 0]), v0=np.zeros(n))  # α r = -0.9
    for method in ("bm6", "DOP853"):
        assert F.simulate(inside, 0.5, 0.5, method=method).t_stop > 0.0  # not refused at t = 0 (it may escape later)
    past = bond_disordered(n, alpha, bonds=t, x0=np.array([-4.4, 0, 0, 0]), v0=np.zeros(n))  # α r = -1.1
    for method in ("bm6", "DOP853"):
        res = F.simulate(past, 10.0, 1.0, method=method)
        assert res.status.name == "BARRIER" and res.t_stop == 0.0


def test_the_batch_kernel_gives_each_lane_its_scalar_bits():
    chains = [F.tolerant_chain(12, 0.25, 10.0, coupling=BOND_COUPLING, seed=s) for s in range(3)]
    chains.append(F.tolerant_chain(12, 0.25, 10.0, terms="both", coupling="symmetric", seed=7))  # no springs
    times = np.arange(0.0, 300.0 + 1e-9, 15.0)
    batch = simulate_mode_energies_batch(chains, 300.0, 15.0, 4)
    for chain, run in zip(chains, batch, strict=True):
        one = simulate_mode_energies(chain, 300.0, 15.0, 4)
        assert np.array_equal(run.energies, one.energies) and np.array_equal(run.total, one.total)
    assert len(batch[0].energies) == len(times)


@pytest.mark.slow
def test_the_control_at_n64_matches_dop853_and_keeps_its_hamiltonian_over_the_recurrence():
    n = 64
    chain = F.tolerant_chain(n, 0.25, 10.0, coupling=BOND_COUPLING, seed=1)
    res = F.simulate(chain, 1.2 * recurrence_time(n), fundamental_period(n) / 2)
    assert res.success
    rx, rv = control_reference(chain, res.t)
    e, er = F.mode_energies(res.x, res.v)[:, :4], F.mode_energies(rx, rv)[:, :4]
    assert np.abs(e - er).max() / F.mode_energies(rx[0], rv[0]).sum() <= 1e-5
    h = res.hamiltonian()
    assert np.abs(h / h[0] - 1).max() <= 1e-7


def test_the_control_does_no_loop_work_and_has_its_own_barrier_energy():
    from fpulib.studies.energy import barrier_energy, loop_work

    chain = F.tolerant_chain(16, 0.25, 10.0, coupling=BOND_COUPLING, seed=2)
    assert abs(loop_work(chain).relative) < 1e-12
    # V_j(r) = t_j (r²/2 + α r³/3) peaks at r = -1/α with t_j/(6 α²)
    assert barrier_energy(chain) == pytest.approx(np.min(chain.bonds) / (6 * 0.25**2), rel=1e-14)


def test_the_ledger_shows_the_control_beside_the_papers_variants_and_counts_only_theirs():
    """C10 and C11 are about the paper's variants; the control is shown beside them as a reference.  Its loop work
    is the real computation of the ledger's evidence (zero to rounding: it has a potential), while the verdicts
    move only with the paper's variants."""
    from dataclasses import replace

    from fpulib.claims import energy as CE
    from fpulib.claims.catalogue import loop_work_evidence

    work = loop_work_evidence()
    assert set(work) == {*CE.VARIANTS, CE.CONTROL} and abs(work[CE.CONTROL]) <= CE.LOOP_WORK_ZERO
    v = CE.stat_conservative({"loop work": work})
    assert "bond-disordered control: Hamiltonian" in v["text"]
    assert CE.CONTROL not in v["hamiltonian"] + v["not_hamiltonian"]
    assert CE.verdict_conservative(v) == CE.verdict_conservative(
        CE.stat_conservative({"loop work": {k: w for k, w in work.items() if k != CE.CONTROL}})
    )
    # a non-Hamiltonian control (an injected fault) is reported as such and still leaves the verdict alone
    faulty = CE.stat_conservative({"loop work": work | {CE.CONTROL: 1e-3}})
    assert "control: not Hamiltonian" in faulty["text"] and CE.verdict_conservative(faulty) == "disagrees"

    from fpulib.ensembles.ensemble import Setting, ensemble

    ens = ensemble(Setting(n=8, percent=1.0), draws=4, seed=0, progress=False, workers=1)
    inputs = {f"{v[0]} {v[1]} {x:g}": ens for v in CE.NONCONSERVATIVE for x in CE.DIVERGENCE_LEVELS}
    bare = CE.stat_bounded(inputs)
    assert bare["control_diverged"] is None and "control" not in bare["text"]
    one = replace(ens, labels=np.array(["diverged", *ens.labels[1:]]))
    control = {f"{CE.CONTROL[0]} {CE.CONTROL[1]} {x:g}": one for x in CE.CONTROL_LEVELS}
    shown = CE.stat_bounded(inputs | control)
    assert shown["control_diverged"] == len(CE.CONTROL_LEVELS)
    assert f"{len(CE.CONTROL_LEVELS)} of {4 * len(CE.CONTROL_LEVELS)} draws" in shown["text"]
    assert CE.verdict_bounded(shown) == CE.verdict_bounded(bare)
    # what the control is comes from its measured loop work, not from the text
    assert "control:" in shown["text"] and "Hamiltonian" not in shown["text"]
    measured = CE.stat_bounded(inputs | control | {"loop work": work})
    assert "control (Hamiltonian):" in measured["text"]
    assert "control (not Hamiltonian):" in CE.stat_bounded(inputs | control | {"loop work": {CE.CONTROL: 1e-3}})["text"]
