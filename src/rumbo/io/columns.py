"""Which column of a text log is what: column roles, the names that fill them, and their units.

A header name is compared after :func:`normalise`: lower case, separators as ``_``, a
unit in brackets (``Time (s)``, ``mx [uT]``) or as a last word (``mag_x_ut``) taken off.
A vector sensor's component is found by its sensor word and axis (``mx``, ``mag_x``,
``MagX``, ``Magnetometer X``, ``IMU Acceleration x``: leading words such as ``imu`` are
dropped when nothing matches without them). The roles:

- ``mx, my, mz`` magnetometer; ``ax, ay, az`` accelerometer; ``gx, gy, gz`` gyroscope;
- ``t`` time; ``current`` (A); ``throttle`` (0–1, % or PWM µs);
- ``qw, qx, qy, qz`` (``attitude_qw`` ..., as ``rumbo apply`` writes it) an attitude quaternion
  (body FRD → NED, the vehicle's estimate) and
  ``reference_qw`` … ``reference_qz`` a reference (ground-truth) attitude;
- ``lat, lon, alt`` (``latitude_deg, longitude_deg, altitude_m``) GNSS position (degrees, metres).

``yaw_deg, pitch_deg, roll_deg`` stay ordinary (extra) columns: known-orientation fits and
``rumbo evaluate`` read them there.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence

from ..errors import FileFormatError

__all__ = [
    "ROLES",
    "GROUPS",
    "QUANTITY",
    "normalise",
    "unit_of",
    "is_unit",
    "resolve_columns",
    "columns_reading",
]

_AXES = "xyz"
_SENSOR_WORDS = {
    "m": ("m", "mag", "magn", "magnetometer", "magnetic", "magnetic_field", "mag_field", "compass"),
    "a": ("a", "acc", "accel", "accl", "accelerometer", "acceleration", "linear_acceleration"),
    "g": ("g", "gyr", "gyro", "gyroscope", "angular_velocity", "angular_rate"),
}


def _vector_names(letter: str, axis: str) -> tuple[str, ...]:
    names: list[str] = []
    for word in _SENSOR_WORDS[letter]:
        names += [f"{word}_{axis}", f"{word}{axis}".replace("_", "")]
    return tuple(dict.fromkeys(names))


def _quaternion_names(prefixes: Sequence[str], part: str) -> tuple[str, ...]:
    return tuple(f"{prefix}{word}{part}" for prefix in prefixes for word in ("q", "q_", "quat_", "quaternion_"))


#: Column roles and the (normalised) header names that fill them.
ROLES: dict[str, tuple[str, ...]] = {
    **{f"{letter}{axis}": _vector_names(letter, axis) for letter in "mag" for axis in _AXES},
    "t": ("t", "time", "timestamp", "seconds", "elapsed", "t_s", "time_s", "timestamp_s"),
    "current": ("current", "battery_current", "curr", "current_a"),
    "throttle": ("throttle", "thr", "rc_throttle", "throttle_out"),
    **{f"q{part}": _quaternion_names(("", "attitude_"), part) for part in "wxyz"},
    **{f"reference_q{part}": _quaternion_names(("reference_", "ref_", "truth_"), part) for part in "wxyz"},
    "lat": ("lat", "latitude", "lat_deg", "latitude_deg", "gps_lat"),
    "lon": ("lon", "lng", "long", "longitude", "lon_deg", "longitude_deg", "gps_lon"),
    "alt": ("alt", "altitude", "height", "alt_m", "altitude_m", "gps_alt"),
}

#: Roles that come together (all or none); ``alt`` may be missing from a position.
GROUPS: dict[str, tuple[str, ...]] = {
    "magnetometer": ("mx", "my", "mz"),
    "accelerometer": ("ax", "ay", "az"),
    "gyroscope": ("gx", "gy", "gz"),
    "attitude": ("qw", "qx", "qy", "qz"),
    "reference attitude": ("reference_qw", "reference_qx", "reference_qy", "reference_qz"),
    "position": ("lat", "lon"),
}

#: The first role of each sensor a log must have → that sensor (``need`` of :func:`resolve_columns`).
SENSOR_OF_NEED = {"mx": "magnetometer", "ax": "accelerometer", "gx": "gyroscope"}
#: A reader's ``sensor`` argument → the first role of its group.
NEED_OF_SENSOR = {sensor: need for need, sensor in SENSOR_OF_NEED.items()}

#: Role → the quantity its unit measures.
QUANTITY = {
    **{f"m{axis}": "field" for axis in _AXES},
    **{f"a{axis}": "acceleration" for axis in _AXES},
    **{f"g{axis}": "rate" for axis in _AXES},
    "t": "time",
    "current": "current",
    "throttle": "throttle",
    "lat": "angle",
    "lon": "angle",
    "alt": "length",
}

#: Quantity → written unit (lower case) → (rumbo's unit, factor to it). Field units are
#: recorded as they are (the magnetometer stays in the log's unit); the rest are converted.
_UNITS: dict[str, dict[str, tuple[str, float]]] = {
    "field": {
        **dict.fromkeys(("ut", "µt", "μt", "microtesla"), ("uT", 1.0)),
        "nt": ("nT", 1.0),
        "mt": ("mT", 1.0),
        **dict.fromkeys(("t", "tesla"), ("T", 1.0)),
        **dict.fromkeys(("g", "ga", "gs", "gauss"), ("gauss", 1.0)),
        **dict.fromkeys(("mg", "mga", "mgs", "mgauss", "milligauss"), ("mgauss", 1.0)),
        **dict.fromkeys(("counts", "count", "lsb", "raw", "adc", "digits"), ("counts", 1.0)),
    },
    "acceleration": {
        "g": ("g", 1.0),
        "mg": ("g", 1e-3),
        **dict.fromkeys(
            ("m/s2", "m/s^2", "m/s²", "ms^-2", "ms-2", "m s^-2", "m s-2", "m.s-2", "m/sec2", "m/sec^2", "mps2"),
            ("m/s2", 1.0),
        ),
        **dict.fromkeys(("counts", "count", "lsb", "raw", "adc"), ("counts", 1.0)),
    },
    "rate": {
        **dict.fromkeys(("rad/s", "rad/sec", "rads", "rad s^-1", "rad s-1", "rad.s-1", "rad/s^1"), ("rad/s", 1.0)),
        **dict.fromkeys(
            ("deg/s", "°/s", "º/s", "dps", "degrees/s", "deg/sec", "degree/s", "degs", "deg s-1"),
            ("rad/s", math.pi / 180.0),
        ),
        "mdps": ("rad/s", math.pi / 180.0e3),
    },
    "time": {
        **dict.fromkeys(("s", "sec", "secs", "second", "seconds"), ("s", 1.0)),
        **dict.fromkeys(("ms", "msec", "millisecond", "milliseconds"), ("s", 1e-3)),
        **dict.fromkeys(("us", "µs", "μs", "usec", "microsecond", "microseconds"), ("s", 1e-6)),
        **dict.fromkeys(("ns", "nanosecond", "nanoseconds"), ("s", 1e-9)),
    },
    "current": {**dict.fromkeys(("a", "amp", "amps", "ampere", "amperes"), ("A", 1.0)), "ma": ("A", 1e-3)},
    "throttle": {
        **dict.fromkeys(("%", "percent", "pct"), ("%", 1.0)),
        **dict.fromkeys(("us", "µs", "μs", "pwm"), ("us", 1.0)),
        **dict.fromkeys(("0-1", "fraction", "1"), ("fraction", 1.0)),
    },
    "angle": dict.fromkeys(("deg", "°", "degrees", "degree", "deg_e", "deg_n"), ("deg", 1.0)),
    "length": dict.fromkeys(("m", "metres", "meters", "metre", "meter"), ("m", 1.0)),
}
#: Every written unit of any quantity (a units row holds nothing else).
_ANY_UNIT = {unit for table in _UNITS.values() for unit in table} | {"-", "1", "deg/s", "rad/s"}
_BRACKETS = re.compile(r"\s*[\(\[\{]([^\)\]\}]*)[\)\]\}]\s*")


def is_unit(text: str) -> bool:
    """Whether ``text`` is a unit of any quantity rumbo reads (a cell of a units row).

    Examples
    --------
    >>> is_unit("uT"), is_unit("m/s^2"), is_unit("[s]"), is_unit("Mag X")
    (True, True, True, False)
    """
    return _unit_text(text) in _ANY_UNIT


def _unit_text(text: str) -> str:
    return text.strip().strip("[](){}").strip().lower().replace("**", "^")


def unit_of(text: str, role: str) -> tuple[str, float]:
    """The unit ``text`` names for ``role``'s quantity: (rumbo's unit, factor to it).

    Raises :class:`~rumbo.errors.FileFormatError` for a unit of another quantity.

    Examples
    --------
    >>> unit_of("µT", "mx"), unit_of("G", "mx"), unit_of("G", "az"), unit_of("ms", "t")
    (('uT', 1.0), ('gauss', 1.0), ('g', 1.0), ('s', 0.001))
    """
    table = _UNITS.get(QUANTITY.get(role, ""), {})
    found = table.get(_unit_text(text))
    if found is None:
        raise FileFormatError(
            f"unit {text!r} of column {role} is not one rumbo reads for it; use one of "
            f"{', '.join(sorted({unit for unit, _ in table.values()}))} (or give the log's unit on the command line)"
        )
    return found


def normalise(name: str) -> tuple[str, str]:
    """A header name compared as a role name, and the unit written in it ('' when none).

    Examples
    --------
    >>> normalise("Time (s)"), normalise("IMU Acceleration x"), normalise("MagX [uT]"), normalise("mag_x_ut")
    (('time', 's'), ('imu_acceleration_x', ''), ('magx', 'uT'), ('mag_x', 'ut'))
    """
    text, unit, _ = _split_unit(name)
    return text, unit


def _split_unit(name: str) -> tuple[str, str, bool]:
    """(name compared as a role name, unit, whether the unit was in brackets)."""
    unit = ""
    match = _BRACKETS.search(name)
    if match:
        unit = match.group(1).strip()
        name = name[: match.start()] + " " + name[match.end() :]
    text = re.sub(r"[^0-9a-zA-Z°µμ%]+", "_", name.strip()).strip("_").lower()
    if not unit and "_" in text and not any(text in names for names in ROLES.values()):
        stem, _, last = text.rpartition("_")
        if last in _ANY_UNIT:
            return stem, last, False
    return text, unit, bool(unit)


def _unit_for(role: str, unit: str, bracketed: bool) -> str:
    """The unit a header gives ``role``: one in brackets always (a wrong one is an error later),
    a last word (``_deg``) only when it is a unit of the role's quantity."""
    if not unit or bracketed:
        return unit
    return unit if _unit_text(unit) in _UNITS.get(QUANTITY.get(role, ""), {}) else ""


