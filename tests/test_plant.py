"""The plant beyond the rigid body (thesis_ctl.plant): joint damping and Coulomb friction with
stiction, effort-limit saturation, and the passive-step energy check.

Every expectation is an independent computation: closed forms of a one-joint arm, scipy's
solve_ivp on M q̈ = −C q̇ − g − B q̇ built from pin.crba / pin.nle directly, the energy identity
dE/dt = −q̇ᵀBq̇ − f_cᵀ|q̇| + q̇ᵀτ, and Pinocchio's own ABA.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
import pinocchio as pin
import pytest

from thesis_ctl import ConfigError, SimulationDiverged, load_robot, simulate
from thesis_ctl.controllers import Controller, make
from thesis_ctl.loading import example_robot_data_names
from thesis_ctl.plant import phi_functions
from thesis_ctl.robot import Robot
from thesis_ctl.simulate import DivergenceCheck
from thesis_ctl.trajectories import constant, quintic, thesis_reference

from .conftest import planar_2r

#: the velocity-limit bound is a separate heuristic (a free fall legitimately exceeds 10× the
#: velocity limits of several arms); these tests are about the plant and the energy check
NO_VELOCITY_BOUND = DivergenceCheck(velocity_margin=1e6, max_abs_v=1e6)


class Zero(Controller):
    """τ = 0 (a passive arm)."""

    id = "zero"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        return np.zeros(self.n), np.zeros(0)


class ConstantTorque(Controller):
    """τ = tau0 (a constant torque, set on the class by the test)."""

    id = "constant_torque"
    measures = ("q", "v")
    tau0: ClassVar[np.ndarray] = np.zeros(1)

    def calc(self, t, z, meas, ref):
        return np.array(self.tau0, dtype=float), np.zeros(0)


class SineTorque(Controller):
    """τ_i = A_i sin(ω_i t + φ_i) (an input with power, to test the energy identity)."""

    id = "sine_torque"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        i = np.arange(self.n)
        return 3.0 * np.sin((4.0 + i) * t + i), np.zeros(0)


def one_joint(inertia: float, damping: float, friction: float) -> Robot:
    """A wheel turning about a vertical axis: I q̈ = τ − b q̇ − f_c sgn(q̇), no gravity torque."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(
        j, pin.Inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, inertia])), pin.SE3.Identity()
    )
    model.lowerPositionLimit = np.array([-1e3])
    model.upperPositionLimit = np.array([1e3])
    model.velocityLimit = np.array([1e3])
    model.damping = np.array([damping])
    model.friction = np.array([friction])
    return Robot.from_model(model, name="wheel")


# ---------------------------------------------------------------------------------- φ-functions
def test_phi_functions_match_high_precision_values():
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    z = np.array([-30.0, -15.0, -2.0, -1.0000001, -0.9999999, -0.3, -1e-6, 0.0])
    got = phi_functions(z, 4)
    for i, zi in enumerate(z):
        for k in range(5):
            # φ_k(z) = Σ_j z^j / (j + k)!, summed in 40-digit arithmetic
            exact = mpmath.nsum(
                lambda j, zi=zi, k=k: mpmath.mpf(zi) ** j / mpmath.factorial(j + k), [0, mpmath.inf]
            )
            assert got[k, i] == pytest.approx(float(exact), rel=1e-13, abs=1e-300)


# ---------------------------------------------------------------------------------- damping
def test_damping_matches_one_joint_closed_form_at_a_stiff_step():
    """I q̈ = −b q̇ with dt·b/I = 15 (xarm7's stiffest): the exact exponential decay, stably."""
    inertia, b, v0, dt = 0.01, 150.0, 2.0, 1e-3
    robot = one_joint(inertia, b, 0.0)
    res = simulate(
        robot, Zero(robot.copy()), constant([0.0]), duration=0.2, dt=dt, q0=[0.0], v0=[v0]
    )
    rate = b / inertia
    np.testing.assert_allclose(res.v[:, 0], v0 * np.exp(-rate * res.t), rtol=0, atol=1e-12)
    q_exact = v0 / rate * (1.0 - np.exp(-rate * res.t))
    np.testing.assert_allclose(res.q[:, 0], q_exact, rtol=0, atol=1e-12)


