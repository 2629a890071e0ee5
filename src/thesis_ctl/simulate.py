"""The closed-loop simulator: plant forward dynamics by ABA, the law's state integrated with it.

The stacked state is x = [q, v, z] (plant position, velocity, controller state). One stage:

1. reference (r, ṙ, r̈) at t; measurement of (q, v) through the sensor (the law sees ``v =
   None`` if it measures q only);
2. ``tau, zdot = law.calc(t, z, meas, ref)``;
3. q̈ = ABA(plant, q, v, τ + τ_d(t)).

A plant with joint damping or Coulomb friction (URDF ``<dynamics>``) adds τ_f to step 3, with
stiction, and is stepped by :mod:`thesis_ctl.plant`'s exponential integrator (``friction=False``:
the ideal plant); ``torque_limits=True`` clips τ at the effort limits.

Acceleration feedback (eq. 3.5) makes τ depend on the measured q̈. Such a law is affine in q̈,
τ = τ₀ + T q̈ₘ with T = ``law.dtau_da(...)``, q̈ₘ = q̈ + n_a; with the plant M q̈ + h = τ + τ_d the
loop is solved exactly, (M − T) q̈ = τ₀ + T n_a − h + τ_d, then the law is evaluated at the
resolved q̈ₘ for τ and ż (no hidden one-step delay).

Integrators (:class:`Integrator`: method, recording, tolerances): fixed-step RK4 (default) or
Euler with step ``dt``; or ``solve_ivp`` (scipy, adaptive step) for smooth laws only. Laws with
sgn(·) have discontinuous right-hand sides (Filippov solutions); they must be integrated with a
fixed step, which is reported in the result, unless the law instance says it is smooth
(:attr:`~thesis_ctl.controllers.base.Controller.is_smooth`, e.g. a boundary layer is set).

Sampled-data mode (``control_period=Ts``; default None: the law is evaluated at every stage,
continuously, as the thesis and the reproduction do). A digital controller: at the sample
instants t_k = k·Ts only, the sensor measures (q, q̇) (noise and quantisation taken at t_k) and
the law computes ``tau_k, zdot_k = law.calc(t_k, z_k, meas_k, ref(t_k))``; τ_k is held (zero-order
hold) over [t_k, t_k + Ts) while the plant integrates with its own step dt (Ts a multiple of dt),
and the law's own state advances once per sample by forward Euler,
z_{k+1} = z_k + Ts·ż_k (z is constant in between; for each law's state this is the explicit
discretisation, see docs/sampled-data.md for where an exact one would differ). The recorded τ is
the held τ_k, the recorded z is z_k. An acceleration-feedback law has its algebraic loop solved
at the sample as in continuous mode: q̈ₘ is the plant's acceleration at t_k under the τ_k being
computed (an accelerometer read after the new torque is applied; no one-sample delay). The
divergence checks still run after every plant step.

Divergence (checked after every step by one monitor) — a non-finite state, |q| or |z| beyond a
bound, |q̇| beyond the model's velocity limits by a margin, an indefinite M(q) of a plant not known
to be physical, or energy growing in a step with no input power — stops the run with
:class:`~thesis_ctl.errors.SimulationDiverged`,
which carries the time, the state, the cause and the partial result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from thesis_ctl import _native
from thesis_ctl import plant as _plant
from thesis_ctl.controllers.base import Controller, FrictionFeedforward, Measurement
from thesis_ctl.controllers.berghuis import Berghuis
from thesis_ctl.controllers.classic import ComputedTorque
from thesis_ctl.errors import ConfigError, SimulationDiverged
from thesis_ctl.inertia import _INV_SQRT8
from thesis_ctl.measurement import MeasurementModel, Sensor
from thesis_ctl.parameters import BaseParameterization, StandardParameterization
from thesis_ctl.result import Divergence, SimulationResult
from thesis_ctl.robot import Robot
from thesis_ctl.trajectories import Reference

__all__ = ["DivergenceCheck", "Integrator", "PayloadChange", "simulate"]

_count_nonzero = np.count_nonzero

METHODS = ("rk4", "euler", "solve_ivp")


@dataclass(frozen=True)
class PayloadChange:
    """At time ``t`` the plant's point payload at ``frame`` ⊕ ``offset`` becomes ``mass`` kg.

    Applied at the first step boundary at or after ``t`` (fixed-step integrators).
    """

    t: float
    mass: float
    frame: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class DivergenceCheck:
    """Bounds beyond which a run is declared diverged.

    Parameters
    ----------
    max_abs_q
        Bound on |q_i| (rad or m).
    max_abs_z
        Bound on the controller state |z_i|.
    velocity_margin
        A joint whose |q̇| exceeds ``velocity_margin`` × its velocity limit (where the model has a
        finite one) diverged.
    max_abs_v
        Bound on |q̇_i| where the model has no velocity limit.
    energy_tol
        Rounding tolerance of the passive-step energy check, relative to the energy's scale
        (it also allows the step's own integration error: see
        :class:`thesis_ctl.plant.EnergyCheck`).
    """

    max_abs_q: float = 1e3
    max_abs_z: float = 1e8
    velocity_margin: float = 10.0
    max_abs_v: float = 1e3
    energy_tol: float = 1e-12


def _theta_hat0(
    controller: Controller, plant: Robot, theta0
) -> tuple[np.ndarray | None, np.ndarray | None]:
    if not controller.adaptive:
        return None, None
    star = np.asarray(controller.theta_star(plant), dtype=float)
    if isinstance(theta0, str):
        if theta0 == "zero":
            th = np.zeros(controller.p)
        elif theta0 == "half":
            th = 0.5 * star
        elif theta0 == "true":
            th = star.copy()
        else:
            raise ConfigError(f"theta0 must be 'zero', 'half', 'true' or an array, got {theta0!r}")
    else:
        th = np.asarray(theta0, dtype=float)
        if th.shape != (controller.p,):
            raise ConfigError(f"theta0 has shape {th.shape}, the law estimates {controller.p}")
        if not np.all(np.isfinite(th)):
            raise ConfigError("theta0 must be finite")
    return th, star


@dataclass(frozen=True)
class Integrator:
    """How the closed loop is integrated (the step ``dt`` is a keyword of :func:`simulate`).

    Parameters
    ----------
    method
        ``"rk4"`` (default) or ``"euler"``, fixed step ``dt``; or ``"solve_ivp"`` (scipy RK45,
        adaptive step, smooth laws only, see :attr:`Controller.is_smooth`).
    record_every
        Record one step in ``record_every`` (the last step is always recorded); ``solve_ivp``
        records every ``dt``·``record_every``.
    rtol, atol
        Tolerances of ``solve_ivp``.
    """

    method: str = "rk4"
    record_every: int = 1
    rtol: float = 1e-8
    atol: float = 1e-10

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {METHODS}, got {self.method!r}")
        r = self.record_every
        if isinstance(r, bool) or int(r) != r or r < 1:
            raise ConfigError(f"record_every must be a positive integer, got {r!r}")
        for name in ("rtol", "atol"):
            x = getattr(self, name)
            if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
                raise ConfigError(f"{name} must be a positive number, got {x!r}")


def simulate(
    plant: Robot,
    controller: Controller,
    reference,
    *,
    duration: float,
    dt: float = 1e-3,
    integrator: Integrator | None = None,
    q0: Sequence[float] | None = None,
    v0: Sequence[float] | None = None,
    initial_error: Sequence[float] | None = None,
    theta0: str | Sequence[float] = "zero",
    measurement: MeasurementModel | None = None,
    disturbance: Callable[[float], np.ndarray] | None = None,
    payload_change: PayloadChange | None = None,
    check: DivergenceCheck | None = None,
    progress: bool | Callable[[float], None] = False,
    raise_on_divergence: bool = True,
    method: str | None = None,
    record_every: int | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    friction: bool = True,
    torque_limits: bool = False,
    control_period: float | None = None,
) -> SimulationResult:
    """Simulate ``controller`` on ``plant`` tracking ``reference``.

    Parameters
    ----------
    plant
        The true arm (its own parameters and data; never the controller's model).
    controller
        A control law built on the controller's model (see :func:`thesis_ctl.controllers.make`).
    reference
        A :class:`thesis_ctl.trajectories.Reference` with ``n`` = plant joints (or any callable
        ``t -> (r, ṙ, r̈)``).
    duration
        Simulated time, s.
    dt
        Step of the fixed-step integrators and of the noise grid, s.
    integrator
        Method, recording and tolerances (:class:`Integrator`; default RK4, every step).
    q0, v0
        Initial plant state; default r(0) + ``initial_error`` and ṙ(0).
    initial_error
        q(0) − r(0) when ``q0`` is not given (default 0, as the thesis).
    theta0
        Initial estimate θ̂(0) of an adaptive law: ``"zero"``, ``"half"`` (½θ*), ``"true"`` (θ*)
        or an array.
    measurement
        Sensor model (noise, quantisation); default ideal.
    disturbance
        τ_d(t), added to the plant's input torque.
    payload_change
        A payload step of the plant during the run.
    check
        Divergence bounds.
    progress
        True for a progress bar on stderr, or a callable receiving the completed fraction.
    raise_on_divergence
        If False, a diverged run returns its partial result, with ``result.diverged`` True and
        ``result.divergence`` its time and cause.
    method, record_every, rtol, atol
        Shorthands for the fields of ``integrator`` (they override it).
    friction
        Apply the plant's joint damping and Coulomb friction with stiction (URDF ``<dynamics>``;
        default); False: the ideal rigid-body plant. See :mod:`thesis_ctl.plant`.
    torque_limits
        Clip τ at the URDF effort limits; ``meta["saturation"]`` records when and how much.
    control_period
        Ts, s: sampled-data control (see the module docstring): the law is evaluated at
        t_k = k·Ts only, τ held over the period (zero-order hold), its state z advanced by forward
        Euler z_{k+1} = z_k + Ts·ż_k; the plant still integrates with ``dt`` (Ts must be an
        integer multiple of ``dt``, within 10⁻⁹ relative). None (default): continuous evaluation,
        at every integrator stage. Not with ``solve_ivp``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationDiverged
        With ``.t``, ``.state``, ``.cause`` and the partial ``.result``.
    ConfigError
        Bad duration, step, method, initial state, or sizes that do not match.
    """
    t_wall = time.perf_counter()
    opts = _integrator(integrator, method, record_every, rtol, atol)
    _check_inputs(plant, controller, reference, duration, dt, opts)
    period_steps = _period_steps(control_period, dt, opts)
    check = check or DivergenceCheck()
    measurement = measurement or MeasurementModel()
    n = plant.n
    n_steps = round(duration / dt)
    if abs(n_steps * dt - duration) > 1e-9 * max(1.0, duration):
        n_steps = math.ceil(duration / dt)
    sensor = measurement.bind(n, dt, n_steps, controller.measures)
    x, theta_star = _initial_state(plant, controller, reference, q0, v0, initial_error, theta0)

    if not friction and getattr(controller, "friction_feedforward", None) is not None:
        import warnings

        warnings.warn(
            f"{controller.id}: the law adds its model's friction B̂ṙ + F̂c sgn(ṙ), but the plant "
            "is ideal (friction=False); build the law with friction_compensation='off' to "
            "ignore the arm's friction on both sides",
            UserWarning,
            stacklevel=2,
        )
    sim = _Loop(plant, controller, reference, sensor, disturbance, check)
    # --- plant hook (thesis_ctl.plant): friction, effort limits, energy check ---
    plant_meta = _plant.attach(
        sim,
        plant,
        controller,
        friction=friction,
        torque_limits=torque_limits,
        method=opts.method,
        rel_round=check.energy_tol,
        dt=dt,
    )
    # --- end plant hook ---
    if period_steps is not None:
        # sampled data: every stage holds the last sample's τ; the law runs in sim.sample
        sim.stage = sim.held_stage  # type: ignore[method-assign]
    every = int(opts.record_every)
    n_rec = n_steps // every + (1 if n_steps % every else 0) + 1
    rec = _Recorder(
        n_rec,
        n,
        controller.nz,
        controller.measures,
        exact_q=sensor.exact_q,
        exact_v=sensor.exact_v,
        no_dist=disturbance is None,
    )
    meta = {
        "robot": plant.name,
        "robot_source": plant.source,
        "controller": controller.id,
        "controller_model": controller.robot.name,
        "gains": {k: _gain_json(v) for k, v in controller.gains.items()},
        "parameterization": getattr(getattr(controller, "param", None), "kind", None),
        "friction_feedforward": _feedforward_json(controller),
        "reference": getattr(reference, "name", type(reference).__name__),
        "method": opts.method,
        "dt": dt,
        "duration": n_steps * dt,
        "control_period": None if control_period is None else float(control_period),
        "theta0": theta0 if isinstance(theta0, str) else "array",
        "measurement": measurement.to_dict(),
        "payload_change": None if payload_change is None else payload_change.__dict__,
        "plant": plant_meta,  # plant hook
    }
    report = _progress(progress)
    try:
        try:
            if opts.method == "solve_ivp":
                _run_ivp(sim, x, n_steps, dt, every, rec, opts.rtol, opts.atol)
            else:
                _run_fixed(
                    sim,
                    x,
                    n_steps,
                    dt,
                    every,
                    rec,
                    opts.method,
                    payload_change,
                    report,
                    (period_steps, control_period),
                )
        except _NUMERIC_FAULTS as exc:
            # e.g. a singular matrix inside a law: the run has left the region where its numbers
            # mean anything; report it like any divergence (time of the last recorded sample)
            k = rec.k - 1
            t_f, x_f = (rec.t[k], rec.x[k].copy()) if k >= 0 else (0.0, x)
            raise SimulationDiverged(
                t_f, x_f, f"numerical fault ({type(exc).__name__}: {exc}) after this sample"
            ) from exc
    except SimulationDiverged as exc:
        _record_saturation(sim, meta)  # plant hook
        meta["loop"] = sim.loop
        meta["wall_time"] = time.perf_counter() - t_wall
        exc.result = rec.result(controller, meta, theta_star, Divergence(exc.t, exc.cause))
        if raise_on_divergence:
            raise
        return exc.result
    finally:
        report(None)
    _record_saturation(sim, meta)  # plant hook
    meta["loop"] = sim.loop
    meta["wall_time"] = time.perf_counter() - t_wall
    return rec.result(controller, meta, theta_star)


def _feedforward_json(controller) -> dict | None:
    """The law's friction feedforward B̂ṙ + F̂_c sgn(ṙ) (None: not applied)."""
    ff = getattr(controller, "friction_feedforward", None)
    if ff is None:
        return None
    return {"damping": ff.b.tolist(), "coulomb": ff.fc.tolist()}


