"""The bounded form of section 3.2.3 **as printed**: 5.15's regressor, θ̂' = −k_g WᵀS.

Kept beside :class:`~thesis_ctl.controllers.proposed_adaptive.BoundedForm` (``bounded``, the
adaptive-bounding reading, errata C11) the way ``accel_printed`` sits beside ``accel``: it is
the literal law, so a reader can see what the print gives (errata C11b).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.linalg import norm

from thesis_ctl.controllers.base import Controller, Gain
from thesis_ctl.regressors.printed import _columns, printed_regressor
from thesis_ctl.robot import Robot

__all__ = ["BoundedPrinted", "printed_regressor"]


def _vec(x: Any) -> np.ndarray:
    """A diagonal gain as a vector (gains may be stored as diagonal matrices or as vectors)."""
    a = np.asarray(x, dtype=float)
    return np.diag(a).copy() if a.ndim == 2 else a.copy()


class BoundedPrinted(Controller):
    r"""The bounded form, section 3.2.3, **as printed** (3.39–3.40 with 5.15's regressor).

    With e = q − r, λ = λ₀/(1 + ‖e‖), S = ė + λe (3.39) and the regressor W(‖q̇ − λe‖, ṙ, r̈)
    of eq. 5.15 (:func:`printed_regressor`; for n = 2 exactly the printed 2×7 matrix)

    .. math::

        \tau &= W(\|\dot q - \lambda e\|, \dot r, \ddot r)\,\hat\theta
                - K_1 e - K_2\dot e - \sigma_n\|e\|^2 S                      && (3.39)\\
        \dot{\hat\theta} &= -k_g\, W^T(\|\dot q - \lambda e\|, \dot r, \ddot r)\, S  && (3.40)

    θ̂ estimates 5.15's θ*(q) = [M11 M12 M22 C11 C12 C21 C22] (n = 2: 7 estimates; n joints:
    the n(n+1)/2 entries M_ij, i ≤ j, and the n² entries C_ij). Literal readings (errata C11b):
    3.39's "‖M̂(q)‖r̈ + ‖Ĉ‖ṙ + ĝ" is its own second line Wθ̂ (the estimate "‖θ̂‖" is the state);
    K₁‖e‖, K₂‖ė‖ are read K₁e, K₂ė (the V of 3.42 has ½eᵀK₁e); 3.40 adapts θ̄ = ‖θ̂‖ − θ*(q),
    whose rate is θ̂' − θ̇*(q): θ̇* is unknown and A3 (a3.8) drops it, so θ̂' = −k_g WᵀS. 5.15
    has no gravity column, so on an arm with gravity Wθ̂ cannot represent g(q) (Table IX).

    This is implementable; what fails is its Lyapunov argument: θ*(q) is not constant (V̇ of
    3.42 misses −θ̃ᵀk_g⁻¹θ̇*), and W θ*(q) = M r̈ + C(q, ·)ṙ only if 5.15's (2, 7) entry were
    ṙ₂ (errata B3). No V̇ ≤ 0 is claimed for it.

    ``theta_star`` (used only for θ̂(0) = ½θ* or θ*) is θ*(q) at the model's home posture with
    q̇ = 0, so its C entries are 0: the "true parameters" of 5.15 are not constants.

    Measures q and q̇. Gains: lambda0, K1, K2, sigma (diagonal), kg ("param", p×p diagonal).
    Printed defaults (:data:`thesis_ctl.controllers.defaults.PRINTED_GAINS`): 2-DOF payload arm
    (Table IV, line 1964) λ₀ = 0.5, K1 = 75 I, K2 = 40 I, k_g = 12, σ_n = 5000 I; 2-DOF vertical
    arm (Table IX) K1 = diag[10, 5], K2 = diag[5, 1], σ_n = 9000, λ₀ = 0.5, k_g = 10⁴ (not
    printed). Generic arms (:func:`thesis_ctl.tuning.design.bounded_printed_gains`, errata
    G3): K1, K2 = σ, λ₀ of :func:`~thesis_ctl.tuning.design.model_free_pd` (as ``bounded``:
    W has no gravity column, so the PD part must hold g(q)) and the per-parameter
    k_g,j = 1/(τ_a max_j (Wᵀ K2⁻¹ W)_jj) at a unit-scale reference. ``thesis-ctl gains`` reports
    the premise it cannot meet on an arm with gravity (W θ* = model term: at rest W = 0).
    """

    id = "bounded_printed"
    title = "Proposed: bounded form as printed (5.15's W, θ̂' = −k_g WᵀS; no V̇ ≤ 0)"
    equations = "3.39–3.40, 5.15"
    measures = ("q", "v")
    adaptive = True
    proposed = True
    gain_specs = {
        "lambda0": Gain("scalar", doc="λ₀ of λ = λ₀/(1 + ‖e‖), S = ė + λe"),
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "sigma": Gain("diag", doc="compensator gain σ_n of −σ‖e‖²S"),
        "kg": Gain("param", doc="adaptation gain k_g (p×p diagonal)"),
    }

    @classmethod
    def generic_gains(cls, robot: Robot) -> dict[str, Any]:
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # tuning.design.bounded_printed_gains

    def _setup_parameterization(self, gains: dict[str, Any]) -> None:
        m_idx, c_idx = _columns(self.n)
        self.p = len(m_idx) + len(c_idx)
        names = self.robot.joint_names
        self.parameter_names = [f"M[{names[i]},{names[j]}]" for i, j in m_idx] + [
            f"C[{names[i]},{names[j]}]" for i, j in c_idx
        ]

    def setup(self) -> None:
        g = self.gains
        self._k1 = _vec(g["K1"])
        self._k2 = _vec(g["K2"])
        self._sig = _vec(g["sigma"])
        self._kg = _vec(g["kg"])
        self._lam0 = float(g["lambda0"])

    def state_blocks(self) -> dict[str, int]:
        return {"theta_hat": self.p}

    def initial_state(self, q0, v0, ref0, theta_hat0=None) -> np.ndarray:
        """θ̂(0) as given (default 0)."""
        z = np.zeros(self.p)
        if theta_hat0 is not None:
            z[:] = theta_hat0
        return z

    def theta_of(self, plant: Robot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """5.15's θ*(q) = [M_ij (i ≤ j), C_ij] of ``plant`` at (q, v): M(q), C(q, v)."""
        m_idx, c_idx = _columns(self.n)
        M, C = plant.M(q), plant.C(q, v)
        return np.array([M[i, j] for i, j in m_idx] + [C[i, j] for i, j in c_idx])

    def theta_star(self, plant: Robot) -> np.ndarray:
        """θ*(q_home) with q̇ = 0 (see the class docstring)."""
        return self.theta_of(plant, plant.q_home, np.zeros(self.n))

    def calc(self, t, z, meas, ref):
        q, v = meas.q, meas.v
        r, rd, rdd = ref
        e = q - r
        ed = v - rd
        ne = float(norm(e))
        lam = self._lam0 / (1.0 + ne)
        S = ed + lam * e
        W = printed_regressor(rd, rdd, float(norm(v - lam * e)))
        tau = W @ z - self._k1 * e - self._k2 * ed - (ne * ne) * (self._sig * S)
        return tau, -self._kg * (W.T @ S)
