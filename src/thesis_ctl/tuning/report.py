"""A law's gains on an arm, the arm's bounds, the step and the thesis's sufficient conditions
evaluated: :func:`gains_report` (the data behind ``thesis-ctl gains``,
:mod:`thesis_ctl.cli.gains`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from thesis_ctl.controllers.base import Controller
from thesis_ctl.tuning.bounds import arm_bounds
from thesis_ctl.tuning.conditions import conditions
from thesis_ctl.tuning.step import (
    RK4_RADIUS,
    diverged_at_every_step,
    fastest_mode,
    probe_trace,
    safe_dt,
)

__all__ = ["gains_report"]


def _plain(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        a = (
            np.diag(x)
            if x.ndim == 2 and x.shape[0] == x.shape[1] and not np.any(x - np.diag(np.diag(x)))
            else x
        )
        return a.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return x


def gains_report(law: Controller) -> dict[str, Any]:
    """{law, robot, gains, source, bounds, fastest_mode, safe_dt, step_probe,
    probe_diverged_everywhere, conditions} of a built law (``step_probe``: the runs that
    confirmed the step of a law with sgn terms, each step with its worst-joint error, None for
    a divergence; [] for a smooth law; ``probe_diverged_everywhere``: every one of them
    diverged, :func:`~thesis_ctl.tuning.step.diverged_at_every_step`)."""
    from thesis_ctl.controllers import printed_gains

    b = arm_bounds(law.robot)
    printed = bool(printed_gains(law.gains_id or law.id, law.robot.thesis_arm))
    trace = probe_trace(law)
    return {
        "controller": law.id,
        "robot": law.robot.name,
        "gains_source": "printed (thesis)" if printed else "the law's generic_gains for this arm",
        "gains": {k: _plain(v) for k, v in law.gains.items()},
        "bounds": b.to_dict(),
        "fastest_mode": (lam := fastest_mode(law)),
        "linear_mode_dt": min(1e-3, RK4_RADIUS / (2.0 * lam)) if lam > 0 else 1e-3,
        "safe_dt": safe_dt(law),
        "step_probe": [
            {"dt": d, "worst_tracking_error_pct": (e if np.isfinite(e) else None)} for d, e in trace
        ],
        "probe_diverged_everywhere": diverged_at_every_step(trace),
        "conditions": [c.to_dict() for c in conditions(law, b)],
    }
