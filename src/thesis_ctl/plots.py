"""Thesis-style figures (PNG, matplotlib's Agg backend): one panel per joint, like chapter 5.

* tracking error as percent of max. input, 100 (q_i − r_i) / max|r_i|;
* velocity error q̇_i − ṙ_i (rad/s);
* observation errors x̃1 (% of max input) and x̃2 (rad/s) for observer laws;
* estimated parameters θ̂(t), with θ* dashed;
* overlays of several runs (``thesis-ctl compare``).

Files are written atomically (temp file + rename).
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from thesis_ctl.result import SimulationResult, atomic_write_bytes

__all__ = [
    "comparison_figure",
    "line_styles",
    "log_floor_figure",
    "overlay_figure",
    "save_result_figures",
]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    _plt().close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return path


def _per_joint(title: str, t, ys: Mapping[str, np.ndarray], ylabel: str, n: int):
    plt = _plt()
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for i in range(n):
        ax = axes[i, 0]
        for label, y in ys.items():
            ax.plot(t, y[:, i], lw=1.0, label=label)
        ax.set_ylabel(f"joint {i + 1}\n{ylabel}")
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color="k", lw=0.5)
    axes[-1, 0].set_xlabel("t (s)")
    if len(ys) > 1:
        axes[0, 0].legend(fontsize=8, ncol=min(len(ys), 4), loc="upper right")
    fig.suptitle(title, fontsize=10)
    return fig


def save_result_figures(result: SimulationResult, out_dir: str | os.PathLike) -> list[Path]:
    """Write the thesis-style figures of one run into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    name = f"{result.meta.get('controller', '?')} on {result.meta.get('robot', '?')}"
    paths = [
        _save(
            _per_joint(
                f"Tracking error as percent of max. input — {name}",
                result.t,
                {"e": result.e_pct},
                "e (%)",
                result.n,
            ),
            out / "tracking_error.png",
        ),
        _save(
            _per_joint(
                f"Velocity error — {name}", result.t, {"ė": result.ed}, "ė (rad/s)", result.n
            ),
            out / "velocity_error.png",
        ),
    ]
    x1t_pct, x2t = result.x1_tilde_pct, result.x2_tilde
    if x1t_pct is not None and x2t is not None:
        paths.append(
            _save(
                _per_joint(
                    f"Observation error (position) — {name}",
                    result.t,
                    {"x̃1": x1t_pct},
                    "x̃1 (%)",
                    result.n,
                ),
                out / "observation_error_position.png",
            )
        )
        paths.append(
            _save(
                _per_joint(
                    f"Velocity observation error — {name}",
                    result.t,
                    {"x̃2": x2t},
                    "x̃2 (rad/s)",
                    result.n,
                ),
                out / "observation_error_velocity.png",
            )
        )
    if result.has_state("theta_hat"):
        paths.append(_save(_parameters_figure(result, name), out / "parameters.png"))
    return paths


