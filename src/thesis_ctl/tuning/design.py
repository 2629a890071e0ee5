"""Gains from the arm's bounds and a few named design targets (issue 11, item 2).

One place for the formulas every law's ``generic_gains`` calls. The targets a control engineer
thinks in (:class:`DesignTargets`):

* ``bandwidth`` ω (rad/s) of the position loop and its ``damping`` ratio ζ;
* ``observer_ratio``: how much faster than ω the observer converges (the sliding-observer
  adaptive laws: than the rate κ at which their torque answers a velocity observation error,
  :func:`sliding_observer_gains`);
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
    * the sliding-observer adaptive laws (A4, A5, and [10]'s): :func:`sliding_observer_gains`
      — K2 = 2ζωD, Λ = ω/(2ζ) (the PD family's loop on the patch), Γ⁻¹ = k_g designed with K2,
      Λ1 = Λ2 = 1 (μ = Λ2Λ1⁻¹ = 1), boundary layer w = Λ1/(r κ) (the observer r =
      ``observer_ratio`` times faster than the torque's answer κ to an x̃2); σ11 = max‖M⁻¹g‖
      (A4's ρ ≥ ‖r̈ − ẋ₂‖ for the free-fall part of ẋ₂, errata F1), σ12 = 0.02, σ01 = 0; Γe of
      observer_tracking = min(10, √(4.75 K2)) (a5.13 with margin 4); [10]'s law
      (canudas_adaptive) σ1 = max‖M⁻¹g‖, σ0 = 1 and σ2 = σ12 = 0.02 (its σ2 = 8 made the
      relay ρ ≈ 8‖τ‖: diverged on ur5 at 0.69 s, dt 4.3·10⁻⁴), Γ2 = 0 (errata C4, G-obs-1).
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
    if law_id in ("observer_uncertainty", "observer_tracking", "canudas_adaptive"):
        sog = sliding_observer_gains(robot, targets)
        b = arm_bounds(robot)
        if law_id == "canudas_adaptive":
            return {
                **sog,
                "Gamma1": 0.001,
                "Gamma2": 0.0,
                "sigma0": 1.0,
                "sigma1": b.a_g_max,
                "sigma2": 0.02,
            }
        out = {
            **sog,
            "Gamma1": 0.001,
            "Gamma2": 10.0,
            "sigma01": 0.0,
            "sigma11": b.a_g_max,
            "sigma12": 0.02,
        }
        if law_id == "observer_tracking":
            out["Gamma_e"] = np.minimum(10.0, np.sqrt(4.75 * np.asarray(out["K2"])))
        return out
    raise KeyError(law_id)


def velocity_loop_rate(robot: Robot, K2: np.ndarray, lam: float, n_samples: int = 20) -> float:
    """κ = max_q max Re λ(M(q)⁻¹K2) + λ: the rate at which the law's torque answers an error x̃2
    of the observed velocity.

    In the sliding-observer adaptive laws τ = Y(x1, x̂2, q̇_r, q̈_r′)θ̂ − K2 S′ depends on x̂2
    through −K2 x̂2 and M̂q̈_r′ = … − M̂Λx̂2; at θ̂ = θ* an observation error x̃2 accelerates the
    arm by −(M⁻¹K2 + Λ)x̃2, which the model-free x̂2 equation sees as −ẋ2 (Λ = λI). Over home,
    the centre and ``n_samples`` seeded configurations (:func:`sample_configurations`, seed 0).
    """
    from thesis_ctl.tuning.bounds import sample_configurations

    k2 = np.broadcast_to(np.asarray(K2, dtype=float), (robot.n,))
    worst = 0.0
    for q in sample_configurations(robot, n_samples, 0):
        ev = np.linalg.eigvals(np.linalg.solve(robot.M(q), np.diag(k2)))
        worst = max(worst, float(np.max(ev.real)))
    return worst + float(lam)


def sliding_observer_gains(robot: Robot, targets: DesignTargets = DEFAULT_TARGETS) -> dict:
    """The designed gains shared by the sliding-observer adaptive laws ([10], 4.2.1, 4.2.2).

    * K2 = 2ζωD, Λ = ω/(2ζ)·I: S′ = x̂2 − ṙ + Λe, so on the patch (x̂2 ≈ q̇)
      M ë + K2 ė + K2Λ e ≈ 0 at θ̂ = θ*, i.e. the PD family's loop (K_d = 2ζωD,
      K_p = ω²D: both poles at −ω where M ≈ D). Λ stays a scalar: a per-joint Λ = K_p/K2 with
      the URDF damping (the PD family's ω²D + ωB, Λ₇ = 2318 on xarm7's wrist) made the laws
      diverge on xarm7 and z1 within 0.05 s from θ̂(0) = 0 (errata G-obs-1).
    * Γ⁻¹ = k_g of :func:`adaptation_gain` with K = K2 (one entry per parameter, τ_a).
    * Λ1 = Λ2 = 1 (a patch |x̃2ᵢ| < 1 rad/s, μ = Λ2Λ1⁻¹ = 1).
    * boundary layer w = Λ1/(r κ), r = ``observer_ratio``, κ = :func:`velocity_loop_rate`:
      in the layer Λ1 sat(x̃1/w) is x̃2 low-passed at β = Λ1/w, and the torque feeds x̃2 back
      into the arm's acceleration at the rate κ; the observer must be the faster loop
      (β = 1000 1/s, the previous w = 10⁻³, is below κ = 1.3·10³ on xarm7 and z1: divergence).
      β is then the loop's fastest mode and sets :func:`~thesis_ctl.tuning.safe_dt`.
    """
    _, kd = pd_gains(robot, targets)
    lam = targets.bandwidth / (2.0 * targets.damping)
    lam1 = 1.0
    kappa = velocity_loop_rate(robot, kd, lam)
    return {
        "K2": kd,
        "Lam": lam,
        "Lam1": lam1,
        "Lam2": 1.0,
        "Gamma_inv": adaptation_gain(robot, kd, targets),
        "boundary_layer": lam1 / (targets.observer_ratio * kappa),
    }
