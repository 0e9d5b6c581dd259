import numpy as np
import pytest

import fpulib as F
from fpulib.simulate import simulate_mode_energies


def test_result_fields_and_sampling():
    res = F.simulate(F.eq1_homogeneous(8), 100.0, 7.0)
    np.testing.assert_allclose(res.t, np.arange(15) * 7.0)
    assert res.x.shape == res.v.shape == (15, 8)
    assert res.success and res.status == 0 and res.t_stop == 98.0
    assert np.array_equal(res.x[0], F.eq3_4_initial_state(8)[0])
    assert res.options["dt"] <= 0.5 and 7.0 / res.options["dt"] == pytest.approx(round(7.0 / res.options["dt"]))


def test_on_the_fly_mode_energies_equal_the_projection_of_the_states():
    chain = F.tolerant_chain(12, 0.25, 5.0, terms="nonlinear", coupling="symmetric", seed=2)
    full = F.simulate(chain, 300.0, 3.0)
    fly = simulate_mode_energies(chain, 300.0, 3.0, 5)
    np.testing.assert_allclose(fly.energies, F.mode_energies(full.x, full.v)[:, :5], rtol=1e-12, atol=1e-16)
    assert fly.reference == pytest.approx(F.mode_energies(full.x[0], full.v[0]).sum())


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"t_end": -1.0}, "t_end"),
        ({"t_end": float("nan")}, "t_end"),
        ({"sample_every": 0.0}, "sample_every"),
        ({"sample_every": 200.0}, "sample_every"),
        ({"method": "rk4"}, "method"),
        ({"dt": 0.0}, "dt"),
        ({"dt": 3.0}, "dt"),
        ({"method": "RK45", "rtol": 0.0}, "rtol"),
        ({"method": "LSODA", "atol": -1.0}, "atol"),
    ],
)
def test_bad_simulation_input_is_refused(kwargs, word):
    args = {"t_end": 100.0, "sample_every": 10.0, **kwargs}
    t_end, every = args.pop("t_end"), args.pop("sample_every")
    with pytest.raises(ValueError, match=word):
        F.simulate(F.eq1_homogeneous(8), t_end, every, **args)


def test_simulate_refuses_something_that_is_not_a_chain():
    with pytest.raises(TypeError, match="chain"):
        F.simulate("chain", 10.0, 1.0)
