"""The proposed sliding-observer laws of chapter 4 (controllers/proposed_observers.py).

What is checked, law by law (errata C14–C17 in docs/thesis-errata.md):

* the implemented τ and ż equal the docstring's equations, recomputed here from the plant's own
  M, C, g (Robot.M/C/g: a different code path from the regressor, ABA and RNEA derivatives);
* the printed gains are the defaults on the vertical arm;
* with the exact model and zero initial error the laws track; the adaptive laws converge from
  θ̂(0) = 0; x̃1 stays on the sliding patch and x̃2 converges (to its bound, for 4.2.3–4.2.4);
* the Lyapunov claims: what holds (4.29, 4.32, a5.13 with a boundary layer, within the jitter
  of the switching term at the step) and what does not (the hard-sgn adaptation drifts; 4.62 /
  4.78 grow from V(0) = 0 because r̈ forces x̃2; the (e1, e2) block of −V̇ is indefinite);
* how τ_d enters the sign-sign law;
* every law runs 5 s on ur5 and on the Panda.
"""

from __future__ import annotations

import numpy as np
import pytest

from thesis_ctl import ConfigError, load_robot
from thesis_ctl.controllers import Measurement, make
from thesis_ctl.controllers.proposed_observers import SubsetParameterization
from thesis_ctl.parameters import make_parameterization
from thesis_ctl.simulate import simulate
from thesis_ctl.trajectories import make_reference, thesis_reference

VERT = "thesis_2dof_vertical"
ADAPTIVE = ("observer_uncertainty", "observer_tracking")
NONLINEAR = ("observer_extended", "observer_signsign")


@pytest.fixture(scope="module")
def vertical():
    return load_robot(VERT)


def _ref(res, k):
    return res.r[k], res.rd[k], res.rdd[k]


def _V(law, plant, res, **kw):
    return np.array(
        [
            law.lyapunov(plant, res.t[k], res.q[k], res.v[k], res.z[k], _ref(res, k), **kw)
            for k in range(len(res.t))
        ]
    )


def _rise(V):
    """Largest increase of V over any earlier value: max_t [V(t) − min_{s≤t} V(s)]."""
    return float(np.max(V - np.minimum.accumulate(V)))


def _obs_err(res):
    return res.state("x1_hat") - res.q, res.state("x2_hat") - res.v


# ------------------------------------------------------------------------- defaults, options
def test_printed_gains_are_the_defaults_on_the_vertical_arm(vertical):
    # every entry of the printed-gains table is checked in test_controllers.py; here:
    # Table V adapts nine parameters, Table VI eight (the thesis regressor without J)
    assert make("observer_uncertainty", vertical).p == 9
    law = make("observer_tracking", vertical)
    assert law.p == 8 and "J" not in law.parameter_names
    assert isinstance(law.param, SubsetParameterization)
    # σ = 23 printed as a scalar: I + σ² = 530 I
    np.testing.assert_allclose(make("observer_extended", vertical)._s2, [530.0, 530.0])
    np.testing.assert_allclose(
        make("observer_signsign", vertical).disturbance_torque(0.0), [0.1, 0.1]
    )


def test_options_are_validated(vertical):
    with pytest.raises(ConfigError, match="pi1_sign"):
        make("observer_extended", vertical, pi1_sign=0)
    with pytest.raises(ConfigError, match="e_square"):
        make("observer_extended", vertical, e_square="cube")
    with pytest.raises(ConfigError, match="disturbance"):
        make("observer_signsign", vertical, disturbance="plant")
    with pytest.raises(ConfigError, match="cannot drop"):
        SubsetParameterization(make_parameterization(vertical, "thesis"), ("nope",))
    law = make("observer_uncertainty", vertical)
    q = np.zeros(2)
    z = law.initial_state(q, q, (q, q, q), np.zeros(law.p))
    with pytest.raises(ValueError, match="form"):
        law.lyapunov(vertical, 0.0, q, q, z, (q, q, q), form="4.99")


