"""``thesis-ctl``: list the laws and arms, run one simulation, cross-check regressors, ...

Every error of ours (bad robot, law, gain, trajectory, number, output folder) prints one line
``thesis-ctl: error: ...`` and exits with code 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from thesis_ctl.errors import ConfigError, ThesisCtlError

EXIT_USAGE = 2


# ----------------------------------------------------------------------------- helpers
def _positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return x


def _nonnegative_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return x


def parse_set(items: Sequence[str]) -> dict[str, Any]:
    """``NAME=VALUE`` pairs: a number, a comma list ``65,50,25`` or a JSON array/matrix."""
    out: dict[str, Any] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError(f"--set expects NAME=VALUE, got {item!r}")
        value = value.strip()
        try:
            if value.startswith("["):
                parsed = json.loads(value)
            elif "," in value:
                parsed = [float(x) for x in value.split(",")]
            else:
                parsed = float(value)
        except ValueError:
            raise ConfigError(
                f"--set {name}: not a number, list or JSON array: {value!r}"
            ) from None
        out[name] = parsed
    return out


def _out_dir(path: str | None) -> Path | None:
    if path is None:
        return None
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create output folder {str(p)!r}: {exc.strerror}") from None
    if not os.access(p, os.W_OK):
        raise ConfigError(f"output folder {str(p)!r} is not writable")
    return p


def _format_table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows, strict=True)]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join([line, sep, *body])


# ----------------------------------------------------------------------------- list
def cmd_list(args) -> int:
    from thesis_ctl.controllers import available
    from thesis_ctl.loading import bundled_robots
    from thesis_ctl.trajectories import available_references

    laws = available()
    robots = bundled_robots()
    if args.json:
        print(
            json.dumps(
                {
                    "controllers": laws,
                    "robots": {k: str(v) for k, v in robots.items()},
                    "references": available_references(),
                },
                indent=2,
            )
        )
        return 0
    rows = [
        [
            k,
            d["equations"],
            d["measures"],
            "yes" if d["proposed"] else "no",
            f"{d['recommended_dt']:g}",
            d["title"],
        ]
        for k, d in laws.items()
    ]
    print("Control laws\n")
    print(_format_table(["id", "equations", "measures", "proposed", "dt (s)", "description"], rows))
    print(
        "\nBundled arms (urdf/); any URDF path or example-robot-data name (ur5, panda, ...) "
        "loads too\n"
    )
    for name, path in robots.items():
        print(f"  {name:<28} {path.name}")
    print("\nReferences (--trajectory): thesis letters A–J, one per joint (ABC, DEF, GH, IJ), or")
    for name, desc in available_references().items():
        print(f"  {name:<12} {desc}")
    return 0


# ----------------------------------------------------------------------------- run
def build_run(args):
    """(plant, controller, reference, simulate-kwargs) from run/compare arguments."""
    from thesis_ctl.controllers import make
    from thesis_ctl.experiments import reference_for
    from thesis_ctl.loading import load_robot
    from thesis_ctl.measurement import MeasurementModel

    plant = load_robot(args.robot)
    reference = reference_for(plant, args.trajectory, args.seed)
    measurement = MeasurementModel(
        velocity_noise=args.velocity_noise,
        velocity_noise_bandwidth=args.noise_bandwidth,
        encoder_resolution=args.encoder_resolution,
        seed=args.seed,
    )
    from thesis_ctl.controllers import get

    dt = args.dt if args.dt is not None else get(args.controller).recommended_dt
    kwargs = dict(
        duration=args.duration,
        dt=dt,
        method=args.method,
        theta0=args.theta0,
        measurement=measurement,
    )
    return plant, reference, kwargs, make


def cmd_run(args) -> int:
    from thesis_ctl.metrics import metric_table_rows, thesis_metrics
    from thesis_ctl.simulate import simulate

    out = _out_dir(args.out)
    plant, reference, kwargs, make = build_run(args)
    gains = parse_set(args.set or [])
    extra = {}
    if args.parameterization:
        from thesis_ctl.controllers import get
        from thesis_ctl.controllers.adaptive import AdaptiveController

        if not issubclass(get(args.controller), AdaptiveController):
            raise ConfigError(
                f"--parameterization: {args.controller} has no parameter estimate θ̂ to parameterize"
            )
        extra["parameterization"] = args.parameterization
    controller = make(args.controller, plant, **extra, **gains)
    result = simulate(
        plant,
        controller,
        reference,
        progress=not args.json and sys.stderr.isatty(),
        raise_on_divergence=False,
        **kwargs,
    )
    metrics = thesis_metrics(result)
    payload = {
        "robot": plant.name,
        "controller": controller.id,
        "reference": reference.name,
        "duration": result.meta["duration"],
        "dt": result.meta["dt"],
        "method": result.meta["method"],
        "gains": result.meta["gains"],
        "metrics": metrics,
        "diverged": result.diverged,
    }
    if result.divergence is not None:
        payload["divergence"] = result.divergence.to_dict()
    if out is not None:
        from thesis_ctl.plots import save_result_figures
        from thesis_ctl.result import atomic_write_text

        result.save(out / "result.npz")
        atomic_write_text(out / "metrics.json", json.dumps(payload, indent=2))
        if not args.no_plots:
            payload["figures"] = [str(p) for p in save_result_figures(result, out)]
    if args.json:
        print(json.dumps(payload))
        return 0
    print(
        f"{controller.id} on {plant.name}, reference {reference.name}, "
        f"{result.meta['duration']:g} s, {result.meta['method']} dt = {result.meta['dt']:g} s"
    )
    if result.divergence is not None:
        d = result.divergence
        print(f"DIVERGED at t = {d.t:.4g} s: {d.cause} (metrics up to there)")
    header = ["metric"] + [f"joint {i + 1}" for i in range(plant.n)]
    rows = [[label] + [f"{x:.4g}" for x in vals] for label, vals in metric_table_rows(metrics)]
    print(_format_table(header, rows))
    if "parameter_error" in metrics:
        print(f"final relative parameter error ‖θ̂ − θ*‖/‖θ*‖ = {metrics['parameter_error']:.4g}")
    if out is not None:
        print(f"wrote {out}/result.npz, metrics.json" + ("" if args.no_plots else " and figures"))
    return 0


# ----------------------------------------------------------------------------- crosscheck
def _load_regressor(spec: str):
    import importlib

    mod, _, cls = spec.partition(":")
    if not mod or not cls:
        raise ConfigError(f"--regressor expects MODULE:CLASS, got {spec!r}")
    try:
        obj = getattr(importlib.import_module(mod), cls)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f"cannot import {spec!r}: {exc}") from None
    return obj() if isinstance(obj, type) else obj


def cmd_crosscheck(args) -> int:
    from thesis_ctl.loading import load_robot
    from thesis_ctl.regressors.crosscheck import crosscheck

    if (args.robot is None) != (args.regressor is None):
        raise ConfigError(
            "--robot and --regressor go together (or give neither for the thesis arms)"
        )
    pairs = []
    if args.robot is None:
        from thesis_ctl.regressors.thesis import THESIS_ARMS, hand_regressor_for_robot

        for name in THESIS_ARMS:
            robot = load_robot(name)
            pairs.append((robot, hand_regressor_for_robot(name)))
    else:
        pairs.append((load_robot(args.robot), _load_regressor(args.regressor)))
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
        print(_format_table(["check", "value"], [list(x) for x in rep.rows()]))
        if rep.outside_span:
            print(
                "  Pinocchio columns outside the hand regressor's span (its modelling "
                f"assumptions exclude them): {', '.join(rep.outside_span)}"
            )
    print()
    ok = all(r.ok for r in reports)
    print("all residuals within tolerance" if ok else "SOME CHECKS FAILED")
    return 0 if ok else 1


# ----------------------------------------------------------------------------- parser
def _add_run_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot",
        required=True,
        help="URDF path, bundled arm (thesis_3dof, ...) or example-robot-data name",
    )
    p.add_argument(
        "--trajectory",
        metavar="SPEC",
        help="thesis letters, one per joint (ABC, DEF, GH, IJ) or a generic reference "
        "(sines, quintic, constant; see `thesis-ctl list`); default: the arm's "
        "thesis signals, or sines",
    )
    p.add_argument(
        "--duration",
        type=_positive_float,
        default=5.0,
        metavar="S",
        help="simulated time in s (default 5)",
    )
    p.add_argument(
        "--dt",
        type=_positive_float,
        default=None,
        metavar="S",
        help="integration step in s (default: the law's recommended step, 0.001 for most; see "
        "`thesis-ctl list`)",
    )
    p.add_argument(
        "--method",
        choices=["rk4", "euler", "solve_ivp"],
        default="rk4",
        help="integrator (default rk4; solve_ivp only for laws without sgn terms)",
    )
    p.add_argument(
        "--theta0",
        choices=["zero", "half", "true"],
        default="zero",
        help="initial parameter estimate of adaptive laws: 0, ½θ* or θ* (default zero)",
    )
    p.add_argument(
        "--velocity-noise",
        type=_nonnegative_float,
        default=0.0,
        metavar="SIGMA",
        help="standard deviation of the velocity measurement noise, rad/s",
    )
    p.add_argument(
        "--noise-bandwidth",
        type=_positive_float,
        default=None,
        metavar="HZ",
        help="band-limit the velocity noise to HZ (default white)",
    )
    p.add_argument(
        "--encoder-resolution",
        type=_positive_float,
        default=None,
        metavar="RAD",
        help="quantise the measured positions to RAD",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of noise and generic references")
    p.add_argument("--out", metavar="DIR", help="write result.npz, metrics.json and figures here")


def build_parser() -> argparse.ArgumentParser:
    from thesis_ctl import __version__

    parser = argparse.ArgumentParser(
        prog="thesis-ctl",
        description="Model-based adaptive and sliding-observer-aided control of robot "
        "manipulators (a 1996 thesis, on Pinocchio).",
    )
    parser.add_argument("--version", action="version", version=f"thesis-ctl {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("list", help="the control laws, bundled arms and references")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("run", help="simulate one law on one arm; print the thesis's metrics")
    _add_run_arguments(p)
    p.add_argument(
        "--controller", required=True, metavar="ID", help="law id (see `thesis-ctl list`)"
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="override a gain, e.g. --set K1=65,50,25 --set kg=2 (repeatable)",
    )
    p.add_argument(
        "--parameterization",
        metavar="SPEC",
        help="adaptive laws: auto (default), base, standard, thesis, payload:FRAME",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--no-plots", action="store_true", help="with --out: skip the figures")
    p.set_defaults(func=cmd_run)

    from thesis_ctl.cli_experiments import add_parsers as _add_experiment_parsers

    _add_experiment_parsers(sub, _positive_float, _nonnegative_float)

    p = sub.add_parser(
        "crosscheck", help="hand-written regressors vs Pinocchio's (residuals and ranks)"
    )
    p.add_argument("--robot", help="with --regressor: check your own regressor on this arm")
    p.add_argument(
        "--regressor",
        metavar="MODULE:CLASS",
        help="a hand regressor class (interface: thesis_ctl.regressors.crosscheck)",
    )
    p.add_argument("--samples", type=int, default=200, help="random states (default 200)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tol", type=_positive_float, default=1e-9, help="verdict tolerance")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_crosscheck)

    from thesis_ctl.sweep import add_parser as _add_sweep

    _add_sweep(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ThesisCtlError as exc:
        if args.debug:
            raise
        print(f"thesis-ctl: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("thesis-ctl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `thesis-ctl list | head`: the reader left; exit quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
