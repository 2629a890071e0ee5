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
:data:`DURATION` and :data:`DT` and are stated in the report. The printed cells appear with the
digits the thesis prints (strings transcribed in :mod:`thesis_ctl.thesis_tables`).

With ``--bands`` (``bands=True``) every combination of each table's unprinted or ambiguous
settings (:data:`thesis_ctl.thesis_tables.UNPRINTED`: k_g, the reading of "ε₀ = 0.045", K3,
λ₀₁, payload mass, θ̂(0), which printed setting goes with which signal, …) is run too; each
cell then reports the band [min, max] over those readings, whether the printed number lies in
it and the closest reading (fitted, not printed), and each claim whether some reading supports
it. The main columns stay at the default reading.

A run that does not finish cleanly is either an expected divergence
(:data:`EXPECTED_DIVERGENCES`: the printed law diverges, documented in the errata) or a
failure; ``thesis-ctl reproduce`` exits 3 only for failures (:func:`run_problems`).
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TextIO

from thesis_ctl.experiments import RunOutcome, RunSpec, run_many
from thesis_ctl.result import atomic_write_bytes, atomic_write_text
from thesis_ctl.thesis_tables import (
    DT,
    DURATION,
    EXPECTED_DIVERGENCES,
    METRIC_NAMES,
    NOT_VARIED,
    NOTES,
    TABLES,
    UNPRINTED,
    Claim,
    PrintedRun,
    TableSpec,
    Unprinted,
    value,
)

__all__ = [
    "DT",
    "DURATION",
    "EXPECTED_DIVERGENCES",
    "TableResult",
    "band_settings",
    "band_spec",
    "reproduce",
    "run_problems",
]

#: A reading of a run's unprinted settings: ((setting name, grid label), ...) in the order of
#: :func:`band_settings`.
Reading = tuple[tuple[str, str], ...]


@dataclass
class TableResult:
    """One reproduced table: its spec, the outcomes at dt and dt/2 by run key, and (with
    ``bands``) the outcome of every reading of its unprinted settings by run key."""

    spec: TableSpec
    duration: float
    dt: float
    coarse: dict[str, RunOutcome]
    fine: dict[str, RunOutcome]
    bands: dict[str, dict[Reading, RunOutcome]] = field(default_factory=dict)


def band_settings(table: str, run: PrintedRun) -> list[Unprinted]:
    """The unprinted settings of ``table`` that apply to ``run`` (:data:`UNPRINTED`)."""
    return [u for u in UNPRINTED.get(table, ()) if u.applies(run.law)]


def _readings(table: str, run: PrintedRun) -> list[Reading]:
    """Every combination of the grids of the settings that apply to ``run``."""
    settings = band_settings(table, run)
    grids = [[(u.name, label) for label, _ in u.grid] for u in settings]
    return [tuple(c) for c in itertools.product(*grids)]


def _is_default(table: str, run: PrintedRun, reading: Reading) -> bool:
    defaults = {u.name: u.default for u in band_settings(table, run)}
    return all(defaults[name] == label for name, label in reading)


def _apply(spec: RunSpec, law: str, setting: Unprinted, val: Any) -> RunSpec:
    from thesis_ctl.controllers import get

    if setting.target == "theta0":
        return replace(spec, theta0=val)
    if setting.target == "payload":
        return replace(spec, payload=(float(val), "payload"))
    if setting.target == "gains_by_signal":
        val = val[spec.trajectory]
    if setting.target in ("gains", "gains_by_signal"):
        known = get(law).gain_specs
        return replace(spec, gains={**spec.gains, **{k: v for k, v in val.items() if k in known}})
    raise ValueError(f"unknown target {setting.target!r} of setting {setting.name!r}")


def band_spec(
    table: str, run_key: str, reading: dict[str, str], duration_scale: float = 1.0
) -> RunSpec:
    """The run ``run_key`` of ``table`` under ``reading`` ({setting name: grid label}; settings
    not named keep the default reading), at the table's step, not saved."""
    run = next(r for r in TABLES[table].runs if r.key == run_key)
    spec = _spec_for(table, run, DURATION[table] * duration_scale, DT[table], None, "")
    tag = []
    for u in band_settings(table, run):
        labels = [label for label, _ in u.grid]
        label = reading.get(u.name, u.default)
        tag.append(str(labels.index(label)))
        val = dict(u.grid)[label]
        if val is not None:
            spec = _apply(spec, run.law, u, val)
    return replace(spec, key=spec.key + "-band-" + "-".join(tag))


