"""Robot: dynamics, regressors (with armature), Slotine–Li, parameters, base parameters, payload.

Each identity is checked against an independent computation: Pinocchio's own RNEA/CRBA/Coriolis
(which include armature), finite differences, closed forms for a planar arm, Jacobian-based
point-mass dynamics.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from thesis_ctl.errors import ModelError
from thesis_ctl.robot import Robot, point_mass_parameters

from .conftest import planar_2r

N_STATES = 25


def _states(robot: Robot, rng, k=N_STATES):
    for _ in range(k):
        q, v, a = robot.random_state(rng)
        yield q, v, a, rng.standard_normal(robot.n)


def test_shapes_and_names(real_arm):
    r = real_arm
    assert r.n == r.nq == r.nv == len(r.joint_names)
    assert r.n in (6, 7)
    assert len(r.parameters()) == r.n_parameters == 11 * r.n == len(r.parameter_names)


def test_mass_matrix_symmetric_positive_definite_and_matches_rnea(real_arm, rng):
    r = real_arm
    for q, v, a, _ in _states(r, rng):
        M = r.M(q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        # independent route: RNEA columns at zero velocity, gravity removed
        cols = np.column_stack([r.rnea(q, np.zeros(r.n), e) - r.g(q) for e in np.eye(r.n)])
        np.testing.assert_allclose(M, cols, rtol=0, atol=1e-10 * np.abs(M).max())
        np.testing.assert_allclose(
            r.M(q) @ a + r.C(q, v) @ v + r.g(q),
            r.rnea(q, v, a),
            rtol=0,
            atol=1e-9 * (1 + np.abs(r.rnea(q, v, a)).max()),
        )
        np.testing.assert_allclose(r.nle(q, v), r.C(q, v) @ v + r.g(q), rtol=0, atol=1e-10)


def test_aba_inverts_rnea(real_arm, rng):
    r = real_arm
    for q, v, a, _ in _states(r, rng):
        tau = r.rnea(q, v, a)
        np.testing.assert_allclose(r.aba(q, v, tau), a, rtol=0, atol=1e-8)


def test_mdot_minus_2c_is_skew_symmetric_along_a_trajectory(real_arm, rng):
    """Property 4: Ṁ − 2C skew, with Ṁ from central differences of M along q(t) = q0 + t v."""
    r = real_arm
    h = 1e-6
    for q, v, _, _ in _states(r, rng, 10):
        Mdot = (r.M(q + h * v) - r.M(q - h * v)) / (2 * h)
        N = Mdot - 2 * r.C(q, v)
        scale = np.abs(Mdot).max() + np.abs(r.C(q, v)).max()
        assert np.abs(N + N.T).max() < 1e-6 * scale
        # and the energy identity vᵀ N v = 0 that it implies
        assert abs(v @ N @ v) < 1e-6 * scale * (v @ v)


def test_regressor_includes_armature(real_arm, rng):
    r = real_arm
    assert np.abs(r.model.armature).min() > 0
    pi = r.parameters()
    for q, v, a, _ in _states(r, rng):
        Y = r.regressor(q, v, a)
        tau = r.rnea(q, v, a)  # Pinocchio's RNEA includes armature·a
        np.testing.assert_allclose(Y @ pi, tau, rtol=0, atol=1e-9 * (1 + np.abs(tau).max()))
        # Pinocchio's own regressor misses exactly armature·a
        Yp = pin.computeJointTorqueRegressor(r.model, r.model.createData(), q, v, a)
        np.testing.assert_allclose(tau - Yp @ pi[: 10 * r.n], r.model.armature * a, atol=1e-9)


def test_slotine_li_regressor_is_exact(real_arm, rng):
    r = real_arm
    pi = r.parameters()
    for q, v, a_r, v_r in _states(r, rng):
        expected = r.M(q) @ a_r + r.C(q, v) @ v_r + r.g(q)
        Y = r.slotine_li_regressor(q, v, v_r, a_r)
        np.testing.assert_allclose(
            Y @ pi, expected, rtol=0, atol=1e-10 * (1 + np.abs(expected).max())
        )


def test_slotine_li_reduces_to_plain_regressor_when_reference_is_the_state(real_arm, rng):
    r = real_arm
    for q, v, a, _ in _states(r, rng, 5):
        np.testing.assert_allclose(
            r.slotine_li_regressor(q, v, v, a), r.regressor(q, v, a), rtol=0, atol=1e-9
        )


def test_naive_slotine_li_is_wrong(real_arm, rng):
    """The common mistake Y(q, v_r, a_r) gives C(q, v_r) v_r, not C(q, v) v_r."""
    r = real_arm
    pi = r.parameters()
    worst = 0.0
    for q, v, a_r, v_r in _states(r, rng, 10):
        expected = r.M(q) @ a_r + r.C(q, v) @ v_r + r.g(q)
        naive = r.regressor(q, v_r, a_r) @ pi
        # the naive form's error is exactly C(q, v_r) v_r − C(q, v) v_r
        np.testing.assert_allclose(naive - expected, (r.C(q, v_r) - r.C(q, v)) @ v_r, atol=1e-9)
        worst = max(worst, np.abs(naive - expected).max() / np.abs(expected).max())
    assert worst > 1e-3


def test_dCv_dv_is_twice_christoffel_C_and_matches_finite_differences(real_arm, rng):
    r = real_arm
    h = 1e-6
    for q, v, _, _ in _states(r, rng, 5):
        D = r.dCv_dv(q, v)
        fd = np.column_stack(
            [
                (r.C(q, v + h * e) @ (v + h * e) - r.C(q, v - h * e) @ (v - h * e)) / (2 * h)
                for e in np.eye(r.n)
            ]
        )
        np.testing.assert_allclose(D, fd, rtol=0, atol=1e-6 * (1 + np.abs(fd).max()))
        np.testing.assert_allclose(D, 2 * r.C(q, v), rtol=0, atol=1e-9 * (1 + np.abs(D).max()))


def test_with_parameters_is_a_separate_model(real_arm, rng):
    r = real_arm
    pi = r.parameters()
    same = r.with_parameters(pi)
    assert same.model is not r.model and same.data is not r.data
    half = r.with_parameters(0.5 * pi)
    for q, v, a, _ in _states(r, rng, 5):
        np.testing.assert_allclose(same.rnea(q, v, a), r.rnea(q, v, a), rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(
            half.rnea(q, v, a), 0.5 * r.rnea(q, v, a), rtol=1e-12, atol=1e-10
        )
    np.testing.assert_allclose(half.parameters(), 0.5 * pi, rtol=1e-12, atol=1e-14)
    # the original is untouched
    np.testing.assert_array_equal(r.parameters(), pi)


def test_with_parameters_zero_vector_is_a_zero_model(ur5, rng):
    zero = ur5.with_parameters(np.zeros(ur5.n_parameters))
    q, v, a = ur5.random_state(rng)
    np.testing.assert_array_equal(zero.rnea(q, v, a), np.zeros(ur5.n))


@pytest.mark.parametrize("bad", [np.zeros(3), np.full(66, np.nan)])
def test_with_parameters_rejects_bad_vectors(ur5, bad):
    with pytest.raises(ModelError):
        ur5.with_parameters(bad)


def test_with_parameters_rejects_zero_mass_with_first_moment(ur5):
    pi = np.zeros(ur5.n_parameters)
    pi[1] = 0.3  # m·cx of body 1 with m = 0
    with pytest.raises(ModelError, match="zero mass with non-zero first moment"):
        ur5.with_parameters(pi)


# ---------------------------------------------------------------- base parameters


@pytest.mark.parametrize(("vertical", "expected_rank"), [(False, 5), (True, 7)])
def test_base_parameter_count_of_a_planar_arm(vertical, expected_rank):
    """Closed-form count for a 2R planar arm with rotor inertias (independent of the QR):
    horizontal: ZZ1 (+ m2 l1² + Ia1), MX2, MY2, ZZ2, Ia2 → 5; vertical adds MX1 (+ m2 l1), MY1 → 7.
    """
    r = Robot.from_model(planar_2r(vertical, armature=(0.3, 0.2)), name="2r")
    bp = r.base_parameters()
    assert bp.rank == expected_rank


def test_base_parameters_reproduce_the_full_regressor(real_arm):
    r = real_arm
    bp = r.base_parameters()
    assert 0 < bp.rank < r.n_parameters
    beta = bp.beta(r.parameters())
    rng = np.random.default_rng(999)  # states never used to find the base
    for q, v, a, v_r in _states(r, rng, 20):
        Y = r.regressor(q, v, a)
        tau = Y @ r.parameters()
        np.testing.assert_allclose(
            bp.Y_base(Y) @ beta, tau, rtol=0, atol=1e-8 * (1 + np.abs(tau).max())
        )
        Ysl = r.slotine_li_regressor(q, v, v_r, a)
        np.testing.assert_allclose(
            bp.Y_base(Ysl) @ beta, Ysl @ r.parameters(), rtol=0, atol=1e-8 * (1 + np.abs(tau).max())
        )
    # base columns are linearly independent: full column rank on fresh samples
    from thesis_ctl.parameters import stacked_regressor

    W = bp.Y_base(stacked_regressor(r, 100, 4321))
    assert np.linalg.matrix_rank(W) == bp.rank


def test_base_parameters_are_cached_and_deterministic(ur5):
    a = ur5.base_parameters()
    assert ur5.base_parameters() is a
    from thesis_ctl.parameters import compute_base_parameters

    b = compute_base_parameters(ur5)
    np.testing.assert_array_equal(a.independent, b.independent)
    np.testing.assert_allclose(a.K, b.K, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- payload


def test_point_mass_parameters_match_pinocchio():
    p = np.array([0.1, -0.2, 0.3])
    np.testing.assert_allclose(
        point_mass_parameters(2.5, p),
        pin.Inertia(2.5, p, np.zeros((3, 3))).toDynamicParameters(),
        rtol=0,
        atol=1e-15,
    )


def _point_mass_torque(robot: Robot, frame: str, offset, mass, q, v, a):
    """Independent: τ = m Jᵀ (p̈ − g) with the point's Jacobian and classical acceleration."""
    model = robot.model
    data = model.createData()
    fid = robot.frame_id(frame)
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    oMf = data.oMf[fid]
    placement = pin.SE3(np.eye(3), np.asarray(offset, float))
    # add a temporary frame at the point to get its Jacobian and acceleration
    m2 = model.copy()
    f = model.frames[fid]
    pid = m2.addFrame(
        pin.Frame("pt", f.parentJoint, fid, f.placement * placement, pin.FrameType.OP_FRAME)
    )
    d2 = m2.createData()
    pin.forwardKinematics(m2, d2, q, v, a)
    pin.computeJointJacobians(m2, d2, q)
    pin.updateFramePlacements(m2, d2)
    J = pin.getFrameJacobian(m2, d2, pid, pin.LOCAL_WORLD_ALIGNED)[:3]
    acc = pin.getFrameClassicalAcceleration(m2, d2, pid, pin.LOCAL_WORLD_ALIGNED).linear
    assert oMf is not None
    return mass * J.T @ (acc - model.gravity.linear)


