"""Reading logs and writing outputs. Every reader returns a :class:`SensorLog`.

Formats: ``csv`` (CSV/TSV/whitespace text), ``mongoose`` (CKDevices Mongoose text),
``uquad`` (uQuad raw tab-separated), ``hdf5`` (BROAD layout), ``ulog`` (PX4),
``dataflash`` (ArduPilot ``.bin`` and text ``.log``) and ``ros2`` (rosbag2 folders,
``.mcap``, ``.db3``). The heavy ones need an extra: ``pip install 'rumbo[ulog]'`` ...
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Mapping
from typing import Any

from ..errors import FileFormatError
from .bounded import time_limit
from .delimited import format_delimited, read_delimited, write_delimited
from .formats import EXTENSIONS, FORMATS, detect_format, reader
from .log import SensorLog, join_logs
from .units import ACCELEROMETER_UNITS, MAGNETOMETER_UNITS, with_units

__all__ = [
    "SensorLog",
    "join_logs",
    "read_delimited",
    "format_delimited",
    "write_delimited",
    "read_log",
    "detect_format",
    "with_units",
    "FORMATS",
    "EXTENSIONS",
    "MAGNETOMETER_UNITS",
    "ACCELEROMETER_UNITS",
]


def read_log(
    path: str | os.PathLike[str],
    columns: Mapping[str, str] | None = None,
    format: str | None = None,
    *,
    units: str | None = None,
    accelerometer_units: str | None = None,
    **options: Any,
) -> SensorLog:
    """Read a log of raw samples, choosing the reader from ``format`` or the file.

    Parameters
    ----------
    path : path-like
        The log file (a folder for a rosbag2 bag).
    columns : mapping, optional
        Column roles for CSV (``{"mx": "MagX", ...}``); only the ``csv`` format takes it.
    format : str, optional
        One of :data:`FORMATS`; by default from the first bytes and the extension.
    units : str, optional
        Magnetometer unit: *declares* what a text log holds (``counts``, ``gauss``,
        ``mgauss``, ``uT``, ``nT``, ``T``), *converts* a log that records its unit.
    accelerometer_units : str, optional
        ``g`` or ``m/s2`` for text logs; known units are converted to g.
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
    name = detect_format(path, format)
    if columns and name != "csv":
        raise FileFormatError(f"--columns applies to CSV logs only; {path} is read as {name}")
    function = reader(name)
    accepted = inspect.signature(function).parameters
    for option in options:
        if option not in accepted:
            takers = [f for f in FORMATS if option in inspect.signature(reader(f)).parameters]
            raise FileFormatError(
                f"{option} applies to {', '.join(takers) or 'no'} logs only; {path} is read as {name}"
            )
    with time_limit(path, name):
        log = function(path, columns, **options) if name == "csv" else function(path, **options)
    return with_units(log, units, accelerometer_units)
