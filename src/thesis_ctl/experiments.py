"""The run pipeline: one run specification, one runner, for ``run``, ``compare``, ``sweep``,
``reproduce`` and the studies.

A :class:`RunSpec` is frozen, plain data (``to_dict`` / ``from_dict`` round-trip through JSON),
so runs go to worker processes or to a Dask cluster. :func:`run_one` builds the plant and a
separate copy for the controller's model, runs :func:`thesis_ctl.simulate`, and returns a
:class:`RunOutcome` — metrics, divergence, and (``keep_result=True``) the recorded signals, sent
back to the parent so it does not re-read files for figures. :func:`run_many` runs many specs on
local worker processes (``spawn``; one BLAS/OpenMP thread per worker, pinned here and only here)
or on a Dask cluster, and skips the runs whose outcome a previous invocation already wrote.

Laws are law ids (``thesis-ctl list``) or ``MODULE:CLASS`` naming a
:class:`~thesis_ctl.controllers.base.Controller` subclass (:func:`resolve_controller`); the
string travels in the spec and each worker imports it itself.

Resuming: a spec with ``save=DIR`` writes ``DIR/<key>.npz`` (the result) and then
``DIR/<key>.json`` (the outcome, with the spec), each atomically. A later :func:`run_many` with
an identical spec finds that outcome and does not run it again (``resume=True``, the default),
so a killed ``reproduce`` resumes where it stopped; delete the folder to redo everything.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import math
import os
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from thesis_ctl.errors import ConfigError
from thesis_ctl.tuning import resolve_dt
from thesis_ctl.tuning.references import reference_for

__all__ = [
    "RunOutcome",
    "RunSpec",
    "cached_robot",
    "divergence_of",
    "ensure_out_dir",
    "import_user_module",
    "load_arm",
    "lock_joints_tuple",
    "pinned_threads",
    "reference_for",
    "remove_stale_temporaries",
    "resolve_controller",
    "run_many",
    "run_one",
    "simulate_spec",
]

_local = threading.local()  # per-thread cache of loaded arms (a Robot's pin.Data is not shared)

#: The environment variables that set the thread count of BLAS / OpenMP in worker processes.
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

LockJoints = tuple[tuple[str, float | None], ...]


# ----------------------------------------------------------------------------- laws and arms
def resolve_controller(law: str):
    """The Controller class of ``law``: a registered id, or ``MODULE:CLASS``.

    ``MODULE`` is imported as Python would (the current directory is tried too, as ``python -m``
    does), and ``CLASS`` must be a subclass of
    :class:`~thesis_ctl.controllers.base.Controller`.

    Raises
    ------
    UnknownNameError
        An unknown id (naming the closest ones).
    ConfigError
        ``MODULE:CLASS`` that cannot be imported or is not a Controller subclass.
    """
    from thesis_ctl.controllers import Controller, get

    if ":" not in law:
        return get(law)
    mod, _, attr = law.partition(":")
    if not mod or not attr.isidentifier():
        raise ConfigError(f"controller {law!r}: expected a law id or MODULE:CLASS")
    module = import_user_module(mod, f"controller {law!r}")
    obj = getattr(module, attr, None)
    if obj is None:
        raise ConfigError(f"controller {law!r}: module {mod!r} has no attribute {attr!r}")
    if not (isinstance(obj, type) and issubclass(obj, Controller)):
        raise ConfigError(
            f"controller {law!r} is not a subclass of thesis_ctl.controllers.Controller"
        )
    return obj


def import_user_module(mod: str, what: str):
    """``importlib.import_module(mod)``, retried with the current directory on ``sys.path``;
    a failure is a ConfigError starting with ``what``."""
    try:
        return importlib.import_module(mod)
    except ModuleNotFoundError as exc:
        cwd = os.getcwd()
        if exc.name != mod.split(".")[0] or cwd in sys.path:
            raise ConfigError(f"{what}: cannot import {mod!r}: {exc}") from None
    except Exception as exc:  # the user's module raised while importing
        raise ConfigError(
            f"{what}: importing {mod!r} failed: {type(exc).__name__}: {exc}"
        ) from None
    sys.path.append(cwd)  # spawned workers inherit sys.path
    try:
        return importlib.import_module(mod)
    except Exception as exc:
        sys.path.remove(cwd)
        raise ConfigError(f"{what}: cannot import {mod!r}: {type(exc).__name__}: {exc}") from None


def cached_robot(source: str, lock_joints: LockJoints | Mapping[str, float | None] | None = None):
    """``load_robot(source, lock_joints=...)``, loaded once per thread (workers run many specs
    on one arm).

    The cached Robot is the pristine plant: runs use it read-only (``with_payload`` and
    ``copy`` make new robots), so successive runs never see each other's changes.
    """
    locks = lock_joints_tuple(lock_joints)
    cache = getattr(_local, "robots", None)
    if cache is None:
        cache = _local.robots = {}
    key = (source, locks)
    if key not in cache:
        cache[key] = load_arm(source, None if locks is None else dict(locks))
    return cache[key]


def load_arm(source: str, lock_joints: Mapping[str, float | None] | None = None):
    """``load_robot(source, lock_joints=mapping)``; a lock value the loader did not apply is a
    ConfigError (never silently another posture)."""
    from thesis_ctl.loading import load_robot

    if lock_joints is None:
        return load_robot(source)
    robot = load_robot(source, lock_joints=dict(lock_joints))
    locked = getattr(robot, "locked_joints", {}) or {}
    for name, value in lock_joints.items():
        if value is not None and not math.isclose(
            float(locked.get(name, math.nan)), float(value), abs_tol=1e-12
        ):
            raise ConfigError(
                f"--lock-joints {name}={value:g}: the loader locked it at "
                f"{locked.get(name)!r} instead"
            )
    return robot


def lock_joints_tuple(locks) -> LockJoints | None:
    """``{name: value}`` (or pairs) as the hashable, JSON-friendly form a RunSpec holds."""
    if locks is None:
        return None
    items = locks.items() if isinstance(locks, Mapping) else locks
    return tuple((str(k), None if v is None else float(v)) for k, v in items)


def law_step(controller, dt: float | None = None) -> float:
    """The step a run uses: ``dt`` if given (beyond the arm's safe step it warns), else the
    law's safe step on this arm (:func:`thesis_ctl.tuning.resolve_dt`)."""
    return float(resolve_dt(controller, dt))


def divergence_of(result) -> dict[str, Any] | None:
    """``{"t", "cause"}`` of a diverged result (None otherwise), from ``result.divergence`` or
    the older ``result.meta["divergence"]``."""
    d = getattr(result, "divergence", None)
    if d is None:
        d = result.meta.get("divergence") if result.meta.get("diverged") else None
    if d is None:
        return None
    if isinstance(d, Mapping):
        return {"t": float(d["t"]), "cause": str(d["cause"])}
    return {"t": float(d.t), "cause": str(d.cause)}


def ensure_out_dir(path: str | os.PathLike) -> Path:
    """Create the output folder ``path``; ConfigError if it cannot be created or written."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create output folder {str(p)!r}: {exc.strerror}") from None
    if not os.access(p, os.W_OK):
        raise ConfigError(f"output folder {str(p)!r} is not writable")
    return p


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete the temporary files an atomic write killed mid-way left in ``folder``
    (``.NAME.*.tmp``, see :func:`thesis_ctl.result.atomic_write_bytes`); return them.

    Called when a command starts writing into an existing output folder, so a run killed with
    SIGKILL leaves nothing half-written behind once it is run again. Two commands writing
    into one folder at the same time are not supported.
    """
    p = Path(folder)
    if not p.is_dir():
        return []
    stale = [f for f in p.glob(".*.tmp") if f.is_file()]
    for f in stale:
        with contextlib.suppress(OSError):
            f.unlink()
    return stale


# ----------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class RunSpec:
    """Everything needed to reproduce one simulation (frozen, JSON-serialisable).

    Attributes
    ----------
    key
        A unique name (used for files, tables and resuming).
    robot, law, trajectory
        Robot source, law (id or ``MODULE:CLASS``) and reference spec (thesis letters or a
        generic spec; None: the arm's default, see :func:`reference_for`).
    duration, dt
        Simulated time and step (s); ``dt=None``: the law's step on this arm (:func:`law_step`).
    theta0
        ``"zero"``, ``"half"`` or ``"true"`` (``"none"``: the law has no estimate; runs as zero).
    method
        Integrator (``rk4``, ``euler``, ``solve_ivp``).
    gains
        Overrides of the law's defaults.
    parameterization
        For adaptive laws (``"auto"`` by default; ignored by the others).
    friction_compensation
        The law's friction feedforward B̂ṙ + F̂_c sgn(ṙ) from the model's URDF friction:
        ``"auto"`` (default), ``"on"``, ``"off"``
        (:class:`~thesis_ctl.controllers.base.Controller`; ``"auto"`` is ``"off"`` on an ideal
        plant, ``options={"friction": False}``).
    velocity_noise, noise_bandwidth, encoder_resolution, seed
        Measurement model (the seed also seeds generic references).
    payload
        Plant payload mass at the start, as (mass, frame) — e.g. a heavier tool than the model.
    payload_step
        (t, mass, frame): the plant's payload becomes ``mass`` at time t.
    save
        Folder where the result (``<key>.npz``) and outcome (``<key>.json``) are written (None:
        not saved, never resumed).
    record_every
        Record one sample in this many steps (None: about one per millisecond).
    lock_joints
        Joints locked in the loaded arm, as ((name, value or None), ...); None: the loader's
        default.
    keep_result
        Send the recorded :class:`~thesis_ctl.result.SimulationResult` back in the outcome.
    options
        Further keywords of :func:`thesis_ctl.simulate` (plain JSON values), e.g. plant
        options a command adds, or ``control_period`` (sampled-data control; with ``dt=None``
        the plant step is then the largest one ≤ the law's step that divides the period).
    """

    key: str
    robot: str
    law: str
    trajectory: str | None
    duration: float
    dt: float | None
    theta0: str = "zero"
    method: str = "rk4"
    gains: dict[str, Any] = field(default_factory=dict)
    parameterization: str = "auto"
    friction_compensation: str = "auto"
    velocity_noise: float = 0.0
    noise_bandwidth: float | None = None
    encoder_resolution: float | None = None
    seed: int = 0
    payload: tuple[float, str] | None = None
    payload_step: tuple[float, float, str] | None = None
    save: str | None = None
    record_every: int | None = 1
    lock_joints: LockJoints | None = None
    keep_result: bool = False
    options: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON types (tuples become lists)."""
        return json.loads(json.dumps(asdict(self)))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunSpec:
        """The inverse of :meth:`to_dict`."""
        d = dict(data)
        for name in ("payload", "payload_step"):
            if d.get(name) is not None:
                d[name] = tuple(d[name])
        if d.get("lock_joints") is not None:
            d["lock_joints"] = lock_joints_tuple(d["lock_joints"])
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in known})


@dataclass
class RunOutcome:
    """What a run gave: metrics (or the error), its divergence, and where its result is.

    ``result`` holds the recorded signals when the spec asked for them (``keep_result``);
    :meth:`load_result` returns them, reading ``result_path`` when they are not in memory.
    """

    spec: RunSpec
    status: str  # "ok", "diverged" or "error"
    metrics: dict[str, Any] = field(default_factory=dict)
    error: str | None = None
    result_path: str | None = None
    wall_time: float = 0.0
    divergence: dict[str, Any] | None = None
    dt: float | None = None
    result: Any = field(default=None, repr=False, compare=False)
    resumed: bool = False

    def load_result(self):
        """The :class:`~thesis_ctl.result.SimulationResult` (None if neither kept nor saved)."""
        if self.result is None and self.result_path is not None:
            from thesis_ctl.result import SimulationResult

            self.result = SimulationResult.load(self.result_path)
        return self.result

    def to_dict(self) -> dict[str, Any]:
        return {
            "spec": self.spec.to_dict(),
            "status": self.status,
            "metrics": self.metrics,
            "error": self.error,
            "result_path": self.result_path,
            "wall_time": self.wall_time,
            "divergence": self.divergence,
            "dt": self.dt,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunOutcome:
        return cls(
            RunSpec.from_dict(data["spec"]),
            data["status"],
            dict(data.get("metrics") or {}),
            data.get("error"),
            data.get("result_path"),
            float(data.get("wall_time") or 0.0),
            data.get("divergence"),
            data.get("dt"),
        )


# ----------------------------------------------------------------------------- one run
def simulate_spec(spec: RunSpec, *, progress: bool = False):
    """Run ``spec`` here; return (controller, reference, result). Raises on bad input."""
    from thesis_ctl.controllers.adaptive import AdaptiveController
    from thesis_ctl.measurement import MeasurementModel
    from thesis_ctl.simulate import PayloadChange, simulate

    cls = resolve_controller(spec.law)
    adaptive = issubclass(cls, AdaptiveController)
    plant = cached_robot(spec.robot, spec.lock_joints)
    if adaptive:
        plant.base_parameters()  # once per arm and worker; copies share the cache
    model = plant.copy()
    if spec.payload is not None:
        plant = plant.with_payload(spec.payload[0], spec.payload[1])
    ref = reference_for(plant, spec.trajectory, spec.seed)
    extra = {"parameterization": spec.parameterization} if adaptive else {}
    fc = spec.friction_compensation
    if fc == "auto" and spec.options.get("friction") is False:
        fc = "off"  # an ideal plant (--no-friction): the arm's friction is ignored on both sides
    law = cls(model, friction_compensation=fc, **extra, **spec.gains)
    dt = law_step(law, spec.dt)
    Ts = spec.options.get("control_period")
    if Ts is not None and spec.dt is None and isinstance(Ts, (int, float)) and Ts > 0:
        # sampled-data control: the largest plant step ≤ the law's that divides Ts
        dt = Ts / max(1, math.ceil(Ts / dt * (1.0 - 1e-9)))
    record_every = spec.record_every or max(1, round(1e-3 / dt))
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
        dt=dt,
        method=spec.method,
        theta0=spec.theta0 if spec.theta0 != "none" else "zero",
        measurement=meas,
        payload_change=change,
        record_every=record_every,
        raise_on_divergence=False,
        progress=progress,
        **spec.options,
    )
    res.meta["spec"] = spec.to_dict()
    return law, ref, res


def run_one(spec: RunSpec | Mapping[str, Any]) -> RunOutcome:
    """Run one spec in this process (never raises: failures become an "error" outcome).

    With ``spec.save`` the result and then the outcome are written there, atomically.
    """
    from thesis_ctl.metrics import thesis_metrics

    if not isinstance(spec, RunSpec):
        spec = RunSpec.from_dict(spec)
    t0 = time.perf_counter()
    try:
        _law, _ref, res = simulate_spec(spec)
        div = divergence_of(res)
        outcome = RunOutcome(
            spec,
            "diverged" if div is not None else "ok",
            thesis_metrics(res),
            None,
            None,
            0.0,
            div,
            float(res.meta["dt"]),
            res if spec.keep_result else None,
        )
        if spec.save is not None:
            outcome.result_path = str(res.save(Path(spec.save) / f"{safe_name(spec.key)}.npz"))
    except Exception as exc:  # a failed run is an outcome, not a crash of the batch
        msg = f"{type(exc).__name__}: {exc}"
        if not getattr(exc, "__module__", "").startswith("thesis_ctl"):
            msg += "\n" + traceback.format_exc(limit=3)
        outcome = RunOutcome(spec, "error", {}, msg)
    outcome.wall_time = time.perf_counter() - t0
    if spec.save is not None and outcome.status != "error":
        _write_record(outcome)
    return outcome


def safe_name(key: str) -> str:
    """``key`` as a file name."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in key)


def _record_path(spec: RunSpec) -> Path:
    return Path(spec.save or ".") / f"{safe_name(spec.key)}.json"


def _write_record(outcome: RunOutcome) -> None:
    from thesis_ctl.result import atomic_write_text

    atomic_write_text(_record_path(outcome.spec), json.dumps(outcome.to_dict(), allow_nan=True))


def finished(spec: RunSpec) -> RunOutcome | None:
    """The outcome a previous run of exactly this spec wrote (None: not run, or changed)."""
    if spec.save is None:
        return None
    path = _record_path(spec)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if data.get("spec") != spec.to_dict() or data.get("status") not in ("ok", "diverged"):
        return None
    if data.get("result_path") and not Path(data["result_path"]).is_file():
        return None
    out = RunOutcome.from_dict(data)
    out.spec = spec
    out.resumed = True
    if spec.keep_result:
        out.load_result()
    return out


# ----------------------------------------------------------------------------- many runs
@contextlib.contextmanager
def pinned_threads() -> Iterator[None]:
    """One BLAS/OpenMP thread in the worker processes started inside this block.

    N workers × the BLAS's default N threads oversubscribe the cores (measured on the sweep: 2
    workers took 2.4 × as long as 1 without this). Workers are spawned, so they read these
    variables when they start.
    """
    saved = {k: os.environ.get(k) for k in THREAD_VARS}
    for k in THREAD_VARS:
        os.environ[k] = "1"
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def run_many(
    specs: Iterable[RunSpec],
    *,
    workers: int | None = None,
    scheduler: Any = None,
    progress: bool | Callable[[RunOutcome], None] = False,
    desc: str = "runs",
    resume: bool = True,
    scheduler_timeout: float = 30.0,
) -> list[RunOutcome]:
    """Run specs on local worker processes (``workers`` = 1: here, in order) or on a Dask
    cluster (``scheduler``: an address or a cluster object).

    Parameters
    ----------
    progress
        True: a progress bar; a callable: called with each outcome as it arrives (in the
        parent process), e.g. to log it.
    resume
        Reuse the outcome a previous invocation wrote for an identical spec (``spec.save``).

    Returns
    -------
    list of RunOutcome
        In the order of ``specs``.
    """
    specs = list(specs)
    if resume:
        for folder in {s.save for s in specs if s.save is not None}:
            remove_stale_temporaries(folder)
    out: list[RunOutcome | None] = [None] * len(specs)
    todo: list[int] = []
    for i, spec in enumerate(specs):
        done = finished(spec) if resume else None
        if done is not None:
            out[i] = done
        else:
            todo.append(i)
    bar = None
    if progress is True:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc=desc, unit="run", leave=False, dynamic_ncols=True)
    notify = progress if callable(progress) else None

    def arrived(i: int, outcome: RunOutcome) -> None:
        out[i] = outcome
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(outcome.spec.key[-30:])
        if notify is not None:
            notify(outcome)

    try:
        if scheduler is not None:
            _run_dask(specs, todo, scheduler, arrived, scheduler_timeout)
        else:
            n = workers or min(len(todo), os.cpu_count() or 1)
            _run_local(specs, todo, n, arrived)
    finally:
        if bar is not None:
            bar.close()
    return out  # type: ignore[return-value]