def test_with_payload_adds_point_mass_dynamics(real_arm, rng):
    r = real_arm
    frame = r.model.frames[-1].name
    offset = (0.02, -0.01, 0.05)
    heavy = r.with_payload(1.7, frame, offset)
    assert heavy.payload_mass(frame, offset) == 1.7 and r.payload_mass(frame, offset) == 0.0
    for q, v, a, _ in _states(r, rng, 8):
        extra = heavy.rnea(q, v, a) - r.rnea(q, v, a)
        np.testing.assert_allclose(
            extra, _point_mass_torque(r, frame, offset, 1.7, q, v, a), rtol=0, atol=1e-9
        )
    # replacing, not accumulating
    lighter = heavy.with_payload(0.5, frame, offset)
    q, v, a = r.random_state(rng)
    np.testing.assert_allclose(
        lighter.rnea(q, v, a) - r.rnea(q, v, a),
        _point_mass_torque(r, frame, offset, 0.5, q, v, a),
        atol=1e-9,
    )
    back = lighter.with_payload(0.0, frame, offset)
    np.testing.assert_allclose(back.parameters(), r.parameters(), atol=1e-12)


def test_with_payload_errors(ur5):
    with pytest.raises(ModelError, match="no frame named"):
        ur5.with_payload(1.0, "tool_0")
    with pytest.raises(ModelError, match=">= 0"):
        ur5.with_payload(-1.0, "tool0")
    with pytest.raises(ModelError, match="fixed to the base"):
        ur5.with_payload(1.0, "universe")