def test_damping_terminal_velocity_under_constant_torque_is_exact_at_a_stiff_step():
    """I q̈ = τ − b q̇ → q̇ = τ/b (1 − e^{−bt/I}): a constant force through a stiff damper."""
    inertia, b, tau = 0.01, 150.0, 3.0
    robot = one_joint(inertia, b, 0.0)
    ConstantTorque.tau0 = np.array([tau])
    res = simulate(robot, ConstantTorque(robot.copy()), constant([0.0]), duration=0.1, dt=1e-3)
    rate = b / inertia
    np.testing.assert_allclose(
        res.v[:, 0], tau / b * (1.0 - np.exp(-rate * res.t)), rtol=0, atol=1e-12
    )


def _damped_reference(robot: Robot, q0, t_eval):
    """solve_ivp (Radau, tight) of M q̈ = −C q̇ − g − B q̇ from pin.crba / pin.nle directly."""
    from scipy.integrate import solve_ivp

    model = robot.model.copy()
    data = model.createData()
    B = np.array(model.damping)
    n = robot.n

    def f(t, x):
        q, v = x[:n], x[n:]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        return np.concatenate([v, np.linalg.solve(M, -pin.nle(model, data, q, v) - B * v)])

    sol = solve_ivp(
        f,
        (0.0, t_eval[-1]),
        np.concatenate([q0, np.zeros(n)]),
        method="Radau",
        rtol=1e-11,
        atol=1e-12,
        t_eval=t_eval,
    )
    assert sol.success
    return sol.y[:n].T


@pytest.mark.parametrize(
    ("name", "dt", "tol"), [("xarm7", 1e-4, 1e-5), ("xarm7", 1e-3, 1e-6), ("z1", 1e-3, 1e-6)]
)
def test_damped_free_motion_matches_an_independent_integration(name, dt, tol):
    """Zero torque, URDF damping (Coulomb set to 0): against solve_ivp over 0.5 s.

    xarm7 at 0.1 ms: the accuracy test of docs/plant.md; xarm7 at the default 1 ms shows the default
    step stable and accurate with the damping treated exactly although dt·b·(M⁻¹)ᵢᵢ = 14.6 there
    (explicit RK4 with the damping in its stages blows up in 2 ms).
    """
    robot = load_robot(name).copy()
    robot.model.friction = np.zeros(robot.n)
    assert robot.damping.max() > 0
    q0 = robot.q_home.copy()
    res = simulate(
        robot,
        Zero(robot.copy()),
        constant(q0),
        duration=0.5,
        dt=dt,
        q0=q0,
        v0=np.zeros(robot.n),
        record_every=round(1e-3 / dt),
        check=DivergenceCheck(energy_tol=math.inf),
    )
    ref = _damped_reference(robot, q0, res.t)
    assert np.abs(res.q - ref).max() < tol
    # and the damping matters: the ideal plant is far off
    ideal = simulate(
        robot,
        Zero(robot.copy()),
        constant(q0),
        duration=0.5,
        dt=1e-3,
        q0=q0,
        friction=False,
        check=NO_VELOCITY_BOUND,
    )
    assert np.abs(ideal.q[-1] - ref[-1]).max() > 0.1


def test_energy_identity_with_damping_coulomb_and_input_power():
    """z1 (URDF damping and friction) driven by τ(t): E(T) − E(0) = ∫ (q̇ᵀτ − q̇ᵀBq̇ − f_cᵀ|q̇|),
    with joints sticking and slipping."""
    robot = load_robot("z1")
    dt = 2e-4
    res = simulate(robot, SineTorque(robot.copy()), constant(robot.q_home), duration=0.2, dt=dt)
    E = np.array(
        [
            robot.kinetic_energy(q, v) + robot.potential_energy(q)
            for q, v in zip(res.q, res.v, strict=True)
        ]
    )
    v = res.v
    power = np.einsum("ij,ij->i", v, res.tau) - v**2 @ robot.damping - np.abs(v) @ robot.friction
    work = np.sum(0.5 * dt * (power[1:] + power[:-1]))
    assert abs(v).max() > 0.5  # the arm moves
    # joints stick and slip (z1's f_c = 1–2 N·m against a 3 N·m drive) without chattering at
    # the step scale: a handful of rest ↔ motion transitions per joint, not one per step
    rest = v == 0.0
    assert rest.any(axis=0).sum() >= 3
    assert np.abs(np.diff(rest.astype(int), axis=0)).sum(axis=0).max() <= 5
    assert abs((E[-1] - E[0]) - work) < 1e-4 * np.sum(np.abs(power)) * dt


