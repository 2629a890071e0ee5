"""The compiled fixed-step loop (``_loop.c``), built on first use, with the Python loop as fallback.

:func:`load` returns the extension module, compiling ``_loop.c`` (plain CPython C API, no NumPy
or Pinocchio headers: it calls the law and ``pinocchio.aba`` through Python) with the C compiler
Python was built with, once per source version and interpreter, into a cache directory
(``$THESIS_CTL_CACHE`` or ``~/.cache/thesis_ctl``). Without a compiler (or if the build fails)
it returns None and :func:`thesis_ctl.simulate.simulate` runs its Python loop, which computes the
same numbers bit for bit (tests/test_native_loop.py compares them). ``THESIS_CTL_NATIVE=0`` in
the environment switches the compiled loop off.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import shlex
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path
from types import ModuleType

__all__ = ["enabled", "load"]

_SOURCE = Path(__file__).with_name("_loop.c")
_NAME = "_thesis_ctl_loop"
_state: dict[str, object] = {}


def enabled() -> bool:
    """Whether the compiled loop may be used (``THESIS_CTL_NATIVE`` is not ``0``)."""
    return os.environ.get("THESIS_CTL_NATIVE", "1") != "0"


def _cache_dir() -> Path:
    root = os.environ.get("THESIS_CTL_CACHE")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return Path(xdg) / "thesis_ctl" if xdg else Path.home() / ".cache" / "thesis_ctl"


def _target() -> Path:
    src = _SOURCE.read_bytes()
    tag = hashlib.sha256(
        src + sys.version.encode() + sysconfig.get_platform().encode() + b"-ffp-contract=off"
    ).hexdigest()[:16]
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    return _cache_dir() / f"{_NAME}-{tag}{suffix}"


def _compile(out: Path) -> None:
    cc = shlex.split(sysconfig.get_config_var("CC") or "cc")
    include = sysconfig.get_paths()["include"]
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, suffix=".so.tmp")
    os.close(fd)
    link = ["-bundle", "-undefined", "dynamic_lookup"] if sys.platform == "darwin" else ["-shared"]
    cmd = [
        *cc,
        "-O2",
        "-fPIC",
        *link,
        # no fused multiply-add and no fast-math: each operation rounds as NumPy's does
        "-ffp-contract=off",
        "-fno-fast-math",
        f"-I{include}",
        str(_SOURCE),
        "-o",
        tmp,
    ]
    try:
        subprocess.run(cmd, check=True, capture_output=True, timeout=120)
        os.replace(tmp, out)  # atomic: concurrent workers may build it at the same time
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def load() -> ModuleType | None:
    """The compiled loop, built if needed; None when it is switched off or cannot be built."""
    if not enabled():
        return None
    if "module" in _state:
        return _state["module"]  # type: ignore[return-value]
    mod = None
    try:
        out = _target()
        if not out.exists():
            _compile(out)
        spec = importlib.util.spec_from_file_location(_NAME, out)
        if spec is not None and spec.loader is not None:
            mod = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(mod)
    except (OSError, subprocess.SubprocessError, ImportError) as exc:
        _state["error"] = f"{type(exc).__name__}: {exc}"
        mod = None
    _state["module"] = mod
    return mod


def status() -> str:
    """One line: whether the compiled loop is in use, or why not."""
    if not enabled():
        return "off (THESIS_CTL_NATIVE=0)"
    mod = load()
    if mod is None:
        return f"unavailable ({_state.get('error', 'unknown')}): the Python loop runs"
    return f"compiled ({mod.__file__})"
