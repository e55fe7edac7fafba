"""Argument helpers shared by the commands."""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import warnings
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from ..conventions import BODY_FRAME_EXAMPLES, FIELD_UNITS
from ..errors import DataWarning, InputError, OutputError
from ..io import FORMATS, GYROSCOPE_UNITS, MAGNETOMETER_UNITS, PARTS, SensorLog, parse_units
from ..io.atomic import check_not_input, write_text_atomic
from ..pipeline import Loaded, Settings, load_logs

__all__ = [
    "load_calibration",
    "parse_vector",
    "parse_columns",
    "parse_field_strength",
    "add_log_arguments",
    "add_reading_arguments",
    "add_force_argument",
    "check_outputs",
    "reading_of",
    "read_logs",
    "read_log_of",
    "print_notes",
    "emit_text",
    "json_text",
]


def load_calibration(path: str):
    """The calibration file at ``path``, refused (one line, exit 2) when no sensor can have it:
    K that mirrors the frame, an offset far beyond the field, a fit from too few samples
    (:func:`rumbo.pipeline.calibrate.check_document`, the check ``rumbo fit`` applies)."""
    from ..io.atomic import read_text
    from ..model import Calibration
    from ..pipeline.calibrate import check_document

    text = read_text(path, what="calibration file")
    calibration = Calibration.from_json(text)
    try:
        document = json.loads(text)
    except ValueError:
        document = {}
    check_document(calibration, document if isinstance(document, dict) else {})
    return calibration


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
    """``"mx=MagX,my=MagY,mz=MagZ"`` → mapping of role to column name or 1-based number; a
    comma inside parentheses (a MATLAB file's ``mx=mag(:,2)``) does not separate pairs.

    Examples
    --------
    >>> parse_columns("mx=mag(:,2),my=mag(:, 3),mz=MagZ")
    {'mx': 'mag(:,2)', 'my': 'mag(:, 3)', 'mz': 'MagZ'}
    """
    if not text:
        return None
    mapping: dict[str, str] = {}
    for item in re.split(r",(?![^()]*\))", text):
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
    """The LOG argument(s) and the options that read it (:func:`add_reading_arguments`)."""
    if many:
        parser.add_argument(
            "logs",
            nargs="+",
            metavar="LOG",
            help="log file(s) of raw samples (see --format); several are fitted together",
        )
    else:
        parser.add_argument("log", metavar="LOG", help="log file of raw samples (see --format)")
    add_reading_arguments(parser)


