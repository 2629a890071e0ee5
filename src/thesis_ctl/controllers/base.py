"""The Controller contract every control law implements.

A law is a class built from the **controller's** :class:`~thesis_ctl.robot.Robot` (its
estimated or nominal model; the constructor keeps its own copy, so it can never share data with
the plant) and its gains, which are validated on construction. It declares

* ``measures``: what it may see — ``("q",)``, ``("q", "v")`` or ``("q", "v", "a")``; the
  simulator hands a q-only law ``meas.v = None``, so it cannot see the true velocity;
* its continuous state z (θ̂, observer states x̂1/x̂2, virtual-reference integrals) as named
  blocks, ``state_blocks() -> {name: size}``, with :meth:`initial_state`; the simulator
  integrates ``[q, v, z]`` with one integrator, nothing evolves on the object;
* one pure evaluation ``calc(t, z, meas, ref) -> (tau, zdot)``.

A law that measures q̈ (acceleration feedback, eq. 3.5) must be affine in it, with
``dtau_da(t, z, meas, ref)`` = ∂τ/∂q̈; the simulator then solves the algebraic loop exactly.

Friction feedforward (not in the thesis, whose arms have none; docs/plant.md, errata G1). When
the controller's model has URDF joint friction (``<dynamics damping friction>``: B̂, F̂_c) and
the law does not estimate it (a ``+friction`` parameterization), the law's torque gets the
model's friction at the reference velocity,

    τ = τ_law + B̂ ṙ + F̂_c sgn(ṙ),

the friction term of the model's inverse dynamics M̂ r̈ + Ĉ ṙ + ĝ + B̂ ṙ + F̂_c sgn(ṙ) that a
model-based law would otherwise leave out. It is taken at ṙ, not at the measured q̇: it needs no
velocity measurement (the observer laws measure q only) and adds no feedback; the residual
B(q̇ − ṙ) is dissipative. ``friction_compensation="off"`` removes it, ``"on"`` requires a model
with friction, ``"auto"`` (default) applies it when the model has friction and the law does not
estimate it.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from thesis_ctl.errors import ConfigError, GainError
from thesis_ctl.robot import Robot

__all__ = [
    "FRICTION_COMPENSATION",
    "Controller",
    "Gain",
    "Measurement",
    "Reference3",
    "sgn",
]

#: (r, ṙ, r̈) at one time, each shape (n,)
Reference3 = tuple[np.ndarray, np.ndarray, np.ndarray]


class Measurement:
    """What a law sees at one instant.

    Attributes
    ----------
    q : numpy.ndarray
        Measured joint positions (possibly quantised).
    v : numpy.ndarray or None
        Measured velocities (possibly noisy); ``None`` for a law that measures q only.
    a : numpy.ndarray or None
        Measured accelerations; ``None`` unless the law measures them.
    """

    __slots__ = ("a", "q", "v")

    def __init__(self, q: np.ndarray, v: np.ndarray | None = None, a: np.ndarray | None = None):
        self.q = q
        self.v = v
        self.a = a


def sgn(x: np.ndarray, width: float = 0.0) -> np.ndarray:
    """Elementwise signum, or the saturation sat(x/width) when a boundary layer ``width`` > 0."""
    if width > 0.0:
        return np.clip(x / width, -1.0, 1.0)
    return np.sign(x)


#: the values of the ``friction_compensation`` option
FRICTION_COMPENSATION = ("auto", "on", "off")


class FrictionFeedforward:
    """τ_law + B̂ ṙ + F̂_c sgn(ṙ): a law's ``calc`` with the model's friction at ṙ added.

    Installed as the instance's ``calc`` by :class:`Controller` (picklable: it calls the law's
    class method on the law, not a bound method).
    """

    __slots__ = ("_calc", "b", "fc", "law")

    def __init__(self, law: Controller, b: np.ndarray, fc: np.ndarray):
        self.law = law
        self._calc = type(law).calc
        self.b = b
        self.fc = fc

    def __call__(self, t, z, meas, ref):
        tau, zdot = self._calc(self.law, t, z, meas, ref)
        rd = ref[1]
        return tau + self.b * rd + self.fc * np.sign(rd), zdot


@dataclass(frozen=True)
class Gain:
    """Specification of one gain.

    Attributes
    ----------
    kind
        ``"scalar"`` (a number, stored as a float); ``"diag"`` (an n×n diagonal matrix, given
        as a scalar, n numbers or a diagonal matrix, **stored as its diagonal**, shape (n,));
        ``"param"`` (a p×p diagonal over the law's parameter vector, given as a scalar, p
        numbers or a diagonal matrix, stored as its diagonal, shape (p,)); ``"matrix"`` (n×n
        symmetric, also given in the ``diag`` forms, stored as an n×n matrix). Stored arrays
        are read-only; a diagonal gain K acts on a vector x as ``K * x``.
    sign
        ``"positive"`` (> 0, or positive definite), ``"nonnegative"`` or ``"any"``.
    doc
        One line: what it is, with the thesis symbol.
    """

    kind: str
    sign: str = "positive"
    doc: str = ""


class Controller(ABC):
    """Base class of all control laws.

    Subclasses set the class attributes and implement :meth:`calc` (and, for laws with
    state, :meth:`state_blocks` and :meth:`initial_state`).

    Parameters
    ----------
    robot
        The controller's model (estimated/nominal). A private copy is kept.
    friction_compensation
        ``"auto"`` (default), ``"on"`` or ``"off"``: the model's joint friction at ṙ added to
        τ (see the module docstring); :attr:`friction_feedforward` is the installed term or
        None.
    **gains
        Gains by name; missing ones take :meth:`default_gains`.
    """

    #: registry id, e.g. ``"berghuis"``
    id: ClassVar[str] = ""
    #: one-line description
    title: ClassVar[str] = ""
    #: thesis equation numbers, e.g. ``"3.3–3.4"``
    equations: ClassVar[str] = ""
    #: what the law measures
    measures: ClassVar[tuple[str, ...]] = ("q", "v")
    #: whether the right-hand side is smooth (no sgn): only then may solve_ivp integrate it
    smooth: ClassVar[bool] = True
    #: whether the law adapts a parameter estimate θ̂ (a state block named "theta_hat")
    adaptive: ClassVar[bool] = False
    #: proposed by the thesis (True) or a baseline/reference (False)
    proposed: ClassVar[bool] = False
    #: the fixed step (s) the CLI uses when none is given: laws whose printed settings need a
    #: finer step than 1 ms say so here (e.g. the sliding-observer adaptive laws, errata C14)
    recommended_dt: ClassVar[float] = 1e-3
    #: gain specifications
    gain_specs: ClassVar[Mapping[str, Gain]] = {}

    def __init__(self, robot: Robot, *, friction_compensation: str = "auto", **gains: Any):
        if not isinstance(robot, Robot):
            raise TypeError(f"{self.id}: expected a thesis_ctl Robot, got {type(robot).__name__}")
        self.robot = robot.copy()
        self.n = robot.n
        unknown = sorted(set(gains) - set(self.gain_specs))
        if unknown:
            import difflib

            hints = []
            for u in unknown:
                close = difflib.get_close_matches(u, list(self.gain_specs), n=1)
                if close:
                    hints.append(f"did you mean {close[0]!r} for {u!r}?")
            hint = f" ({' '.join(hints)})" if hints else ""
            raise GainError(
                self.id,
                ", ".join(unknown),
                f"unknown gain{hint}; known: {', '.join(self.gain_specs)}",
            )
        merged = {**self.default_gains(self.robot), **gains}
        missing = [k for k in self.gain_specs if k not in merged]
        if missing:
            raise GainError(self.id, ", ".join(missing), "no value given and no default")
        self.gains: dict[str, Any] = {}
        self._setup_parameterization(merged)
        for name, spec in self.gain_specs.items():
            self.gains[name] = self._check_gain(name, spec, merged[name])
        self.setup()
        self.friction_feedforward: FrictionFeedforward | None = None
        self._install_friction_feedforward(friction_compensation)

    def _install_friction_feedforward(self, mode: str) -> None:
        law = self.id or type(self).__name__
        if mode not in FRICTION_COMPENSATION:
            raise ConfigError(
                f"{law}: friction_compensation must be one of {', '.join(FRICTION_COMPENSATION)}"
                f", got {mode!r}"
            )
        b, fc = self.robot.damping, self.robot.friction
        has = bool(np.any(b != 0.0) or np.any(fc != 0.0))
        from thesis_ctl.parameters import FrictionParameterization

        estimates = isinstance(getattr(self, "param", None), FrictionParameterization)
        if mode == "on" and not has:
            raise ConfigError(
                f"{law}: friction_compensation='on' but the model {self.robot.name!r} has no "
                "joint damping or friction (URDF <dynamics>)"
            )
        if mode == "on" and estimates:
            raise ConfigError(
                f"{law}: friction_compensation='on' with a +friction parameterization: the law "
                "already estimates the friction; use 'auto' or 'off'"
            )
        if mode == "off" or not has or estimates:
            return
        self.friction_feedforward = FrictionFeedforward(self, _frozen(b), _frozen(fc))
        self.calc = self.friction_feedforward  # type: ignore[method-assign]

    # -------------------------------------------------------------- to override
    #: the law whose printed gains this one uses (a variant may share its parent's); None: id
    gains_id: ClassVar[str | None] = None

    @classmethod
    def default_gains(cls, robot: Robot) -> dict[str, Any]:
        """Default gains for ``robot``: the thesis's printed gains on its own arm (looked up in
        :data:`thesis_ctl.controllers.defaults.PRINTED_GAINS`), else :meth:`generic_gains`."""
        from thesis_ctl.controllers.defaults import printed_gains

        printed = printed_gains(cls.gains_id or cls.id, robot.thesis_arm)
        return printed if printed else cls.generic_gains(robot)

    @classmethod
    def generic_gains(cls, robot: Robot) -> dict[str, Any]:
        """Gains for an arm the thesis prints none for (scaled to the arm where it matters)."""
        return {}

    def _setup_parameterization(self, gains: dict[str, Any]) -> None:
        """Hook for adaptive laws: fix the parameterization before "param" gains are checked."""
        self.p = 0

    @property
    def is_smooth(self) -> bool:
        """Whether this instance's right-hand side is smooth (then ``solve_ivp`` may integrate
        it): the class's :attr:`smooth`, or a sgn law whose ``boundary_layer`` gain (sat instead
        of sgn) is set > 0. A law with another way to be smooth overrides this."""
        if self.smooth:
            return True
        return "boundary_layer" in self.gain_specs and float(self.gains["boundary_layer"]) > 0.0

    def setup(self) -> None:  # noqa: B027 - an optional hook
        """Precompute whatever the law needs after gains are validated."""

    def state_blocks(self) -> dict[str, int]:
        """Named blocks of the continuous state z, in order: {name: size}."""
        return {}

    def initial_state(
        self,
        q0: np.ndarray,
        v0: np.ndarray,
        ref0: Reference3,
        theta_hat0: np.ndarray | None = None,
    ) -> np.ndarray:
        """z(0). Adaptive laws put ``theta_hat0`` in their θ̂ block; observers start at the
        measured position (x̂1(0) = q(0), as the thesis assumes) unless documented otherwise."""
        return np.zeros(self.nz)

    @abstractmethod
    def calc(
        self, t: float, z: np.ndarray, meas: Measurement, ref: Reference3
    ) -> tuple[np.ndarray, np.ndarray]:
        """Torque and state derivative: ``(tau (n,), zdot (nz,))``. Pure: no state on self."""

    def dtau_da(self, t: float, z: np.ndarray, meas: Measurement, ref: Reference3) -> np.ndarray:
        """∂τ/∂q̈ (n×n) for laws that measure q̈ (τ must be affine in q̈)."""
        raise NotImplementedError(f"{self.id} does not measure acceleration")

    def theta_star(self, plant: Robot) -> np.ndarray:
        """The true parameter vector of ``plant`` in this law's parameterization."""
        raise NotImplementedError(f"{self.id} has no parameter estimate")

    # -------------------------------------------------------------- Lyapunov analysis
    #: the Lyapunov functions the law states, by name (an equation number, or a name the law's
    #: docstring explains); the first is the default ``form``. Empty: it states none.
    lyapunov_forms: ClassVar[tuple[str, ...]] = ()

    def lyapunov(
        self,
        plant: Robot,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        z: np.ndarray,
        ref: Reference3,
        *,
        a: np.ndarray | None = None,
        form: str | None = None,
    ) -> float:
        """The thesis's Lyapunov function V of this closed loop at one instant.

        All three analysis helpers — :meth:`lyapunov`, :meth:`lyapunov_rate` and a law's
        ``lyapunov_bound`` (an upper bound on V̇, where only a bound is derived) — take the same
        arguments and return one float. They are for tests and analysis; the law never calls
        them.

        Parameters
        ----------
        plant
            The true arm: V is evaluated with its M(q) and its θ* (:meth:`theta_star`).
        t, q, v, z, ref
            Time, the plant's true q and q̇, the law's state z and the reference (r, ṙ, r̈),
            e.g. one recorded sample of a :class:`~thesis_ctl.result.SimulationResult`.
        a
            The plant's q̈ at that instant: needed only by the rate of a law that measures q̈
            (ignored otherwise).
        form
            Which of :attr:`lyapunov_forms` (default: the first).

        Raises
        ------
        NotImplementedError
            If the law states no such function; :class:`~thesis_ctl.errors.ConfigError` for a
            form it does not know or a missing ``a``.
        """
        raise NotImplementedError(f"{self.id} states no Lyapunov function")

    def lyapunov_rate(
        self,
        plant: Robot,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        z: np.ndarray,
        ref: Reference3,
        *,
        a: np.ndarray | None = None,
        form: str | None = None,
    ) -> float:
        """V̇ along the closed loop, from the formula the law's docstring derives (arguments as
        :meth:`lyapunov`); compare with finite differences of :meth:`lyapunov`."""
        raise NotImplementedError(f"{self.id} derives no closed-form V̇")

    def _lyapunov_form(self, form: str | None, allowed: tuple[str, ...] | None = None) -> str:
        """``form`` checked against ``allowed`` (default :attr:`lyapunov_forms`); None → the
        first."""
        allowed = self.lyapunov_forms if allowed is None else allowed
        if form is None:
            return allowed[0]
        if form not in allowed:
            raise ConfigError(
                f"{self.id}: unknown Lyapunov form {form!r}; known: {', '.join(allowed)}"
            )
        return form

    # -------------------------------------------------------------- state layout
    @property
    def nz(self) -> int:
        """Size of z."""
        return sum(self.state_blocks().values())

    def state_slices(self) -> dict[str, slice]:
        """{block name: slice into z}."""
        out, k = {}, 0
        for name, size in self.state_blocks().items():
            out[name] = slice(k, k + size)
            k += size
        return out

    @property
    def state_labels(self) -> list[str]:
        """One label per entry of z, e.g. ``"theta_hat[3]"`` or ``"x1_hat[0]"``."""
        labels = []
        names = getattr(self, "parameter_names", None)
        for block, size in self.state_blocks().items():
            if block == "theta_hat" and names is not None and len(names) == size:
                labels += [f"theta_hat[{nm}]" for nm in names]
            else:
                labels += [f"{block}[{i}]" for i in range(size)]
        return labels

    # -------------------------------------------------------------- description
    @classmethod
    def describe(cls) -> dict[str, Any]:
        """id, title, equations, measures, smooth, adaptive, proposed, recommended_dt,
        lyapunov_forms, gains (with docs)."""
        return {
            "id": cls.id,
            "title": cls.title,
            "equations": cls.equations,
            "measures": ",".join(cls.measures),
            "smooth": cls.smooth,
            "adaptive": cls.adaptive,
            "proposed": cls.proposed,
            "recommended_dt": cls.recommended_dt,
            "lyapunov_forms": list(cls.lyapunov_forms),
            "gains": {k: g.doc for k, g in cls.gain_specs.items()},
        }

    def __repr__(self) -> str:
        return f"{type(self).__name__}(robot={self.robot.name!r})"

    # -------------------------------------------------------------- gain validation
    def _check_gain(self, name: str, spec: Gain, value: Any) -> Any:
        law = self.id or type(self).__name__
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise GainError(law, name, f"not a number or array: {value!r}") from None
        if not np.all(np.isfinite(arr)):
            raise GainError(law, name, f"must be finite, got {value!r}")
        if spec.kind == "scalar":
            if arr.ndim != 0:
                raise GainError(law, name, f"must be a scalar, got shape {arr.shape}")
            x = float(arr)
            _check_sign(law, name, spec.sign, np.array([x]))
            return x
        size = self.p if spec.kind == "param" else self.n
        if arr.ndim == 0:
            arr = np.full(size, float(arr))
        if arr.ndim == 1:
            if arr.shape != (size,):
                raise GainError(law, name, f"needs {size} diagonal entries, got {arr.shape[0]}")
            _check_sign(law, name, spec.sign, arr)
            return _frozen(np.diag(arr) if spec.kind == "matrix" else arr.copy())
        if arr.shape != (size, size):
            raise GainError(law, name, f"must be {size}×{size}, got shape {arr.shape}")
        if spec.kind in ("diag", "param"):
            if np.any(arr != np.diag(np.diag(arr))):
                raise GainError(law, name, "must be diagonal")
            diagonal = np.diag(arr).copy()
            _check_sign(law, name, spec.sign, diagonal)
            return _frozen(diagonal)
        if not np.allclose(arr, arr.T, rtol=0, atol=1e-12 * max(1.0, np.abs(arr).max())):
            raise GainError(law, name, "must be symmetric")
        _check_sign(law, name, spec.sign, np.linalg.eigvalsh(arr), matrix=True)
        return _frozen(arr.copy())


def _frozen(arr: np.ndarray) -> np.ndarray:
    """``arr`` made read-only: a law's stored gains cannot be changed behind its back."""
    arr.flags.writeable = False
    return arr


def _check_sign(law: str, name: str, sign: str, values: np.ndarray, matrix: bool = False) -> None:
    what = "positive definite" if matrix or values.size > 1 else "positive"
    if sign == "positive" and not np.all(values > 0):
        raise GainError(
            law,
            name,
            f"must be {what} (the stability analysis needs K = Kᵀ > 0); got "
            f"{'eigenvalues' if matrix else 'values'} {np.array2string(values, precision=4)}",
        )
    if sign == "nonnegative" and not np.all(values >= 0):
        raise GainError(law, name, f"must be >= 0, got {np.array2string(values, precision=4)}")


def norm(x: np.ndarray) -> float:
    """Euclidean norm of a vector (fast path for the hot loop)."""
    return math.sqrt(float(x @ x))
