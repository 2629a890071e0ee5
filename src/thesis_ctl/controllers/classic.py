"""Reference laws (not in the thesis's comparison): PD plus gravity, and computed torque."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from thesis_ctl.controllers.base import Controller, Gain

__all__ = ["ComputedTorque", "PDGravity"]


class PDGravity(Controller):
    r"""PD control with gravity compensation from the controller's model.

    .. math::  \tau = \hat g(q) - K_p e - K_d \dot e, \qquad e = q - r

    Measures q and q̇. A reference law; with ṙ ≠ 0 it does not track exactly.
    """

    id = "pd_gravity"
    title = "PD + gravity compensation (reference law)"
    equations = "—"
    measures = ("q", "v")
    gain_specs = {
        "Kp": Gain("diag", doc="proportional gain K_p"),
        "Kd": Gain("diag", doc="derivative gain K_d"),
    }

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # K_p = ω²D_c, K_d = 2ζωD (errata G9)

    def setup(self):
        self._kp = self.gains["Kp"]
        self._kd = self.gains["Kd"]
        self._empty = np.zeros(0)

    def calc(self, t, z, meas, ref):
        r, rd, _ = ref
        q, v = meas.q, meas.v
        g = pin.computeGeneralizedGravity(self.robot.model, self.robot.data, q)
        return g - self._kp * (q - r) - self._kd * (v - rd), self._empty


class ComputedTorque(Controller):
    r"""Computed torque (inverse dynamics) with the controller's model.

    .. math::  \tau = \hat M(q)\,(\ddot r - K_d \dot e - K_p e) + \hat C(q, \dot q)\dot q
               + \hat g(q), \qquad e = q - r

    evaluated as one RNEA call on the model. With an exact model, ë + K_d ė + K_p e = 0.
    Measures q and q̇.
    """

    id = "computed_torque"
    title = "Computed torque / inverse dynamics (reference law)"
    equations = "—"
    measures = ("q", "v")
    gain_specs = {
        "Kp": Gain("diag", doc="proportional gain K_p (1/s²)"),
        "Kd": Gain("diag", doc="derivative gain K_d (1/s)"),
    }

    @classmethod
    def generic_gains(cls, robot):
        from thesis_ctl.tuning.design import law_gains

        return law_gains(cls.id, robot)  # K_p = ω², K_d = 2ζω (M̂ multiplies them)

    def setup(self):
        self._kp = self.gains["Kp"]
        self._kd = self.gains["Kd"]
        self._empty = np.zeros(0)

    def calc(self, t, z, meas, ref):
        r, rd, rdd = ref
        q, v = meas.q, meas.v
        a_des = rdd - self._kd * (v - rd) - self._kp * (q - r)
        return pin.rnea(self.robot.model, self.robot.data, q, v, a_des), self._empty
