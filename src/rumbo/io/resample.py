"""Putting a second sensor on the magnetometer's time stamps."""

from __future__ import annotations

import numpy as np

from .log import SensorLog
from .units import accelerometer_to_g

__all__ = ["resample", "timed_log"]


def resample(times: np.ndarray, source_times: np.ndarray, values: np.ndarray) -> np.ndarray | None:
    """``values`` (N×3 at ``source_times``) linearly interpolated at ``times``.

    Returns None when the source does not cover at least half of ``times``'s span
    (there is nothing honest to put on the rest). Outside the source's span the
    nearest source sample is used.

    Examples
    --------
    >>> resample(np.array([0.5, 1.5]), np.array([0.0, 1.0, 2.0]), np.array([[0.0] * 3, [2.0] * 3, [4.0] * 3]))
    array([[1., 1., 1.],
           [3., 3., 3.]])
    """
    source_times = np.asarray(source_times, dtype=float)
    if source_times.size < 2 or times.size == 0:
        return None
    order = np.argsort(source_times, kind="stable")
    source_times, values = source_times[order], np.asarray(values, dtype=float)[order]
    span = max(float(times[-1] - times[0]), 0.0)
    overlap = min(times[-1], source_times[-1]) - max(times[0], source_times[0])
    if span > 0 and overlap < 0.5 * span:
        return None
    return np.column_stack([np.interp(times, source_times, values[:, k]) for k in range(values.shape[1])])


def timed_log(
    magnetometer: np.ndarray,
    stamps: np.ndarray,
    units: str,
    *,
    accelerometer_stamps: np.ndarray | None = None,
    accelerometer_mps2: np.ndarray | None = None,
    source: str,
    notes: tuple[str, ...] | list[str] = (),
) -> SensorLog:
    """A :class:`SensorLog` from time-stamped magnetometer samples (seconds) and,
    optionally, an accelerometer in m/s² at its own stamps (resampled, converted to g)."""
    stamps = np.asarray(stamps, dtype=float)
    accelerometer = None
    if accelerometer_stamps is not None and accelerometer_mps2 is not None and len(accelerometer_stamps):
        accelerometer = resample(stamps, np.asarray(accelerometer_stamps, dtype=float), accelerometer_mps2)
    acc_g, acc_units = accelerometer_to_g(accelerometer, "m/s2")
    return SensorLog(
        magnetometer=np.asarray(magnetometer, dtype=float),
        accelerometer=acc_g,
        time=stamps - stamps[0],
        magnetometer_units=units,
        accelerometer_units=acc_units if acc_g is not None else "counts",
        source=source,
        notes=tuple(notes),
    )
