"""Every fixed-base arm example-robot-data ships × every law × θ̂(0): does each run converge?

Usage::

    python scripts/arm_matrix.py [--duration 3] [--theta0 zero half] [--workers 2]
                                 [--arms ur5 panda] [--laws pd_gravity ...] [--write docs/arms.md]
                                 [--cells cells.jsonl]

The arms are found from example-robot-data's loader (:func:`thesis_ctl.loading.arm_names`), not
a hand list. Each run uses the law's default gains (printed on the thesis arms, designed from the
arm's bounds elsewhere) and the step :func:`thesis_ctl.tuning.safe_dt` gives (``--dt`` forces one
step), on the default ``sines`` reference. A cell is the worst-joint tracking error
max_t |e_i| / max_t |r_i| in %, ``DIV@t`` for a divergence, ``ERR`` for a run that raised.
Targets (issue 11): no divergence (``accel_printed`` exempt), worst joint ≤ 10 % (``pd_gravity``
≤ 30 %). With ``--write`` the table replaces the block between the matrix markers of that file.

``--cells FILE`` keeps every finished cell as one JSON line (with the git commit it was measured
at): a cell already in the file is not run again, so a long matrix can be resumed or run in parts,
and the table is built from the file's cells (the summary names the commits).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from thesis_ctl.experiments import RunSpec, run_one

EXEMPT = {"accel_printed"}
#: law → the sufficient condition of its own appendix that no gains can satisfy (issue 11's
#: only other exemption). A cell of such a law that misses the target is exempt only where
#: :func:`thesis_ctl.tuning.report.gains_report` (``thesis-ctl gains``) reports exactly this
#: condition failing and unsatisfiable on that arm; the table marks it ``exempt``.
UNSATISFIABLE = {"bounded_printed": "W represents g (premise of a3.8)"}
LIMIT_PCT = {"pd_gravity": 30.0}
DEFAULT_LIMIT = 10.0
BEGIN, END = "<!-- arm-matrix:begin -->", "<!-- arm-matrix:end -->"


MAX_JOINTS = 10  # more joints: a multi-limb body (e.g. "alex" upper bodies), not one arm


def fixed_base_arms() -> list[str]:
    """example-robot-data names that load as fixed-base arms with 1..MAX_JOINTS joints.

    Names whose model is identical to an earlier one (same inertial parameters, position and
    velocity limits, e.g. ``panda_collision`` = ``panda``) are dropped.
    """
    import hashlib

    import numpy as np

    from thesis_ctl.errors import ThesisCtlError
    from thesis_ctl.loading import example_robot_data_names, load_robot

    out, seen = [], set()
    for name in example_robot_data_names():
        try:
            robot = load_robot(name)
        except ThesisCtlError:
            continue
        if not 0 < robot.n <= MAX_JOINTS:
            continue
        h = hashlib.sha1()
        for a in (robot.parameters(), robot.lower, robot.upper, robot.model.velocityLimit):
            h.update(np.asarray(a, dtype=float).tobytes())
        if h.digest() not in seen:
            seen.add(h.digest())
            out.append(name)
    return out


def step_for(arm: str, law: str) -> float:
    """The step the CLI would use: :func:`thesis_ctl.tuning.safe_dt` of the default law."""
    from thesis_ctl.controllers import make
    from thesis_ctl.experiments import cached_robot

    try:
        from thesis_ctl.tuning import safe_dt
    except ImportError:  # before the tuning module (the "before" matrix)
        from thesis_ctl.controllers import get

        return get(law).recommended_dt
    return safe_dt(make(law, cached_robot(arm).copy()))


def _cell(job):
    """Worker: the step of (arm, law), then one run per θ̂(0)."""
    arm, law, theta0s, duration, dt, *rest = job
    options = rest[0] if rest else {}
    dt = dt or step_for(arm, law)
    outs = [
        run_one(
            RunSpec(
                key=f"{arm}/{law}/{th}",
                robot=arm,
                law=law,
                trajectory=None,
                duration=duration,
                dt=dt,
                theta0=th,
                record_every=max(1, round(1e-3 / dt)),
                options=dict(options),
            )
        )
        for th in theta0s
    ]
    return dt, outs


def _commit() -> str:
    """The git commit of the scripts' tree (with ``+dirty`` for uncommitted changes)."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True, text=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", "../src"],
            cwd=here,
            capture_output=True,
            text=True,
        ).stdout.strip()
    except OSError:
        return "unknown"
    return (head or "unknown") + ("+dirty" if dirty else "")