# ---------------------------------------------------------------------------------- stiction
@pytest.mark.parametrize("tau", [0.0, 0.5, -0.99])
def test_a_joint_at_rest_stays_at_rest_below_the_coulomb_level(tau):
    robot = one_joint(0.02, 0.3, 1.0)
    ConstantTorque.tau0 = np.array([tau])
    res = simulate(robot, ConstantTorque(robot.copy()), constant([0.1]), duration=0.5, dt=1e-3)
    assert np.all(res.v == 0.0) and np.all(res.q == 0.1)  # no creep, no chatter: to the bit


def test_a_joint_breaks_away_above_the_coulomb_level():
    """τ = 1.5 > f_c = 1 from rest: I q̈ = τ − f_c − b q̇ (closed form)."""
    inertia, b, fc, tau = 0.02, 0.3, 1.0, 1.5
    robot = one_joint(inertia, b, fc)
    ConstantTorque.tau0 = np.array([tau])
    res = simulate(robot, ConstantTorque(robot.copy()), constant([0.0]), duration=0.3, dt=1e-3)
    vinf = (tau - fc) / b
    np.testing.assert_allclose(
        res.v[:, 0], vinf * (1 - np.exp(-b / inertia * res.t)), rtol=0, atol=1e-10
    )


def test_a_joint_held_while_its_neighbour_moves():
    """Planar 2R, f_c = (0.2, 2): τ₁ = 1 moves joint 1; joint 2 stays stuck exactly while the
    torque needed to hold it (Pinocchio: M₂₁ q̈₁ + h₂) is below f_c,2."""
    model = planar_2r(False)
    model.friction = np.array([0.2, 2.0])
    model.velocityLimit = np.array([100.0, 100.0])
    robot = Robot.from_model(model, name="2r")
    ConstantTorque.tau0 = np.array([1.0, 0.0])
    res = simulate(robot, ConstantTorque(robot.copy()), constant([0.0, 0.0]), duration=0.4, dt=1e-3)
    hold = np.array(
        [
            robot.M(q)[1, 0] * a[0] + robot.nle(q, v)[1]
            for q, v, a in zip(res.q, res.v, res.a, strict=True)
        ]
    )
    assert np.abs(hold).max() < 2.0 and np.abs(hold).max() > 0.1
    assert np.all(res.v[:, 1] == 0.0) and np.all(res.q[:, 1] == 0.0)
    assert res.v[-1, 0] > 0.05
    # joint 1 alone: M₁₁ q̈₁ = τ₁ − f_c,1 − h₁ (the recorded q̈ is the plant's)
    for q, v, a in zip(res.q[1::50], res.v[1::50], res.a[1::50], strict=True):
        assert robot.M(q)[0, 0] * a[0] == pytest.approx(1.0 - 0.2 - robot.nle(q, v)[0], abs=1e-9)


@pytest.mark.parametrize("b", [0.0, 0.4])
def test_a_moving_joint_stops_when_its_friction_says_and_stays_stopped(b):
    """I q̇' = −b q̇ − f_c from q̇₀ ≈ 2: stops at t* = (I/b) ln(1 + b q̇₀/f_c) (I q̇₀/f_c if b = 0)."""
    inertia, fc, v0, dt = 0.05, 0.5, 2.0123, 1e-3  # t* off the sample grid
    robot = one_joint(inertia, b, fc)
    res = simulate(
        robot, Zero(robot.copy()), constant([0.0]), duration=0.5, dt=dt, q0=[0.0], v0=[v0]
    )
    t_stop = inertia * v0 / fc if b == 0 else inertia / b * math.log(1 + b * v0 / fc)
    moving = res.t[res.v[:, 0] != 0.0]
    assert moving.max() == pytest.approx(t_stop, abs=dt)
    after = res.t > t_stop + dt
    assert np.all(res.v[after, 0] == 0.0) and np.ptp(res.q[after, 0]) == 0.0
    if b == 0:
        q_stop = 0.5 * v0 * t_stop
    else:
        q_stop = (
            inertia / b * (v0 + fc / b) * (1 - math.exp(-b / inertia * t_stop)) - fc / b * t_stop
        )
    assert res.q[-1, 0] == pytest.approx(q_stop, abs=2 * v0 * dt * dt / t_stop + 1e-9)


