"""The proposed laws of thesis chapter 3: accel, compensator1–3, bounded.

What is checked: the printed gains are the defaults on the thesis arms; exact parameters give
exact tracking; the laws converge from θ̂(0) = 0 where the thesis's analysis holds; each
stated Lyapunov function behaves as the derivation in docs/thesis-errata.md says —
non-increasing where the gain conditions hold, increasing (with the term that causes it
identified) where they do not; independent recomputations (the acceleration loop, the error
equation 3.8, P(q) and M̂(q)); and 5 s runs on ur5 and the Panda.
"""

from __future__ import annotations

import numpy as np
import pytest

from thesis_ctl import load_robot, simulate
from thesis_ctl.controllers import Measurement, make
from thesis_ctl.controllers.proposed_adaptive import (
    AccelFeedback,
    dynamics_bounds,
    estimated_mass_matrix,
)
from thesis_ctl.parameters import make_parameterization
from thesis_ctl.trajectories import make_reference, thesis_reference

PROPOSED = ["accel", "compensator1", "compensator2", "compensator3", "bounded"]
GH_BREAKS = (0.4, 1.5)  # signal G: ṙ jumps by 0.42 rad/s at 0.4 s; H: r̈ jumps at 1.5 s


@pytest.fixture(scope="module")
def arm3():
    return load_robot("thesis_3dof")


@pytest.fixture(scope="module")
def payload():
    return load_robot("thesis_2dof_payload")


@pytest.fixture(scope="module")
def vertical():
    return load_robot("thesis_2dof_vertical")


@pytest.fixture(scope="module")
def generic_arms():
    """ur5 and the Panda, loaded once; base parameters computed once (copies inherit them)."""
    out = {}
    for name in ("ur5", "panda"):
        robot = load_robot(name)
        robot.base_parameters()
        out[name] = robot
    return out


def _series(law, plant, res, fn="lyapunov", **kw):
    """One Lyapunov helper along a run (every helper takes the plant's q̈ as ``a``)."""
    out = []
    for k in range(len(res.t)):
        ref = (res.r[k], res.rd[k], res.rdd[k])
        f = getattr(law, fn)
        out.append(f(plant, res.t[k], res.q[k], res.v[k], res.z[k], ref, a=res.a[k], **kw))
    return np.array(out)


def _rise(t, V, breaks=()):
    """Largest increase V(t2) − V(t1), t1 < t2 in the same segment between breaks, relative
    to V at the segment's start (the sample at a break itself is dropped)."""
    seg = np.searchsorted(np.asarray(breaks, dtype=float), t, side="left")
    worst = 0.0
    for s in np.unique(seg):
        idx = np.flatnonzero(seg == s)
        idx = idx[1:] if s > 0 else idx
        v = V[idx]
        worst = max(worst, float(np.max((v - np.minimum.accumulate(v)) / max(v[0], 1e-300))))
    return worst


def _away_from(t, breaks, margin=3e-3):
    ok = np.ones(len(t), bool)
    for b in breaks:
        ok &= np.abs(t - b) > margin
    ok[:2] = ok[-2:] = False
    return ok


def _pct(res):
    return np.abs(res.e).max(axis=0) / np.abs(res.r).max(axis=0) * 100.0


# ------------------------------------------------------------------------------ defaults
def test_printed_gains_are_the_defaults_on_the_thesis_arms():
    """Values typed from Tables II and IV (the table-wide check is in test_controllers.py)."""
    law = make("accel", load_robot("thesis_3dof"))
    np.testing.assert_array_equal(law.gains["K3"], [0.001, 0.06, 0.001])
    law = make("bounded", load_robot("thesis_2dof_payload"))
    assert (law.gains["M_M"][0], law.gains["C_M"][0], law.gains["kg"][0]) == (20, 5, 12)


def test_listed_with_their_equations(capsys):
    from thesis_ctl.cli import main

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for law_id in PROPOSED:
        assert law_id in out