def _matches(names: Sequence[str], role: str) -> list[int]:
    """Columns whose name is one of ``role``'s, or (for a vector sensor) is after leading words."""
    aliases = ROLES[role]
    exact = [i for i, name in enumerate(names) if name in aliases]
    if exact or QUANTITY.get(role) not in ("field", "acceleration", "rate"):
        return exact
    return [i for i, name in enumerate(names) if any(name.endswith("_" + alias) for alias in aliases)]


def resolve_columns(
    header: Sequence[str] | None, width: int, columns: Mapping[str, str] | None, source: str, *, need: str = "mx"
) -> tuple[dict[str, int], dict[str, str]]:
    """Roles → 0-based column indices, and the unit written in the header of each role that has one.

    ``columns`` (``--columns``) maps roles to header names or 1-based numbers and wins over
    the names. ``need`` is the group that must be found: ``"mx"`` (the magnetometer) or
    ``"ax"`` (an accelerometer log, e.g. for ``--sensor accelerometer``); a header-less file
    must then have exactly three columns, read as that sensor's x, y, z.
    """
    normalised = [_split_unit(name) for name in header] if header is not None else None
    names = [name for name, _, _ in normalised] if normalised is not None else None
    lowered = [name.strip().lower() for name in header] if header is not None else None
    found: dict[str, int] = {}
    for role, spec in (columns or {}).items():
        if role not in ROLES:
            raise FileFormatError(f"unknown column role {role!r} in --columns; use {', '.join(ROLES)}")
        spec = str(spec).strip()
        if spec.isdigit():
            index = int(spec) - 1
            if not 0 <= index < width:
                raise FileFormatError(f"{source}: column {spec} for {role} does not exist (the file has {width})")
        elif lowered is not None and (spec.lower() in lowered or normalise(spec)[0] in (names or [])):
            pool, key = (lowered, spec.lower()) if spec.lower() in lowered else (names, normalise(spec)[0])
            if pool.count(key) > 1:  # type: ignore[union-attr]
                raise FileFormatError(f"{source}: header has more than one column named {spec!r}; give its number")
            index = pool.index(key)  # type: ignore[union-attr]
        else:
            raise FileFormatError(f"{source}: no column named {spec!r} for {role}; header is {', '.join(header or [])}")
        found[role] = index
    if names is not None:
        taken = set(found.values())
        for role in ROLES:
            if role in found:
                continue
            matches = [i for i in _matches(names, role) if i not in taken]
            if len(matches) > 1:
                listed = ", ".join(header[i] for i in matches)  # type: ignore[index]
                raise FileFormatError(
                    f"{source}: columns {listed} could all be {role}; choose one with --columns {role}=NAME"
                )
            if matches:
                found[role] = matches[0]
                taken.add(matches[0])
    elif not columns:
        if width != 3:
            raise FileFormatError(
                f"{source}: no header row and {width} columns; add a header naming mx,my,mz "
                "or give --columns mx=N,my=N,mz=N (1-based)"
            )
        found = dict(zip(GROUPS[SENSOR_OF_NEED[need]], range(3)))
    if columns:  # a group partly taken by --columns is not the file's: its other columns stay columns
        for roles in GROUPS.values():
            present = [role for role in roles if role in found]
            if present and len(present) != len(roles) and not any(role in columns for role in roles):
                for role in present:
                    del found[role]
    _check_groups(found, header, source, need)
    units = {}
    if normalised is not None:
        units = {role: _unit_for(role, *normalised[index][1:]) for role, index in found.items()}
    return found, {role: unit for role, unit in units.items() if unit}


