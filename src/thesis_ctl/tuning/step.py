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
confirmed by a probe: a 0.3 s run on the law's own model from θ̂(0) = 0, halving the step (at
most twice, not below 25 µs) until it does not diverge (if it still does, the step is not the
cause and the linear-mode step stands). With a boundary layer w the saturation's slope λ₁/w
is a real, stiff mode and enters (the "λ1·dt/w ≲ 2" rule of the observer laws).
"""

from __future__ import annotations

import numpy as np

from thesis_ctl.controllers.base import Controller, Measurement
from thesis_ctl.tuning.bounds import sample_configurations

__all__ = ["RK4_RADIUS", "closed_loop_jacobian", "fastest_mode", "resolve_dt", "safe_dt"]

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


#: length (s) and halvings of the probe run of a discontinuous law
PROBE_DURATION = 0.3
PROBE_HALVINGS = 2
#: the probe does not go below this step
PROBE_FLOOR = 2.5e-5


def _probe(controller: Controller, dt: float, dt_min: float) -> float:
    """For a law with sgn switching no eigenvalue bounds the step: run it on its own model
    (plant = model, θ̂(0) = 0, the default reference) for PROBE_DURATION s and halve the step,
    at most PROBE_HALVINGS times (not below PROBE_FLOOR), until the run does not diverge; if it
    still diverges the step is not the cause, and the linear-mode step is returned."""
    from thesis_ctl.simulate import simulate
    from thesis_ctl.tuning.references import reference_for

    plant = controller.robot.copy()
    ref = reference_for(plant)
    first = dt
    for _ in range(PROBE_HALVINGS + 1):
        res = simulate(
            plant,
            controller,
            ref,
            duration=PROBE_DURATION,
            dt=dt,
            theta0="zero",
            raise_on_divergence=False,
            record_every=max(1, round(1e-3 / dt)),
        )
        if not res.diverged:
            return dt
        if dt / 2.0 < max(dt_min, PROBE_FLOOR):
            break
        dt = dt / 2.0
    return first  # a smaller step does not help: the divergence is not the step's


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
    key = (
        type(controller).__name__,
        controller.robot.parameters().tobytes(),
        repr(sorted((k, np.asarray(v).tobytes()) for k, v in controller.gains.items())),
        getattr(controller, "friction_feedforward", None) is not None,  # its probe's loop
        margin,
        dt_max,
        dt_min,
    )
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    lam = fastest_mode(controller)
    dt = dt_max if lam <= 0.0 else min(dt_max, RK4_RADIUS / (margin * lam))
    dt = max(dt_min, dt)
    if not controller.smooth:
        dt = _probe(controller, dt, dt_min)
    e = int(np.floor(np.log10(dt))) - 1
    dt = float(f"{np.floor(dt / 10.0**e):.0f}e{e}")
    _CACHE[key] = dt
    return dt


def resolve_dt(controller: Controller, dt: float | None, *, warn=None) -> float:
    """The step a command uses: ``dt`` if given, else :func:`safe_dt`.

    A given ``dt`` beyond the safe step is kept, with a warning (through ``warn``, default
    stderr) naming the safe step.
    """
    import sys

    safe = safe_dt(controller)
    if dt is None:
        return safe
    if dt > safe * (1.0 + 1e-9):
        msg = (
            f"thesis-ctl: warning: --dt {dt:g} exceeds the safe step {safe:g} s of "
            f"{controller.id} on {controller.robot.name} (RK4 against its fastest closed-loop "
            f"mode, {fastest_mode(controller):.4g} 1/s); the run may diverge"
        )
        (warn or (lambda m: print(m, file=sys.stderr)))(msg)
    return dt
