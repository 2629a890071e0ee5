"""Conformance of every registered law with the Controller contract, and the registry itself."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from thesis_ctl import GainError, UnknownNameError, load_robot
from thesis_ctl.controllers import (
    PRINTED_GAINS,
    REGISTRY,
    Controller,
    Measurement,
    available,
    get,
    make,
    printed_gains,
)

LAWS = sorted(REGISTRY)


@pytest.fixture(scope="module")
def arms():
    return {
        "thesis_2dof_vertical": load_robot("thesis_2dof_vertical"),
        "thesis_3dof": load_robot("thesis_3dof"),
        "ur5": load_robot("ur5"),
    }


def _inputs(law: Controller, robot, rng):
    q, v, a = robot.random_state(rng)
    ref = tuple(x + 0.01 * rng.standard_normal(robot.n) for x in (q, v, a))
    theta0 = 0.5 * law.theta_star(robot) if law.adaptive else None
    z = law.initial_state(q, v, ref, theta0)
    z = z + 1e-3 * rng.standard_normal(z.shape)
    meas = Measurement(
        q,
        v if "v" in law.measures else None,
        a if "a" in law.measures else None,
    )
    return z, meas, ref


def _snapshot(obj):
    out = {}
    for k, v in vars(obj).items():
        if k == "robot":
            continue
        out[k] = copy.deepcopy(v) if isinstance(v, (np.ndarray, dict, list, float, int)) else v
    return out


def _same(a, b):
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a is b or a == b


def test_registry_lists_every_law_with_its_description():
    info = available()
    assert set(info) == set(REGISTRY)
    for law_id, d in info.items():
        assert d["id"] == law_id
        assert d["title"] and d["equations"]
        assert d["measures"] in ("q", "q,v", "q,v,a")


def test_unknown_law_names_the_closest_ones():
    with pytest.raises(UnknownNameError, match="berghuis"):
        get("berghuiss")
    with pytest.raises(KeyError):
        get("nope")


@pytest.mark.parametrize("law_id", LAWS)
@pytest.mark.parametrize("arm", ["thesis_2dof_vertical", "thesis_3dof", "ur5"])
def test_contract(law_id, arm, arms):
    robot = arms[arm]
    law = make(law_id, robot)
    cls = REGISTRY[law_id]
    assert law.id == law_id and isinstance(law, cls)
    # its own copy of the model, never the object it was given
    assert law.robot is not robot and law.robot.data is not robot.data
    # declared state
    blocks = law.state_blocks()
    assert sum(blocks.values()) == law.nz == len(law.state_labels)
    assert len(set(law.state_labels)) == law.nz
    if law.adaptive:
        assert "theta_hat" in blocks and blocks["theta_hat"] == law.p
        assert law.theta_star(robot).shape == (law.p,)
    rng = np.random.default_rng(0)
    z, meas, ref = _inputs(law, robot, rng)
    assert z.shape == (law.nz,)
    before = _snapshot(law)
    z_copy, q_copy = z.copy(), meas.q.copy()
    tau, zdot = law.calc(0.3, z, meas, ref)
    assert tau.shape == (robot.n,) and zdot.shape == (law.nz,)
    assert np.all(np.isfinite(tau)) and np.all(np.isfinite(zdot))
    # pure: inputs untouched, no state kept on the object, same output twice
    np.testing.assert_array_equal(z, z_copy)
    np.testing.assert_array_equal(meas.q, q_copy)
    after = _snapshot(law)
    assert before.keys() == after.keys()
    for k in before:
        assert _same(before[k], after[k]), f"{law_id} changed self.{k} in calc()"
    tau2, zdot2 = law.calc(0.3, z, meas, ref)
    np.testing.assert_array_equal(tau, tau2)
    np.testing.assert_array_equal(zdot, zdot2)
    # a q-only law works with meas.v = None (so it cannot have used a velocity)
    if law.measures == ("q",):
        assert meas.v is None
    if "a" in law.measures:
        D = law.dtau_da(0.3, z, meas, ref)
        assert D.shape == (robot.n, robot.n)
    # a sgn law declares itself non-smooth
    if not law.smooth:
        assert "boundary_layer" in law.gain_specs


@pytest.mark.parametrize("law_id", LAWS)
def test_gain_validation(law_id, arms):
    robot = arms["thesis_2dof_vertical"]
    cls = REGISTRY[law_id]
    with pytest.raises(GainError, match=f"{law_id}.*unknown gain"):
        make(law_id, robot, not_a_gain=1.0)
    for name, spec in cls.gain_specs.items():
        if spec.kind == "scalar":
            bad_shape = [1.0, 2.0]
        elif spec.kind == "param":
            bad_shape = np.ones(999)
        else:
            bad_shape = np.ones(robot.n + 1)
        with pytest.raises(GainError, match=f"{law_id}: gain '{name}'"):
            make(law_id, robot, **{name: bad_shape})
        if spec.sign == "positive":
            with pytest.raises(GainError, match="positive"):
                make(law_id, robot, **{name: -1.0})
        with pytest.raises(GainError, match="finite"):
            make(law_id, robot, **{name: np.nan})
        if spec.kind == "matrix":
            with pytest.raises(GainError, match="symmetric"):
                make(law_id, robot, **{name: np.array([[1.0, 0.5], [0.0, 1.0]])})


def test_default_gains_are_the_printed_ones_on_the_thesis_arm(arms):
    law = make("whitcomb", arms["thesis_3dof"])
    np.testing.assert_array_equal(law.gains["K1"], [65.0, 50.0, 25.0])
    np.testing.assert_array_equal(law.gains["K2"], [9.0, 8.0, 5.0])
    assert law.gains["eps0"] == 0.001
    law = make("canudas_nonlinear", arms["thesis_2dof_vertical"])
    np.testing.assert_array_equal(law.gains["Q"], [35.0, 25.0])


def test_every_printed_gain_is_the_default_on_its_arm_and_its_exact_variant():
    from thesis_ctl.loading import bundled_robots

    bundled = bundled_robots()
    assert {arm for _, arm in PRINTED_GAINS} == {
        "thesis_3dof",
        "thesis_2dof_payload",
        "thesis_2dof_vertical",
    }
    for (law_id, arm), printed in PRINTED_GAINS.items():
        assert law_id in REGISTRY, law_id
        for name in (arm, arm + "_exact"):
            if name not in bundled:
                continue
            law = make(law_id, load_robot(name))
            assert set(printed) <= set(law.gain_specs), (law_id, arm)
            for gain, value in printed.items():
                got = law.gains[gain]
                if isinstance(got, np.ndarray):
                    np.testing.assert_array_equal(got, np.broadcast_to(value, got.shape))
                else:
                    assert got == value, (law_id, name, gain)


def test_printed_gains_lookup():
    assert printed_gains("whitcomb", "thesis_3dof")["K1"] == [65.0, 50.0, 25.0]
    assert printed_gains("whitcomb", "thesis_3dof_exact") == printed_gains(
        "whitcomb", "thesis_3dof"
    )
    assert (
        printed_gains("whitcomb", None) == {} and printed_gains("pd_gravity", "thesis_3dof") == {}
    )
    # a copy: changing it does not change the table
    printed_gains("whitcomb", "thesis_3dof")["eps0"] = 99.0
    assert PRINTED_GAINS[("whitcomb", "thesis_3dof")]["eps0"] == 0.001
    # a variant shares its parent's gains (accel_printed uses accel's)
    law = make("accel_printed", load_robot("thesis_3dof"))
    np.testing.assert_array_equal(law.gains["K3"], [0.001, 0.06, 0.001])
