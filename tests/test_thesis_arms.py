"""The thesis's three arms as URDF files against the printed closed forms (eqs. 5.2–5.6).

The closed forms below are transcribed from the thesis text, independently of the URDF files
and of ``thesis_ctl.regressors``. Pinocchio's M(q) (CRBA, armature included), C(q, v)
(``computeCoriolisMatrix``, Christoffel form) and g(q) must equal them to 1e-9 at random states,
except the documented deviations of the physical 2-DOF variants (urdf/README.md,
thesis-errata A), which are asserted at their stated size. The arms are loaded with the
project's ``load_robot``; its armature is checked against an independent reading of the
transmissions, and its M against Pinocchio's own URDF parser.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

try:
    from thesis_ctl import load_robot
except ImportError:  # not re-exported at the top level (yet)
    from thesis_ctl.loading import load_robot

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"
DRAKE = "{http://drake.mit.edu}"
TOL = 1e-9
N_STATES = 120
G = 9.81  # the g we read Table I's A9, A10 and eq. 5.6's "g" with; Pinocchio's default

ARMS = (
    "thesis_3dof",
    "thesis_2dof_payload",
    "thesis_2dof_payload_exact",
    "thesis_2dof_vertical",
    "thesis_2dof_vertical_exact",
)

# ----------------------------------------------------------------------------- printed models
#: Table I (A1 … A10).
A = (23.380, 9.2063, 2.4515, 5.4000, 82.3990, 2.6274, 2.7000, 25.779, 189.170, 52.928)


def M_53(q):
    """Eq. 5.2 with Table I. Accepts complex q (complex-step derivatives)."""
    A1, A2, A3, A4, A5, A6, A7, A8, _, _ = A
    q2, q3 = q[1], q[2]
    m11 = A1 + A2 * np.sin(q2) ** 2 + A3 * np.sin(q2 + q3) ** 2
    m11 = m11 + A4 * np.sin(q2) * np.sin(q2 + q3)
    m23 = A6 + A7 * np.cos(q3)
    return np.array([[m11, 0, 0], [0, A5 + A4 * np.cos(q3), m23], [0, m23, A8]])


def C_53(q, v):
    """Eq. 5.3 as printed (it is the Christoffel matrix of eq. 5.2: checked below)."""
    _, A2, A3, A4, _, _, A7, _, _, _ = A
    q2, q3 = q[1], q[2]
    d1, d2, d3 = v
    S2, S23, S223 = np.sin(2 * q2), np.sin(2 * (q2 + q3)), np.sin(q3 + 2 * q2)
    X = np.sin(q2) * np.cos(q2 + q3)
    c11 = 0.5 * (A2 * S2 * d2 + A3 * S23 * (d2 + d3) + A4 * (X * d3 + S223 * d2))
    c12 = 0.5 * (A2 * S2 * d1 + A3 * S23 * d1 + A4 * S223 * d1)
    c13 = 0.5 * (A3 * S23 * d1 + A4 * X * d1)
    s3 = np.sin(q3)
    return np.array(
        [
            [c11, c12, c13],
            [-c12, -0.5 * A4 * s3 * d3, -0.5 * A4 * s3 * d2 - A7 * s3 * d3],
            [-c13, 0.5 * A4 * s3 * d2, 0.0],
        ]
    )


def g_54(q):
    """Eq. 5.4 with Table I."""
    A9, A10 = A[8], A[9]
    q2, q3 = q[1], q[2]
    return np.array([0.0, -A9 * np.sin(q2) - A10 * np.sin(q2 + q3), -A10 * np.sin(q2 + q3)])


def M_55(q, mp):
    """Eq. 5.5's M with payload mp."""
    c = np.cos(q[1])
    base = np.array([[8.77 + 1.02 * c, 0.76 + 0.51 * c], [0.76 + 0.51 * c, 0.62 + 0 * c]])
    return base + mp * np.array([[2 + 2 * c, 1 + c], [1 + c, 1 + 0 * c]])


def C_55(q, v, mp):
    """Eq. 5.5's C as printed."""
    s = np.sin(q[1])
    d1, d2 = v
    unit = np.array([[-s * d2, -s * (d1 + d2)], [s * d1, 0.0]])
    return 0.51 * unit + mp * unit


def M_56(q):
    """Eq. 5.6's M."""
    c = np.cos(q[1])
    return np.array([[9.77 + 2.02 * c, 1.26 + 1.01 * c], [1.26 + 1.01 * c, 1.12 + 0 * c]])


def C_56(q, v):
    """Eq. 5.6's C as printed."""
    s = np.sin(q[1])
    d1, d2 = v
    return np.array([[-1.01 * s * d2, -1.01 * s * (d1 + d2)], [1.01 * s * d1, 0.0]])


