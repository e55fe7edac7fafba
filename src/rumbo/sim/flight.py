"""A simulated flight: a smooth vehicle attitude path, a throttle profile, and the battery
current and magnetic field of the motors.

The motors' field is a **current-dependent hard iron**: a body-fixed vector per ampere,
in the magnetometer's raw units, added to its raw readings (the model behind ArduPilot's
``COMPASS_MOT`` and PX4's ``CAL_MAG_COMP``):

    raw = (the magnetometer's reading of the Earth's field) + current · field_per_ampere

Current follows throttle as ``idle_current + (max_current − idle_current) · throttle**exponent``
(a propeller's shaft power grows about as thrust to the 3/2, and thrust about as throttle).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import InputError

__all__ = ["Motors", "flight_throttle", "flight_attitude"]


@dataclasses.dataclass(frozen=True)
class Motors:
    """The motors' current and the field it makes at the magnetometer.

    Parameters
    ----------
    field_per_ampere : 3 floats, default zeros
        Raw magnetometer units added per ampere of battery current, fixed to the body.
    idle_current : float, default 0.5
        Amperes drawn at zero throttle (the electronics).
    max_current : float, default 40.0
        Amperes drawn at full throttle.
    exponent : float, default 1.5
        Of throttle in the current.
    """

    field_per_ampere: Sequence[float] = (0.0, 0.0, 0.0)
    idle_current: float = 0.5
    max_current: float = 40.0
    exponent: float = 1.5

    def vector(self) -> np.ndarray:
        """``field_per_ampere`` as an array (raw units per A)."""
        vector = np.asarray(self.field_per_ampere, dtype=float).reshape(-1)
        if vector.shape != (3,) or not np.isfinite(vector).all():
            raise InputError(f"field_per_ampere must be three finite numbers; got {self.field_per_ampere!r}")
        return vector

    def current(self, throttle: np.ndarray) -> np.ndarray:
        """Battery current (A) at each throttle (0–1).

        Examples
        --------
        >>> Motors(idle_current=1.0, max_current=21.0, exponent=1.0).current(np.array([0.0, 0.5, 1.0]))
        array([ 1., 11., 21.])
        """
        throttle = np.asarray(throttle, dtype=float)
        if not np.isfinite(throttle).all() or throttle.min(initial=0.0) < 0 or throttle.max(initial=0.0) > 1:
            raise InputError("throttle must be finite numbers from 0 to 1")
        return self.idle_current + (self.max_current - self.idle_current) * throttle**self.exponent

    def field(self, current: np.ndarray) -> np.ndarray:
        """The raw offsets (N×3) the motors add at each current."""
        return np.asarray(current, dtype=float)[:, None] * self.vector()


def flight_throttle(
    n: int, *, rate_hz: float = 50.0, hover: float = 0.45, seed: int | np.random.Generator | None = 0
) -> np.ndarray:
    """Throttle (0–1) over a flight of ``n`` samples: on the ground (0) for the first 8 %,
    spinning up to ``hover`` until 12 %, hovering with gusts (a random process of 0.06
    standard deviation, correlated over 1.5 s) and two climbs of +0.2 until 88 %,
    spinning down by 92 % and on the ground again.

    Examples
    --------
    >>> throttle = flight_throttle(1000)
    >>> float(throttle[0]), float(throttle[-1]), bool(0.2 < throttle[500] < 0.8)
    (0.0, 0.0, True)
    """
    if not 0.0 < hover < 1.0:
        raise InputError(f"hover must be between 0 and 1; got {hover!r}")
    rng = np.random.default_rng(seed)
    fraction = np.arange(n) / max(n - 1, 1)
    profile = np.interp(fraction, [0.0, 0.08, 0.12, 0.88, 0.92, 1.0], [0.0, 0.0, hover, hover, 0.0, 0.0])
    climbs = 0.2 * (np.exp(-(((fraction - 0.35) / 0.04) ** 2)) + np.exp(-(((fraction - 0.65) / 0.04) ** 2)))
    correlation = np.exp(-1.0 / (1.5 * rate_hz))
    gust = np.empty(n)
    level = 0.0
    for i, draw in enumerate(rng.normal(0.0, 0.06 * np.sqrt(1 - correlation**2), n)):
        level = correlation * level + draw
        gust[i] = level
    airborne = (fraction > 0.12) & (fraction < 0.88)
    return np.clip(profile + airborne * (climbs + gust), 0.0, 1.0)


def flight_attitude(n: int, *, rate_hz: float = 50.0, seed: int | np.random.Generator | None = 0) -> Rotation:
    """A smooth vehicle path (body FRD → NED): the heading turning one full circle every 90 s
    with a ±20° weave (23 s period), pitch ±8° (7 s period) and roll ±12° (11 s period),
    from a random starting heading and random phases.

    Its angular acceleration is below 0.5 rad/s², so interpolating attitudes sampled every
    ``Δt`` errs by less than ``0.5 Δt² / 8`` rad.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate_hz
    start, phase_pitch, phase_roll, phase_weave = rng.uniform(0.0, 2 * np.pi, 4)
    yaw = start + 2 * np.pi * t / 90.0 + np.radians(20.0) * np.sin(2 * np.pi * t / 23.0 + phase_weave)
    pitch = np.radians(8.0) * np.sin(2 * np.pi * t / 7.0 + phase_pitch)
    roll = np.radians(12.0) * np.sin(2 * np.pi * t / 11.0 + phase_roll)
    return Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))
