"""Reproduce the thesis's Tables II–IX: every run behind them, printed beside measured.

``thesis-ctl reproduce [--table II ...] [--out DIR]`` runs each table's simulations with the
printed arm, signals, gains and initial estimates, at the chosen step ``dt`` **and at dt/2** (to
show the numbers are converged in the step size), in parallel worker processes, and writes

* ``DIR/reproduction.md`` — per table, the printed and the measured number of every cell, the
  step-size check, and for each claim the table makes ("proposed beats baseline on joint i for
  this metric") whether the print and the measurement support it;
* ``DIR/reproduction.json`` and ``DIR/reproduction.csv`` — the same numbers, machine-readable;
* ``DIR/figures/*.png`` — the chapter-5 figures that carry each comparison (tracking error %,
  velocity error, observation errors, estimated payload mass);
* ``DIR/runs/*.npz`` — every result, loadable with ``SimulationResult.load``.

The thesis prints neither the simulation length nor the step size; the choices are in
:data:`DURATION` and :data:`DT` and are stated in the report.
"""

from __future__ import annotations

import csv
import io
import json
import math
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from thesis_ctl.experiments import RunOutcome, RunSpec, run_many
from thesis_ctl.result import atomic_write_bytes, atomic_write_text
from thesis_ctl.thesis_tables import TABLES, Claim, PrintedRun, TableSpec

__all__ = ["DT", "DURATION", "TableResult", "reproduce"]

#: Simulated time per table (s): signals A–C have a 1 s period and D–F settle within 2 s; G–H
#: reach their final value at 1.5 s; I and J have periods 6.67 s and 2.86 s.
DURATION = {
    "II": 3.0,
    "III": 3.0,
    "IV": 3.0,
    "V": 10.0,
    "VI": 10.0,
    "VII": 10.0,
    "VIII": 10.0,
    "IX": 10.0,
}

#: Step per table (s); every run is repeated at dt/2. The sliding-observer adaptive laws of
#: Tables V–VI need a small step: with Table V's gains the observer's +K2·S′ coupling (K2 = 200)
#: is cancelled only by the sliding mode's equivalent control, which a 1 ms step does not
#: resolve (the run diverges; see tests/test_baselines.py).
DT = {
    "II": 1e-3,
    "III": 1e-3,
    "IV": 1e-3,
    "V": 2.5e-4,
    "VI": 2.5e-4,
    "VII": 1e-3,
    "VIII": 1e-3,
    "IX": 1e-3,
}

METRIC_NAMES = {
    "tracking_error_pct": "Tracking error (%)",
    "velocity_error": "Velocity error (rad/s)",
    "observation_error_pct": "Observation error, position (%)",
    "velocity_observation_error": "Velocity observation error (rad/s)",
}

