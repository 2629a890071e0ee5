"""The control-law registry: ``available()`` lists the laws; ``make(id, robot, **gains)`` builds.

Every law is a :class:`~thesis_ctl.controllers.base.Controller` written once against the
:class:`~thesis_ctl.robot.Robot` API, so it runs on every fixed-base arm; its docstring gives the
law as equations with the thesis's numbers. A user's law joins the registry with
:func:`register` (or through the entry-point group ``thesis_ctl.controllers`` of an installed
package); docs/writing-a-law.md describes the contract.
"""

from __future__ import annotations

import inspect
from importlib import metadata
from typing import Any, TypeVar

from thesis_ctl.controllers.base import Controller, Gain, Measurement, sgn
from thesis_ctl.controllers.berghuis import Berghuis
from thesis_ctl.controllers.bounded_printed import BoundedPrinted
from thesis_ctl.controllers.canudas import CanudasAdaptive, CanudasNonlinear
from thesis_ctl.controllers.classic import ComputedTorque, PDGravity
from thesis_ctl.controllers.defaults import PRINTED_GAINS, printed_gains
from thesis_ctl.controllers.proposed_adaptive import LAWS as _PROPOSED_ADAPTIVE
from thesis_ctl.controllers.proposed_observers import LAWS as _PROPOSED_OBSERVERS
from thesis_ctl.controllers.whitcomb import Whitcomb
from thesis_ctl.errors import ConfigError, UnknownNameError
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
    "register",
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
        BoundedPrinted,
        *_PROPOSED_OBSERVERS,
    )
}


#: the entry-point group an installed package names its laws in (``name = "module:Class"``)
ENTRY_POINT_GROUP = "thesis_ctl.controllers"

_KINDS = ("scalar", "diag", "matrix", "param")
_SIGNS = ("positive", "nonnegative", "any")
_MEASURES = (("q",), ("q", "v"), ("q", "v", "a"))
_plugins_loaded = False

C = TypeVar("C", bound=type[Controller])


def register(cls: C, *, replace: bool = False) -> C:
    """Add the law ``cls`` to the registry under ``cls.id`` (usable as a class decorator).

    Checked: ``cls`` is a subclass of :class:`Controller` that implements ``calc`` (and
    ``dtau_da`` if it measures q̈), its ``id`` is a non-empty string not already taken (unless
    ``replace=True``), ``measures`` is ``("q",)``, ``("q", "v")`` or ``("q", "v", "a")``, and every
    gain spec is a :class:`Gain` of a known kind and sign.

    Raises
    ------
    thesis_ctl.errors.ConfigError
        Naming the class and what is wrong with it.
    """
    name = getattr(cls, "__qualname__", repr(cls))
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise ConfigError(f"cannot register {name}: not a subclass of thesis_ctl Controller")
    if inspect.isabstract(cls):
        missing = ", ".join(sorted(getattr(cls, "__abstractmethods__", ())))
        raise ConfigError(f"cannot register {name}: it does not implement {missing}")
    law_id = cls.id
    if not isinstance(law_id, str) or not law_id.strip() or law_id != law_id.strip():
        raise ConfigError(f"cannot register {name}: set the class attribute id (a name)")
    taken = REGISTRY.get(law_id)
    if taken is not None and taken is not cls and not replace:
        raise ConfigError(
            f"cannot register {name}: id {law_id!r} is taken by "
            f"{taken.__module__}.{taken.__qualname__} (pass replace=True to replace it)"
        )
    if tuple(cls.measures) not in _MEASURES:
        raise ConfigError(
            f"cannot register {name}: measures must be one of {_MEASURES}, got {cls.measures!r}"
        )
    if "a" in cls.measures and cls.dtau_da is Controller.dtau_da:
        raise ConfigError(f"cannot register {name}: a law that measures q̈ implements dtau_da")
    for gain, spec in cls.gain_specs.items():
        if not isinstance(spec, Gain) or spec.kind not in _KINDS or spec.sign not in _SIGNS:
            raise ConfigError(
                f"cannot register {name}: gain {gain!r} must be a Gain with kind in {_KINDS} "
                f"and sign in {_SIGNS}, got {spec!r}"
            )
    REGISTRY[law_id] = cls
    return cls


def _load_plugins() -> None:
    """Register the laws installed packages declare in :data:`ENTRY_POINT_GROUP` (once)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            cls = ep.load()
        except Exception as exc:
            raise ConfigError(
                f"cannot load controller entry point {ep.name} = {ep.value!r}: "
                f"{type(exc).__name__}: {exc}"
            ) from exc
        if getattr(cls, "id", None) != ep.name:
            raise ConfigError(
                f"controller entry point {ep.name} = {ep.value!r}: the class's id is "
                f"{getattr(cls, 'id', None)!r}, not {ep.name!r}"
            )
        register(cls)


def available() -> dict[str, dict[str, Any]]:
    """{id: description} with title, equations, what it measures, and its gains (every
    registered law, the installed plug-ins included)."""
    _load_plugins()
    return {k: cls.describe() for k, cls in REGISTRY.items()}


def get(law_id: str) -> type[Controller]:
    """The class of a law; :class:`~thesis_ctl.errors.UnknownNameError` names the closest ids."""
    _load_plugins()
    try:
        return REGISTRY[law_id]
    except KeyError:
        raise UnknownNameError("controller", law_id, list(REGISTRY)) from None


def make(law_id: str, robot: Robot, **gains: Any) -> Controller:
    """Build law ``law_id`` on the controller's model ``robot`` (copied), with ``gains``
    overriding the defaults (the thesis's printed gains on its own arm)."""
    return get(law_id)(robot, **gains)
