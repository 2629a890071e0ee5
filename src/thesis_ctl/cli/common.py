"""What every ``thesis-ctl`` command shares: the parser class (one-line errors), argument types,
``--robot``/``--lock-joints``, the output-folder check, table formatting, divergence hints."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from thesis_ctl.errors import ConfigError
from thesis_ctl.loading import parse_lock_joints

__all__ = [
    "CliParser",
    "UsageError",
    "add_robot_arguments",
    "divergence_hint",
    "format_table",
    "lock_joints_arg",
    "nonnegative_float",
    "out_dir",
    "parse_lock_joints",
    "parse_set",
    "positive_float",
    "positive_int",
]

PROG = "thesis-ctl"


# ----------------------------------------------------------------------------- the parser
class UsageError(Exception):
    """An argparse error: printed as one line ``thesis-ctl: error: ...`` with exit code 2."""


class CliParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors (and its sub-parsers', which inherit the class) raise
    :class:`UsageError` instead of printing the usage and exiting."""

    def error(self, message: str) -> NoReturn:
        where = self.prog.removeprefix(PROG).strip()
        raise UsageError(f"{where}: {message}" if where else message)


# ----------------------------------------------------------------------------- argument types
def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def positive_float(text: str) -> float:
    """A finite number > 0."""
    x = _float(text)
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return x


def nonnegative_float(text: str) -> float:
    """A finite number >= 0."""
    x = _float(text)
    if not (math.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return x


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        x = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if x < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return x


def parse_set(items: Sequence[str]) -> dict[str, Any]:
    """``NAME=VALUE`` pairs: a number, a comma list ``65,50,25`` or a JSON array/matrix."""
    out: dict[str, Any] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError(f"--set expects NAME=VALUE, got {item!r}")
        value = value.strip()
        try:
            if value.startswith("["):
                parsed = json.loads(value)
            elif "," in value:
                parsed = [float(x) for x in value.split(",")]
            else:
                parsed = float(value)
        except ValueError:
            raise ConfigError(
                f"--set {name}: not a number, list or JSON array: {value!r}"
            ) from None
        out[name] = parsed
    return out


def lock_joints_arg(text: str) -> dict[str, float | None]:
    """argparse type of ``--lock-joints``."""
    try:
        return parse_lock_joints(text)
    except ConfigError as exc:
        msg = str(exc).removeprefix("--lock-joints").lstrip(": ")
        raise argparse.ArgumentTypeError(msg) from None


def add_robot_arguments(p: argparse.ArgumentParser, *, required: bool = True, plural=False):
    """``--robot`` (or ``--robots``) and ``--lock-joints``."""
    if plural:
        p.add_argument(
            "--robots",
            metavar="SRC,SRC",
            help="bundled arms, URDF paths or example-robot-data names",
        )
    else:
        p.add_argument(
            "--robot",
            required=required,
            help="URDF path, bundled arm (thesis_3dof, ...) or example-robot-data name",
        )
    p.add_argument(
        "--lock-joints",
        type=lock_joints_arg,
        metavar="NAME[=VALUE],...",
        help="lock these joints of the loaded arm, at VALUE (rad or m) or at 0 clipped into "
        "the joint's limits; '' locks none (default: the loader's, e.g. the Panda's fingers)",
    )


CONTROLLER_HELP = (
    "law id (see `thesis-ctl list`) or MODULE:CLASS, a Controller subclass of your own "
    "(docs/writing-a-law.md)"
)


# ----------------------------------------------------------------------------- output
def out_dir(path: str | os.PathLike | None) -> Path | None:
    """Create the output folder ``path`` (None: no output); ConfigError if it cannot be written."""
    from thesis_ctl.experiments import ensure_out_dir

    return None if path is None else ensure_out_dir(path)


def format_table(header: list[str], rows: list[list[str]]) -> str:
    """A plain-text table, columns padded to their widest cell."""
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows, strict=True)]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join([line, sep, *body])


def divergence_hint(cause: str, *, dt: float | None, robot: str, law: str) -> str:
    """What to try after a divergence with this cause ("" when the cause suggests nothing)."""
    import importlib.util

    step = f"a smaller step (e.g. --dt {dt / 10:g})" if dt else "a smaller --dt"
    if "energy grew" in cause:
        return f"try {step}: the integration itself gained energy"
    if any(w in cause for w in ("non-finite", "|q", "controller state", "velocity limit")):
        if importlib.util.find_spec("thesis_ctl.tuning") is None:  # no `gains` command yet
            return f"try {step}, or smaller gains (--set)"
        return (
            f"try {step}, or check the gains on this arm "
            f"(`thesis-ctl gains --robot {robot} --controller {law}`)"
        )
    return ""


def warn(message: str) -> None:
    print(f"{PROG}: warning: {message}", file=sys.stderr)
