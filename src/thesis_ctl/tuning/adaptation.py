"""The design formulas of :mod:`thesis_ctl.tuning.design` that need no law (targets, design
inertia, PD gains, adaptation gain): importable by the controllers without an import cycle."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from thesis_ctl.robot import Robot
from thesis_ctl.tuning.bounds import arm_bounds, model_key, sample_configurations

if TYPE_CHECKING:
    from thesis_ctl.parameters import Parameterization

__all__ = [
    "DEFAULT_TARGETS",
    "DesignTargets",
    "adaptation_gain",
    "coupled_inertia",
    "design_inertia",
    "pd_gains",
    "retarget_adaptation_gain",
]


@dataclass(frozen=True)
class DesignTargets:
    """Named design targets (see the module docstring)."""

    bandwidth: float = 20.0
    damping: float = 1.0
    observer_ratio: float = 5.0
    #: the most the sliding observers' relay may move x̃2 within one boundary-layer time 1/β,
    #: as a fraction of the patch Λ1 (ρ̄/β ≤ ``relay_fraction``·Λ1, errata G6)
    relay_fraction: float = 0.02
    adaptation_time: float = 0.005
    #: (a, b): the sliding-observer adaptive laws keep a·M ⪯ M̂(q; θ̂) ⪯ b·M, M the model's
    #: M(q) (a projection, not in the thesis; errata G8)
    mass_band: tuple[float, float] = (0.1, 10.0)
    #: (rad) static error the PD part of a law without ĝ may leave (the bounded forms)
    position_tolerance: float = 0.01


DEFAULT_TARGETS = DesignTargets()


#: a joint whose M_ii at q_home is below this fraction of its median over the box takes the median
SINGULAR_HOME = 0.1


def design_inertia(robot: Robot) -> np.ndarray:
    """D = diag M(q_home), floored at 10⁻³ of its largest entry (n,).

    A joint whose M_ii(q_home) is below ``SINGULAR_HOME`` = 1/10 of its median over the box
    (home, centre and 20 seeded samples, :func:`sample_configurations`) takes the median: the
    home posture is singular for that joint. The Kinova Gen3 7-DOF (ros_kortex) stands upright
    at q = 0, on joint 1's axis: M₁₁ = 0.008 kg·m² there against a median of 0.36, so joint 1's
    gains were ~45× too soft (pd_gravity 64 %, errata G7). On the 21 example-robot-data arms the
    largest median/M_ii(q_home) is 5.1 (xarm7): none is changed.
    """
    d = np.diag(arm_bounds(robot).m_home).copy()
    med = np.median(
        np.array([np.diag(robot.M(q)) for q in sample_configurations(robot, 20, 0)]), axis=0
    )
    d = np.where(d < SINGULAR_HOME * med, med, d)
    return np.maximum(d, 1e-3 * max(float(d.max()), 1e-9))


def coupled_inertia(robot: Robot) -> np.ndarray:
    """D_c,i = D_i + Σ_{j≠i} |M_ij(q_home)| (n,): the design inertia (:func:`design_inertia`)
    plus joint i's inertial coupling to the other joints at home (errata G9).

    Since D_i ≥ M_ii(q_home), Gershgorin's row bound gives |(M(q_home) a)_i| ≤ D_c,i ‖a‖_∞ for
    every acceleration a: a stiffness K_p,i ≥ ω² D_c,i holds the inertial torque of the whole
    arm's motion on joint i to a static error of at most ‖a‖_∞ / ω². With D alone the Kinova
    Gen3 7-DOF's joint 6 (M_66 = 0.0093 kg·m², coupled to joint 2 by 0.0665 and to joint 4 by
    0.0337 at q = 0) left pd_gravity a 26 % tracking error there; D_c,6 = 12.3 D_6.
    """
    return _with_coupling(design_inertia(robot), robot)


def _with_coupling(d: np.ndarray, robot: Robot) -> np.ndarray:
    """d + Σ_{j≠i} |M_ij(q_home)|: :func:`coupled_inertia` from an already computed D."""
    m = np.abs(arm_bounds(robot).m_home)
    return d + m.sum(axis=1) - np.diag(m)


def pd_gains(
    robot: Robot, targets: DesignTargets = DEFAULT_TARGETS
) -> tuple[np.ndarray, np.ndarray]:
    """(K_p, K_d) = (ω² D_c + ω B, 2ζω D) as vectors (n,): the diagonal gains of a PD-type law.

    D is :func:`design_inertia`, D_c ≥ D :func:`coupled_inertia` (errata G9): the stiffness
    holds the coupled inertial torque, while the damping stays on D, so that the fastest mode,
    max eig(M⁻¹K_d), and with it the step, is that of the diagonal design (D_c in K_d too took
    the Gen3's step from 1.7·10⁻⁴ to 1.4·10⁻⁵ s). A joint with D_c,i = c·D_i then has the local
    poles of s² + 2ζωs + cω², at |s| = ω√c with damping ratio ζ/√c.

    B = diag(``robot.damping``), the URDF joint damping the plant applies (docs/plant.md). A
    joint whose damping dominates (b_i ≫ 2ζω D_i: the xarm7 wrist, b = 2 N·m·s against
    2ζωD = 0.017) is overdamped, with its slow pole near −K_p,i / b_i: the ω B term keeps it at
    about −ω. Without it xarm7's pd_gravity reached 191 % worst-joint error after 1 s on the
    default plant (30 % with it, before G9); the ideal plant (B = 0) is unchanged.
    """
    d = design_inertia(robot)
    w, z = targets.bandwidth, targets.damping
    b = np.maximum(robot.damping, 0.0)
    return w * w * _with_coupling(d, robot) + w * b, 2.0 * z * w * d


_KG_CACHE: dict[bytes, tuple[np.ndarray, float]] = {}
_G_FLOOR = 1e-3  # G_jj floored at this fraction of max G_jj: k_g spans at most 10³


def adaptation_gain(
    robot: Robot,
    k: np.ndarray,
    targets: DesignTargets = DEFAULT_TARGETS,
    *,
    parameterization: str | Parameterization = "auto",
    n_samples: int = 20,
    per_parameter: bool = True,
) -> np.ndarray:
    """Per-parameter k_g,j = 1 / (τ_a · max_q G_jj), G = Yᵀ K⁻¹ Y (module docstring), shape (p,).

    Parameters
    ----------
    robot
        The controller's model.
    k
        The diagonal gain on S (n,), e.g. K_2 of Whitcomb's law.
    targets
        ``adaptation_time`` τ_a is used.
    parameterization
        The law's parameterization (spec or object: its regressor Y).
    n_samples
        Sampled configurations (plus home and centre); each with two seeded unit-scale
        reference (ṙ, r̈) pairs.
    per_parameter
        False: the first, scalar design 1/(τ_a · max_q λ_max(G)) for every parameter (kept for
        compensator1, which diverges on z1 and xarm7 with the per-parameter gain: 0.044 s).

    G_jj is floored at 10⁻³ max G_jj (``_G_FLOOR``): k_g spans at most 10³. Unfloored, weakly
    excited columns got k_g up to 10⁸ on ur5 and whitcomb diverged there at 0.7 s of a 5 s run
    (tests/test_baselines.py).
    """
    from thesis_ctl.parameters import make_parameterization

    k = np.broadcast_to(np.asarray(k, dtype=float), (robot.n,))
    if isinstance(parameterization, str):
        param = None
        tag = parameterization.encode()
    else:
        param = parameterization
        tag = "\n".join(param.names).encode()
    key = model_key(robot) + k.tobytes() + tag  # the samples come from the joint box
    if key not in _KG_CACHE:
        if param is None:
            param = make_parameterization(robot, str(parameterization))
        rng = np.random.default_rng(1)
        worst = np.zeros(param.p)
        lmax = 0.0
        for q in sample_configurations(robot, n_samples, 0):
            for _ in range(2):
                vr, ar = rng.uniform(-1.0, 1.0, (2, robot.n))
                Y, _ = param.regress(q, vr, vr, ar)
                G = Y.T @ (Y / k[:, None])
                worst = np.maximum(worst, np.diag(G))
                lmax = max(lmax, float(np.linalg.eigvalsh(G)[-1]))
        top = float(worst.max()) if worst.size else 0.0
        _KG_CACHE[key] = (np.maximum(worst, _G_FLOOR * top) if top > 0 else worst, lmax)
    g, lmax = _KG_CACHE[key]
    if g.size == 0 or float(g.max()) <= 0.0:
        return np.ones_like(g)
    if not per_parameter:
        return np.full_like(g, 1.0 / (targets.adaptation_time * lmax))
    return 1.0 / (targets.adaptation_time * g)


def retarget_adaptation_gain(
    robot: Robot, gains: dict, param: Parameterization, key: str = "kg"
) -> None:
    """If ``gains[key]`` is this arm's generic (``"auto"``) k_g and the law runs another
    parameterization (another p), replace it by the one designed for ``param`` (in place).

    Called by the adaptive laws once their parameterization is known; a k_g the user gave, or
    a printed one, is left alone. ``key``: the gain's name (``"Gamma_inv"`` for the
    sliding-observer laws, whose Γ⁻¹ is designed with K = K2 = 2ζωD as well).
    """
    kg = gains.get(key)
    if not isinstance(kg, np.ndarray) or kg.ndim != 1 or kg.shape[0] == param.p:
        return
    if robot.thesis_arm:
        return
    kd = pd_gains(robot)[1]
    for per in (True, False):
        if np.array_equal(kg, adaptation_gain(robot, kd, per_parameter=per)):
            gains[key] = adaptation_gain(robot, kd, parameterization=param, per_parameter=per)
            return
