"""A simulated gyroscope: the body's angular rate between consecutive attitudes, with a
constant bias and white noise.

Discretisation. For attitudes ``R_0 … R_{N-1}`` (body FRD → NED) sampled every
``dt = 1 / rate_hz``, the noise-free reading at sample ``k`` is the constant body-frame
rate that turns ``R_k`` into ``R_{k+1}`` in ``dt`` (taking the shorter way round):

    ω_k = log(R_kᵀ · R_{k+1}) / dt        (a rotation vector, rad/s, body FRD)

and the last sample repeats the one before it. Integrating these rates with a zero-order
hold, ``R_{k+1} = R_k · exp(ω_k dt)``, gives back the attitudes exactly (to rounding);
for a smooth motion ``ω_k`` is the true rate at the middle of the interval, to O(dt²).
A rotation by more than 180° between two samples is read the short way, as a real
gyroscope sampled that slowly would alias it. The reading is ``ω_k + bias + noise``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError

__all__ = ["Gyroscope", "body_rates", "integrate_rates"]


def body_rates(attitude: Rotation, rate_hz: float) -> np.ndarray:
    """Noise-free body-frame rates (N×3, rad/s) of an attitude sequence (see the module notes).

    Examples
    --------
    A turn about down of 90° per second, sampled at 10 Hz:

    >>> turn = Rotation.from_euler("z", np.arange(5)[:, None] * 9.0, degrees=True)
    >>> np.degrees(body_rates(turn, 10.0)).round(9)[:, 2].tolist()
    [90.0, 90.0, 90.0, 90.0, 90.0]
    """
    if not (rate_hz > 0 and np.isfinite(rate_hz)):
        raise InputError(f"rate_hz must be a positive number; got {rate_hz!r}")
    if attitude.single or len(attitude) < 2:
        return np.zeros((1 if attitude.single else len(attitude), 3))
    steps = (attitude[:-1].inv() * attitude[1:]).as_rotvec() * rate_hz
    return np.vstack([steps, steps[-1:]])


def integrate_rates(start: Rotation, rates: np.ndarray, rate_hz: float) -> Rotation:
    """Attitudes from ``start`` by the zero-order hold ``R_{k+1} = R_k · exp(ω_k / rate_hz)``
    (the inverse of :func:`body_rates`, the last rate unused).

    Examples
    --------
    >>> turn = Rotation.from_euler("z", np.arange(5)[:, None] * 9.0, degrees=True)
    >>> again = integrate_rates(turn[0], body_rates(turn, 10.0), 10.0)
    >>> float(np.degrees((again.inv() * turn).magnitude()).max()) < 1e-12
    True
    """
    steps = Rotation.from_rotvec(np.asarray(rates, dtype=float)[:-1] / rate_hz)
    attitude = [start]
    for step in steps:
        attitude.append(attitude[-1] * step)
    return Rotation.concatenate(attitude)


@dataclasses.dataclass(frozen=True)
class Gyroscope:
    """A 3-axis gyroscope in the body frame (FRD), reading rad/s.

    Parameters
    ----------
    bias : 3 floats, default zeros
        Constant offset in rad/s (a MEMS gyroscope's zero-rate output).
    noise : float, default 0.0
        Standard deviation of the white noise of each reading, per axis, in rad/s (the
        noise density times the square root of the bandwidth).
    """

    bias: Sequence[float] = (0.0, 0.0, 0.0)
    noise: float = 0.0

    def read(self, attitude: Rotation, rate_hz: float, rng: np.random.Generator) -> np.ndarray:
        """Readings (N×3, rad/s) of the motion through ``attitude`` sampled at ``rate_hz``."""
        bias = np.asarray(self.bias, dtype=float).reshape(-1)
        if bias.shape != (3,) or not np.isfinite(bias).all():
            raise InputError(f"bias must be three finite numbers in rad/s; got {self.bias!r}")
        if not (self.noise >= 0 and np.isfinite(self.noise)):
            raise InputError(f"noise must be a non-negative number in rad/s; got {self.noise!r}")
        reading = body_rates(attitude, rate_hz) + bias
        if self.noise:
            reading = reading + rng.normal(0.0, self.noise, reading.shape)
        return reading
