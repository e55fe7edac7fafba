"""The one type every reader returns: :class:`SensorLog`."""

from __future__ import annotations

import dataclasses
import datetime
from collections.abc import Mapping, Sequence

import numpy as np

from ..conventions import Sensitivity
from ..errors import InputError

__all__ = [
    "SensorLog",
    "join_logs",
    "SAMPLE_FIELDS",
    "REFERENCE_ATTITUDE_COLUMNS",
    "ESTIMATED_ATTITUDE_COLUMNS",
    "SIGNAL_COLUMNS",
    "signal_columns",
]


#: Per-sample fields of :class:`SensorLog` besides the magnetometer (arrays of N rows, or None).
SAMPLE_FIELDS = ("accelerometer", "gyroscope", "time", "attitude", "position", "current", "throttle")

#: Columns of a reference attitude (``attitude_reference``) in a table, as ``rumbo apply`` writes
#: them: the body FRD → NED quaternion, scalar first.
REFERENCE_ATTITUDE_COLUMNS = ("reference_qw", "reference_qx", "reference_qy", "reference_qz")
#: Columns of a vehicle's own attitude estimate in a table.
ESTIMATED_ATTITUDE_COLUMNS = ("attitude_qw", "attitude_qx", "attitude_qy", "attitude_qz")
#: Columns of the other per-sample signals in a table (the names ``rumbo simulate`` writes).
SIGNAL_COLUMNS = {
    "gyroscope": ("gx", "gy", "gz"),
    "position": ("latitude_deg", "longitude_deg", "altitude_m"),
    "current": ("current",),
    "throttle": ("throttle",),
}


@dataclasses.dataclass(frozen=True, eq=False)
class SensorLog:
    """Samples read from a log, in the body frame (FRD), one row per magnetometer sample.

    Every per-sample field is on the magnetometer's clock: a reader resamples other sensors
    onto its time stamps (and says so in ``notes``). Units are converted at the reader,
    except the magnetometer's, which stays in the unit the log holds.

    Attributes
    ----------
    magnetometer : ndarray, shape (N, 3)
        Raw magnetometer samples in ``magnetometer_units``.
    accelerometer : ndarray, shape (N, 3) or None
        Accelerometer samples in ``accelerometer_units`` (g once converted) when the log has them.
    gyroscope : ndarray, shape (N, 3) or None
        Angular rate in rad/s, body FRD.
    time : ndarray, shape (N,) or None
        Sample times in seconds from the first sample.
    attitude : ndarray, shape (N, 4) or None
        An orientation known besides the sensors: unit quaternions (w, x, y, z) rotating body
        FRD vectors into NED (the vehicle estimator's, or an optical reference's); NaN rows
        where it is unknown. ``attitude_source`` says whose it is.
    attitude_source : str
        E.g. ``"ArduPilot ATT"``, ``"PX4 vehicle_attitude"``, ``"optical reference (BROAD opt_quat)"``;
        ``attitude_reference`` tells a ground truth from a vehicle's own estimate.
    attitude_reference : bool
        True when ``attitude`` is a reference (ground truth) rather than the vehicle's estimate.
    position : ndarray, shape (N, 3) or None
        Latitude and longitude in degrees (WGS 84), height in metres, from the log's GNSS;
        NaN rows where the log has no fix near that time.
    start_utc : datetime.datetime or None
        UTC time of the first sample (timezone-aware), when the log records it.
    current : ndarray, shape (N,) or None
        Battery current in amperes, positive when discharging; NaN where unknown.
    throttle : ndarray, shape (N,) or None
        Throttle (or mean motor output) from 0 to 1; NaN where unknown.
    extra : mapping of str to ndarray
        Other numeric columns (e.g. ``yaw_deg``), passed through by ``rumbo apply``.
    magnetometer_units, accelerometer_units : str
        Units of the raw samples (``"counts"`` when unknown).
    magnetometer_sensitivity : Sensitivity or None
        For a magnetometer in counts: the field of one count, when stated (``--units counts:0.15uT``).
    source : str
        Where the samples came from (a path), for messages.
    notes : tuple of str
        What the reader knows about prior corrections or quirks of the data.
    metadata : mapping of str to str
        What the log says about where it came from: ``vehicle`` (system id or serial),
        ``compass`` (device id), ``format``, ... (keys present only when known).
    reading : mapping of str to str
        How the file was read, for ``rumbo inspect``: ``format`` and ``format_by`` (why that
        reader), and where known ``columns`` / ``columns_by`` (which column is which sensor
        and why), ``header``, ``magnetometer_units_by``, ``accelerometer_units_by``,
        ``body_frame`` / ``body_frame_by``. Empty for a log not read from a file.
    """

    magnetometer: np.ndarray
    accelerometer: np.ndarray | None = None
    time: np.ndarray | None = None
    extra: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)
    magnetometer_units: str = "counts"
    accelerometer_units: str = "counts"
    source: str = ""
    notes: tuple[str, ...] = ()
    gyroscope: np.ndarray | None = None
    attitude: np.ndarray | None = None
    attitude_source: str = ""
    attitude_reference: bool = False
    position: np.ndarray | None = None
    start_utc: datetime.datetime | None = None
    current: np.ndarray | None = None
    throttle: np.ndarray | None = None
    metadata: Mapping[str, str] = dataclasses.field(default_factory=dict)
    magnetometer_sensitivity: Sensitivity | None = None
    reading: Mapping[str, str] = dataclasses.field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.magnetometer.shape[0])

    @property
    def reference_attitude(self) -> np.ndarray | None:
        """The reference (ground-truth) orientation, N×4 body → NED quaternions: ``attitude``
        when it is a reference, else the ``reference_qw..qz`` columns of a text log; None without one."""
        if self.attitude is not None and self.attitude_reference:
            return self.attitude
        if all(name in self.extra for name in REFERENCE_ATTITUDE_COLUMNS):
            return np.column_stack([self.extra[name] for name in REFERENCE_ATTITUDE_COLUMNS])
        return None

    def rows(self, index: np.ndarray | slice) -> SensorLog:
        """The log restricted to ``index`` (a boolean mask, integer indices or a slice) in
        every per-sample field and extra column; times keep their values.

        Examples
        --------
        >>> log = SensorLog(np.arange(12.0).reshape(4, 3), time=np.arange(4.0), extra={"k": np.arange(4.0)})
        >>> part = log.rows(np.array([False, True, True, False]))
        >>> part.magnetometer[:, 0].tolist(), part.time.tolist(), part.extra["k"].tolist()
        ([3.0, 6.0], [1.0, 2.0], [1.0, 2.0])
        """
        changes = {name: None if getattr(self, name) is None else getattr(self, name)[index] for name in SAMPLE_FIELDS}
        return dataclasses.replace(
            self,
            magnetometer=self.magnetometer[index],
            extra={name: values[index] for name, values in self.extra.items()},
            **changes,
        )