# ------------------------------------------------------------------------------ tracking
@pytest.mark.parametrize(
    ("law_id", "arm", "signals"),
    [
        ("accel", "thesis_3dof", "ABC"),
        ("accel", "thesis_2dof_vertical", "IJ"),
        ("compensator1", "thesis_2dof_vertical", "IJ"),
        ("compensator2", "thesis_2dof_vertical", "IJ"),
        ("compensator3", "thesis_2dof_vertical", "IJ"),
        ("compensator3", "thesis_3dof", "ABC"),
    ],
)
def test_exact_parameters_track_exactly(law_id, arm, signals):
    plant = load_robot(arm)
    law = make(law_id, plant)
    res = simulate(plant, law, thesis_reference(signals), duration=1.0, theta0="true")
    assert np.abs(res.e).max() < 1e-8
    # RK4 truncation at 1 ms: 1.9e-6 rad/s with compensator3's generic (ω = 20 rad/s) gains and
    # per-parameter k_g on thesis_3dof (5.8e-7 with the former scalar k_g; thesis_ctl.tuning)
    # and θ̂ moves by up to 2.7e-3 (2.8e-4 relative) under the per-parameter generic k_g
    assert np.abs(res.ed).max() < 4e-6
    np.testing.assert_allclose(res.z[-1], law.theta_star(plant), rtol=1e-3, atol=1e-4)


@pytest.mark.parametrize(
    ("law_id", "ratio"),
    [("compensator1", 0.3), ("compensator2", 0.02), ("compensator3", 0.05), ("bounded", 0.05)],
)
def test_converges_from_zero_on_GH(payload, law_id, ratio):
    """Table III/IV setting: θ̂(0) = 0, e(0) = 0; after G's jump and H's peak the error decays."""
    law = make(law_id, payload)
    res = simulate(payload, law, thesis_reference("GH"), duration=4.0, theta0="zero")
    first = np.abs(res.e[res.t <= 1.0]).max()
    last = np.abs(res.e[res.t >= 3.0]).max()
    assert last < ratio * first
    if law_id != "bounded":  # the bounds are not parameters: no "error" to shrink
        th0 = np.linalg.norm(law.theta_star(payload))
        assert np.linalg.norm(res.z[-1] - law.theta_star(payload)) < th0


def test_compensator_from_half_beats_zero(payload):
    for law_id in ("compensator1", "compensator2", "compensator3"):
        law = make(law_id, payload)
        e = {
            th0: _pct(simulate(payload, law, thesis_reference("GH"), duration=2.0, theta0=th0))
            for th0 in ("zero", "half")
        }
        assert np.all(e["half"] < e["zero"]), law_id


def test_bounded_true_bounds_track_better_than_zero(payload):
    law = make("bounded", payload)
    err = {}
    for th0 in ("zero", "true"):
        res = simulate(payload, law, thesis_reference("GH"), duration=2.0, theta0=th0)
        err[th0] = _pct(res)
        # the projection keeps every estimate in [0, θ_max]
        assert np.all(res.z >= 0.0) and np.all(res.z <= law._tmax + 1e-9)
    assert np.all(err["true"] < err["zero"])


# ------------------------------------------------------------------------------ accel
def test_accel_printed_adaptation_is_stuck_at_zero(arm3):
    """θ̂ = 0 ⇒ M̂ = 0 ⇒ P = 0 ⇒ θ̂' = 0: the printed law never leaves θ̂(0) = 0."""
    law = make("accel_printed", arm3)
    res = simulate(arm3, law, thesis_reference("ABC"), duration=0.5, theta0="zero")
    assert np.all(res.z == 0.0)
    assert _pct(res).max() > 10.0  # it is a PD law with acceleration feedback


def test_accel_printed_diverges_from_half_exact_variant_converges(arm3):
    ref = thesis_reference("ABC")
    law = make("accel_printed", arm3)  # kg = 1000, Whitcomb's
    res = simulate(arm3, law, ref, duration=1.0, theta0="half", raise_on_divergence=False)
    assert res.diverged and res.t[-1] < 0.5
    eigs = [
        np.linalg.eigvalsh(estimated_mass_matrix(law.param, res.q[k], res.z[k]))[0]
        for k in range(0, len(res.t), 10)
    ]
    assert min(eigs) < 0.0  # M̂ became indefinite, so M̂ + K3 could become singular
    exact = AccelFeedback(arm3, adaptation="exact")
    for th0 in ("zero", "half"):
        res = simulate(arm3, exact, ref, duration=2.0, theta0=th0)
        assert _pct(res).max() < 1.0