# ------------------------------------------------------------------------- the equations
def _state(law, robot, rng):
    q, v, a = robot.random_state(rng)
    ref = tuple(x + 0.05 * rng.standard_normal(robot.n) for x in (q, v, a))
    theta = law.theta_star(robot) if law.adaptive else None
    z = law.initial_state(q, v, ref, theta)
    sl = law.state_slices()
    z[sl["x1_hat"]] = q + 1e-3 * rng.choice([-1.0, 1.0], robot.n) * rng.uniform(0.5, 1, robot.n)
    z[sl["x2_hat"]] = v + 0.02 * rng.standard_normal(robot.n)
    return q, v, ref, z


@pytest.mark.parametrize("arm", [VERT, "ur5"])
@pytest.mark.parametrize("law_id", ADAPTIVE)
def test_adaptive_law_is_the_printed_equations(law_id, arm, vertical, ur5):
    """4.14 / 4.38 (observer), 4.15–4.21a (control), 4.21c + 4.28 (v), 4.21b (adaptation),
    recomputed from the plant's M, C, g with θ̂ = θ* (so M̂ = M, Ĉ = C, ĝ = g)."""
    robot = vertical if arm == VERT else ur5
    robot.base_parameters()  # cached on the fixture, so the law's copy does not recompute it
    rng = np.random.default_rng(3)
    law = make(law_id, robot, boundary_layer=0.0)  # the printed sgn (generic gains use sat)
    q, _, ref, z = _state(law, robot, rng)
    tau, zdot = law.calc(0.7, z, Measurement(q), ref)
    sl = law.state_slices()
    g = law.gains
    r, rd, rdd = ref
    x1h, x2h = z[sl["x1_hat"]], z[sl["x2_hat"]]
    M, C, gq = robot.M, robot.C, robot.g(q)
    lam = g["Lam"]
    e = q - r
    qr_d = rd - lam * e
    qr_dd = rdd - lam * (x2h - rd)
    Sp = x2h - qr_d
    tau_ref = M(q) @ qr_dd + C(q, x2h) @ qr_d + gq - g["K2"] * Sp
    np.testing.assert_allclose(tau, tau_ref, rtol=1e-9, atol=1e-9)
    s = np.sign(x1h - q)
    l1s = g["Lam1"] * s
    W = -M(q) @ np.diag(lam) + C(q, qr_d) - np.diag(g["K2"])
    rho = (
        g["sigma01"] * rd @ rd + g["sigma11"] + g["sigma12"] * np.linalg.norm(tau_ref)
    ) + np.linalg.norm(rdd)
    v_term = -rho * l1s / np.linalg.norm(l1s)
    x1t = x1h - q
    x2h_dot = rdd - g["Gamma2"] * x1t - g["Lam2"] * s - W.T @ (Sp - l1s) + v_term
    if law_id == "observer_tracking":
        x2h_dot -= g["Gamma_e"] * e
    np.testing.assert_allclose(zdot[sl["x1_hat"]], x2h - g["Gamma1"] * x1t - l1s, atol=1e-12)
    np.testing.assert_allclose(zdot[sl["x2_hat"]], x2h_dot, rtol=1e-9, atol=1e-8)
    # adaptation: Γ θ̂' = −Yᵀ S_eq, so θ*ᵀ Γ θ̂' = −(Y θ*)ᵀ S_eq with Y θ* the plant's torque
    S_eq = Sp - l1s
    Ytheta = M(q) @ (qr_dd + lam * l1s) + C(q, x2h - l1s) @ qr_d + gq
    theta_dot = zdot[sl["theta_hat"]]
    lhs = law.theta_star(robot) @ (theta_dot / g["Gamma_inv"])
    np.testing.assert_allclose(lhs, -Ytheta @ S_eq, rtol=1e-8)


