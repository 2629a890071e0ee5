"""Dynamics a law needs beyond the :class:`~thesis_ctl.robot.Robot` API.

* :func:`estimated_mass_matrix`: M̂(q) of the model whose parameters are θ̂, for any θ̂ (the
  acceleration-feedback laws' P(q) = M̂(M̂ + K3)⁻¹, eq. 3.6);
* :func:`dynamics_bounds`: sampled row-wise bounds (M_M, C_M, G_M) of an arm's dynamics (the
  bounded form's limits, section 3.2.3, and condition 3.32).
"""

from __future__ import annotations

import numpy as np

from thesis_ctl.parameters import Parameterization
from thesis_ctl.robot import Robot

__all__ = ["dynamics_bounds", "estimated_mass_matrix"]


def estimated_mass_matrix(param: Parameterization, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """M̂(q) of the model whose parameters (in ``param``) are θ, exactly, for any θ, symmetrised.

    :meth:`Parameterization.mass_matrix`: for the standard and base parameterizations (and the
    ones built on them: friction, a subset) Σ_b J_bᵀ Φ(π̂_b) J_b + diag(armature) with J_b the
    body Jacobians (one kinematics pass, :func:`thesis_ctl.inertia.mass_matrix_of`); otherwise
    column by column, M̂ e_k = Y(q, 0, 0, e_k) θ − ĝ.
    """
    M = param.mass_matrix(q, theta)
    return 0.5 * (M + M.T)


_BOUNDS_CACHE: dict[tuple, np.ndarray] = {}


def dynamics_bounds(robot: Robot, *, n_samples: int = 300, seed: int = 0) -> np.ndarray:
    """Sampled row-wise bounds of an arm's dynamics over its joint range, shape (n, 3).

    Row i is (M_M,i, C_M,i, G_M,i) with, over the sampled configurations q,

    * M_M,i = max ‖M(q)[i, :]‖ (so |[M(q) y]_i| ≤ M_M,i ‖y‖),
    * C_M,i = max over unit x, y of |[C(q, x) y]_i| (the spectral norm of the matrix
      Γ_i[k, j] = C(q, e_k)[i, j], so |[C(q, x) y]_i| ≤ C_M,i ‖x‖‖y‖),
    * G_M,i = max |g_i(q)|,

    with ``n_samples`` configurations uniform in the limits (q_home ± π where unbounded or a
    placeholder lower = upper, :func:`~thesis_ctl.tuning.bounds.joint_box`) plus the centre of
    the limits. These are lower estimates of the true suprema (the thesis arms' dynamics depend
    on one or two angles, so there they are accurate). Cached per model and joint box
    (:func:`~thesis_ctl.tuning.bounds.model_key`).
    """
    from thesis_ctl.tuning.bounds import joint_box, model_key

    key = (model_key(robot), n_samples, seed)  # model_key: the model with its sampled box
    hit = _BOUNDS_CACHE.get(key)
    if hit is not None:
        return hit.copy()

    rng = np.random.default_rng(seed)
    n = robot.n
    lo, hi = joint_box(robot)  # a placeholder limit lower = upper (double_pendulum): q_home ± π
    out = np.zeros((n, 3))
    eye = np.eye(n)
    samples = [0.5 * (lo + hi)] + [rng.uniform(lo, hi) for _ in range(n_samples)]
    for q in samples:
        M = robot.M(q)
        out[:, 0] = np.maximum(out[:, 0], np.linalg.norm(M, axis=1))
        out[:, 2] = np.maximum(out[:, 2], np.abs(robot.g(q)))
        Ck = np.stack([robot.C(q, e_k) for e_k in eye])  # Ck[k, i, j] = C(q, e_k)[i, j]
        out[:, 1] = np.maximum(
            out[:, 1], np.linalg.norm(np.transpose(Ck, (1, 0, 2)), ord=2, axis=(1, 2))
        )
    if len(_BOUNDS_CACHE) > 32:
        _BOUNDS_CACHE.clear()
    _BOUNDS_CACHE[key] = out
    return out.copy()
