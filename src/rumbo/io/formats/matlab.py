"""MATLAB ``.mat`` files: v5/v7 (read here) and v7.3 (HDF5, ``h5py``: ``pip install 'rumbo[hdf5]'``).

The numeric variables become named columns, then roles exactly as a CSV's header names
do (:mod:`rumbo.io.columns`):

- a vector (N×1 or 1×N) is one column named as the variable: ``mx``, ``my``, ``mz``,
  ``t``, ``MagX``, ``acc_x`` ...;
- a matrix's columns are ``NAME.1`` … ``NAME.k`` (1-based, MATLAB's ``NAME(:,k)``). A
  matrix named like a sensor (``mag``, ``magnetometer``, ``acc``, ``gyro`` ...) that is
  N×3 is that sensor's x, y, z; N×4 with its first column increasing is ``[t x y z]``
  (one matrix per sensor, as many loggers save them);
- a struct's fields (one level) are ``STRUCT.FIELD`` (``imu.mag``, ``imu.mag.2``);
- ``--columns`` maps roles to these names: ``mx=data.2`` or, as MATLAB writes it,
  ``mx=data(:,2)``; ``mx=bx`` for a vector;
- a scalar ``fs``, ``Fs``, ``sample_rate`` or ``sampling_rate`` (Hz) gives the time
  ``n / fs`` when no time column is found.

Units come from the names (``mag_uT``, ``Time (s)`` cannot be a MATLAB name, but
``t_ms`` can) or ``--units`` / ``--accelerometer-units`` / ``--gyroscope-units``, as for
CSV. Columns of another length than the magnetometer's (a sensor sampled at another rate)
are left out with a note. A matrix stored wide (3×N) is read as N×3, with a note.

MATLAB stores arrays column-major. A v5/v7 file is read by this module's own parser of
the format (``scipy.io.loadmat`` ends the process with a segmentation fault on some
damaged files; here every length is checked against the file, compressed variables are
unpacked with a bound, and a damaged file is one sentence naming the variable before the
damage). v7.3 is HDF5, which holds an N×4 matrix as 4×N: the reader transposes it back,
so a file reads the same saved as ``-v7`` or ``-v7.3``. MATLAB 4 files are not read.
"""

from __future__ import annotations

import dataclasses
import os
import re
import struct
import zlib
from collections.abc import Mapping

import numpy as np

from ..._optional import require
from ...errors import FileFormatError, one_line
from ..columns import GROUPS, NEED_OF_SENSOR, QUANTITY, ROLES, columns_reading, normalise, resolve_columns, unit_of
from ..fields import log_from_columns
from ..log import SensorLog

__all__ = ["read_matlab", "matlab_columns", "is_matlab", "V73_HEADER"]

#: The text a v7.3 file's 512-byte userblock starts with.
V73_HEADER = b"MATLAB 7.3 MAT-file"
_V5_HEADER = b"MATLAB 5.0 MAT-file"
#: Names of a sampling rate in Hz.
_RATES = ("fs", "sample_rate", "sampling_rate", "samplerate", "rate_hz")
#: A matrix named by one of these words (normalised) holds that sensor's x, y, z.
_SENSORS = {
    "m": ("m", "mag", "magn", "magnetometer", "magnetic", "magnetic_field", "mag_field", "compass", "b", "field"),
    "a": ("a", "acc", "accel", "accl", "accelerometer", "acceleration"),
    "g": ("g", "gyr", "gyro", "gyroscope", "angular_velocity", "angular_rate", "w", "omega"),
}
#: Most columns a matrix may have to be read as columns (wider ones are not a sensor table).
_MOST_COLUMNS = 64
_MATLAB_INDEX = re.compile(r"^\s*([A-Za-z]\w*(?:\.[A-Za-z]\w*)?)\s*\(\s*:\s*,\s*(\d+)\s*\)\s*$")


def is_matlab(head: bytes) -> bool:
    """Whether the first bytes are a MAT-file's header (v5/v7, or v7.3's userblock).

    Examples
    --------
    >>> is_matlab(b"MATLAB 5.0 MAT-file, Platform: GLNXA64"), is_matlab(b"\\x89HDF\\r\\n")
    (True, False)
    """
    return head.startswith((_V5_HEADER, V73_HEADER))


