"""Sampled bounds of an arm's dynamics over its joint box (issue 11, item 1).

Every number here is a **sampled estimate**: the extremes over the home posture, the centre of
the joint box and ``n_samples`` seeded uniform configurations in the box (a continuous or
unbounded joint ranges over one turn, [q_home − π, q_home + π]). Upper bounds (λ_max, ranges'
maxima, k_C, g_max) are multiplied by ``margin``, lower bounds (λ_min) divided by it, so that a
configuration the samples missed is still covered unless the extreme is sharper than the margin.
At each sampled q the Coriolis bound is rigorous (see :class:`ArmBounds`); across q it is
sampled like the rest.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from thesis_ctl.robot import Robot

__all__ = [
    "REFERENCE_FRACTION",
    "ArmBounds",
    "arm_bounds",
    "joint_box",
    "reference_caps",
    "sample_configurations",
]

#: a position limit beyond this (rad or m) counts as unbounded (the loader's stand-in is 1e6)
_UNBOUNDED = 1.0e4


@dataclass(frozen=True)
class ArmBounds:
    """Sampled bounds of the controller's model (see the module docstring).

    Attributes
    ----------
    n, n_samples, seed, margin
        Joints; random samples (plus home and centre); RNG seed; the safety factor applied.
    lam_min, lam_max
        min over q of λ_min(M(q)) / margin and max over q of λ_max(M(q)) · margin (armature
        included): λ_min I ≤ M(q) ≤ λ_max I.
    m_diag_min, m_diag_max
        Per joint, the range of M_ii(q) (not margined: a design value, not a bound).
    minv_diag_min, minv_diag_max
        Per joint, the range of (M(q)⁻¹)_ii (not margined).
    m_home
        M(q_home), the design posture.
    k_c
        Coriolis bound: ‖C(q, x) y‖ ≤ k_C ‖x‖ ‖y‖. At one q, with Γ_k = C(q, e_k),
        ‖C(q, x) y‖ = ‖Σ_k x_k Γ_k y‖ ≤ (Σ_k ‖Γ_k‖₂²)^½ ‖x‖ ‖y‖ (Cauchy–Schwarz); k_C is the
        sampled maximum of that, times margin.
    g_max, g_joint_max
        max ‖g(q)‖ · margin and, per joint, max |g_i(q)| · margin.
    a_g_max
        max ‖M(q)⁻¹g(q)‖ · margin: the free-fall acceleration (much below g_max/λ_min).
    velocity_limit, effort_limit
        The URDF limits per joint (inf where absent).
    lower, upper
        The sampled joint box.
    """

    n: int
    n_samples: int
    seed: int
    margin: float
    lam_min: float
    lam_max: float
    m_diag_min: np.ndarray
    m_diag_max: np.ndarray
    minv_diag_min: np.ndarray
    minv_diag_max: np.ndarray
    m_home: np.ndarray
    k_c: float
    g_max: float
    g_joint_max: np.ndarray
    a_g_max: float
    velocity_limit: np.ndarray
    effort_limit: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def minv_max(self) -> float:
        """Bound on ‖M(q)⁻¹‖ = 1/λ_min."""
        return 1.0 / self.lam_min

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (arrays as lists, inf as None)."""

        def conv(x: Any) -> Any:
            if isinstance(x, np.ndarray):
                return [conv(float(v)) for v in x.ravel()] if x.ndim == 1 else x.tolist()
            if isinstance(x, float) and not np.isfinite(x):
                return None
            return x

        return {k: conv(v) for k, v in asdict(self).items()}


