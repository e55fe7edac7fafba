"""What a worker does with one log: hash it, skip it if done, read each sensor instance, calibrate, make its rows.

:func:`process_logs` is the task a Dask worker runs (and the plain loop calls): it is given
paths (:class:`~rumbo.batch.files.LogFile`), never data, and reads the logs where it runs.
Each instance is read with :func:`rumbo.pipeline.load_logs` and calibrated with
:func:`rumbo.pipeline.calibrate`, exactly as ``rumbo fit`` does. Nothing a log does stops the
batch: an error becomes that row's one-line ``error``, and a log that runs past its time
limit (:mod:`rumbo.batch.deadline`) is stopped and recorded as such.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import os
import socket
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import RumboError, one_line, whole_line
from ..io import SensorLog
from ..io.bounded import limit_seconds
from ..model import Calibration
from ..pipeline import Settings, calibrate, load_logs
from ..pipeline.settings import EarthField
from .deadline import Expired, deadline
from .files import LogFile, content_hash
from .instances import instances_of
from .moments import moments_of
from .rows import log_columns, merge_columns, result_columns

__all__ = ["Plan", "Outcome", "process_logs", "process_log", "settings_text", "FIT_SECONDS", "KEEP_SAMPLES"]

#: Seconds a log's fits may take beyond its reader's limit (:func:`rumbo.io.bounded.limit_seconds`).
FIT_SECONDS = 120.0
#: Samples of each log kept in its row for a later ``--merge`` (float32: 12 bytes a sample).
KEEP_SAMPLES = 256


def _plain(value: Any) -> Any:
    """A JSON-ready picture of a setting (arrays as lists, a log by its source, a calibration by its document)."""
    if isinstance(value, EarthField):
        return {"ned": np.round(np.asarray(value.ned, dtype=float), 9).tolist(), "units": value.units}
    if isinstance(value, SensorLog):
        return {"log": value.source}
    if isinstance(value, Calibration):
        return value.to_dict()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def settings_text(settings: Settings, reading: Mapping[str, Any]) -> str:
    """The settings and reading options as compact JSON: a batch's rows all share it, and a
    re-run with other settings is told it would mix results.

    Examples
    --------
    >>> settings_text(Settings(method="sphere"), {"units": "uT"})[:60]
    '{"reading": {"units": "uT"}, "settings": {"accelerometer_cal'
    """
    fields = {field.name: _plain(getattr(settings, field.name)) for field in dataclasses.fields(settings)}
    options = {key: _plain(value) for key, value in reading.items() if value is not None}
    return json.dumps({"reading": options, "settings": fields}, sort_keys=True, separators=(", ", ": "))


@dataclasses.dataclass(frozen=True)
class Plan:
    """What every log of a batch is asked: read with ``reading``, calibrated with ``settings``.

    Attributes
    ----------
    settings : Settings
        ``rumbo fit``'s options (:func:`rumbo.pipeline.calibrate`).
    reading : mapping
        :func:`rumbo.pipeline.load_logs`'s reading options (columns, format, units, topic, instance, ...).
    keep_samples : int
        Samples of each instance kept in its row for ``--merge`` (0: none, and no merging).
    seconds : float or None
        Time limit of one log's work; None: its reader's limit plus :data:`FIT_SECONDS`.
    """

    settings: Settings
    reading: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    keep_samples: int = KEEP_SAMPLES
    seconds: float | None = None

    @property
    def fingerprint(self) -> str:
        """:func:`settings_text` of this plan."""
        return settings_text(self.settings, self.reading)


@dataclasses.dataclass(frozen=True)
class Outcome:
    """A log's result: its hash and rows, or that it was already done (``skipped``)."""

    log: LogFile
    content_hash: str | None
    rows: tuple[dict[str, Any], ...] = ()
    skipped: bool = False


def _error_text(exc: BaseException) -> str:
    if isinstance(exc, RumboError):
        return whole_line(exc)
    if isinstance(exc, MemoryError):
        return "out of memory reading or fitting this log"
    return f"internal error: {type(exc).__name__}: {one_line(exc)} (please report it)"


