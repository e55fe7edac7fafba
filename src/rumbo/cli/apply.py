"""``rumbo apply``: calibrate a log with a saved calibration."""

from __future__ import annotations

import argparse

from ..io import format_delimited
from ..model import Calibration
from .commands import add_command
from .common import add_log_arguments, emit_text, read_log_of


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = add_command(
        subparsers,
        "apply",
        description="Apply CAL.json to LOG; writes mx,my,mz calibrated, other numeric columns unchanged.",
    )
    parser.add_argument("calibration", metavar="CAL.json", help="calibration written by 'rumbo fit -o'")
    add_log_arguments(parser)
    parser.add_argument("-o", "--output", metavar="OUT.csv", default="-", help="output CSV (default: stdout)")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    calibration = Calibration.load(args.calibration)
    log = read_log_of(args, args.log)
    calibrated = calibration.apply(log.magnetometer)
    columns = {}
    if log.time is not None:
        columns["t"] = log.time
    columns.update({"mx": calibrated[:, 0], "my": calibrated[:, 1], "mz": calibrated[:, 2]})
    if log.accelerometer is not None:
        columns.update({"ax": log.accelerometer[:, 0], "ay": log.accelerometer[:, 1], "az": log.accelerometer[:, 2]})
    columns.update(log.extra)
    emit_text(format_delimited(columns), args.output, inputs=[args.log, args.calibration])
    return 0
