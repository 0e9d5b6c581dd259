"""Accuracy over the recurrence in the chaotic variants, and loose RK45's fake loss, against tight DOP853.

Apart from tests/test_integrators.py so that the two long halves run on two workers of ``make unit``.
"""

import pytest
from reference import energy_error as _energy_error
from reference import n64_chain, reference_run

import fpulib as F


@pytest.fixture(scope="module")
def n64():
    return n64_chain()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("terms", "coupling"),
    [("both", "symmetric"), ("linear", "symmetric"), ("nonlinear", "symmetric"), ("both", "asymmetric")],
)
def test_default_integrator_matches_dop853_for_the_chaotic_variants(n64, terms, coupling):
    n, t1, tr = n64
    chain = F.tolerant_chain(n, 0.25, 10.0, terms=terms, coupling=coupling, seed=1)
    res = F.simulate(chain, 0.25 * tr, t1 / 2)
    assert res.success
    rx, rv = reference_run(chain, res.t)
    assert _energy_error(res.x, res.v, rx, rv) <= 1e-3


@pytest.mark.long
def test_loose_rk45_fakes_a_loss_of_recurrence(n64):
    """SciPy's default rtol=1e-3 heats the ideal chain ~4x and its mode-1 share returns to ~0.3, not 0.96."""
    n, t1, tr = n64
    chain = F.eq1_homogeneous(n)
    loose = F.simulate(chain, 1.1 * tr, t1 / 4, method="RK45", rtol=1e-3, atol=1e-6)
    good = F.simulate(chain, 1.1 * tr, t1 / 4)
    window = (good.t > 0.9 * tr) & (good.t < 1.1 * tr)
    f_good = F.mode_share(good.mode_energies())[window].max()
    f_loose = F.mode_share(loose.mode_energies())[window].max()
    assert f_good > 0.95
    assert 0.2 < f_loose < 0.45
    heating = F.harmonic_energy(loose.x[-1], loose.v[-1]) / F.harmonic_energy(loose.x[0], loose.v[0])
    assert heating > 2