@dataclasses.dataclass
class _Variable:
    name: str
    values: np.ndarray  # always 2-D, rows = samples, as MATLAB shows it
    note: str = ""


def _as_table(name: str, value, notes: list[str]) -> _Variable | None:
    """A numeric variable as a 2-D (samples × columns) array, or None (text, cells, empty ...)."""
    array = np.asarray(value)
    if array.dtype.kind not in "biuf" or array.size == 0 or array.ndim > 2:
        return None
    with np.errstate(over="ignore", invalid="ignore"):  # a value beyond float64 (a long double): inf, left out later
        array = array.astype(float).reshape(array.shape if array.ndim == 2 else (-1, 1))
    if array.shape[0] == 1 and array.shape[1] > 1:
        array = array.T  # a row vector
    elif array.shape[1] > array.shape[0] and array.shape[0] <= 4 and array.shape[1] > _MOST_COLUMNS:
        notes.append(f"variable {name} is {array.shape[0]}x{array.shape[1]}: its rows read as columns")
        array = array.T
    if array.shape[1] > _MOST_COLUMNS:
        return None
    return _Variable(name, array)


#: MAT v5 storage types: number → numpy type (without byte order).
_STORAGE = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 9: "f8", 12: "i8", 13: "u8"}
_MATRIX, _COMPRESSED = 14, 15
#: mxArray classes read as numbers (double, single, int8 … uint64); 2 is a struct.
_NUMERIC_CLASSES = set(range(6, 16))
_STRUCT_CLASS = 2
#: Most bytes a compressed variable may unpack to (a damaged length field must not fill memory).
_MOST_UNPACKED = 1 << 30


class _Damaged(Exception):
    """A MAT-file structure that does not hold together (becomes a FileFormatError naming the variable)."""


def _elements(data: bytes, order: str, start: int = 0, end: int | None = None):
    """(type, payload) of each data element of ``data[start:end]`` (tags and 8-byte padding read)."""
    end = len(data) if end is None else end
    position = start
    while position < end:
        if end - position < 8:
            raise _Damaged("a data element is cut off")
        first, second = struct.unpack_from(order + "II", data, position)
        if first >> 16:  # the small format: type and size in one word, data in the next 4 bytes
            kind, size, body = first & 0xFFFF, first >> 16, position + 4
            if size > 4:
                raise _Damaged("a small data element claims more than 4 bytes")
            position += 8
        else:
            kind, size, body = first, second, position + 8
            position = body + size if kind == _COMPRESSED else body + (size + 7) // 8 * 8
        if body + size > end:
            raise _Damaged(f"a data element claims {size} bytes, past the end of the file")
        yield kind, data[body : body + size]


def _numbers(kind: int, payload: bytes, order: str) -> np.ndarray:
    if kind not in _STORAGE:
        raise _Damaged(f"data of storage type {kind}, which holds no numbers")
    dtype = np.dtype(order + _STORAGE[kind])
    if len(payload) % dtype.itemsize:
        raise _Damaged(f"{len(payload)} bytes of data are not whole {dtype.name} values")
    return np.frombuffer(payload, dtype=dtype)


def _matrix(payload: bytes, order: str) -> tuple[str, object]:
    """(name, value) of one miMATRIX: a numeric array as MATLAB shows it, a dict of a 1×1
    struct's fields, or None for anything else (text, cells, sparse, objects)."""
    parts = _elements(payload, order)
    try:
        flags_kind, flags = next(parts)
        dims_kind, dims_payload = next(parts)
        name_kind, name = next(parts)
    except StopIteration:
        raise _Damaged("a variable is missing its flags, dimensions or name") from None
    flags_values = _numbers(flags_kind, flags, order)
    dims = [int(value) for value in _numbers(dims_kind, dims_payload, order)]
    if not len(flags_values) or len(dims) < 2 or min(dims) < 0:
        raise _Damaged("a variable's flags or dimensions are not valid")
    label = name.decode("latin-1").strip("\x00")
    klass, is_complex = int(flags_values[0]) & 0xFF, bool(int(flags_values[0]) >> 11 & 1)
    count = int(np.prod(dims, dtype=np.int64)) if dims else 0
    if klass in _NUMERIC_CLASSES:
        try:
            real_kind, real = next(parts)
        except StopIteration:
            raise _Damaged(f"variable {label or '(a field)'} has no data") from None
        values = _numbers(real_kind, real, order)
        if values.size != count:
            raise _Damaged(
                f"variable {label or '(a field)'} holds {values.size} values, its dimensions {dims} need {count}"
            )
        return label, (None if is_complex else values.reshape(dims, order="F"))
    if klass == _STRUCT_CLASS:
        try:
            length_kind, length = next(parts)
            names_kind, names = next(parts)
        except StopIteration:
            raise _Damaged(f"struct {label} is missing its field names") from None
        width = int(_numbers(length_kind, length, order)[0]) if length else 0
        if width <= 0 or len(names) % width:
            raise _Damaged(f"struct {label}'s field names are not valid")
        fields = [names[k : k + width].decode("latin-1").split("\x00")[0] for k in range(0, len(names), width)]
        if count != 1:
            return label, None  # a struct array: not a table of samples
        found = {}
        for field in fields:
            try:
                kind, body = next(parts)
            except StopIteration:
                raise _Damaged(f"struct {label} has no value for field {field}") from None
            if kind != _MATRIX:
                raise _Damaged(f"struct {label}'s field {field} is not a MATLAB array")
            found[field] = _matrix(body, order)[1] if body else None
        return label, found
    return label, None