@pytest.mark.parametrize(
    ("law_id", "arm", "kw"),
    [
        ("observer_extended", VERT, {}),
        ("observer_extended", VERT, {"e_square": "signed", "pi1_sign": -1}),
        ("observer_extended", "ur5", {"e_square": "norm"}),
        ("observer_signsign", VERT, {}),
        ("observer_signsign", "ur5", {"disturbance": "cancelled"}),
    ],
)
def test_nonlinear_law_is_the_printed_equations(law_id, arm, kw, vertical, ur5):
    """4.55 / 4.71 (control, π0 = 2C) and 4.50 / 4.66 with 4.52–4.54 / 4.68–4.70 (observer),
    x̃2 in u2 replaced by its sliding-patch value Λ1 s + Γe1 e², from the plant's M, C, g."""
    robot = vertical if arm == VERT else ur5
    rng = np.random.default_rng(5)
    law = make(law_id, robot, **kw)
    q, _, ref, z = _state(law, robot, rng)
    t = 0.7
    tau, zdot = law.calc(t, z, Measurement(q), ref)
    sl = law.state_slices()
    g = law.gains
    r, rd, rdd = ref
    x1h, x2h = z[sl["x1_hat"]], z[sl["x2_hat"]]
    M, C, gq = robot.M(q), robot.C, robot.g(q)
    e1 = q - r
    tau_c = M @ (rdd - g["K2"] * (x2h - rd) - g["K1"] * e1) + C(q, rd) @ rd + gq
    tau_c += 2.0 * C(q, rd) @ (x2h - rd)  # π0(x1, ṙ) = 2 C(x1, ṙ) for the Christoffel C
    tau_d = np.zeros(robot.n)
    if law_id == "observer_signsign":
        tau_d = g["tau_d"] * (np.cos(2 * t) + np.cos(3 * t))
    np.testing.assert_allclose(tau, tau_c - tau_d, rtol=1e-9, atol=1e-9)
    tau_obs = tau_c if kw.get("disturbance") == "cancelled" else tau_c - tau_d
    E = {"elementwise": e1 * e1, "signed": e1 * np.abs(e1), "norm": np.full(robot.n, e1 @ e1)}[
        kw.get("e_square", "elementwise")
    ]
    x1t = x1h - q
    s = np.sign(x1t)
    l1s = g["Lam1"] * s
    x2t_eq = l1s + g["Gamma_e1"] * E
    xi = g["xi0"] + g["xi1"] * np.linalg.norm(tau_obs) + g["xi2"] * x2h @ x2h
    pi1 = kw.get("pi1_sign", 1) * C(q, x2h)
    rhs = tau_obs - C(q, rd) @ rd - gq - (np.diag(g["Q"]) + pi1) @ l1s
    rhs -= (1.0 + g["sigma"] ** 2) * x2t_eq
    x2h_dot = rdd - g["Gamma_e2"] * E - g["Gamma2"] * x1t + np.linalg.solve(M, rhs)
    x2h_dot -= g["L1"] * np.sign(x2t_eq) * xi
    if law_id == "observer_signsign":
        x2h_dot -= g["L2"] * np.sign(x2t_eq) * np.sign(e1)
    x1h_dot = x2h - g["Gamma_e1"] * E - l1s - g["Gamma1"] * x1t
    np.testing.assert_allclose(zdot[sl["x1_hat"]], x1h_dot, atol=1e-12)
    np.testing.assert_allclose(zdot[sl["x2_hat"]], x2h_dot, rtol=1e-8, atol=1e-8)


# ------------------------------------------------------------------------- 4.2.1, 4.2.2
@pytest.mark.parametrize("law_id", ADAPTIVE)
def test_adaptive_law_converges_and_its_lyapunov_functions_do_not_increase(law_id, vertical):
    """θ̂(0) = 0, printed gains with a boundary layer w = 10⁻⁵ (sat gives the equivalent value
    the analysis uses; w > λ1·dt/2.8 so RK4 resolves it), dt = 2·10⁻⁴.

    Tolerance on V: on the patch the unit vector v = −ρΛ1s/‖Λ1s‖ flips as x̃2 crosses 0; each
    flip moves x̂2 by at most ρ·dt, so V (½x̃2ᵀx̃2 ⊂ V) may jitter by ½(ρ_max dt)² at the step.
    Measured: max rise 1.3·10⁻⁶ (2·10⁻⁴) and 3.0·10⁻⁷ (10⁻⁴): ∝ dt², far below ½(ρ dt)² ≈ 1.8·10⁻⁴.
    """
    dt = 2e-4
    law = make(law_id, vertical, boundary_layer=1e-5)
    ref = thesis_reference("IJ")
    res = simulate(vertical, law, ref, duration=3.0, dt=dt, theta0="zero", record_every=5)
    rho = max(law.phi(None, res.tau[k], _ref(res, k)) for k in range(len(res.t)))
    tol = 0.5 * (rho * dt) ** 2
    for form in ("patch", "closed_loop"):  # 4.29 / a5.4 and 4.32 / a5.13
        V = _V(law, vertical, res, form=form)
        assert _rise(V) <= tol, (form, _rise(V), tol)
        assert V[-1] < 0.97 * V[0]
    # from θ̂(0) = 0: the velocity error settles within a second (Table V prints 0.03 rad/s),
    # e stays at the printed order (a few % of max|r|), ‖θ̃‖ falls (slowly: little excitation)
    first, last = res.t < 1.0, res.t > 2.0
    assert np.abs(res.ed[first]).max() > 0.01
    assert np.abs(res.ed[last]).max() < 0.35 * np.abs(res.ed[first]).max()
    assert np.abs(res.e).max() < 0.005
    star = law.theta_star(vertical)
    th = res.state("theta_hat")
    assert np.linalg.norm(th[-1] - star) < 0.99 * np.linalg.norm(star)
    # x̃1 on the sliding patch (|x̃2| < λ1 = 0.1) after a transient
    x1t, x2t = _obs_err(res)
    late = res.t > 0.5
    assert np.abs(x1t[late]).max() < 1e-6
    assert np.abs(x2t[late]).max() < 0.2 * 0.1