def run_problems(results: dict[str, TableResult]) -> tuple[list[dict], list[dict]]:
    """(expected, failures): every run of the tables that did not finish cleanly, split into
    the divergences :data:`EXPECTED_DIVERGENCES` documents and everything else. A reading of
    the bands that diverges is not a failure (it is left out of the band); one that errors is.
    """
    expected: list[dict] = []
    failures: list[dict] = []
    for t, res in results.items():
        for step, outcomes in (("dt", res.coarse), ("dt/2", res.fine)):
            for key, o in outcomes.items():
                if o.status == "ok":
                    continue
                why = EXPECTED_DIVERGENCES.get((t, key)) if o.status == "diverged" else None
                item = _problem(t, key, step, o, why)
                (expected if why else failures).append(item)
        for key, readings in res.bands.items():
            for reading, o in readings.items():
                if o.status == "error":
                    failures.append(_problem(t, key, _reading_text(reading), o, None))
    return expected, failures


def _problem(t: str, key: str, step: str, o: RunOutcome, why: str | None) -> dict:
    div = o.divergence or {}
    return {
        "table": t,
        "run": key,
        "law": o.spec.law,
        "step": step,
        "status": o.status,
        "t": div.get("t"),
        "cause": (o.error or "").splitlines()[0] if o.error else div.get("cause", o.status),
        "expected": why,
    }


def _cell(text: str) -> str:
    """``text`` safe inside a Markdown table cell (causes may contain "|q|")."""
    return text.replace("|", "\\|")


def _reading_text(reading: Reading) -> str:
    return "; ".join(f"{name} = {label}" for name, label in reading)


