"""What a controller may see: measurement models (noise, quantisation), seeded and deterministic.

Noise is generated once per run on the integration grid (one sample per step, held over the
step: zero-order hold), from ``numpy.random.default_rng(seed)``, so the same seed gives
bit-identical measurements and every RK4 stage of a step sees the same noise sample.

* white velocity noise: i.i.d. N(0, σ²) per step;
* band-limited velocity noise: white noise through a 2nd-order Butterworth low-pass of cut-off
  ``velocity_noise_bandwidth`` Hz (``scipy.signal``), scaled so its stationary standard
  deviation is σ;
* encoder quantisation of q: ``q_meas = res · round(q / res)``;
* white acceleration noise N(0, σ_a²) for laws that measure q̈.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from thesis_ctl.controllers.base import Measurement
from thesis_ctl.errors import ConfigError

__all__ = ["MeasurementModel", "Sensor"]


class MeasurementConfigError(ConfigError):
    """A measurement model parameter is invalid."""


@dataclass(frozen=True)
class MeasurementModel:
    """Sensor imperfections applied to the plant state before the law sees it.

    Parameters
    ----------
    velocity_noise
        Standard deviation σ of the velocity noise, rad/s (0: exact velocity).
    velocity_noise_bandwidth
        Cut-off in Hz for band-limited noise; ``None`` for white noise.
    encoder_resolution
        Quantisation step of q in rad (``None``: exact positions).
    acceleration_noise
        Standard deviation of the acceleration noise, rad/s².
    seed
        Seed of the noise generator.
    """

    velocity_noise: float = 0.0
    velocity_noise_bandwidth: float | None = None
    encoder_resolution: float | None = None
    acceleration_noise: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("velocity_noise", "acceleration_noise"):
            x = getattr(self, name)
            if not (math.isfinite(x) and x >= 0):
                raise MeasurementConfigError(f"{name} must be finite and >= 0, got {x!r}")
        if self.velocity_noise_bandwidth is not None and not (
            math.isfinite(self.velocity_noise_bandwidth) and self.velocity_noise_bandwidth > 0
        ):
            raise MeasurementConfigError(
                f"velocity_noise_bandwidth must be > 0 Hz, got {self.velocity_noise_bandwidth!r}"
            )
        if self.encoder_resolution is not None and not (
            math.isfinite(self.encoder_resolution) and self.encoder_resolution > 0
        ):
            raise MeasurementConfigError(
                f"encoder_resolution must be > 0 rad, got {self.encoder_resolution!r}"
            )

    @property
    def is_ideal(self) -> bool:
        """No noise, no quantisation."""
        return (
            self.velocity_noise == 0
            and self.encoder_resolution is None
            and self.acceleration_noise == 0
        )

    def to_dict(self) -> dict:
        return asdict(self)

    def bind(self, n: int, dt: float, n_steps: int, measures: tuple[str, ...]) -> Sensor:
        """Pre-generate the noise for a run of ``n_steps`` steps of ``dt`` on n joints."""
        return Sensor(self, n, dt, n_steps, measures)


class Sensor:
    """A measurement model bound to one run: ``sensor(k, q, v)`` → :class:`Measurement`.

    ``k`` is the index of the integration step (noise held over the step). A law that measures
    q only gets ``v = None``; acceleration, when measured, is filled in by the simulator (it
    depends on the torque) with :meth:`acceleration`.
    """

    def __init__(self, model: MeasurementModel, n: int, dt: float, n_steps: int, measures):
        self.model = model
        self.n = n
        self.dt = dt
        self.with_v = "v" in measures
        self.with_a = "a" in measures
        rng = np.random.default_rng(model.seed)
        m = n_steps + 2
        self.v_noise = None
        if self.with_v and model.velocity_noise > 0:
            white = rng.standard_normal((m, n))
            if model.velocity_noise_bandwidth is None:
                self.v_noise = model.velocity_noise * white
            else:
                self.v_noise = model.velocity_noise * _lowpass_unit(
                    white, model.velocity_noise_bandwidth, dt
                )
        self.a_noise = None
        if self.with_a and model.acceleration_noise > 0:
            self.a_noise = model.acceleration_noise * rng.standard_normal((m, n))
        self.res = model.encoder_resolution

    @property
    def exact_q(self) -> bool:
        """Whether the measured q is the true q at every step (no quantisation)."""
        return self.res is None

    @property
    def exact_v(self) -> bool:
        """Whether the measured q̇ is the true q̇ at every step (no velocity noise)."""
        return self.v_noise is None

    def __call__(self, k: int, q: np.ndarray, v: np.ndarray) -> Measurement:
        qm = q if self.res is None else self.res * np.round(q / self.res)
        vm = None
        if self.with_v:
            vm = v if self.v_noise is None else v + self.v_noise[min(k, len(self.v_noise) - 1)]
        return Measurement(qm, vm, None)

    def acceleration_noise(self, k: int) -> np.ndarray | None:
        """The acceleration-noise sample of step k (None when there is none)."""
        if self.a_noise is None:
            return None
        return self.a_noise[min(k, len(self.a_noise) - 1)]


def _lowpass_unit(white: np.ndarray, bandwidth: float, dt: float) -> np.ndarray:
    """Filter white noise (unit variance) with a 2nd-order Butterworth low-pass and rescale to
    unit stationary standard deviation (from the filter's impulse response energy)."""
    from scipy import signal

    fs = 1.0 / dt
    fc = min(bandwidth, 0.45 * fs)
    b, a = signal.butter(2, fc, fs=fs)
    impulse = np.zeros(20000)
    impulse[0] = 1.0
    h = signal.lfilter(b, a, impulse)
    gain = math.sqrt(float(h @ h))
    return signal.lfilter(b, a, white, axis=0) / gain
