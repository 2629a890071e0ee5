"""Inertial parameters and the regressor kernels: a leaf module (numpy and Pinocchio only).

Both :mod:`thesis_ctl.robot` and :mod:`thesis_ctl.parameters` build on what is here, so neither
needs the other's private parts:

* :data:`DYNAMIC_PARAMETER_NAMES` and :func:`parameter_names`: the order of π (10 per body, then
  one armature per joint, then, with friction, one viscous and one Coulomb coefficient per joint);
* :func:`point_mass_parameters`: the 10 parameters of a point mass (a payload);
* :func:`slotine_li_kernel`: the exact Slotine–Li regressor Y(q, v, v_r, a_r) from two calls of
  Pinocchio's joint-torque regressor;
* :func:`mass_matrix_of` and :func:`mass_form_gradient`: M(q) of any π (physical or not) and
  the gradient of uᵀM(q)u in π, from the joint Jacobians (M is linear in π);
* :func:`friction_columns`: the 2n friction columns of the plant convention
  M q̈ + C q̇ + g + B q̇ + F_c sgn(q̇) = τ (``docs/validation.md`` lists the rules; the columns'
  argument is discussed in :func:`friction_columns`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

__all__ = [
    "DYNAMIC_PARAMETER_NAMES",
    "FRICTION_PARAMETER_NAMES",
    "friction_columns",
    "mass_form_gradient",
    "mass_matrix_of",
    "parameter_names",
    "point_mass_parameters",
    "slotine_li_kernel",
]

#: Pinocchio's order of the 10 inertial parameters of one body (``Inertia.toDynamicParameters``):
#: mass, first moments m·c, and the inertia tensor about the *joint frame origin*.
DYNAMIC_PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")

#: Names of the two friction parameters of a joint: viscous b (N·m·s/rad) and Coulomb f_c (N·m),
#: as URDF ``<dynamics damping friction>`` (Pinocchio's ``model.damping``, ``model.friction``).
FRICTION_PARAMETER_NAMES = ("damping", "friction")

_INV_SQRT8 = 1.0 / np.sqrt(8.0)


def parameter_names(joint_names: Sequence[str], *, friction: bool = False) -> list[str]:
    """Names of π's entries for joints ``joint_names``.

    ``"<joint>.<m|mcx|...|Izz>"`` for every body, then ``"<joint>.armature"``; with ``friction``
    then ``"<joint>.damping"`` for every joint and ``"<joint>.friction"`` for every joint (the
    column order of :func:`friction_columns`).
    """
    names = [f"{j}.{p}" for j in joint_names for p in DYNAMIC_PARAMETER_NAMES]
    names += [f"{j}.armature" for j in joint_names]
    if friction:
        names += [f"{j}.{p}" for p in FRICTION_PARAMETER_NAMES for j in joint_names]
    return names


def point_mass_parameters(mass: float, p: np.ndarray) -> np.ndarray:
    """The 10 dynamic parameters of a point mass ``mass`` at point ``p`` of a joint frame.

    Parameters
    ----------
    mass
        Mass in kg.
    p
        Position of the point in the joint frame, shape (3,).

    Returns
    -------
    numpy.ndarray
        ``[m, m px, m py, m pz, m(py²+pz²), −m px py, m(px²+pz²), −m px pz, −m py pz, m(px²+py²)]``.
    """
    px, py, pz = (float(x) for x in p)
    return mass * np.array(
        [
            1.0,
            px,
            py,
            pz,
            py * py + pz * pz,
            -px * py,
            px * px + pz * pz,
            -px * pz,
            -py * pz,
            px * px + py * py,
        ]
    )


def slotine_li_kernel(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    v_r: np.ndarray,
    a_r: np.ndarray,
) -> np.ndarray:
    """Y(q, v, v_r, a_r), shape (n, 11 n), with ``Y @ π == M(q) a_r + C(q, v) v_r + g(q)``.

    Unchecked kernel for hot loops: ``q, v, v_r, a_r`` are float arrays of shape (n,) of a model
    with nq = nv = n one-dof joints. Pinocchio's C(q, v) w is the symmetric bilinear
    (Christoffel) form B(v, w) and its torque regressor gives Y(q, u, b) π = M b + B(u, u) + g,
    so polarisation gives, with two regressor calls,

        Y_SL = 2 · Y(q, (v + v_r)/√8, a_r/2) − Y(q, (v − v_r)/2, 0)

    since 2·[M a_r/2 + B(v+v_r, v+v_r)/8 + g] − [B(v−v_r, v−v_r)/4 + g] = M a_r + B(v, v_r) + g.
    The armature columns are ``diag(a_r)``.
    """
    n = model.nv
    nb = 10 * n
    Y = np.zeros((n, 11 * n))
    Yb = Y[:, :nb]
    Y1 = pin.computeJointTorqueRegressor(model, data, q, (v + v_r) * _INV_SQRT8, 0.5 * a_r)
    np.multiply(Y1, 2.0, out=Yb)
    Yb -= pin.computeJointTorqueRegressor(model, data, q, 0.5 * (v - v_r), np.zeros(n))
    Y.reshape(-1)[nb :: 11 * n + 1] = a_r  # Y[i, nb + i] = a_r[i]
    return Y


def friction_columns(w: np.ndarray) -> np.ndarray:
    """The 2n friction columns ``[diag(w), diag(sgn w)]`` at joint velocity ``w``, shape (n, 2n).

    With the friction parameters ``[b, f_c]`` (per joint, :data:`FRICTION_PARAMETER_NAMES`) they
    give ``B w + F_c sgn(w)``: the plant's friction torque at w = q̇ (the plant convention is
    M q̈ + C q̇ + g + B q̇ + F_c sgn(q̇) = τ, eq. (1.4b) of the thesis with F(q̇) = B q̇ + F_c sgn q̇).

    In the Slotine–Li regressor the columns are taken at w = v_r, not at the measured q̇ of
    (1.4b). The passivity argument of the adaptive laws is kept: with s = q̇ − v_r and
    V = ½ sᵀ M s + ½ θ̃ᵀ Γ⁻¹ θ̃, the plant's friction differs from the modelled one by
    B s + F_c (sgn q̇ − sgn v_r), and sᵀ B s ≥ 0, sᵢ (sgn q̇ᵢ − sgn v_r,ᵢ) ≥ 0 (sgn is
    non-decreasing and q̇ᵢ − v_r,ᵢ = sᵢ), so both enter V̇ as extra dissipation
    −sᵀ B s − sᵀ F_c (sgn q̇ − sgn v_r) ≤ 0 and V̇ ≤ −sᵀ K s still holds. Taking v_r keeps the
    regressor a function of the reference (v_r carries no measured-velocity noise, and the
    Coulomb column does not chatter with s); at v_r = q̇ it equals the plant's friction exactly.
    """
    n = w.shape[0]
    F = np.zeros((n, 2 * n))
    F.reshape(-1)[:: 2 * n + 1] = w  # F[i, i] = w[i]
    F.reshape(-1)[n :: 2 * n + 1] = np.sign(w)  # F[i, n + i] = sgn(w[i])
    return F


def _spatial_inertia_map() -> np.ndarray:
    """(36, 10): the spatial inertia (Pinocchio's (linear, angular) order), flattened, as a
    linear map of the 10 dynamic parameters [m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (no division
    by m, so it is valid for any, even non-physical, parameter values)."""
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


def _local_jacobians(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """The joint Jacobians J_j(q) in the joint frames (``LOCAL``), stacked: shape (n, 6, n)."""
    pin.computeJointJacobians(model, data, q)
    J = np.empty((model.nv, 6, model.nv))
    for j in range(1, model.nv + 1):
        J[j - 1] = pin.getJointJacobian(model, data, j, pin.LOCAL)
    return J


def mass_matrix_of(model: pin.Model, data: pin.Data, q: np.ndarray, pi: np.ndarray) -> np.ndarray:
    """M(q) of the arm whose parameters are ``pi`` (10 per body, then armature), any values.

    M(q) = Σ_j J_jᵀ I_j J_j + diag(armature), with J_j the Jacobian of body j in its joint frame
    and I_j = [[m 1, −[h]×], [[h]×, I_o]] its spatial inertia (h = m c, I_o about the joint
    origin), linear in π_j: no division by the mass, so zero or negative masses are allowed
    (an adaptive estimate θ̂ need not be physical). Equal to ``pin.crba`` where π is physical.
    Overwrites the Jacobians in ``data``.
    """
    n = model.nv
    J = _local_jacobians(model, data, q)
    P = np.asarray(pi, dtype=float)
    I6 = (_PHI_MAP @ P[: 10 * n].reshape(n, 10).T).T.reshape(n, 6, 6)
    Jf = J.reshape(6 * n, n)
    M = Jf.T @ np.matmul(I6, J).reshape(6 * n, n)
    M[np.diag_indices(n)] += P[10 * n : 11 * n]
    return M


def mass_form_gradient(
    model: pin.Model, data: pin.Data, q: np.ndarray, u: np.ndarray
) -> np.ndarray:
    """∂(uᵀ M(q; π) u)/∂π, shape (11 n,): uᵀMu is linear in π, so this is also uᵀM(q; e_k)u.

    With ν_j = J_j u = (v, ω) in body j's joint frame, ν_jᵀ I_j ν_j = m|v|² + 2h·(v × ω) + ωᵀI_oω,
    so body j's 10 entries are [|v|², 2(v × ω), ωx², 2ωxωy, ωy², 2ωxωz, 2ωyωz, ωz²] (Pinocchio's
    order, :data:`DYNAMIC_PARAMETER_NAMES`), and the armature entries are u∘u. ``u`` of shape
    (n, k) gives the k gradients as rows, shape (k, 11 n). Overwrites the Jacobians in ``data``.
    """
    n = model.nv
    U = np.asarray(u, dtype=float)
    U2 = U.reshape(n, -1)
    nu = np.einsum("jai,ik->kja", _local_jacobians(model, data, q), U2)  # (k, n, 6)
    v, w = nu[..., :3], nu[..., 3:]
    cols = np.empty((*nu.shape[:2], 10))
    cols[..., 0] = np.einsum("kja,kja->kj", v, v)
    cols[..., 1:4] = 2.0 * np.cross(v, w)
    cols[..., 4] = w[..., 0] * w[..., 0]
    cols[..., 5] = 2.0 * w[..., 0] * w[..., 1]
    cols[..., 6] = w[..., 1] * w[..., 1]
    cols[..., 7] = 2.0 * w[..., 0] * w[..., 2]
    cols[..., 8] = 2.0 * w[..., 1] * w[..., 2]
    cols[..., 9] = w[..., 2] * w[..., 2]
    out = np.concatenate([cols.reshape(len(nu), -1), (U2 * U2).T], axis=1)
    return out[0] if U.ndim == 1 else out
