"""Reference trajectories: the thesis test signals A–J and generic references for any arm.

The thesis (section 5.1.1) drives its arms with ten scalar test signals, one per joint:

=====  ==========================================================  ======  ===========
id     r(t) [rad]                                                  eq.     figures
=====  ==========================================================  ======  ===========
A      π/2 − 0.45 cos(2πt)                                         5.7     5.2
B      π/1.6 − 0.5 cos(2πt)                                        5.7     5.3
C      π/2 − 0.2 cos(2πt)                                          5.7     5.4
D      (π/2) (1 − (1 + 3t) e^{−3t})                                5.8     5.23
E      (π/3) (1 − (1 + 3t) e^{−3t})                                5.8     5.24
F      (π/2) (1 − (1 + 3t) e^{−3t})                                5.8     5.25
G      cosine, then cycloid, then hold (from Berghuis et al. [7])  5.9     5.45
H      raised cosine, then hold (from [7])                         5.9     5.45
I      0.1 cos(3πt/10)                                             5.10    5.73
J      0.3 cos(7πt/10)                                             5.10    5.74
=====  ==========================================================  ======  ===========

Every signal comes with its exact first and second time derivatives (closed form).

G and H are piecewise (eq. 5.9). The implemented pieces, with τ = t − 0.4, Ω = 2π/1.1 and
θ = 3π/2 + (π/0.75)(t − 0.75), are::

    G(t) = −1.3454742 + 0.1027998 cos(1.3156 π t)           t ≤ 0.4
         = −1.3538518 + (B/2π) (Ω τ − sin Ω τ)              0.4 < t ≤ 1.5
         = 0.2794272                                        t > 1.5
    H(t) = 1.0192722 + (0.7703882/2) (1 − sin θ)             t ≤ 1.5
         = 1.0192722                                        t > 1.5

with **B = 1.633279**; the thesis prints B = 1.633539, which makes G jump by −2.6e−4 rad at
t = 1.5. Every other constant of eq. 5.9 is a round number of degrees (−77.09°, 5.89°, −77.57°,
16.01°, 58.40°, 44.14°) and 1.633279 rad = 93.58° = 16.01° − (−77.57°), the rise that joins the
cycloid to the printed hold value; see ``docs/thesis-errata.md``. ``as_printed=True`` gives the
printed amplitude. At a breakpoint the earlier piece applies (intervals ``(a, b]``, as the print's
``t > 1.5`` says), and the derivatives returned there are the one-sided (left) derivatives of that
piece. The print's other discontinuities, which no single-constant reading removes, are
kept: G at t = 0.4 jumps by +8.71e−5 rad in r, +0.4234 rad/s in ṙ and −0.1446 rad/s² in r̈,
and H at t = 1.5 jumps by −6.7586 rad/s² in r̈ (r and ṙ are continuous there). For t < 0 the first
piece's formula is continued, like the closed forms of A–F, I, J (the thesis uses t ≥ 0).

Generic references for any arm: :func:`sum_of_sines` (strictly inside the joint limits by
construction), :func:`quintic` (rest-to-rest) and :func:`constant` (regulation).
:func:`make_reference` parses the command line's ``--trajectory SPEC``.

All references are :class:`Reference` objects: ``ref.evaluate(t)`` for an array of times (the
simulator evaluates a chunk of stage times at once) and ``ref(t) -> (r, rd, rdd)`` for one time.
Each signal is written once, in vector form (:meth:`Signal.evaluate`); a scalar time is a
one-element array, so ``ref(t)`` and ``ref.evaluate(ts)`` give the same floats at the same time.

References
----------
.. [4] Thesis reference [4] (cosine test signals, eq. 5.7).
.. [6] Thesis reference [6] (cosine test signals crossing zero, eq. 5.10).
.. [7] H. Berghuis, R. Ortega, H. Nijmeijer, "A robust adaptive robot controller", IEEE Trans.
   Robotics and Automation 9(6):825–830, 1993 (mixed test signals, eq. 5.9).
.. [48] Thesis reference [48] (exponential test signals, eq. 5.8).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import PurePath
from typing import Any

import numpy as np

from thesis_ctl.errors import TrajectoryError, UnknownNameError

__all__ = [
    "THESIS_DEFAULT_LETTERS",
    "THESIS_LETTERS",
    "Reference",
    "Signal",
    "available_references",
    "constant",
    "make_reference",
    "quintic",
    "sum_of_sines",
    "thesis_default_letters",
    "thesis_reference",
    "thesis_signal",
]

_PI = math.pi
_TWO_PI = 2.0 * math.pi

#: The thesis test-signal ids, in order.
THESIS_LETTERS = "ABCDEFGHIJ"

#: Default thesis signals of the bundled arms (thesis sections 5.2, 5.3–5.4 and 5.5–5.9).
THESIS_DEFAULT_LETTERS: dict[str, str] = {
    "thesis_3dof": "ABC",
    "thesis_2dof_payload": "GH",
    "thesis_2dof_vertical": "IJ",
}

# Eq. (5.9), signal G: constants as printed.
G_OFFSET_1 = -1.3454742  # rad (−77.09°)
G_AMPLITUDE_1 = 0.1027998  # rad (5.89°)
G_FREQUENCY_1 = 1.3156  # the cosine is cos(1.3156 π t)
G_T1 = 0.4  # s, end of the cosine piece
G_OFFSET_2 = -1.3538518  # rad (−77.57°), start of the cycloid
G_RISE_PRINTED = 1.633539  # rad, as printed (93.5949°): leaves a −2.6e-4 rad jump at t = 1.5
G_RISE = 1.633279  # rad (93.58° = 16.01° + 77.57°): the rise that ends the cycloid on the hold
G_DURATION_2 = 1.1  # s, cycloid duration (Ω = 2π/1.1)
G_T2 = 1.5  # s, end of the cycloid
G_HOLD = 0.2794272  # rad (16.01°)

# Eq. (5.9), signal H: constants as printed.
H_OFFSET = 1.0192722  # rad (58.40°)
H_RISE = 0.7703882  # rad (44.14°), peak − offset
H_T_MID = 0.75  # s, the peak
H_T_END = 1.5  # s, end of the raised cosine

# Beyond this magnitude a joint limit counts as absent (Pinocchio stores ±DBL_MAX for
# continuous joints).
_UNBOUNDED = 1e10


# --------------------------------------------------------------------------------------------
# Per-joint signals (one vector form each)
# --------------------------------------------------------------------------------------------
class Signal:
    """One scalar reference signal r(t) with its exact derivatives ṙ(t), r̈(t).

    Attributes
    ----------
    name : str
        Short id, e.g. ``"A"``.
    description : str
        One line: the formula and where it comes from.
    breakpoints : tuple of float
        Times where the formula changes piece (empty for a smooth signal).
    """

    __slots__ = ("breakpoints", "description", "name")

    def __init__(self, name: str, description: str, breakpoints: tuple[float, ...] = ()):
        self.name = name
        self.description = description
        self.breakpoints = breakpoints

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(r, rd, rdd)`` at the 1-D float array of times ``t``, each shaped like ``t``.

        The one form of the signal: a scalar time is a one-element array (``Reference(t)``), so
        every caller sees the same floats at the same time, whatever the array around it."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}: {self.description}>"


class _Cosine(Signal):
    """r = c + a cos(ω t)."""

    __slots__ = ("_a", "_aw", "_aw2", "_c", "_w")

    def __init__(self, name: str, description: str, c: float, a: float, w: float):
        super().__init__(name, description)
        self._c, self._a, self._w = float(c), float(a), float(w)
        self._aw = self._a * self._w
        self._aw2 = self._aw * self._w

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = self._w * t
        c = np.cos(x)
        return self._c + self._a * c, -self._aw * np.sin(x), -self._aw2 * c


class _Exponential(Signal):
    """r = K (1 − (1 + λt) e^{−λt}); ṙ = K λ² t e^{−λt}; r̈ = K λ² (1 − λt) e^{−λt}."""

    __slots__ = ("_k", "_kl2", "_lam")

    def __init__(self, name: str, description: str, k: float, lam: float):
        super().__init__(name, description)
        self._k, self._lam = float(k), float(lam)
        self._kl2 = self._k * self._lam * self._lam

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        lt = self._lam * t
        e = np.exp(-lt)
        return self._k * (1.0 - (1.0 + lt) * e), self._kl2 * t * e, self._kl2 * (1.0 - lt) * e


class _SignalG(Signal):
    """Eq. (5.9), G: cosine on t ≤ 0.4, cycloid on (0.4, 1.5], hold after (see module doc)."""

    __slots__ = ("_a1", "_a1w", "_a1w2", "_k", "_kw", "_kw2", "_w1", "_w2")

    def __init__(self, name: str, description: str, rise: float):
        super().__init__(name, description, (G_T1, G_T2))
        self._a1 = G_AMPLITUDE_1
        self._w1 = G_FREQUENCY_1 * _PI
        self._a1w = self._a1 * self._w1
        self._a1w2 = self._a1w * self._w1
        self._w2 = _TWO_PI / G_DURATION_2
        self._k = rise / _TWO_PI
        self._kw = self._k * self._w2
        self._kw2 = self._kw * self._w2

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r = np.full(t.shape, G_HOLD)
        rd = np.zeros(t.shape)
        rdd = np.zeros(t.shape)
        m1 = t <= G_T1
        m2 = (t > G_T1) & (t <= G_T2)
        x = self._w1 * t[m1]
        c = np.cos(x)
        r[m1] = G_OFFSET_1 + self._a1 * c
        rd[m1] = -self._a1w * np.sin(x)
        rdd[m1] = -self._a1w2 * c
        x = self._w2 * (t[m2] - G_T1)
        s = np.sin(x)
        r[m2] = G_OFFSET_2 + self._k * (x - s)
        rd[m2] = self._kw * (1.0 - np.cos(x))
        rdd[m2] = self._kw2 * s
        return r, rd, rdd


class _SignalH(Signal):
    """Eq. (5.9), H: c + (A/2)(1 − sin θ), θ = 3π/2 + (π/0.75)(t − 0.75), on t ≤ 1.5; hold after."""

    __slots__ = ("_h", "_hw", "_hw2", "_w")

    def __init__(self, name: str, description: str):
        super().__init__(name, description, (H_T_END,))
        self._h = 0.5 * H_RISE
        self._w = _PI / H_T_MID
        self._hw = self._h * self._w
        self._hw2 = self._hw * self._w

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r = np.full(t.shape, H_OFFSET)
        rd = np.zeros(t.shape)
        rdd = np.zeros(t.shape)
        m = t <= H_T_END
        x = 1.5 * _PI + self._w * (t[m] - H_T_MID)
        s = np.sin(x)
        r[m] = H_OFFSET + self._h * (1.0 - s)
        rd[m] = -self._hw * np.cos(x)
        rdd[m] = self._hw2 * s
        return r, rd, rdd


class _SumOfSines(Signal):
    """r = c + Σ_k a_k sin(ω_k t + φ_k)."""

    __slots__ = ("_c", "_terms")

    def __init__(
        self,
        name: str,
        description: str,
        c: float,
        amplitudes: Sequence[float] | np.ndarray,
        omegas: Sequence[float] | np.ndarray,
        phases: Sequence[float] | np.ndarray,
    ):
        super().__init__(name, description)
        self._c = float(c)
        self._terms = tuple(
            (float(w), float(p), float(a), float(a) * float(w), float(a) * float(w) * float(w))
            for a, w, p in zip(amplitudes, omegas, phases, strict=True)
        )

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r = np.full(t.shape, self._c)
        rd = np.zeros(t.shape)
        rdd = np.zeros(t.shape)
        for w, p, a, aw, aw2 in self._terms:
            x = w * t + p
            s = np.sin(x)
            r += a * s
            rd += aw * np.cos(x)
            rdd -= aw2 * s
        return r, rd, rdd


class _Quintic(Signal):
    """q0 + (q1 − q0) s(t/T), s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on 0 < t < T; q0 before, q1 after."""

    __slots__ = ("_d", "_d1", "_d2", "_q0", "_q1", "_t")

    def __init__(self, name: str, description: str, q0: float, q1: float, duration: float):
        super().__init__(name, description, (0.0, float(duration)))
        self._q0, self._q1, self._t = float(q0), float(q1), float(duration)
        self._d = self._q1 - self._q0
        self._d1 = 30.0 * self._d / self._t  # ṙ = d s'(τ)/T, s' = 30 τ² (1 − τ)²
        self._d2 = 60.0 * self._d / (self._t * self._t)  # r̈ = d s''/T², s'' = 60 τ (1−τ)(1−2τ)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = np.clip(t / self._t, 0.0, 1.0)
        v = 1.0 - u
        u2 = u * u
        r = self._q0 + self._d * (u2 * u * (10.0 + u * (6.0 * u - 15.0)))
        rd = self._d1 * u2 * v * v
        rdd = self._d2 * u * v * (1.0 - 2.0 * u)
        # Exact end values; at rest outside (0, T), with +0.0 derivatives (not d·0 = −0.0).
        before, after = t <= 0.0, t >= self._t
        r[before] = self._q0
        r[after] = self._q1
        rd[before | after] = 0.0
        rdd[before | after] = 0.0
        return r, rd, rdd


class _Constant(Signal):
    """r = q; ṙ = r̈ = 0."""

    __slots__ = ("_q",)

    def __init__(self, name: str, description: str, q: float):
        super().__init__(name, description)
        self._q = float(q)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.full(t.shape, self._q), np.zeros(t.shape), np.zeros(t.shape)


# --------------------------------------------------------------------------------------------
# The n-joint reference
# --------------------------------------------------------------------------------------------
class Reference:
    """An n-joint reference trajectory r(t), ṙ(t), r̈(t): one :class:`Signal` per joint.

    Parameters
    ----------
    signals
        One scalar signal per joint.
    name
        Short id for reports and file names, e.g. ``"ABC"`` or ``"sines(seed=0)"``.
    description
        One line for reports.

    Attributes
    ----------
    n : int
        Number of joints.
    name, description : str
        As given.
    signals : tuple of Signal
        The per-joint signals.
    breakpoints : tuple of float
        Sorted times where some joint's formula changes piece (a fixed-step integrator may want
        a grid point there).

    Notes
    -----
    ``ref(t)`` is ``ref.evaluate([t])``'s one row: three fresh, C-contiguous float64 arrays of
    shape ``(n,)`` (callers may keep or modify them). The simulator evaluates whole chunks of
    stage times with :meth:`evaluate` (17–27 µs per step faster than one call per stage).
    """

    __slots__ = (
        "breakpoints",
        "description",
        "n",
        "name",
        "signals",
    )

    def __init__(self, signals: Sequence[Signal], *, name: str, description: str):
        signals = tuple(signals)
        if not signals:
            raise TrajectoryError(f"reference {name!r}: needs at least one joint signal")
        for j, s in enumerate(signals):
            if not isinstance(s, Signal):
                raise TrajectoryError(
                    f"reference {name!r}: joint {j} signal is {type(s).__name__}, not a Signal"
                )
        n = len(signals)
        self.n = n
        self.name = name
        self.description = description
        self.signals = signals
        self.breakpoints = tuple(sorted({b for s in signals for b in s.breakpoints}))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(r, rd, rdd)`` at the scalar time ``t`` (seconds), each of shape ``(n,)``."""
        r, rd, rdd = self._grid(np.array([float(t)]))
        return r[0], rd[0], rdd[0]

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(r, rd, rdd)`` at an array of times, each of shape ``(len(t), n)``.

        Parameters
        ----------
        t
            1-D array-like of times in seconds (a scalar is treated as one time).

        Raises
        ------
        TrajectoryError
            If ``t`` has more than one dimension.
        """
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            t = t.reshape(1)
        elif t.ndim != 1:
            raise TrajectoryError(
                f"reference {self.name!r}: evaluate() wants a 1-D array of times, got shape "
                f"{t.shape}"
            )
        return self._grid(t)

    def _grid(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        m = t.shape[0]
        r = np.empty((m, self.n))
        rd = np.empty((m, self.n))
        rdd = np.empty((m, self.n))
        for j, s in enumerate(self.signals):
            r[:, j], rd[:, j], rdd[:, j] = s.evaluate(t)
        return r, rd, rdd

    def __repr__(self) -> str:
        return f"<Reference {self.name!r}, n={self.n}: {self.description}>"


# --------------------------------------------------------------------------------------------
# Thesis signals
# --------------------------------------------------------------------------------------------
def _thesis_signals(as_printed: bool) -> dict[str, Signal]:
    cos2pi = "cos(2πt) rad (eq. 5.7, [4])"
    expo = "(1 − (1 + 3t) e^(−3t)) rad (eq. 5.8, [48])"
    rise = G_RISE_PRINTED if as_printed else G_RISE
    g_note = (
        f"printed rise {G_RISE_PRINTED}, r jumps −2.6e-4 rad at t = 1.5"
        if as_printed
        else f"rise {G_RISE} (printed {G_RISE_PRINTED}, see errata)"
    )
    return {
        "A": _Cosine("A", f"π/2 − 0.45 {cos2pi}", _PI / 2, -0.45, _TWO_PI),
        "B": _Cosine("B", f"π/1.6 − 0.5 {cos2pi}", _PI / 1.6, -0.5, _TWO_PI),
        "C": _Cosine("C", f"π/2 − 0.2 {cos2pi}", _PI / 2, -0.2, _TWO_PI),
        "D": _Exponential("D", f"(π/2) {expo}", _PI / 2, 3.0),
        "E": _Exponential("E", f"(π/3) {expo}", _PI / 3, 3.0),
        "F": _Exponential("F", f"(π/2) {expo}", _PI / 2, 3.0),
        "G": _SignalG(
            "G",
            f"cosine to 0.4 s, cycloid to 1.5 s, hold 0.2794272 rad; {g_note} (eq. 5.9, [7])",
            rise,
        ),
        "H": _SignalH(
            "H",
            "raised cosine 1.0192722 → 1.7896604 → 1.0192722 rad over 1.5 s, "
            "then hold (eq. 5.9, [7])",
        ),
        "I": _Cosine("I", "0.1 cos(3πt/10) rad (eq. 5.10, [6])", 0.0, 0.1, 0.3 * _PI),
        "J": _Cosine("J", "0.3 cos(7πt/10) rad (eq. 5.10, [6])", 0.0, 0.3, 0.7 * _PI),
    }


_THESIS = _thesis_signals(as_printed=False)
_THESIS_PRINTED = _thesis_signals(as_printed=True)
_EQUATION = {
    **dict.fromkeys("ABC", "5.7"),
    **dict.fromkeys("DEF", "5.8"),
    "G": "5.9",
    "H": "5.9",
    "I": "5.10",
    "J": "5.10",
}


def thesis_signal(letter: str, *, as_printed: bool = False) -> Signal:
    """Return one thesis test signal, eqs. (5.7)–(5.10).

    Parameters
    ----------
    letter
        ``"A"`` … ``"J"`` (case-insensitive).
    as_printed
        For G only: use the amplitude exactly as printed in eq. (5.9) (1.633539, which leaves a
        −2.6e−4 rad jump at t = 1.5) instead of the continuity-restoring 1.633279 (see the module
        docstring). The other signals are identical either way.

    Raises
    ------
    UnknownNameError
        If ``letter`` is not one of A–J.
    """
    key = letter.upper() if isinstance(letter, str) else letter
    table = _THESIS_PRINTED if as_printed else _THESIS
    try:
        return table[key]
    except (KeyError, TypeError):
        raise UnknownNameError("thesis signal", str(letter), list(THESIS_LETTERS)) from None


def thesis_reference(letters: str, *, as_printed: bool = False) -> Reference:
    """Return the n-joint reference made of thesis test signals, one letter per joint.

    Parameters
    ----------
    letters
        E.g. ``"ABC"`` (eq. 5.7), ``"DEF"`` (5.8), ``"GH"`` (5.9), ``"IJ"`` (5.10); any letters
        A–J in any combination and case.
    as_printed
        See :func:`thesis_signal` (affects G only).

    Raises
    ------
    TrajectoryError
        If ``letters`` is empty.
    UnknownNameError
        If a letter is not one of A–J (the first such letter is named).
    """
    if not isinstance(letters, str) or not letters.strip():
        raise TrajectoryError(
            f"thesis letters must be a non-empty string like 'ABC', got {letters!r}"
        )
    letters = letters.strip().upper()
    signals = [thesis_signal(c, as_printed=as_printed) for c in letters]
    eqs = ", ".join(dict.fromkeys(_EQUATION[c] for c in letters))
    name = letters + ("(printed)" if as_printed and "G" in letters else "")
    return Reference(
        signals,
        name=name,
        description=f"thesis test signals {', '.join(letters)} (eq. {eqs})",
    )


def thesis_default_letters(n_or_robot_name: int | str) -> str:
    """Return the thesis's default test signals for a bundled arm.

    Parameters
    ----------
    n_or_robot_name
        A bundled robot name (``"thesis_3dof"`` → ``"ABC"``, ``"thesis_2dof_payload"`` → ``"GH"``,
        ``"thesis_2dof_vertical"`` → ``"IJ"``; a path to one of their URDF files also works), or a
        joint count: 3 → ``"ABC"``, 2 → ``"GH"`` (the thesis's first 2-DOF study; pass the robot
        name to get ``"IJ"`` for the vertical arm).

    Raises
    ------
    TrajectoryError
        For a joint count other than 2 or 3.
    UnknownNameError
        For a robot name that is not a bundled thesis arm.
    """
    if isinstance(n_or_robot_name, str):
        key = n_or_robot_name
        if key.lower().endswith(".urdf"):
            key = PurePath(key).stem
        try:
            return THESIS_DEFAULT_LETTERS[key]
        except KeyError:
            raise UnknownNameError(
                "thesis robot", n_or_robot_name, list(THESIS_DEFAULT_LETTERS)
            ) from None
    n = int(n_or_robot_name)
    if n == 3:
        return "ABC"
    if n == 2:
        return "GH"
    raise TrajectoryError(
        f"the thesis has no test signals for a {n}-joint arm (only 2 and 3); use 'sines'"
    )


# --------------------------------------------------------------------------------------------
# Generic references
# --------------------------------------------------------------------------------------------
def _as_vector(x: Any, what: str, n: int | None = None) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1 or a.size == 0:
        raise TrajectoryError(f"{what} must be a non-empty 1-D array, got shape {a.shape}")
    if n is not None and a.size != n:
        raise TrajectoryError(f"{what} has {a.size} entries, expected {n} (one per joint)")
    return a


def _joint_ranges(lower: Any, upper: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return (centre, half_range) per joint.

    An absent limit (infinite, or magnitude ≥ 1e10) is replaced by the other limit ∓ 2π, or by
    ∓π when both are absent.
    """
    lo = _as_vector(lower, "lower limits")
    hi = _as_vector(upper, "upper limits", lo.size)
    if np.isnan(lo).any() or np.isnan(hi).any():
        raise TrajectoryError("joint limits contain NaN")
    # lower = upper = 0 is a placeholder limit (example-robot-data's double_pendulum writes
    # lower = upper = effort = velocity = 0 on joints that swing freely): no position limit
    same = (lo == 0.0) & (hi == 0.0)
    lo_free = (np.abs(lo) >= _UNBOUNDED) | same
    hi_free = (np.abs(hi) >= _UNBOUNDED) | same
    lo = lo.copy()
    hi = hi.copy()
    both = lo_free & hi_free
    lo[both], hi[both] = -_PI, _PI
    only_lo = lo_free & ~hi_free
    lo[only_lo] = hi[only_lo] - _TWO_PI
    only_hi = hi_free & ~lo_free
    hi[only_hi] = lo[only_hi] + _TWO_PI
    bad = np.flatnonzero(~(hi > lo))
    if bad.size:
        j = int(bad[0])
        raise TrajectoryError(
            f"joint {j}: lower limit {lo[j]:g} is not below upper limit {hi[j]:g}; a reference "
            f"cannot stay strictly inside"
        )
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def sum_of_sines(
    lower: Any,
    upper: Any,
    *,
    n_harmonics: int = 3,
    base_frequency: float = 0.2,
    amplitude_fraction: float = 0.4,
    seed: int = 0,
    centre: Any = None,
    velocity_limit: Any = None,
    acceleration_limit: Any = None,
) -> Reference:
    """Return a smooth, persistently exciting reference that stays strictly inside joint limits.

    Joint j follows ``r_j(t) = c_j + Σ_k a_jk sin(2π k f t + φ_jk)``, k = 1 … ``n_harmonics``,
    with c_j the centre of the joint range and h_j its half-range — or, when ``centre`` is given
    (e.g. the arm's home posture, away from singular configurations), c_j = centre_j and h_j
    its distance to the nearer limit. Amplitudes are random
    weights u_jk/k (u ~ U[0.5, 1], so higher harmonics are weaker) normalised so that
    ``Σ_k a_jk = amplitude_fraction · h_j``; phases are uniform in [0, 2π). Hence, by
    construction, ``|r_j(t) − c_j| ≤ amplitude_fraction · h_j < h_j`` for all t, with a margin of
    ``(1 − amplitude_fraction) · h_j`` to each limit.

    Parameters
    ----------
    lower, upper
        Joint position limits, shape (n,). An absent limit (infinite, or magnitude ≥ 1e10 as
        Pinocchio stores for continuous joints) is replaced by the other limit ∓ 2π, or the joint
        gets [−π, π] when both are absent.
    n_harmonics
        Number of sines per joint (≥ 1).
    base_frequency
        Fundamental frequency f in Hz (> 0); harmonics at k·f.
    amplitude_fraction
        Peak excursion from the centre as a fraction of the half-range, in (0, 1).
    seed
        Seed of :func:`numpy.random.default_rng` for weights and phases.
    centre
        Optional centre of the oscillation, shape (n,), strictly inside the limits.
    velocity_limit, acceleration_limit
        Optional caps per joint (inf: none). A joint whose peak speed Σ_k a_jk ω_k (or peak
        acceleration Σ_k a_jk ω_k²) would exceed its cap has all its amplitudes scaled down to
        meet it exactly, so |ṙ_j| ≤ velocity_limit_j and |r̈_j| ≤ acceleration_limit_j for all t.

    Returns
    -------
    Reference
        Named ``"sines(seed=…)"`` (other parameters appear in the name when not default).

    Raises
    ------
    TrajectoryError
        On bad limits (lower ≥ upper, NaN, shape mismatch) or parameters out of range.
    """
    k_count = _check_int(n_harmonics, "n_harmonics", minimum=1)
    f0 = _check_float(base_frequency, "base_frequency")
    if not f0 > 0.0:
        raise TrajectoryError(f"sum_of_sines: base_frequency must be > 0 Hz, got {f0:g}")
    frac = _check_float(amplitude_fraction, "amplitude_fraction")
    if not 0.0 < frac < 1.0:
        raise TrajectoryError(f"sum_of_sines: amplitude_fraction must be in (0, 1), got {frac:g}")
    seed = _check_int(seed, "seed", minimum=0)
    centre_mid, half = _joint_ranges(lower, upper)
    centred = centre is not None
    if centred:
        c = _as_vector(centre, "centre", centre_mid.size)
        lo, hi = centre_mid - half, centre_mid + half
        if not (np.all(np.isfinite(c)) and np.all(c > lo) and np.all(c < hi)):
            raise TrajectoryError("sum_of_sines: centre must be finite and strictly inside limits")
        half = np.minimum(c - lo, hi - c)
        centre_mid = c
    centre = centre_mid
    # The float sum c + Σ a sin(.) is off by a few ulps of |c| + h; demand a margin far above it.
    tiny = np.flatnonzero((1.0 - frac) * half <= 1e-12 * (np.abs(centre) + half))
    if tiny.size:
        j = int(tiny[0])
        raise TrajectoryError(f"sum_of_sines: joint {j} range is too narrow for its magnitude")
    n = centre.size
    rng = np.random.default_rng(seed)
    k = np.arange(1, k_count + 1, dtype=float)
    weights = rng.uniform(0.5, 1.0, size=(n, k_count)) / k
    weights /= weights.sum(axis=1, keepdims=True)
    phases = rng.uniform(0.0, _TWO_PI, size=(n, k_count))
    amps = frac * half[:, None] * weights
    omegas = _TWO_PI * f0 * k
    amps = _cap_amplitudes(amps, omegas, velocity_limit, acceleration_limit)
    freqs = ", ".join(f"{f0 * kk:g}" for kk in k)
    signals = [
        _SumOfSines(
            f"sines[{j}]",
            f"{centre[j]:.6g} + sum of {k_count} sines at {freqs} Hz, peak {frac:g}·{half[j]:.6g}",
            centre[j],
            amps[j],
            omegas,
            phases[j],
        )
        for j in range(n)
    ]
    extras = []
    if k_count != 3:
        extras.append(f"harmonics={k_count}")
    if f0 != 0.2:
        extras.append(f"frequency={f0:g}")
    if frac != 0.4:
        extras.append(f"fraction={frac:g}")
    name = f"sines({','.join([*extras, f'seed={seed}'])})"
    return Reference(
        signals,
        name=name,
        description=(
            f"sum of {k_count} sines per joint at {freqs} Hz around "
            f"{'the given centre' if centred else 'the centre of the joint range'}, "
            f"peak ≤ {frac:g} of the distance to the nearer limit (seed {seed})"
        ),
    )


