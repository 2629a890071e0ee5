"""The proposed adaptive law with acceleration feedback, thesis section 3.2.1 (eqs. 3.5–3.11, A1).

:class:`AccelFeedback` (``accel``) adapts as its Lyapunov function requires;
:class:`AccelPrinted` (``accel_printed``) keeps the printed adaptation with
P(q) = M̂(M̂ + K3)⁻¹, which cannot adapt from θ̂(0) = 0 (errata C7 in docs/thesis-errata.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from thesis_ctl.controllers.adaptive import AdaptiveController
from thesis_ctl.controllers.base import Gain, norm
from thesis_ctl.controllers.dynamics import estimated_mass_matrix
from thesis_ctl.errors import ConfigError
from thesis_ctl.parameters import Parameterization
from thesis_ctl.robot import Robot

__all__ = ["AccelFeedback", "AccelPrinted"]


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
    M + K3 in place of M (:meth:`lyapunov` with ``form="augmented"``) has V̇ ≤ 0 under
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
    (0.001). Generic arms (``tuning.design.law_gains``): K1 = ω²D_c, K2 = 2ζωD, K3 = 0.01D,
    ε₀ = 0.1, k_g from τ_a.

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
    lyapunov_forms = ("plant", "augmented")  # (3.11) with M, or with M + K3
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
            raise ConfigError(f"accel: adaptation must be 'printed' or 'exact', got {adaptation!r}")
        self.adaptation = adaptation
        super().__init__(robot, parameterization=parameterization, **gains)

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # K1 = ω²D_c, K2 = 2ζωD, K3 = 0.01D, k_g from τ_a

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

    def lyapunov(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V of (3.11) with the plant's M (``form="plant"``), or with M + K3
        (``"augmented"``, the function for ``adaptation="exact"``)."""
        form = self._lyapunov_form(form)
        r, rd, _ = ref
        e1 = r - q
        e2 = rd - v
        eps = self._eps0 / (1.0 + norm(e1))
        M = plant.M(q)
        if form == "augmented":
            M = M + np.diag(self._k3)
        th = z - self.theta_star(plant)
        return float(
            0.5 * e1 @ (self._k1 * e1)
            + 0.5 * e2 @ M @ e2
            + eps * e1 @ M @ e2
            + 0.5 * th @ (th / self._kg)
        )

    def lyapunov_rate(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V̇ of (3.11) (``form="plant"``, the only one derived) along the closed loop with this
        law's adaptation: the sum of the two parts of :meth:`lyapunov_rate_parts`. Needs the
        plant's q̈ ``a``."""
        rest, theta_term = self.lyapunov_rate_parts(plant, t, q, v, z, ref, a=a, form=form)
        return rest + theta_term

    def lyapunov_rate_parts(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V̇ of (3.11) along the closed loop, split as (V̇ without the θ̃ terms, the θ̃ terms):

        V̇ = e₁ᵀK₁e₂ + ½e₂ᵀṀe₂ + ε̇e₁ᵀMe₂ + εe₂ᵀMe₂ + εe₁ᵀṀe₂ − sᵀD(Ce₂ + K₁e₁ + K₂e₂)
             + θ̃ᵀk_g⁻¹θ̂' − sᵀD W(q, q̇, ṙ, q̈)θ̃,

        s = e₂ + εe₁, D = M(M̂ + K3)⁻¹ (plant's M), P = M̂(M̂ + K3)⁻¹, W(q, q̇, ṙ, q̈) with
        a = the plant's q̈. With the printed adaptation (3.6) the θ̃ terms are
        sᵀ(P − D)W(q, q̇, ṙ, q̈)θ̃, which vanishes when M̂ = M (the appendix's tacit assumption);
        with ``adaptation="exact"`` they are θ̃ᵀWᵀ(q, q̇, ṙ, r̈)s − sᵀD W(q, q̇, ṙ, q̈)θ̃.
        Arguments as :meth:`lyapunov` (``form="plant"`` only).
        """
        self._lyapunov_form(form, ("plant",))
        if a is None:
            raise ConfigError(f"{self.id}: the Lyapunov rate needs the plant's q̈ (a=...)")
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
        if self.adaptation == "printed":
            return float(rest), float(s @ (P - D) @ (Wa @ th))
        W, _ = self.param.regress(q, v, rd, ref[2])
        return float(rest), float(th @ (W.T @ s) - s @ D @ (Wa @ th))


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