def g_56(q, g=G):
    """Eq. 5.6's g(q) = g [8.11 sin q1 + 1.13 sin(q1+q2), 1.13 sin(q1+q2)]."""
    s12 = np.sin(q[0] + q[1])
    return g * np.array([8.11 * np.sin(q[0]) + 1.13 * s12, 1.13 * s12])


def christoffel(M, q, v):
    """Christoffel C(q, v) of a callable M(q), by complex-step derivatives (exact to rounding).

    C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) v_k.
    """
    n, h = len(q), 1e-30
    dM = np.array([np.imag(M(q + 1j * h * np.eye(n)[k])) / h for k in range(n)])  # dM[k]=∂M/∂q_k
    # dM[k, i, j] = ∂M_ij/∂q_k
    return 0.5 * (
        np.einsum("kij,k->ij", dM, v)
        + np.einsum("jik,k->ij", dM, v)
        - np.einsum("ijk,k->ij", dM, v)
    )


#: (printed M, printed C, printed g) per arm; mp = 0.5 is the payload arm's default.
MP_DEFAULT = 0.5


def printed(name: str, mp: float = MP_DEFAULT):
    """Closed forms (M(q), C(q, v), g(q)) of the printed model of URDF ``name``."""
    if name == "thesis_3dof":
        return M_53, C_53, g_54
    if name.startswith("thesis_2dof_payload"):
        return (lambda q: M_55(q, mp)), (lambda q, v: C_55(q, v, mp)), (lambda q: np.zeros(2))
    return M_56, C_56, g_56


#: Documented deviation M_urdf − M_printed (constant, urdf/README.md): the physical 2-DOF
#: variants move the constant parts of M12 by −0.14/3 and of M22 by +0.28/3 (the Frobenius-
#: closest M with non-negative armature on joint 2); everything else is exact.
DEV_2DOF = np.array([[0.0, -0.14 / 3], [-0.14 / 3, 0.28 / 3]])


def deviation(name: str) -> np.ndarray:
    n = 3 if name == "thesis_3dof" else 2
    if name in ("thesis_2dof_payload", "thesis_2dof_vertical"):
        return DEV_2DOF
    return np.zeros((n, n))


# ----------------------------------------------------------------------------- loading
def urdf_text(name: str, mp: float | None = None) -> str:
    """The URDF of ``name``; with ``mp``, the payload link's mass replaced by mp."""
    text = (URDF_DIR / f"{name}.urdf").read_text()
    if mp is None:
        return text
    root = ET.fromstring(text)
    (link,) = [lk for lk in root.findall("link") if lk.get("name") == "payload"]
    link.find("inertial/mass").set("value", repr(float(mp)))
    return ET.tostring(root, encoding="unicode")


def armature_of(text: str, model: pin.Model) -> np.ndarray:
    """The project's armature convention, read independently: rotor_inertia · gear_ratio²."""
    arm = np.zeros(model.nv)
    for tr in ET.fromstring(text).findall("transmission"):
        joint = tr.find("joint").get("name")
        act = tr.find("actuator")
        rotor = float(act.find(f"{DRAKE}rotor_inertia").get("value"))
        ratio = float(act.find(f"{DRAKE}gear_ratio").get("value"))
        arm[model.joints[model.getJointId(joint)].idx_v] = rotor * ratio**2
    return arm


def build(name: str, mp: float | None = None) -> pin.Model:
    """Pinocchio's own parse of ``urdf/<name>.urdf`` plus the armature of its transmissions
    (independent of the project's loader; used to cross-check it)."""
    text = urdf_text(name, mp)
    model = pin.buildModelFromXML(text)
    model.armature = armature_of(text, model)
    return model


@functools.cache
def robot(name: str, mp: float | None = None):
    """The project's Robot of a bundled arm (payload set through ``Robot.with_payload``)."""
    r = load_robot(name)
    return r if mp is None else r.with_payload(mp, "payload")


def dynamics(r, q, v):
    """(M, C, g) of a Robot (Pinocchio CRBA, computeCoriolisMatrix, generalized gravity)."""
    return r.M(q), r.C(q, v), r.g(q)


