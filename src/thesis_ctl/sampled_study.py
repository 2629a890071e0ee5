"""The thesis's laws under sampling: every law on one arm at a few control rates.

:func:`sampled_study` runs each law continuously and sampled at each rate (``control_period`` of
:func:`thesis_ctl.simulate`, through the one run pipeline), and reports per run: the tracking
error (max over joints of the RMS of e = q − r, and the thesis's % metric), the observation
error of observer laws (max over joints of the RMS of x̃₁ = x̂₁ − q), the chattering
(max over joints of RMS_k |τ_{k+1} − τ_k| / Ts over the samples; in continuous mode over the
recorded steps, Ts := dt) and the divergence (time and cause). :func:`write_report` writes
``sampled-study.md`` (one table) and ``sampled-study.png``.

The same runs and rows serve three callers: the script
(``python scripts/sampled_study.py --out DIR [--duration S] [--rates 5000,2000,...]``), the
section of the reproduction report (``thesis-ctl reproduce``, :func:`report_section`, at
:data:`REPORT_DURATION`) and ``thesis-ctl compare --sampling-study HZ,HZ,...``
(:func:`study_specs` around compare's own specs, :func:`study_rows`, :func:`table_lines`).

A divergence at a sampled rate is the study's finding, not a failure; a continuous run that
diverges, or any run that raises, is not expected (:func:`unexpected`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from thesis_ctl.experiments import RunOutcome, RunSpec

__all__ = [
    "RATES",
    "REPORT_DURATION",
    "base_specs",
    "chattering",
    "report_section",
    "sampled_study",
    "study_rows",
    "study_specs",
    "table_lines",
    "unexpected",
    "write_figure",
    "write_report",
]

RATES = (5000.0, 2000.0, 1000.0, 500.0)
#: Simulated time of the reproduction report's section (s; the script's default is 2 s). Every
#: divergence at 2 kHz and below, measured at 2 s, happens before 0.5 s (the latest at
#: 0.4635 s); the two later ones — the Slotine–Li laws at 5 kHz (≈ 1.75 s) and bounded_printed
#: at 500 Hz (1.55 s) — are outside this window (docs/sampled-data.md).
REPORT_DURATION = 0.5


def chattering(tau: np.ndarray, t: np.ndarray, period: float) -> float:
    """max_i RMS_k |τ_i(t_{k+1}) − τ_i(t_k)| / Ts over the sample instants t_k = k·Ts in ``t``
    (rows of ``tau`` recorded at the times ``t``; nan with fewer than two samples)."""
    k = np.round(t / period)
    on = np.abs(t - k * period) <= 1e-9 * period
    taus = tau[on]
    if len(taus) < 2:
        return math.nan
    d = np.diff(taus, axis=0) / period
    return float(np.sqrt(np.mean(d * d, axis=0)).max())


def rate_label(rate: float | None) -> str:
    """``continuous`` or ``5000Hz`` (the key suffix of a study run)."""
    return "continuous" if rate is None else f"{rate:g}Hz"


def base_specs(
    laws: Sequence[str],
    *,
    robot: str = "thesis_2dof_vertical",
    trajectory: str | None = "IJ",
    duration: float = 2.0,
    save: str | None = None,
    prefix: str = "",
) -> list[RunSpec]:
    """One continuous spec per law (θ̂(0) = 0, the law's defaults and step, every step
    recorded), keyed ``PREFIX + law``."""
    return [
        RunSpec(
            key=f"{prefix}{law}",
            robot=robot,
            law=law,
            trajectory=trajectory,
            duration=duration,
            dt=None,
            record_every=1,
            save=save,
        )
        for law in laws
    ]


def study_specs(base: Sequence[RunSpec], rates: Sequence[float] = RATES) -> list[RunSpec]:
    """For each spec of ``base``: itself, continuous (key ``KEY@continuous``), then one per
    rate with ``options["control_period"] = 1/rate`` (key ``KEY@RATEHz``); every step recorded
    and the result kept (the rows read τ and x̃₁ from it)."""
    specs = []
    for spec in base:
        opts = {k: v for k, v in spec.options.items() if k != "control_period"}
        for rate in (None, *rates):
            options = opts if rate is None else {**opts, "control_period": 1.0 / float(rate)}
            specs.append(
                replace(
                    spec,
                    key=f"{spec.key}@{rate_label(rate)}",
                    record_every=1,
                    keep_result=True,
                    options=options,
                )
            )
    return specs


def study_rows(specs: Sequence[RunSpec], outcomes: Sequence[RunOutcome]) -> list[dict[str, Any]]:
    """One row per run of :func:`study_specs` (see the module docstring): law, rate (None =
    continuous), duration, dt, status, diverged_at, cause, error, rms_e, e_pct, rms_x1_tilde,
    chattering (plain JSON values)."""
    rows = []
    for spec, out in zip(specs, outcomes, strict=True):
        Ts = spec.options.get("control_period")
        row: dict[str, Any] = {
            "law": spec.law,
            "rate": None if Ts is None else 1.0 / Ts,
            "duration": spec.duration,
            "dt": out.dt,
            "status": out.status,
            "diverged_at": None if out.divergence is None else float(out.divergence["t"]),
            "cause": "" if out.divergence is None else str(out.divergence["cause"]),
            "error": out.error or "",
        }
        res = out.load_result()
        if res is not None and len(res.t) > 1:
            e = res.q - res.r
            row["rms_e"] = float(np.sqrt(np.mean(e * e, axis=0)).max())
            row["e_pct"] = float(max(out.metrics.get("tracking_error_pct") or [math.nan]))
            x1t = res.x1_tilde
            row["rms_x1_tilde"] = (
                None if x1t is None else float(np.sqrt(np.mean(x1t * x1t, axis=0)).max())
            )
            period = float(Ts if Ts is not None else res.meta["dt"])
            row["chattering"] = chattering(res.tau, res.t, period)
        rows.append(row)
    return rows


def unexpected(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows that are not findings of the study: a run that raised, or a continuous
    (unsampled) run that diverged. A divergence at a sampled rate is a finding."""
    return [
        r
        for r in rows
        if r["status"] == "error" or (r["rate"] is None and r["status"] == "diverged")
    ]


