"""CSV / TSV logs as instruments write them: header rows naming the columns, or bare numbers.

Columns are found by name (:mod:`rumbo.io.columns`): ``mx, my, mz`` (also ``mag_x``,
``MagX``, ``Magnetometer X`` ...), ``ax, ay, az``, ``gx, gy, gz``, ``t``/``time``, and the
other roles there. A file without a header must have exactly three numeric columns, read
as the magnetometer's x, y, z (the layout Magneto's users keep; the accelerometer's for an
accelerometer log). ``columns`` overrides the search with ``{"mx": "MagX", ...}`` or
1-based column numbers ``{"mx": "4", ...}``.

What instruments add is taken as it comes:

- **comment lines** starting with ``#``, ``%`` or ``//``, and blank lines, are skipped;
- **lines before the header** (a title, ``key: value`` lines) of another width than the
  data are skipped when a header follows them (a note says so); ``skip_rows`` skips a
  given number of lines first;
- **several header rows**: a row of units (``s,uT,uT,uT``) gives each column its unit; a
  row of axis names under grouped headings (``Time (s);IMU Acceleration;;`` over
  ``;x;y;z``) is joined to them (``IMU Acceleration x``); ``header_rows`` says how many
  when they cannot be told from the data;
- **units** in the header (``Time (s)``, ``mx [uT]``, ``mag_x_ut``) or the units row:
  the magnetometer's becomes the log's unit, the others are converted (ms to s, m/s² to g,
  deg/s to rad/s, ...);
- **a trailing delimiter** at the end of every line.
"""

from __future__ import annotations

import dataclasses
import io
import os
import re
import sys
import warnings
from collections import Counter
from collections.abc import Mapping, Sequence

import numpy as np

from ...errors import FileFormatError
from ..atomic import open_atomic, read_text
from ..columns import GROUPS, NEED_OF_SENSOR, columns_reading, is_unit, resolve_columns
from ..fields import log_from_columns
from ..log import SensorLog, signal_columns

__all__ = [
    "read_delimited",
    "parse_delimited",
    "format_delimited",
    "write_delimited",
    "log_columns",
    "STDIN",
    "NUMBER",
]

#: Parse well-formed files with numpy's C reader first (the tests switch it off to compare).
_FAST = True
NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.IGNORECASE)
#: The path that means standard input.
STDIN = "-"
_COMMENTS = ("#", "%", "//")
#: Most header rows found without ``header_rows``.
_MOST_HEADER_ROWS = 3
#: Lines looked at to find the header.
_HEAD_LINES = 64
#: Lines looked at to find the delimiter.
_SNIFF_LINES = 8


def read_delimited(
    path: str | os.PathLike[str],
    columns: Mapping[str, str] | None = None,
    *,
    magnetometer_units: str = "counts",
    accelerometer_units: str = "counts",
    gyroscope_units: str | None = None,
    skip_rows: int = 0,
    header_rows: int | None = None,
    sensor: str = "magnetometer",
) -> SensorLog:
    """Read a CSV/TSV log (``"-"``: standard input) into a :class:`SensorLog`.

    Raises :class:`~rumbo.errors.FileFormatError` with one sentence naming the problem
    (missing file, empty, binary, no magnetometer columns, text in a number column).
    """
    if str(path) == STDIN:
        text, source = sys.stdin.read(), "standard input"
    else:
        text, source = read_text(path, what="log"), str(path)
    return parse_delimited(
        text,
        source=source,
        columns=columns,
        magnetometer_units=magnetometer_units,
        accelerometer_units=accelerometer_units,
        gyroscope_units=gyroscope_units,
        skip_rows=skip_rows,
        header_rows=header_rows,
        sensor=sensor,
    )


def split_fields(line: str, delimiter: str | None) -> list[str]:
    parts = line.split(delimiter) if delimiter else line.split()
    return [part.strip().strip('"').strip("'").strip() for part in parts]


