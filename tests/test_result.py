"""SimulationResult: typed outcome (divergence, θ*), derived signals, save/load round trips,
and the metrics computed from them."""

from __future__ import annotations

import dataclasses
import io
import json

import numpy as np
import pytest

from thesis_ctl.metrics import thesis_metrics
from thesis_ctl.result import Divergence, SimulationResult


def _result(*, divergence=None, theta_star=None, observer=True, adaptive=True, seed=0):
    """A hand-made 2-joint result with random signals: joint 2's reference is identically 0."""
    rng = np.random.default_rng(seed)
    N, n = 7, 2
    labels, slices, cols = [], {}, 0
    blocks = (["x1_hat", "x2_hat"] if observer else []) + (["theta_hat"] if adaptive else [])
    for b in blocks:
        size = 3 if b == "theta_hat" else n
        slices[b] = (cols, cols + size)
        labels += [f"{b}[{i}]" for i in range(size)]
        cols += size
    r = rng.normal(size=(N, n))
    r[:, 1] = 0.0
    q = rng.normal(size=(N, n))
    return SimulationResult(
        t=np.arange(N) * 0.1,
        q=q,
        v=rng.normal(size=(N, n)),
        a=rng.normal(size=(N, n)),
        r=r,
        rd=rng.normal(size=(N, n)),
        rdd=rng.normal(size=(N, n)),
        tau=rng.normal(size=(N, n)),
        tau_d=np.zeros((N, n)),
        q_meas=q.copy(),
        v_meas=None,
        z=rng.normal(size=(N, cols)),
        state_labels=labels,
        state_slices=slices,
        meta={"controller": "hand", "robot": "none"},
        divergence=divergence,
        theta_star=theta_star,
    )


def test_outcome_is_typed():
    ok = _result()
    assert not ok.diverged and ok.divergence is None
    bad = _result(divergence=Divergence(0.25, "non-finite state (entries [0])"))
    assert bad.diverged and bad.divergence.t == 0.25
    with pytest.raises(dataclasses.FrozenInstanceError):
        bad.divergence.t = 1.0  # type: ignore[misc]
    assert "diverged" not in bad.meta and "divergence" not in bad.meta


def test_derived_signals_against_an_elementwise_computation():
    res = _result()
    a, _ = res.state_slices["x1_hat"]
    c, _ = res.state_slices["x2_hat"]
    for k in range(len(res.t)):
        for i in range(res.n):
            assert res.e[k, i] == res.q[k, i] - res.r[k, i]
            assert res.x1_tilde[k, i] == res.z[k, a + i] - res.q[k, i]
            assert res.x2_tilde[k, i] == res.z[k, c + i] - res.v[k, i]
    peak = max(abs(x) for x in res.r[:, 0])
    np.testing.assert_allclose(res.e_pct[:, 0], [100 * x / peak for x in res.e[:, 0]], rtol=1e-15)
    np.testing.assert_allclose(
        res.x1_tilde_pct[:, 0], [100 * x / peak for x in res.x1_tilde[:, 0]], rtol=1e-15
    )
    # joint 2's reference is identically 0: a percent of it is undefined, not a number
    assert np.all(np.isnan(res.e_pct[:, 1])) and np.all(np.isnan(res.x1_tilde_pct[:, 1]))
    plain = _result(observer=False)
    assert plain.x1_tilde is None and plain.x2_tilde is None and plain.x1_tilde_pct is None


def test_metrics_read_the_typed_fields():
    star = np.array([1.0, -2.0, 0.5])
    res = _result(theta_star=star)
    m = thesis_metrics(res)
    th = res.state("theta_hat")[-1]
    expect = np.sqrt(sum((x - y) ** 2 for x, y in zip(th, star, strict=True)))
    expect /= np.sqrt(sum(star**2))
    assert m["parameter_error"] == pytest.approx(expect, rel=1e-14)
    assert m["velocity_observation_error"] == pytest.approx(np.abs(res.x2_tilde).max(axis=0))
    # θ* in meta (where it used to live) is not read any more
    res.meta["theta_star"] = [0.0, 0.0, 0.0]
    assert thesis_metrics(res)["parameter_error"] == m["parameter_error"]
    assert "parameter_error" not in thesis_metrics(_result(theta_star=None))