def _cap_amplitudes(amps, omegas, velocity_limit, acceleration_limit) -> np.ndarray:
    """Scale each joint's sine amplitudes so Σ a ω ≤ v_max and Σ a ω² ≤ a_max (caps ≤ 0 or
    non-finite mean none)."""
    amps = np.array(amps, dtype=float)
    n = amps.shape[0]
    for cap, power in ((velocity_limit, 1), (acceleration_limit, 2)):
        if cap is None:
            continue
        c = _as_vector(cap, "reference cap", n)
        peak = amps @ (omegas**power)
        ok = np.isfinite(c) & (c > 0) & (peak > c)
        amps[ok] *= (c[ok] / peak[ok])[:, None]
    return amps


def quintic_duration(
    q0: Any, q1: Any, T: float, velocity_limit: Any = None, acceleration_limit: Any = None
) -> float:
    """The smallest duration ≥ T for which the quintic q0 → q1 keeps every joint within its
    caps: peak speed (15/8)|Δ|/T, peak acceleration (10/√3)|Δ|/T²."""
    d = np.abs(_as_vector(q1, "quintic q1") - _as_vector(q0, "quintic q0"))
    out = float(T)
    if velocity_limit is not None:
        v = _as_vector(velocity_limit, "reference cap", d.size)
        ok = np.isfinite(v) & (v > 0)
        if ok.any():
            out = max(out, float(np.max(1.875 * d[ok] / v[ok])))
    if acceleration_limit is not None:
        a = _as_vector(acceleration_limit, "reference cap", d.size)
        ok = np.isfinite(a) & (a > 0)
        if ok.any():
            out = max(out, float(np.max(np.sqrt(10.0 / math.sqrt(3.0) * d[ok] / a[ok]))))
    return out


