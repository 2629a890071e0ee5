"""Parameter sweeps: laws × arms × velocity-noise levels × θ̂(0) × seeds, in parallel.

``thesis-ctl sweep`` expands a grid into runs, runs them in worker processes on this machine
(default: one per CPU) or on a Dask distributed cluster (``--scheduler ADDRESS``), and writes,
in the output folder,

``rows.jsonl``
    one JSON line per finished run, appended (one ``write`` + ``fsync`` per line) as runs
    finish: an interrupted sweep loses nothing that finished, and a re-run with the same folder
    skips every run whose key is already there (a torn last line is ignored and re-run);
``results.csv`` (or ``results.parquet`` with ``--format parquet``)
    the tidy table, one row per run: the grid coordinates, ``status`` (``ok``, ``diverged`` or
    ``error``), ``error`` (the divergence cause or the exception), the per-joint thesis metrics
    (``tracking_error_pct_1`` … of :func:`thesis_ctl.metrics.thesis_metrics`), their maxima over
    the joints, ``parameter_error`` for adaptive laws, and ``wall_time`` (s);
``summary.png``
    max tracking error (% of max input, worst joint, mean over seeds and θ̂(0)) against the
    velocity-noise level, one line per law, one panel per arm;
``grid.json``
    the resolved grid.

A run that diverges is a row with status ``diverged`` and its metrics up to the divergence; a
run that raises is a row with status ``error``; neither stops the sweep (``thesis-ctl sweep``
then exits 3, or 1 for an error). Laws are ids or ``MODULE:CLASS`` (imported in each worker).
Unknown laws, arms or trajectories, and bad numbers, fail before any run starts
(:class:`~thesis_ctl.errors.ConfigError` or :class:`~thesis_ctl.errors.UnknownNameError`).

A law without a parameter estimate ignores θ̂(0): its runs get ``theta0 = "none"`` once instead
of once per θ̂(0) value.

The grid comes from flags or from a TOML file (``--config grid.toml``; flags given on the command
line override its keys)::

    controllers = ["berghuis", "whitcomb"]
    robots = ["thesis_2dof_vertical", "ur5"]
    velocity_noise = [0.0, 0.01, 0.05]
    theta0 = ["zero", "half"]
    seeds = [0, 1]
    duration = 2.0
    dt = 0.001               # optional: default each law's step on the arm
    trajectory = "IJ"        # optional: default the arm's thesis signals, else "sines"
    method = "rk4"           # optional
    lock_joints = "finger1"  # optional: NAME[=VALUE],... as --lock-joints

Runs go through the one run pipeline, :func:`thesis_ctl.experiments.run_many` (spawned local
processes with one BLAS thread each, or Dask). Dask: every worker must have ``thesis_ctl`` (and
any ``MODULE:CLASS`` law's module) importable (the same environment). The client
connects with a timeout, submits the runs, and closes when the sweep ends or is interrupted.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from thesis_ctl.errors import ConfigError
from thesis_ctl.experiments import (
    RunOutcome,
    RunSpec,
    ensure_out_dir,
    remove_stale_temporaries,
    run_many,
)

__all__ = [
    "COORDS",
    "Grid",
    "load_grid",
    "read_rows",
    "row_of",
    "run_sweep",
    "write_table",
]

THETA0_CHOICES = ("zero", "half", "true")
METHODS = ("rk4", "euler", "solve_ivp")
FORMATS = ("csv", "parquet")
ROWS_FILE = "rows.jsonl"
#: The grid coordinates of a run: the first columns of the table.
COORDS = (
    "controller",
    "robot",
    "velocity_noise",
    "theta0",
    "seed",
    "duration",
    "dt",
    "trajectory",
    "method",
)


# ----------------------------------------------------------------------------- the grid
def run_key(spec: RunSpec) -> str:
    """Identifies a sweep run in ``rows.jsonl`` (every setting: a changed one is a new run)."""
    parts = [
        spec.law,
        spec.robot,
        spec.trajectory or "default",
        repr(float(spec.velocity_noise)),
        spec.theta0,
        str(spec.seed),
        repr(float(spec.duration)),
        "auto" if spec.dt is None else repr(float(spec.dt)),
        spec.method,
    ]
    rate = spec.options.get("control_period")
    if rate is not None:
        parts.append(f"Ts={float(rate)!r}")
    if spec.lock_joints is not None:
        parts.append("lock=" + ",".join(f"{k}={v!r}" for k, v in spec.lock_joints))
    return "|".join(parts)


@dataclass
class Grid:
    """The axes of a sweep and the settings shared by every run."""

    controllers: list[str]
    robots: list[str]
    velocity_noise: list[float] = field(default_factory=lambda: [0.0])
    theta0: list[str] = field(default_factory=lambda: ["zero"])
    seeds: list[int] = field(default_factory=lambda: [0])
    duration: float = 2.0
    dt: float | None = None
    trajectory: str | None = None
    method: str = "rk4"
    lock_joints: dict[str, float | None] | None = None
    control_rate: float | None = None

    def validate(self) -> Grid:
        """Check every axis and setting; resolve the laws and load every arm once.

        Raises
        ------
        ConfigError, UnknownNameError, ModelError, TrajectoryError
            On the first problem, with one line saying what and where.
        """
        from thesis_ctl.experiments import load_arm, reference_for, resolve_controller

        if not self.controllers:
            raise ConfigError("sweep: no controllers given (--controllers ID,ID)")
        if not self.robots:
            raise ConfigError("sweep: no robots given (--robots SRC,SRC)")
        for name, values in (("velocity_noise", self.velocity_noise), ("seeds", self.seeds)):
            if not values:
                raise ConfigError(f"sweep: {name} is empty")
        for x in self.velocity_noise:
            if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= 0):
                raise ConfigError(f"sweep: velocity noise must be finite and >= 0, got {x!r}")
        if not self.theta0:
            raise ConfigError("sweep: theta0 is empty")
        for th in self.theta0:
            if th not in THETA0_CHOICES:
                raise ConfigError(f"sweep: theta0 must be one of {THETA0_CHOICES}, got {th!r}")
        for s in self.seeds:
            if isinstance(s, bool) or not isinstance(s, int) or s < 0:
                raise ConfigError(f"sweep: seeds must be integers >= 0, got {s!r}")
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration)):
            raise ConfigError(f"sweep: duration must be a number, got {self.duration!r}")
        if not self.duration > 0:
            raise ConfigError(f"sweep: duration must be > 0 s, got {self.duration!r}")
        if self.dt is not None and not (
            isinstance(self.dt, (int, float))
            and math.isfinite(self.dt)
            and 0 < self.dt <= self.duration
        ):
            raise ConfigError(f"sweep: dt must be in (0, duration], got {self.dt!r}")
        if self.method not in METHODS:
            raise ConfigError(f"sweep: method must be one of {METHODS}, got {self.method!r}")
        rate = self.control_rate
        if rate is not None and not (
            isinstance(rate, (int, float))
            and not isinstance(rate, bool)
            and math.isfinite(rate)
            and rate > 0
        ):
            raise ConfigError(f"sweep: control_rate must be a positive number of Hz, got {rate!r}")
        if rate is not None and self.method == "solve_ivp":
            raise ConfigError("sweep: control_rate needs a fixed step (method rk4 or euler)")
        if isinstance(self.lock_joints, str):
            from thesis_ctl.loading import parse_lock_joints

            self.lock_joints = parse_lock_joints(self.lock_joints)
        for law in self.controllers:
            resolve_controller(law)  # UnknownNameError naming the closest ids
        for robot in self.robots:
            plant = load_arm(robot, self.lock_joints)
            reference_for(plant, self.trajectory, 0)  # a trajectory that does not fit fails now
        return self

    def runs(self) -> list[RunSpec]:
        """Every run of the grid, in a stable order, without duplicates (a law without a
        parameter estimate runs once with ``theta0="none"``)."""
        from thesis_ctl.experiments import lock_joints_tuple, resolve_controller

        locks = lock_joints_tuple(self.lock_joints)
        options = {} if self.control_rate is None else {"control_period": 1.0 / self.control_rate}
        out: dict[str, RunSpec] = {}
        for law in self.controllers:
            adaptive = bool(resolve_controller(law).adaptive)
            for robot in self.robots:
                for noise in self.velocity_noise:
                    for th in self.theta0 if adaptive else ["none"]:
                        for seed in self.seeds:
                            spec = RunSpec(
                                key="",
                                robot=robot,
                                law=law,
                                trajectory=self.trajectory,
                                duration=float(self.duration),
                                dt=None if self.dt is None else float(self.dt),
                                theta0=th,
                                method=self.method,
                                velocity_noise=float(noise),
                                seed=int(seed),
                                lock_joints=locks,
                                options=dict(options),
                            )
                            key = run_key(spec)
                            out.setdefault(key, _with_key(spec, key))
        return list(out.values())


def _with_key(spec: RunSpec, key: str) -> RunSpec:
    from dataclasses import replace

    return replace(spec, key=key)


def _load_toml(path: str | os.PathLike) -> dict[str, Any]:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    p = Path(path)
    try:
        with p.open("rb") as f:
            data = tomllib.load(f)
    except OSError as exc:
        raise ConfigError(f"sweep: cannot read {str(p)!r}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"sweep: {str(p)!r} is not valid TOML: {exc}") from None
    known = set(Grid.__dataclass_fields__)
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"sweep: {str(p)!r}: unknown keys {unknown}; known: {sorted(known)}")
    return data


def load_grid(
    config: str | os.PathLike | None = None, overrides: Mapping[str, Any] | None = None
) -> Grid:
    """A validated :class:`Grid` from a TOML file and/or explicit values (which win)."""
    values: dict[str, Any] = {}
    if config is not None:
        values.update(_load_toml(config))
    values.update({k: v for k, v in (overrides or {}).items() if v is not None})
    for key in ("controllers", "robots", "theta0"):
        if isinstance(values.get(key), str):
            values[key] = [values[key]]
    for key in ("velocity_noise", "seeds"):
        if isinstance(values.get(key), (int, float)):
            values[key] = [values[key]]
    try:
        grid = Grid(
            controllers=list(values.get("controllers", [])),
            robots=list(values.get("robots", [])),
            **{
                k: values[k]
                for k in (
                    "velocity_noise",
                    "theta0",
                    "seeds",
                    "duration",
                    "dt",
                    "trajectory",
                    "method",
                    "lock_joints",
                    "control_rate",
                )
                if k in values
            },
        )
    except TypeError as exc:
        raise ConfigError(f"sweep: bad grid: {exc}") from None
    if isinstance(grid.velocity_noise, list):
        grid.velocity_noise = [float(x) if isinstance(x, int) else x for x in grid.velocity_noise]
    return grid.validate()


# ----------------------------------------------------------------------------- rows
def row_of(outcome: RunOutcome) -> dict[str, Any]:
    """The ``rows.jsonl`` record of one outcome: ``key``, the coordinates, ``status``, ``error``
    (the divergence cause or the exception's first line), ``metrics`` (from
    :func:`~thesis_ctl.metrics.thesis_metrics`, or None), ``n``, ``wall_time``, ``diverged_at``."""
    spec = outcome.spec
    row: dict[str, Any] = {
        "key": spec.key,
        "controller": spec.law,
        "robot": spec.robot,
        "velocity_noise": spec.velocity_noise,
        "theta0": spec.theta0,
        "seed": spec.seed,
        "duration": spec.duration,
        "dt": outcome.dt if outcome.dt is not None else spec.dt,
        "trajectory": spec.trajectory,
        "method": spec.method,
        "control_rate": _rate(spec),
        "metrics": outcome.metrics or None,
        "n": len(outcome.metrics["tracking_error_pct"]) if outcome.metrics else None,
        "wall_time": outcome.wall_time,
    }
    if outcome.status == "diverged" and outcome.divergence:
        d = outcome.divergence
        row.update(status="diverged", error=str(d["cause"]), diverged_at=float(d["t"]))
    elif outcome.status == "ok":
        row.update(status="ok", error="", diverged_at=None)
    else:
        row.update(
            status="error",
            error=(outcome.error or "error").splitlines()[0],
            metrics=None,
            diverged_at=None,
        )
    return row


def _rate(spec: RunSpec) -> float | None:
    """The control rate of a sampled-data run, Hz (None: continuous control)."""
    Ts = spec.options.get("control_period")
    return None if Ts is None else 1.0 / float(Ts)


# ----------------------------------------------------------------------------- storage
def read_rows(out_dir: str | os.PathLike) -> list[dict[str, Any]]:
    """The rows recorded so far (a torn last line from an interruption is ignored)."""
    path = Path(out_dir) / ROWS_FILE
    rows: list[dict[str, Any]] = []
    if not path.exists():
        return rows
    with path.open("r", encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return rows


class _RowLog:
    """Append-only JSON-lines log: one write + flush + fsync per row."""

    def __init__(self, out_dir: Path):
        self.path = out_dir / ROWS_FILE
        self._repair()
        self.f = self.path.open("a", encoding="utf-8")

    def _repair(self) -> None:
        # an interrupted write can leave a last line without its newline: cut it off (that
        # run is not recorded, so it runs again)
        if self.path.exists() and self.path.stat().st_size > 0:
            with self.path.open("rb+") as f:
                data = f.read()
                if not data.endswith(b"\n"):
                    f.truncate(data.rfind(b"\n") + 1)
                    f.flush()
                    os.fsync(f.fileno())

    def append(self, row: dict[str, Any]) -> None:
        self.f.write(json.dumps(_jsonable(row), allow_nan=True) + "\n")
        self.f.flush()
        os.fsync(self.f.fileno())

    def close(self) -> None:
        self.f.close()


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if hasattr(x, "item") and not isinstance(x, (str, bytes)):
        return x.item()
    return x


def _table(rows: Sequence[dict[str, Any]]):
    """The tidy table: one row per run, per-joint metrics as ``<metric>_<joint>`` columns."""
    import pandas as pd

    records = []
    for row in rows:
        rec = {k: row.get(k) for k in COORDS}
        rec.update(
            status=row.get("status"),
            error=row.get("error") or "",
            diverged_at=row.get("diverged_at"),
            n=row.get("n"),
            control_rate=row.get("control_rate"),
            wall_time=row.get("wall_time"),
        )
        metrics = row.get("metrics") or {}
        for name, value in metrics.items():
            if isinstance(value, list):
                for j, x in enumerate(value, start=1):
                    rec[f"{name}_{j}"] = x
                finite = [x for x in value if isinstance(x, (int, float)) and math.isfinite(x)]
                rec[f"max_{name}"] = max(finite) if finite else float("nan")
            elif name in ("parameter_error",):
                rec[name] = value
        records.append(rec)
    df = pd.DataFrame.from_records(records)
    if len(df):
        df = df.sort_values(["controller", "robot", "velocity_noise", "theta0", "seed"])
    return df.reset_index(drop=True)


def write_table(rows: Sequence[dict[str, Any]], out_dir: str | os.PathLike, fmt: str = "csv"):
    """Write ``results.csv`` (or ``.parquet``) atomically; return (path, DataFrame)."""
    import io

    from thesis_ctl.result import atomic_write_bytes

    df = _table(rows)
    out = Path(out_dir)
    if fmt == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ConfigError(
                "sweep: --format parquet needs pyarrow (pip install pyarrow)"
            ) from None
        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        path = out / "results.parquet"
        atomic_write_bytes(path, buf.getvalue())
    else:
        path = out / "results.csv"
        atomic_write_bytes(path, df.to_csv(index=False).encode("utf-8"))
    return path, df


def summary_plot(df, out_dir: str | os.PathLike) -> Path | None:
    """max tracking error vs velocity noise, one line per law, one panel per arm."""
    from thesis_ctl.plots import _plt, _save

    if not len(df) or "max_tracking_error_pct" not in df:
        return None
    plt = _plt()
    robots = list(dict.fromkeys(df["robot"]))
    fig, axes = plt.subplots(1, len(robots), figsize=(5.5 * len(robots), 4), squeeze=False)
    for ax, robot in zip(axes[0], robots, strict=True):
        sub = df[df["robot"] == robot]
        for law in dict.fromkeys(sub["controller"]):
            d = sub[sub["controller"] == law]
            ok = d[d["status"] == "ok"]
            failed = len(d) - len(ok)
            label = law + (f" ({failed} of {len(d)} runs failed)" if failed else "")
            g = ok.groupby("velocity_noise")["max_tracking_error_pct"].mean()
            ax.plot(g.index, g.values, marker="o", label=label)
        ax.set_title(f"{robot}: worst joint, mean over seeds and θ̂(0)", fontsize=9)
        ax.set_xlabel("velocity noise σ (rad/s)")
        ax.set_ylabel("max tracking error (% of max input)")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    return _save(fig, Path(out_dir) / "summary.png")


# ----------------------------------------------------------------------------- the sweep
def run_sweep(
    grid: Grid,
    out_dir: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler=None,
    fmt: str = "csv",
    progress: bool = True,
    plot: bool = True,
    scheduler_timeout: float = 30.0,
) -> dict[str, Any]:
    """Run every run of ``grid`` not already in ``out_dir``; write the table and the plot.

    Parameters
    ----------
    grid
        A validated grid (:func:`load_grid`).
    out_dir
        Output folder (created); rows already in its ``rows.jsonl`` are skipped.
    workers
        Local worker processes (default: CPU count); 1 runs in this process.
    scheduler
        A Dask scheduler address (``tcp://host:port``), or a ``distributed`` cluster object
        with ``scheduler_address``: run on that cluster instead.
    fmt
        ``"csv"`` or ``"parquet"``.
    progress
        A progress bar on stderr.
    plot
        Write ``summary.png``.
    scheduler_timeout
        Seconds to wait for the Dask scheduler before giving up (ConfigError).

    Returns
    -------
    dict
        ``total``, ``skipped``, ``ran``, ``status`` counts of the runs made now,
        ``table_status`` counts over the whole table, ``table`` path, ``plot`` path,
        ``wall_time``.
    """
    from thesis_ctl.result import atomic_write_text

    if fmt not in FORMATS:
        raise ConfigError(f"sweep: format must be one of {FORMATS}, got {fmt!r}")
    out = ensure_out_dir(out_dir)
    remove_stale_temporaries(out)
    runs = grid.runs()
    done = {row.get("key") for row in read_rows(out)}
    todo = [s for s in runs if s.key not in done]
    atomic_write_text(out / "grid.json", json.dumps(asdict(grid), indent=2))
    t0 = time.perf_counter()
    log = _RowLog(out)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="run", dynamic_ncols=True, desc="sweep")
    counts: dict[str, int] = {}

    def on_outcome(outcome: RunOutcome) -> None:
        row = row_of(outcome)
        log.append(row)
        counts[row["status"]] = counts.get(row["status"], 0) + 1
        if bar is not None:
            bar.update(1)
            bar.set_postfix(counts, refresh=False)

    try:
        if todo:
            run_many(
                todo,
                workers=workers or os.cpu_count() or 1,
                scheduler=scheduler,
                progress=on_outcome,
                resume=False,
                scheduler_timeout=scheduler_timeout,
            )
    finally:
        log.close()
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    keys = {s.key for s in runs}
    rows = [r for r in read_rows(out) if r.get("key") in keys]
    rows = list({r["key"]: r for r in rows}.values())  # last one wins
    path, df = write_table(rows, out, fmt)
    png = summary_plot(df, out) if plot else None
    table_status: dict[str, int] = {}
    for r in rows:
        table_status[r["status"]] = table_status.get(r["status"], 0) + 1
    return {
        "total": len(runs),
        "skipped": len(runs) - len(todo),
        "ran": len(todo),
        "status": counts,
        "table_status": table_status,
        "table": str(path),
        "plot": str(png) if png else None,
        "wall_time": wall,
    }