# ------------------------------------------------------------------ derivation and identity
def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b))
    return a == b


def _derivations(r: Robot):
    frame = r.model.frames[-1].name
    return {
        "copy": (r.copy(), set()),
        "with_parameters": (r.with_parameters(r.parameters()), {"physical"}),
        "with_payload": (r.with_payload(0.0, frame), {"point_masses"}),
    }


@pytest.mark.parametrize("name", ["panda", "thesis_3dof", "thesis_2dof_payload_exact"])
def test_every_derived_robot_keeps_every_attribute(name):
    """Attributes are enumerated from the object itself (vars), so a new one cannot be missed;
    only the fresh model/data and what the derivation is meant to change may differ."""
    from thesis_ctl import load_robot

    r = load_robot(name)
    r.physical = True  # with_parameters must reset it; the others keep it
    r._base_parameters = r.base_parameters(n_samples=30)
    attributes = set(vars(r))
    assert {"q_home", "urdf_xml", "locked_joints", "thesis_arm", "name"} <= attributes
    for how, (d, may_change) in _derivations(r).items():
        assert set(vars(d)) == attributes, how
        assert d.model is not r.model and d.data is not r.data, how
        for key in attributes - {"model", "data"} - may_change:
            assert _same(getattr(d, key), getattr(r, key)), (how, key)
            value = getattr(r, key)
            if isinstance(value, np.ndarray | dict | list) and len(value):
                assert getattr(d, key) is not value, (how, key)  # a copy, not shared
    assert _derivations(r)["with_parameters"][0].physical is False
    assert r.with_parameters(r.parameters(), name="estimate").name == "estimate"


