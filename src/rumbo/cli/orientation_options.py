"""Options shared by ``rumbo heading`` and ``rumbo evaluate``: calibrations, declination, warnings."""

from __future__ import annotations

import argparse
import sys
import warnings

from ..errors import InputError
from ..model import Calibration
from ..orientation.level_frame import DegenerateSampleWarning
from ..orientation.per_sample import Orientation, orient
from .common import add_log_arguments, read_log_of
from .compensation import calibrated_field
from .earth_field import add_earth_field_arguments, location_field

__all__ = ["add_orientation_arguments", "log_orientation"]


def add_orientation_arguments(parser: argparse.ArgumentParser) -> None:
    """LOG, --columns, --calibration, --accelerometer-calibration, --gravity and the declination options."""
    add_log_arguments(parser)
    parser.add_argument(
        "--calibration", metavar="CAL.json", required=True, help="magnetometer calibration from 'rumbo fit -o'"
    )
    parser.add_argument(
        "--accelerometer-calibration",
        metavar="CAL2.json",
        help="accelerometer calibration (same model, calibrated = K (raw - b)) applied before use",
    )
    parser.add_argument(
        "--gravity",
        type=float,
        metavar="G",
        help="size of 1 g in accelerometer units (1 for g, 9.80665 for m/s^2); samples more than 10%% off become NaN",
    )
    parser.add_argument(
        "--declination",
        type=float,
        metavar="DEG",
        help="magnetic declination in degrees, east positive (true = magnetic + declination)",
    )
    add_earth_field_arguments(parser, field_option=False)
    for action in parser._actions:
        if action.dest in ("location", "date"):
            action.help = f"{action.help}; the declination then comes from the World Magnetic Model"


def _declination(args: argparse.Namespace) -> tuple[float | None, str]:
    """The declination and a note on where it came from."""
    located = getattr(args, "location", None) is not None or getattr(args, "date", None) is not None
    if args.declination is not None and located:
        raise InputError("give either --declination or --location/--date, not both")
    if args.declination is not None:
        return args.declination, f"declination {args.declination:g} deg (given)"
    if located:
        wmm = location_field(args)
        return wmm.declination_deg, f"declination {wmm.declination_deg:.2f} deg ({wmm.model})"
    return None, "no declination given: headings are magnetic"


def log_orientation(args: argparse.Namespace) -> tuple[Orientation, object, str, list[str]]:
    """Read the log, apply the calibrations, compute its orientation.

    Returns the orientation, the log, the declination note and the input paths.
    """
    declination, note = _declination(args)
    calibration = Calibration.load(args.calibration)
    log = read_log_of(args, args.log)
    if log.accelerometer is None:
        raise InputError(
            f"{args.log} has no accelerometer columns (ax, ay, az); heading needs gravity: "
            "map them with --columns ax=...,ay=...,az=..."
        )
    accelerometer = log.accelerometer
    inputs = [args.log, args.calibration]
    if args.accelerometer_calibration:
        accelerometer = Calibration.load(args.accelerometer_calibration).apply(accelerometer)
        inputs.append(args.accelerometer_calibration)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DegenerateSampleWarning)
        result = orient(accelerometer, calibrated_field(log, calibration), declination, gravity=args.gravity)
    for warning in caught:
        if issubclass(warning.category, DegenerateSampleWarning):
            print(f"rumbo: warning: {warning.message}", file=sys.stderr)
    return result, log, note, inputs
