"""The thesis's sufficient conditions of a law, evaluated with its gains and the arm's bounds
(issue 11, item 3).

Each :class:`Condition` is one inequality ``lhs > rhs`` (or ≥) of the law's appendix, with both
sides as numbers from the gains and :func:`~thesis_ctl.tuning.arm_bounds`, the margin
``lhs − rhs``, whether it holds, and whether any gain could satisfy it (``satisfiable``: False
when the inequality is impossible whatever the gains, e.g. the printed 4.37a). The bounds are
sampled estimates (see :mod:`thesis_ctl.tuning.bounds`), so "holds" means "holds over the
sampled box with the bounds' margin".

Encoded: the positivity of Whitcomb's and the acceleration law's Lyapunov function (3.11, the
premise of A1); A3's bounds and region of the bounded form (and, for its printed form, the
premise W θ* = model term, which 5.15's W cannot meet on an arm with gravity); A4's
uncertainty bound ρ ≥ ‖r̈ − ẋ₂‖ (through the φ coefficients), the printed 4.37a and its
corrected form; A5's corrected a5.13; and, where the projection of θ̂ is on (``M_lower`` or
``M_upper`` > 0, errata G8, not in the thesis), its premise 2a·M ⪯ M_true ⪯ (b/2)·M. Other
laws report none (``conditions`` returns an empty list and says so in the CLI): their
appendix conditions involve quantities (α₁, r_m, ...) the thesis does not define from the
model alone.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from thesis_ctl.controllers.base import Controller
from thesis_ctl.tuning.bounds import ArmBounds, arm_bounds

__all__ = ["Condition", "conditions"]


@dataclass(frozen=True)
class Condition:
    """One sufficient condition: ``lhs`` (≥ or >) ``rhs``."""

    name: str
    source: str
    inequality: str
    lhs: float
    rhs: float
    holds: bool
    satisfiable: bool = True
    note: str = ""

    @property
    def margin(self) -> float:
        return self.lhs - self.rhs

    def to_dict(self) -> dict:
        d = asdict(self)
        d["margin"] = self.margin
        return d


def _vec(g, n: int) -> np.ndarray:
    a = np.asarray(g, dtype=float)
    if a.ndim == 2:
        a = np.diag(a)
    return np.broadcast_to(a, (n,)).astype(float)


def _cond(name, source, ineq, lhs, rhs, *, strict=True, satisfiable=True, note=""):
    lhs, rhs = float(lhs), float(rhs)
    holds = lhs > rhs if strict else lhs >= rhs
    return Condition(name, source, ineq, lhs, rhs, bool(holds), satisfiable, note)


def _whitcomb(law: Controller, b: ArmBounds) -> list[Condition]:
    k1 = _vec(law.gains["K1"], law.n)
    eps0 = float(law.gains["eps0"])
    return [
        _cond(
            "V positive definite",
            "3.11 (premise of A1)",
            "λm(K1) > ε0²·λM(M)",
            k1.min(),
            eps0**2 * b.lam_max,
            note="[[K1, εM], [εM, M]] > 0 ⇔ K1 − ε²M > 0, ε ≤ ε0",
        )
    ]


def _bounded(law: Controller, b: ArmBounds) -> list[Condition]:
    from thesis_ctl.controllers.dynamics import dynamics_bounds

    rows = dynamics_bounds(law.robot)
    out = []
    for j, (name, what) in enumerate(
        (("M_M", "max‖M(q)[i,:]‖"), ("C_M", "row Coriolis bound"), ("G_M", "max|g_i(q)|"))
    ):
        lim = _vec(law.gains[name], law.n)
        ratio = lim / np.maximum(rows[:, j], 1e-300)
        i = int(np.argmin(ratio))
        out.append(
            _cond(
                f"{name} bounds the model",
                "A3 (3.39–3.43)",
                f"{name}[i] ≥ {what} (worst joint {i + 1})",
                lim[i],
                rows[i, j],
                strict=False,
            )
        )
    return out + _case3_region(law)


def _case3_region(law: Controller) -> list[Condition]:
    """A3's region (that of case 3, errata C10/C11): the quadratic part of V̇,
    [S; e]ᵀ[[−A, ½λA], [½λA, −λK1]][S; e] with A = K2 − λM(q), is negative definite iff
    A ≻ 0 and 4K1 − λA ≻ 0 (Schur complement); at λ = λ₀ (its largest value), over the home
    posture, the box centre and 20 seeded samples."""
    from thesis_ctl.tuning.bounds import sample_configurations

    n = law.n
    k1, k2 = _vec(law.gains["K1"], n), _vec(law.gains["K2"], n)
    lam0 = float(law.gains["lambda0"])
    qs = sample_configurations(law.robot, 20, 0)
    k = np.sqrt(k2)
    lam_a3 = 1.0 / max(float(np.linalg.eigvalsh(law.robot.M(q) / np.outer(k, k))[-1]) for q in qs)
    schur = min(
        float(np.linalg.eigvalsh(np.diag(4.0 * k1 - lam0 * k2) + lam0 * lam0 * law.robot.M(q))[0])
        for q in qs
    )
    return [
        _cond(
            "A3 region: K2 − λ₀M ≻ 0",
            "A3 (a3.1–a3.9), case 3's Q",
            "1/max_q λmax(K2^-½ M(q) K2^-½) > λ₀",
            lam_a3,
            lam0,
        ),
        _cond(
            "A3 region: 4K1 − λ₀(K2 − λ₀M) ≻ 0",
            "A3 (a3.1–a3.9), case 3's Q",
            "min_q λmin(4K1 − λ₀(K2 − λ₀M(q))) > 0",
            schur,
            0.0,
        ),
    ]


def _bounded_printed(law: Controller, b: ArmBounds) -> list[Condition]:
    """The premise of A3's V̇ (a3.8) for the literal law: the model term is W θ* for a
    constant θ*. 5.15's W has no gravity column (at rest, q̇ = ṙ = r̈ = 0, W = 0 while the
    model term is g(q)), so it fails on any arm with gravity, whatever the gains."""
    out = [
        _cond(
            "W represents g (premise of a3.8)",
            "3.39–3.40, 5.15; errata C11b",
            "max_q min_θ ‖W θ − g(q)‖ at rest = max‖g‖ ≤ 0",
            0.0,
            b.g_max,
            strict=False,
            satisfiable=b.g_max == 0.0,
            note="5.15 has no gravity column: no gains make W θ̂ hold g(q)",
        )
    ]
    return out + _case3_region(law)


def _observer_a4(law: Controller, b: ArmBounds) -> list[Condition]:
    g = law.gains
    lam = _vec(g["Lam"], law.n)
    k2 = _vec(g["K2"], law.n)
    out = []
    if "sigma12" in g:
        minv = b.minv_max
        out += [
            _cond(
                "ρ covers M⁻¹τ",
                "A4 (a4.8), 4.28",
                "σ12 ≥ ‖M⁻¹‖ = 1/λmin(M)",
                g["sigma12"],
                minv,
                strict=False,
                note="ρ ≥ ‖r̈ − ẋ2‖ with ẋ2 = M⁻¹(τ − C(q, q̇)q̇ − g)",
            ),
            _cond(
                "ρ covers M⁻¹g",
                "A4 (a4.8), 4.28",
                "σ11 ≥ max‖M⁻¹g‖ (free-fall acceleration)",
                g["sigma11"],
                b.a_g_max,
                strict=False,
            ),
            _cond(
                "ρ covers M⁻¹C(q, q̇)q̇",
                "A4 (a4.8), 4.28",
                "σ01 ≥ k_C/λmin(M) (with q̇ ≈ ṙ on the patch)",
                g["sigma01"],
                b.k_c * minv,
                strict=False,
            ),
        ]
    out.append(
        _cond(
            "printed 4.37a",
            "4.37a (A4)",
            "λm(K2) > λM(K2)(1 + 1/(2λm(Λ)))",
            k2.min(),
            k2.max() * (1.0 + 1.0 / (2.0 * lam.min())),
            satisfiable=False,
            note="λm(K2) ≤ λM(K2) and 1 + 1/2Λ > 1: no gains satisfy it (errata C14)",
        )
    )
    out.append(
        _cond(
            "corrected 4.37a",
            "A4 (a4.18), errata C14",
            "λm(Λ) > 1/4",
            lam.min(),
            0.25,
        )
    )
    return out + _band_premise(law)


def _band_premise(law: Controller) -> list[Condition]:
    """The premise of the a·M ⪯ M̂ ⪯ b·M projection (not in the thesis, errata G8), if it is on.

    Evaluated for the model's own θ* (M_true = M: every generalised eigenvalue is 1); the
    note gives the range of plants, relative to the model, for which it still holds."""
    lo = float(law.gains.get("M_lower", 0.0))
    hi = float(law.gains.get("M_upper", 0.0))
    out = []
    if lo > 0.0:
        out.append(
            _cond(
                "projection keeps V̇ (lower side)",
                "errata G8 (not in the thesis)",
                "λmin(M⁻¹M_true) ≥ 2·M_lower (θ* inside the projection's band)",
                1.0,
                2.0 * lo,
                strict=False,
                note=f"for M_true = the model's M; a plant needs M_true ⪰ {2.0 * lo:.3g}·M",
            )
        )
    if hi > 0.0:
        out.append(
            _cond(
                "projection keeps V̇ (upper side)",
                "errata G8 (not in the thesis)",
                "M_upper/2 ≥ λmax(M⁻¹M_true) (θ* inside the projection's band)",
                0.5 * hi,
                1.0,
                strict=False,
                note=f"for M_true = the model's M; a plant needs M_true ⪯ {0.5 * hi:.3g}·M",
            )
        )
    return out


def _observer_a5(law: Controller, b: ArmBounds) -> list[Condition]:
    g = law.gains
    n = law.n
    k, lam = _vec(g["K2"], n), _vec(g["Lam"], n)
    mu = _vec(g["Lam2"], n) / _vec(g["Lam1"], n)
    gam = _vec(g["Gamma_e"], n)
    lhs = k * mu * (lam - 0.25)
    rhs = gam**2 / 4.0
    i = int(np.argmin(lhs - rhs))
    return [c for c in _observer_a4(law, b) if not c.name.startswith("printed")] + [
        _cond(
            "corrected a5.13",
            "A5 (a5.13), errata C15",
            f"K2ᵢ·μᵢ·(Λᵢ − ¼) > Γeᵢ²/4, μ = Λ2/Λ1 (worst joint {i + 1})",
            lhs[i],
            rhs[i],
        )
    ]


_TABLE = {
    "whitcomb": _whitcomb,
    "accel": _whitcomb,
    "accel_printed": _whitcomb,
    "bounded": _bounded,
    "bounded_printed": _bounded_printed,
    "canudas_adaptive": _observer_a4,
    "observer_uncertainty": _observer_a4,
    "observer_tracking": _observer_a5,
}


def conditions(law: Controller, bounds: ArmBounds | None = None) -> list[Condition]:
    """The encoded sufficient conditions of ``law`` (module docstring), evaluated."""
    b = bounds if bounds is not None else arm_bounds(law.robot)
    fn = _TABLE.get(law.id)
    return fn(law, b) if fn is not None else []
