"""The proposed adaptive laws of thesis chapter 3 (sections 3.2.1–3.2.3), one module per family.

* :mod:`~thesis_ctl.controllers.accel`: :class:`AccelFeedback` (``accel``), Whitcomb's law plus
  acceleration feedback K3(r̈ − q̈) (eqs. 3.5–3.6, 3.8, 3.11, A1), adapting as its Lyapunov
  function requires; :class:`AccelPrinted` (``accel_printed``) keeps the printed adaptation
  with P(q) = M̂(M̂ + K3)⁻¹, which cannot adapt from θ̂(0) = 0 (errata C7);
* :mod:`~thesis_ctl.controllers.compensator`: :class:`Compensator1`, :class:`Compensator2`,
  :class:`Compensator3` (``compensator1..3``), Berghuis's robust adaptive law with the nonlinear
  compensator −σ‖e‖²S and three sliding surfaces (eqs. 3.19–3.38, A2);
* :mod:`~thesis_ctl.controllers.bounded_form`: :class:`BoundedForm` (``bounded``), the
  "bounded form" (3.39–3.43, A3), read as adaptive *bounding* — the estimates are the bounds
  M_M, C_M (and G_M) of the dynamics, not parameters.

Every departure from the print is listed, with the derivation, in
``docs/thesis-errata.md`` (sections C7–C13). The printed gains of chapter 5 are in the one
table :data:`thesis_ctl.controllers.defaults.PRINTED_GAINS`; printed negative gains are used in
absolute value (errata C1). :func:`dynamics_bounds` and :func:`estimated_mass_matrix` live in
:mod:`thesis_ctl.controllers.dynamics` and are re-exported here.
"""

from __future__ import annotations

from thesis_ctl.controllers.accel import AccelFeedback, AccelPrinted
from thesis_ctl.controllers.bounded_form import BoundedForm
from thesis_ctl.controllers.compensator import Compensator1, Compensator2, Compensator3
from thesis_ctl.controllers.dynamics import dynamics_bounds, estimated_mass_matrix

__all__ = [
    "LAWS",
    "AccelFeedback",
    "AccelPrinted",
    "BoundedForm",
    "Compensator1",
    "Compensator2",
    "Compensator3",
    "dynamics_bounds",
    "estimated_mass_matrix",
]

#: The laws of this module, in the order ``thesis-ctl list`` prints them.
LAWS: tuple = (AccelFeedback, AccelPrinted, Compensator1, Compensator2, Compensator3, BoundedForm)
