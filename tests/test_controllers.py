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
    Gain,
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


class _Strict(Measurement):
    """A measurement that fails the test when the law reads a signal it does not measure."""

    __slots__ = ("_measures", "_values")

    def __init__(self, measures, q, v, a):
        self._measures = measures
        self._values = {"q": q, "v": v, "a": a}

    def _read(self, name):
        assert name in self._measures, f"the law read meas.{name}, which it does not measure"
        return self._values[name]

    q = property(lambda self: self._read("q"))  # type: ignore[assignment]
    v = property(lambda self: self._read("v"))  # type: ignore[assignment]
    a = property(lambda self: self._read("a"))  # type: ignore[assignment]


def _inputs(law: Controller, robot, rng):
    q, v, a = robot.random_state(rng)
    ref = tuple(x + 0.01 * rng.standard_normal(robot.n) for x in (q, v, a))
    theta0 = 0.5 * law.theta_star(robot) if law.adaptive else None
    z = law.initial_state(q, v, ref, theta0)
    z = z + 1e-3 * rng.standard_normal(z.shape)
    return z, _Strict(law.measures, q, v, a), ref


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
    z_copy, q_copy = z.copy(), meas._values["q"].copy()
    tau, zdot = law.calc(0.3, z, meas, ref)
    assert tau.shape == (robot.n,) and zdot.shape == (law.nz,)
    assert np.all(np.isfinite(tau)) and np.all(np.isfinite(zdot))
    # pure: inputs untouched, no state kept on the object, same output twice
    np.testing.assert_array_equal(z, z_copy)
    np.testing.assert_array_equal(meas._values["q"], q_copy)
    after = _snapshot(law)
    assert before.keys() == after.keys()
    for k in before:
        assert _same(before[k], after[k]), f"{law_id} changed self.{k} in calc()"
    tau2, zdot2 = law.calc(0.3, z, meas, ref)
    np.testing.assert_array_equal(tau, tau2)
    np.testing.assert_array_equal(zdot, zdot2)
    # (a law that reads a signal it does not measure fails in _Strict above)
    if "a" in law.measures:
        D = law.dtau_da(0.3, z, meas, ref)
        assert D.shape == (robot.n, robot.n)
    # a non-smooth law offers a boundary layer (sat instead of sgn)
    if not law.smooth:
        assert "boundary_layer" in law.gain_specs


def _jump(law, robot, eps, seed=0):
    """max |f(x + εd) − f(x − εd)| over 8 random directions d of (q, q̇, z), f = (τ, ż), at a
    point on every switching surface: q = r, q̇ = ṙ, the observers at x̂1 = q (e = S = x̃1 = 0)."""
    rng = np.random.default_rng(seed)
    q, v, a = robot.random_state(rng)
    ref = (q.copy(), v.copy(), a.copy())
    z = law.initial_state(q, v, ref, 0.5 * law.theta_star(robot) if law.adaptive else None)
    worst = 0.0
    for _ in range(8):
        dq, dv, dz = (rng.standard_normal(x.shape) for x in (q, v, z))
        f = []
        for s in (eps, -eps):
            meas = Measurement(q + s * dq, v + s * dv, a)
            f.append(np.concatenate(law.calc(0.3, z + s * dz, meas, ref)))
        worst = max(worst, float(np.abs(f[0] - f[1]).max()))
    return worst


#: laws still discontinuous with a boundary layer: the observer's v = −φΛ1s/‖Λ1s‖ (4.7, 4.21c)
#: takes a unit vector, which sat does not make continuous at Λ1s = 0
_UNIT_VECTOR_LAWS = {"canudas_adaptive", "observer_uncertainty", "observer_tracking"}


