"""Which samples carry gravity: quasi-static detection and accelerometer checks.

Only samples taken at rest measure gravity alone: ``|a|`` is then close to 1 g and the
board turns slowly. During motion the accelerometer's direction is off by degrees, which
is enough to spoil an alignment.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_vectors
from ..errors import InputError
from ._geometry import angle_between

__all__ = ["check_accelerometer", "static_mask"]


def check_accelerometer(accelerometer: Any, name: str = "accelerometer", *, min_samples: int = 1) -> np.ndarray:
    """Accelerometer samples as float64 (N, 3); refuses an axis whose column never changes.

    A constant column is a stuck axis or a column that is not an accelerometer's.
    """
    a = as_vectors(accelerometer, name, min_samples=min_samples)
    if a.shape[0] > 1:
        constant = [axis for axis, span in zip("xyz", np.ptp(a, axis=0)) if span == 0]
        if constant:
            raise InputError(
                f"{name} axis {', '.join(constant)} is constant ({a[0, 'xyz'.index(constant[0])]:g} in every row): "
                "that axis is stuck or the column is not an accelerometer; check the log's columns"
            )
    if not (np.linalg.norm(a, axis=1) > 0).all():
        raise InputError(f"{name} has all-zero rows; remove them (an accelerometer at rest reads 1 g)")
    return a


def static_mask(
    accelerometer: np.ndarray,
    *,
    gravity: float | None = None,
    magnitude_tolerance: float = 0.05,
    time: np.ndarray | None = None,
    max_rate_dps: float | None = None,
    directions: np.ndarray | None = None,
    rate_window_s: float = 0.2,
) -> np.ndarray:
    """Which samples are quasi-static: ``| |a| - g | <= magnitude_tolerance · g`` and, when
    ``time`` and ``max_rate_dps`` are given, turning slower than ``max_rate_dps``.

    ``g`` defaults to the median ``|a|``. The turn rate at a sample is the larger of the
    angles the accelerometer and ``directions`` (e.g. the calibrated field) turn across a
    window of about ``rate_window_s`` centred on it, divided by the window's duration. A
    window, not the step to the next sample, keeps sensor noise out of the rate: at
    285 Hz, 0.1° of noise per sample alone looks like 40°/s between neighbours.

    Examples
    --------
    >>> a = np.array([[0, 0, -1.0], [0, 0, -1.2], [0, 0.01, -1.0]])
    >>> static_mask(a, gravity=1.0)
    array([ True, False,  True])
    """
    a = np.asarray(accelerometer, dtype=float)
    magnitude = np.linalg.norm(a, axis=1)
    g = float(np.median(magnitude)) if gravity is None else float(gravity)
    mask = np.abs(magnitude - g) <= magnitude_tolerance * g
    if time is None or max_rate_dps is None or len(a) < 2:
        return mask
    t = np.asarray(time, dtype=float).reshape(-1)
    if t.shape[0] != len(a):
        raise InputError(f"time has {t.shape[0]} values for {len(a)} samples")
    if not (np.diff(t) > 0).all():
        raise InputError("sample times must increase strictly; sort the log or drop repeated rows")
    half = max(1, int(round(rate_window_s / 2.0 / float(np.median(np.diff(t))))))
    index = np.arange(len(a))
    first, last = np.maximum(index - half, 0), np.minimum(index + half, len(a) - 1)
    turn = angle_between(a[first], a[last])
    if directions is not None:
        turn = np.maximum(turn, angle_between(directions[first], directions[last]))
    rate = np.degrees(turn) / (t[last] - t[first])
    return mask & (rate <= max_rate_dps)
