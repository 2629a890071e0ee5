"""Shared machinery of the adaptive laws: the parameterization and the θ̂ state block."""

from __future__ import annotations

from typing import Any

import numpy as np

from thesis_ctl.controllers.base import Controller, Reference3
from thesis_ctl.controllers.dynamics import estimated_mass_matrix
from thesis_ctl.parameters import Parameterization, make_parameterization
from thesis_ctl.robot import Robot

__all__ = ["AdaptiveController", "generic_pd", "inertia_band_projection", "mid_range_mass"]


class AdaptiveController(Controller):
    """A law with a parameter estimate θ̂ (state block ``"theta_hat"``).

    Parameters
    ----------
    robot
        The controller's model: its kinematics give the regressor; its inertial parameters are
        not used by the adaptive part (θ̂ replaces them).
    parameterization
        ``"auto"`` (default: the thesis's hand-written regressor on a thesis arm, else the base
        parameters), ``"base"``, ``"standard"``, ``"thesis"``, ``"payload:FRAME[:x,y,z]"``, or a
        :class:`~thesis_ctl.parameters.Parameterization`.
    **gains
        The law's gains.
    """

    adaptive = True

    def __init__(
        self, robot: Robot, *, parameterization: str | Parameterization = "auto", **gains: Any
    ):
        self._param_spec = parameterization
        super().__init__(robot, **gains)

    def _setup_parameterization(self, gains: dict[str, Any]) -> None:
        spec = self._param_spec
        self.param = (
            spec if isinstance(spec, Parameterization) else make_parameterization(self.robot, spec)
        )
        self.p = self.param.p
        self.parameter_names = list(self.param.names)
        from thesis_ctl.tuning.adaptation import retarget_adaptation_gain

        retarget_adaptation_gain(self.robot, gains, self.param)  # generic k_g for this param

    def state_blocks(self) -> dict[str, int]:
        return {"theta_hat": self.p}

    def initial_state(self, q0, v0, ref0: Reference3, theta_hat0=None) -> np.ndarray:
        z = np.zeros(self.nz)
        if theta_hat0 is not None:
            z[self.state_slices()["theta_hat"]] = theta_hat0
        return z

    def theta_star(self, plant: Robot) -> np.ndarray:
        return self.param.theta_star(plant)


def inertia_band_projection(
    param: Parameterization,
    q: np.ndarray,
    theta_hat: np.ndarray,
    theta_hat_dot: np.ndarray,
    gamma_inv: np.ndarray,
    M_ref: np.ndarray,
    lower: float,
    upper: float,
) -> np.ndarray:
    r"""θ̂̇ without the part that would push M̂(q; θ̂) out of a·M ⪯ M̂ ⪯ b·M (not in the thesis).

    M = ``M_ref`` is the controller model's M(q), a = ``lower``, b = ``upper`` (either ≤ 0:
    that side is off). Take the generalised eigenpairs of M̂(q; θ̂) against M, M̂u_i = μ_i M u_i
    with u_iᵀMu_i = 1, and c_i = ∂(u_iᵀM̂u_i)/∂θ (:meth:`Parameterization.mass_form_gradient`).
    Where the adaptation would move μ_i further out of the inner band [2a, b/2], remove that
    part in Γ's metric, in order of μ_i:

    .. math::

        \dot{\hat\theta} \leftarrow \dot{\hat\theta}
            - f_i\,\frac{\Gamma^{-1}c_i\,c_i^T\dot{\hat\theta}}{c_i^T\Gamma^{-1}c_i},
        \qquad f_i = \begin{cases}
            \min\bigl(1, (2a - \mu_i)/a\bigr) & \mu_i < 2a,\ c_i^T\dot{\hat\theta} < 0,\\
            \min\bigl(1, (\mu_i - b/2)/(b/2)\bigr) & \mu_i > b/2,\ c_i^T\dot{\hat\theta} > 0,
        \end{cases}

    the smooth projection operator (a band [a, 2a] below and [b/2, b] above instead of a
    switch), scaled by M in every direction. Why it keeps the laws' Lyapunov argument: if the
    true arm's M(q; θ*) lies in 2a·M ⪯ M(q; θ*) ⪯ (b/2)·M, then, u_iᵀM̂u_i being linear in θ,
    c_iᵀθ̃ = μ_i − u_iᵀM(q; θ*)u_i is < 0 where the lower side acts and > 0 where the upper
    side acts; either way each removal changes the adaptation term θ̃ᵀΓθ̂̇ of V̇ by
    −f_i(c_iᵀθ̃)(c_iᵀθ̂̇)/(c_iᵀΓ⁻¹c_i) ≤ 0: V̇ is never larger than without the projection.
    Returns ``theta_hat_dot`` itself when both sides are off or every μ_i is inside
    [2a, b/2]. Docs: ``docs/thesis-errata.md`` G8.
    """
    if lower <= 0.0 and upper <= 0.0:
        return theta_hat_dot
    Mh = estimated_mass_matrix(param, q, theta_hat)
    try:  # the common case, 2a·M ≺ M̂ ≺ (b/2)·M: Cholesky factorisations instead of eigh
        if lower > 0.0:
            np.linalg.cholesky(Mh - (2.0 * lower) * M_ref)
        if upper > 0.0:
            np.linalg.cholesky((0.5 * upper) * M_ref - Mh)
        return theta_hat_dot
    except np.linalg.LinAlgError:
        pass
    Li = np.linalg.inv(np.linalg.cholesky(M_ref))
    A = Li @ Mh @ Li.T
    mu, W = np.linalg.eigh(0.5 * (A + A.T))
    lo = mu < 2.0 * lower if lower > 0.0 else np.zeros(len(mu), dtype=bool)
    hi = mu > 0.5 * upper if upper > 0.0 else np.zeros(len(mu), dtype=bool)
    idx = np.flatnonzero(lo | hi)
    if idx.size == 0:
        return theta_hat_dot
    C = np.atleast_2d(param.mass_form_gradient(q, Li.T @ W[:, idx]))
    out = theta_hat_dot
    for c, i in zip(C, idx, strict=True):
        cd = float(c @ out)
        if lo[i] and cd < 0.0:
            f = min(1.0, (2.0 * lower - mu[i]) / lower)
        elif hi[i] and cd > 0.0:
            f = min(1.0, (mu[i] - 0.5 * upper) / (0.5 * upper))
        else:
            continue
        gc = gamma_inv * c
        out = out - (f * cd / float(c @ gc)) * gc
    return out


def generic_pd(robot: Robot, omega: float = 10.0, zeta: float = 1.0) -> tuple[np.ndarray, ...]:
    """Diagonal PD gains for an arm with no printed gains: K_p = ω² m_ii, K_d = 2ζω m_ii, with
    m_ii the diagonal of the model's M at the middle of the joint range (0 where unbounded)."""
    m = mid_range_mass(robot)
    return omega**2 * m, 2 * zeta * omega * m


def mid_range_mass(robot: Robot) -> np.ndarray:
    """The diagonal m_ii of the model's M at the middle of the joint range (0 where a limit is
    unbounded), floored at 10⁻³ of its largest entry."""
    lo = np.where(np.isfinite(robot.lower), robot.lower, 0.0)
    hi = np.where(np.isfinite(robot.upper), robot.upper, 0.0)
    m = np.diag(robot.M(0.5 * (lo + hi))).copy()
    return np.maximum(m, 1e-3 * max(float(m.max()), 1e-6))
