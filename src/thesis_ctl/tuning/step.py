"""The integration step from the arm, the law and its gains (issue 11, item 4).

RK4 is stable for hλ inside its stability region, which contains the disc |hλ| ≤ 2.6 around
the real and imaginary axes' reach (2.785 on the negative real axis, 2.828 on the imaginary
one). :func:`safe_dt` linearises the closed loop law + controller's model (plant = model, the
nominal case) by central differences of the full right-hand side d/dt [q, v, z] (θ̂ and the
observer states included) at the home posture and a few sampled configurations, on a moving
reference, and returns

    dt = RK4_RADIUS / (margin · max |λ|),   capped at ``dt_max`` (the recording step).

For a law with a hard sgn (no boundary layer) the linearisation is taken off the switching
surface (the observer estimates offset by a small deterministic amount): it captures the linear
observer and controller modes; the switching itself chatters with amplitude ∝ dt, which no
eigenvalue describes, so for every law with sgn terms (``smooth = False``) the step is then
confirmed by a probe (:func:`probe_step`): a PROBE_DURATION = 0.5 s run on the law's own model
(plant = model, its friction included; an adaptive law from θ̂(0) = θ*), on the default
reference, halving the step (not below 25 µs) until the run neither diverges nor tracks worse
than PROBE_TOLERANCE = 2 % (worst joint). The chattering's error shrinks with dt; an error that
does not (a halving that leaves more than 80 % of it, e.g. an adaptation transient) is not the
step's, and the larger step stands; if every step diverges the step is not the cause either,
and the linear-mode step stands. The margin (errata G2): a step whose double diverged is not
taken; the probe halves once more (the FR3's observer_signsign passed its 0.5 s probe at 0.25
ms after 0.5 ms diverged, and its 3 s run diverged at 2.09 s at that step). With a boundary
layer w the saturation's slope λ₁/w is a real, stiff mode and enters (the "λ1·dt/w ≲ 2" rule of
the observer laws).

Why an error tolerance, not divergence alone (errata G2): at 1 ms the sliding-observer
laws' chattering grows slowly on light arms and diverged after the old 0.3 s divergence-only
probe had passed (observer_extended on the double pendulum at 0.53 s, finger_edu at 1.16 s with
0.5 ms, so100 at 2.7 s with 0.25 ms; so101 needed 0.125 ms, three halvings, more than the old
two). Their error after 0.5 s already shows it (23.7 %, 2.5 %, 10.9 %).
"""

from __future__ import annotations

import math
from contextlib import nullcontext

import numpy as np

from thesis_ctl.controllers.base import Controller, Measurement
from thesis_ctl.tuning.bounds import model_key, sample_configurations

__all__ = [
    "RK4_RADIUS",
    "closed_loop_jacobian",
    "diverged_at_every_step",
    "fastest_mode",
    "probe_step",
    "probe_trace",
    "resolve_dt",
    "safe_dt",
]

#: |hλ| inside which RK4 is stable along both axes (a little inside 2.785 and 2.828)
RK4_RADIUS = 2.6


def _rhs(law: Controller, x: np.ndarray, ref) -> np.ndarray:
    robot = law.robot
    n = law.n
    q, v, z = x[:n], x[n : 2 * n], x[2 * n :]
    meas = Measurement(q, v if "v" in law.measures else None)
    if "a" in law.measures:
        meas.a = np.zeros(n)
        tau0, _ = law.calc(0.0, z, meas, ref)
        T = np.asarray(law.dtau_da(0.0, z, meas, ref), dtype=float)
        a = np.linalg.solve(robot.M(q) - T, tau0 - robot.nle(q, v))
        meas.a = a
        _, zdot = law.calc(0.0, z, meas, ref)
    else:
        tau, zdot = law.calc(0.0, z, meas, ref)
        a = robot.aba(q, v, tau)
    return np.concatenate([v, a, zdot])