def test_exact_model_and_zero_initial_error_track(vertical):
    """θ̂(0) = θ*, zero initial error: the errors stay at the jitter level (sat, dt = 2·10⁻⁴)."""
    for law_id in ADAPTIVE:
        law = make(law_id, vertical, boundary_layer=1e-5)
        res = simulate(vertical, law, thesis_reference("IJ"), duration=1.0, dt=2e-4, theta0="true")
        x1t, x2t = _obs_err(res)
        assert np.abs(res.e).max() < 1e-4
        assert np.abs(x1t).max() < 1e-6 and np.abs(x2t).max() < 0.02
        th = res.state("theta_hat")
        assert np.abs(th[-1] - law.theta_star(vertical)).max() < 0.02


def test_printed_hard_sgn_adaptation_drifts(vertical):
    """With sgn (as printed) the chattering s = ±1 makes 4.21b biased: Y(·, q̈r' + ΛΛ1 s) and
    S' − Λ1 s both carry s, and s∘s = 1 instead of the equivalent value's s_eq² ≈ 0. For the
    M11_0 column [a_r1; 0] the bias is Γ⁻¹Λ11λ1² = 17·10·0.01 = 1.7/s, for J [a_r1; a_r2]
    Γ⁻¹(Λ11 + Λ22)λ1² = 1.87/s: θ̂ leaves θ* and V (4.29) grows although V(0) = 0."""
    dt = 2e-4
    slopes = {}
    for bl in (0.0, 1e-5):
        law = make("observer_uncertainty", vertical, boundary_layer=bl)
        ref = thesis_reference("IJ")
        res = simulate(vertical, law, ref, duration=1.2, dt=dt, theta0="true", record_every=5)
        dth = res.state("theta_hat") - law.theta_star(vertical)
        sel = res.t > 0.2
        slopes[bl] = dict(
            zip(law.parameter_names, np.polyfit(res.t[sel], dth[sel], 1)[0], strict=True)
        )
        V = _V(law, vertical, res)
        if bl == 0.0:
            assert V[-1] > 0.2  # from V(0) = 0; the jitter tolerance is ~10⁻⁴
        else:
            assert V.max() < 1e-4
    for name, pred in (("M11_0", 1.7), ("J", 1.87)):
        assert 0.5 * pred < slopes[0.0][name] < 1.2 * pred, (name, slopes[0.0][name])
        assert abs(slopes[1e-5][name]) < 0.02