#: Explanations we can give for differences between print and measurement, per table.
NOTES = {
    "II": "Why print and measurement differ: k_g is not printed (we use 1000, the law's default "
    "on this arm) and the errors scale with it; which printed gain setting belongs to which "
    "signal is not stated (we use the first for the cosine, the second for the exponential "
    "signals). `accel` adapts as its Lyapunov function requires (errata C7): with the printed "
    "K3 (≤ 0.06, against M of order 100) it is Whitcomb's law plus a tiny K3(r̈ − q̈), so its "
    "numbers are Whitcomb's within a fraction of a percent — the printed improvement cannot come "
    "from K3 this small. `accel_printed` is the printed adaptation 3.6: from θ̂(0) = 0 it never "
    "adapts (M̂ = 0 makes P = 0), from ½θ* it diverges on the cosine signals. The printed table "
    "contradicts its own claim on joint 3 of the exponential signal with θ̂(0) = 0.",
    "III": "Why print and measurement differ: the simulations' payload mass and initial estimate "
    "are not printed (we use m_p = 0.5 kg and θ̂(0) = 0); our URDF deviates from the printed M "
    "(errata A2: const(M12) −0.047, M22 +0.093, since no serial chain has const(M12) > M22); "
    "signal G's rise constant is corrected (errata D2). G's velocity jumps by 0.42 rad/s at "
    "t = 0.4 s: that jump is the joint-1 velocity error of every law, printed and measured "
    "alike, and it dominates our tracking errors. The estimated payload (figure) need not "
    "approach m_p: in this parameterization m_p is not identifiable (crosscheck: rank 4 of 5); "
    "the payload study below estimates it where it is.",
    "IV": "The bounded form as printed applies norms to matrices multiplying vectors; the "
    "implemented law is the reading consistent with A3 (adaptive bounds per joint, errata "
    "C11), so it is not the printed law. Berghuis (Table III) is the comparison.",
    "V": "The sliding-observer adaptive laws need a small step with the printed gains (at 1 ms "
    "they diverge, errata C14) and chatter at the step scale, so their maxima change with dt "
    "(step-size column). The printed position-observation errors (93–108 % of the input) mean "
    "the thesis's observer never reached its sliding patch; ours does (x̃1 ≈ 0). With the same "
    "gains the two laws differ only by r̈ feed-forward and the uncertainty bound, and their "
    "numbers come out close: the printed improvement is not reproduced.",
    "VI": "As Table V. The comparison is with Table V's Canudas [10] column.",
    "VII": "The model is known (as the text says); the observers start at the measured position "
    "and at ṙ(0), and e(0) = 0. Then e = x̃ = 0 is an invariant state of [8]'s law, which tracks "
    "exactly (rounding-level numbers), while the extended observer feeds r̈ forward on top of "
    "the model's prediction (r̈ counted twice, errata C16), so e = x̃ = 0 is not an equilibrium "
    "of it. The initial observer error behind the printed [8] column is not stated.",
    "VIII": "τ_d = 0.05 (cos 2t + cos 3t) as printed, subtracted by the control law (4.71) from "
    "an undisturbed plant (errata C17: the only reading consistent with 4.71–4.76b and A7). "
    "The comparison is with Table VII's proposed column.",
    "IX": "The settings column prints ε₀ = 0.045, K1 = diag[10, 5], K2 = diag[5, 1], σ_n = 9000 "
    "once for the table; each is applied to the laws that have that gain; ε₀ is Whitcomb's, the "
    "Berghuis group keeps λ₀ = 0.5 (errata C6). k_g is not printed (10⁴). With these weak "
    "gains (K1 = diag[10, 5] against gravity torques of order 80 N·m) the errors are set by "
    "how fast θ̂ learns gravity; `accel` equals Whitcomb (K3 not printed: 0.001) and "
    "`accel_printed` never adapts from θ̂(0) = 0; case 2's V̇ is indefinite with K2 = diag[5, "
    "1] (errata C9, C12).",
}


@dataclass
class TableResult:
    """One reproduced table: its spec and the outcomes at dt and dt/2 by run key."""

    spec: TableSpec
    duration: float
    dt: float
    coarse: dict[str, RunOutcome]
    fine: dict[str, RunOutcome]


def _spec_for(
    table: str, run: PrintedRun, duration: float, dt: float, out: Path | None, suffix: str
) -> RunSpec:
    return RunSpec(
        key=f"{table}-{run.key.replace('/', '-')}{suffix}",
        robot=run.robot,
        law=run.law,
        trajectory=run.letters,
        duration=duration,
        dt=dt,
        theta0=run.theta0,
        gains=dict(run.gains),  # Table VIII's τ_d enters through the law (4.71, errata C17)
        save=None if out is None else str(out / "runs"),
        record_every=max(1, round(1e-3 / dt)),
    )


