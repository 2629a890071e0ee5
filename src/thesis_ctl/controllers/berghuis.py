"""Berghuis, Ortega and Nijmeijer [7]: robust adaptive control (thesis eqs. 3.3–3.4)."""

from __future__ import annotations

from thesis_ctl.controllers.adaptive import AdaptiveController
from thesis_ctl.controllers.base import Gain, norm

__all__ = ["Berghuis"]


class Berghuis(AdaptiveController):
    r"""Robust adaptive control of Berghuis et al. [7], thesis section 3.1.1.

    With e = q − r, λ = λ₀ / (1 + ‖e‖) and the sliding variable S = ė + λe,

    .. math::

        \tau &= \hat M(q)\ddot r + \hat C(q, \dot q - \lambda e)\dot r + \hat g(q)
                - K_1 e - K_2 \dot e
              = W(q, \dot q - \lambda e, \dot r, \ddot r)\,\hat\theta - K_1 e - K_2\dot e
              && (3.3)\\
        \dot{\hat\theta} &= -k_g\, W^T(q, \dot q - \lambda e, \dot r, \ddot r)\, S   && (3.4)

    W is the Slotine–Li regressor Y(q, v, v_r, a_r) at v = q̇ − λe, v_r = ṙ, a_r = r̈: the
    measured velocity enters only through C(q, q̇ − λe), which is what makes the law robust to
    velocity noise. **Sign:** the thesis prints (3.4) with +k_g; with e = q − r and τ containing
    +Wθ̂, the error equation is M ë + C ė + λC(q, e)ṙ + K1 e + K2 ė = W θ̃ (θ̃ = θ̂ − θ*, compare
    3.31), and V̇ is free of θ̃ only with −k_g (as in 3.21 and 3.27, and in [7]); see
    docs/thesis-errata.md. Lyapunov function (the form of 3.37, from [7]):

    .. math::  V = \tfrac12 S^T M(q) S + \tfrac12 e^T K_1 e + \tfrac12 \tilde\theta^T k_g^{-1}
               \tilde\theta

    Measures q and q̇. Gains: K1, K2 (diagonal, > 0), lambda0 (> 0), kg (p×p diagonal, > 0).
    Printed defaults on the 2-DOF payload arm (section 5.3, the settings of [7]): λ₀ = 0.5,
    K1 = 75 I, K2 = 40 I, k_g = 15.
    """

    id = "berghuis"
    title = "Berghuis et al. [7] robust adaptive control (baseline)"
    equations = "3.3–3.4"
    measures = ("q", "v")
    gain_specs = {
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "lambda0": Gain("scalar", doc="λ₀ of λ = λ₀ / (1 + ‖e‖)"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }
    lyapunov_forms = ("3.37",)  # [7]'s V, the form of 3.37

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # K1 = ω²D_c, K2 = 2ζωD, λ₀ = 0.5, k_g from τ_a

    def setup(self):
        self._k1 = self.gains["K1"]
        self._k2 = self.gains["K2"]
        self._kg = self.gains["kg"]
        self._lam0 = self.gains["lambda0"]

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        q, v = meas.q, meas.v
        e = q - r
        ed = v - rd
        lam = self._lam0 / (1.0 + norm(e))
        W, tau_known = self.param.regress(q, v - lam * e, rd, rdd)
        tau = W @ z + tau_known - self._k1 * e - self._k2 * ed
        zdot = -self._kg * (W.T @ (ed + lam * e))
        return tau, zdot

    def lyapunov(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V = ½SᵀM(q)S + ½eᵀK₁e + ½θ̃ᵀk_g⁻¹θ̃ with the plant's M(q) and θ*."""
        self._lyapunov_form(form)
        r, rd, _ = ref
        e = q - r
        ed = v - rd
        lam = self._lam0 / (1.0 + norm(e))
        S = ed + lam * e
        th = z - self.theta_star(plant)
        return float(
            0.5 * S @ plant.M(q) @ S + 0.5 * e @ (self._k1 * e) + 0.5 * th @ (th / self._kg)
        )