def test_save_load_round_trips_the_outcome(tmp_path):
    star = np.array([1.0 / 3.0, np.pi, -1e-300])
    res = _result(divergence=Divergence(0.3, "|q| > 1000"), theta_star=star)
    back = SimulationResult.load(res.save(tmp_path / "run.npz"))
    assert back.divergence == res.divergence and back.diverged
    assert back.theta_star.tobytes() == star.tobytes()  # bit for bit
    for name in ("t", "q", "v", "a", "r", "rd", "rdd", "tau", "tau_d", "q_meas", "z"):
        assert getattr(back, name).tobytes() == getattr(res, name).tobytes()
    assert back.state_slices == res.state_slices and back.meta == res.meta
    ok = SimulationResult.load(_result(adaptive=False).save(tmp_path / "ok.npz"))
    assert ok.divergence is None and ok.theta_star is None


def test_format_1_files_still_load(tmp_path):
    """Earlier versions kept the outcome and θ* in meta."""
    res = _result()
    header = {
        "state_labels": res.state_labels,
        "state_slices": {k: list(v) for k, v in res.state_slices.items()},
        "meta": {
            "controller": "hand",
            "diverged": True,
            "divergence": {"t": 0.5, "cause": "energy grew"},
            "theta_star": [1.0, 2.0, 3.0],
        },
        "format": "thesis_ctl.SimulationResult/1",
    }
    arrays = {k: getattr(res, k) for k in ("t", "q", "v", "a", "r", "rd", "rdd", "tau", "z")}
    arrays.update(q_meas=res.q_meas, tau_d=res.tau_d)
    buf = io.BytesIO()
    np.savez(buf, __header__=np.frombuffer(json.dumps(header).encode(), np.uint8), **arrays)
    (tmp_path / "old.npz").write_bytes(buf.getvalue())
    back = SimulationResult.load(tmp_path / "old.npz")
    assert back.divergence == Divergence(0.5, "energy grew")
    np.testing.assert_array_equal(back.theta_star, [1.0, 2.0, 3.0])
    assert back.meta == {"controller": "hand"}
    np.testing.assert_array_equal(back.q, res.q)


def test_figures_plot_the_derived_signals(tmp_path):
    """The figures draw result.e_pct, x̃1 %, x̃2 and θ̂ against θ* (read back from the axes)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib import pyplot as plt

    from thesis_ctl import plots

    res = _result(theta_star=np.array([1.0, 2.0, 3.0]))
    drawn: dict[str, list] = {}

    def keep(fig, path):
        drawn[path.name] = [[ln.get_ydata() for ln in ax.get_lines()] for ax in fig.axes]
        plt.close(fig)
        return path

    orig = plots._save
    plots._save = keep
    try:
        paths = plots.save_result_figures(res, tmp_path)
    finally:
        plots._save = orig
    assert [p.name for p in paths] == [
        "tracking_error.png",
        "velocity_error.png",
        "observation_error_position.png",
        "observation_error_velocity.png",
        "parameters.png",
    ]
    np.testing.assert_array_equal(drawn["tracking_error.png"][0][0], res.e_pct[:, 0])
    np.testing.assert_array_equal(
        drawn["observation_error_position.png"][0][0], res.x1_tilde_pct[:, 0]
    )
    np.testing.assert_array_equal(drawn["observation_error_velocity.png"][1][0], res.x2_tilde[:, 1])
    # θ̂_2 and its dashed θ* line
    assert list(drawn["parameters.png"][1][1]) == [2.0, 2.0]
    path = plots.overlay_figure(
        {"a": res, "b": _result(seed=1)}, tmp_path / "x2.png", quantity="x2_tilde"
    )
    assert path.stat().st_size > 0
    with pytest.raises(ValueError, match="x2_tilde"):
        plots.overlay_figure(
            {"a": _result(observer=False)}, tmp_path / "no.png", quantity="x2_tilde"
        )