# ------------------------------------------------------------------------- 4.2.3, 4.2.4
def test_nonlinear_laws_track_and_observer_reaches_its_patch(vertical):
    """Printed gains, sgn, dt = 10⁻⁴, x̃2(0) = 0.05: x̃1 reaches the patch and x̃2 converges —
    not to 0 but to the ball the r̈ of 4.50b forces, ‖x̃2‖ ≲ ‖M r̈‖/(λmin(Q) + 1 + σ²)."""
    ref = thesis_reference("IJ")
    v0 = ref(0.0)[1] - 0.05
    for law_id in NONLINEAR:
        law = make(law_id, vertical)
        res = simulate(vertical, law, ref, duration=1.2, dt=1e-4, v0=v0, record_every=4)
        x1t, x2t = _obs_err(res)
        late = res.t > 0.4
        assert np.abs(x1t[late]).max() < 1e-5
        Mr = max(np.linalg.norm(vertical.M(res.q[k]) @ res.rdd[k]) for k in range(len(res.t)))
        bound = Mr / (25.0 + 530.0)
        assert np.linalg.norm(x2t[late], axis=1).max() < 2.0 * bound
        assert np.linalg.norm(x2t[0]) > 0.05 and np.linalg.norm(x2t[-1]) < 2.0 * bound
        # tracking, once the 0.05 rad/s initial velocity error has gone: 0.1 % of max|r|
        assert np.abs(res.e[res.t > 0.8]).max() < 5e-4


@pytest.mark.parametrize("law_id", NONLINEAR)
def test_rdd_forces_the_observer_so_V_grows_from_zero(law_id, vertical):
    """e = x̃ = 0 is an equilibrium of 4.58–4.60 only if r̈ ≡ 0: 4.50b adds r̈ to a model-based
    prediction β(x1, ṙ) + u1 that already equals r̈ on the reference. With a constant reference
    V (4.62 / 4.78) stays 0; on IJ it grows from V(0) = 0 (claim 4.63 / 4.79 fails)."""
    gains = {"tau_d": 0.0} if law_id == "observer_signsign" else {}
    law = make(law_id, vertical, **gains)
    r0 = np.array([0.1, 0.3])
    z2 = np.zeros(2)

    def constant(t):
        return r0.copy(), z2.copy(), z2.copy()

    res = simulate(vertical, law, constant, duration=0.5, dt=1e-3)
    assert np.abs(_V(law, vertical, res)).max() < 1e-20
    res = simulate(vertical, law, thesis_reference("IJ"), duration=0.5, dt=1e-3)
    V = _V(law, vertical, res)
    assert V[0] == 0.0 and V.max() > 1e-4


def test_e_block_of_the_lyapunov_rate_is_indefinite_for_the_printed_gains(vertical):
    """Linearised at e = x̃2 = 0, ṙ = 0, V̇ of 4.62 = −[e1; e2]ᵀ P [e1; e2] with
    P = [[sym(MK1), ½(K1M + MK2 − K1)], [·, sym(MK2) − M]]. For the printed K1 = 280 (580),
    K2 = 5, P ≥ 0 needs every eigenvalue of M in (0.80, 1.28) ((0.85, 1.19)); the vertical arm's
    are 0.76…12.2. Balanced gains (K1 = K2 ≥ λmax(M)) would satisfy it. The printed condition
    a6.21 (with λm(M) = 0.765) is met for K1 = 280 (> 231) and not for 580 (< 992)."""
    q2 = np.linspace(-np.pi, np.pi, 73)
    Ms = [vertical.M(np.array([0.0, a])) for a in q2]

    def min_eig(k1, k2):
        K1, K2, out = k1 * np.eye(2), k2 * np.eye(2), []
        for M in Ms:
            P12 = 0.5 * (K1 @ M + M @ K2 - K1)
            P = np.block([[0.5 * (M @ K1 + K1 @ M), P12], [P12.T, 0.5 * (M @ K2 + K2 @ M) - M]])
            out.append(np.linalg.eigvalsh(P).min())
        return min(out)

    for law_id in NONLINEAR:
        g = make(law_id, vertical).gains
        assert min_eig(g["K1"][0], g["K2"][0]) < -100.0
    assert min_eig(100.0, 100.0) > 0.0
    lm = min(np.linalg.eigvalsh(M).min() for M in Ms)
    assert 0.76 < lm < 0.77
    need = [(0.5 * (lm - 1) * k1) ** 2 / (lm * 2 * lm * (5 - 1)) for k1 in (280.0, 580.0)]
    assert need[0] < 280.0 and need[1] > 580.0


