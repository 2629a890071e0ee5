"""The proposed "bounded form", thesis section 3.2.3 (eqs. 3.39–3.43, A3), read as adaptive
*bounding*: the estimates are the bounds M_M, C_M (and G_M) of the dynamics, not parameters
(errata C11 in docs/thesis-errata.md)."""

from __future__ import annotations

import numpy as np

from thesis_ctl.controllers.base import Controller, Gain, norm
from thesis_ctl.controllers.compensator import _case3_quadratic, _case3_rate, _lam, _Sig
from thesis_ctl.controllers.dynamics import dynamics_bounds

__all__ = ["BoundedForm"]


class BoundedForm(Controller):
    r"""Proposed "bounded form", thesis section 3.2.3, read as adaptive **bounding**.

    The print (3.39) is not implementable as written: it takes norms of matrices that multiply
    vectors (‖M̂(q)‖ r̈, K₁‖e‖), and its "parameters" θ*(q) = [M11 M12 M22 C11 C12 C21 C22]
    (5.15) are state-dependent, so θ̃' ≠ θ̂' and A3's V̇ (which drops θ̇*) is wrong for them.
    The reading consistent with A3 — whose V, Q and region are exactly those of case 3 — and
    with the text ("the estimation is the upper bound of the parameter rather than the
    parameter itself", "the estimated value of M_M and C_M", Figs. 5.70–5.71) estimates
    constant **bounds** of the dynamics, here one set per joint (row) i (errata C11):

    .. math::

        |[M(q) y]_i| \le M_{M,i}\|y\|, \qquad |[C(q, x) y]_i| \le C_{M,i}\|x\|\|y\|,
        \qquad |g_i(q)| \le G_{M,i}.

    With e = q − r, λ = λ₀/(1 + ‖e‖), v_λ = q̇ − λe, S = ė + λe, the regressor of the bounds
    φ = [‖r̈‖, ‖v_λ‖‖ṙ‖, 1]ᵀ (the "W(‖q̇ − λe‖, ṙ, r̈)" of 3.39), θ̂_i = [M̂_M,i, Ĉ_M,i,
    Ĝ_M,i] and ρ̂_i = φᵀθ̂_i:

    .. math::

        \tau_i &= -[K_1 e]_i - [K_2\dot e]_i - \|e\|^2 [\sigma S]_i
                  - \hat\rho_i\, \frac{S_i}{\max(|S_i|, \delta_i)}               && (3.39)\\
        \dot{\hat\theta}_i &= \operatorname{Proj}_{[0,\ \theta_{\max,i}]}\Big(k_g\,
                  \varphi\, \frac{S_i^2}{\max(|S_i|, \delta_i)}\Big),
                  \qquad \theta_{\max,i} = [M_M, C_M, G_M]_i                       && (3.40)

    with the layer width δ_i = max(δ, ρ̂_i/s_i) (δ = ``boundary_layer``, s_i = ``layer_slope``;
    s_i = 0: δ_i = δ).

    The model term Δ = M(q)r̈ + C(q, v_λ)ṙ + g(q) (what 3.39's ‖M̂‖r̈ + ‖Ĉ‖ṙ + ĝ stands for)
    is unknown, with |Δ_i| ≤ φᵀθ*_i for the true bounds θ*. The closed loop is case 3's with
    the right-hand side −Δ − [ρ̂_i S_i/max(|S_i|, δ_i)], and V (3.42) = ½SᵀMS + ½eᵀK₁e +
    ½θ̃ᵀk_g⁻¹θ̃, θ̃ = θ̂ − θ*, has

    .. math::

        \dot V \le \dot V_{\text{case 3}}\big|_{\tilde\theta = 0}
              + \sum_i \varphi^T\theta^*_i\Big(|S_i| - \frac{S_i^2}{\max(|S_i|,\delta_i)}\Big)
              \le \dot V_{\text{case 3}} + \sum_i\tfrac{\delta_i}{4}\varphi^T\theta^*_i

    (pointwise in time, so it holds for a δ_i that varies with ρ̂_i; exactly the form of 3.43
    for δ_i = 0, i.e. sgn(S_i); the projection keeps θ̂ in
    [0, θ_max] — aim (i) of section 3.2, "prevented from going out of bounds" — and only
    removes terms from V̇ when θ* ≤ θ_max). The printed M_M = 20, C_M = 5 (Table IV) are these
    limits θ_max (for every row: a row bound never exceeds the matrix bound); they also make
    (3.32) hold for Table IV's gains (λ₀ = 0.5 < K₂/(3M_M + 2C_M) = 0.571).

    This differs materially from the print: no regressor of M, C, g is used (the law is
    model-free), the bound terms act along sgn S_i rather than along r̈ and ṙ (only a term
    along S can dominate SᵀΔ for an unknown Δ), and the bounds are per joint (the thesis's
    two scalars M_M, C_M with the unit vector S/‖S‖ put the whole bound on every joint and
    diverge on ur5 and the Panda, whose wrist inertias are 100× smaller than the shoulder's).
    δ_i replaces sgn S_i by sat(S_i/δ_i): δ_i = 0 is the exact law (discontinuous; it chatters
    with a fixed step). A fixed δ > 0 makes it Lipschitz, with slope ρ̂_i/δ ≤ φᵀθ_max,i/δ
    (bounded thanks to the projection) — a slope that grows with the estimate and with φ. The
    slope cap s_i (δ_i ≥ ρ̂_i/s_i; errata G3) fixes it instead: inside the layer the bound
    term is exactly −s_i S_i whatever ρ̂_i, outside it −ρ̂_i sgn S_i; with δ = 0 and every
    s_i > 0 the law is Lipschitz (``is_smooth``) and its fastest mode does not depend on θ̂.

    Measures q and q̇. Gains: lambda0, K1, K2, sigma (diagonal), kg (3n×3n diagonal; state
    order M̂_M,1..n, Ĉ_M,1..n, Ĝ_M,1..n), M_M, C_M, G_M (≥ 0, scalar or per joint: the limits
    θ_max), boundary_layer (δ ≥ 0), layer_slope (s_i ≥ 0, diagonal). Printed defaults on the
    2-DOF payload arm (Table IV): λ₀ = 0.5, K1 = 75 I, K2 = 40 I, k_g = 12, σ = 5000 I,
    M_M = 20, C_M = 5 (G_M = 0: g ≡ 0 on that arm; δ = 0.05 is not printed; no slope cap,
    s = 0). Generic arms (:func:`thesis_ctl.tuning.design.bounded_gains`, errata G3):
    K1, K2 = σ, λ₀ from :func:`~thesis_ctl.tuning.design.model_free_pd` (K1 sized so that the
    PD part alone holds the unit-scale bound φᵀθ*_i within ``position_tolerance``, K2 = 2ζωD_f,
    λ₀ = ½ of A3's largest), limits θ_max twice the sampled bounds of the controller's model,
    δ = 0 with s = K2, k_g,(j, i) = K2_i/(τ_a max φ_j²).
    """

    id = "bounded"
    title = "Proposed: bounded form — adaptive bounds M_M, C_M, G_M (norm-based)"
    equations = "3.39–3.43, A3"
    lyapunov_forms = ("3.42",)
    measures = ("q", "v")
    smooth = False
    adaptive = True
    proposed = True
    gain_specs = {
        "lambda0": Gain("scalar", doc="λ₀ of λ = λ₀/(1 + ‖e‖), S = ė + λe"),
        "K1": Gain("diag", doc="position gain K_1"),
        "K2": Gain("diag", doc="velocity gain K_2"),
        "sigma": Gain("diag", doc="compensator gain σ_n of −σ‖e‖²S"),
        "kg": Gain("param", doc="adaptation gain k_g of the bounds (3n×3n diagonal)"),
        "M_M": Gain("diag", "nonnegative", doc="upper limit of the estimates of M's row bounds"),
        "C_M": Gain("diag", "nonnegative", doc="upper limit of the estimates of C's row bounds"),
        "G_M": Gain("diag", "nonnegative", doc="upper limit of the estimates of |g_i(q)|"),
        "boundary_layer": Gain(
            "scalar", "nonnegative", doc="δ: minimum width of sat(S_i/δ_i) (0 = sgn S_i)"
        ),
        "layer_slope": Gain(
            "diag",
            "nonnegative",
            doc="s_i: cap of the layer's slope, δ_i = max(δ, ρ̂_i/s_i) (0: no cap, δ_i = δ)",
        ),
    }

    @classmethod
    def default_gains(cls, robot):
        """The printed gains (Tables IV, IX: no slope cap, ``layer_slope`` = 0) on a thesis
        arm, else :meth:`generic_gains`."""
        gains = super().default_gains(robot)
        gains.setdefault("layer_slope", 0.0)
        return gains

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)

    @property
    def is_smooth(self) -> bool:
        """Lipschitz (solve_ivp may integrate it) when δ > 0 or every slope s_i is capped."""
        return self._delta > 0.0 or bool(np.all(self._slope > 0.0))

    def _setup_parameterization(self, gains):
        self.p = 3 * self.n
        self.parameter_names = [
            f"{b}[{j}]" for b in ("M_M", "C_M", "G_M") for j in self.robot.joint_names
        ]

    def setup(self):
        g = self.gains
        self._k1 = g["K1"]
        self._k2 = g["K2"]
        self._sig = g["sigma"]
        self._kg = g["kg"]
        self._lam0 = g["lambda0"]
        self._tmax = np.concatenate([g["M_M"], g["C_M"], g["G_M"]])
        self._delta = g["boundary_layer"]
        self._slope = g["layer_slope"]
        capped = self._slope > 0.0
        self._inv_slope = np.where(capped, 1.0 / np.where(capped, self._slope, 1.0), 0.0)

    def state_blocks(self):
        return {"theta_hat": self.p}

    def initial_state(self, q0, v0, ref0, theta_hat0=None):
        """θ̂(0) as given (default 0): the initial bound estimates."""
        z = np.zeros(self.p)
        if theta_hat0 is not None:
            z[:] = theta_hat0
        return z

    def theta_star(self, plant):
        """The plant's row bounds, in the state's order (sampled: :func:`dynamics_bounds`)."""
        return dynamics_bounds(plant).T.reshape(-1)

    def _signals(self, q, v, ref) -> tuple[_Sig, np.ndarray]:
        r, rd, rdd = ref
        e = q - r
        ed = v - rd
        lam, ne = _lam(self._lam0, e)
        phi = np.array([norm(rdd), norm(v - lam * e) * norm(rd), 1.0])
        return _Sig(e, ed, lam, ne, ed + lam * e), phi

    def _layer(self, S, rho):
        """(S_i / max(|S_i|, δ_i), S_i² / max(|S_i|, δ_i)), δ_i = max(δ, ρ̂_i/s_i), 0/0 = 0."""
        den = np.maximum(np.abs(S), np.maximum(self._delta, rho * self._inv_slope))
        safe = np.where(den > 0.0, den, 1.0)
        return np.where(den > 0.0, S / safe, 0.0), np.where(den > 0.0, S * S / safe, 0.0)

    def calc(self, t, z, meas, ref):
        sg, phi = self._signals(meas.q, meas.v, ref)
        rho = phi @ z.reshape(3, self.n)  # ρ̂_i = φᵀθ̂_i
        unit, sq = self._layer(sg.S, rho)
        tau = (
            -self._k1 * sg.e - self._k2 * sg.ed - (sg.ne * sg.ne) * (self._sig * sg.S) - rho * unit
        )
        rate = self._kg * np.outer(phi, sq).reshape(-1)
        rate = np.where((z >= self._tmax) & (rate > 0.0), 0.0, rate)
        return tau, rate

    def lyapunov(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """V (3.42) = ½SᵀM(q)S + ½eᵀK₁e + ½θ̃ᵀk_g⁻¹θ̃, θ̃ = θ̂ − (the plant's bounds)."""
        self._lyapunov_form(form)
        sg, _ = self._signals(q, v, ref)
        th = z - self.theta_star(plant)
        return float(
            0.5 * sg.S @ plant.M(q) @ sg.S
            + 0.5 * sg.e @ (self._k1 * sg.e)
            + 0.5 * th @ (th / self._kg)
        )

    def lyapunov_bound(self, plant, t, q, v, z, ref, *, a=None, form=None):
        """The bound on V̇ derived above: case 3's V̇ (θ̃ = 0, σ term included) plus
        Σ_i φᵀθ*_i(|S_i| − S_i²/max(|S_i|, δ_i)); valid while |Δ_i| ≤ φᵀθ*_i and θ̂ ≤ θ_max.
        Arguments as :meth:`~thesis_ctl.controllers.base.Controller.lyapunov`."""
        self._lyapunov_form(form)
        sg, phi = self._signals(q, v, ref)
        _, sq = self._layer(sg.S, phi @ z.reshape(3, self.n))
        rho_star = phi @ self.theta_star(plant).reshape(3, self.n)
        return _case3_rate(self, plant, q, sg) + float(rho_star @ (np.abs(sg.S) - sq))

    def vdot_quadratic(self, plant, q, rd):
        """The quadratic part of V̇ near e = 0 (that of case 3): V̇ ≤ 0 locally iff H ≼ 0 (up
        to the boundary-layer residual)."""
        return _case3_quadratic(self, plant, q)

    def model_term(self, plant, q, v, ref):
        """Δ = M(q)r̈ + C(q, v_λ)ṙ + g(q) of the plant and its bounds φᵀθ*_i (per joint)."""
        sg, phi = self._signals(q, v, ref)
        _, rd, rdd = ref
        delta = plant.M(q) @ rdd + plant.C(q, v - sg.lam * sg.e) @ rd + plant.g(q)
        return delta, phi @ self.theta_star(plant).reshape(3, self.n)
