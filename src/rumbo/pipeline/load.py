"""Reading the logs of a run: whole, or — for CSV logs too long to hold — streamed.

A plain fit (a model of the table, no alignment, re-weighting, rejection or bootstrap)
of CSV logs totalling at least :data:`STREAM_BYTES` is fitted from the moments of every
row, read chunk by chunk (:func:`rumbo.io.stream.stream_csv` feeding a
:class:`~rumbo.fit.accumulate.MomentAccumulator`); the assessment (and the refinement)
runs on a thinned copy of at most :data:`rumbo.io.stream.KEEP_ROWS` rows, every k-th row
in time order, and a note says so. Smaller logs are read whole.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..assess.diagnostics import RepeatCount
from ..fit.accumulate import MomentAccumulator
from ..fit.moments import DesignMoments
from ..io import SensorLog, detect_format, join_logs, read_log
from ..io.selection import select_rows
from .settings import Settings

__all__ = ["EveryRow", "Loaded", "load_logs", "streamable", "STREAM_BYTES"]

#: Logs (all CSV, together) at least this large are streamed (~1e6 rows of 3-7 columns).
STREAM_BYTES = 32 << 20

#: Options of :func:`rumbo.io.read_log` the streamed reader also takes.
_STREAM_OPTIONS = {"columns", "format", "units", "accelerometer_units"}
#: Options of :func:`rumbo.io.selection.select_rows`, applied to the logs joined.
_SELECTION_OPTIONS = ("select", "exclude", "drop_repeats")
#: Options of the files merged on time into LOG (:func:`rumbo.io.merge.merge_on_time`).
_WITH_OPTIONS = ("with", "with_columns", "with_clock")
#: LOG's reading options a --with file is read with too (the rest are LOG's own).
_SHARED_WITH_LOG = ("accelerometer_units", "gyroscope_units", "body_frame", "reference_convention")


@dataclasses.dataclass(frozen=True, eq=False)
class EveryRow:
    """What a thinned copy of a log cannot show of every row, for a fit from the log's moments.

    Attributes
    ----------
    repeated_share : float or None
        The share of the rows repeating the previous one exactly (every k-th row has no
        repeats left to see); the diagnosis of sample-and-hold repeats reads it.
    magnetometer : ndarray or None
        Every raw magnetometer sample, when they are at hand (``rumbo live``'s session; not
        a streamed file): the coverage, the missing directions and the sample-rate check
        count them, as ``rumbo fit`` does on the whole log.
    time : ndarray or None
        Their times in seconds, with ``magnetometer`` (for the sample-rate check).
    """

    repeated_share: float | None = None
    magnetometer: np.ndarray | None = None
    time: np.ndarray | None = None


@dataclasses.dataclass(frozen=True, eq=False)
class Loaded:
    """The logs of a run, read.

    Attributes
    ----------
    log : SensorLog
        The logs joined (:func:`rumbo.io.join_logs`); a thinned copy when streamed.
    moments : DesignMoments or None
        When streamed: the magnetometer moments of every row.
    notes : tuple of str
        What the readers (and the streaming) want the user to know, each naming its log.
    streamed : dict or None
        When streamed: ``rows``, ``assessed_every`` (the stride) and ``reader``.
    every_row : EveryRow or None
        When streamed: what the thinned copy cannot show (the share of repeated rows).
    """

    log: SensorLog
    moments: DesignMoments | None = None
    notes: tuple[str, ...] = ()
    streamed: dict[str, Any] | None = None
    every_row: EveryRow | None = None


class _Summary:
    """The moments of every row and the rows repeating the previous one (a :class:`rumbo.io.stream.Summary`)."""

    def __init__(self) -> None:
        self.accumulator, self.repeats = MomentAccumulator(), RepeatCount()

    def add(self, samples: Any) -> _Summary:
        self.accumulator.add(samples)
        self.repeats.add(samples)
        return self

    def merge(self, other: _Summary) -> _Summary:
        self.accumulator = self.accumulator.merge(other.accumulator)
        self.repeats.merge(other.repeats)
        return self


def streamable(paths: Sequence[str], reading: Mapping[str, Any], settings: Settings) -> bool:
    """Whether these logs, read with these options, are fitted from their moments."""
    if not settings.plain or set(reading) - _STREAM_OPTIONS:
        return False
    try:
        if any(detect_format(path, reading.get("format")) != "csv" for path in paths):
            return False
        return sum(os.path.getsize(path) for path in paths) >= STREAM_BYTES
    except Exception:  # unreadable or missing: the ordinary reader reports it
        return False


def load_logs(
    paths: Sequence[str],
    reading: Mapping[str, Any] | None = None,
    *,
    settings: Settings | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> Loaded:
    """Read ``paths`` with ``reading`` (the options of :func:`rumbo.io.read_log`: columns,
    format, units, ...; and ``select``, ``exclude``, ``drop_repeats`` of
    :func:`rumbo.io.selection.select_rows`, applied to the logs joined), streamed when
    :func:`streamable` for ``settings``.

    ``progress(path, bytes_done, bytes_total)`` is called while a streamed log is read.
    """
    reading = dict(reading or {})
    settings = Settings() if settings is None else settings
    if streamable(paths, reading, settings):
        from ..io.stream import stream_csv  # only for long logs (it starts a reader thread's machinery)

        streamed = stream_csv(
            [str(path) for path in paths],
            reading.get("columns"),
            summary=_Summary,
            units=reading.get("units"),
            accelerometer_units=reading.get("accelerometer_units"),
            progress=progress,
        )
        notes = []
        if streamed.stride > 1:
            notes.append(
                f"fitted all {streamed.rows:,} rows; quality and trust checks (and --refine) "
                f"use every {streamed.stride}th row ({len(streamed.thinned):,} rows)"
            )
        return Loaded(
            log=streamed.thinned,
            moments=streamed.summary.accumulator.moments,
            every_row=EveryRow(repeated_share=streamed.summary.repeats.share),
            notes=tuple(notes),
            streamed={"rows": streamed.rows, "assessed_every": streamed.stride, "reader": streamed.backend},
        )
    options = {
        key: value
        for key, value in reading.items()
        if key != "columns" and key not in _SELECTION_OPTIONS and key not in _WITH_OPTIONS
    }
    logs = [read_log(path, reading.get("columns"), **options) for path in paths]
    if reading.get("with"):
        logs = [_merged(paths, logs, reading)]
    notes = [f"{log.source}: {note}" for log in logs for note in log.notes]
    log, selected = select_rows(
        join_logs(logs), **{key: reading[key] for key in _SELECTION_OPTIONS if reading.get(key)}
    )
    return Loaded(log=log, notes=(*notes, *selected))


def _read_with(path: str, reading: Mapping[str, Any]) -> SensorLog:
    """A --with file, read with LOG's shared options and --with-columns: an IMU's CSV needs no
    magnetometer columns."""
    from ..errors import FileFormatError

    options = {key: reading[key] for key in _SHARED_WITH_LOG if reading.get(key) is not None}
    columns = reading.get("with_columns")
    try:
        if detect_format(path, None) in ("csv", "matlab"):  # a table: whichever sensor it holds
            errors = []
            for sensor in ("accelerometer", "gyroscope", "magnetometer"):
                try:
                    return read_log(path, columns, sensor=sensor, **options)
                except FileFormatError as error:
                    errors.append(error)
            raise errors[0]
        return read_log(path, **options)
    except FileFormatError as exc:
        raise FileFormatError(f"{exc} (a --with file; map its columns with --with-columns)") from None


def _merged(paths: Sequence[str], logs: Sequence[SensorLog], reading: Mapping[str, Any]) -> SensorLog:
    """LOG with the --with files merged on time (:func:`rumbo.io.merge.merge_on_time`)."""
    from ..errors import InputError
    from ..io.merge import merge_on_time, parse_clock

    if len(logs) != 1:
        raise InputError(
            f"--with merges files of one recording onto one LOG's clock; give one LOG (got {len(logs)}), "
            "or fit the recordings separately"
        )
    others = [_read_with(str(path), reading) for path in reading["with"]]
    merged = merge_on_time(logs[0], others, parse_clock(reading.get("with_clock")))
    used = merged.metadata.get("reference_convention")
    if logs[0].accelerometer is None and logs[0].gyroscope is None and used and logs[0].reference_attitude is not None:
        # LOG's reference could not be checked by itself: check it against the merged sensors
        from ..conventions import ReferenceConvention, reference_from_frd_ned
        from ..io.reference import check_reference_convention

        convention = ReferenceConvention.parse(used)
        raw = reference_from_frd_ned(merged.reference_attitude, convention)
        check_reference_convention(merged, convention, raw=raw)
    return merged