def test_derived_robot_is_independent_of_the_original():
    from thesis_ctl import load_robot

    r = load_robot("panda")
    d = r.copy()
    d.q_home[0] += 1.0
    d.locked_joints["x"] = 1.0
    assert "x" not in r.locked_joints and r.q_home[0] != d.q_home[0]


def test_zero_payload_keeps_the_home_posture_and_the_reference():
    """The Panda case: a 0 kg payload must not move the default reference."""
    from thesis_ctl import load_robot
    from thesis_ctl.experiments import reference_for

    r = load_robot("panda")
    p = r.with_payload(0.0, "panda_link8")
    np.testing.assert_array_equal(p.q_home, r.q_home)
    for t in (0.0, 0.7):
        for x, y in zip(reference_for(p)(t), reference_for(r)(t), strict=True):
            np.testing.assert_array_equal(x, y)
    np.testing.assert_allclose(p.parameters(), r.parameters(), atol=1e-12)


def test_with_parameters_on_a_thesis_arm_keeps_printed_gains_and_hand_regressor():
    from thesis_ctl import load_robot
    from thesis_ctl.controllers import make
    from thesis_ctl.parameters import ThesisParameterization

    r = load_robot("thesis_3dof")
    est = r.with_parameters(r.parameters())
    assert est.thesis_arm == r.thesis_arm == "thesis_3dof" and est.name == r.name
    law = make("whitcomb", est)
    K1 = np.asarray(law.gains["K1"])  # a matrix today, a vector of the diagonal after "laws"
    np.testing.assert_array_equal(np.diag(K1) if K1.ndim == 2 else K1, [65.0, 50.0, 25.0])
    assert isinstance(law.param, ThesisParameterization)


def test_identity_is_the_field_not_the_name():
    """A robot merely *named* like a thesis arm is not one; a renamed thesis arm still is."""
    from thesis_ctl import load_robot
    from thesis_ctl.controllers import Controller, make
    from thesis_ctl.parameters import hand_regressor_for

    r = load_robot("thesis_3dof")
    impostor = Robot.from_model(r.model, name="thesis_3dof")
    assert impostor.thesis_arm is None and hand_regressor_for(impostor) is None
    whitcomb = type(make("whitcomb", r))
    assert issubclass(whitcomb, Controller)
    got, generic = whitcomb.default_gains(impostor), whitcomb.generic_gains(impostor)
    assert set(got) == set(generic)
    for key in got:
        np.testing.assert_array_equal(got[key], generic[key])
    assert not np.array_equal(got["K1"], whitcomb.default_gains(r)["K1"])
    renamed = r.with_parameters(r.parameters(), name="anything")
    assert hand_regressor_for(renamed) is not None
    assert load_robot("ur5").thesis_arm is None


def _imports_of(path) -> set[str]:
    """thesis_ctl modules imported anywhere in a file (function bodies included), except under
    ``if TYPE_CHECKING:`` (annotations only, never executed)."""
    import ast

    tree = ast.parse(path.read_text())
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            skip.update(id(n) for b in node.body for n in ast.walk(b))
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("thesis_ctl"):
                if node.module != "thesis_ctl":  # the root package is always imported first
                    out.add(node.module)
                out.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("thesis_ctl"))
    return out


