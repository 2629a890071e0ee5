"""Parameterizations of the rigid-body dynamics: standard π, base (minimal) β, payload.

The dynamics are linear in the parameters: M(q) a + C(q, v) v + g(q) = Y(q, v, a) π. Many
columns of Y are zero or linear combinations of others, so only a minimal set β of combinations of
π is identifiable (and adaptable). :func:`compute_base_parameters` finds it numerically for any arm:
QR with column pivoting on regressor samples stacked over random states.

Spec strings of :func:`make_parameterization` (``--parameterization``): ``auto``, ``standard``,
``base``, ``thesis``, ``payload:FRAME[:x,y,z]``, and any of them followed by ``+friction``
(``base+friction``, ``standard+friction``, ...), which appends one viscous and one Coulomb
coefficient per joint (:class:`FrictionParameterization`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from thesis_ctl.errors import ModelError, UnknownNameError
from thesis_ctl.inertia import (
    FRICTION_PARAMETER_NAMES,
    friction_columns,
    mass_form_gradient,
    mass_matrix_of,
    point_mass_parameters,
    slotine_li_kernel,
)
from thesis_ctl.regressors.thesis import hand_regressor_for_robot

if TYPE_CHECKING:
    from thesis_ctl.robot import Robot

__all__ = [
    "BaseParameterization",
    "BaseParameters",
    "FrictionParameterization",
    "Parameterization",
    "PayloadParameterization",
    "StandardParameterization",
    "ThesisParameterization",
    "compute_base_parameters",
    "make_parameterization",
    "stacked_regressor",
]


def stacked_regressor(
    robot: Robot, n_samples: int, seed: int, *, slotine_li: bool = False
) -> np.ndarray:
    """Regressors at ``n_samples`` random states, stacked: shape (n_samples·n, len(π)).

    States come from :meth:`Robot.random_state` with ``numpy.random.default_rng(seed)``; with
    ``slotine_li`` the Slotine–Li regressor at random (q, v, v_r, a_r) is stacked instead.
    """
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n_samples):
        q, v, a = robot.random_state(rng)
        if slotine_li:
            rows.append(robot.slotine_li_regressor(q, v, rng.standard_normal(robot.n), a))
        else:
            rows.append(robot.regressor(q, v, a))
    return np.vstack(rows)


@dataclass(frozen=True)
class BaseParameters:
    """A minimal parameterization β = K π with Y(q, v, a) π = Y_b(q, v, a) β for every state.

    Attributes
    ----------
    independent : numpy.ndarray
        Indices into π of the r base columns: ``Y_b = Y[:, independent]``.
    dependent : numpy.ndarray
        Indices of the other columns that are not identically zero.
    zero : numpy.ndarray
        Indices of the columns that are zero at every sampled state (unidentifiable alone).
    K : numpy.ndarray
        (r, len(π)) map, ``β = K @ π``; ``K[:, independent]`` is the identity.
    names : tuple of str
        A readable name per β entry: the independent parameter, plus the regrouped ones.
    settings : tuple
        (n_samples, seed, rtol) used.
    singular_values : numpy.ndarray
        |R_ii| of the scaled pivoted QR, in pivot order (the gap shows the rank decision).
    """

    independent: np.ndarray
    dependent: np.ndarray
    zero: np.ndarray
    K: np.ndarray
    names: tuple[str, ...]
    settings: tuple
    singular_values: np.ndarray

    @property
    def rank(self) -> int:
        """Number of base parameters r."""
        return len(self.independent)

    def beta(self, pi: np.ndarray) -> np.ndarray:
        """β = K π."""
        return self.K @ np.asarray(pi, dtype=float)

    def Y_base(self, Y: np.ndarray) -> np.ndarray:
        """Y_b: the base columns of a full regressor (plain or Slotine–Li)."""
        return Y[:, self.independent]


def compute_base_parameters(
    robot: Robot, *, n_samples: int = 200, seed: int = 0, rtol: float = 1e-9
) -> BaseParameters:
    """Find a minimal identifiable parameterization numerically.

    Stack the full regressor (armature columns included) at ``n_samples`` random states, scale
    each column to unit norm, and factor with column pivoting, W P = Q R. The rank r is the
    number of |R_ii| above ``rtol``·|R_00|; the first r pivots are the base columns. The other
    non-zero columns satisfy W_d = W_b K_d, solved by least squares on the unscaled columns, so
    Y π = Y_b (π_b + K_d π_d) = Y_b β.

    Parameters
    ----------
    robot
        Any fixed-base arm.
    n_samples
        Number of random states (each gives n rows); must give at least len(π) rows.
    seed
        Seed of the random states (deterministic result).
    rtol
        Relative rank threshold on the scaled R diagonal.

    Returns
    -------
    BaseParameters
    """
    p = robot.n_parameters
    if n_samples * robot.n < p:
        raise ModelError(
            f"n_samples = {n_samples} gives {n_samples * robot.n} rows < {p} parameters",
            source=robot.source,
        )
    W = stacked_regressor(robot, n_samples, seed)
    norms = np.linalg.norm(W, axis=0)
    scale = max(float(norms.max()), 1.0)
    nonzero = np.flatnonzero(norms > 1e-12 * scale)
    zero = np.flatnonzero(norms <= 1e-12 * scale)
    Ws = W[:, nonzero] / norms[nonzero]
    _, R, piv = scipy.linalg.qr(Ws, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    r = int(np.sum(d > rtol * d[0]))
    independent = np.sort(nonzero[piv[:r]])
    dependent = np.sort(nonzero[piv[r:]])
    Wb = W[:, independent]
    K = np.zeros((r, p))
    K[:, independent] = np.eye(r)
    if len(dependent):
        Kd, *_ = np.linalg.lstsq(Wb, W[:, dependent], rcond=None)
        Kd[np.abs(Kd) < 1e-10 * max(1.0, float(np.abs(Kd).max()))] = 0.0
        K[:, dependent] = Kd
    names = []
    pnames = robot.parameter_names
    for row, i in enumerate(independent):
        extra = [f"{K[row, j]:+.4g}·{pnames[j]}" for j in dependent if K[row, j] != 0.0]
        names.append(pnames[i] + ("" if not extra else " " + " ".join(extra)))
    return BaseParameters(
        independent=independent,
        dependent=dependent,
        zero=zero,
        K=K,
        names=tuple(names),
        settings=(n_samples, seed, rtol),
        singular_values=d,
    )


# ---------------------------------------------------------------------------------------------
# Parameterizations used by adaptive laws: τ_model = Y(q, v, v_r, a_r) θ + τ_known
# ---------------------------------------------------------------------------------------------


class Parameterization:
    """A linear parameterization of the Slotine–Li torque M a_r + C(q, v) v_r + g.

    ``regress(q, v, v_r, a_r)`` returns ``(Y, tau_known)`` with
    ``M(q) a_r + C(q, v) v_r + g(q) = Y θ + tau_known`` for the robot whose parameters are θ.
    ``tau_known`` is zero except when only part of the dynamics is estimated (a payload).

    Attributes
    ----------
    kind : str
        ``"standard"``, ``"base"``, ``"thesis"`` or ``"payload"``.
    p : int
        Number of parameters.
    names : tuple of str
        One per parameter.
    """

    kind = ""

    def __init__(self, robot: Robot):
        self.robot = robot
        self.n = robot.n
        self._zero = np.zeros(robot.n)

    p: int
    names: tuple[str, ...]

    def regress(self, q, v, v_r, a_r) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def theta_star(self, plant: Robot) -> np.ndarray:
        """θ of ``plant`` (the truth an adaptive law should converge to, if excited)."""
        raise NotImplementedError

    def describe(self) -> str:
        return f"{self.kind} parameterization, p = {self.p}"

    # Model matrices of the robot whose parameters are θ, from the regressor alone (so they exist
    # for any θ, physical or not): M̂(q)y and Ĉ(q, w) as matrices.
    def gravity(self, q, theta) -> np.ndarray:
        """ĝ(q) = Y(q, 0, 0, 0) θ + known part."""
        Y, known = self.regress(q, self._zero, self._zero, self._zero)
        return Y @ theta + known

    def mass_times(self, q, y, theta, g_hat=None) -> np.ndarray:
        """M̂(q) y = Y(q, 0, 0, y) θ − ĝ(q)."""
        if g_hat is None:
            g_hat = self.gravity(q, theta)
        Y, known = self.regress(q, self._zero, self._zero, y)
        return Y @ theta + known - g_hat

    def coriolis_matrix(self, q, w, theta, g_hat=None) -> np.ndarray:
        """Ĉ(q, w) column by column: Ĉ(q, w) e_k = Y(q, w, e_k, 0) θ − ĝ(q)."""
        if g_hat is None:
            g_hat = self.gravity(q, theta)
        cols = []
        for e_k in np.eye(self.n):
            Y, known = self.regress(q, w, e_k, self._zero)
            cols.append(Y @ theta + known - g_hat)
        return np.column_stack(cols)

    def mass_matrix(self, q, theta) -> np.ndarray:
        """M̂(q) as a matrix, column k = M̂(q) e_k (n + 1 regressor calls here; the standard and
        base parameterizations override it with one Jacobian pass)."""
        g_hat = self.gravity(q, theta)
        return np.column_stack([self.mass_times(q, e_k, theta, g_hat) for e_k in np.eye(self.n)])

    def mass_form_gradient(self, q, u) -> np.ndarray:
        """∂(uᵀM̂(q)u)/∂θ, shape (p,): uᵀ[Y(q, 0, 0, u) − Y(q, 0, 0, 0)] (M̂ is linear in θ).
        ``u`` of shape (n, k): the k gradients as rows, shape (k, p)."""
        U = np.asarray(u, dtype=float)
        Y0, _ = self.regress(q, self._zero, self._zero, self._zero)
        rows = [
            uk @ (self.regress(q, self._zero, self._zero, uk)[0] - Y0)
            for uk in U.reshape(self.n, -1).T
        ]
        return rows[0] if U.ndim == 1 else np.array(rows)


class StandardParameterization(Parameterization):
    """θ = π (10 per body + armature): :meth:`Robot.slotine_li_regressor`."""

    kind = "standard"

    def __init__(self, robot: Robot):
        super().__init__(robot)
        self.p = robot.n_parameters
        self.names = tuple(robot.parameter_names)

    def regress(self, q, v, v_r, a_r):
        return slotine_li_kernel(self.robot.model, self.robot.data, q, v, v_r, a_r), self._zero

    def theta_star(self, plant: Robot) -> np.ndarray:
        return plant.parameters()

    def mass_matrix(self, q, theta):
        return mass_matrix_of(self.robot.model, self.robot.data, q, theta)

    def mass_form_gradient(self, q, u):
        return mass_form_gradient(self.robot.model, self.robot.data, q, u)


class BaseParameterization(Parameterization):
    """θ = β = K π, the minimal identifiable set (:meth:`Robot.base_parameters`)."""

    kind = "base"

    def __init__(self, robot: Robot):
        super().__init__(robot)
        self.base = robot.base_parameters()
        self.idx = self.base.independent
        self.p = self.base.rank
        self.names = self.base.names

    def regress(self, q, v, v_r, a_r):
        Y = slotine_li_kernel(self.robot.model, self.robot.data, q, v, v_r, a_r)
        return Y[:, self.idx], self._zero

    def theta_star(self, plant: Robot) -> np.ndarray:
        return self.base.K @ plant.parameters()

    # Y_b = Y[:, independent], so the arm with β = θ is the one with π[independent] = θ, π = 0
    # elsewhere (not physical in general, which M̂ does not need).
    def mass_matrix(self, q, theta):
        pi = np.zeros(self.robot.n_parameters)
        pi[self.idx] = theta
        return mass_matrix_of(self.robot.model, self.robot.data, q, pi)

    def mass_form_gradient(self, q, u):
        return mass_form_gradient(self.robot.model, self.robot.data, q, u)[..., self.idx]


class ThesisParameterization(Parameterization):
    """θ of the thesis's hand-written regressor for its own arm (e.g. A1…A10 of Table I)."""

    kind = "thesis"

    def __init__(self, robot: Robot, hand):
        super().__init__(robot)
        self.hand = hand
        self.p = len(hand.theta_names)
        self.names = tuple(hand.theta_names)

    def regress(self, q, v, v_r, a_r):
        return self.hand.Y_slotine_li(q, v, v_r, a_r), self._zero

    def theta_star(self, plant: Robot) -> np.ndarray:
        return np.asarray(self.hand.theta_from_robot(plant), dtype=float)

    def describe(self) -> str:
        return f"thesis parameterization {type(self.hand).__name__}, p = {self.p}"