def reproduce(
    tables: Sequence[str] = tuple(TABLES),
    *,
    out: str | Path | None = None,
    duration_scale: float = 1.0,
    workers: int | None = None,
    progress: bool = False,
    figures: bool = True,
    check_step: bool = True,
    studies: bool = False,
) -> dict[str, TableResult]:
    """Run the tables and (with ``out``) write the report, data and figures.

    Parameters
    ----------
    tables
        Table ids ("II" … "IX"); tables that a claim compares against are run too.
    out
        Output folder (None: nothing written).
    duration_scale
        Multiply every :data:`DURATION` (the test suite's smoke run uses a small value).
    workers
        Worker processes (default: all cores).
    progress
        Show a progress bar.
    figures
        Write the figures.
    check_step
        Also run every spec at dt/2.
    studies
        Also run the velocity-noise and payload studies (:mod:`thesis_ctl.studies`) and add
        them to the report.
    """
    from thesis_ctl.errors import ConfigError

    wanted = [t.upper() for t in tables]
    for t in wanted:
        if t not in TABLES:
            raise ConfigError(f"no table {t!r}; the thesis's tables are {', '.join(TABLES)}")
    needed = list(
        dict.fromkeys(
            wanted + [c.worse_table for t in wanted for c in TABLES[t].claims if c.worse_table]
        )
    )
    out_path = Path(out) if out is not None else None
    if out_path is not None:
        (out_path / "runs").mkdir(parents=True, exist_ok=True)
    specs: list[tuple[str, str, str, RunSpec]] = []
    for t in needed:
        dur = DURATION[t] * duration_scale
        for run in TABLES[t].runs:
            specs.append((t, run.key, "coarse", _spec_for(t, run, dur, DT[t], out_path, "")))
            if check_step:
                specs.append(
                    (t, run.key, "fine", _spec_for(t, run, dur, DT[t] / 2, out_path, "-half-dt"))
                )
    study_specs: tuple[list, list] = ([], [])
    study_laws: list[str] = []
    if studies:
        from thesis_ctl import studies as st
        from thesis_ctl.controllers import REGISTRY

        study_laws = [k for k in REGISTRY if k != "accel_printed"]
        save = None if out_path is None else str(out_path / "runs")
        study_specs = (
            st.noise_specs(study_laws, duration_scale=duration_scale, save=save),
            st.payload_specs(duration_scale=duration_scale, save=save),
        )
    extra = [s for *_, s in study_specs[0]] + [s for _, s in study_specs[1]]
    t0 = time.perf_counter()
    outcomes = run_many(
        [s for *_, s in specs] + extra,
        workers=workers,
        progress=progress,
        desc="thesis tables" + (" and studies" if studies else ""),
    )
    wall = time.perf_counter() - t0
    study_results = None
    if studies:
        study_results = st.collect(
            study_laws, *study_specs, outcomes[len(specs) :], duration_scale=duration_scale
        )
    outcomes = outcomes[: len(specs)]
    results: dict[str, TableResult] = {}
    for t in needed:
        results[t] = TableResult(TABLES[t], DURATION[t] * duration_scale, DT[t], {}, {})
    for (t, key, which, _), outcome in zip(specs, outcomes, strict=True):
        getattr(results[t], which)[key] = outcome
    if out_path is not None:
        _write(results, wanted, out_path, wall, workers, figures, study_results)
    return results


# ----------------------------------------------------------------------------- report
def _measured(res: TableResult, key: str, metric: str, joint: int, fine: bool = False):
    outcome = (res.fine if fine else res.coarse).get(key)
    if outcome is None or outcome.status == "error":
        return None
    vals = outcome.metrics.get(metric)
    if vals is None or joint >= len(vals):
        return None
    return float(vals[joint])


def _fmt(x: float | None, digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:.{digits}g}"