def sniff_delimiter(line: str, *more: str) -> str | None:
    """The delimiter of ``line`` (and of ``more`` lines: the one most of them hold), else None (blanks).

    Examples
    --------
    >>> sniff_delimiter("Logger v2 export", "t;mx;my;mz", "0;1,5;2;3"), sniff_delimiter("1 2 3")
    (';', None)
    """
    lines = (line, *more)
    counts = [(sum(candidate in text for text in lines), candidate) for candidate in (",", "\t", ";")]
    best = max(counts, key=lambda item: item[0])  # the first of the most common
    return best[1] if best[0] else None


def _is_data(fields: Sequence[str]) -> bool:
    return any(NUMBER.match(field) for field in fields)


def _without_trailing_delimiter(lines: list[tuple[int, str]], delimiter: str | None) -> list[tuple[int, str]]:
    """The lines without the delimiter most of them end with (an empty last column)."""
    if delimiter is None:
        return lines
    ending = sum(1 for _, line in lines if line.rstrip().endswith(delimiter))
    if ending * 2 <= len(lines):
        return lines
    return [(n, line.rstrip()[: -len(delimiter)] if line.rstrip().endswith(delimiter) else line) for n, line in lines]


def _fit_header_row(fields: list[str], width: int) -> list[str] | None:
    """A header row of ``width`` cells: as it is, with empty cells past ``width`` taken off (a
    delimiter the data rows lack), or padded with empty cells; None when it names more columns."""
    if len(fields) > width:
        return fields[:width] if not any(fields[width:]) else None
    return fields + [""] * (width - len(fields))


def _layout(
    head: list[list[str]], numbers: Sequence[int], header_rows: int | None, source: str
) -> tuple[int, int, int]:
    """(lines before the header, header rows, width) of the first lines of a table
    (``numbers``: their line numbers in the file). Header rows are fitted to the data's width
    in place (:func:`_fit_header_row`)."""
    if header_rows is not None:
        return _given_layout(head, numbers, header_rows, source)
    widths = Counter(len(fields) for fields in head if _is_data(fields))
    if not widths:
        raise FileFormatError(f"{source} has a header but no data rows; record some samples first")
    width = widths.most_common(1)[0][0]
    first = next(k for k, fields in enumerate(head) if len(fields) == width and _is_data(fields))
    start = first
    while start > 0 and not _is_data(head[start - 1]):
        fitted = _fit_header_row(head[start - 1], width) if len(head[start - 1]) > width else None
        if len(head[start - 1]) != width and fitted is None:
            break
        if fitted is not None:  # the header rows end in a delimiter the data rows lack
            head[start - 1] = fitted
        start -= 1
    if start and start == first:
        last = head[first - 1]
        raise FileFormatError(
            f"{source}: line {numbers[first - 1]} ({len(last)} field{'s' if len(last) != 1 else ''}: "
            f"{', '.join(last)[:60]!r}) is not data, and the data rows have {width} fields; if it is the header, "
            f"make it name {width} columns, else skip the {first} line{'s' if first > 1 else ''} before the data "
            f"with --skip-rows {numbers[first - 1]}"
        )
    if first - start > _MOST_HEADER_ROWS:
        raise FileFormatError(
            f"{source}: {first - start} text rows before the data; give --header-rows N (the rows that name the "
            "columns) and --skip-rows M (lines to skip before them)"
        )
    return start, first - start, width