def closed_loop_jacobian(law: Controller, q: np.ndarray, *, rel: float = 1e-6) -> np.ndarray:
    """∂/∂x of the closed loop's d/dt [q, v, z] at (q, v = u, z(0) with θ̂ = θ*(model)), on the
    reference (r, ṙ, r̈) = (q, u, u) with a fixed moderate u (0.5 rad/s scale), so that the
    adaptation modes (k_g Yᵀ…Y, Y with velocity and acceleration columns) are seen. Central
    differences with step ``rel``·max(1, |x_k|)."""
    n = law.n
    u = 0.5 * np.cos(np.arange(n) + 0.5)  # a fixed, moderate reference velocity/acceleration
    ref = (q.copy(), u, u)
    theta = None
    if getattr(law, "adaptive", False) and hasattr(law, "theta_star"):
        try:
            theta = np.asarray(law.theta_star(law.robot), dtype=float)
        except Exception:  # a parameterisation without θ* for its own model: start at zero
            theta = None
    z0 = np.asarray(law.initial_state(q, np.zeros(n), ref, theta), dtype=float)
    if not law.smooth and float(law.gains.get("boundary_layer", 0.0) or 0.0) == 0.0:
        # off the switching surface x̃1 = 0: a fixed, small offset of the state
        z0 = z0 + 1e-3 * np.cos(np.arange(z0.size) + 1.0)
    x0 = np.concatenate([q, u, z0])
    idx = np.arange(x0.size)
    J = np.empty((idx.size, idx.size))
    # on the switching surface (a boundary layer: z0 is not offset) a unit-vector relay (the
    # sliding-observer laws' v) has no slope to linearise: it is left out (the probe checks it)
    relay_off = getattr(law, "without_relay", None)
    on_surface = float(law.gains.get("boundary_layer", 0.0) or 0.0) > 0.0
    with relay_off() if relay_off is not None and on_surface else nullcontext():
        for col, k in enumerate(idx):
            h = rel * max(1.0, abs(x0[k]))
            xp, xm = x0.copy(), x0.copy()
            xp[k] += h
            xm[k] -= h
            J[:, col] = ((_rhs(law, xp, ref) - _rhs(law, xm, ref)) / (2.0 * h))[idx]
    return J


def fastest_mode(law: Controller, *, n_samples: int = 4, seed: int = 0) -> float:
    """max |λ| of :func:`closed_loop_jacobian` over home, centre and ``n_samples`` samples."""
    qs = sample_configurations(law.robot, n_samples, seed)
    worst = 0.0
    for q in qs:
        J = closed_loop_jacobian(law, q)
        if not np.all(np.isfinite(J)):
            continue
        worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(J)))))
    return worst


_CACHE: dict[tuple, float] = {}


#: length (s) of the probe run of a discontinuous law, and the most halvings it tries
PROBE_DURATION = 0.5
PROBE_HALVINGS = 6
#: the probe does not go below this step
PROBE_FLOOR = 2.5e-5
#: worst-joint tracking error (%) a probe run must stay within
PROBE_TOLERANCE = 2.0
#: a halving that keeps more than this share of the error shows the error is not the step's
PROBE_NO_GAIN = 0.8

#: (dt, worst error % or inf for a divergence) of each probe run, by safe_dt's cache key
_TRACE: dict[tuple, list[tuple[float, float]]] = {}


def probe_step(controller: Controller, dt: float, dt_min: float = 0.0) -> tuple[float, list]:
    """The step of a law with sgn switching, confirmed by runs (module docstring).

    Runs the law on its own model (plant = model; an adaptive law from θ̂(0) = θ*, so that the
    error is the step's, not the adaptation's; the default reference) for
    PROBE_DURATION s at ``dt``, ``dt``/2, … (not below PROBE_FLOOR or ``dt_min``) and returns
    the first step whose run neither diverges nor tracks worse than PROBE_TOLERANCE %; a
    halving that leaves more than PROBE_NO_GAIN of the error returns the larger step (the error
    is not the step's), and if every run diverges ``dt`` itself. The margin: a step whose double
    diverged is not returned while a smaller one has been probed, and a passing one is halved
    once more and that step run too (it is taken if it passes, or stops the search by the no-gain
    rule; the passing step stands only if the floor stops the halving). Also returns the trace
    [(dt, worst error % or inf), ...].
    """
    from thesis_ctl.metrics import thesis_metrics
    from thesis_ctl.simulate import simulate
    from thesis_ctl.tuning.references import reference_for

    plant = controller.robot.copy()
    ref = reference_for(plant)
    trace: list[tuple[float, float]] = []
    for _ in range(PROBE_HALVINGS + 1):
        res = simulate(
            plant,
            controller,
            ref,
            duration=PROBE_DURATION,
            dt=dt,
            theta0="true" if getattr(controller, "adaptive", False) else "zero",
            raise_on_divergence=False,
            record_every=max(1, round(1e-3 / dt)),
        )
        err = math.inf if res.diverged else max(thesis_metrics(res)["tracking_error_pct"])
        trace.append((dt, err))
        edge = len(trace) > 1 and math.isinf(trace[-2][1])  # twice this step diverged
        if err <= PROBE_TOLERANCE and not edge:
            return dt, trace
        if len(trace) > 1 and math.isfinite(trace[-2][1]) and err > PROBE_NO_GAIN * trace[-2][1]:
            # halving did not help: the error is not the step's, and the larger step stands,
            # unless twice that step diverged: then this one, for the margin
            larger_at_edge = len(trace) > 2 and math.isinf(trace[-3][1])
            return (dt if larger_at_edge else trace[-2][0]), trace
        if dt / 2.0 < max(dt_min, PROBE_FLOOR):
            break
        dt = dt / 2.0
    finite = [d for d, e in trace if math.isfinite(e)]
    return (finite[-1] if finite else trace[0][0]), trace