def _parameters_figure(result: SimulationResult, name: str):
    plt = _plt()
    th = result.state("theta_hat")
    a, b = result.state_slices["theta_hat"]
    labels = result.state_labels[a:b]
    star = result.theta_star
    p = th.shape[1]
    shown = min(p, 12)
    cols = 3 if shown > 4 else 1
    rows = int(np.ceil(shown / cols))
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.0 * cols, 1.8 * rows + 0.6), sharex=True, squeeze=False
    )
    for k in range(rows * cols):
        ax = axes[k // cols, k % cols]
        if k >= shown:
            ax.axis("off")
            continue
        ax.plot(result.t, th[:, k], lw=1.0)
        if star is not None:
            ax.axhline(float(star[k]), color="k", ls="--", lw=0.8)
        ax.set_title(labels[k].replace("theta_hat", "θ̂"), fontsize=8)
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    extra = f" (first {shown} of {p})" if shown < p else ""
    fig.suptitle(f"Estimated parameters θ̂(t), θ* dashed — {name}{extra}", fontsize=10)
    fig.tight_layout()
    return fig


def overlay_figure(
    results: Mapping[str, SimulationResult], path: str | os.PathLike, *, quantity: str = "e_pct"
) -> Path:
    """One figure overlaying several runs: ``quantity`` is ``"e_pct"`` (tracking error %),
    ``"ed"`` (velocity error), ``"x2_tilde"`` (velocity observation error) or
    ``"payload"`` (the estimated payload mass of payload-parameterised laws)."""
    first = next(iter(results.values()))
    t = first.t
    ys = {}
    for label, res in results.items():
        if quantity == "e_pct":
            ys[label] = res.e_pct
        elif quantity == "ed":
            ys[label] = res.ed
        elif quantity == "x2_tilde" and res.x2_tilde is not None:
            ys[label] = res.x2_tilde
        elif quantity == "payload" and res.has_state("theta_hat"):
            ys[label] = res.state("theta_hat")
    if not ys:
        raise ValueError(f"no run has the quantity {quantity!r}")
    titles = {
        "e_pct": ("Tracking error as percent of max. input", "e (%)"),
        "ed": ("Velocity error", "ė (rad/s)"),
        "x2_tilde": ("Velocity observation error", "x̃2 (rad/s)"),
        "payload": ("Estimated payload", "m̂ (kg)"),
    }
    title, ylabel = titles[quantity]
    n = next(iter(ys.values())).shape[1]
    # runs may differ in length if one diverged: plot each on its own time axis
    plt_fig = _per_joint(title, t, {}, ylabel, n)
    for label, y in ys.items():
        res = results[label]
        for i in range(n):
            plt_fig.axes[i].plot(res.t[: len(y)], y[:, i], lw=1.0, label=label)
    plt_fig.axes[0].legend(fontsize=7, ncol=min(len(ys), 4), loc="upper right")
    return _save(plt_fig, Path(path))


_LINESTYLES = ("-", "--", "-.", ":")
_MARKERS = ("o", "s", "^", "v", "D", "x")


def line_styles(n: int) -> list[dict]:
    """``n`` distinct plot styles: colour i mod 10 (tab10), line style i mod 4, marker i mod 6,
    so no two of the first 20 series share a (colour, line style) pair."""
    plt = _plt()
    colours = plt.get_cmap("tab10").colors
    return [
        {
            "color": colours[i % 10],
            "linestyle": _LINESTYLES[i % len(_LINESTYLES)],
            "marker": _MARKERS[i % len(_MARKERS)],
        }
        for i in range(n)
    ]


def _quantity(res: SimulationResult, quantity: str) -> np.ndarray | None:
    if quantity == "e_pct":
        return res.e_pct
    if quantity == "ed":
        return res.ed
    if quantity == "x2_tilde":
        return res.x2_tilde
    return None


def comparison_figure(
    results: Mapping[str, SimulationResult],
    path: str | os.PathLike,
    *,
    quantity: str = "e_pct",
    separate: Sequence[str] = (),
    separate_title: str = "literal variants (own scale)",
) -> Path:
    """Overlay runs per joint, with the legend below the plots (never over them).

    ``separate`` names runs (keys of ``results``) drawn in a second column with their own
    y axis — e.g. a printed variant that diverges and would flatten the comparison.
    ``quantity``: ``"e_pct"``, ``"ed"`` or ``"x2_tilde"``.
    """
    ys = {k: y for k, r in results.items() if (y := _quantity(r, quantity)) is not None}
    if not ys:
        raise ValueError(f"no run has the quantity {quantity!r}")
    titles = {
        "e_pct": ("Tracking error as percent of max. input", "e (%)"),
        "ed": ("Velocity error", "ė (rad/s)"),
        "x2_tilde": ("Velocity observation error", "x̃2 (rad/s)"),
    }
    title, ylabel = titles[quantity]
    side = [k for k in ys if k in set(separate)]
    main = [k for k in ys if k not in set(separate)]
    cols = 2 if side and main else 1
    n = next(iter(ys.values())).shape[1]
    plt = _plt()
    fig, axes = plt.subplots(
        n, cols, figsize=(5.5 * cols + 1.5, 1.9 * n + 0.6), sharex=True, squeeze=False
    )
    styles = dict(zip(ys, line_styles(len(ys)), strict=True))
    groups = [main, side] if cols == 2 else [main or side]
    for c, keys in enumerate(groups):
        for i in range(n):
            ax = axes[i, c]
            for k in keys:
                y, r = ys[k], results[k]
                st = dict(styles[k], marker=None)
                ax.plot(r.t[: len(y)], y[:, i], lw=1.0, label=k, **st)
            ax.grid(True, alpha=0.3)
            ax.axhline(0.0, color="k", lw=0.5)
            if c == 0:
                ax.set_ylabel(f"joint {i + 1}\n{ylabel}")
        axes[-1, c].set_xlabel("t (s)")
        if cols == 2:
            axes[0, c].set_title("compared laws" if c == 0 else separate_title, fontsize=9)
    handles, labels = [], []
    for ax in axes[0]:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        ncol=2 if len(labels) > 3 else len(labels),
        fontsize=7,
        frameon=False,
    )
    return _save(fig, Path(path))


def log_floor_figure(
    series: Mapping[str, tuple[Sequence[float], Sequence[float]]],
    path: str | os.PathLike,
    *,
    floor: float,
    xlabel: str,
    ylabel: str,
    title: str,
) -> Path:
    """Several (x, y) series on a log y axis whose bottom is ``floor``: points below it are
    drawn on the floor with an open downward triangle and the legend says "(below floor)"
    — they are not hidden. Each series has its own colour, line style and marker."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8.5, 4.2))
    styles = line_styles(len(series))
    clipped_any = False
    for (label, (xs, ys)), st in zip(series.items(), styles, strict=True):
        x = np.asarray(xs, dtype=float)
        y = np.asarray(ys, dtype=float)
        low = y < floor
        shown = np.where(low, floor, y)
        name = label + (
            " (below floor)" if low.all() else " (partly below floor)" if low.any() else ""
        )
        ax.plot(x, shown, lw=1.0, ms=4, label=name, **st)
        if low.any():
            clipped_any = True
            ax.plot(x[low], shown[low], "v", ms=8, mfc="none", color=st["color"])
    ax.set_yscale("log")
    ax.set_ylim(bottom=floor * 0.7)
    if clipped_any:
        ax.axhline(floor, color="k", lw=0.6, ls=":")
        ax.annotate(
            f"▽ = below {floor:g}, drawn at the floor",
            xy=(0.01, 0.02),
            xycoords="axes fraction",
            fontsize=7,
        )
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3, which="both")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=6, ncol=1, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return _save(fig, Path(path))