def _record_saturation(sim, meta) -> None:  # plant hook
    if sim.saturation is not None:
        meta["saturation"] = sim.saturation.summary()


_NUMERIC_FAULTS = (np.linalg.LinAlgError, FloatingPointError, ZeroDivisionError, OverflowError)


def _integrator(integrator, method, record_every, rtol, atol) -> Integrator:
    """``integrator`` (default :class:`Integrator`) with the shorthand keywords given applied."""
    opts = integrator or Integrator()
    given: dict[str, Any] = {
        k: v
        for k, v in (
            ("method", method),
            ("record_every", record_every),
            ("rtol", rtol),
            ("atol", atol),
        )
        if v is not None
    }
    return replace(opts, **given) if given else opts


def _check_inputs(plant, controller, reference, duration, dt, opts: Integrator) -> None:
    if not isinstance(plant, Robot):
        raise ConfigError(f"plant must be a Robot, got {type(plant).__name__}")
    n = plant.n
    if controller.robot is plant or controller.robot.data is plant.data:
        raise ConfigError("the controller's model must be a separate Robot from the plant")
    if controller.n != n:
        raise ConfigError(f"controller built for {controller.n} joints, plant has {n}")
    if getattr(reference, "n", n) != n:
        raise ConfigError(f"reference has {reference.n} joints, plant has {n}")
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration must be a positive number of seconds, got {duration!r}")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0 < dt <= duration):
        raise ConfigError(f"dt must be in (0, duration], got {dt!r}")
    if opts.method == "solve_ivp" and not controller.is_smooth:
        raise ConfigError(
            f"{controller.id} has sgn() terms (a discontinuous right-hand side): integrate it "
            "with a fixed step (method='rk4' or 'euler'), or set its boundary_layer gain > 0"
        )