def test_accel_resolved_acceleration_and_error_equation(arm3):
    """(M + K3)q̈ = τ₀ − h with τ₀ = τ(q̈ = 0); the error equation (3.8) with W(q, q̇, ṙ, q̈)."""
    law = make("accel", arm3)
    res = simulate(arm3, law, thesis_reference("DEF"), duration=0.2, theta0="half")
    K3 = np.diag(law.gains["K3"])
    ts = law.theta_star(arm3)
    for k in range(0, len(res.t), 37):
        q, v, a, z = res.q[k], res.v[k], res.a[k], res.z[k]
        ref = (res.r[k], res.rd[k], res.rdd[k])
        M, h = arm3.M(q), arm3.nle(q, v)
        tau0, _ = law.calc(res.t[k], z, Measurement(q, v, np.zeros(3)), ref)
        np.testing.assert_allclose((M + K3) @ a, tau0 - h, rtol=1e-9, atol=1e-8)
        np.testing.assert_allclose(M @ a + h, res.tau[k], rtol=1e-9, atol=1e-8)
        np.testing.assert_array_equal(law.dtau_da(res.t[k], z, Measurement(q, v, a), ref), -K3)
        # (3.8): (M̂ + K3) ė₂ = −[C(q, q̇)e₂ + K1e₁ + K2e₂ + W(q, q̇, ṙ, q̈)θ̃]
        e1, e2 = ref[0] - q, ref[1] - v
        Wa, _ = law.param.regress(q, v, ref[1], a)
        Mh = estimated_mass_matrix(law.param, q, z)
        lhs = (Mh + K3) @ (ref[2] - a)
        rhs = -(arm3.C(q, v) @ e2 + law.gains["K1"] * e1 + law.gains["K2"] * e2 + Wa @ (z - ts))
        np.testing.assert_allclose(lhs, rhs, rtol=1e-9, atol=1e-8)


def test_p_matrix_against_a_direct_inverse(arm3):
    law = make("accel", arm3)
    rng = np.random.default_rng(3)
    ts = law.theta_star(arm3)
    for _ in range(5):
        q, _, _ = arm3.random_state(rng)
        M = arm3.M(q)  # independent route (CRBA) to M̂ at θ̂ = θ*
        P = law.p_matrix(q, ts)
        np.testing.assert_allclose(P, M @ np.linalg.inv(M + np.diag(law.gains["K3"])), rtol=1e-10)
        th = ts * rng.uniform(0.2, 1.5, ts.size)
        Mh = estimated_mass_matrix(law.param, q, th)
        np.testing.assert_allclose(
            law.p_matrix(q, th),
            Mh @ np.linalg.inv(Mh + np.diag(law.gains["K3"])),
            rtol=1e-9,
            atol=1e-12,
        )


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_estimated_mass_matrix_fast_path(name):
    """The Jacobian route (base/standard θ) equals CRBA at θ* and the column route anywhere."""
    robot = load_robot(name).copy()
    robot.model.armature = np.linspace(0.1, 0.5, robot.n)
    rng = np.random.default_rng(5)
    for spec in ("base", "standard"):
        param = make_parameterization(robot, spec)
        ts = param.theta_star(robot)
        q, _, _ = robot.random_state(rng)
        np.testing.assert_allclose(estimated_mass_matrix(param, q, ts), robot.M(q), atol=1e-10)
        th = rng.standard_normal(param.p)  # not physical
        g = param.gravity(q, th)
        cols = np.column_stack([param.mass_times(q, ek, th, g) for ek in np.eye(robot.n)])
        np.testing.assert_allclose(estimated_mass_matrix(param, q, th), cols, atol=1e-9)


# ------------------------------------------------------------------------------ Lyapunov
def test_accel_printed_V_increases_because_theta_terms_do_not_cancel(arm3):
    """V (3.11) rises along the printed law; V̇ = (terms without θ̃) + sᵀ(P − D)Wθ̃, and where
    V rises the θ̃ residual (0 only if M̂ = M, A1's tacit assumption) is positive."""
    law = make("accel_printed", arm3)
    res = simulate(arm3, law, thesis_reference("DEF"), duration=2.0, theta0="half")
    V = _series(law, arm3, res)
    assert _rise(res.t, V) > 0.1
    parts = _series(law, arm3, res, fn="lyapunov_rate_parts")
    dV = np.gradient(V, res.t)
    ok = _away_from(res.t, ())
    total = parts.sum(axis=1)
    assert np.abs(dV[ok] - total[ok]).max() < 1e-2 * np.abs(total[ok]).max()
    rising = ok & (dV > 1e-3 * np.abs(dV).max())
    assert rising.sum() > 50
    assert np.mean(parts[rising, 1] > 0.0) > 0.9