class PayloadParameterization(Parameterization):
    """θ = [m]: the mass of a point payload at ``frame`` ⊕ ``offset``; the rest is known.

    With u the dynamic parameters of a unit point mass at the payload's position in its joint
    frame, the payload's torque is Y_j(q, v, v_r, a_r) u m (Y_j: that body's 10 columns), and
    the known part is Y π₀ with π₀ the controller model's parameters *without* its payload.
    """

    kind = "payload"

    def __init__(self, robot: Robot, frame: str, offset=(0.0, 0.0, 0.0)):
        super().__init__(robot)
        self.frame = frame
        self.offset = tuple(float(x) for x in offset)
        joint, pos = robot.point_mass_location(frame, offset)
        self.cols = slice(10 * (joint - 1), 10 * joint)
        self.u = point_mass_parameters(1.0, pos)
        m0 = robot.payload_mass(frame, offset)
        pi0 = robot.parameters().copy()
        pi0[self.cols] -= m0 * self.u
        self.pi_known = pi0
        self.p = 1
        self.names = (f"payload mass at {frame}",)

    def regress(self, q, v, v_r, a_r):
        Y = slotine_li_kernel(self.robot.model, self.robot.data, q, v, v_r, a_r)
        return (Y[:, self.cols] @ self.u)[:, None], Y @ self.pi_known

    def theta_star(self, plant: Robot) -> np.ndarray:
        return np.array([plant.payload_mass(self.frame, self.offset)])