@pytest.mark.parametrize("law_id", LAWS)
def test_smooth_flag_says_whether_the_law_is_continuous(law_id, arms):
    """A law declared smooth is continuous (its jump shrinks with ε); a sgn law (smooth = False)
    jumps by O(1) across its switching surface with boundary_layer = 0, and a boundary layer
    makes it continuous (except the unit-vector laws)."""
    robot = arms["thesis_2dof_vertical"]
    cls = REGISTRY[law_id]
    layer = {"boundary_layer": 0.0} if "boundary_layer" in cls.gain_specs else {}
    law = make(law_id, robot, **layer)
    big, small = _jump(law, robot, 1e-8), _jump(law, robot, 1e-10)
    continuous = small < 0.05 * big
    assert continuous == cls.smooth, (law_id, big, small)
    if not cls.smooth:
        law = make(law_id, robot, boundary_layer=1e-3)
        big, small = _jump(law, robot, 1e-8), _jump(law, robot, 1e-10)
        assert (small < 0.05 * big) == (law_id not in _UNIT_VECTOR_LAWS), (law_id, big, small)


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
        if spec.kind in ("diag", "param"):
            size = make(law_id, robot).gains[name].shape[0]
            full = np.eye(size) + 0.1 * (np.ones((size, size)) - np.eye(size))  # symmetric, > 0
            with pytest.raises(GainError, match=f"'{name}'.*must be diagonal"):
                make(law_id, robot, **{name: full})
            # accepted as a scalar, its diagonal or a diagonal matrix; stored as the diagonal
            diagonal = np.linspace(1.0, 2.0, size)
            for given in (diagonal, np.diag(diagonal)):
                got = make(law_id, robot, **{name: given}).gains[name]
                assert got.shape == (size,) and not got.flags.writeable
                np.testing.assert_array_equal(got, diagonal)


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


class _WithMatrixGain(Controller):
    """τ = −K e − D ė with a full matrix K and a diagonal D (exercises every gain kind)."""

    id = "matrix_gain_probe"
    gain_specs = {
        "K": Gain("matrix", doc="full stiffness"),
        "D": Gain("diag", doc="damping"),
        "w": Gain("scalar", "nonnegative"),
        "any": Gain("diag", "any"),
    }

    @classmethod
    def default_gains(cls, robot):
        return {"K": 1.0, "D": 1.0, "w": 0.0, "any": 0.0}

    def calc(self, t, z, meas, ref):
        e = meas.q - ref[0]
        return -self.gains["K"] @ e - self.gains["D"] * (meas.v - ref[1]), np.zeros(0)


def test_matrix_gains_are_checked_and_stored_as_matrices(arms):
    robot = arms["thesis_2dof_vertical"]
    law = _WithMatrixGain(robot)
    np.testing.assert_array_equal(law.gains["K"], np.eye(2))
    np.testing.assert_array_equal(law.gains["D"], [1.0, 1.0])
    assert law.gains["w"] == 0.0 and isinstance(law.gains["w"], float)
    K = np.array([[2.0, 0.5], [0.5, 1.0]])
    law = _WithMatrixGain(robot, K=K, D=[3.0, 4.0])
    np.testing.assert_array_equal(law.gains["K"], K)
    np.testing.assert_array_equal(_WithMatrixGain(robot, K=[2.0, 3.0]).gains["K"], np.diag([2, 3]))
    K[0, 0] = 99.0  # the law keeps its own read-only copy
    assert law.gains["K"][0, 0] == 2.0 and not law.gains["K"].flags.writeable
    with pytest.raises(GainError, match=r"'K'.*symmetric"):
        _WithMatrixGain(robot, K=np.array([[1.0, 0.5], [0.0, 1.0]]))
    with pytest.raises(GainError, match=r"'K'.*positive definite.*eigenvalues"):
        _WithMatrixGain(robot, K=np.array([[1.0, 2.0], [2.0, 1.0]]))  # eigenvalues 3, −1
    with pytest.raises(GainError, match=r"'K'.*2×2"):
        _WithMatrixGain(robot, K=np.eye(3))
    with pytest.raises(GainError, match=r"'D'.*diagonal"):
        _WithMatrixGain(robot, D=np.array([[1.0, 0.1], [0.1, 1.0]]))
    with pytest.raises(GainError, match=r"'D'.*positive"):
        _WithMatrixGain(robot, D=np.diag([1.0, 0.0]))
    with pytest.raises(GainError, match=r"'w'.*>= 0"):
        _WithMatrixGain(robot, w=-1.0)
    np.testing.assert_array_equal(_WithMatrixGain(robot, any=[-1.0, 2.0]).gains["any"], [-1, 2])