def _progress_printer(total: int, stream: TextIO) -> Callable[[RunOutcome], None]:
    """A callback for ``run_many``: "reproduce: 37/110 runs, 45 s elapsed" on one line."""
    t0 = time.perf_counter()
    done = [0]

    def tick(_outcome: RunOutcome) -> None:
        done[0] += 1
        stream.write(
            f"\rreproduce: {done[0]}/{total} runs, {time.perf_counter() - t0:.0f} s elapsed"
        )
        if done[0] == total:
            stream.write("\n")
        stream.flush()

    return tick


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
    bands: bool = False,
    sampled: bool | None = None,
    sampled_laws: Sequence[str] | None = None,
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
        Show progress (runs done / total, elapsed time) on stderr.
    figures
        Write the figures.
    check_step
        Also run every spec at dt/2.
    studies
        Also run the velocity-noise and payload studies (:mod:`thesis_ctl.studies`) and add
        them to the report.
    sampled
        Also run the sampled-data study (:mod:`thesis_ctl.sampled_study`: every law on
        thesis_2dof_vertical, IJ, continuously and at 5, 2, 1 kHz and 500 Hz, for
        :data:`~thesis_ctl.sampled_study.REPORT_DURATION` × ``duration_scale`` s) and add its
        section (default: as ``studies``). Its divergences at the sampled rates are the
        study's findings, not failures.
    sampled_laws
        The laws of that study (default: every registered law).
    bands
        Also run every reading of each table's unprinted settings (:data:`UNPRINTED`) and
        report, per cell, the band [min, max] over them, whether the printed number lies in
        it and the closest reading; and per claim whether some reading supports it.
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

        study_laws = [k for k in REGISTRY if k not in ("accel_printed", "bounded_printed")]
        save = None if out_path is None else str(out_path / "runs")
        study_specs = (
            st.noise_specs(study_laws, duration_scale=duration_scale, save=save),
            st.payload_specs(duration_scale=duration_scale, save=save),
        )
    sampled_specs: list[RunSpec] = []
    if sampled if sampled is not None else studies:
        from thesis_ctl import sampled_study as ss
        from thesis_ctl.controllers import available

        sampled_specs = ss.study_specs(
            ss.base_specs(
                list(available()) if sampled_laws is None else list(sampled_laws),
                duration=ss.REPORT_DURATION * duration_scale,
                save=None if out_path is None else str(out_path / "runs"),
                prefix="sampled-",
            )
        )
    band_specs: list[tuple[str, str, Reading, RunSpec]] = []
    if bands:
        for t in needed:
            for run in TABLES[t].runs:
                for reading in _readings(t, run):
                    if not _is_default(t, run, reading):
                        spec = band_spec(t, run.key, dict(reading), duration_scale)
                        band_specs.append((t, run.key, reading, spec))
    extra = [s for *_, s in study_specs[0]] + [s for _, s in study_specs[1]]
    all_specs = [s for *_, s in specs] + [s for *_, s in band_specs] + extra + sampled_specs
    t0 = time.perf_counter()
    outcomes = run_many(
        all_specs,
        workers=workers,
        progress=_progress_printer(len(all_specs), sys.stderr) if progress else False,
        desc="thesis tables" + (" and studies" if studies or sampled_specs else ""),
    )
    wall = time.perf_counter() - t0
    band_outcomes = outcomes[len(specs) : len(specs) + len(band_specs)]
    n_sampled = len(sampled_specs)
    sampled_rows = None
    if sampled_specs:
        sampled_rows = ss.study_rows(sampled_specs, outcomes[len(outcomes) - n_sampled :])
        for o in outcomes[len(outcomes) - n_sampled :]:
            o.result = None  # the rows have what they need; free the signals
    study_results = None
    if studies:
        study_results = st.collect(
            study_laws,
            *study_specs,
            outcomes[len(specs) + len(band_specs) : len(outcomes) - n_sampled],
            duration_scale=duration_scale,
        )
    outcomes = outcomes[: len(specs)]
    results: dict[str, TableResult] = {}
    for t in needed:
        results[t] = TableResult(TABLES[t], DURATION[t] * duration_scale, DT[t], {}, {})
    for (t, key, which, _), outcome in zip(specs, outcomes, strict=True):
        getattr(results[t], which)[key] = outcome
    if bands:
        for t in needed:
            for run in TABLES[t].runs:
                default = next(r for r in _readings(t, run) if _is_default(t, run, r))
                results[t].bands[run.key] = {default: results[t].coarse[run.key]}
        for (t, key, reading, _), outcome in zip(band_specs, band_outcomes, strict=True):
            results[t].bands[key][reading] = outcome
    if out_path is not None:
        _write(results, wanted, out_path, wall, workers, figures, study_results, sampled_rows)
    return results


# ----------------------------------------------------------------------------- report
def _measured(res: TableResult, key: str, metric: str, joint: int | None, fine: bool = False):
    outcome = (res.fine if fine else res.coarse).get(key)
    if joint is None or outcome is None or outcome.status == "error":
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


def _printed_str(spec: TableSpec, key: str, metric: str, joint: int | None) -> str | None:
    """The printed string of a cell, as the thesis prints it (None if not printed)."""
    if joint is None:
        return None
    for run in spec.runs:
        if run.key == key:
            vals = run.printed.get(metric)
            return None if vals is None else vals[joint]
    return None


def _printed(spec: TableSpec, key: str, metric: str, joint: int | None) -> float | None:
    s = _printed_str(spec, key, metric, joint)
    return None if s is None else value(s)


def _rel_diff(a, b):
    """|a − b| / max(|a|, |b|), with values below 1e-6 (rounding-level errors, e.g. an exactly
    tracking law) counted as equal."""
    if a is None or b is None:
        return None
    den = max(abs(a), abs(b), 1e-6)
    return abs(a - b) / den