def joint_box(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the sampled box: the limits, or q_home ± π for an unbounded joint (or
    one whose limits are a placeholder, lower ≥ upper)."""
    lo, hi = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
    free = (
        ~(np.isfinite(lo) & np.isfinite(hi))
        | (np.abs(lo) > _UNBOUNDED)
        | (np.abs(hi) > _UNBOUNDED)
        | (lo >= hi)  # a placeholder limit (lower = upper = 0 in double_pendulum)
    )
    home = np.asarray(robot.q_home, float)
    return np.where(free, home - np.pi, lo), np.where(free, home + np.pi, hi)


def sample_configurations(robot: Robot, n_samples: int, seed: int) -> np.ndarray:
    """Home posture, box centre and ``n_samples`` seeded uniform samples, shape (n_samples+2, n)."""
    lo, hi = joint_box(robot)
    rng = np.random.default_rng(seed)
    rand = rng.uniform(lo, hi, size=(n_samples, robot.n))
    return np.vstack([robot.q_home, 0.5 * (lo + hi), rand])


def coriolis_bound_at(robot: Robot, q: np.ndarray) -> float:
    """(Σ_k ‖C(q, e_k)‖₂²)^½: ‖C(q, x) y‖ ≤ this · ‖x‖ ‖y‖ at this q."""
    eye = np.eye(robot.n)
    return float(np.sqrt(sum(np.linalg.norm(robot.C(q, e), 2) ** 2 for e in eye)))


_CACHE: dict[bytes, ArmBounds] = {}


def model_key(robot: Robot) -> bytes:
    """What every sampled design quantity of an arm depends on: its parameters, armature,
    gravity and joint box (limits, home posture, velocity and effort limits). The key of the
    caches of :func:`arm_bounds`, the adaptation gain, :func:`~thesis_ctl.tuning.safe_dt` and
    the bounded form's row bounds: two arms with one model and different limits (ur10 /
    ur10_limited) must not share an entry."""
    parts = [
        robot.parameters(),
        np.asarray(robot.model.armature, float),
        np.asarray(robot.model.gravity.linear, float),
        robot.lower,
        robot.upper,
        robot.q_home,
        robot.velocity_limit,
        robot.effort_limit,
    ]
    return b"".join(np.ascontiguousarray(p, dtype=float).tobytes() for p in parts)


def _key(robot: Robot, n_samples: int, seed: int, margin: float) -> bytes:
    return model_key(robot) + np.array([n_samples, seed, margin], float).tobytes()


def arm_bounds(
    robot: Robot, *, n_samples: int = 200, seed: int = 0, margin: float = 1.25
) -> ArmBounds:
    """The sampled bounds of ``robot``'s model (cached per model, deterministic).

    Parameters
    ----------
    robot
        The controller's model.
    n_samples
        Random configurations besides home and centre (default 200).
    seed
        RNG seed of the samples.
    margin
        Factor (≥ 1) applied to the sampled extremes (default 1.25).
    """
    if margin < 1.0:
        raise ValueError(f"margin must be >= 1, got {margin}")
    key = _key(robot, n_samples, seed, margin)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    n = robot.n
    qs = sample_configurations(robot, n_samples, seed)
    lam_lo, lam_hi = np.inf, 0.0
    md_lo, md_hi = np.full(n, np.inf), np.zeros(n)
    mi_lo, mi_hi = np.full(n, np.inf), np.zeros(n)
    kc = 0.0
    g_norm, g_abs, a_g = 0.0, np.zeros(n), 0.0
    for q in qs:
        M = robot.M(q)
        w = np.linalg.eigvalsh(M)
        lam_lo, lam_hi = min(lam_lo, float(w[0])), max(lam_hi, float(w[-1]))
        d = np.diag(M)
        md_lo, md_hi = np.minimum(md_lo, d), np.maximum(md_hi, d)
        di = np.diag(np.linalg.inv(M))
        mi_lo, mi_hi = np.minimum(mi_lo, di), np.maximum(mi_hi, di)
        kc = max(kc, coriolis_bound_at(robot, q))
        g = robot.g(q)
        g_norm, g_abs = max(g_norm, float(np.linalg.norm(g))), np.maximum(g_abs, np.abs(g))
        a_g = max(a_g, float(np.linalg.norm(np.linalg.solve(M, g))))
    lo, hi = joint_box(robot)
    out = ArmBounds(
        n=n,
        n_samples=n_samples,
        seed=seed,
        margin=margin,
        lam_min=lam_lo / margin,
        lam_max=lam_hi * margin,
        m_diag_min=md_lo,
        m_diag_max=md_hi,
        minv_diag_min=mi_lo,
        minv_diag_max=mi_hi,
        m_home=robot.M(robot.q_home),
        k_c=kc * margin,
        g_max=g_norm * margin,
        g_joint_max=g_abs * margin,
        a_g_max=a_g * margin,
        velocity_limit=np.asarray(robot.velocity_limit, float).copy(),
        effort_limit=np.asarray(robot.effort_limit, float).copy(),
        lower=lo,
        upper=hi,
    )
    if len(_CACHE) > 64:
        _CACHE.clear()
    _CACHE[key] = out
    return out


#: the fraction of each joint's velocity limit (and effort-allowed acceleration) the generic
#: references may use
REFERENCE_FRACTION = 0.5


def reference_caps(
    robot: Robot, fraction: float = REFERENCE_FRACTION
) -> tuple[np.ndarray, np.ndarray]:
    """(|ṙ| cap, |r̈| cap) per joint for the generic references.

    The velocity cap is ``fraction`` × the URDF velocity limit; the acceleration cap is
    ``fraction`` × (effort_i − max|g_i|) / max M_ii: what the effort limit leaves after holding
    gravity, on the joint's largest inertia (a per-joint estimate that ignores the coupling).
    inf where the URDF gives no limit or effort does not exceed gravity.
    """
    b = arm_bounds(robot)
    v = fraction * b.velocity_limit
    spare = b.effort_limit - b.g_joint_max
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(np.isfinite(spare) & (spare > 0), fraction * spare / b.m_diag_max, np.inf)
    return v, a