# ------------------------------------------------------------------------------ user laws
def test_register_validates_the_class(arms):
    from thesis_ctl.controllers import register
    from thesis_ctl.errors import ConfigError

    class NoCalc(Controller):
        id = "no_calc"

    class NoId(_WithMatrixGain):
        id = ""

    class Taken(_WithMatrixGain):
        id = "berghuis"

    class Accel(_WithMatrixGain):
        id = "accel_without_dtau_da"
        measures = ("q", "v", "a")

    class BadMeasures(_WithMatrixGain):
        id = "bad_measures"
        measures = ("v",)

    class BadGain(_WithMatrixGain):
        id = "bad_gain"
        gain_specs = {"K": Gain("diagonal")}

    for cls, why in (
        (dict, "not a subclass"),
        (NoCalc, "does not implement calc"),
        (NoId, "set the class attribute id"),
        (Taken, "'berghuis' is taken by thesis_ctl.controllers.berghuis.Berghuis"),
        (Accel, "dtau_da"),
        (BadMeasures, "measures"),
        (BadGain, "gain 'K'"),
    ):
        with pytest.raises(ConfigError, match=why):
            register(cls)
    assert REGISTRY["berghuis"].__name__ == "Berghuis"
    try:
        assert register(_WithMatrixGain) is _WithMatrixGain
        assert register(_WithMatrixGain) is _WithMatrixGain  # the same class again: no-op
        assert get("matrix_gain_probe") is _WithMatrixGain
        assert "matrix_gain_probe" in available()
        assert isinstance(make("matrix_gain_probe", arms["ur5"]), _WithMatrixGain)

        class Other(_WithMatrixGain):
            pass

        with pytest.raises(ConfigError, match="taken"):
            register(Other)
        assert register(Other, replace=True) is Other and get("matrix_gain_probe") is Other
    finally:
        REGISTRY.pop("matrix_gain_probe", None)


def test_laws_of_an_installed_package_are_found_by_entry_point(monkeypatch, arms):
    from importlib import metadata

    import thesis_ctl.controllers as controllers

    ep = metadata.EntryPoint(
        name="matrix_gain_probe",
        value="tests.test_controllers:_WithMatrixGain",
        group=controllers.ENTRY_POINT_GROUP,
    )
    monkeypatch.setattr(
        metadata,
        "entry_points",
        lambda group=None: [ep] if group == controllers.ENTRY_POINT_GROUP else [],
    )
    monkeypatch.setattr(controllers, "_plugins_loaded", False)
    try:
        assert "matrix_gain_probe" not in REGISTRY
        assert "matrix_gain_probe" in available()
        assert get("matrix_gain_probe").__name__ == "_WithMatrixGain"
    finally:
        REGISTRY.pop("matrix_gain_probe", None)


def test_the_example_of_writing_a_law_runs(arms):
    """The code blocks of docs/writing-a-law.md, run as written: the PID + gravity law, 1 s on
    the vertical arm. τ and the integral state are checked against their own definitions."""
    import re
    from pathlib import Path

    doc = (Path(__file__).parents[1] / "docs" / "writing-a-law.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", doc, flags=re.S)
    assert len(blocks) == 2 and "@register" in blocks[0]
    ns: dict = {"__name__": "writing_a_law_example"}
    try:
        exec(compile(blocks[0], "docs/writing-a-law.md", "exec"), ns)
        assert get("pid_gravity_example") is ns["PIDGravity"]
        exec(compile(blocks[1], "docs/writing-a-law.md", "exec"), ns)
    finally:
        REGISTRY.pop("pid_gravity_example", None)
    res, law, arm = ns["result"], ns["law"], ns["arm"]
    assert not res.diverged and res.t[-1] == pytest.approx(1.0)
    assert np.abs(res.e).max() < 0.1 * np.abs(res.r).max()
    # ż = e: z(T) is the integral of e (trapezoid rule against RK4: agree to ~1e-7)
    z_int = np.trapezoid(res.e, res.t, axis=0)
    np.testing.assert_allclose(res.z[-1], z_int, atol=1e-6)
    K = law.gains
    for k in range(0, len(res.t), 97):
        tau = arm.g(res.q[k]) - K["Kp"] * res.e[k] - K["Ki"] * res.z[k] - K["Kd"] * res.ed[k]
        np.testing.assert_allclose(res.tau[k], tau, rtol=1e-12, atol=1e-9)
