"""Hand-written regressors of the thesis's three simulated arms (eqs. 5.11–5.16, re-derived).

The printed regressors 5.11–5.16 are garbled (wrong signs, swapped indices, missing terms); the
ones here are derived again from the printed models 5.2–5.6, and ``docs/thesis-errata.md``
(sections A and B) lists every printed entry that differs. Each class offers

* ``Y(q, v, a)`` with ``Y θ = M(q) a + C(q, v) v + g(q)``,
* ``Y_slotine_li(q, v, v_r, a_r)`` with ``Y θ = M(q) a_r + C(q, v) v_r + g(q)``, where C is the
  Christoffel matrix of the printed M (eqs. 5.3, 5.5 and 5.6 print exactly that C),
* ``theta_printed()``: θ from the printed numbers (Table I; eq. 5.5 with the default mp; eq. 5.6),
* ``theta_from_robot(robot)``: θ from a Robot's (or ``pin.Model``'s) link parameters and
  armature by the closed-form expressions of ``urdf/README.md`` (no fit),
* ``pinocchio_parameter_mask(robot)``: the entries of Pinocchio's π (10 per body, then the
  armatures) that the derivation allows to be non-zero.

All arithmetic is scalar ``math`` on a preallocated array: cheap enough for a simulator loop.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from thesis_ctl.errors import ModelError

__all__ = [
    "THESIS_ARMS",
    "ThreeDofRegressor",
    "TwoDofPayloadRegressor",
    "TwoDofVerticalRegressor",
    "hand_regressor_for_robot",
]

#: Pinocchio's ``Inertia.toDynamicParameters`` order (inertia about the joint-frame origin).
_M, _MCX, _MCY, _MCZ, _IXX, _IXY, _IYY, _IXZ, _IYZ, _IZZ = range(10)


# ---------------------------------------------------------------------- model access helpers
def _model(robot: Any) -> pin.Model:
    model = getattr(robot, "model", robot)
    if not isinstance(model, pin.Model):
        raise TypeError(f"expected a thesis_ctl Robot or a pinocchio.Model, got {type(robot)!r}")
    return model


def _source(robot: Any) -> str:
    return str(getattr(robot, "source", getattr(robot, "name", "<pin.Model>")))


def _check_structure(
    model: pin.Model,
    src: str,
    arm: str,
    joint_types: tuple[str, ...],
    zero_placement: tuple[tuple[int, int], ...],
    zero_params: tuple[tuple[int, int], ...],
) -> list[np.ndarray]:
    """Check the modelling assumptions of a hand derivation; return the bodies' π (per joint).

    ``zero_placement`` lists (joint, axis) translation components of the joint placements that
    must vanish; ``zero_params`` lists (joint, index into the 10 dynamic parameters) that must.
    All joint placements must have identity rotation.
    """
    n = len(joint_types)
    if model.nq != n or model.nv != n or model.njoints != n + 1:
        raise ModelError(
            f"{arm}: expected {n} one-dof joints, got nq = {model.nq}, nv = {model.nv}",
            source=src,
        )
    for j, expected in enumerate(joint_types, start=1):
        got = model.joints[j].shortname()
        if got != expected:
            raise ModelError(
                f"{arm}: joint {model.names[j]!r} is {got}, the derivation needs {expected}",
                source=src,
            )
        if not np.allclose(model.jointPlacements[j].rotation, np.eye(3), atol=1e-12):
            raise ModelError(
                f"{arm}: joint {model.names[j]!r} placement is rotated; the derivation "
                "assumes parallel joint frames at q = 0",
                source=src,
            )
    pis = [model.inertias[j].toDynamicParameters() for j in range(1, n + 1)]
    for j, k in zero_placement:
        x = model.jointPlacements[j].translation[k]
        if abs(x) > 1e-12:
            raise ModelError(
                f"{arm}: joint {model.names[j]!r} placement has {'xyz'[k]} = {x:g}; the "
                "derivation needs 0",
                source=src,
            )
    names = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
    for j, k in zero_params:
        x = pis[j - 1][k]
        scale = 1.0 + abs(pis[j - 1][_M])
        if abs(x) > 1e-12 * scale:
            raise ModelError(
                f"{arm}: body of joint {model.names[j]!r} has {names[k]} = {x:g}; the "
                "derivation needs 0 (centre of mass in the plane of motion, no products "
                "of inertia coupling the joints)",
                source=src,
            )
    return pis


def _gravity_along_z(model: pin.Model, src: str, arm: str) -> float:
    """|g| for a gravity vector along −z (ModelError otherwise)."""
    lin = np.asarray(model.gravity.linear, dtype=float)
    if abs(lin[0]) > 1e-12 or abs(lin[1]) > 1e-12:
        raise ModelError(f"{arm}: gravity {lin} is not along z", source=src)
    return -float(lin[2])


def _mask(n: int, forbidden: tuple[tuple[int, int], ...]) -> np.ndarray:
    mask = np.ones(11 * n, dtype=bool)
    for j, k in forbidden:
        mask[10 * (j - 1) + k] = False
    return mask


# ---------------------------------------------------------------------- three-DOF arm
class ThreeDofRegressor:
    """Regressor of the three-DOF arm, eqs. 5.2–5.4, θ = (A1, …, A10) of Table I.

    The model (vertical first axis; q2 and q3 from the upward vertical)::

        M11 = A1 + A2 sin²q2 + A3 sin²(q2+q3) + A4 sin q2 sin(q2+q3),  M12 = M13 = 0
        M22 = A5 + A4 cos q3,  M23 = A6 + A7 cos q3,  M33 = A8
        g = (0, −A9 sin q2 − A10 sin(q2+q3), −A10 sin(q2+q3))

    and C is the Christoffel matrix of M, which eq. 5.3 prints correctly. Y is linear in each
    A_i separately, so it is exact for any θ (A4 = 2 A7 holds for every physical arm, not
    assumed here). Printed counterpart: eq. 5.11 (columns in the same order; its errors are
    listed in ``docs/thesis-errata.md``, section B).
    """

    name = "thesis_3dof"
    n = 3
    theta_names = ("A1", "A2", "A3", "A4", "A5", "A6", "A7", "A8", "A9", "A10")
    #: Table I of the thesis.
    TABLE_I = (23.380, 9.2063, 2.4515, 5.4000, 82.3990, 2.6274, 2.7000, 25.779, 189.170, 52.928)

    def Y(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Regressor with ``Y θ = M(q) a + C(q, v) v + g(q)``, shape (3, 10)."""
        return self.Y_slotine_li(q, v, v, a)

    def Y_slotine_li(
        self, q: np.ndarray, v: np.ndarray, v_r: np.ndarray, a_r: np.ndarray
    ) -> np.ndarray:
        """Slotine–Li regressor: ``Y θ = M(q) a_r + C(q, v) v_r + g(q)``, shape (3, 10).

        The thesis writes it W(q, q̇, ṙ, r̈) in eq. 5.11 (v = q̇, v_r = ṙ, a_r = r̈).
        """
        q2, q3 = float(q[1]), float(q[2])
        v1, v2, v3 = float(v[0]), float(v[1]), float(v[2])
        w1, w2, w3 = float(v_r[0]), float(v_r[1]), float(v_r[2])
        a1, a2, a3 = float(a_r[0]), float(a_r[1]), float(a_r[2])
        s2, c2 = math.sin(q2), math.cos(q2)
        s3, c3 = math.sin(q3), math.cos(q3)
        s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
        h2 = s2 * c2  # ½ sin 2q2
        h23 = s23 * c23  # ½ sin 2(q2+q3)
        h223 = 0.5 * math.sin(2.0 * q2 + q3)
        hx = 0.5 * s2 * c23
        Y = np.zeros((3, 10))
        # row 1: M11 a1 + C11 w1 + C12 w2 + C13 w3
        Y[0, 0] = a1
        Y[0, 1] = s2 * s2 * a1 + h2 * (v2 * w1 + v1 * w2)
        Y[0, 2] = s23 * s23 * a1 + h23 * ((v2 + v3) * w1 + v1 * (w2 + w3))
        Y[0, 3] = s2 * s23 * a1 + (hx * v3 + h223 * v2) * w1 + h223 * v1 * w2 + hx * v1 * w3
        # row 2: M22 a2 + M23 a3 + C21 w1 + C22 w2 + C23 w3 + g2
        Y[1, 1] = -h2 * v1 * w1
        Y[1, 2] = -h23 * v1 * w1
        Y[1, 3] = c3 * a2 - h223 * v1 * w1 - 0.5 * s3 * (v3 * w2 + v2 * w3)
        Y[1, 4] = a2
        Y[1, 5] = a3
        Y[1, 6] = c3 * a3 - s3 * v3 * w3
        Y[1, 8] = -s2
        Y[1, 9] = -s23
        # row 3: M32 a2 + M33 a3 + C31 w1 + C32 w2 + g3
        Y[2, 2] = -h23 * v1 * w1
        Y[2, 3] = -hx * v1 * w1 + 0.5 * s3 * v2 * w2
        Y[2, 5] = a2
        Y[2, 6] = c3 * a2
        Y[2, 7] = a3
        Y[2, 9] = -s23
        return Y

    def theta_printed(self) -> np.ndarray:
        """θ* = (A1, …, A10) of Table I (A9, A10 include g; we read them with g = 9.81)."""
        return np.array(self.TABLE_I)

    def theta_from_robot(self, robot: Any) -> np.ndarray:
        """(A1, …, A10) from the link parameters and armature of ``robot`` (urdf/README.md).

        With π_i the dynamic parameters of body i about its joint origin, l2 the z offset of
        joint 3 in joint 2's frame, ρ_i the armature and g = |gravity|::

            A1 = ρ1 + I1zz + I2zz + I3zz           A6 = I3yy
            A2 = I2xx − I2zz + m3 l2²              A7 = l2 · m3c3z
            A3 = I3xx − I3zz                       A8 = ρ3 + I3yy
            A4 = 2 l2 · m3c3z                      A9 = g (m2c2z + m3 l2)
            A5 = ρ2 + I2yy + m3 l2² + I3yy         A10 = g · m3c3z

        Raises
        ------
        ModelError
            The model is not built like ``urdf/thesis_3dof.urdf`` (joint types RZ, RY, RY;
            joint 2 on axis 1, joint 3 above joint 2; centres of mass of links 2, 3 on their
            z axes; no coupling products of inertia; gravity along −z).
        """
        model, src = _model(robot), _source(robot)
        p1, p2, p3 = _check_structure(
            model,
            src,
            self.name,
            ("JointModelRZ", "JointModelRY", "JointModelRY"),
            ((2, 0), (2, 1), (3, 0), (3, 1)),
            self._forbidden,
        )
        g = _gravity_along_z(model, src, self.name)
        rho = np.asarray(model.armature, dtype=float)
        l2 = float(model.jointPlacements[3].translation[2])
        m3 = p3[_M]
        return np.array(
            [
                rho[0] + p1[_IZZ] + p2[_IZZ] + p3[_IZZ],
                p2[_IXX] - p2[_IZZ] + m3 * l2 * l2,
                p3[_IXX] - p3[_IZZ],
                2.0 * l2 * p3[_MCZ],
                rho[1] + p2[_IYY] + m3 * l2 * l2 + p3[_IYY],
                p3[_IYY],
                l2 * p3[_MCZ],
                rho[2] + p3[_IYY],
                g * (p2[_MCZ] + m3 * l2),
                g * p3[_MCZ],
            ]
        )

    #: (joint, parameter) pairs the derivation needs to be zero: links 2 and 3 have their
    #: centres of mass on their z axes and no products of inertia.
    _forbidden = tuple((j, k) for j in (2, 3) for k in (_MCX, _MCY, _IXY, _IXZ, _IYZ))

    def pinocchio_parameter_mask(self, robot: Any) -> np.ndarray:
        """Entries of Pinocchio's π (30 inertial + 3 armature) allowed to be non-zero."""
        return _mask(self.n, self._forbidden)


