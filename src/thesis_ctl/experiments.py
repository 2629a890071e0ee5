"""Run specifications and a parallel runner shared by ``reproduce``, ``compare`` and the studies.

A :class:`RunSpec` is plain data (picklable), so runs go to worker processes; each worker loads
its own robots (the plant, and a separate copy for the controller's model), runs
:func:`thesis_ctl.simulate`, and returns metrics plus, when asked, the saved result file.
"""

from __future__ import annotations

import os
import threading
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["RunOutcome", "RunSpec", "cached_robot", "reference_for", "run_many", "run_one"]

_local = threading.local()  # per-thread cache of loaded arms (a Robot's pin.Data is not shared)


def cached_robot(source: str):
    """``load_robot(source)``, loaded once per thread (workers run many specs on one arm).

    The cached Robot is the pristine plant: runs use it read-only (``with_payload`` and
    ``copy`` make new robots), so successive runs never see each other's changes.
    """
    from thesis_ctl.loading import load_robot

    cache = getattr(_local, "robots", None)
    if cache is None:
        cache = _local.robots = {}
    if source not in cache:
        cache[source] = load_robot(source)
    return cache[source]


def reference_for(robot, trajectory: str | None = None, seed: int = 0):
    """The reference of ``trajectory`` for ``robot``; by default the arm's thesis signals (a
    bundled thesis arm) or ``sines`` around its home posture (any other arm)."""
    from thesis_ctl.trajectories import make_reference, thesis_default_letters

    if trajectory:
        spec = trajectory
    elif robot.thesis_arm is not None:
        spec = thesis_default_letters(robot.thesis_arm.removesuffix("_exact"))
    else:
        spec = "sines"
    return make_reference(
        spec, robot.n, lower=robot.lower, upper=robot.upper, seed=seed, centre=robot.q_home
    )


@dataclass(frozen=True)
class RunSpec:
    """Everything needed to reproduce one simulation.

    Attributes
    ----------
    key
        A unique name (used for files and tables).
    robot, law, trajectory
        Robot source, law id and reference spec (thesis letters or a generic spec; None: the
        arm's default, see :func:`reference_for`).
    method
        Integrator (``rk4``, ``euler``, ``solve_ivp``).
    duration, dt
        Simulated time and step (s).
    theta0
        ``"zero"``, ``"half"`` or ``"true"``.
    gains
        Overrides of the law's defaults.
    parameterization
        For adaptive laws (``"auto"`` by default).
    velocity_noise, noise_bandwidth, encoder_resolution, seed
        Measurement model.
    payload
        Plant payload mass at the start, as (mass, frame) — e.g. a heavier tool than the model.
    payload_step
        (t, mass, frame): the plant's payload becomes ``mass`` at time t.
    save
        Folder where the result file is written (None: not saved).
    record_every
        Record one sample in this many steps.
    """

    key: str
    robot: str
    law: str
    trajectory: str | None
    duration: float
    dt: float
    theta0: str = "zero"
    method: str = "rk4"
    gains: dict[str, Any] = field(default_factory=dict)
    parameterization: str = "auto"
    velocity_noise: float = 0.0
    noise_bandwidth: float | None = None
    encoder_resolution: float | None = None
    seed: int = 0
    payload: tuple[float, str] | None = None
    payload_step: tuple[float, float, str] | None = None
    save: str | None = None
    record_every: int = 1

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class RunOutcome:
    """What a run gave: metrics (or the error), and where its result was saved."""

    spec: RunSpec
    status: str  # "ok", "diverged" or "error"
    metrics: dict[str, Any] = field(default_factory=dict)
    error: str | None = None
    result_path: str | None = None
    wall_time: float = 0.0
    divergence: dict[str, Any] | None = None


def run_one(spec: RunSpec) -> RunOutcome:
    """Run one spec in this process (never raises: failures become an "error" outcome)."""
    import time

    t0 = time.perf_counter()
    try:
        from thesis_ctl.controllers import get, make
        from thesis_ctl.controllers.adaptive import AdaptiveController
        from thesis_ctl.measurement import MeasurementModel
        from thesis_ctl.metrics import thesis_metrics
        from thesis_ctl.simulate import PayloadChange, simulate

        plant = cached_robot(spec.robot)
        if issubclass(get(spec.law), AdaptiveController):
            plant.base_parameters()  # once per arm and worker; copies share the cache
        model = plant.copy()
        if spec.payload is not None:
            plant = plant.with_payload(spec.payload[0], spec.payload[1])
        ref = reference_for(plant, spec.trajectory, spec.seed)
        extra = {}
        if issubclass(get(spec.law), AdaptiveController):
            extra["parameterization"] = spec.parameterization
        law = make(spec.law, model, **extra, **spec.gains)
        change = None
        if spec.payload_step is not None:
            change = PayloadChange(spec.payload_step[0], spec.payload_step[1], spec.payload_step[2])
        meas = MeasurementModel(
            velocity_noise=spec.velocity_noise,
            velocity_noise_bandwidth=spec.noise_bandwidth,
            encoder_resolution=spec.encoder_resolution,
            seed=spec.seed,
        )
        res = simulate(
            plant,
            law,
            ref,
            duration=spec.duration,
            dt=spec.dt,
            method=spec.method,
            theta0=spec.theta0,
            measurement=meas,
            payload_change=change,
            record_every=spec.record_every,
            raise_on_divergence=False,
        )
        res.meta["spec"] = spec.to_dict()
        path = None
        if spec.save is not None:
            path = str(res.save(Path(spec.save) / f"{_safe(spec.key)}.npz"))
        return RunOutcome(
            spec,
            "diverged" if res.diverged else "ok",
            thesis_metrics(res),
            None,
            path,
            time.perf_counter() - t0,
            None if res.divergence is None else res.divergence.to_dict(),
        )
    except Exception as exc:  # a failed run is an outcome, not a crash of the batch
        msg = f"{type(exc).__name__}: {exc}"
        if not getattr(exc, "__module__", "").startswith("thesis_ctl"):
            msg += "\n" + traceback.format_exc(limit=3)
        return RunOutcome(spec, "error", {}, msg, None, time.perf_counter() - t0)


def _safe(key: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in key)


def run_many(
    specs: Iterable[RunSpec],
    *,
    workers: int | None = None,
    progress: bool | Callable[[RunOutcome], None] = False,
    desc: str = "runs",
) -> list[RunOutcome]:
    """Run specs in parallel worker processes (``workers`` = 1 runs them here, in order).

    Returns the outcomes in the order of ``specs``.
    """
    specs = list(specs)
    workers = workers or min(len(specs), os.cpu_count() or 1)
    bar = None
    if progress is True:
        from tqdm import tqdm

        bar = tqdm(total=len(specs), desc=desc, unit="run", leave=False, dynamic_ncols=True)
    notify = progress if callable(progress) else None
    out: list[RunOutcome | None] = [None] * len(specs)
    if workers <= 1 or len(specs) <= 1:
        for i, spec in enumerate(specs):
            out[i] = run_one(spec)
            _tick(bar, notify, out[i])
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(run_one, s): i for i, s in enumerate(specs)}
            for fut in as_completed(futures):
                i = futures[fut]
                out[i] = fut.result()
                _tick(bar, notify, out[i])
    if bar is not None:
        bar.close()
    return out  # type: ignore[return-value]


def _tick(bar, notify, outcome):
    if bar is not None:
        bar.update(1)
        bar.set_postfix_str(outcome.spec.key[-30:])
    if notify is not None:
        notify(outcome)