def test_accel_exact_variant_augmented_V_never_increases(arm3):
    law = AccelFeedback(arm3, adaptation="exact")
    res = simulate(arm3, law, thesis_reference("ABC"), duration=2.0, theta0="zero")
    Va = _series(law, arm3, res, form="augmented")
    assert _rise(res.t, Va) < 1e-9


def test_accel_exact_variant_rate_of_3_11_matches_finite_differences(arm3):
    """V̇ of (3.11) with the plant's M along the exact adaptation: the formula of
    lyapunov_rate_parts against np.gradient of V."""
    law = AccelFeedback(arm3, adaptation="exact")
    res = simulate(arm3, law, thesis_reference("DEF"), duration=0.5, theta0="half")
    V = _series(law, arm3, res)
    rate = _series(law, arm3, res, fn="lyapunov_rate")
    ok = _away_from(res.t, ())
    dV = np.gradient(V, res.t)
    assert np.abs(dV[ok] - rate[ok]).max() < 1e-2 * np.abs(rate[ok]).max()
    with pytest.raises(ValueError, match="q̈"):
        law.lyapunov_rate(
            arm3, 0.0, res.q[0], res.v[0], res.z[0], (res.r[0], res.rd[0], res.rdd[0])
        )
    with pytest.raises(ValueError, match="form"):
        law.lyapunov(arm3, 0.0, res.q[0], res.v[0], res.z[0], (res.r[0],) * 3, form="inertia")


@pytest.mark.parametrize("law_id", ["compensator1", "compensator3", "bounded"])
def test_V_non_increasing_with_table_III_IV_gains(payload, law_id):
    """3.33, 3.37, 3.42 along GH from θ̂(0) = 0 (segments between G's and H's breakpoints),
    where the quadratic part of V̇ is negative definite all along the reference."""
    law = make(law_id, payload)
    ref = thesis_reference("GH")
    res = simulate(payload, law, ref, duration=3.0, theta0="zero")
    V = _series(law, payload, res)
    tol = 1e-5 if law_id == "bounded" else 1e-9  # bounded: the layer residual ¼δΣφᵀθ*
    assert _rise(res.t, V, GH_BREAKS) < tol
    H = [law.vdot_quadratic(payload, res.r[k], res.rd[k]) for k in range(0, len(res.t), 25)]
    assert max(np.linalg.eigvalsh(h)[-1] for h in H) < 0.0
    dV = np.gradient(V, res.t)
    ok = _away_from(res.t, GH_BREAKS)
    if law_id == "bounded":
        bound = _series(law, payload, res, fn="lyapunov_bound")
        assert np.max(dV[ok] - bound[ok]) < 1e-5
        for k in range(0, len(res.t), 20):
            delta, rho = law.model_term(
                payload, res.q[k], res.v[k], (res.r[k], res.rd[k], res.rdd[k])
            )
            assert np.all(np.abs(delta) <= rho + 1e-9)
    else:
        rate = _series(law, payload, res, fn="lyapunov_rate")
        assert np.abs(dV[ok] - rate[ok]).max() < 1e-3 * np.abs(rate[ok]).max()


def test_compensator2_V_can_increase_with_table_III_gains(payload):
    """The quadratic part of V̇ (3.35) is indefinite along GH ((λ − λ₀²)/λ₀·S₂ᵀMS₂ and
    (1/λ₀ − λ₀)S₂ᵀK₁e do not cancel): V̇ > 0 occurs, though V only rises by ~1e-5."""
    law = make("compensator2", payload)
    res = simulate(payload, law, thesis_reference("GH"), duration=1.0, theta0="half")
    H = [law.vdot_quadratic(payload, res.r[k], res.rd[k]) for k in range(0, len(res.t), 25)]
    assert max(np.linalg.eigvalsh(h)[-1] for h in H) > 0.0
    V = _series(law, payload, res)
    rate = _series(law, payload, res, fn="lyapunov_rate")
    ok = _away_from(res.t, GH_BREAKS)
    dV = np.gradient(V, res.t)
    assert np.abs(dV[ok] - rate[ok]).max() < 1e-3 * np.abs(rate[ok]).max()
    k = np.flatnonzero(ok)[np.argmax(rate[ok])]
    assert rate[k] > 0.0 and dV[k] > 0.0
    assert 0.0 < _rise(res.t, V, GH_BREAKS) < 1e-3