# ---------------------------------------------------------------------- two-DOF payload arm
def _planar_c(s: float, v1: float, v2: float, w1: float, w2: float) -> tuple[float, float]:
    """(C(q, v) w) for C = [[−s v2, −s (v1+v2)], [s v1, 0]], the unit-coefficient C of 5.5/5.6."""
    return -s * v2 * w1 - s * (v1 + v2) * w2, s * v1 * w1


class TwoDofPayloadRegressor:
    """Regressor of the two-DOF arm with payload mp, eq. 5.5 (horizontal plane, g = 0).

    θ = (M11_0, M12_0, M12_c, M22_0, mp), printed values (8.77, 0.76, 0.51, 0.62, mp)::

        M = [[M11_0 + 2 M12_c cos q2, M12_0 + M12_c cos q2], [·, M22_0]]
            + mp [[2 + 2 cos q2, 1 + cos q2], [·, 1]]
        C = (M12_c + mp) [[−sin q2 q̇2, −sin q2 (q̇1 + q̇2)], [sin q2 q̇1, 0]],   g = 0

    Printed counterparts (eqs. 5.12–5.14, six columns): columns 1 and 2 are the same column
    [r̈1; 0] (two parameters summing to M11_0 — one here), 3 → M12_0, 4 → M12_c (the print drops
    its 2 cos q2 r̈1 term in row 1), 5 → M22_0, 6 → mp.

    The mp column is Y_mp = 2 Y_M11_0 + Y_M12_0 + Y_M12_c + Y_M22_0: θ is over-parameterised
    (rank 4 of 5) on purpose, because the thesis estimates mp (Figs. 5.62–5.65).
    """

    name = "thesis_2dof_payload"
    n = 2
    theta_names = ("M11_0", "M12_0", "M12_c", "M22_0", "mp")
    #: Eq. 5.5's printed coefficients of the arm without payload.
    PRINTED = (8.77, 0.76, 0.51, 0.62)
    #: Default payload (kg): the thesis does not print the mp of its Table III runs; 0.5 makes
    #: eq. 5.5 coincide with eq. 5.6's inertia and C (see urdf/README.md).
    MP_DEFAULT = 0.5
    #: Frame (URDF link) carrying the payload, and where the mp terms of 5.5 put it.
    PAYLOAD_FRAME = "payload"

    def Y(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Regressor with ``Y θ = M(q) a + C(q, v) v``, shape (2, 5)."""
        return self.Y_slotine_li(q, v, v, a)

    def Y_slotine_li(
        self, q: np.ndarray, v: np.ndarray, v_r: np.ndarray, a_r: np.ndarray
    ) -> np.ndarray:
        """Slotine–Li regressor ``Y θ = M(q) a_r + C(q, v) v_r``, shape (2, 5).

        Eqs. 5.12–5.14 are this with (v, v_r, a_r) = (q̇ − λe, ṙ − λe, r̈ − λė), (q̇ − λe, ṙ,
        r̈ − λė) and (q̇ − λe, ṙ, r̈) for the thesis's cases 1–3.
        """
        q2 = float(q[1])
        v1, v2 = float(v[0]), float(v[1])
        w1, w2 = float(v_r[0]), float(v_r[1])
        a1, a2 = float(a_r[0]), float(a_r[1])
        s, c = math.sin(q2), math.cos(q2)
        cw1, cw2 = _planar_c(s, v1, v2, w1, w2)
        Y = np.zeros((2, 5))
        Y[0, 0] = a1
        Y[0, 1] = a2
        Y[1, 1] = a1
        Y[0, 2] = c * (2.0 * a1 + a2) + cw1
        Y[1, 2] = c * a1 + cw2
        Y[1, 3] = a2
        Y[0, 4] = (2.0 + 2.0 * c) * a1 + (1.0 + c) * a2 + cw1
        Y[1, 4] = (1.0 + c) * a1 + a2 + cw2
        return Y

    def theta_printed(self, mp: float | None = None) -> np.ndarray:
        """θ of eq. 5.5: (8.77, 0.76, 0.51, 0.62, mp), mp defaulting to :attr:`MP_DEFAULT`."""
        return np.array([*self.PRINTED, self.MP_DEFAULT if mp is None else float(mp)])

    def theta_from_robot(self, robot: Any) -> np.ndarray:
        """θ from the link parameters, armature and payload of ``robot`` (urdf/README.md).

        Pinocchio merges the fixed ``payload`` link into body 2; its point mass mp (at
        r_p = (1, 0, 0) of joint 2's frame, l1 = 1) is taken from ``robot.payload_mass``
        (a Robot) or from the inertia Pinocchio keeps on the payload link's fixed-joint frame
        (a bare ``pin.Model``), and removed from body 2 to get the arm's own link 2. Then,
        with l1 the x offset of joint 2 and ρ the armature::

            M12_0 = I2zz            M12_c = l1 · m2c2x
            M22_0 = I2zz + ρ2       M11_0 = ρ1 + I1zz + m2 l1² + I2zz

        (the mp terms of 5.5 need l1 = r_p = 1; ModelError otherwise).
        """
        model, src = _model(robot), _source(robot)
        p1, p2 = _check_structure(
            model,
            src,
            self.name,
            ("JointModelRZ", "JointModelRZ"),
            ((2, 1), (2, 2)),
            self._forbidden,
        )
        lin = np.asarray(model.gravity.linear, dtype=float)
        if abs(lin[0]) > 1e-12 or abs(lin[1]) > 1e-12:
            raise ModelError(
                f"{self.name}: gravity {lin} is not parallel to the joint axes (z), so g(q) ≠ 0",
                source=src,
            )
        mp, rp = self._payload(robot, model)
        l1 = float(model.jointPlacements[2].translation[0])
        if mp != 0.0 and (abs(l1 - 1.0) > 1e-12 or np.abs(rp - [1.0, 0.0, 0.0]).max() > 1e-12):
            raise ModelError(
                f"{self.name}: the mp terms of eq. 5.5 need l1 = 1 and the payload at (1, 0, 0) "
                f"of joint 2; got l1 = {l1:g}, payload at {rp}",
                source=src,
            )
        m2 = p2[_M] - mp
        mcx2 = p2[_MCX] - mp * rp[0]
        izz2 = p2[_IZZ] - mp * (rp[0] ** 2 + rp[1] ** 2)
        rho = np.asarray(model.armature, dtype=float)
        return np.array(
            [rho[0] + p1[_IZZ] + m2 * l1 * l1 + izz2, izz2, l1 * mcx2, izz2 + rho[1], mp]
        )

    def _payload(self, robot: Any, model: pin.Model) -> tuple[float, np.ndarray]:
        """(mp, its position in joint 2's frame); (0, 0) if the model has no payload frame."""
        name = self.PAYLOAD_FRAME
        if not model.existFrame(name):
            return 0.0, np.zeros(3)
        if hasattr(robot, "payload_mass") and hasattr(robot, "point_mass_location"):
            # a Robot that knows its payload (loaded from the URDF, or set by with_payload)
            mp = float(robot.payload_mass(name))
            recorded = any(pm.frame == name for pm in getattr(robot, "point_masses", ()))
            if mp > 0.0 or recorded:
                _, pos = robot.point_mass_location(name)
                return mp, np.asarray(pos, dtype=float)
        # otherwise the URDF parser's record: a merged link's inertia stays on its fixed joint
        frame = model.frames[model.getFrameId(name)]
        holder = model.frames[frame.parentFrame]
        if holder.type != pin.FrameType.FIXED_JOINT:
            holder = frame
        inertia = holder.inertia
        return float(inertia.mass), holder.placement.act(np.asarray(inertia.lever, dtype=float))

    #: Link 2's centre of mass must lie on the line joint 2 → payload (x axis of its frame).
    _forbidden = ((2, _MCY),)

    def pinocchio_parameter_mask(self, robot: Any) -> np.ndarray:
        """Entries of Pinocchio's π (20 inertial + 2 armature) allowed to be non-zero."""
        return _mask(self.n, self._forbidden)


# ---------------------------------------------------------------------- two-DOF vertical arm
class TwoDofVerticalRegressor:
    """Regressor of the two-DOF arm in the vertical plane, eq. 5.6 (q = 0 hanging down).

    θ = (M11_0, M11_c, M12_0, M12_c, M22_0, C_s, J, g1, g2), printed values
    (9.77, 2.02, 1.26, 1.01, 1.12, 1.01, 0, 8.11, 1.13)::

        M = [[M11_0 + M11_c cos q2 + J, M12_0 + M12_c cos q2], [·, M22_0 + J]]
        C = C_s [[−sin q2 q̇2, −sin q2 (q̇1 + q̇2)], [sin q2 q̇1, 0]]
        g = g [g1 sin q1 + g2 sin(q1+q2), g2 sin(q1+q2)]

    The nine parameters follow the nine columns of the printed eq. 5.16 one to one (Table V
    adapts nine, Γ⁻¹ = 17 I9): the print keeps M11's and M12's cos coefficients and the C
    coefficient apart (columns 2, 4, 6) and has two gravity columns (8, 9). Its column 7,
    printed [q̈r1; q̈r1], fits no term of eq. 5.6; it is read here as [q̈r1; q̈r2], a common
    actuator inertia J (eq. 1.5, [M + J] q̈), which is 0 in eq. 5.6. Drop J for Table VI's
    eight parameters (Γ⁻¹ = 17 I8). Y θ is exact for every θ; C is the Christoffel matrix of
    M when M11_c = 2 M12_c = 2 C_s, as for the printed numbers and every physical arm. The
    columns of M11_0, M22_0 and J are dependent (J = M11_0 + M22_0): rank 8 of 9.

    Parameters
    ----------
    g
        Gravity (m/s²) in the gravity columns; eq. 5.6 prints g symbolically. Pinocchio's
        default is 9.81.
    """

    name = "thesis_2dof_vertical"
    n = 2
    theta_names = ("M11_0", "M11_c", "M12_0", "M12_c", "M22_0", "C_s", "J", "g1", "g2")
    #: Eq. 5.6's printed coefficients (J = 0: not in the printed model).
    PRINTED = (9.77, 2.02, 1.26, 1.01, 1.12, 1.01, 0.0, 8.11, 1.13)

    def __init__(self, g: float = 9.81):
        self.g = float(g)

    def Y(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Regressor with ``Y θ = M(q) a + C(q, v) v + g(q)``, shape (2, 9)."""
        return self.Y_slotine_li(q, v, v, a)

    def Y_slotine_li(
        self, q: np.ndarray, v: np.ndarray, v_r: np.ndarray, a_r: np.ndarray
    ) -> np.ndarray:
        """Slotine–Li regressor ``Y θ = M(q) a_r + C(q, v) v_r + g(q)``, shape (2, 9).

        The thesis's eq. 5.16 is this with v = x̂2 − Λ1 sgn(x̄1) (observed velocity), and its
        q̇_r, q̈_r for v_r, a_r.
        """
        q1, q2 = float(q[0]), float(q[1])
        v1, v2 = float(v[0]), float(v[1])
        w1, w2 = float(v_r[0]), float(v_r[1])
        a1, a2 = float(a_r[0]), float(a_r[1])
        s, c = math.sin(q2), math.cos(q2)
        cw1, cw2 = _planar_c(s, v1, v2, w1, w2)
        gs12 = self.g * math.sin(q1 + q2)
        Y = np.zeros((2, 9))
        Y[0, 0] = a1
        Y[0, 1] = c * a1
        Y[0, 2] = a2
        Y[1, 2] = a1
        Y[0, 3] = c * a2
        Y[1, 3] = c * a1
        Y[1, 4] = a2
        Y[0, 5] = cw1
        Y[1, 5] = cw2
        Y[0, 6] = a1
        Y[1, 6] = a2
        Y[0, 7] = self.g * math.sin(q1)
        Y[0, 8] = gs12
        Y[1, 8] = gs12
        return Y

    def theta_printed(self) -> np.ndarray:
        """θ of eq. 5.6: (9.77, 2.02, 1.26, 1.01, 1.12, 1.01, 0, 8.11, 1.13)."""
        return np.array(self.PRINTED)

    def theta_from_robot(self, robot: Any) -> np.ndarray:
        """θ from the link parameters and armature of ``robot`` (urdf/README.md).

        With π_i about joint i's origin, joint 2 at (0, 0, −l1) of joint 1's frame, ρ the
        armature and J = 0 (the armatures are kept in M11_0 and M22_0)::

            M11_0 = ρ1 + I1yy + m2 l1² + I2yy      M11_c = 2 l1 (−m2c2z)
            M12_0 = I2yy                           M12_c = C_s = l1 (−m2c2z)
            M22_0 = I2yy + ρ2
            g1 = (−m1c1z + m2 l1) · |g|/self.g     g2 = (−m2c2z) · |g|/self.g

        The gravity entries are scaled so that Y θ reproduces the robot's own gravity even if
        it differs from :attr:`g`.
        """
        model, src = _model(robot), _source(robot)
        p1, p2 = _check_structure(
            model,
            src,
            self.name,
            ("JointModelRY", "JointModelRY"),
            ((2, 0), (2, 1)),
            self._forbidden,
        )
        scale = _gravity_along_z(model, src, self.name) / self.g
        rho = np.asarray(model.armature, dtype=float)
        l1 = -float(model.jointPlacements[2].translation[2])
        k = -l1 * p2[_MCZ]
        return np.array(
            [
                rho[0] + p1[_IYY] + p2[_M] * l1 * l1 + p2[_IYY],
                2.0 * k,
                p2[_IYY],
                k,
                p2[_IYY] + rho[1],
                k,
                0.0,
                (-p1[_MCZ] + p2[_M] * l1) * scale,
                -p2[_MCZ] * scale,
            ]
        )

    #: Centres of mass on the links' (vertical at q = 0) z axes.
    _forbidden = ((1, _MCX), (2, _MCX))

    def pinocchio_parameter_mask(self, robot: Any) -> np.ndarray:
        """Entries of Pinocchio's π (20 inertial + 2 armature) allowed to be non-zero."""
        return _mask(self.n, self._forbidden)


# ---------------------------------------------------------------------- registry
#: The bundled thesis arms (``urdf/<name>.urdf``) → hand regressor class; the ``_exact``
#: variants share their arm's class (same θ, θ_from_robot equals θ_printed exactly there).
THESIS_ARMS: dict[str, type] = {
    "thesis_3dof": ThreeDofRegressor,
    "thesis_2dof_payload": TwoDofPayloadRegressor,
    "thesis_2dof_payload_exact": TwoDofPayloadRegressor,
    "thesis_2dof_vertical": TwoDofVerticalRegressor,
    "thesis_2dof_vertical_exact": TwoDofVerticalRegressor,
}


def hand_regressor_for_robot(name: str):
    """A new hand regressor for the bundled thesis arm ``name``, or None for any other robot.

    Parameters
    ----------
    name
        A robot name as :func:`thesis_ctl.load_robot` gives it (the URDF file's stem).
    """
    cls = THESIS_ARMS.get(name)
    return None if cls is None else cls()