def _died(spec: RunSpec, why: str) -> RunOutcome:
    return RunOutcome(spec, "error", {}, why)


def _run_local(specs: list[RunSpec], todo: list[int], workers: int, arrived) -> None:
    if workers <= 1 or len(todo) <= 1:
        for i in todo:
            arrived(i, run_one(specs[i]))
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ctx = mp.get_context("spawn")  # no inherited threads or Pinocchio state
    retry: list[int] = []
    with pinned_threads():
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
        try:
            futures = {pool.submit(run_one, specs[i]): i for i in todo}
            for fut in as_completed(futures):
                try:
                    arrived(futures[fut], fut.result())
                except BrokenProcessPool:
                    retry.append(futures[fut])
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        # a worker died (e.g. a crash inside a native library): re-run those alone, so only
        # the run that kills its worker is reported as an error
        for i in retry:
            with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as single:
                try:
                    arrived(i, single.submit(run_one, specs[i]).result())
                except BrokenProcessPool:
                    arrived(i, _died(specs[i], "the worker process died during this run"))


def _run_dask(specs: list[RunSpec], todo: list[int], scheduler, arrived, timeout: float) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError(
            "--scheduler needs dask.distributed (pip install 'thesis_ctl[sweep]')"
        ) from None
    address = getattr(scheduler, "scheduler_address", scheduler)
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        if not todo:
            return
        futures = client.map(run_one, [specs[i].to_dict() for i in todo], pure=False)
        index = dict(zip(futures, todo, strict=True))
        for fut in as_completed(futures, loop=client.loop):
            i = index[fut]
            try:
                outcome = fut.result()
            except Exception as exc:  # e.g. KilledWorker: the run took its worker down
                outcome = _died(specs[i], f"{type(exc).__name__}: {exc}")
            arrived(i, outcome)
    finally:
        client.close()
