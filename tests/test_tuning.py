"""The tuning module (issue 11): bounds against direct computation, conditions that hold really
hold, the step from the arm, the gains command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from thesis_ctl.cli import main
from thesis_ctl.controllers import make
from thesis_ctl.loading import load_robot
from thesis_ctl.simulate import simulate
from thesis_ctl.tuning import arm_bounds, safe_dt
from thesis_ctl.tuning.bounds import joint_box, sample_configurations
from thesis_ctl.tuning.conditions import conditions
from thesis_ctl.tuning.step import fastest_mode


def _diag(g) -> np.ndarray:
    """A diagonal gain as a vector (stored n×n today, (n,) after the laws branch)."""
    a = np.asarray(g, dtype=float)
    return np.diag(a) if a.ndim == 2 else a


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


def test_bounds_match_direct_computation_at_the_samples(ur5):
    b = arm_bounds(ur5, n_samples=30, seed=4)
    qs = sample_configurations(ur5, 30, 4)
    eig = np.array([np.linalg.eigvalsh(ur5.M(q)) for q in qs])
    assert b.lam_min == pytest.approx(eig[:, 0].min() / b.margin, rel=1e-12)
    assert b.lam_max == pytest.approx(eig[:, -1].max() * b.margin, rel=1e-12)
    diag = np.array([np.diag(ur5.M(q)) for q in qs])
    np.testing.assert_allclose(b.m_diag_min, diag.min(axis=0), rtol=1e-12)
    np.testing.assert_allclose(b.m_diag_max, diag.max(axis=0), rtol=1e-12)
    inv = np.array([np.diag(np.linalg.inv(ur5.M(q))) for q in qs])
    np.testing.assert_allclose(b.minv_diag_max, inv.max(axis=0), rtol=1e-10)
    g = max(np.linalg.norm(ur5.g(q)) for q in qs)
    assert b.g_max == pytest.approx(g * b.margin, rel=1e-12)
    np.testing.assert_array_equal(b.velocity_limit, ur5.velocity_limit)


def test_bounds_cover_fresh_random_states(ur5):
    """The Coriolis, inertia and gravity bounds are never violated at fresh random states."""
    b = arm_bounds(ur5)
    lo, hi = joint_box(ur5)
    rng = np.random.default_rng(12345)
    for _ in range(300):
        q = rng.uniform(lo, hi)
        x, y = rng.normal(size=(2, ur5.n)) * rng.uniform(0.1, 10.0, 2)[:, None]
        lhs = np.linalg.norm(ur5.C(q, x) @ y)
        assert lhs <= b.k_c * np.linalg.norm(x) * np.linalg.norm(y)
        w = np.linalg.eigvalsh(ur5.M(q))
        assert b.lam_min <= w[0] and w[-1] <= b.lam_max
        assert np.linalg.norm(ur5.g(q)) <= b.g_max
        assert np.linalg.norm(np.linalg.solve(ur5.M(q), ur5.g(q))) <= b.a_g_max


def test_bounds_are_deterministic_and_cached(ur5):
    assert arm_bounds(ur5) is arm_bounds(ur5)
    fresh = arm_bounds(load_robot("ur5"))
    assert fresh.lam_min == arm_bounds(ur5).lam_min and fresh.k_c == arm_bounds(ur5).k_c


def test_continuous_joint_sampled_over_a_turn():
    robot = load_robot("double_pendulum_continuous")
    lo, hi = joint_box(robot)
    np.testing.assert_allclose(hi - lo, 2 * np.pi)


def test_printed_gains_stay_the_defaults_on_the_thesis_arm():
    law = make("whitcomb", load_robot("thesis_3dof"))
    np.testing.assert_array_equal(_diag(law.gains["K1"]), [65.0, 50.0, 25.0])


def test_conditions_reported_holding_hold_at_the_states(ur5):
    """Whitcomb's V > 0 condition: K1 − ε0²M(q) > 0 at every sampled and fresh state."""
    law = make("whitcomb", ur5)
    (c,) = conditions(law)
    assert c.holds and c.lhs > c.rhs
    k1 = _diag(law.gains["K1"])
    eps0 = law.gains["eps0"]
    rng = np.random.default_rng(7)
    lo, hi = joint_box(ur5)
    for q in [*sample_configurations(ur5, 50, 0), *rng.uniform(lo, hi, (50, ur5.n))]:
        assert np.linalg.eigvalsh(np.diag(k1) - eps0**2 * ur5.M(q))[0] > 0


