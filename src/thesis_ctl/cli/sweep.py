"""``thesis-ctl sweep``: a grid of runs in parallel (see :mod:`thesis_ctl.sweep`)."""

from __future__ import annotations

import json
import sys

from thesis_ctl.cli.common import (
    CONTROLLER_HELP,
    add_robot_arguments,
    nonnegative_float,
    positive_float,
    positive_int,
)
from thesis_ctl.cli.run import add_control_rate_argument
from thesis_ctl.errors import EXIT_DIVERGED, EXIT_INTERNAL, ConfigError
from thesis_ctl.sweep import FORMATS, METHODS


def _split(text: str | None, cast=str) -> list | None:
    if text is None:
        return None
    items = [x.strip() for x in text.split(",") if x.strip()]
    try:
        return [cast(x) for x in items]
    except ValueError:
        raise ConfigError(f"sweep: cannot read {text!r} as a comma list of numbers") from None


def cmd_sweep(args) -> int:
    """``thesis-ctl sweep``: a grid of runs in parallel, one tidy table and a summary plot."""
    from thesis_ctl.sweep import load_grid, run_sweep

    overrides = {
        "controllers": _split(args.controllers),
        "robots": _split(args.robots),
        "velocity_noise": _split(args.velocity_noise, float),
        "theta0": _split(args.theta0),
        "seeds": _split(args.seeds, int),
        "duration": args.duration,
        "dt": args.dt,
        "trajectory": args.trajectory,
        "method": args.method,
        "lock_joints": args.lock_joints,
        "control_rate": args.control_rate,
    }
    grid = load_grid(args.config, overrides)
    summary = run_sweep(
        grid,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        fmt=args.format,
        progress=not args.json and sys.stderr.isatty(),
        plot=not args.no_plot,
    )
    table = summary["table_status"]
    code = EXIT_INTERNAL if table.get("error") else EXIT_DIVERGED if table.get("diverged") else 0
    if args.json:
        print(json.dumps(summary))
        return code
    st = ", ".join(f"{v} {k}" for k, v in sorted(summary["status"].items())) or "nothing new"
    print(
        f"sweep: {summary['total']} runs ({summary['skipped']} already done, {summary['ran']} "
        f"run: {st}) in {summary['wall_time']:.1f} s"
    )
    print(f"wrote {summary['table']}" + (f" and {summary['plot']}" if summary["plot"] else ""))
    if code:
        bad = ", ".join(f"{table[k]} {k}" for k in ("diverged", "error") if table.get(k))
        print(
            f"thesis-ctl: {bad} run(s) in the table (status and cause in its 'status' and "
            "'error' columns); try a smaller --dt, or `thesis-ctl gains` for the law and arm",
            file=sys.stderr,
        )
    return code


def add_parsers(sub) -> None:
    """Add ``sweep`` to ``thesis-ctl``'s subcommands."""
    p = sub.add_parser(
        "sweep",
        help="run a grid of simulations in parallel (local processes or a Dask cluster)",
        description="Run laws × arms × velocity-noise levels × θ̂(0) × seeds in parallel; write "
        "one tidy table (one row per run, failures included) and a summary plot. Re-running with "
        "the same --out skips finished runs. Exit code 3 if any run in the table diverged, 1 if "
        "one failed.",
    )
    p.add_argument("--config", metavar="TOML", help="grid file (flags override its keys)")
    p.add_argument("--controllers", metavar="ID,ID", help="laws; each a " + CONTROLLER_HELP)
    add_robot_arguments(p, plural=True)
    p.add_argument(
        "--velocity-noise", metavar="S,S", help="velocity-noise σ levels, rad/s (default 0)"
    )
    p.add_argument(
        "--theta0", metavar="T,T", help="θ̂(0) of adaptive laws: zero, half, true (default zero)"
    )
    p.add_argument("--seeds", metavar="N,N", help="noise / reference seeds (default 0)")
    p.add_argument(
        "--duration",
        type=positive_float,
        metavar="S",
        help="simulated time per run, s (default 2)",
    )
    p.add_argument(
        "--dt", type=positive_float, metavar="S", help="integration step, s (default: each law's)"
    )
    p.add_argument(
        "--trajectory",
        metavar="SPEC",
        help="reference (default: the arm's thesis signals, else sines)",
    )
    p.add_argument("--method", choices=METHODS, help="integrator (default rk4)")
    add_control_rate_argument(p)
    p.add_argument(
        "--out", metavar="DIR", default="sweep-results", help="output folder (default %(default)s)"
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="local worker processes (default: CPU count)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask distributed cluster, e.g. tcp://127.0.0.1:8786",
    )
    p.add_argument("--format", choices=FORMATS, default="csv", help="table format (default csv)")
    p.add_argument("--no-plot", action="store_true", help="skip summary.png")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_sweep)


__all__ = ["add_parsers", "cmd_sweep", "nonnegative_float"]