def _v5_variables(path: str) -> tuple[dict[str, object], str]:
    """The variables of a v5/v7 MAT-file (MATLAB's ``save`` before -v7.3), read by this module:
    scipy.io.loadmat crashes the process on some damaged files."""
    with open(path, "rb") as stream:
        data = stream.read()
    if len(data) < 128 or not data.startswith(_V5_HEADER):
        raise FileFormatError(
            f"{path} is not a MATLAB 5/7 or 7.3 MAT-file (a MATLAB 4 file is not read: save it again with "
            "save(file, '-v7')); check --format"
        )
    endian = data[126:128]
    if endian not in (b"IM", b"MI"):
        raise FileFormatError(
            f"{path}: the MAT-file header's byte order mark is {endian!r}, not IM or MI; is it damaged?"
        )
    order = "<" if endian == b"IM" else ">"
    found: dict[str, object] = {}
    label = ""
    try:
        for kind, payload in _elements(data, order, 128):
            if kind == _COMPRESSED:
                unpacker = zlib.decompressobj()
                payload = unpacker.decompress(payload, _MOST_UNPACKED)
                if unpacker.unconsumed_tail:
                    raise _Damaged(f"a compressed variable unpacks to more than {_MOST_UNPACKED >> 20} MiB")
                inner = list(_elements(payload, order))
                if not inner:
                    continue
                kind, payload = inner[0]
            if kind != _MATRIX or not payload:
                continue
            label, value = _matrix(payload, order)
            if isinstance(value, dict):
                found.update(
                    {f"{label}.{field}": inner for field, inner in value.items() if not isinstance(inner, dict)}
                )
            else:
                found[label] = value
    except (_Damaged, zlib.error, ValueError, struct.error, OverflowError, MemoryError) as exc:
        after = f" after variable {label}" if label else ""
        raise FileFormatError(
            f"{path}: the MAT-file is damaged{after} ({one_line(str(exc))}); nothing usable was read"
        ) from None
    return found, "v5"


def _v73_variables(path: str) -> tuple[dict[str, object], str]:
    h5py = require("h5py", "hdf5", "reading MATLAB v7.3 files")
    try:
        handle = h5py.File(path, "r")
    except OSError:
        raise FileFormatError(
            f"{path} has a MATLAB 7.3 header but is not a readable HDF5 file (truncated or damaged)"
        ) from None
    found: dict[str, object] = {}
    with handle:
        try:
            for name, item in handle.items():
                if name.startswith("#"):  # #refs#, #subsystem#: MATLAB's own
                    continue
                if isinstance(item, h5py.Group):
                    for field, inner in item.items():
                        if isinstance(inner, h5py.Dataset):
                            found[f"{name}.{field}"] = _v73_dataset(inner)
                elif isinstance(item, h5py.Dataset):
                    found[name] = _v73_dataset(item)
        except FileFormatError:
            raise
        except MemoryError:
            raise FileFormatError(f"{path}: the MAT-file declares an array too large to read; is it damaged?") from None
        except Exception as exc:  # h5py's errors on a damaged file
            raise FileFormatError(f"{path}: the MATLAB 7.3 file is damaged ({one_line(exc)})") from None
    return found, "v7.3"


