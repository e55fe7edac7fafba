"""Options shared by ``rumbo heading``, ``rumbo evaluate`` and ``rumbo report``: calibrations,
declination, the filter; turned into :class:`rumbo.pipeline.OrientationSettings`, with the
run's notes and warnings printed."""

from __future__ import annotations

import argparse
import sys

from ..errors import InputError
from ..model import Calibration
from ..pipeline.orient import FILTER_CHOICES, OrientationResult, OrientationSettings, orient
from .common import add_log_arguments, load_calibration, print_notes, read_log_of
from .earth_field import add_earth_field_arguments, location_field

__all__ = ["add_orientation_arguments", "add_filter_arguments", "orientation_settings", "log_orientation"]


def add_filter_arguments(parser: argparse.ArgumentParser) -> None:
    """--filter vqf|fusion|none and --causal."""
    parser.add_argument(
        "--filter",
        choices=FILTER_CHOICES,
        help="fuse the gyroscope: vqf (VQF, offline), fusion (x-io's Fusion AHRS, causal) or none (each sample's "
        "accelerometer and magnetometer alone, right only at rest); default vqf when the log has a gyroscope and "
        "sample times, none otherwise (vqf and fusion need pip install 'rumbo[fusion]')",
    )
    parser.add_argument(
        "--causal", action="store_true", help="with --filter vqf: VQF sample by sample, as a vehicle computes it"
    )


def add_orientation_arguments(parser: argparse.ArgumentParser) -> None:
    """LOG, --columns, --calibration, --accelerometer-calibration, --gravity, the filter and the declination options."""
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


def _calibration(path: str, sensor: str, option: str) -> Calibration:
    calibration = load_calibration(path)
    if calibration.sensor != sensor:
        if sensor == "magnetometer":
            raise InputError(
                f"{path} is an {calibration.sensor} calibration; {option} takes the magnetometer's "
                "(give it to --accelerometer-calibration)"
            )
        raise InputError(f"{path} is a {calibration.sensor} calibration, not an accelerometer's")
    return calibration


def orientation_settings(args: argparse.Namespace) -> tuple[OrientationSettings, str, list[str]]:
    """The command line's orientation settings, the declination's note and the input files."""
    declination, note = _declination(args)
    inputs = [args.log, args.calibration]
    accelerometer = None
    if args.accelerometer_calibration:
        accelerometer = _calibration(args.accelerometer_calibration, "accelerometer", "--accelerometer-calibration")
        inputs.append(args.accelerometer_calibration)
    settings = OrientationSettings(
        calibration=_calibration(args.calibration, "magnetometer", "--calibration"),
        accelerometer_calibration=accelerometer,
        filter=args.filter,
        causal=args.causal,
        gravity=args.gravity,
        declination_deg=declination,
    )
    return settings, note, inputs


def print_warnings(lines: tuple[str, ...] | list[str]) -> None:
    """``rumbo: warning: ...`` on stderr for each line (warnings are never silenced)."""
    for line in lines:
        print(f"rumbo: warning: {line}", file=sys.stderr)


def log_orientation(args: argparse.Namespace) -> tuple[OrientationResult, OrientationSettings, str, list[str]]:
    """Read the log and run :func:`rumbo.pipeline.orient` on it (its notes and warnings printed).

    Returns the result, the settings, the declination note and the input paths.
    """
    settings, note, inputs = orientation_settings(args)
    result = orient(read_log_of(args, args.log), settings)
    print_notes(args, result.notes)
    print_warnings(result.warnings)
    return result, settings, note, inputs
