"""The friction feedforward every law adds from its model's URDF friction (Controller, errata G1):
τ = τ_law + B̂ṙ + F̂_c sgn(ṙ), when the model has friction and the law does not estimate it."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from thesis_ctl import simulate
from thesis_ctl.controllers import REGISTRY, make
from thesis_ctl.controllers.base import Measurement
from thesis_ctl.errors import ConfigError
from thesis_ctl.loading import load_robot
from thesis_ctl.trajectories import quintic


@pytest.fixture(scope="module")
def z1():
    return load_robot("z1")


def _inputs(robot, rng):
    q, v, _ = robot.random_state(rng)
    rd = rng.normal(size=robot.n)
    rd[0] = 0.0  # sgn(0) = 0: no Coulomb term on a joint at rest in the reference
    ref = (q + 0.01, rd, rng.normal(size=robot.n))
    return q, v, ref


@pytest.mark.parametrize("law_id", sorted(REGISTRY))
def test_feedforward_is_the_models_friction_at_the_reference_velocity(law_id, z1, rng):
    on = make(law_id, z1.copy())
    off = make(law_id, z1.copy(), friction_compensation="off")
    assert on.friction_feedforward is not None and off.friction_feedforward is None
    q, v, ref = _inputs(z1, rng)
    a = rng.normal(size=z1.n) if "a" in on.measures else None
    meas = Measurement(q, v if "v" in on.measures else None, a)
    z = on.initial_state(q, v, ref, None if not on.adaptive else np.zeros(on.p))
    tau_on, zd_on = on.calc(0.0, z, meas, ref)
    tau_off, zd_off = off.calc(0.0, z, meas, ref)
    rd = ref[1]
    # independent: the URDF's <dynamics> values, read by the loader, at ṙ
    expected = z1.damping * rd + z1.friction * np.sign(rd)
    np.testing.assert_allclose(tau_on - tau_off, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(zd_on, zd_off)  # the law's own state is untouched


def test_no_feedforward_without_friction_or_when_the_law_estimates_it(z1):
    ur5 = load_robot("ur5")  # no <dynamics> in its URDF
    assert make("computed_torque", ur5.copy()).friction_feedforward is None
    with pytest.raises(ConfigError, match="no joint damping or friction"):
        make("computed_torque", ur5.copy(), friction_compensation="on")
    est = make("whitcomb", z1.copy(), parameterization="base+friction")
    assert est.friction_feedforward is None
    with pytest.raises(ConfigError, match="already estimates"):
        make("whitcomb", z1.copy(), parameterization="base+friction", friction_compensation="on")
    with pytest.raises(ConfigError, match="friction_compensation must be one of"):
        make("computed_torque", z1.copy(), friction_compensation="yes")


def test_a_law_with_feedforward_pickles_and_keeps_it(z1, rng):
    law = make("berghuis", z1.copy())
    back = pickle.loads(pickle.dumps(law))
    q, v, ref = _inputs(z1, rng)
    z = np.zeros(law.nz)
    a = law.calc(0.0, z, Measurement(q, v), ref)[0]
    b = back.calc(0.0, z, Measurement(q, v), ref)[0]
    np.testing.assert_array_equal(a, b)
    assert back.friction_feedforward is not None and back.friction_feedforward.law is back


def test_an_ideal_plant_with_a_feedforward_law_warns(z1):
    ref = quintic(z1.q_home, z1.q_home + 0.1, 0.05)
    with pytest.warns(UserWarning, match="friction_compensation='off'"):
        simulate(z1, make("computed_torque", z1.copy()), ref, duration=0.01, friction=False)