def _v73_dataset(dataset) -> object:
    """A v7.3 dataset as MATLAB shows it (HDF5 holds it transposed), or None for text and cells."""
    kind = dataset.attrs.get("MATLAB_class", b"")
    kind = kind.decode("ascii", "replace") if isinstance(kind, bytes) else str(kind)
    if kind in ("char", "cell", "struct", "function_handle") or "MATLAB_empty" in dataset.attrs:
        return None
    if dataset.dtype.kind not in "biuf" or dataset.ndim > 2:
        return None
    return np.asarray(dataset[()]).T


def _variables(path: str) -> tuple[list[_Variable], dict[str, float], list[str], str]:
    """(numeric tables, scalars, notes, the file's version) of a MAT-file."""
    with open(path, "rb") as stream:
        head = stream.read(128)
    hdf5 = head.startswith((V73_HEADER, b"\x89HDF"))  # v7.3, or HDF5 written without MATLAB's userblock
    raw, version = _v73_variables(path) if hdf5 else _v5_variables(path)
    tables, scalars, notes = [], {}, []
    for name, value in raw.items():
        if value is None:
            continue
        array = np.asarray(value)
        if array.dtype.kind in "biuf" and array.size == 1:
            scalars[name] = float(array.reshape(-1)[0])
            continue
        table = _as_table(name, array, notes)
        if table is not None:
            tables.append(table)
    if not tables:
        names = ", ".join(sorted(raw)) or "none"
        raise FileFormatError(
            f"{path}: no numeric vector or matrix in the MAT-file (variables: {names}); save the samples as "
            "numbers (e.g. save(file, 'mag') with mag an N-by-3 matrix)"
        )
    return tables, scalars, notes, version


def _sensor_of(name: str) -> str | None:
    """The sensor letter (m, a, g) a matrix's name says, or None."""
    text = normalise(name.rsplit(".", 1)[-1])[0]
    return next((letter for letter, words in _SENSORS.items() if text in words), None)


def matlab_columns(tables: list[_Variable]) -> tuple[list[str], list[np.ndarray], list[str], dict[str, str]]:
    """(column names, columns, each column's unit from its variable's name, the columns a
    sensor-named matrix fills: role → name) of a MAT-file's tables."""
    names, columns, units, implied = [], [], [], {}
    times: dict[str, str] = {}  # sensor letter → its matrix's time column
    for table in tables:
        k = table.values.shape[1]
        field, unit = normalise(table.name.rsplit(".", 1)[-1])
        if k == 1:
            names.append(table.name)
            columns.append(table.values[:, 0])
            units.append("")
            role = next((role for role, aliases in ROLES.items() if field in aliases), None)
            if "." in table.name and role is not None:  # a struct's field named as a role (imu.time)
                implied.setdefault(role, table.name)
            continue
        for j in range(k):
            names.append(f"{table.name}.{j + 1}")
            columns.append(table.values[:, j])
            units.append(unit)
        sensor = _sensor_of(table.name)
        if sensor is None or k not in (3, 4):
            continue
        first = 1 if k == 4 else 0
        if k == 4:
            if not (np.diff(table.values[:, 0]) > 0).all():
                continue
            times.setdefault(sensor, f"{table.name}.1")
        for j, axis in enumerate("xyz"):
            implied.setdefault(f"{sensor}{axis}", f"{table.name}.{first + j + 1}")
    if times and "t" not in implied:  # the magnetometer's own time, else the first sensor's
        implied["t"] = times.get("m", times.get("a", next(iter(times.values()))))
    return names, columns, units, implied


def _column_spec(spec: str) -> str:
    """``NAME(:,k)`` as ``NAME.k``; anything else as it is."""
    match = _MATLAB_INDEX.match(str(spec))
    return f"{match.group(1)}.{int(match.group(2))}" if match else str(spec)


