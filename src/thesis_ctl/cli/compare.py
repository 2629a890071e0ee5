"""``thesis-ctl compare`` (several laws on one arm) and ``thesis-ctl reproduce`` (the tables)."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

from thesis_ctl.cli.common import (
    CONTROLLER_HELP,
    divergence_hint,
    format_table,
    nonnegative_float,
    out_dir,
    positive_float,
    positive_int,
)
from thesis_ctl.cli.run import add_simulation_arguments, spec_from_args
from thesis_ctl.errors import EXIT_DIVERGED, EXIT_INTERNAL, ConfigError

TABLE_IDS = ["II", "III", "IV", "V", "VI", "VII", "VIII", "IX"]


def exit_code(outcomes) -> int:
    """1 if any run raised, else 3 if any diverged, else 0 (outcomes or problem dicts)."""
    statuses = {o["status"] if isinstance(o, dict) else o.status for o in outcomes}
    if "error" in statuses:
        return EXIT_INTERNAL
    return EXIT_DIVERGED if "diverged" in statuses else 0


# ----------------------------------------------------------------------------- reproduce
def cmd_reproduce(args) -> int:
    from thesis_ctl.experiments import remove_stale_temporaries
    from thesis_ctl.reproduce import reproduce, run_problems

    out = out_dir(args.out)
    assert out is not None
    for folder in (out, out / "figures", out / "runs"):  # what a killed earlier run left
        remove_stale_temporaries(folder)
    kwargs = {} if not args.table else {"tables": args.table}
    t0 = time.perf_counter()
    results = reproduce(
        out=out,
        workers=args.workers,
        progress=sys.stderr.isatty(),
        duration_scale=args.duration_scale,
        studies=not args.tables_only,
        bands=args.bands,
        **kwargs,
    )
    wall = time.perf_counter() - t0
    expected, failures = run_problems(results)  # documented divergences vs failures
    msg = f"reproduced Table(s) {', '.join(results)} in {wall:.1f} s"
    if expected:
        laws = ", ".join(sorted({p["law"] for p in expected}))
        msg += f"; {len(expected)} run(s) diverged as documented ({laws}; see the report)"
    if failures:
        msg += f"; {len(failures)} run(s) FAILED unexpectedly: " + ", ".join(
            f"{p['table']} {p['run']} ({p['step']})" for p in failures[:5]
        )
    print(msg)
    print(f"report: {out / 'reproduction.md'} (with reproduction.json, reproduction.csv, figures/)")
    for p in failures:
        print(
            f"thesis-ctl: Table {p['table']} {p['run']} ({p['step']}) {p['status']}"
            + (f" at t = {p['t']:.4g} s" if p.get("t") is not None else "")
            + f": {p['cause']}",
            file=sys.stderr,
        )
    # interfaces: reproduce exits 3 for any unexpected divergence or failure
    return EXIT_DIVERGED if failures else 0


# ----------------------------------------------------------------------------- compare
def default_payload_frame(robot) -> str:
    """``payload`` if the arm has such a link, else the last body frame of the chain."""
    import pinocchio as pin

    if robot.model.existFrame("payload"):
        return "payload"
    bodies = [
        f.name
        for f in robot.model.frames
        if f.parentJoint == robot.n and f.type == pin.FrameType.BODY
    ]
    return bodies[-1] if bodies else robot.model.frames[-1].name


def rate_list(text: str) -> list[float]:
    """``--sampling-study HZ,HZ,...``: positive finite rates, each once, fastest first."""
    items = [x.strip() for x in text.split(",") if x.strip()]
    if not items:
        raise argparse.ArgumentTypeError("needs at least one rate in Hz, e.g. 5000,2000,1000,500")
    rates = [positive_float(x) for x in items]
    return sorted(set(rates), reverse=True)


def _check_study_options(args) -> None:
    """--sampling-study runs every rate itself; a given --dt must divide each period."""
    if args.control_rate is not None:
        raise ConfigError(
            "--sampling-study runs each law continuously and at each of its rates: "
            "leave out --control-rate"
        )
    if args.animate:
        raise ConfigError("--animate is not available with --sampling-study")
    if args.dt is not None:
        for rate in args.sampling_study:
            m = 1.0 / rate / args.dt
            if m < 1.0 - 1e-9 or abs(m - round(m)) > 1e-9 * max(1.0, m):
                raise ConfigError(
                    f"--sampling-study {rate:g} Hz: the period {1.0 / rate:g} s is not a "
                    f"multiple of --dt {args.dt:g} s (leave out --dt: each law's step, or "
                    "the largest below it that divides the period)"
                )


def _sampling_study(args, specs, robot, ref_name, out) -> int:
    """``compare --sampling-study``: each law continuously and at each rate (the runs, rows,
    table and figure of :mod:`thesis_ctl.sampled_study`). Exit code 1 if a run raised, 3 if a
    continuous run diverged; a divergence at a sampled rate is the study's finding (0)."""
    from thesis_ctl import sampled_study as ss
    from thesis_ctl.experiments import run_many

    study = ss.study_specs(specs, args.sampling_study)
    outcomes = run_many(
        study,
        workers=args.workers,
        progress=not args.json and sys.stderr.isatty(),
        desc="laws × rates",
        resume=False,
    )
    rows = ss.study_rows(study, outcomes)
    bad = ss.unexpected(rows)
    code = EXIT_INTERNAL if any(r["status"] == "error" for r in rows) else 0
    if not code and bad:
        code = EXIT_DIVERGED
    if args.json:
        print(json.dumps(rows))
    else:
        rates = ", ".join(f"{x:g}" for x in args.sampling_study)
        print(
            f"{robot.name}, reference {ref_name}, {args.duration:g} s, θ̂(0) = {args.theta0}: "
            f"each law continuously and sampled at {rates} Hz (τ held, z by forward Euler)"
        )

        def fmt(x, spec=".3g"):
            return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)

        header = ["law", "rate (Hz)", "dt (s)", "RMS e (rad)", "e (%)", "RMS x̃₁ (rad)"]
        header += ["chattering (N·m/s)", "diverged at (s)"]
        table = [
            [
                r["law"],
                "continuous" if r["rate"] is None else f"{r['rate']:g}",
                fmt(r["dt"], ".4g"),
                fmt(r.get("rms_e")),
                fmt(r.get("e_pct")),
                fmt(r.get("rms_x1_tilde")),
                fmt(r.get("chattering")),
                "error" if r["status"] == "error" else fmt(r["diverged_at"], ".4g"),
            ]
            for r in rows
        ]
        print(format_table(header, table))
        sampled = [r for r in rows if r["rate"] is not None]
        n_div = sum(r["status"] == "diverged" for r in sampled)
        print(
            f"{n_div} of {len(sampled)} sampled runs diverged: the study's finding, not a "
            "failure (metrics up to the divergence)"
        )
        for r in bad:
            what = "continuous run diverged" if r["status"] == "diverged" else "run failed"
            detail = r["cause"] if r["status"] == "diverged" else r["error"].splitlines()[0]
            print(f"  {r['law']}: {what} (not expected): {detail}")
    if out is not None:
        from thesis_ctl.result import atomic_write_text

        command = "thesis-ctl " + " ".join(sys.argv[1:]) if sys.argv[1:] else ""
        md, png = ss.write_report(rows, out, command=command)
        atomic_write_text(out / "compare.json", json.dumps(rows, indent=1))
        if not args.json:
            print(f"wrote {md}, {png.name} and compare.json")
    return code