def states(r, n: int = N_STATES, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(r.lower, r.upper), 2.0 * rng.standard_normal(r.n)


# ----------------------------------------------------------------------------- tests
@pytest.mark.parametrize("name", ARMS)
def test_model_structure(name):
    model = robot(name).model
    n = 3 if name == "thesis_3dof" else 2
    assert model.nq == model.nv == n
    assert np.allclose(model.gravity.linear, [0.0, 0.0, -G])
    assert list(model.names)[1:] == [f"joint{i}" for i in range(1, n + 1)]


@pytest.mark.parametrize("name", ARMS)
def test_links_physically_consistent(name):
    """Mass > 0, inertia about the com PSD with triangle inequalities, for every URDF link."""
    root = ET.fromstring(urdf_text(name))
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            assert link.get("name") == "base_link"
            continue
        m = float(inertial.find("mass").get("value"))
        el = inertial.find("inertia")
        i = {k: float(el.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        Ic = np.array(
            [
                [i["ixx"], i["ixy"], i["ixz"]],
                [i["ixy"], i["iyy"], i["iyz"]],
                [i["ixz"], i["iyz"], i["izz"]],
            ]
        )
        assert m > 0, link.get("name")
        ev = np.linalg.eigvalsh(Ic)
        assert ev.min() >= -1e-15, link.get("name")
        assert ev[0] + ev[1] >= ev[2] - 1e-15, link.get("name")  # triangle inequality
        Y = pin.Inertia(m, np.zeros(3), Ic)
        assert np.linalg.eigvalsh(pin.PseudoInertia.FromInertia(Y).toMatrix()).min() >= -1e-12


@pytest.mark.parametrize("name", ARMS)
def test_armature(name):
    """The loader's armature is rotor_inertia · gear_ratio² of the transmissions (read here
    independently); only the *_exact variants are negative (−0.14 on joint 2, which makes
    M22 − const(M12) = −0.14 as printed)."""
    r = robot(name)
    arm = np.asarray(r.model.armature)
    text = urdf_text(name)
    assert len(ET.fromstring(text).findall("transmission")) == r.n
    np.testing.assert_array_equal(arm, armature_of(text, r.model))
    if name.endswith("_exact"):
        assert arm[1] == pytest.approx(-0.14, abs=1e-15)
        assert arm[0] > 0
    else:
        assert np.all(arm >= 0)
    if name == "thesis_3dof":
        # joint 3 needs A8 − A6; joints 1 and 2 carry some too (urdf/README.md)
        assert arm[2] == pytest.approx(A[7] - A[5], abs=1e-12)
        assert arm.min() > 20


@pytest.mark.parametrize("name", ARMS)
def test_loader_agrees_with_pinocchio_parser(name):
    """load_robot's model has the M of Pinocchio's own URDF parser plus the armature."""
    r, model = robot(name), build(name)
    data = model.createData()
    for q, _ in states(r, 10, seed=9):
        M = pin.crba(model, data, q)
        np.testing.assert_allclose(r.M(q), np.triu(M) + np.triu(M, 1).T, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ARMS)
def test_M_C_g_equal_printed_closed_forms(name):
    r = robot(name)
    Mp, Cp, gp = printed(name)
    dev = deviation(name)
    for q, v in states(r):
        M, C, g = dynamics(r, q, v)
        np.testing.assert_allclose(M - Mp(q), dev, rtol=0, atol=TOL)
        np.testing.assert_allclose(C, Cp(q, v), rtol=0, atol=TOL)
        np.testing.assert_allclose(g, gp(q), rtol=0, atol=TOL)


@pytest.mark.parametrize("name", ["thesis_2dof_payload", "thesis_2dof_vertical"])
def test_physical_variant_deviation_is_stated_size(name):
    """The only departures: const(M12) −0.046667, M22 +0.093333 (M11 exact)."""
    r = robot(name)
    Mp = printed(name)[0]
    for q, v in states(r, 20):
        D = dynamics(r, q, v)[0] - Mp(q)
        assert D[0, 0] == pytest.approx(0.0, abs=TOL)
        assert D[0, 1] == pytest.approx(-0.14 / 3, abs=TOL)
        assert D[1, 0] == pytest.approx(-0.14 / 3, abs=TOL)
        assert D[1, 1] == pytest.approx(+0.28 / 3, abs=TOL)
    # the Frobenius-closest M with armature(joint 2) ≥ 0 sits on the boundary armature = 0
    assert r.model.armature[1] == pytest.approx(0.0, abs=1e-15)
    assert np.linalg.norm(DEV_2DOF) == pytest.approx(0.14 * math.sqrt(2 / 3), abs=1e-15)


@pytest.mark.parametrize("mp", [0.0, 0.25, 2.0, 7.5])
@pytest.mark.parametrize("name", ["thesis_2dof_payload", "thesis_2dof_payload_exact"])
def test_payload_mass_enters_as_eq_5_5(name, mp):
    """Setting the payload (Robot.with_payload, or the payload link's mass in the URDF)
    reproduces 5.5's mp terms for any mp."""
    r = robot(name, mp)
    assert r.payload_mass("payload") == mp
    Mp, Cp, _ = printed(name, mp=mp)
    edited = build(name, mp=mp)
    data = edited.createData()
    for q, v in states(r, 30, seed=3):
        M, C, g = dynamics(r, q, v)
        np.testing.assert_allclose(M - Mp(q), deviation(name), rtol=0, atol=TOL)
        np.testing.assert_allclose(C, Cp(q, v), rtol=0, atol=TOL)
        np.testing.assert_allclose(g, 0.0, rtol=0, atol=TOL)
        Me = pin.crba(edited, data, q)
        np.testing.assert_allclose(np.triu(Me) + np.triu(Me, 1).T, M, rtol=0, atol=TOL)


@pytest.mark.parametrize("name", ["thesis_3dof", "thesis_2dof_payload", "thesis_2dof_vertical"])
def test_printed_C_is_christoffel_of_printed_M(name):
    """Eqs. 5.3, 5.5 and 5.6 print the Christoffel C of their M: no entry is wrong."""
    Mp, Cp, _ = printed(name)
    for q, v in states(robot(name), 50, seed=1):
        np.testing.assert_allclose(christoffel(Mp, q, v), Cp(q, v), rtol=0, atol=TOL)
        # and Ṁ − 2C is skew (Property 4), Ṁ by complex step along v
        Mdot = np.imag(Mp(q + 1e-30j * v)) / 1e-30
        N = Mdot - 2.0 * Cp(q, v)
        np.testing.assert_allclose(N, -N.T, rtol=0, atol=TOL)


def test_vertical_arm_geometry_reconciles_1_13_and_1_01():
    """l1 = 1.01/1.13 makes 5.6's C coefficient (m2 l1 lc2) and g2 coefficient (m2 lc2) both
    exact; g1's 8.11 and M11's 9.77 are then met by link 1 and joint 1's armature."""
    model = robot("thesis_2dof_vertical").model
    l1 = -model.jointPlacements[2].translation[2]
    assert l1 == pytest.approx(1.01 / 1.13, abs=1e-15)
    m2c2 = -model.inertias[2].toDynamicParameters()[3]
    assert m2c2 == pytest.approx(1.13, abs=1e-12)
    assert l1 * m2c2 == pytest.approx(1.01, abs=1e-12)
    assert model.armature[0] > 0


# ----------------------------------------------------------------------------- limits
def _signals():
    """The thesis's test signals (5.7–5.10) per arm, sampled: arm → (t, r(t)) arrays."""
    t = np.linspace(0.0, 10.0, 20001)
    w = 2 * np.pi
    cos_abc = np.stack(
        [
            np.pi / 2 - 0.45 * np.cos(w * t),
            np.pi / 1.6 - 0.5 * np.cos(w * t),
            np.pi / 2 - 0.2 * np.cos(w * t),
        ]
    )
    e = 1 - (1 + 3 * t) * np.exp(-3 * t)
    exp_def = np.stack([np.pi / 2 * e, np.pi / 3 * e, np.pi / 2 * e])

    def G_(tt):
        if tt <= 0.4:
            return -1.3454742 + 0.1027998 * math.cos(1.3156 * math.pi * tt)
        if tt <= 1.5:
            x = 2 * math.pi / 1.1 * (tt - 0.4)
            return -1.3538518 + 1.633539 / (2 * math.pi) * (x - math.sin(x))
        return 0.2794272

    def H_(tt):
        if tt <= 1.5:
            return 1.0192722 + 0.7703882 / 2 * (
                1 - math.sin(3 * math.pi / 2 + math.pi / 0.75 * (tt - 0.75))
            )
        return 1.0192722

    gh = np.array([[G_(x) for x in t], [H_(x) for x in t]])
    ij = np.stack([0.1 * np.cos(3 * np.pi / 10 * t), 0.3 * np.cos(7 * np.pi / 10 * t)])
    return t, {"thesis_3dof": [cos_abc, exp_def], "payload": [gh], "vertical": [ij]}


@pytest.mark.parametrize("name", ARMS)
def test_limits_contain_thesis_trajectories(name):
    """Position limits hold every test signal with ≥ 0.6 rad to spare; velocity limits are
    ≥ 5× the fastest reference velocity."""
    arm = robot(name)
    t, sig = _signals()
    key = "thesis_3dof" if name == "thesis_3dof" else name.split("_")[2]
    for ref in sig[key]:
        assert np.all(ref.min(axis=1) >= arm.lower + 0.6)
        assert np.all(ref.max(axis=1) <= arm.upper - 0.6)
        rdot = np.abs(np.diff(ref, axis=1)).max(axis=1) / (t[1] - t[0])
        assert np.all(arm.velocity_limit >= 5 * rdot)
    assert np.all(np.isfinite(arm.effort_limit)) and np.all(arm.effort_limit > 0)