def _period_steps(control_period, dt: float, opts: Integrator) -> int | None:
    """Plant steps per control period Ts (None: continuous control); ConfigError if Ts is not an
    integer multiple of dt (within 10⁻⁹ relative) or the integrator is ``solve_ivp``."""
    if control_period is None:
        return None
    Ts = control_period
    if isinstance(Ts, bool) or not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ConfigError(f"control_period must be a positive number of seconds, got {Ts!r}")
    if opts.method == "solve_ivp":
        raise ConfigError(
            "control_period (sampled-data control) needs a fixed plant step: use method='rk4' "
            "or 'euler', not 'solve_ivp'"
        )
    m = round(Ts / dt)
    if m < 1 or abs(m * dt - Ts) > 1e-9 * Ts:
        raise ConfigError(
            f"control_period Ts = {Ts!r} s must be an integer multiple of the plant step "
            f"dt = {dt!r} s (dt ≤ Ts; Ts/dt = {Ts / dt:.12g})"
        )
    return int(m)


def _initial_state(plant, controller, reference, q0, v0, initial_error, theta0):
    """x(0) = [q(0), v(0), z(0)] and θ* (None for a law that does not adapt)."""
    n = plant.n
    r0, rd0, rdd0 = (np.array(x, dtype=float) for x in reference(0.0))
    err0 = np.zeros(n) if initial_error is None else _vec(initial_error, n, "initial_error")
    q_init = r0 + err0 if q0 is None else _vec(q0, n, "q0")
    v_init = rd0.copy() if v0 is None else _vec(v0, n, "v0")
    theta_hat0, theta_star = _theta_hat0(controller, plant, theta0)
    z_init = np.asarray(
        controller.initial_state(q_init, v_init, (r0, rd0, rdd0), theta_hat0), dtype=float
    )
    nz = controller.nz
    if z_init.shape != (nz,):
        raise ConfigError(f"{controller.id}.initial_state returned shape {z_init.shape}, not {nz}")
    return np.concatenate([q_init, v_init, z_init]), theta_star


