"""The project's exceptions survive pickling (a process pool sends a worker's error back)."""

from __future__ import annotations

import pickle

import numpy as np

from thesis_ctl.errors import (
    ConfigError,
    GainError,
    ModelError,
    SimulationDiverged,
    UnknownNameError,
)


def test_every_project_exception_pickles_with_its_message_and_fields():
    errs = [
        ModelError("no mass", source="arm.urdf", element="link 'l1'"),
        ConfigError("bad dt"),
        GainError("whitcomb", "K1", "must be positive"),
        UnknownNameError("robot", "ur55", ["ur5", "ur10"]),
        SimulationDiverged(0.5, np.array([1.0, 2.0]), "|q̇| too large"),
    ]
    for e in errs:
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is type(e) and str(back) == str(e)
        for k, v in vars(e).items():
            if isinstance(v, np.ndarray):
                np.testing.assert_array_equal(getattr(back, k), v)
            else:
                assert getattr(back, k) == v, k
