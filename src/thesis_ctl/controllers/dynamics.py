"""Dynamics a law needs beyond the :class:`~thesis_ctl.robot.Robot` API.

* :func:`estimated_mass_matrix`: M̂(q) of the model whose parameters are θ̂, for any θ̂ (the
  acceleration-feedback laws' P(q) = M̂(M̂ + K3)⁻¹, eq. 3.6);
* :func:`dynamics_bounds`: sampled row-wise bounds (M_M, C_M, G_M) of an arm's dynamics (the
  bounded form's limits, section 3.2.3, and condition 3.32).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from thesis_ctl.parameters import (
    BaseParameterization,
    Parameterization,
    StandardParameterization,
)
from thesis_ctl.robot import Robot

__all__ = ["dynamics_bounds", "estimated_mass_matrix"]


def _spatial_inertia_map() -> np.ndarray:
    """(6, 6, 10): the spatial inertia (Pinocchio's (linear, angular) order) as a linear map
    of the 10 dynamic parameters [m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (no division by m, so
    it is valid for any, even non-physical, parameter values)."""
    A = np.zeros((6, 6, 10))
    A[0, 0, 0] = A[1, 1, 0] = A[2, 2, 0] = 1.0
    S = np.zeros((3, 3, 3))  # skew(h) = S @ h
    S[0, 1, 2], S[0, 2, 1] = -1.0, 1.0
    S[1, 0, 2], S[1, 2, 0] = 1.0, -1.0
    S[2, 0, 1], S[2, 1, 0] = -1.0, 1.0
    A[:3, 3:, 1:4] = -S
    A[3:, :3, 1:4] = S
    for (i, j), k in {
        (0, 0): 4,
        (0, 1): 5,
        (1, 0): 5,
        (1, 1): 6,
        (0, 2): 7,
        (2, 0): 7,
        (1, 2): 8,
        (2, 1): 8,
        (2, 2): 9,
    }.items():
        A[3 + i, 3 + j, k] = 1.0
    return A.reshape(36, 10)


_PHI_MAP = _spatial_inertia_map()


def estimated_mass_matrix(param: Parameterization, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """M̂(q) of the model whose parameters (in ``param``) are θ, exactly, for any θ.

    For the standard and base parameterizations (θ = π, or θ = π restricted to the base
    columns, the others zero) it is Σ_b J_bᵀ Φ(π̂_b) J_b + diag(armature) with J_b the body
    Jacobians (one kinematics pass); otherwise column by column, M̂ e_k = Y(q, 0, 0, e_k) θ − ĝ.
    """
    n = param.n
    # keyed on the class, not on `kind`: a SubsetParameterization copies its base's kind, not
    # its column layout, so it takes the column route
    if type(param) in (BaseParameterization, StandardParameterization):
        robot = param.robot
        if isinstance(param, BaseParameterization):
            pi = np.zeros(robot.n_parameters)
            pi[param.idx] = theta
        else:
            pi = np.asarray(theta, dtype=float)
        model, data = robot.model, robot.data
        pin.computeJointJacobians(model, data, q)
        J = np.stack([pin.getJointJacobian(model, data, j, pin.LOCAL) for j in range(1, n + 1)])
        Phi = (_PHI_MAP @ pi[: 10 * n].reshape(n, 10).T).T.reshape(n, 6, 6)
        M = np.einsum("bki,bkj->ij", J, Phi @ J)
        M[np.diag_indices(n)] += pi[10 * n : 11 * n]
        return 0.5 * (M + M.T)
    g_hat = param.gravity(q, theta)
    M = np.column_stack([param.mass_times(q, e_k, theta, g_hat) for e_k in np.eye(n)])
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