def _cell_band(res: TableResult, key: str, metric: str, joint: int, printed: float) -> dict:
    """Band of one cell over the readings of its run: min, max, whether the printed value is
    inside, the closest reading (fitted, not printed) and its number."""
    readings = res.bands.get(key)
    if not readings:
        return {}
    vals: list[tuple[float, Reading]] = []
    excluded = 0
    for reading, o in readings.items():
        m = o.metrics.get(metric) if o.status == "ok" else None
        if m is None or joint >= len(m) or not math.isfinite(float(m[joint])):
            excluded += 1
            continue
        vals.append((float(m[joint]), reading))
    if not vals:
        return {"band_readings": 0, "band_excluded": excluded}
    lo = min(v for v, _ in vals)
    hi = max(v for v, _ in vals)
    best, reading = min(vals, key=lambda x: abs(x[0] - printed))
    return {
        "band_min": lo,
        "band_max": hi,
        "printed_in_band": bool(lo <= printed <= hi),
        "closest_reading": dict(reading),
        "closest_value": best,
        "band_readings": len(vals),
        "band_excluded": excluded,
    }


def _claim_some_reading(claim: Claim, table: TableResult, results: dict[str, TableResult]):
    """Whether some reading of the unprinted settings (of both tables, one value per setting
    name) gives better < worse: ("yes" / "no" / "n/a", the first reading that does)."""
    other = results.get(claim.worse_table) if claim.worse_table else table
    if other is None or claim.joint is None or not table.bands or not other.bands:
        return "n/a", None
    run_b = next(r for r in table.spec.runs if r.key == claim.better)
    run_w = next(r for r in other.spec.runs if r.key == claim.worse)
    set_b = band_settings(table.spec.id, run_b)
    set_w = band_settings(other.spec.id, run_w)
    grids: dict[str, list[str]] = {}
    for u in set_b + set_w:
        grids.setdefault(u.name, [label for label, _ in u.grid])
    names = list(grids)
    seen = False
    for labels in itertools.product(*grids.values()):
        reading = dict(zip(names, labels, strict=True))
        ob = table.bands[run_b.key].get(tuple((u.name, reading[u.name]) for u in set_b))
        ow = other.bands[run_w.key].get(tuple((u.name, reading[u.name]) for u in set_w))
        if ob is None or ow is None or ob.status != "ok" or ow.status != "ok":
            continue
        mb, mw = ob.metrics.get(claim.metric), ow.metrics.get(claim.metric)
        if mb is None or mw is None:
            continue
        seen = True
        if float(mb[claim.joint]) < float(mw[claim.joint]):
            return "yes", reading
    return ("no" if seen else "n/a"), None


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
                            **_cell_band(res, run.key, metric, j, value(p)),
                        }
                    )
    return rows


