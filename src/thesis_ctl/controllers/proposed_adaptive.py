"""The proposed adaptive laws of thesis chapter 3 (sections 3.2.1–3.2.3).

* :class:`AccelFeedback` (``accel``): Whitcomb's law plus acceleration feedback K3(r̈ − q̈)
  (eqs. 3.5–3.6, 3.8, 3.11, A1), adapting as its Lyapunov function requires;
  :class:`AccelPrinted` (``accel_printed``) keeps the printed adaptation with
  P(q) = M̂(M̂ + K3)⁻¹, which cannot adapt from θ̂(0) = 0 (errata C7);
* :class:`Compensator1`, :class:`Compensator2`, :class:`Compensator3` (``compensator1..3``):
  Berghuis's robust adaptive law with the nonlinear compensator −σ‖e‖²S and three sliding
  surfaces (eqs. 3.19–3.38, A2);
* :class:`BoundedForm` (``bounded``): the "bounded form" (3.39–3.43, A3), read as adaptive
  *bounding* — the estimates are the bounds M_M, C_M (and G_M) of the dynamics, not parameters.

Every departure from the print is listed, with the derivation, in
``docs/thesis-errata.md`` (sections C7–C13). The printed gains of chapter 5 are the
defaults on the thesis's own arms (:data:`PRINTED_GAINS`); printed negative gains are used in
absolute value (errata C1).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from thesis_ctl.controllers.adaptive import AdaptiveController, generic_pd
from thesis_ctl.controllers.base import Controller, Gain, norm
from thesis_ctl.controllers.defaults import register_printed_gains
from thesis_ctl.parameters import Parameterization
from thesis_ctl.robot import Robot

__all__ = [
    "LAWS",
    "PRINTED_GAINS",
    "AccelFeedback",
    "BoundedForm",
    "Compensator1",
    "Compensator2",
    "Compensator3",
    "dynamics_bounds",
    "estimated_mass_matrix",
]

# ---------------------------------------------------------------------------------------------
# Printed gains (chapter 5). Key: (law id, bundled arm without "_exact").
# ---------------------------------------------------------------------------------------------
#: (law id, arm) → the gains printed in chapter 5 (absolute values; ``# not printed`` = ours).
PRINTED_GAINS: dict[tuple[str, str], dict[str, Any]] = {
    # Section 5.2, Table II (3-DOF arm, signals A–F), first printed setting:
    # "ε0 = 0.001, K1 = diag[−65, −50, −25], K2 = diag[−9, −8, −5], K3 = diag[−0.001, −0.06,
    # −0.001]". The second printed setting is ε0 = 0.3, K3 = diag[0.2, 1.9, 0.2] (same K1, K2).
    ("accel", "thesis_3dof"): {
        "K1": [65.0, 50.0, 25.0],
        "K2": [9.0, 8.0, 5.0],
        "K3": [0.001, 0.06, 0.001],
        "eps0": 0.001,
        # not printed: Whitcomb's default on this arm, for a like-for-like comparison. No kg
        # makes the printed adaptation work from ½θ* (10…1000 scanned, errata C7).
        "kg": 1000.0,
    },
    # Section 5.9, Table IX (2-DOF vertical arm, signals I–J): "ε0 = 0.045, K1 = diag[10, 5],
    # K2 = diag[5, 1]" for Whitcomb and the proposed law of section 3.2.1.
    ("accel", "thesis_2dof_vertical"): {
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "K3": [0.001, 0.001],  # not printed: the smallest K3 of Table II's first setting
        "eps0": 0.045,
        "kg": 1.0e4,  # not printed: Whitcomb's default on this arm (errata C7)
    },
    # Section 5.3, Table III (2-DOF payload arm, signals G–H).
    ("compensator1", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "lambda01": 1.0,
        "K2": 25.0,
        "kg": 15.0,
        "sigma": 9000.0,
    },
    ("compensator2", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "lambda01": 0.5,
        "K1": 75.0,
        "K2": 40.0,
        "kg": 15.0,
        "sigma": 9000.0,
    },
    ("compensator3", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "K1": 75.0,
        "K2": 40.0,
        "kg": 15.0,
        "sigma": 9000.0,
    },
    # Section 5.4, Table IV (2-DOF payload arm, signals G–H): "λ0 = 0.5, K1 = 75I, K2 = 40I,
    # kg = 12, σn = 5000I, M_M = 20, C_M = 5". g = 0 on this arm, so G_M = 0.
    ("bounded", "thesis_2dof_payload"): {
        "lambda0": 0.5,
        "K1": 75.0,
        "K2": 40.0,
        "kg": 12.0,
        "sigma": 5000.0,
        "M_M": 20.0,
        "C_M": 5.0,
        "G_M": 0.0,
        "boundary_layer": 0.05,  # not printed: see BoundedForm
    },
    # Section 5.9, Table IX (2-DOF vertical arm, signals I–J), settings column of the Berghuis
    # group: "ε0 = 0.045, K1 = diag[10, 5], K2 = diag[5, 1], σn = 9000I". ε0 belongs to
    # Whitcomb's law; the Berghuis group keeps λ0 = 0.5 of Table III (as Berghuis in
    # defaults.py, errata C6); kg is not printed (1e4, as the baselines on this arm).
    ("compensator1", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "lambda01": 1.0,  # not printed for Table IX: Table III's
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
    },
    ("compensator2", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "lambda01": 0.5,
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
    },
    ("compensator3", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
    },
    ("bounded", "thesis_2dof_vertical"): {
        "lambda0": 0.5,
        "K1": [10.0, 5.0],
        "K2": [5.0, 1.0],
        "kg": 1.0e4,  # not printed
        "sigma": 9000.0,
        "M_M": 20.0,  # not printed for Table IX: Table IV's bounds (valid for this arm too)
        "C_M": 5.0,  # not printed for Table IX: Table IV's bound
        "G_M": 100.0,  # not printed: ‖g(q)‖ ≤ 9.81·√(9.24² + 1.13²) = 91.3 on this arm
        "boundary_layer": 0.05,  # not printed
    },
}


register_printed_gains(PRINTED_GAINS)


# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------
def _spatial_inertia_map() -> np.ndarray:
    """(6, 6, 10): the spatial inertia (Pinocchio's (linear, angular) order) as a linear map
    of the 10 dynamic parameters [m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (no division by m, so
    it is valid for any, even non-physical, parameter values)."""
    A = np.zeros((6, 6, 10))
    A[0, 0, 0] = A[1, 1, 0] = A[2, 2, 0] = 1.0
    S = np.zeros((3, 3, 3))  # skew(h) = S @ h
    S[0, 1, 2], S[0, 2, 1] = -1.0, 1.0
    S[1, 0, 2], S[1, 2, 0] = 1.0, -1.0
    S[2, 0, 1], S[2, 1, 0] = -1.0, 1.0
    A[:3, 3:, 1:4] = -S
    A[3:, :3, 1:4] = S
    for (i, j), k in {
        (0, 0): 4,
        (0, 1): 5,
        (1, 0): 5,
        (1, 1): 6,
        (0, 2): 7,
        (2, 0): 7,
        (1, 2): 8,
        (2, 1): 8,
        (2, 2): 9,
    }.items():
        A[3 + i, 3 + j, k] = 1.0
    return A.reshape(36, 10)


_PHI_MAP = _spatial_inertia_map()


def estimated_mass_matrix(param: Parameterization, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """M̂(q) of the model whose parameters (in ``param``) are θ, exactly, for any θ.

    For the standard and base parameterizations (θ = π, or θ = π restricted to the base
    columns, the others zero) it is Σ_b J_bᵀ Φ(π̂_b) J_b + diag(armature) with J_b the body
    Jacobians (one kinematics pass); otherwise column by column, M̂ e_k = Y(q, 0, 0, e_k) θ − ĝ.
    """
    kind = getattr(param, "kind", "")
    robot = getattr(param, "robot", None)
    n = param.n
    if kind in ("standard", "base") and robot is not None:
        if kind == "base":
            pi = np.zeros(robot.n_parameters)
            pi[param.idx] = theta
        else:
            pi = np.asarray(theta, dtype=float)
        model, data = robot.model, robot.data
        pin.computeJointJacobians(model, data, q)
        J = np.stack([pin.getJointJacobian(model, data, j, pin.LOCAL) for j in range(1, n + 1)])
        Phi = (_PHI_MAP @ pi[: 10 * n].reshape(n, 10).T).T.reshape(n, 6, 6)
        M = np.einsum("bki,bkj->ij", J, Phi @ J)
        M[np.diag_indices(n)] += pi[10 * n : 11 * n]
        return 0.5 * (M + M.T)
    g_hat = param.gravity(q, theta)
    M = np.column_stack([param.mass_times(q, e_k, theta, g_hat) for e_k in np.eye(n)])
    return 0.5 * (M + M.T)


def _lam(lam0: float, e: np.ndarray) -> tuple[float, float]:
    """λ = λ0 / (1 + ‖e‖) and ‖e‖."""
    ne = norm(e)
    return lam0 / (1.0 + ne), ne


def _lam_dot(lam0: float, e: np.ndarray, ed: np.ndarray) -> float:
    """dλ/dt = −λ0 (eᵀė/‖e‖) / (1 + ‖e‖)² (0 at e = 0, where ‖e‖ is not differentiable)."""
    ne = norm(e)
    if ne == 0.0:
        return 0.0
    return -lam0 * float(e @ ed) / ne / (1.0 + ne) ** 2


_BOUNDS_CACHE: dict[tuple, np.ndarray] = {}


def dynamics_bounds(robot: Robot, *, n_samples: int = 300, seed: int = 0) -> np.ndarray:
    """Sampled row-wise bounds of an arm's dynamics over its joint range, shape (n, 3).

    Row i is (M_M,i, C_M,i, G_M,i) with, over the sampled configurations q,

    * M_M,i = max ‖M(q)[i, :]‖ (so |[M(q) y]_i| ≤ M_M,i ‖y‖),
    * C_M,i = max over unit x, y of |[C(q, x) y]_i| (the spectral norm of the matrix
      Γ_i[k, j] = C(q, e_k)[i, j], so |[C(q, x) y]_i| ≤ C_M,i ‖x‖‖y‖),
    * G_M,i = max |g_i(q)|,

    with ``n_samples`` configurations uniform in the limits (±π where unbounded) plus the
    centre of the limits. These are lower estimates of the true suprema (the thesis arms'
    dynamics depend on one or two angles, so there they are accurate). Cached per robot
    parameters and gravity.
    """
    key = (
        robot.name,
        robot.parameters().tobytes(),
        np.asarray(robot.model.gravity.linear).tobytes(),
        n_samples,
        seed,
    )
    hit = _BOUNDS_CACHE.get(key)
    if hit is not None:
        return hit.copy()
    rng = np.random.default_rng(seed)
    n = robot.n
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    out = np.zeros((n, 3))
    eye = np.eye(n)
    samples = [0.5 * (lo + hi)] + [rng.uniform(lo, hi) for _ in range(n_samples)]
    for q in samples:
        M = robot.M(q)
        out[:, 0] = np.maximum(out[:, 0], np.linalg.norm(M, axis=1))
        out[:, 2] = np.maximum(out[:, 2], np.abs(robot.g(q)))
        Ck = np.stack([robot.C(q, e_k) for e_k in eye])  # Ck[k, i, j] = C(q, e_k)[i, j]
        out[:, 1] = np.maximum(
            out[:, 1], np.linalg.norm(np.transpose(Ck, (1, 0, 2)), ord=2, axis=(1, 2))
        )
    if len(_BOUNDS_CACHE) > 32:
        _BOUNDS_CACHE.clear()
    _BOUNDS_CACHE[key] = out
    return out.copy()


def _mid_mass(robot: Robot) -> np.ndarray:
    lo = np.where(np.isfinite(robot.lower), robot.lower, 0.0)
    hi = np.where(np.isfinite(robot.upper), robot.upper, 0.0)
    m = np.diag(robot.M(0.5 * (lo + hi))).copy()
    return np.maximum(m, 1e-3 * max(float(m.max()), 1e-6))


# ---------------------------------------------------------------------------------------------
# 3.2.1 Acceleration feedback
# ---------------------------------------------------------------------------------------------
class AccelFeedback(AdaptiveController):
    r"""Proposed adaptive law with acceleration feedback, thesis section 3.2.1.

    With e₁ = r − q, e₂ = ṙ − q̇ (the thesis's signs in 3.2.1), ε = ε₀ / (1 + ‖e₁‖),

    .. math::

        \tau &= \hat M(q)\ddot r + \hat C(q, \dot q)\dot r + \hat g(q) + K_1 e_1 + K_2 e_2
               + K_3(\ddot r - \ddot q)
              = W(q, \dot q, \dot r, \ddot r)\,\hat\theta + K_1 e_1 + K_2 e_2
               + K_3(\ddot r - \ddot q)                                            && (3.5)\\
        \dot{\hat\theta} &= k_g\, W^T(q, \dot q, \dot r, \ddot q)\, P(q)^T (e_2 + \epsilon e_1),
              \qquad P(q) = \hat M(q)\,[\hat M(q) + K_3]^{-1}                       && (3.6)

    W(q, v, v_r, a_r) is the Slotine–Li regressor, W θ = M a_r + C(q, v) v_r + g. The control
    law's W has (q, q̇, ṙ, r̈) and the adaptation's W has the **measured** q̈ in place of r̈
    (3.5 prints W(q, q̇, r̈, q̈), 3.6 W(q, q̇, r̈, q̈)): that is the W of the error equation
    (3.8), which is exact,

    .. math::  [\hat M(q) + K_3]\,\dot e_2 = -[C(q,\dot q) e_2 + K_1 e_1 + K_2 e_2
               + W(q, \dot q, \dot r, \ddot q)\tilde\theta], \quad \tilde\theta = \hat\theta -
               \theta^*.                                                         \quad (3.8)

    M̂(q) is the model of θ̂ (:func:`estimated_mass_matrix`), so P depends on θ̂. Lyapunov
    function (3.11), as for Whitcomb's law:

    .. math::  V = \tfrac12 e_1^T K_1 e_1 + \tfrac12 e_2^T M(q) e_2 + \epsilon\, e_1^T M(q) e_2
               + \tfrac12 \tilde\theta^T k_g^{-1} \tilde\theta.

    **What the analysis really gives** (docs/thesis-errata.md, C7): along (3.8),
    M ė₂ = −M M′⁻¹[…] with M′ = M̂ + K3; appendix A1 (a1.3) writes P = M̂M′⁻¹ there, i.e. it
    silently sets M̂ = M. The θ̃ terms of V̇ cancel exactly only when M̂(q) = M(q); otherwise
    V̇ contains (e₂ + εe₁)ᵀ(M̂ − M)M′⁻¹ W θ̃ and V can increase. Also, θ̂ = 0 gives M̂ = 0,
    P = 0 and θ̂' = 0: **θ̂(0) = 0 is an equilibrium of the adaptation** (the law then stays a
    PD law with acceleration feedback). From ½θ* the estimate M̂ soon turns indefinite, M̂ + K3
    passes near singular and the run diverges (3-DOF arm, ABC, kg = 1000: t = 0.39 s; no kg in
    10…1000 converges). **This law therefore adapts by default with** ``adaptation="exact"``,
    the adaptation the Lyapunov function supports for this control law:
    θ̂' = k_g Wᵀ(q, q̇, ṙ, r̈)(e₂ + εe₁). Its closed loop is Whitcomb's on an arm of inertia
    M + K3 (the acceleration feedback adds K3 to the inertia the adaptation sees), and V with
    M + K3 in place of M (:meth:`lyapunov` with ``inertia="augmented"``) has V̇ ≤ 0 under
    Whitcomb's conditions. The printed adaptation (3.6) stays available as the law
    ``accel_printed`` (errata C7).

    τ is affine in the measured q̈, ∂τ/∂q̈ = −K3 (:meth:`dtau_da`); the simulator solves the
    loop (M + K3) q̈ = τ₀ − C q̇ − g exactly.

    Measures q, q̇ and q̈. Gains: K1, K2, K3 (diagonal, > 0), eps0 (> 0), kg (p×p diagonal).
    Printed defaults on the 3-DOF arm (section 5.2, first setting): K1 = diag[65, 50, 25],
    K2 = diag[9, 8, 5], K3 = diag[0.001, 0.06, 0.001], ε₀ = 0.001 (printed negative; second
    setting ε₀ = 0.3, K3 = diag[0.2, 1.9, 0.2]); on the 2-DOF vertical arm (Table IX):
    ε₀ = 0.045, K1 = diag[10, 5], K2 = diag[5, 1]. Not printed: kg (Whitcomb's defaults,
    1000 and 10⁴ — no kg makes the printed adaptation work, errata C7) and Table IX's K3
    (0.001). Generic arms: ``generic_pd``'s K1, K2, K3 = 0.01·diag(M), ε₀ = 0.1, kg = 1.

    Parameters
    ----------
    robot
        The controller's model.
    parameterization
        See :class:`~thesis_ctl.controllers.adaptive.AdaptiveController`.
    adaptation
        ``"exact"`` (default, see above) or ``"printed"`` (3.6 with P(q)ᵀ).
    **gains
        K1, K2, K3, eps0, kg.
    """

    id = "accel"
    title = "Proposed: adaptive control with acceleration feedback K3(r̈ − q̈)"
    default_adaptation = "exact"
    equations = "3.5–3.6, 3.8, 3.11, A1"
    measures = ("q", "v", "a")
    proposed = True
    gain_specs = {
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "K3": Gain("diag", doc="acceleration gain K_3 on r̈ − q̈"),
        "eps0": Gain("scalar", doc="ε₀ of ε(e₁) = ε₀ / (1 + ‖e₁‖)"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }

    def __init__(
        self,
        robot: Robot,
        *,
        parameterization: str | Parameterization = "auto",
        adaptation: str | None = None,
        **gains: Any,
    ):
        adaptation = adaptation or self.default_adaptation
        if adaptation not in ("printed", "exact"):
            from thesis_ctl.errors import ConfigError

            raise ConfigError(f"accel: adaptation must be 'printed' or 'exact', got {adaptation!r}")
        self.adaptation = adaptation
        super().__init__(robot, parameterization=parameterization, **gains)

    @classmethod
    def generic_gains(cls, robot):
        kp, kd = generic_pd(robot)
        return {"K1": kp, "K2": kd, "K3": 0.01 * _mid_mass(robot), "eps0": 0.1, "kg": 1.0}

    def setup(self):
        self._k1 = self.gains["K1"]
        self._k2 = self.gains["K2"]
        self._k3 = self.gains["K3"]
        self._kg = self.gains["kg"]
        self._eps0 = self.gains["eps0"]

    def p_matrix(self, q: np.ndarray, theta_hat: np.ndarray) -> np.ndarray:
        """P(q) = M̂(q)[M̂(q) + K3]⁻¹ for the estimate θ̂."""
        Mh = estimated_mass_matrix(self.param, q, theta_hat)
        # P = M̂ M′⁻¹  ⇔  M′ᵀ Pᵀ = M̂ᵀ  (M′, M̂ symmetric)
        return _solve(Mh + np.diag(self._k3), Mh).T

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        q, v, a = meas.q, meas.v, meas.a
        e1 = r - q
        e2 = rd - v
        eps = self._eps0 / (1.0 + norm(e1))
        W, known = self.param.regress(q, v, rd, rdd)
        tau = W @ z + known + self._k1 * e1 + self._k2 * e2 + self._k3 * (rdd - a)
        s = e2 + eps * e1
        if self.adaptation == "exact":
            zdot = self._kg * (W.T @ s)
        else:
            Wa, _ = self.param.regress(q, v, rd, a)
            Mh = estimated_mass_matrix(self.param, q, z)
            # Pᵀ s = M′⁻¹ M̂ s
            zdot = self._kg * (Wa.T @ _solve(Mh + np.diag(self._k3), Mh @ s))
        return tau, zdot

    def dtau_da(self, t, z, meas, ref):
        return -np.diag(self._k3)

    def lyapunov(self, plant, t, q, v, z, ref, *, inertia: str = "plant"):
        """V of (3.11) with the plant's M (``inertia="plant"``), or with M + K3
        (``"augmented"``, the function for ``adaptation="exact"``)."""
        r, rd, _ = ref
        e1 = r - q
        e2 = rd - v
        eps = self._eps0 / (1.0 + norm(e1))
        M = plant.M(q)
        if inertia == "augmented":
            M = M + np.diag(self._k3)
        th = z - self.theta_star(plant)
        return float(
            0.5 * e1 @ (self._k1 * e1)
            + 0.5 * e2 @ M @ e2
            + eps * e1 @ M @ e2
            + 0.5 * th @ (th / self._kg)
        )

    def lyapunov_rate(self, plant, t, q, v, z, ref, a):
        """V̇ of (3.11) along the closed loop with the printed adaptation, split as
        (V̇ without the θ̃ terms, the θ̃ term that does not cancel):

        V̇ = e₁ᵀK₁e₂ + ½e₂ᵀṀe₂ + ε̇e₁ᵀMe₂ + εe₂ᵀMe₂ + εe₁ᵀṀe₂ − sᵀD(Ce₂ + K₁e₁ + K₂e₂)
             + sᵀ(P − D)W(q, q̇, ṙ, q̈)θ̃,

        s = e₂ + εe₁, D = M(M̂ + K3)⁻¹ (plant's M), P = M̂(M̂ + K3)⁻¹, a = the measured q̈.
        The second part vanishes when M̂ = M (the appendix's tacit assumption).
        """
        r, rd, _ = ref
        e1 = r - q
        e2 = rd - v
        ne = norm(e1)
        eps = self._eps0 / (1.0 + ne)
        eps_dot = 0.0 if ne == 0.0 else -self._eps0 * float(e1 @ e2) / ne / (1.0 + ne) ** 2
        M = plant.M(q)
        C = plant.C(q, v)
        Md = C + C.T  # Ṁ = C + Cᵀ for the Christoffel C
        Mh = estimated_mass_matrix(self.param, q, z)
        Mp = Mh + np.diag(self._k3)
        D = _solve(Mp.T, M.T).T  # M M′⁻¹
        P = _solve(Mp.T, Mh.T).T  # M̂ M′⁻¹
        Wa, _ = self.param.regress(q, v, rd, a)
        th = z - self.theta_star(plant)
        s = e2 + eps * e1
        rest = (
            e1 @ (self._k1 * e2)
            + 0.5 * e2 @ Md @ e2
            + eps_dot * e1 @ M @ e2
            + eps * e2 @ M @ e2
            + eps * e1 @ Md @ e2
            - s @ D @ (C @ e2 + self._k1 * e1 + self._k2 * e2)
        )
        return float(rest), float(s @ (P - D) @ (Wa @ th))


class AccelPrinted(AccelFeedback):
    r"""The acceleration-feedback law with the adaptation **as printed** (3.6):
    θ̂' = k_g Wᵀ(q, q̇, ṙ, q̈) P(q)ᵀ(e₂ + εe₁), P(q) = M̂(q)[M̂(q) + K3]⁻¹.

    Kept to show what the print does (errata C7): from θ̂(0) = 0 the estimate never moves
    (M̂ = 0 ⇒ P = 0), and from ½θ* it diverges on the 3-DOF arm; V (3.11) increases because
    A1's V̇ tacitly sets M̂ = M. Everything else as :class:`AccelFeedback`.
    """

    id = "accel_printed"
    title = "Proposed: acceleration feedback with the printed adaptation 3.6 (P(q)ᵀ; fails)"
    default_adaptation = "printed"
    gains_id = "accel"


def _solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A⁻¹B; the pseudo-inverse if A is singular (M̂ + K3 may be, for an indefinite M̂)."""
    try:
        return np.linalg.solve(A, B)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(A) @ B


# ---------------------------------------------------------------------------------------------
# 3.2.2 Nonlinear compensator, cases 1–3
# ---------------------------------------------------------------------------------------------
class _Sig(NamedTuple):
    """Signals of one evaluation: e = q − r, ė, λ, ‖e‖, the sliding variable S."""

    e: np.ndarray
    ed: np.ndarray
    lam: float
    ne: float
    S: np.ndarray


def _quadratic_form(A: np.ndarray, B: np.ndarray, D: np.ndarray) -> np.ndarray:
    """The symmetric matrix H of Sᵀ A S + Sᵀ B e + eᵀ D e = [S; e]ᵀ H [S; e]."""
    n = A.shape[0]
    H = np.zeros((2 * n, 2 * n))
    H[:n, :n] = 0.5 * (A + A.T)
    H[n:, n:] = 0.5 * (D + D.T)
    H[:n, n:] = 0.5 * B
    H[n:, :n] = 0.5 * B.T
    return H


class _Compensator(AdaptiveController):
    """Shared pieces of the three compensator laws (e = q − r, λ = λ₀₁/(1 + ‖e‖))."""

    proposed = True
    measures = ("q", "v")

    def setup(self):
        g = self.gains
        self._k1 = g["K1"] if "K1" in g else None
        self._k2 = g["K2"]
        self._sig = g["sigma"]
        self._kg = g["kg"]
        self._lam0 = g["lambda0"]
        self._lam01 = g.get("lambda01", g["lambda0"])

    def _signals(self, q, v, ref) -> _Sig:
        raise NotImplementedError

    def _v_weight(self) -> np.ndarray:
        """The diagonal of the position weight of V (K₂ in 3.33, K₁ in 3.35 and 3.37)."""
        return self._k1

    def lyapunov(self, plant, t, q, v, z, ref):
        """V = ½SᵀM(q)S + ½eᵀKe + ½θ̃ᵀk_g⁻¹θ̃ with the plant's M and θ*."""
        sg = self._signals(q, v, ref)
        th = z - self.theta_star(plant)
        return float(
            0.5 * sg.S @ plant.M(q) @ sg.S
            + 0.5 * sg.e @ (self._v_weight() * sg.e)
            + 0.5 * th @ (th / self._kg)
        )


class Compensator1(_Compensator):
    r"""Proposed nonlinear compensator, case 1 (virtual reference), thesis section 3.2.2 (i).

    With e = q − r, the virtual reference (3.20) q̇_r = ṙ − λ₀e, q̈_r = r̈ − λ₀ė,
    S₁ = q̇ − q̇_r = ė + λ₀e, and λ = λ₀₁ / (1 + ‖e‖),

    .. math::

        \tau &= \hat M(q)\ddot q_r + \hat C(q, \dot q - \lambda e)\dot q_r + \hat g(q)
                - \lambda_0 K_2 e - K_2 \dot e - \sigma\|e\|^2 S_1
              = W(q, \dot q - \lambda e, \dot q_r, \ddot q_r)\,\hat\theta - K_2 S_1
                - \sigma \|e\|^2 S_1                                            && (3.19)\\
        \dot{\hat\theta} &= -k_g\, W^T(q, \dot q - \lambda e, \dot q_r, \ddot q_r)\, S_1
                                                                                && (3.21)

    Error equation (exact; 3.28 is garbled): M Ṡ₁ + C(q, q̇)S₁ + λC(q, e)q̇_r + K₂S₁
    + σ‖e‖²S₁ = W θ̃, θ̃ = θ̂ − θ*. Lyapunov function (3.33):

    .. math::  V = \tfrac12 S_1^T M(q) S_1 + \tfrac12 e^T K_2 e + \tfrac12\tilde\theta^T
               k_g^{-1}\tilde\theta,

    .. math::  \dot V = -S_1^T K_2 S_1 + e^T K_2 S_1 - \lambda_0 e^T K_2 e
               - \|e\|^2 S_1^T\sigma S_1 - \lambda S_1^T C(q, e)\dot q_r .

    Readings (errata C8): the velocity argument of Ĉ and of W is q̇ − λe with λ = λ₀₁/(1+‖e‖)
    in both the law and the adaptation (3.19 and 3.21 print q̇ − λ₀e; 3.28 and chapter 5 print
    q̇ − λe, and λ₀₁ appears nowhere else); σ is a diagonal matrix (printed σ_n1 = 9000 I).
    The quadratic part of V̇ is negative definite only if λ₀ > ¼ (for K₂ ∝ I; see
    :meth:`vdot_quadratic`), which Table III meets (λ₀ = 0.5), and so does Table IX with our
    reading λ₀ = 0.5 (errata C6; read as λ₀ = 0.045 it would not).

    Measures q and q̇. Gains: lambda0, lambda01 (> 0), K2 (diagonal), sigma (diagonal), kg.
    Printed defaults on the 2-DOF payload arm (Table III): λ₀ = 0.5, λ₀₁ = 1.0, K2 = 25 I,
    k_g = 15, σ = 9000 I; on the vertical arm (Table IX): K2 = diag[5, 1], σ = 9000, λ₀ = 0.5
    (Table III's; the column's "ε₀ = 0.045" is Whitcomb's, errata C6; λ₀₁ = 1.0 and
    k_g = 10⁴ not printed). Generic arms: K2 = K_d of
    ``generic_pd``, λ₀ = 5 (so λ₀K₂ = K_p), λ₀₁ = 0.5, σ = K₂, k_g = 1.
    """

    id = "compensator1"
    title = "Proposed: nonlinear compensator σ‖e‖²S1, virtual reference (case 1)"
    equations = "3.19–3.21, 3.28, 3.33"
    gain_specs = {
        "lambda0": Gain("scalar", doc="λ₀ of the virtual reference q̇_r = ṙ − λ₀e, S₁ = ė + λ₀e"),
        "lambda01": Gain("scalar", doc="λ₀₁ of λ = λ₀₁/(1 + ‖e‖) in Ĉ(q, q̇ − λe)"),
        "K2": Gain("diag", doc="gain K_2 on S₁ (−λ₀K₂e − K₂ė)"),
        "sigma": Gain("diag", doc="compensator gain σ_n1 of −σ‖e‖²S₁"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        _, kd = generic_pd(robot)
        return {"lambda0": 5.0, "lambda01": 0.5, "K2": kd, "sigma": kd, "kg": 1.0}

    def _signals(self, q, v, ref):
        r, rd, _ = ref
        e = q - r
        ed = v - rd
        lam, ne = _lam(self._lam01, e)
        return _Sig(e, ed, lam, ne, ed + self._lam0 * e)

    def _v_weight(self):
        return self._k2

    def calc(self, t, z, meas, ref):
        q, v = meas.q, meas.v
        _, rd, rdd = ref
        sg = self._signals(q, v, ref)
        qr_d = rd - self._lam0 * sg.e
        qr_dd = rdd - self._lam0 * sg.ed
        W, known = self.param.regress(q, v - sg.lam * sg.e, qr_d, qr_dd)
        tau = W @ z + known - self._k2 * sg.S - (sg.ne * sg.ne) * (self._sig * sg.S)
        return tau, -self._kg * (W.T @ sg.S)

    def lyapunov_rate(self, plant, t, q, v, z, ref):
        """V̇ along the closed loop (the θ̃ terms cancel exactly), from the formula above."""
        sg = self._signals(q, v, ref)
        S, e, k2 = sg.S, sg.e, self._k2
        qr_d = ref[1] - self._lam0 * e
        return float(
            -S @ (k2 * S)
            + e @ (k2 * S)
            - self._lam0 * e @ (k2 * e)
            - sg.ne * sg.ne * S @ (self._sig * S)
            - sg.lam * S @ plant.C(q, e) @ qr_d
        )

    def vdot_quadratic(self, plant, q, rd):
        """H with V̇ ≈ [S₁; e]ᵀH[S₁; e] near e = 0 at (q, ṙ) (λ = λ₀₁; cubic and quartic terms
        dropped; λS₁ᵀC(q, e)q̇_r = λS₁ᵀC(q, ṙ)e + O(‖e‖²)). V̇ ≤ 0 locally iff H ≼ 0."""
        K2 = np.diag(self._k2)
        return _quadratic_form(-K2, K2 - self._lam01 * plant.C(q, rd), -self._lam0 * K2)


class Compensator2(_Compensator):
    r"""Proposed nonlinear compensator, case 2, thesis section 3.2.2 (ii).

    With e = q − r, λ = λ₀₁ / (1 + ‖e‖) (the thesis sets λ₀₁ = λ₀) and S₂ = λ₀ė + λe,

    .. math::

        \tau &= \hat M(q)(\ddot r - \lambda_0\dot e) + \hat C(q, \dot q - \lambda e)\dot r
                + \hat g(q) - K_1 e - K_2\dot e - \sigma\|e\|^2 S_2
              = W(q, \dot q - \lambda e, \dot r, \ddot r - \lambda_0\dot e)\,\hat\theta
                - K_1 e - K_2 \dot e - \sigma\|e\|^2 S_2                   && (3.22–3.23)\\
        \dot{\hat\theta} &= -\lambda_0 k_g\, W^T(q, \dot q - \lambda e, \dot r,
                \ddot r - \lambda_0\dot e)\,S_2                                && (3.24)

    Error equation (3.30): M(ë + λ₀ė) + C(q, q̇)ė + λC(q, e)ṙ + K₁e + K₂ė + σ‖e‖²S₂ = W θ̃.
    Lyapunov function (3.35): V = ½S₂ᵀMS₂ + ½eᵀK₁e + ½θ̃ᵀk_g⁻¹θ̃, and along the loop (θ̃
    terms cancel; λ̇ = dλ/dt)

    .. math::

        \dot V = (\lambda - \lambda_0^2) S_2^T M\dot e + \dot\lambda S_2^T M e
                 + \lambda S_2^T C(q,\dot q) e - \lambda_0\lambda S_2^T C(q, e)\dot r
                 - \lambda_0 S_2^T (K_1 e + K_2\dot e) + \dot e^T K_1 e
                 - \lambda_0 \|e\|^2 S_2^T\sigma S_2 .

    The cross terms (1 − λ₀²)ėᵀK₁e and (λ − λ₀²)S₂ᵀMė do not cancel (errata C9): V̇ ≤ 0 needs
    the matrix of the quadratic part (:meth:`vdot_quadratic`) to be negative definite, which
    holds for Table III's gains (K₂ = 40 dominates ½M) and fails for Table IX's K₂ = diag[5, 1]
    if λ₀ = 0.045 is read from the settings column (the S₂ᵀMS₂ coefficient (λ − λ₀²)/λ₀ ≈ 0.96
    makes it indefinite) — one reason we keep λ₀ = 0.5 there (errata C6).

    Measures q and q̇. Gains: lambda0, lambda01, K1, K2, sigma (diagonal), kg. Printed
    defaults on the 2-DOF payload arm (Table III): λ₀ = λ₀₁ = 0.5, K1 = 75 I, K2 = 40 I,
    k_g = 15, σ = 9000 I; on the vertical arm (Table IX): K1 = diag[10, 5], K2 = diag[5, 1],
    σ = 9000, λ₀ = λ₀₁ = 0.5 (Table III's, errata C6; k_g = 10⁴ not printed). Generic arms:
    ``generic_pd``'s K1, K2, λ₀ = λ₀₁ = 0.5, σ = K₂, k_g = 1.
    """

    id = "compensator2"
    title = "Proposed: nonlinear compensator, S2 = λ0 ė + λ e (case 2)"
    equations = "3.22–3.24, 3.30, 3.35"
    gain_specs = {
        "lambda0": Gain("scalar", doc="λ₀ of S₂ = λ₀ė + λe and of r̈ − λ₀ė"),
        "lambda01": Gain("scalar", doc="λ₀₁ of λ = λ₀₁/(1 + ‖e‖) (the thesis: λ₀₁ = λ₀)"),
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "sigma": Gain("diag", doc="compensator gain σ_n2 of −σ‖e‖²S₂"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        kp, kd = generic_pd(robot)
        return {"lambda0": 0.5, "lambda01": 0.5, "K1": kp, "K2": kd, "sigma": kd, "kg": 1.0}

    def _signals(self, q, v, ref):
        r, rd, _ = ref
        e = q - r
        ed = v - rd
        lam, ne = _lam(self._lam01, e)
        return _Sig(e, ed, lam, ne, self._lam0 * ed + lam * e)

    def calc(self, t, z, meas, ref):
        q, v = meas.q, meas.v
        _, rd, rdd = ref
        sg = self._signals(q, v, ref)
        W, known = self.param.regress(q, v - sg.lam * sg.e, rd, rdd - self._lam0 * sg.ed)
        tau = (
            W @ z
            + known
            - self._k1 * sg.e
            - self._k2 * sg.ed
            - (sg.ne * sg.ne) * (self._sig * sg.S)
        )
        return tau, (-self._lam0) * self._kg * (W.T @ sg.S)

    def lyapunov_rate(self, plant, t, q, v, z, ref):
        """V̇ along the closed loop (θ̃ terms cancel exactly), from the formula above."""
        sg = self._signals(q, v, ref)
        S, e, ed, lam, l0 = sg.S, sg.e, sg.ed, sg.lam, self._lam0
        M = plant.M(q)
        return float(
            (lam - l0 * l0) * S @ M @ ed
            + _lam_dot(self._lam01, e, ed) * S @ M @ e
            + lam * S @ plant.C(q, v) @ e
            - l0 * lam * S @ plant.C(q, e) @ ref[1]
            - l0 * S @ (self._k1 * e + self._k2 * ed)
            + ed @ (self._k1 * e)
            - l0 * sg.ne * sg.ne * S @ (self._sig * S)
        )

    def vdot_quadratic(self, plant, q, rd):
        """H with V̇ ≈ [S₂; e]ᵀH[S₂; e] near e = 0 at (q, ṙ): λ = λ₀₁, ė = (S₂ − λe)/λ₀, q̇ ≈ ṙ,
        cubic and quartic terms dropped. V̇ ≤ 0 locally iff H ≼ 0."""
        M = plant.M(q)
        K1, K2 = np.diag(self._k1), np.diag(self._k2)
        l0, lam = self._lam0, self._lam01
        c = (lam - l0 * l0) / l0
        A = -K2 + c * M
        B = lam * K2 - c * lam * M + (1.0 / l0 - l0) * K1 + lam * (1.0 - l0) * plant.C(q, rd)
        return _quadratic_form(A, B, -(lam / l0) * K1)


class Compensator3(_Compensator):
    r"""Proposed nonlinear compensator, case 3 (Berghuis + compensator), section 3.2.2 (iii).

    With e = q − r, λ = λ₀ / (1 + ‖e‖) and S₃ = ė + λe,

    .. math::

        \tau &= \hat M(q)\ddot r + \hat C(q, \dot q - \lambda e)\dot r + \hat g(q)
                - K_1 e - K_2\dot e - \sigma\|e\|^2 S_3
              = W(q, \dot q - \lambda e, \dot r, \ddot r)\,\hat\theta - K_1 e - K_2\dot e
                - \sigma\|e\|^2 S_3                                            && (3.25–3.26)\\
        \dot{\hat\theta} &= -k_g\, W^T(q, \dot q - \lambda e, \dot r, \ddot r)\, S_3 && (3.27)

    Error equation (3.31): M ë + C(q, q̇)ė + λC(q, e)ṙ + K₁e + K₂ė + σ‖e‖²S₃ = W θ̃.
    Lyapunov function (3.37): V = ½S₃ᵀMS₃ + ½eᵀK₁e + ½θ̃ᵀk_g⁻¹θ̃, with (θ̃ terms cancel,
    C(q, e)ṙ = C(q, ṙ)e)

    .. math::

        \dot V = -S_3^T (K_2 - \lambda M) S_3 + \lambda S_3^T (K_2 - \lambda M) e
                 - \lambda e^T K_1 e + \dot\lambda S_3^T M e + \lambda S_3^T C(q, \dot e) e
                 - \|e\|^2 S_3^T\sigma S_3 ,

    Berghuis's V̇ plus −‖e‖²S₃ᵀσS₃: negative near e = ė = 0 when its quadratic part
    (:meth:`vdot_quadratic`) is negative definite (checked for Tables III and IX in the errata,
    C10).

    Measures q and q̇. Gains: lambda0, K1, K2, sigma (diagonal), kg. Printed defaults on the
    2-DOF payload arm (Table III): λ₀ = 0.5, K1 = 75 I, K2 = 40 I, k_g = 15, σ = 9000 I; on
    the vertical arm (Table IX): K1 = diag[10, 5], K2 = diag[5, 1], σ = 9000, λ₀ = 0.5
    (Table III's, errata C6; k_g = 10⁴ not printed). Generic arms: ``generic_pd``'s K1, K2,
    λ₀ = 0.5, σ = K₂, k_g = 1.
    """

    id = "compensator3"
    title = "Proposed: Berghuis's law + nonlinear compensator σ‖e‖²S3 (case 3)"
    equations = "3.25–3.27, 3.31, 3.37"
    gain_specs = {
        "lambda0": Gain("scalar", doc="λ₀ of λ = λ₀/(1 + ‖e‖), S₃ = ė + λe"),
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "sigma": Gain("diag", doc="compensator gain σ_n3 of −σ‖e‖²S₃"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        kp, kd = generic_pd(robot)
        return {"lambda0": 0.5, "K1": kp, "K2": kd, "sigma": kd, "kg": 1.0}

    def _signals(self, q, v, ref):
        r, rd, _ = ref
        e = q - r
        ed = v - rd
        lam, ne = _lam(self._lam0, e)
        return _Sig(e, ed, lam, ne, ed + lam * e)

    def calc(self, t, z, meas, ref):
        q, v = meas.q, meas.v
        _, rd, rdd = ref
        sg = self._signals(q, v, ref)
        W, known = self.param.regress(q, v - sg.lam * sg.e, rd, rdd)
        tau = (
            W @ z
            + known
            - self._k1 * sg.e
            - self._k2 * sg.ed
            - (sg.ne * sg.ne) * (self._sig * sg.S)
        )
        return tau, -self._kg * (W.T @ sg.S)

    def lyapunov_rate(self, plant, t, q, v, z, ref):
        """V̇ along the closed loop (θ̃ terms cancel exactly), from the formula above."""
        return _case3_rate(self, plant, q, self._signals(q, v, ref))

    def vdot_quadratic(self, plant, q, rd):
        """H with V̇ ≈ [S₃; e]ᵀH[S₃; e] near e = 0 (λ = λ₀; λ̇ and C(q, ė)e terms are cubic).
        V̇ ≤ 0 locally iff H ≼ 0."""
        return _case3_quadratic(self, plant, q)


def _case3_rate(law, plant, q, sg: _Sig) -> float:
    """Case 3's V̇ (θ̃ terms cancelled), shared by the bounded form."""
    M = plant.M(q)
    S, e, ed, lam = sg.S, sg.e, sg.ed, sg.lam
    A = np.diag(law._k2) - lam * M
    return float(
        -S @ A @ S
        + lam * S @ A @ e
        - lam * e @ (law._k1 * e)
        + _lam_dot(law._lam0, e, ed) * S @ M @ e
        + lam * S @ plant.C(q, ed) @ e
        - sg.ne * sg.ne * S @ (law._sig * S)
    )


def _case3_quadratic(law, plant, q) -> np.ndarray:
    lam = law._lam0
    A = np.diag(law._k2) - lam * plant.M(q)
    return _quadratic_form(-A, lam * A, -lam * np.diag(law._k1))


# ---------------------------------------------------------------------------------------------
# 3.2.3 Bounded form
# ---------------------------------------------------------------------------------------------
class BoundedForm(Controller):
    r"""Proposed "bounded form", thesis section 3.2.3, read as adaptive **bounding**.

    The print (3.39) is not implementable as written: it takes norms of matrices that multiply
    vectors (‖M̂(q)‖ r̈, K₁‖e‖), and its "parameters" θ*(q) = [M11 M12 M22 C11 C12 C21 C22]
    (5.15) are state-dependent, so θ̃' ≠ θ̂' and A3's V̇ (which drops θ̇*) is wrong for them.
    The reading consistent with A3 — whose V, Q and region are exactly those of case 3 — and
    with the text ("the estimation is the upper bound of the parameter rather than the
    parameter itself", "the estimated value of M_M and C_M", Figs. 5.70–5.71) estimates
    constant **bounds** of the dynamics, here one set per joint (row) i (errata C11):

    .. math::

        |[M(q) y]_i| \le M_{M,i}\|y\|, \qquad |[C(q, x) y]_i| \le C_{M,i}\|x\|\|y\|,
        \qquad |g_i(q)| \le G_{M,i}.

    With e = q − r, λ = λ₀/(1 + ‖e‖), v_λ = q̇ − λe, S = ė + λe, the regressor of the bounds
    φ = [‖r̈‖, ‖v_λ‖‖ṙ‖, 1]ᵀ (the "W(‖q̇ − λe‖, ṙ, r̈)" of 3.39), θ̂_i = [M̂_M,i, Ĉ_M,i,
    Ĝ_M,i] and ρ̂_i = φᵀθ̂_i:

    .. math::

        \tau_i &= -[K_1 e]_i - [K_2\dot e]_i - \|e\|^2 [\sigma S]_i
                  - \hat\rho_i\, \frac{S_i}{\max(|S_i|, \delta)}                 && (3.39)\\
        \dot{\hat\theta}_i &= \operatorname{Proj}_{[0,\ \theta_{\max,i}]}\Big(k_g\,
                  \varphi\, \frac{S_i^2}{\max(|S_i|, \delta)}\Big),
                  \qquad \theta_{\max,i} = [M_M, C_M, G_M]_i                       && (3.40)

    The model term Δ = M(q)r̈ + C(q, v_λ)ṙ + g(q) (what 3.39's ‖M̂‖r̈ + ‖Ĉ‖ṙ + ĝ stands for)
    is unknown, with |Δ_i| ≤ φᵀθ*_i for the true bounds θ*. The closed loop is case 3's with
    the right-hand side −Δ − [ρ̂_i S_i/max(|S_i|, δ)], and V (3.42) = ½SᵀMS + ½eᵀK₁e +
    ½θ̃ᵀk_g⁻¹θ̃, θ̃ = θ̂ − θ*, has

    .. math::

        \dot V \le \dot V_{\text{case 3}}\big|_{\tilde\theta = 0}
              + \sum_i \varphi^T\theta^*_i\Big(|S_i| - \frac{S_i^2}{\max(|S_i|,\delta)}\Big)
              \le \dot V_{\text{case 3}} + \tfrac{\delta}{4}\sum_i\varphi^T\theta^*_i

    (exactly the form of 3.43 for δ = 0, i.e. sgn(S_i); the projection keeps θ̂ in
    [0, θ_max] — aim (i) of section 3.2, "prevented from going out of bounds" — and only
    removes terms from V̇ when θ* ≤ θ_max). The printed M_M = 20, C_M = 5 (Table IV) are these
    limits θ_max (for every row: a row bound never exceeds the matrix bound); they also make
    (3.32) hold for Table IV's gains (λ₀ = 0.5 < K₂/(3M_M + 2C_M) = 0.571).

    This differs materially from the print: no regressor of M, C, g is used (the law is
    model-free), the bound terms act along sgn S_i rather than along r̈ and ṙ (only a term
    along S can dominate SᵀΔ for an unknown Δ), and the bounds are per joint (the thesis's
    two scalars M_M, C_M with the unit vector S/‖S‖ put the whole bound on every joint and
    diverge on ur5 and the Panda, whose wrist inertias are 100× smaller than the shoulder's).
    δ (``boundary_layer``) replaces sgn S_i by sat(S_i/δ): δ = 0 is the exact law
    (discontinuous; it chatters with a fixed step), δ > 0 makes it Lipschitz, with slope
    ρ̂_i/δ ≤ φᵀθ_max,i/δ (bounded thanks to the projection).

    Measures q and q̇. Gains: lambda0, K1, K2, sigma (diagonal), kg (3n×3n diagonal; state
    order M̂_M,1..n, Ĉ_M,1..n, Ĝ_M,1..n), M_M, C_M, G_M (≥ 0, scalar or per joint: the limits
    θ_max), boundary_layer (δ ≥ 0). Printed defaults on the 2-DOF payload arm (Table IV):
    λ₀ = 0.5, K1 = 75 I, K2 = 40 I, k_g = 12, σ = 5000 I, M_M = 20, C_M = 5 (G_M = 0: g ≡ 0
    on that arm; δ = 0.05 is not printed). Generic arms: the PD gains of ``generic_pd``,
    σ = K₂, k_g = 1, limits twice the sampled bounds of the controller's model, δ = 0.05.
    """

    id = "bounded"
    title = "Proposed: bounded form — adaptive bounds M_M, C_M, G_M (norm-based)"
    equations = "3.39–3.43, A3"
    measures = ("q", "v")
    smooth = False
    adaptive = True
    proposed = True
    gain_specs = {
        "lambda0": Gain("scalar", doc="λ₀ of λ = λ₀/(1 + ‖e‖), S = ė + λe"),
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "sigma": Gain("diag", doc="compensator gain σ_n of −σ‖e‖²S"),
        "kg": Gain("param", doc="adaptation gain k_g of the bounds (3n×3n diagonal)"),
        "M_M": Gain("diag", "nonnegative", doc="upper limit of the estimates of M's row bounds"),
        "C_M": Gain("diag", "nonnegative", doc="upper limit of the estimates of C's row bounds"),
        "G_M": Gain("diag", "nonnegative", doc="upper limit of the estimates of |g_i(q)|"),
        "boundary_layer": Gain(
            "scalar", "nonnegative", doc="δ: minimum width of sat(S_i/δ_i) (0 = sgn S_i)"
        ),
    }

    @classmethod
    def generic_gains(cls, robot):
        kp, kd = generic_pd(robot)
        bounds = dynamics_bounds(robot)
        return {
            "lambda0": 0.5,
            "K1": kp,
            "K2": kd,
            "sigma": kd,
            "kg": 1.0,
            # limits: twice the sampled row bounds of the controller's model
            "M_M": 2.0 * bounds[:, 0],
            "C_M": 2.0 * bounds[:, 1],
            "G_M": 2.0 * bounds[:, 2],
            "boundary_layer": 0.05,
        }

    def _setup_parameterization(self, gains):
        self.p = 3 * self.n
        self.parameter_names = [
            f"{b}[{j}]" for b in ("M_M", "C_M", "G_M") for j in self.robot.joint_names
        ]

    def setup(self):
        g = self.gains
        self._k1 = g["K1"]
        self._k2 = g["K2"]
        self._sig = g["sigma"]
        self._kg = g["kg"]
        self._lam0 = g["lambda0"]
        self._tmax = np.concatenate([g["M_M"], g["C_M"], g["G_M"]])
        self._delta = g["boundary_layer"]

    def state_blocks(self):
        return {"theta_hat": self.p}

    def initial_state(self, q0, v0, ref0, theta_hat0=None):
        """θ̂(0) as given (default 0): the initial bound estimates."""
        z = np.zeros(self.p)
        if theta_hat0 is not None:
            z[:] = theta_hat0
        return z

    def theta_star(self, plant):
        """The plant's row bounds, in the state's order (sampled: :func:`dynamics_bounds`)."""
        return dynamics_bounds(plant).T.reshape(-1)

    def _signals(self, q, v, ref) -> tuple[_Sig, np.ndarray]:
        r, rd, rdd = ref
        e = q - r
        ed = v - rd
        lam, ne = _lam(self._lam0, e)
        phi = np.array([norm(rdd), norm(v - lam * e) * norm(rd), 1.0])
        return _Sig(e, ed, lam, ne, ed + lam * e), phi

    def _layer(self, S):
        """(S_i / max(|S_i|, δ), S_i² / max(|S_i|, δ)), with 0/0 = 0."""
        den = np.maximum(np.abs(S), self._delta)
        safe = np.where(den > 0.0, den, 1.0)
        return np.where(den > 0.0, S / safe, 0.0), np.where(den > 0.0, S * S / safe, 0.0)

    def calc(self, t, z, meas, ref):
        sg, phi = self._signals(meas.q, meas.v, ref)
        rho = phi @ z.reshape(3, self.n)  # ρ̂_i = φᵀθ̂_i
        unit, sq = self._layer(sg.S)
        tau = (
            -self._k1 * sg.e - self._k2 * sg.ed - (sg.ne * sg.ne) * (self._sig * sg.S) - rho * unit
        )
        rate = self._kg * np.outer(phi, sq).reshape(-1)
        rate = np.where((z >= self._tmax) & (rate > 0.0), 0.0, rate)
        return tau, rate

    def lyapunov(self, plant, t, q, v, z, ref):
        """V (3.42) = ½SᵀM(q)S + ½eᵀK₁e + ½θ̃ᵀk_g⁻¹θ̃, θ̃ = θ̂ − (the plant's bounds)."""
        sg, _ = self._signals(q, v, ref)
        th = z - self.theta_star(plant)
        return float(
            0.5 * sg.S @ plant.M(q) @ sg.S
            + 0.5 * sg.e @ (self._k1 * sg.e)
            + 0.5 * th @ (th / self._kg)
        )

    def lyapunov_bound(self, plant, t, q, v, z, ref):
        """The bound on V̇ derived above: case 3's V̇ (θ̃ = 0, σ term included) plus
        Σ_i φᵀθ*_i(|S_i| − S_i²/max(|S_i|, δ)); valid while |Δ_i| ≤ φᵀθ*_i and θ̂ ≤ θ_max."""
        sg, phi = self._signals(q, v, ref)
        _, sq = self._layer(sg.S)
        rho_star = phi @ self.theta_star(plant).reshape(3, self.n)
        return _case3_rate(self, plant, q, sg) + float(rho_star @ (np.abs(sg.S) - sq))

    def vdot_quadratic(self, plant, q, rd):
        """The quadratic part of V̇ near e = 0 (that of case 3): V̇ ≤ 0 locally iff H ≼ 0 (up
        to the boundary-layer residual)."""
        return _case3_quadratic(self, plant, q)

    def model_term(self, plant, q, v, ref):
        """Δ = M(q)r̈ + C(q, v_λ)ṙ + g(q) of the plant and its bounds φᵀθ*_i (per joint)."""
        sg, phi = self._signals(q, v, ref)
        _, rd, rdd = ref
        delta = plant.M(q) @ rdd + plant.C(q, v - sg.lam * sg.e) @ rd + plant.g(q)
        return delta, phi @ self.theta_star(plant).reshape(3, self.n)


#: The laws of this module, in the order ``thesis-ctl list`` prints them.
LAWS: tuple = (AccelFeedback, AccelPrinted, Compensator1, Compensator2, Compensator3, BoundedForm)
