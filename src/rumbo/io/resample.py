"""Putting other sensors on the magnetometer's time stamps.

Every per-sample field of a :class:`SensorLog` is on the magnetometer's clock. A reader
collects each other signal as a :class:`Stream` (its own stamps, its values, where it came
from) and :func:`on_magnetometer_clock` resamples them all:

- **vectors** (accelerometer, gyroscope): linear interpolation, the end samples held
  outside the stream's span; gaps are bridged (and counted in a note);
- **attitude** (unit quaternions): spherical linear interpolation (scipy's ``Slerp``)
  between the bracketing samples, NaN across a gap longer than the stream's hold time;
- **slow signals** (position, current, throttle, often at 1–10 Hz): linear interpolation,
  NaN across a gap longer than the hold time.

The hold time is five of the stream's median sample intervals, and at least
:data:`MIN_HOLD_SECONDS`. A stream that does not cover at least half of the
magnetometer's span is left out, with a note. No lag is assumed between the streams:
their stamps are taken as the times the log gives.
"""

from __future__ import annotations

import dataclasses
import datetime
from collections.abc import Mapping

import numpy as np

from .log import SensorLog
from .units import accelerometer_to_g

__all__ = [
    "Stream",
    "resample",
    "resample_attitude",
    "on_magnetometer_clock",
    "timed_log",
    "with_estimator_health",
    "MIN_HOLD_SECONDS",
    "KINDS",
    "ESTIMATOR_HEALTH",
]

#: Shortest hold time (seconds) of a stream: how far a sample is carried across a gap.
MIN_HOLD_SECONDS = 0.5

#: How each per-sample field is resampled: ``vector`` (linear, gaps bridged), ``attitude``
#: (slerp, NaN across long gaps) or ``slow`` (linear, NaN across long gaps).
KINDS = {
    "accelerometer": "vector",
    "gyroscope": "vector",
    "attitude": "attitude",
    "position": "slow",
    "current": "slow",
    "throttle": "slow",
}


#: The extra column in which a reader puts its estimator's health on the magnetometer's clock
#: (:func:`with_estimator_health`): 1 where healthy, 0 where not (between near a change), NaN
#: where unknown.
ESTIMATOR_HEALTH = "estimator_healthy"


@dataclasses.dataclass(frozen=True, eq=False)
class Stream:
    """One signal's samples at its own stamps.

    ``stamps`` are seconds on the magnetometer's clock (the log's own time base);
    ``values`` has one row per stamp (N, or N×k); ``label`` says where it came from
    (``"IMU.GyrX..Z"``), for notes.
    """

    stamps: np.ndarray
    values: np.ndarray
    label: str


def _covers(times: np.ndarray, source_times: np.ndarray) -> bool:
    """Whether the source's span overlaps at least half of ``times``'s span."""
    span = max(float(times[-1] - times[0]), 0.0)
    overlap = min(times[-1], source_times[-1]) - max(times[0], source_times[0])
    return not (span > 0 and overlap < 0.5 * span)


