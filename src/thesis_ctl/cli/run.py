"""``thesis-ctl list`` and ``thesis-ctl run``."""

from __future__ import annotations

import argparse
import json
import sys

from thesis_ctl.cli.common import (
    CONTROLLER_HELP,
    add_robot_arguments,
    divergence_hint,
    format_table,
    nonnegative_float,
    out_dir,
    parse_set,
    positive_float,
)
from thesis_ctl.errors import EXIT_DIVERGED, ConfigError

METHODS = ("rk4", "euler", "solve_ivp")
THETA0 = ("zero", "half", "true")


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
    print("Control laws (or your own: --controller MODULE:CLASS)\n")
    print(format_table(["id", "equations", "measures", "proposed", "dt (s)", "description"], rows))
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
def spec_from_args(
    args,
    *,
    key: str,
    law: str,
    keep_result: bool = False,
    save: str | None = None,
    record_every: int | None = None,
):
    """The :class:`~thesis_ctl.experiments.RunSpec` of run/compare arguments."""
    from thesis_ctl.experiments import RunSpec, lock_joints_tuple

    return RunSpec(
        key=key,
        robot=args.robot,
        law=law,
        trajectory=args.trajectory,
        duration=args.duration,
        dt=args.dt,
        theta0=args.theta0,
        method=getattr(args, "method", "rk4"),
        gains=parse_set(getattr(args, "set", None) or []),
        parameterization=getattr(args, "parameterization", None) or "auto",
        friction_compensation=getattr(args, "friction_compensation", "auto"),
        velocity_noise=args.velocity_noise,
        noise_bandwidth=getattr(args, "noise_bandwidth", None),
        encoder_resolution=getattr(args, "encoder_resolution", None),
        seed=args.seed,
        lock_joints=lock_joints_tuple(args.lock_joints),
        record_every=record_every,
        save=save,
        keep_result=keep_result,
        options=plant_options(args),
    )


def plant_options(args) -> dict:
    """simulate() keywords of --no-friction / --torque-limits / --control-rate (only those that
    differ from the defaults, so that a spec without them is unchanged)."""
    opts: dict = {}
    rate = getattr(args, "control_rate", None)
    if rate is not None:
        opts["control_period"] = 1.0 / rate
    if getattr(args, "no_friction", False):
        opts["friction"] = False
    if getattr(args, "torque_limits", False):
        opts["torque_limits"] = True
    return opts


def cmd_run(args) -> int:
    from thesis_ctl.controllers.adaptive import AdaptiveController
    from thesis_ctl.experiments import divergence_of, resolve_controller, simulate_spec
    from thesis_ctl.metrics import metric_table_rows, thesis_metrics

    out = out_dir(args.out)
    if args.animate:  # a missing viz extra fails before the run, not after
        from thesis_ctl.viz import require_extra

        require_extra()
    if args.parameterization and not issubclass(
        resolve_controller(args.controller), AdaptiveController
    ):
        raise ConfigError(
            f"--parameterization: {args.controller} has no parameter estimate θ̂ to parameterize"
        )
    spec = spec_from_args(args, key="run", law=args.controller, keep_result=True, record_every=1)
    controller, reference, result = simulate_spec(
        spec, progress=not args.json and sys.stderr.isatty()
    )
    plant_name = result.meta.get("robot", args.robot)
    metrics = thesis_metrics(result)
    div = divergence_of(result)
    payload = {
        "robot": plant_name,
        "controller": controller.id or args.controller,
        "reference": reference.name,
        "duration": result.meta["duration"],
        "dt": result.meta["dt"],
        "method": result.meta["method"],
        "control_period": result.meta.get("control_period"),
        "gains": result.meta["gains"],
        "metrics": metrics,
        "diverged": div is not None,
    }
    hint = ""
    if div is not None:
        hint = divergence_hint(
            div["cause"], dt=result.meta["dt"], robot=args.robot, law=args.controller
        )
        payload["divergence"] = {**div, "hint": hint} if hint else div
    if out is not None:
        from thesis_ctl.plots import save_result_figures
        from thesis_ctl.result import atomic_write_text

        result.save(out / "result.npz")
        atomic_write_text(out / "metrics.json", json.dumps(payload, indent=2))
        if not args.no_plots:
            payload["figures"] = [str(p) for p in save_result_figures(result, out)]
    if args.animate:  # --animate OUT.html; the law's model has the plant's kinematics
        payload["animation"] = str(result.animate(args.animate, robot=controller.robot))
    code = EXIT_DIVERGED if div is not None else 0
    if div is not None:
        print(
            f"thesis-ctl: diverged at t = {div['t']:.4g} s: {div['cause']}"
            + (f"; {hint}" if hint else ""),
            file=sys.stderr,
        )
    if args.json:
        print(json.dumps(payload))
        return code
    print(
        f"{payload['controller']} on {plant_name}, reference {reference.name}, "
        f"{result.meta['duration']:g} s, {result.meta['method']} dt = {result.meta['dt']:g} s"
        + (
            f", law sampled every {payload['control_period']:g} s (τ held)"
            if payload["control_period"]
            else ""
        )
    )
    if div is not None:
        print(f"DIVERGED at t = {div['t']:.4g} s: {div['cause']} (metrics up to there)")
    n = len(metrics["tracking_error_pct"])
    header = ["metric"] + [f"joint {i + 1}" for i in range(n)]
    rows = [[label] + [f"{x:.4g}" for x in vals] for label, vals in metric_table_rows(metrics)]
    print(format_table(header, rows))
    if "parameter_error" in metrics:
        print(f"final relative parameter error ‖θ̂ − θ*‖/‖θ*‖ = {metrics['parameter_error']:.4g}")
    if out is not None:
        print(f"wrote {out}/result.npz, metrics.json" + ("" if args.no_plots else " and figures"))
    if "animation" in payload:
        print(f"wrote the animation {payload['animation']}")
    return code