def sampled_study(
    laws: Sequence[str] | None = None,
    *,
    robot: str = "thesis_2dof_vertical",
    trajectory: str | None = "IJ",
    rates: Sequence[float] = RATES,
    duration: float = 2.0,
    workers: int | None = 1,
) -> list[dict[str, Any]]:
    """One row per (law, rate), rate None = continuous; see the module docstring.

    The plant step is each law's own step, or the largest one below it that divides Ts.
    """
    from thesis_ctl.controllers import available
    from thesis_ctl.experiments import run_many

    laws = list(available()) if laws is None else list(laws)
    specs = study_specs(
        base_specs(laws, robot=robot, trajectory=trajectory, duration=duration), rates
    )
    return study_rows(specs, run_many(specs, workers=workers))


def _fmt(x: Any, spec: str = ".3g") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return format(x, spec)


def _divergence_cell(r: dict[str, Any]) -> str:
    if r["diverged_at"] is not None:
        div = f"at {r['diverged_at']:.4g} s: {r['cause']}"
        if r["rate"] is None:
            div = "**not expected** (continuous): " + div
    elif r["status"] == "error":
        div = f"**error**: {r['error'].splitlines()[0]}"
    else:
        div = "no"
    return div.replace("|", "\\|")  # the causes write |q̇| (a table cell)


