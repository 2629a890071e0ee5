"""Gains from the arm's bounds and a few named design targets (issue 11, item 2).

One place for the formulas every law's ``generic_gains`` calls. The targets a control engineer
thinks in (:class:`DesignTargets`):

* ``bandwidth`` ω (rad/s) of the position loop and its ``damping`` ratio ζ;
* ``observer_ratio``: how much faster than ω the observer converges;
* ``adaptation_time`` τ_a (s): the time constant of the fastest adaptation mode.

**Design inertia.** The PD-type laws multiply their gains by nothing: the closed loop is
M(q)ë + K_d ė + K_p e ≈ 0, with modes eig(M⁻¹K). A diagonal K = k·D puts them at k·eig(M⁻¹D).
We take D = diag M(q_home). No diagonal D makes all modes equal: over the sampled box,
eig(M⁻¹D) spans [0.067, 33] on xarm7, [0.13, 55] on the Panda, [0.51, 28] on ur10 with this D
(D = max_q diag M(q): [0.43, 264], [0.44, 138], [0.52, 28]; measured with 50 samples, seed 3).
The slowest mode sets the tracking, the fastest the step: :func:`~thesis_ctl.tuning.safe_dt`
follows the fastest, k·max eig(M⁻¹D), not k (eig(M⁻¹ diag M) reaches 74 on a Franka FR3).
Where a law multiplies by M̂ itself (computed torque), its gains are in 1/s² and 1/s and need
no inertia.

**Adaptation gain.** With S the sliding variable and Y the regressor, the adaptive laws' error
system is M Ṡ = −K S + Y θ̃, θ̃̇ = −Γ Yᵀ S; for a slow θ̃ its rate is λ(Γ^½ Yᵀ K⁻¹ Y Γ^½).
We take a diagonal Γ = diag(k_g,j), one entry per parameter (a "param" gain, shape (p,)):
k_g,j = 1 / (τ_a · max G_jj) with G = Yᵀ K⁻¹ Y over the sampled configurations, Y evaluated
with unit-scale reference velocity and acceleration: each parameter's own adaptation mode is
1/τ_a. A scalar k_g = 1/(τ_a · max λ_max(G)) (the first design) leaves the parameters of weak
regressor columns almost frozen: G_jj spans 5·10⁻² … 6·10³ on xarm7, and its adaptive PD laws
reached 78 % tracking error after 1 s on the ideal plant (4.4 % with this Γ, whitcomb, dt 1 ms).
Coupled columns make the fastest mode up to λ_max(diag(G)^-½ G diag(G)^-½)/τ_a (≤ p/τ_a; 6.6/τ_a
on xarm7); :func:`~thesis_ctl.tuning.safe_dt` follows it. G_jj is floored at 10⁻³ max G_jj.
compensator1 keeps the scalar design (with this Γ it diverges on z1 and xarm7).
"""

from __future__ import annotations

import numpy as np

from thesis_ctl.robot import Robot
from thesis_ctl.tuning.adaptation import (
    DEFAULT_TARGETS,
    DesignTargets,
    adaptation_gain,
    design_inertia,
    pd_gains,
    retarget_adaptation_gain,
)
from thesis_ctl.tuning.bounds import arm_bounds

__all__ = [
    "DEFAULT_TARGETS",
    "DesignTargets",
    "adaptation_gain",
    "design_inertia",
    "law_gains",
    "pd_gains",
    "retarget_adaptation_gain",
]