def quintic(q0: Any, q1: Any, T: float) -> Reference:
    """Return a rest-to-rest quintic move from ``q0`` to ``q1`` in ``T`` seconds.

    ``r(t) = q0 + (q1 − q0) s(t/T)`` with ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`` for 0 < t < T, so r, ṙ and
    r̈ are continuous with ṙ = r̈ = 0 at both ends; ``r = q0`` for t ≤ 0 and ``r = q1`` (exactly)
    for t ≥ T.

    Parameters
    ----------
    q0, q1
        Start and end positions, shape (n,) (a scalar means one joint).
    T
        Duration in seconds, finite and > 0.

    Raises
    ------
    TrajectoryError
        On shape mismatch, non-finite positions or a bad ``T``.
    """
    a = _as_vector(q0, "quintic q0")
    b = _as_vector(q1, "quintic q1", a.size)
    duration = _check_float(T, "T")
    if not (math.isfinite(duration) and duration > 0.0):
        raise TrajectoryError(f"quintic: T must be a finite duration > 0 s, got {duration:g}")
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise TrajectoryError("quintic: q0 and q1 must be finite")
    signals = [
        _Quintic(
            f"quintic[{j}]",
            f"quintic {a[j]:.6g} → {b[j]:.6g} in {duration:g} s",
            a[j],
            b[j],
            duration,
        )
        for j in range(a.size)
    ]
    return Reference(
        signals,
        name=f"quintic(T={duration:g})",
        description=f"rest-to-rest quintic from q0 to q1 in {duration:g} s, then hold q1",
    )