def _cell_key(arm, law, theta0, duration, dt, options) -> str:
    return json.dumps([arm, law, theta0, duration, dt, options], sort_keys=True)


def _load_cells(path: Path | None) -> dict[str, dict]:
    out: dict[str, dict] = {}
    if path is None or not path.exists():
        return out
    for line in path.read_text().splitlines():
        if line.strip():
            rec = json.loads(line)
            out[rec["key"]] = rec
    return out


def unsatisfiable_on(arm: str, law: str) -> str | None:
    """The numbers of :data:`UNSATISFIABLE`'s condition of ``law`` on ``arm`` if ``gains``
    reports it failing and unsatisfiable there (:func:`thesis_ctl.tuning.conditions.conditions`,
    the source of its report), else None."""
    name = UNSATISFIABLE.get(law)
    if name is None:
        return None
    from thesis_ctl.controllers import make
    from thesis_ctl.experiments import cached_robot
    from thesis_ctl.tuning.conditions import conditions

    # the conditions `gains` reports (gains_report takes them from here), without its step
    # search: the probe runs are not needed to read an inequality
    for c in conditions(make(law, cached_robot(arm).copy())):
        if c.name == name and not c.holds and not c.satisfiable:
            return f"{name}: {c.inequality}: {c.lhs:.4g} vs {c.rhs:.4g}"
    return None


def verdict(law: str, status: str, worst: float | None) -> bool:
    if law in EXEMPT:
        return True
    if status != "ok" or worst is None:
        return False
    return worst <= LIMIT_PCT.get(law, DEFAULT_LIMIT)