def _instance_row(path: str, hint: str | None, format_name: str, instance: int | None, plan: Plan) -> dict[str, Any]:
    reading = dict(plan.reading)
    if instance is not None:
        reading["instance"] = instance
    row: dict[str, Any] = {"instance": instance}
    log = None
    try:
        loaded = load_logs([path], reading, settings=plan.settings)
        log = loaded.log
        row.update(log_columns(log, hint))
        result = calibrate(loaded, plan.settings)
        row.update(result_columns(result, log.magnetometer_units, row))
        row["notes"] = [*(note.split(": ", 1)[-1] for note in loaded.notes), *result.notes]
        row["error"] = None
    except Exception as exc:  # every failure is recorded; none stops the batch (Expired passes through)
        row["error"] = _error_text(exc)
        row.setdefault("vehicle", hint)
        row.setdefault("vehicle_source", "path" if hint else None)
    if log is not None and plan.keep_samples > 0 and plan.settings.sensor == "magnetometer":
        streamed = loaded.moments
        row.update(
            merge_columns(log, streamed if streamed is not None else moments_of(log.magnetometer), plan.keep_samples)
        )
    return row


def process_log(log_file: LogFile, plan: Plan, done: frozenset[str] | set[str] = frozenset()) -> Outcome:
    """Hash ``log_file``; when the hash is in ``done`` say so, else calibrate each of its
    instances (one row each, an ``error`` row when it cannot be read)."""
    path = log_file.path
    started = time.perf_counter()
    identity: dict[str, Any] = {
        "path": path,
        "name": os.path.basename(os.path.normpath(path)),
        "size_bytes": log_file.size,
        "mtime_ns": log_file.mtime_ns,
        "modified_utc": datetime.datetime.fromtimestamp(log_file.mtime_ns / 1e9, datetime.timezone.utc),
    }
    try:
        digest = content_hash(path)
    except OSError as exc:
        rows = ({**identity, "content_hash": None, "error": f"cannot read {path}: {exc.strerror}"},)
        return Outcome(log_file, None, _finished(rows, plan, started))
    if digest in done:
        return Outcome(log_file, digest, skipped=True)
    identity["content_hash"] = digest
    seconds = plan.seconds if plan.seconds is not None else limit_seconds(path) + FIT_SECONDS
    rows: list[dict[str, Any]] = []
    try:
        with deadline(seconds):
            format_name, instances = instances_of(path, plan.reading)
            identity["format"] = format_name
            for instance in instances:
                rows.append({**identity, **_instance_row(path, log_file.vehicle, format_name, instance, plan)})
    except Expired:
        message = (
            f"{path}: reading and calibrating it did not finish within {seconds:.0f} s; the file is damaged in a "
            "way that makes the parser loop (check it, or re-download/re-export the log)"
        )
        rows = [{**identity, "error": message}]
    except Exception as exc:  # listing the instances failed: the log is unreadable
        rows = [{**identity, "error": _error_text(exc)}]
    for row in rows:
        row.setdefault("vehicle", log_file.vehicle)
        row.setdefault("vehicle_source", "path" if log_file.vehicle else None)
    return Outcome(log_file, digest, _finished(rows, plan, started))


def _finished(rows: Sequence[dict[str, Any]], plan: Plan, started: float) -> tuple[dict[str, Any], ...]:
    from .. import __version__

    stamp = {
        "settings": plan.fingerprint,
        "rumbo_version": __version__,
        "processed_utc": datetime.datetime.now(datetime.timezone.utc),
        "seconds": time.perf_counter() - started,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    return tuple({**row, **stamp} for row in rows)


def process_logs(logs: Sequence[LogFile], plan: Plan, done: frozenset[str] | set[str] = frozenset()) -> list[Outcome]:
    """:func:`process_log` for each of ``logs`` (a task's share of the batch)."""
    return [process_log(log_file, plan, done) for log_file in logs]