def _claim_verdicts(claim: Claim, table: TableResult, results: dict[str, TableResult]):
    other = results.get(claim.worse_table) if claim.worse_table else table
    printed_b = _printed(table.spec, claim.better, claim.metric, claim.joint)
    printed_w = _printed(other.spec, claim.worse, claim.metric, claim.joint) if other else None
    meas_b = _measured(table, claim.better, claim.metric, claim.joint)
    meas_w = _measured(other, claim.worse, claim.metric, claim.joint) if other else None

    def verdict(b, w):
        if b is None or w is None:
            return "n/a"
        return "yes" if b < w else "no"

    return (
        verdict(printed_b, printed_w),
        verdict(meas_b, meas_w),
        printed_b,
        printed_w,
        meas_b,
        meas_w,
    )


def _printed(spec: TableSpec, key: str, metric: str, joint: int):
    for run in spec.runs:
        if run.key == key:
            vals = run.printed.get(metric)
            return None if vals is None else float(vals[joint])
    return None


def _rel_diff(a, b):
    """|a − b| / max(|a|, |b|), with values below 1e-6 (rounding-level errors, e.g. an exactly
    tracking law) counted as equal."""
    if a is None or b is None:
        return None
    den = max(abs(a), abs(b), 1e-6)
    return abs(a - b) / den


def _rows(results: dict[str, TableResult], wanted):
    rows = []
    for t in wanted:
        res = results[t]
        for run in res.spec.runs:
            for metric, printed in run.printed.items():
                for j, p in enumerate(printed):
                    m = _measured(res, run.key, metric, j)
                    f = _measured(res, run.key, metric, j, fine=True)
                    oc = res.coarse.get(run.key)
                    rows.append(
                        {
                            "table": t,
                            "run": run.key,
                            "label": run.label,
                            "law": run.law,
                            "robot": run.robot,
                            "signals": run.letters,
                            "theta0": run.theta0,
                            "metric": metric,
                            "joint": j + 1,
                            "printed": p,
                            "measured": m,
                            "measured_half_dt": f,
                            "step_rel_diff": _rel_diff(m, f),
                            "status": None if oc is None else oc.status,
                            "dt": res.dt,
                            "duration": res.duration,
                        }
                    )
    return rows


