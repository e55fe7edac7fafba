"""``rumbo heading``: tilt-compensated heading, pitch, roll and attitude for every sample of a log."""

from __future__ import annotations

import argparse

from ..io import format_delimited
from .commands import add_command
from .common import add_force_argument, check_outputs, emit_text
from .orientation_options import add_orientation_arguments, log_orientation


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "heading",
        description=(
            "Calibrate LOG's magnetometer with CAL.json and write, per sample, the orientation fused from the "
            "gyroscope, accelerometer and magnetometer (--filter vqf or fusion; vqf is the default for a log with a "
            "gyroscope and sample times) or tilt-compensated from each sample alone (--filter none): heading_deg (magnetic, "
            "clockwise from north, [0, 360)), pitch_deg, roll_deg (ZYX), quaternion_w,x,y,z (body FRD to NED, "
            "magnetic north), on_end_heading_deg (only where |pitch| > 85 deg, where heading and roll are "
            "undefined and written as nan), and true_heading_deg, true_on_end_heading_deg and "
            "true_quaternion_w,x,y,z (relative to true north) when the declination is known; fused, also "
            "magnetic_disturbance, rest_detected (vqf) and gyroscope_bias_x,y,z_dps. See docs/heading.md and "
            "docs/conventions.md."
        ),
    )
    add_orientation_arguments(parser)
    parser.add_argument("-o", "--output", metavar="OUT.csv", default="-", help="output CSV (default: stdout)")
    add_force_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    check_outputs(args, [args.output], inputs=[args.log, args.calibration])
    result, _, _, inputs = log_orientation(args)
    columns = {}
    if result.log.time is not None:
        columns["t"] = result.log.time
    columns.update(result.orientation.columns())
    emit_text(format_delimited(columns), args.output, inputs=inputs, force=args.force)
    return 0
