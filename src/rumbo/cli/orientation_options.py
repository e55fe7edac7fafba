"""Options shared by ``rumbo heading`` and ``rumbo evaluate``: calibrations, declination, warnings."""

from __future__ import annotations

import argparse
import sys
import warnings

from ..errors import InputError
from ..io import in_units_of
from ..model import Calibration
from ..orientation.level_frame import DegenerateSampleWarning
from ..orientation.per_sample import Orientation, orient
from .common import add_log_arguments, print_notes, read_log_of
from .compensation import calibrated_field
from .earth_field import add_earth_field_arguments, location_field
from .filter_options import add_filter_arguments, filter_of, fused_orientation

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
    add_filter_arguments(parser)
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
    if calibration.sensor != "magnetometer":
        raise InputError(
            f"{args.calibration} is an {calibration.sensor} calibration; --calibration takes the magnetometer's "
            "(give it to --accelerometer-calibration)"
        )
    log = read_log_of(args, args.log)
    log, converted = in_units_of(log, calibration.raw_units, calibration.raw_sensitivity)
    if log.accelerometer is None:
        raise InputError(
            f"{args.log} has no accelerometer columns (ax, ay, az); heading needs gravity: "
            "map them with --columns ax=...,ay=...,az=..."
        )
    accelerometer = log.accelerometer
    inputs = [args.log, args.calibration]
    if args.accelerometer_calibration:
        accelerometer_calibration = Calibration.load(args.accelerometer_calibration)
        if accelerometer_calibration.sensor != "accelerometer":
            raise InputError(f"{args.accelerometer_calibration} is a {accelerometer_calibration.sensor} calibration, "
                             "not an accelerometer's")  # fmt: skip
        log, _ = in_units_of(log, accelerometer_calibration.raw_units, sensor="accelerometer")
        accelerometer = accelerometer_calibration.apply(log.accelerometer)
        inputs.append(args.accelerometer_calibration)
    print_notes(args, [converted])
    method = filter_of(args, log)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DegenerateSampleWarning)
        magnetometer = calibrated_field(log, calibration)
        if method == "none":
            result = orient(accelerometer, magnetometer, declination, gravity=args.gravity)
        else:
            result = fused_orientation(args, log, accelerometer, magnetometer, method, declination)
    for warning in caught:
        if issubclass(warning.category, DegenerateSampleWarning):
            print(f"rumbo: warning: {warning.message}", file=sys.stderr)
    return result, log, note, inputs
