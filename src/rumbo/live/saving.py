"""What "save" and the export buttons write: into the session folder, under names the
server chooses (nothing a browser sends becomes a path).

:func:`save_calibration` fits the segment's CSV as it is at that moment exactly as
``rumbo fit`` does (:func:`rumbo.pipeline.load_logs` then :func:`rumbo.pipeline.calibrate`,
with the session's settings and reading options), and writes the calibration JSON that
``rumbo fit -o`` writes; :func:`fit_command` is that ``rumbo fit`` command.
:func:`export_calibration` writes one :data:`rumbo.export.EXPORTERS` format of it, as
``rumbo export`` does.
"""

from __future__ import annotations

import dataclasses
import json
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..export import EXPORTERS, export
from ..io.atomic import write_text_atomic
from ..pipeline import Result, Settings, calibrate, load_logs
from .session import Session

__all__ = ["Saved", "EXPORT_NAMES", "reading_options", "fit_command", "save_calibration", "export_calibration"]

#: Export format → the file name it is written under (after the segment's stem and a dash).
EXPORT_NAMES = {
    "json": "calibration-only.json",
    "c-header": "calibration.h",
    "ardupilot": "ardupilot.parm",
    "px4": "px4.params",
    "matlab": "calibration.m",
    "nxp": "nxp.txt",
    "uquad": "imu_calib.txt",
}


@dataclasses.dataclass(frozen=True, eq=False)
class Saved:
    """A saved calibration: its file, its document, the pipeline's result and the command that repeats it."""

    path: Path
    document: dict[str, Any]
    result: Result
    command: str
    rows: int


def reading_options(session: Session) -> dict[str, str]:
    """The reader options of the session's CSV: the units its source gives, when known."""
    options = {}
    magnetometer, accelerometer = session.units
    if magnetometer != "counts":
        options["units"] = magnetometer
    if accelerometer in ("g", "m/s2") and session.has_accelerometer:
        options["accelerometer_units"] = accelerometer
    return options


def fit_command(csv_path: Path, fit_arguments: Sequence[str], reading: dict[str, str]) -> str:
    """The ``rumbo fit`` command that gives the same calibration from the session's CSV.

    Examples
    --------
    >>> fit_command(Path("live/session.csv"), ["--method", "diagonal"], {"units": "uT"})
    'rumbo fit live/session.csv --units uT --method diagonal'
    """
    words = ["rumbo", "fit", str(csv_path)]
    if "units" in reading:
        words += ["--units", reading["units"]]
    if "accelerometer_units" in reading:
        words += ["--accelerometer-units", reading["accelerometer_units"]]
    return shlex.join(words + list(fit_arguments))


def save_calibration(
    session: Session, settings: Settings, fit_arguments: Sequence[str] = (), *, aligned: bool = False
) -> Saved:
    """Fit the segment's CSV as ``rumbo fit`` would and write ``<segment>-calibration.json``
    (or ``<segment>-calibration-aligned.json`` with ``aligned``: ``--align gravity``)."""
    arguments = list(fit_arguments)
    if aligned and settings.align is None:
        settings = settings.replace(align="gravity")
        arguments += ["--align", "gravity"]
    reading = reading_options(session)
    with session.lock:  # the rows on disk now, none half-written
        session.flush()
        rows = session.count
        path = session.csv_path
        stem = session.stem
        if rows == 0:
            raise InputError("nothing to save yet: no sample has arrived")
        loaded = load_logs([str(path)], reading, settings=settings)
    result = calibrate(loaded, settings)
    document = result.to_dict()
    name = f"{stem}-calibration-aligned.json" if settings.align == "gravity" and aligned else f"{stem}-calibration.json"
    target = session.folder / name
    write_text_atomic(target, json.dumps(document, indent=2) + "\n")
    return Saved(target, document, result, fit_command(path, arguments, reading), rows)


def export_calibration(session: Session, saved: Saved, format: str) -> tuple[Path, str]:
    """Write ``saved``'s calibration in ``format`` beside it; returns the path and the text."""
    if format not in EXPORTERS:
        raise InputError(f"unknown export format {format!r}; use one of {', '.join(EXPORTERS)}")
    text = export(saved.result.calibration, format)
    prefix = saved.path.name.removesuffix(".json").replace("-calibration", "")  # session, session-aligned, ...
    target = session.folder / f"{prefix}-{EXPORT_NAMES[format]}"
    write_text_atomic(target, text)
    return target, text