def _gain_json(v):
    if isinstance(v, np.ndarray):
        if v.ndim == 1:  # a diagonal gain, stored as its diagonal
            return v.tolist()
        return np.diag(v).tolist() if np.all(v == np.diag(np.diag(v))) else v.tolist()
    return v


def _vec(x, n, name):
    a = np.asarray(x, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be {n} finite numbers, got {x!r}")
    return a.copy()


class _Loop:
    """The right-hand side of the closed loop: reference, sensor, law, plant.

    :meth:`stage` is the one right-hand side every integrator calls: sensor, then the law
    (``self.calc``, or the acceleration loop :meth:`_resolve_acceleration`), then the plant. The
    sampled-data mode replaces it by :meth:`held_stage` (the plant under the held τ) and
    evaluates the law in :meth:`sample` at the sample instants only. The plant's forward dynamics is
    :meth:`plant_acceleration` (the one place where the plant model is integrated: a plant with
    friction or effort limits changes it; the acceleration loop also uses M(q) and h(q, q̇)).

    Hot path (profiled, see docs/performance.md): one reference evaluation per distinct stage
    time, no validation, and one fused bound check per step (in :class:`_Monitor`).
    """

    def __init__(self, plant, controller, reference, sensor, disturbance, check):
        self.plant = plant
        self.model = plant.model
        self.data = plant.data
        self.law = controller
        self.calc = controller.calc
        self.ref = reference
        self.sensor = sensor
        self.dist = disturbance
        self.n = plant.n
        self.n2 = 2 * plant.n
        self.accel = "a" in controller.measures
        self.zero_n = np.zeros(self.n)
        self.zero_nz = np.zeros(controller.nz)
        # sampled-data mode (simulate's control_period): the held τ and measurement, and ż
        self.held: tuple[np.ndarray, Measurement] | None = None
        self.zdot_held = self.zero_nz
        self.monitor = _Monitor(plant, controller.nz, check)
        # two-entry cache of the reference, keyed by the exact float time; a Reference returns
        # fresh arrays, which are made read-only so that no law can alter a cached value
        self.ref_owned = isinstance(reference, Reference)
        self._t0 = self._t1 = math.nan
        self._r0 = self._r1 = None
        # plant hook: set by thesis_ctl.plant.attach (which may also replace self.calc and
        # self.plant_acceleration)
        #: which loop stepped the run: "python", "compiled" (thesis_ctl._native), or
        #: "compiled, computed torque inline" (the law evaluated in the compiled loop too)
        self.loop = "solve_ivp"
        self.friction = None  # _plant.JointFriction when the plant has friction
        self.saturation = None  # _plant.TorqueSaturation with torque_limits

    def set_plant(self, plant: Robot) -> None:
        self.plant, self.model, self.data = plant, plant.model, plant.data
        self.monitor.set_plant(plant)

    def reference(self, t: float):
        """(r, ṙ, r̈) at t, evaluated once per distinct t (read-only arrays: laws are pure)."""
        if t == self._t1:
            return self._r1
        if t == self._t0:
            return self._r0
        ref = self.ref(t)
        if self.ref_owned:
            for arr in ref:
                arr.flags.writeable = False
        self._t0, self._r0 = self._t1, self._r1
        self._t1, self._r1 = t, ref
        return ref

    def stage(self, t: float, x: np.ndarray, k: int, ref):
        """One evaluation of the closed loop at (t, x) in step k, ``ref`` = (r, ṙ, r̈) at t.

        Returns ``(ẋ, τ, u, q̈, meas, τ_d)``: τ the law's torque, u = τ + τ_d the plant's input.
        """
        n = self.n
        q = x[:n]
        v = x[n : self.n2]
        z = x[self.n2 :]
        meas = self.sensor(k, q, v)
        if self.dist is None:
            tau_d = self.zero_n
            if self.accel:
                a, tau, zdot = self._resolve_acceleration(t, q, v, z, meas, ref, tau_d, k)
                u = tau
            else:
                tau, zdot = self.calc(t, z, meas, ref)
                # τ + 0 = τ: skip the addition (a law returns a float array, by the contract)
                u = tau if type(tau) is np.ndarray and tau.dtype == np.float64 else tau + tau_d
                a = self.plant_acceleration(q, v, u)
        else:
            tau_d = np.asarray(self.dist(t), dtype=float)
            if self.accel:
                a, tau, zdot = self._resolve_acceleration(t, q, v, z, meas, ref, tau_d, k)
                u = tau + tau_d
            else:
                tau, zdot = self.calc(t, z, meas, ref)
                u = tau + tau_d
                a = self.plant_acceleration(q, v, u)
        return np.concatenate((v, a, zdot)), tau, u, a, meas, tau_d

    def sample(self, t: float, x: np.ndarray, k: int, ref) -> None:
        """Sampled-data mode: measure at the sample instant t (step k), evaluate the law once,
        and hold its τ (and ż, for the forward-Euler update of z at the next sample)."""
        n = self.n
        q = x[:n]
        v = x[n : self.n2]
        z = x[self.n2 :]
        meas = self.sensor(k, q, v)
        if self.accel:
            tau_d = self.zero_n if self.dist is None else np.asarray(self.dist(t), dtype=float)
            _, tau, zdot = self._resolve_acceleration(t, q, v, z, meas, ref, tau_d, k)
        else:
            tau, zdot = self.calc(t, z, meas, ref)
        tau = np.array(tau, dtype=float)  # a copy: the held value is the law's at t_k
        tau.flags.writeable = False
        self.held = (tau, meas)
        self.zdot_held = np.array(zdot, dtype=float)

    def held_stage(self, t: float, x: np.ndarray, k: int, ref):
        """:meth:`stage` of the sampled-data mode: the plant under the held τ, ż = 0 (z changes
        at the samples only). Same return values as :meth:`stage`."""
        n = self.n
        q = x[:n]
        v = x[n : self.n2]
        held = self.held
        assert held is not None, "sample() runs before the first held stage"
        tau, meas = held
        if self.dist is None:
            tau_d = self.zero_n
            u = tau
        else:
            tau_d = np.asarray(self.dist(t), dtype=float)
            u = tau + tau_d
        a = self.plant_acceleration(q, v, u)
        return np.concatenate((v, a, self.zero_nz)), tau, u, a, meas, tau_d

    def advance_state(self, x: np.ndarray, Ts: float) -> np.ndarray:
        """x with the law's state advanced over one period: z_{k+1} = z_k + Ts·ż_k."""
        x = x.copy()
        x[self.n2 :] += Ts * self.zdot_held
        return x

    def plant_acceleration(self, q: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The plant's forward dynamics q̈ = ABA(q, q̇, u) for the input torque u."""
        return pin.aba(self.model, self.data, q, v, u)

    def _resolve_acceleration(self, t, q, v, z, meas, ref, tau_d, k):
        """The acceleration-feedback loop solved exactly (see the module docstring)."""
        n_a = self.sensor.acceleration_noise(k)
        meas.a = self.zero_n
        tau0, _ = self.calc(t, z, meas, ref)
        T = np.asarray(self.law.dtau_da(t, z, meas, ref), dtype=float)
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(self.model, self.data, q, v)
        rhs = tau0 - h + tau_d
        if n_a is not None:
            rhs = rhs + T @ n_a
        try:
            if self.friction is None:
                a = np.linalg.solve(M - T, rhs)
            else:  # plant hook
                a = self.friction.solve(M - T, rhs, v)
        except np.linalg.LinAlgError:
            raise SimulationDiverged(
                t,
                np.concatenate([q, v, z]),
                "M − ∂τ/∂q̈ is singular: the acceleration loop has no solution",
            ) from None
        meas.a = a if n_a is None else a + n_a
        tau, zdot = self.calc(t, z, meas, ref)
        return a, tau, zdot


class _Monitor:
    """The divergence checks of a run, after every step (:meth:`verify`).

    Bounds on |q|, |q̇| (velocity limit × margin), |z| and finiteness in one fused comparison;
    M(q) positive definite for a plant not known to be physical; no energy gained in a step
    with no input power. Each raises :class:`~thesis_ctl.errors.SimulationDiverged`.
    """

    def __init__(self, plant: Robot, nz: int, check: DivergenceCheck):
        self.check = check
        self.n = n = plant.n
        self.nz = nz
        self.model, self.data = plant.model, plant.data
        self.check_M = not getattr(plant, "physical", False)
        vlim = plant.velocity_limit
        with np.errstate(over="ignore"):  # a pin.Model's "no limit" is the largest float
            self.vmax = np.where(np.isfinite(vlim), check.velocity_margin * vlim, check.max_abs_v)
        # |x_i| <= bound_i for every entry ⇔ finite and within every bound (NaN compares False;
        # an infinite bound is replaced by the largest float so that ±inf still fails).
        bound = np.concatenate(
            [np.full(n, float(check.max_abs_q)), self.vmax, np.full(nz, check.max_abs_z)]
        )
        big = np.finfo(float).max
        self.bound = np.where(np.isnan(bound), big, np.minimum(bound, big))
        self.nx = len(bound)
        self.energy_check = None  # plant hook: a thesis_ctl.plant.EnergyCheck

    def set_plant(self, plant: Robot) -> None:
        self.model, self.data = plant.model, plant.data
        self.check_M = self.check_M or not getattr(plant, "physical", False)

    def verify(self, t: float, x: np.ndarray, passive: tuple | None) -> None:
        """Raise SimulationDiverged if x is out of bounds (called once per step);
        ``passive`` = (t0, h, k, x0, x_mid) of a step with no input power, else None."""
        if _count_nonzero(np.abs(x) <= self.bound) != self.nx:
            self._diagnose(t, x, passive is not None)
        if self.check_M:
            M = pin.crba(self.model, self.data, x[: self.n])
            M = np.triu(M) + np.triu(M, 1).T
            try:
                np.linalg.cholesky(M)
            except np.linalg.LinAlgError:
                raise SimulationDiverged(
                    t, x, "plant mass matrix M(q) not positive definite"
                ) from None
        if passive is not None and self.energy_check is not None:
            # plant hook: the energy balance of the passive step (thesis_ctl.plant.EnergyCheck)
            self.energy_check(passive[0], passive[1], passive[2], passive[3], x, passive[4])

    def _diagnose(self, t: float, x: np.ndarray, passive: bool = False) -> None:
        """The bound checks one by one, in order, raising on the first that fails.

        The velocity bound is skipped in a step with no input power: a passive arm may really
        fall faster than its rated speed (a free fall is no divergence); there the energy
        balance of the step is the check that catches a numerical blow-up."""
        n = self.n
        if not np.all(np.isfinite(x)):
            bad = np.flatnonzero(~np.isfinite(x))
            raise SimulationDiverged(t, x, f"non-finite state (entries {bad[:6].tolist()})")
        q = x[:n]
        v = x[n : 2 * n]
        if np.abs(q).max(initial=0.0) > self.check.max_abs_q:
            raise SimulationDiverged(t, x, f"|q| > {self.check.max_abs_q:g}")
        over = np.flatnonzero(np.abs(v) > self.vmax)
        if len(over) and not passive:
            i = int(over[0])
            raise SimulationDiverged(
                t,
                x,
                f"|q̇[{i}]| = {abs(v[i]):.4g} beyond {self.vmax[i]:.4g} (velocity limit × margin)",
            )
        if self.nz and np.abs(x[2 * n :]).max() > self.check.max_abs_z:
            raise SimulationDiverged(t, x, f"controller state beyond {self.check.max_abs_z:g}")

    def energy(self, x: np.ndarray) -> float:
        """The plant's kinetic + potential energy at x, J."""
        n = self.n
        q, v = x[:n], x[n : 2 * n]
        return float(
            pin.computeKineticEnergy(self.model, self.data, q, v)
            + pin.computePotentialEnergy(self.model, self.data, q)
        )


class _Recorder:
    """Preallocated record of the stage-1 values of every recorded step.

    The state is stored as one row ``[q, v, z]``; with an ideal sensor (or no disturbance) the
    measured signals equal the true ones (or τ_d is zero), so those columns are filled once at
    the end instead of once per step.
    """

    def __init__(self, n_rec, n, nz, measures, *, exact_q=False, exact_v=False, no_dist=False):
        self.k = 0
        self.n = n
        self.nz = nz
        self.t = np.empty(n_rec)
        self.x = np.empty((n_rec, 2 * n + nz))
        self.a = np.empty((n_rec, n))
        self.r = np.empty((n_rec, n))
        self.rd = np.empty((n_rec, n))
        self.rdd = np.empty((n_rec, n))
        self.tau = np.empty((n_rec, n))
        self.exact_q, self.exact_v, self.no_dist = exact_q, exact_v, no_dist
        self.tau_d = None if no_dist else np.empty((n_rec, n))
        self.q_meas = None if exact_q else np.empty((n_rec, n))
        self.with_v = "v" in measures
        self.v_meas = np.empty((n_rec, n)) if self.with_v and not exact_v else None

    def add(self, t, x, tau, a, meas: Measurement, tau_d, ref):
        k = self.k
        self.t[k] = t
        self.x[k] = x
        self.a[k] = a
        self.r[k], self.rd[k], self.rdd[k] = ref
        self.tau[k] = tau
        if self.tau_d is not None:
            self.tau_d[k] = tau_d
        if self.q_meas is not None:
            self.q_meas[k] = meas.q
        if self.v_meas is not None:
            self.v_meas[k] = meas.v
        self.k += 1

    def result(
        self,
        controller: Controller,
        meta: dict,
        theta_star: np.ndarray | None,
        divergence: Divergence | None = None,
    ) -> SimulationResult:
        k, n = self.k, self.n
        X = self.x[:k]
        q = X[:, :n].copy()
        v = X[:, n : 2 * n].copy()
        if self.with_v:
            v_meas = v.copy() if self.v_meas is None else self.v_meas[:k].copy()
        else:
            v_meas = None
        return SimulationResult(
            t=self.t[:k].copy(),
            q=q,
            v=v,
            a=self.a[:k].copy(),
            r=self.r[:k].copy(),
            rd=self.rd[:k].copy(),
            rdd=self.rdd[:k].copy(),
            tau=self.tau[:k].copy(),
            tau_d=np.zeros((k, n)) if self.tau_d is None else self.tau_d[:k].copy(),
            q_meas=q.copy() if self.q_meas is None else self.q_meas[:k].copy(),
            v_meas=v_meas,
            z=X[:, 2 * n :].copy(),
            state_labels=controller.state_labels,
            state_slices={b: (s.start, s.stop) for b, s in controller.state_slices().items()},
            meta=meta,
            divergence=divergence,
            theta_star=theta_star,
        )


class _StageReferences:
    """(r, ṙ, r̈) at the stage times t_k, t_k + dt/2, t_k + dt of every step k, in chunks.

    A :class:`~thesis_ctl.trajectories.Reference` is evaluated with its vectorised
    ``evaluate`` over a chunk of steps at once (its signals have that one form, so the values
    equal ``ref(t)``'s bit for bit); any other callable is called once per distinct stage time.
    The stage times are the floats the step loop uses: ``k * dt``, ``k * dt + 0.5 * dt`` and
    ``k * dt + dt`` (the last is not always the next step's ``(k + 1) * dt``: both are kept).
    """

    def __init__(self, sim: _Loop, n_steps: int, dt: float, chunk: int = 512, rows: bool = True):
        self.sim = sim
        self.ref = sim.ref
        self.n = sim.n
        self.n_steps = n_steps
        self.dt = dt
        self.chunk = chunk
        self.k0 = 0
        self.k1 = 0
        self.rows: list = []
        #: the chunk as one read-only float array (3, m, 3, n): stage time × step × (r, ṙ, r̈)
        self.grid = np.zeros((3, 0, 3, sim.n))
        #: whether ``rows`` (the tuples of arrays a Python law receives) are built per chunk
        self.with_rows = rows
        self.vector = isinstance(self.ref, Reference) and getattr(self.ref, "n", None) == sim.n

    def at(self, k: int):
        """The three stage references of step k (read-only arrays)."""
        if not self.k0 <= k < self.k1:
            self._fill(k)
        if not self.with_rows:
            g = self.grid
            j = k - self.k0
            return (tuple(g[0, j]), tuple(g[1, j]), tuple(g[2, j]))
        return self.rows[k - self.k0]

    def _fill(self, k0: int) -> None:
        k1 = min(k0 + self.chunk, self.n_steps + 1)
        ks = np.arange(k0, k1, dtype=float)
        t0 = ks * self.dt
        times = np.concatenate((t0, t0 + 0.5 * self.dt, t0 + self.dt))
        m = k1 - k0
        if self.vector:
            grid = np.stack(self.ref.evaluate(times), axis=1)  # (3m, 3, n)
        else:
            grid = np.array([np.stack(self.sim.reference(float(t))) for t in times])
        grid.flags.writeable = False
        g = grid.reshape(3, m, 3, self.n)
        self.grid = g
        if self.with_rows:
            self.rows = [(tuple(g[0, j]), tuple(g[1, j]), tuple(g[2, j])) for j in range(m)]
        self.k0, self.k1 = k0, k1


def _run_fixed(
    sim: _Loop, x, n_steps, dt, every, rec, method, payload_change, report, sampling=(None, None)
):
    """The fixed-step loop; ``sampling`` = (plant steps per control period, Ts) or (None, None)
    for continuous control."""
    m, Ts = sampling
    native = _native_loop(sim, method, payload_change, rec)
    if native is not None:
        _run_native(native, sim, x, n_steps, dt, every, rec, method, report, sampling)
        return
    sim.loop = "python"
    stage = sim.stage
    verify = sim.monitor.verify
    add = rec.add
    refs = _StageReferences(sim, n_steps, dt).at
    nnz = _count_nonzero
    h2 = 0.5 * dt
    dt6 = dt / 6.0
    euler = method == "euler"
    fric = sim.friction  # plant hook
    if fric is not None:
        fric.start(x[sim.n : sim.n2])
    t = 0.0
    pending = payload_change
    for k in range(n_steps):
        t = k * dt
        if pending is not None and t >= pending.t - 1e-12:
            sim.set_plant(sim.plant.with_payload(pending.mass, pending.frame, pending.offset))
            pending = None
        r1, r2, r4 = refs(k)
        if m is not None and k % m == 0:  # a sample instant t_k
            if k:
                x = sim.advance_state(x, Ts)
            sim.sample(t, x, k, r1)
        k1, tau, u1, a, meas, tau_d = stage(t, x, k, r1)
        if k % every == 0:
            add(t, x, tau, a, meas, tau_d, r1)
        passive = None
        # a step with no input power (τ + τ_d ≡ 0 at every stage) must not gain energy
        if fric is not None:  # plant hook: friction's own step (thesis_ctl.plant)
            x1, us, x_mid = fric.step(sim, t, x, k1, k, dt, (r2, r4), euler)
            if not (nnz(u1) or any(nnz(u) for u in us)):
                passive = (t, dt, k, x, x_mid)
            x = fric.finish(sim.model, sim.data, x1)
        elif euler:
            if not nnz(u1):
                passive = (t, dt, k, x, x)
            x = x + dt * k1
        else:
            k2, _, u2, _, _, _ = stage(t + h2, x + h2 * k1, k, r2)
            k3, _, u3, _, _, _ = stage(t + h2, x + h2 * k2, k, r2)
            k4, _, u4, _, _, _ = stage(t + dt, x + dt * k3, k, r4)
            if not (nnz(u1) or nnz(u2) or nnz(u3) or nnz(u4)):
                passive = (t, dt, k, x, x)
            x = x + dt6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        verify(t + dt, x, passive)
        if (k & 255) == 0:
            report(k / n_steps)
    t_end = n_steps * dt
    r_end = refs(n_steps)[0]
    if m is not None and n_steps % m == 0:
        x = sim.advance_state(x, Ts)
        sim.sample(t_end, x, n_steps, r_end)
    _, tau, _, a, meas, tau_d = stage(t_end, x, n_steps, r_end)
    add(t_end, x, tau, a, meas, tau_d, r_end)


def _native_loop(sim: _Loop, method, payload_change, rec):
    """The compiled loop (:mod:`thesis_ctl._native`) if this run is of the kind it steps, else
    None: RK4 or Euler, the rigid plant or light viscous damping (no stick/slip step), no
    disturbance, no payload change, no acceleration feedback, exact positions (velocity noise is
    fine), a plant known to be physical. Any other run takes the Python loop below."""
    if method not in ("rk4", "euler") or sim.friction is not None or sim.dist is not None:
        return None
    if payload_change is not None or sim.accel or sim.monitor.check_M:
        return None
    sensor = sim.sensor
    if type(sensor) is not Sensor or not sensor.exact_q or rec.q_meas is not None:
        return None
    if rec.tau_d is not None:
        return None
    stage = getattr(sim.stage, "__func__", None)
    if stage is not _Loop.stage and stage is not _Loop.held_stage:
        return None
    pa = sim.plant_acceleration
    if (
        getattr(pa, "__func__", None) is not _Loop.plant_acceleration
        and getattr(pa, "damping", None) is None
    ):
        return None
    return _native.load()


_NO_LAW = (None,) * 24  # items 31–54 of the compiled loop's context, unused by kind 0


def _law_method(calc: Any, law: Controller, cls: Any):
    """(B̂, F̂_c) if ``calc`` is ``cls.calc`` of ``law`` with its friction feedforward, (None,
    None) if it is ``cls.calc`` alone, else False (wrapped otherwise, e.g. by a saturation)."""
    if isinstance(calc, FrictionFeedforward) and calc.law is law:
        if calc._calc is not cls.calc:
            return False
        return tuple(np.ascontiguousarray(a, dtype=float) for a in (calc.b, calc.fc))
    if getattr(calc, "__func__", None) is cls.calc and calc.__self__ is law:
        return (None, None)
    return False


def _native_law(sim: _Loop, meas) -> tuple:
    """The compiled loop's law, as items 30–54 of its context: kind 0 calls ``sim.calc``; kind 1
    evaluates computed torque and kind 2 Berghuis's law (base or full parameterization) in the
    loop itself — the operations of :meth:`ComputedTorque.calc` / :meth:`Berghuis.calc` and of
    :func:`thesis_ctl.inertia.slotine_li_kernel`, in order, with the friction feedforward if
    installed; Pinocchio and the matrix products through the same Python calls."""
    generic = (0, *_NO_LAW, False)
    law = sim.law
    n = sim.n
    if not sim.sensor.with_v:
        return generic
    kind = type(law)
    if kind is ComputedTorque:
        ff = _law_method(sim.calc, law, ComputedTorque)
        if ff is False:
            return generic
        kp, kd = (np.ascontiguousarray(g, dtype=float) for g in (law._kp, law._kd))
        if kp.shape != (n,) or kd.shape != (n,):
            return generic
        head = (1, pin.rnea, law.robot.model, law.robot.data, kp, kd, *ff, np.zeros(n))
        return (*head, tuple(m.v for m in meas), *(None,) * 15, False)
    if kind is Berghuis:
        return _native_berghuis(sim, law, meas) or generic
    return generic


def _native_berghuis(sim: _Loop, law: Any, meas) -> tuple | None:
    ff = _law_method(sim.calc, law, Berghuis)
    if ff is False:
        return None
    n, p = sim.n, law.p
    param = law.param
    if type(param) is BaseParameterization:
        idx = np.ascontiguousarray(param.idx, dtype=np.int64)
        if idx.shape != (p,):
            return None
    elif type(param) is StandardParameterization:
        idx = None
        if p != 11 * n:
            return None
    else:
        return None
    if "regress" in vars(param) or param.robot.model.nv != n or param.robot.model.nq != n:
        return None
    k1, k2, kg = (np.ascontiguousarray(g, dtype=float) for g in (law._k1, law._k2, law._kg))
    if k1.shape != (n,) or k2.shape != (n,) or kg.shape != (p,):
        return None
    known = np.ascontiguousarray(param._zero, dtype=float)
    if known.shape != (n,):
        return None
    model, data = param.robot.model, param.robot.data
    zero = np.zeros(n)
    Y = pin.computeJointTorqueRegressor(model, data, pin.neutral(model), zero, zero)
    if not (Y.dtype == np.float64 and Y.flags.c_contiguous and Y.shape == (n, 10 * n)):
        return None
    # W in the memory order of the Python law's (numpy's fancy index Y[:, idx] gives Fortran
    # order, Y itself C order): W θ̂ and Wᵀ S are then the same BLAS calls
    W0 = param.regress(zero, zero, zero, zero)[0]
    if W0.shape != (n, p) or W0.dtype != np.float64:
        return None
    if W0.flags.c_contiguous:
        fortran = False
    elif W0.flags.f_contiguous:
        fortran = True
    else:
        return None
    W = np.zeros((n, p), order="F" if fortran else "C")
    return (
        2,
        pin.computeJointTorqueRegressor,
        model,
        data,
        k1,
        k2,
        *ff,
        None,
        tuple(m.v for m in meas),
        kg,
        float(law._lam0),
        idx,
        W,
        W.T,
        np.matmul,
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        known,
        float(_INV_SQRT8),
        int(p),
        fortran,
    )


def _run_native(mod, sim: _Loop, x, n_steps, dt, every, rec, method, report, sampling):
    """:func:`_run_fixed`'s loop stepped by the compiled kernel (same operations, same order)."""
    m, Ts = sampling
    n, nz, n2 = sim.n, sim.law.nz, sim.n2
    nx = n2 + nz
    sensor = sim.sensor
    pa: Any = sim.plant_acceleration
    damping = None if getattr(pa, "__func__", None) is _Loop.plant_acceleration else pa.damping
    X = np.array(x, dtype=float)
    S = np.zeros((4, nx))
    X0 = np.zeros(nx)
    noise = None if sensor.v_noise is None else np.ascontiguousarray(sensor.v_noise, dtype=float)
    VM = np.zeros((4, n))
    meas = []
    for j in range(4):
        if not sensor.with_v:
            vm = None
        else:
            vm = S[j, n:n2] if noise is None else VM[j]
        meas.append(Measurement(S[j, :n], vm, None))
    HT = np.zeros(n)
    ZH = np.zeros(nz)
    U = np.zeros(n)
    rec_k = np.array([rec.k], dtype=np.int64)
    n_rec = len(rec.t)
    record = (rec.t, rec.x, rec.a, rec.r, rec.rd, rec.rdd, rec.tau, rec.v_meas, n_rec)
    ctx = (
        sim.calc,
        pin.aba,
        sim.model,
        sim.data,
        np.asarray,
        tuple(S[j, n2:] for j in range(4)),
        tuple(meas),
        tuple(S[j, :n] for j in range(4)),
        tuple(S[j, n:n2] for j in range(4)),
        U,
        n,
        nz,
        int(every),
        0 if m is None else int(m),
        method == "euler",
        float(dt),
        0.0 if Ts is None else float(Ts),
        X,
        S,
        X0,
        None if damping is None else np.ascontiguousarray(damping, dtype=float),
        sim.monitor.bound,
        VM,
        noise,
        HT,
        ZH,
        record,
        rec_k,
        0 if noise is None else len(noise),
        U,
        *_native_law(sim, meas),
    )
    sim.loop = "compiled" + {0: "", 1: ", computed torque inline", 2: ", berghuis inline"}[ctx[30]]

    inline = ctx[30] != 0
    refs = _StageReferences(sim, n_steps, dt, rows=not inline)
    run = mod.run
    verify = sim.monitor.verify

    def sync_held() -> None:
        """The sampled-data hold of the Python side (sim.held, sim.zdot_held) from the kernel's
        buffers: for the energy check's step doubling and the last recorded stage."""
        sim.zdot_held = ZH.copy()
        tau_h = HT.copy()
        tau_h.flags.writeable = False
        v_h = VM[0].copy() if sensor.with_v and noise is not None else None
        sim.held = (tau_h, Measurement(S[0, :n].copy(), v_h, None))

    k = 0
    try:
        while k < n_steps:
            refs.at(k)
            stop = k + 1 if (k & 255) == 0 else (k | 255) + 1
            stop = min(stop, refs.k1, n_steps)
            k, code = run(ctx, k, stop, None if inline else refs.rows, refs.k0, refs.grid)
            j = k - 1
            if code:
                if m is not None:
                    sync_held()
                t = j * dt
                x0 = X0.copy()
                verify(t + dt, X.copy(), (t, dt, j, x0, x0) if code == 1 else None)
            if (j & 255) == 0:
                report(j / n_steps)
    finally:
        rec.k = int(rec_k[0])
    if m is not None:
        sync_held()  # for the last recorded stage below
    x = X.copy()
    t_end = n_steps * dt
    r_end = refs.at(n_steps)[0]
    if m is not None and n_steps % m == 0:
        x = sim.advance_state(x, Ts)
        sim.sample(t_end, x, n_steps, r_end)
    _, tau, _, a, meas_end, tau_d = sim.stage(t_end, x, n_steps, r_end)
    rec.add(t_end, x, tau, a, meas_end, tau_d, r_end)


def _run_ivp(sim: _Loop, x0, n_steps, dt, every, rec, rtol, atol):
    from scipy.integrate import solve_ivp

    t_end = n_steps * dt
    t_eval = np.arange(0, n_steps + 1, every) * dt
    if t_eval[-1] < t_end - 1e-12:
        t_eval = np.append(t_eval, t_end)

    def f(t, x):
        return sim.stage(t, x, min(int(t / dt), n_steps), sim.reference(t))[0]

    sol = solve_ivp(f, (0.0, t_end), x0, method="RK45", t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise SimulationDiverged(sol.t[-1] if len(sol.t) else 0.0, x0, f"solve_ivp: {sol.message}")
    for i, t in enumerate(sol.t):
        x = sol.y[:, i]
        sim.monitor.verify(t, x, None)
        ref = sim.reference(t)
        _, tau, _, a, meas, tau_d = sim.stage(t, x, min(round(t / dt), n_steps), ref)
        rec.add(t, x, tau, a, meas, tau_d, ref)


def _progress(progress):
    if progress is False or progress is None:
        return lambda frac: None
    if callable(progress):
        return lambda frac: progress(1.0 if frac is None else frac)
    from tqdm import tqdm

    bar = tqdm(total=100, unit="%", leave=False, dynamic_ncols=True)

    def report(frac):
        target = 100 if frac is None else int(100 * frac)
        if target > bar.n:
            bar.update(target - bar.n)
        if frac is None:
            bar.close()

    return report