def _given_layout(head: list[list[str]], numbers: Sequence[int], header_rows: int, source: str) -> tuple[int, int, int]:
    """The layout of ``--header-rows N``: N header rows, then data (each problem one sentence
    naming the line and the option that reads it)."""
    if header_rows < 0 or header_rows >= len(head):
        raise FileFormatError(f"{source}: --header-rows {header_rows} leaves no data row")
    data = head[header_rows]
    width = len(data)
    if not _is_data(data):
        rows = next((k for k in range(header_rows + 1, len(head)) if _is_data(head[k])), None)
        hint = f"; the data start at line {numbers[rows]}: give --header-rows {rows}" if rows is not None else ""
        raise FileFormatError(
            f"{source}: line {numbers[header_rows]} ({', '.join(data)[:60]!r}) is not data, but --header-rows "
            f"{header_rows} makes it the first data row{hint} (or --skip-rows for lines before the header)"
        )
    for k in range(header_rows):
        cells = [cell for cell in head[k] if cell]
        if cells and all(NUMBER.match(cell) for cell in cells):
            rows = next((j for j in range(header_rows) if _is_data(head[j])), k)
            raise FileFormatError(
                f"{source}: line {numbers[k]} ({', '.join(head[k])[:60]!r}) is data, but --header-rows {header_rows} "
                f"makes it a header row; give --header-rows {rows}"
            )
        fitted = _fit_header_row(head[k], width)
        if fitted is None:
            raise FileFormatError(
                f"{source}: header line {numbers[k]} names {len(head[k])} columns, but the data rows (from line "
                f"{numbers[header_rows]}) have {width} fields; give --skip-rows {numbers[k]} if it is not part of "
                f"the header, or --header-rows {header_rows - k - 1 if header_rows - k - 1 > 0 else 0} "
                "for fewer header rows"
            )
        head[k] = fitted
    return 0, header_rows, width


def _header(rows: list[list[str]]) -> tuple[list[str], list[str] | None]:
    """Column names and units (None without a units row) of header rows of equal width.

    Examples
    --------
    >>> _header([["Time (s)", "IMU Acceleration", "", ""], ["", "x", "y", "z"]])
    (['Time (s)', 'IMU Acceleration x', 'IMU Acceleration y', 'IMU Acceleration z'], None)
    >>> _header([["t", "mx", "my", "mz"], ["s", "uT", "uT", "uT"]])
    (['t', 'mx', 'my', 'mz'], ['s', 'uT', 'uT', 'uT'])
    """
    units = None
    names_rows = [rows[0]]
    for row in rows[1:]:
        cells = [cell for cell in row[1:] if cell]  # the first cell may label the row ("unit", "[s]")
        if units is None and cells and all(is_unit(cell) for cell in cells):
            units = row
        else:
            names_rows.append(row)
    headings = list(rows[0])
    if len(names_rows) > 1:  # grouped headings: each spans the empty cells after it
        for k in range(1, len(headings)):
            headings[k] = headings[k] or headings[k - 1]
    names = [
        " ".join(part for part in (headings[k], *(row[k] for row in names_rows[1:])) if part)
        for k in range(len(headings))
    ]
    return names, units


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
    gyroscope_units: str | None = None,
    skip_rows: int = 0,
    header_rows: int | None = None,
    sensor: str = "magnetometer",
) -> SensorLog:
    """Parse the text of a CSV/TSV log (see :func:`read_delimited` and the module notes).

    Examples
    --------
    >>> log = parse_delimited("MX,MY,MZ,label\\n1,2,3,a\\n4,5,6,b\\n")
    >>> log.magnetometer
    array([[1., 2., 3.],
           [4., 5., 6.]])
    >>> parse_delimited("# logger v2\\nt,mx,my,mz,\\nms,uT,uT,uT,\\n0,20,0,40,\\n10,21,0,40,\\n").time
    array([0.  , 0.01])
    """
    if skip_rows < 0:
        raise FileFormatError(f"--skip-rows must be 0 or more; got {skip_rows}")
    numbered = [
        (number, line)
        for number, line in enumerate(text.splitlines(), start=1)
        if number > skip_rows and line.strip() and not line.lstrip().startswith(_COMMENTS)
    ]
    if not numbered:
        raise FileFormatError(f"{source} has no data lines; record some samples first")
    delimiter = sniff_delimiter(*(line for _, line in numbered[:_SNIFF_LINES]))
    numbered = _without_trailing_delimiter(numbered, delimiter)
    head = [split_fields(line, delimiter) for _, line in numbered[:_HEAD_LINES]]
    preamble, rows_of_header, width = _layout(head, [n for n, _ in numbered[:_HEAD_LINES]], header_rows, source)
    notes = []
    if preamble:
        notes.append(f"skipped {preamble} line{'s' if preamble > 1 else ''} before the header (lines "
                     f"{numbered[0][0]}-{numbered[preamble - 1][0]})")  # fmt: skip
    header, units_row = _header(head[preamble : preamble + rows_of_header]) if rows_of_header else (None, None)
    data_lines = numbered[preamble + rows_of_header :]
    if not data_lines:
        raise FileFormatError(f"{source} has a header but no data rows; record some samples first")
    roles, units = resolve_columns(header, width, columns, source, need=NEED_OF_SENSOR[sensor])
    if units_row is not None:
        units.update(
            {role: units_row[index] for role, index in roles.items() if index < len(units_row) and units_row[index]}
        )
    if "qw" in roles and "reference_qw" in roles:  # the reference is the attitude; the estimate stays a column
        for role in GROUPS["attitude"]:
            del roles[role]
    fast = _fast_table(data_lines, delimiter, width) if _FAST else None
    if fast is not None:  # every column a number on every row: the common case, at C speed
        table, used_columns = fast, list(range(width))
    else:
        rows = [(number, split_fields(line, delimiter)) for number, line in data_lines]
        _first_bad_line(rows, sorted(set(roles.values())), width, source)
        used_columns = sorted(set(roles.values()))
        table = np.array([[fields[i] for i in used_columns] for _, fields in rows], dtype=np.float64).reshape(
            len(rows), len(used_columns)
        )
    position = {index: k for k, index in enumerate(used_columns)}

    def take(names: Sequence[str]) -> np.ndarray:
        return np.ascontiguousarray(table[:, [position[roles[name]] for name in names]])

    extra: dict[str, np.ndarray] = {}
    if "reference_qw" in roles:  # also a column, where rumbo evaluate and reports found it before SensorLog.attitude
        extra.update({role: take((role,))[:, 0] for role in GROUPS["reference attitude"]})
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
    log = log_from_columns(
        take,
        roles,
        units,
        source=source,
        extra=extra,
        magnetometer_units=magnetometer_units,
        accelerometer_units=accelerometer_units,
        gyroscope_units=gyroscope_units,
        rows=len(data_lines),
    )
    reading = _how_read(roles, header, columns, units, delimiter, preamble + skip_rows, rows_of_header)
    return dataclasses.replace(log, notes=(*notes, *log.notes), reading=reading)