def test_condition_a6_13_fails_for_the_printed_gains(vertical):
    """‖L1ξ‖ ≥ ‖r̈‖ (a6.13 / a7.3) is what would let L1 sgn(x̃2)ξ dominate x̃2ᵀM r̈: with
    L1 = 0.05, ξ0 = ξ1 = ξ2 = 0.05, ‖L1ξ‖ ≈ 0.036 against ‖r̈‖ up to 1.45 rad/s² on IJ."""
    law = make("observer_extended", vertical)
    res = simulate(vertical, law, thesis_reference("IJ"), duration=3.0, dt=1e-3, record_every=10)
    x2h = res.state("x2_hat")
    xi = 0.05 + 0.05 * np.linalg.norm(res.tau, axis=1) + 0.05 * np.sum(x2h**2, axis=1)
    L1xi = np.linalg.norm(0.05 * np.ones(2)) * xi
    rdd = np.linalg.norm(res.rdd, axis=1)
    assert L1xi.max() < 0.05 and rdd.max() > 1.0
    assert np.mean(L1xi >= rdd) < 0.1


def test_tau_d_is_injected_by_the_law_and_the_cancelled_reading_is_tau_d_free(vertical):
    """4.71 subtracts τ_d; 4.74b/4.75 have no τ_d and 4.76b has −M⁻¹τ_d: the law outputs
    4.55 − τ_d, the plant is undisturbed, the observer uses that output. Then τ_d forces e
    (V̇ ∋ −(e1 + e2)ᵀτ_d, indefinite). "cancelled" (plant disturbed by +τ_d, observer uses
    4.55) gives exactly the τ_d-free closed loop."""
    ref = thesis_reference("IJ")
    kw = dict(duration=2.0, dt=1e-3)
    bl = {"boundary_layer": 1e-4}  # continuous: the runs differ by rounding only, not chattering
    free = simulate(vertical, make("observer_signsign", vertical, tau_d=0.0, **bl), ref, **kw)
    inj = simulate(vertical, make("observer_signsign", vertical, **bl), ref, **kw)
    law = make("observer_signsign", vertical, disturbance="cancelled", **bl)
    canc = simulate(vertical, law, ref, disturbance=law.disturbance_torque, **kw)
    np.testing.assert_allclose(canc.q, free.q, atol=1e-10)
    np.testing.assert_allclose(canc.z, free.z, atol=1e-8)
    np.testing.assert_allclose(inj.tau_d, 0.0)  # nothing reaches the plant from outside
    assert np.abs(inj.e).max() > 1.3 * np.abs(free.e).max()


# ------------------------------------------------------------------------- other arms
@pytest.mark.parametrize("arm", ["ur5", "panda"])
@pytest.mark.parametrize("law_id", ADAPTIVE + NONLINEAR)
def test_runs_five_seconds_on_other_arms(law_id, arm, request):
    """Generic defaults (thesis_ctl.tuning), generic sines reference, θ̂(0) = 0 and the step
    from the arm (safe_dt). The adaptive laws' generic σ11 = max‖M⁻¹g‖ meets A4's free-fall
    condition (errata F1; with the former σ11 = 1 they diverged from θ̂(0) = 0 within 0.16 s);
    they run 1 s (their safe step is 1–4·10⁻⁴ s), the nonlinear observers 5 s."""
    from thesis_ctl.tuning import safe_dt

    robot = request.getfixturevalue(arm)
    robot.base_parameters()
    ref = make_reference("sines", robot.n, lower=robot.lower, upper=robot.upper)
    law = make(law_id, robot.copy())
    adaptive = law_id in ADAPTIVE
    dt = safe_dt(law)
    res = simulate(
        robot,
        law,
        ref,
        duration=1.0 if adaptive else 5.0,
        dt=dt,
        theta0="zero",
        record_every=max(1, round(1e-3 / dt)),
    )
    assert not res.diverged and np.all(np.isfinite(res.z))
    if adaptive:  # the matrix's target: worst joint ≤ 10 % of max|r| (0.45 % on the Panda)
        assert np.all(np.abs(res.e).max(axis=0) <= 0.1 * np.abs(res.r).max(axis=0))
    else:
        assert np.abs(res.e).max() < 0.05


