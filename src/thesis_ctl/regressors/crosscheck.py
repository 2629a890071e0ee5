"""Cross-check a hand-written regressor against Pinocchio's on the same arm.

A hand regressor is any object with

* ``n`` (joints), ``theta_names`` (p names),
* ``Y(q, v, a)`` → (n, p) with ``Y θ = M a + C(q, v) v + g``,
* ``Y_slotine_li(q, v, v_r, a_r)`` → (n, p) with ``Y θ = M a_r + C(q, v) v_r + g`` (optional),
* ``theta_from_robot(robot)`` → θ (p,) computed from the robot's link parameters,
* optionally ``pinocchio_parameter_mask(robot)`` → bool (len π,): the entries of Pinocchio's π
  that the hand derivation allows to be non-zero (its modelling assumptions, e.g. diagonal link
  inertias and centres of mass on the link axis).

Three checks, on ``n_samples`` random states:

(i) numerical — Y_hand θ == Y_pin π (plain and Slotine–Li), θ from the URDF's parameters;
(ii) structural — a constant B with Y_pin = Y_hand B (least squares over the stacked samples):
     the hand parameterization spans everything Pinocchio's can produce. Checked over all of π
     and, when the regressor declares its assumptions, over the masked columns of π;
(iii) ranks — Pinocchio's number of base parameters vs the hand regressor's columns and rank.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from thesis_ctl.robot import Robot

__all__ = ["CrosscheckReport", "crosscheck"]


@dataclass
class CrosscheckReport:
    """Residuals and ranks of one hand regressor on one arm (all residuals relative).

    Attributes
    ----------
    numerical : float
        max over samples of |Y_hand θ − Y_pin π|, divided by 1 + max |Y_pin π|.
    numerical_slotine_li : float or None
        The same for the Slotine–Li forms (None if the hand regressor has none).
    structural : float
        ‖Y_hand B − Y_pin‖_F / ‖Y_pin‖_F with the least-squares B, over all of π.
    structural_assumed : float or None
        The same restricted to the π entries the hand derivation allows (None if undeclared).
    outside_span : list of str
        Pinocchio parameters whose columns the hand regressor cannot reproduce (column residual
        above the tolerance), over all of π.
    rank_pinocchio : int
        Number of base parameters of the arm (:meth:`Robot.base_parameters`).
    rank_pinocchio_assumed : int or None
        Rank of Pinocchio's regressor restricted to the assumed π entries.
    rank_hand, columns_hand : int
        Numerical rank and number of columns of the stacked hand regressor.
    """

    robot: str
    regressor: str
    numerical: float
    numerical_slotine_li: float | None
    structural: float
    structural_assumed: float | None
    outside_span: list[str]
    rank_pinocchio: int
    rank_pinocchio_assumed: int | None
    rank_hand: int
    columns_hand: int
    n_samples: int
    tol: float
    theta: np.ndarray = field(repr=False)

    @property
    def ok(self) -> bool:
        """Numerical residuals ≤ tol and structural residual ≤ tol (over the assumed entries
        when the regressor declares them, else over all of π)."""
        structural = self.structural if self.structural_assumed is None else self.structural_assumed
        sl = 0.0 if self.numerical_slotine_li is None else self.numerical_slotine_li
        return max(self.numerical, sl, structural) <= self.tol

    def rows(self) -> list[tuple[str, str]]:
        """(quantity, value) pairs for a printed table."""

        def f(x):
            return "—" if x is None else f"{x:.2e}"

        return [
            ("numerical  |Y_hand θ − Y_pin π|", f(self.numerical)),
            ("numerical, Slotine–Li form", f(self.numerical_slotine_li)),
            ("structural, all of π", f(self.structural)),
            ("structural, assumed π entries", f(self.structural_assumed)),
            ("base parameters (Pinocchio)", str(self.rank_pinocchio)),
            (
                "rank, assumed π entries",
                "—" if self.rank_pinocchio_assumed is None else str(self.rank_pinocchio_assumed),
            ),
            ("hand columns / rank", f"{self.columns_hand} / {self.rank_hand}"),
            (f"verdict (tol {self.tol:.0e})", "ok" if self.ok else "FAIL"),
        ]


def _structural(Yh: np.ndarray, Yp: np.ndarray) -> tuple[float, np.ndarray]:
    B, *_ = np.linalg.lstsq(Yh, Yp, rcond=None)
    R = Yh @ B - Yp
    total = float(np.linalg.norm(R) / max(np.linalg.norm(Yp), 1e-300))
    col = np.linalg.norm(R, axis=0) / np.maximum(np.linalg.norm(Yp, axis=0), 1e-300)
    col[np.linalg.norm(Yp, axis=0) == 0] = 0.0
    return total, col


def crosscheck(
    robot: Robot, hand, *, n_samples: int = 200, seed: int = 0, tol: float = 1e-9
) -> CrosscheckReport:
    """Compare a hand-written regressor with Pinocchio's on ``robot``.

    Parameters
    ----------
    robot
        The arm (its URDF parameters give θ through ``hand.theta_from_robot``).
    hand
        The hand-written regressor (interface in the module docstring).
    n_samples
        Random states (≥ 200 recommended); seeded, so the report is reproducible.
    seed
        Seed of the random states.
    tol
        Threshold of the verdict :attr:`CrosscheckReport.ok`.

    Returns
    -------
    CrosscheckReport
    """
    if hand.n != robot.n:
        raise ValueError(f"hand regressor has n = {hand.n}, robot {robot.name!r} has {robot.n}")
    rng = np.random.default_rng(seed)
    pi = robot.parameters()
    theta = np.asarray(hand.theta_from_robot(robot), dtype=float)
    has_sl = hasattr(hand, "Y_slotine_li")
    Yh_rows, Yp_rows = [], []
    num = 0.0
    num_sl = 0.0 if has_sl else None
    for _ in range(n_samples):
        q, v, a = robot.random_state(rng)
        Yh = np.asarray(hand.Y(q, v, a), dtype=float)
        Yp = robot.regressor(q, v, a)
        tau = Yp @ pi
        num = max(num, float(np.abs(Yh @ theta - tau).max() / (1 + np.abs(tau).max())))
        Yh_rows.append(Yh)
        Yp_rows.append(Yp)
        if has_sl:
            v_r = rng.standard_normal(robot.n)
            Ysl = robot.slotine_li_regressor(q, v, v_r, a)
            tau_sl = Ysl @ pi
            err = np.abs(np.asarray(hand.Y_slotine_li(q, v, v_r, a)) @ theta - tau_sl).max()
            num_sl = max(num_sl or 0.0, float(err / (1 + np.abs(tau_sl).max())))
    Yh_all, Yp_all = np.vstack(Yh_rows), np.vstack(Yp_rows)
    structural, col = _structural(Yh_all, Yp_all)
    names = robot.parameter_names
    outside = [names[i] for i in np.flatnonzero(col > tol)]
    structural_assumed = rank_assumed = None
    if hasattr(hand, "pinocchio_parameter_mask"):
        mask = np.asarray(hand.pinocchio_parameter_mask(robot), dtype=bool)
        structural_assumed, _ = _structural(Yh_all, Yp_all[:, mask])
        rank_assumed = _rank(Yp_all[:, mask])
    return CrosscheckReport(
        robot=robot.name,
        regressor=type(hand).__name__,
        numerical=num,
        numerical_slotine_li=num_sl,
        structural=structural,
        structural_assumed=structural_assumed,
        outside_span=outside,
        rank_pinocchio=robot.base_parameters().rank,
        rank_pinocchio_assumed=rank_assumed,
        rank_hand=_rank(Yh_all),
        columns_hand=Yh_all.shape[1],
        n_samples=n_samples,
        tol=tol,
        theta=theta,
    )


def _rank(W: np.ndarray) -> int:
    norms = np.linalg.norm(W, axis=0)
    keep = norms > 1e-12 * max(float(norms.max(initial=0.0)), 1.0)
    if not keep.any():
        return 0
    s = np.linalg.svd(W[:, keep] / norms[keep], compute_uv=False)
    return int(np.sum(s > 1e-9 * s[0]))
