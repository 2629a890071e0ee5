"""Gains from the arm's bounds and a few named design targets (issue 11, item 2).

One place for the formulas every law's ``generic_gains`` calls. The targets a control engineer
thinks in (:class:`DesignTargets`):

* ``bandwidth`` ω (rad/s) of the position loop and its ``damping`` ratio ζ;
* ``observer_ratio``: how much faster than ω the observer converges (the sliding-observer
  adaptive laws: than the rate κ at which their torque answers a velocity observation error,
  :func:`sliding_observer_gains`), and ``relay_fraction`` ε: the most their relay may move
  x̃2 within one layer time, as a fraction of the patch (:func:`layer_rate`);
* ``adaptation_time`` τ_a (s): the time constant of the fastest adaptation mode.

**Design inertia.** The PD-type laws multiply their gains by nothing: the closed loop is
M(q)ë + K_d ė + K_p e ≈ 0, with modes eig(M⁻¹K). A diagonal K = k·D puts them at k·eig(M⁻¹D).
We take D = diag M(q_home) (a joint for which home is singular, M_ii(q_home) below a
tenth of its median over the box, takes that median: :func:`design_inertia`, errata G7).
No diagonal D makes all modes equal: over the sampled box,
eig(M⁻¹D) spans [0.067, 33] on xarm7, [0.13, 55] on the Panda, [0.51, 28] on ur10 with this D
(D = max_q diag M(q): [0.43, 264], [0.44, 138], [0.52, 28]; measured with 50 samples, seed 3).
The slowest mode sets the tracking, the fastest the step: :func:`~thesis_ctl.tuning.safe_dt`
follows the fastest, k·max eig(M⁻¹D), not k (eig(M⁻¹ diag M) reaches 74 on a Franka FR3).
Where a law multiplies by M̂ itself (computed torque), its gains are in 1/s² and 1/s and need
no inertia. The stiffness K_p of the PD-type laws is on the coupled inertia D_c = D + Σ_{j≠i}
|M_ij(q_home)| (:func:`coupled_inertia`, errata G9): Gershgorin's row bound makes it hold the
inertial torque the other joints' motion puts on joint i, which a light wrist with heavy
neighbours cannot (the Gen3's joint 6, D_c = 12.3 D); their damping stays on D.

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
compensator1 kept the scalar design until the friction feedforward (errata G1): with this Γ it
diverged on z1 and xarm7; it now uses it too, with λ₀ = 1 (errata G4).

**Model-free laws.** The bounded form and its printed form have no ĝ(q): their PD part holds
the model term alone, so their K1 is sized from the arm's row bounds and a position tolerance
(:func:`model_free_pd`, errata G3), on the free inertia D_f (:func:`free_inertia`).
"""

from __future__ import annotations

import numpy as np

from thesis_ctl.robot import Robot
from thesis_ctl.tuning.adaptation import (
    DEFAULT_TARGETS,
    DesignTargets,
    adaptation_gain,
    coupled_inertia,
    design_inertia,
    pd_gains,
    retarget_adaptation_gain,
)
from thesis_ctl.tuning.bounds import arm_bounds

__all__ = [
    "DEFAULT_TARGETS",
    "DesignTargets",
    "adaptation_gain",
    "coupled_inertia",
    "design_inertia",
    "law_gains",
    "pd_gains",
    "retarget_adaptation_gain",
]


#: compensator2's generic λ₀ (its k_g is the design over λ₀², see :func:`law_gains`)
COMPENSATOR2_LAMBDA0 = 0.5