class FrictionParameterization(Parameterization):
    """θ = [θ_rigid, b, f_c]: a rigid-body parameterization plus joint friction (2n entries).

    ``regress`` returns ``[Y_rigid, diag(v_r), diag(sgn v_r)]``, so
    ``Y θ + known = M a_r + C(q, v) v_r + g + B v_r + F_c sgn(v_r)`` (plant convention
    M q̈ + C q̇ + g + B q̇ + F_c sgn(q̇) = τ; the friction columns are taken at v_r, which keeps
    the passivity argument of the adaptive laws: :func:`thesis_ctl.inertia.friction_columns`).
    The model matrices (:meth:`gravity`, :meth:`mass_times`, :meth:`coriolis_matrix`) are the
    rigid part's: friction is not part of M̂, Ĉ or ĝ.

    Parameters
    ----------
    rigid
        The parameterization of M, C, g (``standard``, ``base``, ``thesis``, ``payload``).
    """

    def __init__(self, rigid: Parameterization):
        super().__init__(rigid.robot)
        self.rigid = rigid
        self.kind = f"{rigid.kind}+friction"
        self.p = rigid.p + 2 * self.n
        joints = rigid.robot.joint_names
        self.names = tuple(rigid.names) + tuple(
            f"{j}.{p}" for p in FRICTION_PARAMETER_NAMES for j in joints
        )

    def regress(self, q, v, v_r, a_r):
        Y, known = self.rigid.regress(q, v, v_r, a_r)
        return np.hstack([Y, friction_columns(v_r)]), known

    def theta_star(self, plant: Robot) -> np.ndarray:
        return np.concatenate([self.rigid.theta_star(plant), plant.damping, plant.friction])

    def describe(self) -> str:
        return f"{self.rigid.describe()} + friction (2 per joint), p = {self.p}"

    def gravity(self, q, theta) -> np.ndarray:
        return self.rigid.gravity(q, np.asarray(theta)[: self.rigid.p])

    def mass_times(self, q, y, theta, g_hat=None) -> np.ndarray:
        return self.rigid.mass_times(q, y, np.asarray(theta)[: self.rigid.p], g_hat)

    def coriolis_matrix(self, q, w, theta, g_hat=None) -> np.ndarray:
        return self.rigid.coriolis_matrix(q, w, np.asarray(theta)[: self.rigid.p], g_hat)

    def mass_matrix(self, q, theta) -> np.ndarray:
        return self.rigid.mass_matrix(q, np.asarray(theta)[: self.rigid.p])

    def mass_form_gradient(self, q, u) -> np.ndarray:
        c = self.rigid.mass_form_gradient(q, u)
        return np.concatenate([c, np.zeros((*c.shape[:-1], 2 * self.n))], axis=-1)