def _write(results, wanted, out: Path, wall: float, workers, figures: bool, studies=None) -> None:
    from thesis_ctl import __version__

    rows = _rows(results, wanted)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["table"])
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / "reproduction.csv", buf.getvalue())
    claims_json = []
    lines = [
        "# Reproduction of the thesis's Tables II–IX",
        "",
        f"Written by `thesis-ctl reproduce` (thesis_ctl {__version__}) on "
        f"{time.strftime('%Y-%m-%d %H:%M:%S %Z')}, Python {platform.python_version()}, "
        f"{workers or 'all'} worker process(es): **{wall:.1f} s** wall time for all runs.",
        "",
        "Every number in the *measured* columns comes from a simulation run for this report; "
        "the *printed* columns are the thesis's (transcribed in `thesis_ctl/thesis_tables.py`, "
        "with line numbers). The thesis prints neither simulation length nor step size: each "
        "table states ours. Every run is repeated at half the step; the column *Δ(dt/2)* is the "
        "relative change of the measured number, so a small value shows it is converged in the "
        "step size. Integrator: fixed-step RK4 (the sliding-observer laws have sgn terms: "
        "Filippov solutions, integrated with a fixed step).",
        "",
        "Deviations of the arms from the printed models, sign fixes and interpretations are in "
        "`docs/thesis-errata.md`; each table's notes say which matter here.",
        "",
    ]
    summary = []
    for t in wanted:
        res = results[t]
        spec = res.spec
        lines += [f"## Table {t} — {spec.title} (section {spec.section})", ""]
        arms = sorted({r.robot for r in spec.runs})
        signals = ", ".join(sorted({r.letters for r in spec.runs}))
        lines.append(
            f"Arm `{', '.join(arms)}`; signals {signals}; duration {res.duration:g} s; "
            f"step dt = {res.dt:g} s (and dt/2). Printed at lines {spec.lines} of the "
            "seed text."
        )
        settings = sorted({r.setting for r in spec.runs if r.setting})
        for s in settings:
            lines.append(f"- setting: {s}")
        lines.append("")
        n_joints = max((r["joint"] for r in rows if r["table"] == t), default=0)
        head = " | ".join(f"joint {j + 1}: printed → measured" for j in range(n_joints))
        lines.append(f"| run | law | θ̂(0) | response | {head} | max Δ(dt/2) |")
        lines.append("|---|---|---|---|" + "---|" * n_joints + "---|")
        groups: dict[tuple[str, str], list[dict]] = {}
        for row in (r for r in rows if r["table"] == t):
            groups.setdefault((row["run"], row["metric"]), []).append(row)
        for (_run, metric), cells in groups.items():
            first = cells[0]
            group = f" ({first['run'].split('/')[0]})" if "/" in first["run"] else ""
            vals = " | ".join(f"{_fmt(c['printed'])} → **{_fmt(c['measured'])}**" for c in cells)
            steps = [c["step_rel_diff"] for c in cells if c["step_rel_diff"] is not None]
            lines.append(
                f"| {first['label']}{group} | `{first['law']}` | {first['theta0']} | "
                f"{METRIC_NAMES[metric]} | {vals} | {_fmt(max(steps) if steps else None, 2)} |"
            )
        problems = [(k, o) for k, o in res.coarse.items() if o.status != "ok"]
        problems += [(k + " (dt/2)", o) for k, o in res.fine.items() if o.status != "ok"]
        if problems:
            lines.append("")
            for k, o in problems:
                why = (
                    o.error.splitlines()[0]
                    if o.error
                    else f"diverged at t = {o.divergence['t']:.4g} s: {o.divergence['cause']}"
                    if o.divergence
                    else o.status
                )
                lines.append(f"- **{k}: {o.status}** — {why} (metrics up to there)")
        lines += [
            "",
            f'The table\'s text: *"{spec.text_claim}"*',
            "",
            "| claim | the print supports it | the measurement supports it |",
            "|---|---|---|",
        ]
        n_yes = n_tot = 0
        for claim in spec.claims:
            pv, mv, pb, pw, mb, mw = _claim_verdicts(claim, res, results)
            lines.append(
                f"| {claim.text} | {pv} ({_fmt(pb)} vs {_fmt(pw)}) | "
                f"{mv} ({_fmt(mb)} vs {_fmt(mw)}) |"
            )
            claims_json.append(
                {
                    "table": t,
                    "claim": claim.text,
                    "metric": claim.metric,
                    "joint": None if claim.joint is None else claim.joint + 1,
                    "printed_supports": pv,
                    "measured_supports": mv,
                    "printed": [pb, pw],
                    "measured": [mb, mw],
                }
            )
            n_tot += mv != "n/a"
            n_yes += mv == "yes"
        summary.append(
            (
                t,
                n_yes,
                n_tot,
                sum(_claim_verdicts(c, res, results)[0] == "yes" for c in spec.claims),
                len(spec.claims),
            )
        )
        steps = [
            r["step_rel_diff"] for r in rows if r["table"] == t and r["step_rel_diff"] is not None
        ]
        if steps:
            lines += [
                "",
                f"Step-size check: the largest relative change of a measured number "
                f"at dt/2 is {max(steps):.2g}"
                + (
                    " — converged."
                    if max(steps) < 0.02
                    else " — not converged in the step for every cell: chattering laws' "
                    "maxima depend on dt."
                ),
            ]
        if t in NOTES:
            lines += ["", f"Notes: {NOTES[t]}"]
        if figures:
            lines += ["", *_figures(t, res, out)]
        lines.append("")
    first_table = next(i for i, ln in enumerate(lines) if ln.startswith("## Table "))
    lines[first_table:first_table] = [*_summary_table(summary), ""]
    if studies is not None:
        from thesis_ctl.studies import report_sections

        lines += report_sections(studies, out)
    atomic_write_text(out / "reproduction.md", "\n".join(lines) + "\n")
    data = {
        "tables": wanted,
        "wall_time": wall,
        "durations": {t: results[t].duration for t in wanted},
        "dt": {t: results[t].dt for t in wanted},
        "cells": rows,
        "claims": claims_json,
        "runs": {
            o.spec.key: {
                "status": o.status,
                "error": o.error,
                "divergence": o.divergence,
                "wall_time": o.wall_time,
                "result": o.result_path,
            }
            for t in results
            for o in [*results[t].coarse.values(), *results[t].fine.values()]
        },
    }
    atomic_write_bytes(out / "reproduction.json", json.dumps(data, indent=1).encode())


