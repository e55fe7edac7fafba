"""Reading logs and writing outputs. Every reader returns a :class:`SensorLog`.

Formats, one reader each in :mod:`rumbo.io.formats`: ``csv`` (CSV/TSV/whitespace text),
``mongoose`` (CKDevices Mongoose text), ``uquad`` (uQuad raw tab-separated), ``hdf5``
(BROAD layout), ``ulog`` (PX4), ``dataflash`` (ArduPilot ``.bin`` and text ``.log``) and
``ros2`` (rosbag2 folders, ``.mcap``, ``.db3``) and ``matlab`` (``.mat`` v5 and v7.3). The heavy
ones need an extra:
``pip install 'rumbo[ulog]'`` ...
"""

from __future__ import annotations

import dataclasses
import inspect
import os
import sys
import tempfile
from collections.abc import Mapping
from typing import Any

from ..conventions import DEFAULT_REFERENCE_CONVENTION, ReferenceConvention
from ..errors import FileFormatError
from .bounded import time_limit
from .fields import GYROSCOPE_UNITS
from .formats import EXTENSIONS, FORMATS, detect_format, detect_format_and_reason, reader, sniff
from .formats.delimited import STDIN, format_delimited, log_columns, read_delimited, write_delimited
from .frames import TEXT_FORMATS, check_body_frame, in_body_frame
from .log import SensorLog, join_logs
from .reference import check_reference_convention, in_reference_convention, raw_reference
from .sensitivity import PARTS, parse_units
from .units import ACCELEROMETER_UNITS, MAGNETOMETER_UNITS, in_units_of, with_units

#: Formats read as named columns, which --columns maps.
_TABLE_FORMATS = ("csv", "matlab")

__all__ = [
    "SensorLog",
    "join_logs",
    "read_delimited",
    "format_delimited",
    "write_delimited",
    "log_columns",
    "read_log",
    "detect_format",
    "with_units",
    "in_units_of",
    "parse_units",
    "FORMATS",
    "EXTENSIONS",
    "MAGNETOMETER_UNITS",
    "ACCELEROMETER_UNITS",
    "GYROSCOPE_UNITS",
    "PARTS",
    "STDIN",
]