def test_no_import_cycle_through_the_robot_modules():
    """robot, parameters, inertia, loading, validate and regressors sit in no import cycle,
    function-level imports included; inertia is a leaf; nothing calls Robot's privates."""
    from pathlib import Path

    import thesis_ctl

    root = Path(thesis_ctl.__file__).parent
    modules = {}
    for path in root.rglob("*.py"):
        parts = path.relative_to(root.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        modules[name] = path
    graph = {m: {i for i in _imports_of(p) if i in modules and i != m} for m, p in modules.items()}
    for m in list(graph):  # importing a.b runs the package a's __init__ first
        for i in list(graph[m]):
            pkg = i.rpartition(".")[0]
            if pkg in modules and pkg != "thesis_ctl" and pkg != m:
                graph[m].add(pkg)

    def reaches(a, b):
        seen, todo = set(), [a]
        while todo:
            x = todo.pop()
            for y in graph.get(x, ()):
                if y == b:
                    return True
                if y not in seen:
                    seen.add(y)
                    todo.append(y)
        return False

    mine = [
        "thesis_ctl.robot",
        "thesis_ctl.parameters",
        "thesis_ctl.inertia",
        "thesis_ctl.loading",
        "thesis_ctl.validate",
        "thesis_ctl.regressors",
        "thesis_ctl.regressors.thesis",
        "thesis_ctl.regressors.crosscheck",
    ]
    for m in mine:
        assert not reaches(m, m), f"{m} is in an import cycle"
    assert graph["thesis_ctl.inertia"] <= {"thesis_ctl.errors"}
    assert "robot._slotine_li" not in modules["thesis_ctl.parameters"].read_text()
    assert not hasattr(Robot, "_slotine_li")


# ------------------------------------------------------------------ friction columns
def _damped(r: Robot, rng) -> Robot:
    model = r.model.copy()
    model.damping = rng.uniform(0.1, 2.0, r.n)
    model.friction = rng.uniform(0.05, 1.0, r.n)
    return Robot.from_model(model, name=r.name)


def _friction_torque(r: Robot, v):
    """τ_f of the plant convention (interfaces #2), written out: B v + F_c sgn(v)."""
    return np.array(
        [r.model.damping[i] * v[i] + r.model.friction[i] * np.sign(v[i]) for i in range(r.n)]
    )


def test_urdf_dynamics_gives_damping_and_friction(tmp_path):
    from thesis_ctl import load_robot

    text = ARM_2.replace("<limit", '<dynamics damping="0.7" friction="0.3"/><limit', 1)
    p = tmp_path / "d.urdf"
    p.write_text(text)
    r = load_robot(p)
    np.testing.assert_array_equal(r.damping, [0.7, 0.0])
    np.testing.assert_array_equal(r.friction, [0.3, 0.0])
    for d in (r.copy(), r.with_parameters(r.parameters()), r.with_payload(1.0, "l2")):
        np.testing.assert_array_equal(d.damping, r.damping)
        np.testing.assert_array_equal(d.friction, r.friction)


ARM_2 = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/></joint>
</robot>
"""


def test_regressor_with_friction_reproduces_the_plant_torque(real_arm, rng):
    """Y(q, v, a) π_f = rnea(q, v, a) + B v + F_c sgn v, against Pinocchio's rnea and the
    friction formula written out; the Slotine–Li form equals it at v_r = v, a_r = a."""
    r = _damped(real_arm, rng)
    pi_f = r.parameters(friction=True)
    assert pi_f.shape == (13 * r.n,)
    for q, v, a, _ in _states(r, rng, 10):
        v[0] = 0.0  # sgn(0) = 0: a joint at rest has no Coulomb term in the columns
        tau = pin.rnea(r.model, r.model.createData(), q, v, a) + _friction_torque(r, v)
        np.testing.assert_allclose(
            r.regressor(q, v, a, friction=True) @ pi_f, tau, rtol=1e-10, atol=1e-9
        )
        np.testing.assert_allclose(
            r.slotine_li_regressor(q, v, v, a, friction=True) @ pi_f, tau, rtol=1e-10, atol=1e-9
        )


def test_slotine_li_friction_columns_are_taken_at_v_r(panda, rng):
    """Y_SL π_f = M a_r + C(q, v) v_r + g + B v_r + F_c sgn(v_r) (independent M, C, g)."""
    r = _damped(panda, rng)
    pi_f = r.parameters(friction=True)
    for q, v, a_r, v_r in _states(r, rng, 8):
        want = r.M(q) @ a_r + r.C(q, v) @ v_r + r.g(q) + _friction_torque(r, v_r)
        got = r.slotine_li_regressor(q, v, v_r, a_r, friction=True) @ pi_f
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-9)


def test_friction_keeps_the_passivity_inequality(rng):
    """The plant's friction minus the modelled one at v_r is dissipative along s = v − v_r:
    sᵀ[B s + F_c (sgn v − sgn v_r)] ≥ 0 (the argument of inertia.friction_columns)."""
    from thesis_ctl.inertia import friction_columns

    n = 4
    theta_f = np.concatenate([rng.uniform(0, 2, n), rng.uniform(0, 2, n)])
    for _ in range(2000):
        v, v_r = rng.standard_normal(n), rng.standard_normal(n)
        v[rng.random(n) < 0.2] = 0.0
        s = v - v_r
        gap = (friction_columns(v) - friction_columns(v_r)) @ theta_f
        assert s @ gap >= -1e-12


@pytest.mark.parametrize("spec", ["base+friction", "standard+friction", "auto+friction"])
def test_friction_parameterization(spec, panda, rng):
    from thesis_ctl.parameters import make_parameterization

    r = _damped(panda, rng)
    par = make_parameterization(r, spec)
    rigid = make_parameterization(r, spec.removesuffix("+friction"))
    assert par.kind == f"{rigid.kind}+friction" and par.p == rigid.p + 2 * r.n
    assert par.names[-1] == f"{r.joint_names[-1]}.friction" and len(par.names) == par.p
    theta = par.theta_star(r)
    np.testing.assert_array_equal(theta[rigid.p :], np.concatenate([r.damping, r.friction]))
    for q, v, a_r, v_r in _states(r, rng, 5):
        Y, known = par.regress(q, v, v_r, a_r)
        want = r.M(q) @ a_r + r.C(q, v) @ v_r + r.g(q) + _friction_torque(r, v_r)
        np.testing.assert_allclose(Y @ theta + known, want, rtol=1e-9, atol=1e-8)
        # the model matrices are the rigid part's: friction is not in M̂, Ĉ, ĝ
        np.testing.assert_allclose(par.gravity(q, theta), r.g(q), atol=1e-9)
        np.testing.assert_allclose(par.mass_times(q, a_r, theta), r.M(q) @ a_r, atol=1e-9)
        np.testing.assert_allclose(par.coriolis_matrix(q, v, theta), r.C(q, v), atol=1e-9)


@pytest.mark.parametrize("arm", ["ur5", "panda", "thesis_3dof"])
def test_mass_matrix_of_any_parameters_is_linear_and_matches_crba_and_the_regressor(arm):
    """inertia.mass_matrix_of / mass_form_gradient (the Jacobian form Σ JᵀIJ + diag(armature))
    against pin.crba at the arm's own π, and against the joint-torque regressor's
    [Y(q, 0, a) − Y(q, 0, 0)]π = M(q; π)a at random, non-physical π."""
    from thesis_ctl import load_robot
    from thesis_ctl.inertia import mass_form_gradient, mass_matrix_of
    from thesis_ctl.parameters import Parameterization, make_parameterization

    robot = load_robot(arm)
    rng = np.random.default_rng(5)
    z = np.zeros(robot.n)
    for _ in range(3):
        q = robot.random_state(rng)[0]
        np.testing.assert_allclose(
            mass_matrix_of(robot.model, robot.data, q, robot.parameters()), robot.M(q), atol=1e-12
        )
        pi = rng.standard_normal(robot.n_parameters)
        M = mass_matrix_of(robot.model, robot.data, q, pi)
        U = rng.standard_normal((robot.n, 2))
        Y0 = robot.regressor(q, z, z)
        for u in U.T:
            np.testing.assert_allclose(M @ u, (robot.regressor(q, z, u) - Y0) @ pi, atol=1e-11)
        C = mass_form_gradient(robot.model, robot.data, q, U)
        np.testing.assert_allclose(C @ pi, np.einsum("ik,ij,jk->k", U, M, U), atol=1e-11)
        for spec in ("base", "standard", "base+friction"):
            par = make_parameterization(robot, spec)
            th = rng.standard_normal(par.p)
            np.testing.assert_allclose(
                par.mass_matrix(q, th), Parameterization.mass_matrix(par, q, th), atol=1e-11
            )
            np.testing.assert_allclose(
                par.mass_form_gradient(q, U),
                Parameterization.mass_form_gradient(par, q, U),
                atol=1e-11,
            )
