"""Defects to add to a simulated recording: a magnet nearby, a stuck driver, saturation.

Each function returns a new :class:`~rumbo.sim.simulator.Recording` whose magnetometer
readings carry the defect while its truth stays that of the undisturbed sensor, so
robust fits and the detectors of :mod:`rumbo.assess.diagnostics` can be tested against it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from ..errors import InputError
from .simulator import Magnetometer, Recording

__all__ = ["near_magnet", "sample_and_hold", "segment"]


def segment(n: int, fraction: float, start: float = 0.5) -> slice:
    """The contiguous slice of ``fraction`` of ``n`` samples beginning at ``start`` (0–1) of the log."""
    if not 0.0 < fraction < 1.0:
        raise InputError(f"fraction must be between 0 and 1; got {fraction}")
    length = max(1, int(round(fraction * n)))
    first = min(int(round(start * n)), n - length)
    return slice(first, first + length)


def near_magnet(
    recording: Recording,
    magnetometer: Magnetometer,
    *,
    where: slice | np.ndarray,
    disturbance_ned: Sequence[float],
    seed: int = 0,
) -> Recording:
    """Re-read the samples ``where`` (a slice or an index/bool array) with a stray field
    ``disturbance_ned`` (world frame, field units) added to the Earth's, as when a
    magnet or a steel object sits beside the path of the sensor.

    Examples
    --------
    >>> from rumbo.sim import simulate_recording
    >>> sensor = Magnetometer(noise=0.0)
    >>> rec = simulate_recording(sensor, n=100, field_ned=(20.0, 0.0, 0.0), seed=1)
    >>> bad = near_magnet(rec, sensor, where=slice(0, 10), disturbance_ned=(6.0, 0.0, 0.0))
    >>> np.round(np.linalg.norm(bad.magnetometer[[0, 50]], axis=1), 6)
    array([26., 20.])
    """
    extra = np.asarray(disturbance_ned, dtype=float).reshape(3)
    index = np.arange(len(recording.magnetometer))[where]
    field_body = recording.attitude[index].inv().apply(recording.field_ned + extra)
    raw = recording.magnetometer.copy()
    raw[index] = magnetometer.read(np.atleast_2d(field_body), np.random.default_rng(seed))
    return dataclasses.replace(recording, magnetometer=raw)


def sample_and_hold(recording: Recording, fraction: float, *, seed: int = 0) -> Recording:
    """Repeat the previous magnetometer sample in a random ``fraction`` of the rows, as a
    driver polled faster than the sensor updates does (BROAD's repeats 29 %)."""
    rng = np.random.default_rng(seed)
    raw = recording.magnetometer.copy()
    repeat = rng.random(len(raw)) < fraction
    repeat[0] = False
    for i in np.flatnonzero(repeat):
        raw[i] = raw[i - 1]
    return dataclasses.replace(recording, magnetometer=raw)