def _summary_table(summary) -> list[str]:
    lines = [
        "## Summary",
        "",
        "| table | claims the print supports | claims the measurement supports |",
        "|---|---|---|",
    ]
    for t, yes, tot, pyes, ptot in summary:
        lines.append(f"| {t} | {pyes} / {ptot} | {yes} / {tot} |")
    return lines


def _figures(t: str, res: TableResult, out: Path) -> list[str]:
    from thesis_ctl.plots import overlay_figure
    from thesis_ctl.result import SimulationResult

    fig_dir = out / "figures"
    groups: dict[str, dict[str, SimulationResult]] = {}
    for run in res.spec.runs:
        oc = res.coarse.get(run.key)
        if oc is None or oc.result_path is None:
            continue
        group = run.key.rsplit("/", 1)[0] if "/" in run.key else "all"
        groups.setdefault(group, {})[f"{run.label} ({run.law})"] = SimulationResult.load(
            oc.result_path
        )
    lines = []
    for group, runs in groups.items():
        tag = f"table{t}" + ("" if group == "all" else "-" + group.replace("/", "-"))
        quantities = ["e_pct", "ed"]
        if any(r.has_state("x2_hat") for r in runs.values()):
            quantities.append("x2_tilde")
        for qty in quantities:
            path = fig_dir / f"{tag}-{qty}.png"
            try:
                overlay_figure(runs, path, quantity=qty)
            except ValueError:
                continue
            lines.append(f"![{tag} {qty}](figures/{path.name})")
        if t == "III":
            path = fig_dir / f"{tag}-payload.png"
            _payload_figure(runs, path)
            lines.append(f"![{tag} estimated payload](figures/{path.name})")
    return lines


def _payload_figure(runs, path: Path) -> None:
    """The estimated payload mass m̂_p of each law (Figs. 5.62–5.65): the θ̂ entry named mp."""
    from thesis_ctl.plots import _plt, _save

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 3.0))
    truth = None
    for label, res in runs.items():
        if not res.has_state("theta_hat"):
            continue
        a, b = res.state_slices["theta_hat"]
        names = res.state_labels[a:b]
        idx = [i for i, nm in enumerate(names) if nm.endswith("[mp]")]
        if not idx:
            continue
        ax.plot(res.t, res.state("theta_hat")[:, idx[0]], lw=1.0, label=label)
        star = res.theta_star
        if star is not None:
            truth = float(star[idx[0]])
    if truth is not None:
        ax.axhline(truth, color="k", ls="--", lw=0.8, label="m_p (true)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("m̂_p (kg)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Estimated payload mass (cf. Figs. 5.62–5.65)", fontsize=10)
    _save(fig, path)


def smoke_specs(table: str) -> list[RunSpec]:
    """The runs of one table, short (used by the test suite)."""
    return [
        replace(_spec_for(table, r, 0.05, DT[table], None, ""), record_every=1)
        for r in TABLES[table].runs
    ]


def describe_tables() -> list[tuple[str, str, int]]:
    """(id, title, number of runs) of every table."""
    return [(t, s.title, len(s.runs)) for t, s in TABLES.items()]