def cmd_compare(args) -> int:
    from dataclasses import replace

    from thesis_ctl.experiments import load_arm, reference_for, resolve_controller, run_many
    from thesis_ctl.metrics import METRIC_LABELS

    study = getattr(args, "sampling_study", None)
    if study:
        _check_study_options(args)
    if args.controllers is None and not study:
        raise ConfigError("--controllers is required (a comma list of law ids)")
    out = out_dir(args.out)
    if args.animate:  # a missing viz extra fails before the runs, not after
        from thesis_ctl.viz import require_extra

        require_extra()
    if out is not None:
        from thesis_ctl.experiments import remove_stale_temporaries

        remove_stale_temporaries(out)
    if args.controllers is None:  # --sampling-study: every registered law
        from thesis_ctl.controllers import available

        laws = list(available())
    else:
        laws = list(dict.fromkeys(x.strip() for x in args.controllers.split(",") if x.strip()))
    if not laws:
        raise ConfigError("--controllers needs at least one law id")
    for law in laws:
        resolve_controller(law)  # an unknown id or a bad MODULE:CLASS fails here
    robot = load_arm(args.robot, args.lock_joints)
    ref_name = reference_for(robot, args.trajectory, args.seed).name  # a bad spec fails here
    payload = None
    if args.payload is not None:
        frame = args.payload_frame or default_payload_frame(robot)
        robot.frame_id(frame)
        payload = (args.payload, frame)
    save = None if out is None else str(out / "runs")
    specs = [
        replace(
            spec_from_args(
                args,
                key=law,
                law=law,
                keep_result=out is not None or bool(args.animate),
                save=save,
            ),
            payload=payload,
        )
        for law in laws
    ]
    if study:
        return _sampling_study(args, specs, robot, ref_name, out)
    outcomes = run_many(
        specs,
        workers=args.workers,
        progress=not args.json and sys.stderr.isatty(),
        desc="laws",
        resume=False,  # quick and interactive: a law edited since the last run is run anew
    )
    keys = [
        "tracking_error_pct",
        "velocity_error",
        "observation_error_pct",
        "velocity_observation_error",
        "rms_tracking_error",
    ]
    records: list[dict[str, Any]] = [
        {
            "controller": o.spec.law,
            "status": o.status,
            "error": o.error,
            "divergence": o.divergence,
            "dt": o.dt,
            "metrics": o.metrics,
        }
        for o in outcomes
    ]
    for rec, o in zip(records, outcomes, strict=True):
        if o.divergence:
            hint = divergence_hint(o.divergence["cause"], dt=o.dt, robot=args.robot, law=o.spec.law)
            if hint:
                rec["divergence"] = {**o.divergence, "hint": hint}
    if args.json:
        print(json.dumps(records))
    else:
        extra = f", velocity noise σ = {args.velocity_noise:g} rad/s" if args.velocity_noise else ""
        if payload:
            extra += f", plant payload {payload[0]:g} kg at {payload[1]!r} (unknown to the laws)"
        print(
            f"{robot.name}, reference {ref_name}, {args.duration:g} s, "
            + (f"dt = {args.dt:g} s" if args.dt else "dt = each law's recommended step")
            + (
                f", laws sampled at {args.control_rate:g} Hz (τ held)"
                if getattr(args, "control_rate", None)
                else ""
            )
            + f", θ̂(0) = {args.theta0}{extra}"
        )
        header = ["law", "status"] + [
            f"max {METRIC_LABELS[k][0].lower()} ({METRIC_LABELS[k][1]})" for k in keys
        ]
        rows = []
        for o in outcomes:
            cells = [o.spec.law, o.status]
            for k in keys:
                vals = o.metrics.get(k)
                cells.append("—" if not vals else f"{max(vals):.4g}")
            rows.append(cells)
        print(format_table(header, rows))
        for rec, o in zip(records, outcomes, strict=True):
            if o.status == "error":
                print(f"  {o.spec.law}: {(o.error or '').splitlines()[0]}")
            elif o.status == "diverged":
                d = rec["divergence"]
                print(
                    f"  {o.spec.law}: diverged at t = {d['t']:.4g} s: {d['cause']}"
                    + (f"; {d['hint']}" if d.get("hint") else "")
                )
    if args.animate:  # --animate OUT.html: every plant solid, the reference as a ghost arm
        from thesis_ctl.viz import animate

        done = [o.load_result() for o in outcomes if o.status != "error"]
        done = [r for r in done if r is not None]
        if not done:
            raise ConfigError("--animate: no run finished, nothing to animate")
        html = animate(done, args.animate, robot=robot)
        if not args.json:
            print(f"wrote the animation {html}")
    if out is not None:
        from thesis_ctl.plots import overlay_figure
        from thesis_ctl.result import atomic_write_text

        runs = {o.spec.law: o.load_result() for o in outcomes if o.status != "error"}
        runs = {k: r for k, r in runs.items() if r is not None}
        written = []
        for qty in ("e_pct", "ed", "x2_tilde"):
            try:
                written.append(overlay_figure(runs, out / f"compare-{qty}.png", quantity=qty))
            except ValueError:  # no run has that quantity (e.g. no observer law)
                pass
        for rec, o in zip(records, outcomes, strict=True):
            rec["spec"] = o.spec.to_dict()
        atomic_write_text(out / "compare.json", json.dumps(records, indent=1))
        if not args.json:
            print(f"wrote {out}/compare.json and " + ", ".join(p.name for p in written))
    return exit_code(outcomes)


