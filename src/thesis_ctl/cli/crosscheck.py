"""``thesis-ctl crosscheck``: hand-written regressors against Pinocchio's."""

from __future__ import annotations

import json

from thesis_ctl.cli.common import add_robot_arguments, format_table, positive_float, positive_int
from thesis_ctl.errors import ConfigError


# ----------------------------------------------------------------------------- crosscheck
def _load_regressor(spec: str):
    from thesis_ctl.experiments import import_user_module

    mod, _, cls = spec.partition(":")
    if not mod or not cls:
        raise ConfigError(f"--regressor expects MODULE:CLASS, got {spec!r}")
    obj = getattr(import_user_module(mod, f"--regressor {spec!r}"), cls, None)
    if obj is None:
        raise ConfigError(f"--regressor {spec!r}: module {mod!r} has no attribute {cls!r}")
    return obj() if isinstance(obj, type) else obj


def cmd_crosscheck(args) -> int:
    from thesis_ctl.experiments import load_arm
    from thesis_ctl.regressors.crosscheck import crosscheck

    if (args.robot is None) != (args.regressor is None):
        raise ConfigError(
            "--robot and --regressor go together (or give neither for the thesis arms)"
        )
    pairs = []
    if args.robot is None:
        from thesis_ctl.regressors.thesis import THESIS_ARMS, hand_regressor_for_robot

        for name in THESIS_ARMS:
            robot = load_arm(name)
            pairs.append((robot, hand_regressor_for_robot(name)))
    else:
        pairs.append((load_arm(args.robot, args.lock_joints), _load_regressor(args.regressor)))
    reports = [
        crosscheck(r, h, n_samples=args.samples, seed=args.seed, tol=args.tol) for r, h in pairs
    ]
    if args.json:
        print(
            json.dumps(
                [
                    {
                        "robot": rep.robot,
                        "regressor": rep.regressor,
                        "numerical": rep.numerical,
                        "numerical_slotine_li": rep.numerical_slotine_li,
                        "structural": rep.structural,
                        "structural_assumed": rep.structural_assumed,
                        "outside_span": rep.outside_span,
                        "rank_pinocchio": rep.rank_pinocchio,
                        "rank_pinocchio_assumed": rep.rank_pinocchio_assumed,
                        "rank_hand": rep.rank_hand,
                        "columns_hand": rep.columns_hand,
                        "ok": rep.ok,
                        "theta": rep.theta.tolist(),
                    }
                    for rep in reports
                ],
                indent=2,
            )
        )
        return 0 if all(r.ok for r in reports) else 1
    for rep in reports:
        print(f"\n{rep.robot}: {rep.regressor}  ({rep.n_samples} random states, seed {args.seed})")
        print(format_table(["check", "value"], [list(x) for x in rep.rows()]))
        if rep.outside_span:
            print(
                "  Pinocchio columns outside the hand regressor's span (its modelling "
                f"assumptions exclude them): {', '.join(rep.outside_span)}"
            )
    print()
    ok = all(r.ok for r in reports)
    print("all residuals within tolerance" if ok else "SOME CHECKS FAILED")
    return 0 if ok else 1


def add_parsers(sub) -> None:
    p = sub.add_parser(
        "crosscheck", help="hand-written regressors vs Pinocchio's (residuals and ranks)"
    )
    add_robot_arguments(p, required=False)
    p.add_argument(
        "--regressor",
        metavar="MODULE:CLASS",
        help="with --robot: a hand regressor class (interface: thesis_ctl.regressors.crosscheck)",
    )
    p.add_argument("--samples", type=positive_int, default=200, help="random states (default 200)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tol", type=positive_float, default=1e-9, help="verdict tolerance")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_crosscheck)
