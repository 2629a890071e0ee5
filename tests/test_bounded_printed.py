"""`bounded_printed`: the bounded form of section 3.2.3 as printed (3.39–3.40, 5.15)."""

from __future__ import annotations

import numpy as np
import pytest

from thesis_ctl.controllers import Measurement, make
from thesis_ctl.loading import load_robot


def _printed_w(rd, rdd, v_lam_norm):
    """Eq. 5.15 typed from the thesis (line 1950), independently of the law's code."""
    return np.array(
        [
            [rdd[0], rdd[1], 0.0, rd[0], rd[1], 0.0, 0.0],
            [0.0, rdd[0], rdd[1], 0.0, 0.0, rd[0], v_lam_norm],
        ]
    )


def _diag(x, size):
    """A diagonal gain as a vector, whether stored as a diagonal matrix or as a vector."""
    a = np.asarray(x, dtype=float)
    return a.diagonal().copy() if a.ndim == 2 else np.broadcast_to(a, (size,)).copy()


@pytest.mark.parametrize("arm", ["thesis_2dof_payload", "thesis_2dof_vertical"])
def test_torque_and_adaptation_are_the_printed_equations(arm):
    """τ = Wθ̂ − K1e − K2ė − σ‖e‖²S and θ̂' = −k_g WᵀS with 5.15's W, at random states."""
    robot = load_robot(arm)
    law = make("bounded_printed", robot)
    assert law.p == 7
    k1, k2, sig = (_diag(law.gains[k], 2) for k in ("K1", "K2", "sigma"))
    kg = _diag(law.gains["kg"], 7)
    lam0 = float(law.gains["lambda0"])
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, v, r, rd, rdd = (rng.normal(size=2) for _ in range(5))
        theta = rng.normal(size=7)
        e, ed = q - r, v - rd
        lam = lam0 / (1.0 + np.linalg.norm(e))
        S = ed + lam * e
        W = _printed_w(rd, rdd, np.linalg.norm(v - lam * e))
        tau_expected = W @ theta - k1 * e - k2 * ed - np.linalg.norm(e) ** 2 * sig * S
        rate_expected = -kg * (W.T @ S)
        tau, rate = law.calc(0.0, theta, Measurement(q, v), (r, rd, rdd))
        np.testing.assert_allclose(tau, tau_expected, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(rate, rate_expected, rtol=1e-12, atol=1e-12)


def test_printed_gains_on_table_iv_arm():
    law = make("bounded_printed", load_robot("thesis_2dof_payload"))
    assert float(law.gains["lambda0"]) == 0.5
    for name, val in (("K1", 75.0), ("K2", 40.0), ("sigma", 5000.0)):
        assert np.allclose(_diag(law.gains[name], 2), val), name
    assert np.allclose(_diag(law.gains["kg"], 7), 12.0)


def test_regressor_times_theta_star_is_m_rdd_plus_c_rd_but_for_the_printed_entry():
    """On a 3-DOF arm, Wθ*(q) = M(q)r̈ + C(q, x)ṙ (Pinocchio's) except the last C_nn entry,
    which 5.15 multiplies by ‖q̇ − λe‖ instead of ṙ_n."""
    from thesis_ctl.controllers.bounded_printed import printed_regressor

    robot = load_robot("thesis_3dof")
    law = make("bounded_printed", robot)
    n = robot.n
    assert law.p == n * (n + 1) // 2 + n * n
    rng = np.random.default_rng(2)
    q, x, rd, rdd = (rng.normal(size=n) for _ in range(4))
    nv = 0.7
    theta = law.theta_of(robot, q, x)
    W = printed_regressor(rd, rdd, nv)
    expected = robot.M(q) @ rdd + robot.C(q, x) @ rd
    expected[-1] += robot.C(q, x)[-1, -1] * (nv - rd[-1])
    np.testing.assert_allclose(W @ theta, expected, rtol=1e-10, atol=1e-10)


def test_runs_on_a_generic_arm_without_nan():
    from thesis_ctl import simulate
    from thesis_ctl.experiments import reference_for

    robot = load_robot("thesis_3dof")
    law = make("bounded_printed", robot)
    res = simulate(robot, law, reference_for(robot), duration=0.05, dt=1e-3)
    assert np.all(np.isfinite(res.state("theta_hat")))
