"""The four baselines (and two reference laws) on the thesis arms, ur5 and the Panda.

Per law: with exact parameters and zero initial error it tracks; from θ̂(0) = 0 the tracking error
converges; for whitcomb and berghuis the thesis's Lyapunov function is non-increasing along the
closed loop; the observers' x̃2 converges; each runs 5 s on ur5 and on the 7-joint Panda.
"""

from __future__ import annotations

import numpy as np
import pytest

from thesis_ctl import load_robot, simulate
from thesis_ctl.controllers import make
from thesis_ctl.trajectories import make_reference, thesis_reference

BASELINES = [
    "pd_gravity",
    "computed_torque",
    "whitcomb",
    "berghuis",
    "canudas_adaptive",
    "canudas_nonlinear",
]


@pytest.fixture(scope="module")
def arms():
    return {
        name: load_robot(name)
        for name in ("thesis_3dof", "thesis_2dof_payload", "thesis_2dof_vertical", "ur5", "panda")
    }


def _lyapunov_along(law, plant, res):
    return np.array(
        [
            law.lyapunov(plant, t, q, v, z, (r, rd, rdd))
            for t, q, v, z, r, rd, rdd in zip(
                res.t, res.q, res.v, res.z, res.r, res.rd, res.rdd, strict=True
            )
        ]
    )


@pytest.mark.parametrize(
    ("law_id", "arm", "letters"),
    [
        ("whitcomb", "thesis_3dof", "ABC"),
        ("berghuis", "thesis_2dof_payload", "GH"),
        ("whitcomb", "thesis_2dof_vertical", "IJ"),
        ("berghuis", "thesis_2dof_vertical", "IJ"),
    ],
)
def test_exact_parameters_track_exactly(law_id, arm, letters, arms):
    plant = arms[arm]
    law = make(law_id, plant)
    # (signal G's velocity jumps at t = 0.4 s: no law tracks a jump exactly, so stop before)
    duration = 0.39 if letters == "GH" else 1.0
    res = simulate(plant, law, thesis_reference(letters), duration=duration, dt=1e-3, theta0="true")
    assert np.abs(res.e).max() < 1e-8
    th = res.state("theta_hat")
    # θ̂ stays at θ* (it moves only by k_g × rounding-level errors; k_g is up to 1e4 here)
    assert np.abs(th - th[0]).max() < 1e-6 * (1 + np.abs(th[0]).max())


@pytest.mark.parametrize(
    ("law_id", "arm", "letters", "duration", "gains"),
    [
        ("whitcomb", "thesis_3dof", "ABC", 4.0, {}),
        ("berghuis", "thesis_2dof_payload", "GH", 4.0, {}),
        ("whitcomb", "thesis_2dof_vertical", "IJ", 10.0, {}),
        ("berghuis", "thesis_2dof_vertical", "IJ", 10.0, {"lambda0": 0.045}),
    ],
)
def test_lyapunov_function_does_not_increase(law_id, arm, letters, duration, gains, arms):
    """3.11 for Whitcomb; ½SᵀMS + ½eᵀK1e + ½θ̃ᵀk_g⁻¹θ̃ ([7], the form of 3.37) for Berghuis.

    V depends on r and ṙ, so it may jump where the reference does (signal G's velocity jumps at
    t = 0.4 s, H's acceleration at 1.5 s): those two samples are excluded. Elsewhere each step's
    increase is below integration tolerance (1e-8 of V(0)).
    """
    plant = arms[arm]
    law = make(law_id, plant, **gains)
    ref = thesis_reference(letters)
    res = simulate(plant, law, ref, duration=duration, dt=1e-3, theta0="zero")
    V = _lyapunov_along(law, plant, res)
    dV = np.diff(V)
    keep = np.ones_like(dV, dtype=bool)
    for tb in getattr(ref, "breakpoints", ()):
        keep &= ~((res.t[1:] >= tb - 1e-9) & (res.t[:-1] <= tb + 1e-9))
    assert dV[keep].max() <= 1e-8 * V[0]
    assert V[-1] < V[0]


def test_berghuis_lyapunov_can_increase_with_table_ix_gains(arms):
    """With Table IX's K2 = diag[5, 1] and [7]'s λ₀ = 0.5 (our reading, errata C6) the claim
    V̇ ≤ 0 does not hold: V̇ contains +λ SᵀMė and λ SᵀC(q, q̇)e, which K2 = diag[5, 1] does not
    dominate (M ≈ 10). The increase is real — it does not shrink with the step — and small:
    V still decreases overall. (With λ₀ = 0.045, above, V never increases.)"""
    plant = arms["thesis_2dof_vertical"]
    law = make("berghuis", plant)
    assert law.gains["lambda0"] == 0.5 and law.gains["K2"].tolist() == [5.0, 1.0]
    rises = []
    for dt in (1e-3, 5e-4):
        res = simulate(
            plant, law, thesis_reference("IJ"), duration=4.0, dt=dt, record_every=round(1e-3 / dt)
        )
        V = _lyapunov_along(law, plant, res)
        rises.append(np.diff(V).max() / V[0])
        assert V[-1] < V[0]
    assert min(rises) > 1e-6
    assert rises[1] == pytest.approx(rises[0], rel=0.2)  # a property of the law, not of dt