def test_observer_free_fall_condition_holds_as_reported(ur5):
    """σ11 ≥ max‖M⁻¹g‖ (the designed σ11) is reported holding and holds at fresh states."""
    law = make("observer_uncertainty", ur5)
    by_name = {c.name: c for c in conditions(law)}
    assert by_name["ρ covers M⁻¹g"].holds
    assert not by_name["printed 4.37a"].satisfiable and not by_name["printed 4.37a"].holds
    rng = np.random.default_rng(3)
    lo, hi = joint_box(ur5)
    for q in rng.uniform(lo, hi, (100, ur5.n)):
        assert np.linalg.norm(np.linalg.solve(ur5.M(q), ur5.g(q))) <= law.gains["sigma11"]


def test_band_premise_is_reported_for_the_designed_band_and_fails_past_it(ur5):
    """G8's premise 2a·M ⪯ M_true ⪯ (b/2)·M for M_true = the model's M: with the designed
    a = 0.1, b = 10 both sides hold (1 ≥ 0.2, 5 ≥ 1); a = 0.6 or b = 1.5 puts the model's own
    θ* outside the band, and the condition says so."""
    by = {c.name: c for c in conditions(make("observer_uncertainty", ur5))}
    lo, hi = by["projection keeps V̇ (lower side)"], by["projection keeps V̇ (upper side)"]
    assert lo.holds and (lo.lhs, lo.rhs) == (1.0, 0.2)
    assert hi.holds and (hi.lhs, hi.rhs) == (5.0, 1.0)
    bad = {
        c.name: c for c in conditions(make("observer_uncertainty", ur5, M_lower=0.6, M_upper=1.5))
    }
    assert not bad["projection keeps V̇ (lower side)"].holds
    assert not bad["projection keeps V̇ (upper side)"].holds
    off = conditions(make("observer_uncertainty", ur5, M_lower=0.0, M_upper=0.0))
    assert not any(c.name.startswith("projection") for c in off)


def test_safe_dt_is_stable_and_four_times_it_diverges():
    robot = load_robot("ur5")
    kp, kd = (make("pd_gravity", robot).gains[k] for k in ("Kp", "Kd"))
    law = make("pd_gravity", robot, Kp=100 * np.asarray(kp), Kd=10 * np.asarray(kd))
    dt = safe_dt(law)
    assert dt < 1e-3  # the fast mode, not the cap, sets it
    assert dt * fastest_mode(law) <= 1.3 + 1e-9
    from thesis_ctl.experiments import reference_for

    ref = reference_for(robot)
    ok = simulate(robot, law, ref, duration=0.1, dt=dt, raise_on_divergence=False)
    assert not ok.diverged
    bad = simulate(robot, law, ref, duration=0.1, dt=4 * dt, raise_on_divergence=False)
    assert bad.diverged


