"""The :class:`Robot`: a fixed-base arm's dynamics, from Pinocchio, plus what Pinocchio lacks.

Pinocchio supplies M(q) (CRBA), C(q, v) (Christoffel form, ``computeCoriolisMatrix``), g(q),
RNEA/ABA and the joint-torque regressor. This module adds

* armature (reflected rotor inertia) columns, which ``computeJointTorqueRegressor`` leaves out
  although ``rnea``/``crba``/``aba`` include ``model.armature``;
* an exact Slotine–Li regressor Y(q, v, v_r, a_r) with Y·π = M(q) a_r + C(q, v) v_r + g(q);
* the parameter vector π (10 per body, then one armature per joint) and ``with_parameters``;
* optional friction columns (viscous and Coulomb per joint, URDF ``<dynamics>``);
* base (minimal) parameters and payload parameters (see :mod:`thesis_ctl.parameters`).

The kernels (parameter names, point-mass parameters, Slotine–Li, friction columns) live in the
leaf module :mod:`thesis_ctl.inertia`, shared with :mod:`thesis_ctl.parameters`.

Every Robot owns its ``pin.Data``: the plant and the controller's model are separate objects with
separate data, so one can never overwrite the other's scratch space. Pinocchio's Python bindings
return fresh arrays (copies of the ``data`` fields), so the dynamics wrappers return them as they
come; only ``data`` fields read directly (``data.dtau_dv``) are copied.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from thesis_ctl.errors import ModelError
from thesis_ctl.inertia import (
    DYNAMIC_PARAMETER_NAMES,
    friction_columns,
    parameter_names,
    point_mass_parameters,
    slotine_li_kernel,
)
from thesis_ctl.parameters import BaseParameters, compute_base_parameters

__all__ = ["DYNAMIC_PARAMETER_NAMES", "PointMass", "Robot", "point_mass_parameters"]


@dataclass(frozen=True)
class PointMass:
    """A point mass rigidly attached to a frame of the arm (a payload).

    Attributes
    ----------
    frame
        Name of the Pinocchio frame (a URDF link or joint name) the payload is attached to.
    offset
        Position of the mass in that frame, metres.
    mass
        Mass in kg (≥ 0).
    joint
        Index of the Pinocchio joint whose body carries the frame.
    position
        Position of the mass in that joint's frame (what the dynamics see).
    """

    frame: str
    offset: tuple[float, float, float]
    mass: float
    joint: int = field(compare=False)
    position: tuple[float, float, float] = field(compare=False)


def _check_vec(x: object, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    return a


class Robot:
    """A fixed-base arm with n one-degree-of-freedom joints (nq = nv = n).

    Build one with :func:`thesis_ctl.load_robot` (URDF path, bundled thesis arm or
    example-robot-data name) or :meth:`from_model` (a ``pin.Model`` you built).

    Parameters
    ----------
    model
        The Pinocchio model. Must have nq == nv and only one-dof joints (revolute, prismatic);
        the loader converts URDF ``continuous`` joints to unbounded revolute ones.
    name
        Short name (e.g. ``"ur5"``).
    source
        Where it came from (file path or robot name), used in error messages.
    point_masses
        Payloads already included in ``model``'s inertias (for :meth:`with_payload`).
    link_point_masses
        Links of the URDF whose own inertial is a point mass, as (link, offset) → mass; a
        :meth:`with_payload` at such a (frame, offset) replaces that mass instead of adding.

    Attributes
    ----------
    model : pinocchio.Model
    data : pinocchio.Data
        This robot's own scratch data; never shared.
    n, nq, nv : int
        Number of joints (all three equal).
    joint_names : list of str
    lower, upper : numpy.ndarray
        Position limits (``±inf`` for unbounded joints).
    velocity_limit, effort_limit : numpy.ndarray
        ``inf`` where the URDF gives none (or zero).
    thesis_arm : str or None
        The bundled thesis arm this is (``"thesis_3dof"``, ``"thesis_2dof_payload"``,
        ``"thesis_2dof_vertical"`` or an ``*_exact`` variant), set by the loader; ``None`` for
        every other arm. Printed gains, the hand-written regressors and the default references
        are looked up by it, never by :attr:`name`.

    Notes
    -----
    Every derived robot (:meth:`copy`, :meth:`with_parameters`, :meth:`with_payload`) is built
    by one private path that copies every attribute of this one and changes only what the
    derivation changes (the model's inertias, the payload list).
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str,
        source: str,
        point_masses: Sequence[PointMass] = (),
        link_point_masses: dict[tuple[str, tuple[float, float, float]], float] | None = None,
    ):
        if model.nq != model.nv:
            raise ModelError(
                f"nq = {model.nq} differs from nv = {model.nv}: only one-dof joints are "
                "supported (continuous joints must be converted to revolute)",
                source=source,
            )
        for j in range(1, model.njoints):
            if model.joints[j].nq != 1 or model.joints[j].nv != 1:
                raise ModelError(
                    f"joint {model.names[j]!r} has nq = {model.joints[j].nq}, "
                    f"nv = {model.joints[j].nv}; fixed-base arms with one-dof joints only",
                    source=source,
                )
        self.model = model
        self.data = model.createData()
        self.name = name
        self.source = source
        self.n = self.nq = self.nv = int(model.nv)
        self.joint_names = [model.names[j] for j in range(1, model.njoints)]
        self.lower = np.array(model.lowerPositionLimit, dtype=float)
        self.upper = np.array(model.upperPositionLimit, dtype=float)
        vel = np.array(model.velocityLimit, dtype=float)
        eff = np.array(model.effortLimit, dtype=float)
        self.velocity_limit = np.where(vel > 0, vel, np.inf)
        self.effort_limit = np.where(eff > 0, eff, np.inf)
        self.point_masses: tuple[PointMass, ...] = tuple(point_masses)
        self._link_point_masses = dict(link_point_masses or {})
        self._base_parameters: BaseParameters | None = None
        #: True when the model is known to be physical (validated URDF, non-negative armature):
        #: then M(q) is positive definite everywhere and the simulator need not re-check it.
        self.physical = False
        #: The validated URDF text (bytes) when loaded from a file, else None.
        self.urdf_xml: bytes | None = None
        #: Joints locked at load time, name → locked value.
        self.locked_joints: dict[str, float] = {}
        #: The bundled thesis arm this robot is (set by the loader), else None.
        self.thesis_arm: str | None = None
        #: A home posture strictly inside the limits (the loader sets it from the SRDF where
        #: example-robot-data has one): generic references oscillate around it.
        lo = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        hi = np.where(np.isfinite(self.upper), self.upper, np.pi)
        self.q_home = np.where(
            np.isfinite(self.lower) & np.isfinite(self.upper), 0.5 * (lo + hi), 0.0
        )

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_model(cls, model: pin.Model, *, name: str = "model", source: str = "<pin.Model>"):
        """Wrap a ``pin.Model`` you built yourself (it is copied, not shared)."""
        return cls(model.copy(), name=name, source=source)

    def copy(self) -> Robot:
        """An independent copy (own model and data, every attribute kept)."""
        return self._derive(self.model.copy())

    def _derive(self, model: pin.Model, **changes: Any) -> Robot:
        """The one way to derive a robot: a new Robot on ``model`` (a copy this robot does not
        share) carrying a copy of *every* attribute of this one (found from ``vars(self)``, so an
        attribute added later cannot be forgotten), except its own fresh ``model`` and ``data``;
        ``changes`` (attribute → value) then override what the derivation changes."""
        r = Robot(model, name=self.name, source=self.source)
        for key, value in vars(self).items():
            if key in ("model", "data") or key in changes:
                continue
            setattr(r, key, _copied(value))
        for key, value in changes.items():
            if key not in vars(r):
                raise AttributeError(f"Robot has no attribute {key!r} to change")
            setattr(r, key, value)
        return r

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, n={self.n}, source={self.source!r})"

    # ------------------------------------------------------------------ dynamics
    def M(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix M(q) (armature included), symmetric, shape (n, n)."""
        q = _check_vec(q, self.n, "q")
        Mq = pin.crba(self.model, self.data, q)
        return np.triu(Mq) + np.triu(Mq, 1).T

    def C(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Coriolis/centrifugal matrix C(q, v) in Christoffel form (Ṁ − 2C skew), (n, n)."""
        q = _check_vec(q, self.n, "q")
        v = _check_vec(v, self.n, "v")
        return pin.computeCoriolisMatrix(self.model, self.data, q, v)

    def g(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque g(q), shape (n,)."""
        q = _check_vec(q, self.n, "q")
        return pin.computeGeneralizedGravity(self.model, self.data, q)

    def nle(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Nonlinear effects C(q, v) v + g(q), shape (n,)."""
        q = _check_vec(q, self.n, "q")
        v = _check_vec(v, self.n, "v")
        return pin.nonLinearEffects(self.model, self.data, q, v)

    def rnea(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Inverse dynamics M(q) a + C(q, v) v + g(q) (armature included), shape (n,)."""
        q = _check_vec(q, self.n, "q")
        v = _check_vec(v, self.n, "v")
        a = _check_vec(a, self.n, "a")
        return pin.rnea(self.model, self.data, q, v, a)

    def aba(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, v) v − g(q)) by ABA (armature included)."""
        q = _check_vec(q, self.n, "q")
        v = _check_vec(v, self.n, "v")
        tau = _check_vec(tau, self.n, "tau")
        return pin.aba(self.model, self.data, q, v, tau)

    def dCv_dv(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """∂(C(q, v) v)/∂v = 2 C(q, v) for the Christoffel C (the thesis's π0 of A6.1).

        Computed from Pinocchio's RNEA derivatives (∂τ/∂v at zero acceleration), an independent
        route from :meth:`C`, shape (n, n).
        """
        q = _check_vec(q, self.n, "q")
        v = _check_vec(v, self.n, "v")
        pin.computeRNEADerivatives(self.model, self.data, q, v, np.zeros(self.n))
        return np.array(self.data.dtau_dv)

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """½ vᵀ M(q) v (armature included)."""
        return 0.5 * float(v @ self.M(q) @ v)

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy of the links (Pinocchio's convention)."""
        q = _check_vec(q, self.n, "q")
        return float(pin.computePotentialEnergy(self.model, self.data, q))

    # ------------------------------------------------------------------ friction
    @property
    def damping(self) -> np.ndarray:
        """Viscous friction b per joint (N·m·s/rad), URDF ``<dynamics damping>``, 0 where absent."""
        return np.array(self.model.damping, dtype=float)

    @property
    def friction(self) -> np.ndarray:
        """Coulomb friction f_c per joint (N·m), URDF ``<dynamics friction>``, 0 where absent."""
        return np.array(self.model.friction, dtype=float)

    # ------------------------------------------------------------------ parameters
    @property
    def n_parameters(self) -> int:
        """len(π) = 10 per body + one armature per joint (without the friction parameters)."""
        return 10 * self.n + self.n

    @property
    def parameter_names(self) -> list[str]:
        """Names of π's entries: ``"<joint>.<m|mcx|...|Izz>"`` then ``"<joint>.armature"``."""
        return parameter_names(self.joint_names)

    def parameters(self, *, friction: bool = False) -> np.ndarray:
        """π: the 10 inertial parameters of each body (Pinocchio's joint order), then armature.

        With :meth:`regressor` ``Y``, ``Y(q, v, a) @ parameters() == rnea(q, v, a)``. With
        ``friction``, π is followed by :attr:`damping` and :attr:`friction` (2n entries,
        :func:`thesis_ctl.inertia.parameter_names` ``(..., friction=True)``), matching the
        friction columns of :meth:`regressor` and :meth:`slotine_li_regressor`.
        """
        inertial = [self.model.inertias[j].toDynamicParameters() for j in range(1, self.n + 1)]
        parts = [*inertial, np.asarray(self.model.armature, dtype=float)]
        if friction:
            parts += [self.damping, self.friction]
        return np.concatenate(parts)

    def with_parameters(self, pi: np.ndarray, *, name: str | None = None) -> Robot:
        """A new Robot with parameters π: e.g. the controller's estimated or nominal model.

        The new robot has its own model and data (it never aliases this one's) and keeps every
        other attribute (name — unless ``name`` is given —, :attr:`thesis_arm`, ``q_home``,
        locked joints, URDF text, payload bookkeeping); it is not marked ``physical``. A body with
        zero mass must also have zero first moments (Pinocchio stores the centre of mass, not
        m·c); other non-physical values (e.g. an indefinite inertia) are accepted, because an
        estimated model need not be physical: do not simulate such a robot as a plant.

        Raises
        ------
        ModelError
            Wrong length, non-finite entries, or zero mass with non-zero first moments.
        """
        pi = np.asarray(pi, dtype=float)
        if pi.shape != (self.n_parameters,):
            raise ModelError(
                f"parameter vector has shape {pi.shape}, expected ({self.n_parameters},)",
                source=self.source,
            )
        if not np.all(np.isfinite(pi)):
            bad = [self.parameter_names[i] for i in np.flatnonzero(~np.isfinite(pi))]
            raise ModelError(f"non-finite parameters {bad[:5]}", source=self.source)
        model = self.model.copy()
        for j in range(1, self.n + 1):
            p = pi[10 * (j - 1) : 10 * j]
            if p[0] == 0.0:
                if np.any(p[1:4] != 0.0):
                    raise ModelError(
                        f"body of joint {self.joint_names[j - 1]!r}: zero mass with non-zero "
                        "first moment m·c cannot be represented",
                        source=self.source,
                    )
                Ic = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
                model.inertias[j] = pin.Inertia(0.0, np.zeros(3), Ic)
            else:
                model.inertias[j] = pin.Inertia.FromDynamicParameters(p)
        model.armature = pi[10 * self.n :].copy()
        changes: dict[str, Any] = {"physical": False}
        if name is not None:
            changes["name"] = name
        return self._derive(model, **changes)

    # ------------------------------------------------------------------ regressors
    def regressor(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, friction: bool = False
    ) -> np.ndarray:
        """Y(q, v, a) with ``Y @ parameters() == M(q) a + C(q, v) v + g(q)``, armature included.

        With ``friction``, 2n columns ``[diag(v), diag(sgn v)]`` follow, and
        ``Y @ parameters(friction=True) == M a + C v + g + B v + F_c sgn(v)`` (the plant
        convention of :func:`thesis_ctl.inertia.friction_columns`).

        Returns
        -------
        numpy.ndarray
            Shape (n, 11 n) (or (n, 13 n) with friction): Pinocchio's joint-torque regressor
            (10 columns per body) followed by the n armature columns ``diag(a)`` that
            Pinocchio's regressor leaves out.
        """
        q = _check_vec(q, self.n, "q")
        v = _check_vec(v, self.n, "v")
        a = _check_vec(a, self.n, "a")
        Y = np.empty((self.n, self.n_parameters))
        Y[:, : 10 * self.n] = pin.computeJointTorqueRegressor(self.model, self.data, q, v, a)
        Y[:, 10 * self.n :] = np.diag(a)
        return np.hstack([Y, friction_columns(v)]) if friction else Y

    def slotine_li_regressor(
        self,
        q: np.ndarray,
        v: np.ndarray,
        v_r: np.ndarray,
        a_r: np.ndarray,
        *,
        friction: bool = False,
    ) -> np.ndarray:
        """Y(q, v, v_r, a_r) with ``Y @ π == M(q) a_r + C(q, v) v_r + g(q)`` exactly.

        With ``friction``, 2n columns ``[diag(v_r), diag(sgn v_r)]`` follow (taken at v_r, not
        at v: :func:`thesis_ctl.inertia.friction_columns` shows this keeps the adaptive laws'
        passivity argument), so ``Y @ parameters(friction=True)`` adds ``B v_r + F_c sgn(v_r)``.

        Pinocchio has no such regressor, and calling the torque regressor with (q, v_r, a_r)
        gives C(q, v_r) v_r, not C(q, v) v_r. Because Pinocchio's C(q, v) w is the symmetric
        bilinear (Christoffel) form B(v, w) and Y(q, u, b) π = M b + B(u, u) + g, polarisation
        gives, with two regressor calls,

            Y_SL = 2 · Y(q, (v + v_r)/√8, a_r/2) − Y(q, (v − v_r)/2, 0)

        since 2·[M a_r/2 + B(v+v_r, v+v_r)/8 + g] − [B(v−v_r, v−v_r)/4 + g]
        = M a_r + B(v, v_r) + g. Armature columns are ``diag(a_r)``.
        """
        q = _check_vec(q, self.n, "q")
        v = _check_vec(v, self.n, "v")
        v_r = _check_vec(v_r, self.n, "v_r")
        a_r = _check_vec(a_r, self.n, "a_r")
        Y = slotine_li_kernel(self.model, self.data, q, v, v_r, a_r)
        return np.hstack([Y, friction_columns(v_r)]) if friction else Y

    @property
    def _zero(self) -> np.ndarray:
        return np.zeros(self.n)

    # ------------------------------------------------------------------ base parameters
    def base_parameters(self, *, n_samples: int = 200, seed: int = 0, rtol: float = 1e-9):
        """The minimal identifiable parameterization (computed once, then cached).

        See :func:`thesis_ctl.parameters.compute_base_parameters`.
        """
        cached = self._base_parameters
        if cached is None or (n_samples, seed, rtol) != cached.settings:
            cached = compute_base_parameters(self, n_samples=n_samples, seed=seed, rtol=rtol)
            self._base_parameters = cached
        return cached

    def random_state(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Random (q, v, a): q uniform in the limits (±π if unbounded), v and a standard normal."""
        lo = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        hi = np.where(np.isfinite(self.upper), self.upper, np.pi)
        q = rng.uniform(lo, hi)
        return q, rng.standard_normal(self.n), rng.standard_normal(self.n)

    # ------------------------------------------------------------------ frames and payloads
    def frame_id(self, frame: str) -> int:
        """Index of a Pinocchio frame (URDF link or joint name); ModelError if unknown.

        A name that a link and a joint share (URDF allows it) means the link's frame.
        """
        if self.model.existFrame(frame, pin.FrameType.BODY):
            return self.model.getFrameId(frame, pin.FrameType.BODY)
        if not self.model.existFrame(frame):
            import difflib

            names = [f.name for f in self.model.frames]
            close = difflib.get_close_matches(frame, names, n=3)
            hint = f"; closest: {close}" if close else ""
            raise ModelError(f"no frame named {frame!r}{hint}", source=self.source)
        return self.model.getFrameId(frame)

    def point_mass_location(self, frame: str, offset: Sequence[float] = (0.0, 0.0, 0.0)):
        """(joint index, position in that joint's frame) of a point at ``frame`` ⊕ ``offset``."""
        off = np.asarray(offset, dtype=float)
        if off.shape != (3,) or not np.all(np.isfinite(off)):
            raise ModelError(f"payload offset must be 3 finite numbers, got {offset!r}")
        f = self.model.frames[self.frame_id(frame)]
        joint = int(f.parentJoint)
        if joint == 0:
            raise ModelError(
                f"frame {frame!r} is fixed to the base: a payload there does not move",
                source=self.source,
            )
        return joint, f.placement.act(off)

    def payload_mass(self, frame: str, offset: Sequence[float] = (0.0, 0.0, 0.0)) -> float:
        """The point-mass payload at ``frame`` ⊕ ``offset`` (kg), 0 if there is none."""
        key = (frame, _offset_key(offset))
        for pm in self.point_masses:
            if (pm.frame, pm.offset) == key:
                return pm.mass
        return self._link_point_masses.get(key, 0.0)

    def with_payload(
        self, mass: float, frame: str, offset: Sequence[float] = (0.0, 0.0, 0.0)
    ) -> Robot:
        """A new Robot whose payload at ``frame`` ⊕ ``offset`` is a point mass of ``mass`` kg.

        "The payload at this point is ``mass``": calling it again at the same point replaces the
        earlier value, and a URDF link whose own inertial is a point mass at that point (the
        ``payload`` link of ``thesis_2dof_payload``) *is* that payload, so its mass is set, not
        added to. Elsewhere the mass is added to the body carrying the frame.

        Parameters
        ----------
        mass
            kg, finite and ≥ 0.
        frame
            A Pinocchio frame: URDF link or joint name (e.g. ``"tool0"``, ``"payload"``).
        offset
            Position of the mass in that frame (m).
        """
        if not np.isfinite(mass) or mass < 0:
            raise ModelError(f"payload mass must be finite and >= 0, got {mass!r}")
        joint, p = self.point_mass_location(frame, offset)
        key = (frame, _offset_key(offset))
        current = self.payload_mass(frame, offset)
        model = self.model.copy()
        delta = point_mass_parameters(mass - current, p)
        new_params = model.inertias[joint].toDynamicParameters() + delta
        model.inertias[joint] = pin.Inertia.FromDynamicParameters(new_params)
        kept = [pm for pm in self.point_masses if (pm.frame, pm.offset) != key]
        pm = PointMass(frame, key[1], float(mass), joint, (float(p[0]), float(p[1]), float(p[2])))
        return self._derive(model, point_masses=(*kept, pm))

    # ------------------------------------------------------------------ description
    def describe(self) -> str:
        """A few lines: joints, limits, total mass, armature, locked joints."""
        mass = sum(self.model.inertias[j].mass for j in range(1, self.n + 1))
        lines = [f"{self.name}: {self.n} joints, total moving mass {mass:.4g} kg ({self.source})"]
        for i, jn in enumerate(self.joint_names):
            lines.append(
                f"  {jn:<24} [{self.lower[i]: .4g}, {self.upper[i]: .4g}] rad|m, "
                f"armature {self.model.armature[i]:.4g}"
            )
        if self.locked_joints:
            held = ", ".join(f"{jn}={x:.4g}" for jn, x in self.locked_joints.items())
            lines.append(f"  locked joints: {held}")
        return "\n".join(lines)


def _copied(value: Any) -> Any:
    """A copy of an attribute value that the derived robot may change without touching ours."""
    if isinstance(value, np.ndarray):
        out = value.copy()
        out.flags.writeable = value.flags.writeable
        return out
    if isinstance(value, dict | list | set):
        return type(value)(value)
    return value  # immutable (str, bytes, numbers, tuples, frozen dataclasses) or None


def _offset_key(offset: Sequence[float]) -> tuple[float, float, float]:
    o = [float(x) for x in offset]
    if len(o) != 3:
        raise ModelError(f"payload offset must have 3 components, got {offset!r}")
    return (o[0], o[1], o[2])
