"""The thesis's error metrics (chapter 5 tables) and a few more.

Chapter 5 reports, per joint i, over the whole run:

* tracking error as percent of max. input: max_t |e_i(t)| / max_t |r_i(t)| × 100;
* velocity error: max_t |ė_i(t)| in rad/s;
* observation error (position), %: max_t |x̃1_i(t)| / max_t |r_i(t)| × 100 (same denominator);
* velocity observation error: max_t |x̃2_i(t)| in rad/s;

with x̃1 = x̂1 − q, x̃2 = x̂2 − q̇ for the observer laws. We add RMS errors, the final relative
parameter error ‖θ̂(T) − θ*‖ / ‖θ*‖ and the control effort (RMS and max |τ|).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from thesis_ctl.result import SimulationResult

__all__ = ["metric_table_rows", "thesis_metrics"]

#: metric key → (label, unit) in the order tables print them
METRIC_LABELS: dict[str, tuple[str, str]] = {
    "tracking_error_pct": ("Tracking error", "%"),
    "velocity_error": ("Velocity error", "rad/s"),
    "observation_error_pct": ("Observation error (position)", "%"),
    "velocity_observation_error": ("Velocity observation error", "rad/s"),
    "rms_tracking_error": ("RMS tracking error", "rad"),
    "rms_velocity_error": ("RMS velocity error", "rad/s"),
    "max_torque": ("Max |τ|", "N·m"),
    "rms_torque": ("RMS τ", "N·m"),
    "saturated_fraction": ("Saturated fraction", "1"),
}


def _pct(num: np.ndarray, r: np.ndarray) -> list[float]:
    den = np.abs(r).max(axis=0)
    out = []
    for a, b in zip(np.abs(num).max(axis=0), den, strict=True):
        out.append(float(100.0 * a / b) if b > 0 else float("nan"))
    return out


def thesis_metrics(result: SimulationResult, *, t_from: float = 0.0) -> dict[str, Any]:
    """Per-joint metrics of one run (lists of length n), plus scalars.

    Parameters
    ----------
    result
        A simulation result.
    t_from
        Ignore samples before this time (0: the whole run, as the thesis does).

    Returns
    -------
    dict
        ``tracking_error_pct``, ``velocity_error``, ``rms_tracking_error``,
        ``rms_velocity_error``, ``max_torque``, ``rms_torque`` (lists per joint); for observer
        laws ``observation_error_pct`` and ``velocity_observation_error``; for adaptive laws
        ``parameter_error`` (relative, final) when θ* is known; ``duration``, ``samples``.
    """
    sel = result.t >= t_from
    e = result.e[sel]
    ed = result.ed[sel]
    r = result.r[sel]
    tau = result.tau[sel]
    out: dict[str, Any] = {
        "tracking_error_pct": _pct(e, r),
        "velocity_error": [float(x) for x in np.abs(ed).max(axis=0)],
        "rms_tracking_error": [float(x) for x in np.sqrt(np.mean(e**2, axis=0))],
        "rms_velocity_error": [float(x) for x in np.sqrt(np.mean(ed**2, axis=0))],
        "max_torque": [float(x) for x in np.abs(tau).max(axis=0)],
        "rms_torque": [float(x) for x in np.sqrt(np.mean(tau**2, axis=0))],
    }
    x1t, x2t = result.x1_tilde, result.x2_tilde
    if x1t is not None:
        out["observation_error_pct"] = _pct(x1t[sel], r)
    if x2t is not None:
        out["velocity_observation_error"] = [float(x) for x in np.abs(x2t[sel]).max(axis=0)]
    if result.has_state("theta_hat") and result.theta_star is not None:
        ts = np.asarray(result.theta_star, dtype=float)
        th = result.state("theta_hat")[-1]
        nrm = float(np.linalg.norm(ts))
        out["parameter_error"] = (
            float(np.linalg.norm(th - ts) / nrm) if nrm > 0 else float(np.linalg.norm(th))
        )
    sat = result.meta.get("saturation")
    if sat is not None:  # torque_limits=True: share of samples with τ_i at its effort limit
        lim = np.array([np.inf if x is None else x for x in sat["limit"]], dtype=float)
        at = np.abs(tau) >= lim * (1.0 - 1e-12)
        out["saturated_fraction"] = [float(x) for x in at.mean(axis=0)] if len(tau) else []
    out["duration"] = float(result.t[-1] - result.t[0]) if len(result.t) else 0.0
    out["samples"] = int(sel.sum())
    return out


def metric_table_rows(metrics: dict[str, Any]) -> list[tuple[str, list[float]]]:
    """(label with unit, per-joint values) for the per-joint metrics present, in print order."""
    rows = []
    for key, (label, unit) in METRIC_LABELS.items():
        if key in metrics:
            rows.append((f"{label} ({unit})", metrics[key]))
    return rows