def test_gains_command_json_and_text(capsys):
    assert main(["gains", "--robot", "ur5", "--controller", "observer_uncertainty", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["gains_source"].startswith("the law's generic_gains")
    assert rep["safe_dt"] > 0 and rep["bounds"]["lam_min"] > 0
    printed = next(c for c in rep["conditions"] if c["name"] == "printed 4.37a")
    assert printed["satisfiable"] is False and printed["margin"] < 0
    assert main(["gains", "--robot", "thesis_3dof", "--controller", "whitcomb"]) == 0
    out = capsys.readouterr().out
    assert "printed (thesis)" in out and "[holds] V positive definite" in out


def test_run_warns_beyond_the_safe_step(capsys):
    code = main(
        [
            "run",
            "--robot",
            "ur5",
            "--controller",
            "pd_gravity",
            "--duration",
            "0.01",
            "--dt",
            "0.005",
            "--json",
        ]
    )
    assert code in (0, 3)
    assert "exceeds the safe step" in capsys.readouterr().err


def test_generic_reference_within_velocity_and_position_limits():
    """kinova's URDF velocity limits are low: the sines keep within half of them."""
    from thesis_ctl.experiments import reference_for

    robot = load_robot("kinova")
    ref = reference_for(robot)
    t = np.linspace(0.0, 10.0, 5001)
    r, rd = (np.array([ref(tt)[k] for tt in t]) for k in (0, 1))
    assert np.all(np.abs(rd).max(axis=0) <= 0.5 * robot.velocity_limit + 1e-12)
    lo, hi = joint_box(robot)
    assert np.all((r > lo) & (r < hi))
    q = reference_for(robot, "quintic:T=0.1")  # T is lengthened to respect the caps
    rdq = np.array([q(tt)[1] for tt in np.linspace(0.0, 5.0, 5001)])
    assert np.all(np.abs(rdq).max(axis=0) <= 0.5 * robot.velocity_limit * (1 + 1e-9))


def test_adaptation_gain_per_parameter_and_retargeted(ur5):
    from thesis_ctl.parameters import make_parameterization
    from thesis_ctl.tuning.design import DEFAULT_TARGETS, adaptation_gain, pd_gains

    kd = pd_gains(ur5)[1]
    kg = adaptation_gain(ur5, kd)
    param = make_parameterization(ur5, "auto")
    assert kg.shape == (param.p,) and np.all(kg > 0)
    # each parameter's own rate k_g,j · max G_jj is 1/τ_a over the design samples
    rng = np.random.default_rng(1)
    worst = np.zeros(param.p)
    for q in sample_configurations(ur5, 20, 0):
        for _ in range(2):
            vr, ar = rng.uniform(-1.0, 1.0, (2, ur5.n))
            Y, _ = param.regress(q, vr, vr, ar)
            worst = np.maximum(worst, np.einsum("ij,ij->j", Y, Y / kd[:, None]))
    worst = np.maximum(worst, 1e-3 * worst.max())  # the floor of the design
    np.testing.assert_allclose(kg * worst, 1.0 / DEFAULT_TARGETS.adaptation_time, rtol=1e-9)
    # the default k_g follows another parameterization; a user's k_g is still checked
    law = make("whitcomb", ur5, parameterization="base+friction")
    assert law.gains["kg"].shape == (law.p,) and law.p > param.p
    with pytest.raises(Exception, match="kg"):
        make("whitcomb", ur5, parameterization="base+friction", kg=2.0 * kg)


def test_pd_gains_add_omega_b_for_joint_damping():
    from thesis_ctl.tuning.design import DEFAULT_TARGETS, coupled_inertia, design_inertia, pd_gains

    arm = load_robot("xarm7")
    kp, kd = pd_gains(arm)
    w, z = DEFAULT_TARGETS.bandwidth, DEFAULT_TARGETS.damping
    d = design_inertia(arm)
    np.testing.assert_allclose(kp, w * w * coupled_inertia(arm) + w * arm.damping)
    np.testing.assert_allclose(kd, 2 * z * w * d)


@pytest.mark.parametrize("arm", ["panda", "xarm7", "ur5", "double_pendulum"])
def test_pd_stiffness_holds_the_coupled_inertial_torque(arm):
    """Errata G9: K_p ≥ ω² D_c with D_c,i = D_i + Σ_{j≠i} |M_ij(q_home)|, so that the static error
    K_p⁻¹ M(q_home) a of an unmodelled inertial torque is at most ‖a‖_∞/ω² on every joint;
    checked with M from pin.crba (an independent route to M) at random accelerations and at
    the worst one, a_j = sgn M_ij, which meets it exactly where D_i = M_ii (K_p = ω² D_c + ω B,
    B the URDF damping)."""
    import pinocchio as pin

    from thesis_ctl.tuning.design import DEFAULT_TARGETS, design_inertia, pd_gains

    robot = load_robot(arm)
    kp, _ = pd_gains(robot)
    w = DEFAULT_TARGETS.bandwidth
    data = robot.model.createData()
    m = pin.crba(robot.model, data, np.asarray(robot.q_home, dtype=float))
    m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle; armature included
    rng = np.random.default_rng(7)
    for a in rng.uniform(-1.0, 1.0, (50, robot.n)):
        assert np.all(np.abs(m @ a) / kp <= np.abs(a).max() / w**2 * (1 + 1e-12))
    d = design_inertia(robot)
    exact = np.isclose(d, np.diag(m), rtol=1e-12, atol=0.0)  # no floor or median (G7) there
    assert exact.any()
    # there the worst a_j = sgn M_ij meets the bound: Σ_j |M_ij| = (K_p,i − ω B_i) / ω²
    np.testing.assert_allclose(
        np.abs(m[exact]).sum(axis=1), (kp - w * robot.damping)[exact] / w**2, rtol=1e-9
    )


def test_the_probe_halves_a_sgn_laws_step_until_the_model_tracks():
    """observer_extended on the double pendulum diverges at 1 ms after 0.5 s (the old 0.3 s
    probe passed it): the probe's step tracks within its tolerance on a fresh run, twice it
    does not, and the trace says so."""
    import math

    from thesis_ctl.experiments import reference_for
    from thesis_ctl.metrics import thesis_metrics
    from thesis_ctl.simulate import simulate
    from thesis_ctl.tuning import step as step_mod

    robot = load_robot("double_pendulum")
    law = make("observer_extended", robot.copy())
    dt, trace = step_mod.probe_step(law, 1e-3)
    assert [d for d, _ in trace] == [1e-3 / 2**k for k in range(len(trace))]
    assert trace[-1][0] == dt < 1e-3
    ref = reference_for(robot)

    def worst(h):
        res = simulate(
            robot.copy(),
            law,
            ref,
            duration=step_mod.PROBE_DURATION,
            dt=h,
            raise_on_divergence=False,
            record_every=max(1, round(1e-3 / h)),
        )
        return math.inf if res.diverged else max(thesis_metrics(res)["tracking_error_pct"])

    assert worst(dt) <= step_mod.PROBE_TOLERANCE
    assert worst(2 * dt) > step_mod.PROBE_TOLERANCE
    # and safe_dt is that step, rounded down to two digits
    assert safe_dt(law) <= dt and safe_dt(law) > 0.9 * dt


@pytest.mark.parametrize(
    ("errors", "dt_min", "accepted", "runs"),
    [
        ([np.inf, 1.0, 0.5], 0.0, 2.5e-4, 3),  # passes after a divergence: one more halving
        ([np.inf, np.inf, 1.0, 0.5], 0.0, 1.25e-4, 4),
        ([3.0, 1.0], 0.0, 5e-4, 2),  # passes after a finite miss: no margin needed
        ([1.0], 0.0, 1e-3, 1),
        ([np.inf, 1.0], 4e-4, 5e-4, 2),  # the floor stops the extra halving: the passing step
        ([np.inf, 1.0, 2.5], 0.0, 2.5e-4, 3),  # ... it misses, not by the step: still that one
        ([np.inf, 3.7, 3.2], 0.0, 2.5e-4, 3),  # no gain, and the larger step is at the edge
        ([3.7, 3.2], 0.0, 1e-3, 2),  # no gain: the larger step stands
    ],
)
def test_the_probe_keeps_a_halving_of_margin_next_to_a_divergence(
    monkeypatch, errors, dt_min, accepted, runs
):
    """The acceptance rule of probe_step on scripted run outcomes (inf = diverged): a step
    whose double diverged is not returned once a smaller one has been probed, and a passing one
    is halved once more and that step run."""
    import importlib
    import math
    from types import SimpleNamespace

    from thesis_ctl.tuning import step as step_mod

    outcomes = iter(errors)

    def fake_simulate(*args, dt, **kwargs):
        e = next(outcomes)
        return SimpleNamespace(diverged=math.isinf(e), err=e, dt=dt)

    # the modules probe_step imports from (the package re-exports a function named simulate)
    sim_mod = importlib.import_module("thesis_ctl.simulate")
    monkeypatch.setattr(sim_mod, "simulate", fake_simulate)
    monkeypatch.setattr(
        importlib.import_module("thesis_ctl.metrics"),
        "thesis_metrics",
        lambda res: {"tracking_error_pct": [res.err]},
    )
    law = make("observer_signsign", load_robot("double_pendulum"))
    dt, trace = step_mod.probe_step(law, 1e-3, dt_min)
    assert dt == pytest.approx(accepted)
    assert [d for d, _ in trace] == pytest.approx([1e-3 / 2**k for k in range(runs)])
    assert [e for _, e in trace] == errors[:runs]


def test_the_probe_halves_once_more_where_the_larger_step_diverged():
    """observer_signsign on bravo7_gripper diverges on its model at 1 ms, and tracks at 0.5 ms;
    the probe takes 0.25 ms and confirms it by a run of its own. The 1 ms divergence is
    checked again here by a run outside the probe."""
    import math

    from thesis_ctl.experiments import reference_for
    from thesis_ctl.tuning import step as step_mod

    robot = load_robot("bravo7_gripper")
    law = make("observer_signsign", robot.copy())
    dt, trace = step_mod.probe_step(law, 1e-3)
    assert math.isinf(trace[0][1]) and trace[1][1] <= step_mod.PROBE_TOLERANCE
    assert dt == trace[2][0] == 2.5e-4 and trace[2][1] <= step_mod.PROBE_TOLERANCE
    res = simulate(
        robot.copy(),
        law,
        reference_for(robot),
        duration=step_mod.PROBE_DURATION,
        dt=1e-3,
        raise_on_divergence=False,
    )
    assert res.diverged


def test_velocity_loop_rate_is_the_generalised_eigenvalue_of_k2_and_m(ur5):
    """κ = max_q λmax(M⁻¹K2) + Λ (design.velocity_loop_rate) against SciPy's symmetric-definite
    pencil K2 x = λ M x (Cholesky of M, an independent routine) at the same samples."""
    from scipy.linalg import eigh

    from thesis_ctl.tuning.design import pd_gains, velocity_loop_rate

    _, kd = pd_gains(ur5)
    kappa = velocity_loop_rate(ur5, kd, 10.0, n_samples=12)
    qs = sample_configurations(ur5, 12, 0)
    ref = max(eigh(np.diag(kd), ur5.M(q), eigvals_only=True)[-1] for q in qs)
    assert kappa == pytest.approx(ref + 10.0, rel=1e-9)


def test_sliding_observer_gains_follow_the_targets_and_set_the_fastest_mode(ur5):
    """K2 = 2ζωD, Λ = ω/(2ζ), w = Λ1/(rκ); the closed loop's fastest linearised mode (finite
    differences of law + model, safe_dt's Jacobian) is then the boundary layer's Λ1/w — the
    observer is the fastest loop, and the step follows it (no spurious relay mode √(ρ/h))."""
    from thesis_ctl.tuning.adaptation import DEFAULT_TARGETS as T
    from thesis_ctl.tuning.adaptation import design_inertia
    from thesis_ctl.tuning.design import velocity_loop_rate

    law = make("observer_uncertainty", ur5)
    g = law.gains
    d = design_inertia(ur5)
    np.testing.assert_allclose(_diag(g["K2"]), 2 * T.damping * T.bandwidth * d, rtol=1e-12)
    np.testing.assert_allclose(_diag(g["Lam"]), T.bandwidth / (2 * T.damping), rtol=1e-12)
    kappa = velocity_loop_rate(ur5, _diag(g["K2"]), T.bandwidth / (2 * T.damping))
    lam1 = float(_diag(g["Lam1"]).max())
    beta = max(T.observer_ratio * kappa, arm_bounds(ur5).a_g_max / (T.relay_fraction * lam1))
    assert g["boundary_layer"] == pytest.approx(lam1 / beta, rel=1e-12)
    assert fastest_mode(law) == pytest.approx(lam1 / g["boundary_layer"], rel=0.05)


@pytest.mark.parametrize(("arm", "binding"), [("double_pendulum", "relay"), ("panda", "kappa")])
def test_the_layer_rate_is_the_larger_of_its_two_bounds(arm, binding):
    """β = Λ1/w = max(r κ, max‖M⁻¹g‖/(ε Λ1)) (errata G5, G6), with κ from SciPy's
    symmetric-definite eigensolver at the design's samples and max‖M⁻¹g‖ from direct solves
    at the bounds' samples (times their margin): on the double pendulum the relay bound
    binds, on the Panda the velocity loop's."""
    from scipy.linalg import eigh

    from thesis_ctl.tuning.adaptation import DEFAULT_TARGETS as T

    robot = load_robot(arm)
    g = make("observer_uncertainty", robot).gains
    k2 = _diag(g["K2"])
    kappa = max(
        eigh(np.diag(k2), robot.M(q), eigvals_only=True)[-1]
        for q in sample_configurations(robot, 20, 0)
    ) + T.bandwidth / (2 * T.damping)
    b = arm_bounds(robot)
    a_g = max(
        np.linalg.norm(np.linalg.solve(robot.M(q), robot.g(q)))
        for q in sample_configurations(robot, b.n_samples, 0)
    )
    relay = a_g * b.margin / (T.relay_fraction * 1.0)
    beta = 1.0 / g["boundary_layer"]
    assert beta == pytest.approx(max(T.observer_ratio * kappa, relay), rel=1e-9)
    assert (relay > T.observer_ratio * kappa) == (binding == "relay")


def _g5_layer(gains: dict, robot) -> dict:
    """``gains`` with G5's boundary layer w = Λ1/(5κ) (Λ1 = 1) in place of the current one."""
    from thesis_ctl.tuning.design import velocity_loop_rate

    g = dict(gains)
    kappa = velocity_loop_rate(robot, _diag(g["K2"]), float(np.max(_diag(g["Lam"]))))
    g["boundary_layer"] = 1.0 / (5.0 * kappa)
    return g


def test_the_double_pendulum_runs_with_the_new_layer_and_diverged_with_g5s():
    """observer_tracking on the double pendulum's own model from θ̂ = θ*, 0.3 s at 10⁻⁴ s:
    the generic design runs and tracks; G5's layer w = Λ1/(5κ) diverged within 0.1 s
    (errata G6) — the same run, only the layer differs. Both without G8's band (G6 predates
    it): with the band on, G5's layer runs these 0.3 s too (2.84 %, errata G8)."""
    from thesis_ctl.tuning.references import reference_for

    robot = load_robot("double_pendulum")
    ref = reference_for(robot)
    off = {"M_lower": 0.0, "M_upper": 0.0}
    law = make("observer_tracking", robot.copy(), **off)
    res = simulate(robot, law, ref, duration=0.3, dt=1e-4, theta0="true", raise_on_divergence=False)
    assert not res.diverged
    assert float(np.max(res.e_pct)) < 10.0
    old = make("observer_tracking", robot.copy(), **{**_g5_layer(law.gains, robot), **off})
    res = simulate(robot, old, ref, duration=0.3, dt=1e-4, theta0="true", raise_on_divergence=False)
    assert res.diverged


def test_design_caches_do_not_mix_arms_that_share_a_model():
    """ur10 and ur10_limited have one model and different joint boxes: the adaptation gain
    (sampled over the box) and the safe step of one must not be served from the other's
    cache entry (they were, and the 3 s matrix's ur10_limited cells depended on which arm a
    worker process had run first)."""
    import numpy as np

    from thesis_ctl.tuning import adaptation, step

    wide, limited = load_robot("ur10"), load_robot("ur10_limited")
    assert np.array_equal(wide.parameters(), limited.parameters())
    assert not np.array_equal(wide.upper, limited.upper)

    def fresh(robot):
        adaptation._KG_CACHE.clear()
        step._CACHE.clear()
        law = make("observer_uncertainty", robot.copy())
        return np.asarray(law.gains["Gamma_inv"]).copy(), safe_dt(law)

    g_lim, dt_lim = fresh(limited)
    g_wide, _ = fresh(wide)
    assert not np.array_equal(g_lim, g_wide)  # the boxes give different designs
    # now with the wide arm's entries in the caches
    law = make("observer_uncertainty", limited.copy())
    np.testing.assert_array_equal(np.asarray(law.gains["Gamma_inv"]), g_lim)
    assert safe_dt(law) == dt_lim


def test_a_law_that_diverges_at_every_probed_step_is_reported():
    """G5's design of observer_tracking on the double pendulum diverged on its own model at
    every step the probe tried; resolve_dt (run, compare, sweep) then warns that the gains,
    not the step, fail, and the gains command prints the same line. (G5's design had no G8
    band; with the band on, its probe passes at 3.4·10⁻⁴ s with 2.83 %.)"""
    from thesis_ctl.tuning.step import probe_trace, resolve_dt

    robot = load_robot("double_pendulum")
    g5 = {
        **_g5_layer(make("observer_tracking", robot).gains, robot),
        "M_lower": 0.0,
        "M_upper": 0.0,
    }
    law = make("observer_tracking", robot.copy(), **g5)
    trace = probe_trace(law)
    assert trace and all(np.isinf(e) for _, e in trace)
    said: list[str] = []
    resolve_dt(law, None, warn=said.append)
    assert len(said) == 1 and "diverged on its own model at every probed step" in said[0]
    said.clear()
    resolve_dt(make("observer_tracking", robot.copy()), None, warn=said.append)
    assert said == []  # the generic design passes its probe


_UPRIGHT_ARM = """<?xml version="1.0"?>
<robot name="upright">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.05"/><mass value="1"/>
    <inertia ixx="1e-3" iyy="1e-3" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0 0.5"/><mass value="1"/>
    <inertia ixx="0.083" iyy="0.083" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/></joint>
</robot>
"""


def test_design_inertia_takes_the_median_where_home_is_singular_for_a_joint(tmp_path):
    """An arm standing upright at q = 0 on joint 1's axis (as the Kinova Gen3 7-DOF of
    ros_kortex): M₁₁(0) is the links' own axial inertia, ≪ its median over the box, so D₁ is
    that median (errata G7); joint 2's M₂₂ is the same everywhere and D₂ = M₂₂(q_home)."""
    from thesis_ctl.tuning.adaptation import SINGULAR_HOME, design_inertia

    path = tmp_path / "upright.urdf"
    path.write_text(_UPRIGHT_ARM)
    arm = load_robot(str(path))
    home = np.diag(arm.M(arm.q_home))
    med = np.median([np.diag(arm.M(q)) for q in sample_configurations(arm, 20, 0)], axis=0)
    assert home[0] < SINGULAR_HOME * med[0]  # the premise: home is singular for joint 1
    d = design_inertia(arm)
    assert d[0] == pytest.approx(med[0], rel=1e-12)
    assert d[1] == pytest.approx(home[1], rel=1e-12)