def _how_read(
    roles: Mapping[str, int],
    header: Sequence[str] | None,
    columns: Mapping[str, str] | None,
    units: Mapping[str, str],
    delimiter: str | None,
    skipped: int,
    header_rows: int,
) -> dict[str, str]:
    """What the CSV reader decided (:attr:`rumbo.io.SensorLog.reading`)."""
    reading = columns_reading(roles, header, columns, units)
    reading["delimiter"] = {None: "whitespace", ",": "comma", ";": "semicolon", "\t": "tab"}.get(
        delimiter, repr(delimiter)
    )
    reading["header"] = f"{header_rows} row{'s' if header_rows != 1 else ''} after {skipped} skipped line" + (
        "s" if skipped != 1 else ""
    )
    return reading


def log_columns(log: SensorLog, magnetometer: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The log's fields as named CSV columns (what :func:`parse_delimited` reads back):
    ``t``, ``mx..mz`` (``magnetometer`` instead when given), ``ax..az``, the other signals
    (:func:`rumbo.io.log.signal_columns`: gyroscope, attitude, position, current, throttle) and
    every extra column."""
    columns: dict[str, np.ndarray] = {}
    if log.time is not None:
        columns["t"] = log.time
    for letter, values in (("m", log.magnetometer if magnetometer is None else magnetometer), ("a", log.accelerometer)):
        if values is not None and np.isfinite(values).any():
            columns.update({f"{letter}{axis}": values[:, k] for k, axis in enumerate("xyz")})
    columns.update(signal_columns(log))
    columns.update({name: values for name, values in log.extra.items() if name not in columns})
    return columns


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
