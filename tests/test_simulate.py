"""The simulator: exactness with an exact model, the acceleration loop, energy, noise,
determinism, divergence, payload steps, integrators, results."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest

from thesis_ctl import ConfigError, SimulationDiverged, load_robot, simulate
from thesis_ctl.controllers import Controller, Gain, make
from thesis_ctl.measurement import MeasurementModel
from thesis_ctl.result import SimulationResult
from thesis_ctl.simulate import Integrator, PayloadChange
from thesis_ctl.trajectories import constant, make_reference, thesis_reference


@pytest.fixture(scope="module")
def vertical():
    return load_robot("thesis_2dof_vertical")


@pytest.fixture(scope="module")
def horizontal():
    return load_robot("thesis_2dof_payload")


class Zero(Controller):
    """τ = 0 (a passive arm)."""

    id = "zero"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        return np.zeros(self.n), np.zeros(0)


class NaNLaw(Controller):
    """Returns NaN torque after t = 0.05 s (an injected fault)."""

    id = "nan"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        return (np.full(self.n, np.nan) if t > 0.05 else np.zeros(self.n)), np.zeros(0)


class SingularLaw(Controller):
    """Solves a singular system after t = 0.05 s (a numerical fault inside a law)."""

    id = "singular"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        A = np.zeros((self.n, self.n)) if t > 0.05 else np.eye(self.n)
        return np.linalg.solve(A, np.zeros(self.n)), np.zeros(0)


class SeesVelocity(Controller):
    """Records whether it ever received a velocity (must not, if it measures q only)."""

    id = "probe"
    measures = ("q",)
    seen: ClassVar[list] = []

    def calc(self, t, z, meas, ref):
        SeesVelocity.seen.append(meas.v)
        return np.zeros(self.n), np.zeros(0)


class AccelFeedback(Controller):
    """τ = τ0 − K3 q̈ with τ0 = 2·g_model(q): affine in the measured acceleration."""

    id = "accel_probe"
    measures = ("q", "v", "a")
    gain_specs: ClassVar = {"K3": Gain("diag")}

    @classmethod
    def default_gains(cls, robot):
        return {"K3": [0.7, 0.3]}

    def calc(self, t, z, meas, ref):
        return 2.0 * self.robot.g(meas.q) - self.gains["K3"] * meas.a, np.zeros(0)

    def dtau_da(self, t, z, meas, ref):
        return -np.diag(self.gains["K3"])


def test_computed_torque_with_exact_model_tracks_exactly(vertical):
    law = make("computed_torque", vertical.copy())
    res = simulate(vertical, law, thesis_reference("IJ"), duration=2.0, dt=1e-3)
    assert np.abs(res.e).max() < 1e-9
    # the recorded acceleration is the plant's: q̈ = r̈ exactly when e ≡ 0
    np.testing.assert_allclose(res.a, res.rdd, atol=1e-7)


def test_computed_torque_converges_from_an_initial_error(vertical):
    law = make("computed_torque", vertical.copy(), Kp=100.0, Kd=20.0)
    res = simulate(
        vertical, law, thesis_reference("IJ"), duration=3.0, dt=1e-3, initial_error=[0.05, -0.05]
    )
    # ë + 20 ė + 100 e = 0 (critically damped, ω = 10): e(t) = e0 (1 + 10 t) e^{−10 t}
    t = res.t
    expected = 0.05 * (1 + 10 * t) * np.exp(-10 * t)
    np.testing.assert_allclose(res.e[:, 0], expected, atol=1e-6)


def test_acceleration_loop_is_solved_exactly(vertical):
    """(M + K3) q̈ = 2g − h at every recorded sample: no one-step delay."""
    law = AccelFeedback(vertical.copy())
    res = simulate(vertical, law, constant([0.3, -0.2]), duration=0.2, dt=1e-3)
    K3 = np.diag([0.7, 0.3])
    for k in range(0, len(res.t), 37):
        q, v, a = res.q[k], res.v[k], res.a[k]
        lhs = (vertical.M(q) + K3) @ a
        rhs = 2 * vertical.g(q) - vertical.nle(q, v)
        np.testing.assert_allclose(lhs, rhs, atol=1e-9)
        np.testing.assert_allclose(res.tau[k], 2 * vertical.g(q) - K3 @ a, atol=1e-9)


def test_passive_arm_conserves_energy(horizontal):
    """τ = 0 in the horizontal plane: kinetic energy stays constant (RK4 error only)."""
    res = simulate(
        horizontal, Zero(horizontal), constant([0.0, 0.0]), duration=2.0, dt=1e-3, v0=[1.0, -2.0]
    )
    E = np.array([horizontal.kinetic_energy(q, v) for q, v in zip(res.q, res.v, strict=True)])
    assert np.abs(E - E[0]).max() < 1e-8 * E[0]


def test_energy_growth_without_input_power_is_caught(vertical):
    """A step far too large for RK4 makes the passive pendulum gain energy: caught."""
    # the energy check fires (without it the run stays bounded and finite: nothing else would)
    with pytest.raises(SimulationDiverged, match=r"energy grew .* no input power") as info:
        simulate(
            vertical,
            Zero(vertical),
            constant([0.0, 0.0]),
            duration=20.0,
            dt=0.25,
            q0=[2.5, -2.0],
            v0=[3.0, 4.0],
        )
    assert info.value.result is not None and info.value.t > 0


def test_nan_torque_is_caught_within_a_step(vertical):
    with pytest.raises(SimulationDiverged, match="non-finite") as info:
        simulate(vertical, NaNLaw(vertical), constant([0.0, 0.0]), duration=1.0, dt=1e-3)
    exc = info.value
    assert 0.05 <= exc.t <= 0.05 + 2e-3
    assert isinstance(exc.result, SimulationResult) and len(exc.result.t) > 10
    assert np.all(np.isfinite(exc.result.q))


def test_numerical_fault_in_a_law_is_a_divergence(vertical):
    with pytest.raises(SimulationDiverged, match=r"numerical fault \(LinAlgError") as info:
        simulate(vertical, SingularLaw(vertical), constant([0.0, 0.0]), duration=1.0, dt=1e-3)
    assert 0.04 <= info.value.t <= 0.05 + 1e-9
    assert info.value.result is not None and len(info.value.result.t) > 10


def test_divergence_can_return_the_partial_result(vertical):
    res = simulate(
        vertical,
        NaNLaw(vertical),
        constant([0.0, 0.0]),
        duration=1.0,
        dt=1e-3,
        raise_on_divergence=False,
    )
    assert res.diverged and res.divergence.cause.startswith("non-finite")


def test_indefinite_plant_mass_matrix_is_caught(vertical):
    """An 'exact' variant made badly non-physical: M(q) loses definiteness somewhere."""
    bad = vertical.copy()
    bad.model.armature = np.array([0.0, -1.2])  # M22 = 1.26 − 1.2 + ... becomes indefinite
    bad.physical = False
    # (without the M(q) check the run ends later, on the velocity bound, not here)
    with pytest.raises(SimulationDiverged, match=r"not positive definite") as info:
        simulate(
            bad, make("pd_gravity", vertical.copy()), constant([0.0, 1.5]), duration=1.0, dt=1e-3
        )
    assert info.value.t < 0.01


def test_q_only_law_never_sees_the_velocity(vertical):
    SeesVelocity.seen.clear()
    simulate(
        vertical,
        SeesVelocity(vertical),
        constant([0.0, 0.0]),
        duration=0.05,
        dt=1e-3,
        measurement=MeasurementModel(velocity_noise=0.1),
    )
    assert SeesVelocity.seen and all(v is None for v in SeesVelocity.seen)


def test_velocity_noise_statistics_and_determinism(vertical):
    law = make("pd_gravity", vertical.copy())
    ref = thesis_reference("IJ")
    m = MeasurementModel(velocity_noise=0.05, seed=3)
    a = simulate(vertical, law, ref, duration=1.0, dt=1e-3, measurement=m)
    b = simulate(vertical, law, ref, duration=1.0, dt=1e-3, measurement=m)
    np.testing.assert_array_equal(a.q, b.q)  # bit-identical
    np.testing.assert_array_equal(a.v_meas, b.v_meas)
    noise = a.v_meas - a.v
    assert noise.std() == pytest.approx(0.05, rel=0.05)
    assert abs(noise.mean()) < 0.005
    c = simulate(
        vertical,
        law,
        ref,
        duration=1.0,
        dt=1e-3,
        measurement=MeasurementModel(velocity_noise=0.05, seed=4),
    )
    assert np.abs(c.v_meas - a.v_meas).max() > 0.01


def test_band_limited_noise_has_its_power_below_the_cutoff(vertical):
    law = make("pd_gravity", vertical.copy())
    m = MeasurementModel(velocity_noise=0.05, velocity_noise_bandwidth=5.0, seed=1)
    res = simulate(vertical, law, constant([0.0, 0.0]), duration=4.0, dt=1e-3, measurement=m)
    noise = (res.v_meas - res.v)[:, 0]
    assert noise.std() == pytest.approx(0.05, rel=0.3)
    spec = np.abs(np.fft.rfft(noise)) ** 2
    f = np.fft.rfftfreq(len(noise), 1e-3)
    assert spec[f < 5].sum() > 10 * spec[f > 50].sum()


def test_encoder_quantisation(vertical):
    res_rad = 2 * np.pi / 4096
    law = make("pd_gravity", vertical.copy())
    res = simulate(
        vertical,
        law,
        thesis_reference("IJ"),
        duration=0.5,
        dt=1e-3,
        measurement=MeasurementModel(encoder_resolution=res_rad),
    )
    counts = res.q_meas / res_rad
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert np.abs(res.q_meas - res.q).max() <= 0.5 * res_rad + 1e-12


def test_payload_step_changes_the_plant(horizontal):
    law = make("computed_torque", horizontal.copy())  # its model keeps the URDF's mp = 0.5
    change = PayloadChange(t=0.3, mass=2.0, frame="payload")
    # (G's velocity jumps at t = 0.4: stay before it, so only the payload can cause an error)
    res = simulate(
        horizontal, law, thesis_reference("GH"), duration=0.39, dt=1e-3, payload_change=change
    )
    before = np.abs(res.e[res.t < 0.3]).max()
    after = np.abs(res.e[res.t > 0.32]).max()
    assert before < 1e-9 < 1e-4 < after


def test_rk4_euler_and_solve_ivp_agree_on_a_smooth_law(vertical):
    law = make("berghuis", vertical.copy(), kg=1.0)  # (k_g = 1e4 is stiff for a 1 ms RK4)
    ref = thesis_reference("IJ")
    kw = dict(duration=1.0, initial_error=[0.02, -0.02])
    rk4 = simulate(vertical, law, ref, dt=1e-3, **kw)
    ivp = simulate(vertical, law, ref, dt=1e-3, method="solve_ivp", rtol=1e-10, atol=1e-12, **kw)
    eul = simulate(vertical, law, ref, dt=1e-4, method="euler", record_every=10, **kw)
    np.testing.assert_allclose(ivp.q, rk4.q, atol=1e-8)
    np.testing.assert_allclose(eul.q, rk4.q, atol=2e-4)  # Euler: O(dt) global error


def test_solve_ivp_is_refused_for_sgn_laws(vertical):
    law = make("canudas_nonlinear", vertical.copy())
    with pytest.raises(ConfigError, match="fixed step"):
        simulate(vertical, law, thesis_reference("IJ"), duration=0.1, method="solve_ivp")


def test_boundary_layer_makes_a_sgn_law_smooth(vertical):
    sgn_law = make("canudas_nonlinear", vertical.copy())
    sat_law = make("canudas_nonlinear", vertical.copy(), boundary_layer=0.05)
    assert not type(sat_law).smooth and not sgn_law.is_smooth and sat_law.is_smooth
    assert make("computed_torque", vertical.copy()).is_smooth
    # accepted by solve_ivp (a short run: the sat law is stiff for an explicit adaptive step)
    res = simulate(vertical, sat_law, thesis_reference("IJ"), duration=2e-3, method="solve_ivp")
    assert res.meta["method"] == "solve_ivp" and not res.diverged


@pytest.mark.parametrize(
    "law_id", ["canudas_adaptive", "observer_uncertainty", "observer_tracking"]
)
def test_unit_vector_laws_stay_non_smooth_with_a_boundary_layer(vertical, law_id):
    # v = −φ Λ1 S/‖Λ1 S‖ jumps across Λ1 S = 0 whatever the sat width (the laws branch measured
    # a jump of ż ≈ 416 there): such a law must never reach solve_ivp
    law = make(law_id, vertical.copy(), boundary_layer=1e-3)
    assert not law.is_smooth
    with pytest.raises(ConfigError, match="fixed step"):
        simulate(vertical, law, thesis_reference("IJ"), duration=0.01, method="solve_ivp")


def test_integrator_options_object_equals_the_shorthands(vertical):
    law = make("whitcomb", vertical.copy())
    ref = thesis_reference("IJ")
    kw = dict(duration=0.05, dt=5e-4, initial_error=[0.01, 0.0])
    a = simulate(vertical, law, ref, integrator=Integrator("euler", record_every=3), **kw)
    b = simulate(vertical, law, ref, method="euler", record_every=3, **kw)
    # a shorthand overrides the options object's field
    c = simulate(
        vertical, law, ref, integrator=Integrator("rk4", record_every=3), method="euler", **kw
    )
    d = simulate(vertical, law, ref, record_every=3, **kw)
    assert a.meta["method"] == "euler" and len(a.t) == 100 // 3 + 2
    for name in ("t", "q", "v", "z", "tau"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes()
        assert getattr(a, name).tobytes() == getattr(c, name).tobytes()
    assert not np.array_equal(a.q, d.q)  # RK4 differs from Euler: the option is honoured


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(method="rk5"), "method"),
        (dict(record_every=1.5), "record_every"),
        (dict(record_every=True), "record_every"),
        (dict(rtol=0.0), "rtol"),
        (dict(atol=float("nan")), "atol"),
    ],
)
def test_bad_integrator_options_are_refused(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        Integrator(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(duration=-1.0), "duration"),
        (dict(duration=1.0, dt=0.0), "dt"),
        (dict(duration=1.0, method="rk5"), "method"),
        (dict(duration=1.0, q0=[0.0]), "q0"),
        (dict(duration=1.0, theta0="quarter"), "theta0"),
        (dict(duration=1.0, record_every=0), "record_every"),
    ],
)
def test_bad_configuration_is_refused(vertical, kwargs, match):
    law = make("whitcomb", vertical.copy())
    with pytest.raises(ConfigError, match=match):
        simulate(vertical, law, thesis_reference("IJ"), **kwargs)


def test_plant_must_not_be_the_controller_model(vertical):
    law = make("pd_gravity", vertical)
    law.robot = vertical  # force the mistake
    with pytest.raises(ConfigError, match="separate"):
        simulate(vertical, law, thesis_reference("IJ"), duration=0.1)


def test_theta0_options(vertical):
    law = make("whitcomb", vertical.copy())
    ref = thesis_reference("IJ")
    star = law.theta_star(vertical)
    for opt, expect in (("zero", 0 * star), ("half", 0.5 * star), ("true", star)):
        res = simulate(vertical, law, ref, duration=0.01, theta0=opt)
        np.testing.assert_allclose(res.state("theta_hat")[0], expect)
    res = simulate(vertical, law, ref, duration=0.01, theta0=0.25 * star)
    np.testing.assert_allclose(res.state("theta_hat")[0], 0.25 * star)


def test_result_save_load_and_dataframe(vertical, tmp_path):
    law = make("canudas_nonlinear", vertical.copy())
    res = simulate(vertical, law, thesis_reference("IJ"), duration=0.2, dt=1e-3)
    path = res.save(tmp_path / "run.npz")
    back = SimulationResult.load(path)
    for name in ("t", "q", "v", "a", "tau", "z", "r"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    assert back.v_meas is None and back.state_labels == res.state_labels
    assert back.meta["controller"] == "canudas_nonlinear"
    df = res.to_dataframe()
    assert {"q_1", "q_2", "e_1", "tau_2", "x1_hat[0]", "x2_hat[1]"} <= set(df.columns)
    assert len(df) == len(res.t)
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write left no temp file


def test_generic_reference_on_ur5_with_progress_callback():
    ur5 = load_robot("ur5")
    ref = make_reference("sines", ur5.n, lower=ur5.lower, upper=ur5.upper)
    seen = []
    res = simulate(
        ur5, make("computed_torque", ur5.copy()), ref, duration=0.3, dt=1e-3, progress=seen.append
    )
    assert np.abs(res.e).max() < 1e-8
    assert seen and seen[-1] == 1.0


def test_sensor_says_when_it_is_exact():
    def sensor(**kw):
        return MeasurementModel(**kw).bind(2, 1e-3, 10, ("q", "v"))

    assert sensor().exact_q and sensor().exact_v
    assert not sensor(encoder_resolution=1e-3).exact_q and sensor(encoder_resolution=1e-3).exact_v
    noisy = sensor(velocity_noise=0.1)
    assert noisy.exact_q and not noisy.exact_v
    q, v = np.array([0.1234567, -0.5]), np.array([1.0, 2.0])
    m = noisy(3, q, v)
    assert m.q is q and not np.array_equal(m.v, v)  # what the flags promise, the sensor does