@pytest.mark.parametrize(
    ("law_id", "arm", "letters", "duration", "gains"),
    [
        ("berghuis", "thesis_2dof_payload", "GH", 4.0, {}),
        ("whitcomb", "thesis_2dof_vertical", "IJ", 20.0, {"eps0": 0.5, "K1": 100.0, "K2": 20.0}),
        ("berghuis", "thesis_2dof_vertical", "IJ", 20.0, {"lambda0": 2.0, "K1": 100.0, "K2": 20.0}),
    ],
)
def test_tracking_error_converges_from_zero_estimate(law_id, arm, letters, duration, gains, arms):
    """From θ̂(0) = 0 the error shrinks. With the printed gains of Tables II and IX (ε₀ = 0.001 and
    0.045 with K1 = diag[10, 5]) the rate bound of (3.12), V̇ ≤ −ε λ_m(Q_n)‖e‖², makes it too slow
    to see within a short run (V still decreases: tested above), so those cases use stiffer gains.
    """
    plant = arms[arm]
    res = simulate(
        plant,
        make(law_id, plant, **gains),
        thesis_reference(letters),
        duration=duration,
        dt=1e-3,
        theta0="zero",
        record_every=5,
    )
    first = np.abs(res.e[res.t < 0.25 * duration]).max()
    last = np.abs(res.e[res.t > 0.75 * duration]).max()
    assert last < 0.2 * first


def test_canudas_nonlinear_observer_converges(arms):
    """With an initial velocity error the observer reaches the patch (x̃1 ≈ 0) and x̃2 → 0."""
    plant = arms["thesis_2dof_vertical"]
    ref = thesis_reference("IJ")
    res = simulate(
        plant, make("canudas_nonlinear", plant), ref, duration=5.0, dt=1e-3, v0=ref(0.0)[1] + 0.05
    )
    x1t = res.state("x1_hat") - res.q
    x2t = res.state("x2_hat") - res.v
    assert np.abs(x1t).max() < 1e-3  # on the patch (|x̃1| ≤ Λ1·dt scale) throughout
    assert np.abs(x2t[res.t > 4.0]).max() < 0.1 * np.abs(x2t[res.t < 0.1]).max()
    assert np.abs(res.e[res.t > 4.0]).max() < 0.1 * np.abs(res.e).max()


def test_canudas_nonlinear_pi0_pi1_are_pinocchio_derivatives(arms):
    """π0(x1, χ) = ∂(C(x1, v)v)/∂v|χ and π1(x1, χ) = ∂(C(x1, v)χ)/∂v|χ (a6.5–a6.6), against
    central differences of Pinocchio's C; for the Christoffel C, π0 = 2C and π1 = C."""
    plant = arms["ur5"]
    law = make("canudas_nonlinear", plant)
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(3):
        q, chi, _ = plant.random_state(rng)
        fd0 = np.column_stack(
            [
                (plant.C(q, chi + h * e) @ (chi + h * e) - plant.C(q, chi - h * e) @ (chi - h * e))
                / (2 * h)
                for e in np.eye(plant.n)
            ]
        )
        fd1 = np.column_stack(
            [
                (plant.C(q, chi + h * e) - plant.C(q, chi - h * e)) @ chi / (2 * h)
                for e in np.eye(plant.n)
            ]
        )
        np.testing.assert_allclose(law.pi0(q, chi), fd0, atol=1e-6)
        np.testing.assert_allclose(law.pi1(q, chi), fd1, atol=1e-6)
        np.testing.assert_allclose(law.pi0(q, chi), 2 * plant.C(q, chi), atol=1e-9)


def test_canudas_adaptive_printed_settings_need_a_small_step(arms):
    """Table V's gains (K2 = 200, Λ2 = 0.1, φ with σ = (1, 8, 8)) with θ̂(0) = θ*: at dt = 1e-4
    the observer stays on its patch and the arm tracks; at dt = 1e-3 the equivalent-control
    cancellation of the observer's +K2 S′ term fails and the run diverges (documented in the
    reproduction report). Here: 1 s at 1e-4."""
    plant = arms["thesis_2dof_vertical"]
    res = simulate(
        plant,
        make("canudas_adaptive", plant),
        thesis_reference("IJ"),
        duration=1.0,
        dt=1e-4,
        theta0="true",
        record_every=10,
    )
    x1t = res.state("x1_hat") - res.q
    assert np.abs(x1t).max() < 1e-3
    assert np.abs(res.e).max() < 0.02 * 0.3


@pytest.mark.parametrize("law_id", BASELINES)
@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_runs_five_seconds_on_real_arms(law_id, arm, arms):
    plant = arms[arm]
    ref = make_reference(
        "sines", plant.n, lower=plant.lower, upper=plant.upper, centre=plant.q_home
    )
    from thesis_ctl.tuning import safe_dt

    law = make(law_id, plant)
    dt = safe_dt(law)  # the step from the arm (≈ 6·10⁻⁵ s for canudas_adaptive: 1 s of it)
    res = simulate(
        plant,
        law,
        ref,
        duration=5.0 if dt >= 5e-4 else 1.0,
        dt=dt,
        theta0="zero",
        record_every=max(1, round(1e-2 / dt)),
    )
    assert not res.diverged and np.all(np.isfinite(res.q))
    # bounded: per joint, below half the reference's own excursion (smoke bound: the slow
    # generic adaptation of canudas_adaptive on the Panda's wrist lags most, ~0.3 of it)
    excursion = res.r.max(axis=0) - res.r.min(axis=0)
    assert np.all(np.abs(res.e).max(axis=0) < 0.5 * excursion)