def table_lines(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The study's Markdown table, one line per row (— = continuous / not applicable)."""
    lines = [
        "| law | rate (Hz) | dt (s) | RMS e (rad) | e (%) | RMS x̃₁ (rad) | chattering (N·m/s) "
        "| diverged |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['law']} | {_fmt(r['rate'], 'g')} | {_fmt(r['dt'], '.4g')} "
            f"| {_fmt(r.get('rms_e'))} | {_fmt(r.get('e_pct'))} | {_fmt(r.get('rms_x1_tilde'))} "
            f"| {_fmt(r.get('chattering'))} | {_divergence_cell(r)} |"
        )
    return lines


COLUMNS = (
    "Sampled-data control (law at t_k = k·Ts, τ held, z by forward Euler; see "
    "docs/sampled-data.md). Columns: the rate (— = continuous evaluation), the plant step, "
    "max-joint RMS tracking error and the thesis's % metric, max-joint RMS of the "
    "observation error x̃₁ (observer laws), chattering = max-joint RMS of Δτ/Ts over the "
    "samples (N·m/s; continuous: over the steps), and the divergence (metrics up to it)."
)


def write_figure(rows: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """RMS tracking error and chattering against the rate, one line per law (x: diverged)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    laws = list(dict.fromkeys(r["law"] for r in rows))
    rates = sorted({r["rate"] for r in rows if r["rate"] is not None}, reverse=True)
    labels = ["cont."] + [f"{x:g}" for x in rates]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
    for law in laws:
        by = {r["rate"]: r for r in rows if r["law"] == law}
        xs = list(range(len(labels)))
        for ax, key in zip(axes, ("rms_e", "chattering"), strict=True):
            ys = [by.get(k, {}).get(key) for k in [None, *rates]]
            ys = [math.nan if y is None else y for y in ys]
            (line,) = ax.semilogy(xs, ys, marker="o", label=law)
            for x, k in zip(xs, [None, *rates], strict=True):
                rr = by.get(k)
                if rr is not None and rr["diverged_at"] is not None:
                    y = rr.get(key)
                    if y is not None and math.isfinite(y) and y > 0:
                        ax.plot([x], [y], "x", color=line.get_color(), ms=10, mew=2)
    for ax, title in zip(
        axes, ("max-joint RMS tracking error (rad)", "chattering: RMS Δτ/Ts (N·m/s)"), strict=True
    ):
        ax.set_xticks(range(len(labels)), labels)
        ax.set_xlabel("control rate (Hz)")
        ax.set_title(title + "; x = diverged (up to then)")
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=7, ncol=2)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_report(
    rows: Sequence[dict[str, Any]], out_dir: str | Path, *, command: str = ""
) -> tuple[Path, Path]:
    """Write ``sampled-study.md`` (the table) and ``sampled-study.png``; return both paths."""
    from thesis_ctl.result import atomic_write_text

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# The thesis's laws under sampling", "", COLUMNS, ""]
    if command:
        lines += [f"Measured with `{command}`.", ""]
    lines += table_lines(rows)
    md = out / "sampled-study.md"
    atomic_write_text(md, "\n".join(lines) + "\n")
    return md, write_figure(rows, out / "sampled-study.png")


def report_section(
    rows: Sequence[dict[str, Any]],
    out: Path,
    *,
    robot: str = "thesis_2dof_vertical",
    trajectory: str = "IJ",
) -> list[str]:
    """The reproduction report's section (Markdown lines; the figure goes to
    ``out/figures/study-sampled.png``)."""
    laws = list(dict.fromkeys(r["law"] for r in rows))
    duration = max((r["duration"] for r in rows), default=REPORT_DURATION)
    rates = sorted({r["rate"] for r in rows if r["rate"] is not None}, reverse=True)
    sampled = [r for r in rows if r["rate"] is not None]
    div = [r for r in sampled if r["status"] == "diverged"]
    bad = unexpected(rows)
    survive = [
        law
        for law in laws
        if all(r["status"] == "ok" for r in rows if r["law"] == law and r["rate"] is not None)
    ]
    rate_list = ", ".join(f"{x:g}" for x in rates)
    rate_arg = ",".join(f"{x:g}" for x in rates)
    lines = [
        "## Study: the laws under sampling (not in the thesis)",
        "",
        f"Arm `{robot}`, signals {trajectory}, θ̂(0) = 0, each law's defaults (the printed "
        f"settings), {duration:g} s; each law continuously (the tables' mode) and as a digital "
        f"controller at {rate_list} Hz (plant step: the law's, or the largest below it that "
        f"divides Ts). {COLUMNS} One cell, e.g.: `thesis-ctl run --robot {robot} --controller "
        f"whitcomb --trajectory {trajectory} --duration {duration:g} --control-rate 1000`; the "
        f"whole study as a table and figure: `thesis-ctl compare --robot {robot} --trajectory "
        f"{trajectory} --duration {duration:g} --sampling-study {rate_arg} --out DIR`; at 2 s "
        "(where the Slotine–Li laws diverge at 5 kHz too, by t ≈ 1.75 s): "
        "`python scripts/sampled_study.py --out DIR --duration 2`.",
        "",
        f"{len(div)} of {len(sampled)} sampled runs diverged (the study's finding, not a "
        f"failure); {len(survive)} of {len(laws)} laws survive every rate down to "
        f"{min(rates, default=math.inf):g} Hz: "
        + (", ".join(f"`{law}`" for law in survive) or "none")
        + ".",
    ]
    if bad:
        lines.append(
            f"**{len(bad)} run(s) not expected**: a continuous run that diverged or a run that "
            "raised (marked in the table)."
        )
    lines += ["", *table_lines(rows), ""]
    fig = write_figure(rows, out / "figures" / "study-sampled.png")
    lines += [f"![laws under sampling](figures/{fig.name})", ""]
    return lines