def read_matlab(
    path: str | os.PathLike[str],
    columns: Mapping[str, str] | None = None,
    *,
    magnetometer_units: str = "counts",
    accelerometer_units: str = "counts",
    gyroscope_units: str | None = None,
    sensor: str = "magnetometer",
) -> SensorLog:
    """Read a MATLAB ``.mat`` file's samples into a :class:`SensorLog` (see the module notes)."""
    source = str(path)
    if not os.path.isfile(path):
        raise FileFormatError(f"log {source} does not exist; check the path")
    tables, scalars, notes, version = _variables(source)
    names, values, name_units, implied = matlab_columns(tables)
    given = {role: _column_spec(spec) for role, spec in (columns or {}).items()}
    spread = {role[0] for role in given if role[0] in "mag" and role[1:] in ("x", "y", "z")}
    mapping = {role: name for role, name in implied.items() if role[0] not in spread and role not in given}
    mapping.update(given)
    need = NEED_OF_SENSOR[sensor]
    roles, units = resolve_columns(names, len(names), mapping or None, source, need=need)
    for role, index in roles.items():  # a unit in the matrix's name (mag_uT) for its sensor's roles
        if role not in units and name_units[index] and role != "t" and QUANTITY.get(role):
            try:
                unit_of(name_units[index], role)
            except FileFormatError:
                continue
            units[role] = name_units[index]
    length = len(values[roles[need]])
    sensor_group = GROUPS[sensor]
    lengths = {names[roles[role]]: len(values[roles[role]]) for role in sensor_group}
    if len(set(lengths.values())) > 1:
        listed = ", ".join(f"{name} {rows}" for name, rows in lengths.items())
        raise FileFormatError(
            f"{source}: the {sensor}'s variables have different "
            f"lengths ({listed} rows); give --columns {'=NAME,'.join(sensor_group)}=NAME naming three of one length"
        )
    for role in sorted(roles):
        if len(values[roles[role]]) != length:
            notes.append(
                f"{names[roles[role]]} has {len(values[roles[role]])} rows, the "
                f"{sensor}'s {length}: left out (another rate)"
            )
            del roles[role]
    _drop_broken_groups(roles)
    _drop_non_finite(roles, names, values, need, notes)
    used = sorted(set(roles.values()))
    position = {index: k for k, index in enumerate(used)}
    table = np.column_stack([values[index] for index in used]) if used else np.empty((length, 0))

    def take(wanted) -> np.ndarray:
        return np.ascontiguousarray(table[:, [position[roles[name]] for name in wanted]])

    extra = {
        name: column for index, (name, column) in enumerate(zip(names, values))
        if index not in position and len(column) == length
    }  # fmt: skip
    log = log_from_columns(
        take,
        roles,
        units,
        source=source,
        extra=extra,
        magnetometer_units=magnetometer_units,
        accelerometer_units=accelerometer_units,
        gyroscope_units=gyroscope_units,
        rows=length,
    )
    if log.time is None:
        rate_name = next((name for name in scalars if normalise(name)[0] in _RATES), None)
        if rate_name is not None and np.isfinite(scalars[rate_name]) and scalars[rate_name] > 0:
            log = dataclasses.replace(log, time=np.arange(length) / scalars[rate_name])
            notes.append(f"time from the sampling rate {rate_name} = {scalars[rate_name]:g} Hz")
    reading = columns_reading(roles, names, given or None, units, named_by=f"the MATLAB {version} variables' names")
    return dataclasses.replace(
        log, metadata={"format": f"matlab {version}"}, notes=(*notes, *log.notes), reading=reading
    )


def _drop_non_finite(roles: dict[str, int], names, values, need: str, notes: list[str]) -> None:
    """Leave out, with a note, a signal with infinite values (the gyroscope and time: with any
    non-finite value); NaN elsewhere is an unknown sample, as in a CSV."""
    groups = [group for group in GROUPS.values() if group[0] != need]
    groups += [(role,) for role in ("t", "current", "throttle", "alt")]
    for group in groups:
        present = [role for role in group if role in roles]
        if not present:
            continue
        with np.errstate(invalid="ignore"):
            columns = np.column_stack([values[roles[role]] for role in present])
        bad = ~np.isfinite(columns) if group[0] in ("gx", "t") else np.isinf(columns)
        if bad.any():
            listed = ", ".join(names[roles[role]] for role in present)
            notes.append(f"{listed}: {int(bad.any(axis=1).sum())} rows are NaN or infinite: left out")
            for role in present:
                del roles[role]


def _drop_broken_groups(roles: dict[str, int]) -> None:
    """Leave out a group some of whose columns were left out (all of a group or none)."""
    for group in GROUPS.values():
        present = [role for role in group if role in roles]
        if present and len(present) != len(group) and group != ("lat", "lon"):
            for role in present:
                del roles[role]
