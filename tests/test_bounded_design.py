"""The generic design of the bounded form, its printed form and compensators 1–2 (issue 11;
errata G3, G4), each formula against an independent computation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.optimize import fsolve

from thesis_ctl.controllers import make
from thesis_ctl.controllers.base import Measurement
from thesis_ctl.controllers.dynamics import dynamics_bounds
from thesis_ctl.loading import load_robot
from thesis_ctl.tuning.adaptation import adaptation_gain, pd_gains
from thesis_ctl.tuning.bounds import arm_bounds, joint_box, sample_configurations
from thesis_ctl.tuning.conditions import conditions
from thesis_ctl.tuning.design import (
    DEFAULT_TARGETS,
    a3_lambda_limit,
    free_inertia,
    law_gains,
    model_free_pd,
)


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="module")
def xarm7():
    return load_robot("xarm7")


def test_free_inertia_is_the_schur_complement(xarm7):
    """1/(M⁻¹)_ii = M_ii − M_i,r M_rr⁻¹ M_r,i (the inertia of joint i with the others free),
    and D_f^½ M⁻¹ D_f^½ has a unit diagonal at q_home (where the floor is not active), so its
    largest eigenvalue is at most its trace (n when no entry is floored)."""
    M = arm_bounds(xarm7).m_home
    d = free_inertia(xarm7)
    n = xarm7.n
    schur = np.empty(n)
    for i in range(n):
        r = [k for k in range(n) if k != i]
        schur[i] = M[i, i] - M[i, r] @ np.linalg.solve(M[np.ix_(r, r)], M[r, i])
    assert np.allclose(d, np.maximum(schur, 1e-3 * d.max()), rtol=1e-9)
    s = np.sqrt(d)
    A = s[:, None] * np.linalg.inv(M) * s[None, :]
    assert np.allclose(np.diag(A), d / schur, rtol=1e-9)  # 1 where the floor is not active
    assert np.linalg.eigvalsh(A)[-1] <= np.trace(A) + 1e-9


def test_a3_lambda_limit_is_the_generalised_eigenvalue(ur5):
    """λ_A3 = min_q of the smallest generalised eigenvalue of (K2, M(q)): K2 − λM ≻ 0 just
    below it at every sampled q and singular at it at the worst q."""
    k2 = model_free_pd(ur5)[1]
    lam = a3_lambda_limit(ur5, k2)
    qs = sample_configurations(ur5, 20, 0)
    ev = [eigh(np.diag(k2), ur5.M(q), eigvals_only=True)[0] for q in qs]
    assert lam == pytest.approx(min(ev), rel=1e-9)
    for q in qs:
        assert np.linalg.eigvalsh(np.diag(k2) - 0.999 * lam * ur5.M(q))[0] > 0.0
    worst = qs[int(np.argmin(ev))]
    assert abs(np.linalg.eigvalsh(np.diag(k2) - lam * ur5.M(worst))[0]) < 1e-9 * k2.max()


@pytest.mark.parametrize("arm", ["ur5", "xarm7", "z1"])
def test_model_free_pd_holds_gravity_within_the_tolerance(arm):
    """The PD part alone, K1 e = −g(q_home + e) (the arm at rest, no model of g), settles
    within ε_i = position_tolerance · min(1, h_i) of q_home on every joint (Pinocchio's g at
    the true equilibrium, solved by fsolve)."""
    robot = load_robot(arm)
    k1, k2, lam0 = model_free_pd(robot)
    qh = np.asarray(robot.q_home, dtype=float)
    e = fsolve(lambda x: k1 * x + robot.g(qh + x), np.zeros(robot.n), xtol=1e-13)
    assert np.allclose(k1 * e + robot.g(qh + e), 0.0, atol=1e-8 * np.abs(robot.g(qh)).max())
    lo, hi = joint_box(robot)
    eps = DEFAULT_TARGETS.position_tolerance * np.minimum(np.minimum(qh - lo, hi - qh), 1.0)
    assert np.all(np.abs(e) <= eps)
    assert np.all(k2 == 2.0 * DEFAULT_TARGETS.bandwidth * free_inertia(robot))
    assert 0.0 < lam0 < a3_lambda_limit(robot, k2)


def test_bounded_layer_term_is_a_capped_linear_feedback(xarm7):
    """With δ = 0 and the slope cap s, the bound term is −clip(s_i S_i, −ρ̂_i, ρ̂_i): typed
    from the definition, at random states, with ρ̂_i = φᵀθ̂_i."""
    law = make("bounded", xarm7, friction_compensation="off")
    g = law.gains
    assert g["boundary_layer"] == 0.0 and np.array_equal(g["layer_slope"], g["K2"])
    assert law.is_smooth
    rng = np.random.default_rng(4)
    n = xarm7.n
    for _ in range(20):
        q = xarm7.q_home + rng.normal(0.0, 0.2, n)
        v, r, rd, rdd = rng.normal(0.0, 0.5, (4, n))
        r = r * 0.1 + xarm7.q_home
        z = np.abs(rng.normal(0.0, 0.5, 3 * n)) * np.tile(np.asarray(g["K2"]), 3)
        tau, _ = law.calc(0.0, z, Measurement(q, v), (r, rd, rdd))
        e, ed = q - r, v - rd
        ne = np.linalg.norm(e)
        lam = g["lambda0"] / (1.0 + ne)
        S = ed + lam * e
        phi = np.array([np.linalg.norm(rdd), np.linalg.norm(v - lam * e) * np.linalg.norm(rd), 1])
        rho = phi @ z.reshape(3, n)
        pd = -g["K1"] * e - g["K2"] * ed - ne**2 * g["sigma"] * S
        expected = pd - np.clip(g["layer_slope"] * S, -rho, rho)
        assert np.allclose(tau, expected, rtol=1e-12, atol=1e-12)


def test_bounded_adaptation_gain_gives_each_bound_its_mode(ur5):
    """k_g of bound j, joint i = K2_i/(τ_a max φ_j²): the linear mode of the bound's
    adaptation outside the layer, M Ṡ_i = −K2_i S_i − ρ̂_i, ρ̂_i' = k_g φ_j² S_i, has
    k_g φ_j²/K2_i ≤ 1/τ_a at the unit-scale samples, with equality for the constant (G) bound."""
    g = law_gains("bounded", ur5)
    kg = np.asarray(g["kg"]).reshape(3, ur5.n)
    k2 = np.asarray(g["K2"])
    assert np.allclose(kg[2] / k2, 1.0 / DEFAULT_TARGETS.adaptation_time)
    rng = np.random.default_rng(1)
    for _ in range(40):
        vr, ar = rng.uniform(-1.0, 1.0, (2, ur5.n))
        phi2 = np.array([ar @ ar, (vr @ vr) ** 2, 1.0])
        assert np.all(
            kg * phi2[:, None] / k2[None, :] <= 1.0 / DEFAULT_TARGETS.adaptation_time * (1 + 1e-12)
        )


def test_bounded_conditions_report_a3s_region(ur5):
    """The A3 region conditions hold as reported, also at fresh random states."""
    law = make("bounded", ur5)
    by = {c.name: c for c in conditions(law)}
    assert by["A3 region: K2 − λ₀M ≻ 0"].holds
    assert by["A3 region: 4K1 − λ₀(K2 − λ₀M) ≻ 0"].holds
    k1, k2, lam0 = (np.asarray(law.gains[k]) for k in ("K1", "K2", "lambda0"))
    rng = np.random.default_rng(11)
    lo, hi = joint_box(ur5)
    for q in rng.uniform(lo, hi, (50, ur5.n)):
        A = np.diag(k2) - lam0 * ur5.M(q)
        assert np.linalg.eigvalsh(A)[0] > 0.0
        assert np.linalg.eigvalsh(np.diag(4.0 * k1) - lam0 * A)[0] > 0.0


def test_bounded_printed_gravity_premise_fails_whatever_the_gains(ur5):
    """5.15's W is zero at rest (q̇ = ṙ = r̈ = 0), while the model term is g(q): the premise
    W θ* = M r̈ + C ṙ + g fails by max‖g‖ on ur5 — for every θ and every gain."""
    from thesis_ctl.controllers.bounded_printed import printed_regressor

    law = make("bounded_printed", ur5)
    (c, *_) = conditions(law)
    assert not c.holds and not c.satisfiable
    assert c.rhs == pytest.approx(arm_bounds(ur5).g_max)
    W = printed_regressor(np.zeros(ur5.n), np.zeros(ur5.n), 0.0)
    assert not np.any(W)
    assert np.linalg.norm(ur5.g(ur5.q_home)) > 0.0
    asr = load_robot("asr_twodof")  # a horizontal arm: g ≡ 0, the premise's gravity part holds
    (c0, *_) = conditions(make("bounded_printed", asr))
    assert c0.holds


def test_compensator_designs(ur5):
    """compensator1: the per-parameter design and λ₀ = 1; compensator2: the design over λ₀²,
    kept (with the same factor) when the law is given another parameterization."""
    kd = pd_gains(ur5)[1]
    c1 = make("compensator1", ur5)
    assert np.array_equal(c1.gains["kg"], adaptation_gain(ur5, kd))
    assert c1.gains["lambda0"] == 1.0 and c1.gains["lambda0"] > 0.25
    c2 = make("compensator2", ur5)
    lam0 = c2.gains["lambda0"]
    assert np.allclose(c2.gains["kg"] * lam0**2, adaptation_gain(ur5, kd), rtol=1e-12)
    other = make("compensator2", ur5, parameterization="base+friction")
    assert np.allclose(
        other.gains["kg"] * lam0**2,
        adaptation_gain(ur5, kd, parameterization=other.param),
        rtol=1e-12,
    )


def test_dynamics_bounds_use_the_box_of_placeholder_limits():
    """double_pendulum's placeholder limits lower = upper = 0 are sampled as q_home ± π (as
    arm_bounds does): its gravity bound is m g l-sized, not g(0) = 0."""
    dp = load_robot("double_pendulum")
    rows = dynamics_bounds(dp)
    lo, hi = joint_box(dp)
    rng = np.random.default_rng(2)
    g_max = max(np.abs(dp.g(q)).max() for q in rng.uniform(lo, hi, (200, dp.n)))
    assert rows[:, 2].max() > 0.5 * g_max > 0.0
