"""Sampled-data control (simulate's ``control_period``, ``--control-rate``): τ held between the
samples, z advanced by forward Euler at the samples, first-order convergence to the continuous
run, and a computed-torque loop against a hand-written discrete simulation."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from thesis_ctl import ConfigError, load_robot, simulate
from thesis_ctl.cli import main
from thesis_ctl.controllers import make
from thesis_ctl.controllers.base import Measurement
from thesis_ctl.measurement import MeasurementModel
from thesis_ctl.trajectories import thesis_reference


@pytest.fixture(scope="module")
def vertical():
    return load_robot("thesis_2dof_vertical")


@pytest.fixture(scope="module")
def three():
    return load_robot("thesis_3dof")


def _changes(x: np.ndarray) -> np.ndarray:
    """Row indices i where x[i] differs from x[i - 1]."""
    return np.flatnonzero(np.any(np.diff(x, axis=0) != 0.0, axis=1)) + 1


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_tau_is_held_and_z_jumps_only_at_samples(three, method):
    law = make("whitcomb", three.copy())
    m, dt = 4, 2.5e-4
    Ts = m * dt
    ref = thesis_reference("ABC")
    res = simulate(three, law, ref, duration=0.05, dt=dt, method=method, control_period=Ts)
    assert res.meta["control_period"] == Ts
    assert len(res.t) == 201  # recorded at plant-step resolution
    tau_changes = _changes(res.tau)
    z_changes = _changes(res.z)
    assert len(tau_changes) > 40 and np.all(tau_changes % m == 0)
    assert len(z_changes) > 40 and np.all(z_changes % m == 0)
    # at each sample: τ_k is the law at the sampled state, z_{k+1} = z_k + Ts·ż_k
    for i in range(0, len(res.t) - m, m):
        meas = Measurement(res.q[i], res.v[i], None)
        tau, zdot = law.calc(res.t[i], res.z[i], meas, ref(res.t[i]))
        np.testing.assert_array_equal(res.tau[i], tau)
        np.testing.assert_allclose(res.z[i + m], res.z[i] + Ts * zdot, rtol=1e-14, atol=1e-14)


def test_friction_plant_holds_tau():
    z1 = load_robot("z1")
    law = make("computed_torque", z1.copy())
    res = simulate(
        z1, law, thesis_reference_generic(z1), duration=0.02, dt=5e-4, control_period=2e-3
    )
    assert res.meta["plant"]["friction"]
    assert np.all(_changes(res.tau) % 4 == 0) and len(_changes(res.tau)) == 10


def thesis_reference_generic(robot):
    from thesis_ctl.experiments import reference_for

    return reference_for(robot, None, 0)


def test_sampled_run_converges_to_the_continuous_one_at_first_order(three):
    """Zero-order hold and forward Euler of z: the error to the continuous run is O(Ts)."""
    law = make("whitcomb", three.copy())
    ref = thesis_reference("ABC")
    dt = 2.5e-5
    cont = simulate(three, law, ref, duration=0.1, dt=dt)
    err = []
    for m in (4, 2, 1):
        res = simulate(three, law, ref, duration=0.1, dt=dt, control_period=m * dt)
        err.append(max(np.abs(res.q - cont.q).max(), np.abs(res.z - cont.z).max()))
    assert 1.85 < err[0] / err[1] < 2.25
    assert 1.85 < err[1] / err[2] < 2.25


def test_computed_torque_matches_a_hand_written_discrete_loop(vertical):
    """The law at t_k on the plant's state, τ held, the plant by RK4 with pin.aba."""
    model_robot = vertical.copy()
    law = make("computed_torque", model_robot, Kp=[400.0, 300.0], Kd=[40.0, 35.0])
    ref = thesis_reference("IJ")
    dt, m, T = 2e-4, 5, 0.3
    Ts = m * dt
    res = simulate(vertical, law, ref, duration=T, dt=dt, control_period=Ts)

    pm, pd = vertical.model, pin.Data(vertical.model)  # the plant's own data
    cm, cd = model_robot.model, pin.Data(model_robot.model)
    kp, kd = np.array([400.0, 300.0]), np.array([40.0, 35.0])
    r0, rd0, _ = ref(0.0)
    q, v = np.array(r0, dtype=float), np.array(rd0, dtype=float)
    n_steps = round(T / dt)
    qs, vs, taus = [q], [v], []
    tau = np.zeros(2)
    for k in range(n_steps):
        t = k * dt
        if k % m == 0:
            r, rd, rdd = ref(t)
            tau = pin.rnea(cm, cd, q, v, rdd - kd * (v - rd) - kp * (q - r))
        taus.append(tau)

        def f(q_, v_, tau=tau):
            return v_, pin.aba(pm, pd, q_, v_, tau)

        h = dt
        k1q, k1v = f(q, v)
        k2q, k2v = f(q + 0.5 * h * k1q, v + 0.5 * h * k1v)
        k3q, k3v = f(q + 0.5 * h * k2q, v + 0.5 * h * k2v)
        k4q, k4v = f(q + h * k3q, v + h * k3v)
        q = q + h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        qs.append(q)
        vs.append(v)
    np.testing.assert_allclose(res.q, np.array(qs), rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.v, np.array(vs), rtol=0, atol=1e-11)
    np.testing.assert_allclose(res.tau[:-1], np.array(taus), rtol=1e-12, atol=1e-12)
    assert np.abs(res.q - res.r).max() > 1e-6  # the hold is visible: not a trivial loop