def main(argv: list[str] | None = None) -> int:
    from thesis_ctl.controllers import REGISTRY

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--arms", nargs="*", help="arm names (default: every fixed-base arm)")
    ap.add_argument("--laws", nargs="*", help="law ids (default: every registered law)")
    ap.add_argument("--theta0", nargs="*", default=["zero", "half"])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--dt", type=float, default=None, help="force one step (default: safe_dt)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--torque-limits",
        action="store_true",
        help="saturate τ at the URDF effort limits; cells then add the largest saturated fraction",
    )
    ap.add_argument("--write", type=Path, default=None, help="markdown file to put the table in")
    ap.add_argument(
        "--table-only",
        action="store_true",
        help="with --cells: run nothing, build the table from the file ('not run' where absent)",
    )
    ap.add_argument(
        "--cells",
        type=Path,
        default=None,
        help="JSON-lines file of finished cells: skip those already there, append new ones",
    )
    args = ap.parse_args(argv)

    arms = args.arms or fixed_base_arms()
    laws = args.laws or list(REGISTRY)
    t0 = time.perf_counter()
    options = {"torque_limits": True} if args.torque_limits else {}
    from thesis_ctl.experiments import RunOutcome

    done = _load_cells(args.cells)
    commit = _commit()
    jobs, outcomes = [], []
    missing: list[tuple[str, str]] = []
    steps: dict[tuple[str, str], float] = {}
    commits: set[str] = set()
    for arm in arms:
        for law in laws:
            job = (arm, law, tuple(args.theta0), args.duration, args.dt, options)
            recs = [
                done.get(_cell_key(arm, law, th, args.duration, args.dt, options))
                for th in args.theta0
            ]
            if args.table_only and not all(r is not None for r in recs):
                missing.append((arm, law))
            elif all(r is not None for r in recs):
                for r in recs:
                    assert r is not None
                    outcomes.append(RunOutcome.from_dict(r["outcome"]))
                    commits.add(r["commit"])
                steps[(arm, law)] = recs[0]["dt"]
            else:
                jobs.append(job)
    n_runs = len(jobs) * len(args.theta0)
    sink = args.cells.open("a") if args.cells is not None else None
    with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
        for k, (dt, outs) in enumerate(pool.map(_cell, jobs)):
            outcomes.extend(outs)
            steps[(outs[0].spec.robot, outs[0].spec.law)] = dt
            if sink is not None:
                commits.add(commit)
                for o in outs:
                    key = _cell_key(
                        o.spec.robot, o.spec.law, o.spec.theta0, args.duration, args.dt, options
                    )
                    rec = {"key": key, "commit": commit, "dt": dt, "outcome": o.to_dict()}
                    sink.write(json.dumps(rec) + "\n")
                sink.flush()
            print(f"{(k + 1) * len(args.theta0)}/{n_runs} runs", file=sys.stderr, flush=True)
    if sink is not None:
        sink.close()
    if args.cells is None:
        commits.add(commit)
    wall = time.perf_counter() - t0
    cells: dict[tuple[str, str], list[str]] = {}
    passed = total = 0
    fails: list[str] = []
    exempt: list[str] = []
    for o in outcomes:
        s = o.spec
        worst = None
        if o.status == "ok":
            worst = max(o.metrics["tracking_error_pct"])
            txt = f"{worst:.3g}"
            sat = o.metrics.get("saturated_fraction")
            if args.torque_limits and sat:
                txt += f" (sat {max(sat):.0%})"
        elif o.status == "diverged":
            txt = f"DIV@{(o.divergence or {}).get('t', float('nan')):.2g}"
        else:
            txt = "ERR"
        ok = verdict(s.law, o.status, worst)
        if not ok and s.law in UNSATISFIABLE:
            why = unsatisfiable_on(s.robot, s.law)
            if why is not None:
                ok = True
                txt += " exempt"
                exempt.append(f"{s.key}: {txt} ({why})")
        total += 1
        passed += ok
        if not ok:
            fails.append(f"{s.key}: {txt}" + (f" ({o.error.splitlines()[0]})" if o.error else ""))
        cells.setdefault((s.law, s.robot), []).append(txt if ok else f"**{txt}**")
    for (arm, law), dt in steps.items():
        cells[(law, arm)].append(f"dt {dt:.2g}")
    for arm, law in missing:
        cells[(law, arm)] = ["not run"]
        total += len(args.theta0)
    header = "| law | " + " | ".join(arms) + " |"
    lines = [header, "|" + "---|" * (len(arms) + 1)]
    for law in laws:
        row = [" / ".join(cells.get((law, a), [])) for a in arms]
        lines.append(f"| {law} | " + " | ".join(row) + " |")
    cmd = "python scripts/arm_matrix.py " + " ".join(argv if argv is not None else sys.argv[1:])
    summary = (
        f"{passed} of {total} runs meet the target ({len(arms)} arms × {len(laws)} laws × "
        f"θ̂(0) ∈ {{{', '.join(args.theta0)}}}, {args.duration:g} s; "
        + (
            f"built from {args.cells.name}"
            if args.table_only
            else f"{wall:.0f} s wall time with {args.workers} workers"
        )
        + f"; measured at {', '.join(sorted(commits))}"
        f"{'' if args.cells is None else f', {len(jobs)} of {len(arms) * len(laws)} cells run now'}"
        "). Cells: worst-joint tracking error in % per θ̂(0) "
        f"({' / '.join(args.theta0)}), then the step used; bold: misses the target."
        + (
            " With effort limits: (sat X%) = the largest fraction of time a joint saturated."
            if args.torque_limits
            else ""
        )
    )
    if missing:
        summary += (
            f" {len(missing)} cell(s) not run ({len(missing) * len(args.theta0)} runs, counted as "
            "not meeting the target): " + ", ".join(f"{a}/{lw}" for a, lw in missing) + "."
        )
    if exempt:
        summary += (
            f" {len(exempt)} run(s) exempt (they miss, and `thesis-ctl gains` shows the law's "
            "own sufficient condition unsatisfiable on that arm): " + "; ".join(exempt) + "."
        )
    table = "\n".join([f"`{cmd.strip()}`", "", summary, "", *lines])
    print(table)
    if fails:
        print("\nmisses:\n  " + "\n  ".join(fails), file=sys.stderr)
    if args.write is not None:
        text = args.write.read_text() if args.write.exists() else f"{BEGIN}\n{END}\n"
        if BEGIN not in text:
            text += f"\n{BEGIN}\n{END}\n"
        head, rest = text.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        args.write.write_text(f"{head}{BEGIN}\n{table}\n{END}{tail}")
    return 0 if passed == total else 1


if __name__ == "__main__":
    raise SystemExit(main())
