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

from ..errors import FileFormatError
from .bounded import time_limit
from .fields import GYROSCOPE_UNITS
from .formats import EXTENSIONS, FORMATS, detect_format, reader, sniff
from .formats.delimited import STDIN, format_delimited, log_columns, read_delimited, write_delimited
from .frames import TEXT_FORMATS, check_body_frame, in_body_frame
from .log import SensorLog, join_logs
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
    sensor : {"magnetometer", "accelerometer"}
        Which sensor the log must have: a CSV of ``ax, ay, az`` alone (or three bare
        columns) is an accelerometer log.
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
                           header_rows=header_rows, sensor=sensor, **options)  # fmt: skip
    name = detect_format(path, format)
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
    log = with_units(log, units, accelerometer_units)
    if name in TEXT_FORMATS:
        log = in_body_frame(log, body_frame)
        check_body_frame(log, body_frame)
    return log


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