def signal_columns(log: SensorLog) -> dict[str, np.ndarray]:
    """The log's signals besides the magnetometer, accelerometer and time as named columns
    (:data:`SIGNAL_COLUMNS`; the attitude as :data:`REFERENCE_ATTITUDE_COLUMNS` for a
    reference, :data:`ESTIMATED_ATTITUDE_COLUMNS` otherwise), for writing a table.

    Examples
    --------
    >>> log = SensorLog(np.zeros((1, 3)), attitude=np.array([[1.0, 0, 0, 0]]), attitude_reference=True)
    >>> list(signal_columns(log))
    ['reference_qw', 'reference_qx', 'reference_qy', 'reference_qz']
    """
    columns: dict[str, np.ndarray] = {}
    for name, names in SIGNAL_COLUMNS.items():
        values = getattr(log, name)
        if values is not None:
            values = np.asarray(values).reshape(len(log), -1)
            columns.update({column: values[:, k] for k, column in enumerate(names)})
    if log.attitude is not None:
        names = REFERENCE_ATTITUDE_COLUMNS if log.attitude_reference else ESTIMATED_ATTITUDE_COLUMNS
        columns.update({name: log.attitude[:, k] for k, name in enumerate(names)})
    return columns


def join_logs(logs: Sequence[SensorLog]) -> SensorLog:
    """Several logs as one, in the order given: the magnetometer always, every other
    per-sample field and extra column when every log has it; times only for a single log
    (clocks of separate recordings do not continue each other), the first log's start time.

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
    first = logs[0]
    if any(log.magnetometer_sensitivity != first.magnetometer_sensitivity for log in logs[1:]):
        raise InputError("the logs' counts have different stated sensitivities; fit them separately")

    def joined(name: str) -> np.ndarray | None:
        parts = [getattr(log, name) for log in logs]
        return None if any(part is None for part in parts) else np.concatenate(parts)

    common = [name for name in first.extra if all(name in log.extra for log in logs[1:])]
    sources = {log.attitude_source for log in logs}
    metadata = {k: v for k, v in first.metadata.items() if all(log.metadata.get(k) == v for log in logs[1:])}
    return SensorLog(
        magnetometer=np.vstack([log.magnetometer for log in logs]),
        **{name: joined(name) for name in SAMPLE_FIELDS if name != "time"},
        attitude_source=first.attitude_source if len(sources) == 1 else "",
        attitude_reference=all(log.attitude_reference for log in logs),
        start_utc=first.start_utc,
        extra={name: np.concatenate([log.extra[name] for log in logs]) for name in common},
        magnetometer_units=first.magnetometer_units,
        accelerometer_units=first.accelerometer_units,
        magnetometer_sensitivity=first.magnetometer_sensitivity,
        source=", ".join(log.source for log in logs),
        notes=tuple(f"{log.source}: {note}" for log in logs for note in log.notes),
        metadata=metadata,
    )
