"""The proposed nonlinear compensator laws, thesis section 3.2.2 (eqs. 3.19–3.38, A2).

Berghuis's robust adaptive law with the nonlinear compensator −σ‖e‖²S and three sliding
surfaces: :class:`Compensator1`, :class:`Compensator2`, :class:`Compensator3`
(``compensator1..3``). Departures from the print: errata C8–C10 in docs/thesis-errata.md.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from thesis_ctl.controllers.adaptive import AdaptiveController
from thesis_ctl.controllers.base import Gain, norm

__all__ = ["Compensator1", "Compensator2", "Compensator3"]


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

    def lyapunov(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V = ½SᵀM(q)S + ½eᵀKe + ½θ̃ᵀk_g⁻¹θ̃ with the plant's M and θ*."""
        self._lyapunov_form(form)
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
    k_g = 10⁴ not printed). Generic arms (:func:`thesis_ctl.tuning.design.law_gains`):
    K2 = σ = 2ζωD, λ₀ = 1 (4 × the bound λ₀ > ¼: the virtual reference's −λ₀M̂(θ̂)ė is a
    damping through the estimate, and M̂(θ̂) overshoots M from θ̂(0) = 0; errata G4),
    λ₀₁ = 0.5, the per-parameter k_g,j = 1/(τ_a·max (YᵀK2⁻¹Y)_jj).
    """

    id = "compensator1"
    title = "Proposed: nonlinear compensator σ‖e‖²S1, virtual reference (case 1)"
    equations = "3.19–3.21, 3.28, 3.33"
    lyapunov_forms = ("3.33",)
    gain_specs = {
        "lambda0": Gain("scalar", doc="λ₀ of the virtual reference q̇_r = ṙ − λ₀e, S₁ = ė + λ₀e"),
        "lambda01": Gain("scalar", doc="λ₀₁ of λ = λ₀₁/(1 + ‖e‖) in Ĉ(q, q̇ − λe)"),
        "K2": Gain("diag", doc="gain K_2 on S₁ (−λ₀K₂e − K₂ė)"),
        "sigma": Gain("diag", doc="compensator gain σ_n1 of −σ‖e‖²S₁"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # λ₀ = 1, λ₀₁ = ½, K2 = σ = 2ζωD, k_g from τ_a (G4)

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

    def lyapunov_rate(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V̇ along the closed loop (the θ̃ terms cancel exactly), from the formula above."""
        self._lyapunov_form(form)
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
    σ = 9000, λ₀ = λ₀₁ = 0.5 (Table III's, errata C6; k_g = 10⁴ not printed). Generic arms
    (:func:`thesis_ctl.tuning.design.law_gains`): K1 = ω²D_c + ωB, K2 = σ = 2ζωD,
    λ₀ = λ₀₁ = 0.5, k_g,j = 1/(λ₀²·τ_a·max (YᵀK2⁻¹Y)_jj): the adaptation 3.24 acts through
    λ₀S₂ = λ₀²ė + λ₀λe, so its fast rate is λ₀²k_g·YᵀK2⁻¹Y (errata G4).
    """

    id = "compensator2"
    title = "Proposed: nonlinear compensator, S2 = λ0 ė + λ e (case 2)"
    equations = "3.22–3.24, 3.30, 3.35"
    lyapunov_forms = ("3.35",)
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
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # K1 = ω²D_c + ωB, K2 = σ = 2ζωD, k_g = design/λ₀²

    def _setup_parameterization(self, gains):
        # the generic k_g is the design over λ₀²: retarget it to another parameterization as
        # the design (AdaptiveController), then scale it back
        from thesis_ctl.tuning.design import COMPENSATOR2_LAMBDA0

        lam2 = COMPENSATOR2_LAMBDA0**2
        kg = gains.get("kg")
        scaled = isinstance(kg, np.ndarray) and kg.ndim == 1 and not self.robot.thesis_arm
        if scaled:
            gains["kg"] = kg * lam2
        super()._setup_parameterization(gains)
        if scaled:
            gains["kg"] = np.asarray(gains["kg"]) / lam2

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

    def lyapunov_rate(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V̇ along the closed loop (θ̃ terms cancel exactly), from the formula above."""
        self._lyapunov_form(form)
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
    (Table III's, errata C6; k_g = 10⁴ not printed). Generic arms
    (:func:`thesis_ctl.tuning.design.law_gains`): K1 = ω²D_c, K2 = σ = 2ζωD, λ₀ = 0.5,
    k_g = 1/(τ_a·max λ(YᵀK2⁻¹Y)).
    """

    id = "compensator3"
    title = "Proposed: Berghuis's law + nonlinear compensator σ‖e‖²S3 (case 3)"
    equations = "3.25–3.27, 3.31, 3.37"
    lyapunov_forms = ("3.37",)
    gain_specs = {
        "lambda0": Gain("scalar", doc="λ₀ of λ = λ₀/(1 + ‖e‖), S₃ = ė + λe"),
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "sigma": Gain("diag", doc="compensator gain σ_n3 of −σ‖e‖²S₃"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # K1 = ω²D_c, K2 = σ = 2ζωD, k_g from τ_a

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

    def lyapunov_rate(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V̇ along the closed loop (θ̃ terms cancel exactly), from the formula above."""
        self._lyapunov_form(form)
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