def test_compensator2_fails_with_table_IX_gains_read_as_lambda0_0045(vertical):
    """λ₀ = 0.045 (Table IX's "ε₀ = 0.045" read as λ₀), K2 = diag[5, 1]: V (3.35) grows
    several-fold and the error is ~100 %; the claim (3.36) needs K₂ ≻ ((λ − λ₀²)/λ₀)M, which
    λ₀ = 0.9 restores. (One reason the defaults keep λ₀ = 0.5 on this arm, errata C6.)"""
    ref = thesis_reference("IJ")
    law = make("compensator2", vertical, lambda0=0.045, lambda01=0.045)
    res = simulate(vertical, law, ref, duration=3.0, theta0="zero")
    V = _series(law, vertical, res)
    assert _rise(res.t, V) > 1.0
    assert _pct(res).max() > 50.0
    H = law.vdot_quadratic(vertical, res.r[0], res.rd[0])
    assert np.linalg.eigvalsh(H)[-1] > 0.0
    fixed = make("compensator2", vertical, lambda0=0.9, lambda01=0.9)
    res = simulate(vertical, fixed, ref, duration=3.0, theta0="zero")
    assert _rise(res.t, _series(fixed, vertical, res)) < 1e-9
    assert _pct(res).max() < 5.0


def _payload_arm_bounds() -> tuple[float, float]:
    """M_M = max_q λ_M(M(q)) and C_M = max_q max_{‖x‖=1} ‖C(q, x)‖₂ of the bundled 2-DOF
    payload arm in closed form, from the numbers of its URDF (no Pinocchio): a planar 2R arm
    with link masses m_i at l_ci, inertias I_i about z, joint 2 at l1, the payload mp at l2 on
    link 2, and rotor inertias J1, J2:

        M(q2) = [[J1 + I1 + m1 l_c1² + d + (m2 + mp) l1² + 2β c2, d + β c2], [·, d + J2]],
        d = I2 + m2 l_c2² + mp l2², β = l1 (m2 l_c2 + mp l2),
        C(q, x) = β s2 [[−x2, −(x1 + x2)], [x1, 0]]   (the thesis's form 5.5).
    """
    import xml.etree.ElementTree as ET
    from pathlib import Path

    import thesis_ctl

    root = ET.parse(Path(thesis_ctl.__file__).parent / "urdf" / "thesis_2dof_payload.urdf")
    link = {el.get("name"): el.find("inertial") for el in root.findall("link")}
    joint = {el.get("name"): el for el in root.findall("joint")}

    def mass(name):
        return float(link[name].find("mass").get("value"))

    def com_x(name):
        return float(link[name].find("origin").get("xyz").split()[0])

    def izz(name):
        return float(link[name].find("inertia").get("izz"))

    def origin_x(name):
        return float(joint[name].find("origin").get("xyz").split()[0])

    rotor = [float(el.get("value")) for el in root.iter("{http://drake.mit.edu}rotor_inertia")]
    m1, m2, mp = mass("link1"), mass("link2"), mass("payload")
    lc1, lc2, l1, l2 = com_x("link1"), com_x("link2"), origin_x("joint2"), origin_x("payload_joint")
    d = izz("link2") + m2 * lc2**2 + mp * l2**2
    beta = l1 * (m2 * lc2 + mp * l2)
    c2 = np.cos(np.linspace(-np.pi, np.pi, 3601))
    m11 = rotor[0] + izz("link1") + m1 * lc1**2 + d + (m2 + mp) * l1**2 + 2 * beta * c2
    m12, m22 = d + beta * c2, d + rotor[1]
    tr, det = m11 + m22, m11 * m22 - m12**2
    M_M = float(np.max(0.5 * (tr + np.sqrt(tr**2 - 4 * det))))
    ang = np.linspace(0.0, np.pi, 100001)  # x = (cos, sin): N(x) = [[−x2, −(x1 + x2)], [x1, 0]]
    x1, x2 = np.cos(ang), np.sin(ang)
    fro2 = x2**2 + (x1 + x2) ** 2 + x1**2  # ‖N‖₂² = (‖N‖_F² + √(‖N‖_F⁴ − 4 det²)) / 2
    detn = x1 * (x1 + x2)
    C_M = abs(beta) * float(np.max(np.sqrt(0.5 * (fro2 + np.sqrt(fro2**2 - 4 * detn**2)))))
    return M_M, C_M