def add_parsers(sub) -> None:
    """Add ``reproduce`` and ``compare`` to the CLI's sub-parsers."""
    p = sub.add_parser(
        "reproduce",
        help="run every simulation behind the thesis's Tables II–IX; write the report",
        description="Reproduce Tables II–IX: printed beside measured, with a step-size check, "
        "the claims each table makes, figures, CSV and JSON. Re-running with the same --out "
        "reuses every finished run (delete the folder to redo them). Exit code 3 if a run "
        "diverged or failed that the report does not document as expected.",
    )
    p.add_argument(
        "--table",
        action="append",
        metavar="ID",
        type=str.upper,
        choices=TABLE_IDS,
        help="only this table (repeatable; default: all)",
    )
    p.add_argument(
        "--out",
        default="reproduction",
        metavar="DIR",
        help="output folder (default ./reproduction)",
    )
    p.add_argument(
        "--workers", type=positive_int, default=None, help="worker processes (default: cores)"
    )
    p.add_argument(
        "--duration-scale",
        type=positive_float,
        default=1.0,
        metavar="X",
        help="scale every table's simulated time (default 1; smaller for a quick look)",
    )
    p.add_argument(
        "--tables-only",
        action="store_true",
        help="skip the studies: velocity noise, payload, sampled-data control (run by default)",
    )
    p.add_argument(
        "--bands",
        action="store_true",
        help="also run every reading of each table's unprinted settings (k_g, payload mass, "
        "which printed setting goes with which signal, ...) and report per cell the band "
        "[min, max], whether the printed number lies in it and the closest reading "
        "(several minutes more)",
    )
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser(
        "compare",
        help="several laws on one arm: one table of metrics and overlay plots",
        description="Several laws on one arm: one table of metrics and overlay plots. Exit "
        "code 3 if any run diverged, 1 if one failed. With --sampling-study: each law "
        "continuously and as a digital controller at each rate; divergences at the sampled "
        "rates are expected (the study's finding, exit code 0); exit code 3 only if a "
        "continuous run diverged, 1 if a run failed.",
    )
    add_simulation_arguments(
        p, dt_help="integration step in s (default: each law's recommended step)"
    )
    p.add_argument(
        "--controllers",
        metavar="ID,ID,...",
        help="comma-separated laws; each a " + CONTROLLER_HELP + " (required, except with "
        "--sampling-study: default every registered law)",
    )
    p.add_argument(
        "--sampling-study",
        type=rate_list,
        metavar="HZ,HZ,...",
        help="the laws under sampling: each law continuously and sampled at each rate (τ held, "
        "its state by forward Euler; as --control-rate); prints per run the RMS tracking "
        "error, the %% metric, the RMS observation error x̃₁, the chattering (RMS of Δτ/Ts over "
        "the samples) and the divergence; with --out writes sampled-study.md, "
        "sampled-study.png and compare.json. Divergences at the sampled rates are expected: "
        "they are the study's finding and keep exit code 0 (3 only if a continuous run "
        "diverges). E.g. --sampling-study 5000,2000,1000,500",
    )
    p.add_argument(
        "--payload",
        type=nonnegative_float,
        default=None,
        metavar="KG",
        help="the plant carries this point payload; the laws' model does not know it",
    )
    p.add_argument(
        "--payload-frame",
        metavar="FRAME",
        help="where the payload sits (default: the 'payload' link, else the last link)",
    )
    p.add_argument(
        "--workers", type=positive_int, default=None, help="worker processes (default: cores)"
    )
    p.add_argument("--out", metavar="DIR", help="write compare.json and overlay figures here")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    from thesis_ctl.cli.run import add_animate_argument

    add_animate_argument(p)
    p.set_defaults(func=cmd_compare)