# ------------------------------------------------------------------------------ per law
def law_gains(law_id: str, robot: Robot, targets: DesignTargets = DEFAULT_TARGETS) -> dict:
    """The generic gains of a law on ``robot`` (an arm the thesis prints none for).

    The thesis symbols follow from ω, ζ, τ_a and the design inertia D (module docstring):

    * PD-type position/velocity gains (pd_gravity K_p/K_d, whitcomb/berghuis/accel/compensator
      K1/K2, the compensators' and bounded's σ): K1 = ω²D + ωB (B the URDF joint damping,
      :func:`pd_gains`), K2 = 2ζωD, σ = K2;
    * computed torque and [8]'s K1/K2 inside M̂[·]: K_p = ω², K_d = 2ζω (1/s², 1/s);
    * adaptation k_g / Γ⁻¹: :func:`adaptation_gain` with the law's K on S, one entry per
      parameter of the ``auto`` parameterization (another one: :func:`retarget_adaptation_gain`);
    * the dimensionless cross-term weights stay as before (ε₀ = 0.1, λ₀ = λ₀₁ = 0.5;
      compensator 1's virtual-reference λ₀ = ω/4, 5 1/s at ω = 20);
    * accel's K3 = 0.01 D (a light acceleration feedback, as the thesis's first setting);
    * the sliding-observer adaptive laws (A4, A5): σ11 = max‖M⁻¹g‖ (A4's ρ ≥ ‖r̈ − ẋ₂‖ for the
      free-fall part of ẋ₂: from θ̂(0) = 0 the arm first falls, and a smaller ρ loses the
      sliding patch), a patch Λ1 = Λ2 = 1 (μ = Λ2Λ1⁻¹ = 1) and a boundary layer 10⁻³ (λ1/w =
      10³ 1/s, inside a 1 ms RK4 step); K2 = c·diag M limited to 300 1/s as before; Γe of
      observer_tracking = min(10, √(4.75 K2)) (a5.13 with margin 4); [10]'s law
      (canudas_adaptive) likewise σ1 = max‖M⁻¹g‖, Λ1 = Λ2 = 1, Γ⁻¹ = 1, boundary layer 10⁻³.
    """
    kp, kd = pd_gains(robot, targets)
    w, z = targets.bandwidth, targets.damping
    lam = 0.25 * w
    kg = adaptation_gain(robot, kd, targets)
    d = design_inertia(robot)
    if law_id == "pd_gravity":
        return {"Kp": kp, "Kd": kd}
    if law_id == "computed_torque":
        return {"Kp": w * w, "Kd": 2.0 * z * w}
    if law_id == "whitcomb":
        return {"K1": kp, "K2": kd, "eps0": 0.1, "kg": kg}
    if law_id == "berghuis":
        return {"K1": kp, "K2": kd, "lambda0": 0.5, "kg": kg}
    if law_id in ("accel", "accel_printed"):
        return {"K1": kp, "K2": kd, "K3": 0.01 * d, "eps0": 0.1, "kg": kg}
    if law_id == "compensator1":
        kg1 = adaptation_gain(robot, kd, targets, per_parameter=False)
        return {"lambda0": lam, "lambda01": 0.5, "K2": kd, "sigma": kd, "kg": kg1}
    if law_id in ("compensator2", "compensator3"):
        out = {"lambda0": 0.5, "K1": kp, "K2": kd, "sigma": kd, "kg": kg}
        if law_id == "compensator2":
            out["lambda01"] = 0.5
        return out
    if law_id in ("observer_uncertainty", "observer_tracking"):
        b = arm_bounds(robot)
        out = {
            "K2": observer_k2(robot),
            "Lam": 5.0,
            "Lam1": 1.0,
            "Lam2": 1.0,
            "Gamma1": 0.001,
            "Gamma2": 10.0,
            "Gamma_inv": 1.0,
            "sigma01": 0.0,
            "sigma11": b.a_g_max,
            "sigma12": 0.02,
            "boundary_layer": 1e-3,
        }
        if law_id == "observer_tracking":
            out["Gamma_e"] = np.minimum(10.0, np.sqrt(4.75 * np.asarray(out["K2"])))
        return out
    if law_id == "canudas_adaptive":
        from thesis_ctl.controllers.adaptive import generic_pd

        return {
            "K2": generic_pd(robot)[1],
            "Lam": 5.0,
            "Lam1": 1.0,
            "Lam2": 1.0,
            "Gamma1": 0.001,
            "Gamma2": 0.0,
            "Gamma_inv": 1.0,
            "boundary_layer": 1e-3,
            "sigma0": 1.0,
            "sigma1": arm_bounds(robot).a_g_max,
            "sigma2": 8.0,
        }
    raise KeyError(law_id)


def observer_k2(robot: Robot, rate: float = 300.0) -> np.ndarray:
    """K2 = c·diag(M) at mid-range, c = min(20, rate/λmax(M⁻¹ diag M)): the K_D of
    :func:`~thesis_ctl.controllers.adaptive.generic_pd` (c = 20), lowered until the fastest mode
    of M⁻¹K2 is ``rate`` 1/s (≈ 270 1/s for the printed K2 = 200 on the vertical arm)."""
    from thesis_ctl.controllers.adaptive import generic_pd

    _, kd = generic_pd(robot)
    lo = np.where(np.isfinite(robot.lower), robot.lower, 0.0)
    hi = np.where(np.isfinite(robot.upper), robot.upper, 0.0)
    M = robot.M(0.5 * (lo + hi))
    d = np.asarray(kd, dtype=float) / 20.0  # generic_pd's (floored) diagonal of M
    kappa = float(np.max(np.linalg.eigvals(np.linalg.solve(M, np.diag(d))).real))
    return min(20.0, rate / kappa) * d
