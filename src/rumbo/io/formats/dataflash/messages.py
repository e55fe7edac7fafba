"""Reading the messages of an ArduPilot DataFlash log that rumbo uses, through ``pymavlink``.

Message and field names are ArduPilot's (``libraries/*/LogStructure.h``); pymavlink
applies the format's scale (``c`` centi-units, ``L`` 1e-7 degrees) to binary logs, and
text logs hold the scaled values. One pass over the log collects, per message type, the
fields in :data:`FIELDS` of instance 0 (the compass instance asked for, for ``MAG``), the
parameters (``PARM``) and the text messages (``MSG``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import os
import sys

import numpy as np

from ...._optional import require
from ....errors import FileFormatError, one_line
from .correction import correction_matrix

__all__ = ["FIELDS", "Collected", "open_log", "collect", "compass_instances"]

#: Message type → the fields kept, in order (older names of a field after a ``|``).
FIELDS = {
    "IMU": ("TimeUS", "AccX", "AccY", "AccZ", "GyrX", "GyrY", "GyrZ"),
    "ACC": ("TimeUS", "AccX", "AccY", "AccZ"),
    "ATT": ("TimeUS", "Roll", "Pitch", "Yaw"),
    "AHR2": ("TimeUS", "Roll", "Pitch", "Yaw"),
    "XKQ": ("TimeUS", "Q1", "Q2", "Q3", "Q4"),
    "NKQ": ("TimeUS", "Q1", "Q2", "Q3", "Q4"),
    "GPS": ("TimeUS", "Status", "GMS", "GWk", "Lat", "Lng", "Alt"),
    "BAT": ("TimeUS", "Curr"),
    "CURR": ("TimeUS", "Curr"),
    "CTUN": ("TimeUS", "ThO|ThrOut"),
    "RCOU": ("TimeUS", *(f"C{k}" for k in range(1, 15))),
    "XKF4": ("TimeUS", "SS", "FS"),
    "NKF4": ("TimeUS", "SS", "FS"),
}
#: Numbered message names of older logs → (type, instance).
_NUMBERED = {
    "MAG2": ("MAG", 1),
    "MAG3": ("MAG", 2),
    "IMU2": ("IMU", 1),
    "IMU3": ("IMU", 2),
    "ACC1": ("ACC", 0),
    "ACC2": ("ACC", 1),
    "GPS2": ("GPS", 1),
    "XKQ1": ("XKQ", 0),
    "XKQ2": ("XKQ", 1),
    "NKQ1": ("NKQ", 0),
    "NKQ2": ("NKQ", 1),
    "BAT2": ("BAT", 1),
    "CURR2": ("CURR", 1),
}
#: Fields that hold an instance number: sensors (I), batteries (Instance, Inst), EKF cores (C).
_INSTANCE_FIELDS = ("I", "Instance", "Inst", "C")
_OFFSET_FIELDS = ("OfsX", "OfsY", "OfsZ", "MOX", "MOY", "MOZ")


@dataclasses.dataclass
class Collected:
    """What one pass over a log found."""

    parameters: dict[str, float] = dataclasses.field(default_factory=dict)
    seen_matrix: bool = False
    magnetometer: list[tuple] = dataclasses.field(default_factory=list)
    matrices: list[np.ndarray] = dataclasses.field(default_factory=list)
    rows: dict[str, list[tuple]] = dataclasses.field(default_factory=dict)
    #: Message type → (columns, format characters) of its FMT definition.
    formats: dict[str, tuple[list[str], str]] = dataclasses.field(default_factory=dict)
    #: Message types whose fields could not be read (damaged definitions).
    damaged: set[str] = dataclasses.field(default_factory=set)
    texts: list[str] = dataclasses.field(default_factory=list)


@contextlib.contextmanager
def _silent_stderr_fd():
    """Silence file descriptor 2: pymavlink's compiled indexer (dfindexer) prints "bad header"
    lines for every damaged byte straight to it, past ``sys.stderr``."""
    try:
        saved = os.dup(2)
    except OSError:  # no descriptor 2 (embedded interpreters): nothing to silence
        yield
        return
    try:
        with open(os.devnull, "w") as sink:
            sys.stderr.flush()
            os.dup2(sink.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def open_log(path: str | os.PathLike[str]):
    """A pymavlink reader of the binary or text log at ``path``."""
    require("pymavlink", "dataflash", "reading ArduPilot DataFlash logs")
    from pymavlink import DFReader

    if not os.path.isfile(path):
        raise FileFormatError(f"log {path} does not exist; check the path")
    with open(path, "rb") as stream:
        head = stream.read(2)
    kind = DFReader.DFReader_binary if head == b"\xa3\x95" else DFReader.DFReader_text
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), _silent_stderr_fd():
            return kind(str(path))
    except Exception as exc:  # pymavlink raises several types for a damaged file
        raise FileFormatError(f"{path} is not a readable DataFlash log ({one_line(exc)}); check --format") from None


def _kind_and_instance(message) -> tuple[str, int]:
    name = message.get_type()
    if name in _NUMBERED:
        return _NUMBERED[name]
    for field in _INSTANCE_FIELDS:
        if field in message.fmt.colhash:
            value = getattr(message, field, None)
            try:
                return name, int(value)
            except (TypeError, ValueError, OverflowError):
                return name, -1
    return name, 0


def _stamp_us(message):
    """``TimeUS``, or ``TimeMS`` × 1000 in logs older than ArduPilot 3.3."""
    if "TimeUS" in message.fmt.colhash or "TimeMS" not in message.fmt.colhash:
        return message.TimeUS
    return message.TimeMS * 1000


def _field(message, names: str):
    if names == "TimeUS":
        return _stamp_us(message)
    for name in names.split("|"):
        if name in message.fmt.colhash:
            return getattr(message, name)
    return None


def _take(found: Collected, kind: str, message) -> None:
    if kind not in found.formats:
        found.formats[kind] = (list(message.fmt.columns), str(message.fmt.format))
    try:
        found.rows.setdefault(kind, []).append(tuple(_field(message, names) for names in FIELDS[kind]))
    except Exception:  # a damaged definition (fewer values than columns): that signal is left out
        found.damaged.add(kind)


def collect(reader, instance: int) -> Collected:
    """One pass over the log: compass ``instance`` with the correction matrix in force at
    each sample, instance 0 of every type in :data:`FIELDS`, parameters and texts."""
    suffix = "" if instance == 0 else str(instance + 1)
    found = Collected()
    kinds = ["PARM", "MSG", "MAG", *FIELDS, *_NUMBERED]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        while True:
            message = reader.recv_match(type=kinds)
            if message is None:
                break
            kind, number = _kind_and_instance(message)
            if kind == "PARM":
                name = str(message.Name)
                found.parameters[name] = float(message.Value)
                found.seen_matrix |= name.startswith((f"COMPASS_DIA{suffix}_", f"COMPASS_ODI{suffix}_"))
            elif kind == "MSG":
                found.texts.append(str(getattr(message, "Message", "")))
            elif kind == "MAG":
                if number == instance:
                    field = (_stamp_us(message), message.MagX, message.MagY, message.MagZ)
                    found.magnetometer.append(field + tuple(getattr(message, name, 0.0) for name in _OFFSET_FIELDS))
                    found.matrices.append(correction_matrix(found.parameters, suffix))
            elif kind in FIELDS and number == 0:
                _take(found, kind, message)
    return found


def compass_instances(reader, path: str | os.PathLike[str]) -> tuple[int, ...]:
    """The compass instances with ``MAG`` messages in the log ``reader`` reads, in order."""
    found: set[int] = set()
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), _silent_stderr_fd():
            while (message := reader.recv_match(type=["MAG", "MAG2", "MAG3"])) is not None:
                found.add(_kind_and_instance(message)[1])
    except Exception as exc:  # pymavlink raises several types for a damaged file
        raise FileFormatError(
            f"{path}: the DataFlash log is damaged ({one_line(exc)}); nothing usable was read"
        ) from None
    return tuple(sorted(found - {-1}))
