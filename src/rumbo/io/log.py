"""The one type every reader returns: :class:`SensorLog`."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import InputError

__all__ = ["SensorLog", "join_logs"]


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


def join_logs(logs: Sequence[SensorLog]) -> SensorLog:
    """Several logs as one, in the order given: the magnetometer always, the accelerometer
    and each extra column when every log has it; times only for a single log (clocks of
    separate recordings do not continue each other).

    Examples
    --------
    >>> a = SensorLog(np.zeros((2, 3)), extra={"yaw_deg": np.zeros(2)}, source="a.csv")
    >>> b = SensorLog(np.ones((1, 3)), extra={"yaw_deg": np.ones(1)}, source="b.csv")
    >>> joined = join_logs([a, b])
    >>> len(joined), joined.source, joined.extra["yaw_deg"].tolist()
    (3, 'a.csv, b.csv', [0.0, 0.0, 1.0])
    """
    if len(logs) == 1:
        return logs[0]
    if not logs:
        raise InputError("no logs to join")
    units = sorted({log.magnetometer_units for log in logs})
    if len(units) > 1:
        raise InputError(f"the logs hold the magnetometer in different units ({', '.join(units)}); give --units")
    with_accelerometer = all(log.accelerometer is not None for log in logs)
    common = [name for name in logs[0].extra if all(name in log.extra for log in logs[1:])]
    return SensorLog(
        magnetometer=np.vstack([log.magnetometer for log in logs]),
        accelerometer=np.vstack([log.accelerometer for log in logs]) if with_accelerometer else None,
        extra={name: np.concatenate([log.extra[name] for log in logs]) for name in common},
        magnetometer_units=logs[0].magnetometer_units,
        accelerometer_units=logs[0].accelerometer_units,
        source=", ".join(log.source for log in logs),
        notes=tuple(f"{log.source}: {note}" for log in logs for note in log.notes),
    )