def _write(
    results, wanted, out: Path, wall: float, workers, figures: bool, studies=None, sampled=None
) -> None:
    from thesis_ctl import __version__

    rows = _rows(results, wanted)
    banded = any(results[t].bands for t in wanted)
    fields = list(dict.fromkeys(k for r in rows for k in r)) or ["table"]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=fields, restval="")
    writer.writeheader()
    for r in rows:
        flat = dict(r)
        if isinstance(flat.get("closest_reading"), dict):
            flat["closest_reading"] = "; ".join(
                f"{k} = {v}" for k, v in flat["closest_reading"].items()
            )
        writer.writerow(flat)
    atomic_write_text(out / "reproduction.csv", buf.getvalue())
    expected, failures = run_problems({t: results[t] for t in results})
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
            vals = " | ".join(f"{c['printed']} → **{_fmt(c['measured'])}**" for c in cells)
            steps = [c["step_rel_diff"] for c in cells if c["step_rel_diff"] is not None]
            lines.append(
                f"| {first['label']}{group} | `{first['law']}` | {first['theta0']} | "
                f"{METRIC_NAMES[metric]} | {vals} | {_fmt(max(steps) if steps else None, 2)} |"
            )
        problems = [
            p for p in expected + failures if p["table"] == t and p["step"] in ("dt", "dt/2")
        ]
        if problems:
            lines.append("")
            for p in problems:
                at = f" at t = {p['t']:.4g} s" if p["t"] is not None else ""
                tag = f"expected: {p['expected']}" if p["expected"] else "**not expected**"
                lines.append(
                    f"- `{p['run']}` (step {p['step']}): {p['status']}{at}: {p['cause']} "
                    f"(metrics up to there) — {tag}"
                )
        lines += [
            "",
            f'The table\'s text: *"{spec.text_claim}"*',
            "",
            "| claim | the print supports it | the measurement supports it |"
            + (" some reading supports it |" if banded else ""),
            "|---|---|---|" + ("---|" if banded else ""),
        ]
        n_yes = n_tot = n_some = 0
        for claim in spec.claims:
            pv, mv, _pb, _pw, mb, mw = _claim_verdicts(claim, res, results)
            other = TABLES[claim.worse_table] if claim.worse_table else spec
            sb = _printed_str(spec, claim.better, claim.metric, claim.joint) or "—"
            sw = _printed_str(other, claim.worse, claim.metric, claim.joint) or "—"
            some, reading = _claim_some_reading(claim, res, results) if banded else ("n/a", None)
            n_some += some == "yes"
            extra = ""
            if banded:
                extra = (
                    f" {some}"
                    + (f" ({_reading_text(tuple(reading.items()))})" if reading else "")
                    + " |"
                )
            lines.append(
                f"| {claim.text} | {pv} ({sb} vs {sw}) | {mv} ({_fmt(mb)} vs {_fmt(mw)}) |{extra}"
            )
            claims_json.append(
                {
                    "table": t,
                    "claim": claim.text,
                    "metric": claim.metric,
                    "joint": None if claim.joint is None else claim.joint + 1,
                    "printed_supports": pv,
                    "measured_supports": mv,
                    "printed": [sb, sw],
                    "measured": [mb, mw],
                    "some_reading_supports": some if banded else None,
                    "supporting_reading": reading,
                }
            )
            n_tot += mv != "n/a"
            n_yes += mv == "yes"
        # the thesis's cells: the literal variants (`*_printed`) repeat the printed numbers
        cells_t = [r for r in rows if r["table"] == t and not r["law"].endswith("_printed")]
        summary.append(
            (
                t,
                n_yes,
                n_tot,
                sum(_claim_verdicts(c, res, results)[0] == "yes" for c in spec.claims),
                len(spec.claims),
                n_some if banded else None,
                sum(bool(r.get("printed_in_band")) for r in cells_t) if banded else None,
                len(cells_t),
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
        if banded:
            lines += ["", *_band_section(t, res, [r for r in rows if r["table"] == t])]
        if t in NOTES:
            lines += ["", f"Notes: {NOTES[t]}"]
        if figures:
            lines += ["", *_figures(t, res, out)]
        lines.append("")
    first_table = next(i for i, ln in enumerate(lines) if ln.startswith("## Table "))
    lines[first_table:first_table] = [
        *_summary_table(summary, banded),
        "",
        *_problems_section(expected, failures),
    ]
    if studies is not None:
        from thesis_ctl.studies import report_sections

        lines += report_sections(studies, out)
    if sampled is not None:
        from thesis_ctl.sampled_study import report_section

        lines += report_section(sampled, out)
    atomic_write_text(out / "reproduction.md", "\n".join(lines) + "\n")
    data = {
        "tables": wanted,
        "wall_time": wall,
        "durations": {t: results[t].duration for t in wanted},
        "dt": {t: results[t].dt for t in wanted},
        "cells": rows,
        "claims": claims_json,
        "grids": {
            t: [
                {
                    "name": u.name,
                    "reason": u.reason,
                    "grid": [label for label, _ in u.grid],
                    "default": u.default,
                    "laws": list(u.laws),
                }
                for u in UNPRINTED.get(t, ())
            ]
            for t in wanted
        }
        if banded
        else None,
        "not_varied": NOT_VARIED if banded else None,
        "expected_divergences": expected,
        "failures": failures,
        "sampled_study": sampled,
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


def _summary_table(summary, banded: bool) -> list[str]:
    head = "| table | claims the print supports | claims the measurement supports |"
    rule = "|---|---|---|"
    if banded:
        head += " claims that hold for some reading | cells whose printed value lies in the band |"
        rule += "---|---|"
    lines = ["## Summary", "", head, rule]
    tot_row = [0] * 7
    for t, yes, tot, pyes, ptot, some, inband, ncells in summary:
        row = f"| {t} | {pyes} / {ptot} | {yes} / {tot} |"
        if banded:
            row += f" {some} / {ptot} | {inband} / {ncells} |"
        lines.append(row)
        for i, x in enumerate((pyes, ptot, yes, tot, some or 0, inband or 0, ncells)):
            tot_row[i] += x
    pyes, ptot, yes, tot, some, inband, ncells = tot_row
    row = f"| all | {pyes} / {ptot} | {yes} / {tot} |"
    if banded:
        row += f" {some} / {ptot} | {inband} / {ncells} |"
    lines.append(row)
    lines += [
        "",
        "*Measurement*: the default reading (printed values wherever the thesis prints one; "
        "our choices, stated per table, elsewhere)."
        + (
            " Cells are the thesis's printed cells (the `*_printed` literal variants, which "
            "repeat the printed numbers, are not counted)."
            " *Some reading*: at least one combination of the table's unprinted settings "
            "(grids below each table) supports the claim. *Band*: [min, max] of the measured "
            "number over those combinations."
            if banded
            else " Run with `--bands` for the bands over the unprinted settings."
        ),
    ]
    return lines


def _problems_section(expected: list[dict], failures: list[dict]) -> list[str]:
    """Runs that did not finish cleanly: expected divergences (documented) and failures."""
    if not expected and not failures:
        return []
    lines = [
        "## Runs that did not finish cleanly",
        "",
        f"{len(expected)} expected divergence(s) (the printed text diverges; documented) and "
        f"{len(failures)} failure(s).",
        "",
        "| table | run | step / reading | status | at t (s) | cause | expected? |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in expected + failures:
        at = f"{p['t']:.4g}" if p["t"] is not None else "—"
        lines.append(
            f"| {p['table']} | `{p['run']}` | {_cell(p['step'])} | {p['status']} | {at} | "
            f"{_cell(p['cause'])} | {('yes: ' + p['expected']) if p['expected'] else '**no**'} |"
        )
    lines.append("")
    return lines


def _band_section(t: str, res: TableResult, rows: list[dict]) -> list[str]:
    """The table's unprinted settings with their grids, and each cell's band."""
    settings = UNPRINTED.get(t, ())
    lines = [f"**Bands over the unprinted settings of Table {t}.**", ""]
    if not settings:
        lines.append("No unprinted setting of this table is varied (see the list below).")
    for u in settings:
        grid = ", ".join(label for label, _ in u.grid)
        laws = ", ".join(f"`{law}`" for law in u.laws)
        lines.append(f"- *{u.name}* ∈ {{{grid}}} for {laws}: {u.reason}")
    lines.append("")
    if settings:
        lines += [
            "| run | response | joint | printed | default reading | band [min, max] | "
            "printed in band | closest reading (fitted, not printed) → its value |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            if "band_min" not in r:
                continue
            inside = "yes" if r["printed_in_band"] else "no"
            reading = _reading_text(tuple(r["closest_reading"].items())) or "—"
            lines.append(
                f"| {r['run']} | {METRIC_NAMES[r['metric']]} | {r['joint']} | {r['printed']} | "
                f"{_fmt(r['measured'])} | [{_fmt(r['band_min'])}, {_fmt(r['band_max'])}] | "
                f"{inside} | {reading} → {_fmt(r['closest_value'])} |"
            )
        excluded = sum(
            1 for readings in res.bands.values() for o in readings.values() if o.status != "ok"
        )
        if excluded:
            lines += [
                "",
                f"{excluded} reading(s) did not finish cleanly and are left out of the bands.",
            ]
    return lines


def _figures(t: str, res: TableResult, out: Path) -> list[str]:
    from thesis_ctl.plots import comparison_figure
    from thesis_ctl.result import SimulationResult

    fig_dir = out / "figures"
    groups: dict[str, dict[str, SimulationResult]] = {}
    literal = {f"{r.label} ({r.law})" for r in res.spec.runs if r.law.endswith("_printed")}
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
                comparison_figure(
                    runs,
                    path,
                    quantity=qty,
                    separate=[k for k in runs if k in literal],
                    separate_title="printed variants (own scale)",
                )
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
