"""Tuning from the arm's own model: bounds, gains, the thesis's conditions, the step (issue 11).

* :func:`arm_bounds` — sampled bounds of M, M⁻¹, C, g over the joint box, and the URDF limits;
* :mod:`thesis_ctl.tuning.design` — the gain formulas every law's ``generic_gains`` calls;
* :func:`safe_dt` — the RK4 step from the law's fastest closed-loop and observer modes.
"""

from thesis_ctl.tuning.bounds import ArmBounds, arm_bounds
from thesis_ctl.tuning.design import DEFAULT_TARGETS, DesignTargets, adaptation_gain, pd_gains
from thesis_ctl.tuning.step import fastest_mode, resolve_dt, safe_dt

__all__ = [
    "DEFAULT_TARGETS",
    "ArmBounds",
    "DesignTargets",
    "adaptation_gain",
    "arm_bounds",
    "fastest_mode",
    "pd_gains",
    "resolve_dt",
    "safe_dt",
]