def constant(q0: Any) -> Reference:
    """Return the regulation reference r(t) = q0, ṙ = r̈ = 0.

    Raises
    ------
    TrajectoryError
        If ``q0`` is not a finite 1-D array (a scalar means one joint).
    """
    a = _as_vector(q0, "constant q0")
    if not np.isfinite(a).all():
        raise TrajectoryError("constant: q0 must be finite")
    return Reference(
        [_Constant(f"constant[{j}]", f"constant {a[j]:.6g}", a[j]) for j in range(a.size)],
        name="constant",
        description="regulation to a constant position",
    )


# --------------------------------------------------------------------------------------------
# The --trajectory SPEC parser
# --------------------------------------------------------------------------------------------
_GENERIC: dict[str, tuple[str, dict[str, str]]] = {
    "sines": (
        "sum of sines strictly inside the joint limits; "
        "sines[:harmonics=3,frequency=0.2,fraction=0.4,seed=S]",
        {"harmonics": "int", "frequency": "float", "fraction": "float", "seed": "int"},
    ),
    "quintic": (
        "rest-to-rest quintic from the centre of the limits (or 0) to centre + offset·half-range "
        "(half-range π without limits); quintic[:T=2,offset=0.25]",
        {"t": "float", "offset": "float"},
    ),
    "constant": (
        "regulation to centre + offset·half-range of the limits (or 0); constant[:offset=0]",
        {"offset": "float"},
    ),
}
_LETTERS_HINT = "<thesis letters A-J, one per joint, e.g. ABC>"