def read_log(
    path: str | os.PathLike[str],
    columns: Mapping[str, str] | None = None,
    format: str | None = None,
    *,
    units: str | None = None,
    accelerometer_units: str | None = None,
    gyroscope_units: str | None = None,
    body_frame: str | None = None,
    skip_rows: int | None = None,
    header_rows: int | None = None,
    sensor: str = "magnetometer",
    reference_convention: str | None = None,
    **options: Any,
) -> SensorLog:
    """Read a log of raw samples, choosing the reader from ``format`` or the file.

    Parameters
    ----------
    path : path-like
        The log file (a folder for a rosbag2 bag; ``"-"`` for standard input).
    columns : mapping, optional
        Column roles for CSV (``{"mx": "MagX", ...}``) and MATLAB files (``{"mx": "mag.2"}`` or
        ``{"mx": "mag(:,2)"}``); only the ``csv`` and ``matlab`` formats take it.
    format : str, optional
        One of :data:`FORMATS`; by default from the first bytes and the extension.
    units : str, optional
        Magnetometer unit: *declares* what a text log holds (``counts``, ``gauss``,
        ``mgauss``, ``uT``, ``nT``, ``T``; ``counts:0.15uT`` or ``counts:HMC5883L`` for counts
        of a known size, see :mod:`rumbo.io.sensitivity`), *converts* a log that records its unit.
    accelerometer_units : str, optional
        ``g`` or ``m/s2`` for text logs; known units are converted to g.
    gyroscope_units : {"rad/s", "deg/s"}, optional
        What a CSV log's gyroscope columns hold when the file does not say (default rad/s).
    body_frame : str, optional
        The body frame of a text log's vectors (``frd``, the default, ``flu``, ``enu``, ...;
        :func:`rumbo.conventions.body_frame_matrix`), turned into FRD. A text log's static
        accelerometer that contradicts it gives a :class:`~rumbo.errors.DataWarning`.
    skip_rows, header_rows : int, optional
        CSV: lines to skip before the header, and how many rows the header has.
    sensor : {"magnetometer", "accelerometer", "gyroscope"}
        Which sensor a table (CSV, MATLAB) must have: a CSV of ``ax, ay, az`` alone (or three
        bare columns) is an accelerometer log; a gyroscope's alone is read to merge on time
        (``--with``), its magnetometer NaN.
    reference_convention : str, optional
        Text logs: how the reference attitude columns are written, ``WORLD-BODY-ORDER-DIRECTION``
        (:meth:`rumbo.conventions.ReferenceConvention.parse`, default ``ned-BODY-wxyz-body2world``
        with BODY the ``body_frame``), or ``auto``: the one that fits the accelerometer and gyroscope
        (:mod:`rumbo.io.reference`). A reference that fits another convention better gives a
        :class:`~rumbo.errors.DataWarning` naming it.
    **options
        Passed to the reader (e.g. ``topic=`` for ``ros2``, ``instance=`` for
        ``ulog`` and ``dataflash``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "board.txt").write_text("!ANG:0,0,0,RAW:,0,0,256,0,0,0,1,2,3\\n")
    >>> log = read_log(folder / "board.txt", units="mgauss")
    >>> log.magnetometer, log.magnetometer_units
    (array([[1., 2., 3.]]), 'mgauss')
    """
    if str(path) == STDIN:
        return _read_stdin(columns, format, units=units, accelerometer_units=accelerometer_units,
                           gyroscope_units=gyroscope_units, body_frame=body_frame, skip_rows=skip_rows,
                           header_rows=header_rows, sensor=sensor, reference_convention=reference_convention,
                           **options)  # fmt: skip
    name, reason = detect_format_and_reason(path, format)  # one look at the file's first bytes
    if columns and name not in _TABLE_FORMATS:
        raise FileFormatError(f"--columns applies to CSV and MATLAB logs only; {path} is read as {name}")
    csv_options = {"skip_rows": skip_rows, "header_rows": header_rows, "gyroscope_units": gyroscope_units}
    for option, value in csv_options.items():
        takes = ("csv",) if option != "gyroscope_units" else _TABLE_FORMATS
        if value is not None and name not in takes:
            which = "CSV logs" if option != "gyroscope_units" else "CSV and MATLAB logs"
            raise FileFormatError(f"--{option.replace('_', '-')} applies to {which} only; {path} is read as {name}")
    if body_frame is not None and name not in TEXT_FORMATS:
        raise FileFormatError(
            f"--body-frame applies to text logs ({', '.join(TEXT_FORMATS)}); {path} is read as {name}, whose reader "
            "knows its frame"
        )
    if reference_convention is not None and name not in TEXT_FORMATS:
        raise FileFormatError(
            f"--reference-convention applies to text logs ({', '.join(TEXT_FORMATS)}); {path} is read as {name}, "
            "whose reader knows its reference's convention"
        )
    convention = None
    if reference_convention is not None and reference_convention.strip().lower() != "auto":
        convention = ReferenceConvention.parse(reference_convention)
    if name == "csv":
        options.update({key: value for key, value in csv_options.items() if value is not None}, sensor=sensor)
    if name == "matlab":
        options.update(sensor=sensor, **({"gyroscope_units": gyroscope_units} if gyroscope_units else {}))
    function = reader(name)
    accepted = inspect.signature(function).parameters
    for option in options:
        if option not in accepted:
            takers = [f for f in FORMATS if option in inspect.signature(reader(f)).parameters]
            raise FileFormatError(
                f"{option} applies to {', '.join(takers) or 'no'} logs only; {path} is read as {name}"
            )
    with time_limit(path, name):
        log = function(path, columns, **options) if name in _TABLE_FORMATS else function(path, **options)
    read_units = (log.magnetometer_units, log.accelerometer_units)
    log = with_units(log, units, accelerometer_units)
    if name in TEXT_FORMATS:
        log = in_body_frame(log, body_frame)
        check_body_frame(log, body_frame)
        log = _with_reference(log, convention, body_frame, auto=reference_convention is not None and convention is None)
    return dataclasses.replace(
        log,
        reading=_how_read(log, name, reason, read_units, units, accelerometer_units, body_frame),
    )