def test_condition_3_32_is_not_what_the_analysis_needs(payload, vertical):
    """(3.32), λ₀₁ < min[λ_m(K₂)/(3M_M + 2C_M), 4λ_m(K₂)/(λ_m(K₂) + λ_M(K₂))], with the arm's
    true bounds: Table III's case 1 violates it (λ₀₁ = 1.0), yet its V̇ quadratic part is
    negative definite; Table IX violates it for every case under either reading of its
    "ε₀ = 0.045" (as λ₀ = 0.045, or keeping Table III's λ₀ = 0.5, our default, errata C6), and
    which quadratic parts are indefinite depends on the reading: no reading makes all four
    negative definite with K₂ = diag[5, 1]."""
    M_M, C_M = _payload_arm_bounds()  # closed form from the URDF's numbers
    # the same bounds from Pinocchio (CRBA, Coriolis matrix) on a q2 sweep
    qs = [np.array([0.0, a]) for a in np.linspace(-np.pi, np.pi, 361)]
    assert max(np.linalg.eigvalsh(payload.M(q))[-1] for q in qs) == pytest.approx(M_M, rel=1e-9)
    C_pin = max(
        np.linalg.norm(payload.C(q, np.array([np.cos(a), np.sin(a)])), 2)
        for q in qs[::6]
        for a in np.linspace(0, np.pi, 91)
    )
    assert C_pin == pytest.approx(C_M, rel=1e-3)  # the coarser sweep, from below
    b = dynamics_bounds(payload)  # rows
    assert np.all(b[:, 0] <= M_M + 1e-9)  # row bounds never exceed the matrix bound

    def rhs(law):
        k2 = law.gains["K2"]
        return min(k2.min() / (3 * M_M + 2 * C_M), 4 * k2.min() / (k2.min() + k2.max()))

    c1 = make("compensator1", payload)
    assert c1.gains["lambda01"] > rhs(c1)  # 1.0 > 0.624: (3.32) fails ...
    r = thesis_reference("GH").evaluate(np.linspace(0, 3, 61))
    assert (
        max(np.linalg.eigvalsh(c1.vdot_quadratic(payload, r[0][k], r[1][k]))[-1] for k in range(61))
        < 0.0
    )  # ... yet V̇ ≤ 0 locally
    for law_id in ("compensator2", "compensator3", "bounded"):
        law = make(law_id, payload)
        assert law.gains["lambda0"] < rhs(law)
    r = thesis_reference("IJ").evaluate(np.linspace(0, 5, 51))
    small = {"lambda0": 0.045}
    for law_id, gains, indefinite in (
        ("compensator1", dict(small, lambda01=0.045), True),
        ("compensator2", dict(small, lambda01=0.045), True),
        ("compensator3", small, False),
        ("bounded", small, False),
        ("compensator1", {}, False),
        ("compensator2", {}, True),
        ("compensator3", {}, True),
        ("bounded", {}, True),
    ):
        law = make(law_id, vertical, **gains)
        assert law.gains.get("lambda01", law.gains["lambda0"]) > rhs(law)
        worst = max(
            np.linalg.eigvalsh(law.vdot_quadratic(vertical, r[0][k], r[1][k]))[-1]
            for k in range(51)
        )
        assert (worst > 0.0) == indefinite, law_id


def test_bounded_exact_sign_law_runs(payload):
    """δ = 0 (sgn S_i, the exact law): a fixed step chatters but stays bounded."""
    law = make("bounded", payload, boundary_layer=0.0)
    assert not law.smooth
    res = simulate(payload, law, thesis_reference("GH"), duration=2.0, theta0="zero")
    assert np.all(np.isfinite(res.tau)) and _pct(res).max() < 10.0


# ------------------------------------------------------------------------------ other arms
@pytest.mark.parametrize("law_id", PROPOSED)
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_runs_on_ur5_and_panda(name, law_id, generic_arms):
    plant = generic_arms[name]
    law = make(law_id, plant)
    ref = make_reference("sines", plant.n, lower=plant.lower, upper=plant.upper)
    res = simulate(plant, law, ref, duration=5.0, dt=1e-3, theta0="zero")
    assert not res.diverged
    assert np.all(np.isfinite(res.z)) and np.all(np.isfinite(res.tau))
    assert np.abs(res.e).max() < 0.6
