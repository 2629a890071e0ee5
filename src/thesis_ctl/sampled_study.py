"""The thesis's laws under sampling: every law on one arm at a few control rates.

:func:`sampled_study` runs each law continuously and sampled at each rate (``control_period`` of
:func:`thesis_ctl.simulate`, through the one run pipeline), and reports per run: the tracking
error (max over joints of the RMS of e = q − r, and the thesis's % metric), the observation
error of observer laws (max over joints of the RMS of x̃₁ = x̂₁ − q), the chattering
(max over joints of RMS_k |τ_{k+1} − τ_k| / Ts over the samples; in continuous mode over the
recorded steps, Ts := dt) and the divergence (time and cause). :func:`write_report` writes
``sampled-study.md`` (one table) and ``sampled-study.png``.

Script: ``python scripts/sampled_study.py --out DIR [--duration S] [--rates 5000,2000,...]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["chattering", "sampled_study", "write_report"]

RATES = (5000.0, 2000.0, 1000.0, 500.0)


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
    from thesis_ctl.experiments import RunSpec, run_many

    laws = list(available()) if laws is None else list(laws)
    specs = []
    for law in laws:
        for rate in (None, *rates):
            options = {} if rate is None else {"control_period": 1.0 / float(rate)}
            key = f"{law}@{'continuous' if rate is None else f'{rate:g}Hz'}"
            specs.append(
                RunSpec(
                    key=key,
                    robot=robot,
                    law=law,
                    trajectory=trajectory,
                    duration=duration,
                    dt=None,
                    record_every=1,
                    keep_result=True,
                    options=options,
                )
            )
    rows = []
    for spec, out in zip(specs, run_many(specs, workers=workers), strict=True):
        Ts = spec.options.get("control_period")
        row: dict[str, Any] = {
            "law": spec.law,
            "rate": None if Ts is None else 1.0 / Ts,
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


def _fmt(x: Any, spec: str = ".3g") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return format(x, spec)


def write_report(
    rows: Sequence[dict[str, Any]], out_dir: str | Path, *, command: str = ""
) -> tuple[Path, Path]:
    """Write ``sampled-study.md`` (the table) and ``sampled-study.png``; return both paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lines = [
        "# The thesis's laws under sampling",
        "",
        "Sampled-data control (law at t_k = k·Ts, τ held, z by forward Euler; see "
        "docs/sampled-data.md). Columns: the rate (— = continuous evaluation), the plant step, "
        "max-joint RMS tracking error and the thesis's % metric, max-joint RMS of the "
        "observation error x̃₁ (observer laws), chattering = max-joint RMS of Δτ/Ts over the "
        "samples (N·m/s; continuous: over the steps), and the divergence.",
        "",
    ]
    if command:
        lines += [f"Measured with `{command}`.", ""]
    lines += [
        "| law | rate (Hz) | dt (s) | RMS e (rad) | e (%) | RMS x̃₁ (rad) | chattering (N·m/s) "
        "| diverged |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        div = (
            f"at {r['diverged_at']:.4g} s: {r['cause']}"
            if r["diverged_at"] is not None
            else (f"error: {r['error'].splitlines()[0]}" if r["status"] == "error" else "no")
        )
        div = div.replace("|", "\\|")  # the causes write |q̇| (a table cell)
        lines.append(
            f"| {r['law']} | {_fmt(r['rate'], 'g')} | {_fmt(r['dt'], '.4g')} "
            f"| {_fmt(r.get('rms_e'))} | {_fmt(r.get('e_pct'))} | {_fmt(r.get('rms_x1_tilde'))} "
            f"| {_fmt(r.get('chattering'))} | {div} |"
        )
    md = out / "sampled-study.md"
    md.write_text("\n".join(lines) + "\n", encoding="utf-8")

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
    png = out / "sampled-study.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return md, png
