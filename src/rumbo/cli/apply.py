"""``rumbo apply``: calibrate a log with a saved calibration."""

from __future__ import annotations

import argparse

from .commands import add_command
from .common import (
    add_force_argument,
    add_log_arguments,
    check_outputs,
    emit_text,
    load_calibration,
    print_notes,
    read_log_of,
)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "apply",
        description=(
            "Apply CAL.json to LOG; writes the calibrated sensor (mx,my,mz for a magnetometer calibration, "
            "ax,ay,az for an accelerometer's), the log's other signals (gx..gz in rad/s, the attitude as quaternion "
            "columns, position, current, throttle) and other numeric columns unchanged; the calibrated columns "
            "name their unit (mx (uT)) unless it is normalised. The log is put in the "
            "calibration's raw unit first (converted between field units, or through a stated counts size), "
            "or refused when that cannot be known. A calibration with a motors' field (rumbo fit --compensate) "
            "removes it with the log's current or throttle, which the log must have."
        ),
    )
    parser.add_argument("calibration", metavar="CAL.json", help="calibration written by 'rumbo fit -o'")
    add_log_arguments(parser)
    parser.add_argument("-o", "--output", metavar="OUT.csv", default="-", help="output CSV (default: stdout)")
    add_force_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from ..errors import InputError
    from ..io import format_delimited, in_units_of, log_columns
    from ..pipeline.interference import compensated_field
    from .orientation_options import print_warnings

    check_outputs(args, [args.output], inputs=[args.log, args.calibration])
    calibration = load_calibration(args.calibration)
    args.sensor = calibration.sensor  # an accelerometer calibration reads an accelerometer log
    log = read_log_of(args, args.log)
    log, converted = in_units_of(log, calibration.raw_units, calibration.raw_sensitivity, sensor=calibration.sensor)
    print_notes(args, [converted])
    if calibration.sensor == "accelerometer":
        if log.accelerometer is None:
            raise InputError(f"{args.log} has no accelerometer columns (ax, ay, az) for the accelerometer calibration")
        columns = log_columns(dataclasses.replace(log, accelerometer=calibration.apply(log.accelerometer)))
        calibrated = ("ax", "ay", "az")
    else:
        magnetometer, unknown = compensated_field(log, calibration)
        print_warnings([unknown] if unknown else [])
        columns = log_columns(log, magnetometer=magnetometer)
        calibrated = ("mx", "my", "mz")
    if calibration.units != "normalised":  # the output says its unit, so rumbo reads it back in that unit
        columns = {f"{name} ({calibration.units})" if name in calibrated else name: v for name, v in columns.items()}
    emit_text(format_delimited(columns), args.output, inputs=[args.log, args.calibration], force=args.force)
    return 0
