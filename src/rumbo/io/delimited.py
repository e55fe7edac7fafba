"""CSV / TSV logs: a header row naming the columns, or three bare numeric columns.

Columns are found by name, case-insensitively: ``mx, my, mz`` (also ``mag_x`` ...),
``ax, ay, az`` (also ``acc_x`` ...) and a time column ``t``/``time``/``timestamp``.
A file without a header must have exactly three numeric columns, read as the
magnetometer's x, y, z (the layout Magneto's users keep). ``columns`` overrides the
search with ``{"mx": "MagX", ...}`` or 1-based column numbers ``{"mx": "4", ...}``.
"""

from __future__ import annotations

import io
import os
import re
import warnings
from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import FileFormatError
from .atomic import open_atomic, read_text
from .log import SensorLog

__all__ = ["read_delimited", "parse_delimited", "format_delimited", "write_delimited", "ROLES"]

#: Column roles and the header names that fill them by default (lower case).
ROLES: dict[str, tuple[str, ...]] = {
    "mx": ("mx", "mag_x", "magx", "m_x"),
    "my": ("my", "mag_y", "magy", "m_y"),
    "mz": ("mz", "mag_z", "magz", "m_z"),
    "ax": ("ax", "acc_x", "accx", "a_x"),
    "ay": ("ay", "acc_y", "accy", "a_y"),
    "az": ("az", "acc_z", "accz", "a_z"),
    "t": ("t", "time", "t_s", "time_s", "timestamp"),
}
_VECTOR_ROLES = (("mx", "my", "mz"), ("ax", "ay", "az"))
#: Parse well-formed files with numpy's C reader first (the tests switch it off to compare).
_FAST = True
NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.IGNORECASE)


def read_delimited(
    path: str | os.PathLike[str],
    columns: Mapping[str, str] | None = None,
    *,
    magnetometer_units: str = "counts",
    accelerometer_units: str = "counts",
) -> SensorLog:
    """Read a CSV/TSV log into a :class:`SensorLog`.

    Raises :class:`~rumbo.errors.FileFormatError` with one sentence naming the problem
    (missing file, empty, binary, no magnetometer columns, text in a number column).
    """
    text = read_text(path, what="log")
    return parse_delimited(
        text,
        source=str(path),
        columns=columns,
        magnetometer_units=magnetometer_units,
        accelerometer_units=accelerometer_units,
    )


def split_fields(line: str, delimiter: str | None) -> list[str]:
    parts = line.split(delimiter) if delimiter else line.split()
    return [part.strip().strip('"').strip("'").strip() for part in parts]


def sniff_delimiter(line: str) -> str | None:
    for candidate in (",", "\t", ";"):
        if candidate in line:
            return candidate
    return None


def resolve_columns(
    header: list[str] | None, width: int, columns: Mapping[str, str] | None, source: str
) -> dict[str, int]:
    """Map roles to 0-based column indices."""
    lowered = [name.lower() for name in header] if header else None
    found: dict[str, int] = {}
    for role, spec in (columns or {}).items():
        if role not in ROLES:
            raise FileFormatError(f"unknown column role {role!r} in --columns; use {', '.join(ROLES)}")
        spec = str(spec).strip()
        if spec.isdigit():
            index = int(spec) - 1
            if not 0 <= index < width:
                raise FileFormatError(f"{source}: column {spec} for {role} does not exist (the file has {width})")
        elif lowered is not None and spec.lower() in lowered:
            if lowered.count(spec.lower()) > 1:
                raise FileFormatError(f"{source}: header has more than one column named {spec!r}; give its number")
            index = lowered.index(spec.lower())
        else:
            raise FileFormatError(f"{source}: no column named {spec!r} for {role}; header is {', '.join(header or [])}")
        found[role] = index
    if lowered is not None:
        for role, names in ROLES.items():
            if role in found:
                continue
            matches = [i for i, name in enumerate(lowered) if name in names]
            if len(matches) > 1:
                listed = ", ".join(header[i] for i in matches)  # type: ignore[index]
                raise FileFormatError(
                    f"{source}: columns {listed} could all be {role}; choose one with --columns {role}=NAME"
                )
            if matches:
                found[role] = matches[0]
    elif not columns:
        if width != 3:
            raise FileFormatError(
                f"{source}: no header row and {width} columns; add a header naming mx,my,mz "
                "or give --columns mx=N,my=N,mz=N (1-based)"
            )
        found = {"mx": 0, "my": 1, "mz": 2}
    missing = [role for role in ("mx", "my", "mz") if role not in found]
    if missing:
        header_text = ", ".join(header) if header else "(none)"
        raise FileFormatError(
            f"{source}: no magnetometer column {', '.join(missing)} (header: {header_text}); "
            "name them mx,my,mz or map them with --columns mx=COL,my=COL,mz=COL"
        )
    for group in _VECTOR_ROLES[1:]:
        present = [role for role in group if role in found]
        if present and len(present) != 3:
            raise FileFormatError(
                f"{source}: accelerometer columns incomplete (found {', '.join(present)}); give all of ax,ay,az or none"
            )
    return found