# ------------------------------------------------------------------------------ per law
def law_gains(law_id: str, robot: Robot, targets: DesignTargets = DEFAULT_TARGETS) -> dict:
    """The generic gains of a law on ``robot`` (an arm the thesis prints none for).

    The thesis symbols follow from ω, ζ, τ_a and the design inertia D (module docstring):

    * PD-type position/velocity gains (pd_gravity K_p/K_d, whitcomb/berghuis/accel/compensator
      K1/K2, the compensators' and bounded's σ): K1 = ω²D_c + ωB (B the URDF joint damping,
      D_c = D plus the off-diagonal row sum of |M(q_home)|, :func:`pd_gains`, errata G9),
      K2 = 2ζωD, σ = K2;
    * computed torque and [8]'s K1/K2 inside M̂[·]: K_p = ω², K_d = 2ζω (1/s², 1/s);
    * adaptation k_g / Γ⁻¹: :func:`adaptation_gain` with the law's K on S, one entry per
      parameter of the ``auto`` parameterization (another one: :func:`retarget_adaptation_gain`);
    * the dimensionless cross-term weights stay as before (ε₀ = 0.1, λ₀ = λ₀₁ = 0.5);
      compensator 1's virtual-reference λ₀ = 1 (4 × its bound ¼; errata G4), and
      compensator 2's k_g is the design over λ₀² (its 3.24 adapts along λ₀S₂);
    * the bounded form and its printed form (no ĝ): :func:`bounded_gains`,
      :func:`bounded_printed_gains` (errata G3);
    * accel's K3 = 0.01 D (a light acceleration feedback, as the thesis's first setting);
    * the sliding-observer adaptive laws (A4, A5, and [10]'s): :func:`sliding_observer_gains`
      — K2 = 2ζωD, Λ = ω/(2ζ) (the PD family's loop on the patch), Γ⁻¹ = k_g designed with K2,
      Λ1 = Λ2 = 1 (μ = Λ2Λ1⁻¹ = 1), boundary layer w = Λ1/β, β = :func:`layer_rate`
      = max(r κ, σ11/(ε Λ1)) (the observer r = ``observer_ratio`` times faster than the
      torque's answer κ to an x̃2, and the relay's move of x̃2 within 1/β at most ε =
      ``relay_fraction`` of the patch); σ11 = max‖M⁻¹g‖
      (A4's ρ ≥ ‖r̈ − ẋ₂‖ for the free-fall part of ẋ₂, errata F1), σ12 = 0.02, σ01 = 0; Γe of
      observer_tracking = min(10, √(4.75 K2)) (a5.13 with margin 4); [10]'s law
      (canudas_adaptive) σ1 = max‖M⁻¹g‖, σ0 = 1 and σ2 = σ12 = 0.02 (its σ2 = 8 made the
      relay ρ ≈ 8‖τ‖: diverged on ur5 at 0.69 s, dt 4.3·10⁻⁴), Γ2 = 0 (errata C4, G5).
    """
    kp, kd = pd_gains(robot, targets)
    w, z = targets.bandwidth, targets.damping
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
        # λ₀ = 1 = 4 × case 1's bound λ₀ > ¼ (errata C8), not ω/4: the virtual reference puts
        # −λ₀M̂(θ̂)ė in τ, and from θ̂(0) = 0 M̂(θ̂) overshoots M (errata G4)
        return {"lambda0": 1.0, "lambda01": 0.5, "K2": kd, "sigma": kd, "kg": kg}
    if law_id == "compensator2":
        # θ̂' = −λ₀k_g WᵀS₂ with S₂ = λ₀ė + λe: for the fast part the adaptation gain on ė is
        # λ₀²k_g, so k_g = Γ/λ₀² gives each parameter's mode 1/τ_a (errata G4)
        lam0 = COMPENSATOR2_LAMBDA0
        return {
            "lambda0": lam0,
            "lambda01": 0.5,
            "K1": kp,
            "K2": kd,
            "sigma": kd,
            "kg": kg / lam0**2,
        }
    if law_id == "compensator3":
        return {"lambda0": 0.5, "K1": kp, "K2": kd, "sigma": kd, "kg": kg}
    if law_id == "bounded":
        return bounded_gains(robot, targets)
    if law_id == "bounded_printed":
        return bounded_printed_gains(robot, targets)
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
      diverge on xarm7 and z1 within 0.05 s from θ̂(0) = 0 (errata G5).
    * Γ⁻¹ = k_g of :func:`adaptation_gain` with K = K2 (one entry per parameter, τ_a).
    * Λ1 = Λ2 = 1 (a patch |x̃2ᵢ| < 1 rad/s, μ = Λ2Λ1⁻¹ = 1).
    * boundary layer w = Λ1/β with β = :func:`layer_rate`: in the layer Λ1 sat(x̃1/w) is x̃2
      low-passed at β, which must outrun the loop κ through which the torque feeds x̃2 back
      (β = 1000 1/s, the previous w = 10⁻³, is below κ = 1.3·10³ on xarm7 and z1: divergence)
      and keep the relay's move of x̃2 within 1/β a small part of the patch. β is then the
      loop's fastest mode and sets :func:`~thesis_ctl.tuning.safe_dt`.
    * M_lower = ``mass_band[0]`` = 0.1, M_upper = ``mass_band[1]`` = 10: the adaptation is
      projected so that M̂(q; θ̂) stays inside 0.1·M ⪯ M̂ ⪯ 10·M, M = M(q) of the model
      (:func:`~thesis_ctl.controllers.adaptive.inertia_band_projection`, not in the thesis).
      Its premise, 0.2·M ⪯ M_true ⪯ 5·M, holds for a plant between a fifth and five times the
      model in every direction of motion. Without it θ̂ from 0 drifted to an indefinite M̂
      (λ_min −0.36) on ur10_limited, where −Wᵀ and the torque feed the observer error back
      through M̂, and the wrist ran away; a floor m·I (m = ¼ λ_min(M)) instead kept M̂ ⪰ m but
      let it grow to where the loop outran the boundary layer on the UR10 file of
      ros-industrial (errata G8).
    """
    _, kd = pd_gains(robot, targets)
    lam = targets.bandwidth / (2.0 * targets.damping)
    lam1 = 1.0
    return {
        "K2": kd,
        "Lam": lam,
        "Lam1": lam1,
        "Lam2": 1.0,
        "Gamma_inv": adaptation_gain(robot, kd, targets),
        "boundary_layer": lam1 / layer_rate(robot, kd, lam, lam1, targets),
        "M_lower": targets.mass_band[0],
        "M_upper": targets.mass_band[1],
    }


def layer_rate(
    robot: Robot,
    K2: np.ndarray,
    lam: float,
    lam1: float = 1.0,
    targets: DesignTargets = DEFAULT_TARGETS,
) -> float:
    """β = Λ1/w, the rate of the sliding observers' boundary layer: the larger of two bounds.

    * β ≥ r κ (r = ``observer_ratio``, κ = :func:`velocity_loop_rate`): the layer's low-pass of
      x̃2 must outrun the loop through which the torque feeds x̃2 back into the arm (errata G5);
    * β ≥ ρ̄ / (ε Λ1) (ε = ``relay_fraction``, ρ̄ = max‖M⁻¹g‖ = σ11, the part of the relay
      ρ = σ11 + σ12‖τ‖ + ‖r̈‖ fixed by the arm): within the layer's time 1/β the relay moves x̃2
      by up to ρ/β, and that must stay a small fraction of the patch |x̃2| < Λ1 (errata G6:
      on the double pendulums and finger_edu, ρ̄/(5κ) = 0.064–0.080 Λ1 and the laws diverged;
      on the 17 other example-robot-data arms it is ≤ 0.039 Λ1 and they ran).
    """
    kappa = velocity_loop_rate(robot, K2, lam)
    rho = arm_bounds(robot).a_g_max
    return max(targets.observer_ratio * kappa, rho / (targets.relay_fraction * lam1))


def free_inertia(robot: Robot) -> np.ndarray:
    """D_f,i = 1 / (M(q_home)⁻¹)_ii, floored at 10⁻³ of its largest entry (n,): the inertia
    joint i meets when the other joints are free (its effective inertia; ≤ M_ii).

    A diagonal gain K = k·D_f has eig(M⁻¹K) = k·eig(M⁻¹D_f), and D_f^½ M⁻¹ D_f^½ has a unit
    diagonal at q_home (where the floor is not active), so its largest eigenvalue is at most n
    there. With D = diag M it is not bounded: (M⁻¹)_ii can exceed 1/M_ii by orders of magnitude
    on a light, coupled wrist (λmax(M⁻¹ diag M) reaches 33 on xarm7 over the box).
    """
    d = 1.0 / np.diag(np.linalg.inv(arm_bounds(robot).m_home))
    return np.maximum(d, 1e-3 * max(float(d.max()), 1e-9))


def model_free_pd(
    robot: Robot, targets: DesignTargets = DEFAULT_TARGETS
) -> tuple[np.ndarray, np.ndarray, float]:
    """(K1, K2, λ₀) of a law without a gravity model (the bounded form and its printed form,
    errata G3): the PD part alone must hold what the law does not model.

    * design inertia D_f = :func:`free_inertia`; K2 = 2ζω D_f (the damping of every PD-type
      law, on D_f);
    * K1_i = ω_i² D_f,i + ω_i B_i, ω_i = max(ω, √(ρ̄_i / (D_f,i ε_i))), ρ̄_i = M_M,i + C_M,i +
      G_M,i the row bound of Δ = M r̈ + C(q, ·)ṙ + g at a unit-scale reference (‖r̈‖ = 1,
      ‖q̇ − λe‖‖ṙ‖ = 1; :func:`~thesis_ctl.controllers.dynamics.dynamics_bounds`): the static
      error of the PD part, |e_i| ≤ |Δ_i|/K1_i, is at most ε_i = ``position_tolerance`` ·
      min(1, h_i / 1 rad), h_i the travel from q_home to the nearer limit
      (:func:`~thesis_ctl.tuning.bounds.joint_box`). Only K1 is raised: the fastest mode,
      λmax(M⁻¹K2), stays that of the base damping (a stiff K1 with the base K2 leaves the
      joint's slow pole at K1/K2, below it);
    * λ₀ = min(½ λ_A3, ω/2), λ_A3 = :func:`a3_lambda_limit` (A3's region is case 3's:
      K2 − λM(q) ≻ 0, errata C10).
    """
    from thesis_ctl.controllers.dynamics import dynamics_bounds
    from thesis_ctl.tuning.bounds import joint_box

    w, z = targets.bandwidth, targets.damping
    d = free_inertia(robot)
    rows = dynamics_bounds(robot)
    lo, hi = joint_box(robot)
    q_home = np.asarray(robot.q_home, dtype=float)
    h = np.minimum(np.minimum(q_home - lo, hi - q_home), 1.0)
    eps = targets.position_tolerance * np.where(h > 0.0, h, 1.0)
    wi = np.maximum(w, np.sqrt(rows.sum(axis=1) / (d * eps)))
    k1 = wi * wi * d + wi * np.maximum(robot.damping, 0.0)
    k2 = 2.0 * z * w * d
    lam0 = min(0.5 * a3_lambda_limit(robot, k2), 0.5 * w)
    return k1, k2, lam0


def bounded_gains(robot: Robot, targets: DesignTargets = DEFAULT_TARGETS) -> dict:
    """The generic gains of the bounded form (``bounded``, section 3.2.3, A3; errata G3).

    The law is model-free: it has no ĝ(q), only the adaptive bounds ρ̂_i = φᵀθ̂_i along
    sat(S_i/δ_i). With :func:`model_free_pd`'s K1, K2, λ₀ (σ = K2):

    * the limits θ_max = 2 (M_M, C_M, G_M)_i, twice the sampled row bounds (errata C11);
    * the layer: δ = 0 and the slope cap s = K2 (``layer_slope``), i.e. δ_i = ρ̂_i/s_i: inside
      the layer the bound term is −s_i S_i whatever ρ̂_i, so it adds at most K2 to the loop's
      damping (the previous fixed δ = 0.05 made the slope ρ̂_i/δ: a fastest mode of 4.7·10⁴ 1/s
      on xarm7, a 2.7·10⁻⁵ s step);
    * k_g of bound j of joint i = K2_i / (τ_a · max φ_j²), φ = [‖r̈‖, ‖q̇ − λe‖‖ṙ‖, 1] at
      unit-scale (ṙ, r̈): :func:`adaptation_gain`'s per-parameter design, G = YᵀK2⁻¹Y, for the
      bounds' regressor (row i of ρ̂ has φ in the columns of joint i).
    """
    from thesis_ctl.controllers.dynamics import dynamics_bounds

    k1, k2, lam0 = model_free_pd(robot, targets)
    rows = dynamics_bounds(robot)
    rng = np.random.default_rng(1)
    phi2 = np.ones(3)
    for _ in range(40):
        vr, ar = rng.uniform(-1.0, 1.0, (2, robot.n))
        phi2 = np.maximum(phi2, np.array([ar @ ar, (vr @ vr) ** 2, 1.0]))
    kg = (k2[None, :] / (targets.adaptation_time * phi2[:, None])).reshape(-1)
    return {
        "lambda0": lam0,
        "K1": k1,
        "K2": k2,
        "sigma": k2,
        "kg": kg,
        "M_M": 2.0 * rows[:, 0],
        "C_M": 2.0 * rows[:, 1],
        "G_M": 2.0 * rows[:, 2],
        "boundary_layer": 0.0,
        "layer_slope": k2,
    }


def bounded_printed_gains(robot: Robot, targets: DesignTargets = DEFAULT_TARGETS) -> dict:
    """The generic gains of the bounded form as printed (``bounded_printed``, errata C11b,
    G3): :func:`model_free_pd`'s K1, K2, λ₀ (its W of 5.15 has no gravity column: the
    PD part holds g), σ = K2, and the per-parameter k_g,j = 1/(τ_a · max G_jj),
    G = Wᵀ K2⁻¹ W with 5.15's W (:func:`~thesis_ctl.regressors.printed.
    printed_regressor`) at unit-scale (ṙ, r̈, ‖q̇ − λe‖), G_jj floored at 10⁻³ max G_jj (as
    :func:`adaptation_gain`)."""
    from thesis_ctl.regressors.printed import printed_regressor

    k1, k2, lam0 = model_free_pd(robot, targets)
    rng = np.random.default_rng(1)
    g = None
    for _ in range(40):
        vr, ar = rng.uniform(-1.0, 1.0, (2, robot.n))
        W = printed_regressor(vr, ar, float(np.linalg.norm(vr)))
        gj = np.sum(W * W / k2[:, None], axis=0)
        g = gj if g is None else np.maximum(g, gj)
    assert g is not None
    g = np.maximum(g, 1e-3 * float(g.max()))
    kg = 1.0 / (targets.adaptation_time * g)
    return {"lambda0": lam0, "K1": k1, "K2": k2, "sigma": k2, "kg": kg}


def a3_lambda_limit(robot: Robot, k2: np.ndarray, n_samples: int = 20) -> float:
    """The largest λ with K2 − λM(q) ≻ 0 at the sampled configurations (home, centre and
    ``n_samples`` seeded samples): 1 / max_q λmax(K2^-½ M(q) K2^-½)."""
    from thesis_ctl.tuning.bounds import sample_configurations

    k = np.sqrt(np.asarray(k2, dtype=float))
    worst = max(
        float(np.linalg.eigvalsh(robot.M(q) / np.outer(k, k))[-1])
        for q in sample_configurations(robot, n_samples, 0)
    )
    return 1.0 / worst