def available_references() -> dict[str, str]:
    """Return ``{name: one-line description}`` of every ``--trajectory`` spec.

    The generic names take optional ``:key=value,...`` parameters; the thesis letters are used
    one per joint (e.g. ``"ABC"``).
    """
    out = {name: desc for name, (desc, _) in _GENERIC.items()}
    for c in THESIS_LETTERS:
        out[c] = f"thesis test signal {c}: {_THESIS[c].description}"
    return out


def _check_int(value: Any, what: str, *, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        if isinstance(value, float | np.floating) and float(value).is_integer():
            value = int(value)
        else:
            raise TrajectoryError(f"{what} must be an integer, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise TrajectoryError(f"{what} must be ≥ {minimum}, got {value}")
    return value


def _check_float(value: Any, what: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{what} must be a number, got {value!r}") from None
    if math.isnan(x):
        raise TrajectoryError(f"{what} must be a number, got NaN")
    return x


def _parse_params(spec: str, name: str, text: str) -> dict[str, int | float]:
    kinds = _GENERIC[name][1]
    out: dict[str, int | float] = {}
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        key, eq, raw = item.partition("=")
        key, raw = key.strip().lower(), raw.strip()
        if not eq or not key or not raw:
            raise TrajectoryError(
                f"trajectory {spec!r}: parameter {item!r} is not of the form key=value"
            )
        if key not in kinds:
            known = ", ".join("T" if k == "t" else k for k in kinds)
            raise TrajectoryError(
                f"trajectory {spec!r}: unknown parameter {key!r} for {name!r} (known: {known})"
            )
        if key in out:
            raise TrajectoryError(f"trajectory {spec!r}: parameter {key!r} given twice")
        is_int = kinds[key] == "int"
        try:
            value: int | float = int(raw) if is_int else float(raw)
        except ValueError:
            kind = "an integer" if is_int else "a number"
            raise TrajectoryError(
                f"trajectory {spec!r}: parameter {key!r} must be {kind}, got {raw!r}"
            ) from None
        if kinds[key] == "float" and not math.isfinite(value):
            raise TrajectoryError(f"trajectory {spec!r}: parameter {key!r} must be finite")
        out[key] = value
    return out


def make_reference(
    spec: str,
    n: int,
    *,
    lower: Any = None,
    upper: Any = None,
    seed: int = 0,
    centre: Any = None,
    velocity_limit: Any = None,
    acceleration_limit: Any = None,
) -> Reference:
    """Build the reference named by a ``--trajectory SPEC`` for an ``n``-joint arm.

    Parameters
    ----------
    spec
        Either thesis letters, one per joint (``"ABC"``, ``"gh"``; see :func:`thesis_reference`),
        or a generic name with optional parameters ``name:key=value,...``:

        - ``"sines[:harmonics=3,frequency=0.2,fraction=0.4,seed=S]"``: :func:`sum_of_sines`
          inside ``lower``/``upper`` (``seed`` defaults to the keyword argument);
        - ``"quintic[:T=2,offset=0.25]"``: :func:`quintic` from q0 = centre of the limits to
          q1 = q0 + offset · half-range in T seconds (without limits: q0 = 0, half-range π, so
          q1 = π/4 by default); ``|offset| < 1`` keeps q1 strictly inside;
        - ``"constant[:offset=0]"``: :func:`constant` at centre + offset · half-range.

        Names and keys are case-insensitive.
    n
        Number of joints of the arm.
    lower, upper
        Joint position limits, shape (n,), or None for none (see :func:`sum_of_sines` for absent
        or infinite limits). Thesis signals ignore them.
    seed
        Default seed of ``sines``.
    centre
        Optional centre (e.g. the arm's home posture ``Robot.q_home``, strictly inside the limits)
        for the generic references: the sines oscillate around it, and quintic/constant start
        from it, with half-ranges measured to the nearer limit. Default: the centre of the range.
    velocity_limit, acceleration_limit
        Optional per-joint caps on |ṙ| and |r̈| for the generic references (e.g. a fraction of
        the URDF velocity limit, and the acceleration the effort limits allow): ``sines`` scales
        a joint's amplitudes down, ``quintic`` lengthens T, to stay within them.

    Raises
    ------
    TrajectoryError
        Malformed spec, wrong number of thesis letters for ``n``, bad parameter, bad limits.
    UnknownNameError
        Unknown generic name, or a letter outside A–J.
    """
    if not isinstance(spec, str):
        raise TrajectoryError(f"trajectory spec must be a string, got {type(spec).__name__}")
    n = _check_int(n, "number of joints n", minimum=1)
    text = spec.strip()
    if not text:
        raise TrajectoryError("empty trajectory spec (try 'sines' or thesis letters like 'ABC')")
    name, colon, params = text.partition(":")
    name = name.strip()
    key = name.lower()
    if key in _GENERIC:
        values = _parse_params(spec, key, params)
        if lower is None and upper is None:
            lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
        elif lower is None or upper is None:
            raise TrajectoryError(f"trajectory {spec!r}: give both lower and upper limits or none")
        else:
            lo = _as_vector(lower, "lower limits", n)
            hi = _as_vector(upper, "upper limits", n)
        if key == "sines":
            return sum_of_sines(
                lo,
                hi,
                n_harmonics=int(values.get("harmonics", 3)),
                base_frequency=float(values.get("frequency", 0.2)),
                amplitude_fraction=float(values.get("fraction", 0.4)),
                seed=int(values.get("seed", seed)),
                centre=centre,
                velocity_limit=velocity_limit,
                acceleration_limit=acceleration_limit,
            )
        mid, half = _joint_ranges(lo, hi)
        if centre is not None:
            c = _as_vector(centre, "centre", n)
            if not (np.all(np.isfinite(c)) and np.all(np.abs(c - mid) < half)):
                raise TrajectoryError(f"trajectory {spec!r}: centre must be strictly inside limits")
            half = np.minimum(c - (mid - half), (mid + half) - c)
            mid = c
        centre = mid
        offset = float(values.get("offset", 0.25 if key == "quintic" else 0.0))
        if not abs(offset) < 1.0:
            raise TrajectoryError(
                f"trajectory {spec!r}: offset must be in (−1, 1) to stay inside the limits, "
                f"got {offset:g}"
            )
        target = centre + offset * half
        if key == "quintic":
            T = quintic_duration(
                centre, target, float(values.get("t", 2.0)), velocity_limit, acceleration_limit
            )
            return quintic(centre, target, T)
        return constant(target)
    letters_like = name.isalpha() and (name.isupper() or set(key) <= set(THESIS_LETTERS.lower()))
    if not letters_like:
        raise UnknownNameError("trajectory", name, [*_GENERIC, _LETTERS_HINT])
    if colon:
        raise TrajectoryError(f"trajectory {spec!r}: thesis letters take no parameters")
    for letter in name:
        if letter.upper() not in THESIS_LETTERS:
            raise UnknownNameError("thesis signal", letter, list(THESIS_LETTERS))
    if len(name) != n:
        raise TrajectoryError(
            f"trajectory {spec!r}: {len(name)} thesis letter(s) for a {n}-joint arm; give exactly "
            f"one letter per joint"
        )
    return thesis_reference(name)
