"""Exception types of thesis_ctl.

Every error the project raises on bad input derives from :class:`ThesisCtlError` and from the
builtin exception a caller would expect (``ValueError`` for bad values, ``RuntimeError`` for runtime
faults), so ``except ValueError`` keeps working while ``except ThesisCtlError`` catches ours only.
Messages say *what* is wrong and *where* (file and element, gain and law, time and state).
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_DIVERGED",
    "EXIT_INTERNAL",
    "ConfigError",
    "GainError",
    "ModelError",
    "SimulationDiverged",
    "ThesisCtlError",
    "TrajectoryError",
    "UnknownNameError",
]


#: Exit codes of ``thesis-ctl``: 0 success; 1 an unexpected internal error (or a run that
#: raised); 2 bad input (our errors and argparse errors, one line ``thesis-ctl: error: ...``);
#: 3 a run diverged (``run``; ``compare``/``sweep`` when any run did; ``reproduce`` only for an
#: unexpected divergence).
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3


class ThesisCtlError(Exception):
    """Base class of every exception raised by thesis_ctl."""


class ModelError(ThesisCtlError, ValueError):
    """A robot description (URDF, example-robot-data name, parameter vector) is unusable.

    Parameters
    ----------
    message
        What is wrong.
    source
        The file (or robot name) the problem is in.
    element
        The element inside the source, e.g. ``"link 'link2' <inertial>/<mass>"``.
    """

    def __init__(self, message: str, *, source: str | None = None, element: str | None = None):
        self.source = source
        self.element = element
        self.reason = message
        where = []
        if source:
            where.append(str(source))
        if element:
            where.append(element)
        super().__init__(f"{': '.join(where)}: {message}" if where else message)

    def __reduce__(self):  # picklable (a process pool sends it back from a worker)
        return (
            _rebuild,
            (type(self), (self.reason,), {"source": self.source, "element": self.element}),
        )


class ConfigError(ThesisCtlError, ValueError):
    """A run or command is configured wrongly (duration, step size, method, output folder...)."""


class GainError(ThesisCtlError, ValueError):
    """A control-law gain has the wrong shape, sign or definiteness."""

    def __init__(self, law: str, gain: str, message: str):
        self.law = law
        self.gain = gain
        self.reason = message
        super().__init__(f"{law}: gain {gain!r}: {message}")

    def __reduce__(self):
        return (_rebuild, (type(self), (self.law, self.gain, self.reason), {}))


class TrajectoryError(ThesisCtlError, ValueError):
    """A reference-trajectory specification is malformed or does not fit the robot."""


class UnknownNameError(ThesisCtlError, KeyError):
    """An id (control law, robot, trajectory) is not known; the message names the closest ones."""

    def __init__(self, kind: str, name: str, known: list[str]):
        import difflib

        self.kind = kind
        self.name = name
        close = difflib.get_close_matches(name, known, n=3, cutoff=0.4)
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        self.message = f"unknown {kind} {name!r}{hint} (known: {', '.join(sorted(known))})"
        super().__init__(self.message)

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return self.message

    def __reduce__(self):
        return (_rebuild_unknown, (type(self), self.kind, self.name, self.message))


class SimulationDiverged(ThesisCtlError, RuntimeError):
    """A simulation left the region where its numbers mean anything.

    Attributes
    ----------
    t : float
        Time at which the divergence was detected.
    state : numpy.ndarray
        The stacked state ``[q, v, z]`` at that time (last finite one when the new one is not).
    cause : str
        What was detected (non-finite state, indefinite mass matrix, velocity limit, ...).
    result : object or None
        The partial :class:`~thesis_ctl.result.SimulationResult` up to ``t``, when available.
    """

    def __init__(self, t: float, state: Any, cause: str, result: Any = None):
        self.t = float(t)
        self.state = state
        self.cause = cause
        self.result = result
        super().__init__(f"simulation diverged at t = {self.t:.6g} s: {cause}")

    def __reduce__(self):
        return (_rebuild, (type(self), (self.t, self.state, self.cause, self.result), {}))


def _rebuild(cls, args, kwargs):
    """Unpickle an exception whose constructor takes other arguments than its message."""
    return cls(*args, **kwargs)


def _rebuild_unknown(cls, kind, name, message):
    err = cls.__new__(cls)
    Exception.__init__(err, message)
    err.kind, err.name, err.message = kind, name, message
    return err