# ---------------------------------------------------------------------------------- switches
def test_thesis_arm_is_bit_identical_with_friction_on_and_off():
    robot = load_robot("thesis_3dof")
    assert not robot.damping.any() and not robot.friction.any()
    law = make("computed_torque", robot.copy())
    on = simulate(robot, law, thesis_reference("ABC"), duration=0.5, dt=1e-3)
    off = simulate(robot, law, thesis_reference("ABC"), duration=0.5, dt=1e-3, friction=False)
    for name in ("q", "v", "a", "tau"):
        assert np.array_equal(getattr(on, name), getattr(off, name))
    assert on.meta["plant"]["friction"] is False


def test_friction_false_is_the_ideal_plant():
    robot = load_robot("z1")
    law = make("computed_torque", robot.copy(), friction_compensation="off")
    kw = dict(duration=0.2, dt=1e-3)
    ref = quintic(robot.q_home, robot.q_home + 0.3, 0.2)
    ideal = simulate(robot, law, ref, friction=False, **kw)
    real = simulate(robot, law, ref, **kw)
    assert np.abs(ideal.e).max() < 1e-9  # the model is the plant
    assert np.abs(real.e).max() > 1e-4  # friction is unmodelled by the law
    assert real.meta["plant"]["damping"] == robot.damping.tolist()
    assert real.meta["friction_feedforward"] is None
    # the default law adds the model's friction at ṙ: most of the friction's error goes
    ff = simulate(robot, make("computed_torque", robot.copy()), ref, **kw)
    assert ff.meta["friction_feedforward"] == {
        "damping": robot.damping.tolist(),
        "coulomb": robot.friction.tolist(),
    }
    assert np.abs(ff.e).max() < 0.1 * np.abs(real.e).max()


def test_bad_friction_configurations_are_refused():
    robot = load_robot("z1")
    with pytest.raises(ConfigError, match="solve_ivp"):
        simulate(
            robot, Zero(robot.copy()), constant(robot.q_home), duration=0.1, method="solve_ivp"
        )
    neg = one_joint(0.1, -0.5, 0.0)
    with pytest.raises(ConfigError, match="damping"):
        simulate(neg, Zero(neg.copy()), constant([0.0]), duration=0.1)


# ---------------------------------------------------------------------------------- limits
def test_torque_limits_saturate_and_are_recorded():
    robot = load_robot("ur5")
    law = make("computed_torque", robot.copy(), Kp=400.0, Kd=40.0)
    ref = constant(robot.q_home + 0.5)
    res = simulate(robot, law, ref, duration=0.2, dt=1e-3, torque_limits=True, q0=robot.q_home)
    lim = robot.effort_limit
    assert np.all(np.abs(res.tau) <= lim + 1e-12)
    sat = res.meta["saturation"]
    assert sat["limit"] == pytest.approx(lim.tolist())
    assert max(sat["fraction"]) > 0 and all(0 <= f <= 1 for f in sat["fraction"])
    hit = int(np.argmax(sat["fraction"]))
    assert sat["first_t"][hit] == 0.0 and sat["max_excess"][hit] > 0
    # the plant got the clipped torque: q̈ = ABA(q, q̇, τ) (ur5 has no URDF friction)
    for k in range(0, len(res.t), 40):
        np.testing.assert_allclose(res.a[k], robot.aba(res.q[k], res.v[k], res.tau[k]), atol=1e-8)
    free = simulate(robot, law, ref, duration=0.2, dt=1e-3, q0=robot.q_home)
    assert np.abs(free.tau).max(axis=0)[hit] > lim[hit]
    from thesis_ctl.metrics import thesis_metrics

    m = thesis_metrics(res)
    assert m["saturated_fraction"][hit] > 0
    assert "saturated_fraction" not in thesis_metrics(free)


# ---------------------------------------------------------------------------------- energy check
def _erd_arms():
    arms = []
    for name in example_robot_data_names():
        try:
            arms.append(load_robot(name))
        except Exception:  # floating base, missing meshes, ...: not an arm we simulate
            continue
    return arms