def add_animate_argument(p: argparse.ArgumentParser) -> None:
    """``--animate OUT.html`` (run, compare): the arm following its run, in a browser."""
    p.add_argument(
        "--animate",
        metavar="OUT.html",
        help="write a self-contained HTML animation of the arm (the reference as a ghost arm); "
        'needs the viz extra: pip install -e ".[viz]"',
    )


def add_simulation_arguments(p: argparse.ArgumentParser, *, dt_help: str) -> None:
    """The arguments of one simulation shared by run and compare (not the law, not --out)."""
    add_robot_arguments(p)
    p.add_argument(
        "--trajectory",
        metavar="SPEC",
        help="thesis letters, one per joint (ABC, DEF, GH, IJ) or a generic reference "
        "(sines, quintic, constant; see `thesis-ctl list`), which stay inside the position "
        "limits and within half of each joint's URDF velocity limit and effort-allowed "
        "acceleration; default: the arm's thesis signals, or sines",
    )
    p.add_argument(
        "--duration",
        type=positive_float,
        default=5.0,
        metavar="S",
        help="simulated time in s (default 5)",
    )
    p.add_argument("--dt", type=positive_float, default=None, metavar="S", help=dt_help)
    p.add_argument(
        "--theta0",
        choices=THETA0,
        default="zero",
        help="initial parameter estimate of adaptive laws: 0, ½θ* or θ* (default zero)",
    )
    p.add_argument(
        "--velocity-noise",
        type=nonnegative_float,
        default=0.0,
        metavar="SIGMA",
        help="standard deviation of the velocity measurement noise, rad/s",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of noise and generic references")
    p.add_argument(
        "--no-friction",
        action="store_true",
        help="ideal plant: ignore the URDF's joint damping and Coulomb friction (<dynamics>), "
        "which the plant applies by default, with stiction",
    )
    p.add_argument(
        "--torque-limits",
        action="store_true",
        help="clip τ at the URDF effort limits; the metrics report the saturated fraction",
    )
    add_friction_compensation_argument(p)
    add_control_rate_argument(p)


def add_friction_compensation_argument(p: argparse.ArgumentParser) -> None:
    """``--friction-compensation`` (run, compare, gains)."""
    p.add_argument(
        "--friction-compensation",
        choices=("auto", "on", "off"),
        default="auto",
        help="add the model's URDF joint friction at the reference velocity, B̂ṙ + F̂c sgn(ṙ), "
        "to the law's torque: auto (default) when the model has friction and the law does not "
        "estimate it (a +friction parameterization), on, or off (the thesis's laws as printed)",
    )


def add_control_rate_argument(p: argparse.ArgumentParser) -> None:
    """``--control-rate HZ``: sampled-data control (see docs/sampled-data.md)."""
    p.add_argument(
        "--control-rate",
        type=positive_float,
        default=None,
        metavar="HZ",
        help="sampled-data control: evaluate the law at HZ only, τ held in between (zero-order "
        "hold), its state advanced by forward Euler; the plant step must divide 1/HZ (default "
        "--dt: the largest divisor ≤ the law's step). Default: continuous",
    )


def add_parsers(sub) -> None:
    p = sub.add_parser("list", help="the control laws, bundled arms and references")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser(
        "run",
        help="simulate one law on one arm; print the thesis's metrics",
        description="Simulate one law on one arm and print the thesis's metrics. Exit code 3 "
        "if the run diverged (the metrics are then up to the divergence).",
    )
    add_simulation_arguments(
        p,
        dt_help="integration step in s (default: the law's recommended step, 0.001 for most; "
        "see `thesis-ctl list`)",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default="rk4",
        help="integrator (default rk4; solve_ivp only for laws without sgn terms)",
    )
    p.add_argument(
        "--noise-bandwidth",
        type=positive_float,
        default=None,
        metavar="HZ",
        help="band-limit the velocity noise to HZ (default white)",
    )
    p.add_argument(
        "--encoder-resolution",
        type=positive_float,
        default=None,
        metavar="RAD",
        help="quantise the measured positions to RAD",
    )
    p.add_argument("--out", metavar="DIR", help="write result.npz, metrics.json and figures here")
    p.add_argument("--controller", required=True, metavar="ID|MODULE:CLASS", help=CONTROLLER_HELP)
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
    add_animate_argument(p)
    p.set_defaults(func=cmd_run)