def test_acceleration_loop_is_solved_at_the_sample(vertical):
    law = make("accel", vertical.copy())
    ref = thesis_reference("IJ")
    dt, m = 1e-4, 4
    res = simulate(vertical, law, ref, duration=0.03, dt=dt, control_period=m * dt)
    assert np.all(_changes(res.tau) % m == 0)
    for i in range(0, len(res.t) - 1, m):
        # q̈ recorded at the sample is the plant's under the held τ: the law at that q̈ gives τ
        meas = Measurement(res.q[i], res.v[i], res.a[i])
        tau, _ = law.calc(res.t[i], res.z[i], meas, ref(res.t[i]))
        np.testing.assert_allclose(res.tau[i], tau, rtol=1e-9, atol=1e-9)


def test_noise_is_sampled_at_the_control_instants(vertical):
    law = make("computed_torque", vertical.copy())
    dt, m, T = 1e-4, 5, 0.01
    noise = MeasurementModel(velocity_noise=0.01, seed=3)
    res = simulate(
        vertical,
        law,
        thesis_reference("IJ"),
        duration=T,
        dt=dt,
        measurement=noise,
        control_period=m * dt,
    )
    drawn = noise.bind(2, dt, round(T / dt), law.measures).v_noise
    assert drawn is not None
    for i in range(len(res.t)):
        k = (i // m) * m  # the last sample instant
        np.testing.assert_array_equal(res.v_meas[i], res.v[k] + drawn[k])


def test_bad_periods_are_refused(vertical):
    law = make("computed_torque", vertical.copy())
    ref = thesis_reference("IJ")
    with pytest.raises(ConfigError, match=r"Ts = 0\.00025.*dt = 0\.0001"):
        simulate(vertical, law, ref, duration=0.01, dt=1e-4, control_period=2.5e-4)
    with pytest.raises(ConfigError, match="integer multiple"):
        simulate(vertical, law, ref, duration=0.01, dt=1e-3, control_period=5e-4)
    with pytest.raises(ConfigError, match="control_period"):
        simulate(vertical, law, ref, duration=0.01, dt=1e-3, control_period=-1.0)
    with pytest.raises(ConfigError, match="solve_ivp"):
        simulate(vertical, law, ref, duration=0.01, method="solve_ivp", control_period=1e-3)
    # within 1e-9 relative is a multiple (1/3000 s in steps of 1/12000 s)
    res = simulate(vertical, law, ref, duration=0.01, dt=1 / 12000, control_period=1 / 3000)
    assert np.all(_changes(res.tau) % 4 == 0)


def test_cli_run_and_sweep_take_a_control_rate(capsys, tmp_path):
    code = main(
        [
            "run",
            "--robot",
            "thesis_2dof_vertical",
            "--controller",
            "computed_torque",
            "--trajectory",
            "IJ",
            "--duration",
            "0.05",
            "--control-rate",
            "3000",
            "--json",
        ]
    )
    payload = json.loads(capsys.readouterr().out)
    assert code == 0
    assert payload["control_period"] == pytest.approx(1 / 3000, rel=1e-15)
    # no --dt: the largest step ≤ the law's (1 ms) that divides the period
    assert payload["dt"] == pytest.approx(1 / 3000, rel=1e-12)
    code = main(
        [
            "run",
            "--robot",
            "thesis_2dof_vertical",
            "--controller",
            "observer_tracking",
            "--trajectory",
            "IJ",
            "--duration",
            "0.01",
            "--control-rate",
            "500",
            "--json",
        ]
    )
    payload = json.loads(capsys.readouterr().out)
    from thesis_ctl.experiments import law_step

    step = law_step(make("observer_tracking", load_robot("thesis_2dof_vertical")))
    m = round(2e-3 / payload["dt"])  # the plant steps per period: an integer, the fewest
    assert abs(m * payload["dt"] - 2e-3) < 1e-15 and m > 1
    assert payload["dt"] <= step < 2e-3 / (m - 1)

    from thesis_ctl.sweep import load_grid

    grid = load_grid(
        None,
        {
            "controllers": ["computed_torque"],
            "robots": ["thesis_2dof_vertical"],
            "control_rate": 500.0,
        },
    )
    (spec,) = grid.runs()
    assert spec.options == {"control_period": 0.002} and "Ts=0.002" in spec.key
    with pytest.raises(ConfigError, match="control_rate"):
        load_grid(
            None,
            {
                "controllers": ["pd_gravity"],
                "robots": ["thesis_2dof_vertical"],
                "control_rate": -5.0,
            },
        )


def test_chattering_is_the_rms_of_the_torque_increments_over_the_samples():
    from thesis_ctl.sampled_study import chattering

    Ts, dt = 1e-3, 2.5e-4
    t = np.arange(0, 41) * dt
    tau = np.zeros((41, 2))
    steps = np.repeat(np.array([[0.0, 1.0], [2.0, 1.0], [2.0, -3.0], [5.0, -3.0]]), 4, axis=0)
    tau[:16] = steps
    tau[16:] = steps[-1]
    # samples at rows 0, 4, ..., 40: increments (2, 0), (0, -4), (3, 0), then zeros (7 of them)
    expect = max(np.sqrt((4 + 9) / 10) / Ts, np.sqrt(16 / 10) / Ts)
    assert chattering(tau, t, Ts) == pytest.approx(expect, rel=1e-12)


def test_sampled_study_writes_a_table_and_a_figure(tmp_path):
    from thesis_ctl.sampled_study import sampled_study, write_report

    rows = sampled_study(["computed_torque"], rates=[2000.0, 500.0], duration=0.05)
    assert [r["rate"] for r in rows] == [None, 2000.0, 500.0]
    e = [r["rms_e"] for r in rows]
    assert e[0] < e[1] < e[2]  # the hold costs tracking accuracy, more at the lower rate
    assert all(r["diverged_at"] is None and r["status"] == "ok" for r in rows)
    md, png = write_report(rows, tmp_path)
    text = md.read_text()
    assert "| computed_torque | 2000 |" in text and png.stat().st_size > 1000