def probe_trace(
    controller: Controller, *, margin: float = 2.0, dt_max: float = 1e-3, dt_min: float = 1e-6
) -> list[tuple[float, float]]:
    """The probe runs behind :func:`safe_dt` of this law, with the same arguments ([] for a
    smooth law)."""
    safe_dt(controller, margin=margin, dt_max=dt_max, dt_min=dt_min)
    return list(_TRACE.get(_key(controller, margin, dt_max, dt_min), []))


def _key(controller: Controller, margin: float, dt_max: float, dt_min: float) -> tuple:
    return (
        type(controller).__name__,
        # the linearisation's samples and the probe's reference come from the joint box
        model_key(controller.robot),
        repr(sorted((k, np.asarray(v).tobytes()) for k, v in controller.gains.items())),
        getattr(controller, "friction_feedforward", None) is not None,  # its probe's loop
        margin,
        dt_max,
        dt_min,
    )


def safe_dt(
    controller: Controller, *, margin: float = 2.0, dt_max: float = 1e-3, dt_min: float = 1e-6
) -> float:
    """The largest step RK4 integrates ``controller`` with, from its fastest linear mode.

    Parameters
    ----------
    controller
        A law built on its model (it carries the model and its gains).
    margin
        Safety factor on the stability radius (default 2: |dt·λ| ≤ 1.3).
    dt_max
        Cap (default 1 ms, the recording step of the CLI), also the result for a loop with no
        fast mode.
    dt_min
        Floor (a smaller step is returned as dt_min; :func:`fastest_mode` tells why).

    Returns
    -------
    float
        The step in s, rounded down to 2 significant digits. Cached per law, model and gains.
    """
    key = _key(controller, margin, dt_max, dt_min)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    lam = fastest_mode(controller)
    dt = dt_max if lam <= 0.0 else min(dt_max, RK4_RADIUS / (margin * lam))
    dt = max(dt_min, dt)
    if not controller.smooth:
        dt, _TRACE[key] = probe_step(controller, dt, dt_min)
    e = int(np.floor(np.log10(dt))) - 1
    dt = float(f"{np.floor(dt / 10.0**e):.0f}e{e}")
    _CACHE[key] = dt
    return dt


def diverged_at_every_step(trace: list[tuple[float, float]]) -> bool:
    """Whether every run of a probe trace (:func:`probe_trace`) diverged: the law's gains, not
    its step, fail on its own model (False for an empty trace, a smooth law)."""
    return bool(trace) and all(math.isinf(e) for _, e in trace)


def resolve_dt(controller: Controller, dt: float | None, *, warn=None) -> float:
    """The step a command uses: ``dt`` if given, else :func:`safe_dt`.

    A given ``dt`` beyond the safe step is kept, with a warning (through ``warn``, default
    stderr) naming the safe step. A law whose every probe run diverged on its own model gets a
    warning too: its gains, not the step, are at fault there.
    """
    import sys

    say = warn or (lambda m: print(m, file=sys.stderr))
    safe = safe_dt(controller)
    trace = probe_trace(controller)  # cached: the runs behind `safe`
    if diverged_at_every_step(trace):
        msg = (
            f"thesis-ctl: warning: {controller.id} on {controller.robot.name} diverged on its own "
            f"model at every probed step ({trace[0][0]:.2g} down to {trace[-1][0]:.2g} s, runs "
            f"of {PROBE_DURATION:g} s): the gains, not the step, fail on this arm "
            "(`thesis-ctl gains` shows the probe and the conditions)"
        )
        say(msg)
    if dt is None:
        return safe
    if dt > safe * (1.0 + 1e-9):
        why = (
            "its sgn terms' probe runs on the model, `thesis-ctl gains` shows them"
            if not controller.smooth
            else f"RK4 against its fastest closed-loop mode, {fastest_mode(controller):.4g} 1/s"
        )
        msg = (
            f"thesis-ctl: warning: --dt {dt:g} exceeds the safe step {safe:g} s of "
            f"{controller.id} on {controller.robot.name} ({why}); the run may diverge"
        )
        say(msg)
    return dt