def _how_read(
    log: SensorLog,
    name: str,
    reason: str,
    read_units: tuple[str, str],
    units: str | None,
    accelerometer_units: str | None,
    body_frame: str | None,
) -> dict[str, str]:
    """:attr:`SensorLog.reading`: the reader's own decisions, with the format's and the
    units' and frame's that :func:`read_log` made."""
    reading = {"format": name, "format_by": reason, **log.reading}

    def unit_by(read: str, given: str | None, option: str, key: str) -> str:
        if given is not None:
            return f"given, {option} {given}" + (f"; converted from {read}" if read not in ("counts", given) else "")
        if key in reading:  # the reader's (a CSV header's unit) or the magnitude at rest's
            return reading[key]
        return f"the {name} file records it" if read != "counts" else "not known"

    if accelerometer_units is None and read_units[1] == "counts" and log.accelerometer_units != "counts":
        reading["accelerometer_units_by"] = "from its magnitude at rest"
    reading["magnetometer_units"] = log.magnetometer_units
    reading["magnetometer_units_by"] = unit_by(read_units[0], units, "--units", "magnetometer_units_by")
    if log.accelerometer is not None:
        reading["accelerometer_units"] = log.accelerometer_units
        reading["accelerometer_units_by"] = unit_by(
            read_units[1], accelerometer_units, "--accelerometer-units", "accelerometer_units_by"
        )
    if name in TEXT_FORMATS:
        reading["body_frame"] = (body_frame or "frd").lower()
        reading["body_frame_by"] = "given (--body-frame)" if body_frame else "the default for text logs"
    else:
        reading["body_frame"], reading["body_frame_by"] = "frd", f"the {name} reader turns its frame into FRD"
    return reading


def _with_reference(
    log: SensorLog, convention: ReferenceConvention | None, body_frame: str | None, *, auto: bool
) -> SensorLog:
    """A text log's reference turned into body FRD → NED from ``convention`` (checked against the
    sensors, :func:`rumbo.io.reference.check_reference_convention`); with ``auto``, from the
    convention that fits best."""
    if raw_reference(log) is None:
        return log
    log = _stating(log, convention, body_frame)
    fitting, _ = check_reference_convention(log, convention, body_frame, warn=not auto)
    if auto:
        chosen = fitting or DEFAULT_REFERENCE_CONVENTION.with_body(body_frame)
        how = "fits the accelerometer and gyroscope best" if fitting else "nothing to tell conventions apart: default"
        log = dataclasses.replace(log, notes=(*log.notes, f"reference convention {chosen.label()} ({how})"))
        return in_reference_convention(_stating(log, chosen, body_frame), chosen, body_frame)
    return in_reference_convention(log, convention, body_frame)


def _stating(log: SensorLog, convention: ReferenceConvention | None, body_frame: str | None) -> SensorLog:
    """``log`` with ``metadata["reference_convention"]``: how its reference was read."""
    label = (convention or DEFAULT_REFERENCE_CONVENTION).with_body(body_frame).label()
    return dataclasses.replace(log, metadata={**log.metadata, "reference_convention": label})


def _read_stdin(columns: Mapping[str, str] | None, format: str | None, **options: Any) -> SensorLog:
    """A log piped to standard input: a CSV parsed as text, any other format through a temporary file."""
    data = sys.stdin.buffer.read()
    if not data.strip():
        raise FileFormatError("standard input is empty; pipe a log into rumbo (or give a file)")
    name = detect_format("-", format) if format is not None else (sniff(data[:4096]) or "csv")
    with tempfile.TemporaryDirectory(prefix="rumbo-stdin-") as folder:
        path = os.path.join(folder, "standard input")
        with open(path, "wb") as stream:
            stream.write(data)
        try:
            log = read_log(path, columns, name, **options)
        except FileFormatError as exc:
            raise FileFormatError(str(exc).replace(path, "standard input")) from None
    notes = tuple(note.replace(path, "standard input") for note in log.notes)
    return dataclasses.replace(log, source="standard input", notes=notes)
