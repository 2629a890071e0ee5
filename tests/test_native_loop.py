"""The compiled fixed-step loop (thesis_ctl._native, ``_loop.c``) against the Python loop.

Every run is made twice in one process, with ``THESIS_CTL_NATIVE=0`` (the Python loop of
:func:`thesis_ctl.simulate._run_fixed`, the reference) and with the compiled loop; every recorded
array must be equal bit for bit (``np.array_equal``), and so must a divergence's time and cause.
The cases cover continuous and sampled-data control, RK4 and Euler, the plant with light
viscous damping (the Panda) and the rigid one, computed torque evaluated inside the loop and
laws called through Python (adaptive, observer), velocity noise, sparse recording, a law
returning a passive (zero) torque (the energy check), and diverging runs.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from thesis_ctl import SimulationDiverged, _native, load_robot, simulate
from thesis_ctl.controllers import Controller, make
from thesis_ctl.measurement import MeasurementModel
from thesis_ctl.trajectories import constant
from thesis_ctl.tuning.references import reference_for

pytestmark = pytest.mark.skipif(
    _native.load() is None, reason=f"compiled loop unavailable: {_native.status()}"
)

FIELDS = ("t", "q", "v", "a", "r", "rd", "rdd", "tau", "tau_d", "q_meas", "v_meas", "z")


class Zero(Controller):
    """τ = 0: every step is passive, so every step goes through the energy check."""

    id = "zero_probe"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        return np.zeros(self.n), np.zeros(0)


class NaNAfter(Controller):
    """A NaN torque after t = 0.05 s: a non-finite state, caught by the bound check."""

    id = "nan_probe"
    measures = ("q",)

    def calc(self, t, z, meas, ref):
        return (np.full(self.n, np.nan) if t > 0.05 else np.zeros(self.n)), np.zeros(0)


class Singular(Controller):
    """np.linalg.solve on a singular matrix after t = 0.05 s: an exception inside a law."""

    id = "singular_probe"
    measures = ("q", "v")

    def calc(self, t, z, meas, ref):
        A = np.zeros((self.n, self.n)) if t > 0.05 else np.eye(self.n)
        return np.linalg.solve(A, np.zeros(self.n)) + 1.0, np.zeros(0)


_ARMS: dict = {}


def _arm(name):
    if name not in _ARMS:
        _ARMS[name] = load_robot(name)
    return _ARMS[name]


def _both(monkeypatch, plant, make_law, reference, **kw):
    """(Python-loop result, compiled-loop result) of the same run."""
    out = []
    for flag in ("0", "1"):
        monkeypatch.setenv("THESIS_CTL_NATIVE", flag)
        law = make_law()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            try:
                args = {"theta0": "half" if law.adaptive else "zero", **kw}
                res = simulate(plant, law, reference, **args)
            except SimulationDiverged as exc:
                assert exc.result is not None
                res = exc.result
        out.append(res)
    return out


def _assert_identical(py, c):
    for f in FIELDS:
        a, b = getattr(py, f), getattr(c, f)
        if a is None or b is None:
            assert a is None and b is None, f
            continue
        assert a.shape == b.shape, f
        assert np.array_equal(a, b), f"{f}: max |Δ| = {np.nanmax(np.abs(a - b)):.3e}"
    assert (py.divergence is None) == (c.divergence is None)
    if py.divergence is not None:
        assert py.divergence.t == c.divergence.t
        assert py.divergence.cause == c.divergence.cause


CASES = [
    # (arm, law, simulate keywords, the compiled loop expected)
    ("panda", "computed_torque", {}, "compiled, computed torque inline"),
    ("panda", "computed_torque", {"control_period": 1e-3}, "compiled, computed torque inline"),
    (
        "panda",
        "computed_torque",
        {"control_period": 1e-3, "friction": False},
        "compiled, computed torque inline",
    ),
    (
        "panda",
        "computed_torque",
        {"control_period": 3e-3, "measurement": MeasurementModel(velocity_noise=0.05, seed=3)},
        "compiled, computed torque inline",
    ),
    (
        "ur5",
        "computed_torque",
        {"method": "euler", "record_every": 7},
        "compiled, computed torque inline",
    ),
    ("panda", "berghuis", {}, "compiled, berghuis inline"),
    ("ur5", "berghuis", {"control_period": 2e-3}, "compiled, berghuis inline"),
    ("ur5", "berghuis", {"parameterization": "standard"}, "compiled, berghuis inline"),
    ("thesis_2dof_vertical", "berghuis", {"parameterization": "auto"}, "compiled"),
    ("panda", "whitcomb", {"control_period": 2e-3}, "compiled"),
    ("thesis_2dof_vertical", "whitcomb", {"method": "euler"}, "compiled"),
    (
        "thesis_2dof_vertical",
        "berghuis",
        {"measurement": MeasurementModel(velocity_noise=0.02, velocity_noise_bandwidth=50.0)},
        "compiled, berghuis inline",
    ),
    (
        "thesis_2dof_vertical",
        "computed_torque",
        {"measurement": MeasurementModel(velocity_noise=0.05)},
        "compiled, computed torque inline",
    ),
    ("ur5", "canudas_nonlinear", {"record_every": 3}, "compiled"),
    # sampled, τ = 0 at the first samples (θ̂(0) = 0, no initial error): passive steps whose
    # energy check doubles the step through the Python held stage
    (
        "thesis_3dof",
        "whitcomb",
        {
            "method": "euler",
            "control_period": 1e-3,
            "dt": 2.5e-4,
            "duration": 0.05,
            "parameterization": "auto",
            "theta0": "zero",
        },
        "compiled",
    ),
    ("thesis_3dof", "canudas_adaptive", {"duration": 0.1}, "compiled"),
    ("panda", "computed_torque", {"torque_limits": True}, "compiled"),
    # not the compiled loop's kind: the Python loop (the comparison still holds)
    (
        "thesis_2dof_vertical",
        "computed_torque",
        {"disturbance": lambda t: np.full(2, 0.1)},
        "python",
    ),
    (
        "thesis_2dof_vertical",
        "berghuis",
        {"measurement": MeasurementModel(encoder_resolution=1e-4)},
        "python",
    ),
]


@pytest.mark.parametrize(("arm", "law", "kw", "loop"), CASES)
def test_compiled_loop_is_bit_identical(monkeypatch, arm, law, kw, loop):
    plant = _arm(arm)
    kw = {"duration": 0.25, **kw}
    extra = {"parameterization": "base"} if law in ("berghuis", "whitcomb") else {}
    if "parameterization" in kw:
        extra = {"parameterization": kw.pop("parameterization")}
    py, c = _both(
        monkeypatch, plant, lambda: make(law, plant.copy(), **extra), reference_for(plant), **kw
    )
    assert py.meta["loop"] == "python"
    assert c.meta["loop"] == loop
    _assert_identical(py, c)


def test_passive_and_diverging_runs_are_bit_identical(monkeypatch):
    """Energy checks (every step passive), a non-finite state and a fault inside a law."""
    horizontal = _arm("thesis_2dof_payload")
    vertical = _arm("thesis_2dof_vertical")
    ref = constant([0.0, 0.0])
    py, c = _both(
        monkeypatch, horizontal, lambda: Zero(horizontal), ref, duration=0.3, v0=[1.0, -2.0]
    )
    assert c.meta["loop"] == "compiled"
    _assert_identical(py, c)
    # a passive step too large for RK4: the energy check stops both loops at the same step
    py, c = _both(
        monkeypatch,
        vertical,
        lambda: Zero(vertical),
        ref,
        duration=20.0,
        dt=0.25,
        q0=[2.5, -2.0],
        v0=[3.0, 4.0],
    )
    assert py.divergence is not None and "energy grew" in py.divergence.cause
    _assert_identical(py, c)
    py, c = _both(monkeypatch, vertical, lambda: NaNAfter(vertical), ref, duration=0.2)
    assert py.divergence is not None and "non-finite" in py.divergence.cause
    _assert_identical(py, c)
    py, c = _both(monkeypatch, vertical, lambda: Singular(vertical), ref, duration=0.2)
    assert py.divergence is not None and "numerical fault" in py.divergence.cause
    _assert_identical(py, c)


def test_long_run_crosses_reference_chunks(monkeypatch):
    """1.3 s: several 512-step reference chunks and progress reports, sampled at 2 ms."""
    plant = _arm("panda")
    seen: list[float] = []
    py, c = _both(
        monkeypatch,
        plant,
        lambda: make("computed_torque", plant.copy()),
        reference_for(plant),
        duration=1.3,
        control_period=2e-3,
        progress=seen.append,
    )
    _assert_identical(py, c)
    assert seen and seen[-1] == 1.0


def test_without_a_compiler_the_python_loop_runs(monkeypatch, tmp_path):
    """A build that fails (no compiler) leaves the Python loop: same result, meta says so."""
    monkeypatch.setattr(_native, "_state", {})
    monkeypatch.setenv("THESIS_CTL_CACHE", str(tmp_path))

    def no_compiler(out):
        raise FileNotFoundError("cc")

    monkeypatch.setattr(_native, "_compile", no_compiler)
    assert _native.load() is None
    assert "unavailable" in _native.status() and "FileNotFoundError" in _native.status()
    plant = _arm("thesis_2dof_vertical")
    res = simulate(
        plant, make("computed_torque", plant.copy()), reference_for(plant), duration=0.05
    )
    assert res.meta["loop"] == "python"
    assert not list(tmp_path.iterdir())


def test_the_kernel_builds_into_the_cache(monkeypatch, tmp_path):
    """A fresh cache directory: the kernel is compiled there and loads."""
    monkeypatch.setattr(_native, "_state", {})
    monkeypatch.setenv("THESIS_CTL_CACHE", str(tmp_path))
    mod = _native.load()
    assert mod is not None and hasattr(mod, "run")
    assert [p.name for p in tmp_path.iterdir()] == [Path(mod.__file__).name]
