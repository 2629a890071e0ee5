"""Measure the plant's joint friction on z1 and xarm7 (the numbers in docs/plant.md).

For each arm, zero torque from the home posture:

* stiffness: max_i dt·b_i·(M⁻¹)_ii at dt = 1 ms (explicit RK4 is stable up to ≈ 2.8);
* naive: explicit RK4 with −B q̇ added to the stages (pin.aba) at 1 ms, does it blow up?
* accuracy: thesis_ctl (Coulomb set to 0) against solve_ivp (Radau, rtol 1e-11) of
  M q̈ = −C q̇ − g − B q̇ from pin.crba / pin.nle, over 0.5 s at dt = 1 ms and 0.1 ms;
* effect: max |q_friction − q_ideal| over 2 s at 1 ms, full URDF friction (damping + Coulomb);
* stability: 2 s at 1 ms with friction from a random spin, energy never grows (checked) and
  the wall time per step;
* cost: computed_torque over 1 s at 1 ms with and without friction, wall time per step.

Usage: ``python scripts/plant_damping.py [--quick]`` (``--quick``: skip the 0.1 ms run).
"""

from __future__ import annotations

import sys
import time

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from thesis_ctl import load_robot, simulate
from thesis_ctl.controllers import Controller, make
from thesis_ctl.simulate import DivergenceCheck
from thesis_ctl.trajectories import constant, quintic

FREE = DivergenceCheck(velocity_margin=1e6, max_abs_v=1e6)


class Zero(Controller):
    id = "zero"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        return np.zeros(self.n), np.zeros(0)


def rhs(model, data, B):
    n = model.nv

    def f(t, x):
        q, v = x[:n], x[n:]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        return np.concatenate([v, np.linalg.solve(M, -pin.nle(model, data, q, v) - B * v)])

    return f


def naive_rk4(model, data, B, x, dt, steps):
    n = model.nv

    def f(x):
        return np.concatenate([x[n:], pin.aba(model, data, x[:n], x[n:], -B * x[n:])])

    for k in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(x)) or np.abs(x).max() > 1e6:
            return k * dt
    return None


def lie_split(model, data, B, x, dt, steps):
    """First-order split: an RK4 step of the rigid body, then the exact damping flow
    q̇ ← exp(−h M(q)⁻¹ B) q̇ at the new q (what a damping treatment first order in h gives)."""
    from scipy.linalg import expm

    n = model.nv
    zero = np.zeros(n)

    def f(x):
        return np.concatenate([x[n:], pin.aba(model, data, x[:n], x[n:], zero)])

    out = [x[:n].copy()]
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        M = pin.crba(model, data, x[:n])
        M = np.triu(M) + np.triu(M, 1).T
        x[n:] = expm(-dt * np.linalg.solve(M, np.diag(B))) @ x[n:]
        out.append(x[:n].copy())
    return np.array(out)


def main(quick: bool) -> None:
    for name in ("z1", "xarm7"):
        robot = load_robot(name)
        n = robot.n
        q0 = robot.q_home.copy()
        B = robot.damping
        Minv = np.linalg.inv(robot.M(q0))
        print(f"== {name}: damping {B.tolist()}, Coulomb {robot.friction.tolist()}")
        print(f"  stiffness max dt·b·(M⁻¹)ii at 1 ms = {(1e-3 * B * np.diag(Minv)).max():.3g}")
        model = robot.model.copy()
        data = model.createData()
        blow = naive_rk4(model, data, B, np.concatenate([q0, np.zeros(n)]), 1e-3, 500)
        print(
            "  naive RK4 with damping in the stages at 1 ms: "
            + (f"blows up at t = {blow:.3f} s" if blow is not None else "stable over 0.5 s")
        )
        damped = robot.copy()
        damped.model.friction = np.zeros(n)
        t_eval = np.arange(501) * 1e-3
        sol = solve_ivp(
            rhs(model, data, B),
            (0, 0.5),
            np.concatenate([q0, np.zeros(n)]),
            method="Radau",
            rtol=1e-11,
            atol=1e-12,
            t_eval=t_eval,
        )
        for dt in (1e-3,) if quick else (1e-3, 1e-4):
            res = simulate(
                damped,
                Zero(damped.copy()),
                constant(q0),
                duration=0.5,
                dt=dt,
                q0=q0,
                record_every=round(1e-3 / dt),
                check=DivergenceCheck(energy_tol=np.inf),
            )
            err = np.abs(res.q - sol.y[:n].T).max()
            print(f"  damping only vs solve_ivp, 0.5 s at dt = {dt:g}: max |Δq| = {err:.2e} rad")
            if dt == 1e-4:
                lie = lie_split(model, data, B, np.concatenate([q0, np.zeros(n)]), dt, 5000)
                err = np.abs(lie[::10] - sol.y[:n].T).max()
                print(f"  first-order split (RK4 + exact damping flow) at 0.1 ms: {err:.2e} rad")
        kw = dict(duration=2.0, dt=1e-3, q0=q0, check=FREE)
        real = simulate(robot, Zero(robot.copy()), constant(q0), **kw)
        ideal = simulate(robot, Zero(robot.copy()), constant(q0), friction=False, **kw)
        print(
            "  2 s free motion, URDF friction vs ideal plant: max |Δq| = "
            f"{np.abs(real.q - ideal.q).max():.3g} rad (ideal max |q̇| {np.abs(ideal.v).max():.3g},"
            f" with friction {np.abs(real.v).max():.3g} rad/s)"
        )
        rng = np.random.default_rng(0)
        q1 = q0 + rng.uniform(-0.5, 0.5, n)
        v1 = rng.uniform(-2.0, 2.0, n)
        t0 = time.perf_counter()
        spin = simulate(
            robot, Zero(robot.copy()), constant(q0), duration=2.0, dt=1e-3, q0=q1, v0=v1, check=FREE
        )
        wall = time.perf_counter() - t0
        E = [
            robot.kinetic_energy(q, v) + robot.potential_energy(q)
            for q, v in zip(spin.q, spin.v, strict=True)
        ]
        print(
            f"  2 s from a spin at 1 ms: not diverged, energy {E[0]:.6g} → {E[-1]:.6g} J, "
            f"max step-to-step rise {np.diff(E).max():.2e} J; {1e3 * wall / 2000:.2f} ms/step "
            "(energy check on: every step is passive)"
        )
        law = make("computed_torque", robot.copy())
        ref = quintic(q0, q0 + 0.3, 1.0)
        ms = []
        for fr in (True, False):
            t0 = time.perf_counter()
            simulate(robot, law, ref, duration=1.0, dt=1e-3, friction=fr)
            ms.append(time.perf_counter() - t0)
        print(
            f"  computed_torque, quintic +0.3 rad in 1 s: {ms[0]:.2f} ms/step with friction, "
            f"{ms[1]:.2f} ms/step ideal"
        )


if __name__ == "__main__":
    main("--quick" in sys.argv[1:])
