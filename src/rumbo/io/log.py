"""The one type every reader returns: :class:`SensorLog`."""

from __future__ import annotations

import dataclasses
from typing import Mapping

import numpy as np

__all__ = ["SensorLog"]


@dataclasses.dataclass(frozen=True, eq=False)
class SensorLog:
    """Samples read from a log, in the body frame (FRD), one row per sample.

    Attributes
    ----------
    magnetometer : ndarray, shape (N, 3)
        Raw magnetometer samples in ``magnetometer_units``.
    accelerometer : ndarray, shape (N, 3) or None
        Accelerometer samples in ``accelerometer_units`` when the log has them.
    time : ndarray, shape (N,) or None
        Sample times in seconds when the log has them.
    extra : mapping of str to ndarray
        Other numeric columns (e.g. ``yaw_deg``), passed through by ``rumbo apply``.
    magnetometer_units, accelerometer_units : str
        Units of the raw samples (``"counts"`` when unknown).
    source : str
        Where the samples came from (a path), for messages.
    notes : tuple of str
        What the reader knows about prior corrections or quirks of the data.
    """

    magnetometer: np.ndarray
    accelerometer: np.ndarray | None = None
    time: np.ndarray | None = None
    extra: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)
    magnetometer_units: str = "counts"
    accelerometer_units: str = "counts"
    source: str = ""
    notes: tuple[str, ...] = ()

    def __len__(self) -> int:
        return int(self.magnetometer.shape[0])
