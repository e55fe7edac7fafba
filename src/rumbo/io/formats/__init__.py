"""One reader per log format, and which reader reads a file.

Each module or package here reads one format into a :class:`~rumbo.io.log.SensorLog`:
:mod:`~rumbo.io.formats.delimited` (CSV/TSV/whitespace text),
:mod:`~rumbo.io.formats.mongoose`, :mod:`~rumbo.io.formats.uquad`,
:mod:`~rumbo.io.formats.motioncal` (a serial line format, for live capture),
:mod:`~rumbo.io.formats.hdf5`, :mod:`~rumbo.io.formats.ulog`,
:mod:`~rumbo.io.formats.dataflash`, :mod:`~rumbo.io.formats.ros2` and
:mod:`~rumbo.io.formats.matlab` (``.mat``, v5 and v7.3). This module picks
the reader: the ``format`` given, else the first bytes, else the extension; readers are
imported only when used. The plumbing they share (units, frames, resampling, atomic
reads) stays in :mod:`rumbo.io`.
"""

from __future__ import annotations

import importlib
import os
import re
from collections.abc import Callable
from pathlib import Path

from ...errors import FileFormatError

__all__ = ["FORMATS", "EXTENSIONS", "detect_format", "detect_format_and_reason", "reader", "sniff"]

#: Format name → (module, function) of its reader, imported only when used.
FORMATS: dict[str, tuple[str, str]] = {
    "csv": ("delimited", "read_delimited"),
    "mongoose": ("mongoose", "read_mongoose"),
    "uquad": ("uquad", "read_uquad"),
    "hdf5": ("hdf5", "read_hdf5"),
    "ulog": ("ulog", "read_ulog"),
    "dataflash": ("dataflash", "read_dataflash"),
    "ros2": ("ros2", "read_ros2"),
    "matlab": ("matlab", "read_matlab"),
}

#: File extension → format name (``.log`` and ``.txt`` are looked at before deciding).
EXTENSIONS = {
    ".csv": "csv",
    ".tsv": "csv",
    ".txt": "csv",
    ".h5": "hdf5",
    ".hdf5": "hdf5",
    ".ulg": "ulog",
    ".bin": "dataflash",
    ".mcap": "ros2",
    ".db3": "ros2",
    ".mat": "matlab",
}


#: A Mongoose / Razor AHRS line: ``!`` and a label, or ``!,`` and a sensor label when PRINT_EULER is off.
_MONGOOSE = re.compile(rb"(^|\n)!(ANG:|,?(SEN|RAW|AN|DCM):)")


def _sniff_text(path: Path) -> str | None:
    try:
        with open(path, "rb") as stream:
            head = stream.read(4096)
    except OSError:
        return None
    return sniff(head)


def sniff(head: bytes) -> str | None:
    """The format the first bytes of a file look like, or None (then: the extension, else CSV).

    Examples
    --------
    >>> sniff(b"\\x89HDF\\r\\n"), sniff(b"!,RAW:,1,2,3,4,5,6,7,8,9\\r\\n"), sniff(b"mx,my,mz\\n")
    ('hdf5', 'mongoose', None)
    >>> sniff(b"MATLAB 5.0 MAT-file, Platform: GLNXA64"), sniff(b"MATLAB 7.3 MAT-file, Platform: GLNXA64")
    ('matlab', 'matlab')
    """
    if head.startswith((b"MATLAB 5.0 MAT-file", b"MATLAB 7.3 MAT-file")):  # v7.3: the HDF5 file's userblock
        return "matlab"
    if head.startswith(b"ULog\x01\x12\x35"):
        return "ulog"
    if head.startswith(b"\xa3\x95"):
        return "dataflash"
    if head.startswith(b"\x89HDF"):
        return "hdf5"
    if head.startswith(b"FMT,") or b"\nFMT," in head:
        return "dataflash"
    if _MONGOOSE.search(head):
        return "mongoose"
    if head.startswith(b"A\t") or b"\nA\t" in head:
        return "uquad"
    return None


def detect_format(path: str | os.PathLike[str], format: str | None = None) -> str:
    """The format name for ``path``.

    Examples
    --------
    >>> detect_format("flight.ulg")
    'ulog'
    >>> detect_format("x.dat", "mongoose")
    'mongoose'
    """
    return _detect(path, format)[0]


def detect_format_and_reason(path: str | os.PathLike[str], format: str | None = None) -> tuple[str, str]:
    """:func:`detect_format`'s name and why it chose that reader, in words (``rumbo inspect``
    shows it), from one look at the file.

    Examples
    --------
    >>> detect_format_and_reason("flight.ulg"), detect_format_and_reason("x.dat", "mongoose")
    (('ulog', 'its extension .ulg'), ('mongoose', 'given (--format mongoose)'))
    """
    return _detect(path, format)


def _detect(path: str | os.PathLike[str], format: str | None) -> tuple[str, str]:
    if format is not None:
        name = format.lower()
        if name in ("tsv", "text"):
            name = "csv"
        if name in ("mcap", "rosbag", "ros"):
            name = "ros2"
        if name == "h5":
            name = "hdf5"
        if name == "mat":
            name = "matlab"
        if name not in FORMATS:
            raise FileFormatError(f"unknown log format {format!r}; use one of {', '.join(FORMATS)}")
        return name, f"given (--format {format})"
    source = Path(path)
    if source.is_dir():  # a rosbag2 folder (metadata.yaml + storage files)
        if not any(source.glob("metadata.yaml")) and not any(source.glob("*.mcap")) and not any(source.glob("*.db3")):
            contents = "is empty" if not any(source.iterdir()) else "holds no metadata.yaml, .mcap or .db3 file"
            raise FileFormatError(
                f"{source} is a folder and {contents}: give a log file, or a rosbag2 bag's folder (ros2 bag record)"
            )
        return "ros2", "a folder holding a rosbag2 bag"
    sniffed = _sniff_text(source)
    if sniffed == "hdf5" and source.suffix.lower() == ".mat":  # v7.3 written without MATLAB's userblock
        return "matlab", "HDF5's first bytes and the extension .mat: MATLAB v7.3"
    if sniffed is not None:
        return sniffed, f"its first bytes, {sniffed}'s signature"
    suffix = source.suffix.lower()
    if suffix in EXTENSIONS:
        return EXTENSIONS[suffix], f"its extension {suffix}"
    return "csv", "no known first bytes or extension: read as delimited text"


def reader(name: str) -> Callable:
    """The reader function of format ``name``."""
    module, function = FORMATS[name]
    return getattr(importlib.import_module(f"{__package__}.{module}"), function)