def add_reading_arguments(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    format_flags: Sequence[str] = ("--format",),
    units_flags: Sequence[str] = ("--units",),
) -> None:
    """The options that read a log (:func:`reading_of` collects them): the column mapping,
    format, units, body frame, rows kept. Every command that reads a log takes them, under
    these names; ``rumbo live --replay``, whose ``--format`` is the board's line format, names
    the log's ``--log-format`` (``format_flags``) and also takes ``--log-units``."""
    parser.add_argument(
        "--columns",
        metavar="ROLE=COL,...",
        help="map columns to roles, e.g. mx=MagX,my=MagY,mz=MagZ (names, or 1-based numbers for header-less files)",
    )
    parser.add_argument(
        *format_flags,
        dest="log_format",
        choices=tuple(FORMATS),
        help="log format (default: from the file's first bytes and extension)",
    )
    parser.add_argument(
        *units_flags,
        dest="log_units",
        metavar="UNIT",
        help=f"magnetometer unit: what a text log holds, or the unit to convert a ULog/DataFlash/ROS/HDF5 log to "
        f"({', '.join(MAGNETOMETER_UNITS)}); counts of a known size as counts:0.15uT (field per count), "
        f"counts:1090/gauss (counts per unit) or counts:PART (datasheet gain of {', '.join(PARTS)}; a range as "
        "counts:LSM9DS1@8gauss), which exports convert to the autopilot's unit",
    )
    parser.add_argument(
        "--accelerometer-units",
        dest="log_accelerometer_units",
        choices=("g", "m/s2", "mg", "counts"),
        help="accelerometer unit of a text log (converted to g; counts keeps it raw); by default read from its "
        "magnitude at rest",
    )
    parser.add_argument(
        "--gyroscope-units",
        dest="log_gyroscope_units",
        choices=tuple(GYROSCOPE_UNITS),
        help="gyroscope unit of a CSV log whose header does not say (default rad/s; converted to rad/s)",
    )
    parser.add_argument(
        "--body-frame",
        dest="log_body_frame",
        metavar="FRAME",
        help=f"body frame of a text log's vectors, turned into FRD: three letters for the x, y, z axes from "
        f"F/B, R/L, D/U (e.g. {', '.join(BODY_FRAME_EXAMPLES)}; default frd, where a level board's accelerometer "
        "reads (0, 0, -1 g))",
    )
    parser.add_argument(
        "--reference-convention",
        dest="log_reference_convention",
        metavar="CONV",
        help="how a text log's reference attitude (reference_qw..qz) is written: WORLD-BODY-ORDER-DIRECTION, WORLD "
        "ned, enu or nwu, BODY frd, flu, ... (or body: the --body-frame), ORDER wxyz or xyzw, DIRECTION body2world "
        "or world2body, e.g. enu-flu-wxyz-body2world (trailing parts may be left out: enu-flu); auto: the one that "
        "fits the accelerometer and gyroscope; default ned-body-wxyz-body2world (a misfit is warned of)",
    )
    parser.add_argument(
        "--skip-rows", dest="log_skip_rows", type=int, metavar="N", help="CSV: skip the first N lines of the file"
    )
    parser.add_argument(
        "--header-rows",
        dest="log_header_rows",
        type=int,
        metavar="N",
        help="CSV: the header is N rows (names, grouped headings over axis names, units), when not found by itself",
    )
    parser.add_argument(
        "--select",
        dest="log_select",
        action="append",
        metavar="A:B",
        help="keep only samples A to B (numbers as the warnings print them, counted from 0; 1.5s:20s by time); "
        "repeat for several ranges",
    )
    parser.add_argument(
        "--exclude",
        dest="log_exclude",
        action="append",
        metavar="A:B",
        help="leave out samples A to B (as --select); repeat for several ranges",
    )
    parser.add_argument(
        "--drop-repeats",
        dest="log_drop_repeats",
        action="store_true",
        help="drop samples that repeat the previous one exactly (a sample-and-hold driver polled too fast)",
    )
    parser.add_argument(
        "--with",
        dest="log_with",
        action="append",
        metavar="FILE",
        help="another file of the same recording on its own clock (e.g. the IMU's CSV beside the magnetometer's): "
        "merged on time, its accelerometer, gyroscope, attitude, ... resampled onto LOG's time stamps; repeat for "
        "several (see --with-clock)",
    )
    parser.add_argument(
        "--with-columns",
        dest="log_with_columns",
        metavar="ROLE=COL,...",
        help="columns of the --with files, as --columns (default: found by their header)",
    )
    parser.add_argument(
        "--with-clock",
        dest="log_with_clock",
        metavar="HOW",
        help="how a --with file's clock maps onto LOG's: auto (default: one epoch when both times are absolute, "
        "else from the motion), shared (the time columns count on one clock), epoch, motion (cross-correlating "
        "how fast each file's sensor turns; estimates offset and drift), or SECONDS added to its times",
    )
    parser.add_argument(
        "--topic",
        dest="log_topic",
        help="ROS 2: the MagneticField topic; ULog: sensor_mag, vehicle_magnetometer or sensor_combined (PX4 before 1.9)",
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
    parse_units(options["units"])  # a bad --units is refused before any log is read
    columns = parse_columns(columns_text if columns_text is not None else getattr(args, "columns", None))
    if columns:
        options["columns"] = columns
    with_columns = parse_columns(getattr(args, "log_with_columns", None))
    if with_columns:
        options["with_columns"] = with_columns
    if getattr(args, "log_with_clock", None) is not None:
        from ..io.merge import parse_clock

        parse_clock(args.log_with_clock)  # refused before any log is read
    if getattr(args, "sensor", "magnetometer") == "accelerometer":
        options["sensor"] = "accelerometer"
    names = ("topic", "imu_topic", "instance", "gyroscope_units", "body_frame", "skip_rows", "header_rows")
    names += ("reference_convention",)
    names += ("select", "exclude", "drop_repeats", "with", "with_clock")
    for name in names:  # passed only when given
        value = getattr(args, f"log_{name}", None)
        if value not in (None, False, []):
            options[name] = value
    return options


def read_logs(
    args: argparse.Namespace,
    paths: Sequence[str],
    *,
    columns_text: str | None = None,
    settings: Settings | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    selection: bool = True,
) -> Loaded:
    """Read ``paths`` with the command line's LOG options (streamed when ``settings`` allow),
    printing the readers' warnings, and their notes unless ``--quiet``, on stderr.
    ``selection=False`` leaves out --select, --exclude, --drop-repeats and --with (they count LOG's
    samples, or merge into LOG, not another recording)."""
    reading = reading_of(args, columns_text)
    if not selection:
        dropped = ("select", "exclude", "drop_repeats", "with", "with_columns", "with_clock")
        reading = {key: value for key, value in reading.items() if key not in dropped}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        loaded = load_logs(paths, reading, settings=settings, progress=progress)
    for warning in caught:
        if issubclass(warning.category, DataWarning):
            print(f"rumbo: warning: {warning.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
    print_notes(args, loaded.notes)
    return loaded


def print_notes(args: argparse.Namespace, notes: Iterable[str]) -> None:
    """Print ``notes`` on stderr as ``rumbo: note: ...``, unless ``--quiet``."""
    if getattr(args, "quiet", False):
        return
    for note in notes:
        if note:
            print(f"rumbo: note: {note}", file=sys.stderr)


def read_log_of(
    args: argparse.Namespace, path: str, *, columns_text: str | None = None, selection: bool = True
) -> SensorLog:
    """One log read with the command line's LOG options (notes printed)."""
    return read_logs(args, [path], columns_text=columns_text, selection=selection).log


def add_force_argument(parser: argparse.ArgumentParser) -> None:
    """``--force``: the one rule for every output file (``rumbo record``'s too): an existing
    file is replaced only when asked."""
    parser.add_argument("--force", action="store_true", help="replace output files that exist (refused without it)")


def check_outputs(
    args: argparse.Namespace, outputs: Iterable[str | os.PathLike[str] | None], inputs: Sequence[str] = ()
) -> None:
    """Refuse outputs that are inputs, or that exist (unless ``--force``), before any work is done."""
    for output in outputs:
        if output in (None, "-"):
            continue
        check_not_input(output, inputs)
        if not getattr(args, "force", False) and os.path.lexists(output):
            raise OutputError(f"{output} already exists; give --force to replace it, or choose another name")


def emit_text(text: str, output: str | None, inputs: Sequence[str] = (), *, force: bool = False) -> None:
    """Write ``text`` to ``output`` atomically (refused when it exists, unless ``force``),
    or to stdout when ``output`` is None or ``-``."""
    if output in (None, "-"):
        sys.stdout.write(text)
        return
    check_not_input(output, inputs)
    if not force and os.path.lexists(output):
        raise OutputError(f"{output} already exists; give --force to replace it, or choose another name")
    write_text_atomic(output, text)


def json_text(document: Any) -> str:
    """Pretty JSON with a trailing newline."""
    return json.dumps(document, indent=2) + "\n"
