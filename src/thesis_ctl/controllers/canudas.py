"""Sliding-observer controllers of Canudas de Wit et al.: [10] adaptive and [8] nonlinear.

Both measure q only: the velocity comes from a sliding observer (x̂1, x̂2) with sgn(x̃1)
switching, x̃1 = x̂1 − x1, x̃2 = x̂2 − x2 (x1 = q, x2 = q̇). On the sliding patch x̃1 = 0 the
Filippov (equivalent) value of the switching term is Λ1 sgn(x̃1) = x̃2, which both designs use.
The right-hand sides are discontinuous: integrate with a fixed step. ``boundary_layer`` > 0
replaces every sgn by sat, which makes [8]'s law continuous but not [10]'s: its v = −φΛ1s/‖Λ1s‖
takes a unit vector, which still jumps (by φ) where Λ1s passes through 0
(``tests/test_controllers.py::test_smooth_flag_says_whether_the_law_is_continuous``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pinocchio as pin

from thesis_ctl.controllers.adaptive import (
    AdaptiveController,
    generic_pd,
    inertia_band_projection,
)
from thesis_ctl.controllers.base import Controller, Gain, norm, sgn

__all__ = ["AdaptiveSlidingObserver", "CanudasAdaptive", "CanudasNonlinear"]


class AdaptiveSlidingObserver(AdaptiveController):
    r"""Common structure of the sliding-observer adaptive laws of [10] and thesis 4.2.1–4.2.2.

    Virtual reference (4.2–4.4, 4.16–4.18), with e = x1 − r:

    .. math::

        \dot q_r = \dot r - \Lambda e, \quad \ddot q_r' = \ddot r - \Lambda(\hat x_2 - \dot r),
        \quad S' = \hat x_2 - \dot q_r

    Control (4.1 / 4.15 with 4.19–4.21a): τ = τ₁ + W x̃2 where τ₁ uses the unmeasured x2; the
    sum is measurable,

    .. math::

        \tau = \hat M(x_1)\ddot q_r' + \hat C(x_1, \hat x_2)\dot q_r + \hat g(x_1) - K_2 S'
             = Y(x_1, \hat x_2, \dot q_r, \ddot q_r')\,\hat\theta - K_2 S',
        \qquad W = -\hat M(x_1)\Lambda + \hat C(x_1, \dot q_r) - K_2.

    Observer (4.5 / 4.14 / 4.38):

    .. math::

        \dot{\hat x}_1 &= \hat x_2 - \Gamma_1 \tilde x_1
                          - \Lambda_1 \operatorname{sgn}(\tilde x_1)\\
        \dot{\hat x}_2 &= [\ddot r] - \Gamma_2\tilde x_1 [- \Gamma_e e] - \Lambda_2
            \operatorname{sgn}(\tilde x_1) - W^T (S' - \Lambda_1\operatorname{sgn}(\tilde x_1)) + v,
        \qquad v = -\phi\,\frac{\Lambda_1\operatorname{sgn}(\tilde x_1)}
                    {\|\Lambda_1\operatorname{sgn}(\tilde x_1)\|}

    Adaptation (4.6 / 4.21b / 4.40), with the equivalent values x2 ≈ x̂2 − Λ1 sgn(x̃1),
    q̈_r ≈ q̈_r' + ΛΛ1 sgn(x̃1), S ≈ S' − Λ1 sgn(x̃1):

    .. math::

        \dot{\hat\theta} = -\Gamma^{-1}\, Y^T(x_1, \hat x_2 - \Lambda_1 s, \dot q_r,
            \ddot q_r' + \Lambda\Lambda_1 s)\,(S' - \Lambda_1 s),
        \quad s = \operatorname{sgn}(\tilde x_1).

    Two readings chosen from the appendix's V̇ (A4.2.1, (a4.4)–(a4.11)) and recorded in
    docs/thesis-errata.md: the observer's coupling term is W **transposed** (the print has W;
    S'W x̃2 in V̇ cancels only against −x̃2ᵀWᵀS), and v is φ times the **unit** vector
    Λ1 sgn(x̃1)/‖Λ1 sgn(x̃1)‖ (the print divides by λ1; (a4.8) divides x̃2 by ‖x̃2‖).
    Subclasses choose φ and the bracketed terms.

    Not in the thesis (errata G8): with ``M_lower`` = a > 0 and/or ``M_upper`` = b > 0, θ̂̇
    is projected so that the adaptation keeps M̂(x1; θ̂) inside a·M ⪯ M̂ ⪯ b·M, M = M(x1) of
    the controller's model (:func:`~thesis_ctl.controllers.adaptive.inertia_band_projection`).
    M̂ enters the observer through W and the torque; the projection leaves V̇ no larger
    wherever the true arm's M lies in 2a·M ⪯ M_true ⪯ (b/2)·M. Off (a = b = 0) with the
    printed gains; a = 0.1, b = 10 elsewhere.
    """

    measures = ("q",)
    smooth = False
    # With the printed gains (K2 = 200, Λ2 = 0.1) the observer's +K2·S′ term is cancelled only
    # by the sliding mode's equivalent control, which a 1 ms step does not resolve: it diverges
    recommended_dt = 2.5e-4
    feedforward = False  # r̈ in the x̂2 equation (4.14b)
    tracking_term = False  # −Γe e in the x̂2 equation (4.38b)
    _relay = True  # v in the x̂2 equation (off only inside :meth:`without_relay`)

    common_gains = {
        "K2": Gain("diag", doc="K_2 (K_D of [10]) on S'"),
        "Lam": Gain("diag", doc="Λ of the virtual reference q̇_r = ṙ − Λe"),
        "Lam1": Gain("diag", doc="Λ1 (= λ1 I in the analysis): switching gain of the x̂1 equation"),
        "Lam2": Gain("diag", doc="Λ2: switching gain of the x̂2 equation"),
        "Gamma1": Gain("diag", "nonnegative", doc="Γ1: linear x̃1 gain of the x̂1 equation"),
        "Gamma2": Gain("diag", "nonnegative", doc="Γ2: linear x̃1 gain of the x̂2 equation"),
        "Gamma_inv": Gain("param", doc="Γ⁻¹: adaptation gain (p×p diagonal)"),
        "boundary_layer": Gain("scalar", "nonnegative", doc="sat width instead of sgn (0 = sgn)"),
        "M_lower": Gain(
            "scalar",
            "nonnegative",
            doc="a of the projection keeping a·M ⪯ M̂(θ̂) (not in the thesis; 0 = off, errata G8)",
        ),
        "M_upper": Gain(
            "scalar",
            "nonnegative",
            doc="b of the projection keeping M̂(θ̂) ⪯ b·M (not in the thesis; 0 = off, errata G8)",
        ),
    }

    @property
    def is_smooth(self) -> bool:
        """Never: even with ``boundary_layer`` > 0 the robustifying term v = −φ Λ1 S/‖Λ1 S‖
        (a unit vector) jumps across Λ1 S = 0, so ``solve_ivp`` must not integrate these laws."""
        return False

    def _setup_parameterization(self, gains):
        super()._setup_parameterization(gains)
        from thesis_ctl.tuning.adaptation import retarget_adaptation_gain

        retarget_adaptation_gain(self.robot, gains, self.param, key="Gamma_inv")

    def setup(self):
        g = self.gains
        self._k2 = g["K2"]
        self._lam = g["Lam"]
        self._l1 = g["Lam1"]
        self._l2 = g["Lam2"]
        self._g1 = g["Gamma1"]
        self._g2 = g["Gamma2"]
        self._gi = g["Gamma_inv"]
        self._ge = g["Gamma_e"] if "Gamma_e" in g else None
        self._bl = g["boundary_layer"]
        self._m_band = (float(g["M_lower"]), float(g["M_upper"]))
        sl = self.state_slices()
        self._th, self._x1, self._x2 = sl["theta_hat"], sl["x1_hat"], sl["x2_hat"]

    def state_blocks(self):
        return {"theta_hat": self.p, "x1_hat": self.n, "x2_hat": self.n}

    def initial_state(self, q0, v0, ref0, theta_hat0=None):
        """θ̂(0) as given; x̂1(0) = q(0) (the thesis's x̂1(0) = x1(0)); x̂2(0) = ṙ(0)."""
        z = np.zeros(self.nz)
        if theta_hat0 is not None:
            z[self._th] = theta_hat0
        z[self._x1] = q0
        z[self._x2] = ref0[1]
        return z

    def phi(self, x2_hat, tau, ref) -> float:
        """Bound on the unknown acceleration term of the x̃2 dynamics."""
        raise NotImplementedError

    @contextmanager
    def without_relay(self) -> Iterator[None]:
        """Within the block, v = 0: the law without its unit-vector relay.

        For :func:`thesis_ctl.tuning.safe_dt`'s linearisation only. v = −φ u(Λ1 s) has no
        derivative on its switching surface Λ1 s = 0, where the loop is linearised: central
        differences of step h give it a slope φ/h, hence a spurious mode √(φ/h) (8·10³ 1/s on
        ur5 with h = 10⁻⁶, whatever the gains); the relay's discrete behaviour (chatter of
        ≈ φ·dt in x̂2) is what safe_dt's probe run checks.
        """
        self._relay = False
        try:
            yield
        finally:
            self._relay = True

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        q = meas.q
        th, x1h, x2h = z[self._th], z[self._x1], z[self._x2]
        lam = self._lam
        e = q - r
        x1t = x1h - q
        s = sgn(x1t, self._bl)
        l1s = self._l1 * s
        qr_d = rd - lam * e
        qr_dd = rdd - lam * (x2h - rd)  # q̈_r'
        Sp = x2h - qr_d  # S'
        Y, known = self.param.regress(q, x2h, qr_d, qr_dd)
        tau = Y @ th + known - self._k2 * Sp
        # adaptation with the equivalent (sliding-patch) values
        S_eq = Sp - l1s
        Ya, _ = self.param.regress(q, x2h - l1s, qr_d, qr_dd + lam * l1s)
        th_dot = -self._gi * (Ya.T @ S_eq)
        if self._m_band[0] > 0.0 or self._m_band[1] > 0.0:  # not in the thesis (errata G8)
            th_dot = inertia_band_projection(
                self.param, q, th, th_dot, self._gi, self.robot.M(q), *self._m_band
            )
        # Wᵀ S_eq with W = −M̂Λ + Ĉ(x1, q̇_r) − K2 (M̂ symmetric, Λ and K2 diagonal)
        g_hat = self.param.gravity(q, th)
        WtS = (
            -lam * self.param.mass_times(q, S_eq, th, g_hat)
            + self.param.coriolis_matrix(q, qr_d, th, g_hat).T @ S_eq
            - self._k2 * S_eq
        )
        nl = norm(l1s)
        if nl > 0.0 and self._relay:
            v = (-self.phi(x2h, tau, ref) / nl) * l1s
        else:
            v = 0.0 * l1s
        x1h_dot = x2h - self._g1 * x1t - l1s
        x2h_dot = -self._g2 * x1t - self._l2 * s - WtS + v
        if self.feedforward:
            x2h_dot = x2h_dot + rdd
        if self.tracking_term:
            x2h_dot = x2h_dot - self._ge * e
        zdot = np.empty(self.nz)
        zdot[self._th] = th_dot
        zdot[self._x1] = x1h_dot
        zdot[self._x2] = x2h_dot
        return tau, zdot


class CanudasAdaptive(AdaptiveSlidingObserver):
    r"""Sliding-observer adaptive control of Canudas de Wit and Fixot [10] (thesis 4.1–4.10).

    The structure of :class:`AdaptiveSlidingObserver` without r̈ feed-forward, with the
    uncertainty bound of [10] on the plant acceleration η (4.7 and the text after 4.10):

    .. math::

        \phi(\hat x_2, \tau) = \sigma_0\|\hat x_2\|^2 + \sigma_0\lambda_1 + \lambda_1^2
            + \sigma_1 + \sigma_2\|\tau\|, \qquad \lambda_1 = \max_i \Lambda_{1,ii}.

    Measures q only. Printed settings (section 5.5, shared with the proposed law of Table V):
    Λ1 = Λ2 = diag[0.1, 0.1], Γ1 = diag[0.001, 0.001], Γ2 = diag[10, 10], K2 = diag[200, 200],
    Γ⁻¹ = 17 I, Λ = diag[10, 1], σ = (1, 8, 8).

    Elsewhere (:func:`thesis_ctl.tuning.design.law_gains`): K2, Λ, Γ⁻¹,
    Λ1 = Λ2 = 1 and the boundary layer w = Λ1/β (β = max(rκ, σ1/(εΛ1)), errata G6) as
    :class:`~thesis_ctl.controllers.proposed_observers.ObserverUncertainty`
    (:func:`~thesis_ctl.tuning.design.sliding_observer_gains`), Γ1 = 0.001, Γ2 = 0 (C4),
    σ0 = 1, σ1 = max‖M⁻¹g‖ (errata F1) and σ2 = 0.02 (the σ12 of 4.2.1: σ2 = 8 makes the
    relay ρ ≈ 8‖τ‖, which diverged on ur5 at 0.69 s; errata G5), and M_lower = 0.1,
    M_upper = 10 (the projection of θ̂ of errata G8, not in the thesis).
    """

    id = "canudas_adaptive"
    title = "Canudas de Wit & Fixot [10] sliding observer + adaptive control (baseline)"
    equations = "4.1–4.10"
    gain_specs = {
        **AdaptiveSlidingObserver.common_gains,
        "sigma0": Gain("scalar", "nonnegative", doc="σ0 of φ (inertia/Coriolis bound)"),
        "sigma1": Gain("scalar", "nonnegative", doc="σ1 of φ (gravity bound)"),
        "sigma2": Gain("scalar", "nonnegative", doc="σ2 of φ (bound on ‖M⁻¹‖)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # sliding_observer_gains, σ1 = max‖M⁻¹g‖ (tuning)

    def phi(self, x2_hat, tau, ref):
        g = self.gains
        lam1 = float(self._l1.max())
        return (
            g["sigma0"] * float(x2_hat @ x2_hat)
            + g["sigma0"] * lam1
            + lam1 * lam1
            + g["sigma1"]
            + g["sigma2"] * norm(tau)
        )


class CanudasNonlinear(Controller):
    r"""Nonlinear sliding-observer controller of Canudas de Wit, Fixot and Åström [8]
    (thesis 4.11–4.13b, with the control law in the form of 4.55).

    Control, with e₁ = x1 − r and the model's M, C, g (known, as in section 5.7):

    .. math::

        \tau = M(x_1)[\ddot r - K_2(\hat x_2 - \dot r) - K_1 e_1] + C(x_1, \dot r)\dot r + g(x_1)
               + \pi_0(x_1, \dot r)(\hat x_2 - \dot r),
        \qquad \pi_0(x_1, \chi) = \partial_{x_2}\{C(x_1, x_2)x_2\}|_{x_2 = \chi}   \quad (4.11)

    (4.11 prints the bracket garbled; 4.55 shows the intended form: C(x1, x̂2)x̂2 linearised
    about ṙ.) Observer (4.12a–b), β(x1, x2) = −M⁻¹C(x1, x2)x2, u = M⁻¹(τ − g):

    .. math::

        \dot{\hat x}_1 &= \hat x_2 - \Gamma_1\tilde x_1 - \Lambda_1\operatorname{sgn}(\tilde x_1)\\
        \dot{\hat x}_2 &= -\Gamma_2\tilde x_1
                         - \Lambda_2(x_1, \hat x_2)\operatorname{sgn}(\tilde x_1)
                         + \beta(x_1, \hat x_2) + u,\qquad
        \Lambda_2 = M(x_1)^{-1}[Q - \pi_1(x_1, \hat x_2)]\Lambda_1                 \quad (4.13a)

    with π₁(x1, χ) = ∂_{x2}{C(x1, x2)χ}|_{x2=χ} = C(x1, χ) for the Christoffel C. Two sign
    choices (docs/thesis-errata.md): −Γ2 x̃1 (4.12b prints +; 4.50b and the reduced dynamics
    need −), and −π1 in Λ2 (4.13a prints +): only then is the sliding-patch dynamics the printed
    4.13b, ẋ̃2 = −M⁻¹[C(x1, x2) + Q]x̃2, whose V = ½x̃2ᵀMx̃2 has V̇ = −x̃2ᵀQx̃2 (with +π1 the
    patch dynamics gain −2M⁻¹C(x1, x̂2), which V̇ cannot bound). π₀ comes from Pinocchio's RNEA
    derivatives, π₁ from its Coriolis matrix: nothing is hand-derived per arm.

    Measures q only. Printed settings (section 5.7, Table VII): Λ1 = diag[0.07, 0.07],
    Γ1 = Γ2 = diag[500, 500], Q = diag[35, 25], K1 = diag[280, 280], K2 = diag[5, 5].
    """

    id = "canudas_nonlinear"
    title = "Canudas de Wit, Fixot & Åström [8] nonlinear sliding-observer control (baseline)"
    equations = "4.11–4.13b, A6.1"
    measures = ("q",)
    smooth = False
    gain_specs = {
        "K1": Gain("diag", doc="K_1 (K_p of [8]), inside M(x1)[·]"),
        "K2": Gain("diag", doc="K_2 (K_v of [8]), inside M(x1)[·]"),
        "Lam1": Gain("diag", doc="Λ1 = diag(γ1ⁱ): switching gain of the x̂1 equation"),
        "Gamma1": Gain("diag", "nonnegative", doc="Γ1: linear x̃1 gain of the x̂1 equation"),
        "Gamma2": Gain("diag", "nonnegative", doc="Γ2: linear x̃1 gain of the x̂2 equation"),
        "Q": Gain("diag", doc="Q of Λ2 = M⁻¹(Q − π1)Λ1"),
        "boundary_layer": Gain("scalar", "nonnegative", doc="sat width instead of sgn (0 = sgn)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        _, kd = generic_pd(robot)
        return {
            "K1": 100.0,
            "K2": 20.0,
            "Lam1": 0.07,
            "Gamma1": 500.0,
            "Gamma2": 500.0,
            "Q": 2.0 * kd,
            "boundary_layer": 0.0,
        }

    def setup(self):
        g = self.gains
        self._k1 = g["K1"]
        self._k2 = g["K2"]
        self._l1 = g["Lam1"]
        self._g1 = g["Gamma1"]
        self._g2 = g["Gamma2"]
        self._Q = np.diag(g["Q"])  # Q − π1 (a matrix) multiplies Λ1 s
        self._bl = g["boundary_layer"]
        sl = self.state_slices()
        self._x1, self._x2 = sl["x1_hat"], sl["x2_hat"]
        self._zero = np.zeros(self.n)

    def state_blocks(self):
        return {"x1_hat": self.n, "x2_hat": self.n}

    def initial_state(self, q0, v0, ref0, theta_hat0=None):
        """x̂1(0) = q(0) (as the thesis); x̂2(0) = ṙ(0)."""
        z = np.zeros(self.nz)
        z[self._x1] = q0
        z[self._x2] = ref0[1]
        return z

    def pi0(self, q, chi):
        """π₀(q, χ) = ∂(C(q, v)v)/∂v at v = χ, from Pinocchio's RNEA derivatives."""
        model, data = self.robot.model, self.robot.data
        pin.computeRNEADerivatives(model, data, q, chi, self._zero)
        return data.dtau_dv

    def pi1(self, q, chi):
        """π₁(q, χ) = ∂(C(q, v)χ)/∂v at v = χ = C(q, χ) (Christoffel C, Pinocchio)."""
        return pin.computeCoriolisMatrix(self.robot.model, self.robot.data, q, chi)

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        q = meas.q
        x1h, x2h = z[self._x1], z[self._x2]
        model, data = self.robot.model, self.robot.data
        e1 = q - r
        dv = x2h - rd
        a_des = rdd - self._k2 * dv - self._k1 * e1
        tau = pin.rnea(model, data, q, rd, a_des) + self.pi0(q, rd) @ dv
        x1t = x1h - q
        s = sgn(x1t, self._bl)
        l1s = self._l1 * s
        y = (self._Q - self.pi1(q, x2h)) @ l1s  # M Λ2 sgn(x̃1)
        zdot = np.empty(self.nz)
        zdot[self._x1] = x2h - self._g1 * x1t - l1s
        # β(x1, x̂2) + u − Λ2 sgn(x̃1) = M⁻¹(τ − y − C(x1, x̂2)x̂2 − g) in one ABA call
        zdot[self._x2] = pin.aba(model, data, q, x2h, tau - y) - self._g2 * x1t
        return tau, zdot