def hand_regressor_for(robot: Robot):
    """The thesis's hand-written regressor for a bundled thesis arm (by :attr:`Robot.thesis_arm`,
    never the name), or None."""
    return None if robot.thesis_arm is None else hand_regressor_for_robot(robot.thesis_arm)


def make_parameterization(robot: Robot, spec: str = "auto") -> Parameterization:
    """Build a parameterization from a spec string.

    ``"auto"`` — the thesis's hand regressor on a thesis arm, else ``"base"``;
    ``"standard"``, ``"base"``, ``"thesis"``; ``"payload:FRAME"`` or
    ``"payload:FRAME:x,y,z"`` (a point payload at FRAME ⊕ offset). Any of them followed by
    ``"+friction"`` (``"base+friction"``, ``"standard+friction"``, ``"payload:tool0+friction"``)
    adds a viscous and a Coulomb coefficient per joint (:class:`FrictionParameterization`).
    """
    if spec.endswith("+friction"):
        return FrictionParameterization(make_parameterization(robot, spec[: -len("+friction")]))
    kind, _, rest = spec.partition(":")
    if kind == "auto":
        hand = hand_regressor_for(robot)
        return (
            ThesisParameterization(robot, hand) if hand is not None else BaseParameterization(robot)
        )
    if kind == "standard":
        return StandardParameterization(robot)
    if kind == "base":
        return BaseParameterization(robot)
    if kind == "thesis":
        hand = hand_regressor_for(robot)
        if hand is None:
            raise ModelError(
                "no hand-written thesis regressor for this arm (thesis arms only)",
                source=robot.source,
            )
        return ThesisParameterization(robot, hand)
    if kind == "payload":
        frame, _, off = rest.partition(":")
        if not frame:
            raise ModelError("payload parameterization needs a frame: 'payload:FRAME'")
        offset = tuple(float(x) for x in off.split(",")) if off else (0.0, 0.0, 0.0)
        return PayloadParameterization(robot, frame, offset)
    raise UnknownNameError(
        "parameterization",
        spec,
        [
            "auto",
            "standard",
            "base",
            "thesis",
            "payload:FRAME",
            "base+friction",
            "standard+friction",
        ],
    )
