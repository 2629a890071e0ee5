r"""The proposed sliding-observer laws of thesis chapter 4 (sections 4.2.1–4.2.4).

All four measure q only: the velocity comes from a sliding observer (x̂1, x̂2) with
x̃1 = x̂1 − x1, x̃2 = x̂2 − x2 (x1 = q, x2 = q̇), e = e1 = x1 − r, e2 = x2 − ṙ.

* :class:`ObserverUncertainty` (``observer_uncertainty``, 4.14–4.21, A4): the adaptive sliding
  observer of [10] with r̈ fed forward into x̂2 and the new uncertainty vector φ(ṙ, τ) (4.28);
* :class:`ObserverTracking` (``observer_tracking``, 4.38–4.41, A5): the same plus −Γe(x1 − r);
* :class:`ObserverExtended` (``observer_extended``, 4.50–4.55, A6): the nonlinear sliding
  observer of [8] with e1² terms, β(x1, ṙ), r̈, and u2 = M⁻¹(1 + σ²)x̃2 + L1 sgn(x̃2)ξ;
* :class:`ObserverSignSign` (``observer_signsign``, 4.66–4.71, A7): the extended observer plus
  L2 sgn(x̃2) sgn(e1), and a known torque τ_d subtracted in the control law (4.71).

The first two are thin subclasses of
:class:`~thesis_ctl.controllers.canudas.AdaptiveSlidingObserver` (its switches ``feedforward``
and ``tracking_term`` and its ``phi()`` hook), the last two extend
:class:`~thesis_ctl.controllers.canudas.CanudasNonlinear` (π0 from RNEA derivatives,
π1 = C(x1, χ) from Pinocchio's Coriolis matrix). Every departure from the print, and what the
Lyapunov analyses of A4–A7 do and do not show, is in ``docs/thesis-errata.md``
(C14–C17).

The right-hand sides are discontinuous (sgn): integrate with a fixed step, or set the
``boundary_layer`` gain (sat(x/w) for every sgn(x)). That makes the last two continuous, not the
first two: their v = −ρΛ1s/‖Λ1s‖ is a unit vector, which still jumps (by ρ) where Λ1s passes
through 0, so a boundary layer does not make them fit for ``solve_ivp``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from thesis_ctl.controllers.adaptive import generic_pd
from thesis_ctl.controllers.base import Gain, norm, sgn
from thesis_ctl.controllers.canudas import AdaptiveSlidingObserver, CanudasNonlinear
from thesis_ctl.errors import ConfigError
from thesis_ctl.parameters import Parameterization, make_parameterization
from thesis_ctl.robot import Robot

__all__ = [
    "LAWS",
    "ObserverExtended",
    "ObserverSignSign",
    "ObserverTracking",
    "ObserverUncertainty",
    "SubsetParameterization",
]


class SubsetParameterization(Parameterization):
    """A parameterization restricted to some of its parameters; the others are known to be 0.

    ``regress`` returns the kept columns; θ* is the kept entries of the base's θ*. Exact only
    for plants whose dropped parameters are zero (e.g. J of the 2-DOF vertical arm, Table VI).
    """

    def __init__(self, base: Parameterization, drop: tuple[str, ...]):
        super().__init__(base.robot)
        unknown = [d for d in drop if d not in base.names]
        if unknown:
            raise ConfigError(f"cannot drop {unknown}: parameters are {list(base.names)}")
        self.base = base
        self.kind = base.kind
        self.idx = np.array([i for i, nm in enumerate(base.names) if nm not in drop], dtype=int)
        self.dropped = tuple(drop)
        self.p = len(self.idx)
        self.names = tuple(base.names[i] for i in self.idx)

    def regress(self, q, v, v_r, a_r):
        Y, known = self.base.regress(q, v, v_r, a_r)
        return Y[:, self.idx], known

    def theta_star(self, plant: Robot) -> np.ndarray:
        return np.asarray(self.base.theta_star(plant), dtype=float)[self.idx]

    def _full(self, theta) -> np.ndarray:
        full = np.zeros(self.base.p)
        full[self.idx] = theta
        return full

    def mass_matrix(self, q, theta):
        return self.base.mass_matrix(q, self._full(theta))

    def mass_form_gradient(self, q, u):
        return self.base.mass_form_gradient(q, u)[..., self.idx]

    def describe(self) -> str:
        return f"{self.base.describe()} without {', '.join(self.dropped)}, p = {self.p}"


# =============================================================================================
# 4.2.1 and 4.2.2: adaptive control with a sliding observer
# =============================================================================================
class ObserverUncertainty(AdaptiveSlidingObserver):
    r"""Adaptive control with a sliding observer, r̈ feed-forward and the new uncertainty vector
    (thesis section 4.2.1, eqs. 4.14–4.21, 4.27–4.28, Appendix A4).

    Measures q only. Virtual reference (4.16–4.18), e = x1 − r:

    .. math::

        \dot q_r = \dot r - \Lambda e,\qquad
        \ddot q_r' = \ddot r - \Lambda(\hat x_2 - \dot r),\qquad S' = \hat x_2 - \dot q_r .

    Control (4.15 with 4.19–4.21a; the sum τ₁ + W x̃2 is measurable, errata C4):

    .. math::

        \tau = \hat M(x_1)\ddot q_r' + \hat C(x_1, \hat x_2)\dot q_r + \hat g(x_1) - K_2 S'
             = Y(x_1, \hat x_2, \dot q_r, \ddot q_r')\hat\theta - K_2 S',\qquad
        W = -\hat M(x_1)\Lambda + \hat C(x_1, \dot q_r) - K_2 .

    Observer (4.14a–b), s = sgn(x̃1):

    .. math::

        \dot{\hat x}_1 &= \hat x_2 - \Gamma_1\tilde x_1 - \Lambda_1 s\\
        \dot{\hat x}_2 &= \ddot r - \Gamma_2\tilde x_1 - \Lambda_2 s
                          - W^T(S' - \Lambda_1 s) + v,\qquad
        v = -\rho\,\frac{\Lambda_1 s}{\|\Lambda_1 s\|}\ (0\text{ if }\Lambda_1 s = 0),

    with the new uncertainty vector (4.21c, 4.27–4.28)

    .. math::

        \rho = \phi(\dot r, \tau) + \|\ddot r\|,\qquad
        \phi(\dot r, \tau) = \sigma_{01}\|\dot r\|^2 + \sigma_{11} + \sigma_{12}\|\tau\| .

    Adaptation (4.21b, a4.9), with the sliding-patch values x2 ≈ x̂2 − Λ1 s,
    q̈_r ≈ q̈_r' + ΛΛ1 s, S ≈ S' − Λ1 s:

    .. math::

        \dot{\hat\theta} = -\Gamma^{-1} Y^T(x_1, \hat x_2 - \Lambda_1 s, \dot q_r,
            \ddot q_r' + \Lambda\Lambda_1 s)\,(S' - \Lambda_1 s).

    Lyapunov functions (:meth:`lyapunov`): ``form="patch"`` is 4.29 / a4.4,
    V = ½SᵀMS + ½x̃2ᵀx̃2 + ½θ̃ᵀΓθ̃; ``form="closed_loop"`` is 4.32 / a4.18, which adds
    ½e1ᵀK2e1. On the sliding patch (Filippov/equivalent values)

    .. math::

        \dot V_{4.29} = -S^TK_2S - \tilde x_2^T\Lambda_2\Lambda_1^{-1}\tilde x_2
                        + \tilde x_2^T(\ddot r - \dot x_2 + v),\qquad
        \dot V_{4.32} = \dot V_{4.29} - e^TK_2\Lambda e + e^TK_2 S,

    so V̇₄.₂₉ ≤ 0 needs ρ ≥ ‖r̈ − ẋ2‖, and V̇₄.₃₂ ≤ 0 needs in addition Λ > ¼ I (K2, Λ diagonal;
    the printed condition 4.37a, λm(K2) > λM(K2)(1 + 1/2Λ), can never hold). See errata C14:
    with the hard sgn the printed adaptation law drifts (products of sgn terms do not average to
    products of equivalent values), so V grows; with a small ``boundary_layer`` (sat gives the
    equivalent value) V is non-increasing up to the step-scale jitter of the unit vector v.

    Printed defaults on ``thesis_2dof_vertical`` (section 5.5, Table V): Λ1 = Λ2 = diag[0.1, 0.1],
    Γ1 = diag[0.001, 0.001], Γ2 = diag[10, 10], K2 = diag[200, 200], Γ⁻¹ = 17 I9,
    σ01 = 1, σ11 = 8, σ12 = 8, Λ = diag[10, 1]; boundary_layer = 0 (sgn). With these gains RK4
    at dt = 10⁻³ diverges: v (∝ σ12‖τ‖) moves x̂2 by ρ·dt per step, τ = … − K2 S' follows, and so
    does ρ — a discrete loop of gain ≈ σ12·λM(K2)·dt (1.6 at 10⁻³). Use dt ≤ 5·10⁻⁴ (the
    reported runs use 10⁻⁴); with ``boundary_layer = w`` keep λ1·dt/w ≲ 2 (w = 10⁻⁵: dt ≤ 2·10⁻⁴),
    or sat chatters like sgn. The analysis is local to the sliding patch: off it,
    −Wᵀ(x̃2 − Λ1 s) ≈ +K2 x̃2 is positive feedback, and the observer diverges.

    Elsewhere (:func:`thesis_ctl.tuning.design.sliding_observer_gains`, from ω, ζ, τ_a and the
    observer ratio r of ``DesignTargets`` and D = diag M(q_home)): on the patch x̂2 ≈ q̇ and at
    θ̂ = θ* the loop is M ë + K2 ė + K2Λe ≈ 0, so K2 = 2ζωD and Λ = ω/(2ζ) give the PD family's
    poles (−ω where M ≈ D); Γ⁻¹ = k_g, one entry per parameter (:func:`adaptation_gain` with
    K = K2, each parameter's mode at 1/τ_a);
    Λ1 = Λ2 = 1; the boundary layer w = Λ1/β, β = max(r κ, σ11/(εΛ1)), with
    κ = max_q λ(M⁻¹K2) + Λ the rate at which τ (through −K2 x̂2 − M̂Λx̂2) answers an observation
    error x̃2 — the low-pass Λ1 sat(x̃1/w) of x̃2 must be faster than that loop (at w = 10⁻³,
    β = 10³ 1/s < κ ≈ 1.3·10³ on xarm7 and z1, the laws diverged) — and ε = 0.02 the most
    the relay may move x̃2 within 1/β, as a part of the patch (at β = 5κ the double
    pendulums and finger_edu diverged; errata G6); Γ1 = 0.001, Γ2 = 10,
    σ01 = 0, σ11 = max‖M⁻¹g‖ over the sampled joint box (A4's ρ ≥ ‖r̈ − ẋ2‖ for the free-fall
    part, errata F1), σ12 = 0.02. From θ̂(0) = 0 the worst-joint error is 0.3 % on ur5 after
    1 s at the :func:`thesis_ctl.tuning.safe_dt` step 4.3·10⁻⁴ s (15 % with the previous
    K2 = c·diag M, Λ = 5, Γ⁻¹ = 1: the arm sagged while θ̂ adapted; errata G5). A4's
    σ12 ≥ 1/λmin(M) still fails (``thesis-ctl gains`` shows it): along the runs the sliding
    patch is kept (|x̃2| ≤ 6·10⁻³ against Λ1 = 1 on ur5), which is what a4.8 needs.
    Also elsewhere, not in the thesis: M_lower = 0.1, M_upper = 10 project θ̂̇ so that
    M̂(x1; θ̂) stays inside 0.1·M ⪯ M̂ ⪯ 10·M of the model's M(x1) (errata G8; from θ̂(0) = 0
    on ur10_limited M̂ went indefinite and the wrist ran away at 1.04 s without it).
    ``M_lower=0 M_upper=0`` is the printed adaptation law.

    Parameters
    ----------
    robot
        The controller's model (its kinematics give the regressor).
    parameterization
        As :class:`~thesis_ctl.controllers.adaptive.AdaptiveController` (default ``"auto"``).
    **gains
        K2, Lam, Lam1, Lam2, Gamma1, Gamma2, Gamma_inv, sigma01, sigma11, sigma12,
        boundary_layer, M_lower, M_upper.
    """

    id = "observer_uncertainty"
    title = "Sliding observer with r̈ feed-forward and new uncertainty vector (proposed)"
    equations = "4.14–4.21, 4.27–4.28, A4"
    lyapunov_forms = ("patch", "closed_loop")  # 4.29 / a4.4 and 4.32 / a4.18
    proposed = True
    feedforward = True
    tracking_term = False
    gain_specs = {
        **AdaptiveSlidingObserver.common_gains,
        "sigma01": Gain("scalar", "nonnegative", doc="σ01 of φ(ṙ, τ) = σ01‖ṙ‖² + σ11 + σ12‖τ‖"),
        "sigma11": Gain("scalar", "nonnegative", doc="σ11 of φ(ṙ, τ) (4.28)"),
        "sigma12": Gain("scalar", "nonnegative", doc="σ12 of φ(ṙ, τ) (4.28)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # sliding_observer_gains + σ11 = max‖M⁻¹g‖ (A4)

    def phi(self, x2_hat, tau, ref) -> float:
        """ρ = φ(ṙ, τ) + ‖r̈‖ = σ01‖ṙ‖² + σ11 + σ12‖τ‖ + ‖r̈‖ (4.21c, 4.28, 4.41)."""
        g = self.gains
        rd, rdd = ref[1], ref[2]
        return g["sigma01"] * float(rd @ rd) + g["sigma11"] + g["sigma12"] * norm(tau) + norm(rdd)

    def lyapunov(self, plant, t, q, v, z, ref, *, a=None, form=None) -> float:
        """V of 4.29/a4.4 (``form="patch"``) or 4.32/a4.18 (``form="closed_loop"``), with the
        plant's true M(q), x2 = q̇ (S = q̇ − q̇_r, x̃2 = x̂2 − q̇) and θ̃ = θ̂ − θ*, Γ = (Γ⁻¹)⁻¹."""
        form = self._lyapunov_form(form)
        r, rd, _ = ref
        e = q - r
        S = v - (rd - self._lam * e)
        x2t = z[self._x2] - v
        tt = z[self._th] - self.theta_star(plant)
        V = (
            0.5 * float(S @ plant.M(q) @ S)
            + 0.5 * float(x2t @ x2t)
            + 0.5 * float(tt @ (tt / self._gi))
        )
        if form == "closed_loop":
            V += 0.5 * float(e @ (self._k2 * e))
        return V


class ObserverTracking(ObserverUncertainty):
    r"""Tracking-error-based sliding observer aided adaptive control (thesis section 4.2.2,
    eqs. 4.38–4.41, Appendix A5).

    Measures q only. Control, virtual reference, adaptation and v as
    :class:`ObserverUncertainty` (4.39 = 4.20; 4.40 = 4.21b with ΛΛ1 sgn(x̃1), 4.40 prints
    Λ1; 4.41 = 4.21c); the observer (4.38) adds the tracking-error term:

    .. math::

        \dot{\hat x}_1 &= \hat x_2 - \Gamma_1\tilde x_1 - \Lambda_1 s\\
        \dot{\hat x}_2 &= \ddot r - \Gamma_2\tilde x_1 - \Gamma_e(x_1 - r) - \Lambda_2 s
                          - W^T(S' - \Lambda_1 s) + v .

    Lyapunov functions: ``form="patch"`` is a5.4 (= 4.29), ``form="closed_loop"`` is a5.13
    (= 4.32). On the patch V̇ gains −x̃2ᵀΓe e over :class:`ObserverUncertainty`: a
    sign-indefinite term, so V̇_a5.4 ≤ 0 does not follow (a5.11a prints it as −λM(Γe)‖e‖);
    V̇_a5.13 ≤ 0 holds when, per joint i (all gains diagonal), with k = K2ᵢᵢ, λ = Λᵢᵢ,
    μ = (Λ2Λ1⁻¹)ᵢᵢ, γ = Γeᵢᵢ: λ > ¼ and kμ(λ − ¼) > γ²/4 — the printed gains satisfy it
    (errata C15; the printed 4.49/a5.16 are garbled).

    Printed defaults on ``thesis_2dof_vertical`` (section 5.6, Table VI): as Table V with
    Γe = Γ2 = diag[10, 10], K2 = diag[280, 280], Γ⁻¹ = 17 I8 — eight parameters: with
    ``parameterization="auto"`` on that arm the thesis regressor loses its J column
    (:class:`SubsetParameterization`). Elsewhere as :class:`ObserverUncertainty` (K2 = 2ζωD,
    Λ = ω/(2ζ), Γ⁻¹ = k_g, w = Λ1/β) with Γeᵢᵢ = min(10, √(4.75 K2ᵢᵢ)), which meets the
    a5.13 condition with a margin of 4 (μ = 1, λ = ω/(2ζ) = 10).
    """

    id = "observer_tracking"
    title = "Tracking-error-based sliding observer aided adaptive control (proposed)"
    equations = "4.38–4.41, A5"
    tracking_term = True
    gain_specs = {
        **ObserverUncertainty.gain_specs,
        "Gamma_e": Gain("diag", doc="Γe of the tracking-error term −Γe(x1 − r) (4.38b)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        # the corrected a5.13 condition kμ(λ − ¼) > γ²/4 with margin 4 (μ = 1, λ = 5), at most 10
        return law_gains(cls.id, robot)

    def _setup_parameterization(self, gains):
        spec = self._param_spec
        if isinstance(spec, str) and spec == "auto":
            param = make_parameterization(self.robot, "auto")
            if param.kind == "thesis" and "J" in param.names:
                param = SubsetParameterization(param, ("J",))  # Table VI: Γ⁻¹ = 17 I8
            self._param_spec = param
        super()._setup_parameterization(gains)


# =============================================================================================
# 4.2.3 and 4.2.4: nonlinear sliding observers with the controller of [8]
# =============================================================================================
_E_SQUARE = ("elementwise", "signed", "norm")


class ObserverExtended(CanudasNonlinear):
    r"""Extended nonlinear sliding observer aided controller (thesis section 4.2.3,
    eqs. 4.50–4.55, Appendix A6).

    Measures q only; uses the controller's model M, C, g (known, as section 5.7 assumes).
    Control (4.55, the law of [8]):

    .. math::

        \tau = M(x_1)[\ddot r - K_2(\hat x_2 - \dot r) - K_1 e_1] + C(x_1, \dot r)\dot r
               + g(x_1) + \pi_0(x_1, \dot r)(\hat x_2 - \dot r).

    Observer (4.50a–b), s = sgn(x̃1), E = e1∘e1 (elementwise square), β(x1, χ) = −M⁻¹C(x1, χ)χ,
    u1 = M⁻¹(τ − g):

    .. math::

        \dot{\hat x}_1 &= \hat x_2 - \Gamma_{e1}E - \Lambda_1 s - \Gamma_1\tilde x_1\\
        \dot{\hat x}_2 &= \ddot r - \Gamma_{e2}E - \Lambda_2 s + \beta(x_1, \dot r) + u_1 - u_2
                          - \Gamma_2\tilde x_1,\\
        \Lambda_2 &= M(x_1)^{-1}[Q + \pi_1(x_1, \hat x_2)]\Lambda_1 \quad (4.52),\qquad
        u_2 = M(x_1)^{-1}(I + \sigma^2)\,\hat{\tilde x}_2
              + L_1\operatorname{sgn}(\hat{\tilde x}_2)\,\xi \quad (4.53),\\
        \xi &= \xi_0 + \xi_1\|\tau\| + \xi_2\|\hat x_2\|^2 \quad (4.54),\qquad
        \hat{\tilde x}_2 = \Lambda_1 s + \Gamma_{e1}E .

    u2 contains the unmeasurable x̃2; the law uses its sliding-patch value x̂̃2 = Λ1 s + Γe1 E
    (from x̃1 = ẋ̃1 = 0 in 4.58a: sgn(x̃1) = Λ1⁻¹(x̃2 − Γe1 e1²), the identity the analysis uses
    to obtain 4.59). σ is a diagonal gain (scalar σ = 23 printed: I + σ² = 530 I); τ in ξ is the
    torque acting on the arm (the law's output). Λ2 takes +π1
    as printed (4.52): with β(x1, ṙ) in place of [8]'s β(x1, x̂2), +π1 is what A6's V̇ (a6.9)
    is derived with; [8]'s −π1 (errata C5) cancelled a C(x1, x̂2) term that is not here
    (errata C16). ``pi1_sign=-1`` gives the other sign; ``e_square="signed"`` (e∘|e|) or
    ``"norm"`` (‖e‖² on every joint) the other readings of e² (they change nothing measurable on
    the thesis arm, errata C16).

    Lyapunov function 4.62 / a6.7 (:meth:`lyapunov`):
    V = ½e1ᵀK1e1 + ½e2ᵀMe2 + ½x̃2ᵀMx̃2 + e1ᵀMe2. The claim V̇ ≤ 0 (4.63) does not hold with the
    printed gains (errata C16): the r̈ of 4.50b is counted twice (β(x1, ṙ) + u1 already predicts
    ẋ2), so x̃2 is forced by r̈ and e = x̃2 = 0 is not an equilibrium (V grows from V(0) = 0);
    the condition a6.13, ‖L1ξ‖ ≥ ‖r̈‖, fails (≤ 0.036 against ‖r̈‖ up to 1.45 rad/s² on IJ); and the
    (e1, e2) block of −V̇, [[MK1, ½(K1M + MK2 − K1)], [·, MK2 − M]] (symmetrised), is indefinite
    unless every eigenvalue of M lies in a K1, K2-dependent interval ((0.80, 1.28) for the printed
    gains; M of the vertical arm has eigenvalues from 0.76 to 12.2). What holds: x̃2 is driven to a
    ball of radius ≈ ‖M r̈‖/(λmin(Q) + 1 + σ²) on the sliding patch.

    Printed defaults on ``thesis_2dof_vertical`` (section 5.7, Table VII): Λ1 = diag[0.07, 0.07],
    Γ1 = Γ2 = diag[500, 500], Q = diag[35, 25], Γe1 = Γe2 = diag[5, 5], K1 = diag[280, 280],
    K2 = diag[5, 5], σ = 23, L1 = diag[0.05, 0.05], ξ0 = ξ1 = ξ2 = 0.05, boundary_layer = 0.
    Elsewhere: [8]'s generic gains (K1 = 100, K2 = 20, Λ1 = 0.07, Γ1 = Γ2 = 500, Q = 2K_D of
    :func:`~thesis_ctl.controllers.adaptive.generic_pd`) with the printed Γe1 = Γe2 = 5, σ = 23,
    L1 = 0.05, ξ0 = ξ1 = ξ2 = 0.05 (a large I + σ² is what keeps the Panda stable at dt = 1 ms;
    its x̂2 chatters by rad/s on the wrist while the tracking error stays ~1 %).

    Parameters
    ----------
    robot
        The controller's model (M, C, g, π0, π1 come from it).
    pi1_sign
        +1 (default, 4.52 as printed) or −1 (errata C5's sign for [8]).
    e_square
        ``"elementwise"`` (default, e∘e), ``"signed"`` (e∘|e|) or ``"norm"`` (‖e‖² 1).
    **gains
        K1, K2, Lam1, Gamma1, Gamma2, Q, Gamma_e1, Gamma_e2, sigma, L1, xi0, xi1, xi2,
        boundary_layer.
    """

    id = "observer_extended"
    title = "Extended nonlinear sliding observer (e² terms, sgn x̃2) aided controller (proposed)"
    equations = "4.50–4.55, A6"
    lyapunov_forms = ("4.62",)
    proposed = True
    gain_specs = {
        **CanudasNonlinear.gain_specs,
        "Q": Gain("diag", doc="Q of Λ2 = M⁻¹(Q + π1)Λ1 (4.52)"),
        "Gamma_e1": Gain("diag", "nonnegative", doc="Γe1 of −Γe1 e1² in the x̂1 equation (4.50a)"),
        "Gamma_e2": Gain("diag", "nonnegative", doc="Γe2 of −Γe2 e1² in the x̂2 equation (4.50b)"),
        "sigma": Gain("diag", "nonnegative", doc="σ of M⁻¹(1 + σ²)x̃2 in u2 (4.53)"),
        "L1": Gain("diag", "nonnegative", doc="L1 of L1 sgn(x̃2)ξ in u2 (4.53)"),
        "xi0": Gain("scalar", "nonnegative", doc="ξ0 of ξ = ξ0 + ξ1‖τ‖ + ξ2‖x̂2‖² (4.54)"),
        "xi1": Gain("scalar", "nonnegative", doc="ξ1 of ξ (4.54)"),
        "xi2": Gain("scalar", "nonnegative", doc="ξ2 of ξ (4.54)"),
    }

    def __init__(self, robot: Robot, *, pi1_sign: int = 1, e_square: str = "elementwise", **gains):
        if pi1_sign not in (1, -1):
            raise ConfigError(f"{self.id}: pi1_sign must be +1 or -1, got {pi1_sign!r}")
        if e_square not in _E_SQUARE:
            raise ConfigError(f"{self.id}: e_square must be one of {_E_SQUARE}, got {e_square!r}")
        self.pi1_sign = pi1_sign
        self.e_square = e_square
        super().__init__(robot, **gains)

    @classmethod
    def generic_gains(cls, robot):
        return {
            **CanudasNonlinear.generic_gains(robot),
            "Gamma_e1": 5.0,
            "Gamma_e2": 5.0,
            "sigma": 23.0,
            "L1": 0.05,
            "xi0": 0.05,
            "xi1": 0.05,
            "xi2": 0.05,
        }

    def setup(self):
        super().setup()
        g = self.gains
        self._ge1 = g["Gamma_e1"]
        self._ge2 = g["Gamma_e2"]
        self._s2 = 1.0 + g["sigma"] ** 2  # I + σ²
        self._L1 = g["L1"]

    def e_sq(self, e: np.ndarray) -> np.ndarray:
        """The e² vector of 4.50: e∘e (default), e∘|e| or ‖e‖² on every joint."""
        if self.e_square == "elementwise":
            return e * e
        if self.e_square == "signed":
            return e * np.abs(e)
        return np.full(self.n, float(e @ e))

    # hooks of the sign-sign law
    def _torques(self, t: float, tau_c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(τ the law outputs, τ the observer's u1 = M⁻¹(τ − g) uses) from 4.55's τ_c."""
        return tau_c, tau_c

    def _extra_switching(self, sx2: np.ndarray, e1: np.ndarray):
        """Extra switching terms of u2 (L2 sgn(x̃2) sgn(e1) in 4.69); None for none."""
        return None

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        q = meas.q
        x1h, x2h = z[self._x1], z[self._x2]
        model, data = self.robot.model, self.robot.data
        bl = self._bl
        e1 = q - r
        dv = x2h - rd
        # control (4.55) [− τ_d (4.71)]
        a_des = rdd - self._k2 * dv - self._k1 * e1
        tau_c = pin.rnea(model, data, q, rd, a_des) + self.pi0(q, rd) @ dv
        tau, tau_obs = self._torques(t, tau_c)
        # observer (4.50)
        x1t = x1h - q
        s = sgn(x1t, bl)
        l1s = self._l1 * s
        E = self.e_sq(e1)
        x2t_eq = l1s + self._ge1 * E  # x̃2 on the sliding patch (after 4.58)
        sx2 = sgn(x2t_eq, bl)
        g = self.gains
        xi = g["xi0"] + g["xi1"] * norm(tau_obs) + g["xi2"] * float(x2h @ x2h)
        # M Λ2 s + M u2's first term = (Q + ±π1)Λ1 s + (I + σ²) x̃2_eq
        y = self._Q @ l1s + self.pi1_sign * (self.pi1(q, x2h) @ l1s) + self._s2 * x2t_eq
        sw = self._L1 * sx2 * xi
        extra = self._extra_switching(sx2, e1)
        if extra is not None:
            sw = sw + extra
        zdot = np.empty(self.nz)
        zdot[self._x1] = x2h - self._ge1 * E - l1s - self._g1 * x1t
        # β(x1, ṙ) + u1 − M⁻¹y = M⁻¹(τ − C(x1, ṙ)ṙ − g − y): one ABA call at velocity ṙ
        zdot[self._x2] = (
            rdd - self._ge2 * E - self._g2 * x1t + pin.aba(model, data, q, rd, tau_obs - y) - sw
        )
        return tau, zdot

    def lyapunov(self, plant, t, q, v, z, ref, *, a=None, form=None) -> float:
        """V of 4.62 / a6.7 (4.78 / a7.1), with the plant's true M(q) and x2 = q̇:
        ½e1ᵀK1e1 + ½e2ᵀMe2 + ½x̃2ᵀMx̃2 + e1ᵀMe2, e1 = q − r, e2 = q̇ − ṙ, x̃2 = x̂2 − q̇."""
        self._lyapunov_form(form)
        r, rd, _ = ref
        e1 = q - r
        e2 = v - rd
        x2t = z[self._x2] - v
        M = plant.M(q)
        return float(
            0.5 * e1 @ (self._k1 * e1) + 0.5 * e2 @ M @ e2 + 0.5 * x2t @ M @ x2t + e1 @ M @ e2
        )


class ObserverSignSign(ObserverExtended):
    r"""Sign-sign nonlinear sliding observer aided controller (thesis section 4.2.4,
    eqs. 4.66–4.71, Appendix A7).

    Measures q only. The observer of :class:`ObserverExtended` (4.66 = 4.50 with Λ1 = λ1 I
    allowed diagonal) with one more switching term in u2 (4.69), elementwise:

    .. math::

        u_2 = M(x_1)^{-1}(I + \sigma^2)\hat{\tilde x}_2 + L_1\operatorname{sgn}(\hat{\tilde x}_2)\xi
              + L_2\operatorname{sgn}(\hat{\tilde x}_2)\circ\operatorname{sgn}(e_1),

    and the control law 4.71 = 4.55 − τ_d(t), with the known torque of Table VIII on every joint,

    .. math::

        \tau_d(t) = a(\cos 2t + \cos 3t)\mathbf 1,\qquad a = 0.05 .

    How τ_d enters (errata C17): 4.71 subtracts it in the law, 4.74b/4.75 (observer error) have
    no τ_d and 4.76b (tracking error) has −M⁻¹τ_d. The one reading consistent with all three is
    ``disturbance="injected"`` (default): the plant is undisturbed, the law outputs 4.55 − τ_d and
    its observer's u1 = M⁻¹(τ − g) uses that output — run it with no ``disturbance=`` in
    :func:`~thesis_ctl.simulate.simulate` (as the CLI does). Equivalently: a plant disturbance
    −τ_d known to the observer. Then V̇ of 4.78 contains −(e1 + e2)ᵀτ_d, sign-indefinite (a7.2/4.79
    print it as −‖τ_d‖‖e2‖, with ‖τ_d‖ > 0 as a condition of V̇ ≤ 0): τ_d forces e, it cannot help.
    ``disturbance="cancelled"`` is the other, physical reading: the plant is disturbed by +τ_d
    (``simulate(..., disturbance=law.disturbance_torque)``), the law outputs 4.55 − τ_d to cancel
    it, and u1 and ξ use the net torque 4.55; the closed loop is then that of τ_d = 0 (this
    reading fits the text of 4.2.4.3 and Table VIII's numbers better; errata C17).

    Lyapunov function 4.78 / a7.1 = 4.62 (:meth:`ObserverExtended.lyapunov`); its V̇ claim fails
    for the reasons given there, and τ_d adds a forcing term.

    Printed defaults on ``thesis_2dof_vertical`` (section 5.8, Table VIII): as Table VII with
    Γ2 = diag[100, 100], K1 = diag[580, 580], L2 = diag[0.001, 0.001], a = 0.05. Elsewhere as
    :class:`ObserverExtended` with L2 = 0.001 and aᵢ = 0.01 mᵢᵢ N·m (mᵢᵢ: the diagonal of M used
    by generic_pd), so that τ_d gives accelerations of the thesis arm's order on a light wrist.

    Parameters
    ----------
    robot
        The controller's model.
    disturbance
        ``"injected"`` (default) or ``"cancelled"``, see above.
    **kwargs
        ``pi1_sign``, ``e_square`` and the gains of :class:`ObserverExtended`, plus L2 and tau_d.
    """

    id = "observer_signsign"
    title = "Sign-sign nonlinear sliding observer aided controller with τ_d (proposed)"
    equations = "4.66–4.71, A7"
    gain_specs = {
        **ObserverExtended.gain_specs,
        "L2": Gain("diag", "nonnegative", doc="L2 of L2 sgn(x̃2) sgn(e1) in u2 (4.69)"),
        "tau_d": Gain(
            "diag", "nonnegative", doc="a (per joint) of the known τ_d = a(cos 2t + cos 3t) (4.71)"
        ),
    }

    def __init__(self, robot: Robot, *, disturbance: str = "injected", **kwargs):
        if disturbance not in ("injected", "cancelled"):
            raise ConfigError(
                f"{self.id}: disturbance must be 'injected' or 'cancelled', got {disturbance!r}"
            )
        self.disturbance = disturbance
        super().__init__(robot, **kwargs)

    @classmethod
    def generic_gains(cls, robot):
        _, kd = generic_pd(robot)
        return {**ObserverExtended.generic_gains(robot), "L2": 0.001, "tau_d": kd / 2000.0}

    def setup(self):
        super().setup()
        self._L2 = self.gains["L2"]
        self._a = self.gains["tau_d"]

    def disturbance_torque(self, t: float) -> np.ndarray:
        """τ_d(t) = a(cos 2t + cos 3t) on every joint (Table VIII)."""
        return self._a * (math.cos(2.0 * t) + math.cos(3.0 * t))

    def _torques(self, t, tau_c):
        tau = tau_c - self.disturbance_torque(t)  # 4.71
        return tau, (tau if self.disturbance == "injected" else tau_c)

    def _extra_switching(self, sx2, e1):
        return self._L2 * sx2 * sgn(e1, self._bl)


LAWS: tuple = (ObserverUncertainty, ObserverTracking, ObserverExtended, ObserverSignSign)
