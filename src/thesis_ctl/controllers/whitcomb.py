"""Whitcomb, Rizzi and Koditschek [84]: adaptive model-based control (thesis eqs. 3.1–3.2)."""

from __future__ import annotations

from thesis_ctl.controllers.adaptive import AdaptiveController
from thesis_ctl.controllers.base import Gain, norm

__all__ = ["Whitcomb"]


class Whitcomb(AdaptiveController):
    r"""Adaptive model-based control of Whitcomb et al. [84], thesis section 3.1.1.

    With e₁ = r − q, e₂ = ṙ − q̇ (the thesis's sign convention in 3.1–3.2),

    .. math::

        \tau &= \hat M(q)\ddot r + \hat C(q, \dot q)\dot r + \hat g(q) + K_1 e_1 + K_2 e_2
              = W(q, \dot q, \dot r, \ddot r)\,\hat\theta + K_1 e_1 + K_2 e_2      && (3.1)\\
        \dot{\hat\theta} &= k_g\, W^T(q, \dot q, \dot r, \ddot r)\,(e_2 + \epsilon e_1),
              \qquad \epsilon(e_1) = \frac{\epsilon_0}{1 + \|e_1\|}                  && (3.2)

    W is the Slotine–Li regressor Y(q, v, v_r, a_r) at v = q̇, v_r = ṙ, a_r = r̈ (Pinocchio's
    Christoffel C, or the thesis's hand regressor on a thesis arm). Lyapunov function (3.11):

    .. math::

        V = \tfrac12 e_1^T K_1 e_1 + \tfrac12 e_2^T M(q) e_2 + \epsilon\, e_1^T M(q) e_2
            + \tfrac12 \tilde\theta^T k_g^{-1} \tilde\theta, \qquad \tilde\theta = \hat\theta -
            \theta^*

    with V̇ ≤ −ε λ_m(Q_n)‖e‖² (3.12) under the gain conditions of appendix A1.

    Measures q and q̇. Gains: K1, K2 (diagonal, > 0), eps0 (> 0), kg (p×p diagonal, > 0).
    Printed defaults on the 3-DOF arm (section 5.2): K1 = diag[65, 50, 25], K2 = diag[9, 8, 5],
    ε₀ = 0.001 (printed with negative signs; see docs/thesis-errata.md); kg is not printed.
    """

    id = "whitcomb"
    title = "Whitcomb et al. [84] adaptive model-based control (baseline)"
    equations = "3.1–3.2, 3.11"
    measures = ("q", "v")
    gain_specs = {
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "eps0": Gain("scalar", doc="ε₀ of ε(e₁) = ε₀ / (1 + ‖e₁‖)"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }
    lyapunov_forms = ("3.11",)

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # K1 = ω²D_c, K2 = 2ζωD, ε₀ = 0.1, k_g from τ_a

    def setup(self):
        self._k1 = self.gains["K1"]
        self._k2 = self.gains["K2"]
        self._kg = self.gains["kg"]
        self._eps0 = self.gains["eps0"]

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        q, v = meas.q, meas.v
        e1 = r - q
        e2 = rd - v
        eps = self._eps0 / (1.0 + norm(e1))
        W, tau_known = self.param.regress(q, v, rd, rdd)
        tau = W @ z + tau_known + self._k1 * e1 + self._k2 * e2
        zdot = self._kg * (W.T @ (e2 + eps * e1))
        return tau, zdot

    def lyapunov(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V of (3.11) with the plant's M(q) and θ̃ = θ̂ − θ*."""
        self._lyapunov_form(form)
        r, rd, _ = ref
        e1 = r - q
        e2 = rd - v
        eps = self._eps0 / (1.0 + norm(e1))
        M = plant.M(q)
        th = z - self.theta_star(plant)
        return float(
            0.5 * e1 @ (self._k1 * e1)
            + 0.5 * e2 @ M @ e2
            + eps * e1 @ M @ e2
            + 0.5 * th @ (th / self._kg)
        )
