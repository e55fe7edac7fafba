"""Argument helpers shared by the commands."""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..conventions import FIELD_UNITS
from ..errors import InputError
from ..io import FORMATS, MAGNETOMETER_UNITS, SensorLog
from ..io.atomic import check_not_input, write_text_atomic
from ..pipeline import Loaded, Settings, load_logs

__all__ = [
    "parse_vector",
    "parse_columns",
    "parse_field_strength",
    "add_log_arguments",
    "reading_of",
    "read_logs",
    "read_log_of",
    "emit_text",
    "json_text",
]


def parse_vector(text: str, name: str, size: int = 3) -> np.ndarray:
    """``"1,2,3"`` → array; a clear error otherwise."""
    try:
        values = [float(part) for part in text.replace(" ", "").split(",")]
    except ValueError:
        raise InputError(f"{name} must be {size} comma-separated numbers like 1,2,3; got {text!r}") from None
    if len(values) != size or not all(np.isfinite(values)):
        raise InputError(f"{name} must be {size} comma-separated finite numbers; got {text!r}")
    return np.array(values)


def parse_columns(text: str | None) -> dict[str, str] | None:
    """``"mx=MagX,my=MagY,mz=MagZ"`` → mapping of role to column name or 1-based number."""
    if not text:
        return None
    mapping: dict[str, str] = {}
    for item in text.split(","):
        role, sep, column = item.partition("=")
        if not sep or not role.strip() or not column.strip():
            raise InputError(f"--columns takes ROLE=COLUMN pairs like mx=MagX,my=MagY,mz=MagZ; got {item!r}")
        mapping[role.strip().lower()] = column.strip()
    return mapping


_STRENGTH = re.compile(r"^\s*([0-9.eE+-]+)\s*([A-Za-z]*)\s*$")


def parse_field_strength(text: str | None, option: str = "--field-strength") -> tuple[float | None, str | None]:
    """``"23uT"``, ``"0.23gauss"`` or ``"1000"`` → (value, unit or None: the log's own unit)."""
    if text is None:
        return None, None
    match = _STRENGTH.match(text)
    value = None
    if match:
        try:
            value = float(match.group(1))
        except ValueError:
            value = None
    if value is None or not np.isfinite(value) or value <= 0:
        raise InputError(f"{option} must be a positive number with an optional unit like 23uT; got {text!r}")
    unit = match.group(2) if match else ""
    if unit and unit not in FIELD_UNITS:
        raise InputError(f"unknown unit {unit!r} in {option}; use one of {', '.join(FIELD_UNITS)}")
    return value, unit or None


def add_log_arguments(parser: argparse.ArgumentParser, *, many: bool = False) -> None:
    """The LOG argument(s) and the column mapping."""
    if many:
        parser.add_argument(
            "logs",
            nargs="+",
            metavar="LOG",
            help="log file(s) of raw samples (see --format); several are fitted together",
        )
    else:
        parser.add_argument("log", metavar="LOG", help="log file of raw samples (see --format)")
    parser.add_argument(
        "--columns",
        metavar="ROLE=COL,...",
        help="map columns to roles, e.g. mx=MagX,my=MagY,mz=MagZ (names, or 1-based numbers for header-less files)",
    )
    parser.add_argument(
        "--format",
        dest="log_format",
        choices=tuple(FORMATS),
        help="log format (default: from the file's first bytes and extension)",
    )
    parser.add_argument(
        "--units",
        dest="log_units",
        choices=MAGNETOMETER_UNITS,
        help="magnetometer unit: what a text log holds, or the unit to convert a ULog/DataFlash/ROS/HDF5 log to",
    )
    parser.add_argument(
        "--accelerometer-units",
        dest="log_accelerometer_units",
        choices=("g", "m/s2"),
        help="accelerometer unit of a text log (converted to g)",
    )
    parser.add_argument(
        "--topic", dest="log_topic", help="ROS 2: the MagneticField topic; ULog: sensor_mag or vehicle_magnetometer"
    )
    parser.add_argument(
        "--imu-topic", dest="log_imu_topic", help="ROS 2: the Imu topic of the accelerometer, when the bag has several"
    )
    parser.add_argument(
        "--instance", dest="log_instance", type=int, help="ULog multi_id or DataFlash compass (0 = first; default 0)"
    )


def reading_of(args: argparse.Namespace, columns_text: str | None = None) -> dict[str, Any]:
    """The reader options ``add_log_arguments`` put in ``args`` (for :func:`rumbo.io.read_log`
    and :func:`rumbo.pipeline.load_logs`); ``columns_text`` instead of ``args.columns``."""
    options: dict[str, Any] = {
        "format": getattr(args, "log_format", None),
        "units": getattr(args, "log_units", None),
        "accelerometer_units": getattr(args, "log_accelerometer_units", None),
    }
    columns = parse_columns(columns_text if columns_text is not None else getattr(args, "columns", None))
    if columns:
        options["columns"] = columns
    for name in ("topic", "imu_topic", "instance"):  # reader options: passed only when given
        value = getattr(args, f"log_{name}", None)
        if value is not None:
            options[name] = value
    return options


def read_logs(
    args: argparse.Namespace,
    paths: Sequence[str],
    *,
    columns_text: str | None = None,
    settings: Settings | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> Loaded:
    """Read ``paths`` with the command line's LOG options (streamed when ``settings`` allow),
    printing the readers' notes on stderr."""
    loaded = load_logs(paths, reading_of(args, columns_text), settings=settings, progress=progress)
    for note in loaded.notes:
        print(f"rumbo: note: {note}", file=sys.stderr)
    return loaded


def read_log_of(args: argparse.Namespace, path: str, *, columns_text: str | None = None) -> SensorLog:
    """One log read with the command line's LOG options (notes printed)."""
    return read_logs(args, [path], columns_text=columns_text).log


def emit_text(text: str, output: str | None, inputs: Sequence[str] = ()) -> None:
    """Write ``text`` to ``output`` atomically, or to stdout when ``output`` is None or ``-``."""
    if output in (None, "-"):
        sys.stdout.write(text)
        return
    check_not_input(output, inputs)
    write_text_atomic(output, text)


def json_text(document: Any) -> str:
    """Pretty JSON with a trailing newline."""
    return json.dumps(document, indent=2) + "\n"