def _first_bad_line(rows: Sequence[tuple[int, list[str]]], indices: Sequence[int], width: int, source: str) -> None:
    for number, fields in rows:
        if len(fields) != width:
            raise FileFormatError(f"{source}: line {number} has {len(fields)} fields, the header has {width}")
        for index in indices:
            if not NUMBER.match(fields[index]):
                raise FileFormatError(
                    f"{source}: line {number}, column {index + 1}: {fields[index][:40]!r} is not a number"
                )


def _fast_table(lines: Sequence[tuple[int, str]], delimiter: str | None, width: int) -> np.ndarray | None:
    """Every column of well-formed numeric rows, parsed by numpy's C reader; None when any
    row is not plain numbers of the right width (the careful path then names the problem)."""
    body = io.StringIO("\n".join(line for _, line in lines))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # e.g. an empty body: take the careful path
            table = np.loadtxt(body, delimiter=delimiter, dtype=np.float64, comments=None, ndmin=2, quotechar='"')
    except (ValueError, TypeError, UserWarning):
        return None
    return table if table.shape == (len(lines), width) else None


def parse_delimited(
    text: str,
    *,
    source: str = "log",
    columns: Mapping[str, str] | None = None,
    magnetometer_units: str = "counts",
    accelerometer_units: str = "counts",
) -> SensorLog:
    """Parse the text of a CSV/TSV log (see :func:`read_delimited`).

    Examples
    --------
    >>> log = parse_delimited("MX,MY,MZ,label\\n1,2,3,a\\n4,5,6,b\\n")
    >>> log.magnetometer
    array([[1., 2., 3.],
           [4., 5., 6.]])
    """
    numbered = [
        (number, line)
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not numbered:
        raise FileFormatError(f"{source} has no data lines; record some samples first")
    delimiter = sniff_delimiter(numbered[0][1])
    first = split_fields(numbered[0][1], delimiter)
    has_header = not all(NUMBER.match(field) for field in first)
    header = first if has_header else None
    data_lines = numbered[1:] if has_header else numbered
    if not data_lines:
        raise FileFormatError(f"{source} has a header but no data rows; record some samples first")
    width = len(first)
    roles = resolve_columns(header, width, columns, source)
    fast = _fast_table(data_lines, delimiter, width) if _FAST else None
    if fast is not None:  # every column a number on every row: the common case, at C speed
        table, used_columns = fast, list(range(width))
    else:
        rows = [(number, split_fields(line, delimiter)) for number, line in data_lines]
        _first_bad_line(rows, sorted(set(roles.values())), width, source)
        used_columns = sorted(set(roles.values()))
        table = np.array([[fields[i] for i in used_columns] for _, fields in rows], dtype=np.float64)
    position = {index: k for k, index in enumerate(used_columns)}

    def take(names: Sequence[str]) -> np.ndarray:
        return np.ascontiguousarray(table[:, [position[roles[name]] for name in names]])

    line_numbers = np.array([number for number, _ in data_lines])
    magnetometer = take(("mx", "my", "mz"))
    bad = ~np.isfinite(magnetometer).all(axis=1)
    if bad.any():
        raise FileFormatError(
            f"{source}: {int(bad.sum())} rows have NaN or infinite magnetometer values "
            f"(first at line {line_numbers[bad][0]}); remove or repair them"
        )
    accelerometer = take(("ax", "ay", "az")) if "ax" in roles else None
    time = take(("t",))[:, 0] if "t" in roles else None
    extra: dict[str, np.ndarray] = {}
    if header is not None:
        used = set(roles.values())
        for index, name in enumerate(header):
            if index in used or not name:
                continue
            if fast is not None:
                extra[name] = table[:, index].copy()
                continue
            values = [fields[index] if index < len(fields) else "" for _, fields in rows]
            if all(NUMBER.match(value) for value in values):
                extra[name] = np.array([float(value) for value in values])
    return SensorLog(
        magnetometer=magnetometer,
        accelerometer=accelerometer,
        time=time,
        extra=extra,
        magnetometer_units=magnetometer_units,
        accelerometer_units=accelerometer_units,
        source=source,
    )


def format_delimited(columns: Mapping[str, np.ndarray]) -> str:
    """Named columns as CSV text with a header row."""
    names = list(columns)
    table = np.column_stack([np.asarray(columns[name], dtype=float) for name in names])
    buffer = io.StringIO()
    np.savetxt(buffer, table, delimiter=",", fmt="%.10g", header=",".join(names), comments="")
    return buffer.getvalue()


def write_delimited(path: str | os.PathLike[str], columns: Mapping[str, np.ndarray]) -> None:
    """Write named columns as CSV with a header, atomically."""
    text = format_delimited(columns)
    with open_atomic(path) as stream:
        stream.write(text)