def _sorted(source_times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    source_times = np.asarray(source_times, dtype=float)
    order = np.argsort(source_times, kind="stable")
    return source_times[order], np.asarray(values, dtype=float)[order]


def _unknown(times: np.ndarray, source_times: np.ndarray, max_gap: float) -> np.ndarray:
    """Where ``times`` fall in a gap of the source longer than ``max_gap``, or further than
    ``max_gap`` beyond its ends."""
    after = np.searchsorted(source_times, times, side="right")  # index of the next source sample
    inside = (after > 0) & (after < len(source_times))
    gap = np.zeros(len(times))
    gap[inside] = source_times[after[inside]] - source_times[after[inside] - 1]
    gap[after == 0] = source_times[0] - times[after == 0]
    end = after == len(source_times)
    gap[end] = times[end] - source_times[-1]
    return gap > max_gap


def resample(
    times: np.ndarray, source_times: np.ndarray, values: np.ndarray, *, max_gap: float | None = None
) -> np.ndarray | None:
    """``values`` (N or N×k at ``source_times``) linearly interpolated at ``times``.

    Returns None when the source does not cover at least half of ``times``'s span
    (there is nothing honest to put on the rest). Outside the source's span the
    nearest source sample is used. With ``max_gap`` (seconds), times inside a gap of
    the source longer than that, or further than that beyond its ends, are NaN.

    Examples
    --------
    >>> resample(np.array([0.5, 1.5]), np.array([0.0, 1.0, 2.0]), np.array([[0.0] * 3, [2.0] * 3, [4.0] * 3]))
    array([[1., 1., 1.],
           [3., 3., 3.]])
    >>> resample(np.array([0.5, 2.5]), np.array([0.0, 1.0, 3.0]), np.array([0.0, 1.0, 3.0]), max_gap=1.5)
    array([0.5, nan])
    """
    times = np.asarray(times, dtype=float)
    source_times = np.asarray(source_times, dtype=float)
    if source_times.size < 2 or times.size == 0:
        return None
    source_times, values = _sorted(source_times, values)
    if not _covers(times, source_times):
        return None
    flat = values.ndim == 1
    columns = values.reshape(len(source_times), -1)
    out = np.column_stack([np.interp(times, source_times, columns[:, k]) for k in range(columns.shape[1])])
    if max_gap is not None:
        out[_unknown(times, source_times, max_gap)] = np.nan
    return out[:, 0] if flat else out


def resample_attitude(
    times: np.ndarray, source_times: np.ndarray, quaternions_wxyz: np.ndarray, *, max_gap: float
) -> np.ndarray | None:
    """Unit quaternions (N×4, w x y z) at ``source_times`` interpolated at ``times`` by slerp.

    Rows of the source that are not finite are dropped first (a gap). Outside the
    source's span the end attitude is held up to ``max_gap`` seconds; inside a gap
    longer than ``max_gap`` the result is NaN. Returns None when the finite source
    samples do not cover at least half of ``times``'s span. The result has ``w >= 0``.

    Examples
    --------
    Halfway between no turn and a 90° turn about down is a 45° turn:

    >>> q90 = [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)]
    >>> resample_attitude(np.array([0.5]), np.array([0.0, 1.0]), np.array([[1.0, 0, 0, 0], q90]), max_gap=2.0).round(6)
    array([[0.92388 , 0.      , 0.      , 0.382683]])
    """
    from scipy.spatial.transform import Rotation, Slerp

    times = np.asarray(times, dtype=float)
    source_times, q = _sorted(source_times, quaternions_wxyz)
    with np.errstate(over="ignore", invalid="ignore"):
        norm = np.linalg.norm(q, axis=1)
    good = np.isfinite(q).all(axis=1) & np.isfinite(source_times) & np.isfinite(norm) & (norm > 0.5)
    source_times, q = source_times[good], q[good] / norm[good, None]
    keep = np.append(np.diff(source_times) > 0, True)  # of repeated stamps, the last sample
    source_times, q = source_times[keep], q[keep]
    if source_times.size < 2 or times.size == 0 or not _covers(times, source_times):
        return None
    interpolate = Slerp(source_times, Rotation.from_quat(q[:, [1, 2, 3, 0]]))
    wxyz = interpolate(np.clip(times, source_times[0], source_times[-1])).as_quat()[:, [3, 0, 1, 2]]
    wxyz *= np.where(wxyz[:, :1] < 0, -1.0, 1.0)
    wxyz[_unknown(times, source_times, max_gap)] = np.nan
    return wxyz


def _hold_time(stamps: np.ndarray) -> tuple[float, float]:
    """(median sample interval, hold time) of sorted stamps."""
    steps = np.diff(stamps)
    steps = steps[steps > 0]
    interval = float(np.median(steps)) if steps.size else 0.0
    return interval, max(5.0 * interval, MIN_HOLD_SECONDS)


def _rate(interval: float) -> str:
    return f"{1.0 / interval:.3g} Hz" if interval > 0 else "one stamp"


def _one(name: str, stream: Stream, times: np.ndarray, notes: list[str]) -> tuple[np.ndarray | None, str]:
    """One stream on ``times``, and the words of the clock note about it (or a note why not)."""
    kind = KINDS[name]
    stamps = np.asarray(stream.stamps, dtype=float).reshape(-1)
    values = np.asarray(stream.values, dtype=float)
    if values.shape[:1] != stamps.shape or stamps.size == 0:
        notes.append(f"{name} ({stream.label}) has no usable samples: left out")
        return None, ""
    finite = np.isfinite(stamps) & np.isfinite(values.reshape(len(stamps), -1)).all(axis=1)
    stamps, values = stamps[finite], values[finite]
    order = np.argsort(stamps, kind="stable")
    stamps, values = stamps[order], values[order]
    if stamps.size < 2:
        notes.append(f"{name} ({stream.label}) has fewer than two usable samples: left out")
        return None, ""
    interval, hold = _hold_time(stamps)
    if kind == "attitude":
        result = resample_attitude(times, stamps, values, max_gap=hold)
    else:
        result = resample(times, stamps, values, max_gap=None if kind == "vector" else hold)
    if result is None:
        notes.append(
            f"{name} ({stream.label}) covers less than half of the magnetometer's span: left out "
            "(nothing honest to put on the rest)"
        )
        return None, ""
    method = "slerp" if kind == "attitude" else "linear"
    detail = f"{name} from {stream.label} at {_rate(interval)} ({method}"
    if kind == "vector":
        gaps = np.diff(stamps) > hold
        if gaps.any():
            detail += f"; {int(gaps.sum())} gaps over {hold:.2g} s bridged, the longest {np.diff(stamps).max():.2g} s"
    else:
        unknown = int(np.count_nonzero(~np.isfinite(result.reshape(len(times), -1)).all(axis=1)))
        if unknown:
            detail += f"; NaN at {unknown} samples more than {hold:.2g} s from any {name} sample"
    dropped = finite.size - int(finite.sum())
    if dropped:
        notes.append(f"{name} ({stream.label}): {dropped} non-finite samples dropped")
    return result, detail + ")"


def on_magnetometer_clock(
    times: np.ndarray, streams: Mapping[str, Stream | None]
) -> tuple[dict[str, np.ndarray], list[str]]:
    """Each stream resampled onto ``times`` (the magnetometer's stamps), by its field's kind
    in :data:`KINDS`, and the notes saying what was done or left out.

    Rows of a stream that are not finite are dropped before resampling.

    Examples
    --------
    >>> times = np.arange(5) * 0.1
    >>> gyro = Stream(np.arange(21) * 0.025, np.zeros((21, 3)), "IMU.GyrX..Z")
    >>> fields, notes = on_magnetometer_clock(times, {"gyroscope": gyro, "current": None})
    >>> fields["gyroscope"].shape, notes[0]
    ((5, 3), 'on the magnetometer clock (no lag assumed): gyroscope from IMU.GyrX..Z at 40 Hz (linear)')
    """
    times = np.asarray(times, dtype=float)
    fields: dict[str, np.ndarray] = {}
    done: list[str] = []
    notes: list[str] = []
    for name, stream in streams.items():
        if stream is None:
            continue
        with np.errstate(all="ignore"):  # damaged values (1e308 apart) overflow: such results are refused below
            result, detail = _one(name, stream, times, notes)
        if result is None:
            continue
        if KINDS[name] == "vector" and not np.isfinite(result).all():
            notes.append(f"{name} ({stream.label}) has values beyond any sensor's range: left out")
            continue
        result[np.isinf(result)] = np.nan
        fields[name] = result
        done.append(detail)
    if done:
        notes.insert(0, "on the magnetometer clock (no lag assumed): " + ", ".join(done))
    return fields, notes


def timed_log(
    magnetometer: np.ndarray,
    stamps: np.ndarray,
    units: str,
    *,
    streams: Mapping[str, Stream | None] | None = None,
    source: str,
    notes: tuple[str, ...] | list[str] = (),
    attitude_source: str = "",
    attitude_reference: bool = False,
    start_utc: datetime.datetime | None = None,
    metadata: Mapping[str, str] | None = None,
) -> SensorLog:
    """A :class:`SensorLog` from time-stamped magnetometer samples (seconds) and the other
    signals as :class:`Stream` s at their own stamps (the accelerometer in m/s², converted to g),
    resampled by :func:`on_magnetometer_clock`. ``start_utc`` is the UTC time of the first
    magnetometer stamp."""
    stamps = np.asarray(stamps, dtype=float)
    fields, clock_notes = on_magnetometer_clock(stamps, streams or {})
    acc_g, acc_units = accelerometer_to_g(fields.pop("accelerometer", None), "m/s2")
    has_attitude = "attitude" in fields
    return SensorLog(
        magnetometer=np.asarray(magnetometer, dtype=float),
        accelerometer=acc_g,
        time=stamps - stamps[0],
        magnetometer_units=units,
        accelerometer_units=acc_units if acc_g is not None else "counts",
        source=source,
        notes=(*notes, *clock_notes),
        attitude_source=attitude_source if has_attitude else "",
        attitude_reference=attitude_reference and has_attitude,
        start_utc=start_utc,
        metadata=dict(metadata or {}),
        **fields,
    )


def with_estimator_health(log: SensorLog, stream: Stream | None, stamps: np.ndarray) -> SensorLog:
    """``log`` with its estimator's health (``stream``: 1 healthy, 0 not, at its own stamps)
    as the extra column :data:`ESTIMATOR_HEALTH` on the magnetometer's ``stamps`` (linear, so a
    sample near an unhealthy one is below 1; NaN across long gaps), and a note; ``log`` itself
    when there is no stream or it covers too little.

    Examples
    --------
    >>> log = SensorLog(np.zeros((4, 3)))
    >>> flags = Stream(np.arange(5.0), np.array([1.0, 1.0, 0.0, 1.0, 1.0]), "XKF4.SS/FS")
    >>> marked = with_estimator_health(log, flags, np.array([0.0, 1.0, 1.5, 3.5]))
    >>> marked.extra[ESTIMATOR_HEALTH].tolist(), marked.notes[-1]
    ([1.0, 1.0, 0.5, 1.0], 'estimator health from XKF4.SS/FS: unhealthy at or near 1 of 4 samples')
    """
    if stream is None:
        return log
    source = np.asarray(stream.stamps, dtype=float).reshape(-1)
    flags = np.asarray(stream.values, dtype=float).reshape(-1)
    finite = np.isfinite(source) & np.isfinite(flags) if flags.shape == source.shape else np.zeros(0, dtype=bool)
    values = None
    if np.count_nonzero(finite) >= 2:
        _, hold = _hold_time(np.sort(source[finite]))
        values = resample(np.asarray(stamps, dtype=float), source[finite], flags[finite], max_gap=hold)
    if values is None:
        note = f"estimator health ({stream.label}) covers less than half of the magnetometer's span: not used"
        return dataclasses.replace(log, notes=(*log.notes, note))
    unhealthy = int(np.count_nonzero(values < 1.0))
    note = f"estimator health from {stream.label}: unhealthy at or near {unhealthy} of {len(values)} samples"
    return dataclasses.replace(log, extra={**log.extra, ESTIMATOR_HEALTH: values}, notes=(*log.notes, note))
