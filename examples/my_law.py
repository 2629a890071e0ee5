"""A law of your own, run through the command line.

The law below is a PD with gravity compensation plus a feed-forward of the reference
acceleration through the model's inertia,

    τ = ĝ(q) + M̂(q) r̈ − K_p e − K_d ė,     e = q − r,

written once against the :class:`~thesis_ctl.robot.Robot` API (so it runs on every fixed-base
arm). Registering it under an id makes every ``thesis-ctl`` command accept it:

    python examples/my_law.py run --robot ur5 --controller my_pd_ff --duration 2
    python examples/my_law.py compare --robot thesis_3dof --controllers my_pd_ff,pd_gravity

(the arguments are those of ``thesis-ctl``; this script only registers the law first).
"""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin

from thesis_ctl.cli import main
from thesis_ctl.controllers import REGISTRY, Controller, Gain
from thesis_ctl.controllers.adaptive import generic_pd


def _vector(gain) -> np.ndarray:
    """A diagonal gain as a vector, whether stored as a vector or as a diagonal matrix."""
    g = np.asarray(gain, dtype=float)
    return np.diag(g).copy() if g.ndim == 2 else g.copy()


class PDFeedForward(Controller):
    r"""PD + gravity + inertial feed-forward (an example law, not from the thesis).

    .. math:: \tau = \hat g(q) + \hat M(q)\ddot r - K_p e - K_d \dot e, \qquad e = q - r
    """

    id = "my_pd_ff"
    title = "PD + gravity + M r̈ feed-forward (examples/my_law.py)"
    equations = "—"
    measures = ("q", "v")
    gain_specs = {
        "Kp": Gain("diag", doc="proportional gain K_p"),
        "Kd": Gain("diag", doc="derivative gain K_d"),
    }

    @classmethod
    def generic_gains(cls, robot):
        kp, kd = generic_pd(robot)  # the project's PD gains scaled to the arm
        return {"Kp": kp, "Kd": kd}

    def setup(self):
        self._kp = _vector(self.gains["Kp"])
        self._kd = _vector(self.gains["Kd"])
        self._empty = np.zeros(0)

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        q, v = meas.q, meas.v
        model, data = self.robot.model, self.robot.data
        g = pin.computeGeneralizedGravity(model, data, q)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
        return g + M @ rdd - self._kp * (q - r) - self._kd * (v - rd), self._empty


def register() -> None:
    """Make ``my_pd_ff`` known to the registry (and so to every command)."""
    try:  # the registry's own function, where this version has one
        from thesis_ctl.controllers import register as _register
    except ImportError:
        REGISTRY[PDFeedForward.id] = PDFeedForward
    else:
        _register(PDFeedForward)


if __name__ == "__main__":
    register()
    sys.exit(main(sys.argv[1:]))
