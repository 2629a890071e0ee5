"""The control-law registry: ``available()`` lists the laws; ``make(id, robot, **gains)`` builds.

Every law is a :class:`~thesis_ctl.controllers.base.Controller` written once against the
:class:`~thesis_ctl.robot.Robot` API, so it runs on every fixed-base arm; its docstring gives the
law as equations with the thesis's numbers.
"""

from __future__ import annotations

from typing import Any

from thesis_ctl.controllers.base import Controller, Gain, Measurement, sgn
from thesis_ctl.controllers.berghuis import Berghuis
from thesis_ctl.controllers.canudas import CanudasAdaptive, CanudasNonlinear
from thesis_ctl.controllers.classic import ComputedTorque, PDGravity
from thesis_ctl.controllers.defaults import PRINTED_GAINS, printed_gains
from thesis_ctl.controllers.proposed_adaptive import LAWS as _PROPOSED_ADAPTIVE
from thesis_ctl.controllers.proposed_observers import LAWS as _PROPOSED_OBSERVERS
from thesis_ctl.controllers.whitcomb import Whitcomb
from thesis_ctl.errors import UnknownNameError
from thesis_ctl.robot import Robot

__all__ = [
    "PRINTED_GAINS",
    "REGISTRY",
    "Controller",
    "Gain",
    "Measurement",
    "available",
    "get",
    "make",
    "printed_gains",
    "sgn",
]

#: id → law class, in the order `thesis-ctl list` prints them (baselines, then proposed laws).
REGISTRY: dict[str, type[Controller]] = {
    cls.id: cls
    for cls in (
        PDGravity,
        ComputedTorque,
        Whitcomb,
        Berghuis,
        CanudasAdaptive,
        CanudasNonlinear,
        *_PROPOSED_ADAPTIVE,
        *_PROPOSED_OBSERVERS,
    )
}


def available() -> dict[str, dict[str, Any]]:
    """{id: description} with title, equations, what it measures, and its gains."""
    return {k: cls.describe() for k, cls in REGISTRY.items()}


def get(law_id: str) -> type[Controller]:
    """The class of a law; :class:`~thesis_ctl.errors.UnknownNameError` names the closest ids."""
    try:
        return REGISTRY[law_id]
    except KeyError:
        raise UnknownNameError("controller", law_id, list(REGISTRY)) from None


def make(law_id: str, robot: Robot, **gains: Any) -> Controller:
    """Build law ``law_id`` on the controller's model ``robot`` (copied), with ``gains``
    overriding the defaults (the thesis's printed gains on its own arm)."""
    return get(law_id)(robot, **gains)
