"""Every public name has a docstring: the package's ``__all__`` and each public module's."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import thesis_ctl


def _public_modules() -> list[str]:
    names = ["thesis_ctl"]
    for info in pkgutil.walk_packages(thesis_ctl.__path__, "thesis_ctl."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return names


def _own_doc(obj: object) -> str:
    if inspect.isclass(obj):  # not inherited from a base class
        return obj.__dict__.get("__doc__") or ""
    return getattr(obj, "__doc__", None) or ""


def test_the_walk_finds_the_modules():
    mods = _public_modules()
    assert {"thesis_ctl.robot", "thesis_ctl.simulate", "thesis_ctl.controllers"} <= set(mods)


@pytest.mark.parametrize("name", _public_modules())
def test_public_names_have_docstrings(name):
    try:
        mod = importlib.import_module(name)
    except ImportError as exc:  # an optional extra's module (viz without meshcat still imports)
        pytest.fail(f"public module {name} does not import: {exc}")
    assert (mod.__doc__ or "").strip(), f"module {name} has no docstring"
    missing = []
    for attr in getattr(mod, "__all__", ()):
        obj = getattr(mod, attr)  # a name in __all__ that does not exist fails here
        if not (inspect.isclass(obj) or inspect.isroutine(obj) or inspect.ismodule(obj)):
            continue  # constants (tables, numbers) are described in their module's docstring
        if not _own_doc(obj).strip():
            missing.append(attr)
    assert not missing, f"{name}: public names without a docstring: {missing}"