def _generalised_eigh(M_hat, M):
    """μ, U with M̂U = MUdiag(μ), UᵀMU = I (an independent route: scipy's generalised eigh)."""
    from scipy.linalg import eigh

    return eigh(M_hat, M)


def test_inertia_band_projection_never_raises_the_adaptation_term_of_V():
    """G8: with the true M inside 2a·M ⪯ M_true ⪯ (b/2)·M (here M_true = M), the projected θ̂̇
    has θ̃ᵀΓθ̂̇ no larger than the law's (so V̇ is no larger); it is the law's own θ̂̇ where
    every generalised eigenvalue of M̂ against M is inside [2a, b/2]; and where one eigenvalue
    is outside the band, the projected rate no longer moves it further out."""
    from thesis_ctl.controllers.adaptive import inertia_band_projection

    robot = load_robot("ur5")
    par = make_parameterization(robot, "base")
    th_star = par.theta_star(robot)
    a, b = 0.1, 10.0
    rng = np.random.default_rng(11)
    gi = rng.uniform(0.5, 2.0, par.p) * 1e2
    active = {"lower": 0, "upper": 0}
    for k in range(60):
        q = robot.random_state(rng)[0]
        M = robot.M(q)
        if k % 3 == 0:
            th = th_star.copy()
        elif k % 3 == 1:  # M̂ well below M in some directions
            th = th_star * rng.uniform(-0.5, 1.5, par.p)
        else:  # M̂ well above M
            th = th_star * rng.uniform(4.0, 9.0, par.p)
        th_dot = rng.standard_normal(par.p) * gi
        out = inertia_band_projection(par, q, th, th_dot, gi, M, a, b)
        mu = _generalised_eigh(par.mass_matrix(q, th), M)[0]
        if mu[0] >= 2 * a and mu[-1] <= b / 2:
            assert out is th_dot
            continue
        if not np.array_equal(out, th_dot):
            active["lower" if mu[0] < 2 * a else "upper"] += 1
        tt = th - th_star
        assert tt @ (out / gi) <= tt @ (th_dot / gi) + 1e-9 * abs(tt @ (th_dot / gi))
    assert min(active.values()) >= 5, active
    # one eigenvalue outside the band: shift θ* along ∓Γ⁻¹c of a generalised eigenvector of M
    q = robot.random_state(rng)[0]
    M = robot.M(q)
    for side, j, target in (("lower", 0, 0.5 * a), ("upper", -1, 2.0 * b)):
        u = _generalised_eigh(M, M)[1][:, j]  # any M-normalised u: here μ = 1 for all
        c = par.mass_form_gradient(q, u)
        th = th_star + gi * c * ((target - 1.0) / (c @ (gi * c)))
        mu_h, U_h = _generalised_eigh(par.mass_matrix(q, th), M)
        assert (mu_h[0] < a < 2 * a < mu_h[1]) if side == "lower" else (mu_h[-1] > b > mu_h[-2])
        c_h = par.mass_form_gradient(q, U_h[:, j])
        sgn = 1.0 if side == "lower" else -1.0  # the law's rate pushes μ_j further out
        out = inertia_band_projection(par, q, th, -sgn * gi * c_h, gi, M, a, b)
        assert sgn * (c_h @ out) >= -1e-9 * (c_h @ (gi * c_h)), side


def test_projection_keeps_ur10_limited_from_running_away():
    """G8: on ur10_limited from θ̂(0) = 0, M̂(θ̂) of observer_uncertainty went indefinite without
    the projection and the wrist ran away (1.04 s in the 3 s matrix); with the designed band
    (M_lower, M_upper) the run tracks. (observer_tracking from ½θ*, which ran away at 2.78 s, is
    in the matrix.)"""
    from thesis_ctl.experiments import RunSpec, run_one

    outs = {
        band: run_one(
            RunSpec(
                key="g8",
                robot="ur10_limited",
                law="observer_uncertainty",
                trajectory=None,
                duration=1.3,
                dt=1.7e-4,
                theta0="zero",
                gains={} if band else {"M_lower": 0.0, "M_upper": 0.0},
            )
        )
        for band in (True, False)
    }
    assert outs[False].status == "diverged"
    assert outs[True].status == "ok", outs[True].divergence
    assert max(outs[True].metrics["tracking_error_pct"]) < 2.0
