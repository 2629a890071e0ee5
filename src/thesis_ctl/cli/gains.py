"""``thesis-ctl gains``: a law's gains on an arm (printed on a thesis arm, else designed from
the arm's bounds), the bounds, the safe step and the thesis's sufficient conditions evaluated
(:func:`thesis_ctl.tuning.report.gains_report`)."""

from __future__ import annotations

import json
from typing import Any

from thesis_ctl.cli.common import CONTROLLER_HELP, add_robot_arguments, parse_set
from thesis_ctl.tuning.report import gains_report

__all__ = ["add_parsers", "cmd_gains"]


def _fmt(x: Any) -> str:
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def cmd_gains(args) -> int:
    """``thesis-ctl gains``: the gains tuned from the arm's bounds, and the thesis's conditions."""
    from thesis_ctl.experiments import load_arm, resolve_controller

    robot = load_arm(args.robot, args.lock_joints)
    law = resolve_controller(args.controller)(
        robot, friction_compensation=args.friction_compensation, **parse_set(args.set or [])
    )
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
        f"step: fastest closed-loop mode {rep['fastest_mode']:.4g} 1/s → RK4 step "
        f"{rep['linear_mode_dt']:.3g} s"
        + (
            "; sgn terms: probed (0.5 s on the model, halved until it tracks within 2 %, "
            "and once more next to a step that diverged) → "
            if rep["step_probe"]
            else " → "
        )
        + f"safe step {rep['safe_dt']:g} s"
    )
    for p in rep["step_probe"]:
        e = p["worst_tracking_error_pct"]
        print(
            f"  probe (0.5 s on the model): dt {p['dt']:g} s → "
            + ("diverged" if e is None else f"worst-joint error {e:.3g} %")
        )
    if rep["probe_diverged_everywhere"]:
        print(
            "  every probe run diverged on the law's own model: the gains, not the step, fail "
            "on this arm (the step above is the linear modes' only)"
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


def add_parsers(sub) -> None:
    """Add ``gains`` to ``thesis-ctl``'s sub-commands."""
    p = sub.add_parser(
        "gains",
        help="a law's gains on an arm, the arm's bounds, the safe step and the thesis's "
        "sufficient conditions evaluated",
    )
    add_robot_arguments(p)
    p.add_argument("--controller", required=True, metavar="ID", help=CONTROLLER_HELP)
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a gain")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    from thesis_ctl.cli.run import add_friction_compensation_argument

    add_friction_compensation_argument(p)
    p.set_defaults(func=cmd_gains)
