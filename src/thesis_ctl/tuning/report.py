"""``thesis-ctl gains``: a law's gains on an arm, the arm's bounds, the step and the thesis's
sufficient conditions evaluated (issue 11, item 3). :func:`gains_report` gives the same data
from Python."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from thesis_ctl.controllers.base import Controller
from thesis_ctl.tuning.bounds import arm_bounds
from thesis_ctl.tuning.conditions import conditions
from thesis_ctl.tuning.step import fastest_mode, safe_dt

__all__ = ["add_parser", "cmd_gains", "gains_report"]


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
    """{law, robot, gains, source, bounds, fastest_mode, safe_dt, conditions} of a built law."""
    from thesis_ctl.controllers import printed_gains

    b = arm_bounds(law.robot)
    printed = bool(printed_gains(law.gains_id or law.id, law.robot.thesis_arm))
    return {
        "controller": law.id,
        "robot": law.robot.name,
        "gains_source": "printed (thesis)" if printed else "designed from the arm's bounds",
        "gains": {k: _plain(v) for k, v in law.gains.items()},
        "bounds": b.to_dict(),
        "fastest_mode": fastest_mode(law),
        "safe_dt": safe_dt(law),
        "conditions": [c.to_dict() for c in conditions(law, b)],
    }


def _fmt(x: Any) -> str:
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def cmd_gains(args) -> int:
    """``thesis-ctl gains``: the gains tuned from the arm's bounds, and the thesis's conditions."""
    from thesis_ctl.cli import parse_set
    from thesis_ctl.controllers import make
    from thesis_ctl.loading import load_robot

    robot = load_robot(args.robot)
    law = make(args.controller, robot, **parse_set(args.set or []))
    rep = gains_report(law)
    if args.json:
        print(json.dumps(rep))
        return 0
    b = rep["bounds"]
    print(f"{law.id} on {robot.name}: gains {rep['gains_source']}")
    for k, v in rep["gains"].items():
        print(f"  {k:<16} {_fmt(v)}")
    print(
        f"bounds (sampled: home, centre + {b['n_samples']} seeded samples, margin "
        f"{b['margin']:g}):\n"
        f"  λmin(M) = {b['lam_min']:.4g}, λmax(M) = {b['lam_max']:.4g}, "
        f"k_C = {b['k_c']:.4g}, max‖g‖ = {b['g_max']:.4g}, max‖M⁻¹g‖ = {b['a_g_max']:.4g}\n"
        f"  velocity limits {_fmt(b['velocity_limit'])}\n  effort limits {_fmt(b['effort_limit'])}"
    )
    print(
        f"step: fastest closed-loop mode {rep['fastest_mode']:.4g} 1/s → safe RK4 step "
        f"{rep['safe_dt']:g} s"
    )
    conds = rep["conditions"]
    if not conds:
        print("conditions: none encoded for this law (see thesis_ctl.tuning.conditions)")
    for c in conds:
        verdict = "holds" if c["holds"] else "FAILS"
        if not c["satisfiable"]:
            verdict += " (no gains can satisfy it)"
        print(
            f"  [{verdict}] {c['name']} ({c['source']}): {c['inequality']}: "
            f"{c['lhs']:.4g} vs {c['rhs']:.4g}, margin {c['margin']:.4g}"
            + (f" — {c['note']}" if c["note"] else "")
        )
    return 0


def add_parser(sub) -> None:
    """Add ``gains`` to ``thesis-ctl``'s sub-commands."""
    p = sub.add_parser(
        "gains",
        help="a law's gains on an arm, the arm's bounds, the safe step and the thesis's "
        "sufficient conditions evaluated",
    )
    p.add_argument(
        "--robot", required=True, help="URDF path, bundled arm or example-robot-data name"
    )
    p.add_argument("--controller", required=True, metavar="ID", help="law id")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a gain")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_gains)