def _check_groups(found: Mapping[str, int], header: Sequence[str] | None, source: str, need: str) -> None:
    sensor = GROUPS[SENSOR_OF_NEED[need]]
    missing = [role for role in sensor if role not in found]
    if missing:
        header_text = ", ".join(header) if header else "(none)"
        if need == "mx" and all(role in found for role in GROUPS["accelerometer"]):
            advice = (
                "; the file has accelerometer columns: for an accelerometer calibration give --sensor accelerometer"
            )
        else:
            advice = f"; name them {','.join(sensor)} or map them with --columns {'=COL,'.join(sensor)}=COL"
        raise FileFormatError(
            f"{source}: no {SENSOR_OF_NEED[need]} column{'s' if len(missing) > 1 else ''} "
            f"{', '.join(missing)} "
            f"(header: {header_text}){advice}"
        )
    for group, roles in GROUPS.items():
        present = [role for role in roles if role in found]
        if present and len(present) != len(roles):
            raise FileFormatError(
                f"{source}: {group} columns incomplete (found {', '.join(present)}); give all of "
                f"{','.join(roles)} or none"
            )


def columns_reading(
    roles: Mapping[str, int],
    names: Sequence[str] | None,
    columns: Mapping[str, str] | None,
    units: Mapping[str, str],
    named_by: str = "the header's names",
) -> dict[str, str]:
    """What a table reader decided of its columns, for :attr:`rumbo.io.SensorLog.reading`:
    ``columns`` (role=name of each role found), ``columns_by`` (the names, ``--columns``, or
    three bare columns) and the units its names state.

    Examples
    --------
    >>> reading = columns_reading({"mx": 0, "my": 1, "mz": 2}, ["MagX", "MagY", "MagZ"], None, {"mx": "uT"})
    >>> reading["columns"], reading["columns_by"], reading["magnetometer_units_by"]
    ("mx='MagX', my='MagY', mz='MagZ'", "the header's names", 'the header (uT)')
    """

    def named(index: int) -> str:
        return repr(names[index]) if names is not None and names[index] else f"column {index + 1}"

    given = set(columns or ())
    if names is None and not given:
        how = "no header: three bare columns"
    else:
        parts = [f"--columns for {', '.join(role for role in roles if role in given)}"] if given else []
        parts += [named_by] if any(role not in given for role in roles) else []
        how = "; ".join(parts)
    reading = {"columns": ", ".join(f"{role}={named(index)}" for role, index in roles.items()), "columns_by": how}
    for role, key in (("mx", "magnetometer_units_by"), ("ax", "accelerometer_units_by")):
        if role in units:
            reading[key] = f"{'the header' if names is not None else 'the file'} ({units[role]})"
    return reading
