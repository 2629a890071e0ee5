"""SimulationResult: the recorded signals of one run, by name, with save/load and a DataFrame.

Like python-control's ``TimeResponseData`` (``success``, ``message``), the outcome of the run is
a typed field: ``result.divergence`` is ``None`` for a run that finished, else a
:class:`Divergence` (time and cause), and ``result.diverged`` says which. The signals the
metrics and plots need (e, ė, e in percent of max. input, the observation errors x̃1, x̃2) are
properties computed from the recorded ones; ``meta`` holds provenance only (robot, law, gains,
integrator, measurement model, wall time).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from thesis_ctl.atomic import atomic_write_bytes, atomic_write_text

__all__ = ["Divergence", "SimulationResult", "atomic_write_bytes", "atomic_write_text"]

_ARRAYS = ("t", "q", "v", "a", "r", "rd", "rdd", "tau", "q_meas", "v_meas", "z", "tau_d")
_FORMAT = "thesis_ctl.SimulationResult/2"


@dataclass(frozen=True)
class Divergence:
    """Why and when a run stopped early.

    Attributes
    ----------
    t : float
        Time at which the divergence was detected, s.
    cause : str
        What went out of bounds (e.g. ``"non-finite state (entries [0])"``).
    """

    t: float
    cause: str

    def to_dict(self) -> dict[str, Any]:
        return {"t": float(self.t), "cause": self.cause}


@dataclass
class SimulationResult:
    """Signals recorded at the step boundaries of one closed-loop run.

    Attributes
    ----------
    t : (N,) times
    q, v, a : (N, n) plant position, velocity, acceleration (ABA at the recorded state)
    r, rd, rdd : (N, n) reference and its derivatives
    tau : (N, n) commanded torque
    tau_d : (N, n) disturbance torque added at the plant input
    q_meas : (N, n) what the law saw of q
    v_meas : (N, n) or None, what the law saw of q̇ (None for laws that measure q only)
    z : (N, nz) controller state
    state_labels : list of str, one per column of z
    state_slices : {block: (start, stop)}
    meta : dict — provenance: robot, controller, gains, integrator, dt, duration, θ̂(0),
        measurement model, payload change, wall time
    divergence : Divergence or None
        None if the run finished; else when and why it stopped (the signals end there).
    theta_star : (p,) array or None
        The plant's true parameters in the adaptive law's parameterization (None otherwise).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    r: np.ndarray
    rd: np.ndarray
    rdd: np.ndarray
    tau: np.ndarray
    tau_d: np.ndarray
    q_meas: np.ndarray
    v_meas: np.ndarray | None
    z: np.ndarray
    state_labels: list[str]
    state_slices: dict[str, tuple[int, int]]
    meta: dict[str, Any] = field(default_factory=dict)
    divergence: Divergence | None = None
    theta_star: np.ndarray | None = None

    # ----------------------------------------------------------------- outcome
    @property
    def diverged(self) -> bool:
        """True if the run stopped early (see :attr:`divergence`)."""
        return self.divergence is not None

    # ----------------------------------------------------------------- derived signals
    @property
    def n(self) -> int:
        return self.q.shape[1]

    @property
    def e(self) -> np.ndarray:
        """Tracking error q − r (the thesis's e = q − r convention of chapters 3.1.2–4)."""
        return self.q - self.r

    @property
    def ed(self) -> np.ndarray:
        """Velocity error q̇ − ṙ."""
        return self.v - self.rd

    @property
    def e_pct(self) -> np.ndarray:
        """Tracking error as percent of max. input, 100 e_i(t) / max_t |r_i(t)| (chapter 5's
        tables); NaN for a joint whose reference is identically 0."""
        return self.percent_of_max_input(self.e)

    @property
    def x1_tilde(self) -> np.ndarray | None:
        """Position observation error x̃1 = x̂1 − q of an observer law (None for other laws)."""
        return self.state("x1_hat") - self.q if self.has_state("x1_hat") else None

    @property
    def x2_tilde(self) -> np.ndarray | None:
        """Velocity observation error x̃2 = x̂2 − q̇ of an observer law (None for other laws)."""
        return self.state("x2_hat") - self.v if self.has_state("x2_hat") else None

    @property
    def x1_tilde_pct(self) -> np.ndarray | None:
        """x̃1 as percent of max. input (the denominator of :attr:`e_pct`)."""
        x1t = self.x1_tilde
        return None if x1t is None else self.percent_of_max_input(x1t)

    def percent_of_max_input(self, x: np.ndarray) -> np.ndarray:
        """100 x_i(t) / max_t |r_i(t)| over the whole run; NaN where max_t |r_i| = 0."""
        den = np.abs(self.r).max(axis=0, initial=0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0, 100.0 * x / np.where(den > 0, den, 1.0), np.nan)

    def state(self, block: str) -> np.ndarray:
        """A block of the controller state, e.g. ``"theta_hat"``, ``"x1_hat"``: (N, size)."""
        if block not in self.state_slices:
            raise KeyError(f"no state block {block!r}; have {sorted(self.state_slices)}")
        a, b = self.state_slices[block]
        return self.z[:, a:b]

    def has_state(self, block: str) -> bool:
        return block in self.state_slices

    # ----------------------------------------------------------------- tables
    def to_dataframe(self) -> Any:
        """A pandas DataFrame indexed by t: q_i, v_i, a_i, r_i, rd_i, rdd_i, tau_i, e_i, ed_i,
        measured signals and every controller state column by label."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {}
        for name in ("q", "v", "a", "r", "rd", "rdd", "tau", "tau_d", "e", "ed", "q_meas"):
            arr = getattr(self, name)
            for i in range(self.n):
                cols[f"{name}_{i + 1}"] = arr[:, i]
        if self.v_meas is not None:
            for i in range(self.n):
                cols[f"v_meas_{i + 1}"] = self.v_meas[:, i]
        for j, lab in enumerate(self.state_labels):
            cols[lab] = self.z[:, j]
        return pd.DataFrame(cols, index=pd.Index(self.t, name="t"))

    # ----------------------------------------------------------------- animation (viz extra)
    def animate(self, path: str | os.PathLike, **kwargs: Any) -> Path:
        """Write a self-contained HTML animation of this run (the arm following ``q(t)``, the
        reference as a ghost): :func:`thesis_ctl.viz.animate` (needs the ``viz`` extra)."""
        from thesis_ctl.viz import animate

        return animate(self, path, **kwargs)

    # ----------------------------------------------------------------- persistence
    def save(self, path: str | os.PathLike) -> Path:
        """Write ``path`` (``.npz``: arrays and JSON metadata), atomically (temp + rename)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        arrays = {k: getattr(self, k) for k in _ARRAYS if getattr(self, k) is not None}
        header = {
            "state_labels": self.state_labels,
            "state_slices": {k: list(v) for k, v in self.state_slices.items()},
            "meta": _jsonable(self.meta),
            "divergence": None if self.divergence is None else self.divergence.to_dict(),
            "format": _FORMAT,
        }
        if self.theta_star is not None:
            arrays["theta_star"] = np.asarray(self.theta_star, dtype=float)
        import io

        buf = io.BytesIO()
        np.savez_compressed(
            buf, __header__=np.frombuffer(json.dumps(header).encode(), np.uint8), **arrays
        )
        atomic_write_bytes(path, buf.getvalue())
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationResult:
        """Read a file written by :meth:`save` (also the format-1 files of earlier versions,
        which kept the divergence and θ* in ``meta``)."""
        with np.load(Path(path), allow_pickle=False) as f:
            header = json.loads(bytes(f["__header__"]).decode())
            arrays: dict[str, Any] = {k: (f[k] if k in f.files else None) for k in _ARRAYS}
            theta_star = f["theta_star"] if "theta_star" in f.files else None
        meta = dict(header["meta"])
        div = header.get("divergence")
        if header.get("format") == "thesis_ctl.SimulationResult/1":
            meta.pop("diverged", None)
            div = meta.pop("divergence", None)
            star = meta.pop("theta_star", None)
            theta_star = None if star is None else np.asarray(star, dtype=float)
        return cls(
            **arrays,
            state_labels=list(header["state_labels"]),
            state_slices={k: (int(v[0]), int(v[1])) for k, v in header["state_slices"].items()},
            meta=meta,
            divergence=None if div is None else Divergence(float(div["t"]), str(div["cause"])),
            theta_star=theta_star,
        )


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else str(float(x))
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (str, int, bool)) or x is None:
        return x
    return str(x)