@pytest.mark.filterwarnings("ignore::thesis_ctl.validate.ModelWarning")  # URDF extensions
def test_free_fall_of_every_example_robot_data_arm_is_not_flagged():
    """Passive fall from home (and with a spin) at 1 ms, damping and friction on: never flagged."""
    arms = _erd_arms()
    assert len(arms) >= 20
    rng = np.random.default_rng(3)
    for robot in arms:
        spin = (robot.q_home + rng.uniform(-0.5, 0.5, robot.n), rng.uniform(-1.0, 1.0, robot.n))
        for q0, v0 in ((robot.q_home, np.zeros(robot.n)), spin):
            # the default checks: a passive fall beyond the rated speed is no divergence
            res = simulate(
                robot,
                Zero(robot.copy()),
                constant(robot.q_home),
                duration=0.3,
                dt=1e-3,
                q0=q0,
                v0=v0,
                raise_on_divergence=False,
            )
            assert not res.diverged, (robot.name, res.divergence)


def test_energy_gain_from_too_large_a_step_is_caught_by_the_energy_check():
    """A passive pendulum at a step RK4 cannot resolve: its energy grows; caught as such."""
    robot = load_robot("thesis_2dof_vertical")
    with pytest.raises(SimulationDiverged, match=r"energy grew from \d+\.\d{6,}") as info:
        simulate(
            robot,
            Zero(robot.copy()),
            constant([0.0, 0.0]),
            duration=20.0,
            dt=0.1,
            q0=[2.5, -2.0],
            v0=[3.0, 4.0],
            check=NO_VELOCITY_BOUND,
        )
    assert info.value.t < 5.0


# ---------------------------------------------------------------------------------- CLI
def test_cli_friction_and_torque_limit_flags(capsys):
    import json

    from thesis_ctl.cli import main

    base = ["run", "--robot", "z1", "--controller", "computed_torque", "--duration", "0.1"]
    assert main([*base, "--json", "--friction-compensation", "off"]) == 0
    real = json.loads(capsys.readouterr().out)
    assert main([*base, "--json"]) == 0
    ff = json.loads(capsys.readouterr().out)
    assert main([*base, "--json", "--no-friction"]) == 0
    ideal = json.loads(capsys.readouterr().out)
    # without the feedforward the law's model is the rigid arm: exact tracking only on the
    # ideal plant (where --no-friction also turns the feedforward off)
    assert max(ideal["metrics"]["rms_tracking_error"]) < 1e-9
    assert max(real["metrics"]["rms_tracking_error"]) > 1e-4
    assert max(ff["metrics"]["rms_tracking_error"]) < 0.1 * max(
        real["metrics"]["rms_tracking_error"]
    )
    assert main([*base, "--json", "--torque-limits"]) == 0
    limited = json.loads(capsys.readouterr().out)
    assert len(limited["metrics"]["saturated_fraction"]) == len(limited["metrics"]["max_torque"])
    assert "saturated_fraction" not in real["metrics"]


def test_kinova_free_fall_for_two_seconds_is_not_flagged():
    """Its wrist spins up to ~300 rad/s: past 10× its rated speed, and where step doubling
    underestimates RK4's energy error; neither is a divergence of a passive arm."""
    robot = load_robot("kinova")
    res = simulate(
        robot,
        Zero(robot.copy()),
        constant(robot.q_home),
        duration=2.0,
        dt=1e-3,
        raise_on_divergence=False,
    )
    assert not res.diverged, res.divergence
    assert np.abs(res.v).max() > 10.0 * robot.velocity_limit.min()  # it does go that fast


def test_light_viscous_damping_takes_the_explicit_path_and_agrees_with_etdrk4(monkeypatch):
    """Panda's 0.003 N·m·s: far from stiff, so RK4 with −Bq̇ in its stages; the same run by the
    exact-in-damping ETDRK4 step agrees to integration accuracy."""
    import thesis_ctl.plant as plant_mod

    robot = load_robot("panda")
    kw = dict(duration=0.5, dt=1e-3, q0=robot.q_home, v0=np.zeros(robot.n))
    fast = simulate(robot, Zero(robot.copy()), constant(robot.q_home), **kw)
    assert fast.meta["plant"]["damping_scheme"].startswith("explicit RK4")
    monkeypatch.setattr(plant_mod, "EXPLICIT_DAMPING_LIMIT", -1.0)
    exact = simulate(robot, Zero(robot.copy()), constant(robot.q_home), **kw)
    assert exact.meta["plant"]["damping_scheme"].startswith("ETDRK4")
    np.testing.assert_allclose(fast.q, exact.q, rtol=0, atol=1e-7)  # measured 1.1e-9
    assert np.abs(fast.q - constant(robot.q_home)(0.0)[0]).max() > 1e-2  # it did fall
